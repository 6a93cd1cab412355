"""Tests of cse1.guidance.bezier: the septic Bezier path generator (thesis 5.2, 2.2.4-2.2.6, 6.5.2)."""

from __future__ import annotations

import math
from math import comb

import numpy as np
import pytest

from cse1.errors import InputError, NonFiniteError, ParameterError, ShapeError
from cse1.guidance import bezier
from cse1.guidance.bezier import (
    BezierParams,
    BezierPath,
    CurvatureInfeasibleError,
    bernstein,
    bezier_point,
    c3_next_points,
    c3_next_points_as_printed,
    corridor_breadth,
    corridor_lhs,
    heading_derivatives,
    in_corridor,
)

RNG_SEED = 20200610


def zigzag(n: int = 9, leg: float = 4.0, angle: float = math.radians(35)) -> np.ndarray:
    """WPs heading North-East / North-West alternately (turns of 2 * angle)."""
    W = [np.zeros(2)]
    for k in range(n):
        a = angle if k % 2 == 0 else -angle
        W.append(W[-1] + leg * np.array([math.cos(a), math.sin(a)]))
    return np.array(W)


@pytest.fixture(scope="module")
def evaluation_wps() -> np.ndarray:
    """Straight-line hybrid A* WPs on the evaluation map (3 m grid), as in Fig. 6.5.3."""
    from cse1.guidance import hybrid_astar
    from cse1.systems import scenarios

    occ, cell, start, goal = scenarios.evaluation_map()
    res = hybrid_astar.plan(occ, cell, start, goal, primitives="straight")
    assert res.found
    return res.waypoints


@pytest.fixture(scope="module")
def curvy() -> BezierPath:
    return BezierPath.from_waypoints(zigzag(), heading="bisector")


# ------------------------------------------------------------------------------------------------
# Bernstein basis, curves (5.2.1)-(5.2.3)
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 9])
def test_bernstein_partition_of_unity_and_derivatives_sum_to_zero(n):
    th = np.linspace(0, 1, 37)
    assert np.allclose(bernstein(th, n).sum(axis=-1), 1.0, atol=1e-14)
    assert np.all(bernstein(th, n) >= 0)
    for r in range(1, n + 2):
        assert np.allclose(bernstein(th, n, r).sum(axis=-1), 0.0, atol=1e-9 * math.factorial(n))


def test_bernstein_matches_definition_and_endpoints():
    th = np.array([0.0, 0.13, 0.5, 0.91, 1.0])
    B = bernstein(th, 7)
    for i in range(8):
        assert np.allclose(B[:, i], comb(7, i) * th**i * (1 - th) ** (7 - i))
    assert np.allclose(B[0], np.eye(8)[0]) and np.allclose(B[-1], np.eye(8)[7])


def test_bernstein_derivative_identities():
    th = np.linspace(0.05, 0.95, 19)
    n = 7
    # d/dtheta b_i^n = n (b_{i-1}^{n-1} - b_i^{n-1})
    low = np.concatenate([np.zeros((th.size, 1)), bernstein(th, n - 1), np.zeros((th.size, 1))], axis=1)
    assert np.allclose(bernstein(th, n, 1), n * (low[:, :-1] - low[:, 1:]))
    # each order is the finite-difference derivative of the one below
    h = 1e-6
    for r in range(4):
        fd = (bernstein(th + h, n, r) - bernstein(th - h, n, r)) / (2 * h)
        assert np.allclose(bernstein(th, n, r + 1), fd, rtol=1e-6, atol=1e-4 * 7**r)


def test_power_form_5_2_3_equals_bernstein_form():
    rng = np.random.default_rng(RNG_SEED)
    P = rng.normal(size=(8, 2))
    th = np.linspace(0, 1, 23)
    a = bezier.power_coefficients(P)
    assert np.allclose(np.vander(th, 8, increasing=True) @ a, bezier_point(P, th))
    # (5.2.3b) entries
    assert bezier.POWER_MATRIX[7, 3] == (-1) ** 4 * comb(7, 7) * comb(7, 3)
    assert bezier.POWER_MATRIX[2, 1] == -comb(7, 2) * comb(2, 1)


def test_endpoint_interpolation_and_end_derivatives():
    rng = np.random.default_rng(RNG_SEED + 1)
    P = rng.normal(size=(8, 2))
    assert np.allclose(bezier_point(P, 0.0), P[0]) and np.allclose(bezier_point(P, 1.0), P[7])
    assert np.allclose(bezier_point(P, 1.0, 1), 7 * (P[7] - P[6]))
    assert np.allclose(bezier_point(P, 0.0, 1), 7 * (P[1] - P[0]))
    assert np.allclose(bezier_point(P, 0.0, 2), 42 * (P[2] - 2 * P[1] + P[0]))
    assert np.allclose(bezier_point(P, 1.0, 3), 210 * (P[7] - 3 * P[6] + 3 * P[5] - P[4]))


