"""Tests of cse1.planner: the receding-horizon planner (4.2.1, 4.2.5, 6.4) without MuJoCo.

Closed loops drive a trivial unicycle here (x += U h cos psi, y += U h sin psi, heading set at
once towards the first forwarded waypoint), or the kinematic vessel with LOS for the thesis
head-on. Truth is independent of the planner: collision checks by sampling the waypoint
polylines against the obstacle cells, CPA geometry from cse1.colregs.geometry, rules from
cse1.colregs.classify, and hand-made geometry.
"""

from __future__ import annotations

import itertools
import math
import time
from types import SimpleNamespace

import numpy as np
import pytest

import cse1.planner as planner_mod
from cse1.colregs import ColregsParams, Encounter, RegionParams, classify, geometry
from cse1.errors import Cse1Error, InputError, NonFiniteError, ParameterError, ShapeError
from cse1.kinematic import KinematicVessel
from cse1.los import LOSGuidance, LOSParams
from cse1.overlays import TargetShip
from cse1.planner import MODES, PlannerOutput, PlannerParams, RecedingHorizonPlanner
from cse1.world import World, thesis_target_ship

E = Encounter
CELL = (3.0, 3.0)
U = 0.2
L = 1.105
R_TS = L / 2
EMPTY = np.zeros((14, 14), bool)
NO_SHIPS = ((), np.zeros((0, 2)))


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


def drive(planner, start, *, ships=None, T=400.0, h=0.05, every=10, speed=U):
    """Trivial unicycle: the heading is set at once towards the first forwarded WP (mode
    "path"), to ``out.heading`` at speed U ("evade"), or held at rest ("dp"). ``ships(t)``
    gives (ships, velocities). Returns the outputs and the track."""
    x, y, psi = start
    outs, track = [], [(0.0, x, y, psi)]
    out = None
    k = 0
    while k * h <= T:
        t = k * h
        sh, sv = ships(t) if ships is not None else NO_SHIPS
        if k % every == 0:
            v = (
                (speed * math.cos(psi), speed * math.sin(psi))
                if out is None or out.mode in ("path", "evade")
                else (0.0, 0.0)
            )
            out = planner.update(t, (x, y, psi), v, sh, sv)
            outs.append(out)
            if out.mode == "done":
                break
        if out.mode == "path":
            wp = out.waypoints[0]
            psi = math.atan2(wp[1] - y, wp[0] - x)
            u = speed
        elif out.mode == "evade":
            psi, u = out.heading, speed
        else:
            u = 0.0
        x += u * h * math.cos(psi)
        y += u * h * math.sin(psi)
        k += 1
        track.append((k * h, x, y, psi))
    return outs, np.array(track)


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
    t0 = time.perf_counter()
    for k in range(4):
        out = pl.update(0.5 * k, (4.5, 4.5, 0.3), (0.0, 0.0), *NO_SHIPS)
        assert out.mode == "dp"
        assert out.reason.startswith("no path") and "not connected" in out.reason
        assert out.heading == pytest.approx(0.3)  # holds its heading
        assert out.waypoints.shape == (0, 2) and out.path.shape == (0, 2)
        assert not out.trapped and not out.inside_region
    assert time.perf_counter() - t0 < 2.0


