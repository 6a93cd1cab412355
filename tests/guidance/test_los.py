"""Tests of cse1.guidance.los: the LOS law (5.4.1)-(5.4.3) and the waypoint guidance, also closed-loop
with the kinematic vessel of cse1.physics.kinematic."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cse1.errors import InputError, NonFiniteError, NonFiniteParameterError, ParameterError, ShapeError
from cse1.guidance.los import (
    MIN_SEGMENT_LENGTH,
    LOSCommand,
    LOSGuidance,
    LOSParams,
    along_cross_track,
    in_acceptance,
    los_heading,
    path_tangential_angle,
    turning_speed,
)
from cse1.physics.kinematic import KinematicParams, KinematicVessel

PI = math.pi


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


# -- parameters ----------------------------------------------------------------------------------
def test_params_defaults_and_gain():
    p = LOSParams()
    assert p.lookahead == 3.0 and p.acceptance == 0.5 and p.pass_switching is True
    assert p.k_p == pytest.approx(1 / 3.0)
    assert p.lookahead / 1.105 == pytest.approx(2.7, abs=0.05)  # ~2.7 hull lengths
    with pytest.raises(AttributeError):
        p.lookahead = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        ({"lookahead": 0.0}, ParameterError, "lookahead"),
        ({"lookahead": -3}, ParameterError, "-3"),
        ({"lookahead": float("nan")}, NonFiniteParameterError, "lookahead"),
        ({"acceptance": 0.0}, ParameterError, "acceptance"),
        ({"acceptance": float("inf")}, NonFiniteParameterError, "acceptance"),
        ({"acceptance": "0.5"}, ParameterError, "'0.5'"),
        ({"pass_switching": 1}, ParameterError, "pass_switching"),
        ({"pass_switching": "yes"}, ParameterError, "yes"),
    ],
)
def test_params_reject_bad_values(kwargs, exc, text):
    with pytest.raises(exc, match=text):
        LOSParams(**kwargs)


# -- the pure law --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "p_k, p_k1, psi",
    [
        ((0, 0), (10, 0), 0.0),  # North
        ((0, 0), (0, 10), PI / 2),  # East
        ((5, 5), (-5, 5), PI),  # South
        ((0, 0), (0, -10), -PI / 2),  # West
        ((1, 1), (4, 4), PI / 4),  # North-East
        ((0, 0), (-2, -2), -3 * PI / 4),  # South-West
        ((0, 0), (-1, math.sqrt(3)), 2 * PI / 3),  # East-South-East: 120 deg
    ],
)
def test_path_tangential_angle_by_hand(p_k, p_k1, psi):
    assert path_tangential_angle(p_k, p_k1) == pytest.approx(psi, abs=1e-15)


# Each case by hand: segment, boat position, the along-track s from p_k and the cross-track e
# (> 0 on the starboard side of the direction of travel).
HAND_CASES = [
    # North-going: East is starboard
    ((0, 0), (10, 0), (3, 2), 3.0, 2.0),
    ((0, 0), (10, 0), (3, -2), 3.0, -2.0),
    # East-going: South is starboard, so a point 2 m North is on the port side
    ((0, 0), (0, 10), (2, 3), 3.0, -2.0),
    # South-going from (5, 5): West is starboard
    ((5, 5), (-5, 5), (0, 4), 5.0, 1.0),
    # West-going: North is starboard
    ((0, 0), (0, -10), (1, -4), 4.0, 1.0),
    # North-West (3-4-5 triangle): t = (0.8, -0.6), starboard n = (0.6, 0.8); p = p_k - t - 2 n
    ((1, 1), (5, -2), (-1, 0), -1.0, -2.0),
    # South-West: t = (-0.6, -0.8), n = (0.8, -0.6); p = 2 t + n
    ((0, 0), (-3, -4), (-0.4, -2.2), 2.0, 1.0),
    # South-East: t = (-0.6, 0.8), n = (-0.8, -0.6); p = 5 t - n (at the end, 1 m to port)
    ((0, 0), (-6, 8), (-2.2, 4.6), 5.0, -1.0),
    # North-East from (2, 3): t = (0.6, 0.8), n = (-0.8, 0.6); p = p_k + 10 t + 0.5 n (past the end)
    ((2, 3), (5, 7), (7.6, 11.3), 10.0, 0.5),
]


@pytest.mark.parametrize("p_k, p_k1, p, s, e", HAND_CASES)
def test_along_and_cross_track_by_hand(p_k, p_k1, p, s, e):
    got_s, got_e = along_cross_track(p, p_k, p_k1)
    assert isinstance(got_s, float) and isinstance(got_e, float)
    assert got_s == pytest.approx(s, abs=1e-12)
    assert got_e == pytest.approx(e, abs=1e-12)
    # psi_r = atan(-e / Delta) (5.4.1c)
    psi_d = los_heading(p, p_k, p_k1, lookahead=2.0)
    psi_p = path_tangential_angle(p_k, p_k1)
    assert float(_wrap(psi_d - psi_p)) == pytest.approx(math.atan(-e / 2.0), abs=1e-12)


def test_boat_east_of_a_north_going_segment_is_steered_west():
    psi_d = los_heading((3.0, 2.0), (0.0, 0.0), (10.0, 0.0), lookahead=3.0)
    assert psi_d < 0  # towards West
    assert psi_d == pytest.approx(math.atan2(-2.0, 3.0))  # at the point Delta ahead on the path
    assert los_heading((3.0, -2.0), (0.0, 0.0), (10.0, 0.0), 3.0) > 0  # West of it: East
    # far away, the heading approaches straight at the path (perpendicular), never beyond
    assert los_heading((3.0, 1e6), (0.0, 0.0), (10.0, 0.0), 3.0) == pytest.approx(-PI / 2, abs=1e-5)


def test_desired_heading_is_continuous_to_the_path_angle_as_e_vanishes():
    p_k, p_k1 = (1.0, 2.0), (-3.0, 7.0)
    psi_p = path_tangential_angle(p_k, p_k1)
    n = np.array([-math.sin(psi_p), math.cos(psi_p)])
    for e in (1e-1, 1e-3, 1e-6, 1e-9, 0.0):
        p = np.array(p_k) + 2.0 * np.array([math.cos(psi_p), math.sin(psi_p)]) + e * n
        d = float(_wrap(los_heading(p, p_k, p_k1, 3.0) - psi_p))
        assert abs(d) <= e / 3.0 * (1 + 1e-6) + 1e-15
    assert los_heading(p_k, p_k, p_k1, 3.0) == pytest.approx(psi_p, abs=1e-15)


def test_relative_angle_is_within_plus_minus_half_pi_and_steers_back():
    rng = np.random.default_rng(0)
    p = rng.uniform(-1e3, 1e3, (20_000, 2))
    p_k = rng.uniform(-50, 50, (20_000, 2))
    p_k1 = p_k + rng.uniform(-20, 20, (20_000, 2))
    delta = rng.uniform(0.1, 10)
    psi_d = los_heading(p, p_k, p_k1, delta)
    psi_p = path_tangential_angle(p_k, p_k1)
    _, e = along_cross_track(p, p_k, p_k1)
    psi_r = _wrap(psi_d - psi_p)
    assert np.all(np.abs(psi_r) < PI / 2)
    assert np.all(np.sign(psi_r) == -np.sign(e))
    assert np.all((psi_d >= -PI) & (psi_d < PI))
    # steering back: the velocity along psi_d reduces |e| (de/dt = U sin(psi_d - psi_p))
    assert np.all(np.sin(psi_r) * e < 0)


def test_heading_is_wrapped_for_a_south_going_segment():
    p_k, p_k1 = (10.0, 0.0), (0.0, 0.0)  # psi_p = pi
    west = los_heading((5.0, -1.0), p_k, p_k1, 3.0)  # starboard side: e = +1, turn to port (East)
    east = los_heading((5.0, 1.0), p_k, p_k1, 3.0)  # port side: e = -1, turn to starboard (West)
    assert along_cross_track((5.0, -1.0), p_k, p_k1) == pytest.approx((5.0, 1.0))
    assert west == pytest.approx(PI - math.atan(1 / 3))
    assert east == pytest.approx(-PI + math.atan(1 / 3))
    assert -PI <= los_heading((5.0, 0.0), p_k, p_k1, 3.0) < PI


def test_vectorised_forms_equal_the_scalar_ones():
    rng = np.random.default_rng(1)
    p = rng.uniform(-20, 20, (50, 2))
    p_k, p_k1 = (1.0, -2.0), (4.0, 6.0)
    s, e = along_cross_track(p, p_k, p_k1)
    psi = los_heading(p, p_k, p_k1, 2.5)
    inside = in_acceptance(p, p_k1, 8.0)
    assert s.shape == e.shape == psi.shape == inside.shape == (50,)
    for i in range(50):
        assert (s[i], e[i]) == pytest.approx(along_cross_track(p[i], p_k, p_k1), abs=1e-12)
        assert psi[i] == pytest.approx(los_heading(p[i], p_k, p_k1, 2.5), abs=1e-12)
        assert inside[i] == in_acceptance(p[i], p_k1, 8.0)
    # segments as arrays too
    q_k = rng.uniform(-5, 5, (50, 2))
    q_k1 = q_k + rng.uniform(1, 5, (50, 2))
    ang = path_tangential_angle(q_k, q_k1)
    assert ang.shape == (50,)
    assert ang[7] == pytest.approx(path_tangential_angle(q_k[7], q_k1[7]))


def test_zero_length_segment_raises_a_clear_error():
    for fn, args in (
        (path_tangential_angle, ((1.0, 2.0), (1.0, 2.0))),
        (along_cross_track, ((0.0, 0.0), (1.0, 2.0), (1.0, 2.0))),
        (los_heading, ((0.0, 0.0), (1.0, 2.0), (1.0, 2.0 + MIN_SEGMENT_LENGTH / 2))),
    ):
        with pytest.raises(InputError, match="zero-length segment"):
            fn(*args)
    # one bad segment in an array is found
    with pytest.raises(InputError, match=r"\[3.0, 3.0\]"):
        path_tangential_angle([(0, 0), (3, 3)], [(1, 1), (3, 3)])
    # just above the threshold is a valid segment
    assert path_tangential_angle((0.0, 0.0), (0.0, 2 * MIN_SEGMENT_LENGTH)) == pytest.approx(PI / 2)


def test_circle_of_acceptance():
    assert in_acceptance((0.5, 0.0), (0.0, 0.0), 0.5)  # boundary counts (5.4.3 with <=)
    assert in_acceptance((0.0, -0.5), (0.0, 0.0), 0.5)
    assert not in_acceptance((0.0, -0.5000001), (0.0, 0.0), 0.5)
    assert not in_acceptance((0.36, 0.36), (0.0, 0.0), 0.5)  # 0.509 m away
    assert in_acceptance((2.0, 3.0), (2.0, 3.0), 0.0)
    assert in_acceptance((0.3, 0.3), (0.0, 0.0)) is True  # default r = 0.5 m (Table 6.4.1)


@pytest.mark.parametrize(
    "call, exc",
    [
        (lambda: along_cross_track((1.0, 2.0, 3.0), (0, 0), (1, 0)), ShapeError),
        (lambda: along_cross_track((1.0, float("nan")), (0, 0), (1, 0)), NonFiniteError),
        (lambda: along_cross_track("ab", (0, 0), (1, 0)), ShapeError),
        (lambda: along_cross_track(np.zeros((3, 2)), np.zeros((2, 2)), np.ones((2, 2))), ShapeError),
        (lambda: path_tangential_angle((0, 0), (1, np.inf)), NonFiniteError),
        (lambda: path_tangential_angle([[[0, 0]]], (1, 1)), ShapeError),
        (lambda: los_heading((0, 0), (0, 0), (1, 0), 0.0), ParameterError),
        (lambda: los_heading((0, 0), (0, 0), (1, 0), float("nan")), NonFiniteParameterError),
        (lambda: in_acceptance((0, 0), (1, 1), -0.1), ParameterError),
        (lambda: in_acceptance((0, 0), (1, None), 0.5), NonFiniteError),
        (lambda: in_acceptance(np.zeros((3, 2)), np.zeros((2, 2)), 0.5), ShapeError),
        (lambda: turning_speed(-0.2, 0.0), ParameterError),
        (lambda: turning_speed(0.2, float("nan")), NonFiniteParameterError),
        (lambda: turning_speed(0.2, 0.0, 1.5), ParameterError),
    ],
)
def test_pure_functions_reject_bad_input(call, exc):
    with pytest.raises(exc):
        call()


def test_turning_speed():
    assert turning_speed(0.2, 0.0) == 0.2
    assert turning_speed(0.2, PI / 3) == pytest.approx(0.1)
    assert turning_speed(0.2, PI) == pytest.approx(0.05)  # the floor, 25 %
    assert turning_speed(0.2, -PI / 3, floor=0.0) == pytest.approx(0.1)


# -- the guidance class --------------------------------------------------------------------------
def test_update_before_set_path_and_bad_inputs():
    g = LOSGuidance()
    with pytest.raises(InputError, match="set_path"):
        g.update((0.0, 0.0))
    assert not g.finished and g.active_waypoint is None and g.remaining.shape == (0, 2)
    with pytest.raises(ParameterError, match="LOSParams"):
        LOSGuidance(params={"lookahead": 3.0})  # type: ignore[arg-type]
    for wps, origin, exc in (
        (np.zeros((3, 3)), (0, 0), ShapeError),
        (np.zeros((0, 2)), (0, 0), ShapeError),
        ([(1, 2), (3, float("nan"))], (0, 0), NonFiniteError),
        ([(1, 2)], (0, 0, 0, 0), ShapeError),
        ([(1, 2)], (0, float("inf")), NonFiniteError),
        ([(1, 2)], "00", ShapeError),
        ([(1, 2)], 0.0, ShapeError),
    ):
        with pytest.raises(exc):
            g.set_path(wps, origin)
    g.set_path([(10.0, 0.0)], (0.0, 0.0))
    for pos, exc in (
        ((1.0,), ShapeError),
        ((1.0, 2.0, 3.0, 4.0), ShapeError),
        ((np.nan, 0.0), NonFiniteError),
        (("1", 0.0), ShapeError),
        (None, ShapeError),
        ((True, 0.0), ShapeError),
    ):
        with pytest.raises(exc):
            g.update(pos)
    assert g.k == 0


def test_first_segment_starts_at_the_origin_and_eta_is_accepted():
    g = LOSGuidance(LOSParams(lookahead=2.0))
    g.set_path([(10.0, 5.0), (20.0, 5.0)], origin=(0.0, 5.0))
    cmd = g.update(np.array([3.0, 6.0, 1.2]))  # a pose; psi ignored
    assert isinstance(cmd, LOSCommand)
    assert (cmd.s, cmd.e, cmd.k, cmd.finished, cmd.switched) == (
        pytest.approx(3.0),
        pytest.approx(1.0),
        0,
        False,
        False,
    )
    assert cmd.psi_d == pytest.approx(math.atan(-1.0 / 2.0))
    assert np.array_equal(g.active_waypoint, [10.0, 5.0]) and np.array_equal(g.segment_start, [0.0, 5.0])
    assert np.array_equal(g.remaining, [[10.0, 5.0], [20.0, 5.0]])
    with pytest.raises(AttributeError):
        cmd.k = 2  # type: ignore[misc]


def test_waypoints_are_copied():
    wps = np.array([[10.0, 0.0], [10.0, 10.0]])
    g = LOSGuidance()
    g.set_path(wps, (0.0, 0.0))
    wps[0] = (-50.0, -50.0)
    assert np.array_equal(g.waypoints[0], [10.0, 0.0])
    with pytest.raises(ValueError):
        g.waypoints[0, 0] = 1.0


def test_several_waypoints_in_one_update_through_circles():
    g = LOSGuidance(LOSParams(pass_switching=False))
    g.set_path([(1.0, 0.0), (1.2, 0.0), (1.4, 0.0), (5.0, 0.0)], (0.0, 0.0))
    cmd = g.update((1.3, 0.1))  # inside the circles of the first three
    assert cmd.k == 3 and cmd.switched and not cmd.finished
    assert cmd.s == pytest.approx(-0.1) and cmd.e == pytest.approx(0.1)
    assert np.array_equal(g.segment_start, [1.4, 0.0])
    assert not g.update((1.35, 0.1)).switched  # nothing more to switch


def test_several_waypoints_in_one_update_by_the_pass_rule():
    wps = [(5.0, 0.0), (10.0, 0.0), (10.0, 10.0)]
    g = LOSGuidance()
    g.set_path(wps, (0.0, 0.0))
    cmd = g.update((11.0, 3.0))  # past (5, 0) and (10, 0) along their segments, far from both
    assert cmd.k == 2 and cmd.switched
    assert cmd.s == pytest.approx(3.0) and cmd.e == pytest.approx(-1.0)  # 1 m North of an East-going leg
    assert cmd.psi_d == pytest.approx(PI / 2 + math.atan(1.0 / 3.0))
    # the thesis rule alone does not switch there
    h = LOSGuidance(LOSParams(pass_switching=False))
    h.set_path(wps, (0.0, 0.0))
    assert h.update((11.0, 3.0)).k == 0


def test_zero_length_segments_are_reached_with_their_start():
    for rule in (True, False):
        g = LOSGuidance(LOSParams(pass_switching=rule))
        g.set_path([(0.0, 0.0), (5.0, 0.0), (5.0, 0.0), (5.0, 5.0)], (0.0, 0.0))
        cmd = g.update((0.0, 0.0))
        assert cmd.k == 1 and np.array_equal(g.active_waypoint, [5.0, 0.0])
        cmd = g.update((4.7, 0.0))  # 0.3 m South of the East-going last leg: starboard, e > 0
        assert cmd.k == 3 and cmd.e == pytest.approx(0.3) and cmd.s == pytest.approx(0.0)
        assert cmd.psi_d == pytest.approx(PI / 2 - math.atan(0.3 / 3.0))
    # a path with no direction needs the heading to hold
    g = LOSGuidance()
    with pytest.raises(InputError, match="no direction"):
        g.set_path([(1.0, 1.0), (1.0, 1.0)], (1.0, 1.0))
    g.set_path([(1.0, 1.0)], (1.0, 1.0, 7.0))
    cmd = g.update((3.0, 3.0))
    assert cmd.finished and cmd.k == 1 and cmd.psi_d == pytest.approx(float(_wrap(7.0)))


def _fly(g: LOSGuidance, v: KinematicVessel, T: float, speed: float = 0.2, stop=True):
    log = []
    for _ in range(round(T / v.dt)):
        x, y, psi = v.pose
        cmd = g.update((x, y))
        log.append((v.time, x, y, psi, cmd))
        if cmd.finished and stop:
            break
        v.step(cmd.psi_d, speed)
    return log


def test_kinematic_vessel_reaches_every_waypoint_through_its_circle():
    wps = np.array([(10.0, 0.0), (10.0, 10.0), (0.0, 10.0)])
    g = LOSGuidance(LOSParams(pass_switching=False))  # the thesis' rule suffices here
    g.set_path(wps, (0.0, 0.0))
    v = KinematicVessel((0.0, 0.0, 0.0), u0=0.2)
    log = _fly(g, v, 600.0)
    cmd = log[-1][4]
    assert cmd.finished and cmd.k == 3 and g.active_waypoint is None and g.remaining.shape == (0, 2)
    switches = [(x, y, c.k) for _, x, y, _, c in log if c.switched]
    assert [k for *_, k in switches] == [1, 2, 3]
    for x, y, k in switches:
        d = math.hypot(x - wps[k - 1][0], y - wps[k - 1][1])
        assert 0.49 < d <= 0.5  # reached at the circle (5.4.3), one step of 2 mm inside it
    # finished: the last segment's angle (West), whatever the position
    for pos in ((0.0, 10.0), (30.0, -7.0)):
        c = g.update(pos)
        assert c.finished and not c.switched and c.k == 3
        assert float(_wrap(c.psi_d - PI)) == pytest.approx(0.0, abs=1e-15)
    assert g.update((5.0, 11.0)).e == pytest.approx(-1.0)  # still relative to the last segment


def test_pass_rule_when_the_circle_is_missed():
    # a sharp turn back: the boat, turning on R = 2.37 m, cannot meet the 0.5 m circle of (9, 1)
    wps = np.array([(10.0, 0.0), (9.0, 1.0), (9.0, 12.0)])
    runs = {}
    for rule in (True, False):
        g = LOSGuidance(LOSParams(pass_switching=rule))
        g.set_path(wps, (0.0, 0.0))
        v = KinematicVessel((0.0, 0.0, 0.0), u0=0.2)
        runs[rule] = (_fly(g, v, 400.0), g)
    log, g = runs[True]
    assert g.finished and log[-1][4].k == 3
    on_leg = np.array([(x, y) for _, x, y, _, c in log if c.k == 1])
    assert np.min(np.hypot(on_leg[:, 0] - 9.0, on_leg[:, 1] - 1.0)) > 0.5  # the circle was missed
    i = next(i for i, (*_, c) in enumerate(log) if c.k == 2)
    x, y, c = log[i][1], log[i][2], log[i][4]
    assert c.switched
    s_prev, _ = along_cross_track((x, y), wps[0], wps[1])
    assert s_prev >= math.hypot(1.0, 1.0)  # switched because it was past the waypoint
    # the thesis' rule alone: the boat sails on along the extended segment and never finishes
    log, g = runs[False]
    assert not g.finished and g.k == 1
    x, y = log[-1][1], log[-1][2]
    s, e = along_cross_track((x, y), wps[0], wps[1])
    assert s > 50.0 and abs(e) < 1e-3


def test_set_path_replaces_the_path_mid_run():
    g = LOSGuidance()
    g.set_path([(20.0, 0.0), (20.0, 20.0)], (0.0, 0.0))
    v = KinematicVessel((0.0, 0.0, 0.0), u0=0.2)
    _fly(g, v, 20.0)
    assert g.k == 0 and v.pose[0] > 3.5
    here = v.pose[:2]
    new = [(here[0], here[1] - 8.0), (here[0] - 8.0, here[1] - 8.0)]
    g.set_path(new, here)  # replanned: West, then South
    cmd = g.update(here)
    assert cmd.k == 0 and not cmd.finished and not cmd.switched
    assert cmd.e == pytest.approx(0.0, abs=1e-12) and cmd.s == pytest.approx(0.0, abs=1e-12)
    assert cmd.psi_d == pytest.approx(-PI / 2)
    log = _fly(g, v, 400.0)
    assert log[-1][4].finished
    end = np.array(log[-1][1:3])
    assert np.hypot(*(end - new[1])) <= 0.5
    assert np.max([x for _, x, *_ in log]) < 20.0 - 0.5  # the old waypoint was never approached
    # a new path after finishing starts over
    g.set_path([(end[0] + 10.0, end[1])], end)
    assert not g.finished and g.update(end).k == 0


def test_kinematic_vessel_converges_to_the_line_from_far_away():
    g = LOSGuidance()
    g.set_path([(2000.0, 0.0)], (0.0, 0.0))
    v = KinematicVessel((0.0, 10.0, PI / 2), u0=0.2)  # 10 m East of the line, heading away East
    log = _fly(g, v, 500.0)
    e = np.array([c.e for *_, c in log])
    t = np.array([t for t, *_ in log])
    assert e[0] == pytest.approx(10.0)
    assert np.max(e) < 10.0 + 2 * 2.368  # turns back within about a turning circle
    assert np.all(e > -1e-9)  # no overshoot to the other side
    late = t > 150
    assert np.all(np.diff(e[late]) <= 0)  # monotone decay
    assert abs(e[-1]) < 1e-4


@pytest.mark.parametrize("k_psi", [100.0, 1.0])
def test_cross_track_decays_at_the_rate_of_the_linearised_loop(k_psi):
    """Small e: with psi_d tracked perfectly, de/dt = U sin(psi_r) ~ -U e / Delta; with the
    first-order heading loop psi_dot = k (psi_d - psi), (e, psi - psi_p) obey
    e'' + k e' + (k U / Delta) e = 0, whose slow root is the decay rate."""
    U, delta = 0.2, 3.0
    g = LOSGuidance(LOSParams(lookahead=delta))
    g.set_path([(2000.0, 0.0)], (0.0, 0.0))
    e0 = 0.05
    v = KinematicVessel(
        (0.0, e0, math.atan(-e0 / delta)), dt=0.01, params=KinematicParams(heading_gain=k_psi), u0=U
    )
    log = _fly(g, v, 80.0)
    t = np.array([t for t, *_ in log])
    e = np.array([c.e for *_, c in log])
    win = (t > 20) & (t < 80)
    rate = -np.polyfit(t[win], np.log(e[win]), 1)[0]
    if k_psi == 100.0:  # heading follows within a step: the first-order law
        expected = U / delta
    else:
        expected = (k_psi - math.sqrt(k_psi**2 - 4 * k_psi * U / delta)) / 2
    assert rate == pytest.approx(expected, rel=0.01)
    assert abs(U / delta - expected) > 0.05 * expected or k_psi == 100.0  # the two cases differ