def test_basis_rejects_bad_input():
    with pytest.raises(InputError):
        bernstein(1.2)
    with pytest.raises(NonFiniteError):
        bernstein(np.nan)
    with pytest.raises(ParameterError):
        bernstein(0.5, order=-1)
    with pytest.raises(ShapeError):
        bezier_point(np.zeros((8, 3)), 0.5)


# ------------------------------------------------------------------------------------------------
# C^3 continuity (5.2.7)
# ------------------------------------------------------------------------------------------------


def test_c3_conditions_derived_match_all_derivatives_and_the_printed_third_row_does_not():
    rng = np.random.default_rng(RNG_SEED + 2)
    P = rng.normal(size=(8, 2))
    Q = np.empty((8, 2))
    Q[0] = P[7]
    Q[1:4] = c3_next_points(P)
    Q[4:] = rng.normal(size=(4, 2))
    for r in range(4):
        assert np.allclose(bezier_point(P, 1.0, r), bezier_point(Q, 0.0, r)), r
    # the matrix of (5.2.7) with the corrected right-hand side
    rhs = np.stack([2 * P[7] - P[6], -2 * P[6] + P[5], 2 * P[7] - 3 * P[6] + 3 * P[5] - P[4]])
    assert np.allclose(bezier.THESIS_C3_MATRIX @ Q[1:4], rhs)
    # as printed: C^1 and C^2 hold, the third derivative jumps by 210 * 6 P5
    Qp = Q.copy()
    Qp[1:4] = c3_next_points_as_printed(P)
    for r in (0, 1, 2):
        assert np.allclose(bezier_point(P, 1.0, r), bezier_point(Qp, 0.0, r))
    jump = bezier_point(Qp, 0.0, 3) - bezier_point(P, 1.0, 3)
    assert np.allclose(jump, -210 * 6 * P[5])


def test_path_is_c3_at_every_joint_in_theta_and_in_s(curvy):
    p = curvy
    for l in range(1, p.n_segments):
        a, b = p.segments[l - 1], p.segments[l]
        for r in range(4):
            assert np.allclose(a.point(1.0, r), b.point(0.0, r), atol=1e-9), (l, r)
        # in s: one-sided limits of p_d and its derivatives meet at s = l
        eps = 1e-7
        left, right = p.derivatives(l - eps, 3), p.derivatives(l + eps, 3)
        scale = np.abs(p.derivatives(float(l), 4)).max(axis=1) + 1.0
        assert np.all(np.abs(left - right).max(axis=1) <= 1e-4 * scale[:4])
        # eta_d, eta_d^s, eta_d^2s (the heading's are functions of p^s..p^3s): exactly at the joint ...
        ja = [np.asarray(v) for v in heading_derivatives(a.point(1.0, 1), a.point(1.0, 2), a.point(1.0, 3))[:3]]
        jb = [np.asarray(v) for v in heading_derivatives(b.point(0.0, 1), b.point(0.0, 2), b.point(0.0, 3))[:3]]
        assert np.allclose(ja, jb, rtol=1e-9, atol=1e-9)
        # ... and as one-sided limits in s (|jump| <= 2 eps times the next derivative)
        ev_l, ev_r = p.evaluate(l - eps), p.evaluate(l + eps)
        for f in range(3):
            bound = 4 * eps * (np.abs(ev_l[f + 1]) + np.abs(ev_r[f + 1]) + 1.0)
            assert np.all(np.abs(np.angle(np.exp(1j * (ev_l[f] - ev_r[f])))) <= bound), (l, f)
    # the fourth derivative is not continuous in general (C^3 only)
    assert p.n_segments > 2


# ------------------------------------------------------------------------------------------------
# The hybrid parameter s (2.2.4), eta_d and its derivatives (5.2.4)-(5.2.5)
# ------------------------------------------------------------------------------------------------


def test_hybrid_parameter_and_waypoint_interpolation(curvy):
    p = curvy
    assert p.s_max == p.n_segments == len(zigzag()) - 1
    assert p.split(0.0) == (1, 0.0)
    assert p.split(2.25) == (3, 0.25)
    assert p.split(float(p.n_segments)) == (p.n_segments, 1.0)
    l, sp = p.split(np.array([0.5, 1.0, 3.75]))
    assert l.tolist() == [1, 2, 4] and np.allclose(sp, [0.5, 0.0, 0.75])
    W = zigzag()
    assert np.allclose(p.position(np.arange(p.n_segments + 1, dtype=float)), W, atol=1e-12)


