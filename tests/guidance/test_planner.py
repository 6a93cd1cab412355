"""Tests of cse1.guidance.planner: the receding-horizon planner (4.2.1, 4.2.5, 6.4) without MuJoCo.

Closed loops drive a trivial unicycle here (x += u h cos psi, y += u h sin psi, heading set at
once towards the first forwarded waypoint, or to ``out.heading`` at ``out.speed`` in the
heading modes), or the kinematic vessel with LOS for the thesis head-on. Truth is independent
of the planner: collision checks by sampling the waypoint polylines against the obstacle cells,
CPA geometry from cse1.guidance.colregs.geometry, rules from cse1.guidance.colregs.classify, predicted tracks of a
manoeuvre integrated here (a turn at U / R, then straight; a stop decaying as exp(-t / 8 s)),
and hand-made geometry.

Two planners: the default one (the rules-of-the-road stage: give way by a steady apparent
alteration, stand on, act by Rule 17(a)(ii)) and the thesis' one (``THESIS``: regions and
hybrid A* alone, DP whenever no path exists), with the trap fix (``THESIS_FIX``) where a test
is about the search map.
"""

from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest

import cse1.guidance.planner as planner_mod
from cse1.errors import Cse1Error, InputError, NonFiniteError, ParameterError, ShapeError
from cse1.guidance.colregs import ColregsParams, Encounter, RegionParams, classify, geometry
from cse1.guidance.los import LOSGuidance, LOSParams
from cse1.guidance.overlays import TargetShip
from cse1.guidance.planner import HEADING_MODES, MODES, PlannerOutput, PlannerParams, RecedingHorizonPlanner
from cse1.guidance.world import World, thesis_target_ship
from cse1.physics.kinematic import KinematicVessel

E = Encounter
CELL = (3.0, 3.0)
U = 0.2
L = 1.105
R_TS = L / 2
EMPTY = np.zeros((14, 14), bool)
NO_SHIPS = ((), np.zeros((0, 2)))
SAFE = 2 * L  # PlannerParams.safe_distance: the distance to keep to every TS
TARGET = SAFE + L  # what a manoeuvre aims at (cse1.guidance.avoidance: safe distance + L)
TURN_R = 1.5 * 2.368  # ManoeuvreParams.turn_radius: the predicted turn [m]
MIN_ALT = math.radians(35.0)  # Rule 8(b): the smallest apparent alteration
#: the thesis' planner: regions and hybrid A*, DP whenever no path exists (its trap, Fig. 6.4.10)
THESIS = PlannerParams(rules_of_the_road=False, regions=RegionParams(escape=False))
#: the thesis' planner with the trap fix (no rules-of-the-road stage): the search map alone
THESIS_FIX = PlannerParams(rules_of_the_road=False)


def ts_vel(ts: TargetShip) -> tuple[float, float]:
    return ts.speed * math.cos(ts.psi), ts.speed * math.sin(ts.psi)


def polyline_samples(points, step=0.02):
    pts = np.asarray(points, float)
    out = [pts[:1]]
    for a, b in itertools.pairwise(pts):
        n = max(2, math.ceil(np.hypot(*(b - a)) / step) + 1)
        out.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
    return np.vstack(out)


