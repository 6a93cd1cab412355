"""Graded tests of lesson 10 — Judging a collision-avoidance system (COLREGs from trajectories).

The student's functions (``course/solutions/10_judging_collision_avoidance.ipynb``):
``cpa_tcpa(p_os, v_os, p_ts, v_ts) -> (dcpa, tcpa)``, broadcasting over (..., 2) arrays;
``rule17_keeps_course(t, psi, t_onset, t_act, tolerance) -> (passed, t_fail)``, the course half
of Rule 17(a)(i); ``wilson_interval(k, n, z=1.96) -> (lo, hi)``. Independent truth only: CPAs
worked out by hand, scenes built by construction, invariants (turning, moving, mirroring,
swapping, reversing time, scaling speeds), headings built from ramps, Wilson bounds in closed
form and the score equation; nothing from ``cse1.systems.compliance`` or ``cse1.systems.sweep``.
What each test checks and how wrong versions fail: ``docs/course.md``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from cse1.course.grading import answers, graded
from cse1.course.grading.answers import fmt

PI = math.pi
DEG = PI / 180.0
Z95 = 1.96                         # the 97.5 % quantile of the standard normal, as the lesson rounds it


def _fmt(v) -> str:
    return fmt(v, 6)


# --------------------------------------------------------------------------------------------
# Exercise A: CPA and TCPA
# --------------------------------------------------------------------------------------------

def _call(p_os, v_os, p_ts, v_ts) -> str:
    return f"cpa_tcpa({_fmt(p_os)}, {_fmt(v_os)}, {_fmt(p_ts)}, {_fmt(v_ts)})"


def _cpa(ns, p_os, v_os, p_ts, v_ts) -> tuple[float, float, str]:
    args = [np.array(a, dtype=float) for a in (p_os, v_os, p_ts, v_ts)]
    call = _call(*args)
    d, t = answers.numbers(ns["cpa_tcpa"](*args), ("dcpa", "tcpa"), call)
    return d, t, call


def _cpa_diagnose(case, got) -> str:
    """A hint for the usual slips, from the case's own numbers."""
    p_os, v_os, p_ts, v_ts = (np.array(a, dtype=float) for a in case)
    dp, dv = p_ts - p_os, v_ts - v_os
    vv, dot = float(dv @ dv), float(dp @ dv)
    if vv == 0.0:
        return (" The relative velocity is zero: the range never changes, so tcpa = 0 and dcpa = |dp| (guard the "
                "division by |dv|^2).")
    t = -dot / vv
    d_true = float(np.linalg.norm(dp + max(t, 0.0) * dv))
    close = lambda a, b: abs(a - b) < 1e-6 * max(1.0, abs(b))
    gd, gt = got
    if close(gd, t) and close(gt, d_true) and not close(t, d_true):
        return " dcpa and tcpa are swapped: return (dcpa, tcpa), the distance first."
    if close(gt, -t) and not close(t, 0.0):
        return (" tcpa has the wrong sign: the range is smallest at t = -dp.dv / |dv|^2 (dp.dv < 0 while the ships "
                "close), with dp = p_ts - p_os and dv = v_ts - v_os taken the same way round.")
    if close(gt, -dot / math.sqrt(vv)):
        return " tcpa divides by |dv|; the minimum of |dp + t dv|^2 is at t = -dp.dv / |dv|^2."
    if t < 0 and close(gt, 0.0):
        return (" The CPA is past here (the range is opening): tcpa is negative, -dp.dv / |dv|^2; only dcpa uses "
                "max(tcpa, 0).")
    if t < 0 and close(gd, float(np.linalg.norm(dp + t * dv))):
        return (" The CPA is past (tcpa < 0): the closest the ships will still come is the present range |dp|, so "
                "dcpa = |dp + max(tcpa, 0) dv|; yours is the distance at a CPA in the past.")
    if close(gd, float(np.linalg.norm(dp))) and not close(d_true, float(np.linalg.norm(dp))):
        return " dcpa is the present range |dp|; it is the range at the CPA, |dp + tcpa dv|."
    if close(gd, d_true ** 2) and not close(d_true, d_true ** 2):
        return " dcpa looks squared: take the square root of |dp + tcpa dv|^2."
    return ""


