"""One consistent figure style for the whole book.

Every helper labels its axes with units and returns the matplotlib objects so a chapter can
add to them. Animations render to self-contained HTML (:func:`animate`, frames drawn by
blitting in ``twolink._player``) that needs no CDN. :data:`COLORS` holds every colour, the
block diagrams' fills (:mod:`twolink.diagrams`) included.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np

from ._circles import dead_zone_radius
from ._player import animation_player, render_frames
from .errors import BestEffortWarning, ShapeError
from .kinematics import joint_positions, workspace_arcs, workspace_boundary
from .params import RobotParams

__all__ = [
    "COLORS",
    "plot_joints",
    "plot_task",
    "draw_arm",
    "plot_snapshots",
    "animate",
    "plot_frames",
    "plot_energy",
    "draw_workspace",
    "plot_separation",
]

#: Colours: joint 1 / x, joint 2 / y, reference, arm, obstacle, ...; and the fills of the block diagrams' blocks:
#: computation (``"block"``), sample and hold (``"hold"``), the arm (``"arm_fill"``).
COLORS = {
    "j1": "#1f5fa8",
    "j2": "#d1495b",
    "ref": "#555555",
    "arm": "#2e3440",
    "elbow": "#edae49",
    "obstacle": "#8c564b",
    "limit": "#999999",
    "workspace": "#e8eef6",
    "path": "#00798c",
    "block": "#e8eef6",
    "hold": "#fdf1d8",
    "arm_fill": "#dcefe3",
}

_STYLE = {
    "figure.figsize": (7.0, 3.2),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "lines.linewidth": 1.6,
    "figure.constrained_layout.use": True,
}


plt.rcParams.update(_STYLE)  # the book's style, applied on import of this module


#: The joints' colours, joint 1 then joint 2.
_JOINTS = (COLORS["j1"], COLORS["j2"])
#: What :func:`plot_joints` draws: symbol and y label of each ``which``.
_JOINT_PLOTS = {"q": ("q", "joint angle (deg)"), "qd": (r"\dot q", "joint velocity (deg/s)"), "tau": (r"\tau", "torque (N m)")}


def _time_axes(ax, ylabel: str, *, title: str | None = None, legend: bool = True, ncol: int = 1):
    """Label a plot against time (s): the y label with its unit, a legend (``fontsize`` 8) and the title if any."""
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if legend:
        ax.legend(ncol=ncol, fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def plot_joints(res, *, which: str = "q", ax=None, limits: bool = False, prediction=None, title: str | None = None):
    """Joint angles (``which="q"``, deg), velocities (``"qd"``, deg/s) or torques (``"tau"``, N m) against time.

    The run's references are drawn dashed, if it has them; the torques are the applied (held)
    values, drawn as steps.

    Parameters
    ----------
    res : twolink.sim.SimResult
    which : {"q", "qd", "tau"}
    ax : matplotlib Axes, optional
    limits : bool
        Draw the plant's joint limits (dotted; with ``which="q"``).
    prediction : array_like, shape (len(res.t), 2), optional
        Joint angles (rad) predicted at the run's times under constant torque, drawn dashed over
        the run's (with ``which="q"``; Chapter 1, Task 1c).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> from twolink.sim import simulate
    >>> res = simulate((0.0, 0.0), 0.1)
    >>> plot_joints(res).get_ylabel(), plot_joints(res, which="tau").get_ylabel()
    ('joint angle (deg)', 'torque (N m)')
    >>> len(plot_joints(res, prediction=res.q).lines)
    4
    >>> plot_joints(res, which="q1")
    Traceback (most recent call last):
    ...
    ValueError: which must be "q", "qd" or "tau", got 'q1'
    """
    if which not in _JOINT_PLOTS:
        raise ValueError(f'which must be "q", "qd" or "tau", got {which!r}')
    ax = ax or plt.subplots()[1]
    sym, ylabel = _JOINT_PLOTS[which]
    data, ref = getattr(res, which), None if which == "tau" else getattr(res, f"{which}_ref")
    for j, c in enumerate(_JOINTS):
        if which == "tau":
            ax.step(res.t, data[:, j], where="post", color=c, label=f"${sym}_{j + 1}$")
        else:
            ax.plot(res.t, np.degrees(data[:, j]), color=c, label=f"${sym}_{j + 1}$")
        if ref is not None:
            ax.plot(res.t, np.degrees(ref[:, j]), color=c, ls="--", lw=1.0, alpha=0.8, label=f"${sym}_{{{j + 1},ref}}$")
    if limits and which == "q":
        for j, c in enumerate(_JOINTS):
            for v in np.degrees(res.params.limits[j]):
                ax.axhline(v, color=c, ls=":", lw=0.9)
    if prediction is not None:
        for j, c in enumerate(_JOINTS):
            ax.plot(res.t, np.degrees(prediction)[:, j], color=c, ls="--", lw=1.0, label=f"$q_{j + 1}$, constant torque")
    ncol = 1 if which == "tau" else 4 if ref is not None and prediction is None else 2
    return _time_axes(ax, ylabel, title=title, ncol=ncol)


def plot_task(res, *, ref=None, axes=None, title: str | None = None):
    """End-effector ``x`` and ``y`` (m) against time, with a task-space reference if given.

    Parameters
    ----------
    res : twolink.sim.SimResult
    ref : pair of arrays, optional
        ``(x_ref, y_ref)`` sampled like ``res.t``.
    axes : pair of Axes, optional
    title : str, optional
        Figure title.

    Returns
    -------
    tuple of two Axes

    Examples
    --------
    >>> from twolink.sim import simulate
    >>> axes = plot_task(simulate((0.0, 0.0), 0.1))
    >>> [a.get_ylabel() for a in axes]
    ['x (m)', 'y (m)']
    """
    axes = plt.subplots(1, 2, figsize=(8, 3))[1] if axes is None else axes
    for ax, val, r, name, c in zip(axes, (res.x, res.y), (None, None) if ref is None else ref, "xy", _JOINTS):
        ax.plot(res.t, val, color=c, label=f"${name}$")
        if r is not None:
            ax.plot(res.t, r, color=COLORS["ref"], ls="--", lw=1.0, label=f"${name}_{{ref}}$")
        _time_axes(ax, f"{name} (m)")
    if title:
        axes[0].figure.suptitle(title)
    return axes


def draw_arm(ax, q, p: RobotParams | None = None, *, alpha: float = 1.0, color: str | None = None, lw: float = 2.5):
    """Draw the arm at joint angles ``q`` on ``ax``; returns the line artist.

    Parameters
    ----------
    ax : matplotlib Axes
    q : pair of float
        Joint angles (rad).
    p : RobotParams, optional
    alpha, color, lw : optional
        Line opacity, colour and width.

    Examples
    --------
    >>> fig, ax = plt.subplots()
    >>> line = draw_arm(ax, [0.0, 0.0])
    >>> line.get_xdata().tolist()
    [0.0, 1.0, 1.6]
    """
    pts = joint_positions(q, p)
    color = color or COLORS["arm"]
    (line,) = ax.plot(pts[:, 0], pts[:, 1], "-o", color=color, lw=lw, ms=3.5, alpha=alpha, mfc=COLORS["elbow"], mec=color)
    return line


def draw_workspace(ax, p: RobotParams | None = None, *, families: bool = False, label: str | None = "reachable workspace"):
    """Draw the workspace reachable under the joint limits (filled, exact boundary) on ``ax``.

    The dead zone's circle, which the end-effector cannot enter, is drawn dashed: its radius is the end-effector's
    distance at the most folded elbow the limits allow (``sqrt(L1^2 + L2^2)`` for ``|q2| <= 90 deg``).

    Every XY figure of the book passes it as ``background=`` to :func:`plot_snapshots` and
    :func:`animate` (``functools.partial(draw_workspace, p=...)`` for other parameters).

    Parameters
    ----------
    ax : matplotlib Axes
    p : RobotParams, optional
    families : bool
        Also draw the four families of candidate boundary curves (joint 1 or joint 2 at a
        limit) and the outer circle, thin and dotted, to show where the boundary comes from.
    label : str or None
        Legend label of the filled region.

    Returns
    -------
    matplotlib.patches.Polygon
        The filled region.

    Examples
    --------
    >>> fig, ax = plt.subplots()
    >>> patch = draw_workspace(ax)
    >>> patch.get_xy().shape[1]
    2
    >>> plt.close(fig)
    """
    from matplotlib.patches import Polygon

    p = RobotParams() if p is None else p
    try:
        xy = workspace_boundary(p)
    except ShapeError as err:  # a shape the exact boundary does not cover: the loop the joint-limit box's edges map to
        arcs = workspace_arcs(p, n=181)
        xy = np.concatenate([arcs["q1=lo"], arcs["q2=hi"], arcs["q1=hi"][::-1], arcs["q2=lo"][::-1]])
        warnings.warn(
            f"{err}; the workspace is drawn as the image of the joint-limit box's edge instead, which contains its boundary",
            BestEffortWarning,
            stacklevel=2,
        )
    patch = Polygon(xy, closed=True, facecolor=COLORS["workspace"], edgecolor="#7a9cc6", lw=1.0, label=label, zorder=0)
    # not add_patch: it finds a patch's data limits segment by segment, 0.1 s for these ~1500 vertices (a live
    # slider that draws the workspace per move could not keep up); a polygon's limits are those of its vertices
    ax.add_artist(patch)
    ax.update_datalim(xy)
    if families:
        for name, pts in workspace_arcs(p).items():  # "q1=lo" ... "q2=hi" in their joint's colour, "q2=0" in grey
            color = COLORS["ref"] if name == "q2=0" else _JOINTS[int(name[1]) - 1]
            ax.plot(pts[:, 0], pts[:, 1], ls=":", lw=1.0, color=color, zorder=1)
    r = dead_zone_radius(p)  # the dead zone: the end-effector's distance at the most folded elbow
    a = np.linspace(0, 2 * np.pi, 200)
    ax.plot(r * np.cos(a), r * np.sin(a), ls="--", lw=0.7, color=COLORS["limit"], zorder=1)
    return patch


def _plane(ax, xlim: tuple, ylim: tuple):
    """The plane of the arm in frame {0}: equal scales, the limits (m) and the axes' labels."""
    ax.set_aspect("equal")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xlabel("$x_0$ (m)")
    ax.set_ylabel("$y_0$ (m)")