def hits_cells(samples, occ, cell=CELL):
    """The samples (n, 2) that lie in a closed obstructed cell or off the map (a list)."""
    pts = np.asarray(samples, float).reshape(-1, 2)
    nx, ny = occ.shape
    x, y = pts[:, 0], pts[:, 1]
    bad = ~((x >= 0.0) & (x <= nx * cell[0]) & (y >= 0.0) & (y <= ny * cell[1]))
    fi, fj = x / cell[0], y / cell[1]
    # a point on a cell border belongs to both closed cells: floor(u) and ceil(u) - 1
    for i in (np.floor(fi), np.ceil(fi) - 1):
        for j in (np.floor(fj), np.ceil(fj) - 1):
            ok = ~bad & (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
            hit = np.zeros(len(pts), bool)
            hit[ok] = occ[i[ok].astype(int), j[ok].astype(int)]
            bad |= hit
    return [tuple(p) for p in pts[bad]]


def plan_polyline(out: PlannerOutput):
    return np.vstack([out.origin[None, :], out.path])


def drive(planner, start, *, ships=None, T=400.0, h=0.05, every=10, speed=U, u0=None):
    """Trivial unicycle: the heading is set at once towards the first forwarded WP (mode
    "path", speed U), to ``out.heading`` at ``out.speed`` (the heading modes), or held at rest
    ("dp"). ``ships(t)`` gives (ships, velocities); the planner sees the velocity the unicycle
    has (``u0``, default U, before the first update). Returns the outputs and the track rows
    (t, x, y, psi, u)."""
    x, y, psi = start
    u = speed if u0 is None else u0
    outs, track = [], [(0.0, x, y, psi, u)]
    out = None
    k = 0
    while k * h <= T:
        t = k * h
        sh, sv = ships(t) if ships is not None else NO_SHIPS
        if k % every == 0:
            out = planner.update(t, (x, y, psi), (u * math.cos(psi), u * math.sin(psi)), sh, sv)
            outs.append(out)
            if out.mode == "done":
                break
        if out.mode == "path":
            wp = out.waypoints[0]
            psi = math.atan2(wp[1] - y, wp[0] - x)
            u = speed
        elif out.mode in HEADING_MODES:
            psi, u = out.heading, out.speed
        else:
            u = 0.0
        x += u * h * math.cos(psi)
        y += u * h * math.sin(psi)
        k += 1
        track.append((k * h, x, y, psi, u))
    return outs, np.array(track)


def alteration(heading, psi0):
    """The alteration of course [rad] from psi0 to heading, + starboard (pi: a turn to starboard)."""
    a = math.remainder(heading - psi0, 2 * math.pi)
    return math.pi if abs(abs(a) - math.pi) < 1e-9 else a


def predicted_track(pose, heading, speed=U, stop=False, horizon=120.0, dt=0.1, speed0=None):
    """The OS's track (n, 2) at t = 0, dt, ... horizon: a turn towards ``heading`` at the rate
    u / TURN_R (the side of ``alteration``) while the speed goes from ``speed0`` (default
    ``speed``) to ``speed`` with a time constant of 8 s, then straight; with ``stop`` the heading
    is kept and the speed decays from ``speed0`` as exp(-t / 8 s). Midpoint integration,
    independent of cse1."""
    x, y, psi = (float(v) for v in pose)
    goal = psi + alteration(heading, psi)
    u0 = speed if speed0 is None else speed0
    pts = [(x, y)]
    for k in range(round(horizon / dt)):
        t = k * dt
        decay = math.exp(-(t + dt / 2) / 8.0)
        u = u0 * decay if stop else speed - (speed - u0) * decay
        rate = max(u, 0.05) / TURN_R
        dpsi = 0.0 if stop else math.copysign(min(abs(goal - psi), rate * dt), goal - psi)
        mid = psi + dpsi / 2
        x, y, psi = x + u * dt * math.cos(mid), y + u * dt * math.sin(mid), psi + dpsi
        pts.append((x, y))
    return np.array(pts)


def closest(track, ts, vel, horizon, dt=0.1):
    """Smallest distance [m] between the track (sampled at dt) and the TS on its straight line,
    within ``horizon`` s, and the time [s] of it."""
    n = min(len(track), round(horizon / dt) + 1)
    t = np.arange(n) * dt
    d = np.hypot(*(track[:n] - (np.array([ts.x, ts.y]) + t[:, None] * np.asarray(vel))).T)
    k = int(np.argmin(d))
    return float(d[k]), float(t[k])


def stopped_threat(os_xy, ts, vel, margin=2 * L, horizon=60.0):
    """The TS's straight track comes within its disk + the OS disk + margin of the OS stopped at
    os_xy, closing now, with the CPA within ``horizon`` (or already that close and closing):
    closed-form CPA, independent of cse1.guidance.colregs."""
    dp = np.array([ts.x - os_xy[0], ts.y - os_xy[1]])
    v = np.asarray(vel, float)
    lim = ts.radius + L / 2 + margin
    vv = float(v @ v)
    if vv == 0.0 or float(dp @ v) >= 0.0:
        return False  # not closing
    t_cpa = -float(dp @ v) / vv
    d_cpa = float(np.hypot(*(dp + t_cpa * v)))
    return (t_cpa < horizon and d_cpa < lim) or float(np.hypot(*dp)) < lim


def may_act(g):
    """Rule 17(a)(ii) as PlannerParams documents it: within 10 m or 30 s, with the risk
    (CPA < 10 L within 180 s)."""
    soon = g.range <= 10.0 or 0.0 < g.tcpa <= 30.0
    return soon and 0.0 < g.tcpa <= 180.0 and g.dcpa < 10 * L


def cpa_unsafe(g, r_ts=R_TS):
    """The predicted CPA is closer than the safe distance + L + the TS radius."""
    return g.dcpa < SAFE + L + r_ts


# --------------------------------------------------------------------------------------------
# empty world, done, static obstacles
# --------------------------------------------------------------------------------------------


def test_empty_world_one_plan_then_follow_to_the_goal():
    goal = (40.5, 1.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    out = pl.update(0.0, (1.5, 40.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert out.mode == "path" and out.replanned and out.reason == "no plan"
    assert out.rules == () and out.regions == () and not out.inside_region and not out.trapped
    assert out.heading is None and out.plan_time > 0.0 and out.expanded > 0
    np.testing.assert_allclose(out.origin, (1.5, 40.5))
    # the plan ends at the goal, is collision-free and nearly straight
    assert math.dist(out.path[-1], goal) <= 0.5 + 1e-9
    line = plan_polyline(out)
    assert not hits_cells(polyline_samples(line), np.zeros_like(EMPTY))
    length = float(np.sum(np.hypot(*np.diff(line, axis=0).T)))
    assert length <= 1.1 * math.dist((1.5, 40.5), goal)
    # one WP forwarded (the thesis), the first of the plan
    assert out.waypoints.shape == (1, 2)
    np.testing.assert_array_equal(out.waypoints[0], out.path[0])
    # the same pose again: nothing to do
    again = pl.update(0.5, (1.5, 40.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert again.mode == "path" and not again.replanned and again.reason == "following"
    np.testing.assert_array_equal(again.path, out.path)
    assert again.plan_time == 0.0 and again.expanded == 0
    assert pl.replans == 1


def test_empty_world_unicycle_reaches_the_goal():
    goal = (40.5, 1.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    outs, track = drive(pl, (1.5, 40.5, 0.0), T=400.0, h=0.1, every=10)
    assert outs[-1].mode == "done" and outs[-1].reason == "target reached"
    assert math.dist(track[-1, 1:3], goal) <= 0.5
    assert all(o.mode in ("path", "done") for o in outs)
    # at speed U along a near-straight route: 55 m in well under 1.2 x 55 / 0.2 s
    assert track[-1, 0] < 1.2 * math.dist((1.5, 40.5), goal) / U
    # each update's mode is one of MODES, and done carries no WPs
    assert {o.mode for o in outs} <= set(MODES)
    assert outs[-1].waypoints.shape == (0, 2)


@pytest.mark.parametrize(
    "offset, done", [(0.0, True), (0.3, True), (0.5, True), (0.5001, False), (0.8, False)]
)
def test_done_within_acceptance(offset, done):
    goal = (20.5, 20.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    p = (goal[0] + offset, goal[1], 1.0)
    out = pl.update(0.0, p, (0.0, 0.0), *NO_SHIPS)
    assert (out.mode == "done") is done
    if done:
        assert out.path.shape == (0, 2) and not out.replanned
    # a custom acceptance radius
    pl2 = RecedingHorizonPlanner(EMPTY, CELL, goal, PlannerParams(acceptance=1.0))
    assert pl2.update(0.0, p, (0.0, 0.0), *NO_SHIPS).mode == ("done" if offset <= 1.0 else "path")


def wall_with_gap():
    occ = np.zeros((14, 14), bool)
    occ[7, :] = True  # x in [21, 24] m
    occ[7, 6:8] = False  # the gap: y in [18, 24] m
    return occ


def test_wall_with_a_gap_plan_goes_through_the_gap():
    occ = wall_with_gap()
    for start, goal in (
        ((4.5, 10.5, 0.0), (37.5, 10.5)),
        ((4.5, 37.5, 0.5), (37.5, 34.5)),
        ((37.5, 2.5, math.pi), (2.5, 40.5)),
    ):
        pl = RecedingHorizonPlanner(occ, CELL, goal)
        out = pl.update(0.0, start, (0.0, 0.0), *NO_SHIPS)
        assert out.mode == "path", out.reason
        samples = polyline_samples(plan_polyline(out))
        assert not hits_cells(samples, occ), start
        in_wall = samples[(samples[:, 0] >= 21.0) & (samples[:, 0] <= 24.0)]
        assert len(in_wall) > 0
        assert np.all((in_wall[:, 1] > 18.0) & (in_wall[:, 1] < 24.0))
        assert math.dist(out.path[-1], goal) <= 0.5 + 1e-9
        # the search saw the wall
        assert np.all(out.blocked[occ])


def test_wall_with_a_gap_closed_loop():
    occ = wall_with_gap()
    goal = (37.5, 10.5)
    pl = RecedingHorizonPlanner(occ, CELL, goal)
    outs, track = drive(pl, (4.5, 10.5, 0.0), T=400.0, h=0.1, every=10)
    assert outs[-1].mode == "done"
    assert not hits_cells(track[:, 1:3], occ)
    for o in outs:
        if o.mode == "path":
            assert not hits_cells(polyline_samples(plan_polyline(o)), occ)


def test_goal_in_an_obstructed_cell_is_rejected_at_construction():
    occ = np.zeros((14, 14), bool)
    occ[13, 0] = True
    with pytest.raises(InputError, match=r"40\.5.*1\.5|\(13, 0\)"):
        RecedingHorizonPlanner(occ, CELL, (40.5, 1.5))


def test_unreachable_goal_gives_dp_with_a_reason_and_no_hang():
    occ = np.zeros((14, 14), bool)
    occ[9:14, 9:14] = True
    occ[10:13, 10:13] = False  # a closed ring round the goal's free pocket
    pl = RecedingHorizonPlanner(occ, CELL, (34.5, 34.5))
    for k in range(4):
        out = pl.update(0.5 * k, (4.5, 4.5, 0.3), (0.0, 0.0), *NO_SHIPS)
        assert out.mode == "dp"
        assert out.reason.startswith("no path") and "not connected" in out.reason
        assert out.heading == pytest.approx(0.3)  # holds its heading
        assert out.waypoints.shape == (0, 2) and out.path.shape == (0, 2)
        assert not out.trapped and not out.inside_region
        assert out.expanded == 0  # decided by the connectivity check, before any search


def test_unreachable_goal_behind_a_full_wall():
    occ = np.zeros((14, 14), bool)
    occ[7, :] = True
    pl = RecedingHorizonPlanner(occ, CELL, (37.5, 10.5))
    out = pl.update(0.0, (4.5, 10.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert out.mode == "dp" and out.reason.startswith("no path")
    assert out.expanded == 0


# --------------------------------------------------------------------------------------------
# replan triggers
# --------------------------------------------------------------------------------------------


def test_trigger_first_call_and_waypoint_reached():
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5))
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert out.replanned and out.reason == "no plan"
    wp = out.path[0]
    assert math.dist(wp, (4.5, 19.5)) > 0.5
    # halfway to the first WP: following
    mid = (0.5 * (4.5 + wp[0]), 0.5 * (19.5 + wp[1]), 0.0)
    out2 = pl.update(1.0, mid, (U, 0.0), *NO_SHIPS)
    assert not out2.replanned and out2.reason == "following"
    # inside its circle of acceptance: replan
    out3 = pl.update(2.0, (wp[0] - 0.3, wp[1], 0.0), (U, 0.0), *NO_SHIPS)
    assert out3.replanned and out3.reason.startswith("waypoint reached")
    assert not np.allclose(out3.waypoints[0], wp)  # the next WP is forwarded
    # past it along its segment (outside the circle): replan too
    pl2 = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5))
    o = pl2.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    w0 = o.path[0]
    d = (w0 - np.array([4.5, 19.5])) / math.dist(w0, (4.5, 19.5))
    past = w0 + 0.8 * d + 0.7 * np.array([-d[1], d[0]])
    assert math.dist(past, w0) > 0.5
    o2 = pl2.update(1.0, (past[0], past[1], 0.0), (U, 0.0), *NO_SHIPS)
    assert o2.replanned and o2.reason.startswith("waypoint reached")


def test_no_replan_on_waypoint_advances_along_the_plan():
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5), PlannerParams(replan_on_waypoint=False, forward=2))
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    path = out.path
    assert len(path) >= 3
    np.testing.assert_array_equal(out.waypoints, path[:2])
    out2 = pl.update(1.0, (path[0][0], path[0][1], 0.0), (U, 0.0), *NO_SHIPS)
    assert not out2.replanned and out2.mode == "path"
    np.testing.assert_array_equal(out2.waypoints, path[1:3])
    np.testing.assert_array_equal(out2.path, path)


def test_trigger_ts_appearing_on_the_path_rules_changed():
    # the route stage's trigger, in the thesis' planner (the regions and hybrid A* alone)
    goal = (37.5, 19.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal, THESIS_FIX)
    far = TargetShip(4.5, 19.5 + 30.0, math.pi, R_TS, 0.18)  # beyond R_d
    out = pl.update(0.0, (4.5, 19.5, 0.0), (U, 0.0), [far], [ts_vel(far)])
    assert out.rules == (E.NONE,) and out.reason == "no plan"
    # a TS 15 m ahead on the OS's route, coming the other way: head-on
    ts = TargetShip(19.5, 19.8, math.pi, R_TS, 0.18)
    out2 = pl.update(0.5, (4.6, 19.5, 0.0), (U, 0.0), [ts], [ts_vel(ts)])
    assert out2.rules == (E.HEAD_ON,)
    assert out2.replanned and out2.reason.startswith("rules changed")
    assert len(out2.regions) == 1 and out2.regions[0].rule is E.HEAD_ON
    # the new plan keeps out of every blocked cell
    assert out2.mode == "path"
    assert not hits_cells(polyline_samples(plan_polyline(out2)), out2.blocked)
    # and the old, straight plan would have crossed the region
    assert out.path[:, 1].max() - out.path[:, 1].min() < 1.0
    assert out2.regions[0].contains(polyline_samples(plan_polyline(out))).any()


def test_ts_appearing_on_the_path_starts_a_steady_starboard_alteration():
    # the default planner gives way to the same head-on TS by an apparent alteration of course,
    # without a search (Rules 8(b), 14)
    goal = (37.5, 19.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    far = TargetShip(4.5, 19.5 + 30.0, math.pi, R_TS, 0.18)
    out = pl.update(0.0, (4.5, 19.5, 0.0), (U, 0.0), [far], [ts_vel(far)])
    assert out.mode == "path" and out.rules == (E.NONE,)
    ts = TargetShip(19.5, 19.8, math.pi, R_TS, 0.18)
    pose = (4.6, 19.5, 0.0)
    out2 = pl.update(0.5, pose, (U, 0.0), [ts], [ts_vel(ts)])
    assert out2.rules == (E.HEAD_ON,) and out2.mode == "give_way" and out2.mode in HEADING_MODES
    assert "giving way" in out2.reason and not out2.replanned and out2.expanded == 0
    assert out2.waypoints.shape == (0, 2) and out2.path.shape == (0, 2)
    assert out2.speed == U
    # 35 deg to starboard already keeps the TS beyond safe distance + L on the predicted tracks,
    # so it is the alteration: the smallest readily apparent one (Rule 8(b)), to starboard (14)
    assert closest(predicted_track(pose, pose[2] + MIN_ALT), ts, ts_vel(ts), 120.0)[0] >= TARGET
    assert alteration(out2.heading, pose[2]) == pytest.approx(MIN_ALT)
    # on the predicted tracks the TS stays beyond the safe distance and passes port to port
    track = predicted_track(pose, out2.heading)
    d, t = closest(track, ts, ts_vel(ts), 120.0)
    assert d >= SAFE
    k = round(t / 0.1)
    rel = np.array([ts.x, ts.y]) + t * np.array(ts_vel(ts)) - track[k]
    psi_k = math.atan2(*(track[k + 1] - track[k])[::-1])
    assert math.remainder(math.atan2(rel[1], rel[0]) - psi_k, 2 * math.pi) < 0.0  # TS on the OS's port side
    assert rel[1] < 0.0  # the OS passes East of the TS: on the TS's port side (it heads South)
    # steady: while it turns (the heading between), the same heading is held
    for t_, psi in ((1.0, 0.2), (2.0, 0.45)):
        ts_t = TargetShip(ts.x - 0.18 * (t_ - 0.5), ts.y, ts.psi, R_TS, 0.18)
        o = pl.update(t_, (4.7, 19.55, psi), (U * math.cos(psi), U * math.sin(psi)), [ts_t], [ts_vel(ts_t)])
        assert o.mode == "give_way" and o.heading == pytest.approx(out2.heading)


def test_trigger_ts_appearing_on_the_path_path_blocked():
    goal = (37.5, 19.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert out.mode == "path"
    # a TS lying still on the route: no rule (range not closing with the OS at rest), but its
    # disk blocks the plan
    ts = TargetShip(19.5, 19.5, 0.0, R_TS, 0.0)
    out2 = pl.update(0.5, (4.5, 19.5, 0.0), (0.0, 0.0), [ts], [(0.0, 0.0)])
    # the planner sees ships for the first time: trackers are created, rules (NONE,)
    assert out2.rules == (E.NONE,)
    assert out2.replanned and out2.reason in ("path blocked", "rules changed")
    samples = polyline_samples(plan_polyline(out2))
    assert not hits_cells(samples, out2.blocked)
    assert out2.blocked[6, 6]  # the TS's cell
    assert np.hypot(samples[:, 0] - 19.5, samples[:, 1] - 19.5).min() >= 1.5 - 1e-9
    # with the same ship set throughout: exactly "path blocked"
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    far = TargetShip(19.5, 19.5 + 25.0, 0.0, R_TS, 0.0)
    pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), [far], [(0.0, 0.0)])
    out3 = pl.update(0.5, (4.5, 19.5, 0.0), (0.0, 0.0), [ts], [(0.0, 0.0)])
    assert out3.rules == (E.NONE,)
    assert out3.replanned and out3.reason == "path blocked"


def test_trigger_replan_interval():
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5), PlannerParams(replan_interval=5.0))
    pose = (4.5, 19.5, 0.0)
    assert pl.update(0.0, pose, (0.0, 0.0), *NO_SHIPS).reason == "no plan"
    for t in (1.0, 2.5, 4.9):
        o = pl.update(t, pose, (0.0, 0.0), *NO_SHIPS)
        assert not o.replanned and o.reason == "following"
    o = pl.update(5.0, pose, (0.0, 0.0), *NO_SHIPS)
    assert o.replanned and o.reason == "replan interval"
    assert not pl.update(9.0, pose, (0.0, 0.0), *NO_SHIPS).replanned
    assert pl.update(10.0, pose, (0.0, 0.0), *NO_SHIPS).reason == "replan interval"
    # without an interval: never
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5))
    pl.update(0.0, pose, (0.0, 0.0), *NO_SHIPS)
    assert not pl.update(1000.0, pose, (0.0, 0.0), *NO_SHIPS).replanned


def test_rules_per_ts_in_world_order():
    os_pose, v_os = (10.5, 20.5, 0.0), (U, 0.0)
    ships = [
        TargetShip(40.0, 40.0, 0.0, R_TS, 0.1),  # far: not detected
        TargetShip(18.5, 12.5, math.pi / 2, R_TS, 0.18),  # crossing from port: stand-on
        TargetShip(25.5, 21.0, math.pi, R_TS, 0.18),  # reciprocal, ahead: head-on
        TargetShip(18.5, 28.5, -math.pi / 2, R_TS, 0.18),  # crossing from starboard: give-way
    ]
    vel = [ts_vel(s) for s in ships]
    want = tuple(classify(os_pose, v_os, (s.x, s.y, s.psi), v) for s, v in zip(ships, vel))
    assert want == (E.NONE, E.STAND_ON, E.HEAD_ON, E.GIVE_WAY)
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 20.5))
    out = pl.update(0.0, os_pose, v_os, ships, vel)
    assert out.rules == want
    assert [r.rule for r in out.regions] == [E.HEAD_ON, E.GIVE_WAY]
    assert out.regions[0].ts_pose[:2] == (25.5, 21.0) and out.regions[1].ts_pose[:2] == (18.5, 28.5)
    # reversed order, fresh planner: reversed rules
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 20.5))
    out = pl.update(0.0, os_pose, v_os, ships[::-1], vel[::-1])
    assert out.rules == want[::-1]


def test_every_detected_ts_is_a_disk_obstacle():
    # a TS with no rule still blocks the cells whose centre is within r + 2 L of it
    ts = TargetShip(19.5, 19.5, 0.0, R_TS, 0.0)
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5))
    out = pl.update(0.0, (10.5, 10.5, 0.0), (0.0, 0.0), [ts], [(0.0, 0.0)])  # 12.7 m away
    assert out.rules == (E.NONE,) and out.regions == ()
    i, j = np.meshgrid(np.arange(14), np.arange(14), indexing="ij")
    cx, cy = (i + 0.5) * 3.0, (j + 0.5) * 3.0
    disk = np.hypot(cx - 19.5, cy - 19.5) <= R_TS + 2 * L
    assert disk.sum() == 1  # only the TS's own cell on this 3 m grid
    assert np.all(out.blocked[disk])
    # beyond R_d it is ignored
    far = TargetShip(4.5 + 20.5, 4.5, 0.0, R_TS, 0.0)
    out = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5)).update(
        0.0, (4.5, 4.5, 0.0), (0.0, 0.0), [far], [(0.0, 0.0)]
    )
    assert not out.blocked[8, 1]