# (p_os, v_os, p_ts, v_ts) -> (dcpa, tcpa), each worked out by hand
_HAND = [
    # head-on, 5 m abeam: dp = (10, 5), dv = (-2, 0): t = 20 / 4 = 5 s, dp + 5 dv = (0, 5)
    (((0, 0), (1, 0), (10, 5), (-1, 0)), (5.0, 5.0), "head-on, 5 m abeam"),
    # crossing at right angles on a collision course: dp = (20, -20), dv = (-0.2, 0.2): t = 8 / 0.08 = 100 s, CPA 0
    (((0, 0), (0.2, 0), (20, -20), (0, 0.2)), (0.0, 100.0), "crossing from port on a collision course"),
    # overtaking a slower ship 3 m to starboard: dp = (12, 3), dv = (-0.2, 0): t = 2.4 / 0.04 = 60 s, CPA 3 m
    (((0, 0), (0.3, 0), (12, 3), (0.1, 0)), (3.0, 60.0), "overtaking a slower ship 3 m to starboard"),
    # a ship at rest 2 m off the track: dp = (10, 2), dv = (-0.5, 0): t = 5 / 0.25 = 20 s, CPA 2 m
    (((0, 0), (0.5, 0), (10, 2), (0, 0)), (2.0, 20.0), "a ship at rest 2 m off the track"),
    # oblique: dp = (6, 8), dv = (-0.3, -0.1): dp.dv = -2.6, |dv|^2 = 0.1: t = 26 s, dp + 26 dv = (-1.8, 5.4),
    # CPA sqrt(32.4) = |dp x dv| / |dv| = 1.8 / sqrt(0.1)
    (((1, 2), (0.1, 0.2), (7, 10), (-0.2, 0.1)), (math.sqrt(32.4), 26.0), "an oblique encounter"),
    # the CPA is past, the range opening: dp = (-6, 8), dv = (-2, 0): t = -12 / 4 = -3 s, dcpa = |dp| = 10 m
    (((0, 0), (1, 0), (-6, 8), (-1, 0)), (10.0, -3.0), "the CPA is 3 s past (the range opens)"),
    # the same velocity: dv = 0, the range stays |dp| = 5 m
    (((0, 0), (0.2, 0.1), (3, 4), (0.2, 0.1)), (5.0, 0.0), "the same velocity (dv = 0)"),
    # both at rest
    (((2, 2), (0, 0), (-4, 10), (0, 0)), (10.0, 0.0), "both at rest"),
]


@graded(points=2, timeout=10.0, function="cpa_tcpa",
        hint="with dp = p_ts - p_os and dv = v_ts - v_os, |dp + t dv|^2 is smallest at t = -dp.dv / |dv|^2 (tcpa, "
             "negative when the CPA is past, 0 when dv = 0); dcpa = |dp + max(tcpa, 0) dv|")
def test_cpa_by_hand(ns):
    """Head-on, crossing, overtaking, a ship at rest, an oblique case, a CPA in the past, dv = 0: worked out by hand."""
    for case, (d_want, t_want), what in _HAND:
        d, t, call = _cpa(ns, *case)
        ok = abs(d - d_want) < 1e-9 * max(1.0, d_want) and abs(t - t_want) < 1e-9 * max(1.0, abs(t_want))
        assert ok, (f"{what}: {call} returned (dcpa, tcpa) = ({d:.6g}, {t:.6g}), expected ({d_want:.6g}, {t_want:.6g})."
                    f"{_cpa_diagnose(case, (d, t))}")


@graded(points=2, timeout=20.0, function="cpa_tcpa",
        hint="build the scene backwards to check yourself: put the TS at dp = b - T dv with b perpendicular to dv; "
             "then tcpa = T and dcpa = |b| (T >= 0) or |dp| (T < 0); only relative positions and velocities matter")
