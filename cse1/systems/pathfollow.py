"""Path following on the MuJoCo physics: Bézier path, backstepping, allocation, thrusters.

Thesis 6.5 without the observer (true state feedback; the observer is :mod:`cse1.navigation.observer`'s
job): waypoints -> :class:`cse1.guidance.bezier.BezierPath` (5.2) -> :class:`cse1.control.backstepping.
ManeuveringController` (5.3, App. B) -> :class:`cse1.control.allocation.Allocator` (App. C, within the
thruster limits) -> the five MuJoCo actuators of :class:`cse1.physics.sim.Simulator`. One way only; each
block is called with plain arrays.

:func:`follow_path` returns a :class:`PathFollowLog` with the KPIs of Table 6.5.2: path length,
time per path-generator call, maximum curvature, and the mean and maximum deviation (6.5.2) of
the track from the path; plus how often the commanded tau was out of the thrusters' reach.

Frames: {n} x North, y East, psi from North towards East; tau and u in {b} (x forward,
y starboard).
"""

from __future__ import annotations

import math
import sys
import time as _time
from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params, as_points
from cse1.control.allocation import AllocationParams, Allocator
from cse1.control.backstepping import BacksteppingGains, ManeuveringController
from cse1.errors import ParameterError
from cse1.guidance.bezier import BezierParams, BezierPath
from cse1.physics.design_model import DesignModel

__all__ = ["PathFollowParams", "PathFollowLog", "follow_path", "speed_function", "speed_scale"]


@dataclass(frozen=True)
class PathFollowParams(Params):
    """Settings of :func:`follow_path`.

    Parameters
    ----------
    speed : float, default 0.2  [m/s]
        Desired speed along the path U_ref (Table 6.4.1).
    ramp_time : float, default 15.0  [s]
        U_ref rises smoothly from 0 over this time (a boat at rest asked for 0.2 m/s at once
        needs more surge force than the VSPs have). 0: a step.
    dt : float, default 0.01  [s]
        Physics, controller and allocation step (DESIGN.md: 100 Hz).
    gains : BacksteppingGains
    bezier : BezierParams
    allocation : AllocationParams
    design_speed : float, default 0.0  [m/s]
        Speed at which the design model's D is taken (:meth:`DesignModel.from_vessel`).
    arrival : float, default 0.25  [-]
        Over the last path segment the speed is lowered smoothly to this fraction of U_ref
        (1: no slow-down). Along the path the speed is also capped where the thrusters could
        not follow the curvature (:func:`speed_scale`): on short legs the curvature changes
        over centimetres, and the yaw acceleration d kappa/dl U^2 needs more moment than the
        thrusters have at full speed.
    """

    speed: float = 0.2
    ramp_time: float = 15.0
    dt: float = 0.01
    gains: BacksteppingGains = field(default_factory=BacksteppingGains)
    bezier: BezierParams = field(default_factory=BezierParams)
    allocation: AllocationParams = field(default_factory=AllocationParams)
    design_speed: float = 0.0
    arrival: float = 0.25

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", checks.positive(self.speed, "PathFollowParams.speed", "m/s"))
        object.__setattr__(self, "ramp_time", checks.non_negative(self.ramp_time, "PathFollowParams.ramp_time", "s"))
        object.__setattr__(self, "dt", checks.positive(self.dt, "PathFollowParams.dt", "s"))
        object.__setattr__(self, "design_speed",
                           checks.non_negative(self.design_speed, "PathFollowParams.design_speed", "m/s"))
        a = checks.positive(self.arrival, "PathFollowParams.arrival", "-")
        if a > 1.0:
            raise ParameterError(f"PathFollowParams.arrival must be in (0, 1], got {self.arrival!r}")
        object.__setattr__(self, "arrival", a)
        for name, cls in (("gains", BacksteppingGains), ("bezier", BezierParams), ("allocation", AllocationParams)):
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"PathFollowParams.{name} must be a {cls.__name__}, got {getattr(self, name)!r}")

    def u_ref(self, t: float) -> float:
        """U_ref(t) [m/s]: a smooth (C1) ramp from 0 to ``speed`` over ``ramp_time``."""
        if self.ramp_time == 0.0 or t >= self.ramp_time:
            return self.speed
        x = max(t, 0.0) / self.ramp_time
        return self.speed * x * x * (3.0 - 2.0 * x)

    def u_ref_dot(self, t: float) -> float:
        """dU_ref/dt [m/s^2]."""
        if self.ramp_time == 0.0 or t >= self.ramp_time or t < 0.0:
            return 0.0
        x = t / self.ramp_time
        return self.speed * 6.0 * x * (1.0 - x) / self.ramp_time


