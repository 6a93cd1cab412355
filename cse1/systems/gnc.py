"""The full GNC loop on the MuJoCo physics (thesis 2.2, 6.5).

One way, each block at its own rate::

    world (TS) -> planner (BINN, COLREGs regions, hybrid A*; every update_interval)
               -> Bézier path generator (a new path when the planner replans)
               -> backstepping on the observer's estimates (every step, 1/h)
               -> allocation -> MuJoCo thrusters (+ the bias and a current, if any)
               -> GNSS/compass measurements (measurement_rate) -> passive observer
               -> (back to the controller and the planner)

The controller sees only the observer's estimates (eta_hat, nu_hat, b_hat); the planner sees
eta_hat and the TS. Modes of the planner (:mod:`cse1.guidance.planner`): "path" follows the Bézier path
through the plan's WPs; "dp" holds the boat on its path (v_d = 0: the update law stops s at
the closest point and the controller holds it there); "evade" follows a straight path along
the evasion heading; "done" holds position at the target.

Disturbances on the MuJoCo boat: the constant bias b of (3.2.1) in {n} (6.5.1: [0.3, 0.1,
0.02] N, N, N m) and, optionally, an ocean current (3.1.2, :mod:`cse1.physics.current`), which the
controller does not know: the observer's b_hat takes it up.

The generator (Table 6.5.1/6.5.2): "pragmatic" ((5.2.9)-(5.2.10)), "optimal" ((5.2.11) by
brute force over N_ss candidates, the thesis' optimal approach) or "slsqp" ((5.2.11) refined by
scipy). :func:`compare_generators` runs a scenario with several and tabulates the KPIs.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from cse1 import checks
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

#: Length [m] of the straight leg the loop builds to steer a heading (evade, stand on, give way):
#: a minute at the cruise speed, rebuilt when the heading changes or the leg runs out.
HEADING_LEG = 12.0

__all__ = ["GENERATORS", "GNCParams", "GNCLog", "compare_generators", "deviation_kpis", "run_gnc"]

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


def deviation_kpis(p, p_d, following) -> tuple[float, float]:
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
class GNCParams:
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
        b = np.asarray(self.bias, dtype=float)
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

    def replace(self, **changes) -> "GNCParams":
        """A copy with some fields changed (validated like a new instance)."""
        return replace(self, **changes)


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


def heading_leg(p0, psi0: float, psi1: float, radius: float, length: float | None = None, *,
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
    """Run a scenario with the full GNC loop on MuJoCo (see the module docstring).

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
    """
    from cse1.physics.sim import Simulator
    from cse1.systems.runner import _check_deadline, _deadline, make_run_log
    from cse1.systems.scenarios import Scenario, load

    wall0 = _time.perf_counter()
    if isinstance(scenario, str):
        scenario = load(scenario)
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario must be a Scenario or a name, got {type(scenario).__name__}")
    G = GNCParams() if params is None else params
    if not isinstance(G, GNCParams):
        raise ParameterError(f"params must be a GNCParams, got {type(G).__name__}")
    if seed is not None:
        scenario = scenario.replace(seed=seed)
    h = scenario.h
    F = G.follow
    bez = F.bezier.replace(method=GENERATORS[G.generator], min_leg=max(F.bezier.min_leg, G.min_leg))
    planner_params = _planner_params(scenario, G)
    world = scenario.world()
    rhp = RecedingHorizonPlanner(scenario.obstacles, scenario.cell, scenario.goal, planner_params)
    sim = Simulator(dt=h, current=G.current)
    sim.reset(eta=scenario.start, nu=(scenario.start_speed, 0.0, 0.0))
    alloc = Allocator(limits=sim.limits, params=F.allocation)
    sens = GNSSCompass(G.sigma_position, G.sigma_heading, G.measurement_rate, dropouts=G.dropouts, seed=scenario.seed)
    obs = PassiveObserver(gains=G.observer, eta0=scenario.start, check=False)  # checked by GNCParams
    obs.nu_hat[0] = scenario.start_speed  # underway at t = 0 (Scenario.start_speed)
    bias = np.array(G.bias)
    model = DesignModel.from_vessel(U=F.design_speed)
    T_end = scenario.T_max if T_max is None else checks.positive(T_max, "T_max", "s")
    deadline = _deadline(wall0, wall_timeout)
    check_every = max(1, round(1.0 / h))
    every = max(1, round(G.update_interval / h))
    n_max = int(math.ceil(T_end / h - 1e-9)) + 1
    n_ts = len(scenario.ships)

    T = np.empty(n_max)
    ETA, NU, EH, NH, BH, Y, ED, TAU, TAUA = (np.empty((n_max, 3)) for _ in range(9))
    U = np.empty((n_max, sim.limits.ctrlrange().shape[0]))
    PSI_D, U_D, S = np.empty(n_max), np.empty(n_max), np.empty(n_max)
    PIDX = np.empty(n_max, dtype=int)
    MODE = np.empty(n_max, dtype=object)
    TS = np.empty((n_max, n_ts, 3))
    RULES = np.empty((n_max, n_ts), dtype=object)
    plans = []
    paths: list = []
    build_times: list[float] = []
    ctl: ManeuveringController | None = None
    ctl_mode = ""  # what the current controller was built for: "path", a heading mode or "dp"
    ctl_heading = math.nan  # the heading of a heading mode's leg
    pidx = -1  # index in paths of the controller's path
    out = None
    tau_applied = np.zeros(3)
    times = dict.fromkeys(BLOCKS, 0.0)
    nan3 = np.full(3, np.nan)
    t_start_path = 0.0
    last_print = -math.inf
    perf = _time.perf_counter
    B_e = sim.thrust_matrix  # what the actuators give, as MuJoCo has them: tau = B_e u

    def new_controller(path: BezierPath, speed_fn, s0: float = 0.0) -> ManeuveringController:
        return ManeuveringController(path, speed_fn, model=model, gains=F.gains, s0=s0, s_max=path.s_max)

    def hold_speed(s, t):
        return 0.0, 0.0, 0.0

    def follow_params(ramp: float, arrival: float) -> PathFollowParams:
        return PathFollowParams(speed=F.speed, ramp_time=ramp, dt=h, gains=F.gains, bezier=bez,
                                allocation=F.allocation, arrival=arrival)

    underway = scenario.start_speed > 0.0  # no speed ramp on the first path
    k = 0
    try:
        while True:
            t = k * h
            eta, nu = sim.eta, sim.nu
            c0 = perf()
            y = sens.measure(t, eta)
            obs.update(y, tau_applied, h)
            eh, nh, bh = obs.eta_hat.copy(), obs.nu_hat.copy(), obs.b_hat.copy()
            c1 = perf()
            times["observer"] += c1 - c0
            ships = world.target_ships()
            if k % every == 0:
                c, s_ = math.cos(eh[2]), math.sin(eh[2])
                v_ne = (c * nh[0] - s_ * nh[1], s_ * nh[0] + c * nh[1])
                out = rhp.update(t, eh, v_ne, ships, world.velocities())
                plans.append(out)
                c2 = perf()
                times["planner"] += c2 - c1
                if out.mode == "path" and (ctl is None or ctl_mode != "path"
                                           or (out.replanned and "kept" not in out.reason)):
                    wps = np.vstack([eh[:2][None, :], out.waypoints])
                    try:
                        path = BezierPath.from_waypoints(wps, float(eh[2]), bez, on_infeasible="relax")
                    except Cse1Error:  # degenerate (e.g. a WP on top of the boat): keep the old path
                        path = None
                    if path is not None:
                        t_start_path = t
                        ctl = new_controller(path, speed_function(path, follow_params(0.0 if paths or underway else F.ramp_time,
                                                                                      F.arrival)))
                        ctl_mode = "path"
                        paths.append((t, path, "path"))
                        pidx = len(paths) - 1
                elif (out.mode in HEADING_MODES and out.heading is not None and out.speed > 0.0
                      and (ctl_mode != out.mode or abs(float(wrap_angle(out.heading - ctl_heading))) > 0.02
                           or ctl.s > ctl.path.s_max - 0.25)):
                    # steer the heading: a turn to it and a straight leg along it, rebuilt when it
                    # changes or runs out
                    wps = heading_leg(eh[:2], float(eh[2]), float(out.heading), G.heading_radius,
                                    min_chord=bez.min_leg)
                    path = BezierPath.from_waypoints(wps, float(eh[2]), bez, on_infeasible="relax")
                    t_start_path = t
                    # at the cruise speed, without the path's curvature cap: a manoeuvre by the
                    # rules alters the course, not the speed (17(a)(i), 8(b))
                    fp = follow_params(0.0, 1.0)
                    ctl = new_controller(path, path.speed_profile(fp.u_ref, fp.u_ref_dot))
                    ctl_mode, ctl_heading = out.mode, float(out.heading)
                    paths.append((t, path, out.mode))
                    pidx = len(paths) - 1
                elif ((out.mode in ("dp", "done") or (out.mode in HEADING_MODES and out.speed == 0.0))
                      and ctl is not None and ctl_mode != "dp"):
                    ctl = new_controller(ctl.path, hold_speed, s0=ctl.s)
                    ctl_mode = "dp"
                dt_gen = perf() - c2
                times["generator"] += dt_gen
                if ctl is not None and ctl_mode != "dp" and paths and paths[-1][0] == t:
                    build_times.append(dt_gen)
            c3 = perf()
            if ctl is None:
                tau = np.zeros(3)
                s_now = math.nan
            else:
                s_now = ctl.s
                tau = ctl.update(eh, nh, t - t_start_path, h, bh)
            c4 = perf()
            a = alloc(tau)
            c5 = perf()
            times["controller"] += c4 - c3
            times["allocation"] += c5 - c4
            T[k], ETA[k], NU[k], EH[k], NH[k], BH[k] = t, eta, nu, eh, nh, bh
            Y[k] = nan3 if y is None else y
            ED[k] = nan3 if ctl is None else ctl.reference
            S[k] = s_now
            PIDX[k] = pidx
            TAU[k], TAUA[k], U[k] = tau, a.tau_achieved, a.u
            MODE[k] = out.mode
            if ctl is not None and ctl.last is not None:
                PSI_D[k] = ED[k, 2]
                U_D[k] = ctl.last.s_dot * math.hypot(ctl.reference_s[0], ctl.reference_s[1])
            else:
                PSI_D[k], U_D[k] = eh[2], 0.0
            for m, sh in enumerate(ships):
                TS[k, m] = (sh.x, sh.y, sh.psi)
                RULES[k, m] = out.rules[m].value if m < len(out.rules) else "none"
            if progress and t - last_print >= 10.0:
                last_print = t
                print(f"\r  GNC {scenario.name} [{G.generator}]: t = {t:6.1f} s, mode {out.mode:5s}, "
                      f"paths {len(paths)}", end="", file=sys.stderr, flush=True)
            if out.mode == "done" or k + 1 >= n_max:
                break
            if k % check_every == 0:
                _check_deadline(deadline, wall_timeout, t)
            cb, sb = math.cos(eta[2]), math.sin(eta[2])
            tau_bias = np.array([cb * bias[0] + sb * bias[1], -sb * bias[0] + cb * bias[1], bias[2]])
            sim.step(tau=tau_bias, u=a.u)
            tau_applied = B_e @ a.u
            world.step(h)
            times["physics"] += perf() - c5
            k += 1
    finally:
        sim.close()
    if progress:
        print(file=sys.stderr)
    n = k + 1
    cut = lambda a: a[:n]  # noqa: E731
    MODE_s = cut(MODE).astype(str)
    RULES_s = cut(RULES).astype(str).reshape(n, n_ts)
    wall = perf() - wall0
    run = make_run_log(scenario, "gnc", cut(T), cut(ETA), cut(NU), cut(PSI_D), cut(U_D), MODE_s, cut(TS), RULES_s,
                       plans, replans=rhp.replans, planner=planner_params, update_every=every, wall_time=wall)
    return GNCLog(
        run=run, eta_hat=cut(EH), nu_hat=cut(NH), b_hat=cut(BH), y=cut(Y), eta_d=cut(ED), s=cut(S),
        path_index=cut(PIDX), tau=cut(TAU), tau_achieved=cut(TAUA), u=cut(U), paths=tuple(paths), params=G,
        u_max=tuple(float(v) for v in sim.limits.ctrlrange()[:, 1]), tau_max=alloc.axis_limits(),
        wall_time=wall, block_time={b: v / n for b, v in times.items()},
        build_time=float(np.mean(build_times)) if build_times else math.nan,
    )


def compare_generators(scenario, generators=("pragmatic", "optimal"), *, params: GNCParams | None = None,
                       seed: int | None = None, T_max: float | None = None,
                       progress: bool = False) -> dict[str, GNCLog]:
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