def test_cpa_by_construction(ns):
    """Random scenes built from a chosen miss vector b at a chosen time T, then turned, moved, mirrored, swapped, reversed."""
    rng = np.random.default_rng(1010)
    for i in range(300):
        p_os = rng.uniform(-50, 50, 2)
        v_os = rng.uniform(-0.5, 0.5, 2)
        dv = rng.uniform(-0.6, 0.6, 2)
        if np.linalg.norm(dv) < 0.02:
            dv = np.array([0.3, -0.1])
        T = float(rng.uniform(-120, 240))
        n = np.array([-dv[1], dv[0]]) / np.linalg.norm(dv)
        b = float(rng.uniform(-15, 15)) * n                   # the relative position at the CPA, perpendicular to dv
        dp = b - T * dv
        p_ts, v_ts = p_os + dp, v_os + dv
        d_want = float(np.linalg.norm(b)) if T >= 0 else float(np.linalg.norm(dp))
        d, t, call = _cpa(ns, p_os, v_os, p_ts, v_ts)
        scale = max(1.0, abs(T))
        assert abs(t - T) < 1e-7 * scale and abs(d - d_want) < 1e-7 * max(1.0, d_want), (
            f"scene {i}: the TS was put so that the ships would be closest {T:.4f} s from now"
            + (f", {np.linalg.norm(b):.4f} m apart" if T >= 0 else " (in the past: the range opens, dcpa is the present "
               f"range {np.linalg.norm(dp):.4f} m)")
            + f"; {call} returned ({d:.6g}, {t:.6g}).{_cpa_diagnose((p_os, v_os, p_ts, v_ts), (d, t))}")
        # the same scene turned about a point and moved; mirrored East <-> West; each ship seen from the other
        R = answers.rotation(float(rng.uniform(-PI, PI)), 2)
        c, w = rng.uniform(-30, 30, 2), rng.uniform(-0.3, 0.3, 2)
        M = np.diag([1.0, -1.0])
        variants = {
            "turned and moved (only relative positions and velocities matter)":
                (R @ p_os + c, R @ v_os + w, R @ p_ts + c, R @ v_ts + w),
            "mirrored East <-> West": (M @ p_os, M @ v_os, M @ p_ts, M @ v_ts),
            "with the two ships swapped": (p_ts, v_ts, p_os, v_os),
        }
        for what, scene in variants.items():
            d2, t2, call2 = _cpa(ns, *scene)
            assert abs(d2 - d) < 1e-7 * max(1.0, d) and abs(t2 - t) < 1e-7 * scale, (
                f"scene {i} {what}: {call2} returned ({d2:.6g}, {t2:.6g}), but the original scene gave ({d:.6g}, {t:.6g}); "
                "the CPA does not depend on where the chart is drawn or which ship is called own")
        # time reversal: both velocities reversed, the CPA is -T away
        d3, t3, call3 = _cpa(ns, p_os, -v_os, p_ts, -v_ts)
        d3_want = float(np.linalg.norm(b)) if T <= 0 else float(np.linalg.norm(dp))
        assert abs(t3 + T) < 1e-7 * scale and abs(d3 - d3_want) < 1e-7 * max(1.0, d3_want), (
            f"scene {i} with both velocities reversed (time running backwards): the CPA is {-T:.4f} s away, so "
            f"{call3} should be ({d3_want:.6g}, {-T:.6g}), got ({d3:.6g}, {t3:.6g}).")


def _broadcast_call(f, args, call: str):
    """f(*args) for arrays of several scenes; a numpy shape error becomes a message about the last axis."""
    try:
        return answers.parts(f(*args), ("dcpa", "tcpa"), call)
    except (ValueError, IndexError) as exc:
        raise AssertionError(f"{call} raised {type(exc).__name__}: {exc}. The inputs are arrays of shape (..., 2), one "
                             "scene per leading index: take components and sums on the last axis only "
                             "(x[..., 0], np.sum(..., axis=-1)), never on the first") from None


