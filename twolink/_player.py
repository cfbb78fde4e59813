"""Self-contained HTML players over pre-rendered frames: the book's animations and precomputed sliders.

Internal plumbing of :mod:`twolink.plotting` and :mod:`twolink.widgets` (and of the book's build,
which shrinks every figure with :func:`compress_png`). One place encodes the images, renders frames
and writes the players, so that an animation and a precomputed slider look and behave alike and
neither asks any other host for anything (no CDN, no icon font):

* :func:`palette_png` and :func:`compress_png` store a picture as a palette PNG (about 3x smaller, same look);
* :func:`render_frames` draws the frames of a figure in which only a few artists move, by
  blitting (the static part is drawn once), and encodes each as a palette PNG;
* :func:`animation_player` plays a list of frames (play, pause, a frame slider);
* :func:`slider_player` swaps frames with one range slider per parameter.

Both work by keyboard alone, with a visible focus ring (``_FOCUS_CSS``). In an animation,
Tab reaches Play, Pause and the frame slider in turn; Enter or Space presses a button; on the
slider, the arrow keys step one frame back or on (and pause), Home and End go to the first and
last frame, Page Up and Page Down jump by a tenth, and Enter or Space plays or pauses. A
precomputed slider's ranges step with the arrow keys (Home/End, Page Up/Down). Each slider
tells a screen reader its value as its label (``aria-valuetext``), not as an index.

Rendering a 100-frame animation this way takes about 0.3 s instead of the 10 s of a full
redraw per frame (matplotlib's ``to_jshtml``).
"""

from __future__ import annotations

import base64
import html as _html
import io
import json
import uuid
from collections.abc import Callable, Iterable, Sequence

__all__ = ["palette_png", "compress_png", "render_frames", "animation_player", "slider_player"]

#: The players' focus ring: 3 px, with a contrast of at least 3:1 on the light and the dark theme (WCAG 2.4.7).
_FOCUS_CSS = (
    "<style>.twolink-animation button:focus-visible,.twolink-animation input:focus-visible,"
    ".twolink-player input:focus-visible{outline:3px solid #1a73e8;outline-offset:2px}</style>"
)


def palette_png(image, *, fast: bool = False) -> bytes:
    """A PIL image as a palette PNG of 128 colours, without dithering (plots look the same).

    Parameters
    ----------
    image : PIL.Image.Image
        An RGB image.
    fast : bool
        Choose the palette with Pillow's fast octree (about 5x faster than median cut; for frames).

    Examples
    --------
    >>> from PIL import Image
    >>> palette_png(Image.new("RGB", (8, 8), "white"))[:4]
    b'\\x89PNG'
    """
    from PIL import Image

    method = Image.Quantize.FASTOCTREE if fast else Image.Quantize.MEDIANCUT
    pal = image.quantize(colors=128, method=method, dither=Image.Dither.NONE)
    out = io.BytesIO()
    pal.save(out, format="PNG", optimize=not fast)
    return out.getvalue()


def compress_png(data: bytes) -> bytes:
    """A smaller PNG of the same picture (:func:`palette_png`), or the original bytes when that is not smaller.

    An image that is not RGB(A), has real transparency (rare in plots) or is not one Pillow reads is
    returned unchanged.

    Parameters
    ----------
    data : bytes
        A PNG file's bytes.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(figsize=(2, 2))
    >>> _ = ax.plot([0, 1], [0, 1])
    >>> buf = io.BytesIO()
    >>> fig.savefig(buf, format="png", dpi=80)
    >>> raw = buf.getvalue()
    >>> small = compress_png(raw)
    >>> small[:4] == raw[:4] and len(small) < len(raw)
    True
    >>> compress_png(b"not a png")
    b'not a png'
    """
    from PIL import Image

    try:
        im = Image.open(io.BytesIO(data))
        opaque = im.mode == "RGB" or (im.mode == "RGBA" and im.getextrema()[3][0] == 255)
        rgb = im.convert("RGB") if opaque else None
    except Exception:  # not an image Pillow reads: leave it alone
        return data
    if rgb is None:  # not RGB(A), or real transparency (rare in plots): keep it
        return data
    small = palette_png(rgb)
    return small if len(small) < len(data) else data


