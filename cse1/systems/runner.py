"""Run an encounter scenario: world, planner, LOS path following, vessel (thesis 6.4).

The loop of 6.4 ("simulations with LOS path-following control"), one way: world (TS) ->
planner (BINN, COLREGs regions, hybrid A*; every ``update_interval``) -> LOS (5.4) -> autopilot
-> vessel, every elementary step h (Table 6.4.1: 0.01 s). The vessel is CSEI on the MuJoCo
physics (``vessel="mujoco"``, :class:`cse1.control.autopilot.HeadingSpeedAutopilot`) or the
kinematic model (2.1.2) (``vessel="kinematic"``, :class:`cse1.physics.kinematic.KinematicVessel`).
:func:`run` (:class:`LOSLoop` on the skeleton :class:`ScenarioLoop`, shared with the GNC loop;
:func:`planner_params`) returns a :class:`RunLog`: time series, every planner decision, and the
outcome figures of :class:`RunOutcome` (reached, collisions, minimum distances, replans, time in
DP, traps). The loop and its log: ``docs/colregs.md``.
"""

from __future__ import annotations

import math
import sys
import time as _time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from cse1 import checks
from cse1.errors import ParameterError, RunTimeoutError
from cse1.guidance.colregs import Encounter
from cse1.guidance.los import LOSGuidance, LOSParams
from cse1.guidance.overlays import Overlays
from cse1.guidance.planner import HEADING_MODES, PlannerOutput, PlannerParams, RecedingHorizonPlanner
from cse1.physics.frames import wrap_angle

__all__ = ["RunLog", "RunOutcome", "ScenarioLoop", "LOSLoop", "make_run_log", "planner_params", "run", "VESSELS"]

#: Vessel models :func:`run` can drive.
VESSELS = ("mujoco", "kinematic")


@dataclass(frozen=True)
class RunOutcome:
    """Outcome figures of one run.

    Attributes
    ----------
    reached : bool
        The OS came within the radius of acceptance of the target.
    time : float  [s]
        Time of arrival (or the simulated time when it did not arrive).
    path_length : float  [m]
        Length of the OS track.
    collisions : tuple of int
        TS (indices) whose disk overlapped the OS disk (radius L/2) at any time.
    min_distance : tuple of float  [m]
        Smallest centre distance to each TS (the realised CPA).
    min_distance_time : tuple of float  [s]
        When it occurred.
    min_obstacle_clearance : float  [m]
        Smallest distance from the OS centre to a static obstacle cell (inf without any).
    replans : int
        Hybrid A* searches.
    plan_time_mean, plan_time_max : float  [s]
        Wall time per search.
    dp_time, evade_time : float  [s]
        Time spent holding position / evading.
    inside_region_time : float  [s]
        Time the OS spent inside an avoidance region (before the trap fix).
    trapped : bool
        The OS held position (DP) inside a region with no way out at some update: the thesis'
        failure (Fig. 6.4.10). The trap fix evades instead, so with it this stays False.
    no_way_out : int
        Planner updates at which the OS was inside a region (or TS disk) with no path out
        (situations the trap fix had to resolve by evading).
    wall_time : float  [s]
        Elapsed wall time of the run.
    """

    reached: bool
    time: float
    path_length: float
    collisions: tuple[int, ...]
    min_distance: tuple[float, ...]
    min_distance_time: tuple[float, ...]
    min_obstacle_clearance: float
    replans: int
    plan_time_mean: float
    plan_time_max: float
    dp_time: float
    evade_time: float
    inside_region_time: float
    trapped: bool
    no_way_out: int
    wall_time: float

    def as_dict(self) -> dict:
        """Plain types (for JSON)."""
        d = dict(self.__dict__)
        d["collisions"] = list(self.collisions)
        d["min_distance"] = list(self.min_distance)
        d["min_distance_time"] = list(self.min_distance_time)
        if math.isinf(d["min_obstacle_clearance"]):
            d["min_obstacle_clearance"] = None
        return d