def _shape_of(value, what: str) -> np.ndarray:
    """``value`` as a float array of any shape, NaN allowed: the broadcast test judges its shape and values."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"{what} should be numbers, got {type(value).__name__}: {value!r}") from None
    return arr


@graded(points=1, timeout=20.0, function="cpa_tcpa",
        hint="work on the last axis only: dp.dv = np.sum(dp * dv, axis=-1), and dv[..., None] to scale vectors; "
             "where |dv|^2 = 0 set tcpa = 0 without dividing by zero (np.where on a safe denominator)")
def test_cpa_broadcasts(ns):
    """Arrays of shape (..., 2): (N, 2) with (2,), (A, 1, 2) with (B, 2), lists; rows with dv = 0 give tcpa 0, no NaN."""
    rng = np.random.default_rng(1011)
    f = ns["cpa_tcpa"]
    # N scenes by construction, the OS velocity shared (shape (2,)), some rows with dv = 0
    N = 12
    v_os = np.array([0.2, -0.1])
    dv = rng.uniform(-0.5, 0.5, (N, 2))
    dv[[3, 7]] = 0.0
    T = rng.uniform(5, 100, N)
    nrm = np.column_stack([-dv[:, 1], dv[:, 0]])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1), 1e-12)[:, None]
    b = rng.uniform(1, 9, N)[:, None] * nrm
    dp = b - T[:, None] * dv
    dp[[3, 7]] = [[3.0, 4.0], [-6.0, 8.0]]
    p_os = rng.uniform(-20, 20, (N, 2))
    d_want = np.linalg.norm(b, axis=1)
    t_want = T.copy()
    d_want[[3, 7]], t_want[[3, 7]] = [5.0, 10.0], 0.0
    call = "cpa_tcpa(p_os (12, 2), v_os (2,), p_ts (12, 2), v_ts (12, 2))"
    d, t = _broadcast_call(f, (p_os, v_os, p_os + dp, v_os + dv), call)
    d, t = _shape_of(d, call + " dcpa"), _shape_of(t, call + " tcpa")
    assert d.shape == (N,) and t.shape == (N,), (
        f"{call} should return two arrays of shape ({N},) (one value per row), got shapes {d.shape} and {t.shape}; "
        "reduce over the last axis only (axis=-1)")
    assert np.all(np.isfinite(d)) and np.all(np.isfinite(t)), (
        f"{call} returned NaN or inf in rows {np.flatnonzero(~(np.isfinite(d) & np.isfinite(t))).tolist()}; rows 3 and 7 "
        "have dv = 0: the range never changes, so tcpa = 0 and dcpa = |dp|")
    bad = np.flatnonzero((np.abs(d - d_want) > 1e-7) | (np.abs(t - t_want) > 1e-7 * np.maximum(1.0, t_want)))
    assert not bad.size, (f"{call}: row {bad[0]} gave ({d[bad[0]]:.6g}, {t[bad[0]]:.6g}), expected "
                          f"({d_want[bad[0]]:.6g}, {t_want[bad[0]]:.6g})"
                          + (" (dv = 0 in this row)" if bad[0] in (3, 7) else ""))
    # a grid: A OS positions (A, 1, 2) against B TS (B, 2) -> (A, B)
    A, B = 4, 5
    p_a = rng.uniform(-10, 10, (A, 1, 2))
    v_a = rng.uniform(-0.3, 0.3, (A, 1, 2))
    p_b, v_b = rng.uniform(-10, 10, (B, 2)), rng.uniform(-0.3, 0.3, (B, 2))
    call = "cpa_tcpa(p_os (4, 1, 2), v_os (4, 1, 2), p_ts (5, 2), v_ts (5, 2))"
    d, t = _broadcast_call(f, (p_a, v_a, p_b, v_b), call)
    d, t = _shape_of(d, call + " dcpa"), _shape_of(t, call + " tcpa")
    assert d.shape == (A, B) and t.shape == (A, B), (
        f"{call} should broadcast to shape ({A}, {B}), got {d.shape} and {t.shape}")
    for i in range(A):          # each element must be the CPA of its own scene, asked for alone
        for j in range(B):
            dd, tt, one = _cpa(ns, p_a[i, 0], v_a[i, 0], p_b[j], v_b[j])
            assert abs(t[i, j] - tt) < 1e-7 * max(1.0, abs(tt)) and abs(d[i, j] - dd) < 1e-7 * max(1.0, dd), (
                f"{call}: element [{i}, {j}] is ({d[i, j]:.6g}, {t[i, j]:.6g}), but the same scene alone, {one}, gives "
                f"({dd:.6g}, {tt:.6g}): the OS {i} against the TS {j} must not depend on the other scenes in the arrays")
    # plain lists of one scene: one value each
    call = "cpa_tcpa([0, 0], [1, 0], [10, 5], [-1, 0])"
    d, t = answers.parts(f([0, 0], [1, 0], [10, 5], [-1, 0]), ("dcpa", "tcpa"), call)
    assert np.size(d) == 1 and np.size(t) == 1, f"{call} should return one number each, got {d!r}, {t!r}"
    assert abs(float(np.asarray(d).reshape(())) - 5.0) < 1e-9 and abs(float(np.asarray(t).reshape(())) - 5.0) < 1e-9, (
        f"{call} (lists, not arrays) returned ({d!r}, {t!r}), expected (5, 5): convert the inputs with np.asarray")


# --------------------------------------------------------------------------------------------
# Exercise B: Rule 17(a)(i), the stand-on vessel keeps her course
# --------------------------------------------------------------------------------------------

def _r17(ns, t, psi, t_onset, t_act, tol, what: str):
    call = f"rule17_keeps_course(t, psi, t_onset={t_onset:g}, t_act={t_act:g}, tolerance={tol:.6g})"
    res = ns["rule17_keeps_course"](np.array(t, dtype=float), np.array(psi, dtype=float), t_onset, t_act, tol)
    passed, t_fail = answers.parts(res, ("passed", "t_fail"), f"{what}: {call}")
    assert isinstance(passed, (bool, np.bool_)), (
        f"{what}: {call} should return passed as a bool (True / False), got {type(passed).__name__}: {passed!r}")
    passed = bool(passed)
    if passed:
        assert t_fail is None, f"{what}: {call} passed but gave t_fail = {t_fail!r}; a pass is (True, None)"
        return True, None, call
    assert t_fail is not None, f"{what}: {call} returned (False, None); a failure gives the time of the first failing sample"
    return False, answers.number(t_fail, f"{what}: {call}[1] (t_fail)"), call


def _ramp(t, t0, rate, total=None):
    """A heading that turns at ``rate`` [rad/s] from t0 on (to ``total`` [rad] if given)."""
    d = rate * np.clip(t - t0, 0.0, None)
    return d if total is None else np.clip(d, -abs(total), abs(total))


def _expect(ns, t, psi, t_onset, t_act, tol, want, what: str):
    got_pass, got_t, call = _r17(ns, t, psi, t_onset, t_act, tol, what)
    w_pass, w_t = want
    if w_pass:
        assert got_pass, f"{what}: {call} returned (False, {got_t:g}), but she kept her course: expected (True, None)"
        return
    assert not got_pass, f"{what}: {call} returned (True, None), expected (False, {w_t:g})"
    assert abs(got_t - w_t) < 1e-9, (
        f"{what}: {call} returned (False, {got_t:g}); the first sample beyond the tolerance is at t = {w_t:g} s"
        + (" (t_fail is a time in seconds, not a sample index)" if float(got_t).is_integer() and 0 <= got_t < len(t)
           and abs(t[int(got_t)] - w_t) < 1e-9 else ""))


@graded(points=2, timeout=10.0, function="rule17_keeps_course",
        hint="psi_ref = psi at the first sample with t >= t_onset; judge only t_onset <= t < t_act; a sample fails when "
             "|wrap(psi - psi_ref)| > tolerance (turns to either side); return the time of the first such sample")
def test_rule17_by_hand(ns):
    """Course kept, turns to port and starboard, a turn after she may act, a turn before the onset, the window's ends."""
    t = np.arange(0.0, 120.0 + 0.25, 0.5)        # 2 Hz samples
    tol = 10 * DEG
    north = np.zeros_like(t)
    # the first failing sample of a ramp of 1.5 deg/s from 30 s: 30 + 10 / 1.5 = 36.67 s, so t = 37.0 s
    cases = [
        ("course kept exactly", north, 20.0, 80.0, (True, None)),
        ("a turn to port of 1.5 deg/s from t = 30 s", -_ramp(t, 30.0, 1.5 * DEG), 20.0, 80.0, (False, 37.0)),
        ("a turn to starboard of 1.5 deg/s from t = 30 s", _ramp(t, 30.0, 1.5 * DEG), 20.0, 80.0, (False, 37.0)),
        # heading 177 deg, a turn to starboard: the logged heading wraps from +pi to -pi after 2 s of turning
        ("heading 177 deg, a turn to starboard through South (the log wraps +pi to -pi)",
         (177 * DEG + _ramp(t, 30.0, 1.5 * DEG) + PI) % (2 * PI) - PI, 20.0, 80.0, (False, 37.0)),
        ("a turn of 60 deg from t = 85 s, after she may act (t_act = 80 s)", _ramp(t, 85.0, 3 * DEG, 60 * DEG),
         20.0, 80.0, (True, None)),
        ("a turn of 40 deg before the onset (done by t = 15 s), then steady", _ramp(t, 5.0, 4 * DEG, 40 * DEG),
         20.0, 80.0, (True, None)),
        ("a 20 deg step exactly at t_act = 50 s (t_act itself is not judged)", np.where(t >= 50.0, 20 * DEG, 0.0),
         20.0, 50.0, (True, None)),
        ("a 20 deg step one sample before t_act = 50 s", np.where(t >= 49.5, 20 * DEG, 0.0), 20.0, 50.0, (False, 49.5)),
        ("a 20 deg step before the onset, none after", np.where(t >= 10.0, 20 * DEG, 0.0), 20.0, 80.0, (True, None)),
        # t_onset between samples: the reference is the sample at 20.5 s (heading 8 deg), so 16 deg at 30 s is 8 deg off
        ("an onset between samples (20.25 s): the reference is the next sample",
         np.where(t >= 20.5, 8 * DEG, 0.0) + np.where(t >= 30.0, 8 * DEG, 0.0), 20.25, 80.0, (True, None)),
        ("an onset between samples, then a 12 deg step at 30 s",
         np.where(t >= 20.5, 8 * DEG, 0.0) + np.where(t >= 30.0, 12 * DEG, 0.0), 20.25, 80.0, (False, 30.0)),
        ("a course held within +-9 deg of the heading at the onset (yawing in a seaway)",
         6 * DEG * np.sin(0.4 * (t - 20.0)) + 3 * DEG * np.sin(1.3 * (t - 20.0)), 20.0, 80.0, (True, None)),
        ("12 deg off at one sample only (t = 61 s)", np.where(t == 61.0, 12 * DEG, 0.0), 20.0, 80.0, (False, 61.0)),
        ("no sample in the window (t_act <= t_onset)", -_ramp(t, 30.0, 1.5 * DEG), 40.0, 40.0, (True, None)),
        ("the turn starts at the onset itself", -_ramp(t, 40.0, 1.5 * DEG), 40.0, 80.0, (False, 47.0)),
    ]
    for what, psi, t_on, t_act, want in cases:
        _expect(ns, t, psi, t_on, t_act, tol, want, what)
    # the tolerance is in radians: 15 deg allowed, 12 deg kept
    _expect(ns, t, np.where(t >= 40.0, 12 * DEG, 0.0), 20.0, 80.0, 15 * DEG, (True, None),
            "a 12 deg step with a tolerance of 15 deg (in radians)")
    _expect(ns, t, np.where(t >= 40.0, 12 * DEG, 0.0), 20.0, 80.0, 10 * DEG, (False, 40.0),
            "a 12 deg step with a tolerance of 10 deg (in radians)")


