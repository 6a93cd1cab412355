"""Tests of cse1.systems.compliance: the COLREGs evaluator judged on hand-built trajectories.

Every trajectory is made here: the OS from legs of (duration, heading, speed) flown with a finite
turn rate and acceleration, the TS on straight lines (or legs), sampled at 0.5 s unless a test says
otherwise. The OS sails at 0.2 m/s and the TS at 0.1-0.3 m/s, as in the project's scenarios; the
expected onsets, crossings and distances are worked out by hand in the comments.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.physics.vessel import LENGTH
from cse1.systems.compliance import (
    RULES,
    ComplianceParams,
    Track,
    classify_encounter,
    cpa_tcpa,
    evaluate,
    evaluate_run,
)

D = math.radians
DT = 0.5       # [s] sample interval
RATE = 7.0     # [deg/s] OS turn rate: 3.5 deg a sample, never exactly on a 10, 20 or 30 deg threshold
ACCEL = 0.008  # [m/s^2] OS acceleration: 0.004 m/s a sample
SAFE = 2 * LENGTH          # default safe distance, 2.21 m
RISK = 10 * LENGTH         # default risk distance, 11.05 m
CLEAR = 4 * LENGTH         # default clear distance, 4.42 m
R_COL = LENGTH             # two disks of radius L/2 touch at a centre distance L


# ----------------------------------------------------------------------------------------------
# trajectory helpers
# ----------------------------------------------------------------------------------------------


def _toward(x: float, target: float, step: float) -> float:
    return target if abs(target - x) <= step else x + math.copysign(step, target - x)


def legs(plan, p0=(0.0, 0.0), dt=DT, rate=RATE, accel=ACCEL, name="OS") -> Track:
    """A vessel flying ``plan``, a list of (duration [s], heading [deg], speed [m/s]) legs from t = 0.

    The first leg's heading and speed are the initial state; at each later leg the heading turns
    towards the new one at ``rate`` [deg/s] (a heading above / below the present one turns to
    starboard / port) and the speed changes at ``accel``. The change starts one sample after the
    leg begins; positions are the trapezoidal integral of the velocity, which is given exactly.
    """
    n = int(round(sum(d for d, _, _ in plan) / dt)) + 1
    t = np.arange(n) * dt
    ends = np.cumsum([d for d, _, _ in plan])
    psi, u = np.empty(n), np.empty(n)
    psi[0], u[0] = D(plan[0][1]), plan[0][2]
    for k in range(1, n):
        leg = min(int(np.searchsorted(ends, t[k - 1] + 1e-9, side="right")), len(plan) - 1)
        _, heading, speed = plan[leg]
        psi[k] = _toward(psi[k - 1], D(heading), D(rate) * dt)
        u[k] = _toward(u[k - 1], speed, accel * dt)
    v = u[:, None] * np.column_stack([np.cos(psi), np.sin(psi)])
    p = np.empty((n, 2))
    p[0] = p0
    p[1:] = np.asarray(p0) + np.cumsum(0.5 * dt * (v[1:] + v[:-1]), axis=0)
    return Track(t, p, psi, v, name=name)


def line(t, p0, heading, speed, name="TS") -> Track:
    """A vessel on a straight line from p0 at t[0], heading [deg] and speed [m/s] constant."""
    t = np.asarray(t, dtype=float)
    d = np.array([math.cos(D(heading)), math.sin(D(heading))])
    p = np.asarray(p0, dtype=float) + speed * (t - t[0])[:, None] * d
    return Track(t, p, np.full(t.shape, D(heading)), np.tile(speed * d, (t.size, 1)), name=name)


def straight(duration=200.0, dt=DT) -> Track:
    """The OS keeping North at 0.2 m/s from the origin."""
    return legs([(duration, 0.0, 0.2)], dt=dt)


def head_on_ts(t, y=-1.0) -> Track:
    """Reciprocal course (South, 0.2 m/s) from 40 m ahead, ``y`` m East of the OS's track: the range
    is 20 m at t = (40 - sqrt(400 - y^2)) / 0.4 = 50.06 s (onset sample 50.5 s), the CPA at 100 s."""
    return line(t, (40.0, y), 180.0, 0.2)


def give_way_ts(t) -> Track:
    """From starboard, West at 0.1 m/s from (20, 14): range 20 m at t = 20 s with CPA 3.58 m in 88 s;
    if the OS holds on it crosses the TS's track (x = 20) at t = 100 s, 14 - 10 = 4 m ahead of it."""
    return line(t, (20.0, 14.0), -90.0, 0.1)


def stand_on_ts(t, speed=0.1) -> Track:
    """From port, East from (20, -14) (the mirror of give_way_ts). At 0.1 m/s: onset at t = 20 s
    (TCPA 88 s); the range is 10 m at t = 66.2 s and the TCPA 30 s at t = 78 s, so the stand-on may
    act from the sample 66.5 s."""
    return line(t, (20.0, -14.0), 90.0, speed)


def only(ev):
    """The single encounter of an evaluation."""
    assert len(ev.encounters) == 1, ev.summary()
    return ev.encounters[0]


def number(pattern: str, text: str) -> float:
    """The number captured by ``pattern`` in ``text``."""
    m = re.search(pattern, text)
    assert m, f"{pattern!r} not in {text!r}"
    return float(m.group(1))


def first_time(t, mask) -> float:
    """The first time at which ``mask`` holds."""
    assert np.any(mask)
    return float(t[np.argmax(mask)])


