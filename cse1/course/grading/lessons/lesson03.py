"""Graded tests of lesson 03 — from A* to hybrid A*.

The student's functions (``course/solutions/03_hybrid_astar.ipynb``):

* ``straight_primitive(x, y, psi, length, dpsi) -> (x1, y1, psi1)``: turn by dpsi, then go
  ``length`` along psi + dpsi (NE frame: x += L cos, y += L sin);
* ``arc_primitive(x, y, psi, radius, angle, direction) -> (x1, y1, psi1)``: a circular arc,
  direction +1 starboard (centre of the turn to starboard), -1 port;
* ``segment_hits_cell(p0, p1, i, j, cell) -> bool``: the closed segment touches the closed
  cell North [i dX, (i+1) dX] x East [j dY, (j+1) dY].

Independent truth only: end poses worked out by hand in this file, geometric invariants, and
brute-force sampling of segments (exact rational sampling for integer segments, 1e-4 m steps
for random real ones); nothing from ``cse1.guidance.hybrid_astar``.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from cse1.course.grading import graded
from cse1.course.grading.answers import same_angle as _same_angle

TOL = 1e-9


def _pose(res, call) -> tuple[float, float, float]:
    try:
        x1, y1, psi1 = (float(v) for v in res)
    except (TypeError, ValueError):
        raise AssertionError(f"{call} should return a tuple (x1, y1, psi1) of floats, got {res!r}") from None
    assert all(math.isfinite(v) for v in (x1, y1, psi1)), f"{call} returned NaN or inf: {res!r}"
    return x1, y1, psi1


def _check_pose(got, want, call, diagnose=None) -> None:
    ok = (math.isclose(got[0], want[0], abs_tol=TOL) and math.isclose(got[1], want[1], abs_tol=TOL)
          and _same_angle(got[2], want[2]))
    if not ok:
        extra = diagnose(got) if diagnose else ""
        raise AssertionError(f"{call} should end at (x, y, psi) = ({want[0]:.4f}, {want[1]:.4f}, {want[2]:.4f}), "
                             f"got ({got[0]:.4f}, {got[1]:.4f}, {got[2]:.4f}).{extra}")


# --------------------------------------------------------------------------------------------
# Exercise 1: straight primitives
# --------------------------------------------------------------------------------------------

def _straight_diag(x, y, psi, L, dpsi):
    def diagnose(got):
        p1 = psi + dpsi
        if dpsi != 0 and math.isclose(got[0], x + L * math.cos(psi), abs_tol=1e-9) and math.isclose(got[1], y + L * math.sin(psi), abs_tol=1e-9):
            return " The segment must go along the new heading psi + dpsi (turn first, then go)."
        if math.isclose(got[0], x + L * math.sin(p1), abs_tol=1e-9) and math.isclose(got[1], y + L * math.cos(p1), abs_tol=1e-9):
            return " sin and cos are swapped: x is North, so x += L cos(psi), y (East) += L sin(psi)."
        if math.isclose(got[0], x + L * math.cos(psi - dpsi), abs_tol=1e-9) and math.isclose(got[1], y + L * math.sin(psi - dpsi), abs_tol=1e-9):
            return " The turn has the wrong sign: psi1 = psi + dpsi (positive dpsi turns to starboard, towards East from North)."
        return ""
    return diagnose


@graded(points=2, timeout=10.0, function="straight_primitive",
        hint="x is North and y East: heading 0 goes North (x grows), pi/2 East (y grows); x1 = x + L cos(psi + dpsi), "
             "y1 = y + L sin(psi + dpsi), psi1 = psi + dpsi")
def test_straight_by_hand(ns):
    """Length 2 from (1, 3) heading North, East, South, West; then turns of +-90 deg and 30 deg."""
    f = ns["straight_primitive"]
    cases = [
        ((1.0, 3.0, 0.0, 2.0, 0.0), (3.0, 3.0, 0.0)),                 # North
        ((1.0, 3.0, math.pi / 2, 2.0, 0.0), (1.0, 5.0, math.pi / 2)),   # East
        ((1.0, 3.0, math.pi, 2.0, 0.0), (-1.0, 3.0, math.pi)),         # South
        ((1.0, 3.0, -math.pi / 2, 2.0, 0.0), (1.0, 1.0, -math.pi / 2)), # West
        ((0.0, 0.0, 0.0, 2.0, math.pi / 2), (0.0, 2.0, math.pi / 2)),   # turn to starboard: East
        ((0.0, 0.0, 0.0, 2.0, -math.pi / 2), (0.0, -2.0, -math.pi / 2)),  # to port: West
        ((5.0, 5.0, math.pi / 2, 4.0, -math.pi / 6), (5.0 + 2.0, 5.0 + 4.0 * math.sqrt(3) / 2, math.pi / 3)),
    ]
    for args, want in cases:
        call = "straight_primitive(%s)" % ", ".join(f"{a:.4g}" for a in args)
        _check_pose(_pose(f(*args), call), want, call, _straight_diag(*args))


@graded(points=1, timeout=10.0, function="straight_primitive",
        hint="the end point is exactly `length` from the start, in the direction of psi + dpsi")
def test_straight_invariants(ns):
    """Random poses: distance = length, bearing of the move = psi1 = psi + dpsi."""
    f = ns["straight_primitive"]
    rng = np.random.default_rng(303)
    for _ in range(50):
        x, y = rng.uniform(-20, 20, 2)
        psi, dpsi = rng.uniform(-math.pi, math.pi), rng.uniform(-0.6, 0.6)
        L = rng.uniform(0.1, 6.0)
        call = f"straight_primitive({x:.3f}, {y:.3f}, {psi:.3f}, {L:.3f}, {dpsi:.3f})"
        x1, y1, psi1 = _pose(f(x, y, psi, L, dpsi), call)
        assert _same_angle(psi1, psi + dpsi), f"{call}: psi1 should be psi + dpsi = {psi + dpsi:.4f}, got {psi1:.4f}"
        assert math.isclose(math.hypot(x1 - x, y1 - y), L, rel_tol=1e-9), (
            f"{call}: the end is {math.hypot(x1 - x, y1 - y):.4f} m from the start, not length = {L:.4f} m")
        assert _same_angle(math.atan2(y1 - y, x1 - x), psi1), (
            f"{call}: the move points at {math.atan2(y1 - y, x1 - x):.4f} rad (atan2(East, North)), not along psi1 = "
            f"{psi1:.4f}.{_straight_diag(x, y, psi, L, dpsi)((x1, y1, psi1))}")


# --------------------------------------------------------------------------------------------
# Exercise 2: arcs
# --------------------------------------------------------------------------------------------

def _arc_diag(x, y, psi, R, th, s):
    def end(sign_turn, swap):
        p1 = psi + sign_turn * th
        dx = sign_turn * R * (math.sin(p1) - math.sin(psi))
        dy = -sign_turn * R * (math.cos(p1) - math.cos(psi))
        return (x + dy, y + dx) if swap else (x + dx, y + dy)

    def diagnose(got):
        if math.isclose(got[0], end(-s, False)[0], abs_tol=1e-9) and math.isclose(got[1], end(-s, False)[1], abs_tol=1e-9):
            return " Port and starboard are swapped: direction +1 turns to starboard (psi grows, clockwise seen from above, North up)."
        if math.isclose(got[0], end(s, True)[0], abs_tol=1e-9) and math.isclose(got[1], end(s, True)[1], abs_tol=1e-9):
            return " North and East are swapped (sin/cos confusion): x is North, y East."
        if not _same_angle(got[2], psi + s * th):
            return f" The end heading should be psi + direction * angle = {psi + s * th:.4f}."
        return ""
    return diagnose


@graded(points=2, timeout=10.0, function="arc_primitive",
        hint="quarter circle of radius R from heading North to starboard ends R North and R East of the start, "
             "heading East; to port it ends R North and R West, heading West")
def test_arc_quarter_circles_by_hand(ns):
    """Quarter circles (R = 2) from the four headings, to port and starboard; a half circle; a small radius."""
    f = ns["arc_primitive"]
    q, R = math.pi / 2, 2.0
    cases = [
        ((0.0, 0.0, 0.0, R, q, +1), (2.0, 2.0, q)),               # North -> East
        ((0.0, 0.0, 0.0, R, q, -1), (2.0, -2.0, -q)),             # North -> West
        ((0.0, 0.0, q, R, q, +1), (-2.0, 2.0, math.pi)),          # East -> South
        ((0.0, 0.0, q, R, q, -1), (2.0, 2.0, 0.0)),               # East -> North
        ((1.0, 1.0, math.pi, R, q, +1), (-1.0, -1.0, 3 * q)),     # South -> West
        ((1.0, 1.0, -q, R, q, +1), (3.0, -1.0, 0.0)),             # West -> North
        ((1.0, 1.0, -q, R, q, -1), (-1.0, -1.0, -math.pi)),       # West -> South
        ((0.0, 0.0, 0.0, R, math.pi, +1), (0.0, 4.0, math.pi)),   # half circle to starboard
        ((10.0, 20.0, 0.0, 0.5, q, -1), (10.5, 19.5, -q)),
    ]
    for args, want in cases:
        call = "arc_primitive(%s)" % ", ".join(f"{a:.4g}" for a in args)
        _check_pose(_pose(f(*args), call), want, call, _arc_diag(*args))


@graded(points=2, timeout=10.0, function="arc_primitive",
        hint="the end lies on the circle of radius R around the centre p + direction R (-sin psi, cos psi), at the "
             "chord 2 R sin(angle / 2) from the start; psi1 = psi + direction * angle")
def test_arc_invariants(ns):
    """Random arcs: chord 2R sin(theta/2), heading change direction*theta, centre to starboard for +1, port for -1."""
    f = ns["arc_primitive"]
    rng = np.random.default_rng(3031)
    for k in range(60):
        x, y = rng.uniform(-20, 20, 2)
        psi = rng.uniform(-math.pi, math.pi)
        R = rng.uniform(0.5, 5.0)
        th = rng.uniform(0.05, 3.0)
        s = 1 if k % 2 == 0 else -1
        call = f"arc_primitive({x:.3f}, {y:.3f}, {psi:.3f}, {R:.3f}, {th:.3f}, {s:+d})"
        got = _pose(f(x, y, psi, R, th, s), call)
        x1, y1, psi1 = got
        diag = _arc_diag(x, y, psi, R, th, s)(got)
        assert _same_angle(psi1, psi + s * th), f"{call}: psi1 should be psi + direction * angle = {psi + s * th:.4f}, got {psi1:.4f}.{diag}"
        chord = math.hypot(x1 - x, y1 - y)
        assert math.isclose(chord, 2 * R * math.sin(th / 2), rel_tol=1e-9, abs_tol=1e-12), (
            f"{call}: the end is {chord:.4f} m from the start; an arc of radius R through angle theta has the chord "
            f"2 R sin(theta/2) = {2 * R * math.sin(th / 2):.4f} m.{diag}")
        # the centre of the turn: to starboard (+1) of the start heading, the same distance R from both ends
        cx, cy = x - s * R * math.sin(psi), y + s * R * math.cos(psi)
        assert math.isclose(math.hypot(x1 - cx, y1 - cy), R, rel_tol=1e-9), (
            f"{call}: the end should lie on the circle of radius R = {R:.3f} around the centre ({cx:.3f}, {cy:.3f}) "
            f"{'to starboard' if s > 0 else 'to port'} of the start, but is {math.hypot(x1 - cx, y1 - cy):.4f} m from it.{diag}")


# --------------------------------------------------------------------------------------------
# Exercise 3: segment against a closed cell
# --------------------------------------------------------------------------------------------

def _hits(ns, p0, p1, i, j, cell) -> bool:
    call = f"segment_hits_cell({tuple(p0)}, {tuple(p1)}, {i}, {j}, {tuple(cell)})"
    res = ns["segment_hits_cell"](np.array(p0, dtype=float), np.array(p1, dtype=float), i, j, tuple(float(c) for c in cell))
    assert isinstance(res, (bool, np.bool_)), f"{call} should return True or False, got {type(res).__name__}: {res!r}"
    return bool(res)


def _exact_truth(p0, p1, i, j, cell) -> bool:
    """Integer segments and cells: sample t = m / (2 |dx| |dy|) exactly (Fractions).

    All crossings of the grid lines x = k dX, y = k dY (integers) happen at multiples of
    1 / |dx| or 1 / |dy|; between two crossings the point stays in the same closed cells, so the
    crossings and the midpoints between them are enough: brute force, but exact.
    """
    (x0, y0), (x1, y1) = p0, p1
    dx, dy = x1 - x0, y1 - y0
    n = 2 * max(abs(dx), 1) * max(abs(dy), 1)
    dX, dY = cell
    for m in range(n + 1):
        t = Fraction(m, n)
        x, y = x0 + t * dx, y0 + t * dy
        if i * dX <= x <= (i + 1) * dX and j * dY <= y <= (j + 1) * dY:
            return True
    return False


def _describe(p0, p1, i, j, cell, want) -> str:
    if want:
        return (f"the segment {tuple(p0)} -> {tuple(p1)} touches cell ({i}, {j}) = North [{i * cell[0]:g}, {(i + 1) * cell[0]:g}] "
                f"x East [{j * cell[1]:g}, {(j + 1) * cell[1]:g}] (closed: a corner or an edge counts)")
    return (f"the segment {tuple(p0)} -> {tuple(p1)} does not touch cell ({i}, {j}) = North [{i * cell[0]:g}, "
            f"{(i + 1) * cell[0]:g}] x East [{j * cell[1]:g}, {(j + 1) * cell[1]:g}]")


@graded(points=2, timeout=10.0, function="segment_hits_cell",
        hint="closed rectangles: a segment through a corner point or along an edge touches the cell; a segment "
             "crossing the cell with both ends outside touches it too; mind North = first index with dX")
def test_cell_by_hand(ns):
    """Crossings with both ends outside, corner touches, edge grazes, near misses, a point, and dX != dY."""
    c3 = (3.0, 3.0)
    cases = [
        ((0.0, 0.0), (6.0, 6.0), 1, 1, c3, True),    # diagonal through cell (1, 1)
        ((0.0, 0.0), (6.0, 6.0), 0, 1, c3, True),    # ... and through the corner (3, 3) of (0, 1)
        ((0.0, 0.0), (6.0, 6.0), 1, 0, c3, True),    # ... and of (1, 0)
        ((0.0, 0.0), (6.0, 6.0), 2, 0, c3, False),
        ((-1.0, 4.0), (4.0, -1.0), 0, 0, c3, True),  # crosses cell (0, 0) with both ends outside
        ((2.0, 4.0), (4.0, 2.0), 1, 1, c3, True),    # through the corner (3, 3) of cell (1, 1), ends outside
        ((2.0, 4.0), (4.0, 2.1), 0, 0, c3, False),   # just misses that corner of (0, 0)
        ((3.0, 0.5), (3.0, 2.5), 0, 0, c3, True),    # runs along the North edge of (0, 0)
        ((3.0, 0.5), (3.0, 2.5), 1, 0, c3, True),    # = the South edge of (1, 0)
        ((3.0001, 0.5), (3.0001, 2.5), 0, 0, c3, False),
        ((7.0, 6.0), (8.0, 9.0), 2, 1, c3, True),    # starts on the East edge of (2, 1)
        ((9.0, 6.0), (12.0, 6.0), 3, 2, c3, True),   # along the edge between (3, 1) and (3, 2)
        ((9.0, 6.0), (12.0, 6.0), 3, 3, c3, False),
        ((4.0, 4.0), (4.0, 4.0), 1, 1, c3, True),    # a single point inside
        ((6.0, 6.0), (6.0, 6.0), 1, 1, c3, True),    # a single point on the corner
        ((5.0, 1.0), (5.0, 2.0), 0, 1, (3.0, 1.0), False),  # dX = 3 (North), dY = 1 (East): point row 1
        ((5.0, 1.0), (5.0, 2.0), 1, 1, (3.0, 1.0), True),
        ((5.0, 1.0), (5.0, 2.0), 1, 2, (3.0, 1.0), True),   # touches at y = 2, the West edge of column 2
        ((5.0, 1.0), (5.0, 2.0), 1, 5, (3.0, 1.0), False),  # the transposed reading (row 1 = East 1-2 m) would hit
        ((5.0, 1.0), (5.0, 2.0), 1, 0, (3.0, 1.0), True),   # ... and y = 1, the East edge of column 0
        ((1.0, 5.0), (2.0, 5.0), 1, 1, (1.0, 3.0), True),   # dX = 1, dY = 3: North 1-2 m is row 1, East 5 m column 1
        ((1.0, 5.0), (2.0, 5.0), 5, 1, (1.0, 3.0), False),
    ]
    for p0, p1, i, j, cell, want in cases:
        for a, b in ((p0, p1), (p1, p0)):
            got = _hits(ns, a, b, i, j, cell)
            assert got == want, f"segment_hits_cell({a}, {b}, {i}, {j}, {cell}) returned {got}, but {_describe(a, b, i, j, cell, want)}"


@graded(points=2, timeout=20.0, function="segment_hits_cell",
        hint="corner touches and edge grazes are common on integer coordinates: an interval of t that shrinks to a "
             "single point still counts (use <=, not <), and a segment parallel to an axis needs its own case")
def test_cell_integer_segments_exact(ns):
    """Random seeded segments with integer end points on integer cells (many exact corner touches and grazes)."""
    rng = np.random.default_rng(3032)
    n_true = n_touch = 0
    for _ in range(400):
        cell = tuple(int(v) for v in rng.choice([1, 2, 3], 2))
        p0 = tuple(int(v) for v in rng.integers(-2, 10, 2))
        p1 = tuple(int(v) for v in rng.integers(-2, 10, 2))
        if rng.random() < 0.2:                        # axis-parallel segments
            p1 = (p0[0], p1[1]) if rng.random() < 0.5 else (p1[0], p0[1])
        i, j = (int(v) for v in rng.integers(-1, 5, 2))
        want = _exact_truth(p0, p1, i, j, cell)
        n_true += want
        got = _hits(ns, p0, p1, i, j, cell)
        assert got == want, f"segment_hits_cell({p0}, {p1}, {i}, {j}, {cell}) returned {got}, but {_describe(p0, p1, i, j, cell, want)}"
    assert n_true > 40


@graded(points=1, timeout=30.0, function="segment_hits_cell",
        hint="the segment is p0 + t (p1 - p0) for t in [0, 1]; both ends may lie outside the cell while the middle crosses it")
def test_cell_random_segments_sampled(ns):
    """Random real segments against 1e-4 m brute-force sampling (segments passing within 1e-3 m of a cell skipped)."""
    rng = np.random.default_rng(3033)
    checked = 0
    for _ in range(300):
        cell = tuple(rng.uniform(0.5, 3.0, 2))
        i, j = (int(v) for v in rng.integers(0, 3, 2))
        centre = np.array([(i + 0.5) * cell[0], (j + 0.5) * cell[1]])
        p0 = centre + rng.uniform(-4, 4, 2)
        p1 = centre + rng.uniform(-4, 4, 2)
        n = max(1, int(math.ceil(np.hypot(*(p1 - p0)) / 1e-4)))
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        pts = p0 + t * (p1 - p0)
        lo, hi = np.array([i * cell[0], j * cell[1]]), np.array([(i + 1) * cell[0], (j + 1) * cell[1]])
        gap = np.hypot(*np.maximum(np.maximum(lo - pts, pts - hi), 0.0).T).min()
        if 0.0 < gap <= 1e-3:
            continue                                   # too close to call by sampling
        want = bool(gap == 0.0)
        p0, p1, cell = tuple(map(float, p0)), tuple(map(float, p1)), tuple(map(float, cell))
        got = _hits(ns, p0, p1, i, j, cell)
        assert got == want, (f"segment_hits_cell({tuple(np.round(p0, 4))}, {tuple(np.round(p1, 4))}, {i}, {j}, "
                             f"{tuple(np.round(cell, 4))}) returned {got}, but sampling the segment every 1e-4 m "
                             f"{'finds a point in' if want else 'stays ' + format(gap, '.3g') + ' m away from'} the cell")
        checked += 1
    assert checked > 250
