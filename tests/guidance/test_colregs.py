"""Tests of cse1.guidance.colregs: encounter classification on hand-made geometries (Rules 13-15, 17)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.guidance.colregs import ColregsParams, Encounter, EncounterTracker, beam_offsets, classify, geometry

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


# The thesis' classification: every closing TS in R_d gets a rule, 22.5 deg head-on sectors.
THESIS = ColregsParams(dcpa_max=math.inf, tcpa_max=math.inf, head_on_doubt=0.0)
# The default: the risk filter (CPA < 10 L within 180 s) and the head-on sector widened by
# 2.5 deg (Rule 14(c): in doubt, assume head-on).
DEFAULT = ColregsParams()
SECTORS = [pytest.param(THESIS, 22.5, id="thesis-22.5"), pytest.param(DEFAULT, 25.0, id="default-25")]


def test_params_new_defaults_as_documented():
    p = ColregsParams()
    assert p.dcpa_max == pytest.approx(10 * 1.105) and p.tcpa_max == 180.0
    assert p.head_on_doubt == pytest.approx(D(2.5))
    assert p.clear_range == pytest.approx(4 * 1.105) and p.rearm_distance == pytest.approx(2 * 1.105)


@pytest.mark.parametrize("params, half", SECTORS)
@pytest.mark.parametrize(
    "side, outside",
    [
        (1.0, E.GIVE_WAY),  # starboard bearing border of the HO sector
        (-1.0, E.STAND_ON),  # port bearing border
    ],
)
def test_head_on_bearing_border(params, half, side, outside):
    assert classify(*scene(side * (half - EPS), 10.0, 180.0), params=params) is E.HEAD_ON
    assert classify(*scene(side * (half + EPS), 10.0, 180.0), params=params) is outside
    # the geometry is a risk under the default filter on both sides of the border
    g = geometry(*scene(side * (half + EPS), 10.0, 180.0))
    assert g.dcpa < DEFAULT.dcpa_max and 0.0 < g.tcpa <= DEFAULT.tcpa_max


def test_head_on_sector_widened_only_by_the_doubt():
    # between 22.5 and 25 deg: crossing for the thesis, head-on by default (14(c))
    for beta, psi_rel, crossing in ((23.7, 180.0, E.GIVE_WAY), (-23.7, 180.0, E.STAND_ON),
                                    (3.0, 180.0 - 23.7, E.GIVE_WAY), (-3.0, -180.0 + 23.7, E.STAND_ON)):
        s = scene(beta, 10.0, psi_rel)
        assert classify(*s, params=THESIS) is crossing
        assert classify(*s) is E.HEAD_ON
        # the doubt alone makes the difference
        assert classify(*s, params=ColregsParams(head_on_doubt=0.0)) is crossing
        assert classify(*s, params=ColregsParams(dcpa_max=math.inf, tcpa_max=math.inf)) is E.HEAD_ON


@pytest.mark.parametrize("params, half", SECTORS)
@pytest.mark.parametrize(
    "beta, outside",
    [
        (5.0, E.GIVE_WAY),  # TS heading the half-width off reciprocal, TS on starboard bow
        (-5.0, E.STAND_ON),  # mirrored
    ],
)
def test_head_on_relative_heading_border(params, half, beta, outside):
    s = math.copysign(1.0, beta)
    border = s * (180.0 - half)
    assert classify(*scene(beta, 10.0, border + s * EPS), params=params) is E.HEAD_ON
    assert classify(*scene(beta, 10.0, border - s * EPS), params=params) is outside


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


@pytest.mark.parametrize("y0, first, y1, second", [
    (-0.5, E.OVERTAKING_PORT, 2.0, E.OVERTAKING_STARBOARD),
    (-0.5, E.OVERTAKING_PORT, 1.4, E.OVERTAKING_PORT),  # inside the band: the side is kept
    (0.5, E.OVERTAKING_STARBOARD, -2.0, E.OVERTAKING_PORT),
    (0.5, E.OVERTAKING_STARBOARD, -1.4, E.OVERTAKING_STARBOARD),
])
def test_tracker_takes_the_overtaking_side_the_os_is_on(y0, first, y1, second):
    # TS at (8, 0) heading north at 0.05 m/s, the OS 8 m astern at y0 coming up at 0.2 m/s: the
    # side of the TS's stern gives the rule. The OS then put at y1 beside the TS's track (band
    # 1.5 m): beyond the band the held overtaking passes on that side; the onset is kept
    v_os, v_ts = np.array([0.2, 0.0]), np.array([0.05, 0.0])
    tr = EncounterTracker()
    assert tr.update((0.0, y0, 0.0), v_os, (8.0, 0.0, 0.0), v_ts) is first
    onset = tr.onset
    assert tr.update((2.0, y1, 0.0), v_os, (8.5, 0.0, 0.0), v_ts) is first  # held
    assert tr.take_side((2.0, y1, 0.0), (8.5, 0.0, 0.0), 1.5) is second
    assert tr.state is second and tr.onset is onset


def test_tracker_take_side_leaves_other_rules_alone():
    tr = EncounterTracker()
    assert tr.update(*scene(45.0, 10.0, -90.0)) is E.GIVE_WAY
    assert tr.take_side((0.0, 0.0, 0.0), (0.0, 9.0, math.pi), 0.1) is E.GIVE_WAY
    with pytest.raises(ShapeError, match="ts_pose"):
        EncounterTracker().take_side((0.0, 0.0, 0.0), (1.0, 2.0), 1.0)
    with pytest.raises(ParameterError, match="band"):
        EncounterTracker().take_side((0.0, 0.0, 0.0), (1.0, 2.0, 0.0), -1.0)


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
    clear = tr.params.clear_range  # 4 L = 4.42 m
    assert tr.update(*scene(5.0, 10.0, 180.0)) is E.HEAD_ON
    assert not tr.passed
    # the ships have passed each other (the TS abaft the OS's beam), opening, but within clear_range
    for beta, d in ((100.0, 1.5), (150.0, 3.0), (160.0, clear - 0.05)):
        assert tr.update(*scene(beta, d, 180.0)) is E.HEAD_ON, d
        assert tr.passed and tr.last_geometry.range_rate > 0.0
    assert tr.update(*scene(160.0, clear + 0.05, 180.0)) is E.NONE
    assert tr.released


def test_tracker_counts_releases_but_not_losing_sight_and_reports_an_overtaking():
    tr = EncounterTracker()
    clear = tr.params.clear_range
    assert tr.update(*scene(5.0, 10.0, 180.0)) is E.HEAD_ON and not tr.overtaking
    assert tr.update(*scene(160.0, clear + 0.05, 180.0)) is E.NONE  # past and clear
    assert tr.releases == 1
    # released: a head-on with a CPA of 3.4 m (10 sin 20 deg) re-arms a fresh tracker, not this one
    assert EncounterTracker().update(*scene(20.0, 10.0, 180.0)) is E.HEAD_ON
    assert tr.update(*scene(20.0, 10.0, 180.0)) is E.NONE
    assert tr.update(*scene(0.0, 20.5, 180.0)) is E.NONE and tr.releases == 1  # out of sight: no release
    assert tr.update(*scene(20.0, 10.0, 180.0)) is E.HEAD_ON  # seen afresh: a new rule
    assert tr.update(*scene(0.0, 20.5, 180.0)) is E.NONE and tr.releases == 1  # lost from sight, not let go
    # an overtaking (the OS's): the property says so while the rule holds
    os0, v_os = np.array([0.0, 0.0, 0.0]), np.array([0.2, 0.0])
    ts0, v_ts = np.array([8.0, 2.0, 0.0]), np.array([0.05, 0.0])
    ot = EncounterTracker()
    assert ot.update(*_straight(os0, v_os, ts0, v_ts, 0.0)) is E.OVERTAKING_PORT and ot.overtaking
    tr.reset()
    assert tr.releases == 0 and not tr.overtaking


def test_tracker_own_turn_cannot_fake_the_release():
    # head-on; the OS then turns 120 deg to starboard, so that the TS, which has not moved past
    # it, bears abaft the OS's *current* beam and the range opens beyond clear_range
    tr = EncounterTracker()
    U_os = 0.2
    assert tr.update((0.0, 0.0, 0.0), (U_os, 0.0), (6.0, 0.5, math.pi), (-0.05, 0.0)) is E.HEAD_ON
    assert tr.onset_heading == 0.0 and tr.onset is not None
    assert tr.onset.range == pytest.approx(math.hypot(6, 0.5))
    psi = D(120.0)
    os_pose, v_os = (0.3, 0.1, psi), (U_os * math.cos(psi), U_os * math.sin(psi))
    ts_pose, v_ts = (5.5, 0.5, math.pi), (-0.05, 0.0)
    g = geometry(os_pose, v_os, ts_pose, v_ts)
    # a beam test at the current heading would call it passed: abaft the beam, opening, > clear_range
    assert abs(g.beta) > math.pi / 2 and g.range_rate > 0.0
    assert tr.params.clear_range < g.range < tr.params.dcpa_max
    assert tr.update(os_pose, v_os, ts_pose, v_ts) is E.HEAD_ON
    assert not tr.passed and not tr.released
    assert tr.onset_heading == 0.0  # the onset is kept while the rule is held
    # now the TS really crosses the OS's beam line (at the onset heading, North): x_ts < x_os
    assert tr.update(os_pose, v_os, (-1.0, 2.0, math.pi), v_ts) is E.HEAD_ON  # 2.5 m: inside clear_range
    assert tr.passed
    # latched: seen ahead of that line again (a snapshot), it stays passed ...
    assert tr.update(os_pose, v_os, (1.0, 3.2, math.pi), (0.0, 0.0)) is E.HEAD_ON
    assert tr.passed
    # ... and the rule is released once the range opens beyond clear_range
    os_pose, v_os = (0.0, 0.0, psi), (U_os * math.cos(psi), U_os * math.sin(psi))
    ts_pose = (-1.0, -4.6, math.pi)
    g = geometry(os_pose, v_os, ts_pose, (-0.05, 0.0))
    assert g.range_rate > 0.0 and g.range > tr.params.clear_range
    assert tr.update(os_pose, v_os, ts_pose, (-0.05, 0.0)) is E.NONE
    assert tr.released and tr.state is E.NONE


def test_tracker_os_crossing_the_ts_beam_counts_as_passed():
    # overtaking: the OS comes up from astern on the TS's port quarter and draws ahead of its beam
    tr = EncounterTracker()
    ts_v = (0.05, 0.0)
    assert tr.update((0.0, 0.0, 0.0), (0.2, 0.0), (6.0, 2.0, 0.0), ts_v) is E.OVERTAKING_PORT
    assert tr.update((5.0, 0.0, 0.0), (0.2, 0.0), (6.5, 2.0, 0.0), ts_v) is E.OVERTAKING_PORT
    assert not tr.passed  # still abaft the TS's beam (x_os < x_ts)
    assert tr.update((7.0, 0.0, 0.0), (0.2, 0.0), (6.6, 2.0, 0.0), ts_v) is E.OVERTAKING_PORT
    assert tr.passed  # ahead of it now; 2.04 m, within clear_range: held
    assert tr.update((11.5, 0.0, 0.0), (0.2, 0.0), (6.9, 2.0, 0.0), ts_v) is E.NONE  # 5.0 m, opening


def test_tracker_released_when_the_range_opens_beyond_dcpa_max():
    # head-on; then the OS turns back (its own turn: no beam crossed), the TS alters to starboard,
    # and the range opens: beyond dcpa_max there is no risk of collision any more
    ts0, v_ts = (10.0, 0.5, math.pi), (-0.2, 0.0)
    v_south = (-0.2, 0.0)
    psi_ts = D(200.0)
    ts1, v_ts1 = (10.0, 0.5, psi_ts), (0.1 * math.cos(psi_ts), 0.1 * math.sin(psi_ts))
    for params in (ColregsParams(), THESIS):
        tr = EncounterTracker(params)
        assert tr.update((0.0, 0.0, 0.0), (0.2, 0.0), ts0, v_ts) is E.HEAD_ON
        ranges = []
        for x_os in (-0.5, -1.2, -5.0, -9.0):  # ranges 10.5, 11.2, 15.0, 19.0 m, all opening
            os_pose = (x_os, 0.0, math.pi)
            g = geometry(os_pose, v_south, ts1, v_ts1)
            assert g.range_rate > 0.0 and g.range <= 20.0
            rule = tr.update(os_pose, v_south, ts1, v_ts1)
            assert not tr.passed
            ranges.append(g.range)
            if g.range >= params.dcpa_max:
                assert rule is E.NONE and tr.released, g.range
                break
            assert rule is E.HEAD_ON and not tr.released, g.range
        if params.dcpa_max == math.inf:
            # the thesis holds the rule until the TS leaves R_d (which is no release)
            assert tr.state is E.HEAD_ON and len(ranges) == 4
            assert tr.update((-10.5, 0.0, math.pi), v_south, ts1, v_ts1) is E.NONE
            assert not tr.released
        else:
            # held at 10.5 m (> clear_range, not passed), released at the first range beyond 11.05 m
            assert len(ranges) == 2 and ranges[0] < params.dcpa_max <= ranges[1]


def test_tracker_holds_an_overtaking_when_the_range_opens_beyond_dcpa_max():
    # Rule 13(d): the overtaking OS turns away from a slow TS ahead; the range opens beyond
    # dcpa_max (11.05 m) with no beam crossed - a head-on or crossing rule would end there, an
    # overtaking is held until past and clear; the same for the overtaken (stand-on) OS
    ts, v_ts = (12.0, 1.0, 0.0), (0.1, 0.0)
    tr = EncounterTracker()
    assert tr.update((0.0, 0.0, 0.0), (0.2, 0.0), ts, v_ts) is E.OVERTAKING_PORT
    away = (0.0, -1.0, -D(80.0))
    v_away = (0.2 * math.cos(D(80.0)), -0.2 * math.sin(D(80.0)))
    g = geometry(away, v_away, ts, v_ts)
    assert g.range_rate > 0.0 and g.range > ColregsParams().dcpa_max and not tr.passed
    assert tr.update(away, v_away, ts, v_ts) is E.OVERTAKING_PORT and not tr.released
    # the same turn-away in a crossing releases
    tr = EncounterTracker()
    ts_c, v_c = (8.0, 8.0, -math.pi / 2), (0.0, -0.2)
    assert tr.update((0.0, 0.0, 0.0), (0.2, 0.0), ts_c, v_c) is E.GIVE_WAY
    back = (-3.0, 0.0, math.pi)
    assert geometry(back, (-0.2, 0.0), ts_c, v_c).range >= ColregsParams().dcpa_max
    assert tr.update(back, (-0.2, 0.0), ts_c, v_c) is E.NONE and tr.released
    # overtaken: a fast TS astern; the OS speeds away and the range opens beyond dcpa_max
    tr = EncounterTracker()
    ts_o, v_o = (-10.0, 0.5, 0.0), (0.4, 0.0)
    assert tr.update((0.0, 0.0, 0.0), (0.1, 0.0), ts_o, v_o) is E.STAND_ON
    far, v_far = (8.0, 0.0, 0.0), (0.5, 0.0)
    g = geometry(far, v_far, ts_o, v_o)
    assert g.range > ColregsParams().dcpa_max and g.range_rate > 0.0
    assert tr.update(far, v_far, ts_o, v_o) is E.STAND_ON and not tr.passed


def _released_tracker(params=None):
    """A tracker whose head-on rule was released (passed and clear) with the TS still in R_d."""
    tr = EncounterTracker(ColregsParams() if params is None else params)
    os_pose, v_os = (0.0, 0.0, 0.0), (0.2, 0.0)
    assert tr.update(os_pose, v_os, (10.0, 0.5, math.pi), (-0.2, 0.0)) is E.HEAD_ON
    assert tr.update(os_pose, v_os, (-5.0, 0.5, math.pi), (-0.2, 0.0)) is E.NONE
    assert tr.released
    return tr


@pytest.mark.parametrize("rearm", [None, 3.0])
def test_tracker_rearms_only_below_rearm_distance(rearm):
    params = ColregsParams() if rearm is None else ColregsParams(rearm_distance=rearm)
    limit = params.rearm_distance
    os_pose, v_os, v_ts = (0.0, 0.0, 0.0), (0.2, 0.0), (0.3, 0.0)
    # a TS coming up from astern (being overtaken: stand-on), DCPA = its lateral offset y
    for y, engaged in ((limit + 0.01, False), (limit + 1.0, False), (limit - 0.01, True)):
        tr = _released_tracker(params)
        ts = (-6.0, y, 0.0)
        g = geometry(os_pose, v_os, ts, v_ts)
        assert g.dcpa == pytest.approx(y) and 0.0 < g.tcpa < 180.0
        assert classify(os_pose, v_os, ts, v_ts, params) is E.STAND_ON  # a fresh tracker's rule
        assert tr.update(os_pose, v_os, ts, v_ts) is (E.STAND_ON if engaged else E.NONE), y
        assert tr.released  # "a rule was released and the TS has not left R_d since"
        if engaged:
            assert tr.onset.dcpa == pytest.approx(y) and not tr.passed
    # leaving R_d ends the release: the same large-DCPA geometry then gets its rule
    tr = _released_tracker(params)
    ts = (-6.0, limit + 1.0, 0.0)
    assert tr.update(os_pose, v_os, ts, v_ts) is E.NONE and tr.released
    assert tr.update(os_pose, v_os, (-20.5, limit + 1.0, 0.0), v_ts) is E.NONE
    assert not tr.released
    assert tr.update(os_pose, v_os, ts, v_ts) is E.STAND_ON


def test_risk_filter_on_dcpa():
    # reciprocal courses, the TS passing y m to starboard: DCPA = y
    for y, risk in ((DEFAULT.dcpa_max - 0.01, True), (DEFAULT.dcpa_max + 0.01, False)):
        s = ((0.0, 0.0, 0.0), (0.2, 0.0), (15.0, y, math.pi), (-0.2, 0.0))
        g = geometry(*s)
        assert g.dcpa == pytest.approx(y) and g.range <= 20.0 and 0.0 < g.tcpa < 180.0
        assert classify(*s) is (E.GIVE_WAY if risk else E.NONE)
        assert classify(*s, params=THESIS) is E.GIVE_WAY  # no filter: every closing TS in R_d
        tr = EncounterTracker()
        assert tr.update(*s) is (E.GIVE_WAY if risk else E.NONE)
    # the border itself is no risk (dcpa < dcpa_max)
    s = ((0.0, 0.0, 0.0), (0.2, 0.0), (15.0, 5.0, math.pi), (-0.2, 0.0))
    assert classify(*s, params=ColregsParams(dcpa_max=5.0)) is E.NONE
    # (18.4 deg: in the 25 deg head-on sector)
    assert classify(*s, params=ColregsParams(dcpa_max=5.0 + 1e-9)) is E.HEAD_ON


def test_risk_filter_on_tcpa():
    # dead ahead, reciprocal, closing at 0.1 m/s: tcpa = range / 0.1
    def s(d):
        return (0.0, 0.0, 0.0), (0.05, 0.0), (d, 0.0, math.pi), (-0.05, 0.0)

    for d, risk in ((17.99, True), (18.01, False), (19.9, False)):
        g = geometry(*s(d))
        assert g.tcpa == pytest.approx(10.0 * d) and g.dcpa < 1e-9
        assert classify(*s(d)) is (E.HEAD_ON if risk else E.NONE), d
        assert classify(*s(d), params=THESIS) is E.HEAD_ON
        assert classify(*s(d), params=ColregsParams(tcpa_max=200.0)) is E.HEAD_ON
    # a tracker takes up the rule the moment the CPA comes within 180 s
    tr = EncounterTracker()
    rules = []
    for k in range(40):
        d = 19.9 - 0.1 * k  # 1 s steps
        rules.append((10.0 * d, tr.update(*s(d))))
    assert all(r is E.NONE for t, r in rules if t > 180.0 + 1e-9)
    assert all(r is E.HEAD_ON for t, r in rules if t <= 180.0 - 1e-9)
    assert any(r is E.NONE for _, r in rules) and any(r is E.HEAD_ON for _, r in rules)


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


def test_a_held_rule_begins_anew_after_the_range_opened_near_the_risk_distance():
    # OS North at 0.2 m/s; a slow TS ahead on a parallel course: the OS overtakes (OTp) ...
    tr = EncounterTracker()
    assert tr.update((0.0, 0.0, 0.0), (0.2, 0.0), (10.0, 1.0, 0.0), (0.05, 0.0)) is E.OVERTAKING_PORT
    first = tr.onset_heading
    # ... the OS slows down: the range opens to 10.8 m (within L/2 of dcpa_max = 11.05 m, held) ...
    assert tr.update((0.0, 0.0, 0.0), (0.0, 0.0), (10.8, 1.0, 0.0), (0.05, 0.0)) is E.OVERTAKING_PORT
    assert tr.renewed == 0
    # ... and closes again on a new close risk (CPA 1 m < rearm_distance) at another heading: a new onset
    s = (0.0, 0.0, 0.1), (0.2 * math.cos(0.1), 0.2 * math.sin(0.1)), (10.8, 1.0, 0.0), (0.05, 0.0)
    g = geometry(*s)
    assert g.dcpa < ColregsParams().rearm_distance and g.tcpa > 0
    assert tr.update(*s) is E.OVERTAKING_PORT
    assert tr.renewed == 1 and tr.onset_heading == 0.1 != first and not tr.passed
    # without the opening first, a close risk in a held rule is no new onset
    tr2 = EncounterTracker()
    tr2.update((0.0, 0.0, 0.0), (0.2, 0.0), (10.0, 1.0, 0.0), (0.05, 0.0))
    tr2.update(*s)
    assert tr2.renewed == 0


def test_beam_offsets_hand_computed():
    # TS 3 m North and 4 m East of the OS, heading East; the OS heading North
    os_pose, ts_pose = (0.0, 0.0, 0.0), (3.0, 4.0, math.pi / 2)
    os_along_ts, ts_along_os = beam_offsets(os_pose, ts_pose, 0.0)
    assert os_along_ts == pytest.approx(-4.0)  # the OS is 4 m abaft the TS's beam
    assert ts_along_os == pytest.approx(3.0)  # the TS is 3 m ahead of the OS's beam
    # measured at the heading given, not the OS's own: an OS turned East sees the TS 4 m ahead
    assert beam_offsets(os_pose, ts_pose, math.pi / 2)[1] == pytest.approx(4.0)