@graded(points=2, timeout=20.0, function="rule17_keeps_course",
        hint="headings come on any branch: near South a logged heading jumps between +pi and -pi, and a heading may "
             "carry whole turns (2 pi); wrap the difference psi - psi_ref to [-pi, pi) before comparing it")
def test_rule17_headings_on_any_branch(ns):
    """Random ramps with the first failing sample from the construction, wrapped, unwrapped, turned, mirrored, shifted."""
    rng = np.random.default_rng(1017)
    dt = 0.5
    t = np.arange(0.0, 200.0 + dt / 2, dt)
    for i in range(120):
        tol = float(rng.uniform(5, 20)) * DEG
        t_on = float(rng.integers(10, 60)) * dt * 2
        t_act = t_on + float(rng.integers(40, 200)) * dt
        psi0 = float(rng.uniform(-PI, PI))
        if i % 3 == 0:
            psi0 = PI - float(rng.uniform(0, 3)) * DEG    # heading South: the wrap at +-pi is near
        turns = i % 4 != 0
        t_turn = t_on + float(rng.integers(1, 120)) * dt + 0.25    # between two samples
        rate = float(rng.uniform(0.5, 4.0)) * DEG * (1 if rng.random() < 0.5 else -1)
        wobble = 0.3 * tol * np.sin(float(rng.uniform(0.05, 0.5)) * t)      # well inside the tolerance
        dev = wobble + (_ramp(t, t_turn, rate) if turns else 0.0)
        # truth from the construction: the first sample in the window whose deviation from the reference exceeds tol
        k_ref = int(np.argmax(t >= t_on))
        rel = np.abs(dev - dev[k_ref])
        while True:
            near = np.abs(rel - tol) < 1e-6
            if not near.any():
                break
            dev = dev + 1e-4 * near      # keep samples off the border
            rel = np.abs(dev - dev[k_ref])
        window = (t >= t_on) & (t < t_act)
        bad = window & (rel > tol)
        want = (True, None) if not bad.any() else (False, float(t[int(np.argmax(bad))]))
        psi = psi0 + dev
        forms = {
            "headings wrapped to [-pi, pi) as a log gives them": (psi + PI) % (2 * PI) - PI,
            "headings with whole turns added (any branch)": psi + 2 * PI * rng.integers(-3, 4, t.size),
            "the whole scene turned by 137 deg": (psi + 137 * DEG + PI) % (2 * PI) - PI,
            "the scene mirrored East <-> West (port <-> starboard)": -psi,
        }
        for form, p in forms.items():
            _expect(ns, t, p, t_on, t_act, tol, want, f"case {i} ({form})")
        # the clock shifted by 1000 s: the same verdict, the failure 1000 s later
        shifted = (want[0], None if want[1] is None else want[1] + 1000.0)
        _expect(ns, t + 1000.0, psi, t_on + 1000.0, t_act + 1000.0, tol, shifted, f"case {i} (the clock shifted by 1000 s)")


