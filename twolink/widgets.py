"""Sliders that work everywhere: live in JupyterLab, precomputed in the static book.

:func:`explore` is the one entry point the chapters use. With a kernel it shows ipywidgets
sliders that re-run ``draw`` on every change. When the book is built (``tools/build_book.py``
sets ``TWOLINK_STATIC_BUILD=1``) there is no kernel behind the page, so it instead renders
``draw`` once per slider value into a self-contained player (:func:`precomputed_player`):
an HTML range input that swaps pre-rendered images, with a note saying so. No reader meets a
dead slider.
"""

from __future__ import annotations

import base64
import io
import itertools
import os
from collections.abc import Callable, Sequence

import matplotlib.pyplot as plt
import numpy as np

from .player import palette_png, slider_player

__all__ = ["static_build", "quick", "quick_grid", "explore", "precomputed_player", "figure_png", "compress_png"]


def static_build() -> bool:
    """True while the static book is being built (no live kernel for the reader).

    Examples
    --------
    >>> import os
    >>> static_build() == (os.environ.get("TWOLINK_STATIC_BUILD", "") not in ("", "0"))
    True
    """
    return os.environ.get("TWOLINK_STATIC_BUILD", "") not in ("", "0")


def quick() -> bool:
    """True when the reader (or a test) asked for short runs: ``TWOLINK_QUICK=1``.

    The one switch the chapters read to shorten their expensive parts (fewer Monte Carlo
    samples, fewer frames) when only "does every page still execute?" matters, as in the
    rebuild test over several arms. The book itself is always built with it off.

    Examples
    --------
    >>> import os
    >>> quick() == (os.environ.get("TWOLINK_QUICK", "") not in ("", "0"))
    True
    >>> n_samples = 50 if quick() else 500  # how a chapter uses it
    """
    return os.environ.get("TWOLINK_QUICK", "") not in ("", "0")


def quick_grid(grid: dict[str, Sequence[float]]) -> dict[str, list[float]]:
    """The slider grid :func:`explore` precomputes: in :func:`quick` mode only each slider's two ends.

    Parameters
    ----------
    grid : dict
        Parameter name -> the values its slider steps through.

    Examples
    --------
    >>> g = {"k": [1.0, 2.0, 3.0], "c": [0.5]}
    >>> quick_grid(g) == ({"k": [1.0, 3.0], "c": [0.5]} if quick() else {"k": [1.0, 2.0, 3.0], "c": [0.5]})
    True
    """
    if not quick():
        return {k: list(v) for k, v in grid.items()}
    return {k: list(v)[:1] + list(v)[-1:] if len(v) > 1 else list(v) for k, v in grid.items()}


def compress_png(data: bytes, colors: int = 128) -> bytes:
    """A smaller PNG of the same picture: ``colors`` palette colours, no dithering (plots look the same).

    Returns the original bytes when the palette version is not smaller (or the image is not RGB(A)).

    Parameters
    ----------
    data : bytes
        A PNG file's bytes.
    colors : int
        Size of the palette (2 to 256); line plots need few, colour maps 128 or more.

    Examples
    --------
    >>> fig, ax = plt.subplots(figsize=(2, 2))
    >>> _ = ax.plot([0, 1], [0, 1])
    >>> raw = base64.b64decode(figure_png(fig, compress=False))
    >>> small = compress_png(raw)
    >>> small[:4] == raw[:4] and len(small) < len(raw)
    True
    """
    from PIL import Image

    if not 2 <= colors <= 256:
        raise ValueError(f"colors must be between 2 and 256, got {colors}")
    try:
        im = Image.open(io.BytesIO(data))
        if im.mode not in ("RGB", "RGBA"):
            return data
        rgb = im.convert("RGB") if im.mode == "RGB" or im.getextrema()[3][0] == 255 else None
    except Exception:  # not an image Pillow reads: leave it alone
        return data
    if rgb is None:  # real transparency: keep it (rare in plots)
        return data
    small = palette_png(rgb, colors)
    return small if len(small) < len(data) else data


