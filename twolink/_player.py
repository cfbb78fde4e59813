"""Self-contained HTML players over pre-rendered frames: the book's animations and precomputed sliders.

Internal plumbing of :mod:`twolink.plotting` and :mod:`twolink.widgets` (and of the book's build,
which shrinks every figure with :func:`compress_png`). One place encodes the images, renders frames
and writes the players, so that an animation and a precomputed slider look and behave alike and
neither asks any other host for anything (no CDN, no icon font):

* :func:`palette_png` and :func:`compress_png` store a picture as a palette PNG (about 3x smaller, same look);
* :func:`render_frames` draws the frames of a figure in which only a few artists move, by
  blitting (the static part is drawn once), and encodes each as a palette PNG;
* :func:`animation_player` plays a list of frames (play, pause, a frame slider);
* :func:`slider_player` renders a figure for every combination of a few parameters' values and
  swaps them with one range slider per parameter (the static book's stand-in for a live slider).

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
import itertools
import json
import uuid
from collections.abc import Callable, Iterable, Sequence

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


def canvas_image(canvas):
    """The pixels of a matplotlib Agg canvas as a PIL RGBA image (sharing the canvas's buffer: copy it to keep it).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from matplotlib.backends.backend_agg import FigureCanvasAgg
    >>> canvas = FigureCanvasAgg(plt.figure(figsize=(1, 1), dpi=50))
    >>> canvas.draw()
    >>> canvas_image(canvas).size
    (50, 50)
    """
    from PIL import Image

    return Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)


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

    canvas = FigureCanvasAgg(fig)  # off-screen, whatever backend the figure came from
    for a in artists:
        a.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    out = []
    for i in frames:
        canvas.restore_region(background)
        update(int(i))
        for a in artists:
            fig.draw_artist(a)
        rgb = canvas_image(canvas).convert("RGB")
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


def _figure_png(fig, dpi: int) -> str:
    """A figure as a base64 palette PNG string (:func:`compress_png`); the figure is closed.

    Parameters
    ----------
    fig : matplotlib Figure
    dpi : int

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> _figure_png(plt.figure(figsize=(1, 1)), 80)[:8]
    'iVBORw0K'
    """
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return base64.b64encode(compress_png(buf.getvalue())).decode("ascii")


#: What a precomputed slider says above itself.
_NOTE = (
    "Computed when the book was built: drag the slider to step through the precomputed results. "
    "Open the notebook in JupyterLab to recompute for any value."
)


def slider_player(draw: Callable[..., object], grid: dict[str, Sequence[float]], *, alt: str, dpi: int) -> str:
    """HTML with one range slider per parameter over figures pre-rendered for every combination of the values.

    Parameters
    ----------
    draw : callable
        ``draw(**values)`` returns a matplotlib Figure (closed once rendered).
    grid : dict
        Parameter name -> the values its slider steps through (at most a few dozen combinations in all).
    alt : str
        Alt text of the image; ``{name}`` placeholders are filled with the current values (shown as ``{:g}``).
    dpi : int
        Resolution of the frames.

    Returns
    -------
    str
        Self-contained HTML (inline PNGs and a few lines of JavaScript, no external request), with a
        note saying the frames were computed when the book was built.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> def draw(k):
    ...     fig, ax = plt.subplots(figsize=(2, 1))
    ...     ax.plot([0, 1], [0, k])
    ...     return fig
    >>> html = slider_player(draw, {"k": [1.0, 2.0]}, alt="line of slope {k}", dpi=80)
    >>> html.count("data:image/png;base64,"), 'type="range"' in html, 'alt="line of slope 1"' in html
    (2, True, True)
    """
    names = list(grid)
    values = [list(grid[n]) for n in names]
    if any(not v for v in values):
        raise ValueError("every parameter needs at least one value")
    labels = [[f"{v:g}" for v in vals] for vals in values]
    table = {}
    for combo in itertools.product(*[range(len(v)) for v in values]):
        fig = draw(**{n: values[i][c] for i, (n, c) in enumerate(zip(names, combo))})
        table[",".join(map(str, combo))] = _figure_png(fig, dpi)
    uid = _uid(names, labels, alt)
    rows = [
        f'<label style="display:block;margin:.2em 0">{_html.escape(n)} = <output id="{uid}-o{i}">{labels[i][0]}</output><br>'
        f'<input type="range" id="{uid}-s{i}" min="0" max="{len(labels[i]) - 1}" step="1" value="0" '
        f'aria-label="{_html.escape(n)}" aria-valuetext="{_html.escape(labels[i][0])}" '
        f'data-labels="{_html.escape("|".join(labels[i]))}" style="width:60%"></label>'
        for i, n in enumerate(names)
    ]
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
        f'<div class="twolink-player" id="{uid}"><p style="font-size:90%;margin:0 0 .3em 0"><em>{_html.escape(_NOTE)}</em></p>'
        + "".join(rows)
        + f'<img id="{uid}-img" src="data:image/png;base64,{first}" alt="{_html.escape(first_alt)}" style="max-width:100%">'
        + f"{_FOCUS_CSS}<script>{script}</script></div>"
    )
