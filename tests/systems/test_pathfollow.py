"""Path following on the MuJoCo physics: Bézier path -> backstepping -> allocation -> thrusters.

The thesis (Table 6.5.2) reached 0.065 m mean and 0.21 m max deviation (6.5.2) with commands
that saturated in sway (Fig. 6.5.2). Asserted here on two different WP lists (straight-line and
kinematic hybrid A* on the evaluation map): the path is finished, the deviation is below the
thesis' figures, and the commanded tau is within the thrusters' reach at every step (the
allocation reproduces it exactly). Deviations are measured against the path by closest points,
independently of the controller's own path parameter.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from cse1.errors import ParameterError
from cse1.guidance.bezier import BezierPath
from cse1.guidance.hybrid_astar import plan
from cse1.systems.pathfollow import PathFollowParams, follow_path, speed_scale
from cse1.systems.scenarios import evaluation_map


@functools.lru_cache(maxsize=None)
def _run(primitives: str):
    occ, cell, start, goal = evaluation_map()
    res = plan(occ, cell, start, goal, primitives=primitives)
    assert res.found
    # the kinematic plan has 28 closely spaced WPs (and a slow, curvy path): its first 12 suffice
    wps = res.waypoints if primitives == "straight" else res.waypoints[:12]
    return follow_path(wps, start[2], occupancy=occ, cell=cell), res, wps


@pytest.mark.parametrize("primitives", ["straight", "kinematic"])
def test_beats_the_thesis_deviation_within_the_thruster_limits(primitives):
    log, res, wps = _run(primitives)
    assert log.finished
    k = log.kpis()
    assert k["mean_deviation"] < 0.065 and k["max_deviation"] < 0.21, log.summary()
    assert np.all(log.feasible), log.summary()
    np.testing.assert_allclose(log.tau_achieved, log.tau, atol=1e-9)
    # the thrusters' limits hold for every command actually sent
    u = log.u
    assert np.all(np.hypot(u[:, 0], u[:, 1]) <= 1.03 + 1e-9) and np.all(np.hypot(u[:, 2], u[:, 3]) <= 1.03 + 1e-9)
    assert np.all(np.abs(u[:, 4]) <= 2.629 + 1e-9)
    # the boat ends at the target
    assert math.dist(log.eta[-1, :2], wps[-1]) < 0.1


def test_deviation_is_measured_independently():
    log, _, _ = _run("straight")
    # brute force: distance of every 50th track point to a dense sampling of the path
    pts = log.path.sample(20001).eta[:, :2]
    track = log.eta[::50, :2]
    d = np.min(np.hypot(track[:, None, 0] - pts[None, :, 0], track[:, None, 1] - pts[None, :, 1]), axis=1)
    assert log.kpis()["max_deviation"] >= d.max() - 5e-3
    assert d.max() < 0.21


def test_kpis_of_table_6_5_2_are_reported():
    log, res, _ = _run("straight")
    k = log.kpis()
    assert k["path_length"] == pytest.approx(log.path.length())
    assert res.polyline_length * 0.95 < k["path_length"] < res.polyline_length * 1.1
    assert 0 < k["max_curvature"] <= 3.0  # kappa_max of Table 6.5.1
    # reported, not bounded here (a busy machine is slow): benchmarks/pathfollow.py measures them
    assert k["generator_time_per_call"] > 0 and k["control_time_per_step"] > 0
    assert "deviation mean" in log.summary()


def test_speed_scale_is_one_on_straight_legs_and_smooth():
    wps = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [30.0, 5.0]])
    path = BezierPath.from_waypoints(wps, 0.0)
    P = PathFollowParams()
    g, dg = speed_scale(path, P)
    s = np.linspace(0.0, path.s_max, 2001)
    gs = g(s)
    assert np.all((gs > 0) & (gs <= 1.0 + 1e-12))
    assert gs[len(s) // 10] == pytest.approx(1.0)  # early on the straight first leg
    assert gs[-1] <= P.arrival + 1e-9  # arrival (and the curvature cap at the last turn)
    h = 1e-6
    mid = s[100:-100:50]
    np.testing.assert_allclose(dg(mid), (g(mid + h) - g(mid - h)) / (2 * h), rtol=1e-4, atol=1e-6)


def test_ramp_is_smooth_and_reaches_the_speed():
    P = PathFollowParams(speed=0.2, ramp_time=10.0)
    assert P.u_ref(0.0) == 0.0 and P.u_ref(10.0) == 0.2 and P.u_ref(50.0) == 0.2
    t = np.linspace(0.1, 9.9, 50)
    h = 1e-6
    np.testing.assert_allclose([P.u_ref_dot(x) for x in t],
                               [(P.u_ref(x + h) - P.u_ref(x - h)) / (2 * h) for x in t], rtol=1e-5)


def test_bad_inputs():
    with pytest.raises(ParameterError, match="waypoints"):
        follow_path(np.array([[0.0, 0.0]]))
    with pytest.raises(ParameterError, match="arrival"):
        PathFollowParams(arrival=2.0)
    with pytest.raises(ParameterError, match="speed"):
        PathFollowParams(speed=-0.1)
    with pytest.raises(ParameterError, match="params"):
        follow_path(np.array([[0.0, 0.0], [5.0, 0.0]]), params="fast")
