"""Sliders that work everywhere: live in JupyterLab, precomputed in the static book.

:func:`explore` is the one entry point the chapters use. With a kernel it shows ipywidgets
sliders that update one figure while they are dragged: only the artists that change are drawn
again (blitting on matplotlib's Agg canvas) and sent as a small PNG (in an ``ipywidgets.HTML``),
so a move costs its simulation plus a few milliseconds instead of a new figure's layout and
full render. When the book is built (``tools/build_book.py`` sets ``TWOLINK_STATIC_BUILD=1``)
there is no kernel behind the page, so it instead renders the figure once per slider value
into a self-contained player (``twolink._player.slider_player``): an HTML range input that swaps
pre-rendered images, with a note saying so. No reader meets a dead slider.

Why not ipympl (matplotlib's widget backend): it draws the whole figure again on every change,
which is what a move costs most (``benchmarks/bench_sliders.py`` measures both); it needs its own
front-end extension in every Jupyter the reader uses (Colab asks for a custom widget manager);
and it would be one more pinned dependency. The core ipywidgets used here work wherever
ipywidgets do, offline, and change nothing for nbval or the static build.
"""

from __future__ import annotations

import base64
import os
from collections.abc import Callable, Sequence

import matplotlib.pyplot as plt
import numpy as np

from ._player import canvas_image, palette_png, slider_player

__all__ = ["quick", "explore"]


def _flag(name: str) -> bool:
    """True when the environment variable ``name`` is set to anything but "" or "0"."""
    return os.environ.get(name, "") not in ("", "0")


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
    return _flag("TWOLINK_QUICK")


def _quick_grid(grid: dict[str, Sequence[float]]) -> dict[str, list[float]]:
    """The slider grid :func:`explore` precomputes: in :func:`quick` mode only each slider's two ends.

    Parameters
    ----------
    grid : dict
        Parameter name -> the values its slider steps through.

    Examples
    --------
    >>> g = {"k": [1.0, 2.0, 3.0], "c": [0.5]}
    >>> _quick_grid(g) == ({"k": [1.0, 3.0], "c": [0.5]} if quick() else {"k": [1.0, 2.0, 3.0], "c": [0.5]})
    True
    """
    return {k: [v[0], v[-1]] if quick() and len(v) > 1 else list(v) for k, v in grid.items()}


def _layer(fig) -> set:
    """The artists directly in ``fig`` and in its axes (what an ``update`` may add to)."""
    return {*fig.get_children(), *(c for ax in fig.axes for c in ax.get_children())}


def _over(fig, animated: set) -> list:
    """What to draw over the background, in the order a full draw would: the animated artists of each axes
    (then of the figure) and the still ones above them (a legend, the spines), sorted by zorder as matplotlib does."""
    out = []
    for parent in (*fig.axes, fig):
        children = [c for c in parent.get_children() if c is not parent.patch and c not in fig.axes]
        moving = [c for c in children if c in animated]
        if moving:
            z = min(c.get_zorder() for c in moving)
            out += sorted(
                (c for c in children if c in animated or (c.get_visible() and c.get_zorder() > z)), key=lambda c: c.get_zorder()
            )
    return out


def _still(fig, update: Callable[..., object], values: dict) -> object:
    """``update(**values)`` on ``fig`` for a full (non-blitted) render: every artist drawn normally."""
    text = update(**values)
    for a in fig.findobj(lambda a: a.get_animated()):
        a.set_animated(False)
    return text


