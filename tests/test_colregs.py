"""Tests of cse1.colregs: encounter classification on hand-made geometries (Rules 13-15, 17)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cse1.colregs import ColregsParams, Encounter, EncounterTracker, classify, geometry
from cse1.errors import NonFiniteError, ParameterError, ShapeError

E = Encounter
D = math.radians
EPS = 0.01  # [deg] distance from a border in the border tests


def scene(beta, d, psi_rel, u_os=0.2, u_ts=0.2, psi_os=0.0, p_os=(0.0, 0.0)):
    """OS at p_os heading psi_os [rad] at u_os; TS at relative bearing beta [deg], range d [m],
    relative heading psi_rel [deg], speed u_ts. Returns (os_pose, os_vel, ts_pose, ts_vel)."""
    los = psi_os + D(beta)
    pt = np.array(p_os) + d * np.array([math.cos(los), math.sin(los)])
    psi_ts = psi_os + D(psi_rel)
    os_pose = np.array([p_os[0], p_os[1], psi_os])
    ts_pose = np.array([pt[0], pt[1], psi_ts])
    v_os = u_os * np.array([math.cos(psi_os), math.sin(psi_os)])
    v_ts = u_ts * np.array([math.cos(psi_ts), math.sin(psi_ts)])
    return os_pose, v_os, ts_pose, v_ts


def mirror(s):
    """Mirror the scene East <-> West: y -> -y, psi -> -psi, y_dot -> -y_dot."""
    op, ov, tp, tv = (np.array(a, dtype=float) for a in s)
    for pose in (op, tp):
        pose[1], pose[2] = -pose[1], -pose[2]
    ov[1], tv[1] = -ov[1], -tv[1]
    return op, ov, tp, tv


def rotate(s, angle, centre=(0.0, 0.0), shift=(0.0, 0.0)):
    """Rotate the whole scene by angle [rad] about centre, then translate by shift."""
    c, si = math.cos(angle), math.sin(angle)
    R = np.array([[c, -si], [si, c]])
    op, ov, tp, tv = (np.array(a, dtype=float) for a in s)
    out = []
    for pose in (op, tp):
        p = R @ (pose[:2] - centre) + centre + shift
        out.append(np.array([p[0], p[1], pose[2] + angle]))
    return out[0], R @ ov, out[1], R @ tv


MIRRORED = {
    E.HEAD_ON: E.HEAD_ON,
    E.GIVE_WAY: E.STAND_ON,
    E.STAND_ON: E.GIVE_WAY,
    E.OVERTAKING_PORT: E.OVERTAKING_STARBOARD,
    E.OVERTAKING_STARBOARD: E.OVERTAKING_PORT,
    E.NONE: E.NONE,
}

# Hand-made geometries: (beta [deg], range [m], psi_rel [deg], u_os, u_ts) -> expected rule.
CASES = {
    "head-on, dead ahead, reciprocal": ((0.0, 10.0, 180.0, 0.2, 0.2), E.HEAD_ON),
    "head-on, fine starboard bow": ((5.0, 10.0, -175.0, 0.2, 0.2), E.HEAD_ON),
    "head-on, fine port bow": ((-10.0, 15.0, 170.0, 0.2, 0.1), E.HEAD_ON),
    "crossing from starboard": ((45.0, 10.0, -90.0, 0.2, 0.2), E.GIVE_WAY),
    "crossing from starboard, broad": ((100.0, 8.0, -150.0, 0.2, 0.3), E.GIVE_WAY),
    "near-reciprocal but TS broad on starboard": ((40.0, 10.0, 180.0, 0.2, 0.2), E.GIVE_WAY),
    "crossing from port": ((-45.0, 10.0, 90.0, 0.2, 0.2), E.STAND_ON),
    "crossing from port, broad": ((-100.0, 8.0, 150.0, 0.2, 0.3), E.STAND_ON),
    "OS overtakes, TS on starboard bow": ((10.0, 8.0, 0.0, 0.2, 0.08), E.OVERTAKING_PORT),
    "OS overtakes, TS on port bow": ((-10.0, 8.0, 0.0, 0.2, 0.08), E.OVERTAKING_STARBOARD),
    "OS overtakes, TS heading off to starboard": ((0.0, 8.0, 40.0, 0.3, 0.05), E.OVERTAKING_STARBOARD),
    "TS overtakes OS from starboard quarter": ((160.0, 8.0, 0.0, 0.1, 0.3), E.STAND_ON),
    "TS overtakes OS from port quarter": ((-150.0, 8.0, 10.0, 0.1, 0.3), E.STAND_ON),
    "out of detection radius": ((0.0, 25.0, 180.0, 0.2, 0.2), E.NONE),
    "receding ahead (TS faster)": ((0.0, 10.0, 0.0, 0.1, 0.3), E.NONE),
    "parallel, same speed (range constant)": ((90.0, 5.0, 0.0, 0.2, 0.2), E.NONE),
    "receding reciprocal (already passed)": ((170.0, 5.0, 180.0, 0.2, 0.2), E.NONE),
}


@pytest.mark.parametrize("name", list(CASES))
def test_every_rule_on_hand_made_geometries(name):
    (beta, d, psi_rel, uo, ut), expected = CASES[name]
    assert classify(*scene(beta, d, psi_rel, uo, ut)) is expected


def test_geometry_values():
    g = geometry([0, 0, 0], [0.2, 0], [10, 10, math.pi], [-0.2, 0])
    assert g.range == pytest.approx(math.sqrt(200))
    assert g.beta == pytest.approx(math.pi / 4)
    # OS seen from the TS (heading South): line of sight points South-West -> 45 deg to starboard.
    assert g.alpha == pytest.approx(math.pi / 4)
    assert g.psi_rel == pytest.approx(-math.pi)  # wrapped to [-pi, pi)
    assert g.range_rate == pytest.approx(-0.4 * 10 / math.sqrt(200))
    assert g.tcpa == pytest.approx(25.0)
    assert g.dcpa == pytest.approx(10.0)


def test_detection_radius_border_is_inside():
    s = scene(0.0, 20.0, 180.0)
    assert classify(*s) is E.HEAD_ON
    assert classify(*scene(0.0, 20.0 + 1e-9, 180.0)) is E.NONE


# --- borders between rules, both sides ------------------------------------------------------


@pytest.mark.parametrize(
    "beta, psi_rel, inside, outside",
    [
        (22.5, 180.0, E.HEAD_ON, E.GIVE_WAY),  # starboard bearing border of the HO sector
        (-22.5, 180.0, E.HEAD_ON, E.STAND_ON),  # port bearing border
    ],
)
def test_head_on_bearing_border(beta, psi_rel, inside, outside):
    s = math.copysign(1.0, beta)
    assert classify(*scene(beta - s * EPS, 10.0, psi_rel)) is inside
    assert classify(*scene(beta + s * EPS, 10.0, psi_rel)) is outside


@pytest.mark.parametrize(
    "beta, border, outside",
    [
        (5.0, 157.5, E.GIVE_WAY),  # TS heading 22.5 deg off reciprocal, TS on starboard bow
        (-5.0, -157.5, E.STAND_ON),  # mirrored
    ],
)
def test_head_on_relative_heading_border(beta, border, outside):
    s = math.copysign(1.0, border)
    assert classify(*scene(beta, 10.0, border + s * EPS)) is E.HEAD_ON
    assert classify(*scene(beta, 10.0, border - s * EPS)) is outside


@pytest.mark.parametrize(
    "psi_rel, sign, ot",
    [(67.5, 1, E.OVERTAKING_STARBOARD), (-67.5, -1, E.OVERTAKING_PORT)],
)
def test_overtaking_border_112_5_deg_abaft_the_ts_bow(psi_rel, sign, ot):
    # TS dead ahead of the OS: alpha = 180 deg - psi_rel, so psi_rel = +-67.5 deg puts the OS
    # exactly 22.5 deg abaft the TS's beam.
    inside = scene(0.0, 10.0, psi_rel - sign * EPS, 0.3, 0.05)
    outside = scene(0.0, 10.0, psi_rel + sign * EPS, 0.3, 0.05)
    assert abs(math.degrees(geometry(*inside).alpha)) > 112.5
    assert abs(math.degrees(geometry(*outside).alpha)) < 112.5
    assert classify(*inside) is ot
    assert classify(*outside) is E.GIVE_WAY  # beta = 0, not head-on: dead ahead gives way


@pytest.mark.parametrize("beta, crossing", [(112.5, E.GIVE_WAY), (-112.5, E.STAND_ON)])
def test_overtaken_border_112_5_deg_abaft_the_os_bow(beta, crossing):
    s = math.copysign(1.0, beta)
    assert classify(*scene(beta - s * EPS, 8.0, 0.0, 0.2, 0.5)) is crossing
    assert classify(*scene(beta + s * EPS, 8.0, 0.0, 0.2, 0.5)) is E.STAND_ON


def test_port_starboard_crossing_split():
    assert classify(*scene(+EPS, 10.0, -90.0)) is E.GIVE_WAY
    assert classify(*scene(-EPS, 10.0, -90.0)) is E.STAND_ON
    assert classify(*scene(+EPS, 10.0, 90.0)) is E.GIVE_WAY
    assert classify(*scene(-EPS, 10.0, 90.0)) is E.STAND_ON
    assert classify(*scene(0.0, 10.0, -90.0)) is E.GIVE_WAY  # dead ahead owned by GW


def test_ot_port_starboard_split_is_the_side_of_the_ts_stern():
    # OS slightly to port / starboard of the TS's track, catching up.
    assert classify(*scene(EPS, 8.0, 0.0, 0.2, 0.05)) is E.OVERTAKING_PORT
    assert classify(*scene(-EPS, 8.0, 0.0, 0.2, 0.05)) is E.OVERTAKING_STARBOARD


# --- symmetry and invariance ----------------------------------------------------------------


def mirrored(c, s):
    """Expected rule of the mirrored scene: GW <-> SO for crossings, OTp <-> OTs; being
    overtaken (TS more than 22.5 deg abaft the OS's beam) is SO on either side."""
    if c is E.STAND_ON and abs(geometry(*s).beta) > D(112.5):
        return E.STAND_ON
    return MIRRORED[c]


def _random_scenes(n, seed):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        s = scene(
            rng.uniform(-180, 180),
            rng.uniform(1, 19.5),
            rng.uniform(-180, 180),
            rng.uniform(0, 0.4),
            rng.uniform(0, 0.4),
            psi_os=rng.uniform(-math.pi, math.pi),
            p_os=tuple(rng.uniform(-50, 50, 2)),
        )
        g = geometry(*s)
        near = [abs(abs(a) - b) for a in (g.beta, g.alpha) for b in (0, D(22.5), D(112.5), math.pi)]
        near.append(abs(abs(g.psi_rel) - D(157.5)))
        if min(near) > 1e-6 and abs(g.range_rate) > 1e-9:
            out.append(s)
    return out


def test_mirror_east_west_swaps_gw_so_and_otp_ots():
    seen = set()
    for s in _random_scenes(600, 1):
        c = classify(*s)
        seen.add(c)
        assert classify(*mirror(s)) is mirrored(c, s)
    assert seen == set(E)  # the random set exercises every rule


@pytest.mark.parametrize("name", list(CASES))
def test_mirror_of_hand_made_cases(name):
    (beta, d, psi_rel, uo, ut), expected = CASES[name]
    if beta == 0.0 and expected is E.GIVE_WAY:
        pytest.skip("dead ahead is owned by GW on both sides")
    s = scene(beta, d, psi_rel, uo, ut)
    assert classify(*mirror(s)) is mirrored(expected, s)


def test_rotation_and_translation_invariance():
    rng = np.random.default_rng(2)
    for s in _random_scenes(300, 3):
        c = classify(*s)
        for _ in range(3):
            angle = rng.uniform(-10, 10)
            moved = rotate(s, angle, tuple(rng.uniform(-30, 30, 2)), tuple(rng.uniform(-30, 30, 2)))
            assert classify(*moved) is c


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("angle", [0.3, -2.0, math.pi, 5 * math.pi / 4])
def test_rotated_hand_made_cases(name, angle):
    (beta, d, psi_rel, uo, ut), expected = CASES[name]
    assert classify(*rotate(scene(beta, d, psi_rel, uo, ut), angle, (3.0, -1.0))) is expected


# --- tracker ----------------------------------------------------------------------------------


def _straight(os0, v_os, ts0, v_ts, t):
    op = np.array([os0[0] + v_os[0] * t, os0[1] + v_os[1] * t, os0[2]])
    tp = np.array([ts0[0] + v_ts[0] * t, ts0[1] + v_ts[1] * t, ts0[2]])
    return op, v_os, tp, v_ts


def test_tracker_holds_overtaking_while_bearing_changes_then_releases():
    # OS overtakes a slow TS 2 m to its starboard (less than clear_range): OTp.
    os0, v_os = np.array([0.0, 0.0, 0.0]), np.array([0.2, 0.0])
    ts0, v_ts = np.array([8.0, 2.0, 0.0]), np.array([0.05, 0.0])
    tr = EncounterTracker()
    states, raw, ranges, rates = [], [], [], []
    for k in range(2000):
        s = _straight(os0, v_os, ts0, v_ts, 0.5 * k)
        states.append(tr.update(*s))
        raw.append(classify(*s))
        g = geometry(*s)
        ranges.append(g.range)
        rates.append(g.range_rate)
    assert states[0] is E.OVERTAKING_PORT
    first_none = states.index(E.NONE)
    held = states[:first_none]
    assert set(held) == {E.OVERTAKING_PORT}
    # The pure classifier already left OTp while the tracker held it (bearing changed).
    assert any(r is not E.OVERTAKING_PORT for r in raw[:first_none])
    # Released exactly when past and clear: range opening and beyond clear_range.
    clear = ColregsParams().clear_range
    assert rates[first_none] > 0 and ranges[first_none] > clear
    assert not (rates[first_none - 1] > 0 and ranges[first_none - 1] > clear)
    assert set(states[first_none:]) == {E.NONE}  # receding: stays in the safe state


def test_tracker_no_direct_transition_between_rules():
    tr = EncounterTracker()
    assert tr.update(*scene(45.0, 10.0, -90.0)) is E.GIVE_WAY
    # Same TS now seen on the port bow, still closing: the pure rule is SO, the held rule stays.
    s = scene(-30.0, 8.0, 90.0)
    assert classify(*s) is E.STAND_ON
    assert tr.update(*s) is E.GIVE_WAY
    # Past and clear (receding, 5 m) -> safe state, then a new encounter can be entered.
    assert tr.update(*scene(-150.0, 5.0, 90.0)) is E.NONE
    assert tr.update(*scene(-30.0, 8.0, 90.0)) is E.STAND_ON


def test_tracker_released_when_out_of_detection_radius_even_if_closing():
    tr = EncounterTracker()
    assert tr.update(*scene(0.0, 10.0, 180.0)) is E.HEAD_ON
    assert tr.update(*scene(0.0, 20.5, 180.0)) is E.NONE
    tr.reset()
    assert tr.state is E.NONE and tr.last_geometry is None


def test_tracker_holds_while_range_opening_but_inside_clear_range():
    tr = EncounterTracker()
    assert tr.update(*scene(5.0, 10.0, 180.0)) is E.HEAD_ON
    assert tr.update(*scene(100.0, 1.5, 180.0)) is E.HEAD_ON  # opening but < 2.21 m
    assert tr.update(*scene(150.0, 3.0, 180.0)) is E.NONE


# --- the thesis scenarios (6.4.2, Table 6.4.1) ------------------------------------------------

OS_START = np.array([1.5, 40.5])
COURSE = math.atan2(1.5 - 40.5, 40.5 - 1.5)
THESIS_TS = {
    "HO": ((38.0, 9.0, 3 * math.pi / 4), 0.18, E.HEAD_ON),
    "GW": ((38.0, 33.0, -4 * math.pi / 5), 0.18, E.GIVE_WAY),
    "OTp": ((9.0, 36.0, -math.pi / 5), 0.08, E.OVERTAKING_PORT),
    "OTs": ((8.0, 36.0, -math.pi / 8), 0.08, E.OVERTAKING_STARBOARD),
    "SO": ((4.0, 18.0, 2 * math.pi / 7), 0.18, E.STAND_ON),
}
# Time [s] of first detection when both ships go straight at constant speed (dt = 0.1 s):
# HO 74.8, GW 60.1, OTp 0 (8.75 m), OTs 0 (7.91 m), SO 9.4.


@pytest.mark.parametrize("name", list(THESIS_TS))
def test_thesis_scenarios_classify_on_detection(name):
    ts0, u, expected = THESIS_TS[name]
    assert expected.value == name
    os0 = np.array([OS_START[0], OS_START[1], COURSE])
    v_os = 0.2 * np.array([math.cos(COURSE), math.sin(COURSE)])
    v_ts = u * np.array([math.cos(ts0[2]), math.sin(ts0[2])])
    tr = EncounterTracker()
    t = 0.0
    while True:  # advance both along straight lines until the TS is within r_d = 20 m
        s = _straight(os0, v_os, ts0, v_ts, t)
        state = tr.update(*s)
        if geometry(*s).range <= 20.0:
            break
        assert state is E.NONE
        t += 0.1
        assert t < 300
    assert classify(*s) is expected
    assert state is expected


# --- bad input ----------------------------------------------------------------------------------


GOOD = scene(0.0, 10.0, 180.0)


@pytest.mark.parametrize(
    "i, bad", [(0, [0.0, 0.0]), (1, [0.2, 0.0, 0.0]), (2, np.zeros((3, 1))), (3, [1.0]), (0, "abc")]
)
def test_bad_shapes(i, bad):
    args = list(GOOD)
    args[i] = bad
    with pytest.raises(ShapeError, match=["os_pose", "os_velocity", "ts_pose", "ts_velocity"][i]):
        classify(*args)
    with pytest.raises(ShapeError):
        EncounterTracker().update(*args)


@pytest.mark.parametrize("i", range(4))
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite(i, value):
    args = [np.array(a, dtype=float) for a in GOOD]
    args[i][0] = value
    with pytest.raises(NonFiniteError, match=["os_pose", "os_velocity", "ts_pose", "ts_velocity"][i]):
        classify(*args)


def test_coincident_positions_rejected():
    with pytest.raises(ParameterError, match="position"):
        classify([1, 2, 0], [0, 0], [1, 2, 1], [0, 0])


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"head_on_half_width": 0.0}, "head_on_half_width"),
        ({"head_on_half_width": 2.0}, "head_on_half_width"),
        ({"overtaking_bearing": 0.2}, "overtaking_bearing"),
        ({"overtaking_bearing": 4.0}, "overtaking_bearing"),
        ({"detection_radius": -1.0}, "detection_radius"),
        ({"clear_range": 25.0}, "clear_range"),
        ({"clear_range": "x"}, "clear_range"),
        ({"dcpa_max": 0.0}, "dcpa_max"),
    ],
)
def test_bad_params(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        ColregsParams(**kwargs)


def test_non_finite_params():
    with pytest.raises(NonFiniteError, match="detection_radius"):
        ColregsParams(detection_radius=math.nan)
    with pytest.raises(NonFiniteError, match="dcpa_max"):
        ColregsParams(dcpa_max=math.nan)


def test_params_frozen_defaults_and_type_check():
    p = ColregsParams()
    assert p.head_on_half_width == pytest.approx(D(22.5))
    assert p.overtaking_bearing == pytest.approx(D(112.5))
    assert p.detection_radius == 20.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.detection_radius = 10.0  # type: ignore[misc]
    with pytest.raises(ParameterError, match="params"):
        classify(*GOOD, params={"detection_radius": 20})
    with pytest.raises(ParameterError, match="params"):
        EncounterTracker(params=None)  # type: ignore[arg-type]


def test_dcpa_filter():
    s = scene(30.0, 15.0, 180.0)  # reciprocal, passing 7.5 m abeam
    assert classify(*s) is E.GIVE_WAY
    assert classify(*s, params=ColregsParams(dcpa_max=5.0)) is E.NONE
    assert classify(*scene(2.0, 15.0, 180.0), params=ColregsParams(dcpa_max=5.0)) is E.HEAD_ON