# --------------------------------------------------------------------------------------------
# the trap fix
# --------------------------------------------------------------------------------------------


def ho_trap(lateral=1.3, heading_deg=20.0):
    """The OS inside the HO region of a TS 4 m ahead coming South, ``lateral`` m to its
    starboard (West); the OS heads a little East of North (towards the TS's port side)."""
    psi = math.radians(heading_deg)
    os_pose = (21.5, 19.5 - lateral, psi)
    ts = TargetShip(25.5, 19.5, math.pi, R_TS, 0.18)
    return os_pose, (U * math.cos(psi), U * math.sin(psi)), ts


def test_ho_trap_geometry_is_head_on_and_inside():
    os_pose, v, ts = ho_trap()
    assert classify(os_pose, v, (ts.x, ts.y, ts.psi), ts_vel(ts)) is E.HEAD_ON
    from cse1.guidance.colregs import avoidance_region

    reg = avoidance_region(E.HEAD_ON, os_pose, U, (ts.x, ts.y, ts.psi), ts.speed, ts.radius)
    assert reg.contains(os_pose[:2])[0]
    # the OS's cell centre too: with "centre" rasterisation its cell is a region cell
    i, j = int(os_pose[0] // 3), int(os_pose[1] // 3)
    assert reg.contains(((i + 0.5) * 3, (j + 0.5) * 3))[0]


def test_trap_fix_escapes_a_head_on_region():
    # 1 m off the TS's track, 0.5 m from the next region cell (7, 5): more than the search's hull
    # margin (HybridAStarParams.contact_tol), which the fix does not cut free
    os_pose, v, ts = ho_trap(lateral=1.0)
    # the corridor mechanics of the search map (the thesis' planner with the fix, and its 2 L
    # region; the wider default port side is tested below; the default planner gives way first)
    params = THESIS_FIX.replace(regions=RegionParams(escape=True, head_on_port_margin=0.0))
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5), params)
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.rules == (E.HEAD_ON,)
    assert out.inside_region and not out.trapped
    assert out.mode == "path", out.reason
    # the OS's cell is not blocked, the plan avoids the TS core and every other blocked cell
    i, j = int(os_pose[0] // 3), int(os_pose[1] // 3)
    assert not out.blocked[i, j]
    samples = polyline_samples(plan_polyline(out))
    assert np.hypot(samples[:, 0] - ts.x, samples[:, 1] - ts.y).min() > ts.radius + L / 2
    # it leaves towards the TS's port side (East), passing port to port
    assert out.path[0][1] > os_pose[1]


def test_trap_fix_frees_every_cell_the_os_is_in():
    # the OS on the edge y = 18 m between cells (7, 5) and (7, 6), both region cells
    os_pose, v, ts = ho_trap(lateral=1.5)
    from cse1.guidance.colregs import avoidance_region

    reg = avoidance_region(E.HEAD_ON, os_pose, U, (ts.x, ts.y, ts.psi), ts.speed, ts.radius)
    assert reg.contains([(22.5, 16.5), (22.5, 19.5)]).all()
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5),
                                THESIS_FIX.replace(regions=RegionParams(head_on_port_margin=0.0)))
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region and not out.trapped
    assert not out.blocked[7, 5] and not out.blocked[7, 6]
    assert out.mode == "path", out.reason
    # the default planner (wider HO region, the rules stage): the same cells are freed in the map,
    # and the OS never holds position inside: it manoeuvres (gives way) at speed
    out = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5)).update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region and not out.trapped and not out.blocked[7, 5] and not out.blocked[7, 6]
    assert out.mode in HEADING_MODES and out.speed == U
    assert abs(alteration(out.heading, os_pose[2])) >= MIN_ALT - 1e-9
    # without the fix (the thesis' planner) both are blocked and the OS is trapped: DP inside
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5), THESIS)
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.blocked[7, 5] and out.blocked[7, 6] and out.no_way_out
    assert out.mode == "dp" and out.trapped


def test_stand_on_ts_is_a_disk_without_a_region_and_the_os_keeps_course_and_speed():
    # Rule 17(a)(i): a stand-on TS gets no region; it is a disk obstacle in the map (for the
    # route once the OS may act), but the OS keeps the course it had, at speed U, without a search
    os_pose, v_os = (10.5, 20.5, 0.0), (U, 0.0)
    ts = TargetShip(18.5, 12.5, math.pi / 2, R_TS, 0.18)  # crossing from port
    g = geometry(os_pose, v_os, (ts.x, ts.y, ts.psi), ts_vel(ts))
    assert not may_act(g)  # 11.3 m, 40 s to the CPA: the TS must act, not the OS
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 20.5))
    out = pl.update(0.0, os_pose, v_os, [ts], [ts_vel(ts)])
    assert out.rules == (E.STAND_ON,) and out.regions == ()
    i, j = np.meshgrid(np.arange(14), np.arange(14), indexing="ij")
    disk = np.hypot((i + 0.5) * 3.0 - ts.x, (j + 0.5) * 3.0 - ts.y) <= R_TS + 2 * L
    assert disk.any() and np.all(out.blocked[disk])
    assert out.mode == "stand_on" and "Rule 17(a)(i)" in out.reason
    assert out.heading == pytest.approx(os_pose[2]) and out.speed == U
    assert not out.replanned and out.path.shape == (0, 2) and out.waypoints.shape == (0, 2)
    # the course is the one she had when she began to stand on, not the one she has now
    for t, psi in ((0.5, 0.04), (1.0, -0.03)):
        x, y = 10.5 + U * t, 20.5
        tsk = TargetShip(ts.x, ts.y + 0.18 * t, ts.psi, R_TS, 0.18)
        o = pl.update(t, (x, y, psi), (U * math.cos(psi), U * math.sin(psi)), [tsk], [ts_vel(tsk)])
        assert o.mode == "stand_on" and o.heading == pytest.approx(0.0) and o.speed == U
    # the thesis' planner: no rules stage, the route (hybrid A*) round the disk
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 20.5), THESIS)
    out = pl.update(0.0, os_pose, v_os, [ts], [ts_vel(ts)])
    assert out.rules == (E.STAND_ON,) and out.regions == () and out.mode == "path" and out.replanned
    assert np.all(out.blocked[disk])
    assert not hits_cells(polyline_samples(plan_polyline(out)), out.blocked)


@pytest.mark.parametrize("evade_distance", [0.0, L, 2 * L])
def test_without_the_trap_fix_the_os_is_trapped(evade_distance):
    # the thesis' planner: DP whenever no path exists, even with a TS bearing down
    os_pose, v, ts = ho_trap()
    params = THESIS.replace(evade_distance=evade_distance)
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5), params)
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region and out.no_way_out
    assert out.mode == "dp" and out.trapped
    assert out.path.shape == (0, 2) and out.waypoints.shape == (0, 2)
    i, j = int(os_pose[0] // 3), int(os_pose[1] // 3)
    assert out.blocked[i, j]
    assert out.heading == pytest.approx(os_pose[2]) and out.speed == 0.0
    # the trap is the thesis' planner's: with the rules of the road (and still no fix) the OS
    # gives way before it searches, and does not stop in the TS's path
    out = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5), params.replace(rules_of_the_road=True)).update(
        0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.mode == "give_way" and out.speed == U and not out.trapped


# --------------------------------------------------------------------------------------------
# stand-on (Rule 17) and evade
# --------------------------------------------------------------------------------------------


def test_stand_on_keeps_course_and_speed_then_stops_then_resumes():
    T_c = 60.25  # both ships would reach (16.55, 19.5) at t = 60.25 s: a collision course
    uts = 0.18
    start = (4.5, 19.5, 0.0)
    x0, y0 = start[0] + U * T_c, start[1] - uts * T_c  # the TS comes from the West (port)

    def ships(t):
        ts = TargetShip(x0, y0 + uts * t, math.pi / 2, R_TS, uts)
        return [ts], [ts_vel(ts)]

    def state(o):
        _, x, y, psi, u = track[round(o.t / h)]
        return x, y, psi, u

    def geo(o):
        """CPA geometry at update o, with the velocity the OS had."""
        x, y, psi, u = state(o)
        ts = ships(o.t)[0][0]
        return geometry((x, y, psi), (u * math.cos(psi), u * math.sin(psi)), (ts.x, ts.y, ts.psi), ts_vel(ts))

    sh, sv = ships(0.0)
    assert classify(start, (U, 0.0), (sh[0].x, sh[0].y, sh[0].psi), sv[0]) is E.STAND_ON
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 19.5))
    h = 0.05
    outs, track = drive(pl, start, ships=ships, T=400.0, h=h, every=10)
    assert outs[-1].mode == "done"
    modes = [o.mode for o in outs]
    assert "dp" not in modes
    first = modes.index("evade")
    # stand-on from the first update, keeping the course and speed she had (North along
    # y = 19.5 at U), without a search, while she may not act or the CPA is safe
    assert first > 0 and set(modes[:first]) == {"stand_on"}
    for o in outs[:first]:
        x, y, psi, u = state(o)
        assert o.rules == (E.STAND_ON,) and o.heading == 0.0 and o.speed == U and not o.replanned
        assert psi == 0.0 and u == U and abs(y - 19.5) < 1e-9
        g = geo(o)
        assert not (may_act(g) and cpa_unsafe(g)), (o.t, g)
    # then it acts (Rule 17(a)(ii)), at the first update at which it may, with the CPA unsafe
    o = outs[first]
    g = geo(o)
    assert o.rules == (E.STAND_ON,) and "Rule 17(a)(ii)" in o.reason
    assert may_act(g) and cpa_unsafe(g)
    assert g.beta < 0.0  # a vessel crossing from port ...
    # ... for which a stop is preferred: it keeps her beyond safe distance + L on the predicted tracks
    x, y, psi, _ = state(o)
    ts = ships(o.t)[0][0]
    assert closest(predicted_track((x, y, psi), psi, stop=True), ts, ts_vel(ts), 120.0)[0] >= TARGET
    assert o.speed == 0.0 and o.heading == pytest.approx(psi)
    # it holds (at rest, never turning to port) until the TS is passed (she crossed the OS's
    # course ahead: the OS is abaft her beam) and the range opens; then back on a route
    end = next(k for k in range(first, len(outs)) if outs[k].mode != "evade")
    for q in outs[first:end]:
        x, y, psi, _ = state(q)
        ts = ships(q.t)[0][0]
        assert q.speed == 0.0 and track[round(q.t / h) + 1, 4] == 0.0
        assert ts.y < y  # not yet passed
    resume = outs[end]
    x, y, _, _ = state(resume)
    ts = ships(resume.t)[0][0]
    g = geometry((x, y, 0.0), (0.0, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts))
    assert ts.y > y and g.range_rate > 0.0  # passed, opening
    assert resume.mode == "path" and resume.replanned
    # over the whole run: every stand-on keeps the course it began with at U; every action
    # begins only when permitted with the CPA unsafe; never a port turn for a TS on the port side
    for k, q in enumerate(outs):
        if q.mode == "stand_on":
            if k > 0 and outs[k - 1].mode == "stand_on":
                assert q.heading == outs[k - 1].heading
            else:
                assert q.heading == pytest.approx(state(q)[2])
            assert q.speed == U
        if q.mode == "evade":
            g = geo(q)
            if outs[k - 1].mode != "evade":
                assert may_act(g) and cpa_unsafe(g), q.t
            if g.beta < 0.0:
                assert q.speed == 0.0 or alteration(q.heading, state(q)[2]) > 0.0
    # no collision, the safe distance kept throughout
    d = [math.hypot(ships(t)[0][0].x - x, ships(t)[0][0].y - y) for t, x, y, _, _ in track]
    assert min(d) > SAFE


@pytest.mark.parametrize("ahead", [1.0, 2.0, 4.0, 6.0])
def test_stand_on_acts_by_a_stop_or_to_starboard_for_a_vessel_crossing_from_port(ahead):
    # the OS North at U; a TS from the West (its port side) heading for a point on the OS's
    # track `ahead` m in front of the OS's position now. Rule 17: stand on while she may not act
    # or the CPA is safe; then act: a stop where it keeps her clear (preferred), else an apparent
    # alteration to starboard; never to port for a vessel on her port side (17(c))
    os_pose = (10.5, 19.5, 0.0)
    acted = stood = 0
    for west, hdg, spd in ((6.0, 90.0, 0.18), (8.0, 60.0, 0.18), (8.0, 90.0, 0.18), (8.0, 120.0, 0.18),
                           (5.0, 90.0, 0.1)):
        ts = TargetShip(10.5 + ahead, 19.5 - west, math.radians(hdg), R_TS, spd)
        g = geometry(os_pose, (U, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts))
        assert classify(os_pose, (U, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts)) is E.STAND_ON and g.beta < 0.0
        pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 19.5))
        out = pl.update(0.0, os_pose, (U, 0.0), [ts], [ts_vel(ts)])
        assert out.rules == (E.STAND_ON,)
        if not (may_act(g) and cpa_unsafe(g)):
            stood += 1
            assert out.mode == "stand_on" and out.heading == 0.0 and out.speed == U, (west, hdg)
            continue
        acted += 1
        assert out.mode == "evade" and "Rule 17(a)(ii)" in out.reason
        stop_d = closest(predicted_track(os_pose, 0.0, stop=True), ts, ts_vel(ts), 120.0)[0]
        if stop_d >= TARGET:
            assert out.speed == 0.0, (west, hdg, out.reason)  # the stop, preferred
        else:
            assert out.speed == U and alteration(out.heading, 0.0) >= MIN_ALT - 1e-9, (west, hdg, out.reason)
            assert closest(predicted_track(os_pose, out.heading), ts, ts_vel(ts), 60.0)[0] >= SAFE
    assert acted >= 2 and stood >= 1


