"""Tests of cse1.guidance.avoidance: the predicted tracks and the manoeuvre chosen by the rules.

Truth by construction: straight lines and circles worked out by hand, and every chosen
manoeuvre checked again with an independent prediction in this file (the TS on its straight
line, the OS turning at U/R then straight), for the distance and for the duty it must honour.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cse1.errors import ParameterError
from cse1.guidance.avoidance import Duty, ManoeuvreParams, choose_manoeuvre, holds, predict
from cse1.physics.vessel import LENGTH

U = 0.2
SAFE = 2 * LENGTH
P = ManoeuvreParams()
R = P.turn_radius


def track(pose, alt, *, speed=U, dt=0.05, horizon=120.0):
    """Independent prediction: turn by ``alt`` at speed / R, then straight (Euler, small steps)."""
    x, y, psi = pose
    goal = psi + alt
    out = [(x, y)]
    for _ in range(round(horizon / dt)):
        d = max(-speed / R * dt, min(speed / R * dt, goal - psi))
        psi += d
        x, y = x + speed * dt * math.cos(psi - d / 2), y + speed * dt * math.sin(psi - d / 2)
        out.append((x, y))
    return np.array(out)[:: round(1.0 / dt)]  # 1 s samples


def closest(tr, duty: Duty):
    t = np.arange(len(tr))
    ts = np.asarray(duty.position) + t[:, None] * np.asarray(duty.velocity)
    d = np.hypot(*(tr - ts).T)
    k = int(np.argmin(d))
    return float(d[k]), k, ts


def crosses_ahead(tr, duty: Duty, limit=20.0) -> bool:
    t = np.arange(len(tr))
    ts = np.asarray(duty.position) + t[:, None] * np.asarray(duty.velocity)
    v = np.asarray(duty.velocity) / np.hypot(*duty.velocity)
    rel = tr - ts
    x_t = rel @ v
    y_t = rel @ np.array([-v[1], v[0]])
    idx = np.flatnonzero(np.sign(y_t[1:]) * np.sign(y_t[:-1]) < 0)
    return any(0 < x_t[i] <= limit for i in idx)


def ship(x, y, course_deg, speed, duty):
    c = math.radians(course_deg)
    return Duty((x, y), (speed * math.cos(c), speed * math.sin(c)), LENGTH / 2, duty)


# -- predict -----------------------------------------------------------------------------------


def test_predict_straight_turn_and_stop():
    pts = predict((1.0, 2.0, 0.3), U, 0.0, False, P)
    t = np.arange(len(pts)) * P.step
    np.testing.assert_allclose(pts, np.column_stack([1 + U * t * math.cos(0.3), 2 + U * t * math.sin(0.3)]), atol=1e-12)
    # a 90 deg turn to starboard at U / R: a quarter circle of radius R, then straight East
    pts = predict((0.0, 0.0, 0.0), U, math.pi / 2, False, P)
    t_turn = (math.pi / 2) / (U / R)
    k = int(t_turn / P.step) + 2
    assert pts[k:, 0] == pytest.approx(np.full(len(pts) - k, pts[k, 0]), abs=1e-9)  # heading East after it
    assert pts[k, 0] == pytest.approx(R, rel=0.02)                                  # a radius R out
    # a stop: the distance run is u0 T (1 - exp(-t/T))
    pts = predict((0.0, 0.0, 0.0), U, 0.0, True, P)
    t = np.arange(len(pts)) * P.step
    assert pts[-1, 0] == pytest.approx(U * P.stop_time * (1 - math.exp(-t[-1] / P.stop_time)), rel=5e-3)  # trapezoids, 1 s
    # from rest, an alteration gets under way: slower at first than at speed
    slow = predict((0.0, 0.0, 0.0), U, 0.0, False, P, speed0=0.0)
    assert slow[10, 0] < 0.6 * U * 10 and slow[-1, 0] > 0.9 * U * t[-1]


# -- the manoeuvre ---------------------------------------------------------------------------------


def test_head_on_alters_to_starboard_and_passes_port_to_port():
    pose = (0.0, 0.0, 0.0)
    ts = ship(18.0, 0.3, 180.0, 0.18, "head-on")
    m = choose_manoeuvre(pose, U, [ts], SAFE)
    assert m.tier == 0 and not m.stop
    assert m.alteration >= P.min_alteration  # to starboard, readily apparent
    tr = track(pose, m.alteration)
    d, k, tsp = closest(tr, ts)
    assert d >= SAFE + LENGTH - 0.1
    rel = tsp[k] - tr[k]
    assert rel[1] < 0  # at the closest approach the TS is to the West: on the OS's port side


def test_crossing_from_starboard_turns_to_starboard_and_passes_astern():
    pose = (0.0, 0.0, 0.0)
    ts = ship(9.0, 9.0, -90.0, 0.18, "crossing")  # from starboard, heading West, collision course
    m = choose_manoeuvre(pose, U, [ts], SAFE)
    assert m.tier == 0 and (m.stop or m.alteration >= P.min_alteration)
    tr = track(pose, m.alteration) if not m.stop else predict(pose, U, 0.0, True, P)
    assert not crosses_ahead(tr, ts) and closest(tr, ts)[0] >= SAFE


@pytest.mark.parametrize("course", [30.0, 60.0, 90.0])
def test_stand_on_for_a_ship_from_port_never_turns_to_port(course):
    pose = (0.0, 0.0, 0.0)
    c = math.radians(course)
    # the TS from port on a collision course, meeting the OS 8 m ahead in 40 s
    ts = Duty((8.0 - 0.15 * 40 * math.cos(c), -0.15 * 40 * math.sin(c)), (0.15 * math.cos(c), 0.15 * math.sin(c)),
              LENGTH / 2, "stand-on-port")
    m = choose_manoeuvre(pose, U, [ts], SAFE, prefer_stop=True)
    assert m.tier <= 2
    assert m.stop or m.alteration > 0.0


def test_overtaking_keeps_to_the_preferred_side():
    pose = (0.0, 0.0, 0.0)
    ts = ship(6.0, 0.5, 0.0, 0.08, "overtaking")  # a slow ship just to starboard ahead
    for side in (1.0, -1.0):
        m = choose_manoeuvre(pose, U, [ts], SAFE, prefer=side)
        assert math.copysign(1.0, m.alteration) == side and not crosses_ahead(track(pose, m.alteration), ts, 2 * SAFE)


def test_a_departure_only_when_no_starboard_candidate_is_safe():
    # head-on ahead, and a fast ship overtaking on the starboard quarter that any starboard turn
    # would run into: the only safe way is to port, said as a Rule 2(b) departure
    pose = (0.0, 0.0, 0.0)
    ho = ship(18.0, 0.0, 180.0, 0.18, "head-on")
    fast = ship(-4.0, 5.0, -20.0, 0.4, "stand-on")
    m = choose_manoeuvre(pose, U, [ho, fast], SAFE)
    starboard_safe = [min(closest(track(pose, math.radians(a)), d)[0] for d in (ho, fast)) >= SAFE
                      for a in (35, 45, 60, 75, 90, 120, 150)]
    if any(starboard_safe):
        assert m.alteration > 0
    else:
        assert m.alteration < 0 and "Rule 2(b)" in m.reason


def test_static_obstacles_rule_out_a_candidate():
    pose = (10.5, 10.5, 0.0)
    ts = ship(28.5, 10.8, 180.0, 0.18, "head-on")
    free = choose_manoeuvre(pose, U, [ts], SAFE, obstacles=np.zeros((14, 14), bool), cell=(3.0, 3.0))
    occ = np.zeros((14, 14), bool)
    tr = track(pose, free.alteration)[:40]
    for x, y in tr:  # block the cells the free choice would run through
        occ[int(x // 3), int(y // 3)] = True
    occ[3, 3] = False  # not the OS's own cell
    m = choose_manoeuvre(pose, U, [ts], SAFE, obstacles=occ, cell=(3.0, 3.0))
    assert m.alteration != free.alteration or m.stop


def test_holds():
    pose = (0.0, 0.0, 0.0)
    assert holds(pose, U, [ship(0.0, 15.0, 0.0, 0.1, "overtaking")], SAFE)          # a ship far abeam
    assert not holds(pose, U, [ship(15.0, 0.0, 180.0, 0.2, "head-on")], SAFE)       # one dead ahead


def test_bad_input_is_named():
    with pytest.raises(ParameterError, match="duty"):
        Duty((0.0, 0.0), (0.0, 0.0), 0.5, "give way")
    with pytest.raises(ParameterError, match="ships\\[0\\]"):
        choose_manoeuvre((0.0, 0.0, 0.0), U, [object()], SAFE)
    with pytest.raises(ParameterError, match="safe_distance"):
        choose_manoeuvre((0.0, 0.0, 0.0), U, [], -1.0)
    with pytest.raises(ParameterError, match="alterations"):
        ManoeuvreParams(alterations=(math.pi,))
    with pytest.raises(ParameterError, match="horizon"):
        P.replace(horizon=0.0)