@dataclass(frozen=True, eq=False)
class RunLog:
    """Everything one run produced.

    Attributes
    ----------
    scenario : cse1.systems.scenarios.Scenario
    vessel : str
    t : (n,) array  [s]
    eta : (n, 3) array  [m, m, rad]       OS pose in {n}
    nu : (n, 3) array  [m/s, m/s, rad/s]   OS body velocity
    psi_d, u_d : (n,) arrays  [rad, m/s]   the commands (LOS heading, speed)
    mode : (n,) array of str               planner mode at each sample
    ts : (n, k, 3) array                   TS poses (x, y, psi)
    rules : (n, k) array of str            active rule per TS (Encounter values)
    plans : tuple of PlannerOutput         every planner update
    outcome : RunOutcome
    """

    scenario: object
    vessel: str
    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    psi_d: np.ndarray
    u_d: np.ndarray
    mode: np.ndarray
    ts: np.ndarray
    rules: np.ndarray
    plans: tuple[PlannerOutput, ...]
    outcome: RunOutcome
    ts_radius: tuple[float, ...] = field(default=())

    # --------------------------------------------------------------------------------
    def plan_at(self, t: float) -> PlannerOutput | None:
        """The last planner update at or before ``t``."""
        times = np.array([p.t for p in self.plans])
        k = int(np.searchsorted(times, t + 1e-9, side="right")) - 1
        return self.plans[k] if k >= 0 else None

    def sample(self, t: float) -> int:
        """Index of the last sample at or before ``t``."""
        return max(0, int(np.searchsorted(self.t, t + 1e-9, side="right")) - 1)

    def overlays_at(self, t: float, *, detection: bool = True) -> Overlays:
        """The guidance picture at time ``t``: map, target, WP path, TS and tracks, R_d, regions."""
        from cse1.guidance.overlays import TargetShip

        sc = self.scenario
        k = self.sample(t)
        pl = self.plan_at(t)
        ships = tuple(
            TargetShip(float(x), float(y), float(wrap_angle(psi)), r, float(s.speed))
            for (x, y, psi), r, s in zip(self.ts[k], self.ts_radius, sc.ships)
        )
        stride = max(1, k // 400)
        tracks = tuple(self.ts[: k + 1 : stride, m, :2] for m in range(self.ts.shape[1]))
        wps = None
        if pl is not None and len(pl.path):
            wps = np.vstack([pl.origin[None, :], pl.path])
        return Overlays(
            obstacles=sc.obstacles,
            cell=sc.cell,
            target=sc.goal,
            waypoints=wps,
            track=self.eta[: k + 1 : stride, :2],
            target_ships=ships,
            target_ship_tracks=tracks,
            detection_radius=sc.detection_radius if detection else None,
            avoidance_regions=tuple(r.corners() for r in pl.regions) if pl is not None else (),
        )

    def relative(self, m: int) -> np.ndarray:
        """OS position in the frame {t} of TS ``m`` at every sample, (n, 2) [m].

        x_t along the TS heading, y_t to its starboard: x_t < 0 is astern of the TS, y_t < 0
        on its port side.
        """
        if not 0 <= m < self.ts.shape[1]:
            raise ParameterError(f"m must be a TS index in [0, {self.ts.shape[1]}), got {m!r}")
        d = self.eta[:, :2] - self.ts[:, m, :2]
        c, s = np.cos(self.ts[:, m, 2]), np.sin(self.ts[:, m, 2])
        return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])

    def closest_approach(self, m: int) -> dict:
        """The closest approach to TS ``m``: time, distance, and on which sides the ships passed.

        Returns a dict with ``t`` [s], ``distance`` [m], ``ts_side`` ("port"/"starboard": the
        side of the TS the OS is on), ``os_side`` (the side of the OS the TS is on, from the
        relative bearing beta of the TS at that instant).
        """
        rel = self.relative(m)
        dist = np.hypot(rel[:, 0], rel[:, 1])
        k = int(np.argmin(dist))
        d = self.ts[k, m, :2] - self.eta[k, :2]
        beta = float(wrap_angle(math.atan2(d[1], d[0]) - self.eta[k, 2]))
        return {
            "t": float(self.t[k]),
            "distance": float(dist[k]),
            "ts_side": "port" if rel[k, 1] < 0 else "starboard",
            "os_side": "port" if beta < 0 else "starboard",
            "beta": beta,
        }

    def track_crossings(self, m: int, within: float | None = None) -> list[tuple[float, float]]:
        """Where the OS crossed the track line of TS ``m``: (t [s], x_t [m]) at each crossing.

        The track line is the TS's own x_t axis (its course through its position); x_t < 0
        means the OS crossed astern of the TS (Rule 15 for a give-way OS), > 0 ahead of it.
        Only crossings within ``within`` metres of the TS count (default: the detection
        radius; ``math.inf``: all).
        """
        rel = self.relative(m)
        radius = self.scenario.detection_radius if within is None else within
        near = np.hypot(rel[:, 0], rel[:, 1]) <= radius
        sign = np.sign(rel[:, 1])
        idx = np.flatnonzero((sign[1:] * sign[:-1] < 0) & near[1:])
        return [(float(self.t[i + 1]), float(rel[i + 1, 0])) for i in idx]

    def rule_changes(self) -> list[tuple[float, int, str]]:
        """(t, TS index, new rule) each time a TS's active rule changes."""
        out = []
        for m in range(self.rules.shape[1]):
            col = self.rules[:, m]
            idx = np.flatnonzero(col[1:] != col[:-1]) + 1
            out += [(float(self.t[i]), m, str(col[i])) for i in idx]
        return sorted(out)

    def summary(self) -> str:
        """A few lines of outcome figures."""
        o = self.outcome
        sc = self.scenario
        lines = [
            f"scenario {sc.name!r} on the {self.vessel} vessel: "
            + (f"target reached at t = {o.time:.1f} s" if o.reached else f"target NOT reached (t = {o.time:.1f} s)"),
            f"  path length {o.path_length:.2f} m; replans {o.replans}, planner {1e3 * o.plan_time_mean:.1f} ms mean"
            f" / {1e3 * o.plan_time_max:.1f} ms max per call; DP {o.dp_time:.1f} s, evading {o.evade_time:.1f} s",
        ]
        for m, s in enumerate(sc.ships):
            rules = sorted({str(r) for r in self.rules[:, m]} - {"none"})
            lines.append(
                f"  TS {m} {s.name or ''}: min distance {o.min_distance[m]:.2f} m at t = {o.min_distance_time[m]:.1f} s"
                f" (safe {sc.safe_distance:.2f} m); rules {', '.join(rules) or 'none'}"
                + ("; COLLISION" if m in o.collisions else "")
            )
        clear = "inf" if math.isinf(o.min_obstacle_clearance) else f"{o.min_obstacle_clearance:.2f} m"
        lines.append(f"  obstacle clearance {clear}; inside a region {o.inside_region_time:.1f} s "
                     f"(no way out at {o.no_way_out} updates); trapped: {'yes' if o.trapped else 'no'}; "
                     f"wall time {o.wall_time:.1f} s")
        return "\n".join(lines)

    def snapshot_times(self, n: int = 3) -> list[float]:
        """Instants for snapshots: first TS detection, closest approach, arrival (Figs. 6.4.4-6.4.8)."""
        t_end = float(self.t[-1])
        marks = []
        active = np.flatnonzero(np.any(self.rules != Encounter.NONE.value, axis=1)) if self.rules.size else []
        if len(active):
            marks.append(float(self.t[active[0]]))
        if self.outcome.min_distance_time:
            marks.append(min(self.outcome.min_distance_time, key=lambda x: abs(x - 0.5 * t_end)))
        marks.append(t_end)
        marks = sorted(set(round(m, 2) for m in marks))
        while len(marks) < n:
            gaps = np.diff([0.0] + marks)
            i = int(np.argmax(gaps))
            lo = 0.0 if i == 0 else marks[i - 1]
            marks.insert(i, round(0.5 * (lo + marks[i]), 2))
        return [min(max(m, float(self.t[0])), t_end) for m in marks[:n]]

    def plot(self, snapshot_times=None):
        """Snapshots like Figs. 6.4.4-6.4.8 (a matplotlib Figure)."""
        from cse1.viz.plots import plot_scenario_snapshots

        times = self.snapshot_times() if snapshot_times is None else list(snapshot_times)
        return plot_scenario_snapshots(self.t, self.eta, self.overlays_at, times)