def _xy_axes(ax, p: RobotParams, background, q):
    """The plane of a run (the base marked); the left edge moves out far enough for every pose of ``q``."""
    if background is not None:
        background(ax)
    reach = p.L1 + p.L2
    ax.plot(0, 0, "ks", ms=6)
    left = min(-0.4, float(np.min(joint_positions(q, p)[..., 0])) - 0.1)
    _plane(ax, (left, reach + 0.1), (-reach - 0.1, reach + 0.1))


def plot_snapshots(
    res, *, every: float = 0.5, ax=None, ref_path: Sequence | None = None, background=None, title: str | None = None
):
    """The arm drawn every ``every`` seconds over the plane (the report's "XY plot every 0.5 s").

    Parameters
    ----------
    res : SimResult
    every : float
        Time between snapshots (s); later snapshots are drawn darker.
    ref_path : (x, y) arrays, optional
        A reference path to draw (dashed).
    background : callable, optional
        ``background(ax)`` draws e.g. the reachable workspace first.
    ax : matplotlib Axes, optional
    title : str, optional

    Examples
    --------
    >>> from twolink.sim import simulate
    >>> ax = plot_snapshots(simulate((0.0, 0.0), 1.0))
    >>> len(ax.lines) > 3
    True
    """
    ax = ax or plt.subplots(figsize=(5, 5))[1]
    _xy_axes(ax, res.params, background, q=res.q)
    idx = res.indices_every(every)
    for n, i in enumerate(idx):
        draw_arm(ax, res.q[i], res.params, alpha=0.25 + 0.75 * n / max(1, len(idx) - 1))
    if ref_path is not None:
        ax.plot(ref_path[0], ref_path[1], ls="--", color=COLORS["ref"], lw=1.0, label="reference path")
    ax.plot(res.x, res.y, color=COLORS["path"], lw=1.2, label="end-effector path")
    ax.legend(fontsize=8, loc="lower left")
    if title:
        ax.set_title(title)
    return ax