@pytest.mark.parametrize(
    "direction, psi",
    [((1, 0), 0.0), ((0, 1), math.pi / 2), ((-1, 0), math.pi), ((0, -1), -math.pi / 2)],
    ids=["North", "East", "South", "West"],
)
def test_headings_north_east_south_west(direction, psi):
    d = np.array(direction, float)
    for heading in ("leg", "bisector"):
        p = BezierPath.from_waypoints([[5.0, 5.0], [5.0, 5.0] + 6 * d, [5.0, 5.0] + 12 * d], heading=heading)
        s = np.linspace(0, p.s_max, 41)
        eta = p.eta_d(s)
        err = np.angle(np.exp(1j * (eta[:, 2] - psi)))
        assert np.abs(err).max() < 1e-12
        assert np.all(eta[:, 2] >= -math.pi) and np.all(eta[:, 2] < math.pi)
        assert np.abs(p.eta_d_s(s)[:, 2]).max() < 1e-12 and np.abs(p.curvature(s)).max() < 1e-12
        # the tangent points along the travel direction
        t = p.eta_d_s(s)[:, :2]
        assert np.all(t @ d > 0)
    # East is +pi/2 in the scalar path too (the controller's hot path)
    if direction == (0, 1):
        assert p.eta_d(0.3)[2] == pytest.approx(math.pi / 2)


def test_turning_to_starboard_has_positive_curvature_and_increasing_heading():
    # North, then East: a turn to starboard (clockwise seen from above)
    for heading in ("leg", "bisector"):
        p = BezierPath.from_waypoints([[0, 0], [5, 0], [5, 5]], heading=heading, zeta=4.0)
        s = np.linspace(0, 2, 2001)
        psi = np.unwrap(p.eta_d(s)[:, 2])
        assert psi[-1] - psi[0] == pytest.approx(math.pi / 2, abs=1e-9)
        kappa = np.asarray(p.curvature(s))
        assert kappa[np.argmax(np.abs(kappa))] > 0
        # psi^s integrates to the heading change, and kappa = psi^s / |p^s|
        ps = p.eta_d_s(s)
        assert np.trapezoid(ps[:, 2], s) == pytest.approx(math.pi / 2, abs=1e-5)
        assert np.allclose(kappa, ps[:, 2] / np.hypot(ps[:, 0], ps[:, 1]))
    assert p.eta_d(0.0)[2] == pytest.approx(0.0, abs=1e-12)
    assert p.eta_d(2.0)[2] == pytest.approx(math.pi / 2, abs=1e-9)


def test_eta_d_derivatives_match_finite_differences(curvy):
    p = curvy
    h = 1e-5
    rng = np.random.default_rng(RNG_SEED + 3)
    s = (np.arange(p.n_segments) + rng.uniform(0.05, 0.95, p.n_segments)).astype(float)
    ev = p.evaluate(s)
    seq = [ev.eta, ev.eta_s, ev.eta_s2, ev.eta_s3]
    for k in range(3):
        hi, lo = p.evaluate(s + h)[k], p.evaluate(s - h)[k]
        diff = hi - lo
        if k == 0:
            diff[:, 2] = np.angle(np.exp(1j * diff[:, 2]))
        fd = diff / (2 * h)
        assert np.allclose(seq[k + 1], fd, rtol=1e-5, atol=1e-5 * (1 + np.abs(seq[k + 1]).max())), k
    # the separate accessors and the scalar path agree with evaluate()
    for i, si in enumerate(s):
        assert np.allclose(p.eta_d(si), ev.eta[i]) and np.allclose(p.eta_d_s(si), ev.eta_s[i])
        assert np.allclose(p.eta_d_s2(si), ev.eta_s2[i]) and np.allclose(p.eta_d_s3(si), ev.eta_s3[i])
        assert p.eta_d(si).shape == (3,)
    # psi_d = atan2(y^s, x^s) (5.2.4) against the position's own finite differences
    dp = (p.position(s + h) - p.position(s - h)) / (2 * h)
    assert np.allclose(np.angle(np.exp(1j * (ev.eta[:, 2] - np.arctan2(dp[:, 1], dp[:, 0])))), 0, atol=1e-8)


