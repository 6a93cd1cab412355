"""Matplotlib plots in the North-East frame: tracks, boat outlines, manoeuvring trials, overlays.

Every track is drawn as a chart: North up (the vertical axis is x North), East right (the
horizontal axis is y East), equal aspect, so a heading psi (from North towards East) appears
as a clockwise rotation from the vertical, exactly as on a map seen from above.

The guidance picture (:class:`cse1.guidance.overlays.Overlays`: obstructed cells, target, waypoints,
paths, target ships, detection and avoidance regions) is drawn by :func:`plot_overlays` and, at
several instants of a run, by :func:`plot_scenario_snapshots`; :func:`plot_time_series` plots
eta, nu and tau of a :class:`cse1.physics.sim.SimResult` against time. Colours and markers come from
:data:`cse1.viz.style.LEGEND` only, so these plots and the 3D renders read alike.

Backend: if no display is available (no ``DISPLAY``/``WAYLAND_DISPLAY`` on Linux) and the user
chose no backend (``MPLBACKEND`` unset and none selected in code), importing this module selects
the non-interactive Agg backend. A backend the user set is never overridden.
"""

from __future__ import annotations

import math
import os
import sys
from typing import TYPE_CHECKING, Callable, Iterable, Literal, Sequence

import matplotlib
import numpy as np
from numpy.typing import ArrayLike

from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.guidance.overlays import Overlays, TargetShip
from cse1.physics.vessel import BEAM, LENGTH
from cse1.viz import style


def _headless() -> bool:
    if not sys.platform.startswith("linux"):
        return False
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _backend_chosen() -> bool:
    if os.environ.get("MPLBACKEND"):
        return True
    try:  # None while matplotlib would still pick one automatically
        return matplotlib.rcParams._get_backend_or_none() is not None
    except AttributeError:  # older matplotlib: be conservative
        return True


if _headless() and not _backend_chosen():
    matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402  (after the backend choice)
from matplotlib.artist import Artist  # noqa: E402
from matplotlib.axes import Axes as _Axes  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch, Patch, Polygon  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from cse1.physics.manoeuvres import TurningCircleResult, ZigZagResult
    from cse1.physics.sim import SimResult

__all__ = [
    "HULL_LENGTH",
    "HULL_BEAM",
    "hull_polygon",
    "plot_boat",
    "plot_track",
    "plot_manoeuvres",
    "legend_handles",
    "plot_overlays",
    "interpolate_poses",
    "plot_scenario_snapshots",
    "plot_time_series",
]

#: Length over all of CSEI [m] (Table 6.2.1a).
HULL_LENGTH = LENGTH  # Table 6.2.1a (cse1.physics.vessel)
#: Beam of CSEI [m] (Table 6.2.1a).
HULL_BEAM = BEAM  # Table 6.2.1a (cse1.physics.vessel)


def hull_polygon(pose: ArrayLike, length: float = HULL_LENGTH, beam: float = HULL_BEAM) -> np.ndarray:
    """Corners of a simple hull outline at a pose, in {n}.

    Parameters
    ----------
    pose : array_like (3,)
        [x_N m, y_E m, psi rad]; the outline is centred on (x_N, y_E) and its bow points along
        psi (from North towards East).
    length, beam : float
        Hull length and beam [m].

    Returns
    -------
    numpy.ndarray, shape (6, 2)
        Corners [x_N, y_E] [m]: bow tip, starboard shoulder, starboard quarter, port quarter,
        port shoulder, back to the bow tip order (closed by the caller). Body y = starboard.
    """
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (3,):
        raise ShapeError(f"pose must have shape (3,), got {pose.shape}")
    if not (length > 0 and beam > 0):
        raise ParameterError(f"length and beam must be positive, got {length!r} m and {beam!r} m")
    half_l, half_b = 0.5 * length, 0.5 * beam
    shoulder = half_l - 0.3 * length
    body = np.array(
        [
            [half_l, 0.0],
            [shoulder, half_b],
            [-half_l, half_b],
            [-half_l, -half_b],
            [shoulder, -half_b],
            [half_l, 0.0],
        ]
    )
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rot = np.array([[c, -s], [s, c]])  # R(psi) of (A.5), {b} -> {n}
    return pose[:2] + body @ rot.T


def _check_eta(eta) -> np.ndarray:
    try:
        eta = np.asarray(eta, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            f"eta must be numbers [x_N m, y_E m, psi rad], got {type(eta).__name__}"
        ) from None
    if eta.ndim != 2 or eta.shape[1] != 3 or eta.shape[0] < 1:
        raise ShapeError(f"eta must have shape (n, 3) [x_N, y_E, psi], got {eta.shape}")
    return eta


