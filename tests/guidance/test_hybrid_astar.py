"""Hybrid A* (cse1.guidance.hybrid_astar) and the grid A* baseline, against independent truth.

Truth written here, not taken from the module: segment-box intersection by the separating-axis
test, arc-box intersection by circle-edge intersection with the arc's angular sweep, dense
sampling (1 mm) along every primitive, arcs reconstructed from waypoints and headings alone,
4-connectivity by scipy.ndimage, and shortest grid paths by scipy's Dijkstra. Random maps and
segments are seeded.

The corner rule under test (docs/hybrid_astar.md): obstructed cells are *closed* rectangles, so a
primitive that touches one - through its interior, along an edge, or at a corner point -
collides.

Thesis relations (6.4.1) asserted only where they hold robustly: on the (deterministic)
evaluation map, and on random maps only as the clear majority / mean effects measured while
writing these tests (see docs/hybrid_astar.md for the numbers).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import dijkstra

from cse1.errors import Cse1Error, InputError, NonFiniteError, ParameterError, ShapeError
from cse1.guidance import hybrid_astar as ha
from cse1.guidance.grid_astar import grid_astar
from cse1.guidance.hybrid_astar import (
    R_MIN,
    HybridAStarParams,
    cell_exit_length,
    plan,
    primitive_cells,
    thesis_segment_cells,
    turn_lower_bound,
)
from cse1.systems import evaluation as ev
from cse1.systems.scenarios import evaluation_map

CELL = (3.0, 3.0)
D_SEG = math.sqrt(18.0 + 1e-5)  # (4.2.7) for 3 m cells
EPS = 1e-9


# --------------------------------------------------------------------------------------------
# independent geometry
# --------------------------------------------------------------------------------------------


def seg_touches_box(p0, p1, box, tol=EPS) -> bool:
    """Separating-axis test: closed segment p0-p1 against the closed box (inflated by tol)."""
    x0, x1, y0, y1 = box[0] - tol, box[1] + tol, box[2] - tol, box[3] + tol
    if max(p0[0], p1[0]) < x0 or min(p0[0], p1[0]) > x1 or max(p0[1], p1[1]) < y0 or min(p0[1], p1[1]) > y1:
        return False
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    n = math.hypot(dx, dy)
    if n == 0.0:
        return True
    # signed distances of the box corners from the segment's line
    sd = [((cx - p0[0]) * dy - (cy - p0[1]) * dx) / n for cx in (x0, x1) for cy in (y0, y1)]
    return not (min(sd) > 0.0 or max(sd) < 0.0)


def arc_points(x0, y0, psi0, kappa, length, step=1e-3):
    s = np.linspace(0.0, length, max(2, math.ceil(length / step) + 1))
    if kappa == 0.0:
        return np.stack([x0 + s * math.cos(psi0), y0 + s * math.sin(psi0)], 1)
    psi = psi0 + kappa * s
    return np.stack([x0 + (np.sin(psi) - math.sin(psi0)) / kappa, y0 - (np.cos(psi) - math.cos(psi0)) / kappa], 1)


def arc_touches_box(x0, y0, psi0, kappa, length, box, tol=EPS) -> bool:
    """Arc against closed box: an end inside, or the circle meets an edge within the sweep."""
    if kappa == 0.0:
        return seg_touches_box((x0, y0), (x0 + length * math.cos(psi0), y0 + length * math.sin(psi0)), box, tol)
    R = 1.0 / kappa  # signed
    cx, cy = x0 - R * math.sin(psi0), y0 + R * math.cos(psi0)  # centre, (4.2.11)
    r = abs(R)
    bx0, bx1, by0, by1 = box[0] - tol, box[1] + tol, box[2] - tol, box[3] + tol
    ends = arc_points(x0, y0, psi0, kappa, length, step=max(length, 1e-9))[[0, -1]]
    for ex, ey in ends:
        if bx0 <= ex <= bx1 and by0 <= ey <= by1:
            return True
    sweep = abs(kappa) * length
    # polar angle of the start point about the centre; the point moves with sign(kappa)
    a0 = math.atan2(y0 - cy, x0 - cx)
    sgn = 1.0 if kappa > 0 else -1.0

    def in_sweep(px, py):
        a = math.atan2(py - cy, px - cx)
        return ((a - a0) * sgn) % (2 * math.pi) <= sweep + 1e-12

    for X in (bx0, bx1):  # vertical edges x = X, y in [by0, by1]
        d = r * r - (X - cx) ** 2
        if d >= -1e-12:
            for sy in (1.0, -1.0):
                py = cy + sy * math.sqrt(max(d, 0.0))
                if by0 <= py <= by1 and in_sweep(X, py):
                    return True
    for Y in (by0, by1):
        d = r * r - (Y - cy) ** 2
        if d >= -1e-12:
            for sx in (1.0, -1.0):
                px = cx + sx * math.sqrt(max(d, 0.0))
                if bx0 <= px <= bx1 and in_sweep(px, Y):
                    return True
    return False


def box_of(i, j, cell=CELL):
    return (i * cell[0], (i + 1) * cell[0], j * cell[1], (j + 1) * cell[1])


def cells_by_truth(x0, y0, psi0, kappa, length, pts):
    """Cells the analytic test finds, among those within one cell of the sampled points."""
    lo = np.floor(pts.min(axis=0) / 3.0).astype(int) - 1
    hi = np.floor(pts.max(axis=0) / 3.0).astype(int) + 2
    return {(i, j) for i in range(lo[0], hi[0]) for j in range(lo[1], hi[1])
            if arc_touches_box(x0, y0, psi0, kappa, length, box_of(i, j))}


def sampled_cells(pts, cell=CELL):
    return set(map(tuple, np.floor(pts / np.array(cell)).astype(int)))


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


# --------------------------------------------------------------------------------------------
# exact segment / arc - cell checks
# --------------------------------------------------------------------------------------------


def test_segment_cutting_a_cell_corner_touches_that_cell():
    # x + y = 5.9 clips a 0.1 m triangle off the corner (3, 3) of cell (0, 0)
    p0, p1 = (2.0, 3.9), (3.9, 2.0)
    psi = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
    cells = primitive_cells(*p0, psi, 0.0, math.dist(p0, p1), CELL)
    assert cells == {(0, 1), (0, 0), (1, 0)}
    assert (1, 1) not in cells  # x + y < 6 never reaches the cell North-East of the corner


def test_segment_grazing_an_edge_touches_both_cells_and_a_hair_off_only_one():
    along = primitive_cells(0.5, 3.0, 0.0, 0.0, 2.0, CELL)  # exactly on y = 3 (East edge of (0, 0))
    assert along == {(0, 0), (0, 1)}
    off = primitive_cells(0.5, 3.0 + 1e-6, 0.0, 0.0, 2.0, CELL)
    assert off == {(0, 1)}
    ending = primitive_cells(1.0, 4.0, math.atan2(-1.0, 1.0), 0.0, math.sqrt(2.0), CELL)  # ends on y = 3
    assert (0, 0) in ending


def test_segment_through_the_corner_between_two_diagonal_cells_touches_all_four():
    # from the centre of (0, 1) to the centre of (1, 0), exactly through the corner (3, 3)
    cells = primitive_cells(1.5, 4.5, -math.pi / 4, 0.0, 3.0 * math.sqrt(2.0), CELL)
    assert cells == {(0, 0), (0, 1), (1, 0), (1, 1)}
    occ = np.zeros((2, 2), bool)
    occ[0, 0] = occ[1, 1] = True  # the diagonal pair; the segment's own cells (0, 1), (1, 0) are free
    assert ha.primitive_collides(occ, CELL, 1.5, 4.5, -math.pi / 4, 0.0, 3.0 * math.sqrt(2.0))
    # the independent separating-axis test agrees: both diagonal cells are touched (at the corner)
    end = (4.5, 1.5)
    assert seg_touches_box((1.5, 4.5), end, box_of(0, 0), tol=0.0)
    assert seg_touches_box((1.5, 4.5), end, box_of(1, 1), tol=0.0)


def test_arc_tangent_to_an_edge_touches_the_cell_beyond():
    # circle of radius 1.5 about (1.5, 1.5): its top (3, 1.5) touches the edge x = 3 of cell (1, 0)
    # start at (1.5, 0.0) heading North, turning to starboard (kappa > 0): centre (1.5, 1.5)
    k = 1.0 / 1.5
    quarter = 0.5 * math.pi * 1.5
    cells = primitive_cells(1.5, 0.0, 0.0, k, quarter, CELL)
    assert (1, 0) in cells
    smaller = primitive_cells(1.5, 0.0, 0.0, 1.0 / 1.49, 0.5 * math.pi * 1.49, CELL)
    assert (1, 0) not in smaller


def test_segments_against_separating_axis_truth_and_sampling():
    rng = np.random.default_rng(11)
    for _ in range(300):
        p0 = rng.uniform(-1.0, 16.0, 2)
        # a third of them start on grid lines or corners, to exercise the contact cases
        if rng.random() < 0.33:
            p0 = np.round(p0 / 3.0) * 3.0 if rng.random() < 0.5 else np.array([round(p0[0] / 3) * 3, p0[1]])
        psi = rng.uniform(-math.pi, math.pi)
        if rng.random() < 0.2:
            psi = rng.integers(-4, 5) * math.pi / 4
        L = rng.uniform(0.0, 9.0)
        exact = primitive_cells(p0[0], p0[1], psi, 0.0, L, CELL)
        pts = arc_points(p0[0], p0[1], psi, 0.0, L)
        truth = cells_by_truth(p0[0], p0[1], psi, 0.0, L, pts)
        assert exact == truth, (p0, psi, L)
        assert sampled_cells(pts) <= exact


def test_arcs_against_circle_edge_truth_and_sampling():
    rng = np.random.default_rng(12)
    for _ in range(250):
        p0 = rng.uniform(0.0, 15.0, 2)
        psi = rng.uniform(-math.pi, math.pi)
        kappa = rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 2.0)
        L = rng.uniform(0.0, 1.2 * 2 * math.pi / abs(kappa))
        exact = primitive_cells(p0[0], p0[1], psi, kappa, L, CELL)
        pts = arc_points(p0[0], p0[1], psi, kappa, L)
        truth = cells_by_truth(p0[0], p0[1], psi, kappa, L, pts)
        assert exact == truth, (p0, psi, kappa, L)
        assert sampled_cells(pts) <= exact


def test_bresenham_style_check_misses_a_cell_the_exact_check_catches():
    # from the centre of (0, 0) at 30 deg: the segment passes through (1, 0) before reaching (1, 1)
    psi = math.pi / 6
    end = (1.5 + D_SEG * math.cos(psi), 1.5 + D_SEG * math.sin(psi))
    thesis = thesis_segment_cells((1.5, 1.5), end, CELL)
    exact = primitive_cells(1.5, 1.5, psi, 0.0, D_SEG, CELL)
    assert (1, 0) in exact and (1, 0) not in thesis
    assert seg_touches_box((1.5, 1.5), end, box_of(1, 0))  # truth: it does cross (1, 0)
    occ = np.zeros((3, 3), bool)
    occ[1, 0] = True
    checker = ha._Checker(occ, CELL, 1e-9)
    assert checker.collides(1.5, 1.5, psi, 0.0, D_SEG)
    assert not checker.collides_thesis(1.5, 1.5, psi, 0.0, D_SEG)


def test_thesis_checks_look_at_a_subset_of_the_touched_cells_and_miss_some():
    rng = np.random.default_rng(21)
    missed_seg = missed_arc = 0
    for _ in range(200):
        p0 = rng.uniform(3.0, 12.0, 2)
        psi = rng.uniform(-math.pi, math.pi)
        end = (p0[0] + D_SEG * math.cos(psi), p0[1] + D_SEG * math.sin(psi))
        exact = primitive_cells(p0[0], p0[1], psi, 0.0, D_SEG, CELL)
        thesis = thesis_segment_cells(p0, end, CELL)
        assert thesis <= exact
        missed_seg += len(exact - thesis - {(int(p0[0] // 3), int(p0[1] // 3))}) > 0
        kappa = rng.choice([-1.0, 1.0]) / 2.368
        L = cell_exit_length(p0[0], p0[1], psi, kappa, CELL) + 1e-6
        exact = primitive_cells(p0[0], p0[1], psi, kappa, L, CELL)
        sampled = ha._thesis_arc_cells(p0[0], p0[1], psi, kappa, L, 3.0, 3.0)
        assert sampled <= exact
        missed_arc += len(exact - sampled - {(int(p0[0] // 3), int(p0[1] // 3))}) > 0
    # the segment check misses a third cell on many primitives; the arc sampling misses none on
    # arcs that stop at the first new cell (only a measure-zero corner touch could be missed):
    # the thesis' claim that its kinematic primitives are feasible holds for the arcs themselves
    assert missed_seg > 40
    assert missed_arc == 0


def test_thesis_check_lets_a_planned_path_cut_an_obstacle_and_the_exact_one_does_not():
    """Fig. 6.4.2b on the reconstructed evaluation map."""
    occ, cell, start, goal = evaluation_map()
    bad = plan(occ, cell, start, goal, "straight", collision="thesis")
    good = plan(occ, cell, start, goal, "straight")
    assert bad.found and good.found
    cut = [p for p in bad.primitives if _segment_hits(occ, cell, p)]
    assert cut, "the thesis' check should let a primitive cut an obstructed cell on this map"
    assert not [p for p in good.primitives if _segment_hits(occ, cell, p)]


def _segment_hits(occ, cell, prim) -> bool:
    x0, y0, psi0, kappa, L = prim
    return any(arc_touches_box(x0, y0, psi0, kappa, L, box_of(i, j, cell)) for i, j in np.argwhere(occ))


def test_cell_exit_is_the_first_boundary_crossing():
    rng = np.random.default_rng(5)
    for _ in range(200):
        p = rng.uniform(0.2, 8.8, 2)
        psi = rng.uniform(-math.pi, math.pi)
        kappa = rng.choice([0.0, 1.0 / 2.368, -1.0 / 2.368])
        s = cell_exit_length(p[0], p[1], psi, kappa, CELL)
        i, j = int(p[0] // 3), int(p[1] // 3)
        inside = arc_points(p[0], p[1], psi, kappa, s - 1e-6, step=1e-3)
        b = box_of(i, j)
        assert np.all((inside[:, 0] >= b[0] - EPS) & (inside[:, 0] <= b[1] + EPS)
                      & (inside[:, 1] >= b[2] - EPS) & (inside[:, 1] <= b[3] + EPS))
        after = arc_points(p[0], p[1], psi, kappa, s + 1e-6, step=s + 1e-6)[-1]
        assert not (b[0] <= after[0] <= b[1] and b[2] <= after[1] <= b[3])
        # the thesis' increments d(theta) = dX / (12 R) (4.2.12) stop at or after the exact exit
        if kappa != 0.0:
            step = 3.0 / 12.0
            k = 1
            while True:
                q = arc_points(p[0], p[1], psi, kappa, k * step, step=k * step)[-1]
                if not (b[0] <= q[0] <= b[1] and b[2] <= q[1] <= b[3]):
                    break
                k += 1
            assert s <= k * step + 1e-12


def test_a_turn_circle_inside_a_cell_never_exits():
    assert cell_exit_length(1.5, 1.0, 0.0, 1.0 / 0.4, CELL) == math.inf


# --------------------------------------------------------------------------------------------
# plans on random maps, checked independently
# --------------------------------------------------------------------------------------------


def random_map(rng, n=14, density=0.15):
    occ = rng.random((n, n)) < density
    occ[0, n - 1] = occ[1, n - 1] = occ[n - 1, 0] = False
    return occ


def synthetic_activity(occ, goal, cell=CELL):
    """A landscape shaped like the BINN's (target -0.5, decaying with the cell distance, obstacles > 0)."""
    n, m = occ.shape
    ti, tj = int(goal[0] // cell[0]), int(goal[1] // cell[1])
    ii, jj = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    d = np.maximum(abs(ii - ti), abs(jj - tj))
    z = -0.5 * np.exp(-0.8 * d)
    z[occ] = 0.5
    return z


def check_path(res, occ, cell, start, goal, primitives):
    """Collision, turn-limit and end checks of a found path from waypoints and headings only."""
    p = res.params
    wp, hd = res.waypoints, res.headings
    assert wp.shape[1] == 2 and hd.shape == (wp.shape[0],)
    np.testing.assert_allclose(wp[0], start[:2], atol=0)
    assert hd[0] == pytest.approx(start[2])
    assert math.dist(wp[-1], goal) <= p.goal_radius + 1e-9
    obstacles = [box_of(i, j, cell) for i, j in np.argwhere(occ)]
    nx, ny = occ.shape
    turns = 0.0
    length = 0.0
    for k in range(wp.shape[0] - 1):
        a, b = wp[k], wp[k + 1]
        D = math.dist(a, b)
        bearing = math.atan2(b[1] - a[1], b[0] - a[0])
        if primitives == "straight":
            dpsi = wrap(bearing - hd[k])
            assert abs(dpsi) <= p.beta + 1e-9  # heading change per primitive <= beta
            assert hd[k + 1] == pytest.approx(hd[k] + dpsi, abs=1e-9)
            last = k == wp.shape[0] - 2
            assert D == pytest.approx(D_SEG, abs=1e-9) or (last and D <= D_SEG + 1e-9)
            prim = (a[0], a[1], bearing, 0.0, D)
            turns += abs(dpsi)
            length += D
        else:
            alpha = wrap(bearing - hd[k])  # the arc tangent to hd[k] through b
            kappa = 2.0 * math.sin(alpha) / D if abs(alpha) > 1e-9 else 0.0
            # curvature within the vessel's limit (rel. 1e-6: kappa from (D, alpha) of short arcs)
            assert abs(kappa) <= (1.0 / R_MIN) * (1 + 1e-6)
            assert abs(kappa) <= (1.0 / p.turn_radius) * (1 + 1e-6)
            assert wrap(hd[k + 1] - (hd[k] + 2 * alpha)) == pytest.approx(0.0, abs=1e-7)
            L = D if abs(alpha) < 1e-12 else D * alpha / math.sin(alpha)
            prim = (a[0], a[1], hd[k], kappa, L)
            turns += 2 * abs(alpha)
            length += L
            # the chord (WP path) is free as well
            for box in obstacles:
                assert not seg_touches_box(a, b, box)
        pts = arc_points(*prim)
        np.testing.assert_allclose(pts[-1], b, atol=1e-7)
        assert np.all((pts >= -EPS) & (pts <= np.array([nx * cell[0], ny * cell[1]]) + EPS))
        for box in obstacles:
            assert not arc_touches_box(*prim, box), (k, prim, box)
            inside = ((pts[:, 0] >= box[0]) & (pts[:, 0] <= box[1]) & (pts[:, 1] >= box[2]) & (pts[:, 1] <= box[3]))
            assert not inside.any()
    assert res.accumulated_turns == pytest.approx(turns, abs=1e-6)
    assert res.path_length == pytest.approx(length, abs=1e-6)


@pytest.mark.parametrize("primitives", ["straight", "kinematic"])
def test_paths_on_random_maps_are_free_turn_limited_and_reach_the_goal(primitives):
    rng = np.random.default_rng(2024 if primitives == "straight" else 2025)
    found = tried = 0
    for k in range(24):
        occ = random_map(rng, density=0.12)
        goal = (40.5, 1.5)
        if k % 3 == 0:  # random free start with a random heading in the interior
            free = np.argwhere(~occ[3:11, 3:11]) + 3
            i, j = free[rng.integers(len(free))]
            start = ((i + rng.random()) * 3.0, (j + rng.random()) * 3.0, rng.uniform(-math.pi, math.pi))
            if ha._Checker(occ, CELL, 1e-9).point_blocked(start[0], start[1]):
                continue
        else:
            start = (1.5, 40.5, 0.0)
        heur = "neural" if k % 4 == 1 else "euclidean"
        act = synthetic_activity(occ, goal) if heur == "neural" else None
        res = plan(occ, CELL, start, goal, primitives, heur, activity=act)
        lab, _ = ndimage.label(~occ)
        si, sj = int(start[0] // 3), int(start[1] // 3)
        if lab[si, sj] != lab[13, 0]:
            assert not res.found and res.reason == "goal not connected to start"
            continue
        tried += 1
        if res.found:
            found += 1
            check_path(res, occ, CELL, start, goal, primitives)
            assert res.expanded <= (~occ).sum() * res.params.heading_bins
    assert tried >= 15
    # measured while writing the test: found on 20 of 24 (straight) and 22 of 23 (kinematic)
    # connected maps; fixed-length straight segments cannot thread every gap under the corner
    # rule, and a connected map need not admit a turn-limited path
    assert found >= 0.6 * tried


def test_evaluation_map_paths_pass_the_independent_checks():
    occ, cell, start, goal = evaluation_map()
    z = synthetic_activity(occ, goal)
    for prim in ("straight", "kinematic"):
        for heur in ("euclidean", "neural"):
            res = plan(occ, cell, start, goal, prim, heur, activity=z if heur == "neural" else None)
            assert res.found
            check_path(res, occ, cell, start, goal, prim)


def test_kinematic_children_end_in_a_neighbouring_cell():
    occ, cell, start, goal = evaluation_map()
    res = plan(occ, cell, start, goal, "kinematic", goal_shot=False, max_expansions=300)
    tree = res.search_tree
    assert tree.shape[0] > 300
    for x0, y0, psi0, kappa, L in tree:
        x1, y1 = arc_points(x0, y0, psi0, kappa, L, step=L)[-1]
        c0 = (math.floor(x0 / 3), math.floor(y0 / 3))
        c1 = (math.floor(x1 / 3), math.floor(y1 / 3))
        assert c1 != c0 and max(abs(c1[0] - c0[0]), abs(c1[1] - c0[1])) == 1


# --------------------------------------------------------------------------------------------
# unreachable goals, bounded search
# --------------------------------------------------------------------------------------------


def enclosed_goal_map():
    occ = np.zeros((14, 14), bool)
    occ[9:14, 4] = True
    occ[9, 0:5] = True  # a closed pocket in the North-West corner holding the goal
    return occ


def test_enclosed_goal_is_reported_unreachable_at_once():
    occ = enclosed_goal_map()
    res = plan(occ, CELL, (1.5, 40.5, 0.0), (40.5, 1.5))
    assert res.expanded == 0  # "at once": the connectivity check, no node expanded
    assert not res.found and res.reason == "goal not connected to start"
    np.testing.assert_allclose(res.waypoints, [[1.5, 40.5]])
    assert math.isinf(res.cost)


@pytest.mark.parametrize("primitives", ["straight", "kinematic"])
def test_without_the_precheck_the_search_exhausts_the_closed_set(primitives):
    occ = enclosed_goal_map()
    res = plan(occ, CELL, (1.5, 40.5, 0.0), (40.5, 1.5), primitives, connectivity_check=False)
    assert not res.found and res.reason == "open set exhausted"
    assert 0 < res.expanded <= (~occ).sum() * res.params.heading_bins


def test_connected_but_infeasible_start_is_reported_not_found():
    # in the South-East corner facing the shore: every primitive leaves the map
    occ = np.zeros((14, 14), bool)
    res = plan(occ, CELL, (1.5, 40.5, 3 * math.pi / 4), (40.5, 1.5), "kinematic")
    assert not res.found and res.reason == "open set exhausted" and res.expanded == 1


def test_max_expansions_caps_the_search():
    occ = np.zeros((64, 64), bool)
    occ[10:54, 30] = True
    res = plan(occ, CELL, (1.5, 1.5, 0.0), (190.5, 190.5), "kinematic", max_expansions=25)
    assert not res.found and res.reason == "max expansions reached" and res.expanded == 25


def test_start_within_the_acceptance_radius_is_found_at_once():
    occ = np.zeros((4, 4), bool)
    res = plan(occ, CELL, (4.5, 4.5, 0.0), (4.6, 4.5))
    assert res.found and res.expanded == 0 and res.waypoints.shape == (1, 2) and res.path_length == 0.0


# --------------------------------------------------------------------------------------------
# heuristics
# --------------------------------------------------------------------------------------------


def test_turn_lower_bound_against_random_paths():
    rng = np.random.default_rng(3)
    for _ in range(400):
        p = rng.uniform(0, 20, 2)
        psi = rng.uniform(-math.pi, math.pi)
        goal = rng.uniform(0, 20, 2)
        r = rng.uniform(0.0, 2.0)
        bound = turn_lower_bound(p[0], p[1], psi, goal, r)
        for _ in range(20):
            ang = rng.uniform(0, 2 * math.pi)
            q = goal + rng.uniform(0, r) * np.array([math.cos(ang), math.sin(ang)])
            pts = np.vstack([p, rng.uniform(-5, 25, (rng.integers(0, 4), 2)), q])
            d = np.diff(pts, axis=0)
            d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-12]
            if d.shape[0] == 0:
                continue
            dirs = np.concatenate([[psi], np.arctan2(d[:, 1], d[:, 0])])
            total = np.abs(wrap(np.diff(dirs))).sum()
            assert total >= bound - 1e-9


def test_heuristics_are_lower_bounds_along_found_paths():
    occ, cell, start, goal = evaluation_map()
    z = synthetic_activity(occ, goal)
    for prim in ("straight", "kinematic"):
        for heur in ("euclidean", "neural"):
            res = plan(occ, cell, start, goal, prim, heur, activity=z if heur == "neural" else None)
            lam = res.params.turn_penalty if heur == "neural" else 0.0
            r = res.params.goal_radius
            lengths = res.primitives[:, 4]
            turns = np.abs(wrap(np.diff(res.headings)))
            if prim == "kinematic":
                turns = np.abs(res.primitives[:, 3]) * lengths
            step_cost = lengths + lam * turns
            to_go = np.concatenate([np.cumsum(step_cost[::-1])[::-1], [0.0]])
            assert res.cost == pytest.approx(to_go[0])
            for k, ((x, y), psi) in enumerate(zip(res.waypoints, res.headings)):
                e = math.hypot(goal[0] - x, goal[1] - y)
                he = max(0.0, e - r)
                assert he <= to_go[k] + 1e-9
                zi = z[int(x // 3), int(y // 3)]
                hn = ha.neural_heuristic(x, y, psi, goal, zi, r, lam)
                assert hn <= he + lam * math.pi + 1e-12
                if heur == "neural":
                    assert hn <= to_go[k] + 1e-9


def test_neural_factor_never_exceeds_the_euclidean_distance():
    for z in (-1.5, -1.0, -0.3, 0.0, 0.7, 1.0, 3.0):
        h = ha.neural_heuristic(0.0, 0.0, 0.0, (10.0, 0.0), z, goal_radius=0.0, turn_penalty=0.0)
        assert 0.0 <= h <= 10.0
        assert h == pytest.approx(0.5 * (1 + min(1.0, max(-1.0, z))) * 10.0)
    assert ha.euclidean_heuristic(3.0, 4.0, (0.0, 0.0)) == pytest.approx(5.0)  # (4.1.9)
    assert ha.euclidean_heuristic(3.0, 4.0, (0.0, 0.0), 0.5) == pytest.approx(4.5)


# --------------------------------------------------------------------------------------------
# relations reported in 6.4.1
# --------------------------------------------------------------------------------------------


def _landscapes(occ, goal):
    out = [("synthetic", synthetic_activity(occ, goal))]
    try:
        from cse1.guidance.binn import BINN
    except ImportError:
        return out
    out.append(("BINN", BINN(occ.shape, cell=CELL).steady_state(occ, (int(goal[0] // 3), int(goal[1] // 3)))))
    return out


def test_thesis_relations_on_the_evaluation_map():
    """Kinematic expands more than straight; Euclidean expands fewer than neural; neural turns less."""
    occ, cell, start, goal = evaluation_map()
    for name, z in _landscapes(occ, goal):
        res = {(p, h): plan(occ, cell, start, goal, p, h, activity=z if h == "neural" else None)
               for p in ("straight", "kinematic") for h in ("euclidean", "neural")}
        assert all(r.found for r in res.values())
        for h in ("euclidean", "neural"):
            assert res["kinematic", h].expanded > res["straight", h].expanded, name
        for p in ("straight", "kinematic"):
            assert res[p, "neural"].expanded > res[p, "euclidean"].expanded, name
            assert res[p, "neural"].accumulated_turns <= res[p, "euclidean"].accumulated_turns + 1e-9, name


def test_thesis_relations_on_random_maps_hold_as_majority_and_mean():
    """Per map the relations can fail (slot pruning makes hybrid A* suboptimal); in the mean they hold.

    Measured while writing this test (12 maps, synthetic landscape): kinematic expanded more
    than straight on 22 of 22 found pairs, neural more than Euclidean on 22 of 22; neural turned
    less or equal on 18 of 22, by 1.93 rad less on average.
    """
    rng = np.random.default_rng(77)
    kin_more = neural_more = pairs_k = pairs_n = 0
    d_turns = []
    for _ in range(12):
        occ = random_map(rng, density=0.12)
        start, goal = (1.5, 40.5, 0.0), (40.5, 1.5)
        z = synthetic_activity(occ, goal)
        res = {(p, h): plan(occ, CELL, start, goal, p, h, activity=z if h == "neural" else None)
               for p in ("straight", "kinematic") for h in ("euclidean", "neural")}
        for h in ("euclidean", "neural"):
            if res["kinematic", h].found and res["straight", h].found:
                pairs_k += 1
                kin_more += res["kinematic", h].expanded > res["straight", h].expanded
        for p in ("straight", "kinematic"):
            if res[p, "neural"].found and res[p, "euclidean"].found:
                pairs_n += 1
                neural_more += res[p, "neural"].expanded > res[p, "euclidean"].expanded
                d_turns.append(res[p, "neural"].accumulated_turns - res[p, "euclidean"].accumulated_turns)
    assert pairs_k >= 10 and pairs_n >= 10
    assert kin_more >= 0.8 * pairs_k
    assert neural_more >= 0.8 * pairs_n
    assert np.mean(d_turns) < -0.5
    assert np.mean(np.array(d_turns) <= 1e-9) >= 0.6


def test_kpi_table_has_the_four_combinations():
    res = ev.evaluation_kpis(activity=synthetic_activity(*evaluation_map()[::3]), repeats=1)
    assert list(res) == list(ev.COMBINATIONS)
    assert all(r is not None and r.found for r in res.values())
    table = ev.format_kpi_table(res)
    for word in ("Path length", "Computation time", "Accumulated turns", "Nodes expanded", "kinematic / neural"):
        assert word in table
    k = res["straight", "euclidean"].kpis()
    assert set(k) == {"path_length", "computation_time", "accumulated_turns", "nodes_expanded"}
    assert k["computation_time"] > 0


# --------------------------------------------------------------------------------------------
# plots
# --------------------------------------------------------------------------------------------


def test_search_tree_plot_is_north_up_with_tree_and_path():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    occ, cell, start, goal = evaluation_map()
    res = plan(occ, cell, start, goal, "kinematic")
    fig, ax = plt.subplots()
    try:
        artists = ev.plot_search_tree(ax, res, occ, cell)
        assert ax.get_xlabel() == "East y [m]" and ax.get_ylabel() == "North x [m]"
        tree = [a for a in artists if a.get_gid() == "search_tree"]
        assert len(tree) == 1 and len(tree[0].get_segments()) == res.search_tree.shape[0]
        path = next(a for a in artists if a.get_gid() == "path")
        assert path.get_xdata()[0] == pytest.approx(start[1]) and path.get_ydata()[0] == pytest.approx(start[0])
        assert path.get_xdata()[-1] == pytest.approx(goal[1]) and path.get_ydata()[-1] == pytest.approx(goal[0])
        assert not [a for a in artists if a.get_gid() == "collision"]
    finally:
        plt.close(fig)
    bad = plan(occ, cell, start, goal, "straight", collision="thesis")
    fig, ax = plt.subplots()
    try:
        assert [a for a in ev.plot_search_tree(ax, bad, occ, cell) if a.get_gid() == "collision"]
    finally:
        plt.close(fig)


def test_evaluation_figures():
    import matplotlib.pyplot as plt

    res = ev.evaluation_kpis(activity=synthetic_activity(*evaluation_map()[::3]), repeats=1)
    f1, f2 = ev.plot_evaluation(res)
    try:
        assert len(f1.axes) == 3 and len(f2.axes) == 2
    finally:
        plt.close(f1)
        plt.close(f2)


def test_merged_waypoints_and_occupancy_from_activity():
    occ, cell, start, goal = evaluation_map()
    res = plan(occ, cell, start, goal, "kinematic")
    merged = res.merged_waypoints(2.0)
    np.testing.assert_array_equal(merged[0], res.waypoints[0])
    np.testing.assert_array_equal(merged[-1], res.waypoints[-1])
    gaps = np.hypot(*np.diff(merged, axis=0).T)
    assert np.all(gaps[:-1] >= 2.0) and merged.shape[0] < res.waypoints.shape[0]
    z = synthetic_activity(occ, goal)
    np.testing.assert_array_equal(ha.occupancy_from_activity(z), occ)  # z > 0 (4.2.6)
    with pytest.raises(ShapeError):
        ha.occupancy_from_activity(np.zeros(3))


# --------------------------------------------------------------------------------------------
# grid A* baseline
# --------------------------------------------------------------------------------------------


def _dijkstra_length(occ, cell, s, t):
    n, m = occ.shape
    g = lil_matrix((n * m, n * m))
    for i in range(n):
        for j in range(m):
            if occ[i, j]:
                continue
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if (di or dj) and 0 <= a < n and 0 <= b < m and not occ[a, b]:
                        if di and dj and (occ[i, b] or occ[a, j]):
                            continue
                        g[i * m + j, a * m + b] = math.hypot(di * cell[0], dj * cell[1])
    return dijkstra(g.tocsr(), indices=s[0] * m + s[1])[t[0] * m + t[1]]


def test_grid_astar_is_shortest_and_respects_the_corner_rule():
    rng = np.random.default_rng(8)
    for _ in range(10):
        occ = random_map(rng, n=12, density=0.3)
        cell = (3.0, 2.0)
        res = grid_astar(occ, cell, (1.0, 23.0), (35.0, 1.0))
        lab, _ = ndimage.label(~occ)
        assert res.found == (lab[0, 11] == lab[11, 0])
        if res.found:
            assert res.path_length == pytest.approx(_dijkstra_length(occ, cell, (0, 11), (11, 0)))
            for (i, j), (a, b) in zip(res.cells[:-1], res.cells[1:]):
                assert max(abs(a - i), abs(b - j)) == 1 and not occ[a, b]
                assert not (a != i and b != j and (occ[i, b] or occ[a, j]))


# --------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, error, text",
    [
        ({"start": (-1.0, 5.0, 0.0)}, InputError, "start"),
        ({"start": (1.5, 50.0, 0.0)}, InputError, "outside the map"),
        ({"start": (16.5, 16.5, 0.0)}, InputError, "obstructed cell (5, 5)"),
        ({"start": (15.0, 20.0, 0.0)}, InputError, "obstructed cell (5, 6)"),  # on the island's edge
        ({"goal": (20.0, 20.0)}, InputError, "goal"),
        ({"goal": (43.0, 1.0)}, InputError, "outside"),
        ({"start": (1.5, 40.5)}, ShapeError, "start"),
        ({"start": (1.5, float("nan"), 0.0)}, NonFiniteError, "start"),
        ({"goal": "north"}, ShapeError, "goal"),
        ({"primitives": "bezier"}, ParameterError, "bezier"),
        ({"heuristic": "manhattan"}, ParameterError, "manhattan"),
        ({"heuristic": "neural"}, InputError, "activity"),
        ({"heuristic": "neural", "activity": np.zeros((3, 3))}, ShapeError, "activity"),
        ({"heuristic": "neural", "activity": np.full((14, 14), np.nan)}, NonFiniteError, "activity"),
        ({"cell": (3.0, 0.0)}, ParameterError, "dY"),
        ({"cell": 3.0}, ShapeError, "cell"),
        ({"occupancy": np.zeros(14, bool)}, ShapeError, "occupancy"),
        ({"occupancy": np.full((14, 14), 2)}, ParameterError, "occupancy"),
        ({"params": {"beta": 0.5}}, ParameterError, "params"),
        ({"unknown_option": 1}, ParameterError, "unknown_option"),
        ({"segment_length": 4.0}, ParameterError, "segment_length"),
    ],
)
def test_bad_input_raises_errors_naming_the_value(kwargs, error, text):
    occ, cell, start, goal = evaluation_map()
    args = {"occupancy": occ, "cell": cell, "start": start, "goal": goal}
    args.update(kwargs)
    with pytest.raises(error, match=__import__("re").escape(text)) as info:
        plan(**args)
    assert isinstance(info.value, Cse1Error)


@pytest.mark.parametrize(
    "field, value, text",
    [
        ("beta", 0.4, "multiple of the heading step"),
        ("beta", -0.1, "beta"),
        ("beta", math.pi / 2, "pi/2"),
        ("heading_bins", 2, "heading_bins"),
        ("heading_bins", 24.0, "integer"),
        ("turn_radius", 0.0, "turn_radius"),
        ("goal_radius", float("inf"), "goal_radius"),
        ("turn_penalty", -1.0, "turn_penalty"),
        ("collision", "bresenham", "collision"),
        ("max_expansions", 0, "max_expansions"),
        ("goal_shot", 1, "goal_shot"),
    ],
)
def test_bad_parameters(field, value, text):
    with pytest.raises(ParameterError, match=text):
        HybridAStarParams(**{field: value})


def test_grid_astar_bad_input():
    occ, cell, start, goal = evaluation_map()
    with pytest.raises(InputError, match="start"):
        grid_astar(occ, cell, (16.5, 16.5), goal)
    with pytest.raises(InputError, match="outside"):
        grid_astar(occ, cell, start, (50.0, 1.0))