def enclosed_goal():
    occ = np.zeros((14, 14), bool)
    occ[9:14, 9:14] = True
    occ[10:13, 10:13] = False  # the goal (34.5, 34.5) is unreachable: the OS holds position
    return occ


def check_manoeuvre(out, os_pose, ts, *, horizon=60.0, distance=SAFE, speed0=None):
    """A manoeuvre under way (never a stop in the TS's path): an apparent alteration at speed U
    whose predicted track (from ``speed0``) keeps the TS beyond ``distance`` within ``horizon``.
    Returns the alteration [rad]."""
    assert out.mode in HEADING_MODES and out.mode != "stand_on"
    assert out.speed == U and out.heading is not None
    alt = alteration(out.heading, os_pose[2])
    assert abs(alt) >= MIN_ALT - 1e-9
    d, _ = closest(predicted_track(os_pose, out.heading, speed0=speed0), ts, ts_vel(ts), horizon)
    assert d >= distance, (math.degrees(alt), d)
    return alt


PLANNERS_NO_PATH = [
    pytest.param(None, "give_way", "giving way", id="default"),
    pytest.param(THESIS_FIX, "evade", "evading a TS", id="thesis+fix"),
]


@pytest.mark.parametrize("y_ts", [11.0, 10.0])  # the TS 0.5 m to the OS's starboard / port
@pytest.mark.parametrize("params, mode, words", PLANNERS_NO_PATH)
def test_evade_from_dp_when_a_ts_comes_straight_at_the_os(y_ts, params, mode, words):
    os_pose = (10.5, 10.5, 0.0)
    pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5), params)
    far = TargetShip(40.0, y_ts, math.pi, R_TS, 0.2)
    out = pl.update(0.0, os_pose, (0.0, 0.0), [far], [ts_vel(far)])
    assert out.mode == "dp" and out.rules == (E.NONE,) and out.speed == 0.0
    # a TS coming South along y = y_ts, 10 m away (tcpa 50 s, CPA 0.5 m with the OS at rest)
    ts = TargetShip(20.5, y_ts, math.pi, R_TS, 0.2)
    assert stopped_threat(os_pose[:2], ts, ts_vel(ts))
    out = pl.update(0.5, os_pose, (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.HEAD_ON,)
    assert out.mode == mode and words in out.reason
    # an apparent alteration that keeps the TS beyond the safe distance (predicted from rest) ...
    alt = check_manoeuvre(out, os_pose, ts, speed0=0.0)
    # ... to starboard (Rule 14), unless every starboard alteration from rest would come within
    # the safe distance within 60 s: then a departure to port, and said (Rule 2(b))
    starboard_ok = [closest(predicted_track(os_pose, os_pose[2] + math.radians(a), speed0=0.0), ts, ts_vel(ts),
                            60.0)[0] >= SAFE for a in (35, 45, 60, 75, 90, 120, 150)]
    if any(starboard_ok):
        assert alt > 0.0
    else:
        assert alt < 0.0 and ("Rule 2(b)" in out.reason or "no safe option" in out.reason)
    # the thesis' planner holds position in the TS's path (its hazard)
    o = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5), THESIS).update(
        0.5, os_pose, (0.0, 0.0), [ts], [ts_vel(ts)])
    assert o.mode == "dp" and o.speed == 0.0
    if params is not None:
        return
    # closed loop (default): the safe distance is kept, and once the TS is past the OS holds
    # position again (the goal is unreachable), but never while a TS's track passes it
    def ships(t):
        tsk = TargetShip(20.5 - 0.2 * t, y_ts, math.pi, R_TS, 0.2)
        return [tsk], [ts_vel(tsk)]

    pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5))
    outs, track = drive(pl, os_pose, ships=ships, T=100.0, h=0.1, every=10, u0=0.0)
    for o in outs:
        (tsk,), (v,) = ships(o.t)
        _, x, y, _, _ = track[round(o.t / 0.1)]
        if o.mode == "dp":
            assert not stopped_threat((x, y), tsk, v), o.t
    d = [math.hypot(ships(t)[0][0].x - x, ships(t)[0][0].y - y) for t, x, y, _, _ in track]
    assert min(d) >= SAFE
    assert outs[-1].mode == "dp" and outs[1].mode == "give_way"


@pytest.mark.parametrize("params, words", [(None, "Rule 17(a)(ii)"),
                                           (THESIS_FIX, "inside a region: leaving it")])
def test_evade_from_dp_when_a_ts_comes_from_astern(params, words):
    # the TS overtakes the stopped OS from astern (stand-on, no region; its disk covers the OS's
    # cell): the OS may act (3.5 m) and must, as the TS would run it down where it lies
    os_pose = (20.5, 10.5, 0.0)
    pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5), params)
    assert pl.update(0.0, os_pose, (0.0, 0.0), *NO_SHIPS).mode == "dp"
    ts = TargetShip(17.0, 10.2, 0.0, R_TS, 0.2)
    assert stopped_threat(os_pose[:2], ts, ts_vel(ts))
    assert may_act(geometry(os_pose, (0.0, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts)))
    out = pl.update(0.5, os_pose, (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.STAND_ON,) and out.regions == ()
    assert out.mode == "evade" and words in out.reason
    # under way (a stop keeps it on the TS's track), clear of the TS on the predicted tracks
    check_manoeuvre(out, os_pose, ts, horizon=120.0, distance=TARGET)


@pytest.mark.parametrize("params, mode, words", [(None, "give_way", "giving way"),
                                                 (THESIS_FIX, "evade", "inside a region: leaving it")])
def test_inside_a_region_the_os_never_holds_position(params, mode, words):
    # the goal unreachable, the OS inside a HO region: it manoeuvres out of the TS's way instead
    # of stopping in its path (the thesis' hazard)
    os_pose = (10.5, 10.5, 0.0)
    ts = TargetShip(17.5, 13.0, math.pi, R_TS, 0.4)  # 7.4 m, 2.5 m to starboard, closing at 0.6 m/s
    pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5), params)
    out = pl.update(0.0, os_pose, (U, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.HEAD_ON,) and out.inside_region
    assert out.mode == mode and words in out.reason and not out.trapped
    alt = check_manoeuvre(out, os_pose, ts, horizon=120.0)
    # a turn to port in a head-on encounter is a Rule 2(b) departure: only when no alteration to
    # starboard keeps the safe distance (here every one crosses ahead of the TS)
    if alt < 0.0:
        for a in (35, 45, 60, 75, 90, 120, 150, 180):
            track = predicted_track(os_pose, math.radians(a))
            assert closest(track, ts, ts_vel(ts), 60.0)[0] < SAFE, a


@pytest.mark.parametrize("params", [None, THESIS_FIX], ids=["default", "thesis+fix"])
def test_trap_fix_heading_at_the_ts_leaves_the_region_clear_of_the_ts(params):
    # a head-on trap with the OS heading at the TS: the corridor to free water is astern, which
    # fixed-length primitives starting on the OS's heading cannot use; the OS never holds position
    # but leaves the region, keeping the safe distance (closed loop, the TS straight on)
    os_pose = (10.5, 10.5, 0.0)
    ts0 = TargetShip(17.5, 13.0, math.pi, R_TS, 0.4)
    v = (U, 0.0)
    assert classify(os_pose, v, (ts0.x, ts0.y, ts0.psi), ts_vel(ts0)) is E.HEAD_ON

    def ships(t):
        ts = TargetShip(17.5 - 0.4 * t, 13.0, math.pi, R_TS, 0.4)
        return [ts], [ts_vel(ts)]

    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5), params)
    outs, track = drive(pl, os_pose, ships=ships, T=40.0, h=0.1, every=5)
    assert outs[0].inside_region and not outs[0].trapped
    assert outs[0].mode in ("path",) + HEADING_MODES and outs[0].speed == U
    assert all(o.mode != "dp" and not o.trapped for o in outs)
    assert not outs[-1].inside_region  # out of the region
    d = [math.hypot(ships(t)[0][0].x - x, ships(t)[0][0].y - y) for t, x, y, _, _ in track]
    assert min(d) >= SAFE


def test_trapped_reported_when_the_escape_corridor_fails():
    os_pose, v, ts = ho_trap()
    occ = np.zeros((14, 14), bool)
    occ[6, 6] = occ[7, 5] = occ[7, 7] = True  # static cells round the OS's cell (7, 6); the TS core ahead
    pl = RecedingHorizonPlanner(occ, CELL, (40.5, 40.5), THESIS_FIX)
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region
    assert "no way out" in out.reason  # the corridor search failed
    assert out.no_way_out  # reported ...
    assert out.mode == "evade" and not out.trapped and out.speed == U  # ... and resolved: no DP there
    # the default planner gives way before it searches the map: no DP either
    out = RecedingHorizonPlanner(occ, CELL, (40.5, 40.5)).update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region and out.mode == "give_way" and not out.trapped and out.speed == U


def track_hits(track, occ, r=L / 2, horizon=40.0, dt=0.1):
    """The first ``horizon`` s of a predicted track come within r of an obstructed cell (the hull
    disk sampled at its centre and on its rim)."""
    pts = track[: round(horizon / dt) + 1]
    angles = np.linspace(0, 2 * math.pi, 12, endpoint=False)
    rim = [(0.0, 0.0)] + [(r * math.cos(a), r * math.sin(a)) for a in angles]
    return any(hits_cells(pts + off, occ) for off in rim)


@pytest.mark.parametrize("params, mode", [(None, "give_way"), (THESIS_FIX, "evade")],
                         ids=["default", "thesis+fix"])
def test_evade_heading_avoids_static_obstacles(params, mode):
    # head-on, the TS 10 m ahead and 1.5 m to port: in open water 35 deg to starboard; a static
    # cell on that track makes the OS choose another alteration that keeps off it
    os_pose = (10.5, 10.5, 0.0)
    ts = TargetShip(20.5, 9.0, math.pi, R_TS, 0.2)
    open_water = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5), params).update(
        0.0, os_pose, (U, 0.0), [ts], [ts_vel(ts)])
    assert open_water.mode == mode
    assert alteration(open_water.heading, 0.0) == pytest.approx(MIN_ALT)
    occ = enclosed_goal()
    occ[5, 4] = True  # x in [15, 18], y in [12, 15]
    # the open-water choice would run into it within 40 s
    assert track_hits(predicted_track(os_pose, open_water.heading), occ)
    pl = RecedingHorizonPlanner(occ, CELL, (34.5, 34.5), params)
    out = pl.update(0.0, os_pose, (U, 0.0), [ts], [ts_vel(ts)])
    assert out.mode == mode
    alt = check_manoeuvre(out, os_pose, ts, horizon=120.0, distance=TARGET)
    assert alt > MIN_ALT  # still to starboard (Rule 14), a larger alteration
    assert not track_hits(predicted_track(os_pose, out.heading), occ)