def _chart_axes(ax: "Axes") -> None:
    ax.set_xlabel("East y [m]")
    ax.set_ylabel("North x [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def plot_boat(ax: "Axes", pose: ArrayLike, **kw) -> None:
    """Draw the hull outline at ``pose`` = [x_N, y_E, psi] (North up, East right)."""
    poly = hull_polygon(pose)
    style = {"facecolor": "none", "edgecolor": kw.pop("color", "k"), "linewidth": 1.0}
    style.update(kw)
    ax.fill(poly[:, 1], poly[:, 0], **style)


def plot_track(
    ax: "Axes",
    eta: ArrayLike,
    label: str | None = None,
    *,
    t: ArrayLike | None = None,
    outline_times: Sequence[float] | None = None,
    outline_every: int | None = None,
    **kw,
) -> None:
    """Plot a track in the North-East frame, with boat outlines showing the heading.

    Parameters
    ----------
    ax : matplotlib Axes
        Gets the chart layout: horizontal axis "East y [m]", vertical "North x [m]", equal aspect.
    eta : (n, 3) array
        Poses [x_N m, y_E m, psi rad] in {n}.
    label : str, optional
        Legend label of the track line.
    t : (n,) array, optional
        Times of the samples [s]; needed for ``outline_times``.
    outline_times : sequence of float, optional
        Times [s] at which to draw the hull outline (pose interpolated linearly).
    outline_every : int, optional
        Alternatively, draw the outline at every ``outline_every``-th sample.
    **kw
        Passed to ``ax.plot`` for the track line.
    """
    eta = _check_eta(eta)
    (line,) = ax.plot(eta[:, 1], eta[:, 0], label=label, **kw)
    color = line.get_color()
    poses = []
    if outline_times is not None:
        if t is None:
            raise ParameterError("outline_times needs the sample times t")
        t = np.asarray(t, dtype=float)
        if t.shape != (eta.shape[0],):
            raise ShapeError(f"t must have shape ({eta.shape[0]},) like eta, got {t.shape}")
        for tq in outline_times:
            if not (t[0] <= tq <= t[-1]):
                raise ParameterError(f"outline time {tq!r} s is outside the track [{t[0]!r}, {t[-1]!r}] s")
            poses.append([np.interp(tq, t, eta[:, i]) for i in range(3)])
    if outline_every is not None:
        if isinstance(outline_every, bool) or not isinstance(outline_every, (int, np.integer)) or outline_every < 1:
            raise ParameterError(f"outline_every must be a positive integer, got {outline_every!r}")
        poses.extend(eta[:: int(outline_every)])
    for pose in poses:
        plot_boat(ax, np.asarray(pose), color=color)
    _chart_axes(ax)


def _dimension(ax: "Axes", p0: np.ndarray, p1: np.ndarray, text: str, color: str) -> None:
    """A labelled double arrow between two {n} points [x_N, y_E]."""
    ax.annotate(
        "", xy=(p1[1], p1[0]), xytext=(p0[1], p0[0]),
        arrowprops={"arrowstyle": "<->", "color": color, "linewidth": 1.2, "shrinkA": 0, "shrinkB": 0},
    )
    mid = 0.5 * (p0 + p1)
    ax.annotate(text, (mid[1], mid[0]), xytext=(4, 4), textcoords="offset points", color=color, fontsize=8)


def _plot_turning(ax: "Axes", turning: "TurningCircleResult") -> None:
    res, f = turning.sim, turning.figures
    t, eta = res.t, res.eta
    t_ex = turning.t_execute
    s0 = np.interp(t_ex, t, np.arange(t.size))
    pose0 = np.array([np.interp(s0, np.arange(t.size), eta[:, i]) for i in range(3)])
    p0 = pose0[:2]
    c = np.array([math.cos(pose0[2]), math.sin(pose0[2])])  # approach course in {n}
    n = f.direction * np.array([-c[1], c[0]])  # towards the side of the turn
    marks = [t_ex] + [t_ex + dt for dt in (f.time_to_90, f.time_to_180) if math.isfinite(dt)]
    outline = [t[0]] + marks + list(np.arange(t_ex + 10.0, t[-1], 10.0))
    plot_track(ax, eta, "track of CO", t=t, outline_times=outline, color="C0")
    span = max(f.advance, 1.0) * 1.3 if math.isfinite(f.advance) else 1.0
    line = np.array([p0 - 0.3 * span * c, p0 + span * c])
    ax.plot(line[:, 1], line[:, 0], "k--", linewidth=0.8, label="approach course")
    ax.plot(p0[1], p0[0], "ko", markersize=5, label="execute")
    if math.isfinite(f.advance):
        foot90 = p0 + f.advance * c
        p90 = foot90 + f.transfer * n
        _dimension(ax, p0, foot90, f"advance {f.advance:.2f} m", "C3")
        _dimension(ax, foot90, p90, f"transfer {f.transfer:.2f} m", "C2")
        ax.plot(p90[1], p90[0], "s", color="C2", markersize=5, label="heading +90°")
    if math.isfinite(f.tactical_diameter):
        s180 = np.interp(t_ex + f.time_to_180, t, np.arange(t.size))
        p180 = np.array([np.interp(s180, np.arange(t.size), eta[:, i]) for i in range(2)])
        foot180 = p0 + float((p180 - p0) @ c) * c
        _dimension(ax, foot180, p180, f"tactical diameter {f.tactical_diameter:.2f} m", "C1")
        ax.plot(p180[1], p180[0], "D", color="C1", markersize=5, label="heading +180°")
    side = "starboard" if f.direction > 0 else "port"
    ax.set_title(
        f"Turning circle to {side}: yaw moment {turning.turn_command:+.3g} N m, forward thrust "
        f"{turning.speed_command:.3g} N ({f.approach_speed:.2f} m/s)\n"
        f"steady diameter {f.steady_diameter:.2f} m; outlines at execute, 90°, 180°, every 10 s",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="best")


def _plot_zigzag(ax: "Axes", zigzag: "ZigZagResult") -> None:
    res, f = zigzag.sim, zigzag.figures
    t = res.t - zigzag.t_execute
    psi0 = np.interp(0.0, t, res.eta[:, 2])
    dev = np.degrees(res.eta[:, 2] - psi0)
    ps = math.degrees(f.psi_switch)
    ax.plot(t, dev, color="C0", label="heading change ψ − ψ₀ [deg]")
    ax.axhline(ps, color="0.5", linestyle=":", linewidth=0.8)
    ax.axhline(-ps, color="0.5", linestyle=":", linewidth=0.8)
    ax.axhline(0.0, color="0.3", linewidth=0.5)
    ax.set_xlabel("time from execute [s]")
    ax.set_ylabel("heading change [deg]")
    ax.grid(True, alpha=0.3)
    ax2 = ax.twinx()
    ax2.step(t, res.tau[:, 2], where="post", color="C3", linewidth=1.0, label="'rudder' yaw moment N [N m]")
    ax2.set_ylabel("'rudder' yaw moment N [N m]", color="C3")
    lim = 1.6 * abs(zigzag.delta)
    ax2.set_ylim(-lim, lim)
    for k, (tp, ov, sgn) in enumerate(
        ((f.time_first_overshoot, f.first_overshoot_deg, 1), (f.time_second_overshoot, f.second_overshoot_deg, -1))
    ):
        if math.isfinite(tp):
            y = f.direction * sgn * (ps + ov)
            ax.plot(tp, y, "v" if y > 0 else "^", color="C1")
            ax.annotate(
                f"{'1st' if k == 0 else '2nd'} overshoot {ov:.1f}°", (tp, y), xytext=(5, -12 if y > 0 else 6),
                textcoords="offset points", fontsize=8, color="C1",
            )
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="lower left")
    ax.set_title(
        f"Zig-zag {abs(zigzag.delta):.2g} N m / {ps:.0f}° at {zigzag.speed_command:.3g} N: "
        f"period {f.period:.1f} s, initial turning time {f.initial_turning_time:.1f} s",
        fontsize=9,
    )
    ymax = max(np.abs(dev).max() * 1.25, ps * 2)
    ax.set_ylim(-ymax, ymax)


