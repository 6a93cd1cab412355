"""The receding-horizon planner: BINN map, COLREGs rules, manoeuvres and hybrid A* in a moving world.

Thesis 4.2.1, 4.2.2, 4.2.5, 6.4. :class:`RecedingHorizonPlanner` is called at a fixed rate by
the loops (:func:`cse1.systems.runner.run`, :func:`cse1.systems.gnc.run_gnc`) with the OS pose and velocity and
the TS snapshots, and returns a :class:`PlannerOutput`: a mode (:data:`MODES`), the WPs to follow
or the heading and speed to steer, and why. One update runs named stages: the rule per TS
(:class:`cse1.guidance.colregs.EncounterTracker`), the map (obstacles, TS disks, avoidance regions, the
trap fix), the BINN landscape, the rules of the road (give way by a steady apparent alteration,
stand on by keeping course and speed, act when Rule 17(a)(ii) allows; :mod:`cse1.guidance.avoidance`),
then the route (hybrid A* from the current pose; replans on a reached WP, a blocked plan or a
change of rules; DP only where no TS threatens). Public: :data:`MODES`, :data:`HEADING_MODES`,
:data:`HULL_MARGIN`, :data:`APPARENT`, :class:`PlannerParams`, :class:`PlannerOutput`,
:class:`RecedingHorizonPlanner`. ``docs/colregs.md`` explains every stage and why.
Conventions: {n} x North, y East, psi from North towards East [rad]; ``grid[i, j]`` centred at
((i + 1/2) dX, (j + 1/2) dY).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import InputError, NonFiniteError, ParameterError, ShapeError
from cse1.guidance.avoidance import Duty, ManoeuvreParams, choose_manoeuvre, holds, predict
from cse1.guidance.binn import BINN, BINNParams
from cse1.guidance.colregs import (
    AvoidanceRegion,
    ColregsParams,
    Encounter,
    EncounterTracker,
    RegionParams,
    avoidance_region,
    beam_offsets,
    disk_cells,
    escape_corridor,
    geometry,
    point_cells,
)
from cse1.guidance.hybrid_astar import HybridAStarParams, plan, primitive_collides
from cse1.guidance.overlays import TargetShip
from cse1.physics.frames import wrap_angle
from cse1.physics.vessel import LENGTH

__all__ = ["MODES", "HEADING_MODES", "PlannerParams", "PlannerOutput", "RecedingHorizonPlanner"]

#: Planner modes: follow WPs; hold position; steer a heading (``PlannerOutput.heading`` at
#: ``PlannerOutput.speed``) to evade a TS or act as the stand-on vessel, to stand on (keep
#: course and speed), to give way, or to turn away from a target inside the turning circle
#: before approaching it; target reached.
MODES = ("path", "dp", "evade", "stand_on", "give_way", "approach", "done")
#: Clearance [m] the planner's searches keep from obstructed cells (``HybridAStarParams.contact_tol``):
#: a quarter of the hull length, so that the path follower's hull (not only its centre) stays
#: off the cells at a corner.
HULL_MARGIN = LENGTH / 4
#: The alteration of heading since the onset [rad] before a give-way manoeuvre may end: the
#: 30 deg of "readily apparent" (Rule 8(b), cse1.systems.compliance) and 3 deg for the heading loop.
APPARENT = math.radians(33.0)
#: The modes in which the OS steers ``PlannerOutput.heading`` at ``PlannerOutput.speed``.
HEADING_MODES = ("evade", "stand_on", "give_way", "approach")

_RULES_WITH_REGION = (
    Encounter.HEAD_ON,
    Encounter.GIVE_WAY,
    Encounter.OVERTAKING_PORT,
    Encounter.OVERTAKING_STARBOARD,
)


_OVERTAKING = (Encounter.OVERTAKING_PORT, Encounter.OVERTAKING_STARBOARD)


def _with_region(rules) -> tuple:
    """The rules that shape the map (stand-on and none do not: keep course and speed)."""
    return tuple(r if r in _RULES_WITH_REGION else Encounter.NONE for r in rules)


@dataclass(frozen=True)
class PlannerParams(Params):
    """Parameters of the receding-horizon planner.

    Parameters
    ----------
    speed : float, default 0.2  [m/s]
        Cruise speed U of the OS (Table 6.4.1); sizes the regions.
    acceptance : float, default 0.5  [m]
        Radius of acceptance r of WPs and the target (Table 6.4.1, (5.4.3)).
    primitives, heuristic : str
        Hybrid A* variant (4.2.2); default "straight" / "neural" (6.4.2 used straight-line
        primitives; 6.5 "straight-line expansions with neural heuristics").
    forward : int, default 1
        How many WPs of each plan are handed to the path follower (the thesis: 1).
    replan_on_waypoint : bool, default True
        Replan when the first forwarded WP is reached (the thesis' loop).
    replan_interval : float or None, default None  [s]
        Replan at least this often (None: only on the triggers in ``docs/colregs.md``).
    binn_mode : {"steady", "evolve"}
        "steady" (the thesis, 4.2.1): at each update the network is iterated from its last
        state to the steady state (quasi-static between updates; with the default mu = 1 the
        steady state is unique, so the warm start changes only the cost). "evolve": (4.1.1)
        is integrated for the time between updates only, so the map lags a moving TS.
    rules_of_the_road : bool, default True
        The rules-of-the-road stage (``docs/colregs.md``, "Manoeuvres"): give way by a steady,
        apparent alteration of course, stand on by keeping course and speed, act when Rule
        17(a)(ii) allows. ``False`` gives the thesis' planner, in which the avoidance regions
        and hybrid A* alone shape the path (with ``RegionParams(escape=False)``: its trap,
        Fig. 6.4.10).
    fallback : bool, default True
        When the search fails, try the other primitive set, then the straight line to the
        target if it is free. (Fixed-length straight primitives often cannot reach a target
        1.5 m from two map edges: every child leaves the map or lands in a closed cell.)
    direct_range : float, default 10.0  [m]
        Within this distance of the target, a free straight line to it is taken without a
        search (the last approach; fixed-length primitives otherwise loop around a target
        they overshoot; 10 m: after a manoeuvre the OS may come back to the target from any side). 0
        disables it. The line is handed to the follower from where the OS is at every update
        (``segment_start``), so a line-of-sight follower steers straight at the target.
    keep_margin : float, default 1.0  [m]
        Hysteresis of the receding horizon: when a WP is reached and the rest of the current
        plan is still free, a new plan replaces it only if it is shorter than the rest by more
        than this margin (replanning from a slightly different pose must not flip the route;
        a blocked plan or a change of rules always replans).
    evade_distance : float, default 2 L = 2.21  [m]
        Margin added to the two disks for the DP threat test (``docs/colregs.md``, 7): a stopped
        OS evades a TS whose CPA with it would be closer than the two radii plus this.
    threat_horizon : float, default 60.0  [s]
        How far ahead the DP threat test looks (time to that CPA). Long, because a stopped
        OS needs time to turn and gather way: with 25 s a slow TS (0.1 m/s) crossing onto a
        stopped OS was evaded only 2.6 m away, too late.
    os_radius : float, default L / 2  [m]
        Radius of the OS disk (collisions, threat test).
    safe_distance : float, default 2 L = 2.21  [m]
        The distance to keep to every TS (the scenario's); the manoeuvres aim at this plus L.
    manoeuvre : ManoeuvreParams
        The candidate alterations of course and their prediction (:mod:`cse1.guidance.avoidance`).
    binn, colregs, regions, astar
        Parameters of the blocks (defaults: :class:`~cse1.guidance.binn.BINNParams`,
        :class:`~cse1.guidance.colregs.ColregsParams`, :class:`~cse1.guidance.colregs.RegionParams`,
        :class:`~cse1.guidance.hybrid_astar.HybridAStarParams` with ``goal_radius = acceptance`` and
        ``contact_tol =`` :data:`HULL_MARGIN`).
    """

    speed: float = 0.2
    acceptance: float = 0.5
    primitives: str = "straight"
    heuristic: str = "neural"
    forward: int = 1
    replan_on_waypoint: bool = True
    replan_interval: float | None = None
    binn_mode: str = "steady"
    fallback: bool = True
    rules_of_the_road: bool = True
    direct_range: float = 10.0
    keep_margin: float = 1.0
    evade_distance: float = 2 * LENGTH
    threat_horizon: float = 60.0
    os_radius: float = LENGTH / 2
    safe_distance: float = 2 * LENGTH
    manoeuvre: ManoeuvreParams = field(default_factory=ManoeuvreParams)
    binn: BINNParams = field(default_factory=BINNParams)
    colregs: ColregsParams = field(default_factory=ColregsParams)
    regions: RegionParams = field(default_factory=RegionParams)
    astar: HybridAStarParams | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", checks.positive(self.speed, "PlannerParams.speed", "m/s"))
        object.__setattr__(self, "acceptance", checks.positive(self.acceptance, "PlannerParams.acceptance", "m"))
        if self.primitives not in ("straight", "kinematic"):
            raise ParameterError(f"PlannerParams.primitives must be 'straight' or 'kinematic', got {self.primitives!r}")
        if self.heuristic not in ("euclidean", "neural"):
            raise ParameterError(f"PlannerParams.heuristic must be 'euclidean' or 'neural', got {self.heuristic!r}")
        if isinstance(self.forward, bool) or not isinstance(self.forward, (int, np.integer)) or self.forward < 1:
            raise ParameterError(f"PlannerParams.forward must be a positive integer, got {self.forward!r}")
        if not isinstance(self.replan_on_waypoint, bool):
            raise ParameterError(f"PlannerParams.replan_on_waypoint must be True or False, got {self.replan_on_waypoint!r}")
        if self.replan_interval is not None:
            object.__setattr__(self, "replan_interval",
                               checks.positive(self.replan_interval, "PlannerParams.replan_interval", "s"))
        if not isinstance(self.rules_of_the_road, bool):
            raise ParameterError(f"PlannerParams.rules_of_the_road must be True or False, got {self.rules_of_the_road!r}")
        if not isinstance(self.fallback, bool):
            raise ParameterError(f"PlannerParams.fallback must be True or False, got {self.fallback!r}")
        if self.binn_mode not in ("evolve", "steady"):
            raise ParameterError(f"PlannerParams.binn_mode must be 'evolve' or 'steady', got {self.binn_mode!r}")
        object.__setattr__(self, "direct_range",
                           checks.non_negative(self.direct_range, "PlannerParams.direct_range", "m"))
        object.__setattr__(self, "keep_margin",
                           checks.non_negative(self.keep_margin, "PlannerParams.keep_margin", "m"))
        object.__setattr__(self, "evade_distance",
                           checks.non_negative(self.evade_distance, "PlannerParams.evade_distance", "m"))
        object.__setattr__(self, "threat_horizon",
                           checks.positive(self.threat_horizon, "PlannerParams.threat_horizon", "s"))
        object.__setattr__(self, "os_radius", checks.positive(self.os_radius, "PlannerParams.os_radius", "m"))
        object.__setattr__(self, "safe_distance",
                           checks.non_negative(self.safe_distance, "PlannerParams.safe_distance", "m"))
        for name, cls in (("binn", BINNParams), ("colregs", ColregsParams), ("regions", RegionParams),
                          ("manoeuvre", ManoeuvreParams)):
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"PlannerParams.{name} must be a {cls.__name__}, got {getattr(self, name)!r}")
        if self.astar is None:
            object.__setattr__(self, "astar", HybridAStarParams(goal_radius=self.acceptance, contact_tol=HULL_MARGIN))
        elif not isinstance(self.astar, HybridAStarParams):
            raise ParameterError(f"PlannerParams.astar must be a HybridAStarParams, got {self.astar!r}")


@dataclass(frozen=True, eq=False)
class PlannerOutput:
    """What one planner update decided.

    Attributes
    ----------
    t : float  [s]
    mode : {"path", "dp", "evade", "done"}
    waypoints : (k, 2) array  [m]
        The WPs forwarded to the path follower (empty unless mode is "path").
    path : (N, 2) array  [m]
        The whole current plan from the pose it was planned at (empty without a plan).
    origin : (2,) array  [m]
        The OS position the current plan started from.
    segment_start : (2,) array  [m]
        Start of the segment that ends at the first forwarded WP: the previous WP of the
        plan, or ``origin`` for the first one (what the path follower measures its
        cross-track error from, (5.4.2)).
    replanned : bool
        A search ran in this update (``plan_time`` > 0).
    reason : str
        Why this mode / why it replanned.
    rules : tuple of Encounter
        The active rule per TS (world order).
    regions : tuple of AvoidanceRegion
        The active regions (as computed, before the trap fix cuts cells out).
    blocked : (nx, ny) bool array
        The cells the search treated as obstructed (static, regions, z > 0).
    activity : (nx, ny) array
        The BINN landscape z used.
    inside_region : bool
        The OS position lies in a region cell (before the trap fix).
    trapped : bool
        Inside a region *and* no path out (the thesis' failure, Fig. 6.4.10).
    heading : float or None  [rad]
        The heading to hold (DP) or steer (the :data:`HEADING_MODES`).
    speed : float  [m/s]
        The speed to make good: the cruise speed U, or 0 (DP, done, a stop).
    plan_time : float  [s]
        Wall time of the hybrid A* call (0 when none ran).
    expanded : int
        Nodes expanded by that call.
    """

    t: float
    mode: str
    waypoints: np.ndarray
    path: np.ndarray
    origin: np.ndarray
    segment_start: np.ndarray
    replanned: bool
    reason: str
    rules: tuple[Encounter, ...]
    regions: tuple[AvoidanceRegion, ...]
    blocked: np.ndarray
    activity: np.ndarray
    inside_region: bool
    no_way_out: bool
    trapped: bool
    heading: float | None
    speed: float
    plan_time: float
    expanded: int


def _pose(value, name: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be (x, y, psi) [m, m, rad], got {value!r}") from None
    if a.shape != (3,):
        raise ShapeError(f"{name} must have shape (3,) = (x, y, psi), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    return a


class RecedingHorizonPlanner:
    """Plans and replans WPs from the current pose through a world of obstacles and TS.

    Parameters
    ----------
    obstacles : (nx, ny) bool array
        Static obstacle cells.
    cell : (dX, dY)
        Cell size [m].
    goal : (x, y)
        Target position [m]; must lie in a free cell of the map.
    params : PlannerParams

    Examples
    --------
    >>> import numpy as np
    >>> planner = RecedingHorizonPlanner(np.zeros((14, 14), bool), (3.0, 3.0), (40.5, 1.5))
    >>> out = planner.update(0.0, (1.5, 40.5, 0.0), (0.0, 0.0), [], np.zeros((0, 2)))
    >>> out.mode, out.replanned
    ('path', True)
    """

    def __init__(self, obstacles, cell, goal, params: PlannerParams | None = None) -> None:
        self.params = PlannerParams() if params is None else params
        if not isinstance(self.params, PlannerParams):
            raise ParameterError(f"params must be a PlannerParams, got {type(self.params).__name__}")
        obs = np.array(obstacles)
        if obs.ndim != 2 or 0 in obs.shape:
            raise ShapeError(f"obstacles must be a non-empty 2-D (nx, ny) grid, got shape {obs.shape}")
        if obs.dtype != bool:
            if not np.all(np.isin(obs, (0, 1))):
                raise ParameterError("obstacles must be a boolean grid (or 0/1)")
            obs = obs.astype(bool)
        self.obstacles = obs
        self.obstacles.setflags(write=False)
        try:
            dX, dY = cell
        except (TypeError, ValueError):
            raise ShapeError(f"cell must be (dX, dY) [m], got {cell!r}") from None
        self.cell = (checks.positive(dX, "cell[0]", "m"), checks.positive(dY, "cell[1]", "m"))
        g = np.asarray(goal, dtype=float)
        if g.shape != (2,):
            raise ShapeError(f"goal must be a point (x, y) [m], got {goal!r}")
        if not np.all(np.isfinite(g)):
            raise NonFiniteError(f"goal must be finite, got {goal!r}")
        nx, ny = obs.shape
        self.extent = (nx * self.cell[0], ny * self.cell[1])
        if not (0 <= g[0] <= self.extent[0] and 0 <= g[1] <= self.extent[1]):
            raise InputError(f"goal {tuple(g)!r} m is outside the map [0, {self.extent[0]}] x [0, {self.extent[1]}] m")
        self.goal = (float(g[0]), float(g[1]))
        self.goal_cell = (min(int(g[0] // self.cell[0]), nx - 1), min(int(g[1] // self.cell[1]), ny - 1))
        if obs[self.goal_cell]:
            raise InputError(f"goal {self.goal!r} m lies in the obstructed cell {self.goal_cell}")
        self.binn = BINN(obs.shape, self.cell, self.params.binn)
        self._centres = (np.stack(np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"), -1) + 0.5) * self.cell
        self._safe = self.params.safe_distance
        self.reset()

    # ------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget plans, rules and the BINN state."""
        self.binn.reset()
        self._trackers: list[EncounterTracker] = []
        self._acting: list[bool] = []  # per TS: the stand-on OS acts (Rule 17(a)(ii))
        self._gave_way: list[bool] = []  # per TS: the give-way manoeuvre has done its work
        self._permitted: list[bool] = []  # per TS: the stand-on OS may act (Rule 17(a)(ii))
        self._free: list[bool] = []  # per TS: may act and the CPA is behind: back on the route
        self._risky: list[int] = []  # per TS: updates with a risk of collision under the (last) rule
        self._man = None  # the current manoeuvre (cse1.guidance.avoidance.Manoeuvre)
        self._man_for: set[int] = set()  # the TS it gives way to
        self._clearing = False  # an overtaking OS steers off its route to keep clear (Rule 13(d))
        self._hold_heading_so: float | None = None  # the course a stand-on OS keeps ...
        self._hold_speed_so = 0.0  # ... and its speed
        self._port_watch: dict[int, _PortWatch] = {}  # per TS crossing from port (17(c))
        self._t_last: float | None = None
        self._path = np.zeros((0, 2))
        self._origin = np.zeros(2)
        self._k = 0  # index in _path of the first WP not yet reached
        self._rules_at_plan: tuple[Encounter, ...] = ()
        self._t_plan = -math.inf
        self._mode = "path"
        self._hold_heading: float | None = None
        self.replans = 0
        self.last: PlannerOutput | None = None

    # ------------------------------------------------------------------------------------
    def _reached(self, p: np.ndarray) -> bool:
        """The OS reached the first WP still ahead: acceptance circle (5.4.3) or passed it."""
        if self._k >= len(self._path):
            return True
        wp = self._path[self._k]
        if math.hypot(wp[0] - p[0], wp[1] - p[1]) <= self.params.acceptance:
            return True
        start = self._origin if self._k == 0 else self._path[self._k - 1]
        seg = wp - start
        n = float(np.hypot(*seg))
        return n > 1e-9 and float((p - start) @ seg) / n >= n

    def _remaining_blocked(self, p: np.ndarray, occ: np.ndarray) -> bool:
        return self._remaining_blocked_from(np.vstack([p[None, :], self._path[self._k:]]), occ)

    def _remaining_blocked_from(self, pts: np.ndarray, occ: np.ndarray) -> bool:
        tol = self.params.astar.contact_tol
        for a, b in zip(pts[:-1], pts[1:]):
            d = b - a
            length = float(np.hypot(*d))
            if length < 1e-12:
                continue
            if primitive_collides(occ, self.cell, float(a[0]), float(a[1]), math.atan2(d[1], d[0]), 0.0, length, tol):
                return True
        return False

    def _inside_map(self, p: np.ndarray) -> bool:
        return 0.0 <= p[0] <= self.extent[0] and 0.0 <= p[1] <= self.extent[1]

    def update(self, t: float, os_pose: ArrayLike, os_velocity: ArrayLike, ships: Sequence[TargetShip],
               ship_velocities: ArrayLike) -> PlannerOutput:
        """One planner step at time ``t`` [s].

        Parameters
        ----------
        t : float
            Time [s] (non-decreasing between calls).
        os_pose : (x, y, psi)
            OS pose in {n} [m, m, rad].
        os_velocity : (x_dot, y_dot)
            OS velocity over ground in {n} [m/s].
        ships : sequence of cse1.guidance.overlays.TargetShip
            Snapshots of all TS (the same ships, in the same order, at every call; the
            planner only acts on those inside the detection region).
        ship_velocities : (n, 2) array
            Their NE velocities [m/s].

        Returns
        -------
        PlannerOutput
        """
        c = self._inputs(t, os_pose, os_velocity, ships, ship_velocities)
        self._sense(c)
        self._map(c)
        self._landscape(c)
        if math.hypot(self.goal[0] - c.p[0], self.goal[1] - c.p[1]) <= self.params.acceptance:
            self._path = np.zeros((0, 2))
            return self._out(c, "done", "target reached")
        decided = self._rules_of_the_road(c) if self.params.rules_of_the_road else None
        out = decided if decided is not None else self._route(c)
        return self._no_port_turn(c, out) if self.params.rules_of_the_road else out

    # -- stage 0: inputs ------------------------------------------------------------------
    def _inputs(self, t, os_pose, os_velocity, ships, ship_velocities) -> "_Step":
        P = self.params
        t = checks.real(t, "t", "s")
        if self._t_last is not None and t < self._t_last - 1e-12:
            raise ParameterError(f"t must not decrease: got {t!r} s after {self._t_last!r} s")
        pose = _pose(os_pose, "os_pose")
        v_os = np.asarray(os_velocity, dtype=float).reshape(-1)
        if v_os.shape != (2,):
            raise ShapeError(f"os_velocity must be (x_dot, y_dot) [m/s], got {os_velocity!r}")
        if not np.all(np.isfinite(v_os)):
            raise NonFiniteError(f"os_velocity must be finite, got {os_velocity!r}")
        ships = tuple(ships)
        for k, s in enumerate(ships):
            if not isinstance(s, TargetShip):
                raise ParameterError(f"ships[{k}] must be a cse1.guidance.overlays.TargetShip, got {type(s).__name__}")
        vel = np.asarray(ship_velocities, dtype=float).reshape(-1, 2) if len(ships) else np.zeros((0, 2))
        if vel.shape != (len(ships), 2):
            raise ShapeError(f"ship_velocities must have shape ({len(ships)}, 2), got {np.shape(ship_velocities)}")
        if not np.all(np.isfinite(vel)):
            raise NonFiniteError(f"ship_velocities must be finite, got {vel.tolist()!r}")
        if not self._trackers or len(self._trackers) != len(ships):
            self._trackers = [EncounterTracker(P.colregs) for _ in ships]
            self._acting = [False] * len(ships)
            self._gave_way = [False] * len(ships)
            self._permitted = [False] * len(ships)
            self._free = [False] * len(ships)
            self._risky = [0] * len(ships)  # per TS: updates with a risk of collision under the (last) rule
            self._port_watch = {}
        return _Step(t=t, pose=pose, p=pose[:2], v_os=v_os, ships=ships, vel=vel)

    # -- stage 1: the rule per TS -----------------------------------------------------------
    def _sense(self, c: "_Step") -> None:
        rules, geos = [], []
        for k, (ts, v) in enumerate(zip(c.ships, c.vel)):
            tr = self._trackers[k]
            if math.hypot(ts.x - c.p[0], ts.y - c.p[1]) == 0.0:  # coincident: keep the rule
                rules.append(tr.state)
                geos.append(None)
                continue
            before, renewed = tr.state, tr.renewed
            rules.append(tr.update(c.pose, c.v_os, (ts.x, ts.y, ts.psi), v))
            geos.append(tr.last_geometry)
            if rules[-1] is not before or tr.renewed != renewed:  # a new rule (or none): its duties start afresh
                self._acting[k] = self._gave_way[k] = self._permitted[k] = self._free[k] = False
                if rules[-1] is not Encounter.NONE:
                    self._risky[k] = 0
            else:  # the same overtaking, passed on the side the OS is on (not a new duty)
                band = ts.radius + self.params.regions.clearance(rules[-1])
                rules[-1] = tr.take_side(c.pose, (ts.x, ts.y, ts.psi), band)
            g = tr.last_geometry
            if rules[-1] is not Encounter.NONE and self._ahead(g) and g.dcpa < self.params.colregs.dcpa_max:
                self._risky[k] += 1
        c.rules, c.geos = tuple(rules), geos
        self._watch_port(c)

    def _watch_port(self, c: "_Step") -> None:
        """Rule 17(c) whatever the tracker holds: a TS that crosses from port with a risk of
        collision (the evaluator's test, which may see it where the tracker, sampling less often
        or after a release, does not) is watched until it is past and clear; the OS's highest
        heading since then is the course a port alteration is measured from."""
        C = self.params.colregs
        for k, g in enumerate(c.geos):
            w = self._port_watch.get(k)
            if g is None or g.range > C.detection_radius:
                self._port_watch.pop(k, None)
                continue
            if w is not None:
                if wrap_angle(c.pose[2] - w.high) > 0.0:
                    w.high = float(c.pose[2])
                passed = any(math.copysign(1.0, a) != s for a, s in zip(self._beams(c, k, w.onset), w.signs))
                opening = g.range_rate > 0.0
                if self._ahead(g):
                    w.closest = min(w.closest, g.dcpa)
                let_go = self._trackers[k].releases > w.releases  # the tracker let a rule go since
                if let_go or (opening and (g.range >= C.dcpa_max or (passed and g.range > C.clear_range))):
                    del self._port_watch[k]
                elif self._margin_gone(c, k, w):
                    del self._port_watch[k]
                continue
            tracker = self._trackers[k]
            h, o = C.head_on_half_width, C.overtaking_bearing
            head_on = abs(g.beta) < h and abs(wrap_angle(g.psi_rel - math.pi)) < h
            crossing = -o < g.beta < 0.0 and abs(g.alpha) <= o and not head_on
            # not while an overtaking holds (an overtaken OS's TS draws abeam on the port side; the
            # evaluator holds that encounter until past and clear, and judges it as one)
            held = tracker.overtaking or c.rules[k] not in (Encounter.NONE, Encounter.STAND_ON)
            limit = self._watch_distance(c, k)
            if crossing and not held and self._risk_any_speed(c, k) < limit:
                psi = float(c.pose[2])
                signs = tuple(math.copysign(1.0, a) for a in self._beams(c, k, psi))
                self._port_watch[k] = _PortWatch(high=psi, onset=psi, signs=signs, releases=tracker.releases,
                                                 margin=limit < C.dcpa_max,
                                                 closest=g.dcpa if self._ahead(g) else math.inf)

    def _margin_gone(self, c: "_Step", k: int, w: "_PortWatch") -> bool:
        """A watch armed on the margin after a release ends once the risk it guarded against is
        gone: the range opens beyond the clear range with no CPA ahead at any speed weighed, and
        the CPA at the speed she had never came within the re-arm distance + L/4 (where the
        evaluator, which re-arms at the safe distance, may have seen a new encounter and holds
        it until past and clear: one_ts r00961). Else a TS crossed ahead and drawing away,
        faster than the OS, held her from the port turn astern of it until 11 m off, and she
        followed it off the map (three_ts r00070)."""
        C, g = self.params.colregs, c.geos[k]
        if not w.margin or g.range_rate <= 0.0 or g.range <= C.clear_range:
            return False
        return w.closest >= C.rearm_distance + LENGTH / 4 and self._risk_any_speed(c, k) == math.inf

    @staticmethod
    def _beams(c: "_Step", k: int, heading: float) -> tuple[float, float]:
        ts = c.ships[k]
        return beam_offsets(c.pose, (ts.x, ts.y, ts.psi), heading)

    def _risk_any_speed(self, c: "_Step", k: int) -> float:
        """The smallest straight-line CPA [m] with TS k within tcpa_max (inf if none) for the OS
        on her heading at her speed now and at the cruise speed; at rest too unless she runs at
        the cruise speed; and below a quarter of it (gathering way from rest, or coming to it)
        at every tenth of the cruise speed: while she gathers way or stops, the evaluator's
        velocity (from the track) and hers differ, and so do the CPAs, by metres. (At rest while
        she runs at the cruise speed is no course she is on: near a target on a TS's track it
        armed the watch for a TS passing 5 m off, and the OS circled the target. Gathering way,
        the speeds 0, now and cruise missed a CPA of 2 m the evaluator saw at an intermediate
        one: two_ts r00022. Every tenth below 0.95 U, where the GNC loop often runs, held the
        GNC OS off its route: 5 of 100 GNC runs did not arrive.)"""
        ts, psi = c.ships[k], float(c.pose[2])
        best = math.inf
        u_now = float(np.hypot(*c.v_os))
        speeds = {u_now, self.params.speed} | (set() if self._at_cruise(c) else {0.0})
        if u_now < 0.25 * self.params.speed:  # gathering way from (or coming to) rest: any speed
            speeds |= {float(f) * self.params.speed for f in np.linspace(0.0, 1.0, 11)}
        for u in speeds:
            v = (u * math.cos(psi), u * math.sin(psi))
            g = geometry(c.pose, v, (ts.x, ts.y, ts.psi), c.vel[k])
            if self._ahead(g):
                best = min(best, g.dcpa)
        return best

    def _at_cruise(self, c: "_Step") -> bool:
        """The OS runs at the cruise speed (within 5 %)."""
        return float(np.hypot(*c.v_os)) >= 0.95 * self.params.speed

    def _ahead(self, g) -> bool:
        """The CPA of ``g`` (a cse1.guidance.colregs.Geometry) lies ahead within the risk horizon tcpa_max."""
        return 0.0 < g.tcpa <= self.params.colregs.tcpa_max

    def _kept_speed(self, c: "_Step") -> float:
        """The speed a kept course is held at [m/s]: the cruise speed under way (at least half
        of it), else at rest."""
        return self.params.speed if float(np.hypot(*c.v_os)) >= 0.5 * self.params.speed else 0.0

    def _watch_distance(self, c: "_Step", k: int) -> float:
        """The CPA below which TS k crossing from port is watched: the risk distance; after a
        release, the safe distance at which the tracker and the evaluator re-arm, plus L while
        the OS is below the cruise speed (their CPAs differ by a metre while she gathers way or
        stops) and L/4 at the cruise speed (with L there, a TS released and running on beside
        her 2.3 m off kept her from the port turn to her target until she left the map:
        r00064) — unless the risk of the released rule was seen at one update only (taken up
        at the border of the risk test, e.g. at TCPA = 180.0 s, and gone with the OS's next
        turn), which the evaluator, sampling the tracks more finely, may not have seen: its
        first encounter comes later, at the risk distance."""
        C = self.params.colregs
        if not (self._trackers[k].released and self._risky[k] > 1):
            return C.dcpa_max
        return C.rearm_distance + (LENGTH / 4 if self._at_cruise(c) else LENGTH)

    def _no_port_turn(self, c: "_Step", out: PlannerOutput) -> PlannerOutput:
        """Rule 17(c): following the route (or keeping clear of an overtaken TS), the OS does not
        alter course to port of the watched course while a TS crossing from port is on that side;
        she keeps to 4 deg of it, at the speed she has.
        Manoeuvres (give way, evade) are left alone: they weigh every duty themselves."""
        keep_clear = out.mode == "give_way" and self._clearing
        if not self._port_watch or not (out.mode in ("path", "approach") or keep_clear):
            return out
        if out.heading is not None:
            want = out.heading
        elif len(out.waypoints):
            d = out.waypoints[0] - c.p
            want = math.atan2(d[1], d[0])
        else:
            return out
        watched = []
        for k, w in self._port_watch.items():
            ts = c.ships[k]
            if wrap_angle(math.atan2(ts.y - c.p[1], ts.x - c.p[0]) - w.high) < 0.0:  # on her port side
                watched.append(w.high)
        if not watched:
            return out
        course = max(watched, key=lambda r: float(wrap_angle(r - c.pose[2])))
        if wrap_angle(want - course) >= -math.radians(5.0):
            return out
        heading = float(wrap_angle(course - math.radians(4.0)))
        self._path = np.zeros((0, 2))
        # the speed she has (under way or at rest): a stand-on keeps it too (17(a)(i)); should a
        # risk come on this course, the tracker's stand-on rule acts when it may (17(a)(ii))
        return self._out(c, "stand_on", "no alteration to port for a vessel crossing from port (17(c)): "
                                        "keeping the course", heading=heading, speed=self._kept_speed(c))

    # -- stage 2: the map the search sees (regions, disks, the trap fix) ---------------------
    def _map(self, c: "_Step") -> None:
        P = self.params
        shape = self.obstacles.shape
        regions: list[AvoidanceRegion] = []
        raw = np.zeros(shape, dtype=bool)
        core = np.zeros(shape, dtype=bool)
        owners: list[tuple[np.ndarray, TargetShip]] = []
        centres = self._centres
        for ts, rule in zip(c.ships, c.rules):
            if math.hypot(ts.x - c.p[0], ts.y - c.p[1]) > P.colregs.detection_radius:
                continue
            core |= disk_cells((ts.x, ts.y), ts.radius + P.regions.core_clearance, shape, self.cell)
            # 4.2.4: every detected TS is a disk obstacle (cells whose centre is within its radius
            # plus the HO clearance); a stand-on OS keeps course and speed instead of searching
            # while it must (the rules-of-the-road stage), so the disk matters once it may act
            disk = np.hypot(centres[..., 0] - ts.x, centres[..., 1] - ts.y) <= ts.radius + P.regions.clearance_head_on
            raw |= disk
            owners.append((disk, ts))
            if rule in _RULES_WITH_REGION:
                reg, cells = self._region(c, ts, rule)
                regions.append(reg)
                raw |= cells
                owners.append((cells, ts))
        # the cells the OS is in, and those within the search's start clearance (not static ones)
        own = point_cells(c.p, shape, self.cell) | (
            point_cells(c.p, shape, self.cell, tol=max(P.astar.contact_tol, 1e-9)) & ~self.obstacles)
        inside = bool(np.any(raw & own))
        blocked = raw.copy()
        escape_failed = False
        if P.regions.escape and inside:
            near = self._nearest_owner(c, owners, own)
            corridor = escape_corridor(raw, self.obstacles | (core & ~own), own, (near.x, near.y), self.cell)
            blocked &= ~own
            if corridor is None:
                escape_failed = True
            else:
                blocked &= ~corridor
        c.regions, c.raw, c.blocked, c.own, c.owners = tuple(regions), raw, blocked, own, owners
        c.inside, c.escape_failed = inside, escape_failed

    def _region(self, c: "_Step", ts: TargetShip, rule: Encounter) -> tuple[AvoidanceRegion, np.ndarray]:
        """TS's avoidance region (4.2.5) and its cells. An overtaking region sized by the
        OS's distance d covers the track ahead as far as the TS runs while the OS catches up,
        and d to the blocked side: with the target there the OS held back, d grew, and the
        target never came free (a slow TS on the route to it). Where the region covers a
        target on the TS's track ahead or on the OS's passing side, it is sized by the largest
        d' <= d that leaves the target free (the region the OS meets when closer), if one
        does; else it stands (the TS is at the target, or the target lies on the blocked
        side: the OS must cross the TS's track, astern, Rule 13)."""
        P = self.params
        args = (rule, c.pose, P.speed, (ts.x, ts.y, ts.psi), ts.speed, ts.radius, P.regions)
        reg = avoidance_region(*args)
        cells = reg.cells(self.obstacles.shape, self.cell, P.regions.rasterise)
        if rule not in _OVERTAKING or not cells[self.goal_cell]:
            return reg, cells
        y_goal = float(reg.to_ts_frame(self.goal)[0, 1])  # + starboard of the TS
        if (y_goal > -reg.y_port) if rule is Encounter.OVERTAKING_PORT else (y_goal < -reg.y_stbd):
            return reg, cells  # beyond the track band, on the blocked side

        def covers(d: float) -> tuple[bool, AvoidanceRegion, np.ndarray]:
            r = avoidance_region(*args, distance=d)
            m = r.cells(self.obstacles.shape, self.cell, P.regions.rasterise)
            return bool(m[self.goal_cell]), r, m

        hit, lo, lo_cells = covers(0.0)
        if hit:
            return reg, cells
        a, b = 0.0, math.hypot(ts.x - c.p[0], ts.y - c.p[1])
        for _ in range(12):  # the region grows with d: bisect for the largest d' that leaves it free
            mid = 0.5 * (a + b)
            hit, r, m = covers(mid)
            if hit:
                b = mid
            else:
                a, lo, lo_cells = mid, r, m
        return lo, lo_cells

    @staticmethod
    def _nearest_owner(c: "_Step", owners, own) -> TargetShip:
        """The nearest TS whose region or disk covers the OS's cells."""
        mine = [ts for cells, ts in owners if np.any(cells & own)]
        return min(mine, key=lambda s: math.hypot(s.x - c.p[0], s.y - c.p[1]))

    # -- stage 3: the BINN landscape ----------------------------------------------------------
    def _landscape(self, c: "_Step") -> None:
        P = self.params
        occ_input = self.obstacles | c.blocked
        c.goal_blocked = bool(occ_input[self.goal_cell])
        if c.goal_blocked:
            z = self.binn.landscape if self.binn.landscape is not None else np.zeros(self.obstacles.shape)
        elif P.binn_mode == "steady" or self._t_last is None:
            z = self.binn.steady_state(occ_input, self.goal_cell, warm_start=self._t_last is not None)
        else:
            z = self.binn.evolve(occ_input, self.goal_cell, max(c.t - self._t_last, 0.0))
        # the search sees z > 0 (4.2.6) too, except where the trap fix cut cells free: a
        # neuron that was an obstacle a moment ago still has activity > 0 while it decays
        cut = c.own | (c.raw & ~c.blocked)
        c.z, c.occ = z, occ_input | ((z > 0) & ~cut)
        self._t_last = c.t

    # -- stage 4: the rules of the road -------------------------------------------------------
    def _rules_of_the_road(self, c: "_Step") -> PlannerOutput | None:
        """Give way by a steady, apparent alteration; stand on by keeping course and speed; the
        stand-on acts when it may (Rule 17(a)(ii)); None: follow or search the route."""
        near = [k for k, g in enumerate(c.geos) if g is not None and g.range <= self.params.colregs.detection_radius]
        give = [k for k in near if c.rules[k] in _RULES_WITH_REGION]
        stand = [k for k in near if c.rules[k] is Encounter.STAND_ON]
        for k in give:
            if not self._gave_way[k] and self._give_way_done(c, k):
                self._gave_way[k] = True
        pending = [k for k in give if not self._gave_way[k]]
        if pending:
            return self._manoeuvre(c, "give_way", "giving way (Rules 8, 13-16)", for_ships=pending)
        overtaking = [k for k in give if c.rules[k] in _OVERTAKING]
        if not stand:
            self._hold_heading_so = None
            if overtaking:
                return self._keep_clear(c, self._route(c))
            self._clearing = False
            return None
        if self._hold_heading_so is None or self._mode != "stand_on":
            self._hold_heading_so = float(c.pose[2])  # keep the course she has now ...
            self._hold_speed_so = self._kept_speed(c)  # ... and the speed: under way, or at rest
        for k in stand:
            g = c.geos[k]
            self._permitted[k] = self._permitted[k] or self._may_act(c, k)
            if not self._acting[k] and self._permitted[k] and g.tcpa > 0.0 and not self._cpa_safe(c, k):
                self._acting[k] = True  # the give-way vessel is not keeping out of the way
            elif self._acting[k] and self._trackers[k].passed and g.range_rate > 0.0:
                self._acting[k] = False  # the action did its work: the TS is passed and opening
        # an action goes on until the TS is passed and opening; one that another duty cut short is
        # taken up again only while it is still needed (the CPA ahead and not safe): taken up with
        # the CPA safe and near, it began a stop there that was over at the next update
        acting = [k for k in stand if self._acting[k] and (
            self._mode == "evade" or (c.geos[k].tcpa > 0.0 and not self._cpa_safe(c, k)))]
        if acting or self._course_blocked(c, self._hold_heading_so):
            port = bool(acting) and all(self._duty(c, k).duty == "stand-on-port" for k in acting)
            return self._manoeuvre(c, "evade", "stand-on: the give-way vessel is not keeping out of the way; "
                                               "acting (Rule 17(a)(ii), (b), (c))", stop_first=port)
        for k in stand:  # free to act and the CPA behind: stays so until the rule is released
            self._free[k] = self._free[k] or (self._permitted[k] and c.geos[k].range_rate > 0.0)
        if all(self._free[k] for k in stand):
            out = self._route(c)  # free to act, the CPA behind: back on the route, but ...
            if out.mode != "path" or not self._port_turn(c, out, stand):
                return out
            # ... never to port for a vessel on her own port side (17(c)): let her draw ahead
            self._path = np.zeros((0, 2))
            return self._manoeuvre(c, "evade", "stand-on, free to act: slowing down to let the TS on the port "
                                               "side pass ahead (17(c))", stop_first=True)
        self._path = np.zeros((0, 2))
        return self._out(c, "stand_on", "standing on: keeping course and speed (Rule 17(a)(i))",
                         heading=self._hold_heading_so, speed=self._hold_speed_so)

    def _give_way_done(self, c: "_Step", k: int) -> bool:
        """The give-way manoeuvre for TS k has done its work: the range is opening (head-on,
        crossing: the CPA is behind; the TS's avoidance region keeps the route off its bow until
        it is past and clear), or the OS can come back to the TS's course clear of it
        (overtaking). Only once the manoeuvre reached its heading (the alteration apparent)."""
        if self._mode != "give_way" or self._man is None:
            return False  # the manoeuvre has not begun: every give-way encounter gets one (Rule 16)
        tr, g = self._trackers[k], c.geos[k]
        speed = float(np.hypot(*c.v_os))
        if self._man.stop:
            if speed > 0.5 * self.params.speed:
                return False  # not yet apparent: half the speed shed (Rule 8(b))
        elif abs(float(wrap_angle(c.pose[2] - tr.onset_heading))) < APPARENT:
            return False  # not yet apparent: the alteration since the onset (Rule 8(b))
        if c.rules[k] in _OVERTAKING:
            duties = [self._duty(c, m) for m in range(len(c.ships)) if self._near(c, m)]
            back = holds((c.p[0], c.p[1], c.ships[k].psi), self.params.speed, duties, self._safe,
                         obstacles=self.obstacles, cell=self.cell, speed0=speed, params=self.params.manoeuvre)
            return tr.passed or back
        # head-on, crossing: the range no longer closes within the risk horizon: the CPA is behind
        # (the route search, with the TS's region, takes over), or the two run side by side (held,
        # the manoeuvre would take the OS off the map beside the TS)
        return not self._ahead(g)

    def _keep_clear(self, c: "_Step", out: PlannerOutput) -> PlannerOutput:
        """Rule 13(d): an overtaking OS keeps clear until past and clear. The route, which would
        bring her back towards the overtaken TS's track (a new risk of collision on her straight
        course), is followed only while its heading has no straight-line CPA within the safe
        distance + L/2 (hysteresis: + L to come back to it) and honours every duty
        (avoidance.holds); else the heading nearest to it, on the side of the alteration, that
        does (a give-way heading leg). The route keeps the TS's disk and region off the OS's
        path, but the GNC loop's path following swings the heading by a few degrees, and on
        near-parallel tracks that swings the CPA by metres."""
        P = self.params
        if out.mode != "path" or len(out.waypoints) == 0:
            self._clearing = False
            return out
        d = out.waypoints[0] - c.p
        want = math.atan2(d[1], d[0])
        side = math.copysign(1.0, self._man.alteration) if self._man is not None and self._man.alteration else 0.0
        side = side or self._overtaking_side(c) or 1.0
        duties = [self._duty(c, m) for m in range(len(c.ships)) if self._near(c, m)]
        speed0 = float(np.hypot(*c.v_os))
        # the route's own heading is judged up to the OS's arrival at the target, where the run
        # ends (a target on an overtaken TS's track ahead is reached well clear of it)
        arrival = self._arrival_time(c)
        m = P.manoeuvre
        last_leg = m if arrival >= m.horizon else m.replace(horizon=max(arrival, m.step),
                                                           near_horizon=max(min(m.near_horizon, arrival), m.step))
        for j in range(19):
            heading = float(wrap_angle(want + side * math.radians(5.0 * j)))
            target = self._safe + (1.0 if self._clearing and j == 0 else 0.5) * LENGTH
            if self._no_risk_on(c, heading, target, arrival if j == 0 else math.inf) and holds(
                    (c.p[0], c.p[1], heading), P.speed, duties, self._safe, target_distance=target,
                    obstacles=self.obstacles, cell=self.cell, speed0=speed0, params=last_leg if j == 0 else m):
                break
        else:  # no heading within 90 deg of the route's keeps clear: the manoeuvre that does
            ships = [k for k, r in enumerate(c.rules) if self._near(c, k) and r in _OVERTAKING]
            return self._manoeuvre(c, "give_way", "overtaking: keeping clear until past and clear (Rule 13(d)); "
                                                  "no heading near the route's does", for_ships=ships)
        if j == 0:
            self._clearing = False
            return out
        self._clearing = True
        self._path = np.zeros((0, 2))
        return self._out(c, "give_way", "overtaking: keeping clear until past and clear (Rule 13(d)): the route's "
                                        f"heading would close on the TS; {5 * j} deg off it", heading=heading, speed=P.speed)

    def _arrival_time(self, c: "_Step") -> float:
        """Time [s] to the target along the rest of the route at the cruise speed (inf when the
        route does not end there)."""
        rest = np.vstack([c.p[None, :], self._path[self._k:]])
        if len(rest) < 2 or math.hypot(*(rest[-1] - np.asarray(self.goal))) > self.params.acceptance:
            return math.inf
        return float(np.sum(np.hypot(*np.diff(rest, axis=0).T))) / self.params.speed

    def _no_risk_on(self, c: "_Step", heading: float, distance: float, until: float = math.inf) -> bool:
        """On ``heading`` at the cruise speed, no TS in the detection radius comes closer than
        ``distance`` [m] within the risk horizon ``tcpa_max`` (the straight-line CPA: the test by
        which a risk of collision begins) and before ``until`` [s] (the OS's arrival at the
        target, where the run ends: reaching it well astern of an overtaken TS whose track runs
        through it is no risk)."""
        v = self.params.speed * np.array([math.cos(heading), math.sin(heading)])
        for k in range(len(c.ships)):
            if not self._near(c, k):
                continue
            ts = c.ships[k]
            g = geometry((c.p[0], c.p[1], heading), v, (ts.x, ts.y, ts.psi), c.vel[k])
            if not self._ahead(g):
                continue
            closest = g.dcpa
            if g.tcpa > until:  # the range still closing at the arrival: the distance then
                rel = np.array([ts.x - c.p[0], ts.y - c.p[1]]) + (c.vel[k] - v) * until
                closest = float(np.hypot(*rel))
            if closest < distance:
                return False
        return True

    def _may_act(self, c: "_Step", k: int) -> bool:
        """Rule 17(a)(ii): the stand-on may act once the TS is this close or this soon (with the
        risk still there)."""
        g, R, C = c.geos[k], self.params.regions, self.params.colregs
        soon = g.range <= R.stand_on_act_range or 0.0 < g.tcpa <= R.stand_on_act_time
        return soon and self._ahead(g) and g.dcpa < C.dcpa_max

    def _cpa_safe(self, c: "_Step", k: int) -> bool:
        """The predicted CPA with TS k keeps the safe distance with a margin of L."""
        return c.geos[k].dcpa >= self._safe + LENGTH + c.ships[k].radius

    def _port_turn(self, c: "_Step", out: PlannerOutput, stand: list[int]) -> bool:
        """The route turns the OS more than 5 deg to port while a stand-on TS crossing from port
        is on her port side (17(c))."""
        if len(out.waypoints) == 0:
            return False
        d = out.waypoints[0] - c.p
        turn = float(wrap_angle(math.atan2(d[1], d[0]) - c.pose[2]))
        port_ts = [k for k in stand if self._duty(c, k).duty == "stand-on-port"]
        return turn < -math.radians(5.0) and bool(port_ts)

    def _course_blocked(self, c: "_Step", heading: float) -> bool:
        """A static obstacle cell on the held course within 20 s (Rule 2: departure)."""
        if not self.obstacles.any():
            return False
        length = 20.0 * self.params.speed
        return bool(self._inside_map(c.p)) and primitive_collides(
            self.obstacles, self.cell, float(c.p[0]), float(c.p[1]), heading, 0.0, length, self.params.astar.contact_tol)

    def _near(self, c: "_Step", k: int) -> bool:
        g = c.geos[k]
        return g is not None and g.range <= self.params.colregs.detection_radius

    def _duty(self, c: "_Step", k: int) -> Duty:
        """What the OS owes TS k now, for :func:`cse1.guidance.avoidance.choose_manoeuvre`."""
        rule, ts, v = c.rules[k], c.ships[k], c.vel[k]
        if rule is Encounter.HEAD_ON:
            duty = "head-on"
        elif rule is Encounter.GIVE_WAY:
            duty = "crossing"
        elif rule in _OVERTAKING:
            duty = "overtaking"
        elif rule is Encounter.STAND_ON:
            o = self.params.colregs.overtaking_bearing
            onset = self._trackers[k].onset
            crossing = onset is not None and -o <= onset.beta < 0.0
            duty = "stand-on-port" if crossing and c.geos[k].beta < 0.0 else "stand-on"
        else:
            duty = "none"
        return Duty((ts.x, ts.y), (float(v[0]), float(v[1])), ts.radius + self.params.os_radius - LENGTH / 2, duty)

    def _manoeuvre(self, c: "_Step", mode: str, why: str, for_ships: Sequence[int] = (),
                   stop_first: bool = False) -> PlannerOutput:
        """Keep the current manoeuvre while it still works and no new TS needs one (each give-way
        encounter gets its own apparent alteration, Rule 8(b)), else choose one (cse1.guidance.avoidance)."""
        P = self.params
        self._clearing = False  # a manoeuvre supersedes the overtaking keep-clear
        duties = [self._duty(c, k) for k in range(len(c.ships)) if self._near(c, k)]
        keep = self._man is not None and self._mode == mode and set(for_ships) <= self._man_for
        if keep:
            alt = float(wrap_angle(self._man.heading - c.pose[2])) if not self._man.stop else 0.0
            track = predict(c.pose, P.speed, alt, self._man.stop, P.manoeuvre, float(np.hypot(*c.v_os)))
            keep = _still_safe(track, duties, self._safe + LENGTH / 2, P.manoeuvre)
        if not keep:
            side = 0.0
            if self._man is not None and self._mode == mode and self._man.alteration != 0.0:
                side = math.copysign(1.0, self._man.alteration)
            elif mode == "give_way":
                side = self._overtaking_side(c)
            self._man = choose_manoeuvre(c.pose, P.speed, duties, self._safe, obstacles=self.obstacles,
                                         cell=self.cell, prefer=side, prefer_stop=stop_first,
                                         speed0=float(np.hypot(*c.v_os)), params=P.manoeuvre)
            self._man_for = set(for_ships)
        self._path = np.zeros((0, 2))
        speed = 0.0 if self._man.stop else P.speed
        return self._out(c, mode, f"{why}: {self._man.reason}", heading=self._man.heading, speed=speed)

    def _overtaking_side(self, c: "_Step") -> float:
        """Pass an overtaken TS on the side the OS is already on (OT_p: port, OT_s: starboard)."""
        for k, rule in enumerate(c.rules):
            if rule is Encounter.OVERTAKING_PORT and self._near(c, k):
                return -1.0
            if rule is Encounter.OVERTAKING_STARBOARD and self._near(c, k):
                return 1.0
        return 0.0

    # -- stage 5: the route (hybrid A*) -----------------------------------------------------------
    def _route(self, c: "_Step") -> PlannerOutput:
        P = self.params
        if c.escape_failed:
            self._path = np.zeros((0, 2))
            return self._hold_or_evade(c, "inside an avoidance region with no way out", no_way_out=True)
        reason = self._replan_reason(c)
        if reason is None:
            return self._out(c, "path", "following")
        return self._search(c, reason)

    def _replan_reason(self, c: "_Step") -> str | None:
        P = self.params
        p = c.p
        reason = None
        if len(self._path) == 0 or self._mode != "path":
            reason = "no plan"
        elif _with_region(c.rules) != _with_region(self._rules_at_plan):
            reason = "rules changed"
        elif P.replan_on_waypoint and self._reached(p):
            reason = "waypoint reached"
        elif not P.replan_on_waypoint and self._k < len(self._path) and self._reached(p):
            while self._k < len(self._path) and self._reached(p):
                self._k += 1
            if self._k >= len(self._path):
                reason = "waypoints reached"
        if reason is None and self._remaining_blocked(p, c.occ):
            reason = "path blocked"
        if reason is None and P.replan_interval is not None and c.t - self._t_plan >= P.replan_interval:
            reason = "replan interval"
        return reason

    def _search(self, c: "_Step", reason: str) -> PlannerOutput:
        P = self.params
        p, pose, occ = c.p, c.pose, c.occ
        self._rules_at_plan = c.rules
        self._t_plan = c.t
        near_goal = math.hypot(self.goal[0] - p[0], self.goal[1] - p[1]) <= P.direct_range
        turn = self._approach_turn(pose) if near_goal else None
        if turn is not None:  # first turn away from a target inside the turning circle (in the map or not)
            self._path = np.zeros((0, 2))
            return self._out(c, "approach", "the target is inside the turning circle: turning away to approach it",
                             heading=turn, speed=P.speed)
        if near_goal and not self._inside_map(p):  # just outside, near the target: straight at it
            self._path, self._origin, self._k = np.array([self.goal], dtype=float), p.copy(), 0
            return self._out(c, "path", reason + " (direct line to the target, from outside the map)")
        if not self._inside_map(p):
            # a point well inside (two turn radii from the edges), which the OS can turn to
            m = np.minimum(2.0 * P.astar.turn_radius, 0.5 * np.array(self.extent))
            q = np.clip(p, m, np.array(self.extent) - m)
            self._path, self._origin, self._k = q[None, :].copy(), p.copy(), 0
            return self._out(c, "path", "outside the map: back inside")
        if c.goal_blocked:
            self._path = np.zeros((0, 2))
            return self._hold_or_evade(c, "the target cell is blocked")
        if bool(np.any(occ & point_cells(p, self.obstacles.shape, self.cell))):
            self._path = np.zeros((0, 2))
            return self._hold_or_evade(c, "the OS is in a blocked cell (no escape)", no_way_out=c.inside)
        t0 = _time.perf_counter()
        start = (float(p[0]), float(p[1]), float(pose[2]))
        goal_dist = math.hypot(self.goal[0] - p[0], self.goal[1] - p[1])
        res, expanded = None, 0
        direct = goal_dist <= P.direct_range and self._line_free(start, occ)
        if not direct:
            kinds = [P.primitives] + ([k for k in ("straight", "kinematic") if k != P.primitives] if P.fallback else [])
            # the start within the hull margin of a cell (not in it): search without the margin
            astar = P.astar
            if self._near_cell(start, occ, astar.contact_tol):
                astar = astar.replace(contact_tol=1e-9)
            try:
                for kind in kinds:
                    new = plan(occ, self.cell, start, self.goal, primitives=kind, heuristic=P.heuristic,
                               activity=c.z, params=astar, record_tree=False)
                    expanded += new.expanded
                    if res is None or (new.found and (not res.found or (new.path_length < 0.75 * res.path_length
                                                                         and _turning(start[2], new.waypoints) < 1.5 * math.pi))):
                        res = new
                    # a loop (the path turns through 270 deg or more): the other primitives may
                    # turn where these cannot (the straight ones turn on about 8 m, and near the
                    # map's edge loop round instead of turning 70 deg); theirs is taken if a
                    # quarter shorter and no loop itself (their tight arcs are harder to follow
                    # for the GNC loop, a loop on them hardest)
                    if res.found and _turning(start[2], res.waypoints) < 1.5 * math.pi:
                        break
            except InputError as exc:  # e.g. the start touching a blocked cell
                self._path = np.zeros((0, 2))
                return self._hold_or_evade(c, f"no path: {exc}", no_way_out=c.inside)
            # no path, or a detour more than 1.5 times the free straight line to a target within
            # 2 direct_range (fixed primitives loop to meet a target close to the map's edges)
            detour = res.found and goal_dist <= 2 * P.direct_range and res.path_length > 1.5 * goal_dist
            direct = (not res.found or detour) and P.fallback and self._line_free(start, occ)
        dt_plan = _time.perf_counter() - t0
        self.replans += 1
        done = dict(replanned=True, plan_time=dt_plan, expanded=expanded)
        if direct:
            self._path, self._origin, self._k = np.array([self.goal], dtype=float), p.copy(), 0
            return self._out(c, "path", reason + " (direct line to the target)", **done)
        if not res.found:
            self._path = np.zeros((0, 2))
            return replace(self._hold_or_evade(c, f"no path ({res.reason})", no_way_out=c.inside), **done)
        if res.primitives_kind != P.primitives:
            reason += f" ({res.primitives_kind} primitives)"
        if reason == "waypoint reached" and self._keep_current(p, res, occ):
            self._k += 1
            return self._out(c, "path", "waypoint reached (current plan kept: the new one is not shorter by "
                                        "keep_margin)", **done)
        self._path = np.asarray(res.waypoints[1:], dtype=float)
        self._origin, self._k = p.copy(), 0
        if len(self._path) == 0:
            self._path = np.array([self.goal])
        return self._out(c, "path", reason, **done)

    def _direct_line(self) -> bool:
        """The plan is the direct line to the target (its one waypoint)."""
        return len(self._path) == 1 and self._k == 0 and bool(np.all(self._path[0] == self.goal))

    def _approach_turn(self, pose) -> float | None:
        """The heading to steer when the target lies inside one of the OS's turning circles
        (radius R of the kinematic primitives, with 25 % for the LOS, which turns wider) —
        steering at it would only orbit it: a turn away from it, until it lies outside both;
        None when it does."""
        R = 1.25 * self.params.astar.turn_radius
        x, y, psi = (float(v) for v in pose)
        for side in (1.0, -1.0):  # +1: the starboard circle
            cx, cy = x - side * R * math.sin(psi), y + side * R * math.cos(psi)
            if math.hypot(self.goal[0] - cx, self.goal[1] - cy) < R:
                return float(wrap_angle(psi - side * math.pi / 2))  # turn the other way
        return None

    def _near_cell(self, start, occ, tol: float) -> bool:
        """The start lies within ``tol`` of an obstructed cell of ``occ``."""
        return bool(np.any(occ & point_cells(start[:2], self.obstacles.shape, self.cell, tol=max(tol, 1e-9))))

    def _line_free(self, start, occ) -> bool:
        """The straight line to the target is free for the hull: the centre line and the two
        lines half a beam plus L/4 to either side (the path follower does not fly it exactly)."""
        d = np.asarray(self.goal) - np.asarray(start[:2])
        length = float(np.hypot(*d))
        if length == 0.0:
            return False
        chi = math.atan2(d[1], d[0])
        nx, ny = -math.sin(chi), math.cos(chi)
        w = self.params.os_radius / 2 + LENGTH / 4
        for off in (0.0, w, -w):
            x0, y0 = start[0] + off * nx, start[1] + off * ny
            if not (0.0 <= x0 <= self.extent[0] and 0.0 <= y0 <= self.extent[1]):
                continue
            if primitive_collides(occ, self.cell, x0, y0, chi, 0.0, length, self.params.astar.contact_tol):
                return False
        return True

    def _keep_current(self, p, res, occ) -> bool:
        """Hysteresis: the rest of the current plan is free and the new one not shorter by keep_margin."""
        if self._k + 1 >= len(self._path):
            return False
        rest = np.vstack([p[None, :], self._path[self._k + 1:]])
        if self._remaining_blocked_from(rest, occ):
            return False
        rest_len = float(np.sum(np.hypot(*np.diff(rest, axis=0).T)))
        new_len = float(np.sum(np.hypot(*np.diff(np.vstack([p[None, :], res.waypoints[1:]]), axis=0).T)))
        return new_len > rest_len - self.params.keep_margin

    # -- no path: hold position only where no TS will come -----------------------------------------
    def _threat(self, c: "_Step") -> TargetShip | None:
        """The TS whose CPA with the OS stopped here is the closest among the dangerous ones."""
        P = self.params
        # every TS in R_d (a released rule does not make a TS harmless); a wider margin while
        # already evading, so the OS does not stop and start on the TS's track
        margin = P.evade_distance + (LENGTH if self._mode == "evade" else 0.0)
        worst, worst_d = None, math.inf
        for ts, v in zip(c.ships, c.vel):
            if math.hypot(ts.x - c.p[0], ts.y - c.p[1]) > P.colregs.detection_radius:
                continue
            g = geometry(c.pose, (0.0, 0.0), (ts.x, ts.y, ts.psi), v)
            lim = ts.radius + P.os_radius + margin
            if 0.0 < g.tcpa < P.threat_horizon and g.dcpa < lim and g.dcpa < worst_d:
                worst, worst_d = ts, g.dcpa
            elif g.range < lim and g.range_rate < 0.0 and g.range < worst_d:
                worst, worst_d = ts, g.range
        return worst

    def _hold_or_evade(self, c: "_Step", reason: str, no_way_out: bool = False) -> PlannerOutput:
        P = self.params
        if not P.regions.escape:  # the thesis: DP whenever no path exists
            if self._mode != "dp" or self._hold_heading is None:
                self._hold_heading = float(c.pose[2])
            return self._out(c, "dp", reason, heading=self._hold_heading, no_way_out=no_way_out, speed=0.0)
        if c.inside or self._threat(c) is not None:
            # never hold position inside a region or in a TS's predicted path (the thesis' hazard,
            # Fig. 6.4.10): the minimum-risk manoeuvre takes the OS out of the TS's way
            what = "inside a region: leaving it" if c.inside else "evading a TS"
            out = self._manoeuvre(c, "evade", f"{reason}; {what}")
            return replace(out, no_way_out=no_way_out)
        if self._mode != "dp" or self._hold_heading is None:
            self._hold_heading = float(c.pose[2])
        return self._out(c, "dp", reason, heading=self._hold_heading, no_way_out=no_way_out, speed=0.0)

    # -- output --------------------------------------------------------------------------------
    def _out(self, c: "_Step", mode: str, reason: str, *, replanned: bool = False, plan_time: float = 0.0,
             expanded: int = 0, heading: float | None = None, speed: float | None = None,
             no_way_out: bool = False) -> PlannerOutput:
        P = self.params
        wps = self._path[self._k:self._k + P.forward] if mode == "path" else np.zeros((0, 2))
        start = self._origin if self._k == 0 or self._k > len(self._path) else self._path[self._k - 1]
        if mode == "path" and self._direct_line():
            start = c.p  # straight at the target from where she is (a line-of-sight follower
            # along the first line, 90 deg off it, overshot and orbited a target 5 m away)
        if speed is None:
            speed = P.speed if mode == "path" or mode in HEADING_MODES else 0.0
        res = PlannerOutput(
            t=c.t, mode=mode, waypoints=wps.copy(), path=self._path.copy(), origin=self._origin.copy(),
            segment_start=np.array(start, dtype=float).copy(), replanned=replanned, reason=reason,
            rules=c.rules, regions=c.regions, blocked=c.occ, activity=c.z, inside_region=c.inside,
            no_way_out=no_way_out, trapped=no_way_out and mode == "dp", heading=heading, speed=float(speed),
            plan_time=plan_time, expanded=expanded,
        )
        if mode not in ("give_way", "evade"):
            self._man = None
        self._mode = mode
        self.last = res
        return res


@dataclass(eq=False)
class _PortWatch:
    """A TS crossing from port, watched for Rule 17(c): the OS's highest heading since the watch
    began (port alterations are measured from it), her heading then and the signs of
    :func:`cse1.guidance.colregs.beam_offsets` then [rad], and the tracker's count of released rules
    then (the watch ends with the next release too: the two tests of past and clear differ by
    the heading they measure the OS's beam from)."""

    high: float
    onset: float
    signs: tuple
    releases: int
    margin: bool = False  # armed after a release, on a CPA the safe distance plus a margin
    closest: float = math.inf  # the smallest CPA ahead at the speed she had, since [m]


@dataclass(eq=False)
class _Step:
    """What one update knows, filled stage by stage."""

    t: float
    pose: np.ndarray
    p: np.ndarray
    v_os: np.ndarray
    ships: tuple
    vel: np.ndarray
    rules: tuple = ()
    geos: list = field(default_factory=list)
    regions: tuple = ()
    raw: np.ndarray | None = None
    blocked: np.ndarray | None = None
    own: np.ndarray | None = None
    owners: list = field(default_factory=list)
    inside: bool = False
    escape_failed: bool = False
    goal_blocked: bool = False
    z: np.ndarray | None = None
    occ: np.ndarray | None = None


def _turning(psi0: float, waypoints) -> float:
    """The total heading change [rad] along a polyline of waypoints, from the heading ``psi0``."""
    d = np.diff(np.asarray(waypoints, dtype=float), axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-9]
    if len(d) == 0:
        return 0.0
    headings = np.concatenate([[psi0], np.arctan2(d[:, 1], d[:, 0])])
    return float(np.sum(np.abs(wrap_angle(np.diff(headings)))))


def _still_safe(track: np.ndarray, duties, distance: float, params) -> bool:
    """The predicted track keeps every TS beyond ``distance`` over the horizon."""
    t = np.arange(track.shape[0]) * params.step
    for d in duties:
        ts = np.asarray(d.position) + t[:, None] * np.asarray(d.velocity)
        if np.min(np.hypot(*(track - ts).T)) < distance:
            return False
    return True