# ------------------------------------------------------------------------------------------
# vessels
# ------------------------------------------------------------------------------------------


class _MujocoVessel:
    """CSEI on MuJoCo, steered by the heading/speed autopilot."""

    def __init__(self, start, dt: float, u0: float = 0.0):
        from cse1.control.autopilot import HeadingSpeedAutopilot
        from cse1.physics.sim import Simulator

        self.sim = Simulator(dt=dt)
        self.sim.reset(eta=start, nu=(u0, 0.0, 0.0))
        self.ap = HeadingSpeedAutopilot(self.sim)
        self.dt = dt

    @property
    def eta(self) -> np.ndarray:
        return self.sim.eta

    @property
    def nu(self) -> np.ndarray:
        return self.sim.nu

    def velocity(self) -> np.ndarray:
        return self.sim.eta_dot[:2]

    def step(self, psi_d: float, u_d: float) -> None:
        sim = self.sim
        sim.step(u=self.ap(sim.eta, sim.nu, psi_d, u_d, self.dt))

    def close(self) -> None:
        self.sim.close()


class _KinematicVessel:
    """The kinematic model (2.1.2)."""

    def __init__(self, start, dt: float, u0: float = 0.0):
        from cse1.physics.kinematic import KinematicVessel

        self.v = KinematicVessel(eta0=start, dt=dt, u0=u0)
        self.dt = dt

    @property
    def eta(self) -> np.ndarray:
        return np.asarray(self.v.eta, dtype=float)

    @property
    def nu(self) -> np.ndarray:
        return np.asarray(self.v.nu, dtype=float)

    def velocity(self) -> np.ndarray:
        e, n = self.eta, self.nu
        return np.array([n[0] * math.cos(e[2]), n[0] * math.sin(e[2])])

    def step(self, psi_d: float, u_d: float) -> None:
        self.v.step(psi_d, u_d)

    def close(self) -> None:
        pass