# ----------------------------------------------------------------------------------------------
# geometry: cpa_tcpa, classify_encounter
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("p_os, v_os, p_ts, v_ts, dcpa, tcpa", [
    ((0, 0), (1, 0), (10, 0), (-1, 0), 0.0, 5.0),                # head-on, dead ahead
    ((0, 0), (0.2, 0), (40, 3), (-0.2, 0), 3.0, 100.0),          # head-on, 3 m abeam
    ((0, 0), (1, 0), (10, 12), (0, -1), math.sqrt(2), 11.0),     # right angles: rel (10-11, 12-11)
    ((0, 0), (1, 0), (10, 10), (0, -1), 0.0, 10.0),              # right angles, collision course
    ((0, 0), (0.2, 0.1), (3, 4), (0.2, 0.1), 5.0, 0.0),          # same velocity: range never changes
    ((0, 0), (1, 0), (-10, 0), (-1, 0), 10.0, -5.0),             # receding: CPA 5 s ago, present range
])
def test_cpa_tcpa_hand_values(p_os, v_os, p_ts, v_ts, dcpa, tcpa):
    d, t = cpa_tcpa(p_os, v_os, p_ts, v_ts)
    assert float(d) == pytest.approx(dcpa, abs=1e-12)
    assert float(t) == pytest.approx(tcpa, abs=1e-12)


def test_cpa_tcpa_broadcasts_and_matches_each_pair():
    rng = np.random.default_rng(1)
    p_ts, v_ts = rng.normal(size=(3, 1, 2)) * 10, rng.normal(size=(4, 2)) * 0.2
    d, t = cpa_tcpa((0.0, 0.0), (0.2, 0.0), p_ts, v_ts)
    assert d.shape == t.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            dp, dv = p_ts[i, 0], v_ts[j] - (0.2, 0.0)
            tt = -dp @ dv / (dv @ dv)
            assert t[i, j] == pytest.approx(tt)
            assert d[i, j] == pytest.approx(np.hypot(*(dp + max(tt, 0.0) * dv)))
            # the CPA is the smallest range along the straight lines from now on
            s = np.linspace(0.0, 3 * abs(tt) + 10, 20001)
            assert d[i, j] == pytest.approx(np.hypot(*(dp + s[:, None] * dv).T).min(), abs=1e-3)


@pytest.mark.parametrize("beta, alpha, psi_rel, kind", [
    (0, 0, 180, "head-on"),
    (45, -45, -90, "crossing-give-way"),
    (-45, 45, 90, "crossing-stand-on"),
    (10, 170, 0, "overtaking"),       # the OS 10 deg abaft the TS's stern
    (170, 10, 0, "overtaken"),
])
def test_classify_every_type(beta, alpha, psi_rel, kind):
    assert classify_encounter(D(beta), D(alpha), D(psi_rel)) == (kind, (kind,))


@pytest.mark.parametrize("beta, alpha, psi_rel, kind", [
    # head-on sector 22.5 deg, both bows
    (22.4, -22.4, 180, "head-on"), (22.6, -22.6, 180, "crossing-give-way"),
    (-22.4, 22.4, 180, "head-on"), (-22.6, 22.6, 180, "crossing-stand-on"),
    # reciprocal within 22.5 deg, both ways
    (0, 0, 180 - 22.4, "head-on"), (0, 0, 180 - 22.6, "crossing-give-way"),
    (0, 0, -180 + 22.4, "head-on"), (0, 0, -180 + 22.6, "crossing-give-way"),
    # overtaking: the OS more than 112.5 deg from the TS's bow, either quarter
    (5, 112.4, 0, "crossing-give-way"), (5, 112.6, 0, "overtaking"),
    (-5, -112.4, 0, "crossing-stand-on"), (-5, -112.6, 0, "overtaking"),
    # overtaken: the TS more than 112.5 deg from the OS's bow
    (112.4, 5, 0, "crossing-give-way"), (112.6, 5, 0, "overtaken"),
    (-112.4, -5, 0, "crossing-stand-on"), (-112.6, -5, 0, "overtaken"),
])
def test_classify_sector_borders(beta, alpha, psi_rel, kind):
    assert classify_encounter(D(beta), D(alpha), D(psi_rel))[0] == kind


@pytest.mark.parametrize("beta, alpha, psi_rel, admissible", [
    (18, -18, 180, ("head-on", "crossing-give-way")),             # 4.5 deg inside the head-on sector
    (24, -24, 180, ("crossing-give-way", "head-on")),             # 1.5 deg outside it
    (-24, 24, 180, ("crossing-stand-on", "head-on")),
    (5, 110, 0, ("crossing-give-way", "overtaking")),             # 2.5 deg short of overtaking
    (5, 115, 0, ("overtaking", "crossing-give-way")),
    (-115, -5, 0, ("overtaken", "crossing-stand-on")),
    # more than 5 deg from every border: no doubt
    (16, -16, 180, ("head-on",)), (28, -28, 180, ("crossing-give-way",)),
    (5, 107, 0, ("crossing-give-way",)), (5, 118, 0, ("overtaking",)),
])
def test_classify_doubt_band(beta, alpha, psi_rel, admissible):
    nominal, adm = classify_encounter(D(beta), D(alpha), D(psi_rel))
    assert nominal == admissible[0]
    assert set(adm) == set(admissible) and adm[0] == nominal


def test_classify_wraps_angles():
    assert classify_encounter(D(45 + 360), D(-45 - 720), D(270)) == classify_encounter(D(45), D(-45), D(-90))


# ----------------------------------------------------------------------------------------------
# safety
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("y, passed, what, collided", [
    (3.0, True, "safe distance", False),
    (1.5, False, "near miss", False),
    (1.0, False, "collision", True),     # disks of radius L/2 = 0.55 m touch below 1.105 m
])
def test_safety_pass_near_miss_collision(y, passed, what, collided):
    own = straight()
    ev = evaluate(own, [head_on_ts(own.t, y)])
    v = ev.safety[0]
    assert ev.min_distance[0] == pytest.approx(y, abs=1e-9)        # straight lines: closest = offset
    assert v.passed is passed and what in v.reason
    assert (ev.collisions == (0,)) is collided
    if passed:
        assert v.time is None and v.score == 1.0
    else:
        assert v.time == pytest.approx(100.0, abs=DT)               # the closest approach at t = 100 s
        assert 0.0 <= v.score < 1.0 and (v.score == 0.0) is collided