def animate(
    res,
    *,
    fps: int = 20,
    background=None,
    ref_path=None,
    title: str | None = None,
    figsize=(4.2, 4.2),
    alt: str = "animation of the arm's motion",
) -> str:
    """Animate a run as self-contained HTML (play, pause, a time slider), with no request to any other host.

    The arm and the end-effector trace, ``fps`` frames per simulated second. The frames are rendered
    by blitting (only the arm, the trace and the time label are drawn per frame; ``twolink._player``)
    and the figure is closed.

    Parameters
    ----------
    res : SimResult
    fps : int
        Frames per second of simulated time (also the playback rate).
    background, ref_path : as in :func:`plot_snapshots`
    title : str, optional
    figsize : pair of float
        Size of the frames (inches, at 72 dots per inch).
    alt : str
        Alt text of the frame image (describe what the motion shows).

    Returns
    -------
    str
        The player's HTML: display it with ``IPython.display.HTML``.

    Examples
    --------
    >>> from twolink.sim import simulate
    >>> html = animate(simulate((0.0, 0.0), 0.2), fps=10, alt="the arm at rest")
    >>> "http" in html, 'alt="the arm at rest"' in html, html.count("iVBOR") - 1  # 3 frames; the first is also the image's
    (False, True, 3)
    >>> html.count("t = 0.20 s")  # the last frame's label
    1
    """
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps!r}")
    fig, ax = plt.subplots(figsize=figsize, dpi=72)
    _xy_axes(ax, res.params, background, q=res.q)
    if ref_path is not None:
        ax.plot(ref_path[0], ref_path[1], ls="--", color=COLORS["ref"], lw=1.0)
    shown = np.unique(np.searchsorted(res.t, np.arange(0.0, res.t[-1] + 1e-9, 1.0 / fps)).clip(0, res.t.size - 1))
    arm = draw_arm(ax, res.q[0], res.params)
    (trace,) = ax.plot([], [], color=COLORS["path"], lw=1.0)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)
    if title:
        ax.set_title(title, fontsize=10)

    def update(i):
        pts = joint_positions(res.q[i], res.params)
        arm.set_data(pts[:, 0], pts[:, 1])
        trace.set_data(res.x[: i + 1], res.y[: i + 1])
        label.set_text(f"t = {res.t[i]:.2f} s")

    frames = render_frames(fig, (arm, trace, label), update, shown)
    plt.close(fig)
    return animation_player(frames, fps=float(fps), alt=alt, labels=[f"t = {t:.2f} s" for t in res.t[shown]])