def plot_manoeuvres(turning: "TurningCircleResult", zigzag: "ZigZagResult") -> "Figure":
    """Figure of a turning circle (NE chart with advance, transfer, tactical diameter) and a zig-zag.

    Parameters
    ----------
    turning : TurningCircleResult
    zigzag : ZigZagResult

    Returns
    -------
    matplotlib.figure.Figure
        Left: the turning-circle track, North up, East right. Right top: the zig-zag heading
        change and 'rudder' moment against time; right bottom: the zig-zag track.
    """
    from cse1.physics.manoeuvres import TurningCircleResult, ZigZagResult

    if not isinstance(turning, TurningCircleResult):
        raise ParameterError(f"turning must be a TurningCircleResult, got {type(turning).__name__}")
    if not isinstance(zigzag, ZigZagResult):
        raise ParameterError(f"zigzag must be a ZigZagResult, got {type(zigzag).__name__}")
    fig = plt.figure(figsize=(13, 6.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.25], height_ratios=[1.0, 1.0])
    ax_tc = fig.add_subplot(grid[:, 0])
    ax_zz = fig.add_subplot(grid[0, 1])
    ax_zt = fig.add_subplot(grid[1, 1])
    _plot_turning(ax_tc, turning)
    _plot_zigzag(ax_zz, zigzag)
    res = zigzag.sim
    plot_track(ax_zt, res.eta, "zig-zag track of CO", t=res.t, outline_times=list(np.arange(res.t[0], res.t[-1], 4.0)))
    ax_zt.set_title("Zig-zag track (outlines every 4 s)", fontsize=9)
    ax_zt.legend(fontsize=7, loc="best")
    fig.suptitle("CSEI manoeuvring trials on the MuJoCo physics (North up, East right)", fontsize=11)
    return fig


# --------------------------------------------------------------------------------------------
# the shared legend as matplotlib handles
# --------------------------------------------------------------------------------------------

#: Legend elements that are areas (drawn filled): their handle is a filled patch.
_AREA_ELEMENTS = frozenset({"obstacle", "detection_region", "avoidance_region"})
#: Legend elements that are hull outlines: their handle is an unfilled patch.
_OUTLINE_ELEMENTS = frozenset({"own_ship", "target_ship"})

#: Drawing order (matplotlib zorder) of the overlay elements, bottom to top.
_ZORDER = {
    "detection_region": 1.0,
    "avoidance_region": 1.1,
    "obstacle": 1.2,  # above the translucent regions: an obstacle always has the legend colour
    "wp_path": 2.0,
    "path": 2.1,
    "target_ship_track": 2.2,
    "track": 2.3,
    "waypoint": 3.0,
    "target_ship": 3.5,
    "own_ship": 3.6,
    "target": 4.0,
}


