"""The full GNC loop on the MuJoCo physics (thesis 2.2, 6.5).

One way, each block at its own rate: world (TS) -> planner (BINN, COLREGs regions, hybrid A*;
every update_interval) -> Bézier path generator (a new path when the planner replans) ->
backstepping on the observer's estimates (every step) -> allocation -> MuJoCo thrusters (+ the
bias and a current, if any) -> GNSS/compass measurements -> passive observer -> back to the
controller and the planner. The controller sees only eta_hat, nu_hat, b_hat; the planner
eta_hat and the TS. The disturbances are the bias b of (3.2.1) in {n} (6.5.1) and optionally a
current (3.1.2, :mod:`cse1.physics.current`), which b_hat takes up. :func:`run_gnc` runs a
scenario (:class:`GNCParams`, :class:`GNCLoop`; log :class:`GNCLog` with the KPIs of Table 6.5.2
and (6.5.2), :func:`deviation_kpis`); :func:`compare_generators` runs several of
:data:`GENERATORS` ("pragmatic" (5.2.9)-(5.2.10), "optimal" (5.2.11) by brute force, "slsqp").
Planner modes ("path", "dp", "evade", "done"), rates, measured KPIs: ``docs/gnc.md``.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.control.allocation import Allocator
from cse1.control.backstepping import ManeuveringController
from cse1.errors import Cse1Error, ParameterError
from cse1.guidance.bezier import BezierPath
from cse1.guidance.planner import HEADING_MODES, PlannerParams, RecedingHorizonPlanner
from cse1.navigation.observer import GNSSCompass, ObserverGains, PassiveObserver, gain_conditions
from cse1.physics.design_model import DesignModel
from cse1.physics.frames import wrap_angle
from cse1.physics.vessel import R_MIN
from cse1.systems.pathfollow import PathFollowParams, speed_function
from cse1.systems.runner import ScenarioLoop

#: Length [m] of the straight leg the loop builds to steer a heading (evade, stand on, give way):
#: a minute at the cruise speed, rebuilt when the heading changes or the leg runs out.
HEADING_LEG = 12.0

__all__ = ["GENERATORS", "GNCParams", "GNCLog", "GNCLoop", "compare_generators", "deviation_kpis", "run_gnc"]

#: Path generators by name -> :class:`cse1.guidance.bezier.BezierParams` ``method``.
GENERATORS = {"pragmatic": "pragmatic", "optimal": "brute", "slsqp": "slsqp"}

#: The thesis' Table 6.5.2 (pragmatic, optimal): path length [m], computation time [s],
#: max curvature [1/m], average and max deviation [m].
THESIS_TABLE_6_5_2 = {
    "path_length": (59.4, 59.3),
    "generator_time": (7.9e-5, 2.7e-4),
    "max_curvature": (0.45, 0.72),
    "mean_deviation": (0.065, 0.065),
    "max_deviation": (0.21, 0.22),
}

BLOCKS = ("observer", "planner", "generator", "controller", "allocation", "physics")


def deviation_kpis(p: ArrayLike, p_d: ArrayLike, following: ArrayLike) -> tuple[float, float]:
    """The deviation KPIs (6.5.2): mean and max of |p_d,k - p_k| [m] over the samples k where a
    path is followed (``following`` True and p_d finite).

    Parameters
    ----------
    p, p_d : (n, 2) arrays  [m]
        Positions of the OS and desired positions on the path, in {n}.
    following : (n,) bool array

    Returns
    -------
    (mean, max) : floats; (nan, nan) when no sample counts.
    """
    p = np.asarray(p, dtype=float)
    p_d = np.asarray(p_d, dtype=float)
    f = np.asarray(following, dtype=bool)
    if p.ndim != 2 or p.shape[1] != 2 or p_d.shape != p.shape or f.shape != (p.shape[0],):
        raise ParameterError(f"need p, p_d of shape (n, 2) and following of shape (n,), got {p.shape}, "
                             f"{p_d.shape}, {f.shape}")
    d = np.hypot(p_d[:, 0] - p[:, 0], p_d[:, 1] - p[:, 1])
    use = f & np.isfinite(d)
    if not use.any():
        return math.nan, math.nan
    return float(d[use].mean()), float(d[use].max())


@dataclass(frozen=True)
class GNCParams(Params):
    """Settings of :func:`run_gnc` (defaults: the thesis' 6.5 set-up where it gives one).

    Parameters
    ----------
    bias : (3,), default (0.3, 0.1, 0.02)  [N, N, N m] in {n}
        Constant bias force on the boat (3.2.1; 6.5.1).
    current : cse1.physics.current.Current or None
        Ocean current in the physics (3.1.2); None: still water.
    sigma_position, sigma_heading : float  [m], [rad]
        Measurement noise (6.5.1: 0.2 m, 0.5 deg).
    measurement_rate : float, default 100  [Hz]
    dropouts : sequence of (t_start, t_end)  [s]
        Intervals without measurements: the observer dead-reckons (3.3).
    update_interval : float, default 0.5  [s]
        Planner period.
    generator : {"pragmatic", "optimal", "slsqp"}
        Path generator (:data:`GENERATORS`; Table 6.5.1).
    min_leg : float, default 1.0  [m]
        WPs closer than this to the previous one (the boat's position first) are merged before
        a path is made (``BezierParams.min_leg``; the goal is always kept). The straight-line
        hybrid A* sometimes puts a WP on a cell edge and the next at a cell centre centimetres
        away, and the septic segment between them turns with a curvature of 10 1/m or more:
        the speed law then slows the boat to a crawl.
    heading_radius : float, default R_MIN = 1.5 L = 1.66  [m]
        Radius of the turn of a heading leg (:func:`heading_leg`: give way, stand on, evade):
        the hybrid A*'s smallest turn (4.2.7); a 35 deg alteration then becomes apparent
        (30 deg) about 6 s after it is ordered.
    follow : PathFollowParams
        Speed, ramp, gains and path-generator parameters (``follow.bezier``; its ``method`` is
        replaced by ``generator``, its ``dt`` by the scenario's step h).
    observer : ObserverGains
    check_observer : bool, default True
        Refuse observer gains that violate the stability conditions of 5.1 (ParameterError when
        the parameters are made). False runs them anyway, e.g. the thesis' gains
        (``ObserverGains.thesis()``, which fail two of them) to see what happens.
    planner : PlannerParams or None
        Default: from the scenario (speed, acceptance, detection radius).
    """

    bias: tuple = (0.3, 0.1, 0.02)
    current: object = None
    sigma_position: float = 0.2
    sigma_heading: float = math.radians(0.5)
    measurement_rate: float = 100.0
    dropouts: tuple = ()
    update_interval: float = 0.5
    generator: str = "pragmatic"
    min_leg: float = 1.0
    heading_radius: float = R_MIN
    follow: PathFollowParams = field(default_factory=PathFollowParams)
    observer: ObserverGains = field(default_factory=ObserverGains)
    check_observer: bool = True
    planner: PlannerParams | None = None

    def __post_init__(self) -> None:
        try:
            b = np.asarray(self.bias, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"GNCParams.bias must be 3 finite numbers, got {self.bias!r}") from None
        if b.shape != (3,) or not np.all(np.isfinite(b)):
            raise ParameterError(f"GNCParams.bias must be 3 finite numbers, got {self.bias!r}")
        object.__setattr__(self, "bias", tuple(float(v) for v in b))
        object.__setattr__(self, "update_interval", checks.positive(self.update_interval, "update_interval", "s"))
        object.__setattr__(self, "measurement_rate", checks.positive(self.measurement_rate, "measurement_rate", "Hz"))
        object.__setattr__(self, "sigma_position", checks.non_negative(self.sigma_position, "sigma_position", "m"))
        object.__setattr__(self, "sigma_heading", checks.non_negative(self.sigma_heading, "sigma_heading", "rad"))
        object.__setattr__(self, "min_leg", checks.positive(self.min_leg, "GNCParams.min_leg", "m"))
        object.__setattr__(self, "heading_radius", checks.positive(self.heading_radius, "GNCParams.heading_radius", "m"))
        if self.generator not in GENERATORS:
            raise ParameterError(f"GNCParams.generator must be one of {tuple(GENERATORS)}, got {self.generator!r}")
        for name, cls in (("follow", PathFollowParams), ("observer", ObserverGains)):
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"GNCParams.{name} must be a {cls.__name__}, got {getattr(self, name)!r}")
        if self.check_observer:
            bad = [k for k, ok in gain_conditions(self.observer).items() if not ok]
            if bad:
                raise ParameterError(f"GNCParams.observer violates the stability conditions of 5.1: {bad} "
                                     "(check_observer=False runs it anyway)")
        if self.planner is not None and not isinstance(self.planner, PlannerParams):
            raise ParameterError(f"GNCParams.planner must be a PlannerParams or None, got {self.planner!r}")
        if self.current is not None:
            from cse1.physics.current import Current

            if not isinstance(self.current, Current):
                raise ParameterError(f"GNCParams.current must be a cse1.physics.current.Current or None, got {self.current!r}")
        try:
            drop = tuple((float(a), float(c)) for a, c in self.dropouts)
        except (TypeError, ValueError):
            raise ParameterError(f"GNCParams.dropouts must be (t_start, t_end) pairs, got {self.dropouts!r}") from None
        object.__setattr__(self, "dropouts", drop)


@dataclass(frozen=True, eq=False)
class GNCLog:
    """A GNC run: true and estimated states, measurements, references, commands, modes, KPIs.

    Attributes
    ----------
    run : cse1.systems.runner.RunLog
        The planner-level log (true eta, nu, commanded heading/speed, modes, TS, rules, every
        planner update, outcome figures: reach, CPA, clearance, replans, traps); also gives
        :meth:`overlays_at`, snapshots and the encounter geometry (``run.closest_approach``,
        ``run.track_crossings``).
    eta_hat, nu_hat, b_hat : (n, 3)
        Observer estimates (b_hat in {n}).
    y : (n, 3)
        Measurements (NaN where none: between samples or in a dropout).
    eta_d : (n, 3)
        Desired pose on the path at the controller's s (NaN before the first path).
    s : (n,)
        Path parameter of the active path; ``path_index`` (n,) indexes :attr:`paths` (-1: none).
    tau, tau_achieved : (n, 3)
        Commanded generalised force and what the allocation achieves within the thrusters.
    u : (n, 5)
        Actuator commands (MuJoCo's ctrl).
    paths : tuple of (t, BezierPath, kind)
        Every path the generator made (kind "path" or "evade") and when.
    """

    run: object
    eta_hat: np.ndarray
    nu_hat: np.ndarray
    b_hat: np.ndarray
    y: np.ndarray
    eta_d: np.ndarray
    s: np.ndarray
    path_index: np.ndarray
    tau: np.ndarray
    tau_achieved: np.ndarray
    u: np.ndarray
    paths: tuple
    params: GNCParams
    u_max: tuple
    tau_max: tuple
    wall_time: float
    block_time: dict
    build_time: float
    _samples: dict = field(default_factory=dict, repr=False)  # caches: path samples, generator time

    # the planner-level signals, for convenience
    @property
    def scenario(self):
        return self.run.scenario

    @property
    def t(self) -> np.ndarray:
        return self.run.t

    @property
    def eta(self) -> np.ndarray:
        return self.run.eta

    @property
    def nu(self) -> np.ndarray:
        return self.run.nu

    @property
    def mode(self) -> np.ndarray:
        return self.run.mode

    @property
    def ts(self) -> np.ndarray:
        return self.run.ts

    @property
    def rules(self) -> np.ndarray:
        return self.run.rules

    @property
    def reached(self) -> bool:
        return self.run.outcome.reached

    @property
    def p_d(self) -> np.ndarray:
        return self.eta_d[:, :2]

    @property
    def generator(self) -> str:
        return self.params.generator

    # ------------------------------------------------------------------------------------
    def deviation(self) -> np.ndarray:
        """|p_d - p| at every sample [m] (6.5.2), NaN where no path is followed."""
        d = np.hypot(*(self.eta[:, :2] - self.eta_d[:, :2]).T)
        return np.where(self.mode == "path", d, np.nan)

    def path_length(self) -> float:
        """Length [m] of the generated path the boat was asked to follow: the trace of p_d while
        following a path (mode "path"), jumps at a replan excluded."""
        follow = (self.mode == "path") & np.isfinite(self.eta_d[:, 0])
        same = follow[1:] & follow[:-1] & (self.path_index[1:] == self.path_index[:-1])
        steps = np.hypot(*np.diff(self.eta_d[:, :2], axis=0).T)
        return float(steps[same].sum())

    def max_curvature(self) -> float:
        """Largest |kappa| [1/m] on the parts of the paths that were followed."""
        best = 0.0
        for i, (_, path, _) in enumerate(self.paths):
            used = self.s[(self.path_index == i) & (self.mode == "path")]
            if used.size == 0:
                continue
            lo, hi = float(used.min()), float(used.max())
            if hi <= lo:
                continue
            grid = np.linspace(lo, hi, max(16, int(256 * (hi - lo))))
            best = max(best, float(np.nanmax(np.abs(np.asarray(path.curvature(grid))))))
        return best

    def generator_time(self, n: int = 4000) -> float:
        """Mean wall time [s] of one path-generator call: eta_d and its s-derivatives to third
        order at one s (the thesis' "computation time", Table 6.5.2), timed on the s values of
        this run (up to ``n`` calls, the first one excluded)."""
        key = ("generator_time", n)
        if key in self._samples:  # measured once per log, so every report shows the same figure
            return self._samples[key]
        idx = np.flatnonzero(self.path_index >= 0)
        if idx.size < 2:
            return math.nan
        pick = idx[np.linspace(0, idx.size - 1, min(n, idx.size)).astype(int)]
        calls = [(self.paths[int(self.path_index[k])][1], float(self.s[k]) + 1e-12 * j) for j, k in enumerate(pick)]
        calls[0][0].evaluate(calls[0][1])
        t0 = _time.perf_counter()
        for path, s in calls[1:]:
            path.evaluate(min(s, path.s_max))
        self._samples[key] = (_time.perf_counter() - t0) / max(len(calls) - 1, 1)
        return self._samples[key]

    def observer_errors(self, settle: float = 30.0) -> dict:
        """RMS estimation errors after ``settle`` seconds: position [m], heading [rad],
        velocities (u, v, r) [m/s, m/s, rad/s], and the bias error at the end [N, N, N m]."""
        k = self.t >= min(settle, float(self.t[-1]))
        e_p = np.hypot(*(self.eta[k, :2] - self.eta_hat[k, :2]).T)
        e_psi = (self.eta[k, 2] - self.eta_hat[k, 2] + math.pi) % (2 * math.pi) - math.pi
        e_nu = self.nu[k] - self.nu_hat[k]
        b = np.asarray(self.params.bias)
        return {
            "position_rms": float(np.sqrt(np.mean(e_p ** 2))),
            "position_max": float(e_p.max()),
            "heading_rms": float(np.sqrt(np.mean(e_psi ** 2))),
            "velocity_rms": [float(v) for v in np.sqrt(np.mean(e_nu ** 2, axis=0))],
            "bias_final": [float(v) for v in self.b_hat[-1]],
            "bias_error_final": [float(v) for v in (self.b_hat[-1] - b)],
        }

    def thruster_usage(self) -> dict:
        """Mean |u_i| / u_max,i per actuator, the fraction of steps with an actuator at its limit,
        the fraction of steps where tau was out of reach, and the mean |tau_j| / tau_max,j."""
        umax = np.asarray(self.u_max)
        rel = np.abs(self.u) / umax
        out = np.any(np.abs(self.tau - self.tau_achieved) > 1e-6, axis=1)
        return {
            "mean_command": [float(v) for v in rel.mean(axis=0)],
            "saturated_fraction": float(np.mean(np.any(rel >= 1.0 - 1e-9, axis=1))),
            "infeasible_fraction": float(np.mean(out)),
            "mean_tau_fraction": [float(v) for v in (np.abs(self.tau_achieved) / np.asarray(self.tau_max)).mean(axis=0)],
        }

    def kpis(self) -> dict:
        """Table 6.5.2 (path length, generator time, max curvature, mean/max deviation (6.5.2))
        plus the planner outcome, observer errors, thruster usage and speed, as plain types."""
        mean_dev, max_dev = deviation_kpis(self.eta[:, :2], self.eta_d[:, :2], self.mode == "path")
        o = self.run.outcome
        wall_loop = sum(self.block_time.values()) * len(self.t)
        return {
            "generator": self.generator,
            "reached": bool(o.reached),
            "time": float(o.time),
            "path_length": self.path_length(),
            "generator_time": self.generator_time(),
            "max_curvature": self.max_curvature(),
            "mean_deviation": mean_dev,
            "max_deviation": max_dev,
            "track_length": float(o.path_length),
            "min_distance": list(o.min_distance),
            "safe_distance": float(self.scenario.safe_distance),
            "collisions": list(o.collisions),
            "min_obstacle_clearance": None if math.isinf(o.min_obstacle_clearance) else float(o.min_obstacle_clearance),
            "replans": int(o.replans),
            "paths": len(self.paths),
            "dp_time": float(o.dp_time),
            "evade_time": float(o.evade_time),
            "trapped": bool(o.trapped),
            "observer": self.observer_errors(),
            "thrusters": self.thruster_usage(),
            "path_build_time": float(self.build_time),
            "block_time_per_step": dict(self.block_time),
            "realtime_factor": float(o.time / wall_loop) if wall_loop > 0 else math.nan,
            "wall_time": float(self.wall_time),
        }

    def summary(self) -> str:
        """A few lines: outcome, Table 6.5.2 figures, observer and thrusters, speed."""
        k = self.kpis()
        ob, th = k["observer"], k["thrusters"]
        lines = [
            f"GNC {self.scenario.name!r} ({self.generator} generator): "
            + (f"target reached at t = {k['time']:.1f} s" if k["reached"] else f"target NOT reached (t = {k['time']:.1f} s)"),
            f"  path {k['path_length']:.2f} m, max curvature {k['max_curvature']:.2f} 1/m, deviation mean "
            f"{1e3 * k['mean_deviation']:.1f} mm / max {1e3 * k['max_deviation']:.1f} mm, generator "
            f"{1e6 * k['generator_time']:.0f} us/call",
            f"  observer: position {100 * ob['position_rms']:.1f} cm rms, heading {math.degrees(ob['heading_rms']):.2f} deg rms;"
            f" thrusters: tau out of reach {100 * th['infeasible_fraction']:.2f} % of steps",
        ]
        for m, s in enumerate(self.scenario.ships):
            lines.append(f"  TS {m} {s.name}: min distance {k['min_distance'][m]:.2f} m (safe {k['safe_distance']:.2f} m)")
        lines.append(f"  {k['realtime_factor']:.1f}x real time ({k['wall_time']:.1f} s wall)")
        return "\n".join(lines)

    def overlays_at(self, t: float, *, detection: bool = True):
        """The guidance picture at ``t`` (:meth:`cse1.systems.runner.RunLog.overlays_at`) with the active
        Bézier path, sampled densely."""
        ov = self.run.overlays_at(t, detection=detection)
        k = self.run.sample(t)
        i = int(self.path_index[k])
        if i < 0:
            return ov
        pts = self._samples.get(i)
        if pts is None:
            path = self.paths[i][1]
            pts = self._samples[i] = path.sample(max(40, 40 * path.n_segments)).eta[:, :2]
        return ov.replace(path=pts)

    def plot(self, snapshot_times=None):
        """Snapshots like Figs. 6.4.4-6.4.8 with the Bézier paths (a matplotlib Figure)."""
        from cse1.viz.plots import plot_scenario_snapshots

        times = self.run.snapshot_times() if snapshot_times is None else list(snapshot_times)
        return plot_scenario_snapshots(self.t, self.eta, self.overlays_at, times)


def heading_leg(p0: ArrayLike, psi0: float, psi1: float, radius: float, length: float | None = None, *,
                min_chord: float = 1.0) -> np.ndarray:
    """WPs [m] of the path that steers a heading: from ``p0`` (heading ``psi0``) along a circle to
    the heading ``psi1`` [rad], then straight for ``length`` (default :data:`HEADING_LEG`).

    The circle has ``radius`` [m], or more where the turn's chord would be shorter than
    ``min_chord`` [m] (the path generator merges WPs closer than its ``min_leg``). The turn's
    end E is a WP, and so is the point ``min_chord`` beyond it along ``psi1``: the bisector
    heading at E (7.2.1) is then 3/4 of the turn, and the path has turned fully one chord later
    (with E alone the bisector at E is half-way between the chord and ``psi1``, and the rest of
    the turn spreads over the whole straight leg: a slow, late alteration). Turns below 10 deg
    are a straight leg."""
    p0 = np.asarray(p0, dtype=float)
    d = float(wrap_angle(psi1 - psi0))
    leg = HEADING_LEG if length is None else length
    u1 = np.array([math.cos(psi1), math.sin(psi1)])
    if abs(d) < math.radians(10.0):
        return np.vstack([p0, p0 + leg * u1])
    r = max(float(radius), min_chord / (2.0 * math.sin(0.5 * abs(d))))
    side = math.copysign(1.0, d)  # + starboard
    centre = p0 + side * r * np.array([-math.sin(psi0), math.cos(psi0)])
    end = centre - side * r * np.array([-math.sin(psi1), math.cos(psi1)])
    after = end + min_chord * u1
    return np.vstack([p0, end, after, after + leg * u1])


def _planner_params(scenario, params: GNCParams) -> PlannerParams:
    if params.planner is not None:
        return params.planner
    # the planner forwards every remaining WP: the generator uses them all (bisector headings
    # need the WP after next, Fig. 7.2.1)
    from cse1.systems.runner import planner_params

    return planner_params(scenario).replace(forward=10_000)


def run_gnc(scenario, *, params: GNCParams | None = None, seed: int | None = None, T_max: float | None = None,
            progress: bool = False, wall_timeout: float | None = None) -> GNCLog:
    """Run a scenario with the full GNC loop on MuJoCo (see ``docs/gnc.md``).

    Parameters
    ----------
    scenario : cse1.systems.scenarios.Scenario or str
        A scenario or the name of a built-in (:func:`cse1.systems.scenarios.available`).
    params : GNCParams, optional
    seed : int, optional
        Overrides the scenario's seed (measurement noise, random TS).
    T_max : float, optional  [s]
        Overrides the scenario's time limit.
    progress : bool
        Print the simulated time on stderr as it runs.
    wall_timeout : float, optional  [s]
        Give up with :class:`cse1.errors.RunTimeoutError` after this much wall-clock time.

    Returns
    -------
    GNCLog

    Examples
    --------
    >>> log = run_gnc("gnc_crossing", T_max=1.0)       # the first second of 6.5's transit
    >>> len(log.t), log.kpis()["reached"]              # 100 Hz: 101 samples; the target is 60 m off
    (101, False)
    """
    return GNCLoop(scenario, params=params, seed=seed, T_max=T_max, wall_timeout=wall_timeout).run(progress)


class _Record:
    """The time series of one GNC run, preallocated for ``n`` steps."""

    def __init__(self, n: int, n_ts: int, n_u: int) -> None:
        self.T = np.empty(n)
        self.ETA, self.NU, self.EH, self.NH, self.BH, self.Y, self.ED, self.TAU, self.TAUA = (
            np.empty((n, 3)) for _ in range(9))
        self.U = np.empty((n, n_u))
        self.PSI_D, self.U_D, self.S = np.empty(n), np.empty(n), np.empty(n)
        self.PIDX = np.empty(n, dtype=int)
        self.MODE = np.empty(n, dtype=object)
        self.TS = np.empty((n, n_ts, 3))
        self.RULES = np.empty((n, n_ts), dtype=object)


class GNCLoop(ScenarioLoop):
    """The full GNC loop of one scenario on MuJoCo, each block at its own rate.

    :meth:`step` advances one physics step h: measurements and the observer (every step), the
    planner (every ``update_interval``), the path generator (when the planner's output asks for
    a new path), the controller and the allocation (every step), then the physics and the
    world. The guidance mode the controller follows is explicit state: ``mode`` is "" (no
    controller yet), "path", a heading mode of the planner ("evade", "stand_on", ...) or "dp"
    (holding the path's closest point). :meth:`run` steps until the target is reached or
    ``T_max``, and returns the :class:`GNCLog`. The skeleton is :class:`cse1.systems.runner.ScenarioLoop`'s.

    Parameters are those of :func:`run_gnc`.
    """

    def __init__(self, scenario, *, params: GNCParams | None = None, seed: int | None = None,
                 T_max: float | None = None, wall_timeout: float | None = None) -> None:
        from cse1.physics.sim import Simulator

        G = GNCParams() if params is None else params
        if not isinstance(G, GNCParams):
            raise ParameterError(f"params must be a GNCParams, got {type(G).__name__}")
        scenario = self._start(scenario, seed, T_max, wall_timeout)
        self.params = G
        F = G.follow
        self.bez = F.bezier.replace(method=GENERATORS[G.generator], min_leg=max(F.bezier.min_leg, G.min_leg))
        self.planner_params = _planner_params(scenario, G)
        self.world = scenario.world()
        self.planner = RecedingHorizonPlanner(scenario.obstacles, scenario.cell, scenario.goal, self.planner_params)
        self.sim = sim = Simulator(dt=self.h, current=G.current)
        sim.reset(eta=scenario.start, nu=(scenario.start_speed, 0.0, 0.0))
        self.alloc = Allocator(limits=sim.limits, params=F.allocation)
        self.sensors = GNSSCompass(G.sigma_position, G.sigma_heading, G.measurement_rate, dropouts=G.dropouts,
                                   seed=scenario.seed)
        self.observer = PassiveObserver(gains=G.observer, eta0=scenario.start, check=False)  # checked by GNCParams
        self.observer.nu_hat[0] = scenario.start_speed  # underway at t = 0 (Scenario.start_speed)
        self.bias = np.array(G.bias)
        self.model = DesignModel.from_vessel(U=F.design_speed)
        self.every = max(1, round(G.update_interval / self.h))
        self.rec = _Record(self.n_max, len(scenario.ships), sim.limits.ctrlrange().shape[0])
        self.B_e = sim.thrust_matrix  # what the actuators give, as MuJoCo has them: tau = B_e u
        self.underway = scenario.start_speed > 0.0  # no speed ramp on the first path
        # the guidance state the controller follows
        self.ctl: ManeuveringController | None = None
        self.mode = ""  # "", "path", a heading mode or "dp"
        self.heading = math.nan  # the heading of a heading mode's leg
        self.pidx = -1  # index in paths of the controller's path
        self.t_start_path = 0.0
        self.paths: list = []
        self.build_times: list[float] = []
        self.tau_applied = np.zeros(3)
        self.times = dict.fromkeys(BLOCKS, 0.0)
        self._u = self._c5 = None  # the thrust of this step, when its allocation ended

    # -- the blocks ------------------------------------------------------------------------------
    def _observe(self, t: float, eta: np.ndarray):
        y = self.sensors.measure(t, eta)
        self.observer.update(y, self.tau_applied, self.h)
        o = self.observer
        return y, o.eta_hat.copy(), o.nu_hat.copy(), o.b_hat.copy()

    def _plan(self, t: float, eh: np.ndarray, nh: np.ndarray, ships) -> None:
        c, s_ = math.cos(eh[2]), math.sin(eh[2])
        v_ne = (c * nh[0] - s_ * nh[1], s_ * nh[0] + c * nh[1])
        self.out = self.planner.update(t, eh, v_ne, ships, self.world.velocities())
        self.plans.append(self.out)

    def _new_controller(self, path: BezierPath, speed_fn, s0: float = 0.0) -> ManeuveringController:
        F = self.params.follow
        return ManeuveringController(path, speed_fn, model=self.model, gains=F.gains, s0=s0, s_max=path.s_max)

    def _follow_params(self, ramp: float, arrival: float) -> PathFollowParams:
        F = self.params.follow
        return PathFollowParams(speed=F.speed, ramp_time=ramp, dt=self.h, gains=F.gains, bezier=self.bez,
                                allocation=F.allocation, arrival=arrival)

    def _generate(self, t: float, eh: np.ndarray) -> None:
        """The path generator: a new Bézier path when the planner's output asks for one."""
        out = self.out
        if out.mode == "path" and (self.ctl is None or self.mode != "path"
                                   or (out.replanned and "kept" not in out.reason)):
            self._follow_plan(t, eh)
        elif (out.mode in HEADING_MODES and out.heading is not None and out.speed > 0.0
              and (self.mode != out.mode or abs(float(wrap_angle(out.heading - self.heading))) > 0.02
                   or self.ctl.s > self.ctl.path.s_max - 0.25)):
            self._steer_heading(t, eh)
        elif ((out.mode in ("dp", "done") or (out.mode in HEADING_MODES and out.speed == 0.0))
              and self.ctl is not None and self.mode != "dp"):
            self.ctl = self._new_controller(self.ctl.path, _hold_speed, s0=self.ctl.s)
            self.mode = "dp"

    def _follow_plan(self, t: float, eh: np.ndarray) -> None:
        """The path through the plan's WPs (kept as it is if the WPs make no path)."""
        wps = np.vstack([eh[:2][None, :], self.out.waypoints])
        try:
            path = BezierPath.from_waypoints(wps, float(eh[2]), self.bez, on_infeasible="relax")
        except Cse1Error:  # degenerate (e.g. a WP on top of the boat): keep the old path
            return
        F = self.params.follow
        self.t_start_path = t
        ramp = 0.0 if self.paths or self.underway else F.ramp_time
        self.ctl = self._new_controller(path, speed_function(path, self._follow_params(ramp, F.arrival)))
        self.mode = "path"
        self.paths.append((t, path, "path"))
        self.pidx = len(self.paths) - 1

    def _steer_heading(self, t: float, eh: np.ndarray) -> None:
        """A turn to the planner's heading and a straight leg along it, at the cruise speed
        without the path's curvature cap: a manoeuvre by the rules alters the course, not the
        speed (17(a)(i), 8(b))."""
        out = self.out
        wps = heading_leg(eh[:2], float(eh[2]), float(out.heading), self.params.heading_radius,
                          min_chord=self.bez.min_leg)
        path = BezierPath.from_waypoints(wps, float(eh[2]), self.bez, on_infeasible="relax")
        self.t_start_path = t
        fp = self._follow_params(0.0, 1.0)
        self.ctl = self._new_controller(path, path.speed_profile(fp.u_ref, fp.u_ref_dot))
        self.mode, self.heading = out.mode, float(out.heading)
        self.paths.append((t, path, out.mode))
        self.pidx = len(self.paths) - 1

    def _control(self, t: float, eh, nh, bh):
        if self.ctl is None:
            return np.zeros(3), math.nan
        s_now = self.ctl.s
        return self.ctl.update(eh, nh, t - self.t_start_path, self.h, bh), s_now

    def _record(self, k: int, t, eta, nu, y, eh, nh, bh, tau, s_now, a, ships) -> None:
        r, ctl, out = self.rec, self.ctl, self.out
        r.T[k], r.ETA[k], r.NU[k], r.EH[k], r.NH[k], r.BH[k] = t, eta, nu, eh, nh, bh
        r.Y[k] = _NAN3 if y is None else y
        r.ED[k] = _NAN3 if ctl is None else ctl.reference
        r.S[k] = s_now
        r.PIDX[k] = self.pidx
        r.TAU[k], r.TAUA[k], r.U[k] = tau, a.tau_achieved, a.u
        r.MODE[k] = out.mode
        if ctl is not None and ctl.last is not None:
            r.PSI_D[k] = r.ED[k, 2]
            r.U_D[k] = ctl.last.s_dot * math.hypot(ctl.reference_s[0], ctl.reference_s[1])
        else:
            r.PSI_D[k], r.U_D[k] = eh[2], 0.0
        for m, sh in enumerate(ships):
            r.TS[k, m] = (sh.x, sh.y, sh.psi)
            r.RULES[k, m] = out.rules[m].value if m < len(out.rules) else "none"

    def _blocks(self, k: int, t: float) -> None:
        perf, times = _time.perf_counter, self.times
        eta, nu = self.sim.eta, self.sim.nu
        c0 = perf()
        y, eh, nh, bh = self._observe(t, eta)
        c1 = perf()
        times["observer"] += c1 - c0
        ships = self.world.target_ships()
        if k % self.every == 0:
            self._plan(t, eh, nh, ships)
            c2 = perf()
            times["planner"] += c2 - c1
            self._generate(t, eh)
            dt_gen = perf() - c2
            times["generator"] += dt_gen
            if self.ctl is not None and self.mode != "dp" and self.paths and self.paths[-1][0] == t:
                self.build_times.append(dt_gen)
        c3 = perf()
        tau, s_now = self._control(t, eh, nh, bh)
        c4 = perf()
        a = self.alloc(tau)
        self._c5 = c5 = perf()
        times["controller"] += c4 - c3
        times["allocation"] += c5 - c4
        self._record(k, t, eta, nu, y, eh, nh, bh, tau, s_now, a, ships)
        self._eta, self._u = eta, a.u

    def _advance(self) -> None:
        """The physics (thrusters, the bias in {n}) and the world, one step h."""
        bias, eta, u = self.bias, self._eta, self._u
        cb, sb = math.cos(eta[2]), math.sin(eta[2])
        tau_bias = np.array([cb * bias[0] + sb * bias[1], -sb * bias[0] + cb * bias[1], bias[2]])
        self.sim.step(tau=tau_bias, u=u)
        self.tau_applied = self.B_e @ u
        self.world.step(self.h)
        self.times["physics"] += _time.perf_counter() - self._c5

    def _close(self) -> None:
        self.sim.close()

    def _progress_line(self, t: float) -> str:
        return f"GNC {self.scenario.name} [{self.params.generator}]: t = {t:6.1f} s, mode {self.out.mode:5s}, " \
               f"paths {len(self.paths)}"

    def log(self) -> GNCLog:
        """The :class:`GNCLog` of the steps run so far."""
        from cse1.systems.runner import make_run_log

        n, r, n_ts = self.k + 1, self.rec, len(self.scenario.ships)
        cut = lambda a: a[:n]  # noqa: E731
        MODE_s = cut(r.MODE).astype(str)
        RULES_s = cut(r.RULES).astype(str).reshape(n, n_ts)
        wall = _time.perf_counter() - self.wall0
        run = make_run_log(self.scenario, "gnc", cut(r.T), cut(r.ETA), cut(r.NU), cut(r.PSI_D), cut(r.U_D), MODE_s,
                           cut(r.TS), RULES_s, self.plans, replans=self.planner.replans, planner=self.planner_params,
                           update_every=self.every, wall_time=wall)
        return GNCLog(
            run=run, eta_hat=cut(r.EH), nu_hat=cut(r.NH), b_hat=cut(r.BH), y=cut(r.Y), eta_d=cut(r.ED), s=cut(r.S),
            path_index=cut(r.PIDX), tau=cut(r.TAU), tau_achieved=cut(r.TAUA), u=cut(r.U), paths=tuple(self.paths),
            params=self.params, u_max=tuple(float(v) for v in self.sim.limits.ctrlrange()[:, 1]),
            tau_max=self.alloc.axis_limits(), wall_time=wall,
            block_time={b: v / n for b, v in self.times.items()},
            build_time=float(np.mean(self.build_times)) if self.build_times else math.nan,
        )


_NAN3 = np.full(3, np.nan)


def _hold_speed(s, t):
    """v_d = 0: the update law stops s at the closest point (DP on the path)."""
    return 0.0, 0.0, 0.0


def compare_generators(
    scenario,
    generators: Sequence[Literal["pragmatic", "optimal", "slsqp"]] = ("pragmatic", "optimal"),
    *,
    params: GNCParams | None = None,
    seed: int | None = None,
    T_max: float | None = None,
    progress: bool = False,
) -> dict[str, GNCLog]:
    """Run ``scenario`` once per generator (same seed, same noise and disturbances): {name: GNCLog}.

    The KPIs of the logs side by side are Table 6.5.2 (:func:`cse1.systems.report.kpi_table`).
    """
    G = GNCParams() if params is None else params
    if not isinstance(G, GNCParams):
        raise ParameterError(f"params must be a GNCParams, got {type(G).__name__}")
    bad = [g for g in generators if g not in GENERATORS]
    if bad or not generators:
        raise ParameterError(f"generators must be a non-empty sequence of {tuple(GENERATORS)}, got {generators!r}")
    return {g: run_gnc(scenario, params=G.replace(generator=g), seed=seed, T_max=T_max, progress=progress)
            for g in generators}