def test_heading_derivatives_closed_form_5_2_5_against_a_circle():
    # a circle of radius R run clockwise (North -> East) at |p^s| = v: psi^s = v/R, psi^2s = psi^3s = 0
    R, v = 3.0, 2.0
    w = v / R
    s = np.linspace(0, 2, 9)
    d1 = np.c_[v * np.cos(w * s), v * np.sin(w * s)]
    d2 = np.c_[-v * w * np.sin(w * s), v * w * np.cos(w * s)]
    d3 = np.c_[-v * w**2 * np.cos(w * s), -v * w**2 * np.sin(w * s)]
    d4 = np.c_[v * w**3 * np.sin(w * s), -v * w**3 * np.cos(w * s)]
    psi, p1, p2, p3 = heading_derivatives(d1, d2, d3, d4)
    assert np.allclose(np.angle(np.exp(1j * (psi - w * s))), 0)
    assert np.allclose(p1, w) and np.allclose(p2, 0, atol=1e-12) and np.allclose(p3, 0, atol=1e-12)
    assert np.allclose(bezier.curvature_from_derivatives(d1, d2), 1 / R)


# ------------------------------------------------------------------------------------------------
# Speed assignment (2.2.5)-(2.2.6)
# ------------------------------------------------------------------------------------------------


def test_speed_assignment_definitions_and_finite_differences(curvy):
    p = curvy
    s = np.array([0.3, 1.7, 4.45, 7.9])
    U, Udot = 0.2, 0.05
    sa = p.speed(s, U, Udot)
    ps = p.position(s, 1)
    n = np.hypot(ps[:, 0], ps[:, 1])
    assert np.allclose(sa.v_d * n, U)                           # (2.2.5): |p^s| s_dot = U_ref
    h = 1e-6
    fd = (p.speed(s + h, U).v_d - p.speed(s - h, U).v_d) / (2 * h)
    assert np.allclose(sa.v_d_s, fd, rtol=1e-6, atol=1e-9)        # (2.2.6b) = dv_d/ds
    assert np.allclose(sa.v_d_t, Udot / n)                      # dv_d/dt
    # the controller's interface: speed(s, t) with U_ref(t)
    prof = p.speed_profile(lambda t: 0.1 + 0.01 * t, lambda t: 0.01)
    out = prof(1.7, 2.0)
    assert out.v_d == pytest.approx(0.12 / n[1]) and out.v_d_t == pytest.approx(0.01 / n[1])
    v_d, _, v_d_t = p.speed_profile(0.2)(p.s_max + 0.5, 0.0)   # clipped to the end
    assert math.isfinite(v_d) and v_d_t == 0.0
    with pytest.raises(ParameterError):
        p.speed(1.0, -0.1)


# ------------------------------------------------------------------------------------------------
# Corridors (5.2.8)
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("heading, method", [("leg", "brute"), ("bisector", "pragmatic"), ("bisector", "brute")])
def test_corridor_contains_control_points_and_the_sampled_curve(evaluation_wps, heading, method):
    W = evaluation_wps
    p = BezierPath.from_waypoints(W, psi0=0.0, heading=heading, method=method)
    zeta = p.params.zeta
    th = np.linspace(0, 1, 301)
    for k, seg in enumerate(p.segments):
        assert seg.corridor_ok
        assert np.all(in_corridor(seg.control_points, W[k], W[k + 1], zeta))
        assert np.all(in_corridor(seg.point(th), W[k], W[k + 1], zeta))     # convex hull property
        if heading == "leg" and k + 1 < p.n_segments:
            # next WP unknown: (5.2.8) exactly, the next segment's P1..P3 within zeta/2 of the WP
            assert np.all(corridor_lhs(seg.control_points) <= zeta / 2 + 1e-9)


def test_corridor_lhs_are_distances_of_the_next_segments_first_points():
    rng = np.random.default_rng(RNG_SEED + 4)
    P = rng.normal(size=(8, 2))
    Q = c3_next_points(P)
    assert np.allclose(corridor_lhs(P), np.hypot(*(Q - P[7]).T))