# --------------------------------------------------------------------------------------------
# Exercise C: the Wilson score interval
# --------------------------------------------------------------------------------------------

def _wilson(ns, k, n, z=None):
    call = f"wilson_interval({k}, {n}" + ("" if z is None else f", z={z:g}") + ")"
    res = ns["wilson_interval"](k, n) if z is None else ns["wilson_interval"](k, n, z)
    lo, hi = answers.numbers(res, ("lo", "hi"), call)
    return lo, hi, call


def _score_roots(k: int, n: int, z: float) -> tuple[float, float]:
    """The two p with (k/n - p)^2 = z^2 p (1 - p) / n: (1 + z^2/n) p^2 - (2 k/n + z^2/n) p + (k/n)^2 = 0."""
    ph, c = k / n, z * z / n
    a, b, cc = 1.0 + c, -(2.0 * ph + c), ph * ph
    disc = math.sqrt(max(b * b - 4 * a * cc, 0.0))
    return (-b - disc) / (2 * a), (-b + disc) / (2 * a)


def _wilson_diagnose(k, n, z, got) -> str:
    ph = k / n
    wald = z * math.sqrt(ph * (1 - ph) / n)
    close = lambda a, b: abs(a[0] - b[0]) < 1e-6 and abs(a[1] - b[1]) < 1e-6
    if close(got, (ph - wald, ph + wald)) or close(got, (max(0.0, ph - wald), min(1.0, ph + wald))):
        return (" That is the normal (Wald) interval p_hat +- z sqrt(p_hat (1 - p_hat) / n), which shrinks to a point "
                "at k = 0 or k = n; Wilson's solves (p_hat - p)^2 = z^2 p (1 - p) / n for p.")
    if abs((got[0] + got[1]) / 2 - ph) < 1e-9 and abs(ph - 0.5) > 1e-9:
        return " The interval is centred on k/n; Wilson's centre is (p_hat + z^2 / (2n)) / (1 + z^2 / n)."
    return ""


