"""Graded tests of lesson 06 — Smooth paths with Bézier curves (thesis 5.2, 2.2.4-2.2.6).

The student's functions (``course/solutions/06_bezier.ipynb``): ``bernstein(n, i, theta)``
(5.2.2); ``bezier_point(P, theta, order=0)``, B(theta) of (5.2.1) or its derivative;
``next_control_points(P_prev)``, Q1..Q3 of a C^3 joint ((5.2.7), third row corrected,
ERRATA.md); ``path_heading(d1, d2, d3)``, psi (5.2.4) and its s-derivatives (5.2.5a)-(5.2.5b),
x North, y East. Independent truth only: exact hand values, identities of the Bernstein basis,
curves expanded symbolically, de Casteljau, the matching of derivatives at a joint, the
kinematics of a moving point, finite differences; nothing from ``cse1.guidance.bezier``. What
each test checks and how wrong versions fail: ``docs/course.md``.
"""

from __future__ import annotations

import math
from fractions import Fraction
from math import comb

import numpy as np
from numpy.polynomial import Polynomial

from cse1.course.grading import answers, graded
from cse1.course.grading.answers import fmt as _fmt
from cse1.course.grading.answers import wrap as _wrap

PI = math.pi
TOL = 1e-9


# --------------------------------------------------------------------------------------------
# helpers (the truth is built here, from the definitions)
# --------------------------------------------------------------------------------------------



def _fmt_pts(P) -> str:
    return "[" + ", ".join(_fmt(p) for p in np.asarray(P, dtype=float)) + "]"