def test_corridor_breadth_from_an_occupancy_grid_by_hand():
    occ = np.zeros((10, 10), dtype=bool)
    occ[5, 5] = True                       # the square North [15, 18] x East [15, 18] on a 3 m grid
    cell = (3.0, 3.0)
    # a leg along North at East = 12, from North 3 to North 27: 3 m from the cell's West edge
    assert corridor_breadth([3, 12], [27, 12], occ, cell, outside_obstructed=False) == pytest.approx(3.0)
    assert corridor_breadth([3, 12], [27, 12], occ, cell, outside_obstructed=False, scale=2) == pytest.approx(6.0)
    # ending short of the cell: distance to its corner (15, 15) from (12, 12)
    assert corridor_breadth([3, 12], [12, 12], occ, cell, outside_obstructed=False) == pytest.approx(math.hypot(3, 3))
    # through the cell, or touching its edge: 0
    assert corridor_breadth([16, 3], [16, 27], occ, cell, outside_obstructed=False) == 0.0
    assert corridor_breadth([3, 15], [27, 15], occ, cell, outside_obstructed=False) == 0.0
    # a diagonal leg past the corner (18, 15): distance to the line North - East = 0 through... by hand
    a, b = np.array([20.0, 10.0]), np.array([30.0, 20.0])
    d_line = abs((18 - 15) - (20 - 10)) / math.sqrt(2)      # corner (18, 15) to the line x - y = 10
    assert corridor_breadth(a, b, occ, cell, outside_obstructed=False) == pytest.approx(d_line)
    # the map edge counts when asked (default)
    assert corridor_breadth([3, 12], [27, 12], occ, cell) == pytest.approx(3.0)
    assert corridor_breadth([1, 12], [27, 12], occ, cell) == pytest.approx(1.0)
    assert corridor_breadth([1, 1], [2, 2], np.zeros((4, 4), bool), cell, outside_obstructed=False) == math.inf


def test_zeta_from_the_occupancy_gives_a_collision_free_path(evaluation_wps):
    from cse1.systems import scenarios

    occ, cell, _, _ = scenarios.evaluation_map()
    W = evaluation_wps
    p = BezierPath.from_waypoints(W, psi0=0.0, heading="bisector", occupancy=occ, cell=cell)
    assert all(seg.corridor_ok and seg.feasible for seg in p.segments)
    # every sampled point keeps at least zeta_k / 2 from obstructed cells and the map edge
    ij = np.argwhere(occ)
    centres = (ij + 0.5) * 3.0
    for k, seg in enumerate(p.segments):
        pts = seg.point(np.linspace(0, 1, 201))
        dx = np.maximum(np.abs(pts[:, None, 0] - centres[None, :, 0]) - 1.5, 0)
        dy = np.maximum(np.abs(pts[:, None, 1] - centres[None, :, 1]) - 1.5, 0)
        clearance = np.hypot(dx, dy).min()
        assert clearance >= seg.zeta / 2 - 1e-9
        assert seg.zeta == pytest.approx(corridor_breadth(W[k], W[k + 1], occ, cell))


# ------------------------------------------------------------------------------------------------
# Placement: pragmatic (5.2.9)-(5.2.10) vs optimal (5.2.11), kappa_max
# ------------------------------------------------------------------------------------------------


def test_table_6_5_1_defaults():
    p = BezierParams()
    assert (p.kappa_max, p.zeta, p.mu, p.delta_min, p.n_ss, p.delta_max) == (3.0, 1.5, 6.0, 2.0, 40, 6.0)
    assert (p.method, p.heading, p.corridor, p.on_infeasible) == ("pragmatic", "bisector", True, "raise")
    assert BezierParams.thesis().heading == "leg" and BezierParams.thesis(zeta=3.0).zeta == 3.0


def test_pragmatic_points_5_2_9_and_delta_5_2_10():
    W = np.array([[0.0, 0.0], [8.0, 0.0], [16.0, 0.0]])
    p = BezierPath.from_waypoints(W, corridor=False)
    seg = p.segments[0]
    # delta = min(|p1 - p0| / 2, delta_min) = 2 (straight line: no corridor or curvature issue)
    assert seg.d == pytest.approx((2.0, 2.0 / 6, 2.0 / 12))
    assert np.allclose(seg.control_points[4:7], bezier.pragmatic_points(W[1], 0.0, 2.0, 6.0))
    # with the corridor (next leg known, straight): (5.2.8) does not bind, the leg does
    short = BezierPath.from_waypoints([[0, 0], [3, 0], [6, 0]])
    assert short.segments[0].d[0] == pytest.approx(1.5)
    # next WP unknown: (5.2.8c) caps delta at zeta / 2
    one = BezierPath.from_waypoints([[0, 0], [8, 0], [16, 0]], heading="leg")
    assert one.segments[0].d[0] == pytest.approx(0.75)
    # the pragmatic joint is mirror-symmetric: the next segment's P1..P3 mirror P6..P4
    P = p.segments[0].control_points
    Q = p.segments[1].control_points
    assert np.allclose(Q[1:4] - Q[0], -(P[6:3:-1] - P[7]))