def plot_frames(q, p: RobotParams | None = None, *, ax=None):
    """The arm at ``q`` with its DH frames {0}, {1}, {2}, the centres of mass and the joint angles.

    Parameters
    ----------
    q : pair of float
        Joint angles (rad).
    p : RobotParams, optional
    ax : matplotlib Axes, optional

    Examples
    --------
    >>> ax = plot_frames(np.radians([30.0, 45.0]))
    >>> ax.get_xlabel()
    '$x_0$ (m)'
    """
    p = p or RobotParams()
    ax = ax or plt.subplots(figsize=(5, 4))[1]
    q = np.asarray(q, dtype=float)
    pts = joint_positions(q, p)
    draw_arm(ax, q, p, lw=6, alpha=0.35)
    angles = (0.0, q[0], q[0] + q[1])
    for i, (origin, ang) in enumerate(zip((pts[0], pts[0], pts[1]), angles)):  # frames {0}, {1}, {2}
        for d, lab, color in ((0.0, "x", COLORS["j1"]), (np.pi / 2, "y", COLORS["j2"])):
            v = 0.42 * np.array([np.cos(ang + d), np.sin(ang + d)])
            ax.annotate("", origin + v, origin, arrowprops=dict(arrowstyle="->", lw=1.4, color=color), zorder=5)
            ax.text(*(origin + 1.15 * v), f"${lab}_{i}$", fontsize=9, ha="center", va="center")
    for j, (rc, base, ang) in enumerate(((p.rc1, pts[0], angles[1]), (p.rc2, pts[1], angles[2]))):
        c = base + rc * np.array([np.cos(ang), np.sin(ang)])
        ax.plot(*c, marker="o", ms=8, mfc="white", mec="k", zorder=6)
        nrm = np.array([np.sin(ang), -np.cos(ang)])
        ax.text(*(c + 0.1 * nrm), f"COM$_{j + 1}$", fontsize=8, ha="center", va="center")
    for base, a0, dq, name in ((pts[0], 0.0, q[0], "q_1"), (pts[1], q[0], q[1], "q_2")):
        th = np.linspace(a0, a0 + dq, 30)
        ax.plot(base[0] + 0.14 * np.cos(th), base[1] + 0.14 * np.sin(th), color="k", lw=0.8)
        mid = a0 + dq / 2
        ax.text(base[0] + 0.2 * np.cos(mid) + 0.03, base[1] + 0.2 * np.sin(mid) - 0.02, f"${name}$", fontsize=9)
    ax.annotate("", (pts[0][0] - 0.25, -0.05), (pts[0][0] - 0.25, 0.3), arrowprops=dict(arrowstyle="->", color="k"))
    ax.text(pts[0][0] - 0.23, 0.1, "$g$", fontsize=9)
    _plane(ax, (-0.45, p.L1 + p.L2 + 0.1), (-0.2, p.L1 + p.L2))
    return ax


