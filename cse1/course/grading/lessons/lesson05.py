"""Graded tests of lesson 05 — Replanning in a moving world (thesis 4.2.1, 5.4, 6.4.2-6.4.3).

The student's functions (``course/solutions/05_replanning.ipynb``):
``cross_track_error(p, p_k, p_k1) -> (s, e)`` (5.4.2); ``los_heading(p, p_k, p_k1, lookahead)``
(5.4.1); ``next_waypoint_index(p, waypoints, k, origin, r)``, waypoint switching by the circle
of acceptance (5.4.3) or the pass rule; ``should_replan(...) -> (bool, str)``, the replan
trigger with its reasons in priority order. Independent truth only: hand values, the geometric
construction of the lookahead point, reconstruction of p from (s, e), the switching rule and
priority table written out here, and a closed loop on a unicycle integrated here; nothing from
``cse1.guidance.los`` or ``cse1.guidance.planner``. What each test checks and how wrong
versions fail: ``docs/course.md``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from cse1.course.grading import answers, graded
from cse1.course.grading.answers import floats as _a
from cse1.course.grading.answers import fmt
from cse1.course.grading.answers import wrap as _wrap

TOL = 1e-9
PI = math.pi
LABELS = ("HO", "GW", "SO", "OTp", "OTs", "none")
REGION_RULES = ("HO", "GW", "OTp", "OTs")




def _fmt(v) -> str:
    return fmt(v, 4)


def _truth_se(p, a, b) -> tuple[float, float]:
    d = b - a
    L = math.hypot(*d)
    t = d / L
    n = np.array([-t[1], t[0]])          # starboard normal: East of a North-going segment
    return float((p - a) @ t), float((p - a) @ n)


# --------------------------------------------------------------------------------------------
# Exercise A: along- and cross-track distances (5.4.2)
# --------------------------------------------------------------------------------------------

def _se_diagnose(got, want, L) -> str:
    s, e = want
    close = lambda u, v: abs(u[0] - v[0]) < 1e-6 and abs(u[1] - v[1]) < 1e-6  # noqa: E731
    if close(got, (s, -e)):
        return (" The sign of e is flipped: e > 0 when the boat is to starboard of the direction of travel "
                "(East of a North-going segment), e = -sin(psi_p) dx + cos(psi_p) dy.")
    if close(got, (e, s)) or close(got, (-e, s)):
        return " s and e are swapped: s is along the segment (its first component), e across it."
    if close(got, (s * L, e * L)):
        return " Divide by the segment length: R_p(psi_p) has cos(psi_p) and sin(psi_p), a unit tangent."
    if close(got, (s - L, e)) or close(got, (L - s, e)) or close(got, (L - s, -e)):
        return " s is measured from p_k (the start of the segment, (5.4.2) uses p - p_k), not from p_k1."
    return " Remember x is North and y East: psi_p = atan2(dy_East, dx_North)."


@graded(points=2, timeout=10.0, function="cross_track_error",
        hint="(5.4.2): with (dx, dy) = p - p_k and psi_p = atan2(dy_seg, dx_seg): s = cos(psi_p) dx + sin(psi_p) dy, "
             "e = -sin(psi_p) dx + cos(psi_p) dy; e > 0 East of a North-going segment, South of an East-going one")
def test_cross_track_by_hand(ns):
    """Segments going North, East, South, West and diagonally; points on either side, before and past the ends."""
    f = ns["cross_track_error"]
    cases = [
        # p, p_k, p_k1, (s, e)
        ((3.0, 2.0), (0.0, 0.0), (10.0, 0.0), (3.0, 2.0)),     # North-going: East is starboard
        ((3.0, -2.0), (0.0, 0.0), (10.0, 0.0), (3.0, -2.0)),   # West of it: port
        ((-1.0, 0.0), (0.0, 0.0), (10.0, 0.0), (-1.0, 0.0)),   # before the start: s < 0
        ((12.0, 1.0), (0.0, 0.0), (10.0, 0.0), (12.0, 1.0)),   # past the end: s > L
        ((-2.0, 4.0), (0.0, 0.0), (0.0, 10.0), (4.0, 2.0)),    # East-going: South is starboard
        ((1.0, 4.0), (0.0, 0.0), (0.0, 10.0), (4.0, -1.0)),
        ((2.0, 3.0), (5.0, 5.0), (-5.0, 5.0), (3.0, 2.0)),     # South-going: West is starboard
        ((1.0, 7.0), (0.0, 10.0), (0.0, 0.0), (3.0, 1.0)),     # West-going: North is starboard
        ((0.4, 2.2), (0.0, 0.0), (3.0, 4.0), (2.0, 1.0)),      # diagonal, length 5
        ((4.0, -3.0), (0.0, 0.0), (3.0, 4.0), (0.0, -5.0)),
        ((8.0, 0.0), (10.0, -5.0), (10.0, 5.0), (5.0, 2.0)),   # segment not starting at the origin
    ]
    for p, a, b, want in cases:
        call = f"cross_track_error({_fmt(p)}, {_fmt(a)}, {_fmt(b)})"
        got = answers.numbers(f(_a(p), _a(a), _a(b)), ("s", "e"), call)
        ok = abs(got[0] - want[0]) < TOL and abs(got[1] - want[1]) < TOL
        assert ok, (f"{call} should be (s, e) = ({want[0]:.4g}, {want[1]:.4g}), got ({got[0]:.4g}, {got[1]:.4g})."
                    + _se_diagnose(got, want, math.hypot(b[0] - a[0], b[1] - a[1])))


@graded(points=1, timeout=10.0, function="cross_track_error",
        hint="p = p_k + s t + e n, with t the unit tangent of the segment and n = (-t_y, t_x) the unit normal to starboard")
def test_cross_track_reconstructs_the_point(ns):
    """Random segments of any length and direction: p = p_k + s t + e n must give back p."""
    f = ns["cross_track_error"]
    rng = np.random.default_rng(505)
    for _ in range(200):
        a = rng.uniform(-30, 30, 2)
        L = rng.uniform(0.2, 25.0)
        psi = rng.uniform(-PI, PI)
        t = np.array([math.cos(psi), math.sin(psi)])
        n = np.array([-t[1], t[0]])
        b = a + L * t
        s, e = rng.uniform(-10, 35), rng.uniform(-8, 8)
        p = a + s * t + e * n
        call = f"cross_track_error({_fmt(p)}, {_fmt(a)}, {_fmt(b)})"
        got = answers.numbers(f(p.copy(), a.copy(), b.copy()), ("s", "e"), call)
        assert abs(got[0] - s) < 1e-7 and abs(got[1] - e) < 1e-7, (
            f"{call}: the point lies s = {s:.4f} m along the segment (length {L:.3f} m) from p_k and e = {e:.4f} m "
            f"to {'starboard' if e > 0 else 'port'}, got (s, e) = ({got[0]:.4f}, {got[1]:.4f})." + _se_diagnose(got, (s, e), L))


# --------------------------------------------------------------------------------------------
# Exercise A: the LOS heading (5.4.1)
# --------------------------------------------------------------------------------------------

def _los_diagnose(got, p, a, b, delta) -> str:
    d = b - a
    psi_p = math.atan2(d[1], d[0])
    s, e = _truth_se(p, a, b)
    want = _wrap(psi_p + math.atan(-e / delta))
    if abs(want + PI) < 1e-9 and abs(got - PI) < 1e-9:
        return (" +pi and -pi are the same heading, but the convention is [-pi, pi): return -pi "
                "(atan2(sin a, cos a) gives (-pi, pi]; (a + pi) % (2 pi) - pi gives [-pi, pi)).")
    if abs(got - (psi_p + math.atan(-e / delta))) < 1e-9 and abs(got - want) > 1e-9:
        return (" The value is right but not wrapped: return psi_d in [-pi, pi), e.g. (a + pi) % (2 pi) - pi.")
    if abs(_wrap(got - (psi_p + math.atan(e / delta)))) < 1e-9:
        return (" The correction has the wrong sign: psi_r = atan(-e / Delta), so a boat to starboard (e > 0) "
                "turns to port (psi_d < psi_p), back onto the path.")
    if abs(_wrap(got - _wrap(math.atan2(d[0], d[1]) + math.atan(-e / delta)))) < 1e-9:
        return " psi_p = atan2(dy_East, dx_North): East first (heading 0 is North, pi/2 East)."
    if d[0] != 0 and abs(_wrap(got - (math.atan(d[1] / d[0]) + math.atan(-e / delta)))) < 1e-9:
        return " atan(dy/dx) loses the quadrant (a South-going segment looks North-going): use atan2(dy, dx)."
    for other in (3.0, 1.0):
        if other != delta and abs(_wrap(got - (psi_p + math.atan(-e / other)))) < 1e-9:
            return f" Use the lookahead given (Delta = {delta:g} m), not {other:g}."
    if abs(_wrap(got - (psi_p + math.atan(-e * delta)))) < 1e-9:
        return " k_p = 1 / Delta: psi_r = atan(-e / Delta), not atan(-e * Delta)."
    return ""


def _los(ns, p, a, b, delta) -> float:
    call = f"los_heading({_fmt(p)}, {_fmt(a)}, {_fmt(b)}, {delta:g})"
    return answers.number(ns["los_heading"](_a(p), _a(a), _a(b), delta), call), call


@graded(points=2, timeout=10.0, function="los_heading",
        hint="psi_d = psi_p + atan(-e / Delta) with psi_p = atan2(dy_East, dx_North) of the segment, then wrapped to "
             "[-pi, pi) with (a + pi) % (2 pi) - pi: a South-going path on the line gives -pi")
def test_los_heading_by_hand(ns):
    """On the path, e = +-Delta (45 deg back), e = +-sqrt(3) Delta (60 deg), all four directions, wrap at +-pi."""
    r3 = math.sqrt(3.0)
    cases = [
        # p, p_k, p_k1, Delta, psi_d
        ((4.0, 0.0), (0.0, 0.0), (10.0, 0.0), 3.0, 0.0),                   # on a North-going path
        ((4.0, 3.0), (0.0, 0.0), (10.0, 0.0), 3.0, -PI / 4),               # 3 m East (starboard): 45 deg to port
        ((4.0, -2.0), (0.0, 0.0), (10.0, 0.0), 2.0, PI / 4),               # 2 m West: 45 deg to starboard
        ((-4.0, 2.0), (0.0, 0.0), (0.0, 10.0), 4.0, PI / 4),               # 4 m South of an East-going path
        ((0.0, 5.0), (5.0, 5.0), (-5.0, 5.0), 3.0, -PI),                   # on a South-going path: -pi, not pi
        ((0.0, 5.0 - 2 * r3), (5.0, 5.0), (-5.0, 5.0), 2.0, 2 * PI / 3),   # West of it (starboard): pi - pi/3
        ((0.0, 5.0 + 2 * r3), (5.0, 5.0), (-5.0, 5.0), 2.0, -2 * PI / 3),  # East of it: pi + pi/3, wrapped
        ((-3.0, 5.0), (0.0, 10.0), (0.0, 0.0), 3.0, -PI / 4),              # West-going, 3 m South (port)
        ((1.0, 1.0), (1.0, 1.0), (4.0, 5.0), 1.5, math.atan2(4.0, 3.0)),   # at the start of a diagonal
    ]
    # a South-East-going diagonal with psi_r = +1 rad: psi_p + 1 > pi, so it must be wrapped
    a, b, delta = np.array([0.0, 0.0]), np.array([-3.0, 4.0]), 2.0
    t = (b - a) / 5.0
    p = a + 1.0 * t - delta * math.tan(1.0) * np.array([-t[1], t[0]])
    cases.append((tuple(p), tuple(a), tuple(b), delta, _wrap(math.atan2(4.0, -3.0) + 1.0)))
    for p, a, b, delta, want in cases:
        got, call = _los(ns, p, a, b, delta)
        assert -PI <= got < PI, (f"{call} returned {got:.6f} rad, outside [-pi, pi)."
                                 + _los_diagnose(got, _a(p), _a(a), _a(b), delta))
        assert abs(got - want) < TOL, (f"{call} should be {want:.6f} rad ({math.degrees(want):.2f} deg), got "
                                       f"{got:.6f} rad ({math.degrees(got):.2f} deg)."
                                       + _los_diagnose(got, _a(p), _a(a), _a(b), delta))


@graded(points=1, timeout=10.0, function="los_heading",
        hint="psi_d points from the boat at the lookahead point: the foot of the perpendicular from p on the line, "
             "moved Delta further along the segment (Fossen's construction, Fig. 5.4.1)")
def test_los_heading_aims_at_the_lookahead_point(ns):
    """Random cases: psi_d is the bearing from p to the point Delta ahead of p's foot point on the line."""
    rng = np.random.default_rng(5051)
    for _ in range(300):
        a = rng.uniform(-30, 30, 2)
        psi = rng.uniform(-PI, PI)
        L = rng.uniform(0.5, 30.0)
        t = np.array([math.cos(psi), math.sin(psi)])
        b = a + L * t
        p = a + rng.uniform(-10, 40) * t + rng.uniform(-15, 15) * np.array([-t[1], t[0]])
        delta = rng.uniform(0.5, 8.0)
        foot = a + ((p - a) @ t) * t
        aim = foot + delta * t
        want = _wrap(math.atan2(aim[1] - p[1], aim[0] - p[0]))
        got, call = _los(ns, tuple(p), tuple(a), tuple(b), delta)
        assert -PI <= got < PI, f"{call} returned {got:.6f} rad, outside [-pi, pi)." + _los_diagnose(got, p, a, b, delta)
        assert abs(_wrap(got - want)) < 1e-7 and (abs(got - want) < 1e-7 or abs(abs(want) - PI) < 1e-7), (
            f"{call}: the lookahead point is {_fmt(aim)} m, at the bearing {want:.6f} rad from the boat; got "
            f"{got:.6f} rad." + _los_diagnose(got, p, a, b, delta))