@graded(points=2, timeout=10.0, function="wilson_interval",
        hint="the bounds are the two roots p of (p_hat - p)^2 = z^2 p (1 - p) / n, p_hat = k / n: at k = n the interval is "
             "[n / (n + z^2), 1], at k = 0 it is [0, z^2 / (n + z^2)]; n = 0 gives (0, 1)")
def test_wilson_by_hand(ns):
    """k = 0 and k = n in closed form, 5/10 and 19/20 by hand, other z, n = 0; never the normal approximation."""
    z = Z95
    z2 = z * z
    cases = [
        (0, 10, (0.0, z2 / (10 + z2))),               # 0/10: [0, 0.2775]
        (10, 10, (10 / (10 + z2), 1.0)),              # 10/10: [0.7225, 1]
        (20, 20, (20 / (20 + z2), 1.0)),              # 20/20: [0.8389, 1], not 100 %
        (0, 5, (0.0, z2 / (5 + z2))),                 # 0/5: [0, 0.4345]
        (1000, 1000, (1000 / (1000 + z2), 1.0)),      # 1000/1000: [0.99617, 1]
    ]
    # 5/10: centre 0.5, half-width z sqrt(0.025 + z^2 / 400) / (1 + z^2 / 10) = 0.26340
    h = z * math.sqrt(0.025 + z2 / 400) / (1 + z2 / 10)
    cases.append((5, 10, (0.5 - h, 0.5 + h)))
    # 19/20: p_hat = 0.95, centre (0.95 + z^2 / 40) / (1 + z^2 / 20), half z sqrt(0.95 * 0.05 / 20 + z^2 / 1600) / (1 + z^2 / 20)
    c = (0.95 + z2 / 40) / (1 + z2 / 20)
    h = z * math.sqrt(0.95 * 0.05 / 20 + z2 / 1600) / (1 + z2 / 20)
    cases.append((19, 20, (c - h, c + h)))            # [0.7639, 0.9911]
    for k, n, (lo_w, hi_w) in cases:
        lo, hi, call = _wilson(ns, k, n)
        assert abs(lo - lo_w) < 2e-4 and abs(hi - hi_w) < 2e-4, (
            f"{call} returned ({lo:.5f}, {hi:.5f}), expected ({lo_w:.5f}, {hi_w:.5f}).{_wilson_diagnose(k, n, z, (lo, hi))}")
    for k, n, zz in ((0, 10, 2.5758), (3, 10, 2.5758), (7, 25, 1.6449), (25, 25, 1.6449)):
        lo_w, hi_w = _score_roots(k, n, zz)
        lo_w, hi_w = (0.0 if k == 0 else lo_w), (1.0 if k == n else hi_w)
        lo, hi, call = _wilson(ns, k, n, zz)
        assert abs(lo - lo_w) < 1e-6 and abs(hi - hi_w) < 1e-6, (
            f"{call} returned ({lo:.5f}, {hi:.5f}), expected ({lo_w:.5f}, {hi_w:.5f}) (use the z you are given: 2.576 "
            f"is 99 %, 1.645 is 90 %).{_wilson_diagnose(k, n, zz, (lo, hi))}")
    lo, hi, call = _wilson(ns, 0, 0)
    assert lo == 0.0 and hi == 1.0, f"{call} returned ({lo!r}, {hi!r}); with no trials nothing is known: (0.0, 1.0)"