def planner_params(scenario) -> PlannerParams:
    """The planner's parameters for a scenario: its speed, acceptance, detection radius and safe
    distance; a rule is released beyond max(4 L, safe distance), where the compliance evaluator
    ends the encounter (:class:`cse1.systems.compliance.ComplianceParams`)."""
    from cse1.guidance.colregs import ColregsParams
    from cse1.physics.vessel import LENGTH

    clear = max(4 * LENGTH, scenario.safe_distance)
    colregs = ColregsParams(detection_radius=scenario.detection_radius, clear_range=min(clear, 0.9 * scenario.detection_radius),
                            rearm_distance=max(scenario.safe_distance, 1e-3))
    return PlannerParams(speed=scenario.speed, acceptance=scenario.acceptance, colregs=colregs,
                         safe_distance=scenario.safe_distance)


def _deadline(wall0: float, wall_timeout: float | None) -> float:
    """The perf_counter time at which a run with ``wall_timeout`` [s] must stop (inf: never)."""
    if wall_timeout is None:
        return math.inf
    return wall0 + checks.positive(wall_timeout, "wall_timeout", "s")


def _check_deadline(deadline: float, wall_timeout: float | None, t: float) -> None:
    if _time.perf_counter() > deadline:
        raise RunTimeoutError(f"the run exceeded its wall_timeout of {wall_timeout!r} s at simulated t = {t:.1f} s")


def _obstacle_clearance(points: np.ndarray, rects: np.ndarray) -> float:
    """Smallest distance [m] from any point (n, 2) to any closed rectangle (m, 4: x0, y0, x1, y1)."""
    if rects.shape[0] == 0 or points.shape[0] == 0:
        return math.inf
    best = math.inf
    for a in range(0, points.shape[0], 2000):
        p = points[a:a + 2000, None, :]
        dx = np.maximum(np.maximum(rects[None, :, 0] - p[..., 0], p[..., 0] - rects[None, :, 2]), 0.0)
        dy = np.maximum(np.maximum(rects[None, :, 1] - p[..., 1], p[..., 1] - rects[None, :, 3]), 0.0)
        best = min(best, float(np.min(np.hypot(dx, dy))))
    return best