def test_pragmatic_vs_optimal_on_the_evaluation_waypoints(evaluation_wps):
    W = evaluation_wps
    out = {}
    for method in ("pragmatic", "brute", "slsqp"):
        p = BezierPath.from_waypoints(W, psi0=0.0, method=method)
        kmax, _ = p.max_curvature()
        assert all(seg.feasible and seg.corridor_ok for seg in p.segments), method
        assert kmax <= p.params.kappa_max * 1.01
        out[method] = (p.length(), kmax)
    # all about the same length (Table 6.5.2: 59.4 vs 59.3 m on the thesis' map)
    lengths = [v[0] for v in out.values()]
    assert max(lengths) - min(lengths) < 0.01 * min(lengths)
    assert out["slsqp"][0] <= out["brute"][0] + 1e-6
    # thesis heading (5.2.6): the pragmatic points cannot meet (5.2.8) and kappa_max = 3 here ...
    with pytest.raises(CurvatureInfeasibleError, match="kappa_max"):
        BezierPath.from_waypoints(W, psi0=0.0, heading="leg", method="pragmatic")
    # ... the brute-force optimisation can
    opt = BezierPath.from_waypoints(W, psi0=0.0, heading="leg", method="brute")
    assert all(seg.feasible and seg.corridor_ok for seg in opt.segments)
    assert opt.max_curvature()[0] <= 3.0 * 1.01


def test_slsqp_never_worse_than_brute_force_on_a_segment():
    rng = np.random.default_rng(RNG_SEED + 5)
    for _ in range(5):
        W = np.array([[0.0, 0.0], [4.0, rng.uniform(-2, 2)], [8.0, rng.uniform(-2, 2)]])
        b = BezierPath.from_waypoints(W, method="brute")
        s = BezierPath.from_waypoints(W, method="slsqp")
        assert s.segments[0].length <= b.segments[0].length + 1e-9
        assert s.segments[0].kappa_max <= 3.0 + 1e-9
        assert b.segments[0].candidates <= b.params.n_ss + 1


def test_kappa_max_is_enforced_or_raises():
    W = zigzag(6, 4.0, math.radians(40))
    for method in ("pragmatic", "brute"):
        p = BezierPath.from_waypoints(W, method=method, kappa_max=3.0)
        assert p.max_curvature()[0] <= 3.0 * 1.01
        with pytest.raises(CurvatureInfeasibleError) as e:
            BezierPath.from_waypoints(W, method=method, kappa_max=0.2)
        assert "kappa_max = 0.2" in str(e.value)
        assert isinstance(e.value, ParameterError)
    # documented fallback: keep the least curved placement and flag it
    relaxed = BezierPath.from_waypoints(W, kappa_max=0.2, on_infeasible="relax")
    assert not all(seg.feasible for seg in relaxed.segments)
    assert any("relaxed" in seg.method for seg in relaxed.segments)


def test_bisector_heading_lowers_max_curvature_on_a_zigzag():
    W = zigzag(9, 4.0, math.radians(35))
    leg = BezierPath.from_waypoints(W, heading="leg", corridor=False)
    bis = BezierPath.from_waypoints(W, heading="bisector", corridor=False)
    k_leg, k_bis = leg.max_curvature()[0], bis.max_curvature()[0]
    assert k_bis < 0.9 * k_leg
    # with the corridor the thesis heading is infeasible at kappa_max = 3, the bisector is not
    for method in ("pragmatic", "brute"):
        with pytest.raises(CurvatureInfeasibleError):
            BezierPath.from_waypoints(W, heading="leg", method=method)
        assert BezierPath.from_waypoints(W, heading="bisector", method=method).max_curvature()[0] <= 3.0 * 1.01


def test_bisector_heading_is_the_mean_direction():
    assert bezier.bisector_heading([0, 0], [1, 0], [1, 1]) == pytest.approx(math.pi / 4)
    assert bezier.leg_heading([0, 0], [0, 2]) == pytest.approx(math.pi / 2)   # (5.2.6) corrected: East
    # reversal: fallback to the leg direction
    assert bezier.bisector_heading([0, 0], [1, 0], [0, 0]) == pytest.approx(0.0)


# ------------------------------------------------------------------------------------------------
# Incremental construction (the generator is called as WPs arrive)
# ------------------------------------------------------------------------------------------------