def test_dp_without_a_threat_holds_heading():
    occ = enclosed_goal()
    # the thesis' planner with the fix: a TS passing 5 m off is no threat to a stopped OS
    pl = RecedingHorizonPlanner(occ, CELL, (34.5, 34.5), THESIS_FIX)
    ts = TargetShip(14.0, 15.5, math.pi, R_TS, 0.2)
    assert not stopped_threat((10.5, 10.5), ts, ts_vel(ts))
    out = pl.update(0.0, (10.5, 10.5, 1.0), (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.mode == "dp" and out.heading == pytest.approx(1.0) and out.speed == 0.0
    # the held heading is the one at the start of DP, not the current one
    out = pl.update(0.5, (10.5, 10.5, 1.2), (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.mode == "dp" and out.heading == pytest.approx(1.0)
    # the default planner: a TS passing 12 m off, beyond dcpa_max (no rule, no threat)
    pl = RecedingHorizonPlanner(occ, CELL, (34.5, 34.5))
    ts = TargetShip(16.0, 22.5, math.pi, R_TS, 0.2)
    assert not stopped_threat((10.5, 10.5), ts, ts_vel(ts))
    out = pl.update(0.0, (10.5, 10.5, 1.0), (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.NONE,) and out.mode == "dp" and out.heading == pytest.approx(1.0)
    out = pl.update(0.5, (10.5, 10.5, 1.2), (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.mode == "dp" and out.heading == pytest.approx(1.0) and out.speed == 0.0


@pytest.mark.parametrize("params", [None, THESIS_FIX], ids=["default", "thesis+fix"])
def test_dp_never_held_where_a_ts_track_passes_the_stopped_os(params):
    # no path (the goal is walled in): random TS round the stopped OS; wherever a TS's straight
    # track passes it within the two disks + evade_distance (CPA within 60 s), no DP
    rng = np.random.default_rng(7)
    os_pose = (10.5, 10.5, 0.3)
    n_threat = n_dp = 0
    thesis_dp_in_threat = 0
    for _ in range(40):
        d, b = rng.uniform(3.0, 16.0), rng.uniform(-math.pi, math.pi)
        px, py = os_pose[0] + d * math.cos(b), os_pose[1] + d * math.sin(b)
        aim = np.array(os_pose[:2]) + rng.uniform(-5.0, 5.0, 2)
        psi = math.atan2(aim[1] - py, aim[0] - px)
        ts = TargetShip(px, py, psi, R_TS, rng.uniform(0.1, 0.35))
        threat = stopped_threat(os_pose[:2], ts, ts_vel(ts))
        pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5), params)
        pl.update(0.0, os_pose, (0.0, 0.0), *NO_SHIPS)
        out = pl.update(0.5, os_pose, (0.0, 0.0), [ts], [ts_vel(ts)])
        n_threat += threat
        n_dp += out.mode == "dp"
        if threat:
            assert out.mode != "dp" and out.mode in HEADING_MODES, (px, py, psi, ts.speed, out.reason)
            o = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5), THESIS).update(
                0.5, os_pose, (0.0, 0.0), [ts], [ts_vel(ts)])
            thesis_dp_in_threat += o.mode == "dp"
    assert n_threat >= 10 and 40 - n_threat >= 10  # both kinds in the sample
    if params is not None:
        assert n_dp >= 5  # and DP where no TS threatens (the default gives way or stands on instead)
    assert thesis_dp_in_threat == n_threat  # the thesis' planner holds position in every one


# --------------------------------------------------------------------------------------------
# fallback, direct line, keep_margin (with a stubbed search)
# --------------------------------------------------------------------------------------------


class FakeSearch:
    """Replaces cse1.guidance.planner.plan: returns given results per call (by primitive kind)."""

    def __init__(self, results):
        self.results = results  # callable(kind, start) -> (found, waypoints)
        self.calls = []

    def __call__(self, occ, cell, start, goal, primitives="straight", **kw):
        self.calls.append((primitives, tuple(start)))
        found, wps = self.results(primitives, start)
        wps = np.asarray(wps if wps is not None else [start[:2]], float)
        return SimpleNamespace(
            found=found,
            waypoints=wps,
            path_length=float(np.sum(np.hypot(*np.diff(wps, axis=0).T))) if found else math.inf,
            expanded=7,
            primitives_kind=primitives,
            reason="goal reached" if found else "open set exhausted",
        )


def test_fallback_to_the_other_primitives(monkeypatch):
    fake = FakeSearch(lambda kind, s: (kind == "kinematic", [s[:2], (20.0, 19.5), (37.5, 19.5)]))
    monkeypatch.setattr(planner_mod, "plan", fake)
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5))
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert [c[0] for c in fake.calls] == ["straight", "kinematic"]
    assert out.mode == "path" and out.reason == "no plan (kinematic primitives)"
    np.testing.assert_array_equal(out.path, [(20.0, 19.5), (37.5, 19.5)])
    assert out.expanded == 14


@pytest.mark.parametrize("other, taken", [(1.05, "kinematic"), (1.45, "straight"), (None, "straight"),
                                          ("loop", "straight")])
def test_a_loop_searches_the_other_primitives_and_takes_the_shorter(monkeypatch, other, taken):
    # the straight primitives' path loops (a full turn to starboard before it heads for the
    # target, 360 deg of turning, 47 m for 30 m): the kinematic primitives are searched too, and
    # their path is taken when a quarter shorter (1.05 times the straight line, 31.5 m), not when
    # only a tenth (1.45 times, 43.5 m), nor when they find none or loop themselves (a tight
    # loop of 33 m)
    start, goal = (7.5, 19.5, 0.0), (37.5, 19.5)
    loop = [start[:2], (10.5, 22.5), (7.5, 25.5), (4.5, 22.5), (7.5, 19.5), goal]
    L_loop = float(np.sum(np.hypot(*np.diff(np.asarray(loop), axis=0).T)))

    def other_path(ratio):  # a dog-leg of ratio times the straight line, or a tight loop
        if ratio == "loop":
            return [start[:2], (8.5, 20.5), (7.5, 21.5), (6.5, 20.5), (7.5, 19.5), goal]
        D = math.dist(start[:2], goal)
        side = 0.5 * math.sqrt((ratio * D) ** 2 - D**2)
        return [start[:2], (0.5 * (start[0] + goal[0]), start[1] + side), goal]

    assert planner_mod._turning(start[2], loop) >= 1.5 * math.pi and L_loop == pytest.approx(47.0, abs=0.1)
    fake = FakeSearch(lambda kind, s: (True, loop) if kind == "straight" else
                      ((other is not None), other_path(other) if other is not None else None))
    monkeypatch.setattr(planner_mod, "plan", fake)
    out = RecedingHorizonPlanner(EMPTY, CELL, goal).update(0.0, start, (0.0, 0.0), *NO_SHIPS)
    assert [c[0] for c in fake.calls] == ["straight", "kinematic"]
    np.testing.assert_allclose(out.path, (loop if taken == "straight" else other_path(other))[1:])
    assert ("kinematic primitives" in out.reason) is (taken == "kinematic")
    # without the fallback: one search, its loop stands
    fake.calls.clear()
    RecedingHorizonPlanner(EMPTY, CELL, goal, PlannerParams(fallback=False)).update(0.0, start, (0.0, 0.0), *NO_SHIPS)
    assert [c[0] for c in fake.calls] == ["straight"]


def test_turning_of_a_polyline():
    # hand-computed: from North, a right angle to East then back to North: 90 + 90 deg
    assert planner_mod._turning(0.0, [(0, 0), (0, 1), (1, 1)]) == pytest.approx(math.pi)
    assert planner_mod._turning(0.0, [(0, 0), (1, 0), (2, 0)]) == pytest.approx(0.0)
    assert planner_mod._turning(0.0, [(0, 0), (0, 0)]) == 0.0  # no segment


def test_fallback_direct_line_when_both_searches_fail(monkeypatch):
    fake = FakeSearch(lambda kind, s: (False, None))
    monkeypatch.setattr(planner_mod, "plan", fake)
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5))
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert len(fake.calls) == 2
    assert out.mode == "path" and "direct line" in out.reason
    np.testing.assert_array_equal(out.path, [(37.5, 19.5)])
    # with the line blocked by a wall: DP
    occ = np.zeros((14, 14), bool)
    occ[7, 5:8] = True
    pl = RecedingHorizonPlanner(occ, CELL, (37.5, 19.5))
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert out.mode == "dp" and out.reason == "no path (open set exhausted)" and out.replanned


def test_no_fallback(monkeypatch):
    fake = FakeSearch(lambda kind, s: (kind == "kinematic", [s[:2], (37.5, 19.5)]))
    monkeypatch.setattr(planner_mod, "plan", fake)
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5), PlannerParams(fallback=False))
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert [c[0] for c in fake.calls] == ["straight"]
    assert out.mode == "dp" and out.reason.startswith("no path")
    # kinematic first when asked
    fake.calls.clear()
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5), PlannerParams(primitives="kinematic"))
    out = pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert [c[0] for c in fake.calls] == ["kinematic"] and out.reason == "no plan"