def run(
    scenario,
    vessel: Literal["mujoco", "kinematic"] = "mujoco",
    seed: int | None = None,
    *,
    planner: PlannerParams | None = None,
    los: LOSParams | None = None,
    update_interval: float = 0.5,
    T_max: float | None = None,
    progress: bool = False,
    wall_timeout: float | None = None,
) -> RunLog:
    """Simulate a scenario with the receding-horizon planner and LOS path following.

    Parameters
    ----------
    scenario : cse1.systems.scenarios.Scenario or str
        A scenario, or the name / file path :func:`cse1.systems.scenarios.load` accepts.
    vessel : {"mujoco", "kinematic"}
        CSEI on the MuJoCo physics with the heading/speed autopilot, or the kinematic model
        (2.1.2).
    seed : int, optional
        Seed of the random TS motion (default: the scenario's).
    planner : PlannerParams, optional
        Default: ``PlannerParams(speed=scenario.speed, acceptance=scenario.acceptance)`` with
        the scenario's detection radius.
    los : LOSParams, optional
        Default: ``LOSParams(acceptance=scenario.acceptance)``.
    update_interval : float, default 0.5  [s]
        Time between planner updates (rounded to whole steps h).
    T_max : float, optional  [s]
        Longest simulated time (default: the scenario's).
    progress : bool
        Print a progress line to stderr.
    wall_timeout : float, optional  [s]
        Give up after this much wall-clock time (checked every simulated second).

    Returns
    -------
    RunLog

    Raises
    ------
    ParameterError, ScenarioError
        Bad arguments or an unknown scenario.
    RunTimeoutError
        The run took longer than ``wall_timeout``.

    Examples
    --------
    >>> log = run("head_on", vessel="kinematic")        # the thesis' head-on encounter (6.4.3)
    >>> cpa = log.closest_approach(0)
    >>> log.outcome.reached, cpa["ts_side"], bool(cpa["distance"] > 2.0)   # port to port, clear
    (True, 'port', True)
    """
    return LOSLoop(scenario, vessel, seed, planner=planner, los=los, update_interval=update_interval, T_max=T_max,
                   wall_timeout=wall_timeout).run(progress)


class ScenarioLoop:
    """The skeleton of a closed loop on a scenario, shared by :class:`LOSLoop` and
    :class:`cse1.systems.gnc.GNCLoop`: time k h, the planner every ``every`` steps, one sample
    recorded per step, a progress line every 10 s of simulated time, the wall-clock deadline
    checked every simulated second, and the run over once the planner is "done" or at T_max.

    A subclass sets ``h``, ``n_max``, ``every`` and ``out`` (the planner's last output) and
    implements :meth:`_blocks` (sense, plan, follow and record sample k), :meth:`_advance`
    (the physics and the world one step), :meth:`_close`, :meth:`_progress_line` and
    :meth:`log`.
    """

    def _start(self, scenario, seed, T_max, wall_timeout):
        """The scenario (loaded, reseeded) and the clocks; returns the scenario."""
        from cse1.systems.scenarios import Scenario, load

        self.wall0 = _time.perf_counter()
        if isinstance(scenario, str):
            scenario = load(scenario)
        if not isinstance(scenario, Scenario):
            raise ParameterError(f"scenario must be a cse1.systems.scenarios.Scenario or a name, got {type(scenario).__name__}")
        if seed is not None:
            scenario = scenario.replace(seed=seed)
        self.scenario, self.h = scenario, scenario.h
        self.T_end = scenario.T_max if T_max is None else checks.positive(T_max, "T_max", "s")
        self.wall_timeout, self.deadline = wall_timeout, _deadline(self.wall0, wall_timeout)
        self.check_every = max(1, round(1.0 / self.h))
        self.n_max = int(math.ceil(self.T_end / self.h - 1e-9)) + 1
        self.k, self.done, self.out, self.plans = 0, False, None, []
        self._last_print = -math.inf
        return scenario

    def step(self, progress: bool = False) -> bool:
        """One step h; False once the run is over (its last sample recorded, the physics not
        advanced)."""
        if self.done:
            return False
        k = self.k
        t = k * self.h
        self._blocks(k, t)
        if progress and t - self._last_print >= 10.0:
            self._last_print = t
            print("\r  " + self._progress_line(t), end="", file=sys.stderr, flush=True)
        if self.out.mode == "done" or k + 1 >= self.n_max:
            self.done = True
            return False
        if k % self.check_every == 0:
            _check_deadline(self.deadline, self.wall_timeout, t)
        self._advance()
        self.k = k + 1
        return True

    def run(self, progress: bool = False):
        """Step until the run is over and return :meth:`log` (the vessel closed after)."""
        try:
            while self.step(progress):
                pass
        finally:
            self._close()
        if progress:
            print(file=sys.stderr)
        return self.log()

    def _blocks(self, k: int, t: float) -> None:
        raise NotImplementedError

    def _advance(self) -> None:
        raise NotImplementedError

    def _close(self) -> None:
        raise NotImplementedError

    def _progress_line(self, t: float) -> str:
        raise NotImplementedError

    def log(self):
        raise NotImplementedError