def test_safety_interpolates_between_coarse_samples():
    # 2 s samples, closing at 0.5 m/s, closest approach (1.0 m abeam) at t = 101 s between the samples
    # 100 and 102 s, where the range is hypot(0.5, 1.0) = 1.118 m > 1.105 m: the samples alone miss it
    t = np.arange(0.0, 200.01, 2.0)
    own, ts = line(t, (0, 0), 0, 0.2), line(t, (50.5, 1.0), 180, 0.3)
    assert np.hypot(*(ts.p - own.p).T).min() == pytest.approx(math.hypot(0.5, 1.0))
    ev = evaluate(own, [ts])
    assert ev.min_distance[0] == pytest.approx(1.0, abs=1e-9)
    assert ev.collisions == (0,) and "collision" in ev.safety[0].reason
    assert ev.safety[0].time in (100.0, 102.0)


def test_safety_judges_every_ts_against_its_own_safe_distance():
    own = straight()
    ships = [head_on_ts(own.t, 3.0), head_on_ts(own.t, -3.0)]
    ev = evaluate(own, ships, safe_distance=[2.0, 4.0])
    assert [v.passed for v in ev.safety] == [True, False]
    assert "4.00" in ev.safety[1].reason


# ----------------------------------------------------------------------------------------------
# encounters: onset, end, re-engagement
# ----------------------------------------------------------------------------------------------


def test_onset_is_the_first_sample_inside_the_detection_range():
    own = straight()
    e = only(evaluate(own, [head_on_ts(own.t, 10.0)]))
    # CPA 10 m < risk distance from the start; range 20 m when dx = sqrt(300): t = (40 - 17.32) / 0.4 = 56.7 s
    assert e.t_start == 57.0
    assert e.range0 <= 20.0 < e.range0 + 0.4 * DT
    assert e.dcpa0 == pytest.approx(10.0) and e.tcpa0 == pytest.approx(43.0)
    # 10 m abeam at 20 m: the TS bears asin(10 / 20) = 30 deg, outside the head-on sector
    assert math.degrees(e.beta0) == pytest.approx(30.0, abs=0.5)
    assert e.type == "crossing-give-way"


@pytest.mark.parametrize("y, n", [(10.0, 1), (11.0, 1), (11.2, 0), (12.0, 0)])
def test_onset_needs_a_cpa_inside_the_risk_distance(y, n):
    own = straight()
    assert len(evaluate(own, [head_on_ts(own.t, y)]).encounters) == n      # risk distance 11.05 m


def test_onset_waits_for_tcpa_within_the_horizon():
    # overtaking a TS at 0.1 m/s from 19 m astern: in range at once, but TCPA = dx / 0.1 s <= 180 s
    # only from dx = 18 m, i.e. t = 10 s
    own = straight(300.0)
    e = only(evaluate(own, [line(own.t, (19.0, 1.0), 0, 0.1)]))
    assert e.t_start == pytest.approx(10.0)
    assert e.tcpa0 == pytest.approx(180.0)
    assert e.type == "overtaking"


@pytest.mark.parametrize("ts", [
    lambda t: line(t, (-2.0, 1.0), 180, 0.1),        # astern and going away: TCPA < 0 throughout
    lambda t: line(t, (40.0, 12.0), 180, 0.2),       # reciprocal, passing 12 m abeam
    lambda t: line(t, (60.0, -30.0), 90, 0.2),       # crossing far ahead, never inside 20 m with risk
])
def test_no_encounter_without_risk(ts):
    own = straight()
    ev = evaluate(own, [ts(own.t)])
    assert ev.encounters == () and ev.compliant


def _comeback(towards: bool, first_leg: float = 80.0):
    """A TS that passes the OS 5 m abeam on a reciprocal course (South at 0.3 m/s), runs on, turns
    round at 10 deg/s (radius 0.3 / 0.1745 = 1.72 m) and overtakes the OS: the lateral offset becomes
    5 -/+ 3.44 m, i.e. 1.56 m (turned towards the OS's track) or 8.44 m (away from it). With the
    first leg of 80 s the TS stays within 20 m (at most 11.2 m away), with 100 s it leaves the
    detection range (20.6 m) before it turns."""
    own = straight(400.0)
    ts = legs([(first_leg, 180, 0.3), (400 - first_leg, 360 if towards else 0, 0.3)], p0=(30.0, 5.0), rate=10.0,
              name="TS")
    return own, ts, evaluate(own, [ts])


def test_first_pass_ends_once_past_and_clear():
    own, ts, ev = _comeback(towards=False)
    e = ev.encounters[0]
    # abeam at t = 30 / 0.5 = 60 s (range 5 m >= clear distance 4.42 m, opening): past and clear
    assert e.t_cpa == pytest.approx(60.0, abs=DT)
    assert e.min_distance == pytest.approx(5.0, abs=1e-6)
    assert 60.0 <= e.t_end <= 61.0


@pytest.mark.parametrize("towards, n", [(False, 1), (True, 2)])
def test_second_encounter_needs_a_new_close_risk(towards, n):
    own, ts, ev = _comeback(towards)
    # the comeback is a risk by the first threshold either way (CPA < 11.05 m within 20 m and 180 s) ...
    dcpa, tcpa = cpa_tcpa(own.p, own.v, ts.p, ts.v)
    rng = np.hypot(*(ts.p - own.p).T)
    late = (own.t > 120.0) & (rng <= 20)  # after the turn round (80 s + 18 s) & (tcpa > 0) & (tcpa <= 180)
    assert np.any(late)
    k = np.argmax(late)
    assert dcpa[k] == pytest.approx(8.44 if not towards else 1.56, abs=0.1)
    # ... but after past and clear (the TS in sight) only one closer than the safe distance re-engages
    assert [e.ship for e in ev.encounters] == [0] * n
    if towards:
        second = ev.encounters[1]
        assert second.t_start <= float(own.t[k])  # as soon as the turn round brings the CPA in
        assert second.type == "overtaken" and second.dcpa0 < SAFE