def _vec(value, size: int, what: str) -> np.ndarray:
    """``size`` finite numbers in any shape (``(3, 2)`` or ``(6,)`` for three points), flattened.

    Not :func:`answers.array`, which wants one exact shape: either layout of the points is right here.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"{what} should return a numpy array of {size} numbers, got "
                             f"{type(value).__name__}: {value!r}") from None
    assert arr.size == size, f"{what} should return {size} numbers, got shape {arr.shape}: {value!r}"
    arr = arr.reshape(-1)
    assert np.all(np.isfinite(arr)), f"{what} returned NaN or inf: {value!r}"
    return arr


def _curve(P) -> tuple[Polynomial, Polynomial]:
    """x(theta), y(theta) of the Bezier curve (5.2.1), expanded from the Bernstein definition (5.2.2)."""
    P = np.asarray(P, dtype=float)
    n = P.shape[0] - 1
    t, u = Polynomial([0.0, 1.0]), Polynomial([1.0, -1.0])
    basis = [comb(n, i) * t ** i * u ** (n - i) for i in range(n + 1)]
    x = sum((b * P[i, 0] for i, b in enumerate(basis)), Polynomial([0.0]))
    y = sum((b * P[i, 1] for i, b in enumerate(basis)), Polynomial([0.0]))
    return x, y


def _truth_point(P, theta: float, r: int, curve=None) -> np.ndarray:
    """B^(r)(theta) from the expanded curve (``curve``: _curve(P), if already built)."""
    x, y = curve if curve is not None else _curve(P)
    return np.array([x.deriv(r)(theta) if r else x(theta), y.deriv(r)(theta) if r else y(theta)])


def _de_casteljau(P, theta: float) -> np.ndarray:
    Q = np.array(P, dtype=float)
    while Q.shape[0] > 1:
        Q = (1.0 - theta) * Q[:-1] + theta * Q[1:]
    return Q[0]



# --------------------------------------------------------------------------------------------
# Exercise A: the Bernstein polynomials (5.2.2)
# --------------------------------------------------------------------------------------------

def _b(ns, n, i, theta, what=None) -> float:
    call = what or f"bernstein({n}, {i}, {theta!r})"
    return answers.number(ns["bernstein"](n, i, theta), call), call


def _bern_diagnose(got, n, i, theta) -> str:
    th = float(theta)
    if abs(got - comb(n, i) * th ** (n - i) * (1 - th) ** i) < 1e-12 and i != n - i:
        return " The exponents are swapped: theta^i (1 - theta)^(n - i), so b_n^n(theta) = theta^n (= 1 at theta = 1)."
    if abs(got - th ** i * (1 - th) ** (n - i)) < 1e-12 and comb(n, i) != 1:
        return f" The binomial coefficient C(n, i) = C({n}, {i}) = {comb(n, i)} is missing (math.comb(n, i))."
    if abs(got - comb(n, i) * th ** i * (1 - th) ** (n - i - 1)) < 1e-12 or abs(
            got - comb(n - 1, i) * th ** i * (1 - th) ** (n - 1 - i)) < 1e-12:
        return " It looks like degree n - 1: b_i^n has degree n, C(n, i) theta^i (1 - theta)^(n - i)."
    return ""


@graded(points=1, timeout=10.0, function="bernstein",
        hint="b_i^n(theta) = C(n, i) theta^i (1 - theta)^(n - i) (5.2.2), with C(n, i) = math.comb(n, i); "
             "written with ** it works elementwise on numpy arrays as well")
def test_bernstein_by_hand(ns):
    """Exact values for n = 1, 3, 7 at theta = 0, 1/3, 1/2, 1; and a numpy array of theta."""
    cases = [
        (1, 0, 0.25, Fraction(3, 4)), (1, 1, 0.25, Fraction(1, 4)),
        (3, 0, 0.5, Fraction(1, 8)), (3, 1, 0.5, Fraction(3, 8)), (3, 2, 0.5, Fraction(3, 8)),
        (3, 1, 1 / 3, Fraction(4, 9)), (3, 2, 1 / 3, Fraction(2, 9)), (3, 3, 1 / 3, Fraction(1, 27)),
        (7, 0, 0.0, Fraction(1)), (7, 3, 0.0, Fraction(0)), (7, 7, 1.0, Fraction(1)), (7, 0, 1.0, Fraction(0)),
        (7, 2, 1 / 3, Fraction(21 * 32, 3 ** 7)), (7, 5, 1 / 3, Fraction(21 * 4, 3 ** 7)),
        (7, 3, 0.5, Fraction(35, 128)), (7, 6, 0.5, Fraction(7, 128)),
    ]
    for n, i, theta, want in cases:
        got, call = _b(ns, n, i, theta)
        assert abs(got - float(want)) < 1e-12, (f"{call} should be {want} = {float(want):.10g}, got {got:.10g}."
                                                + _bern_diagnose(got, n, i, theta))
    th = np.linspace(0.0, 1.0, 11)
    res = ns["bernstein"](7, 2, th)
    arr = np.asarray(res, dtype=float)
    assert arr.shape == th.shape, (f"bernstein(7, 2, theta) with theta a numpy array of shape {th.shape} should return "
                                   f"an array of the same shape (elementwise), got shape {arr.shape}")
    want = 21 * th ** 2 * (1 - th) ** 5
    assert np.allclose(arr, want, rtol=0, atol=1e-12), (
        f"bernstein(7, 2, linspace(0, 1, 11)) should be {np.round(want, 6).tolist()}, got {np.round(arr, 6).tolist()}")


@graded(points=1, timeout=10.0, function="bernstein",
        hint="the n + 1 polynomials of degree n sum to 1 at every theta, b_i^n(theta) = b_(n-i)^n(1 - theta), "
             "b_i^n = (1 - theta) b_i^(n-1) + theta b_(i-1)^(n-1), and b_i^n peaks at theta = i/n")
def test_bernstein_identities(ns):
    """Partition of unity, symmetry, the recursion, linear precision and the peak at i/n, for n = 1..10."""
    rng = np.random.default_rng(606)
    for n in range(1, 11):
        for theta in [float(v) for v in rng.uniform(0.0, 1.0, 4)] + [0.0, 1.0]:
            vals = [_b(ns, n, i, theta)[0] for i in range(n + 1)]
            assert abs(sum(vals) - 1.0) < 1e-10, (
                f"sum over i = 0..{n} of bernstein({n}, i, {theta:.6g}) should be 1 (partition of unity), got "
                f"{sum(vals):.10g}." + _bern_diagnose(vals[min(1, n)], n, min(1, n), theta))
            assert min(vals) >= -1e-15, f"bernstein({n}, i, {theta:.6g}) must not be negative, got {vals}"
            mean = sum(i * v for i, v in enumerate(vals))
            assert abs(mean - n * theta) < 1e-10, (
                f"sum of i * bernstein({n}, i, {theta:.6g}) should be n theta = {n * theta:.10g} (a Bezier curve with "
                f"P_i = i/n reproduces the straight line B(theta) = theta), got {mean:.10g}."
                + _bern_diagnose(vals[0], n, 0, theta))
            for i in range(n + 1):
                mirror = _b(ns, n, n - i, 1.0 - theta)[0]
                assert abs(vals[i] - mirror) < 1e-12, (
                    f"bernstein({n}, {i}, {theta:.6g}) = {vals[i]:.10g} should equal bernstein({n}, {n - i}, "
                    f"{1 - theta:.6g}) = {mirror:.10g} (symmetry)")
                if n >= 2:
                    left = _b(ns, n - 1, i, theta)[0] if i <= n - 1 else 0.0
                    right = _b(ns, n - 1, i - 1, theta)[0] if i >= 1 else 0.0
                    want = (1 - theta) * left + theta * right
                    assert abs(vals[i] - want) < 1e-12, (
                        f"bernstein({n}, {i}, {theta:.6g}) = {vals[i]:.10g}, but (1 - theta) b_{i}^{n - 1} + theta "
                        f"b_{i - 1}^{n - 1} = {want:.10g} (the recursion of the basis; b_j^m = 0 outside 0..m)."
                        + _bern_diagnose(vals[i], n, i, theta))
        for i in range(n + 1):
            peak = i / n
            at, _ = _b(ns, n, i, peak)
            for other in (peak - 0.05, peak + 0.05):
                if 0.0 <= other <= 1.0:
                    there, _ = _b(ns, n, i, other)
                    assert there < at, (f"b_{i}^{n} should be largest at theta = i/n = {peak:.4g}, but "
                                         f"bernstein({n}, {i}, {other:.4g}) = {there:.6g} >= bernstein({n}, {i}, "
                                         f"{peak:.4g}) = {at:.6g}." + _bern_diagnose(there, n, i, other))


# --------------------------------------------------------------------------------------------
# Exercise A: points and derivatives of a Bezier curve (5.2.1)
# --------------------------------------------------------------------------------------------

def _bp(ns, P, theta, r):
    P = np.array(P, dtype=float)
    call = f"bezier_point({_fmt_pts(P)}, {theta!r}, order={r})"
    got = _vec(ns["bezier_point"](P.copy(), theta, r) if r != 0 else ns["bezier_point"](P.copy(), theta), 2, call)
    return got, call


def _bp_diagnose(got, P, theta, r) -> str:
    P = np.asarray(P, dtype=float)
    n = P.shape[0] - 1
    want = _truth_point(P, theta, r)
    close = lambda v: np.allclose(got, v, rtol=1e-9, atol=1e-9)  # noqa: E731
    if r > n:
        return f" A degree-{n} curve has no derivative of order {r} > n: it is zero."
    if r > 0 and close(_truth_point(P, theta, 0)):
        return " That is the point B(theta): use `order` (the r-th derivative)."
    if r > 0:
        fac = math.factorial(n) / math.factorial(n - r)
        bare = want / fac
        if close(bare):
            return (f" The factor n!/(n-r)! = {fac:g} is missing: B^(r) = n!/(n-r)! sum_i (Delta^r P)_i b_i^(n-r), "
                    "each derivative brings down the degree.")
        if close(n ** r * bare) and n ** r != fac:
            return f" The factor is n!/(n-r)! = {fac:g}, not n^r = {n ** r}: the degree drops by one per derivative."
        if r % 2 == 1 and close(-want):
            return " The sign is flipped: the differences are P_(i+1) - P_i (np.diff), not P_i - P_(i+1)."
    return ""


@graded(points=2, timeout=10.0, function="bezier_point",
        hint="B(theta) = sum_i b_i^n(theta) P_i; the r-th derivative is n!/(n-r)! sum_i (Delta^r P)_i b_i^(n-r)(theta), "
             "with Delta^r P = np.diff(P, r, axis=0) and n = len(P) - 1 (zero if r > n); return a (2,) array")
def test_bezier_point_by_hand(ns):
    """A quadratic and a cubic worked out by hand, the end derivatives of a septic curve, and order > n."""
    quad = [(0.0, 0.0), (2.0, 2.0), (4.0, 0.0)]
    cubic = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    cases = [
        (quad, 0.5, 0, (2.0, 1.0)), (quad, 0.0, 0, (0.0, 0.0)), (quad, 1.0, 0, (4.0, 0.0)),
        (quad, 0.25, 0, (1.0, 0.75)),
        (quad, 0.5, 1, (4.0, 0.0)), (quad, 0.0, 1, (4.0, 4.0)), (quad, 1.0, 1, (4.0, -4.0)),
        (quad, 0.3, 2, (0.0, -8.0)), (quad, 0.7, 3, (0.0, 0.0)),
        (cubic, 0.5, 0, (0.75, 0.5)), (cubic, 0.0, 1, (3.0, 0.0)), (cubic, 1.0, 1, (-3.0, 0.0)),
        (cubic, 0.5, 1, (0.0, 1.5)), (cubic, 0.0, 2, (-6.0, 6.0)), (cubic, 1.0, 2, (-6.0, -6.0)),
        (cubic, 0.4, 3, (0.0, -12.0)),
    ]
    # a septic curve: the ends depend on the first / last four points only, B^(r)(0) = 7!/(7-r)! (Delta^r P)_0
    sep = [(0.0, 0.0), (1.0, 0.0), (3.0, 1.0), (4.0, 3.0), (6.0, 3.0), (8.0, 4.0), (9.0, 6.0), (10.0, 6.0)]
    cases += [
        (sep, 0.0, 0, (0.0, 0.0)), (sep, 1.0, 0, (10.0, 6.0)),
        (sep, 0.0, 1, (7.0, 0.0)),                         # 7 (P1 - P0)
        (sep, 0.0, 2, (42.0, 42.0)),                       # 42 (P2 - 2 P1 + P0)
        (sep, 0.0, 3, (-420.0, 0.0)),                      # 210 (P3 - 3 P2 + 3 P1 - P0)
        (sep, 1.0, 1, (7.0, 0.0)),                         # 7 (P7 - P6)
        (sep, 1.0, 2, (0.0, -84.0)),                       # 42 (P7 - 2 P6 + P5)
        (sep, 1.0, 3, (210.0, -630.0)),                    # 210 (P7 - 3 P6 + 3 P5 - P4)
    ]
    for P, theta, r, want in cases:
        got, call = _bp(ns, P, theta, r)
        assert np.allclose(got, want, rtol=0, atol=1e-9), (
            f"{call} should be {_fmt(want)}, got {_fmt(got)}." + _bp_diagnose(got, P, theta, r))


@graded(points=2, timeout=20.0, function="bezier_point",
        hint="check the derivative against a finite difference of your own points; the r-th derivative of a "
             "degree-n curve is a degree-(n-r) curve whose control points are n!/(n-r)! times the r-th differences")
def test_bezier_point_random_curves(ns):
    """Random curves of degree 1..9, orders 0..3, against the curve expanded and differentiated symbolically."""
    rng = np.random.default_rng(6061)
    for k in range(120):
        n = int(rng.integers(1, 10))
        P = rng.uniform(-10.0, 10.0, (n + 1, 2)) + rng.uniform(-30.0, 30.0, 2)
        theta = float(rng.choice([0.0, 1.0])) if k % 10 == 0 else float(rng.uniform(0.0, 1.0))
        curve = _curve(P)
        for r in range(4):
            want = _truth_point(P, theta, r, curve)
            got, call = _bp(ns, P, theta, r)
            scale = max(1.0, float(np.abs(want).max()))
            if not np.allclose(got, want, rtol=0, atol=1e-9 * scale):
                extra = ""
                if r == 0:
                    dc = _de_casteljau(P, theta)
                    extra = f" (de Casteljau's construction gives {_fmt(dc)} too)"
                else:
                    h = 1e-5
                    lo, hi = max(0.0, theta - h), min(1.0, theta + h)
                    fd = (_truth_point(P, hi, r - 1, curve) - _truth_point(P, lo, r - 1, curve)) / (hi - lo)
                    extra = f" (a finite difference of the order-{r - 1} derivative gives about {_fmt(fd)})"
                raise AssertionError(f"degree {n}: {call} should be {_fmt(want)}{extra}, got {_fmt(got)}."
                                     + _bp_diagnose(got, P, theta, r))


# --------------------------------------------------------------------------------------------
# Exercise B: the C^3 joint (5.2.7)
# --------------------------------------------------------------------------------------------

def _ncp(ns, P):
    P = np.array(P, dtype=float)
    call = f"next_control_points({_fmt_pts(P)})"
    got = _vec(ns["next_control_points"](P.copy()), 6, call).reshape(3, 2)
    return got, call


def _ncp_diagnose(got, P) -> str:
    P = np.asarray(P, dtype=float)
    P4, P5, P6, P7 = P[4], P[5], P[6], P[7]
    close = lambda v: np.allclose(got, v, rtol=1e-9, atol=1e-9)  # noqa: E731
    right = np.array([2 * P7 - P6, 4 * P7 - 4 * P6 + P5, 8 * P7 - 12 * P6 + 6 * P5 - P4])
    if close(np.array([2 * P7 - P6, 4 * P7 - 4 * P6 + P5, 8 * P7 - 12 * P6 - P4])):
        return (" That is (5.2.7) as printed: its third row has a sign slip (-3 P_(n-2) should be +3 P_(n-2)). "
                "Match the third derivatives yourself: Q3 - 3 Q2 + 3 Q1 - Q0 = P7 - 3 P6 + 3 P5 - P4.")
    if close(right[::-1]):
        return " The order is reversed: return [Q1, Q2, Q3]."
    P0, P1, P2, P3 = P[0], P[1], P[2], P[3]
    if close(np.array([2 * P3 - P2, 4 * P3 - 4 * P2 + P1, 8 * P3 - 12 * P2 + 6 * P1 - P0])):
        return " Use the end of the previous segment, P4..P7 (P_prev[4:8]), not P0..P3: the joint is at P7."
    if close(np.array([2 * P7 - P6, 2 * P7 - P5, 2 * P7 - P4])):
        return (" Reflecting P6, P5, P4 through P7 gives C^1 only: the second and third derivatives of the next "
                "segment at 0 must equal those of the previous one at 1.")
    if close(np.array([2 * P7 - P6, -2 * P6 + P5, 2 * P7 - 3 * P6 + 3 * P5 - P4])):
        return " These are the right-hand sides of (5.2.7): solve the triangular system for Q1, Q2, Q3."
    if np.allclose(got[:2], right[:2], rtol=1e-9, atol=1e-9):
        return (" Q1 and Q2 are right (C^1 and C^2 hold); Q3 is not: Q3 - 3 Q2 + 3 Q1 - Q0 = P7 - 3 P6 + 3 P5 - P4 "
                "(the third differences at the two ends).")
    if np.allclose(got[0], right[0], rtol=1e-9, atol=1e-9):
        return " Q1 is right (C^1 holds); Q2 is not: Q2 - 2 Q1 + Q0 = P7 - 2 P6 + P5."
    return ""


@graded(points=1, timeout=10.0, function="next_control_points",
        hint="with Q0 = P7 and equal degrees, C^r means equal r-th differences at the joint: Q1 - Q0 = P7 - P6, "
             "Q2 - 2 Q1 + Q0 = P7 - 2 P6 + P5, Q3 - 3 Q2 + 3 Q1 - Q0 = P7 - 3 P6 + 3 P5 - P4; solve for Q1, Q2, Q3")
def test_next_control_points_by_hand(ns):
    """A straight, evenly spaced end continues evenly; a bent end worked out by hand; only P4..P7 matter."""
    junk = [(5.0, -7.0), (-3.0, 2.0), (11.0, 4.0), (0.5, 9.0)]         # P0..P3: must not matter
    cases = [
        (junk + [(4.0, 0.0), (5.0, 0.0), (6.0, 0.0), (7.0, 0.0)], [(8.0, 0.0), (9.0, 0.0), (10.0, 0.0)],
         "P4..P7 evenly spaced on a line going North: the next points continue the line at the same spacing"),
        (junk + [(0.0, 4.0), (0.0, 6.0), (0.0, 7.0), (0.0, 8.0)], [(0.0, 9.0), (0.0, 10.0), (0.0, 12.0)],
         "P4..P7 on a line going East, 4, 2 and 1 m back from P7 (the pragmatic pattern of (5.2.9)): the next "
         "points mirror that spacing, 1, 2 and 4 m ahead"),
        (junk + [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 1.0)], [(3.0, 1.0), (5.0, 0.0), (10.0, -4.0)],
         "Q1 = 2 P7 - P6, Q2 = 4 P7 - 4 P6 + P5, Q3 = 8 P7 - 12 P6 + 6 P5 - P4"),
        (junk + [(30.0, 20.0), (31.0, 20.0), (31.0, 21.0), (32.0, 21.0)], [(33.0, 21.0), (35.0, 20.0), (40.0, 16.0)],
         "the same end moved by (30, 20) m: every Q moves by (30, 20) m too (a joint does not depend on the origin)"),
    ]
    for P, want, why in cases:
        got, call = _ncp(ns, P)
        assert np.allclose(got, want, rtol=0, atol=1e-9), (
            f"{call} should be {_fmt_pts(want)}, got {_fmt_pts(got)}: {why}." + _ncp_diagnose(got, P))


@graded(points=2, timeout=20.0, function="next_control_points",
        hint="the next segment is [P7, Q1, Q2, Q3, anything]: its derivatives of order 0..3 at theta = 0 must equal "
             "the previous segment's at theta = 1, for any P4..P7 and any later points of the next segment")
def test_joint_is_c3(ns):
    """Random septic segments: position and derivatives 1-3 match at the joint whatever the free points are."""
    rng = np.random.default_rng(6062)
    for k in range(60):
        P = rng.uniform(-8.0, 8.0, (8, 2)) + rng.uniform(-40.0, 40.0, 2)
        Q123, call = _ncp(ns, P)
        P_other = P.copy()
        P_other[:4] = rng.uniform(-50.0, 50.0, (4, 2))
        again, call2 = _ncp(ns, P_other)
        assert np.allclose(again, Q123, rtol=0, atol=1e-9), (
            f"{call2} gave {_fmt_pts(again)}, but with the same P4..P7 and other P0..P3 {call} gave {_fmt_pts(Q123)}: "
            "the derivatives at theta = 1 (and so the joint) depend on P4..P7 only")
        Q = np.vstack([P[7], Q123, rng.uniform(-8.0, 8.0, (4, 2)) + P[7]])
        curve_P, curve_Q = _curve(P), _curve(Q)
        for r in range(4):
            end = _truth_point(P, 1.0, r, curve_P)
            start = _truth_point(Q, 0.0, r, curve_Q)
            scale = max(1.0, float(np.abs(end).max()))
            if not np.allclose(start, end, rtol=0, atol=1e-8 * scale):
                what = ("position" if r == 0 else f"derivative of order {r}")
                raise AssertionError(
                    f"{call} returned Q1..Q3 = {_fmt_pts(Q123)}; the next segment [P7, Q1, Q2, Q3, ...] then starts "
                    f"with {what} {_fmt(start)}, but the previous one ends with {_fmt(end)}: the joint is not "
                    f"C^{r}." + _ncp_diagnose(Q123, P))


# --------------------------------------------------------------------------------------------
# Exercise C: the heading along the path (5.2.4)-(5.2.5)
# --------------------------------------------------------------------------------------------

def _ph(ns, d1, d2, d3):
    d1, d2, d3 = (np.array(v, dtype=float) for v in (d1, d2, d3))
    call = f"path_heading({_fmt(d1)}, {_fmt(d2)}, {_fmt(d3)})"
    res = ns["path_heading"](d1.copy(), d2.copy(), d3.copy())
    return answers.numbers(res, ("psi", "psi_s", "psi_s2"), call), call


def _psi_diagnose(got, d1) -> str:
    x, y = float(d1[0]), float(d1[1])
    want = _wrap(math.atan2(y, x))
    if abs(_wrap(got - math.atan2(x, y))) < 1e-9 and abs(_wrap(got - want)) > 1e-9:
        return (" The atan2 arguments are swapped - the slip of (5.2.6) as printed: psi = atan2(y^s, x^s), East "
                "first, because x is North (psi = 0) and y East (psi = pi/2). Swapping them mirrors every heading "
                "about the North-East diagonal (psi -> pi/2 - psi).")
    if abs(want + PI) < 1e-9 and abs(got - PI) < 1e-9:
        return (" +pi and -pi are the same heading, but the convention is [-pi, pi): return -pi for a path going "
                "South ((a + pi) % (2 pi) - pi).")
    if x != 0.0 and abs(_wrap(got - math.atan(y / x))) < 1e-9:
        return " atan(y/x) loses the quadrant (South looks like North): use atan2(y^s, x^s)."
    return ""


@graded(points=1, timeout=10.0, function="path_heading",
        hint="psi = atan2(y^s, x^s) (5.2.4): the East component first (x North, y East), wrapped to [-pi, pi) with "
             "(a + pi) % (2 pi) - pi, so North is 0, East pi/2, South -pi, West -pi/2")
def test_path_heading_directions(ns):
    """Paths going North, East, South, West and diagonally, at any speed |p^s|: psi, wrapped to [-pi, pi)."""
    zero = (0.0, 0.0)
    cases = [
        ((1.0, 0.0), 0.0, "North"), ((0.0, 1.0), PI / 2, "East"), ((-1.0, 0.0), -PI, "South (-pi, not +pi)"),
        ((0.0, -1.0), -PI / 2, "West"), ((2.0, 2.0), PI / 4, "North-East"), ((3.0, -3.0), -PI / 4, "North-West"),
        ((-0.5, 0.5), 3 * PI / 4, "South-East"), ((-4.0, -4.0), -3 * PI / 4, "South-West"),
        ((0.0, 7.0), PI / 2, "East, faster"), ((-0.2, 0.0), -PI, "South, slower"),
        ((3.0, 4.0), math.atan2(4.0, 3.0), "North by East"), ((-3.0, 1e-3), _wrap(math.atan2(1e-3, -3.0)), "just East of South"),
        ((-3.0, -1e-3), math.atan2(-1e-3, -3.0), "just West of South"),
    ]
    for d1, want, where in cases:
        (psi, _, _), call = _ph(ns, d1, zero, zero)
        assert -PI <= psi < PI, f"{call}: psi = {psi:.6f} rad is outside [-pi, pi) (going {where})." + _psi_diagnose(psi, d1)
        assert abs(psi - want) < TOL, (f"{call}: a path going {where} has psi = {want:.6f} rad "
                                       f"({math.degrees(want):.1f} deg), got {psi:.6f} rad ({math.degrees(psi):.1f} deg)."
                                       + _psi_diagnose(psi, d1))


def _kinematics(v, v1, v2, psi, w, w1):
    """p^s, p^2s, p^3s of a point moving at speed v(s) > 0 along the heading psi(s), psi^s = w, psi^2s = w1.

    t = (cos psi, sin psi), n = (-sin psi, cos psi) (x North, y East; n is to starboard), dt/ds = w n, dn/ds = -w t:
    p^s = v t, p^2s = v' t + v w n, p^3s = (v'' - v w^2) t + (2 v' w + v w') n.
    """
    t = np.array([math.cos(psi), math.sin(psi)])
    n = np.array([-math.sin(psi), math.cos(psi)])
    return v * t, v1 * t + v * w * n, (v2 - v * w * w) * t + (2 * v1 * w + v * w1) * n


def _ps_diagnose(got, d1, d2, want) -> str:
    x1, y1, x2, y2 = float(d1[0]), float(d1[1]), float(d2[0]), float(d2[1])
    c, q = x1 * y2 - x2 * y1, x1 * x1 + y1 * y1
    if abs(want) > 1e-9 and abs(got + want) < 1e-9 * max(1.0, abs(want)):
        return (" The sign is flipped: psi^s = (x^s y^2s - x^2s y^s) / |p^s|^2 is > 0 turning to starboard "
                "(psi growing, from North towards East).")
    if abs(got - c / q ** 1.5) < 1e-9 * max(1.0, abs(got)) and abs(q - 1.0) > 1e-6:
        return (" That is the curvature kappa = c / |p^s|^3 (per metre); psi^s is per unit of s: c / |p^s|^2 "
                "= kappa |p^s|.")
    if abs(got - c / math.sqrt(q)) < 1e-9 * max(1.0, abs(got)) and abs(q - 1.0) > 1e-6:
        return " Divide by |p^s|^2 (x^s^2 + y^s^2), not |p^s|."
    return ""


@graded(points=1, timeout=10.0, function="path_heading",
        hint="psi^s = (x^s y^2s - x^2s y^s) / (x^s^2 + y^s^2) (5.2.5a): the derivative of atan2(y^s, x^s); "
             "> 0 turning to starboard; on a circle of radius R sailed at |p^s| = v it is v / R")
def test_path_heading_rate(ns):
    """Circles to starboard and port at several speeds, then random motions: psi^s from the kinematics."""
    # a circle of radius R at speed v: psi^s = +-v/R, p^2s = v^2/R towards the centre
    for R, v, psi in ((2.0, 1.0, 0.0), (0.5, 3.0, PI / 2), (4.0, 0.25, 2.5), (1.0, 2.0, -PI / 2)):
        for side in (1.0, -1.0):
            d1, d2, d3 = _kinematics(v, 0.0, 0.0, psi, side * v / R, 0.0)
            (_, ps, _), call = _ph(ns, d1, d2, d3)
            want = side * v / R
            assert abs(ps - want) < 1e-9, (
                f"{call}: a circle of radius {R:g} m sailed to {'starboard' if side > 0 else 'port'} at |p^s| = {v:g} "
                f"has psi^s = {want:+.6g}, got {ps:.6g}." + _ps_diagnose(ps, d1, d2, want))
    rng = np.random.default_rng(6063)
    for _ in range(200):
        v, v1, v2 = rng.uniform(0.2, 5.0), rng.uniform(-3, 3), rng.uniform(-3, 3)
        psi, w, w1 = rng.uniform(-PI, PI), rng.uniform(-2, 2), rng.uniform(-2, 2)
        d1, d2, d3 = _kinematics(v, v1, v2, psi, w, w1)
        (_, ps, _), call = _ph(ns, d1, d2, d3)
        assert abs(ps - w) < 1e-8 * max(1.0, abs(w)), (
            f"{call}: these are the derivatives of a point moving at |p^s| = {v:.4g} (changing at {v1:+.4g} per unit s) "
            f"with psi = {psi:.4f} rad turning at psi^s = {w:+.6g}; got psi^s = {ps:.6g}." + _ps_diagnose(ps, d1, d2, w))


def _ps2_diagnose(got, d1, d2, d3, want) -> str:
    x1, y1, x2, y2, x3, y3 = (float(v) for v in (*d1, *d2, *d3))
    c, q = x1 * y2 - x2 * y1, x1 * x1 + y1 * y1
    c1, q1 = x1 * y3 - x3 * y1, x1 * x2 + y1 * y2
    tol = 1e-8 * max(1.0, abs(want))
    if abs(got - c1 / q) < tol:
        return (" Only the first term of (5.2.5b): psi^s = c / q with q = |p^s|^2 changing along the path, so "
                "psi^2s = c'/q - c q'/q^2, the second term -2 c (x^s x^2s + y^s y^2s) / |p^s|^4.")
    if abs(got - (c1 / q - c * q1 / q ** 2)) < tol:
        return " The factor 2 of the second term is missing: d|p^s|^2/ds = 2 (x^s x^2s + y^s y^2s)."
    if abs(got - (c1 / q + 2 * c * q1 / q ** 2)) < tol:
        return " The second term of (5.2.5b) has a minus sign: d(1/q)/ds = -q'/q^2."
    if abs(got + want) < tol and abs(want) > 1e-9:
        return " The sign is flipped (use x^s y^3s - x^3s y^s, as in psi^s)."
    return ""


@graded(points=1, timeout=20.0, function="path_heading",
        hint="differentiate psi^s = c / q with c = x^s y^2s - x^2s y^s and q = |p^s|^2: c' = x^s y^3s - x^3s y^s, "
             "q' = 2 (x^s x^2s + y^s y^2s), psi^2s = c'/q - c q'/q^2 (5.2.5b)")
def test_path_heading_second_derivative(ns):
    """Random motions with changing speed and turn rate, and finite differences along random septic curves."""
    rng = np.random.default_rng(6064)
    for _ in range(200):
        v, v1, v2 = rng.uniform(0.2, 5.0), rng.uniform(-3, 3), rng.uniform(-3, 3)
        psi, w, w1 = rng.uniform(-PI, PI), rng.uniform(-2, 2), rng.uniform(-2, 2)
        d1, d2, d3 = _kinematics(v, v1, v2, psi, w, w1)
        (_, _, ps2), call = _ph(ns, d1, d2, d3)
        assert abs(ps2 - w1) < 1e-8 * max(1.0, abs(w1)), (
            f"{call}: a point moving at |p^s| = {v:.4g} (changing at {v1:+.4g}) with psi^s = {w:+.4g} and psi^2s = "
            f"{w1:+.6g}; got psi^2s = {ps2:.6g}." + _ps2_diagnose(ps2, d1, d2, d3, w1))
    for _ in range(20):
        P = np.cumsum(rng.uniform(0.3, 3.0, (8, 2)) * rng.choice([-1.0, 1.0], 2), axis=0)
        x, y = _curve(P)
        dx, dy = x.deriv(1), y.deriv(1)

        def psi_at(s):  # the heading (5.2.4) itself; its finite differences are the truth below
            return math.atan2(dy(s), dx(s))

        for theta in (float(v) for v in rng.uniform(0.1, 0.9, 3)):
            D = [np.array([x.deriv(r)(theta), y.deriv(r)(theta)]) for r in (1, 2, 3)]
            h1, h2 = 1e-5, 1e-4
            fd1 = _wrap(psi_at(theta + h1) - psi_at(theta - h1)) / (2 * h1)
            fd2 = (_wrap(psi_at(theta + h2) - psi_at(theta)) - _wrap(psi_at(theta) - psi_at(theta - h2))) / h2 ** 2
            (_, ps, ps2), call = _ph(ns, *D)
            assert abs(ps - fd1) < 1e-5 * max(1.0, abs(fd1)), (
                f"{call} (a septic curve at theta = {theta:.3f}): psi = atan2(y^s, x^s) changes at about {fd1:.6g} per "
                f"unit s (central finite difference), got psi^s = {ps:.6g}." + _ps_diagnose(ps, D[0], D[1], fd1))
            assert abs(ps2 - fd2) < 1e-4 * max(1.0, abs(fd2)), (
                f"{call} (a septic curve at theta = {theta:.3f}): the second finite difference of psi = atan2(y^s, x^s) "
                f"is about {fd2:.6g} per unit s^2, got psi^2s = {ps2:.6g}." + _ps2_diagnose(ps2, *D, fd2))