class LOSLoop(ScenarioLoop):
    """The receding-horizon planner with LOS path following on the kinematic or the MuJoCo
    vessel (:func:`run`): the planner every ``update_interval``, LOS and the heading/speed
    references every step. Parameters as :func:`run`."""

    def __init__(self, scenario, vessel: str = "mujoco", seed: int | None = None, *,
                 planner: PlannerParams | None = None, los: LOSParams | None = None, update_interval: float = 0.5,
                 T_max: float | None = None, wall_timeout: float | None = None) -> None:
        if vessel not in VESSELS:
            raise ParameterError(f"vessel must be one of {VESSELS}, got {vessel!r}")
        scenario = self._start(scenario, seed, T_max, wall_timeout)
        self.every = max(1, round(checks.positive(update_interval, "update_interval", "s") / self.h))
        if planner is None:
            planner = planner_params(scenario)
        elif not isinstance(planner, PlannerParams):
            raise ParameterError(f"planner must be a PlannerParams, got {type(planner).__name__}")
        los_params = LOSParams(acceptance=scenario.acceptance) if los is None else los
        if not isinstance(los_params, LOSParams):
            raise ParameterError(f"los must be a LOSParams, got {type(los_params).__name__}")
        self.vessel, self.planner_params = vessel, planner
        self.world = scenario.world()
        self.planner = RecedingHorizonPlanner(scenario.obstacles, scenario.cell, scenario.goal, planner)
        self.guidance = LOSGuidance(los_params)
        vessel_cls = _MujocoVessel if vessel == "mujoco" else _KinematicVessel
        self.boat = vessel_cls(scenario.start, self.h, scenario.start_speed)
        n, n_ts = self.n_max, len(scenario.ships)
        self.T, self.ETA, self.NU = np.empty(n), np.empty((n, 3)), np.empty((n, 3))
        self.PSI_D, self.U_D = np.empty(n), np.empty(n)
        self.MODE = np.empty(n, dtype=object)
        self.TS = np.empty((n, n_ts, 3))
        self.RULES = np.empty((n, n_ts), dtype=object)
        self.psi_d, self.u_d = float(scenario.start[2]), 0.0
        self._plan_id = None

    def _plan(self, t: float, eta: np.ndarray, ships) -> None:
        out = self.out = self.planner.update(t, eta, self.boat.velocity(), ships, self.world.velocities())
        self.plans.append(out)
        if out.mode == "path":
            # hand the follower the forwarded WPs whenever they change (a new plan, or the
            # planner moved on to the next WP of the current one)
            key = (out.segment_start.tobytes(), out.waypoints.tobytes())
            if key != self._plan_id:
                self.guidance.set_path(out.waypoints, out.segment_start)
                self._plan_id = key
        else:
            self._plan_id = None

    def _references(self, eta: np.ndarray) -> None:
        """The heading and speed references of the planner's mode (LOS on a path)."""
        out, U = self.out, self.scenario.speed
        if out.mode == "path":
            self.psi_d = self.guidance.update(eta[:2]).psi_d
            err = float(wrap_angle(self.psi_d - eta[2]))
            self.u_d = U * max(0.25, math.cos(err)) if self.vessel == "mujoco" else U
        elif out.mode in HEADING_MODES:
            self.psi_d, self.u_d = float(out.heading), float(out.speed)
        else:  # dp, done: hold heading, stop
            self.psi_d = float(out.heading) if out.heading is not None else float(eta[2])
            self.u_d = 0.0

    def _blocks(self, k: int, t: float) -> None:
        eta, nu = self.boat.eta, self.boat.nu
        ships = self.world.target_ships()
        if k % self.every == 0:
            self._plan(t, eta, ships)
        self._references(eta)
        out = self.out
        self.T[k], self.ETA[k], self.NU[k], self.PSI_D[k], self.U_D[k], self.MODE[k] = (
            t, eta, nu, self.psi_d, self.u_d, out.mode)
        for m, s in enumerate(ships):
            self.TS[k, m] = (s.x, s.y, s.psi)
            self.RULES[k, m] = out.rules[m].value if m < len(out.rules) else "none"

    def _advance(self) -> None:
        self.boat.step(self.psi_d, self.u_d)
        self.world.step(self.h)

    def _close(self) -> None:
        self.boat.close()

    def _progress_line(self, t: float) -> str:
        return f"{self.scenario.name}: t = {t:6.1f} s, mode {self.out.mode:5s}, replans {self.planner.replans}"

    def log(self) -> RunLog:
        """The :class:`RunLog` of the steps run so far."""
        n, n_ts = self.k + 1, len(self.scenario.ships)
        T, ETA, NU, PSI_D, U_D, MODE, TS, RULES = (
            a[:n] for a in (self.T, self.ETA, self.NU, self.PSI_D, self.U_D, self.MODE, self.TS, self.RULES))
        return make_run_log(self.scenario, self.vessel, T, ETA, NU, PSI_D, U_D, MODE.astype(str), TS,
                            RULES.astype(str).reshape(n, n_ts), self.plans, replans=self.planner.replans,
                            planner=self.planner_params, update_every=self.every,
                            wall_time=_time.perf_counter() - self.wall0)