def test_direct_line_near_the_target_without_a_search(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("no search expected")

    monkeypatch.setattr(planner_mod, "plan", boom)
    goal = (37.5, 19.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    for start in ((33.0, 16.0, 0.0), (29.5, 14.5, 0.5)):  # 5.7 m and 9.4 m < direct_range 10 m
        assert math.dist(start[:2], goal) <= pl.params.direct_range
        pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
        out = pl.update(0.0, start, (0.0, 0.0), *NO_SHIPS)
        assert out.mode == "path" and out.reason == "no plan (direct line to the target)"
        np.testing.assert_array_equal(out.path, [goal])
        np.testing.assert_allclose(out.origin, start[:2])
        assert out.expanded == 0 and out.replanned
    # a blocked line: the search runs (and its detour stands: the line is not free)
    occ = np.zeros((14, 14), bool)
    occ[11, 5:7] = True  # x in [33, 36], y in [15, 21]: across the line
    fake = FakeSearch(lambda kind, s: (True, [s[:2], (31.5, 25.5), (37.5, 19.5)]))
    monkeypatch.setattr(planner_mod, "plan", fake)
    out = RecedingHorizonPlanner(occ, CELL, goal).update(0.0, (31.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert len(fake.calls) == 1 and out.reason == "no plan"
    np.testing.assert_array_equal(out.path, [(31.5, 25.5), (37.5, 19.5)])
    # direct_range = 0 disables it
    fake.calls.clear()
    out = RecedingHorizonPlanner(EMPTY, CELL, goal, PlannerParams(direct_range=0.0)).update(
        0.0, (33.0, 16.0, 0.0), (0.0, 0.0), *NO_SHIPS
    )
    assert len(fake.calls) == 1 and out.reason == "no plan"


@pytest.mark.parametrize(
    "start, detour, direct",
    [
        ((22.5, 19.5, 0.0), 1.6, True),  # 15 m from the target: a detour 1.6 times the line
        ((22.5, 19.5, 0.0), 1.4, False),  # 1.4 times: the search's path stands
        ((12.5, 19.5, 0.0), 2.0, False),  # 25 m: beyond 2 direct_range, the search's path stands
    ],
)
def test_free_line_replaces_a_long_detour_near_the_target(monkeypatch, start, detour, direct):
    goal = (37.5, 19.5)
    D = math.dist(start[:2], goal)
    # a detour of the given length ratio: out sideways and back (an isosceles dog-leg)
    side = 0.5 * math.sqrt((detour * D) ** 2 - D**2)
    mid = (0.5 * (start[0] + goal[0]), start[1] + side)
    fake = FakeSearch(lambda kind, s: (True, [s[:2], mid, goal]))
    monkeypatch.setattr(planner_mod, "plan", fake)
    out = RecedingHorizonPlanner(EMPTY, CELL, goal).update(0.0, start, (0.0, 0.0), *NO_SHIPS)
    assert len(fake.calls) == 1 and out.mode == "path" and out.replanned
    assert math.dist(start[:2], mid) + math.dist(mid, goal) == pytest.approx(detour * D)
    if direct:
        assert "direct line" in out.reason
        np.testing.assert_array_equal(out.path, [goal])
    else:
        assert out.reason == "no plan"
        np.testing.assert_allclose(out.path, [mid, goal])
    # with the line blocked the detour always stands
    occ = np.zeros((14, 14), bool)
    occ[10, 5:8] = True  # x in [30, 33], y in [15, 24]: across the line, clear of the dog-leg's corner
    fake.calls.clear()
    out = RecedingHorizonPlanner(occ, CELL, goal).update(0.0, start, (0.0, 0.0), *NO_SHIPS)
    assert "direct line" not in out.reason


@pytest.mark.parametrize("side", [1.0, -1.0])  # the target inside the starboard / port turning circle
def test_approach_turns_away_from_a_target_inside_the_turning_circle(monkeypatch, side):
    def boom(*a, **k):
        raise AssertionError("no search expected")

    monkeypatch.setattr(planner_mod, "plan", boom)
    R = 1.25 * PlannerParams().astar.turn_radius  # the circle the planner uses (with LOS margin)
    psi = 0.4
    x, y = 20.0, 20.0
    # the centre of that turning circle, and a target 0.6 R from it, 1.5 m off the bow line
    cx, cy = x - side * R * math.sin(psi), y + side * R * math.cos(psi)
    fwd = np.array([math.cos(psi), math.sin(psi)])
    stbd = np.array([-math.sin(psi), math.cos(psi)])
    goal = tuple(np.array([x, y]) + 1.5 * fwd + side * 1.0 * stbd)
    assert math.dist(goal, (cx, cy)) < R and math.dist(goal, (x, y)) > 0.5
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    out = pl.update(0.0, (x, y, psi), (U * fwd[0], U * fwd[1]), *NO_SHIPS)
    assert out.mode == "approach" and out.mode in HEADING_MODES and out.speed == U
    # a right-angle turn the other way, away from the target
    assert alteration(out.heading, psi) == pytest.approx(-side * math.pi / 2)
    # once the target lies outside both circles (turned away, opened out): the direct line
    far = np.array([x, y]) - 2.0 * R * fwd
    back = math.atan2(goal[1] - far[1], goal[0] - far[0])
    for sd in (1.0, -1.0):
        c = far + sd * R * np.array([-math.sin(back), math.cos(back)])
        assert math.dist(goal, c) > R
    out = pl.update(1.0, (far[0], far[1], back), (0.0, 0.0), *NO_SHIPS)
    assert out.mode == "path" and "direct line" in out.reason


def keep_setup(monkeypatch, second, keep_margin=1.0):
    """First plan: start (4.5, 19.5) -> (10.5, 19.5) -> (20.5, 25.5) -> (37.5, 19.5) (a detour:
    the rest from the first WP is 11.66 + 18.03 = 29.69 m); the second search (from the first
    WP) returns ``second``."""
    first = [(4.5, 19.5), (10.5, 19.5), (20.5, 25.5), (37.5, 19.5)]
    n = {"k": 0}

    def results(kind, s):
        n["k"] += 1
        return True, (first if n["k"] == 1 else [s[:2]] + second)

    monkeypatch.setattr(planner_mod, "plan", FakeSearch(results))
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5), PlannerParams(keep_margin=keep_margin))
    pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    return pl.update(1.0, (10.5, 19.5, 0.0), (U, 0.0), *NO_SHIPS)


KEPT = "waypoint reached (current plan kept: the new one is not shorter by keep_margin)"


def test_keep_margin_keeps_the_current_plan_if_the_new_one_is_longer(monkeypatch):
    # the new one: 7.81 + 22.80 = 30.6 m, longer than the rest (29.69 m)
    out = keep_setup(monkeypatch, [(15.5, 25.5), (37.5, 19.5)])
    assert out.mode == "path" and out.replanned
    assert out.reason == KEPT
    np.testing.assert_array_equal(out.waypoints, [(20.5, 25.5)])
    np.testing.assert_array_equal(out.path, [(10.5, 19.5), (20.5, 25.5), (37.5, 19.5)])


def test_keep_margin_takes_a_plan_shorter_by_more_than_the_margin(monkeypatch):
    # 10.01 + 17.01 = 27.02 m: 2.67 m shorter than the rest -> replaces it with the 1 m margin
    out = keep_setup(monkeypatch, [(20.5, 20.0), (37.5, 19.5)])
    assert out.reason == "waypoint reached"
    np.testing.assert_array_equal(out.path, [(20.5, 20.0), (37.5, 19.5)])
    # ... but not with a 5 m margin (hysteresis)
    out = keep_setup(monkeypatch, [(20.5, 20.0), (37.5, 19.5)], keep_margin=5.0)
    assert out.reason == KEPT


def test_keep_margin_not_used_if_the_rest_is_blocked(monkeypatch):
    first = [(4.5, 19.5), (10.5, 19.5), (20.5, 19.5), (37.5, 19.5)]
    n = {"k": 0}

    def results(kind, s):
        n["k"] += 1
        return True, (first if n["k"] == 1 else [s[:2], (15.5, 30.5), (37.5, 19.5)])

    monkeypatch.setattr(planner_mod, "plan", FakeSearch(results))
    pl = RecedingHorizonPlanner(EMPTY, CELL, (37.5, 19.5))
    far = TargetShip(28.5, 44.5, 0.0, R_TS, 0.0)  # not detected yet
    pl.update(0.0, (4.5, 19.5, 0.0), (0.0, 0.0), [far], [(0.0, 0.0)])
    ts = TargetShip(28.5, 19.5, 0.0, R_TS, 0.0)  # now lying on the rest of the plan (no rule)
    out = pl.update(1.0, (10.5, 19.5, 0.0), (0.0, 0.0), [ts], [(0.0, 0.0)])
    assert out.rules == (E.NONE,)
    assert out.reason == "waypoint reached"
    np.testing.assert_array_equal(out.path, [(15.5, 30.5), (37.5, 19.5)])


# --------------------------------------------------------------------------------------------
# bad inputs
# --------------------------------------------------------------------------------------------


@pytest.fixture
def planner():
    p = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 1.5))
    p.update(1.0, (1.5, 40.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    return p


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        ({"t": 0.5}, ParameterError, ["t must not decrease", "0.5"]),
        ({"t": math.nan}, NonFiniteError, ["t", "nan"]),
        ({"t": "1"}, ParameterError, ["t", "'1'"]),
        ({"os_pose": (1.5, 40.5)}, ShapeError, ["os_pose", "(2,)"]),
        ({"os_pose": (1.5, math.nan, 0.0)}, InputError, ["os_pose", "nan"]),
        ({"os_pose": "abc"}, ShapeError, ["os_pose", "abc"]),
        ({"os_velocity": (0.0, 0.0, 0.0)}, ShapeError, ["os_velocity"]),
        ({"os_velocity": (math.inf, 0.0)}, NonFiniteError, ["os_velocity", "inf"]),
        (
            {"ships": [(10.0, 10.0, 0.0)], "ship_velocities": [(0.0, 0.0)]},
            ParameterError,
            ["ships[0]", "tuple"],
        ),
        (
            {"ships": [TargetShip(10.0, 10.0)], "ship_velocities": [(0.0, 0.0), (0.0, 0.0)]},
            ShapeError,
            ["ship_velocities", "(1, 2)"],
        ),
        (
            {"ships": [TargetShip(10.0, 10.0)], "ship_velocities": [(math.nan, 0.0)]},
            NonFiniteError,
            ["ship_velocities", "nan"],
        ),
    ],
)
def test_update_bad_inputs(planner, kwargs, exc, words):
    args = {
        "t": 2.0,
        "os_pose": (1.5, 40.5, 0.0),
        "os_velocity": (0.0, 0.0),
        "ships": (),
        "ship_velocities": np.zeros((0, 2)),
    }
    args.update(kwargs)
    with pytest.raises(exc) as info:
        planner.update(**args)
    assert isinstance(info.value, Cse1Error)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_bad_update_leaves_time_unchanged(planner):
    with pytest.raises(ShapeError):
        planner.update(5.0, (1.5, 40.5), (0.0, 0.0), *NO_SHIPS)
    # the failed call at t = 5 s did not advance the clock: t = 2 s is still accepted
    assert planner.update(2.0, (1.5, 40.5, 0.0), (0.0, 0.0), *NO_SHIPS).mode == "path"


@pytest.mark.parametrize("which", ["os_pose", "os_velocity", "ship_velocities"])
def test_update_non_finite_inputs_raise_non_finite_error(planner, which):
    args = {
        "t": 2.0,
        "os_pose": (1.5, 40.5, 0.0),
        "os_velocity": (0.0, 0.0),
        "ships": [TargetShip(10.0, 10.0)],
        "ship_velocities": [(0.0, 0.0)],
    }
    args[which] = {
        "os_pose": (1.5, math.nan, 0.0),
        "os_velocity": (math.nan, 0.0),
        "ship_velocities": [(math.nan, 0.0)],
    }[which]
    with pytest.raises(NonFiniteError, match="nan"):
        planner.update(**args)


@pytest.mark.parametrize(
    "args, exc, word",
    [
        ((np.zeros(14, bool), CELL, (40.5, 1.5)), ShapeError, "obstacles"),
        ((np.zeros((0, 5), bool), CELL, (0.0, 0.0)), ShapeError, "obstacles"),
        ((np.full((14, 14), 2), CELL, (40.5, 1.5)), ParameterError, "obstacles"),
        ((EMPTY, 3.0, (40.5, 1.5)), ShapeError, "cell"),
        ((EMPTY, (3.0, -3.0), (40.5, 1.5)), ParameterError, "cell[1]"),
        ((EMPTY, CELL, (40.5,)), ShapeError, "goal"),
        ((EMPTY, CELL, (math.nan, 1.5)), NonFiniteError, "goal"),
        ((EMPTY, CELL, (43.0, 1.5)), InputError, "43.0"),
        ((EMPTY, CELL, (40.5, 1.5), ColregsParams()), ParameterError, "params"),
    ],
)
def test_constructor_bad_inputs(args, exc, word):
    with pytest.raises(exc, match=None) as info:
        RecedingHorizonPlanner(*args)
    assert word in str(info.value)


def test_constructor_accepts_0_1_obstacles_and_goal_on_the_map_border():
    occ = np.zeros((14, 14), int)
    occ[5, 5] = 1
    pl = RecedingHorizonPlanner(occ, CELL, (42.0, 42.0))  # the far corner belongs to cell (13, 13)
    assert pl.goal_cell == (13, 13) and pl.obstacles.dtype == bool and pl.obstacles[5, 5]


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"speed": 0.0}, "speed"),
        ({"acceptance": -1.0}, "acceptance"),
        ({"primitives": "arcs"}, "primitives"),
        ({"heuristic": "manhattan"}, "heuristic"),
        ({"forward": 0}, "forward"),
        ({"forward": True}, "forward"),
        ({"forward": 1.5}, "forward"),
        ({"replan_on_waypoint": 1}, "replan_on_waypoint"),
        ({"replan_interval": 0.0}, "replan_interval"),
        ({"binn_mode": "fast"}, "binn_mode"),
        ({"fallback": "yes"}, "fallback"),
        ({"direct_range": -1.0}, "direct_range"),
        ({"keep_margin": math.nan}, "keep_margin"),
        ({"evade_distance": -0.1}, "evade_distance"),
        ({"os_radius": 0.0}, "os_radius"),
        ({"regions": ColregsParams()}, "regions"),
        ({"colregs": RegionParams()}, "colregs"),
        ({"astar": 1}, "astar"),
    ],
)
def test_planner_params_bad(kwargs, word):
    with pytest.raises(ParameterError, match=word):
        PlannerParams(**kwargs)


def test_planner_params_astar_default_uses_acceptance():
    assert PlannerParams(acceptance=0.7).astar.goal_radius == 0.7
    p = PlannerParams().replace(speed=0.3)
    assert p.speed == 0.3
    with pytest.raises(ParameterError):
        PlannerParams().replace(speed=-1.0)


# --------------------------------------------------------------------------------------------
# closed loop: the thesis head-on (6.4.2)
# --------------------------------------------------------------------------------------------


def crossings_ahead(track, ships, active, limit):
    """Where the track crosses the TS's track line ahead of the TS (0 < x_t <= limit) while
    ``active`` (per track row): a list of (t, x_t)."""
    out, prev = [], None
    for (t, x, y, _, _), on in zip(track, active):
        ts = ships(t)[0][0]
        c, s = math.cos(ts.psi), math.sin(ts.psi)
        dx, dy = x - ts.x, y - ts.y
        xt, yt = dx * c + dy * s, -dx * s + dy * c
        if prev is not None and on and prev[1] * yt < 0.0:
            xc = prev[0] + prev[1] / (prev[1] - yt) * (xt - prev[0])
            if 0.0 < xc <= limit:
                out.append((t, xc))
        prev = (xt, yt)
    return out


@pytest.mark.parametrize("name, side", [("OTp", -1.0), ("OTs", 1.0)])
def test_overtaking_gives_way_on_its_side_and_never_crosses_ahead(name, side):
    # the thesis' overtaking scenarios (6.4.2) on the unicycle: the OS comes up from astern
    ts0 = {"OTp": (9.0, 36.0, -math.pi / 5), "OTs": (8.0, 36.0, -math.pi / 8)}[name]
    u_ts = 0.08
    start, goal = (1.5, 40.5, math.atan2(1.5 - 40.5, 40.5 - 1.5)), (40.5, 1.5)

    def ships(t):
        x, y = ts0[0] + u_ts * math.cos(ts0[2]) * t, ts0[1] + u_ts * math.sin(ts0[2]) * t
        ts = TargetShip(x, y, ts0[2], R_TS, u_ts)
        return [ts], [ts_vel(ts)]

    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    outs, track = drive(pl, start, ships=ships, T=400.0, h=0.1, every=5)
    assert outs[-1].mode == "done"
    o = outs[0]
    assert o.rules == (E(name),) and o.mode == "give_way" and o.speed == U
    # the apparent alteration to the side of the TS the OS is on (OT_p: port, OT_s: starboard)
    alt = alteration(o.heading, start[2])
    assert side * alt >= MIN_ALT - 1e-9
    ts = ships(0.0)[0][0]
    assert closest(predicted_track(start, o.heading), ts, ts_vel(ts), 120.0)[0] >= SAFE
    # while the rule holds the OS never crosses the TS's track ahead of it within 2 (safe + L)
    # (Rule 13: keep out of the way of the overtaken vessel), and keeps the safe distance
    active, j = [], 0
    for row in track:
        while j + 1 < len(outs) and outs[j + 1].t <= row[0] + 1e-9:
            j += 1
        active.append(outs[j].rules[0] is not E.NONE)
    assert any(active) and not all(active)
    assert crossings_ahead(track, ships, active, 2 * SAFE + 2 * L) == []
    d = [math.hypot(ships(t)[0][0].x - x, ships(t)[0][0].y - y) for t, x, y, _, _ in track]
    assert min(d) >= SAFE