def _edge(name: str) -> tuple[float, float, float, float]:
    """Edge colour of an area element: its legend colour, at least 80 % opaque.

    The legend alpha of an area (e.g. 0.18 for R_d) is meant for the fill; an outline at that
    alpha would be invisible.
    """
    r, g, b, a = style.rgba(name)
    return (r, g, b, max(a, 0.8))


def _element(name) -> style.Element:
    if not isinstance(name, str):
        raise ParameterError(f"legend element names must be strings, got {name!r}")
    try:
        return style.LEGEND[name]
    except KeyError:
        raise ParameterError(f"no legend element {name!r}; known: {sorted(style.LEGEND)}") from None


def legend_handles(names: str | Iterable[str]) -> list[Artist]:
    """Matplotlib legend handles of elements of :data:`cse1.viz.style.LEGEND`.

    Parameters
    ----------
    names : str or iterable of str
        Element names (keys of ``style.LEGEND``, e.g. ``"target"``, ``"wp_path"``), in the
        order the legend should list them. A single string is one name.

    Returns
    -------
    list of matplotlib artists
        One handle per name, labelled with the element's label: a filled patch for the areas
        (obstructed cell, detection region, avoidance region), an outline patch for the hulls
        (own ship, target ship), a ``Line2D`` with the element's marker and line style
        otherwise. Use as ``ax.legend(handles=legend_handles([...]))`` or ``fig.legend(...)``.

    Raises
    ------
    ParameterError
        If a name is not a string or not in the legend.
    """
    if isinstance(names, str):
        names = [names]
    try:
        names = list(names)
    except TypeError:
        raise ParameterError(f"names must be an iterable of legend element names, got {names!r}") from None
    handles: list[Artist] = []
    for name in names:
        el = _element(name)
        if name in _AREA_ELEMENTS:
            handles.append(
                Patch(facecolor=el.rgba, edgecolor=_edge(name), linestyle=el.linestyle or "-", label=el.label)
            )
        elif name in _OUTLINE_ELEMENTS:
            handles.append(Patch(facecolor="none", edgecolor=el.rgba, linewidth=1.2, label=el.label))
        else:
            handles.append(
                Line2D(
                    [], [], color=el.rgba, marker=el.marker or "None", linestyle=el.linestyle or "None",
                    markersize=8 if el.marker == "*" else 6, label=el.label,
                )
            )
    return handles


# --------------------------------------------------------------------------------------------
# the guidance picture on a chart
# --------------------------------------------------------------------------------------------


def _check_axes(ax) -> "Axes":
    if not isinstance(ax, _Axes):
        raise ParameterError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")
    return ax