def test_unreachable_goal_behind_a_full_wall():
    occ = np.zeros((14, 14), bool)
    occ[7, :] = True
    pl = RecedingHorizonPlanner(occ, CELL, (37.5, 10.5))
    t0 = time.perf_counter()
    out = pl.update(0.0, (4.5, 10.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert out.mode == "dp" and out.reason.startswith("no path")
    assert time.perf_counter() - t0 < 2.0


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
    goal = (37.5, 19.5)
    pl = RecedingHorizonPlanner(EMPTY, CELL, goal)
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
    from cse1.colregs import avoidance_region

    reg = avoidance_region(E.HEAD_ON, os_pose, U, (ts.x, ts.y, ts.psi), ts.speed, ts.radius)
    assert reg.contains(os_pose[:2])[0]
    # the OS's cell centre too: with "centre" rasterisation its cell is a region cell
    i, j = int(os_pose[0] // 3), int(os_pose[1] // 3)
    assert reg.contains(((i + 0.5) * 3, (j + 0.5) * 3))[0]


def test_trap_fix_escapes_a_head_on_region():
    os_pose, v, ts = ho_trap()
    # (the corridor mechanics with the thesis' 2 L region; the wider default port side is tested below)
    params = PlannerParams(regions=RegionParams(escape=True, head_on_port_margin=0.0))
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
    from cse1.colregs import avoidance_region

    reg = avoidance_region(E.HEAD_ON, os_pose, U, (ts.x, ts.y, ts.psi), ts.speed, ts.radius)
    assert reg.contains([(22.5, 16.5), (22.5, 19.5)]).all()
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5),
                                PlannerParams(regions=RegionParams(head_on_port_margin=0.0)))
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region and not out.trapped
    assert not out.blocked[7, 5] and not out.blocked[7, 6]
    assert out.mode == "path", out.reason
    # with the default (wider) HO region the OS may not find a path from its heading, but
    # it never holds position inside: it leaves at right angles to the TS's track
    out = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5)).update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.mode in ("path", "evade") and not out.trapped and not out.blocked[7, 5] and not out.blocked[7, 6]
    # without the fix both are blocked
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5), PlannerParams(regions=RegionParams(escape=False)))
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.blocked[7, 5] and out.blocked[7, 6] and out.no_way_out and out.trapped == (out.mode == "dp")


def test_stand_on_ts_is_no_obstacle():
    # keep course and speed (Rule 17): a stand-on TS gets neither a region nor a disk
    os_pose, v_os = (10.5, 20.5, 0.0), (U, 0.0)
    ts = TargetShip(18.5, 12.5, math.pi / 2, R_TS, 0.18)  # crossing from port
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 20.5))
    out = pl.update(0.0, os_pose, v_os, [ts], [ts_vel(ts)])
    assert out.rules == (E.STAND_ON,) and out.regions == ()
    assert not out.blocked[6, 4]  # the TS's cell
    assert not out.blocked.any()