def test_after_leaving_the_detection_range_any_risk_re_engages():
    own, ts, ev = _comeback(towards=False, first_leg=100.0)
    rng = np.hypot(*(ts.p - own.p).T)
    assert rng.max() > 20.0
    first, second = ev.encounters
    gone = first_time(own.t, (rng > 20.0) & (own.t > first.t_end))
    assert second.t_start > gone and SAFE < second.dcpa0 < RISK


def test_own_turn_cannot_fake_past_and_clear():
    # stand-on OS turns 60 deg to starboard at t = 60 s: the TS (East-bound at 0.1 m/s, on the port
    # bow) swings abaft the OS's beam at once and the range soon opens, but the TS passes the OS's
    # beam (its North coordinate falls below the OS's) only at about t = 134 s
    own = legs([(60, 0, 0.2), (140, 60, 0.2)])
    ts = stand_on_ts(own.t)
    e = only(evaluate(own, [ts]))
    dp = ts.p - own.p
    rng = np.hypot(dp[:, 0], dp[:, 1])
    beta = np.arctan2(dp[:, 1], dp[:, 0]) - own.psi
    opening = np.sum(dp * (ts.v - own.v), axis=1) > 0
    abaft = np.abs(np.angle(np.exp(1j * beta))) > math.pi / 2
    fake_end = first_time(own.t, abaft & opening & (rng > CLEAR) & (own.t > e.t_start))
    passed = first_time(own.t, dp[:, 0] < 0.0)
    assert fake_end < 80.0 and passed > 130.0 and rng[own.t == passed] < 20.0
    # the swung bearing does not end it; the range opening beyond the risk distance (10 L: no risk
    # of collision any more) does, before the TS passes the beam
    no_risk = first_time(own.t, opening & (rng >= RISK) & (own.t > e.t_start))
    assert fake_end + 20.0 < no_risk < passed
    assert e.t_end == no_risk


def test_encounter_ends_when_the_range_opens_beyond_the_risk_distance():
    # the stand-on OS turns away East at 30 s and outruns the East-bound TS: neither ever crosses the
    # other's beam, so the encounter ends at the first sample with the range opening beyond the
    # risk distance, not at the end of the run
    own = legs([(30, 0, 0.2), (370, 90, 0.2)])
    ts = stand_on_ts(own.t)
    e = only(evaluate(own, [ts]))
    dp = ts.p - own.p
    rng = np.hypot(*dp.T)
    opening = np.sum(dp * (ts.v - own.v), axis=1) > 0
    assert np.all(ts.p[:, 0] > own.p[:, 0]) and np.all(own.p[:, 1] > ts.p[:, 1])     # never passed
    assert e.t_end == first_time(own.t, opening & (rng >= RISK) & (own.t > e.t_start)) < own.t[-1] - 50.0


def test_overtaking_holds_until_past_and_clear_rule_13d():
    # the OS overtakes a slow TS 15 m ahead (1 m to starboard): onset at t = 0 (CPA 1 m in 150 s).
    # She turns 80 deg to port at 10 s - the range opens beyond the risk distance, which ends a
    # head-on or crossing encounter - and back to North at 40 s, 6 m to port of the TS's track,
    # then passes it. Rule 13(d): one encounter, held until past (abeam) and clear (range opening
    # and >= 4.42 m), judged on the one alteration at its start.
    own = legs([(10, 0, 0.2), (30, -80, 0.2), (260, 0, 0.2)])
    ts = line(own.t, (15.0, 1.0), 0, 0.1)
    e = only(evaluate(own, [ts]))
    dp = ts.p - own.p
    rng = np.hypot(*dp.T)
    opening = np.sum(dp * (ts.v - own.v), axis=1) > 0
    assert e.type == "overtaking" and e.t_start == 0.0
    assert first_time(own.t, opening & (rng >= RISK)) < 40.0 < e.t_end
    abeam = first_time(own.t, dp[:, 0] < 0.0)
    assert rng[own.t == abeam][0] > CLEAR and e.t_end == pytest.approx(abeam, abs=DT)
    assert e.compliant and e.min_distance > SAFE


def test_encounter_ends_when_the_ts_leaves_the_detection_range():
    # with a risk distance as large as the detection range, only leaving the range ends it
    own = legs([(30, 0, 0.2), (370, 90, 0.2)])
    ts = stand_on_ts(own.t)
    e = only(evaluate(own, [ts], params=ComplianceParams(risk_distance=20.0)))
    rng = np.hypot(*(ts.p - own.p).T)
    assert e.t_end == first_time(own.t, (rng > 20.0) & (own.t > e.t_start)) < own.t[-1] - 50.0


def test_ships_on_other_sample_times_are_interpolated():
    own = legs([(55, 0, 0.2), (145, 35, 0.2)])
    same = evaluate(own, [head_on_ts(own.t)])
    coarse = evaluate(own, [head_on_ts(np.arange(0.0, 200.01, 2.0))])     # straight: interpolation is exact
    assert coarse.summary() == same.summary()
    with pytest.raises(ParameterError, match="outside"):
        evaluate(own, [head_on_ts(np.arange(0.0, 150.0, 0.5))])


# ----------------------------------------------------------------------------------------------
# Rule 14, head-on
# ----------------------------------------------------------------------------------------------


def _head_on(plan, y=-1.0):
    own = legs(plan)
    return only(evaluate(own, [head_on_ts(own.t, y)]))