def make_run_log(scenario, vessel: str, T, ETA, NU, PSI_D, U_D, MODE, TS, RULES, plans, *, replans: int,
                 planner: PlannerParams, update_every: int, wall_time: float) -> RunLog:
    """A :class:`RunLog` with its :class:`RunOutcome` from the sampled signals of a run.

    Shared by :func:`run` and the full GNC loop (:func:`cse1.systems.gnc.run_gnc`): ``T`` (n,) [s],
    ``ETA``/``NU`` (n, 3), ``PSI_D``/``U_D`` (n,) commands, ``MODE`` (n,) str, ``TS`` (n, k, 3),
    ``RULES`` (n, k) str, ``plans`` every planner update (each ``update_every`` samples).
    """
    n = len(T)
    n_ts = TS.shape[1]
    h = scenario.h
    every = update_every
    radii = tuple(s.radius for s in scenario.ships)
    obs_idx = np.argwhere(scenario.obstacles)
    dX, dY = scenario.cell
    rects = np.column_stack([obs_idx[:, 0] * dX, obs_idx[:, 1] * dY, (obs_idx[:, 0] + 1) * dX,
                             (obs_idx[:, 1] + 1) * dY]) if len(obs_idx) else np.zeros((0, 4))
    # outcome figures ---------------------------------------------------------------------
    os_r = planner.os_radius
    step_len = np.hypot(*np.diff(ETA[:, :2], axis=0).T) if n > 1 else np.zeros(0)
    dists = np.hypot(TS[:, :, 0] - ETA[:, None, 0], TS[:, :, 1] - ETA[:, None, 1]) if n_ts else np.zeros((n, 0))
    collisions = tuple(int(m) for m in range(n_ts) if np.any(dists[:, m] <= os_r + radii[m]))
    min_d = tuple(float(dists[:, m].min()) for m in range(n_ts))
    min_t = tuple(float(T[int(np.argmin(dists[:, m]))]) for m in range(n_ts))
    clearance = _obstacle_clearance(ETA[:, :2], rects)
    times = [p.plan_time for p in plans if p.replanned]
    dt_mode = np.diff(T, append=T[-1])
    inside = np.zeros(n, dtype=bool)
    for p in plans:
        i0 = int(round(p.t / h))
        inside[i0:i0 + every] = p.inside_region
    outcome = RunOutcome(
        reached=bool(MODE[-1] == "done"),
        time=float(T[-1]),
        path_length=float(step_len.sum()),
        collisions=collisions,
        min_distance=min_d,
        min_distance_time=min_t,
        min_obstacle_clearance=float(clearance),
        replans=replans,
        plan_time_mean=float(np.mean(times)) if times else 0.0,
        plan_time_max=float(np.max(times)) if times else 0.0,
        dp_time=float(dt_mode[MODE == "dp"].sum()),
        evade_time=float(dt_mode[MODE == "evade"].sum()),
        inside_region_time=float(dt_mode[inside].sum()),
        trapped=any(p.trapped for p in plans),
        no_way_out=sum(p.no_way_out for p in plans),
        wall_time=wall_time,
    )
    return RunLog(scenario=scenario, vessel=vessel, t=T, eta=ETA, nu=NU, psi_d=PSI_D, u_d=U_D, mode=MODE,
                  ts=TS, rules=RULES, plans=tuple(plans), outcome=outcome, ts_radius=radii)

