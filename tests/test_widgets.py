"""The live sliders of :func:`twolink.widgets.explore`: one figure per slider, redrawn by blitting while dragged.

Each move must give the picture a full render of the same values gives (the blitted image is
compared pixel by pixel with a new figure drawn from scratch), print the line of the run it
shows, and run the chapter's ``update`` once. The static build must still give the precomputed
player.
"""

from __future__ import annotations

import base64
import html
import io
import re

import ipywidgets as w
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

from twolink import widgets


class Shown:
    """The explorer's output: the image (PNG bytes), its alt text and the printed line, parsed from its HTML."""

    def __init__(self, out: w.HTML):
        self.out = out

    @property
    def value(self) -> bytes:
        return base64.b64decode(re.search(r'src="data:image/png;base64,([^"]+)"', self.out.value).group(1))

    @property
    def alt(self) -> str:
        return html.unescape(re.search(r'alt="([^"]*)"', self.out.value).group(1))


def parts(ui):
    sliders = {c.description: c for c in ui.children if isinstance(c, w.FloatSlider)}
    (out,) = [c for c in ui.children if isinstance(c, w.HTML)]
    return sliders, Shown(out), out


def pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def assert_same_picture(png: bytes, expected: np.ndarray, what: str = "") -> None:
    """The same picture, up to rounding: the layer over the curves is alpha-composited (a level of 255 here and
    there), which can move a few pixels to a neighbouring colour of the 128-colour palette."""
    got = pixels(png)
    assert got.shape == expected.shape, what
    off = np.abs(got - expected).max(axis=2)
    assert np.count_nonzero(off > 2) <= 0.001 * off.size and off.max() <= 40, f"{what}: {np.count_nonzero(off > 2)} pixels differ"


def full_render(view, values: dict, dpi: int = 80) -> np.ndarray:
    """The same values drawn on a new figure, without blitting (as the static player draws a frame)."""
    fig, update = view()
    widgets._still(fig, update, values)
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    rgb = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")
    plt.close(fig)
    from twolink._player import palette_png

    return pixels(palette_png(rgb, fast=True))


def make_view(calls: list | None = None, *, rescale: bool = False, add: bool = False, figs: list | None = None):
    """A small view: a sine of amplitude ``a`` (animated), a title, optionally a marker added per move."""
    t = np.linspace(0.0, 1.0, 200)

    def view():
        fig, ax = plt.subplots(figsize=(3, 2), layout="none")
        if figs is not None:
            figs.append(fig)
        fig.subplots_adjust(left=0.2, right=0.95, bottom=0.2, top=0.85)
        ax.plot(t, 0.5 + 0 * t, color="0.5")  # still, under the sine
        (line,) = ax.plot(t, 0 * t, animated=True)
        ax.text(0.5, 1.0, "over the sine", zorder=4, bbox={"facecolor": "w"})  # still, over it
        ax.set(xlim=(0, 1), ylim=(-2, 2))
        ax.title.set_animated(True)

        def update(a):
            if calls is not None:
                calls.append(a)
            line.set_ydata(a * np.sin(2 * np.pi * t))
            ax.set_title(f"a = {a:g}")
            if rescale:
                ax.set_ylim(-max(2.0, 2 * a), max(2.0, 2 * a))
            if add:
                ax.plot([0.5], [a], "k*")
            return f"amplitude {a:g}"

        return fig, update

    return view


@pytest.fixture(autouse=True)
def live(monkeypatch):
    monkeypatch.delenv("TWOLINK_STATIC_BUILD", raising=False)


def test_sliders_update_while_dragged_and_each_move_matches_a_full_render():
    view = make_view()
    ui = widgets.explore(view, {"a": [0.5, 1.0, 1.5]}, alt="sine of amplitude {a}", live_ranges={"a": (0.0, 1.9, 0.1)})
    sliders, image, line = parts(ui)
    assert sliders["a"].continuous_update
    assert "amplitude 0.5" in line.value
    assert_same_picture(image.value, full_render(view, {"a": 0.5}))
    seen = {image.value}
    for a in (0.6, 1.3, 0.2):
        sliders["a"].value = a
        assert f"amplitude {a:g}" in line.value
        assert_same_picture(image.value, full_render(view, {"a": a}), f"a = {a}")
        seen.add(image.value)
    assert len(seen) == 4, "every move gives a new image"
    assert image.alt == "sine of amplitude 0.2"


def test_update_runs_once_per_move_and_its_line_is_printed():
    calls: list = []
    ui = widgets.explore(make_view(calls), {"a": [0.5, 1.0]}, alt="{a}")
    sliders, _, line = parts(ui)
    sliders["a"].value = 0.75
    assert calls == [0.5, 0.75]
    assert line.value.endswith("amplitude 0.75</pre>") and line.value.count("<img") == 1


def test_new_axes_limits_redraw_the_whole_figure():
    view = make_view(rescale=True)
    ui = widgets.explore(view, {"a": [0.5, 3.0]}, alt="{a}")
    sliders, image, _ = parts(ui)
    for a in (3.0, 1.0):  # new ticks, then the old ones again
        sliders["a"].value = a
        assert_same_picture(image.value, full_render(view, {"a": a}), f"a = {a}")


def test_artists_an_update_adds_are_removed_before_the_next():
    figs: list = []
    view = make_view(add=True, figs=figs)
    ui = widgets.explore(view, {"a": [0.5, 1.5]}, alt="{a}")
    sliders, image, _ = parts(ui)
    for a in (0.7, 1.1, 1.4):
        sliders["a"].value = a
    assert len(figs[0].axes[0].lines) == 3, "the still line, the sine and one marker"
    assert_same_picture(image.value, full_render(view, {"a": 1.4}))


def test_an_error_in_update_is_shown_and_the_slider_stays_alive():
    def view():
        fig, ax = plt.subplots(figsize=(2, 1))
        (line,) = ax.plot([0, 1], [0, 0], animated=True)

        def update(k):
            if k < 0:
                raise ValueError("k must be >= 0")
            line.set_ydata([0, k])
            return f"k = {k:g}"

        return fig, update

    ui = widgets.explore(view, {"k": [1.0, 2.0]}, alt="{k}", live_ranges={"k": (-1.0, 2.0, 0.5)})
    sliders, image, line = parts(ui)
    before = image.value
    sliders["k"].value = -0.5
    assert "ValueError: k must be &gt;= 0" in line.value and image.value == before
    sliders["k"].value = 1.5
    assert "k = 1.5" in line.value and image.value != before


def test_static_build_gives_the_precomputed_player(monkeypatch):
    monkeypatch.setenv("TWOLINK_STATIC_BUILD", "1")
    monkeypatch.delenv("TWOLINK_QUICK", raising=False)
    calls: list = []
    out = widgets.explore(make_view(calls), {"a": [0.5, 1.0, 1.5]}, alt="sine of amplitude {a}")
    assert type(out).__name__ == "HTML"
    assert 'type="range"' in out.data and "Computed when the book was built" in out.data
    assert calls == [0.5, 1.0, 1.5], "one new figure per frame"