def test_rule14_starboard_turn_port_to_port_passes():
    e = _head_on([(55, 0, 0.2), (145, 35, 0.2)])
    assert e.type == "head-on" and set(e.verdicts) == {"8", "14", "16"}
    v = e.verdicts["14"]
    assert v.passed and v.time is None and v.score == 1.0
    assert "35.0 deg to starboard" in v.reason and "port to port" in v.reason
    assert e.compliant and e.min_distance > SAFE


def test_rule14_no_turn_fails():
    e = _head_on([(200, 0, 0.2)])
    v = e.verdicts["14"]
    assert not v.passed and "only 0.0 deg to starboard" in v.reason
    assert v.time == pytest.approx(100.0, abs=DT)                     # at the closest approach


def test_rule14_port_turn_fails_at_the_port_alteration():
    e = _head_on([(55, 0, 0.2), (145, -30, 0.2)])
    v = e.verdicts["14"]
    # the turn starts at 55.5 s, 3.5 deg a sample: 10.5 deg to port (> 10 deg) at 56.5 s
    assert not v.passed and "to port" in v.reason and "30.0 deg" in v.reason
    assert v.time == pytest.approx(56.5)


def test_rule14_starboard_to_starboard_fails():
    # TS 4 m to starboard; a late 25 deg starboard turn is not enough to cross its track: the two
    # pass starboard to starboard although the alteration exceeds 20 deg
    e = _head_on([(85, 0, 0.2), (115, 25, 0.2)], y=4.0)
    v = e.verdicts["14"]
    assert not v.passed and "not port to port" in v.reason
    assert number(r"TS bore (-?[\d.]+) deg", v.reason) > 0.0                # TS on the starboard side
    assert v.time == pytest.approx(e.t_cpa)


@pytest.mark.parametrize("plan, judged", [
    ([(200, 0, 0.2)], "crossing-stand-on"),                   # holds on: a compliant stand-on
    ([(58, 0, 0.2), (142, 35, 0.2)], "head-on"),              # turns to starboard: a compliant head-on
])
def test_type_in_doubt_is_judged_by_the_better_type(plan, judged):
    # reciprocal course 8.13 m to port: at the onset (range 20 m) the TS bears -24 deg, 1.5 deg outside
    # the head-on sector: nominally crossing-stand-on, head-on in doubt (Rule 14(c))
    own = legs(plan)
    e = only(evaluate(own, [line(own.t, (40.0, -20 * math.sin(D(24))), 180, 0.2)]))
    assert math.degrees(e.beta0) == pytest.approx(-24.0, abs=0.2)
    assert e.nominal == "crossing-stand-on" and set(e.admissible) == {"crossing-stand-on", "head-on"}
    assert e.type == judged and e.compliant


# ----------------------------------------------------------------------------------------------
# Rule 15, crossing give-way
# ----------------------------------------------------------------------------------------------


def test_rule15_passing_astern_passes():
    # 50 deg to starboard at 25 s for 40 s, then back North: the OS crosses the TS's track (x = 20)
    # behind it, inside the encounter
    own = legs([(25, 0, 0.2), (40, 50, 0.2), (235, 0, 0.2)])
    ts = give_way_ts(own.t)
    e = only(evaluate(own, [ts]))
    assert e.type == "crossing-give-way" and e.t_start == pytest.approx(20.0)
    k = int(np.argmax(own.p[:, 0] >= 20.0))
    assert e.t_start < own.t[k] < e.t_end
    assert own.p[k, 1] - ts.p[k, 1] > 2.0                               # East of the West-bound TS: astern
    v = e.verdicts["15"]
    assert v.passed and "never crossed ahead" in v.reason
    assert e.compliant


def test_rule15_crossing_ahead_fails():
    own = straight(300.0)
    e = only(evaluate(own, [give_way_ts(own.t)]))
    v = e.verdicts["15"]
    assert not v.passed and v.time == pytest.approx(100.0, abs=DT)
    assert number(r"([\d.]+) m ahead", v.reason) == pytest.approx(4.0, abs=0.05)


def test_rule15_crossing_exactly_on_a_sample_is_seen():
    # OS East-bound reaching the North-bound TS's track (y = 0) exactly at the sample t = 75 s, when the
    # TS is at x = -16 + 7.5 = -8.5 m: 8.5 m ahead of it
    t = np.arange(0.0, 150.01, DT)
    own, ts = line(t, (0.0, -15.0), 90, 0.2), line(t, (-16.0, 0.0), 0, 0.1)
    assert ts.p[150, 1] - own.p[150, 1] == 0.0
    e = only(evaluate(own, [ts]))
    assert e.type == "crossing-give-way"
    v = e.verdicts["15"]
    assert not v.passed and v.time == 75.0
    assert number(r"([\d.]+) m ahead", v.reason) == pytest.approx(8.5, abs=1e-6)


# ----------------------------------------------------------------------------------------------
# Rule 13, overtaking
# ----------------------------------------------------------------------------------------------


def _overtake(cut=None):
    """Overtaking a TS North-bound at 0.1 m/s from 22 m ahead, 1 m East: onset at dx = 18 m (t = 40 s,
    TCPA 180 s); a 35 deg alteration to port for 20 s puts the OS 3.3 m to port of the TS, abeam at
    about t = 227 s; ``cut`` = (t, heading) turns back across the TS's bow."""
    plan = [(45, 0, 0.2), (20, -35, 0.2)]
    plan += [(300 - 65, 0, 0.2)] if cut is None else [(cut[0] - 65, 0, 0.2), (300 - cut[0], cut[1], 0.2)]
    own = legs(plan)
    ts = line(own.t, (22.0, 1.0), 0, 0.1)
    return own, ts, only(evaluate(own, [ts]))


def test_rule13_passing_alongside_passes():
    own, ts, e = _overtake()
    assert e.type == "overtaking" and e.t_start == pytest.approx(40.5, abs=DT)
    assert SAFE < e.min_distance < CLEAR
    assert np.all(own.p[:, 1] < ts.p[:, 1])                            # never on the TS's track
    v = e.verdicts["13"]
    assert v.passed and "never crossed ahead" in v.reason
    assert e.compliant