# --------------------------------------------------------------------------------------------
# Exercise B: the circle of acceptance and the pass rule
# --------------------------------------------------------------------------------------------

def _truth_next(p, wps, k, origin, r) -> int:
    n = len(wps)
    while k < n:
        a = origin if k == 0 else wps[k - 1]
        b = wps[k]
        d = b - a
        L = math.hypot(*d)
        if L < 1e-9 or (b[0] - p[0]) ** 2 + (b[1] - p[1]) ** 2 <= r * r or (p - a) @ d / L >= L:
            k += 1
            continue
        break
    return k


def _explain(p, wps, k0, origin, r, got, want) -> str:
    """Why the waypoint where the student's and the true k differ is (not) reached."""
    p, wps, origin = _a(p), _a(wps).reshape(-1, 2), _a(origin)
    i = min(got, want)
    if i >= len(wps) or i < k0:
        return ""
    a = origin if i == 0 else wps[i - 1]
    L = math.hypot(*(wps[i] - a))
    where = f"waypoint {i} {_fmt(wps[i])}, on its segment from {'the origin' if i == 0 else f'waypoint {i - 1}'} {_fmt(a)}"
    if L < 1e-9:
        return f" ({where}: a zero-length segment, reached at once.)"
    s, _ = _truth_se(p, a, wps[i])
    dist = math.hypot(*(wps[i] - p))
    if got > want:
        return (f" (It advanced too far: {where}, is {dist:.3f} m from the boat (r = {r:g} m) and s = {s:.3f} m < "
                f"L = {L:.3f} m, so it is not reached.)")
    return (f" ({where}: {dist:.3f} m from the boat (r = {r:g} m), s = {s:.3f} m, L = {L:.3f} m: reached, "
            f"{'inside the circle' if dist <= r else 'by the pass rule s >= L'}.)")


