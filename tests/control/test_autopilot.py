"""The simple heading/speed autopilot and waypoint following on the MuJoCo physics."""

from __future__ import annotations

import numpy as np
import pytest

import cse1
from cse1.control.autopilot import AutopilotGains, HeadingSpeedAutopilot, follow_waypoints, wrap_angle
from cse1.errors import ParameterError, ShapeError


def test_holds_a_straight_course_despite_the_directional_instability():
    sim = cse1.Simulator()
    sim.reset(eta=(0, 0, 0.3), nu=(0.2, 0.02, 0.03))  # disturbed start
    ap = HeadingSpeedAutopilot(sim)
    res = sim.run(u_fn=lambda t, e, n: ap(e, n, 0.3, 0.2, sim.dt), T=60.0)
    assert abs(wrap_angle(res.eta[-1, 2] - 0.3)) < 5e-3
    assert res.nu[-1, 0] == pytest.approx(0.2, abs=2e-3)
    # without the autopilot the same start diverges from the course
    sim.reset(eta=(0, 0, 0.3), nu=(0.2, 0.02, 0.03))
    X = cse1.physics.vessel.damping_matrix((0.2, 0, 0), sim.params)[0, 0] * 0.2
    free = sim.run(tau_fn=lambda t, e, n: (X, 0, 0), T=60.0)
    assert abs(wrap_angle(free.eta[-1, 2] - 0.3)) > 0.3


@pytest.mark.parametrize("step", [np.pi / 4, -np.pi / 2])
def test_heading_steps_settle(step):
    sim = cse1.Simulator()
    sim.reset(nu=(0.2, 0, 0))
    ap = HeadingSpeedAutopilot(sim)
    res = sim.run(u_fn=lambda t, e, n: ap(e, n, step, 0.2, sim.dt), T=80.0)
    err = np.abs(wrap_angle(res.eta[:, 2] - step))
    assert err[-1] < 0.02 and err[-2000:].max() < 0.05
    lim = sim.limits  # commands always within the thrust limits
    assert np.all(np.hypot(res.u[:, 0], res.u[:, 1]) <= lim.vsp_max + 1e-12)
    assert np.all(np.abs(res.u[:, 4]) <= lim.bt_max + 1e-12)


@pytest.mark.parametrize("psi0", [0.0, 2.5])
def test_follows_waypoints_closely_and_without_orbits(psi0):
    sim = cse1.Simulator()
    sim.reset(eta=(1.5, 40.5, psi0), nu=(0.1, 0, 0))
    wps = np.array([[1.5, 40.5], [10.0, 35.0], [16.0, 24.0], [24.0, 26.0]])
    run = follow_waypoints(sim, wps, speed=0.2, acceptance=0.5, T_max=400.0)
    assert run.finished and len(run.reached) == len(wps)
    assert np.all(np.diff(run.reached) >= 0)
    track = run.result.eta[:, :2]
    for wp in wps[1:]:  # the track passes close to every waypoint
        assert np.hypot(*(track - wp).T).min() < 1.5  # lookahead steering cuts corners a little
    # no orbiting: the heading turns about as much as the path does (plus the initial turn)
    legs = np.diff(wps[1:], axis=0)
    path_turn = np.abs(wrap_angle(np.diff(np.arctan2(legs[:, 1], legs[:, 0])))).sum()
    first = np.arctan2(*(wps[1] - wps[0])[::-1])
    needed = path_turn + abs(wrap_angle(first - psi0))
    turned = np.abs(np.diff(run.result.eta[:, 2])).sum()
    assert turned < 3.0 * needed + 2.0  # the orbiting follower of before turned 29 rad here


def test_a_missed_circle_does_not_make_the_boat_orbit():
    """Sharp zig-zag waypoints: passing a waypoint counts as reaching it."""
    sim = cse1.Simulator()
    sim.reset(eta=(0, 0, 0), nu=(0.1, 0, 0))
    run = follow_waypoints(sim, [[10, 0], [15, 3], [20, 3]], speed=0.2, acceptance=0.5, T_max=300.0)
    assert run.finished and run.result.t[-1] < 150.0
    assert np.abs(np.diff(run.result.eta[:, 2])).sum() < 6.0  # the thesis-size loops took > 30 rad


def test_bad_autopilot_input():
    with pytest.raises(ParameterError, match="kp_psi"):
        AutopilotGains(kp_psi=-1.0)
    sim = cse1.Simulator()
    with pytest.raises(ParameterError, match="speed"):
        follow_waypoints(sim, [[1, 1]], speed=0.0)
    with pytest.raises(ShapeError):
        follow_waypoints(sim, [[1, 1, 1]])