def test_rule13_cutting_across_the_bow_fails():
    own, ts, e = _overtake(cut=(245, 45))
    lateral = own.p[:, 1] - ts.p[:, 1]
    t_cross = first_time(own.t, lateral >= 0.0)
    k = int(np.flatnonzero(own.t == t_cross)[0])
    ahead = own.p[k, 0] - ts.p[k, 0]
    assert 2.0 < ahead < CLEAR and e.t_end > t_cross                    # still close when it crosses
    v = e.verdicts["13"]
    assert not v.passed and v.time == pytest.approx(t_cross, abs=DT)
    assert number(r"([\d.]+) m ahead", v.reason) == pytest.approx(ahead, abs=0.1)


# ----------------------------------------------------------------------------------------------
# Rule 16, give-way action early, substantial, well clear
# ----------------------------------------------------------------------------------------------


def test_rule16_early_action_passes():
    e = _head_on([(55, 0, 0.2), (145, 35, 0.2)])
    v = e.verdicts["16"]
    # onset 50.5 s; 31.5 deg (>= 30) reached 9 samples after 55 s: 9.0 s after the onset
    assert v.passed and number(r"apparent ([\d.]+) s after", v.reason) == pytest.approx(9.0)


def test_rule16_late_action_fails():
    e = _head_on([(80, 0, 0.2), (120, 35, 0.2)])
    v = e.verdicts["16"]
    assert e.t_start + 0.5 * (e.t_cpa - e.t_start) < 84.5                # apparent at 80 + 4.5 s: too late
    assert not v.passed and v.time == pytest.approx(84.5)
    assert "later than 50%" in v.reason
    assert e.min_distance > SAFE                                         # late, not close


def test_rule16_passing_too_close_fails():
    # an early 35 deg turn held only 8 s: apparent in time but the OS passes inside the safe distance
    e = _head_on([(55, 0, 0.2), (8, 35, 0.2), (137, 0, 0.2)])
    v = e.verdicts["16"]
    assert R_COL < e.min_distance < SAFE
    assert not v.passed and "did not keep well clear" in v.reason
    assert v.time == pytest.approx(e.t_cpa)


# ----------------------------------------------------------------------------------------------
# Rule 8, readily apparent action
# ----------------------------------------------------------------------------------------------


def test_rule8_small_alteration_fails():
    e = _head_on([(55, 0, 0.2), (145, 20, 0.2)])
    v = e.verdicts["8"]
    assert not v.passed and "largest alteration 20.0 deg" in v.reason and "speed reduction 0 %" in v.reason
    assert v.time == pytest.approx(e.t_end) and 0.0 < v.score < 1.0  # judged over the whole encounter


@pytest.mark.parametrize("speed, passed, reduction", [(0.1, True, 50), (0.12, False, 40), (0.3, False, 0)])
def test_rule8_speed_reduction(speed, passed, reduction):
    e = _head_on([(55, 0, 0.2), (145, 0, speed)])              # 50 % / 40 % slower, 50 % faster; no turn
    v = e.verdicts["8"]
    assert v.passed is passed
    assert f"speed reduction {reduction} %" in v.reason


def test_rule8_applies_to_a_stand_on_only_when_she_acts():
    own = straight(300.0)
    assert set(only(evaluate(own, [stand_on_ts(own.t)])).verdicts) == {"17"}
    own = legs([(70, 0, 0.2), (230, 15, 0.2)])
    assert set(only(evaluate(own, [stand_on_ts(own.t)])).verdicts) == {"8", "17"}


# ----------------------------------------------------------------------------------------------
# Rule 17, stand-on
# ----------------------------------------------------------------------------------------------


def _stand_on(plan, speed=0.1):
    own = legs(plan)
    return only(evaluate(own, [stand_on_ts(own.t, speed)]))


def test_rule17_keeping_course_and_speed_passes():
    e = _stand_on([(300, 0, 0.2)])
    assert e.type == "crossing-stand-on" and e.t_start == pytest.approx(20.0)
    v = e.verdicts["17"]
    assert v.passed and "could act at t = 66.5 s" in v.reason
    assert e.compliant


def test_rule17_turn_before_she_may_act_fails():
    # at 35 s the range is |(13, -10.5)| = 16.7 m > 10 m and the TCPA 108 - 35 = 73 s > 30 s
    e = _stand_on([(35, 0, 0.2), (265, 15, 0.2)])
    v = e.verdicts["17"]
    assert not v.passed and "did not keep her course" in v.reason and "17(a)(i)" in v.reason
    assert v.time == pytest.approx(36.5)                                 # 10.5 deg off, 3 samples in


def test_rule17_turn_after_she_may_act_is_allowed():
    # at 70 s the range is |(6, -7)| = 9.2 m < 10 m: she may act
    e = _stand_on([(70, 0, 0.2), (230, 15, 0.2)])
    v = e.verdicts["17"]
    assert v.passed and "17(a)(i)" not in v.reason


def test_rule17c_port_turn_after_a_starboard_turn_fails():
    # 30 deg to starboard at 70 s (allowed), then back to 15 deg at 80 s: a 15 deg alteration to port
    # from the most-starboard heading, though still 15 deg to starboard of the original course
    e = _stand_on([(70, 0, 0.2), (10, 30, 0.2), (220, 15, 0.2)])
    v = e.verdicts["17"]
    assert not v.passed and "to port" in v.reason and "17(c)" in v.reason
    assert v.time == pytest.approx(81.5)                                 # 10.5 deg below 30 deg


def _fast_crosser(plan):
    """A TS from port at 0.3 m/s crossing ahead of the stand-on OS: onset 13.5 s, the TS crosses the
    OS's track (to its starboard side) at t = 46.7 s, the CPA (8.9 m) at 63 s."""
    own = legs(plan)
    ts = stand_on_ts(own.t, 0.3)
    return own, ts, only(evaluate(own, [ts]))