@pytest.mark.parametrize("evade_distance, mode", [(0.0, "dp"), (L, "dp")])
def test_without_the_trap_fix_the_os_is_trapped(evade_distance, mode):
    # the thesis' behaviour: DP whenever no path exists, even with a TS bearing down
    os_pose, v, ts = ho_trap()
    params = PlannerParams(evade_distance=evade_distance, regions=RegionParams(escape=False))
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5), params)
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region and out.no_way_out
    assert out.mode == mode and out.trapped == (mode == "dp")
    assert out.path.shape == (0, 2) and out.waypoints.shape == (0, 2)
    i, j = int(os_pose[0] // 3), int(os_pose[1] // 3)
    assert out.blocked[i, j]
    if mode == "dp":
        assert out.heading == pytest.approx(os_pose[2])
    else:
        # the stopped OS is 1.3 m off the TS track (CPA 1.3 m < r + r_os + L): evade to the West
        assert out.heading == pytest.approx(-math.pi / 2)


# --------------------------------------------------------------------------------------------
# stand-on (Rule 17) and evade
# --------------------------------------------------------------------------------------------


def test_stand_on_keeps_its_plan_then_stops_then_resumes():
    T_c = 60.0  # both ships would reach (16.5, 19.5) at t = 60 s: a collision course
    uts = 0.18
    start = (4.5, 19.5, 0.0)
    x0, y0 = start[0] + U * T_c, start[1] - uts * T_c  # the TS comes from the West (port)

    def ships(t):
        ts = TargetShip(x0, y0 + uts * t, math.pi / 2, R_TS, uts)
        return [ts], [ts_vel(ts)]

    def geo(o):
        """CPA geometry at update o, with the velocity the OS had (at speed U on its course)."""
        _, x, y, psi = track[round(o.t / h)]
        ts = ships(o.t)[0][0]
        return geometry((x, y, psi), (U * math.cos(psi), U * math.sin(psi)), (ts.x, ts.y, ts.psi), ts_vel(ts))

    sh, sv = ships(0.0)
    assert classify(start, (U, 0.0), (sh[0].x, sh[0].y, sh[0].psi), sv[0]) is E.STAND_ON
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 19.5))
    act = pl.params.regions.stand_on_act_time
    limit = R_TS + pl.params.os_radius + pl.params.regions.clearance_head_on
    h = 0.05
    outs, track = drive(pl, start, ships=ships, T=400.0, h=h, every=10)
    assert outs[-1].mode == "done"
    first = next(k for k, o in enumerate(outs) if o.mode != "path")
    # stand-on and keeping course and speed (straight North along y = 19.5) until then
    for o in outs[:first]:
        g = geo(o)
        assert o.rules == (E.STAND_ON,)
        assert not (0.0 < g.tcpa < act and g.dcpa < limit), (o.t, g)
        assert abs(track[round(o.t / h), 2] - 19.5) < 0.1
    assert sum(o.replanned for o in outs[:first]) <= 3
    # then it acts: DP, Rule 17, the first time tcpa < 25 s with the CPA close
    o = outs[first]
    g = geo(o)
    assert o.mode == "dp" and "Rule 17" in o.reason and o.rules == (E.STAND_ON,)
    assert 0.0 < g.tcpa < act and g.dcpa < limit
    assert g.tcpa > act - 0.5 * 1.01  # not later than one update after the threshold
    # holds position (at rest) until the TS has passed and its range, opening, exceeds twice
    # its disk with the HO clearance; then resumes on a plan
    stop = [k for k, q in enumerate(outs) if q.mode == "dp"]
    assert stop == list(range(first, stop[-1] + 1))
    assert all("Rule 17" in outs[k].reason for k in stop)
    assert all(track[round(outs[k].t / h) + 1, 1] == track[round(outs[k].t / h), 1] for k in stop)
    resume = outs[stop[-1] + 1]
    assert resume.mode == "path" and resume.replanned
    clear = 2 * (R_TS + 2 * L)
    for o in (outs[stop[-1]], resume):
        ts = ships(o.t)[0][0]
        _, x, y, _ = track[round(o.t / h)]
        g = geometry((x, y, 0.0), (0.0, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts))
        assert ts.y > y  # the TS is past: East of the OS's course
        assert (g.range_rate > 0.0 and g.range > clear) is (o is resume)
    # no collision, a fair distance throughout
    d = [math.hypot(ships(t)[0][0].x - x, ships(t)[0][0].y - y) for t, x, y, _ in track[::10]]
    assert min(d) > 2 * L


def enclosed_goal():
    occ = np.zeros((14, 14), bool)
    occ[9:14, 9:14] = True
    occ[10:13, 10:13] = False  # the goal (34.5, 34.5) is unreachable: the OS holds position
    return occ


def check_evade_heading(out, os_pose, ts):
    # at right angles to the TS's course, away from its track
    assert abs(abs(math.remainder(out.heading - ts.psi, 2 * math.pi)) - math.pi / 2) < 1e-12
    f = np.array([math.cos(ts.psi), math.sin(ts.psi)])
    off = np.array(os_pose[:2]) - (ts.x, ts.y)
    lateral = off - (off @ f) * f
    step = np.array([math.cos(out.heading), math.sin(out.heading)])
    assert step @ lateral > 0.0