def figure_png(fig, dpi: int = 80, *, compress: bool = True) -> str:
    """A figure as a base64 PNG string (the figure is closed); palette-compressed by default.

    Parameters
    ----------
    fig : matplotlib Figure
    dpi : int
    compress : bool
        Pass the PNG through :func:`compress_png` (about 3x smaller, same look).

    Examples
    --------
    >>> figure_png(plt.figure(figsize=(1, 1)))[:8]
    'iVBORw0K'
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    data = compress_png(buf.getvalue()) if compress else buf.getvalue()
    return base64.b64encode(data).decode("ascii")


def precomputed_player(
    draw: Callable[..., object],
    grid: dict[str, Sequence[float]],
    *,
    alt: str,
    fmt: str = "{:g}",
    dpi: int = 80,
    note: str | None = None,
) -> str:
    """HTML with one range slider per parameter over pre-rendered figures.

    Parameters
    ----------
    draw : callable
        ``draw(**values)`` returns a matplotlib Figure (or draws on the current figure and
        returns None).
    grid : dict
        Parameter name -> the values its slider steps through (at most a few dozen in all).
    alt : str
        Alt text of the image; ``{name}`` placeholders are filled with the current values.
    note : str, optional
        Text shown above the player (default: says the frames were computed at build time).
    fmt : str
        Format of the values shown beside the sliders.
    dpi : int
        Resolution of the frames.

    Returns
    -------
    str
        Self-contained HTML (inline PNGs and a few lines of JavaScript, no external request).

    Examples
    --------
    >>> def draw(k):
    ...     fig, ax = plt.subplots(figsize=(2, 1))
    ...     ax.plot([0, 1], [0, k])
    ...     return fig
    >>> html = precomputed_player(draw, {"k": [1.0, 2.0]}, alt="line of slope {k}")
    >>> html.count("data:image/png;base64,"), 'type="range"' in html
    (2, True)
    """
    names = list(grid)
    values = [list(grid[n]) for n in names]
    frames = {}
    for combo in itertools.product(*[range(len(v)) for v in values]):
        kwargs = {n: values[i][c] for i, (n, c) in enumerate(zip(names, combo))}
        fig = draw(**kwargs)
        frames[combo] = figure_png(fig if fig is not None else plt.gcf(), dpi=dpi)
    note = note or (
        "Computed when the book was built: drag the slider to step through the precomputed results. "
        "Open the notebook in JupyterLab to recompute for any value."
    )
    labels = {n: [fmt.format(v) for v in values[i]] for i, n in enumerate(names)}
    return slider_player(frames, labels, alt=alt, note=note)


def explore(
    draw: Callable[..., object],
    grid: dict[str, Sequence[float]],
    *,
    alt: str,
    live_ranges: dict | None = None,
    fmt: str = "{:g}",
    dpi: int = 80,
    report: Callable[..., str] | None = None,
):
    """Explore ``draw`` over parameters: live sliders with a kernel, a precomputed player in the static book.

    Parameters
    ----------
    draw : callable
        ``draw(**values) -> Figure``.
    grid : dict
        Parameter -> values for the precomputed player (and the live slider's default range).
        In :func:`quick` mode the player holds only each slider's two ends (:func:`quick_grid`).
    alt : str
        Alt text template for the images, e.g. ``"step response for Kp = {Kp}"``.
    live_ranges : dict, optional
        Parameter -> ``(min, max, step)`` for the live sliders (default: the grid's range).
    report : callable, optional
        ``report(**values) -> str`` printed under the live figure (e.g. metrics).
    fmt, dpi : optional
        As in :func:`precomputed_player`.

    Returns
    -------
    The ipywidgets ``interactive`` object (live) or an ``IPython.display.HTML`` (static build).

    Examples
    --------
    >>> def draw(k):
    ...     fig, ax = plt.subplots(figsize=(2, 1))
    ...     ax.plot([0, 1], [0, k])
    ...     return fig
    >>> import contextlib, io
    >>> with contextlib.redirect_stdout(io.StringIO()):  # the live widget displays its first figure
    ...     ui = explore(draw, {"k": [1.0, 2.0]}, alt="slope {k}")
    >>> type(ui).__name__ in ("interactive", "HTML")
    True
    """
    from IPython.display import HTML, display

    if static_build():

        def draw_with_report(**kw):
            fig = draw(**kw)
            if report is not None:
                fig = fig if fig is not None else plt.gcf()
                fig.text(0.01, 0.005, report(**kw), fontsize=8, family="monospace", va="bottom")
            return fig

        return HTML(precomputed_player(draw_with_report, quick_grid(grid), alt=alt, fmt=fmt, dpi=dpi))

    import ipywidgets as w

    sliders = {}
    for name, vals in grid.items():
        lo, hi, step = (live_ranges or {}).get(name, (float(np.min(vals)), float(np.max(vals)), None))
        step = step or (hi - lo) / 100
        sliders[name] = w.FloatSlider(
            value=float(vals[0]),
            min=lo,
            max=hi,
            step=step,
            description=name,
            continuous_update=False,
            readout_format=".4g",
            style={"description_width": "initial"},
            layout=w.Layout(width="70%"),
        )

    def show(**kw):
        fig = draw(**kw)
        fig = fig if fig is not None else plt.gcf()
        display(fig)
        plt.close(fig)
        if report is not None:
            print(report(**kw))

    return w.interactive(show, **sliders)