def _check_pose(pose, name: str) -> np.ndarray:
    try:
        arr = np.asarray(pose, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numbers [x_N m, y_E m, psi rad], got {pose!r}") from None
    if arr.shape not in ((2,), (3,)):
        raise ShapeError(
            f"{name} must have shape (3,) [x_N m, y_E m, psi rad] or (2,) [x_N, y_E], got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _obstacle_rectangles(obstacles: np.ndarray, cell: tuple[float, float]) -> np.ndarray:
    """Rectangles covering the obstructed cells, as (k, 4, 2) corners in chart coordinates.

    Runs of obstructed cells along a grid row (constant i, consecutive j) are merged into one
    rectangle, so a map needs few polygons; the rectangles cover exactly the obstructed cells.
    Corners are (East y, North x) [m]: cell (i, j) spans North [i dX, (i+1) dX], East
    [j dY, (j+1) dY].
    """
    dx, dy = cell
    padded = np.zeros((obstacles.shape[0], obstacles.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = obstacles
    step = np.diff(padded, axis=1)  # +1 where a run starts, -1 one past where it ends
    rows, j0 = np.nonzero(step == 1)
    _, j1 = np.nonzero(step == -1)  # row-major order: pairs up with the starts
    south, north = rows * dx, (rows + 1) * dx
    west, east = j0 * dy, j1 * dy
    return np.stack(
        [np.stack([west, south], -1), np.stack([east, south], -1),
         np.stack([east, north], -1), np.stack([west, north], -1)],
        axis=1,
    ).astype(float)


def _hull_artist(pose, name: str, length: float = HULL_LENGTH, beam: float = HULL_BEAM) -> Polygon:
    poly = hull_polygon(pose, length, beam)
    return Polygon(
        poly[:, ::-1], closed=True, facecolor="none", edgecolor=style.rgba(name), linewidth=1.3,
        zorder=_ZORDER[name],
    )


#: Above this many obstacle rectangles, ``legend=True`` places the legend "upper right" instead
#: of matplotlib's "best" (which tests every vertex and takes seconds on a 256 x 256 map).
_BEST_LEGEND_MAX_RECTANGLES = 500
#: Legend locations accepted by ``plot_overlays(..., legend=...)``.
_LEGEND_LOCATIONS = frozenset(
    {"best", "upper right", "upper left", "lower left", "lower right", "right", "center left",
     "center right", "lower center", "upper center", "center"}
)


def plot_overlays(
    ax: "Axes",
    overlays: Overlays,
    own_pose: ArrayLike | None = None,
    *,
    legend: bool | Literal["best", "upper right", "upper left", "lower left", "lower right", "right",
                           "center left", "center right", "lower center", "upper center", "center"] = True,
) -> list[Artist]:
    """Draw a guidance snapshot on a North-up chart.

    Parameters
    ----------
    ax : matplotlib Axes
        Gets the chart layout: horizontal axis "East y [m]", vertical "North x [m]", equal aspect.
    overlays : cse1.guidance.overlays.Overlays
        What to draw, in {n} [m]:

        - obstructed cells: filled rectangles, cell (i, j) covering exactly North
          [i dX, (i+1) dX] × East [j dY, (j+1) dY] (one ``PolyCollection``; runs along a grid
          row are merged, so a 256 × 256 map draws in milliseconds). The view includes the
          whole grid [0, nx dX] × [0, ny dY];
        - the target (star), the waypoints (markers) joined by the WP path (dashed), the
          planned path and the vessel track (lines);
        - each target ship: its hull outline scaled to its disk — length 2·radius (the bow tip
          on the circle), beam in CSEI's proportion (HULL_BEAM / HULL_LENGTH) — rotated to its
          heading, an arrow from its centre along the heading to 1.5·radius, and a dashed
          circle of its radius; the target-ship tracks (dashed);
        - the avoidance regions (translucent polygons);
        - if ``own_pose`` is given: the detection region R_d, a translucent disk of radius
          ``overlays.detection_radius`` around the own ship (if that radius is set), and, if
          ``own_pose`` has a heading, the own ship's hull outline (CSEI's size).
    own_pose : array_like (3,) or (2,), optional
        Own ship pose [x_N m, y_E m, psi rad] (or position [x_N, y_E] m) in {n}.
    legend : bool or str
        Add a legend (labels of :data:`cse1.viz.style.LEGEND`) of the elements actually drawn
        (nothing drawn: no legend). A string is the matplotlib legend location; ``True``
        means ``"best"``, or ``"upper right"`` on maps of more than 500 obstacle rectangles
        (where "best" would take seconds).

    Returns
    -------
    list of matplotlib artists
        Everything added, bottom to top. Each artist's ``gid`` is the name of its legend
        element (``"obstacle"``, ``"target"``, ``"target_ship"``, ...), e.g. for finding it
        again with ``[a for a in artists if a.get_gid() == "target"]``.

    Raises
    ------
    ParameterError
        ``ax`` is not an Axes, ``overlays`` not an Overlays, ``own_pose`` not numeric,
        ``legend`` neither a bool nor a string.
    ShapeError, NonFiniteError
        ``own_pose`` has the wrong shape or is not finite.
    """
    _check_axes(ax)
    if not isinstance(overlays, Overlays):
        raise ParameterError(f"overlays must be a cse1.guidance.overlays.Overlays, got {type(overlays).__name__}")
    pose = None if own_pose is None else _check_pose(own_pose, "own_pose")
    if not isinstance(legend, (bool, str)) or (isinstance(legend, str) and legend not in _LEGEND_LOCATIONS):
        raise ParameterError(
            f"legend must be True, False or a legend location {sorted(_LEGEND_LOCATIONS)}, got {legend!r}"
        )
    ov = overlays
    n_rects = 0
    artists: list[Artist] = []
    present: list[str] = []

    def add(artist: Artist, name: str) -> None:
        artist.set_gid(name)
        artists.append(artist)
        if name not in present:
            present.append(name)

    if ov.obstacles is not None:
        nx, ny = ov.obstacles.shape
        dx, dy = ov.cell
        ax.update_datalim([(0.0, 0.0), (ny * dy, nx * dx)])  # the whole map in view
        rects = _obstacle_rectangles(ov.obstacles, ov.cell)
        n_rects = rects.shape[0]
        if rects.shape[0]:
            coll = PolyCollection(
                rects, closed=True, facecolors=[style.rgba("obstacle")], edgecolors="none", linewidths=0.0,
                antialiaseds=False, zorder=_ZORDER["obstacle"],
            )
            ax.add_collection(coll, autolim=True)
            add(coll, "obstacle")
    if pose is not None and ov.detection_radius is not None:
        add(_detection_disk(ax, pose, ov.detection_radius, autolim=True), "detection_region")
    for poly in ov.avoidance_regions:
        patch = Polygon(
            poly[:, ::-1], closed=True, facecolor=style.rgba("avoidance_region"),
            edgecolor=_edge("avoidance_region"), linewidth=0.8, zorder=_ZORDER["avoidance_region"],
        )
        ax.add_patch(patch)
        add(patch, "avoidance_region")

    def line(points: np.ndarray, name: str, **kw) -> None:
        el = style.LEGEND[name]
        (ln,) = ax.plot(
            points[:, 1], points[:, 0], color=el.rgba, marker=el.marker or "None",
            linestyle=el.linestyle or "None", zorder=_ZORDER[name], **kw,
        )
        add(ln, name)

    if ov.waypoints is not None:
        if ov.waypoints.shape[0] > 1:
            line(ov.waypoints, "wp_path", linewidth=1.2)
        line(ov.waypoints, "waypoint", markersize=6, markeredgecolor="k", markeredgewidth=0.5)
    if ov.path is not None:
        line(ov.path, "path", linewidth=1.5)
    for tr in ov.target_ship_tracks:
        if tr.shape[0]:
            line(tr, "target_ship_track", linewidth=1.0)
    if ov.track is not None:
        line(ov.track, "track", linewidth=1.5)
    for ts in ov.target_ships:
        add(_draw_target_ship(ax, ts), "target_ship")
        artists.extend(_target_ship_extras(ax, ts))
    if pose is not None and pose.shape == (3,):
        hull = _hull_artist(pose, "own_ship")
        ax.add_patch(hull)
        add(hull, "own_ship")
    if ov.target is not None:
        line(np.array([ov.target]), "target", markersize=16, markeredgecolor="k", markeredgewidth=0.6)
    _chart_axes(ax)
    ax.autoscale_view()  # patches and collections alone do not rescale the view (lines do)
    if legend is not False and present:
        if legend is True:
            loc = "best" if n_rects <= _BEST_LEGEND_MAX_RECTANGLES else "upper right"
        else:
            loc = legend
        ax.legend(handles=legend_handles(present), fontsize=7, loc=loc, framealpha=0.85)
    return artists


def _detection_disk(ax: "Axes", pose: np.ndarray, radius: float, *, autolim: bool) -> Circle:
    """R_d: a translucent disk of ``radius`` [m] around the own ship at ``pose`` [x_N, y_E, ...]."""
    el = style.LEGEND["detection_region"]
    disk = Circle(
        (pose[1], pose[0]), radius, facecolor=el.rgba, edgecolor=_edge("detection_region"),
        linestyle=el.linestyle or "-", linewidth=1.0, zorder=_ZORDER["detection_region"],
    )
    if autolim:
        ax.add_patch(disk)
    else:  # drawn (and clipped to the axes) without widening the view
        ax.add_artist(disk)
    return disk


def _draw_target_ship(ax: "Axes", ts: TargetShip) -> Polygon:
    """The hull outline of a TS, length 2·radius, beam in CSEI's proportion."""
    length = 2.0 * ts.radius
    hull = _hull_artist([ts.x, ts.y, ts.psi], "target_ship", length, length * HULL_BEAM / HULL_LENGTH)
    ax.add_patch(hull)
    return hull


def _target_ship_extras(ax: "Axes", ts: TargetShip) -> list[Artist]:
    """Heading arrow (centre to 1.5·radius along psi) and dashed circle of radius of a TS."""
    color, z = style.rgba("target_ship"), _ZORDER["target_ship"]
    tip = (ts.y + 1.5 * ts.radius * math.sin(ts.psi), ts.x + 1.5 * ts.radius * math.cos(ts.psi))
    arrow = FancyArrowPatch(
        (ts.y, ts.x), tip, arrowstyle="-|>", mutation_scale=10, color=color, linewidth=1.0,
        shrinkA=0, shrinkB=0, zorder=z,
    )
    ax.add_patch(arrow)
    circle = Circle(
        (ts.y, ts.x), ts.radius, facecolor="none", edgecolor=color, linestyle="--", linewidth=0.9, zorder=z,
    )
    ax.add_patch(circle)
    arrow.set_gid("target_ship_heading")
    circle.set_gid("target_ship_radius")
    return [arrow, circle]


# --------------------------------------------------------------------------------------------
# snapshots of a scenario
# --------------------------------------------------------------------------------------------


def _check_times(times, n: int | None = None, name: str = "times") -> np.ndarray:
    try:
        t = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numbers [s], got {times!r}") from None
    if t.ndim != 1 or t.size < 1:
        raise ShapeError(f"{name} must be a non-empty 1-D array of times [s], got shape {t.shape}")
    if n is not None and t.size != n:
        raise ShapeError(f"{name} must have shape ({n},) like eta, got {t.shape}")
    if not np.all(np.isfinite(t)):
        raise NonFiniteError(f"{name} must be finite [s], found NaN or inf")
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        k = int(bad[0])
        raise ParameterError(
            f"{name} must be strictly increasing, but {name}[{k + 1}] = {float(t[k + 1])!r} s"
            f" <= {name}[{k}] = {float(t[k])!r} s"
        )
    return t


def interpolate_poses(times: ArrayLike, eta: ArrayLike, t_query: ArrayLike) -> np.ndarray:
    """Poses at arbitrary times, heading interpolated on the circle.

    Parameters
    ----------
    times : (n,) array
        Strictly increasing sample times [s].
    eta : (n, 3) array
        Poses [x_N m, y_E m, psi rad] in {n} at ``times``; psi may be wrapped (jumps of 2π) or
        continuous.
    t_query : float or (k,) array
        Times [s] within [times[0], times[-1]].

    Returns
    -------
    numpy.ndarray, shape (k, 3)
        [x_N, y_E, psi] with x_N, y_E linear in time and psi linear along the shorter arc
        between neighbouring samples (the samples are unwrapped first, so a crossing of ±π
        does not swing the heading through 0), wrapped to [-π, π).

    Raises
    ------
    ShapeError, NonFiniteError, ParameterError
        Wrong shapes, non-finite values, times not increasing or a query outside the samples.
    """
    eta = _check_eta(eta)
    if not np.all(np.isfinite(eta)):
        raise NonFiniteError("eta must be finite, found NaN or inf")
    t = _check_times(times, eta.shape[0])
    tq = np.atleast_1d(_as_float_array(t_query, "t_query"))
    if tq.ndim != 1:
        raise ShapeError(f"t_query must be a time or a 1-D array of times [s], got shape {tq.shape}")
    outside = np.nonzero((tq < t[0]) | (tq > t[-1]))[0]
    if outside.size:
        raise ParameterError(
            f"time {float(tq[outside[0]])!r} s is outside the samples [{float(t[0])!r}, {float(t[-1])!r}] s"
        )
    psi = np.unwrap(eta[:, 2])
    out = np.empty((tq.size, 3))
    out[:, 0] = np.interp(tq, t, eta[:, 0])
    out[:, 1] = np.interp(tq, t, eta[:, 1])
    out[:, 2] = (np.interp(tq, t, psi) + math.pi) % (2.0 * math.pi) - math.pi
    return out


def _as_float_array(value, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _format_time(t: float) -> str:
    return f"t = {t:.4g} s"


def plot_scenario_snapshots(
    times: ArrayLike,
    eta: ArrayLike,
    overlays_at: Callable[[float], Overlays],
    snapshot_times: Sequence[float],
    *,
    ncols: int | None = None,
) -> "Figure":
    """Panels of a run at chosen instants, like Figs. 6.4.4–6.4.8 of the thesis.

    Parameters
    ----------
    times : (n,) array
        Strictly increasing sample times of the own ship (OS) [s].
    eta : (n, 3) array
        OS poses [x_N m, y_E m, psi rad] in {n}; psi wrapped or continuous.
    overlays_at : callable
        ``overlays_at(t) -> Overlays``: the guidance picture at time t [s] (target ships at
        that time, the WP path at that time, ...). Its ``track`` is replaced by the OS track.
    snapshot_times : sequence of float
        Instants [s] to show, each within [times[0], times[-1]]; one panel each, in order.
    ncols : int, optional
        Panels per row (default: all in one row up to 3, then rows of 3).

    Returns
    -------
    matplotlib.figure.Figure
        One North-up chart per instant t, titled "t = … s": the OS track from times[0] to t,
        the OS hull outline at t (pose interpolated, heading along the shorter arc, see
        :func:`interpolate_poses`), and :func:`plot_overlays` of ``overlays_at(t)`` with R_d
        around the OS. All panels have the same axis limits: the union of everything drawn
        (the whole map grid included) and of the whole OS track, but not of R_d, which is
        clipped at the panel edge (a 20 m R_d would otherwise dwarf a small map). One figure
        legend lists the elements drawn.

    Raises
    ------
    ShapeError, NonFiniteError, ParameterError
        Bad shapes, non-finite values, times not increasing, a snapshot time outside the run,
        ``overlays_at`` not callable or not returning an Overlays, ``ncols`` not a positive
        integer.
    """
    eta = _check_eta(eta)
    if not np.all(np.isfinite(eta)):
        raise NonFiniteError("eta must be finite, found NaN or inf")
    t = _check_times(times, eta.shape[0])
    if not callable(overlays_at):
        raise ParameterError(
            f"overlays_at must be a callable t -> Overlays, got {type(overlays_at).__name__}"
        )
    ts = _as_float_array(snapshot_times, "snapshot_times")
    if ts.ndim != 1 or ts.size < 1:
        raise ShapeError(
            f"snapshot_times must be a non-empty 1-D sequence of times [s], got shape {ts.shape}"
        )
    if ncols is None:
        ncols = min(ts.size, 3)
    if isinstance(ncols, bool) or not isinstance(ncols, (int, np.integer)) or ncols < 1:
        raise ParameterError(f"ncols must be a positive integer, got {ncols!r}")
    ncols = int(min(ncols, ts.size))
    poses = interpolate_poses(t, eta, ts)  # also checks that the snapshot times are in the run
    nrows = -(-ts.size // ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.2 * ncols, 4.2 * nrows + 0.6), layout="constrained", squeeze=False
    )
    present: list[str] = []
    lo = np.array([eta[:, 1].min(), eta[:, 0].min()])
    hi = np.array([eta[:, 1].max(), eta[:, 0].max()])
    used = axes.ravel()[: ts.size]
    for ax, tk, pose in zip(used, ts, poses):
        ov = overlays_at(float(tk))
        if not isinstance(ov, Overlays):
            raise ParameterError(
                f"overlays_at({float(tk)!r}) must return an Overlays, got {type(ov).__name__}"
            )
        past = t < tk
        track = np.vstack([eta[past, :2], pose[None, :2]])
        artists = plot_overlays(
            ax, ov.replace(track=track, detection_radius=None), own_pose=pose, legend=False
        )
        if ov.detection_radius is not None:  # R_d does not set the view: it may reach far off the map
            disk = _detection_disk(ax, pose, ov.detection_radius, autolim=False)
            disk.set_gid("detection_region")
            artists.append(disk)
        for a in artists:
            name = a.get_gid()
            if name in style.LEGEND and name not in present:
                present.append(name)
        ax.set_title(_format_time(float(tk)), fontsize=10)
        lim = ax.dataLim
        lo = np.minimum(lo, [lim.x0, lim.y0])
        hi = np.maximum(hi, [lim.x1, lim.y1])
    for ax in axes.ravel()[ts.size:]:
        ax.remove()
    pad = 0.03 * max(float(np.max(hi - lo)), 1.0)
    for ax in used:
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    order = [name for name in style.LEGEND if name in present]
    if order:
        fig.legend(
            handles=legend_handles(order), loc="outside lower center", ncols=min(len(order), 6), fontsize=8,
            frameon=False,
        )
    return fig


# --------------------------------------------------------------------------------------------
# time series of a run
# --------------------------------------------------------------------------------------------

#: Per group: column title, attribute of SimResult, and per component (label, unit, scale).
_SERIES = {
    "eta": (
        "position and heading η in {n}",
        (("North x", "m", None), ("East y", "m", None), ("heading ψ", "deg", "psi")),
    ),
    "nu": (
        "velocities ν in {b}",
        (("surge u", "m/s", None), ("sway v", "m/s", None), ("yaw rate r", "deg/s", "deg")),
    ),
    "tau": (
        "thrust τ in {b}",
        (("surge force X", "N", None), ("sway force Y", "N", None), ("yaw moment N", "N m", None)),
    ),
}


def plot_time_series(
    result: "SimResult",
    *,
    what: Literal["eta", "nu", "tau"] | Sequence[Literal["eta", "nu", "tau"]] = ("eta", "nu", "tau"),
) -> "Figure":
    """Stacked plots of a run against time, like Figs. 6.5.1–6.5.2 of the thesis.

    Parameters
    ----------
    result : cse1.physics.sim.SimResult
        The run: t [s], eta [x_N m, y_E m, psi rad] in {n}, nu [u m/s, v m/s, r rad/s] and tau
        [X N, Y N, N N m] in {b}.
    what : str or sequence of str
        Which groups to plot, one column each, in order: ``"eta"`` (x, y [m]; psi [deg],
        unwrapped so it is continuous), ``"nu"`` (u, v [m/s]; r [deg/s]), ``"tau"`` (X, Y [N];
        N [N m], drawn as steps: tau[k] acts from t[k] on).

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes per group sharing the time axis "time t [s]", each y label with its
        unit.

    Raises
    ------
    ParameterError
        ``result`` is not a SimResult; ``what`` is empty, repeats a group or names an unknown one.
    ShapeError, NonFiniteError
        The arrays of ``result`` have inconsistent shapes or are not finite.
    """
    from cse1.physics.sim import SimResult

    if not isinstance(result, SimResult):
        raise ParameterError(f"result must be a cse1.physics.sim.SimResult, got {type(result).__name__}")
    groups = [what] if isinstance(what, str) else what
    try:
        groups = list(groups)
    except TypeError:
        raise ParameterError(
            f"what must be a group name or a sequence of them {tuple(_SERIES)}, got {what!r}"
        ) from None
    if not groups:
        raise ParameterError(f"what must name at least one of {tuple(_SERIES)}, got {what!r}")
    for g in groups:
        if not isinstance(g, str) or g not in _SERIES:
            raise ParameterError(f"unknown time series {g!r} in what; choose from {tuple(_SERIES)}")
    if len(set(groups)) != len(groups):
        raise ParameterError(f"what names a group twice: {what!r}")
    t = _check_times(result.t, name="result.t")
    data = {}
    for g in groups:
        arr = np.asarray(getattr(result, g), dtype=float)
        if arr.shape != (t.size, 3):
            raise ShapeError(f"result.{g} must have shape ({t.size}, 3) like result.t, got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError(f"result.{g} must be finite, found NaN or inf")
        data[g] = arr
    fig, axes = plt.subplots(
        3, len(groups), figsize=(4.6 * len(groups), 6.5), layout="constrained", sharex=True, squeeze=False
    )
    color = style.rgba("own_ship")
    for col, g in enumerate(groups):
        title, comps = _SERIES[g]
        for row, (label, unit, conv) in enumerate(comps):
            ax = axes[row, col]
            y = data[g][:, row]
            if conv == "psi":
                y = np.degrees(np.unwrap(y))
            elif conv == "deg":
                y = np.degrees(y)
            if g == "tau":
                ax.step(t, y, where="post", color=color, linewidth=1.2, label=label)
            else:
                ax.plot(t, y, color=color, linewidth=1.2, label=label)
            ax.set_ylabel(f"{label} [{unit}]")
            ax.grid(True, alpha=0.3)
            if row == 0:
                ax.set_title(title, fontsize=10)
        axes[-1, col].set_xlabel("time t [s]")
    return fig