@pytest.mark.parametrize("y_ts, want", [(11.0, -math.pi / 2), (10.0, math.pi / 2)])
def test_evade_from_dp_when_a_ts_comes_straight_at_the_os(y_ts, want):
    os_pose = (10.5, 10.5, 0.0)
    pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5))  # (the thesis' variant never evades)
    far = TargetShip(40.0, y_ts, math.pi, R_TS, 0.2)
    out = pl.update(0.0, os_pose, (0.0, 0.0), [far], [ts_vel(far)])
    assert out.mode == "dp" and out.rules == (E.NONE,)
    # a TS coming South along y = y_ts, 3.5 m away (tcpa 17.5 s, CPA 0.5 m with the OS at rest)
    ts = TargetShip(14.0, y_ts, math.pi, R_TS, 0.2)
    g = geometry(os_pose, (0.0, 0.0), (ts.x, ts.y, ts.psi), ts_vel(ts))
    assert 0 < g.tcpa < 25.0 and g.dcpa < R_TS + L / 2 + L
    out = pl.update(0.5, os_pose, (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.HEAD_ON,)
    assert out.mode == "evade" and ("evading a TS" in out.reason or "leaving it" in out.reason)
    assert out.heading == pytest.approx(want)
    check_evade_heading(out, os_pose, ts)


def test_evade_from_dp_when_a_ts_comes_from_astern():
    # the TS overtakes the stopped OS from astern (stand-on, no region): Rule 17 and evade
    os_pose = (20.5, 10.5, 0.0)
    pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5))
    assert pl.update(0.0, os_pose, (0.0, 0.0), *NO_SHIPS).mode == "dp"
    ts = TargetShip(17.0, 10.2, 0.0, R_TS, 0.2)
    out = pl.update(0.5, os_pose, (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.STAND_ON,) and out.regions == () and not out.inside_region
    assert out.mode == "evade" and out.reason.endswith("evading a TS")
    assert out.heading == pytest.approx(math.pi / 2)  # the OS is East of the TS track: East
    check_evade_heading(out, os_pose, ts)


def test_inside_a_region_the_os_never_holds_position():
    # the goal unreachable, the OS inside a HO region: with the trap fix it evades out of the
    # TS's way instead of stopping in its path (the thesis' hazard)
    os_pose = (10.5, 10.5, 0.0)
    ts = TargetShip(17.5, 13.0, math.pi, R_TS, 0.4)
    pl = RecedingHorizonPlanner(enclosed_goal(), CELL, (34.5, 34.5))
    out = pl.update(0.0, os_pose, (U, 0.0), [ts], [ts_vel(ts)])
    assert out.rules == (E.HEAD_ON,) and out.inside_region
    assert out.mode == "evade" and "inside a region" in out.reason
    check_evade_heading(out, os_pose, ts)
    assert out.heading == pytest.approx(-math.pi / 2)


def test_trap_fix_heading_at_the_ts_evades_sideways():
    # a head-on trap with the OS heading at the TS: the corridor to free water is astern, which
    # fixed-length primitives starting on the OS's heading cannot use: no plan, but the OS
    # leaves the region at right angles to the TS's track, away from it
    os_pose = (10.5, 10.5, 0.0)
    ts = TargetShip(17.5, 13.0, math.pi, R_TS, 0.4)
    v = (U, 0.0)
    assert classify(os_pose, v, (ts.x, ts.y, ts.psi), ts_vel(ts)) is E.HEAD_ON
    pl = RecedingHorizonPlanner(EMPTY, CELL, (40.5, 40.5))
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region and not out.trapped
    assert out.mode in ("path", "evade")
    if out.mode == "evade":
        check_evade_heading(out, os_pose, ts)


def test_trapped_reported_when_the_escape_corridor_fails():
    os_pose, v, ts = ho_trap()
    occ = np.zeros((14, 14), bool)
    occ[6, 6] = occ[7, 5] = occ[7, 7] = True  # static cells round the OS's cell (7, 6); the TS core ahead
    pl = RecedingHorizonPlanner(occ, CELL, (40.5, 40.5))
    out = pl.update(0.0, os_pose, v, [ts], [ts_vel(ts)])
    assert out.inside_region
    assert "no way out" in out.reason  # the corridor search failed
    assert out.no_way_out  # reported ...
    assert out.mode == "evade" and not out.trapped  # ... and resolved: the OS does not hold position there


def test_evade_heading_avoids_static_obstacles():
    os_pose = (10.5, 10.5, 0.0)
    ts = TargetShip(17.5, 13.0, math.pi, R_TS, 0.4)
    occ = enclosed_goal()
    occ[3, 2] = True  # x in [9, 12], y in [6, 9]: just West of the OS
    pl = RecedingHorizonPlanner(occ, CELL, (34.5, 34.5))
    out = pl.update(0.0, os_pose, (U, 0.0), [ts], [ts_vel(ts)])
    assert out.mode == "evade"
    ray = [
        np.array(os_pose[:2]) + s * np.array([math.cos(out.heading), math.sin(out.heading)])
        for s in np.linspace(0.0, 3.0, 61)
    ]
    assert not hits_cells(ray, occ)


def test_dp_without_a_threat_holds_heading():
    occ = enclosed_goal()
    pl = RecedingHorizonPlanner(occ, CELL, (34.5, 34.5))
    # a TS passing 5 m off: no threat to a stopped OS
    ts = TargetShip(14.0, 15.5, math.pi, R_TS, 0.2)
    out = pl.update(0.0, (10.5, 10.5, 1.0), (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.mode == "dp" and out.heading == pytest.approx(1.0)
    # the held heading is the one at the start of DP, not the current one
    out = pl.update(0.5, (10.5, 10.5, 1.2), (0.0, 0.0), [ts], [ts_vel(ts)])
    assert out.mode == "dp" and out.heading == pytest.approx(1.0)


# --------------------------------------------------------------------------------------------
# fallback, direct line, keep_margin (with a stubbed search)
# --------------------------------------------------------------------------------------------


class FakeSearch:
    """Replaces cse1.planner.plan: returns given results per call (by primitive kind)."""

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
    out = pl.update(0.0, (33.0, 16.0, 0.0), (0.0, 0.0), *NO_SHIPS)  # 5.7 m < direct_range 6 m
    assert out.mode == "path" and out.reason == "no plan (direct line to the target)"
    np.testing.assert_array_equal(out.path, [goal])
    np.testing.assert_allclose(out.origin, (33.0, 16.0))
    assert out.expanded == 0 and out.replanned
    # a blocked line: the search runs
    occ = np.zeros((14, 14), bool)
    occ[11, 5:7] = True  # x in [33, 36], y in [15, 21]: across the line
    fake = FakeSearch(lambda kind, s: (True, [s[:2], (31.5, 25.5), (37.5, 19.5)]))
    monkeypatch.setattr(planner_mod, "plan", fake)
    out = RecedingHorizonPlanner(occ, CELL, goal).update(0.0, (31.5, 19.5, 0.0), (0.0, 0.0), *NO_SHIPS)
    assert len(fake.calls) == 1 and out.reason == "no plan"
    # direct_range = 0 disables it
    fake.calls.clear()
    out = RecedingHorizonPlanner(EMPTY, CELL, goal, PlannerParams(direct_range=0.0)).update(
        0.0, (33.0, 16.0, 0.0), (0.0, 0.0), *NO_SHIPS
    )
    assert len(fake.calls) == 1 and out.reason == "no plan"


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


def test_thesis_head_on_closed_loop_passes_port_to_port():
    h, every, U_os = 0.01, 50, 0.2
    start, goal = (1.5, 40.5, 0.0), (40.5, 1.5)
    world = World([thesis_target_ship("HO")], h=h)
    pl = RecedingHorizonPlanner(world.obstacles, world.cell, goal, PlannerParams(speed=U_os))
    boat = KinematicVessel(start, dt=h)
    los = LOSGuidance(LOSParams(acceptance=0.5))
    out = None
    best = (math.inf, None)
    rules = set()
    for k in range(int(400.0 / h)):
        t = k * h
        eta = boat.eta
        ships = world.target_ships()
        if k % every == 0:
            v = (boat.speed * math.cos(eta[2]), boat.speed * math.sin(eta[2]))
            out = pl.update(t, eta, v, ships, world.velocities())
            rules.update(out.rules)
            if out.mode == "done":
                break
            if out.mode == "path" and out.replanned:
                los.set_path(out.path, out.origin)
        if out.mode == "path":
            psi_d, u_d = los.update(eta[:2]).psi_d, U_os
        elif out.mode == "evade":
            psi_d, u_d = out.heading, U_os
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
    assert d_min > 2 * L
    assert beta < 0.0  # the TS on the OS's port side at the closest approach: port to port