@pytest.mark.parametrize("u_ts", [0.06, 0.1])
def test_overtaking_keeps_clear_until_past_and_clear(u_ts):
    # a slow TS 12 m ahead on the OS's own route, the target beyond it: after the apparent
    # alteration the route would lead the OS back towards the TS's track. Rule 13(d): she keeps
    # clear until past and clear - whenever the rule holds and she follows the route, her course
    # has no straight-line CPA within the safe distance + L (the test by which the evaluator
    # begins an encounter), and the evaluator sees one overtaking, compliant
    from cse1.systems.compliance import Track, evaluate

    psi = math.atan2(1.5 - 40.5, 40.5 - 1.5)
    start, goal = (1.5, 40.5, psi), (40.5, 1.5)
    d = np.array([math.cos(psi), math.sin(psi)])
    ts0 = np.array(start[:2]) + 12.0 * d

    def ships(t):
        x, y = ts0 + u_ts * t * d
        ts = TargetShip(x, y, psi, R_TS, u_ts)
        return [ts], [ts_vel(ts)]

    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    outs, track = drive(pl, start, ships=ships, T=600.0, h=0.1, every=5)
    assert outs[-1].mode == "done"
    assert outs[0].mode == "give_way" and outs[0].rules[0] in (E.OVERTAKING_PORT, E.OVERTAKING_STARBOARD)
    j = 0
    for t, x, y, h_os, u in track[::10]:
        while j + 1 < len(outs) and outs[j + 1].t <= t + 1e-9:
            j += 1
        o = outs[j]
        if o.rules[0] in (E.OVERTAKING_PORT, E.OVERTAKING_STARBOARD) and o.mode == "path" and u > 0:
            ts = ships(t)[0][0]
            g = geometry((x, y, h_os), (u * math.cos(h_os), u * math.sin(h_os)), (ts.x, ts.y, ts.psi), ts_vel(ts))
            assert not (0.0 < g.tcpa <= 180.0 and g.dcpa < SAFE + L), (t, g)
    t = track[:, 0]
    v = track[:, 4:5] * np.column_stack([np.cos(track[:, 3]), np.sin(track[:, 3])])
    own = Track(t, track[:, 1:3], track[:, 3], v)
    p_ts = ts0 + u_ts * t[:, None] * d
    ev = evaluate(own, [Track(t, p_ts, np.full(t.size, psi), np.tile(u_ts * d, (t.size, 1)))])
    assert [e.type for e in ev.encounters] == ["overtaking"]
    assert ev.compliant, ev.summary()


def test_overtaking_keep_clear_without_a_heading_takes_a_manoeuvre(monkeypatch):
    # when no heading within 90 deg of the route's keeps clear of the overtaken TS, the OS took
    # the route as it was, straight at the TS (two_ts r00030 ran into it). Forced here: every
    # heading reads as closing; the OS then takes the manoeuvre that keeps clear (an apparent
    # alteration whose predicted track keeps the TS beyond the safe distance), never the route
    psi = math.atan2(1.5 - 40.5, 40.5 - 1.5)
    start, goal, u_ts = (1.5, 40.5, psi), (40.5, 1.5), 0.06
    d = np.array([math.cos(psi), math.sin(psi)])
    ts0 = np.array(start[:2]) + 12.0 * d

    def ships(t):
        x, y = ts0 + u_ts * t * d
        ts = TargetShip(x, y, psi, R_TS, u_ts)
        return [ts], [ts_vel(ts)]

    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    outs, track = drive(pl, start, ships=ships, T=60.0, h=0.1, every=5)
    assert outs[0].mode == "give_way" and outs[-1].mode == "path"  # gave way, back on the route
    monkeypatch.setattr(RecedingHorizonPlanner, "_no_risk_on", lambda self, *a, **k: False)
    t, x, y, h_os, u = track[-1]
    (ts,), (v,) = ships(t)
    out = pl.update(t + 0.5, (x, y, h_os), (u * math.cos(h_os), u * math.sin(h_os)), [ts], [v])
    assert out.rules[0] in (E.OVERTAKING_PORT, E.OVERTAKING_STARBOARD)
    assert out.mode == "give_way" and "no heading near the route's does" in out.reason
    check_manoeuvre(out, (x, y, h_os), ts, speed0=u)


@pytest.mark.parametrize("before", [8.0, 12.0])
def test_overtaking_keep_clear_ends_at_the_target(before):
    # a TS 8 or 12 m short of the target on the OS's route, at 0.4 U: the OS reaches the target
    # (where the run ends) before she comes up with it. The straight-line CPA of her course lies
    # beyond the target; up to the target the TS stays clear of her, so the route is followed
    # (the keep-clear turned her 5-10 deg off it for 10-25 s, on a line that ran past the
    # target). Checked here on the course to the target at every update: the distance to the TS
    # until the arrival stays above the safe distance + L/2; and the evaluator finds the run compliant
    from cse1.systems.compliance import Track, evaluate

    psi = math.atan2(1.5 - 40.5, 40.5 - 1.5)
    start, goal, u_ts = (1.5, 40.5, psi), (40.5, 1.5), 0.08
    d = np.array([math.cos(psi), math.sin(psi)])
    ts0 = np.array(goal) - before * d

    def ships(t):
        x, y = ts0 + u_ts * t * d
        ts = TargetShip(x, y, psi, R_TS, u_ts)
        return [ts], [ts_vel(ts)]

    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    outs, track = drive(pl, start, ships=ships, T=600.0, h=0.1, every=5)
    assert outs[-1].mode == "done"
    assert not any("keeping clear" in o.reason for o in outs)
    for o in outs:
        if o.mode != "path" or o.rules[0] not in (E.OVERTAKING_PORT, E.OVERTAKING_STARBOARD):
            continue
        k = int(round(o.t / 0.1))
        p = track[k, 1:3]
        run = float(np.hypot(*(np.array(goal) - p)))
        t = np.linspace(0.0, run / U, 200)
        os_xy = p + (np.array(goal) - p) / run * (U * t)[:, None]
        ts_xy = ts0 + u_ts * (o.t + t)[:, None] * d
        assert np.hypot(*(os_xy - ts_xy).T).min() >= SAFE + L / 2, o.t
    t = track[:, 0]
    v = track[:, 4:5] * np.column_stack([np.cos(track[:, 3]), np.sin(track[:, 3])])
    p_ts = ts0 + u_ts * t[:, None] * d
    ev = evaluate(Track(t, track[:, 1:3], track[:, 3], v),
                  [Track(t, p_ts, np.full(t.size, psi), np.tile(u_ts * d, (t.size, 1)))])
    assert ev.compliant, ev.summary()


@pytest.mark.parametrize("ts_x, goal_y, blocked", [(32.5, 19.5, False), (33.5, 19.5, False), (36.5, 19.5, True),
                                                   (32.5, 25.5, True)])
def test_overtaking_region_leaves_the_target_free_where_it_can(ts_x, goal_y, blocked):
    # a slow TS ahead on the route to the target, 5 and 4 m short of it: sized by the OS's
    # distance (16 and 17 m) its overtaking region covers the target's cell, and the OS held
    # back for ever (the region grows as she waits). The planner sizes it by the distance at
    # which it just leaves the target free (the region she meets when closer) and plans; 1 m
    # short of the target, no region leaves it free: the target cell is blocked. Nor with the
    # target 6 m to the TS's starboard, the side OT_p closes: the OS would have to cross the
    # TS's track ahead of it to get there (Rule 13); she waits to cross astern
    from cse1.guidance.colregs import avoidance_region

    goal, pose, u_ts = (37.5, goal_y), (16.5, 19.5, 0.0), 0.06
    cell = (12, int(goal_y // 3))
    ts = TargetShip(ts_x, 19.5, 0.0, R_TS, u_ts)
    full = avoidance_region(E.OVERTAKING_PORT, pose, U, (ts.x, ts.y, ts.psi), u_ts, R_TS, RegionParams())
    assert full.cells(EMPTY.shape, CELL)[cell]  # the target's cell: covered
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal, THESIS_FIX)
    out = pl.update(0.0, pose, (U, 0.0), [ts], [(u_ts, 0.0)])
    assert out.rules == (E.OVERTAKING_PORT,) and len(out.regions) == 1
    reg = out.regions[0]
    if blocked:
        assert out.mode == "dp" and out.reason == "the target cell is blocked"
        assert (reg.x_fore, reg.y_stbd) == (full.x_fore, full.y_stbd)
        return
    assert out.mode == "path" and not out.blocked[cell]
    assert not hits_cells(polyline_samples(plan_polyline(out)), out.blocked)
    # a smaller region of the same kind: the same aft edge and port side, its bow edge at the
    # target's cell centre (the largest that leaves it free, to the bisection's few mm)
    assert (reg.rule, reg.x_aft, reg.y_port) == (full.rule, full.x_aft, full.y_port)
    assert goal[0] - ts_x - 0.01 < reg.x_fore < goal[0] - ts_x <= full.x_fore
    assert reg.y_stbd < full.y_stbd


def test_avoidance_region_sized_by_a_given_distance():
    # OT_p by hand: c = r_ts + L, the bow edge c + U_ts t with t = d / (U - U_ts) up to the 60 s
    # horizon, the starboard side c + max(d, c) (the OS on the TS's track: y_o = 0)
    from cse1.guidance.colregs import avoidance_region

    c = R_TS + L
    for d in (0.0, 4.0, 10.0):
        r = avoidance_region(E.OVERTAKING_PORT, (0.0, 0.0, 0.0), 0.2, (15.0, 0.0, 0.0), 0.05, R_TS, distance=d)
        assert r.x_fore == pytest.approx(c + 0.05 * min(d / 0.15, 60.0))
        assert r.y_stbd == pytest.approx(c + max(d, c))
    same = avoidance_region(E.OVERTAKING_PORT, (0.0, 0.0, 0.0), 0.2, (15.0, 0.0, 0.0), 0.05, R_TS, distance=15.0)
    own = avoidance_region(E.OVERTAKING_PORT, (0.0, 0.0, 0.0), 0.2, (15.0, 0.0, 0.0), 0.05, R_TS)
    assert same == own
    with pytest.raises(ParameterError, match="distance"):
        avoidance_region(E.OVERTAKING_PORT, (0.0, 0.0, 0.0), 0.2, (15.0, 0.0, 0.0), 0.05, R_TS, distance=-1.0)


@pytest.mark.parametrize("params", [PlannerParams(speed=0.2), THESIS.replace(speed=0.2)],
                         ids=["default", "thesis"])
def test_thesis_head_on_closed_loop_passes_port_to_port(params):
    h, every, U_os = 0.01, 50, 0.2
    start, goal = (1.5, 40.5, 0.0), (40.5, 1.5)
    world = World([thesis_target_ship("HO")], h=h)
    pl = RecedingHorizonPlanner(world.obstacles, world.cell, goal, params)
    boat = KinematicVessel(start, dt=h)
    los = LOSGuidance(LOSParams(acceptance=0.5))
    out = None
    plan_id = None
    best = (math.inf, None)
    rules = set()
    outs = []  # (update, OS pose, TS, TS velocity)
    for k in range(int(400.0 / h)):
        t = k * h
        eta = boat.eta
        ships = world.target_ships()
        if k % every == 0:
            v = (boat.speed * math.cos(eta[2]), boat.speed * math.sin(eta[2]))
            out = pl.update(t, eta, v, ships, world.velocities())
            outs.append((out, eta.copy(), v, ships[0], world.velocities()[0]))
            rules.update(out.rules)
            if out.mode == "done":
                break
            if out.mode == "path":  # as cse1.systems.runner: hand LOS the forwarded WPs whenever they change
                key = (out.segment_start.tobytes(), out.waypoints.tobytes())
                if key != plan_id:
                    los.set_path(out.waypoints, out.segment_start)
                    plan_id = key
            else:
                plan_id = None
        if out.mode == "path":
            psi_d, u_d = los.update(eta[:2]).psi_d, U_os
        elif out.mode in HEADING_MODES:
            psi_d, u_d = out.heading, out.speed
        else:
            psi_d, u_d = out.heading, 0.0
        ts = ships[0]
        d = math.hypot(ts.x - eta[0], ts.y - eta[1])
        if d < best[0]:
            beta = math.remainder(math.atan2(ts.y - eta[1], ts.x - eta[0]) - eta[2], 2 * math.pi)
            best = (d, beta)
        boat.step(psi_d, u_d)
        world.step(h)
    assert out.mode == "done", out.reason
    assert math.dist(boat.eta[:2], goal) <= 0.5
    assert E.HEAD_ON in rules
    d_min, beta = best
    assert d_min > SAFE
    assert beta < 0.0  # the TS on the OS's port side at the closest approach: port to port
    modes = [o.mode for o, *_ in outs]
    assert "dp" not in modes and "evade" not in modes
    if params.rules_of_the_road:
        # the default planner gives way by one steady alteration to starboard, taken when the
        # rule begins, held until the range opens, then back on the route
        k0 = next(k for k, (o, *_) in enumerate(outs) if E.HEAD_ON in o.rules)
        k1 = next(k for k in range(k0, len(outs)) if outs[k][0].mode != "give_way")
        assert modes[:k0] == ["path"] * k0 and k1 > k0
        o0, eta0, *_ = outs[k0]
        assert o0.mode == "give_way"
        assert MIN_ALT - 1e-9 <= alteration(o0.heading, eta0[2]) <= math.radians(90.0)
        for o, eta, v, ts, vts in outs[k0:k1]:
            assert o.heading == o0.heading and o.speed == U_os
            g = geometry(eta, v, (ts.x, ts.y, ts.psi), vts)
            turning = abs(math.remainder(eta[2] - o0.heading, 2 * math.pi)) > math.radians(5)
            assert g.range_rate <= 0.0 or turning  # held only until the range opens
        o, eta, v, ts, vts = outs[k1]
        assert o.mode == "path" and geometry(eta, v, (ts.x, ts.y, ts.psi), vts).range_rate > 0.0
    else:
        assert set(modes) == {"path", "done"}  # the thesis: regions and hybrid A* alone


def test_a_loop_of_the_straight_primitives_near_the_map_edge_gives_way_to_the_shorter_path():
    # 9 m from the North edge, heading 16 deg, the target 68 deg to port: the straight
    # primitives (30 deg steps to the cell exit, a turn on about 8 m) cannot turn within the map
    # and loop 270 deg to starboard; the kinematic ones (R = 2.4 m) turn to port. The planner
    # takes the shorter of the two (measured in a sweep: the OS circled for minutes)
    from cse1.guidance.hybrid_astar import plan

    start, goal = (31.8, 23.1, math.radians(16.0)), (40.5, 1.5)
    straight = math.dist(start[:2], goal)
    P = PlannerParams()
    loop = plan(EMPTY, CELL, start, goal, primitives="straight", heuristic=P.heuristic,
                activity=np.zeros(EMPTY.shape), params=P.astar)
    assert loop.found and loop.path_length > 2.5 * straight  # the case is the one it claims to be
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    out = pl.update(0.0, start, (U * math.cos(start[2]), U * math.sin(start[2])), [], np.zeros((0, 2)))
    pts = np.vstack([start[:2], out.path])
    assert out.mode == "path"
    assert np.sum(np.hypot(*np.diff(pts, axis=0).T)) < 1.3 * straight
    first = math.atan2(*(out.path[0] - start[:2])[::-1])
    assert alteration(first, start[2]) < 0.0  # it turns to port, towards the target


@pytest.mark.parametrize("converge_deg, done", [(0.0, True), (0.3, True), (20.0, False)])
def test_give_way_ends_when_the_range_no_longer_closes_within_the_risk_horizon(converge_deg, done):
    # a TS crossing from starboard on a collision course: give way. 30 s later the two run side
    # by side, 8 m apart: at the same velocity, or converging so slowly (0.3 deg) that the CPA
    # lies beyond tcpa_max, the manoeuvre has done its work and the route takes over (held, it
    # took the OS off the map beside the TS in a sweep); converging at 20 deg, it goes on
    goal = (40.5, 1.5)
    p0 = np.array([10.0, 20.0])
    psi0 = math.atan2(goal[1] - p0[1], goal[0] - p0[0])
    ts_xy = p0 + 12.0 * np.array([math.cos(psi0 + math.pi / 4), math.sin(psi0 + math.pi / 4)])
    ts = TargetShip(ts_xy[0], ts_xy[1], psi0 - math.pi / 2, R_TS, U)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
    first = pl.update(0.0, (*p0, psi0), (U * math.cos(psi0), U * math.sin(psi0)), [ts], [ts_vel(ts)])
    assert first.mode == "give_way" and first.rules == (E.GIVE_WAY,)
    h = first.heading
    assert abs(alteration(h, psi0)) >= math.radians(30.0)
    p1 = p0 + 30.0 * U * np.array([math.cos(h), math.sin(h)])
    side = h - math.copysign(math.pi / 2, alteration(h, psi0))  # the TS on the side it was on
    q = p1 + 8.0 * np.array([math.cos(side), math.sin(side)])
    psi_ts = h + math.copysign(math.radians(converge_deg), alteration(h, psi0))
    ts1 = TargetShip(q[0], q[1], psi_ts, R_TS, U)
    out = pl.update(30.0, (*p1, h), (U * math.cos(h), U * math.sin(h)), [ts1], [ts_vel(ts1)])
    assert out.rules == (E.GIVE_WAY,)  # the rule holds (not past and clear) ...
    assert (out.mode != "give_way") is done, out.reason  # ... the manoeuvre ends or not


@pytest.mark.parametrize("case", [378, 961, "imazu_19"])
def test_no_port_turn_for_a_vessel_crossing_from_port_whatever_the_tracker_holds(case):
    # encounters of the compliance benchmark (one TS, seed 0; Imazu 19) in which the evaluator
    # saw a crossing from port begin where the planner's tracker had none (after an overtaking;
    # after a release, re-armed at the safe distance; after a rule the tracker took up at the
    # border of the risk test, at TCPA = 180.0 s, which the evaluator never saw) and the route
    # turned the OS 10 deg to port: the 17(c) watch keeps her course, and every rule passes
    from cse1.systems.compliance import evaluate_run
    from cse1.systems.runner import run
    from cse1.systems.sweep import SweepSpec, encounter_scenario

    sc = case if isinstance(case, str) else encounter_scenario(SweepSpec(n=1000, seed=0, ships=1), case)
    log = run(sc, vessel="kinematic")
    ev = evaluate_run(log)
    assert "crossing-stand-on" in [e.type for e in ev.encounters]
    assert log.outcome.reached and ev.compliant, ev.summary()


@pytest.mark.parametrize("y0, first, y1, second", [
    (19.5, E.OVERTAKING_PORT, 23.0, E.OVERTAKING_STARBOARD),
    (20.5, E.OVERTAKING_STARBOARD, 17.0, E.OVERTAKING_PORT),
])
def test_overtaking_passes_on_the_side_the_os_is_on(y0, first, y1, second):
    # a slow TS heading north at 0.08 m/s, the OS coming up 6 m astern on one side of its
    # stern: that side's overtaking rule. Put 3 m to the TS's other side (by a give-way action
    # for another TS, say) while still coming up from astern, the OS passes there: the rule and
    # the region's open side follow it (held, the blocked side reached c beyond the OS whatever
    # it did, and the OS had to cross the TS's track astern to pass)
    ts = lambda t: TargetShip(20.0 + 0.08 * t, 20.0, 0.0, R_TS, 0.08)
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.0, 20.0))
    out = pl.update(0.0, (14.0, y0, 0.0), (U, 0.0), [ts(0.0)], [ts_vel(ts(0.0))])
    assert out.rules == (first,)
    out = pl.update(10.0, (15.0, y1, 0.0), (U, 0.0), [ts(10.0)], [ts_vel(ts(10.0))])
    assert out.rules == (second,)