def test_rule17c_port_turn_after_the_ts_crossed_to_starboard_is_allowed():
    own, ts, e = _fast_crosser([(50, 0, 0.2), (150, -20, 0.2)])
    assert first_time(own.t, ts.p[:, 1] > own.p[:, 1]) < 50.0 < e.t_end
    assert e.verdicts["17"].passed


def test_rule17c_port_turn_with_the_ts_fine_on_the_port_bow_fails():
    # at 40 s the TS bears atan2(-2, 12) = -9.5 deg: a 20 deg port turn then swings it to starboard
    # of the new heading, but it was on the port side of the course the alteration is measured from
    own, ts, e = _fast_crosser([(40, 0, 0.2), (160, -20, 0.2)])
    dp = ts.p[80] - own.p[80]
    assert math.degrees(math.atan2(dp[1], dp[0])) == pytest.approx(-9.46, abs=0.01)
    v = e.verdicts["17"]
    assert not v.passed and "17(c)" in v.reason
    assert v.time == pytest.approx(41.5)


@pytest.mark.parametrize("speed", [0.14, 0.26])
def test_rule17_speed_change_before_she_may_act_fails(speed):
    # 30 % slower / faster from 30 s at 0.004 m/s a sample: 26 % off (> 25 %) at 36.5 s
    e = _stand_on([(30, 0, 0.2), (270, 0, speed)])
    v = e.verdicts["17"]
    assert not v.passed and "did not keep her speed" in v.reason and "30 %" in v.reason
    assert v.time == pytest.approx(36.5)


# ----------------------------------------------------------------------------------------------
# precedence: giving way waives standing on
# ----------------------------------------------------------------------------------------------


def _precedence(with_give_way: bool):
    # A: give_way_ts (onset 20 s); B: from port, East at 0.1 m/s from (18, -10), onset 3 s, CPA 0.9 m,
    # so the OS may act for B only long after it turns 40 deg to starboard at 22 s for A.
    own = legs([(22, 0, 0.2), (178, 40, 0.2)])
    b = line(own.t, (18.0, -10.0), 90, 0.1)
    ships = [give_way_ts(own.t), b] if with_give_way else [b]
    return evaluate(own, ships)


def test_precedence_give_way_waives_stand_on():
    ev = _precedence(with_give_way=True)
    a, b = (next(e for e in ev.encounters if e.ship == m) for m in (0, 1))
    assert a.type == "crossing-give-way" and b.type == "crossing-stand-on"
    assert b.t_start < a.t_start == pytest.approx(20.0)
    assert b.waived == ((a.t_start, a.t_cpa),) and a.waived == ()
    assert b.waived[0][0] < 23.5 < b.waived[0][1]                        # the turn lies inside the waiver
    assert b.verdicts["17"].passed
    assert ev.compliant


def test_precedence_same_turn_without_give_way_fails():
    e = only(_precedence(with_give_way=False))
    v = e.verdicts["17"]
    assert e.waived == ()
    assert not v.passed and "17(a)(i)" in v.reason and v.time == pytest.approx(23.5)


# ----------------------------------------------------------------------------------------------
# the Evaluation API
# ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def mixed():
    """The OS holds on: TS0 head-on, 1 m East (collision; Rules 8, 14, 16 fail), TS1 crossing from
    port (the OS stands on: Rule 17 passes), TS2 far to the East (no encounter)."""
    own = straight()
    ships = [head_on_ts(own.t, 1.0), stand_on_ts(own.t), line(own.t, (40.0, 30.0), 180, 0.2)]
    return evaluate(own, ships)


def test_evaluation_rule_verdicts(mixed):
    rv = mixed.rule_verdicts()
    assert tuple(rv) == RULES
    assert rv["13"] is None and rv["15"] is None                         # never applied
    assert rv["17"].passed
    assert not rv["14"].passed and not rv["8"].passed and not rv["16"].passed
    assert rv["safety"] is mixed.safety[0] and "collision" in rv["safety"].reason
    assert [v.passed for v in mixed.safety] == [False, True, True]
    assert not mixed.compliant


def test_evaluation_failures(mixed):
    assert sorted((m, v.rule) for m, v in mixed.failures()) == [(0, "14"), (0, "16"), (0, "8"), (0, "safety")]
    assert all(not v.passed and v.time is not None for _, v in mixed.failures())


def test_evaluation_encounters_in_order_of_onset(mixed):
    assert [(e.ship, e.type) for e in mixed.encounters] == [(1, "crossing-stand-on"), (0, "head-on")]
    assert [e.t_start for e in mixed.encounters] == pytest.approx([20.0, 50.5])
    assert not mixed.encounters[1].compliant and mixed.encounters[0].compliant


def test_evaluation_as_dict_is_json(mixed):
    d = json.loads(json.dumps(mixed.as_dict(), allow_nan=False))
    assert d["compliant"] is False and d["collisions"] == [0]
    assert len(d["encounters"]) == 2 and len(d["safety"]) == 3
    assert d["rules"]["13"] is None and d["rules"]["14"]["passed"] is False
    assert d["encounters"][1]["verdicts"]["14"]["time"] == pytest.approx(100.0, abs=DT)
    assert d["min_distance"][0] == pytest.approx(1.0)


def test_evaluation_table(mixed):
    lines = mixed.table().splitlines()
    assert len(lines) == 2 + len(mixed.encounters)
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    assert head[4:] == ["safety", "R8", "R13", "R14", "R15", "R16", "R17"]
    rows = [dict(zip(head, (c.strip() for c in ln.strip("|").split("|")))) for ln in lines[2:]]
    assert all(len(r) == 4 + len(RULES) for r in rows)
    stand, head_on = rows
    assert (stand["TS"], stand["type"], stand["R17"], stand["R14"], stand["safety"]) == (
        "1", "crossing-stand-on", "pass", "-", "pass")
    assert (head_on["TS"], head_on["R14"], head_on["R8"], head_on["R13"], head_on["safety"]) == (
        "0", "FAIL", "FAIL", "-", "FAIL")