def plot_energy(res, *, ax=None):
    """Kinetic, potential and total energy (J) of a run, and the total plus the friction work.

    Without friction the total is flat; with friction, total + dissipated work is flat.

    Parameters
    ----------
    res : twolink.sim.SimResult
    ax : matplotlib Axes, optional

    Examples
    --------
    >>> from twolink.sim import simulate
    >>> len(plot_energy(simulate((0.0, 0.0), 0.2)).lines)
    4
    """
    from .dynamics import energy

    ax = ax or plt.subplots()[1]
    T, V = energy(res.q, res.qd, res.params)
    E = T + V
    power = res.params.friction * np.sum(res.qd**2, axis=1)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(res.t))])
    ax.plot(res.t, T, color=COLORS["j1"], label="kinetic $T$")
    ax.plot(res.t, V, color=COLORS["j2"], label="potential $V$")
    ax.plot(res.t, E, color="k", label="total $T+V$")
    ax.plot(res.t, E + work, color=COLORS["path"], ls="--", label="total + friction work")
    return _time_axes(ax, "energy (J)", ncol=2)


def plot_separation(a, b, *, ax=None, label: str | None = None, color: str | None = None):
    """Separation :math:`\\max_j |q_j^a - q_j^b|` (rad, log scale) of two runs against time.

    Parameters
    ----------
    a, b : twolink.sim.SimResult
        Two runs on the same time grid.
    ax : matplotlib Axes, optional
    label : str, optional
        Legend entry of the curve (a legend is drawn when given).
    color : str, optional
        Line colour (default: joint 1's).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> from twolink.sim import simulate
    >>> ax = plot_separation(simulate((0.0, 0.0), 0.1), simulate((1e-9, 0.0), 0.1))
    >>> ax.get_yscale()
    'log'
    """
    ax = ax or plt.subplots()[1]
    ax.semilogy(a.t, np.abs(a.q - b.q).max(axis=1) + 1e-16, color=color or COLORS["j1"], label=label)
    return _time_axes(ax, r"separation $\max_j |\Delta q_j|$ (rad)", legend=bool(label))