def render_frames(fig, artists: Sequence, update: Callable[[int], object], frames: Iterable[int]) -> list[str]:
    """Render ``update(i)`` for every ``i`` of ``frames`` as base64 palette PNGs, by blitting.

    Everything but ``artists`` is drawn once; for each frame ``update(i)`` changes the artists
    and only they are drawn again over the saved background. The figure is left drawable.

    Parameters
    ----------
    fig : matplotlib Figure
    artists : sequence of matplotlib Artist
        The artists ``update`` changes (they are marked animated).
    update : callable
        ``update(i)`` sets the artists' data for frame ``i``.
    frames : iterable of int

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig, ax = plt.subplots(figsize=(1, 1))
    >>> (line,) = ax.plot([0, 1], [0, 0])
    >>> pngs = render_frames(fig, [line], lambda i: line.set_ydata([0, i]), range(3))
    >>> len(pngs), len(set(pngs))
    (3, 3)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas = FigureCanvasAgg(fig)  # off-screen, whatever backend the figure came from
    for a in artists:
        a.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    size = canvas.get_width_height()
    out = []
    for i in frames:
        canvas.restore_region(background)
        update(int(i))
        for a in artists:
            fig.draw_artist(a)
        rgb = Image.frombuffer("RGBA", size, canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")
        out.append(base64.b64encode(palette_png(rgb, fast=True)).decode("ascii"))
    for a in artists:
        a.set_animated(False)
    return out


def _uid(*key) -> str:
    return "tl" + uuid.uuid5(uuid.NAMESPACE_OID, repr(key)).hex[:10]


def animation_player(frames: Sequence[str], *, fps: float, alt: str, labels: Sequence[str]) -> str:
    """HTML that plays base64 PNG ``frames`` at ``fps``: play, pause and a frame slider.

    Parameters
    ----------
    frames : sequence of str
        Base64 PNGs (:func:`render_frames`).
    fps : float
        Playback rate (frames per second).
    alt : str
        Alt text of the image (describe what the motion shows).
    labels : sequence of str
        Text shown beside the slider for each frame (e.g. its time).

    Examples
    --------
    >>> html = animation_player(["AAAA", "BBBB"], fps=10, alt="two frames", labels=["t = 0 s", "t = 1 s"])
    >>> 'class="animation' in html, 'title="Play"' in html, "http" in html
    (True, True, False)
    """
    labels = list(labels)
    if not frames or len(labels) != len(frames):
        raise ValueError(
            f"an animation needs at least one frame and a label for each, got {len(labels)} labels for {len(frames)} frames"
        )
    uid = _uid(len(frames), frames[0][:64], frames[-1][-64:], alt)
    script = (
        f"(function(){{var F={json.dumps(list(frames))},L={json.dumps(labels)},i=0,T=null;"
        f"var im=document.getElementById('{uid}-img'),s=document.getElementById('{uid}-s'),"
        f"o=document.getElementById('{uid}-o');"
        "function show(k){i=k;im.src='data:image/png;base64,'+F[i];s.value=i;o.textContent=L[i];"
        "s.setAttribute('aria-valuetext',L[i]);}"
        "function stop(){if(T){clearInterval(T);T=null;}}"
        f"function play(){{stop();if(i>=F.length-1)show(0);T=setInterval(function(){{"
        f"if(i>=F.length-1){{stop();return;}}show(i+1);}},{1000.0 / fps:.1f});}}"
        f"document.getElementById('{uid}-play').addEventListener('click',play);"
        f"document.getElementById('{uid}-pause').addEventListener('click',stop);"
        "s.addEventListener('input',function(){stop();show(+s.value);});"
        "s.addEventListener('keydown',function(e){if(e.key===' '||e.key==='Enter'){e.preventDefault();"
        "if(T)stop();else play();}});})();"
    )
    return (
        f'<div class="animation twolink-animation" id="{uid}">'
        f'<img id="{uid}-img" src="data:image/png;base64,{frames[0]}" alt="{_html.escape(alt)}" style="max-width:100%;display:block">'
        f'<div class="anim-buttons">'
        f'<button type="button" id="{uid}-play" title="Play" aria-label="Play">&#9654;</button> '
        f'<button type="button" id="{uid}-pause" title="Pause" aria-label="Pause">&#10073;&#10073;</button> '
        f'<input type="range" id="{uid}-s" min="0" max="{len(frames) - 1}" step="1" value="0" aria-label="frame" '
        f'aria-valuetext="{_html.escape(labels[0])}" aria-keyshortcuts="Space Enter" '
        f'style="width:55%;vertical-align:middle"> '
        f'<output class="anim-state" id="{uid}-o">{_html.escape(labels[0])}</output></div>'
        f"{_FOCUS_CSS}<script>{script}</script></div>"
    )


def slider_player(
    frames: dict[tuple[int, ...], str],
    grid: dict[str, Sequence[str]],
    *,
    alt: str,
    note: str,
) -> str:
    """HTML with one range slider per parameter that swaps base64 PNG ``frames``.

    Parameters
    ----------
    frames : dict
        (index of each parameter's value) -> base64 PNG, for every combination.
    grid : dict
        Parameter name -> the labels of its values, in slider order.
    alt : str
        Alt text of the image; ``{name}`` placeholders are filled with the current labels.
    note : str
        Text shown above the sliders.

    Examples
    --------
    >>> html = slider_player({(0,): "AAAA", (1,): "BBBB"}, {"k": ["1", "2"]}, alt="slope {k}", note="precomputed")
    >>> 'type="range"' in html, 'alt="slope 1"' in html
    (True, True)
    """
    names = list(grid)
    labels = [list(grid[n]) for n in names]
    if any(not v for v in labels):
        raise ValueError("every parameter needs at least one value")
    uid = _uid(names, labels, alt)
    rows = []
    for i, n in enumerate(names):
        rows.append(
            f'<label style="display:block;margin:.2em 0">{_html.escape(n)} = <output id="{uid}-o{i}">{labels[i][0]}</output><br>'
            f'<input type="range" id="{uid}-s{i}" min="0" max="{len(labels[i]) - 1}" step="1" value="0" '
            f'aria-label="{_html.escape(n)}" aria-valuetext="{_html.escape(labels[i][0])}" '
            f'data-labels="{_html.escape("|".join(labels[i]))}" style="width:60%"></label>'
        )
    table = {",".join(map(str, k)): v for k, v in frames.items()}
    script = (
        f"(function(){{var F={json.dumps(table)};var n={len(names)};var A={json.dumps(alt)};var N={json.dumps(names)};"
        f"function up(){{var k=[];var a=A;for(var i=0;i<n;i++){{var s=document.getElementById('{uid}-s'+i);"
        f"var L=s.dataset.labels.split('|');k.push(s.value);document.getElementById('{uid}-o'+i).textContent=L[s.value];"
        f"s.setAttribute('aria-valuetext',L[s.value]);"
        f"a=a.split('{{'+N[i]+'}}').join(L[s.value]);}}var im=document.getElementById('{uid}-img');"
        f"im.src='data:image/png;base64,'+F[k.join(',')];im.alt=a;}}"
        f"for(var i=0;i<n;i++){{document.getElementById('{uid}-s'+i).addEventListener('input',up);}}up();}})();"
    )
    first_alt = alt
    for i, n in enumerate(names):
        first_alt = first_alt.replace("{" + n + "}", labels[i][0])
    first = table[",".join("0" for _ in names)]
    return (
        f'<div class="twolink-player" id="{uid}"><p style="font-size:90%;margin:0 0 .3em 0"><em>{_html.escape(note)}</em></p>'
        + "".join(rows)
        + f'<img id="{uid}-img" src="data:image/png;base64,{first}" alt="{_html.escape(first_alt)}" style="max-width:100%">'
        + f"{_FOCUS_CSS}<script>{script}</script></div>"
    )