class _Live:
    """One figure kept for a live slider, re-rendered by blitting: only its animated artists are drawn per move.

    The first render draws the whole figure once (layout included) without the animated artists and keeps
    that as the background. Still artists that lie above animated ones (a legend over the curves) are drawn
    once on a transparent layer instead. Each move restores the background, draws the animated artists,
    lays the transparent layer over them and encodes the canvas as a palette PNG. Artists that ``update``
    adds are animated and removed before its next call. After the first render the layout is frozen and
    the axes do not autoscale; limits that ``update`` sets are honoured by drawing the whole figure again.
    """

    def __init__(self, view: Callable[[], tuple], dpi: int):
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        self.fig, self.update = view()
        plt.close(self.fig)  # kept out of pyplot: the inline backend must not show it at the end of the cell
        self.fig.set_dpi(dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.added: list = []  # what the last update added
        self.moving: list = []  # animated artists of the figure (made by view)
        self.still: list = []  # still artists above animated ones: the transparent layer
        self.background = self.layer = self.limits = None

    def render(self, values: dict) -> tuple[bytes, object]:
        """Update the figure for ``values``; return its PNG and ``update``'s return value (the report line)."""
        fig, canvas = self.fig, self.canvas
        for a in self.added:
            a.remove()
        before = _layer(fig)
        text = self.update(**values)
        self.added = list(_layer(fig) - before)
        for a in self.added:
            a.set_animated(True)
        if self.background is None:
            self.moving = [a for a in fig.findobj(lambda a: a.get_animated()) if a not in self.added]
        over = _over(fig, {*self.moving, *self.added, *self.still})
        new_still = [a for a in over if not a.get_animated()]
        for a in new_still:
            a.set_animated(True)
        self.still += new_still
        limits = [(ax.get_xlim(), ax.get_ylim()) for ax in fig.axes]
        if self.background is None or limits != self.limits or new_still:  # a new background and layer
            canvas.draw()
            if self.background is None:  # the first render: the layout is frozen after it
                fig.set_layout_engine("none")
                for ax in fig.axes:
                    ax.set_autoscale_on(False)
            self.background, self.limits, self.layer = canvas.copy_from_bbox(fig.bbox), limits, None
            if self.still:
                canvas.get_renderer().clear()  # transparent
                for a in (a for a in over if a in self.still):
                    fig.draw_artist(a)
                layer = canvas_image(canvas)
                box = layer.getbbox()
                self.layer = None if box is None else (layer.crop(box), box[:2])
        canvas.restore_region(self.background)
        for a in over:
            if a not in self.still:
                fig.draw_artist(a)
        image = canvas_image(canvas)
        if self.layer is not None:
            image = image.copy()
            image.alpha_composite(self.layer[0], dest=self.layer[1])
        return palette_png(image.convert("RGB"), fast=True), text


def explore(
    view: Callable[[], tuple],
    grid: dict[str, Sequence[float]],
    *,
    alt: str,
    live_ranges: dict | None = None,
    dpi: int = 80,
):
    """Explore a figure over parameters: live sliders with a kernel, a precomputed player in the static book.

    The live sliders update while they are dragged. Each move re-runs ``update`` on the same
    figure and redraws only what changes (blitting), so a move costs the simulation plus a few
    milliseconds; the printed line under the figure is the one ``update`` returned for that run.

    Parameters
    ----------
    view : callable
        ``view()`` builds the figure once and returns ``(fig, update)``. ``update(**values)`` changes the
        figure for the slider values (``set_data``, ``set_text``, ...) and returns the line printed under it
        (or None). Artists ``update`` changes must be created with ``animated=True``; artists it adds are
        animated and removed before its next call. The layout is frozen after the first render and the axes
        no longer autoscale: set their limits in ``view`` (an ``update`` that sets new limits is honoured,
        at the cost of drawing the whole figure again).
    grid : dict
        Parameter -> values for the precomputed player (and the live slider's default range and start).
        In :func:`quick` mode the player holds only each slider's two ends (``_quick_grid``).
    alt : str
        Alt text template for the images, e.g. ``"step response for Kp = {Kp}"``.
    live_ranges : dict, optional
        Parameter -> ``(min, max, step)`` for the live sliders (default: the grid's range).
    dpi : int
        Resolution of the precomputed frames (the live figure is drawn at ``dpi`` too, at least 80).

    Returns
    -------
    An ipywidgets ``VBox`` (sliders, then an ``HTML`` with the image and the printed line) with a kernel; an ``IPython.display.HTML``
    in the static build, whose frames are each drawn on a new figure from ``view``.

    Examples
    --------
    >>> def view():
    ...     fig, ax = plt.subplots(figsize=(2, 1))
    ...     (line,) = ax.plot([0, 1], [0, 0], animated=True)
    ...     ax.set_ylim(0, 2)
    ...
    ...     def update(k):
    ...         line.set_ydata([0, k])
    ...         return f"slope {k:g}"
    ...
    ...     return fig, update
    >>> ui = explore(view, {"k": [1.0, 2.0]}, alt="slope {k}")
    >>> type(ui).__name__ in ("VBox", "HTML")
    True
    """
    from IPython.display import HTML

    if _flag("TWOLINK_STATIC_BUILD"):  # the static book is being built: no live kernel for the reader

        def frame(**kw):
            fig, update = view()
            text = _still(fig, update, kw)
            if text:
                fig.text(0.01, 0.005, text, fontsize=8, family="monospace", va="bottom")
            return fig

        return HTML(slider_player(frame, _quick_grid(grid), alt=alt, dpi=dpi))

    import html

    import ipywidgets as w

    sliders = {}
    for name, vals in grid.items():
        lo, hi, step = (live_ranges or {}).get(name, (float(np.min(vals)), float(np.max(vals)), None))
        sliders[name] = w.FloatSlider(
            value=float(vals[0]),
            min=lo,
            max=hi,
            step=step or (hi - lo) / 100,
            description=name,
            continuous_update=True,  # the browser sends a move only once the kernel answered the last one
            readout_format=".4g",
            style={"description_width": "initial"},
            layout=w.Layout(width="70%"),
        )
    live = _Live(view, max(dpi, 80))
    # the figure as an <img> in an HTML widget: a real alt text (ipywidgets' Image has none) and the printed
    # line in the same message as the image it belongs to
    out = w.HTML()
    shown = {"img": ""}

    def show(_change=None):
        values = {n: s.value for n, s in sliders.items()}
        try:
            png, text = live.render(values)
        except Exception as exc:  # show it where the reader looks, keep the sliders alive
            out.value = shown["img"] + f'<pre style="color:#b00">{html.escape(f"{type(exc).__name__}: {exc}")}</pre>'
            return
        width, height = live.canvas.get_width_height()
        label = html.escape(alt.format(**{n: f"{v:g}" for n, v in values.items()}), quote=True)
        shown["img"] = (
            f'<img src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}" alt="{label}" '
            f'width="{width}" height="{height}" style="max-width:100%;height:auto;display:block">'
        )
        out.value = shown["img"] + ("" if text is None else f'<pre style="margin:0">{html.escape(str(text))}</pre>')

    for s in sliders.values():
        s.observe(show, names="value")
    show()
    ui = w.VBox([*sliders.values(), out])
    ui.add_class("twolink-explore")
    return ui
