"""Block diagrams of the control loops (Chapters 2-4), in the book's style: blocks, arrows, summing junctions.

Each function draws one element on a matplotlib Axes in data units and returns the artist, so a
chapter composes its loop figure from a few calls. The blocks' fills are in :data:`twolink.plotting.COLORS`:
computation (``"block"``), sample and hold (``"hold"``), the arm (``"arm_fill"``).
"""

from __future__ import annotations

import matplotlib.pyplot as plt

from .plotting import COLORS

__all__ = ["box", "arrow", "junction"]


def box(ax, x: float, y: float, text: str, w: float = 1.5, h: float = 0.6, color: str = COLORS["block"]):
    """A labelled block of a loop diagram, centred at ``(x, y)`` in data units.

    Parameters
    ----------
    ax : matplotlib Axes
    x, y : float
        Centre of the block.
    text : str
        Its label (matplotlib mathtext allowed).
    w, h : float
        Width and height.
    color : str
        Fill colour, e.g. ``COLORS["hold"]`` (:data:`twolink.plotting.COLORS`).

    Returns
    -------
    matplotlib.patches.Rectangle

    Examples
    --------
    >>> fig, ax = plt.subplots()
    >>> box(ax, 1.0, 0.0, "arm").get_width()
    1.5
    >>> plt.close(fig)
    """
    patch = ax.add_patch(plt.Rectangle((x - w / 2, y - h / 2), w, h, fc=color, ec=COLORS["arm"], lw=1.0))
    ax.text(x, y, text, ha="center", va="center", fontsize=8.5)
    return patch


def arrow(ax, p, q, text: str = ""):
    """An arrow from ``p`` to ``q`` of a loop diagram, labelled ``text`` at its middle, 0.12 above.

    Parameters
    ----------
    ax : matplotlib Axes
    p, q : pair of float
        Tail and head of the arrow.
    text : str
        Signal name written above the arrow ("" for none).

    Returns
    -------
    matplotlib.text.Annotation

    Examples
    --------
    >>> fig, ax = plt.subplots()
    >>> arrow(ax, (0.0, 0.0), (1.0, 0.0), "$e$").xy
    (1.0, 0.0)
    >>> plt.close(fig)
    """
    arrow = ax.annotate("", xy=q, xytext=p, arrowprops=dict(arrowstyle="->", lw=1.0, color=COLORS["arm"]))
    if text:
        ax.text((p[0] + q[0]) / 2, (p[1] + q[1]) / 2 + 0.12, text, ha="center", fontsize=8)
    return arrow


def junction(ax, x: float, y: float, signs: str = "+\u2212"):
    """A summing junction (a small circle of radius 0.18 holding its signs) of a loop diagram.

    Parameters
    ----------
    ax : matplotlib Axes
    x, y : float
        Centre.
    signs : str
        The signs written inside, e.g. ``"+−"`` for reference minus measurement.

    Returns
    -------
    matplotlib.patches.Circle

    Examples
    --------
    >>> fig, ax = plt.subplots()
    >>> junction(ax, 0.0, 0.0).get_radius()
    0.18
    >>> plt.close(fig)
    """
    patch = ax.add_patch(plt.Circle((x, y), 0.18, fc="white", ec=COLORS["arm"]))
    ax.text(x, y, signs, ha="center", va="center", fontsize=7 if len(signs) > 1 else 8)
    return patch