@dataclass(frozen=True, eq=False)
class PathFollowLog:
    """A path-following run.

    Attributes
    ----------
    path : BezierPath
    waypoints : (N, 2) array
    t : (n,) array  [s]
    eta, nu : (n, 3) arrays
    s : (n,) array                 path parameter (2.2.4)
    tau : (n, 3) array             commanded by the controller (B.7) [N, N, N m]
    tau_achieved : (n, 3) array    produced by the allocated thrusters
    u : (n, 5) array               extended thruster commands [N]
    feasible : (n,) bool array     tau was within the thrusters' reach
    finished : bool                s reached the end of the path
    generator_time : float  [s]    wall time per path-generator call (eta_d and derivatives)
    control_time : float  [s]      wall time per controller + allocation step
    wall_time : float  [s]
    """

    path: BezierPath
    waypoints: np.ndarray
    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    s: np.ndarray
    tau: np.ndarray
    tau_achieved: np.ndarray
    u: np.ndarray
    feasible: np.ndarray
    finished: bool
    generator_time: float
    control_time: float
    wall_time: float

    def deviation(self):
        """(6.5.2): mean and max distance [m] of the track from the path (closest points)."""
        return self.path.deviation(self.eta[:, :2])

    def kpis(self) -> dict[str, float]:
        """Table 6.5.2 and thruster usage."""
        dev = self.deviation()
        kappa, _ = self.path.max_curvature()
        return {
            "path_length": float(self.path.length()),
            "generator_time_per_call": float(self.generator_time),
            "max_curvature": float(kappa),
            "mean_deviation": float(dev.mean),
            "max_deviation": float(dev.max),
            "infeasible_fraction": float(1.0 - np.mean(self.feasible)) if len(self.feasible) else 0.0,
            "control_time_per_step": float(self.control_time),
            "time": float(self.t[-1]) if len(self.t) else 0.0,
        }

    def summary(self) -> str:
        k = self.kpis()
        return (f"path {k['path_length']:.2f} m, max curvature {k['max_curvature']:.2f} 1/m; "
                f"deviation mean {1e3 * k['mean_deviation']:.1f} mm, max {1e3 * k['max_deviation']:.1f} mm; "
                f"tau out of reach {100 * k['infeasible_fraction']:.2f} % of steps; "
                f"{'finished' if self.finished else 'NOT finished'} at t = {k['time']:.1f} s; "
                f"generator {1e6 * k['generator_time_per_call']:.0f} us/call, "
                f"controller + allocation {1e6 * k['control_time_per_step']:.0f} us/step")


