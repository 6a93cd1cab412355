"""Matplotlib plots in the North-East frame: tracks, boat outlines, manoeuvring trials.

Every track is drawn as a chart: North up (the vertical axis is x North), East right (the
horizontal axis is y East), equal aspect, so a heading psi (from North towards East) appears
as a clockwise rotation from the vertical, exactly as on a map seen from above.

Backend: if no display is available (no ``DISPLAY``/``WAYLAND_DISPLAY`` on Linux) and the user
chose no backend (``MPLBACKEND`` unset and none selected in code), importing this module selects
the non-interactive Agg backend. A backend the user set is never overridden.
"""

from __future__ import annotations

import math
import os
import sys
from typing import TYPE_CHECKING, Sequence

import matplotlib
import numpy as np

from .errors import ParameterError, ShapeError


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

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .manoeuvres import TurningCircleResult, ZigZagResult

__all__ = ["HULL_LENGTH", "HULL_BEAM", "hull_polygon", "plot_boat", "plot_track", "plot_manoeuvres"]

#: Length over all of CSEI [m] (Table 6.2.1a).
HULL_LENGTH = 1.105
#: Beam of CSEI [m] (Table 6.2.1a).
HULL_BEAM = 0.248


def hull_polygon(pose, length: float = HULL_LENGTH, beam: float = HULL_BEAM) -> np.ndarray:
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
    eta = np.asarray(eta, dtype=float)
    if eta.ndim != 2 or eta.shape[1] != 3 or eta.shape[0] < 1:
        raise ShapeError(f"eta must have shape (n, 3) [x_N, y_E, psi], got {eta.shape}")
    return eta


def _chart_axes(ax: "Axes") -> None:
    ax.set_xlabel("East y [m]")
    ax.set_ylabel("North x [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def plot_boat(ax: "Axes", pose, **kw) -> None:
    """Draw the hull outline at ``pose`` = [x_N, y_E, psi] (North up, East right)."""
    poly = hull_polygon(pose)
    style = {"facecolor": "none", "edgecolor": kw.pop("color", "k"), "linewidth": 1.0}
    style.update(kw)
    ax.fill(poly[:, 1], poly[:, 0], **style)


def plot_track(
    ax: "Axes",
    eta,
    label: str | None = None,
    *,
    t=None,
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
    from .manoeuvres import TurningCircleResult, ZigZagResult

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