@graded(points=1, timeout=10.0, function="wilson_interval",
        hint="each bound p (strictly inside (0, 1)) satisfies |p_hat - p| = z sqrt(p (1 - p) / n) exactly; k and n - k "
             "mirror the interval, (lo, hi)(k) = (1 - hi, 1 - lo)(n - k); more trials, a narrower interval")
def test_wilson_is_the_score_interval(ns):
    """For many k/n: the bounds solve the score equation, contain k/n, mirror k <-> n - k and narrow as n grows."""
    z = Z95
    for n in (1, 2, 3, 7, 20, 63, 250, 5000):
        for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
            lo, hi, call = _wilson(ns, k, n)
            ph = k / n
            e = 1e-12                                      # rounding at k = 0 and k = n
            assert -e <= lo <= ph + e and ph - e <= hi <= 1.0 + e, (
                f"{call} = ({lo:.6f}, {hi:.6f}) should satisfy 0 <= lo <= k/n = {ph:.6f} <= hi <= 1")
            for p, name in ((lo, "lo"), (hi, "hi")):
                if 1e-9 < p < 1 - 1e-9:
                    gap = abs(ph - p) - z * math.sqrt(p * (1 - p) / n)
                    assert abs(gap) < 1e-6, (
                        f"{call}: at {name} = {p:.6f} the score test should be exactly at its limit, |k/n - p| = z sqrt(p (1 - p) "
                        f"/ n), but the two sides differ by {gap:.2e}.{_wilson_diagnose(k, n, z, (lo, hi))}")
            lo2, hi2, call2 = _wilson(ns, n - k, n)
            assert abs(lo2 - (1 - hi)) < 1e-9 and abs(hi2 - (1 - lo)) < 1e-9, (
                f"{call} = ({lo:.6f}, {hi:.6f}) but {call2} = ({lo2:.6f}, {hi2:.6f}): counting failures instead of successes "
                "must mirror the interval")
    widths = []
    for n in (5, 10, 20, 50, 100, 1000):
        lo, hi, _ = _wilson(ns, n, n)
        widths.append(hi - lo)
    assert all(a > b for a, b in itertools.pairwise(widths)), (
        f"the width of wilson_interval(n, n) for n = 5, 10, 20, 50, 100, 1000 is {[round(w, 4) for w in widths]}: it should "
        "shrink as n grows (and never be 0: n successes out of n do not prove a rate of 100 %)")