def speed_scale(path: BezierPath, P: PathFollowParams, vessel=None, limits=None):
    """The along-path speed scale g(s) in (0, 1] and its derivative g'(s) (callables).

    U(s, t) = U_ref(t) g(s), with g = min(1, U_cap(s) / U) where the thrusters can follow the
    path: a yaw moment J |d kappa / dl| U^2 (J = I_z - N_rdot) of at most half the largest
    yaw moment, and a side force m_v |kappa| U^2 (m_v = m - Y_vdot) of at most half the BT's;
    taken as the least value within 2 m of arc (so the boat slows down *before* a sharp bit),
    smoothed, and interpolated (C1). Over the last segment g also falls smoothly to
    ``P.arrival`` (the path ends with zero curvature at the target).
    """
    from scipy.interpolate import PchipInterpolator

    from cse1.physics.thrusters import ThrusterLimits
    from cse1.physics.vessel import VesselParams

    vp = VesselParams() if vessel is None else vessel
    lim = ThrusterLimits() if limits is None else limits
    J = vp.I_z - vp.N_rdot
    m_v = vp.m - vp.Y_vdot
    N_avail = 0.5 * (lim.bt_max * 0.3875 + 2 * lim.vsp_max * 0.055)  # couple of BT and VSPs, roughly
    Y_avail = 0.5 * lim.bt_max
    n_seg = int(round(path.s_max))
    per = 64
    s = np.linspace(0.0, path.s_max, n_seg * per + 1)
    ev = path.evaluate(s)
    ps = np.hypot(ev.eta_s[:, 0], ev.eta_s[:, 1])
    kappa = np.asarray(path.curvature(s), dtype=float)
    dk_dl = np.gradient(kappa, s) / np.maximum(ps, 1e-9)
    U = P.speed
    with np.errstate(divide="ignore"):
        cap = np.minimum(np.sqrt(N_avail / (J * np.maximum(np.abs(dk_dl), 1e-12))),
                         np.sqrt(Y_avail / (m_v * np.maximum(np.abs(kappa), 1e-12))))
    g = np.minimum(1.0, cap / U)
    # the least value within 2 m of arc ahead and behind
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (ps[1:] + ps[:-1]) * np.diff(s))])
    lo = np.searchsorted(arc, arc - 2.0)
    hi = np.searchsorted(arc, arc + 2.0, side="right")
    gmin = np.array([g[a:b].min() for a, b in zip(lo, hi)])
    k = max(1, per // 4)
    smooth = np.convolve(np.pad(gmin, k, mode="edge"), np.ones(2 * k + 1) / (2 * k + 1), mode="valid")
    g = smooth
    # arrival: a smooth step down to P.arrival over the last segment
    x = np.clip((s - (path.s_max - 1.0)) / 1.0, 0.0, 1.0)
    g = g * (1.0 - (1.0 - P.arrival) * x * x * (3.0 - 2.0 * x))
    f = PchipInterpolator(s, np.clip(g, 0.05, 1.0))
    return f, f.derivative()


def speed_function(path: BezierPath, P: PathFollowParams):
    """speed(s, t) -> (v_d, v_d^s, v_d^t): (2.2.6) with U = U_ref(t) g(s) (:func:`speed_scale`)."""
    base = path.speed_profile(P.u_ref, P.u_ref_dot)
    g, _ = speed_scale(path, P)
    s_max = path.s_max
    # g is a piecewise cubic (scipy PPoly); evaluated here in scalar arithmetic (the
    # controller's hot path: a scipy call costs ~30 us, this ~2 us)
    knots = [float(x) for x in g.x]
    coef = [tuple(float(c) for c in g.c[:, i]) for i in range(g.c.shape[1])]
    last = len(coef) - 1

    def speed(s: float, t: float):
        v, vs, vt = base(s, t)
        sc = min(max(float(s), 0.0), s_max)
        i = min(max(bisect_right(knots, sc) - 1, 0), last)
        x = sc - knots[i]
        c3, c2, c1, c0 = coef[i]
        gs = ((c3 * x + c2) * x + c1) * x + c0
        dgs = (3.0 * c3 * x + 2.0 * c2) * x + c1
        return gs * v, gs * vs + dgs * v, gs * vt

    return speed


def follow_path(
    waypoints: ArrayLike,
    psi0: float | None = None,
    *,
    params: PathFollowParams | None = None,
    occupancy: ArrayLike | None = None,
    cell: ArrayLike | None = None,
    sim=None,
    T_max: float | None = None,
    progress: bool = False,
) -> PathFollowLog:
    """Follow the Bézier path through ``waypoints`` with CSEI on MuJoCo (true state feedback).

    Parameters
    ----------
    waypoints : (N, 2) array  [m]
        The first is the start position (e.g. :attr:`cse1.guidance.hybrid_astar.PlanResult.waypoints`).
    psi0 : float, optional  [rad]
        Initial heading of the boat and of the path (default: along the first leg).
    params : PathFollowParams, optional
    occupancy, cell : optional
        A grid for the corridor breadth (5.2.8) from the distance to obstructed cells.
    sim : cse1.physics.sim.Simulator, optional
        The physics (default: a new one); it is reset to the start pose at rest.
    T_max : float, optional  [s]
        Longest simulated time (default: 3 x path length / speed + ramp).
    progress : bool
        A progress line on stderr.
    """
    from cse1.physics.sim import Simulator

    P = PathFollowParams() if params is None else params
    if not isinstance(P, PathFollowParams):
        raise ParameterError(f"params must be a PathFollowParams, got {type(P).__name__}")
    wps = as_points(waypoints, "waypoints")
    if len(wps) < 2:
        raise ParameterError(f"waypoints must hold a start and at least one WP, got {len(wps)} point(s)")
    if psi0 is None:
        d = wps[1] - wps[0]
        psi0 = math.atan2(d[1], d[0])
    psi0 = checks.real(psi0, "psi0", "rad")
    wall0 = _time.perf_counter()
    path = BezierPath.from_waypoints(wps, psi0, P.bezier, occupancy=occupancy, cell=cell)
    ctl = ManeuveringController(path, speed_function(path, P),
                                model=DesignModel.from_vessel(U=P.design_speed), gains=P.gains, s_max=path.s_max)
    own = sim is None
    sim = Simulator(dt=P.dt) if own else sim
    if not isinstance(sim, Simulator):
        raise ParameterError(f"sim must be a cse1.physics.sim.Simulator, got {type(sim).__name__}")
    sim.reset(eta=(float(wps[0, 0]), float(wps[0, 1]), psi0))
    alloc = Allocator(limits=sim.limits, params=P.allocation)
    if T_max is None:
        T_max = 3.0 * path.length() / P.speed + P.ramp_time + 10.0
    T_max = checks.positive(T_max, "T_max", "s")
    n_max = int(math.ceil(T_max / P.dt)) + 1
    T = np.empty(n_max)
    ETA = np.empty((n_max, 3))
    NU = np.empty((n_max, 3))
    S = np.empty(n_max)
    TAU = np.empty((n_max, 3))
    TAUA = np.empty((n_max, 3))
    U = np.empty((n_max, 5))
    FEAS = np.empty(n_max, dtype=bool)
    t_gen = t_ctl = 0.0
    k = 0
    try:
        while True:
            eta, nu = sim.eta, sim.nu
            c0 = _time.perf_counter()
            path.evaluate(ctl.s)  # the path generator's output (cached for the controller)
            c1 = _time.perf_counter()
            tau = ctl.update(eta, nu, sim.time, P.dt)
            a = alloc(tau)
            c2 = _time.perf_counter()
            t_gen += c1 - c0
            t_ctl += c2 - c1
            T[k], ETA[k], NU[k], S[k], TAU[k] = sim.time, eta, nu, ctl.s, tau
            TAUA[k], U[k], FEAS[k] = a.tau_achieved, a.u, a.feasible
            k += 1
            if ctl.s >= path.s_max - 1e-9 or k >= n_max:
                break
            sim.step(u=a.u)
            if progress and k % 1000 == 0:
                print(f"\r  following the path: s = {ctl.s:5.2f} / {path.s_max:g}, t = {sim.time:6.1f} s",
                      end="", file=sys.stderr, flush=True)
    finally:
        if own:
            sim.close()
    if progress:
        print(file=sys.stderr)
    sl = slice(0, k)
    return PathFollowLog(
        path=path, waypoints=wps, t=T[sl], eta=ETA[sl], nu=NU[sl], s=S[sl], tau=TAU[sl], tau_achieved=TAUA[sl],
        u=U[sl], feasible=FEAS[sl], finished=bool(ctl.s >= path.s_max - 1e-9),
        generator_time=t_gen / max(k, 1), control_time=t_ctl / max(k, 1), wall_time=_time.perf_counter() - wall0,
    )