@pytest.mark.parametrize("u0, watched", [(U, False), (0.0, True)])
def test_no_17c_watch_for_a_ts_that_only_an_os_at_rest_would_meet(u0, watched):
    # a TS crossing from port (bearing -77 deg, 18.4 m) whose track passes 4 m ahead of the OS's
    # position: at rest the OS would meet it (CPA 4 m in 150 s), under way at the cruise speed
    # not (CPA 13.4 m, beyond the risk distance). Under way, the route's turn to port (16 deg)
    # is taken; at rest the TS is a risk and the OS stands on (17(a)(i), (c))
    ts = TargetShip(14.0, 2.0, math.pi / 2, R_TS, 0.12)
    g = geometry((10.0, 20.0, 0.0), (u0, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts))
    assert (g.dcpa < ColregsParams().dcpa_max) is watched
    pl = RecedingHorizonPlanner(EMPTY, CELL, (38.0, 12.0))
    out = pl.update(0.0, (10.0, 20.0, 0.0), (u0, 0.0), [ts], [ts_vel(ts)])
    if watched:
        assert out.mode == "stand_on", out.reason
    else:
        assert out.mode == "path", out.reason
        d = out.waypoints[0] - np.array([10.0, 20.0])
        assert math.atan2(d[1], d[0]) < -math.radians(5.0)


@pytest.mark.parametrize("bearing_deg", [-100.0, -60.0, 0.0, 70.0, 110.0])
def test_direct_line_to_the_target_is_flown_straight_at_it(bearing_deg):
    # near the target the plan is the direct line to it; the line-of-sight follower gets it from
    # where the OS is at every update (a pursuit of the target), so an OS 6.8 m off, the target up
    # to 110 deg off her bow (outside her turning circles), reaches it without orbiting: along the
    # line drawn once (from where she was), LOS turned back onto it and overshot (imazu_17 orbited
    # the target for 250 s at 1-5 m)
    from cse1.systems.runner import run
    from cse1.systems.scenarios import Scenario

    goal = np.array([20.5, 20.5])
    psi = math.radians(-19.0)
    b = psi + math.radians(bearing_deg)
    start = goal - 6.8 * np.array([math.cos(b), math.sin(b)])
    sc = Scenario(name="direct", start=(*start, psi), goal=tuple(goal), start_speed=U, T_max=120.0)
    log = run(sc, vessel="kinematic")
    assert log.outcome.reached, log.summary()
    assert log.outcome.time < 6.8 * 1.6 / U  # no orbit: within 1.6 times the straight run
    k = len(log.plans) // 2
    p = log.plans[k]
    if p.mode == "path" and "direct line" in log.plans[0].reason:
        assert np.allclose(p.segment_start, log.eta[log.sample(p.t), :2])


def test_17c_watch_while_gathering_way_weighs_every_speed_up_to_the_cruise():
    # at rest, a TS crossing from port (bearing -84 deg, 18.1 m, heading 50 deg at 0.1 m/s)
    # passes 13 m off if the OS stays and 15 m off at the cruise speed, but 9 m off at 0.12 m/s,
    # which she runs at on the way: the evaluator, its velocity from the track, sees that risk
    # while she gathers way. The watch takes it up and keeps her from the route's port turn
    ts = TargetShip(12.0, 2.0, math.radians(50.0), R_TS, 0.1)
    cpa = [geometry((10.0, 20.0, 0.0), (u, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts)).dcpa for u in (0.0, 0.12, U)]
    assert cpa[0] > ColregsParams().dcpa_max and cpa[2] > ColregsParams().dcpa_max > cpa[1]
    pl = RecedingHorizonPlanner(EMPTY, CELL, (38.0, 12.0))
    out = pl.update(0.0, (10.0, 20.0, 0.0), (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.NONE,)
    assert out.mode == "stand_on" and "17(c)" in out.reason, out.reason


def test_a_released_ts_running_on_beside_the_os_does_not_hold_her_off_her_target():
    # two_ts r00064 of the compliance benchmark (seed 0): a TS crossing from port, released, runs
    # on beside the OS 2.3 m off on a near-parallel course. With the watch's margin of L after a
    # release (3.3 m) the OS kept off the port turn to her target until she had left the map, and
    # did not arrive in 600 s; at the cruise speed the margin is L/4, and she arrives, compliant
    from cse1.systems.compliance import evaluate_run
    from cse1.systems.runner import run
    from cse1.systems.sweep import SweepSpec, encounter_scenario

    log = run(encounter_scenario(SweepSpec(n=100, seed=0, ships=2), 64), vessel="kinematic")
    ev = evaluate_run(log)
    assert log.outcome.reached and ev.compliant, ev.summary()


def test_a_watch_armed_on_the_margin_ends_once_no_cpa_lies_ahead():
    # three_ts r00070 of the compliance benchmark (seed 0): stopped for a TS crossing from port,
    # the OS re-armed the 17(c) watch after the release on a CPA within the safe distance plus
    # the margin of L; the TS drew ahead and away, faster than the OS, but with no beam crossed
    # the watch held until 11 m and kept her from the port turn astern of it: she followed the
    # TS off the map and did not arrive in 600 s. A watch armed on the margin now ends once the
    # range opens beyond the clear range with no CPA ahead at any speed it weighs
    from cse1.systems.compliance import evaluate_run
    from cse1.systems.runner import run
    from cse1.systems.sweep import SweepSpec, encounter_scenario

    log = run(encounter_scenario(SweepSpec(n=100, seed=0, ships=3), 70), vessel="kinematic")
    ev = evaluate_run(log)
    assert log.outcome.reached and ev.compliant, ev.summary()


def test_a_stand_on_action_cut_short_is_not_taken_up_with_the_cpa_safe():
    # three_ts r00078 (seed 0): acting as stand-on for TS2, the OS gave way to TS1 in between;
    # when that was done, 1.6 s before TS2's CPA (5.9 m, safe), the action was taken up again
    # with a stop that was over at the next update, and the evaluator judged that blip as the
    # stand-on's action for TS0, too small to be apparent (Rule 8)
    from cse1.systems.compliance import evaluate_run
    from cse1.systems.runner import run
    from cse1.systems.sweep import SweepSpec, encounter_scenario

    log = run(encounter_scenario(SweepSpec(n=100, seed=0, ships=3), 78), vessel="kinematic")
    ev = evaluate_run(log)
    assert log.outcome.reached and ev.compliant, ev.summary()
    evade = [p.t for p in log.plans if p.mode == "evade"]
    assert not any(165.0 < t < 172.0 for t in evade), evade