def test_incremental_extension_equals_batch_construction():
    W = zigzag(6)
    batch = BezierPath.from_waypoints(W, heading="leg", method="brute", zeta=3.0)
    inc = BezierPath(W[0], params=BezierParams(heading="leg", method="brute", zeta=3.0))
    for w in W[1:]:
        inc.add_waypoint(w)
    assert np.allclose(batch.control_points, inc.control_points)
    # with the WP after known, the bisector heading at each WP
    inc2 = BezierPath(W[0])
    for k in range(1, len(W)):
        inc2.add_waypoint(W[k], next_wp=W[k + 1] if k + 1 < len(W) else None)
    assert np.allclose(BezierPath.from_waypoints(W).control_points, inc2.control_points)
    # truncate and re-extend (replanning)
    inc2.truncate(3)
    assert inc2.n_segments == 3 and inc2.s_max == 3.0
    inc2.add_waypoint(W[3] + [1.0, 2.0])
    assert inc2.n_segments == 4
    assert np.allclose(inc2.position(4.0), W[3] + [1.0, 2.0])


def test_first_segment_starts_along_the_vessel_heading():
    p = BezierPath.from_waypoints([[0, 0], [6, 3], [12, 3]], psi0=0.3)
    assert p.eta_d(0.0)[2] == pytest.approx(0.3)
    assert p.eta_d_s(0.0)[2] == pytest.approx(0.0, abs=1e-12)       # straight start (P0..P2 collinear)


# ------------------------------------------------------------------------------------------------
# Arc length, sampling, deviation KPIs (6.5.2)
# ------------------------------------------------------------------------------------------------


def test_arc_length_and_its_inverse(curvy):
    p = curvy
    s = np.linspace(0, p.s_max, 40001)
    pts = p.position(s)
    poly = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    assert p.length() == pytest.approx(poly[-1], rel=1e-6)
    assert np.allclose(p.arc_length(s[::500]), poly[::500], atol=1e-5)
    L = np.array([0.0, 3.3, 17.0, p.length()])
    assert np.allclose(p.arc_length(p.s_at_arc_length(L)), L, atol=1e-8)
    smp = p.sample(50)
    assert smp.eta.shape == (50, 3) and smp.kappa.shape == (50,) and smp.arc_length[-1] == pytest.approx(p.length())


def test_deviation_kpis_by_hand_on_a_straight_path():
    p = BezierPath.from_waypoints([[0.0, 0.0], [10.0, 0.0]])
    track = np.array([[5.0, 1.0], [2.0, -0.5], [-2.0, 0.0], [12.0, -1.0], [7.3, 0.0]])
    expected = np.array([1.0, 0.5, 2.0, math.sqrt(5.0), 0.0])
    dev = p.deviation(track)
    assert np.allclose(dev.distances, expected, atol=1e-9)
    assert dev.mean == pytest.approx(expected.mean()) and dev.max == pytest.approx(math.sqrt(5.0))
    assert np.allclose(p.position(dev.s[:2]), [[5.0, 0.0], [2.0, 0.0]], atol=1e-9)
    # literally (6.5.2): against the reference point p_d(s_k)
    lit = p.deviation(track[:2], s=np.zeros(2))
    assert np.allclose(lit.distances, [math.hypot(5, 1), math.hypot(2, 0.5)])


def test_closest_point_is_robust_where_the_path_comes_back():
    # a hairpin: out North, back South 2 m further East
    p = BezierPath.from_waypoints([[0, 0], [10, 0], [12, 1], [10, 2], [0, 2]], heading="bisector", corridor=False)
    rng = np.random.default_rng(RNG_SEED + 6)
    X = np.c_[rng.uniform(1, 9, 200), rng.uniform(-0.5, 2.5, 200)]
    s, d = p.closest(X)
    V = p.position(np.linspace(0, p.s_max, 20001))     # a dense polyline (sagitta < 1e-6 m)
    A, AB = V[:-1], np.diff(V, axis=0)
    brute = np.empty(len(X))
    for i, x in enumerate(X):
        f = np.clip(((x - A) * AB).sum(1) / (AB * AB).sum(1), 0, 1)
        brute[i] = np.hypot(*(A + f[:, None] * AB - x).T).min()
    assert np.allclose(d, brute, atol=1e-5)
    assert np.allclose(np.hypot(*(p.position(s) - X).T), d)


# ------------------------------------------------------------------------------------------------
# Degenerate input
# ------------------------------------------------------------------------------------------------