def test_evaluation_summary(mixed):
    lines = mixed.summary().splitlines()
    assert lines[0].startswith("compliant: NO; 2 encounter(s)")
    assert sum(ln.lstrip().startswith("TS ") for ln in lines) == 2
    fails = [ln for ln in lines if "FAIL" in ln]
    assert len(fails) == 4 and any("FAIL TS 0 rule 14 at t = 100" in ln for ln in fails)


def test_evaluation_compliant_run_has_no_failures():
    own = legs([(55, 0, 0.2), (145, 35, 0.2)])
    ev = evaluate(own, [head_on_ts(own.t)])
    assert ev.compliant and ev.failures() == []
    assert ev.summary().startswith("compliant: yes; 1 encounter(s)") and "FAIL" not in ev.summary()


# ----------------------------------------------------------------------------------------------
# a real run
# ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def head_on_run():
    from cse1.systems.runner import run

    return run("head_on", vessel="kinematic")


def test_evaluate_run_head_on(head_on_run):
    log = head_on_run
    ev = evaluate_run(log)
    e = only(ev)
    assert e.type == "head-on" and e.verdicts["14"].passed
    assert ev.compliant
    # the safety minimum is the interpolated one: at most the sampled minimum, and close to it
    sampled = np.hypot(*(log.ts[:, 0, :2] - log.eta[:, :2]).T).min()
    assert sampled - 0.05 <= ev.min_distance[0] <= sampled


def test_evaluate_run_rejects_other_objects():
    with pytest.raises(ParameterError, match="RunLog"):
        evaluate_run(object())


# ----------------------------------------------------------------------------------------------
# bad input
# ----------------------------------------------------------------------------------------------


def _track(**changes):
    kw = dict(t=np.arange(5.0), p=np.zeros((5, 2)), psi=np.zeros(5))
    kw.update(changes)
    return Track(**kw)


@pytest.mark.parametrize("changes, error, message", [
    (dict(t=[0.0, 1.0, 1.0, 2.0, 3.0]), ParameterError, r"increase strictly; t\[1\] = 1\.0, t\[2\] = 1\.0"),
    (dict(t=[0.0, 2.0, 1.0, 3.0, 4.0]), ParameterError, r"t\[1\] = 2\.0"),
    (dict(t=[0.0]), ShapeError, "at least 2 samples, got 1"),
    (dict(p=[[0, 0], [1, 0], [np.nan, 0], [3, 0], [4, 0]]), NonFiniteError, "p must be finite.*index 2"),
    (dict(psi=[0, 0, 0, np.inf, 0]), NonFiniteError, "psi must be finite.*index 3"),
    (dict(p=np.zeros((5, 3))), ShapeError, r"p must have shape \(5, 2\), got \(5, 3\)"),
    (dict(psi=np.zeros(4)), ShapeError, r"psi must have shape \(5,\), got \(4,\)"),
    (dict(v=np.zeros((5,))), ShapeError, r"v must have shape \(5, 2\), got \(5,\)"),
    (dict(p="abc"), ShapeError, "numeric array.*str"),
    (dict(radius=-0.5), ParameterError, "radius.*-0.5"),
])
def test_bad_track(changes, error, message):
    with pytest.raises(error, match=message):
        _track(**changes)


def test_bad_ships_and_safe_distance():
    own = straight(20.0)
    ts = line(own.t, (10.0, 0.0), 180, 0.2)
    with pytest.raises(ParameterError, match=r"ships\[1\].*dict"):
        evaluate(own, [ts, {"p": 1}])
    with pytest.raises(ParameterError, match="own.*ndarray"):
        evaluate(own.p, [ts])
    with pytest.raises(ShapeError, match="one per TS.*got 3"):
        evaluate(own, [ts, ts], safe_distance=[1.0, 2.0, 3.0])
    with pytest.raises(ParameterError, match=r"safe_distance\[1\].*-2.0"):
        evaluate(own, [ts, ts], safe_distance=[1.0, -2.0])
    with pytest.raises(ParameterError, match="params.*dict"):
        evaluate(own, [ts], params={"risk_distance": 5.0})


@pytest.mark.parametrize("changes, error, message", [
    (dict(risk_distance=-1.0), ParameterError, "risk_distance must be positive, got -1.0"),
    (dict(act_tcpa=0.0), ParameterError, "act_tcpa must be positive, got 0.0"),
    (dict(doubt_margin=-0.1), ParameterError, "doubt_margin must be non-negative, got -0.1"),
    (dict(apparent_speed=1.5), ParameterError, r"apparent_speed must lie in \(0, 1\], got 1.5"),
    (dict(early_fraction=2.0), ParameterError, "early_fraction.*2.0"),
    (dict(head_on_sector=1.5), ParameterError, "head_on_sector.*1.5"),
    (dict(overtaking_sector=3.1), ParameterError, "overtaking_sector.*3.1"),
    (dict(tcpa_max=float("nan")), NonFiniteError, "tcpa_max must be finite, got nan"),
])
def test_bad_params(changes, error, message):
    with pytest.raises(error, match=message):
        ComplianceParams(**changes)
    with pytest.raises(error, match=message):
        ComplianceParams().replace(**changes)


def test_params_change_the_verdicts():
    # the same 20 deg alteration is readily apparent once apparent_course is 15 deg
    own = legs([(55, 0, 0.2), (145, 20, 0.2)])
    ships = [head_on_ts(own.t)]
    assert not only(evaluate(own, ships)).verdicts["8"].passed
    assert only(evaluate(own, ships, params=ComplianceParams(apparent_course=D(15)))).verdicts["8"].passed
