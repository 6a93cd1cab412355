"""Tests of the avoidance regions of cse1.guidance.colregs (4.2.5, (4.2.20)) and the trap-fix helpers.

Truth is computed here independently of the code under test: region corners from the TS's
forward and starboard unit vectors (starboard = heading + 90 deg in {n}, x North, y East),
cell overlaps by brute-force lattice sampling and by exact polygon clipping, disk cells by
sampling the cell boundaries, escape corridors on hand-drawn grids.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cse1.errors import Cse1Error, NonFiniteError, ParameterError, ShapeError
from cse1.guidance.colregs import (
    AvoidanceRegion,
    ColregsParams,
    Encounter,
    EncounterTracker,
    RegionParams,
    avoidance_region,
    classify,
    disk_cells,
    escape_corridor,
    point_cells,
    rectangle_cells,
)

E = Encounter
L = 1.105  # CSEI length [m] (Table 6.2.1a)
R_TS = L / 2


# --------------------------------------------------------------------------------------------
# independent helpers
# --------------------------------------------------------------------------------------------


def fwd(psi):
    """Unit vector along heading psi in {n} (x North, y East)."""
    return np.array([math.cos(psi), math.sin(psi)])


def stbd(psi):
    """Unit vector to starboard: the heading turned 90 deg clockwise seen from above, psi + pi/2."""
    return fwd(psi + math.pi / 2)


def to_ne(ts_pose, a, b):
    """The {t} point (a forward, b starboard) in {n}."""
    x0, y0, psi = ts_pose
    return np.array([x0, y0]) + a * fwd(psi) + b * stbd(psi)


def in_rect_hand(reg, pts):
    """Point-in-rectangle by projections on the hand-made unit vectors (no to_ts_frame)."""
    pts = np.asarray(pts, float).reshape(-1, 2)
    d = pts - np.array(reg.ts_pose[:2])
    a = d @ fwd(reg.ts_pose[2])
    b = d @ stbd(reg.ts_pose[2])
    return (a >= reg.x_aft) & (a <= reg.x_fore) & (b >= reg.y_port) & (b <= reg.y_stbd)


def shoelace(poly):
    """Signed area of a polygon in the (x, y) plane, x as abscissa."""
    x, y = np.asarray(poly).T
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def clip_area(poly, x0, x1, y0, y1):
    """Area of a convex polygon intersected with the box [x0, x1] x [y0, y1] (Sutherland-Hodgman)."""
    pts = [tuple(p) for p in poly]

    def clip(pts, inside, cross):
        out = []
        for k in range(len(pts)):
            p, q = pts[k - 1], pts[k]
            if inside(q):
                if not inside(p):
                    out.append(cross(p, q))
                out.append(q)
            elif inside(p):
                out.append(cross(p, q))
        return out

    def at_x(xc):
        return lambda p, q: (xc, p[1] + (q[1] - p[1]) * (xc - p[0]) / (q[0] - p[0]))

    def at_y(yc):
        return lambda p, q: (p[0] + (q[0] - p[0]) * (yc - p[1]) / (q[1] - p[1]), yc)

    for inside, cross in (
        (lambda p: p[0] >= x0, at_x(x0)),
        (lambda p: p[0] <= x1, at_x(x1)),
        (lambda p: p[1] >= y0, at_y(y0)),
        (lambda p: p[1] <= y1, at_y(y1)),
    ):
        pts = clip(pts, inside, cross)
        if not pts:
            return 0.0
    return abs(shoelace(pts)) if len(pts) >= 3 else 0.0


def random_region(rng, extent):
    x0, y0 = rng.uniform(0.1 * extent[0], 0.9 * extent[0]), rng.uniform(0.1 * extent[1], 0.9 * extent[1])
    psi = rng.uniform(-math.pi, math.pi)
    return AvoidanceRegion(
        E.HEAD_ON,
        (x0, y0, psi),
        -rng.uniform(0.2, 3.0),
        rng.uniform(0.2, 6.0),
        -rng.uniform(0.2, 3.0),
        rng.uniform(0.2, 5.0),
    )


# --------------------------------------------------------------------------------------------
# AvoidanceRegion geometry
# --------------------------------------------------------------------------------------------

REG_EXT = {"x_aft": -1.0, "x_fore": 4.0, "y_port": -2.0, "y_stbd": 3.0}


def test_corners_heading_north_by_hand():
    reg = AvoidanceRegion(E.HEAD_ON, (10.0, 20.0, 0.0), **REG_EXT)
    # heading North: forward = +x (North), starboard = +y (East)
    want = [(9.0, 18.0), (14.0, 18.0), (14.0, 23.0), (9.0, 23.0)]
    np.testing.assert_allclose(reg.corners(), want, atol=1e-12)


def test_corners_heading_east_by_hand():
    reg = AvoidanceRegion(E.HEAD_ON, (10.0, 20.0, math.pi / 2), **REG_EXT)
    # heading East: forward = +y (East), starboard = -x (South)
    want = [(12.0, 19.0), (12.0, 24.0), (7.0, 24.0), (7.0, 19.0)]
    np.testing.assert_allclose(reg.corners(), want, atol=1e-12)


def test_corners_heading_south_east_by_hand():
    reg = AvoidanceRegion(E.HEAD_ON, (10.0, 20.0, 3 * math.pi / 4), **REG_EXT)
    # heading South-East: forward = (-1, 1)/sqrt2, starboard (South-West) = (-1, -1)/sqrt2
    r = 1 / math.sqrt(2)
    f, s = np.array([-r, r]), np.array([-r, -r])
    want = [np.array([10.0, 20.0]) + a * f + b * s for a, b in ((-1, -2), (4, -2), (4, 3), (-1, 3))]
    np.testing.assert_allclose(reg.corners(), want, atol=1e-12)
    # e.g. the fore-starboard corner: 10 - 4 r - 3 r, 20 + 4 r - 3 r
    np.testing.assert_allclose(reg.corners()[2], (10 - 7 * r, 20 + r), atol=1e-12)


def test_corners_heading_minus_pi_5_by_hand():
    psi = -math.pi / 5  # 36 deg West of North: forward (cos 36, -sin 36), starboard (sin 36, cos 36)
    reg = AvoidanceRegion(E.HEAD_ON, (10.0, 20.0, psi), **REG_EXT)
    c36, s36 = math.cos(math.radians(36)), math.sin(math.radians(36))
    f, s = np.array([c36, -s36]), np.array([s36, c36])
    want = [np.array([10.0, 20.0]) + a * f + b * s for a, b in ((-1, -2), (4, -2), (4, 3), (-1, 3))]
    np.testing.assert_allclose(reg.corners(), want, atol=1e-12)


@pytest.mark.parametrize("psi", [0.0, math.pi / 2, 3 * math.pi / 4, -math.pi / 5, 2.9])
def test_corner_order_is_aft_port_fore_port_fore_stbd_aft_stbd(psi):
    reg = AvoidanceRegion(E.HEAD_ON, (3.0, -4.0, psi), **REG_EXT)
    want = [to_ne(reg.ts_pose, a, b) for a, b in ((-1, -2), (4, -2), (4, 3), (-1, 3))]
    np.testing.assert_allclose(reg.corners(), want, atol=1e-12)
    # a proper rectangle: adjacent edges orthogonal, lengths 5 and 5
    c = reg.corners()
    e = np.diff(np.vstack([c, c[:1]]), axis=0)
    np.testing.assert_allclose(np.hypot(*e.T), [5.0, 5.0, 5.0, 5.0])
    np.testing.assert_allclose([e[k] @ e[k + 1] for k in range(3)], 0.0, atol=1e-12)


def test_corners_clockwise_on_a_north_up_map():
    reg = AvoidanceRegion(E.HEAD_ON, (0.0, 0.0, 0.0), **REG_EXT)
    # screen coordinates: abscissa East (y), ordinate North (x)
    screen = reg.corners()[:, ::-1]
    assert shoelace(screen) < 0.0


@pytest.mark.parametrize("psi", [0.0, math.pi / 2, 3 * math.pi / 4, -math.pi / 5])
def test_contains_just_inside_and_outside_each_edge(psi):
    reg = AvoidanceRegion(E.HEAD_ON, (10.0, 20.0, psi), **REG_EXT)
    eps = 1e-6
    mids = {  # edge midpoints in {t} and the outward normal in {t}
        "aft": ((-1.0, 0.5), (-1, 0)),
        "fore": ((4.0, 0.5), (1, 0)),
        "port": ((1.5, -2.0), (0, -1)),
        "stbd": ((1.5, 3.0), (0, 1)),
    }
    for name, ((a, b), (na, nb)) in mids.items():
        inside = to_ne(reg.ts_pose, a - eps * na, b - eps * nb)
        outside = to_ne(reg.ts_pose, a + eps * na, b + eps * nb)
        assert reg.contains(inside)[0], name
        assert not reg.contains(outside)[0], name
    # the TS centre is inside; points just beyond a corner along the diagonal are outside
    assert reg.contains(to_ne(reg.ts_pose, 0.0, 0.0))[0]
    assert not reg.contains(to_ne(reg.ts_pose, 4.0 + eps, 3.0 + eps))[0]
    assert reg.contains(to_ne(reg.ts_pose, 4.0 - eps, 3.0 - eps))[0]


def test_contains_closed_boundary_axis_aligned():
    reg = AvoidanceRegion(E.HEAD_ON, (10.0, 20.0, 0.0), **REG_EXT)
    assert reg.contains(reg.corners()).all()
    assert reg.contains([[9.0, 20.0], [14.0, 20.0], [12.0, 18.0], [12.0, 23.0]]).all()
    assert not reg.contains([[8.999, 20.0], [14.001, 20.0], [12.0, 17.999], [12.0, 23.001]]).any()
    assert reg.contains(np.zeros((0, 2))).shape == (0,)


@pytest.mark.parametrize("seed", range(5))
def test_to_ts_frame_inverts_corners_and_hand_frame(seed):
    rng = np.random.default_rng(seed)
    reg = random_region(rng, (30.0, 30.0))
    loc = [
        [reg.x_aft, reg.y_port],
        [reg.x_fore, reg.y_port],
        [reg.x_fore, reg.y_stbd],
        [reg.x_aft, reg.y_stbd],
    ]
    np.testing.assert_allclose(reg.to_ts_frame(reg.corners()), loc, atol=1e-12)
    pts = rng.uniform(-10, 40, (50, 2))
    q = reg.to_ts_frame(pts)
    back = np.array([to_ne(reg.ts_pose, a, b) for a, b in q])
    np.testing.assert_allclose(back, pts, atol=1e-10)
    # a single point (2,) is accepted as one row
    assert reg.to_ts_frame(pts[0]).shape == (1, 2)


def test_to_ts_frame_axes_by_hand():
    reg = AvoidanceRegion(E.HEAD_ON, (0.0, 0.0, math.pi / 2), **REG_EXT)  # heading East
    # 1 m East is 1 m ahead; 1 m South is 1 m to starboard
    np.testing.assert_allclose(
        reg.to_ts_frame([[0.0, 1.0], [-1.0, 0.0]]), [[1.0, 0.0], [0.0, 1.0]], atol=1e-15
    )


# --------------------------------------------------------------------------------------------
# rasterisation
# --------------------------------------------------------------------------------------------

SHAPE, CELL = (9, 11), (1.7, 1.1)
N_SUB = 30  # samples per cell side


def lattice_overlap(poly_test, shape, cell, n=N_SUB):
    """Per cell: number of lattice points (cell-interior, n x n) strictly inside the region."""
    nx, ny = shape
    u = (np.arange(n) + 0.5) / n
    xs = (np.arange(nx)[:, None] + u[None, :]).ravel() * cell[0]
    ys = (np.arange(ny)[:, None] + u[None, :]).ravel() * cell[1]
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    inside = poly_test(np.column_stack([X.ravel(), Y.ravel()])).reshape(nx * n, ny * n)
    return inside.reshape(nx, n, ny, n).sum(axis=(1, 3))


def strict_in(reg, pts, margin=1e-9):
    d = np.asarray(pts) - np.array(reg.ts_pose[:2])
    a, b = d @ fwd(reg.ts_pose[2]), d @ stbd(reg.ts_pose[2])
    return (
        (a > reg.x_aft + margin)
        & (a < reg.x_fore - margin)
        & (b > reg.y_port + margin)
        & (b < reg.y_stbd - margin)
    )


@pytest.mark.parametrize("seed", range(12))
def test_rectangle_cells_against_sampling_and_exact_area(seed):
    rng = np.random.default_rng(100 + seed)
    extent = (SHAPE[0] * CELL[0], SHAPE[1] * CELL[1])
    reg = random_region(rng, extent)
    got = rectangle_cells(reg.corners(), SHAPE, CELL)
    assert got.shape == SHAPE and got.dtype == bool
    counts = lattice_overlap(lambda p: strict_in(reg, p), SHAPE, CELL)
    area = np.array(
        [
            [
                clip_area(reg.corners(), i * CELL[0], (i + 1) * CELL[0], j * CELL[1], (j + 1) * CELL[1])
                for j in range(SHAPE[1])
            ]
            for i in range(SHAPE[0])
        ]
    )
    # the exact areas agree with the sampled ones (validates the clipping truth)
    dA = CELL[0] * CELL[1] / N_SUB**2
    perim = 2 * (CELL[0] + CELL[1])
    assert np.all(np.abs(counts * dA - area) <= perim * max(CELL) / N_SUB + 1e-12)
    assert abs(area.sum() - min(area.sum(), (reg.x_fore - reg.x_aft) * (reg.y_stbd - reg.y_port))) < 1e-9
    # every sampled overlap is reported
    assert np.all(got[counts > 0])
    # and exactly the cells with a positive overlap area (ignoring slivers below 1e-9 m^2,
    # which have probability ~0 for these random rectangles)
    sure = (area > 1e-9) | (area == 0.0)
    assert sure.sum() >= SHAPE[0] * SHAPE[1] - 1
    np.testing.assert_array_equal(got[sure], (area > 0.0)[sure])


def test_rectangle_cells_edges_on_cell_borders_do_not_count():
    # [1, 3] x [1, 2] on unit cells: cells (1, 1) and (2, 1) only; neighbours only touch it
    reg = AvoidanceRegion(E.HEAD_ON, (1.0, 1.0, 0.0), 0.0, 2.0, 0.0, 1.0)
    got = rectangle_cells(reg.corners(), (5, 5), (1.0, 1.0))
    want = np.zeros((5, 5), bool)
    want[1, 1] = want[2, 1] = True
    np.testing.assert_array_equal(got, want)


def test_rectangle_cells_diamond_touching_cell_corners():
    # a square rotated 45 deg with its vertices on the cell corners (0,1), (1,0), (2,1), (1,2)
    # covers half of each of the four cells around (1, 1) and only touches the others
    reg = AvoidanceRegion(
        E.HEAD_ON, (1.0, 1.0, math.pi / 4), -math.sqrt(0.5), math.sqrt(0.5), -math.sqrt(0.5), math.sqrt(0.5)
    )
    got = rectangle_cells(reg.corners(), (4, 4), (1.0, 1.0))
    want = np.zeros((4, 4), bool)
    want[0:2, 0:2] = True
    np.testing.assert_array_equal(got, want)


def test_rectangle_cells_region_off_the_map_is_empty():
    reg = AvoidanceRegion(E.HEAD_ON, (-20.0, -20.0, 0.3), -1.0, 1.0, -1.0, 1.0)
    assert not rectangle_cells(reg.corners(), (5, 5), (1.0, 1.0)).any()
    assert not reg.cells((5, 5), (1.0, 1.0)).any()


@pytest.mark.parametrize("seed", range(8))
def test_cells_centre_rule_is_centre_in_closed_rectangle(seed):
    rng = np.random.default_rng(200 + seed)
    extent = (SHAPE[0] * CELL[0], SHAPE[1] * CELL[1])
    reg = random_region(rng, extent)
    got = reg.cells(SHAPE, CELL, rasterise="centre")
    assert got.shape == SHAPE and got.dtype == bool
    for i in range(SHAPE[0]):
        for j in range(SHAPE[1]):
            centre = ((i + 0.5) * CELL[0], (j + 0.5) * CELL[1])
            assert got[i, j] == in_rect_hand(reg, centre)[0] == reg.contains(centre)[0], (i, j)
    # default is "centre"; "overlap" is rectangle_cells and a superset of "centre"
    np.testing.assert_array_equal(reg.cells(SHAPE, CELL), got)
    over = reg.cells(SHAPE, CELL, rasterise="overlap")
    np.testing.assert_array_equal(over, rectangle_cells(reg.corners(), SHAPE, CELL))
    assert np.all(over[got])


def test_cells_bad_rasterise():
    reg = AvoidanceRegion(E.HEAD_ON, (1.0, 1.0, 0.0), -1, 1, -1, 1)
    with pytest.raises(ParameterError, match="nearest"):
        reg.cells((3, 3), (1.0, 1.0), rasterise="nearest")


def cell_distance_sampled(centre, i, j, cell, n=400):
    """Distance from centre to the closed cell (i, j): 0 inside, else min over boundary samples."""
    x0, x1, y0, y1 = i * cell[0], (i + 1) * cell[0], j * cell[1], (j + 1) * cell[1]
    if x0 <= centre[0] <= x1 and y0 <= centre[1] <= y1:
        return 0.0
    t = np.linspace(0.0, 1.0, n)
    bx = np.concatenate([x0 + t * (x1 - x0), x0 + t * (x1 - x0), np.full(n, x0), np.full(n, x1)])
    by = np.concatenate([np.full(n, y0), np.full(n, y1), y0 + t * (y1 - y0), y0 + t * (y1 - y0)])
    return float(np.min(np.hypot(bx - centre[0], by - centre[1])))


@pytest.mark.parametrize("seed", range(10))
def test_disk_cells_against_brute_force(seed):
    rng = np.random.default_rng(300 + seed)
    extent = (SHAPE[0] * CELL[0], SHAPE[1] * CELL[1])
    centre = (rng.uniform(-2, extent[0] + 2), rng.uniform(-2, extent[1] + 2))
    radius = rng.uniform(0.05, 5.0)
    got = disk_cells(centre, radius, SHAPE, CELL)
    assert got.shape == SHAPE and got.dtype == bool
    tol = max(CELL) / 400
    # sampled points of the disk: their cells must be in
    rr = radius * np.sqrt(rng.uniform(0, 1, 20000))
    th = rng.uniform(0, 2 * math.pi, 20000)
    px, py = centre[0] + rr * np.cos(th), centre[1] + rr * np.sin(th)
    ok = (px >= 0) & (px < extent[0]) & (py >= 0) & (py < extent[1])
    assert np.all(got[(px[ok] // CELL[0]).astype(int), (py[ok] // CELL[1]).astype(int)])
    for i in range(SHAPE[0]):
        for j in range(SHAPE[1]):
            dist = cell_distance_sampled(centre, i, j, CELL)
            if abs(dist - radius) > tol:
                assert got[i, j] == (dist <= radius), (i, j, dist, radius)


def test_disk_cells_closed_tangency_by_hand():
    # disk centred in cell (0, 0) touching the cells (1, 0) and (0, 1) at one point each
    got = disk_cells((0.5, 0.5), 0.5, (3, 3), (1.0, 1.0))
    want = np.zeros((3, 3), bool)
    want[0, 0] = want[1, 0] = want[0, 1] = True
    np.testing.assert_array_equal(got, want)
    # a hair smaller: only its own cell
    got = disk_cells((0.5, 0.5), 0.5 - 1e-6, (3, 3), (1.0, 1.0))
    assert got.sum() == 1 and got[0, 0]


@pytest.mark.parametrize(
    "point, cells",
    [
        ((2.2, 1.6), [(1, 2)]),  # inside cell (1, 2) of 1.5 x 0.75 cells
        ((3.0, 1.6), [(1, 2), (2, 2)]),  # on the edge x = 2 dX
        ((2.2, 1.5), [(1, 1), (1, 2)]),  # on the edge y = 2 dY
        ((3.0, 1.5), [(1, 1), (1, 2), (2, 1), (2, 2)]),  # on a corner
        ((0.0, 0.0), [(0, 0)]),  # the map corner
        ((0.0, 1.6), [(0, 2)]),  # the map's South edge
        ((6.0, 3.0), [(3, 3)]),  # the far map corner (4 x 4 cells: [0, 6] x [0, 3])
        ((6.0, 1.5), [(3, 1), (3, 2)]),
        ((-0.5, 1.6), []),  # outside
        ((6.1, 1.0), []),
    ],
)
def test_point_cells(point, cells):
    got = point_cells(point, (4, 4), (1.5, 0.75))
    assert sorted(map(tuple, np.argwhere(got).tolist())) == sorted(cells)


# --------------------------------------------------------------------------------------------
# avoidance_region per rule
# --------------------------------------------------------------------------------------------

U = 0.2  # OS speed [m/s] (Table 6.4.1)


def ho_scene():
    """OS at the origin heading North; the TS 15 m ahead, 1 m East, heading South at 0.9 U."""
    os_pose = np.array([0.0, 0.0, 0.0])
    ts_pose = np.array([15.0, 1.0, math.pi])
    return os_pose, ts_pose, 0.18


def test_head_on_region_by_hand():
    os_pose, ts_pose, uts = ho_scene()
    assert classify(os_pose, (U, 0), ts_pose, (-uts, 0)) is E.HEAD_ON
    reg = avoidance_region(E.HEAD_ON, os_pose, U, ts_pose, uts, R_TS)
    assert reg.rule is E.HEAD_ON and reg.ts_pose == (15.0, 1.0, math.pi)
    c = R_TS + 2 * L  # TS disk + HO clearance 2 L (6.4.2)
    d = math.hypot(15.0, 1.0)
    # OS in {t}: 15 m ahead of the TS, 1 m to its starboard (the TS heads South: starboard = West)
    y_o = 1.0
    assert reg.x_aft == pytest.approx(-c)
    assert reg.x_fore == pytest.approx(c + uts * d / (U + uts))
    assert reg.y_port == pytest.approx(-c - L)  # widened by head_on_port_margin = L (Rule 8(b))
    assert reg.y_stbd == pytest.approx(c + max(0.5 * d, y_o + c))


def test_head_on_region_blocks_ts_starboard_side_leaves_port_side_free():
    os_pose, ts_pose, uts = ho_scene()
    reg = avoidance_region(E.HEAD_ON, os_pose, U, ts_pose, uts, R_TS)
    c = R_TS + 2 * L
    ts = ts_pose[:2]
    # TS heads South: its port side is East (+y), its starboard side West (-y)
    port, star, ahead = np.array([0.0, 1.0]), np.array([0.0, -1.0]), np.array([-1.0, 0.0])
    # the port-to-port passing lane, East of the TS, from abeam of it to the OS's latitude
    lane = [ts + (c + L + 0.3) * port + s * ahead for s in np.linspace(-c, 15.0, 40)]
    assert not reg.contains(lane).any()
    # the TS's starboard side, abeam and ahead of it towards the OS: blocked
    assert reg.contains(
        [ts + (c + 1.0) * star, ts + 3.0 * ahead + 4.0 * star, ts + 5.0 * ahead + 0.5 * star]
    ).all()
    # the TS itself and the water just ahead of it
    assert reg.contains([ts, ts + 2.0 * ahead]).all()
    # the region lies ahead of the TS: nothing more than c astern of it
    assert not reg.contains([ts - (c + 0.1) * ahead, ts - (c + 0.1) * ahead + 3 * star]).any()
    # and the blocked side is the starboard one: the region's centre is West of the TS
    assert reg.corners()[:, 1].mean() < ts[1] - 1.0


def test_head_on_region_in_the_thesis_scenario():
    """Thesis HO (6.4.2): OS (1.5, 40.5) heading for (40.5, 1.5); TS (38, 9), 3pi/4, 0.9 U.

    The tracks x + y = 42 (OS) and x + y = 47 (TS) are parallel, 3.54 m apart, the TS's to the
    OS's starboard (NE): passing port to port, the OS must cross to the TS's port (NE) side.
    """
    psi_os = math.atan2(1.5 - 40.5, 40.5 - 1.5)  # -pi/4, North-West
    os_pose = np.array([1.5 + 20.0 * math.cos(psi_os), 40.5 + 20.0 * math.sin(psi_os), psi_os])
    psi_ts = 3 * math.pi / 4
    ts_pose = np.array([38.0 + 12.0 * math.cos(psi_ts), 9.0 + 12.0 * math.sin(psi_ts), psi_ts])
    uts = 0.18
    assert classify(os_pose, U * fwd(psi_os), ts_pose, uts * fwd(psi_ts)) is E.HEAD_ON
    reg = avoidance_region(E.HEAD_ON, os_pose, U, ts_pose, uts, R_TS)
    ts = ts_pose[:2]
    c = R_TS + 2 * L
    port = np.array([1.0, 1.0]) / math.sqrt(2)  # the TS heads SE: port NE, starboard SW
    # the OS is on the TS's starboard side, 5/sqrt2 = 3.54 m off its track
    assert reg.to_ts_frame(os_pose[:2])[0, 1] == pytest.approx(5 / math.sqrt(2))
    # the OS's straight course to the target crosses the region
    course = [os_pose[:2] + s * fwd(psi_os) for s in np.linspace(0.0, 30.0, 61)]
    assert reg.contains(course).any()
    # the TS's port side (NE of its track) is free all along, its starboard side blocked
    lane = [ts + (c + L + 0.3) * port + s * fwd(psi_ts) for s in np.linspace(-c, 20.0, 40)]
    assert not reg.contains(lane).any()
    assert reg.contains([ts - (c + 0.5) * port, ts - 5.0 * port + 4.0 * fwd(psi_ts)]).all()


def test_give_way_region_covers_the_ts_track_ahead_beyond_the_os_distance():
    os_pose = np.array([0.0, 0.0, 0.0])
    ts_pose = np.array([10.0, 10.0, -math.pi / 2])  # on the OS's starboard bow, heading West
    uts = 0.18
    assert classify(os_pose, (U, 0), ts_pose, uts * fwd(ts_pose[2])) is E.GIVE_WAY
    reg = avoidance_region(E.GIVE_WAY, os_pose, U, ts_pose, uts, R_TS)
    c = R_TS + 5 * L  # GW clearance 5 L (6.4.2)
    d = math.hypot(10.0, 10.0)
    ts, f, s = ts_pose[:2], fwd(ts_pose[2]), stbd(ts_pose[2])
    track = [ts + u * f for u in np.linspace(0.0, d, 50)]
    assert reg.contains(track).all()
    assert reg.x_fore >= d + c
    assert reg.x_fore == pytest.approx(max(c + uts * d / U, d + 2 * c))
    # symmetric about the track, no extension to either side; passing astern stays possible
    assert (
        reg.y_port == pytest.approx(-c) and reg.y_stbd == pytest.approx(c) and reg.x_aft == pytest.approx(-c)
    )
    assert not reg.contains([ts - (c + 0.2) * f, ts - (c + 0.2) * f + 3 * s]).any()
    # the OS's crossing ahead of the TS (the segment of the TS track in front of the OS) is blocked
    assert reg.contains([ts + 10.0 * f, ts + 10.0 * f + 2.0 * s, ts + 10.0 * f - 2.0 * s]).all()


def ot_scene(side):
    """TS at (10, 0) heading North at 0.08 m/s; the OS 2 m to its port (side=-1) or starboard."""
    os_pose = np.array([0.0, 2.0 * side, 0.0])
    ts_pose = np.array([10.0, 0.0, 0.0])
    return os_pose, ts_pose, 0.08


def test_overtaking_port_blocks_ts_starboard_side():
    os_pose, ts_pose, uts = ot_scene(-1)
    assert classify(os_pose, (U, 0), ts_pose, (uts, 0)) is E.OVERTAKING_PORT
    reg = avoidance_region(E.OVERTAKING_PORT, os_pose, U, ts_pose, uts, R_TS)
    c = R_TS + L  # default clearance_overtaking = L
    ts = ts_pose[:2]
    # TS heading North: starboard East (+y), port West (-y)
    assert reg.contains([ts + (0, c + 1.0), ts + (3.0, c + 2.0), ts + (0, 0)]).all()
    assert not reg.contains([ts + (0, -(c + 0.1)), ts + (3.0, -(c + 0.1)), ts + (-3.0, -(c + 0.1))]).any()
    # the OS's passing lane along the TS's port side is free from the OS to beyond the TS
    lane = [(x, -(c + 0.1)) for x in np.linspace(0.0, reg.x_fore + 10.0, 30)]
    assert not reg.contains(lane).any()
    # it starts at the TS's stern (disk + core clearance), not a clearance astern
    assert reg.x_aft == pytest.approx(-(R_TS + L / 2))
    assert reg.y_port == pytest.approx(-c)


def test_overtaking_starboard_blocks_ts_port_side():
    os_pose, ts_pose, uts = ot_scene(+1)
    assert classify(os_pose, (U, 0), ts_pose, (uts, 0)) is E.OVERTAKING_STARBOARD
    reg = avoidance_region(E.OVERTAKING_STARBOARD, os_pose, U, ts_pose, uts, R_TS)
    c = R_TS + L
    ts = ts_pose[:2]
    assert reg.contains([ts + (0, -(c + 1.0)), ts + (3.0, -(c + 2.0)), ts + (0, 0)]).all()
    assert not reg.contains([ts + (0, c + 0.1), ts + (3.0, c + 0.1), ts + (-3.0, c + 0.1)]).any()
    assert reg.y_stbd == pytest.approx(c)


def test_overtaking_regions_mirror_each_other():
    os_a, ts_a, uts = ot_scene(-1)
    os_b, ts_b, _ = ot_scene(+1)
    a = avoidance_region(E.OVERTAKING_PORT, os_a, U, ts_a, uts, R_TS)
    b = avoidance_region(E.OVERTAKING_STARBOARD, os_b, U, ts_b, uts, R_TS)
    assert (a.x_aft, a.x_fore) == pytest.approx((b.x_aft, b.x_fore))
    assert (a.y_port, a.y_stbd) == pytest.approx((-b.y_stbd, -b.y_port))


def test_overtaking_blocked_side_as_documented():
    # OTp: y_stbd = c + max(d, y_o + c); OTs: y_port = -c - max(d, -y_o + c); not side_extension
    for side, rule in ((-1, E.OVERTAKING_PORT), (+1, E.OVERTAKING_STARBOARD)):
        os_pose, ts_pose, uts = ot_scene(side)
        c = R_TS + L
        d = math.hypot(10.0, 2.0)
        y_o = 2.0 * side
        for p in (RegionParams(), RegionParams(side_extension=0.0), RegionParams(side_extension=3.0)):
            reg = avoidance_region(rule, os_pose, U, ts_pose, uts, R_TS, p)
            if rule is E.OVERTAKING_PORT:
                assert reg.y_stbd == pytest.approx(c + max(d, y_o + c))
                assert reg.y_port == pytest.approx(-c)
            else:
                assert reg.y_port == pytest.approx(-c - max(d, -y_o + c))
                assert reg.y_stbd == pytest.approx(c)
            assert reg.x_fore == pytest.approx(c + uts * min(d / (U - uts), 60.0))  # 85 s: capped
    # a wide blocked side never covers the OS coming up from astern: the region starts at the
    # TS's stern
    os_pose, ts_pose, uts = ot_scene(-1)
    reg = avoidance_region(E.OVERTAKING_PORT, os_pose, U, ts_pose, uts, R_TS)
    assert not reg.contains(os_pose[:2])[0]


def test_clearance_overtaking_default_as_documented():
    assert RegionParams().clearance_overtaking == pytest.approx(L)


@pytest.mark.parametrize("rule", [E.STAND_ON, E.NONE])
def test_stand_on_and_none_have_no_region(rule):
    os_pose, ts_pose, uts = ho_scene()
    assert avoidance_region(rule, os_pose, U, ts_pose, uts, R_TS) is None


def test_forward_extension_grows_with_ts_speed_and_distance_and_is_capped():
    os_pose, ts_pose, _ = ho_scene()
    for rule in (E.HEAD_ON, E.OVERTAKING_PORT):
        fores = [avoidance_region(rule, os_pose, U, ts_pose, u, R_TS).x_fore for u in (0.02, 0.06, 0.1, 0.15)]
        assert np.all(np.diff(fores) > 0), rule
    # GW: the track is closed to d + 2c at least; beyond that floor (a TS faster than the OS)
    # the extension U_ts d / U grows with the TS speed
    d = math.hypot(15.0, 1.0)
    c = R_TS + 5 * L
    slow = [avoidance_region(E.GIVE_WAY, os_pose, U, ts_pose, u, R_TS).x_fore for u in (0.02, 0.1, 0.18)]
    assert slow == pytest.approx([d + 2 * c] * 3)
    fast = [avoidance_region(E.GIVE_WAY, os_pose, U, ts_pose, u, R_TS).x_fore for u in (0.4, 0.5, 0.6)]
    assert np.all(np.diff(fast) > 0)
    assert fast == pytest.approx([c + u * min(d / U, 60.0) for u in (0.4, 0.5, 0.6)])  # 75 s capped at 60 s
    for rule in (E.HEAD_ON, E.GIVE_WAY, E.OVERTAKING_PORT):
        fores = []
        for dist in (4.0, 6.0, 8.0):  # OT: t_ahead = d / 0.15 < horizon
            tp = np.array([dist, 1.0, ts_pose[2] if rule is E.HEAD_ON else 0.0])
            fores.append(avoidance_region(rule, os_pose, U, tp, 0.05, R_TS).x_fore)
        assert np.all(np.diff(fores) > 0), rule
    # the horizon caps t_ahead: l = U_ts * horizon for a far TS
    p = RegionParams(horizon=10.0)
    c = R_TS + p.clearance_head_on
    far = np.array([19.0, 0.5, math.pi])
    reg = avoidance_region(E.HEAD_ON, os_pose, U, far, 0.18, R_TS, p)
    assert 19.0 / 0.38 > 10.0
    assert reg.x_fore == pytest.approx(c + 0.18 * 10.0)
    # zero TS speed: no forward extension at all (HO)
    assert avoidance_region(E.HEAD_ON, os_pose, U, far, 0.0, R_TS).x_fore == pytest.approx(c)


def test_overtaking_a_faster_ts_uses_the_horizon():
    os_pose, ts_pose, _ = ot_scene(-1)
    p = RegionParams(horizon=7.0)
    c = R_TS + p.clearance_overtaking
    for uts in (U, 0.3):  # U - U_ts <= 0: the TS is never caught up with
        reg = avoidance_region(E.OVERTAKING_PORT, os_pose, U, ts_pose, uts, R_TS, p)
        assert reg.x_fore == pytest.approx(c + uts * 7.0)


def test_clearances_come_from_the_params():
    os_pose, ts_pose, uts = ho_scene()
    p = RegionParams(clearance_head_on=1.0, side_extension=0.0, head_on_port_margin=0.25)
    reg = avoidance_region(E.HEAD_ON, os_pose, U, ts_pose, uts, 0.5, p)
    c = 1.5
    assert reg.x_aft == pytest.approx(-c) and reg.y_port == pytest.approx(-c - 0.25)
    assert reg.y_stbd == pytest.approx(c + max(0.0, 1.0 + c))
    assert p.clearance(E.STAND_ON) == 0.0 and p.clearance(E.NONE) == 0.0


def rotate_scene(pose, angle, shift):
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s], [s, c]])
    p = R @ np.asarray(pose[:2]) + shift
    return np.array([p[0], p[1], pose[2] + angle]), R


SCENES = {
    E.HEAD_ON: (ho_scene()[0], ho_scene()[1], 0.18),
    E.GIVE_WAY: (np.array([0.0, 0.0, 0.0]), np.array([10.0, 10.0, -math.pi / 2]), 0.18),
    E.OVERTAKING_PORT: ot_scene(-1),
    E.OVERTAKING_STARBOARD: ot_scene(+1),
}


@pytest.mark.parametrize("rule", list(SCENES))
@pytest.mark.parametrize("angle, shift", [(0.7, (3.0, -5.0)), (-2.4, (20.0, 21.0)), (math.pi, (0.0, 0.0))])
def test_rotation_and_translation_invariance(rule, angle, shift):
    os_pose, ts_pose, uts = SCENES[rule]
    reg = avoidance_region(rule, os_pose, U, ts_pose, uts, R_TS)
    os2, R = rotate_scene(os_pose, angle, np.array(shift))
    ts2, _ = rotate_scene(ts_pose, angle, np.array(shift))
    reg2 = avoidance_region(rule, os2, U, ts2, uts, R_TS)
    for f in ("x_aft", "x_fore", "y_port", "y_stbd"):
        assert getattr(reg2, f) == pytest.approx(getattr(reg, f), abs=1e-9), f
    np.testing.assert_allclose(reg2.corners(), reg.corners() @ R.T + shift, atol=1e-9)
    # the rotated rule is the same rule
    v_os, v_ts = U * fwd(os_pose[2]), uts * fwd(ts_pose[2])
    assert classify(os2, R @ v_os, ts2, R @ v_ts) is classify(os_pose, v_os, ts_pose, v_ts) is rule


@pytest.mark.parametrize(
    "kwargs, exc, word",
    [
        ({"rule": "HO"}, ParameterError, "rule"),
        ({"params": ColregsParams()}, ParameterError, "params"),
        ({"os_pose": (0.0, 0.0)}, ShapeError, "os_pose"),
        ({"ts_pose": (1.0, 2.0, 3.0, 4.0)}, ShapeError, "ts_pose"),
        ({"os_pose": (0.0, math.nan, 0.0)}, NonFiniteError, "os_pose"),
        ({"ts_pose": (math.inf, 0.0, 0.0)}, NonFiniteError, "ts_pose"),
        ({"os_speed": 0.0}, ParameterError, "os_speed"),
        ({"os_speed": math.nan}, NonFiniteError, "os_speed"),
        ({"ts_speed": -0.1}, ParameterError, "ts_speed"),
        ({"ts_radius": 0.0}, ParameterError, "ts_radius"),
        ({"ts_radius": "big"}, ParameterError, "ts_radius"),
    ],
)
def test_avoidance_region_bad_inputs(kwargs, exc, word):
    args = {
        "rule": E.HEAD_ON,
        "os_pose": (0.0, 0.0, 0.0),
        "os_speed": U,
        "ts_pose": (15.0, 1.0, math.pi),
        "ts_speed": 0.18,
        "ts_radius": R_TS,
        "params": RegionParams(),
    }
    args.update(kwargs)
    with pytest.raises(exc, match=word) as info:
        avoidance_region(**args)
    assert isinstance(info.value, Cse1Error)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"clearance_head_on": -1.0}, "clearance_head_on"),
        ({"clearance_give_way": math.nan}, "clearance_give_way"),
        ({"core_clearance": -0.1}, "core_clearance"),
        ({"side_extension": -0.5}, "side_extension"),
        ({"horizon": -1.0}, "horizon"),
        ({"stand_on_act_time": math.inf}, "stand_on_act_time"),
        ({"escape": 1}, "escape"),
        ({"rasterise": "nearest"}, "rasterise"),
    ],
)
def test_region_params_bad(kwargs, word):
    with pytest.raises(ParameterError, match=word):
        RegionParams(**kwargs)


def test_region_params_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        RegionParams().horizon = 1.0


# --------------------------------------------------------------------------------------------
# escape_corridor
# --------------------------------------------------------------------------------------------

CELL1 = (1.0, 1.0)


def grid(rows):
    """A bool grid from strings, row i = x index (North), column j = y index (East)."""
    return np.array([[ch != "." for ch in r] for r in rows])


def cells_of(mask):
    return sorted(map(tuple, np.argwhere(mask).tolist()))


def bfs_length(blocked, forbidden, start):
    """Independent shortest corridor length (number of cells, start included) to free water."""
    nx, ny = blocked.shape
    from collections import deque

    dist = {start: 1}
    q = deque([start])
    while q:
        i, j = q.popleft()
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < nx and 0 <= b < ny and (a, b) not in dist and not forbidden[a, b]:
                if not blocked[a, b]:
                    return dist[(i, j)]
                dist[(a, b)] = dist[(i, j)] + 1
                q.append((a, b))
    return None


def one(shape, *cells):
    m = np.zeros(shape, bool)
    for c in cells:
        m[c] = True
    return m


def test_escape_corridor_leads_away_from_the_ts():
    blocked = grid(
        [
            ".......",
            ".......",
            "..###..",
            "..###..",
            "..###..",
            ".......",
            ".......",
        ]
    )
    none = np.zeros_like(blocked)
    start = one(blocked.shape, (3, 3))
    # TS to the North of the OS (smaller i): the corridor goes South (larger i)
    out = escape_corridor(blocked, none, start, (1.5, 3.5), CELL1)
    assert cells_of(out) == [(3, 3), (4, 3)]
    # TS to the East: corridor West
    out = escape_corridor(blocked, none, start, (3.5, 6.5), CELL1)
    assert cells_of(out) == [(3, 2), (3, 3)]
    # TS to the South-West, nearer the South: corridor North
    out = escape_corridor(blocked, none, start, (6.5, 2.0), CELL1)
    assert cells_of(out) == [(2, 3), (3, 3)]


def chain_ok(out, blocked, forbidden, start):
    """The corridor is a 4-connected chain of allowed region cells from start to free water."""
    cells = cells_of(out)
    assert start in cells
    assert not np.any(out & forbidden)
    assert not np.any(out & ~blocked)  # the free cell reached is excluded
    nx, ny = blocked.shape
    free = ~blocked & ~forbidden

    def nbrs(c):
        return [
            (a, b)
            for a, b in ((c[0] + 1, c[1]), (c[0] - 1, c[1]), (c[0], c[1] + 1), (c[0], c[1] - 1))
            if 0 <= a < nx and 0 <= b < ny
        ]

    # connected from the start
    seen, stack = {start}, [start]
    while stack:
        for n in nbrs(stack.pop()):
            if out[n] and n not in seen:
                seen.add(n)
                stack.append(n)
    assert seen == set(cells)
    assert any(free[n] for c in cells for n in nbrs(c))
    return cells


def test_escape_corridor_is_shortest_and_avoids_forbidden_cells():
    blocked = grid(
        [
            "..........",
            ".########.",
            ".########.",
            ".########.",
            ".########.",
            "..........",
        ]
    )
    forbidden = one(blocked.shape, (3, 1), (4, 2))  # the short ways West and South are closed
    start = (3, 2)
    for away in ((0.0, 0.0), (6.0, 10.0), (3.5, 9.5), (0.5, 5.0), (6.0, 2.5)):
        out = escape_corridor(blocked, forbidden, one(blocked.shape, start), away, CELL1)
        assert out is not None
        cells = chain_ok(out, blocked, forbidden, start)
        assert len(cells) == bfs_length(blocked, forbidden, start) == 3
    # TS to the North (small x): out to the South-East, round the forbidden cell (4, 2)
    out = escape_corridor(blocked, forbidden, one(blocked.shape, start), (0.0, 2.5), CELL1)
    assert cells_of(out) == [(3, 2), (3, 3), (4, 3)]
    # TS to the South: out to the North
    out = escape_corridor(blocked, forbidden, one(blocked.shape, start), (6.0, 2.5), CELL1)
    assert cells_of(out) == [(1, 2), (2, 2), (3, 2)]


def test_escape_corridor_goes_around_a_forbidden_wall():
    blocked = grid(
        [
            "#####",
            "#####",
            "#####",
            "#####",
            ".....",
        ]
    )
    forbidden = grid(
        [
            ".....",
            ".....",
            ".....",
            "####.",
            ".....",
        ]
    )
    out = escape_corridor(blocked, forbidden, one(blocked.shape, (1, 0)), (0.5, 0.5), CELL1)
    assert out is not None
    cells = chain_ok(out, blocked, forbidden, (1, 0))
    assert len(cells) == bfs_length(blocked, forbidden, (1, 0)) == 7
    assert out[3, 4]  # the only gap in the wall


def test_escape_corridor_none_when_enclosed_by_forbidden_cells():
    blocked = grid(
        [
            ".......",
            ".#####.",
            ".#####.",
            ".#####.",
            ".#####.",
            ".......",
        ]
    )
    forbidden = grid(
        [
            ".......",
            ".#####.",
            ".#...#.",
            ".#...#.",
            ".#####.",
            ".......",
        ]
    )
    assert escape_corridor(blocked, forbidden, one(blocked.shape, (2, 3)), (0.0, 0.0), CELL1) is None
    # no start cells at all
    assert escape_corridor(blocked, forbidden, np.zeros_like(blocked), (0.0, 0.0), CELL1) is None
    # the whole map blocked: nowhere to go
    full = np.ones((3, 3), bool)
    assert escape_corridor(full, np.zeros_like(full), one((3, 3), (1, 1)), (0.0, 0.0), CELL1) is None


def test_escape_corridor_start_already_free():
    blocked = grid(
        [
            ".....",
            ".###.",
            ".###.",
            ".....",
        ]
    )
    out = escape_corridor(blocked, np.zeros_like(blocked), one(blocked.shape, (0, 2)), (3.0, 3.0), CELL1)
    assert out is not None and out.shape == blocked.shape and not out.any()


def test_escape_corridor_two_start_cells():
    # the OS on the edge between (2, 2) and (3, 2): a corridor from one of them
    blocked = grid(
        [
            ".....",
            "#####",
            "#####",
            "#####",
            "#####",
            ".....",
        ]
    )
    none = np.zeros_like(blocked)
    start = one(blocked.shape, (2, 2), (3, 2))
    out = escape_corridor(blocked, none, start, (0.0, 2.5), CELL1)
    assert out is not None and np.any(out & start)
    assert not np.any(out & ~blocked)
    assert out.sum() == 2  # one start cell + one more to reach row 0 or row 5


def test_escape_corridor_two_start_cells_leads_away_from_the_ts():
    blocked = grid(
        [
            ".....",
            "#####",
            "#####",
            "#####",
            "#####",
            ".....",
        ]
    )
    start = one(blocked.shape, (2, 2), (3, 2))
    # TS to the North (row 0 side): the corridor should leave South, through (4, 2)
    out = escape_corridor(blocked, np.zeros_like(blocked), start, (0.0, 2.5), CELL1)
    assert out[4, 2] and not out[1, 2]


def test_escape_corridor_respects_cell_size_for_away_from():
    # anisotropic cells: away_from is in metres, not cell indices
    blocked = grid(
        [
            ".....",
            ".###.",
            ".###.",
            ".###.",
            ".....",
        ]
    )
    none = np.zeros_like(blocked)
    start = one(blocked.shape, (2, 2))
    # cells 1 m (x) by 10 m (y); the TS at x = 0.5 m, y = 30 m: East of the OS by 5 m, North by 2 m
    out = escape_corridor(blocked, none, start, (0.5, 30.0), (1.0, 10.0))
    assert cells_of(out) == [(2, 1), (2, 2)]  # West: farthest from the TS in metres


# --------------------------------------------------------------------------------------------
# EncounterTracker: release
# --------------------------------------------------------------------------------------------


CLEAR = ColregsParams().clear_range  # 4 L = 4.42 m: past and clear beyond this, opening
REARM = ColregsParams().rearm_distance  # 2 L = 2.21 m: after a release, a new rule needs a CPA this close


def test_tracker_release_blocks_large_dcpa_until_the_ts_leaves_r_d():
    tr = EncounterTracker()
    os_pose, v_os = (0.0, 0.0, 0.0), (U, 0.0)
    # head-on
    assert tr.update(os_pose, v_os, (10.0, 0.5, math.pi), (-0.2, 0.0)) is E.HEAD_ON
    assert not tr.released
    # passed (the TS is abaft the OS's beam) but 3 m < clear_range: held
    assert tr.update(os_pose, v_os, (-3.0, 0.5, math.pi), (-0.2, 0.0)) is E.HEAD_ON
    assert tr.passed and not tr.released
    # passed and clear (astern, opening, 5 m > clear_range)
    assert tr.update(os_pose, v_os, (-5.0, 0.5, math.pi), (-0.2, 0.0)) is E.NONE
    assert tr.released
    # the TS turns round and closes from astern, 5 m to starboard (DCPA 5 m > rearm_distance):
    # a fresh classification would be stand-on (being overtaken), but the release holds NONE
    ts, v_ts = (-6.0, 5.0, 0.0), (0.3, 0.0)
    assert classify(os_pose, v_os, ts, v_ts) is E.STAND_ON
    for x in (-6.0, -4.0, -2.0):
        assert tr.update(os_pose, v_os, (x, 5.0, 0.0), v_ts) is E.NONE
        assert tr.released
    # a new risk of collision (CPA ahead, closer than rearm_distance) re-engages even while released
    tr2 = EncounterTracker()
    tr2.update(os_pose, v_os, (10.0, 0.5, math.pi), (-0.2, 0.0))
    tr2.update(os_pose, v_os, (-5.0, 0.5, math.pi), (-0.2, 0.0))
    assert tr2.released
    assert tr2.update(os_pose, v_os, (-6.0, 1.0, 0.0), v_ts) is E.STAND_ON
    # leaving R_d ends the release: the same large-DCPA geometry then gets its rule
    assert tr.update(os_pose, v_os, (-25.0, 5.0, 0.0), v_ts) is E.NONE
    assert not tr.released
    assert tr.update(os_pose, v_os, ts, v_ts) is E.STAND_ON


def test_tracker_holds_while_the_range_opens_before_passing():
    # head-on, then the TS backs away (range opening, 10.2 m: beyond clear_range but below
    # dcpa_max) before anyone has crossed the other's beam: not past, the rule is held; once it
    # is abaft the OS's beam, opening and beyond clear_range: released
    tr = EncounterTracker()
    os_pose, v_os = (0.0, 0.0, 0.0), (U, 0.0)
    assert tr.update(os_pose, v_os, (10.0, 0.5, math.pi), (-0.2, 0.0)) is E.HEAD_ON
    g = tr.update(os_pose, v_os, (10.0, 2.0, math.pi), (0.3, 0.0))
    assert tr.last_geometry.range_rate > 0 and CLEAR < tr.last_geometry.range < tr.params.dcpa_max
    assert g is E.HEAD_ON and not tr.released and not tr.passed
    assert tr.update(os_pose, v_os, (-5.0, 0.5, math.pi), (-0.2, 0.0)) is E.NONE
    assert tr.released and tr.passed


def test_tracker_release_needs_a_cpa_ahead():
    tr = EncounterTracker()
    os_pose, v_os = (0.0, 0.0, 0.0), (U, 0.0)
    tr.update(os_pose, v_os, (10.0, 0.5, math.pi), (-0.2, 0.0))
    tr.update(os_pose, v_os, (-5.0, 0.5, math.pi), (-0.2, 0.0))
    assert tr.released
    # a CPA ahead at 2.5 m, not closer than rearm_distance = 2.21 m: stays NONE
    g_ts = (-6.0, 2.5, 0.0)
    assert 2.5 > REARM
    assert classify(os_pose, v_os, g_ts, (0.3, 0.0)) is E.STAND_ON
    assert tr.update(os_pose, v_os, g_ts, (0.3, 0.0)) is E.NONE
    # the CPA already passed (receding, however close): NONE too
    assert tr.update(os_pose, v_os, (-1.0, 0.5, 0.0), (0.1, 0.0)) is E.NONE
    # reset clears the release
    tr.reset()
    assert not tr.released and tr.state is E.NONE and tr.last_geometry is None
    assert tr.onset is None and tr.onset_heading is None and not tr.passed
    assert tr.update(os_pose, v_os, g_ts, (0.3, 0.0)) is E.STAND_ON


def test_tracker_release_with_custom_clear_range_and_rearm_distance():
    p = ColregsParams(clear_range=6.0)
    tr = EncounterTracker(p)
    os_pose, v_os = (0.0, 0.0, 0.0), (U, 0.0)
    tr.update(os_pose, v_os, (10.0, 0.5, math.pi), (-0.2, 0.0))
    # 5 m astern and opening: not yet clear of a 6 m clear_range, the rule is held
    assert tr.update(os_pose, v_os, (-5.0, 0.5, math.pi), (-0.2, 0.0)) is E.HEAD_ON
    assert tr.update(os_pose, v_os, (-7.0, 0.5, math.pi), (-0.2, 0.0)) is E.NONE
    assert tr.released
    # DCPA 5 m < 6 m = clear_range: the re-engagement threshold is rearm_distance, not clear_range
    assert tr.update(os_pose, v_os, (-8.0, 5.0, 0.0), (0.3, 0.0)) is E.NONE
    # with rearm_distance = 5.5 m the same CPA re-engages
    tr = EncounterTracker(ColregsParams(clear_range=6.0, rearm_distance=5.5))
    tr.update(os_pose, v_os, (10.0, 0.5, math.pi), (-0.2, 0.0))
    assert tr.update(os_pose, v_os, (-7.0, 0.5, math.pi), (-0.2, 0.0)) is E.NONE
    assert tr.released
    assert tr.update(os_pose, v_os, (-8.0, 5.0, 0.0), (0.3, 0.0)) is E.STAND_ON