def test_degenerate_waypoints():
    # duplicates and nearly coincident WPs are merged (documented), the rest is unchanged
    W = np.array([[0, 0], [0, 0], [4, 1], [4.0 + 1e-4, 1.0], [8, 0]], float)
    p = BezierPath.from_waypoints(W)
    assert p.n_segments == 2 and np.allclose(p.waypoints, [[0, 0], [4, 1], [8, 0]])
    assert p.add_waypoint([8.0, 0.05]) is None and p.n_segments == 2
    # a single WP (or only duplicates): no path
    with pytest.raises(InputError, match="at least one WP"):
        BezierPath.from_waypoints([[1.0, 2.0]])
    with pytest.raises(InputError):
        BezierPath.from_waypoints([[1.0, 2.0], [1.0, 2.0]])
    # an empty path cannot be evaluated
    with pytest.raises(InputError, match="no segments"):
        BezierPath([0.0, 0.0]).eta_d(0.0)
    # a reversal (180 deg turn) with the bisector heading falls back to the leg heading
    rev = BezierPath.from_waypoints([[0, 0], [5, 0], [0, 0.0 + 1e-12]], corridor=False, on_infeasible="relax")
    assert rev.n_segments == 2 and math.isfinite(rev.max_curvature()[0])


def test_bad_inputs_raise_cse1_errors():
    with pytest.raises(ParameterError, match="zeta"):
        BezierParams(zeta=0.0)
    with pytest.raises(ParameterError, match="zeta"):
        BezierParams(zeta=-1.0)
    p = BezierPath([0.0, 0.0])
    with pytest.raises(ParameterError, match="zeta"):
        p.add_waypoint([5.0, 0.0], zeta=0.0)
    with pytest.raises(ParameterError, match="zeta"):
        BezierPath.from_waypoints([[0, 0], [5, 0]], zetas=[-1.0])
    with pytest.raises(ParameterError, match="kappa_max"):
        BezierParams(kappa_max=0.0)
    with pytest.raises(ParameterError, match="mu"):
        BezierParams(mu=0.5)
    with pytest.raises(ParameterError, match="method"):
        BezierParams(method="optimal-ish")
    with pytest.raises(ParameterError, match="unknown"):
        BezierParams().replace(zeta_max=3.0)
    with pytest.raises(NonFiniteError):
        BezierPath.from_waypoints([[0, 0], [np.nan, 1.0]])
    with pytest.raises(ShapeError):
        BezierPath.from_waypoints(np.zeros((3, 3)))
    with pytest.raises(ShapeError):
        p.add_waypoint([1.0, 2.0, 3.0])
    q = BezierPath.from_waypoints([[0, 0], [5, 0]])
    with pytest.raises(InputError, match="outside"):
        q.eta_d(1.5)
    with pytest.raises(InputError, match="outside"):
        q.eta_d(np.array([0.5, -0.1]))
    with pytest.raises(NonFiniteError):
        q.eta_d(math.nan)
    with pytest.raises(ParameterError):
        q.speed(0.5, math.inf)
    # zeta = 0 from an occupancy grid (the leg touches an obstacle): every placement infeasible
    occ = np.zeros((4, 4), bool)
    occ[1, 1] = True
    with pytest.raises(ParameterError, match="zeta"):
        BezierPath.from_waypoints([[1.5, 0.5], [4.5, 11.5]], occupancy=occ, cell=(3.0, 3.0))


def test_merging_close_waypoints_keeps_the_goal_and_the_curvature_bounded():
    # WPs of a straight-line hybrid A* replan (gnc_crossing with 0.5 m GNSS noise): cell-edge and
    # cell-centre WPs 0.23-0.66 m apart make septic segments with a curvature of 13 1/m
    w = np.array([[34.72, 25.52], [35.85, 24.0], [36.0, 23.82], [38.56, 21.0], [39.0, 20.51], [41.27, 18.0],
                  [41.42, 15.0], [39.2, 12.0], [39.0, 11.73], [36.97, 9.0], [37.12, 6.0], [39.0, 3.92],
                  [40.5, 1.5]])
    tight = BezierPath.from_waypoints(w, -0.93, on_infeasible="relax")
    merged = BezierPath.from_waypoints(w, -0.93, on_infeasible="relax", min_leg=1.0)
    assert tight.max_curvature()[0] > 3.0 > merged.max_curvature()[0]
    legs = np.hypot(*np.diff(merged.waypoints, axis=0).T)
    assert legs.min() >= 1.0
    np.testing.assert_array_equal(merged.waypoints[-1], w[-1])  # the goal stays
    np.testing.assert_array_equal(merged.waypoints[0], w[0])    # and so does the start
    # a WP kept just before the goal but within min_leg of it gives way to the goal
    p = BezierPath.from_waypoints([[0.0, 0.0], [3.0, 0.0], [6.0, 0.0], [6.3, 0.2]], 0.0, min_leg=0.5)
    np.testing.assert_array_equal(p.waypoints, [[0.0, 0.0], [3.0, 0.0], [6.3, 0.2]])