def _next(ns, p, wps, k, origin, r) -> tuple[int, str]:
    call = f"next_waypoint_index({_fmt(p)}, {[tuple(float(v) for v in w) for w in wps]}, {k}, {_fmt(origin)}, {r:g})"
    res = ns["next_waypoint_index"](_a(p), _a(wps).reshape(-1, 2), k, _a(origin), r)
    if isinstance(res, (bool, np.bool_)) or not isinstance(res, (int, np.integer)):
        raise AssertionError(f"{call} should return an int (the new k), got {type(res).__name__}: {res!r}")
    return int(res), call


@graded(points=2, timeout=10.0, function="next_waypoint_index",
        hint="loop while k < len(waypoints): the segment runs from origin (k = 0) or waypoints[k-1] to waypoints[k]; "
             "the waypoint is reached if |p - wp| <= r (the boundary counts) or s >= L (past it along its segment); "
             "a zero-length segment is reached at once; stop at the first waypoint not reached")
def test_next_waypoint_by_hand(ns):
    """Not yet, inside, on the circle, past along the segment (also far off it), s = L, several at once, k > 0, the end."""
    W = [(10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    O = (0.0, 0.0)
    cases = [
        # p, waypoints, k, origin, r, want, why
        ((5.0, 0.3), W, 0, O, 0.5, 0, "halfway along the first segment nothing is reached"),
        ((9.7, 0.1), W, 0, O, 0.5, 1, "0.32 m from waypoint 0 it is inside the circle of radius 0.5 m"),
        ((9.5, 0.0), W, 0, O, 0.5, 1, "exactly r = 0.5 m from waypoint 0 it is on the circle, and the boundary counts (<=)"),
        ((9.5, 0.0), W, 0, O, 0.49, 0, "0.5 m from waypoint 0 is outside a circle of r = 0.49 m, and s = 9.5 < L = 10"),
        ((10.3, 2.0), W, 0, O, 0.5, 1, "s = 10.3 m >= L = 10 m: past waypoint 0 along its segment (the pass rule), "
                                       "although 2 m from it"),
        ((15.0, 8.0), W, 0, O, 0.5, 1, "s = 15 m >= L = 10 m: the pass rule counts however far off the line the boat is"),
        ((10.0, -3.0), W, 0, O, 0.5, 1, "s = L = 10 m exactly: the pass rule counts s >= L"),
        ((9.99, -3.0), W, 0, O, 0.5, 0, "s = 9.99 m < L = 10 m and 3 m from waypoint 0: not reached"),
        ((3.0, 10.2), W, 1, O, 0.5, 2, "with k = 1 the segment is waypoint 0 -> waypoint 1 (not origin -> waypoint 1): "
                                       "s = 10.2 m >= 10 m"),
        ((0.2, 10.0), W, 2, O, 0.5, 3, "0.2 m from the last waypoint: all 3 reached, k = len(waypoints)"),
        ((4.0, 4.0), W, 3, O, 0.5, 3, "k = len(waypoints) (finished) stays"),
        ((10.0, 0.3), [(10.0, 0.0), (10.0, 0.2), (10.0, 0.4), (20.0, 0.0)], 0, O, 0.5, 3,
         "waypoints 0, 1 and 2 are all within 0.5 m: advance past every reached waypoint in one call"),
        ((13.0, 2.0), [(10.0, 0.0), (10.0, 0.0), (20.0, 0.0)], 1, O, 0.5, 2,
         "waypoint 1 repeats waypoint 0: a zero-length segment is reached at once (then 10 -> 20 m is not)"),
        ((8.0, 3.0), [(10.0, 0.0), (10.0, 0.0), (20.0, 0.0)], 1, O, 0.5, 2,
         "waypoint 1 repeats waypoint 0: its zero-length segment has no direction (no s to compare), it is reached "
         "at once, wherever the boat is"),
        ((4.0, -1.0), [(4.0, -1.0), (9.0, -1.0)], 0, (4.0, -1.0), 0.5, 1,
         "waypoint 0 equals the origin (zero length, and the boat is on it): reached; waypoint 1 is 5 m ahead"),
    ]
    for p, wps, k, origin, r, want, why in cases:
        got, call = _next(ns, p, wps, k, origin, r)
        assert got == want, f"{call} returned {got}, should be {want}: {why}.{_explain(p, wps, k, origin, r, got, want)}"


@graded(points=1, timeout=20.0, function="next_waypoint_index",
        hint="the result must be a fixed point: calling it again with the returned k changes nothing (every reached "
             "waypoint is passed in one call), and the waypoint at the returned k is neither in its circle nor passed")
def test_next_waypoint_random_paths(ns):
    """Random paths, positions and k: the switching rule of the lesson, and calling twice changes nothing."""
    rng = np.random.default_rng(5052)
    advanced = 0
    for _ in range(300):
        n = int(rng.integers(1, 6))
        origin = rng.uniform(0, 20, 2)
        lengths = rng.uniform(0.3, 6.0, n)
        headings = rng.uniform(-PI, PI, n)
        wps = origin + np.cumsum(lengths[:, None] * np.column_stack([np.cos(headings), np.sin(headings)]), axis=0)
        k = int(rng.integers(0, n + 1))
        centre = wps[min(k, n - 1)]
        p = centre + rng.uniform(-2.5, 2.5, 2)
        r = float(rng.choice([0.5, 1.0, 1.5]))
        want = _truth_next(p, wps, k, origin, r)
        got, call = _next(ns, p, wps, k, origin, r)
        assert got == want, (f"{call} returned {got}, should be {want} (a waypoint is reached when the boat is within "
                             f"r of it or s >= L along its segment; advance past all reached ones)."
                             + _explain(p, wps, k, origin, r, got, want))
        again, call2 = _next(ns, p, wps, got, origin, r)
        assert again == got, f"{call2} returned {again}: called again with the returned k = {got}, nothing should change"
        advanced += got > k
    assert advanced > 50


# --------------------------------------------------------------------------------------------
# Exercise C: the replan trigger
# --------------------------------------------------------------------------------------------

ORDER = ("no plan", "rules changed", "waypoint reached", "path blocked", "replan interval")


def _region(rules) -> tuple:
    return tuple(r if r in REGION_RULES else "none" for r in rules)


def _truth_replan(reached, blocked, now, at_plan, t, t_plan, interval) -> tuple[bool, str]:
    if t_plan is None:
        return True, "no plan"
    if _region(now) != _region(at_plan):
        return True, "rules changed"
    if reached:
        return True, "waypoint reached"
    if blocked:
        return True, "path blocked"
    if interval is not None and t - t_plan >= interval:
        return True, "replan interval"
    return False, "following"


def _replan(ns, *args) -> tuple[tuple[bool, str], str]:
    call = "should_replan(%s)" % ", ".join(repr(a) for a in args)
    res = ns["should_replan"](*args)
    flag, reason = answers.parts(res, ("bool", "reason"), call)
    if not isinstance(flag, (bool, np.bool_)):
        raise AssertionError(f"{call} should return (True or False, reason), got {res!r}")
    if not isinstance(reason, str):
        raise AssertionError(f"{call} should return a reason string second, got {res!r}")
    return (bool(flag), reason), call


@graded(points=1, timeout=10.0, function="should_replan",
        hint="check the triggers in the priority order no plan > rules changed > waypoint reached > path blocked > "
             "replan interval, and return the first that holds; the interval counts when t - t_plan >= interval "
             "(interval None: never); nothing holds: (False, 'following')")
def test_should_replan_priorities(ns):
    """All combinations of the triggers (so every priority is tested), the interval's boundary, and None."""
    ho, none = ("HO",), ("none",)
    for reached, blocked, changed, due in itertools.product((False, True), repeat=4):
        now = ho if changed else none
        for t_plan, interval in ((10.0, 2.5), (None, 2.5)):
            t = 12.5 if due else 11.0          # 12.5 - 10.0 = 2.5 = interval exactly: due
            args = (reached, blocked, now, none, t, t_plan, interval)
            want = _truth_replan(*args)
            got, call = _replan(ns, *args)
            if got != want:
                holding = [r for r, on in zip(ORDER, (t_plan is None, changed, reached, blocked, due)) if on]
                extra = (f" Triggers that hold: {', '.join(holding)}; the first in the order {' > '.join(ORDER)} "
                         "is the reason." if len(holding) > 1 else "")
                if due and not (t_plan is None or changed or reached or blocked) and not got[0]:
                    extra += " t - t_plan = 2.5 s = interval: the interval has passed (>=)."
                raise AssertionError(f"{call} returned {got}, should be {want}.{extra}")
    for t in (11.0, 1000.0):                   # no interval: never due
        args = (False, False, none, none, t, 10.0, None)
        got, call = _replan(ns, *args)
        assert got == (False, "following"), f"{call} returned {got}; with interval None there is no periodic replan"


@graded(points=1, timeout=10.0, function="should_replan",
        hint="only rules with an avoidance region shape the map (HO, GW, OTp, OTs): treat 'SO' like 'none' on both "
             "sides, then compare per TS; HO -> GW or OTp -> OTs is a change, SO <-> none is not")
def test_should_replan_rule_changes(ns):
    """Every pair of labels for one TS, and a few two-TS cases: stand-on and none changes do not count."""
    for before, now in itertools.product(LABELS, repeat=2):
        args = (False, False, (now,), (before,), 20.0, 19.0, None)
        want = _truth_replan(*args)
        got, call = _replan(ns, *args)
        if got != want:
            why = ("a stand-on or no rule gives no region (keep course and speed): the map did not change"
                   if not want[0] else f"'{before}' -> '{now}' changes the avoidance region")
            raise AssertionError(f"{call} returned {got}, should be {want}: {why}.")
    cases = [
        (("HO", "SO"), ("HO", "none"), False),
        (("GW", "SO"), ("HO", "SO"), True),
        (("SO", "SO"), ("none", "none"), False),
        (("none", "OTs"), ("none", "OTp"), True),
        (("SO", "GW"), ("none", "GW"), False),
        (("HO", "GW"), ("GW", "HO"), True),
    ]
    for now, before, changed in cases:
        args = (False, False, now, before, 20.0, 19.0, None)
        got, call = _replan(ns, *args)
        want = (True, "rules changed") if changed else (False, "following")
        assert got == want, f"{call} returned {got}, should be {want} (compare per TS, SO counts as none)."


# --------------------------------------------------------------------------------------------
# closed loop: the student's LOS steers a kinematic unicycle integrated here
# --------------------------------------------------------------------------------------------

PATH_ORIGIN = (0.0, 0.0)
PATH = ((25.0, 0.0), (25.0, 25.0), (5.0, 30.0), (0.0, 10.0))   # N, E, ~S (across +-pi), ~W


@graded(points=2, timeout=40.0, function=("los_heading", "next_waypoint_index"),
        hint="if the boat drifts away from the path, check the sign of psi_r (e > 0 to starboard must turn the boat to "
             "port); if it never moves on, check next_waypoint_index (the segment start for k > 0, the pass rule)")
def test_closed_loop_follows_the_path(ns):
    """Your LOS and switching steer a unicycle (U = 0.2 m/s, turn radius 2.37 m) started 4 m off a 4-leg path."""
    los, nxt = ns["los_heading"], ns["next_waypoint_index"]
    U, R, k_psi, dt, delta, r = 0.2, 2.368, 1.0, 0.1, 3.0, 0.5
    origin = np.array(PATH_ORIGIN)
    wps = np.array(PATH)
    x, y, psi = 0.0, 4.0, 0.0                 # 4 m East (starboard) of the North-going first leg
    k, t, T_max = 0, 0.0, 900.0
    switches = []
    worst = {}                                  # leg -> largest |e| once settled (s >= 12 m, before the end)
    e0_20s = None
    while k < len(wps) and t < T_max:
        p = np.array([x, y])
        k_new, call = _next(ns, p, wps, k, origin, r)
        if k_new != k:
            assert k_new == k + 1, (f"at t = {t:.1f} s, at {_fmt(p)} m, k jumped from {k} to {k_new}: on this path "
                                    "one waypoint is reached at a time")
            a = origin if k == 0 else wps[k - 1]
            s, _ = _truth_se(p, a, wps[k])
            L = math.hypot(*(wps[k] - a))
            dist = math.hypot(*(wps[k] - p))
            assert dist <= r + 1e-9 or s >= L - 1e-9, (
                f"at t = {t:.1f} s, at {_fmt(p)} m, waypoint {k} {_fmt(wps[k])} was counted as reached, but the boat "
                f"is {dist:.3f} m from it (r = {r} m) and s = {s:.3f} m < L = {L:.3f} m")
            switches.append((t, k))
            k = k_new
            if k == len(wps):
                break
        a = origin if k == 0 else wps[k - 1]
        b = wps[k]
        s, e = _truth_se(p, a, b)
        if e0_20s is None and t >= 20.0:
            e0_20s = e
        L = math.hypot(*(b - a))
        if 12.0 <= s <= L - 1.0:
            worst[k] = max(worst.get(k, 0.0), abs(e))
        psi_d = answers.number(los(p.copy(), np.array(a, dtype=float), np.array(b, dtype=float), delta),
                              f"los_heading({_fmt(p)}, {_fmt(a)}, {_fmt(b)}, {delta})")
        rate = max(-U / R, min(U / R, k_psi * _wrap(psi_d - psi)))
        h = 0.5 * rate * dt
        x += U * dt * math.cos(psi + h)
        y += U * dt * math.sin(psi + h)
        psi += rate * dt
        t += dt
        if abs(e) > 30.0:
            raise AssertionError(f"the boat left the path: at t = {t:.0f} s it is {e:.1f} m from leg {k} "
                                 f"({_fmt(a)} -> {_fmt(b)}); the LOS correction should steer it back, not away")
    assert e0_20s is not None and abs(e0_20s) < 4.0, (
        f"started 4 m to starboard of the first leg, after 20 s the boat is {e0_20s} m off it: it should be closing in")
    assert k == len(wps), (f"after {T_max:.0f} s only {k} of {len(wps)} waypoints were reached (the boat is at "
                           f"{_fmt((x, y))} m, heading for waypoint {k} {_fmt(wps[min(k, len(wps) - 1)])})")
    for leg in range(len(wps)):
        assert leg in worst, f"the boat never sailed the settled middle of leg {leg}"
        assert worst[leg] < 0.25, (
            f"on leg {leg} ({_fmt(origin if leg == 0 else wps[leg - 1])} -> {_fmt(wps[leg])}), 12 m and more after its "
            f"start, the cross-track error was up to {worst[leg]:.3f} m; with Delta = 3 m it decays like exp(-s / Delta) "
            "and should be below 0.25 m")
