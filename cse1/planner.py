"""The receding-horizon path planner: BINN map, COLREGs regions and hybrid A* in a moving world.

Thesis (Fleischer 2020) 4.2.1, 4.2.2, 4.2.5 and 6.4: the environment is treated as
quasi-static during each search (4.2.1); the BINN landscape is updated with the obstacles and
the avoidance regions of the target ships (TS), hybrid A* plans from the vessel's current pose
to the target, and the next waypoint (WP) is handed to the path follower. The thesis plans
again each time a WP is reached and recommends replanning also when the world changes; when
no path exists the vessel enters DP mode (holds position).

:class:`RecedingHorizonPlanner` does this, called at a fixed rate by the loop
(:func:`cse1.runner.run`), one way only: it reads the OS pose and velocity and the TS
snapshots, and returns a :class:`PlannerOutput` (mode, WPs to follow, why it replanned). It
knows nothing of the vessel model or the path follower.

Each update
-----------
1. Goal: within the radius of acceptance r of the target -> mode ``"done"``.
2. Rules: one :class:`cse1.colregs.EncounterTracker` per TS (held until past and clear).
3. Regions: every TS in R_d is a disk obstacle (4.2.4; the cells whose centre is within its
   radius plus ``RegionParams.clearance_head_on``) unless the OS stands on (5), and a TS
   with a HO/GW/OT rule gets its
   :func:`cse1.colregs.avoidance_region`, rasterised onto the grid. Trap fix (``RegionParams.escape``): the
   cells the OS is in are never blocked by a region, and if the OS is inside a region an
   escape corridor to free water, away from the TS and never through the TS core, is cut out
   (:func:`cse1.colregs.escape_corridor`).
4. BINN: the obstacle input is the static cells plus the region cells; the network is run
   to its steady state from its last state (quasi-static between updates, 4.2.1), or
   evolved for the time since the last update (``binn_mode="evolve"``).
   The search sees the cells with z > 0 (4.2.6) and every input obstacle cell.
5. Stand-on (Rule 17): a TS to which the OS is stand-on gets no region (keep course and
   speed); once the time to the CPA is below ``RegionParams.stand_on_act_time`` and the CPA
   is close, the OS acts: it stops (DP, Rule 8(e)) until the TS's range is opening and
   larger than twice the TS disk with the HO clearance (so that the TS disk no longer
   stands in the way of the replanned route).
6. Replan when (a) there is no plan, (b) the first forwarded WP is reached (acceptance circle
   (5.4.3) or passed along its segment), (c) the rest of the plan now crosses a blocked cell,
   (d) a rule with a region began or ended (a TS detected, a rule released: "the path is
   completely replanned", 6.4.2; a stand-on rule changes nothing: keep course), or (e)
   ``replan_interval`` has passed. Not (only) when a
   WP is reached, as the thesis recommends.
7. No path: DP mode — except inside a region, where the OS never holds position (the
   thesis' hazard) but evades as below. While in DP, a TS whose CPA with the stopped OS is closer than its disk
   plus ``evade_distance`` within ``threat_horizon`` makes the OS evade (mode
   ``"evade"``): it moves at right angles away from the TS's track (a minimum-risk
   manoeuvre; DNV GL's MRC, thesis ch. 7 further work).

Conventions: {n} x North, y East, psi from North towards East [rad]; grids ``grid[i, j]`` are
the cells centred at ((i + 1/2) dX, (j + 1/2) dY).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from . import checks
from .binn import BINN, BINNParams
from .colregs import (
    AvoidanceRegion,
    ColregsParams,
    Encounter,
    EncounterTracker,
    RegionParams,
    avoidance_region,
    disk_cells,
    escape_corridor,
    geometry,
    point_cells,
)
from .errors import InputError, NonFiniteError, ParameterError, ShapeError
from .frames import wrap_angle
from .hybrid_astar import HybridAStarParams, plan, primitive_collides
from .overlays import TargetShip
from .vessel import LENGTH

__all__ = ["MODES", "PlannerParams", "PlannerOutput", "RecedingHorizonPlanner"]

#: Planner modes: follow WPs, hold position, evade a TS, target reached.
MODES = ("path", "dp", "evade", "done")

_RULES_WITH_REGION = (
    Encounter.HEAD_ON,
    Encounter.GIVE_WAY,
    Encounter.OVERTAKING_PORT,
    Encounter.OVERTAKING_STARBOARD,
)


def _with_region(rules) -> tuple:
    """The rules that shape the map (stand-on and none do not: keep course and speed)."""
    return tuple(r if r in _RULES_WITH_REGION else Encounter.NONE for r in rules)


@dataclass(frozen=True)
class PlannerParams:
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
        Replan at least this often (None: only on the triggers in the module docstring).
    binn_mode : {"steady", "evolve"}
        "steady" (the thesis, 4.2.1): at each update the network is iterated from its last
        state to the steady state (quasi-static between updates; with the default mu = 1 the
        steady state is unique, so the warm start changes only the cost). "evolve": (4.1.1)
        is integrated for the time between updates only, so the map lags a moving TS.
    fallback : bool, default True
        When the search fails, try the other primitive set, then the straight line to the
        target if it is free. (Fixed-length straight primitives often cannot reach a target
        1.5 m from two map edges: every child leaves the map or lands in a closed cell.)
    direct_range : float, default 6.0  [m]
        Within this distance of the target, a free straight line to it is taken without a
        search (the last approach; fixed-length primitives otherwise loop around a target
        they overshoot). 0 disables it.
    keep_margin : float, default 1.0  [m]
        Hysteresis of the receding horizon: when a WP is reached and the rest of the current
        plan is still free, a new plan replaces it only if it is shorter than the rest by more
        than this margin (replanning from a slightly different pose must not flip the route;
        a blocked plan or a change of rules always replans).
    evade_distance : float, default 2 L = 2.21  [m]
        Margin added to the two disks for the DP threat test (module docstring, 7): a stopped
        OS evades a TS whose CPA with it would be closer than the two radii plus this.
    threat_horizon : float, default 60.0  [s]
        How far ahead the DP threat test looks (time to that CPA). Long, because a stopped
        OS needs time to turn and gather way: with 25 s a slow TS (0.1 m/s) crossing onto a
        stopped OS was evaded only 2.6 m away, too late.
    os_radius : float, default L / 2  [m]
        Radius of the OS disk (collisions, threat test).
    binn, colregs, regions, astar
        Parameters of the blocks (defaults: :class:`~cse1.binn.BINNParams`,
        :class:`~cse1.colregs.ColregsParams`, :class:`~cse1.colregs.RegionParams`,
        :class:`~cse1.hybrid_astar.HybridAStarParams` with ``goal_radius = acceptance``).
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
    direct_range: float = 6.0
    keep_margin: float = 1.0
    evade_distance: float = 2 * LENGTH
    threat_horizon: float = 60.0
    os_radius: float = LENGTH / 2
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
        for name, cls in (("binn", BINNParams), ("colregs", ColregsParams), ("regions", RegionParams)):
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"PlannerParams.{name} must be a {cls.__name__}, got {getattr(self, name)!r}")
        if self.astar is None:
            object.__setattr__(self, "astar", HybridAStarParams(goal_radius=self.acceptance))
        elif not isinstance(self.astar, HybridAStarParams):
            raise ParameterError(f"PlannerParams.astar must be a HybridAStarParams, got {self.astar!r}")

    def replace(self, **changes) -> "PlannerParams":
        """A copy with some fields changed (validated like a new instance)."""
        return replace(self, **changes)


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
        The heading to hold (DP) or steer (evade).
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
        self.reset()

    # ------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget plans, rules and the BINN state."""
        self.binn.reset()
        self._trackers: list[EncounterTracker] = []
        self._acting: list[bool] = []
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

    def update(self, t: float, os_pose, os_velocity, ships: Sequence[TargetShip], ship_velocities) -> PlannerOutput:
        """One planner step at time ``t`` [s].

        Parameters
        ----------
        t : float
            Time [s] (non-decreasing between calls).
        os_pose : (x, y, psi)
            OS pose in {n} [m, m, rad].
        os_velocity : (x_dot, y_dot)
            OS velocity over ground in {n} [m/s].
        ships : sequence of cse1.overlays.TargetShip
            Snapshots of all TS (the same ships, in the same order, at every call; the
            planner only acts on those inside the detection region).
        ship_velocities : (n, 2) array
            Their NE velocities [m/s].

        Returns
        -------
        PlannerOutput
        """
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
                raise ParameterError(f"ships[{k}] must be a cse1.overlays.TargetShip, got {type(s).__name__}")
        vel = np.asarray(ship_velocities, dtype=float).reshape(-1, 2) if len(ships) else np.zeros((0, 2))
        if vel.shape != (len(ships), 2):
            raise ShapeError(f"ship_velocities must have shape ({len(ships)}, 2), got {np.shape(ship_velocities)}")
        if not np.all(np.isfinite(vel)):
            raise NonFiniteError(f"ship_velocities must be finite, got {vel.tolist()!r}")
        if not self._trackers or len(self._trackers) != len(ships):
            self._trackers = [EncounterTracker(P.colregs) for _ in ships]
            self._acting = [False] * len(ships)

        p = pose[:2]
        shape = self.obstacles.shape
        # 2. rules -------------------------------------------------------------------------
        rules = []
        geos = []
        for k, (ts, v) in enumerate(zip(ships, vel)):
            if math.hypot(ts.x - p[0], ts.y - p[1]) == 0.0:  # coincident: keep the rule
                rules.append(self._trackers[k].state)
                geos.append(None)
                continue
            rules.append(self._trackers[k].update(pose, v_os, (ts.x, ts.y, ts.psi), v))
            geos.append(self._trackers[k].last_geometry)
            if geos[-1].range > P.colregs.detection_radius:
                self._acting[k] = False
        rules_t = tuple(rules)

        # 3. regions and the trap fix --------------------------------------------------------
        regions: list[AvoidanceRegion] = []
        raw = np.zeros(shape, dtype=bool)
        core = np.zeros(shape, dtype=bool)
        region_owner: list[tuple[np.ndarray, TargetShip]] = []
        centres = (np.stack(np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij"), -1) + 0.5) * self.cell
        for ts, rule in zip(ships, rules_t):
            d_ts = math.hypot(ts.x - p[0], ts.y - p[1])
            if d_ts > P.colregs.detection_radius:
                continue
            core |= disk_cells((ts.x, ts.y), ts.radius + P.regions.core_clearance, shape, self.cell)
            if rule is Encounter.STAND_ON:
                continue  # keep course and speed (Rule 17): the stand-on logic below decides
            # 4.2.4: every other detected TS is a disk obstacle (cells whose centre is within
            # its radius plus the HO clearance)
            disk = np.hypot(centres[..., 0] - ts.x, centres[..., 1] - ts.y) <= ts.radius + P.regions.clearance_head_on
            raw |= disk
            region_owner.append((disk, ts))
            if rule in _RULES_WITH_REGION:
                reg = avoidance_region(rule, pose, P.speed, (ts.x, ts.y, ts.psi), ts.speed, ts.radius, P.regions)
                regions.append(reg)
                cells = reg.cells(shape, self.cell, P.regions.rasterise)
                raw |= cells
                region_owner.append((cells, ts))
        own = point_cells(p, shape, self.cell)
        inside = bool(np.any(raw & own))
        blocked = raw.copy()
        escape_failed = False
        if P.regions.escape and inside:
            # lead away from the TS whose region the OS is in (the nearest one)
            owners = [ts for cells, ts in region_owner if np.any(cells & own)]
            near = min(owners, key=lambda s: math.hypot(s.x - p[0], s.y - p[1]))
            corridor = escape_corridor(raw, self.obstacles | (core & ~own), own, (near.x, near.y), self.cell)
            blocked &= ~own
            if corridor is None:
                escape_failed = True
            else:
                blocked &= ~corridor
        occ_input = self.obstacles | blocked

        # 4. BINN ---------------------------------------------------------------------------
        goal_blocked = bool(occ_input[self.goal_cell])
        if goal_blocked:
            z = self.binn.landscape if self.binn.landscape is not None else np.zeros(shape)
        elif P.binn_mode == "steady" or self._t_last is None:
            z = self.binn.steady_state(occ_input, self.goal_cell, warm_start=self._t_last is not None)
        else:
            z = self.binn.evolve(occ_input, self.goal_cell, max(t - self._t_last, 0.0))
        # the search sees z > 0 (4.2.6) too, except where the trap fix cut cells free: a
        # neuron that was an obstacle a moment ago still has activity > 0 while it decays
        cut = own | (raw & ~blocked)
        occ = occ_input | ((z > 0) & ~cut)
        self._t_last = t

        def out(mode, reason, replanned=False, plan_time=0.0, expanded=0, heading=None, no_way_out=False):
            wps = self._path[self._k:self._k + P.forward] if mode == "path" else np.zeros((0, 2))
            start = self._origin if self._k == 0 or self._k > len(self._path) else self._path[self._k - 1]
            res = PlannerOutput(
                t=t, mode=mode, waypoints=wps.copy(), path=self._path.copy(), origin=self._origin.copy(),
                segment_start=np.array(start, dtype=float).copy(),
                replanned=replanned, reason=reason, rules=rules_t, regions=tuple(regions),
                blocked=occ, activity=z, inside_region=inside, no_way_out=no_way_out,
                trapped=no_way_out and mode == "dp", heading=heading,
                plan_time=plan_time, expanded=expanded,
            )
            self._mode = mode
            self.last = res
            return res

        # 1. goal ---------------------------------------------------------------------------
        if math.hypot(self.goal[0] - p[0], self.goal[1] - p[1]) <= P.acceptance:
            self._path = np.zeros((0, 2))
            return out("done", "target reached")

        # 5. stand-on: act when the TS does not give way (Rule 17) -------------------------------
        for k, (rule, g) in enumerate(zip(rules_t, geos)):
            if rule is Encounter.STAND_ON and g is not None and not self._acting[k]:
                limit = ships[k].radius + P.os_radius + P.regions.clearance_head_on
                if 0.0 < g.tcpa < P.regions.stand_on_act_time and g.dcpa < limit:
                    self._acting[k] = True
            if (self._acting[k] and g is not None and g.range_rate > 0.0
                    and g.range > 2 * (ships[k].radius + P.regions.clearance_head_on)):
                self._acting[k] = False  # the TS has passed and is clear of its disk: resume
        acting = [k for k, a in enumerate(self._acting) if a]

        # threats to a stopped OS (for DP): CPA of each TS with the OS standing still
        def threat() -> TargetShip | None:
            # every TS in R_d (a released rule does not make a TS harmless); a wider margin
            # while already evading, so the OS does not stop and start on the TS's track
            margin = P.evade_distance + (LENGTH if self._mode == "evade" else 0.0)
            worst, worst_d = None, math.inf
            for ts, v in zip(ships, vel):
                if math.hypot(ts.x - p[0], ts.y - p[1]) > P.colregs.detection_radius:
                    continue
                g = geometry(pose, (0.0, 0.0), (ts.x, ts.y, ts.psi), v)
                lim = ts.radius + P.os_radius + margin
                if 0.0 < g.tcpa < P.threat_horizon and g.dcpa < lim and g.dcpa < worst_d:
                    worst, worst_d = ts, g.dcpa
                elif g.range < lim and g.range_rate < 0.0 and g.range < worst_d:
                    worst, worst_d = ts, g.range
            return worst

        def evade_heading(ts: TargetShip) -> float:
            """At right angles to the TS's course, away from its track; else straight away from
            the TS; the first of these whose next 3 m are clear of static obstacles and inside
            the map (else the first)."""
            c, s = math.cos(ts.psi), math.sin(ts.psi)
            y_o = -s * (p[0] - ts.x) + c * (p[1] - ts.y)  # OS offset to the TS's starboard
            side = 1.0 if y_o >= 0.0 else -1.0
            away = math.atan2(p[1] - ts.y, p[0] - ts.x)
            cands = [ts.psi + side * math.pi / 2, away, ts.psi - side * math.pi / 2]
            for h in cands:
                if self._inside_map(p) and not primitive_collides(self.obstacles, self.cell, float(p[0]), float(p[1]),
                                                                  h, 0.0, 3.0, P.astar.contact_tol):
                    return float(wrap_angle(h))
            return float(wrap_angle(cands[0]))

        def hold_or_evade(reason: str, no_way_out: bool = False) -> PlannerOutput:
            if not P.regions.escape:  # the thesis: DP whenever no path exists
                if self._mode not in ("dp",) or self._hold_heading is None:
                    self._hold_heading = float(pose[2])
                return out("dp", reason, heading=self._hold_heading, no_way_out=no_way_out)
            if inside:
                # never hold position inside a region (the thesis' hazard, Fig. 6.4.10):
                # the minimum-risk manoeuvre is to get out of the TS's way
                owners = [ts for cells, ts in region_owner if np.any(cells & own)]
                ts = min(owners, key=lambda s: math.hypot(s.x - p[0], s.y - p[1]))
                return out("evade", reason + "; inside a region: leaving it", heading=evade_heading(ts),
                           no_way_out=no_way_out)
            ts = threat()
            if ts is not None:
                return out("evade", reason + "; evading a TS", heading=evade_heading(ts), no_way_out=no_way_out)
            if self._mode not in ("dp",) or self._hold_heading is None:
                self._hold_heading = float(pose[2])
            return out("dp", reason, heading=self._hold_heading, no_way_out=no_way_out)

        if acting:
            self._path = np.zeros((0, 2))
            return hold_or_evade("stand-on: the TS is not giving way, the OS stops (Rule 17)")

        if escape_failed:
            self._path = np.zeros((0, 2))
            return hold_or_evade("inside an avoidance region with no way out", no_way_out=True)

        # 6. replan? ------------------------------------------------------------------------
        reason = None
        if len(self._path) == 0 or self._mode != "path":
            reason = "no plan"
        elif _with_region(rules_t) != _with_region(self._rules_at_plan):
            reason = "rules changed"
        elif P.replan_on_waypoint and self._reached(p):
            reason = "waypoint reached"
        elif not P.replan_on_waypoint and self._k < len(self._path) and self._reached(p):
            while self._k < len(self._path) and self._reached(p):
                self._k += 1
            if self._k >= len(self._path):
                reason = "waypoints reached"
        if reason is None and self._remaining_blocked(p, occ):
            reason = "path blocked"
        if reason is None and P.replan_interval is not None and t - self._t_plan >= P.replan_interval:
            reason = "replan interval"
        if reason is None:
            return out("path", "following")

        # the search ------------------------------------------------------------------------
        self._rules_at_plan = rules_t
        self._t_plan = t
        if not self._inside_map(p):
            q = np.clip(p, 0.25, np.array(self.extent) - 0.25)
            self._path, self._origin, self._k = q[None, :].copy(), p.copy(), 0
            return out("path", "outside the map: back inside", replanned=False)
        if goal_blocked:
            self._path = np.zeros((0, 2))
            return hold_or_evade("the target cell is blocked")
        start_hit = bool(np.any(occ & point_cells(p, shape, self.cell)))
        if start_hit:
            self._path = np.zeros((0, 2))
            return hold_or_evade("the OS is in a blocked cell (no escape)", no_way_out=inside)
        t0 = _time.perf_counter()
        start = (float(p[0]), float(p[1]), float(pose[2]))

        def line_free() -> bool:
            d = np.asarray(self.goal) - p
            length = float(np.hypot(*d))
            return length > 0 and not primitive_collides(occ, self.cell, start[0], start[1], math.atan2(d[1], d[0]),
                                                         0.0, length, P.astar.contact_tol)

        goal_dist = math.hypot(self.goal[0] - p[0], self.goal[1] - p[1])
        res = None
        expanded = 0
        direct = goal_dist <= P.direct_range and line_free()
        if not direct:
            kinds = [P.primitives] + ([k for k in ("straight", "kinematic") if k != P.primitives] if P.fallback else [])
            try:
                for kind in kinds:
                    res = plan(occ, self.cell, start, self.goal, primitives=kind, heuristic=P.heuristic,
                               activity=z, params=P.astar, record_tree=False)
                    expanded += res.expanded
                    if res.found:
                        break
            except InputError as exc:  # e.g. the start touching a blocked cell
                self._path = np.zeros((0, 2))
                return hold_or_evade(f"no path: {exc}", no_way_out=inside)
            direct = not res.found and P.fallback and line_free()
        dt_plan = _time.perf_counter() - t0
        self.replans += 1
        if direct:
            self._path = np.array([self.goal], dtype=float)
            self._origin = p.copy()
            self._k = 0
            return out("path", reason + " (direct line to the target)", replanned=True,
                       plan_time=dt_plan, expanded=expanded)
        if not res.found:
            self._path = np.zeros((0, 2))
            o = hold_or_evade(f"no path ({res.reason})", no_way_out=inside)
            return replace(o, replanned=True, plan_time=dt_plan, expanded=expanded)
        if res.primitives_kind != P.primitives:
            reason += f" ({res.primitives_kind} primitives)"
        if reason == "waypoint reached" and self._k + 1 < len(self._path):
            rest = np.vstack([p[None, :], self._path[self._k + 1:]])
            if not self._remaining_blocked_from(rest, occ):
                rest_len = float(np.sum(np.hypot(*np.diff(rest, axis=0).T)))
                new_len = float(np.sum(np.hypot(*np.diff(np.vstack([p[None, :], res.waypoints[1:]]), axis=0).T)))
                if new_len > rest_len - P.keep_margin:
                    self._k += 1
                    return out("path", "waypoint reached (current plan kept: the new one is not shorter by keep_margin)",
                               replanned=True, plan_time=dt_plan, expanded=expanded)
        self._path = np.asarray(res.waypoints[1:], dtype=float)
        self._origin = p.copy()
        self._k = 0
        if len(self._path) == 0:
            self._path = np.array([self.goal])
        return out("path", reason, replanned=True, plan_time=dt_plan, expanded=expanded)
