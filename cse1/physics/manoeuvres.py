"""Standard manoeuvring trials of CSEI on the MuJoCo physics: turning circle and zig-zag.

:func:`turning_circle` and :func:`zigzag` run the trials (results :class:`TurningCircleResult`,
:class:`ZigZagResult`); :func:`turning_figures` and :func:`zigzag_figures` measure them with
the ITTC definitions (:class:`TurningFigures`, :class:`ZigZagFigures`) on the track of the body
origin CO, in the frame of the approach course (the heading at the "execute"), so port turns
are measured like starboard ones. CSEI has no rudder: the *rudder* is a pure yaw moment N
[N m] of a bow-thruster/VSP couple with no net side force, N = F (x_BT - x_VSP) = 0.8449 F with
Table 6.2.1b, and the forward drive is the total forward thrust X shared by the VSPs
(:func:`thruster_command`, which rejects commands beyond the thrust limits, never silently
saturating; :func:`max_turn_moment`, :func:`steady_surge_speed`). Angles are continuous
radians, ``*_deg`` in degrees; SI otherwise. Definitions and the demo's figures:
``docs/manoeuvres.md``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from cse1 import checks
from cse1.errors import ParameterError, ShapeError
from cse1.physics.sim import SimResult, Simulator
from cse1.physics.thrusters import ThrusterLimits, saturate
from cse1.physics.vessel import VesselParams, as_vector3, damping_matrix

__all__ = [
    "TurningFigures",
    "TurningCircleResult",
    "ZigZagFigures",
    "ZigZagResult",
    "thruster_command",
    "max_turn_moment",
    "steady_surge_speed",
    "turning_figures",
    "zigzag_figures",
    "turning_circle",
    "zigzag",
]

#: Length of a run chunk [s] between checks of the stop condition and progress lines.
_CHUNK = 5.0


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------


def _nonzero(name: str, value, unit: str) -> float:
    v = checks.real(value, name, unit)
    if v == 0:
        raise ParameterError(f"{name} must be non-zero (its sign gives the side of the turn), got {value!r} {unit}")
    return v


def _series(t, eta) -> tuple[np.ndarray, np.ndarray]:
    """Check a time series: t (n,), strictly increasing; eta (n, 3) or psi (n,)."""
    t = np.asarray(t, dtype=float)
    eta = np.asarray(eta, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ShapeError(f"t must be a 1-D array of at least 2 times, got shape {t.shape}")
    if eta.shape[0] != t.size:
        raise ShapeError(f"time series must have {t.size} rows like t, got shape {eta.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(eta))):
        raise ParameterError("time series must be finite (found NaN or inf in t or eta/psi)")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ParameterError(f"t must be strictly increasing, but t[{k}] = {t[k]!r} >= t[{k + 1}] = {t[k + 1]!r}")
    return t, eta


def _check_sim(sim) -> tuple[Simulator, bool]:
    if sim is None:
        return Simulator(dt=0.01), True
    if not isinstance(sim, Simulator):
        raise ParameterError(f"sim must be a cse1.Simulator or None, got {type(sim).__name__}")
    return sim, False


# --------------------------------------------------------------------------------------------
# thruster commands for the trials
# --------------------------------------------------------------------------------------------


def _couple_arm(B: np.ndarray) -> float:
    """Yaw moment per newton of the bow-thruster/VSP couple [N m / N] (see ``docs/manoeuvres.md``)."""
    return float(B[2, 4] - 0.5 * (B[2, 1] + B[2, 3]))


def max_turn_moment(speed_command: float, thrust_matrix: np.ndarray, limits: ThrusterLimits) -> float:
    """Largest yaw moment of the trial couple at a given forward drive [N m].

    Parameters
    ----------
    speed_command : float
        Total forward VSP thrust X [N], shared equally by the two VSPs; ``0 <= X <= 2 vsp_max``.
    thrust_matrix : (3, 5) array
        B_e of the simulator (``sim.thrust_matrix``).
    limits : ThrusterLimits

    Returns
    -------
    float
        ``min(bt_max, 2 sqrt(vsp_max^2 - (X/2)^2)) * (x_BT - x_VSP)`` [N m].
    """
    half = 0.5 * speed_command
    room = max(limits.vsp_max**2 - half**2, 0.0)
    return min(limits.bt_max, 2.0 * math.sqrt(room)) * abs(_couple_arm(np.asarray(thrust_matrix)))


def thruster_command(
    speed_command: float,
    turn_command: float,
    thrust_matrix: np.ndarray,
    limits: ThrusterLimits,
) -> np.ndarray:
    """Thruster commands u_e for a forward drive and a pure yaw moment.

    Parameters
    ----------
    speed_command : float
        Total forward thrust X [N] in {b}, shared equally by VSP1 and VSP2.
    turn_command : float
        Yaw moment N [N m] in {b}, positive turns to starboard (heading increasing). Made by the
        bow thruster (``F`` to starboard) and both VSPs (``-F/2`` each, to port), so the net
        side force is zero.
    thrust_matrix : (3, 5) array
        B_e of the simulator (``sim.thrust_matrix``), giving the moment arms.
    limits : ThrusterLimits
        The command must lie within them (VSP discs, BT interval).

    Returns
    -------
    numpy.ndarray, shape (5,)
        u_e = [VSP1 x, VSP1 y, VSP2 x, VSP2 y, BT y] [N]; ``thrust_matrix @ u_e = [X, 0, N]``.

    Raises
    ------
    ParameterError
        If the command exceeds the thrust limits (the message gives the largest moment).
    """
    X = checks.non_negative(speed_command, "speed_command", "N")
    N = checks.real(turn_command, "turn_command", "N m")
    B = np.asarray(thrust_matrix, dtype=float)
    if B.shape != (3, 5):
        raise ShapeError(f"thrust_matrix must have shape (3, 5), got {B.shape}")
    if X > 2.0 * limits.vsp_max:
        raise ParameterError(
            f"speed_command = {speed_command!r} N exceeds the forward thrust of both VSPs "
            f"(2 x {limits.vsp_max} N = {2 * limits.vsp_max:g} N)"
        )
    arm = _couple_arm(B)
    F = N / arm
    u = np.array([0.5 * X, -0.5 * F, 0.5 * X, -0.5 * F, F])
    if not np.allclose(saturate(u, limits), u, rtol=0.0, atol=1e-12):
        raise ParameterError(
            f"turn_command = {turn_command!r} N m with speed_command = {speed_command!r} N exceeds the "
            f"thrust limits (VSP <= {limits.vsp_max} N each, BT <= {limits.bt_max} N): at most "
            f"{max_turn_moment(X, B, limits):.4f} N m at this forward thrust"
        )
    return u


def steady_surge_speed(thrust: float, params: VesselParams | None = None) -> float:
    """Steady straight-ahead speed for a forward thrust: d11(u) u = X of (A.3)-(A.4a) [m/s].

    Parameters
    ----------
    thrust : float
        Surge force X [N], >= 0.
    params : VesselParams, optional
        Default: the thesis values.

    Returns
    -------
    float
        The speed u >= 0 [m/s] at which surge damping balances ``thrust`` (v = r = 0).
    """
    X = checks.non_negative(thrust, "thrust", "N")
    p = VesselParams() if params is None else params
    if X == 0.0:
        return 0.0

    def residual(u: float) -> float:
        return float(damping_matrix((u, 0.0, 0.0), p)[0, 0] * u - X)

    hi = 1.0
    while residual(hi) < 0:
        hi *= 2.0
        if hi > 1e3:
            raise ParameterError(f"no steady speed below 1000 m/s for thrust = {thrust!r} N (damping too weak?)")
    return float(brentq(residual, 0.0, hi, xtol=1e-14, rtol=1e-14))


# --------------------------------------------------------------------------------------------
# measurement on a time series (pure, independent of the physics)
# --------------------------------------------------------------------------------------------


def _crossing(t: np.ndarray, e: np.ndarray, level: float, start: int) -> float:
    """Fractional sample index of the first upward crossing of ``e = level`` at or after ``start``.

    Linear interpolation between the bracketing samples; NaN if there is none.
    """
    above = np.nonzero(e[start:] >= level)[0]
    if above.size == 0:
        return math.nan
    k = start + int(above[0])
    if k == start:
        return float(k)
    e0, e1 = e[k - 1], e[k]
    return (k - 1) + (level - e0) / (e1 - e0)


def _at(series: np.ndarray, s: float) -> np.ndarray | float:
    """Linear interpolation of ``series`` (1-D or 2-D by rows) at fractional index ``s``."""
    if not math.isfinite(s):
        return np.full(series.shape[1:], math.nan) if series.ndim > 1 else math.nan
    k = min(int(math.floor(s)), len(series) - 2)
    f = s - k
    return (1.0 - f) * series[k] + f * series[k + 1]


def _index_at(t: np.ndarray, t_query: float, name: str) -> float:
    """Fractional index of time ``t_query`` in ``t``."""
    if not (t[0] <= t_query <= t[-1]):
        raise ParameterError(f"{name} = {t_query!r} s is outside the time series [{t[0]!r}, {t[-1]!r}] s")
    return float(np.interp(t_query, t, np.arange(t.size, dtype=float)))


@dataclass(frozen=True)
class TurningFigures:
    """Characteristic figures of a turning circle (ITTC), from the execute instant.

    Distances are of the body origin CO, in the approach-course frame (along the course at
    execute, and across it, positive to the side of the turn). NaN where the turn did not get
    far enough.

    Attributes
    ----------
    direction : int
        +1 for a turn to starboard (heading increasing), -1 to port.
    approach_speed : float
        Speed over ground at execute [m/s].
    advance : float
        Distance along the approach course travelled until the heading changed 90 deg [m].
    transfer : float
        Distance across the approach course at a heading change of 90 deg [m].
    tactical_diameter : float
        Distance across the approach course at a heading change of 180 deg [m].
    steady_diameter : float
        Diameter of the steady turning circle [m]: distance between the positions at heading
        changes of 360 and 540 deg (diametrically opposite points of a steady circle).
    time_to_90, time_to_180 : float
        Time from execute to a heading change of 90 and 180 deg [s].
    steady_speed : float
        Mean speed over ground between heading changes of 360 and 540 deg [m/s].
    steady_yaw_rate : float
        Mean yaw rate between heading changes of 360 and 540 deg, pi / (t_540 - t_360), signed
        (positive to starboard) [rad/s].
    steady_drift_angle : float
        Mean drift angle atan2(v, u) between heading changes of 360 and 540 deg [rad].
    """

    direction: int
    approach_speed: float
    advance: float
    transfer: float
    tactical_diameter: float
    steady_diameter: float
    time_to_90: float
    time_to_180: float
    steady_speed: float
    steady_yaw_rate: float
    steady_drift_angle: float

    def to_dict(self) -> dict[str, float | int | str]:
        """The figures with their units in the keys (for JSON)."""
        return {
            "direction": "starboard" if self.direction > 0 else "port",
            "approach_speed_m_s": self.approach_speed,
            "advance_m": self.advance,
            "transfer_m": self.transfer,
            "tactical_diameter_m": self.tactical_diameter,
            "steady_diameter_m": self.steady_diameter,
            "time_to_90_s": self.time_to_90,
            "time_to_180_s": self.time_to_180,
            "steady_speed_m_s": self.steady_speed,
            "steady_yaw_rate_rad_s": self.steady_yaw_rate,
            "steady_yaw_rate_deg_s": math.degrees(self.steady_yaw_rate),
            "steady_drift_angle_deg": math.degrees(self.steady_drift_angle),
        }


def turning_figures(t: ArrayLike, eta: ArrayLike, nu: ArrayLike, t_execute: float,
                    direction: int | None = None) -> TurningFigures:
    """Measure the turning-circle figures of a track (pure function, any source of data).

    Parameters
    ----------
    t : (n,) array
        Strictly increasing times [s].
    eta : (n, 3) array
        Poses [x_N m, y_E m, psi rad] in {n}, psi continuous (unwrapped).
    nu : (n, 3) array
        Body velocities [u m/s, v m/s, r rad/s] in {b}.
    t_execute : float
        Time the turning input is applied [s]; the approach course is the heading then. In a
        simulation it is a sample time (inputs change at steps); between samples the pose at
        execute is interpolated linearly.
    direction : {+1, -1} or None
        Side of the turn; None = the sign of the largest heading change after execute.

    Returns
    -------
    TurningFigures
        Crossing instants of the heading changes (90, 180, 360, 540 deg) are interpolated
        linearly between samples, and positions with them.
    """
    t, eta = _series(t, eta)
    nu = np.asarray(nu, dtype=float)
    if eta.shape != (t.size, 3) or nu.shape != (t.size, 3):
        raise ShapeError(f"eta and nu must have shape ({t.size}, 3), got {eta.shape} and {nu.shape}")
    s0 = _index_at(t, checks.real(t_execute, "t_execute", "s"), "t_execute")
    pose0 = _at(eta, s0)
    psi0 = float(pose0[2])
    dpsi = eta[:, 2] - psi0
    k0 = int(math.ceil(s0 - 1e-12))
    if direction is None:
        after = dpsi[k0:]
        direction = 1 if after.max() >= -after.min() else -1
    if direction not in (1, -1):
        raise ParameterError(f"direction must be +1 (starboard) or -1 (port), got {direction!r}")
    e = direction * dpsi
    c, s = math.cos(psi0), math.sin(psi0)
    rel = eta[:, :2] - pose0[:2]
    along = c * rel[:, 0] + s * rel[:, 1]
    across = direction * (-s * rel[:, 0] + c * rel[:, 1])

    idx = {deg: _crossing(t, e, math.radians(deg), k0) for deg in (90, 180, 360, 540)}
    t_ex = float(_at(t, s0))

    def time_to(deg: int) -> float:
        return float(_at(t, idx[deg])) - t_ex

    p360 = _at(eta[:, :2], idx[360])
    p540 = _at(eta[:, :2], idx[540])
    steady_diameter = float(np.hypot(*(p540 - p360)))
    if math.isfinite(idx[540]):
        a, b = int(math.ceil(idx[360])), int(math.floor(idx[540])) + 1
        seg = nu[a:b] if b > a else nu[[min(a, t.size - 1)]]
        steady_speed = float(np.mean(np.hypot(seg[:, 0], seg[:, 1])))
        steady_drift = float(np.mean(np.arctan2(seg[:, 1], seg[:, 0])))
        steady_r = direction * math.pi / (time_to(540) - time_to(360))
    else:
        steady_speed = steady_drift = steady_r = math.nan
    u0 = _at(nu, s0)
    return TurningFigures(
        direction=int(direction),
        approach_speed=float(math.hypot(u0[0], u0[1])),
        advance=float(_at(along, idx[90])),
        transfer=float(_at(across, idx[90])),
        tactical_diameter=float(_at(across, idx[180])),
        steady_diameter=steady_diameter,
        time_to_90=time_to(90),
        time_to_180=time_to(180),
        steady_speed=steady_speed,
        steady_yaw_rate=steady_r,
        steady_drift_angle=steady_drift,
    )


def _peak(t: np.ndarray, e: np.ndarray, a: int, b: int) -> tuple[float, float]:
    """Time and value of the maximum of ``e`` on samples a..b-1, refined by a parabola."""
    k = a + int(np.argmax(e[a:b]))
    if 0 < k < e.size - 1:
        y0, y1, y2 = e[k - 1], e[k], e[k + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0:
            x = 0.5 * (y0 - y2) / den  # offset in samples, |x| <= 1/2 at a discrete maximum
            x = min(max(x, -1.0), 1.0)
            value = y1 - 0.25 * (y0 - y2) * x
            tk = float(_at(t, k + x))
            return tk, float(value)
    return float(t[k]), float(e[k])


@dataclass(frozen=True)
class ZigZagFigures:
    """Characteristic figures of a zig-zag trial (ITTC), times from the first execute.

    Heading deviations are measured from the heading at execute, positive in the direction of
    the first 'rudder'. NaN where the trial did not get far enough.

    Attributes
    ----------
    direction : int
        +1 if the first 'rudder' turns to starboard, -1 to port.
    psi_switch : float
        Switching heading deviation [rad].
    initial_turning_time : float
        Time from execute until the heading deviation first reaches psi_switch (the first
        'rudder' reversal) [s].
    first_overshoot, second_overshoot : float
        How far the heading deviation goes beyond psi_switch after the first reversal, and
        beyond -psi_switch after the second [rad].
    time_first_overshoot, time_second_overshoot : float
        Times of the two largest deviations (the overshoot peaks), from execute [s].
    period : float
        Time of one full 'rudder' cycle: from the first to the third reversal [s].
    switch_times : tuple of float
        The reversal instants (heading deviation crossing ±psi_switch), from execute [s].
    """

    direction: int
    psi_switch: float
    initial_turning_time: float
    first_overshoot: float
    second_overshoot: float
    time_first_overshoot: float
    time_second_overshoot: float
    period: float
    switch_times: tuple[float, ...]

    @property
    def first_overshoot_deg(self) -> float:
        """First overshoot angle [deg]."""
        return math.degrees(self.first_overshoot)

    @property
    def second_overshoot_deg(self) -> float:
        """Second overshoot angle [deg]."""
        return math.degrees(self.second_overshoot)

    @property
    def complete(self) -> bool:
        """True if every figure was measured (the trial reached its third reversal)."""
        values = (self.first_overshoot, self.second_overshoot, self.period, self.time_second_overshoot)
        return all(math.isfinite(v) for v in values)

    def to_dict(self) -> dict[str, float | int | str | list]:
        """The figures with their units in the keys (for JSON)."""
        return {
            "direction": "starboard" if self.direction > 0 else "port",
            "psi_switch_deg": math.degrees(self.psi_switch),
            "initial_turning_time_s": self.initial_turning_time,
            "first_overshoot_deg": self.first_overshoot_deg,
            "first_overshoot_rad": self.first_overshoot,
            "second_overshoot_deg": self.second_overshoot_deg,
            "second_overshoot_rad": self.second_overshoot,
            "time_first_overshoot_s": self.time_first_overshoot,
            "time_second_overshoot_s": self.time_second_overshoot,
            "period_s": self.period,
            "switch_times_s": list(self.switch_times),
        }


def zigzag_figures(t: ArrayLike, psi: ArrayLike, psi_switch: float, t_execute: float,
                   direction: int = 1) -> ZigZagFigures:
    """Measure the zig-zag figures of a heading time series (pure function).

    The reversals are found from the heading alone, by the zig-zag law: the first when the
    deviation e = direction (psi - psi(t_execute)) rises through +psi_switch, the second when
    it falls through -psi_switch, the third when it rises through +psi_switch again.

    Parameters
    ----------
    t : (n,) array
        Strictly increasing times [s].
    psi : (n,) array
        Heading [rad], continuous (unwrapped).
    psi_switch : float
        Switching deviation [rad], in (0, pi/2).
    t_execute : float
        Time of the first 'rudder' execute [s], normally a sample time (the heading there is
        interpolated linearly otherwise).
    direction : {+1, -1}
        Side of the first 'rudder' (+1 starboard).

    Returns
    -------
    ZigZagFigures
        Crossings interpolated linearly between samples; the overshoot peaks refined by a
        parabola through the three samples around the largest one.
    """
    t, psi = _series(t, psi)
    if psi.ndim != 1:
        raise ShapeError(f"psi must be a 1-D array like t, got shape {psi.shape}")
    ps = checks.positive(psi_switch, "psi_switch", "rad")
    if ps >= math.pi / 2:
        raise ParameterError(f"psi_switch must be in (0, pi/2) rad, got {psi_switch!r} rad")
    if direction not in (1, -1):
        raise ParameterError(f"direction must be +1 (starboard) or -1 (port), got {direction!r}")
    s0 = _index_at(t, checks.real(t_execute, "t_execute", "s"), "t_execute")
    t_ex = float(_at(t, s0))
    e = direction * (psi - float(_at(psi, s0)))
    k0 = int(math.ceil(s0 - 1e-12))
    s1 = _crossing(t, e, ps, k0)
    s2 = _crossing(t, -e, ps, int(math.ceil(s1))) if math.isfinite(s1) else math.nan
    s3 = _crossing(t, e, ps, int(math.ceil(s2))) if math.isfinite(s2) else math.nan
    switches = tuple(float(_at(t, s)) - t_ex for s in (s1, s2, s3) if math.isfinite(s))

    def overshoot(a: float, b: float, sign: float) -> tuple[float, float]:
        # peak of sign * e between reversals a and b (b = NaN: not reached, peak not certain)
        if not (math.isfinite(a) and math.isfinite(b)):
            return math.nan, math.nan
        tp, value = _peak(t, sign * e, int(math.floor(a)), int(math.ceil(b)) + 1)
        return tp - t_ex, value - ps

    t1, o1 = overshoot(s1, s2, 1.0)
    t2, o2 = overshoot(s2, s3, -1.0)
    return ZigZagFigures(
        direction=int(direction),
        psi_switch=ps,
        initial_turning_time=float(_at(t, s1)) - t_ex,
        first_overshoot=o1,
        second_overshoot=o2,
        time_first_overshoot=t1,
        time_second_overshoot=t2,
        period=float(_at(t, s3) - _at(t, s1)),
        switch_times=switches,
    )


# --------------------------------------------------------------------------------------------
# the trials on the physics
# --------------------------------------------------------------------------------------------


def _concat(parts: list[SimResult]) -> SimResult:
    """Join consecutive runs; each part's last sample is the next part's first one."""
    keep = [
        (p.t[:-1], p.eta[:-1], p.nu[:-1], p.tau[:-1], p.u[:-1]) if i < len(parts) - 1 else (p.t, p.eta, p.nu, p.tau, p.u)
        for i, p in enumerate(parts)
    ]
    cols = list(zip(*keep))
    return SimResult(*(np.concatenate(c) for c in cols))


def _run_until(
    sim: Simulator,
    u_fn: Callable[[float, np.ndarray, np.ndarray], object],
    T: float,
    done: Callable[[SimResult], bool],
    progress: Callable[[SimResult], str] | None,
) -> list[SimResult]:
    """Run in chunks of :data:`_CHUNK` seconds until ``done(chunk)`` or ``T`` seconds."""
    parts: list[SimResult] = []
    left = T
    while left > 0.5 * sim.dt:
        chunk = sim.run(T=min(_CHUNK, left), u_fn=u_fn)
        parts.append(chunk)
        left -= chunk.t[-1] - chunk.t[0]
        if progress is not None:
            print("\r  " + progress(chunk), end="", file=sys.stderr, flush=True)
        if done(chunk):
            break
    if progress is not None:
        print(file=sys.stderr)
    return parts


def _approach(sim: Simulator, eta0, speed_command: float, approach_time: float) -> list[SimResult]:
    """Reset to the steady straight run at ``speed_command`` and run ``approach_time`` s."""
    eta0 = as_vector3(eta0, "eta0")
    u_straight = thruster_command(speed_command, 0.0, sim.thrust_matrix, sim.limits)
    X = float(sim.thrust_matrix[0] @ u_straight)
    sim.reset(eta=eta0, nu=(steady_surge_speed(X, sim.params), 0.0, 0.0))
    return [sim.run(T=approach_time, u_fn=lambda t, e, n: u_straight)] if approach_time > 0 else []


def _fmt(value: float, fmt: str, unit: str) -> str:
    return "not reached" if not math.isfinite(value) else f"{value:{fmt}} {unit}"


@dataclass(frozen=True)
class TurningCircleResult:
    """A turning-circle trial: the run, its inputs and its figures.

    Attributes
    ----------
    sim : SimResult
        Approach and turn, times from 0 (the approach start).
    figures : TurningFigures
    t_execute : float
        Time the turning input was applied [s].
    speed_command : float
        Total forward VSP thrust [N].
    turn_command : float
        Yaw moment of the turning input [N m] (positive to starboard).
    u_turn : (5,) array
        The thruster commands u_e during the turn [N].
    """

    sim: SimResult
    figures: TurningFigures
    t_execute: float
    speed_command: float
    turn_command: float
    u_turn: np.ndarray

    def summary(self) -> str:
        """A few human-readable lines with units."""
        f = self.figures
        side = "starboard" if f.direction > 0 else "port"
        return "\n".join(
            [
                f"Turning circle to {side}: forward thrust {self.speed_command:.3g} N, "
                f"yaw moment {self.turn_command:+.3g} N m, approach speed {f.approach_speed:.3f} m/s",
                f"  advance {_fmt(f.advance, '.3f', 'm')}, transfer {_fmt(f.transfer, '.3f', 'm')}, "
                f"tactical diameter {_fmt(f.tactical_diameter, '.3f', 'm')}, "
                f"steady diameter {_fmt(f.steady_diameter, '.3f', 'm')}",
                f"  time to 90 deg {_fmt(f.time_to_90, '.2f', 's')}, to 180 deg {_fmt(f.time_to_180, '.2f', 's')}",
                f"  steady speed {_fmt(f.steady_speed, '.3f', 'm/s')}, yaw rate "
                f"{_fmt(math.degrees(f.steady_yaw_rate), '+.2f', 'deg/s')}, drift angle "
                f"{_fmt(math.degrees(f.steady_drift_angle), '+.1f', 'deg')}",
            ]
        )

    def to_dict(self) -> dict:
        """Inputs and figures (for JSON)."""
        return {
            "speed_command_N": self.speed_command,
            "turn_command_N_m": self.turn_command,
            "t_execute_s": self.t_execute,
            "u_turn_N": [float(x) for x in self.u_turn],
            **self.figures.to_dict(),
        }


def turning_circle(
    sim: Simulator | None = None,
    speed_command: float = 0.15,
    turn_command: float = 0.3,
    T: float = 300.0,
    *,
    eta0: ArrayLike = (0.0, 0.0, 0.0),
    approach_time: float = 10.0,
    progress: bool = False,
) -> TurningCircleResult:
    """Turning-circle trial on the MuJoCo physics.

    The boat starts at ``eta0`` in the steady straight run at the forward thrust
    ``speed_command`` (from :func:`steady_surge_speed`), runs straight for ``approach_time``
    seconds, then the constant turning moment ``turn_command`` is applied through the thrusters
    (:func:`thruster_command`: bow thruster and VSPs as a couple, forward thrust unchanged) until
    the heading has changed by 540 deg (checked every 5 s of simulated time) or ``T`` seconds.

    Parameters
    ----------
    sim : Simulator or None
        Simulator to use (it is reset; its dt is used). None: a new one with dt = 0.01 s.
    speed_command : float
        Total forward VSP thrust X [N], 0 < X <= 2 vsp_max (0.15 N gives 0.20 m/s, the
        thesis' cruise speed; 1 N gives 0.58 m/s).
    turn_command : float
        Yaw moment [N m], non-zero; positive turns to starboard, negative to port.
    T : float
        Longest duration of the turn [s], > 0.
    eta0 : (3,) array_like
        Pose at the start of the approach [x_N m, y_E m, psi rad]; the approach course is psi.
    approach_time : float
        Straight run before the execute [s], >= 0.
    progress : bool
        Print a progress line to stderr.

    Returns
    -------
    TurningCircleResult

    Raises
    ------
    ParameterError
        Bad inputs, a command beyond the thrust limits, or a turn that did not reach 540 deg
        within ``T``.
    """
    checks.positive(speed_command, "speed_command", "N")
    _nonzero("turn_command", turn_command, "N m")
    T = checks.positive(T, "T", "s")
    approach_time = checks.non_negative(approach_time, "approach_time", "s")
    sim, own = _check_sim(sim)
    try:
        u_turn = thruster_command(speed_command, turn_command, sim.thrust_matrix, sim.limits)
        parts = _approach(sim, eta0, speed_command, approach_time)
        t_ex, psi0 = sim.time, float(sim.eta[2])
        side = 1 if turn_command > 0 else -1
        target = 3.0 * math.pi

        def done(chunk: SimResult) -> bool:
            return bool(side * (chunk.eta[-1, 2] - psi0) >= target)

        def line(chunk: SimResult) -> str:
            deg = math.degrees(side * (chunk.eta[-1, 2] - psi0))
            return f"turning circle: heading change {deg:6.1f} / 540 deg  (t = {chunk.t[-1]:6.1f} s)"

        parts += _run_until(sim, lambda t, e, n: u_turn, T, done, line if progress else None)
    finally:
        if own:
            sim.close()
    res = _concat(parts)
    reached = math.degrees(side * (res.eta[-1, 2] - psi0))
    if reached < 540.0:
        raise ParameterError(
            f"T = {T!r} s is too short: the heading changed only {reached:.1f} deg of the 540 deg a "
            f"turning circle needs (turn_command = {turn_command!r} N m)"
        )
    figures = turning_figures(res.t, res.eta, res.nu, t_ex, direction=side)
    return TurningCircleResult(
        sim=res,
        figures=figures,
        t_execute=t_ex,
        speed_command=float(speed_command),
        turn_command=float(turn_command),
        u_turn=u_turn,
    )


@dataclass(frozen=True)
class ZigZagResult:
    """A zig-zag trial: the run, its inputs and its figures.

    Attributes
    ----------
    sim : SimResult
        Approach and zig-zag, times from 0 (the approach start); ``sim.tau[:, 2]`` is the
        'rudder' moment history.
    figures : ZigZagFigures
    t_execute : float
        Time of the first 'rudder' execute [s].
    speed_command : float
        Total forward VSP thrust [N].
    delta : float
        'Rudder': the yaw moment of the thruster couple [N m], first applied with this sign.
    """

    sim: SimResult
    figures: ZigZagFigures
    t_execute: float
    speed_command: float
    delta: float

    def summary(self) -> str:
        """A few human-readable lines with units."""
        f = self.figures
        ps = math.degrees(f.psi_switch)
        return "\n".join(
            [
                f"Zig-zag {abs(self.delta):.3g} N m / {ps:.0f} deg (yaw moment of the thruster couple, "
                f"first to {'starboard' if f.direction > 0 else 'port'}), forward thrust {self.speed_command:.3g} N",
                f"  initial turning time {_fmt(f.initial_turning_time, '.2f', 's')}, period {_fmt(f.period, '.2f', 's')}",
                f"  1st overshoot {_fmt(f.first_overshoot_deg, '.2f', 'deg')} "
                f"({_fmt(f.first_overshoot, '.4f', 'rad')}) at {_fmt(f.time_first_overshoot, '.2f', 's')}",
                f"  2nd overshoot {_fmt(f.second_overshoot_deg, '.2f', 'deg')} "
                f"({_fmt(f.second_overshoot, '.4f', 'rad')}) at {_fmt(f.time_second_overshoot, '.2f', 's')}",
            ]
        )

    def to_dict(self) -> dict:
        """Inputs and figures (for JSON)."""
        return {
            "speed_command_N": self.speed_command,
            "delta_N_m": self.delta,
            "t_execute_s": self.t_execute,
            **self.figures.to_dict(),
        }


def zigzag(
    sim: Simulator | None = None,
    delta: float = 0.3,
    psi_switch_deg: float = 10.0,
    speed_command: float = 0.15,
    T: float = 300.0,
    *,
    eta0: ArrayLike = (0.0, 0.0, 0.0),
    approach_time: float = 10.0,
    progress: bool = False,
) -> ZigZagResult:
    """Zig-zag trial (the 10/10 or 20/20 manoeuvre) on the MuJoCo physics.

    The 'rudder' is a yaw moment of size ``|delta|`` [N m] made by a thruster couple (see
    :func:`thruster_command`): the bow thruster pushes to starboard with F = delta / 0.8449 m
    and each VSP adds -F/2 to its lateral component, so there is no net side force; the VSPs'
    forward components keep the forward thrust ``speed_command``. After a straight approach in the steady state, the 'rudder' is put to
    ``delta`` (sign = side); whenever the heading deviation from the course at execute passes
    ``±psi_switch_deg`` in the direction of the turn, the 'rudder' is reversed. The decision is
    taken at every time step, so a reversal lags the crossing by less than one step. The run
    ends after the third reversal (or at ``T``).

    Parameters
    ----------
    sim : Simulator or None
        Simulator to use (it is reset). None: a new one with dt = 0.01 s.
    delta : float
        'Rudder' yaw moment [N m], non-zero; positive = first to starboard.
    psi_switch_deg : float
        Switching heading deviation [deg], in (0, 90); 10 and 20 are the standard trials.
    speed_command : float
        Total forward VSP thrust X [N], 0 < X <= 2 vsp_max.
    T : float
        Longest duration after execute [s], > 0.
    eta0 : (3,) array_like
        Pose at the start of the approach [x_N m, y_E m, psi rad].
    approach_time : float
        Straight run before the execute [s], >= 0.
    progress : bool
        Print a progress line to stderr.

    Returns
    -------
    ZigZagResult

    Raises
    ------
    ParameterError
        Bad inputs, a command beyond the thrust limits, or a trial that did not reach its third
        reversal within ``T`` (for example a 'rudder' too weak to check the yaw).
    """
    delta = _nonzero("delta", delta, "N m")
    ps_deg = checks.real(psi_switch_deg, "psi_switch_deg", "deg")
    if not 0.0 < ps_deg < 90.0:
        raise ParameterError(f"psi_switch_deg must be in (0, 90) deg, got {psi_switch_deg!r}")
    checks.positive(speed_command, "speed_command", "N")
    T = checks.positive(T, "T", "s")
    approach_time = checks.non_negative(approach_time, "approach_time", "s")
    ps = math.radians(ps_deg)
    side = 1 if delta > 0 else -1
    sim, own = _check_sim(sim)
    try:
        n_max = max_turn_moment(speed_command, sim.thrust_matrix, sim.limits)
        if abs(delta) > n_max * (1.0 + 1e-12):
            raise ParameterError(
                f"delta = {delta!r} N m exceeds the thrust limits at speed_command = {speed_command!r} N: "
                f"the thruster couple gives at most {n_max:.4f} N m"
            )
        u_port_stbd = {
            s: thruster_command(speed_command, s * abs(delta), sim.thrust_matrix, sim.limits) for s in (1, -1)
        }
        parts = _approach(sim, eta0, speed_command, approach_time)
        t_ex, psi0 = sim.time, float(sim.eta[2])
        state = {"rudder": side, "reversals": 0}

        def u_fn(t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
            e = side * (eta[2] - psi0)
            rudder = state["rudder"] * side  # +1: towards the first side
            if (rudder > 0 and e >= ps) or (rudder < 0 and e <= -ps):
                state["rudder"] = -state["rudder"]
                state["reversals"] += 1
            return u_port_stbd[state["rudder"]]

        def done(chunk: SimResult) -> bool:
            return state["reversals"] >= 3

        def line(chunk: SimResult) -> str:
            return f"zig-zag: {state['reversals']} / 3 reversals  (t = {chunk.t[-1]:6.1f} s)"

        parts += _run_until(sim, u_fn, T, done, line if progress else None)
    finally:
        if own:
            sim.close()
    res = _concat(parts)
    figures = zigzag_figures(res.t, res.eta[:, 2], ps, t_ex, direction=side)
    if not figures.complete:
        raise ParameterError(
            f"zig-zag not complete after T = {T!r} s: {len(figures.switch_times)} of 3 'rudder' reversals "
            f"(delta = {delta!r} N m may be too weak to check the yaw of this directionally unstable "
            "hull; increase delta or T)"
        )
    return ZigZagResult(sim=res, figures=figures, t_execute=t_ex, speed_command=float(speed_command), delta=delta)
