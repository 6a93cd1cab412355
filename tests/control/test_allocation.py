"""Thrust allocation (App. C and beyond): B_e against MuJoCo, (C.1)-(C.4), the constrained allocator.

Independent truths used here: the thruster positions typed from Table 6.2.1b and the moment of a
force (N = x F_y - y F_x); MuJoCo's own actuator moments; numpy's pseudoinverse and least
squares; the KKT linear system of (2.2.9) solved by numpy; math.atan2; scipy's SLSQP on the
same constrained problems; and a duality certificate computed here from the formulas of the
problem (not from the allocator's code).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.linalg import null_space
from scipy.optimize import minimize

import cse1
from cse1.control.allocation import (
    THRUSTER_NAMES,
    Allocation,
    AllocationParams,
    Allocator,
    allocate,
    generalized_inverse,
    generalized_inverse_matrix,
    thrust_configuration,
    vsp_cartesian,
    vsp_polar,
)
from cse1.errors import Cse1Error, NonFiniteError, ParameterError, ShapeError
from cse1.physics.thrusters import ThrusterLayout, ThrusterLimits
from cse1.physics.vessel import rotation

# Table 6.2.1b, typed from the thesis: (x, y) in {b}, x forward, y starboard [m]
VSP1 = (-0.4574, -0.055)
VSP2 = (-0.4574, 0.055)
BT = (0.3875, 0.0)
VSP_MAX, BT_MAX = 1.03, 2.629  # docs/parameters.md
Q_DEFAULT = (1.0e3, 1.0e5, 1.0e7)


def _b_from_geometry(vsp1=VSP1, vsp2=VSP2, bt=BT) -> np.ndarray:
    """Columns = (X, Y, N) of a unit force along each actuator: N = x F_y - y F_x."""
    cols = []
    for (x, y), (fx, fy) in ((vsp1, (1, 0)), (vsp1, (0, 1)), (vsp2, (1, 0)), (vsp2, (0, 1)), (bt, (0, 1))):
        cols.append((fx, fy, x * fy - y * fx))
    return np.array(cols, dtype=float).T


B_GEOM = _b_from_geometry()


def _in_limits(u, vsp_max=VSP_MAX, bt_max=BT_MAX, rel=1e-12) -> bool:
    return (
        math.hypot(u[0], u[1]) <= vsp_max * (1 + rel)
        and math.hypot(u[2], u[3]) <= vsp_max * (1 + rel)
        and abs(u[4]) <= bt_max * (1 + rel)
    )


@pytest.fixture(scope="module")
def sim():
    s = cse1.Simulator()
    yield s
    s.close()


# --------------------------------------------------------------------------------------------
# (C.5): B_e
# --------------------------------------------------------------------------------------------


def test_thrust_configuration_is_the_moment_of_each_unit_force():
    np.testing.assert_allclose(thrust_configuration(), B_GEOM, atol=1e-15)
    layout = ThrusterLayout(vsp1=(-0.5, -0.12), vsp2=(-0.45, 0.08), bt=(0.41, 0.02))
    np.testing.assert_allclose(
        thrust_configuration(layout), _b_from_geometry((-0.5, -0.12), (-0.45, 0.08), (0.41, 0.02)), atol=1e-15
    )


def test_thrust_configuration_equals_the_mujoco_actuator_moments(sim):
    np.testing.assert_allclose(sim.thrust_matrix, thrust_configuration(), atol=1e-12)
    # and column by column from MuJoCo's generalised actuator force, at a turned pose
    psi = 2.1
    sim.reset(eta=(3.0, -1.0, psi))
    for k in range(5):
        sim.data.ctrl[:] = 0.0
        sim.data.ctrl[k] = 0.8
        mujoco.mj_forward(sim.model, sim.data)
        np.testing.assert_allclose(rotation(psi).T @ sim.data.qfrc_actuator, 0.8 * B_GEOM[:, k], atol=1e-12)
    sim.reset()


def test_printed_C5_moment_row_has_the_wrong_sign_under_the_x_forces(sim):
    """ERRATA (C.5): printed [y_VSP1, x_VSP1, y_VSP2, x_VSP2, x_BT]; MuJoCo says -y under F_x."""
    printed = np.array([VSP1[1], VSP1[0], VSP2[1], VSP2[0], BT[0]])
    row = thrust_configuration()[2]
    mj_row = sim.thrust_matrix[2]
    np.testing.assert_allclose(row, mj_row, atol=1e-12)
    np.testing.assert_allclose(row[[1, 3, 4]], printed[[1, 3, 4]])  # the y-force columns agree
    np.testing.assert_allclose(row[[0, 2]], -printed[[0, 2]])  # the x-force columns are negated
    assert printed[0] != 0.0 and np.sign(mj_row[0]) == -np.sign(printed[0])
    # forward thrust on the port VSP turns the boat to starboard (N > 0)
    assert mj_row[0] > 0


def test_thrust_configuration_rejects_a_bad_layout():
    with pytest.raises(ParameterError, match="layout"):
        thrust_configuration("CSEI")
    with pytest.raises(NonFiniteError, match="layout.bt"):
        thrust_configuration(ThrusterLayout(bt=(float("nan"), 0.0)))


# --------------------------------------------------------------------------------------------
# (C.1)-(C.2): the generalised inverse
# --------------------------------------------------------------------------------------------


def test_generalized_inverse_reproduces_tau_and_is_the_pseudoinverse():
    rng = np.random.default_rng(1)
    taus = rng.normal(size=(50, 3)) * [2.0, 3.0, 1.0]
    U = generalized_inverse(taus)
    assert U.shape == (50, 5)
    np.testing.assert_allclose(U @ B_GEOM.T, taus, atol=1e-12)
    np.testing.assert_allclose(U, taus @ np.linalg.pinv(B_GEOM).T, atol=1e-12)
    for tau, u in zip(taus[:5], U[:5]):
        lstsq = np.linalg.lstsq(B_GEOM, tau, rcond=None)[0]  # minimum-norm solution
        np.testing.assert_allclose(u, lstsq, atol=1e-12)
        np.testing.assert_allclose(generalized_inverse(tau), u, atol=1e-15)


def test_generalized_inverse_has_the_least_norm_of_all_solutions():
    tau = np.array([0.7, -0.4, 0.25])
    u = generalized_inverse(tau)
    Z = null_space(B_GEOM)  # (5, 2): B u is unchanged along these
    assert Z.shape == (5, 2)
    rng = np.random.default_rng(2)
    for z in rng.normal(size=(100, 2)):
        other = u + Z @ z
        np.testing.assert_allclose(B_GEOM @ other, tau, atol=1e-12)
        assert other @ other > u @ u
    assert abs(u @ Z[:, 0]) < 1e-12 and abs(u @ Z[:, 1]) < 1e-12  # u is orthogonal to the null space


def test_weighted_generalized_inverse_solves_the_lagrange_conditions():
    """min 1/2 u^T W u s.t. B u = tau  <=>  W u = B^T lambda, B u = tau (KKT system of (2.2.9))."""
    W = np.array([1.0, 1.0, 4.0, 4.0, 0.5])
    tau = np.array([0.3, 0.8, -0.2])
    K = np.block([[np.diag(W), -B_GEOM.T], [B_GEOM, np.zeros((3, 3))]])
    u_kkt = np.linalg.solve(K, np.concatenate([np.zeros(5), tau]))[:5]
    np.testing.assert_allclose(generalized_inverse(tau, W=W), u_kkt, atol=1e-12)
    np.testing.assert_allclose(generalized_inverse(tau, W=np.diag(W)), u_kkt, atol=1e-12)
    # a full SPD W
    rng = np.random.default_rng(3)
    A = rng.normal(size=(5, 5))
    Wf = A @ A.T + 5 * np.eye(5)
    K = np.block([[Wf, -B_GEOM.T], [B_GEOM, np.zeros((3, 3))]])
    u_kkt = np.linalg.solve(K, np.concatenate([np.zeros(5), tau]))[:5]
    np.testing.assert_allclose(generalized_inverse(tau, B_GEOM, Wf), u_kkt, atol=1e-12)


def test_weighted_inverse_by_hand():
    """Decoupled thrusters: X shared by two with weights 1 and 3 -> 3/4 and 1/4 (by hand)."""
    B = np.array([[1, 0, 1, 0, 0], [0, 1, 0, 1, 0], [0, 0, 0, 0, 2.0]])
    u = generalized_inverse((2.0, 1.0, 0.5), B, W=(1, 1, 3, 3, 1))
    np.testing.assert_allclose(u, [1.5, 0.75, 0.5, 0.25, 0.25], atol=1e-15)
    T = generalized_inverse_matrix(B, (1, 1, 3, 3, 1))
    np.testing.assert_allclose(B @ T, np.eye(3), atol=1e-15)


def test_generalized_inverse_rejects_bad_input():
    with pytest.raises(ShapeError, match="tau"):
        generalized_inverse((1.0, 2.0))
    with pytest.raises(ShapeError, match="tau"):
        generalized_inverse("1, 2, 3")
    with pytest.raises(NonFiniteError, match="tau"):
        generalized_inverse((1.0, float("nan"), 0.0))
    with pytest.raises(ShapeError, match="B_e"):
        generalized_inverse((1, 2, 3), np.ones((3, 4)))
    with pytest.raises(NonFiniteError, match="B_e"):
        generalized_inverse((1, 2, 3), np.full((3, 5), np.inf))
    with pytest.raises(ParameterError, match="rank"):
        generalized_inverse((1, 2, 3), np.vstack([B_GEOM[:2], B_GEOM[0]]))
    with pytest.raises(ParameterError, match="positive definite"):
        generalized_inverse((1, 2, 3), W=(1, 1, 0, 1, 1))
    with pytest.raises(ParameterError, match="symmetric"):
        generalized_inverse((1, 2, 3), W=np.eye(5) + np.triu(np.ones((5, 5)), 1))
    with pytest.raises(ShapeError, match="W"):
        generalized_inverse((1, 2, 3), W=(1, 1, 1))
    with pytest.raises(Cse1Error):
        generalized_inverse((1, 2, 3), W="identity")


# --------------------------------------------------------------------------------------------
# (C.3)-(C.4): VSP magnitudes and angles
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "ux, uy, alpha",
    [
        (1.0, 0.0, 0.0),  # ahead
        (0.0, 1.0, math.pi / 2),  # to starboard
        (-1.0, 0.0, math.pi),  # astern
        (0.0, -1.0, -math.pi / 2),  # to port
        (0.6, 0.8, math.atan(0.8 / 0.6)),  # first quadrant: ahead and to starboard
        (-0.6, 0.8, math.pi - math.atan(0.8 / 0.6)),
        (-0.6, -0.8, -math.pi + math.atan(0.8 / 0.6)),
        (0.6, -0.8, -math.atan(0.8 / 0.6)),
    ],
)
def test_vsp_angle_is_measured_from_ahead_towards_starboard(ux, uy, alpha):
    p = vsp_polar((ux, uy, 0.5 * ux, 0.5 * uy, 0.3))
    np.testing.assert_allclose(p, [math.hypot(ux, uy), alpha, 0.5 * math.hypot(ux, uy), alpha], atol=1e-15)
    np.testing.assert_allclose(vsp_cartesian(p, bt=0.3), [ux, uy, 0.5 * ux, 0.5 * uy, 0.3], atol=1e-15)


def test_vsp_polar_round_trip_in_all_quadrants():
    rng = np.random.default_rng(4)
    angles = np.concatenate([np.linspace(-math.pi, math.pi, 73)[1:], rng.uniform(-math.pi, math.pi, 200)])
    mags = rng.uniform(0.01, 1.03, size=(angles.size, 2))
    polar = np.stack([mags[:, 0], angles, mags[:, 1], np.roll(angles, 7)], axis=1)
    bt = rng.uniform(-2.6, 2.6, angles.size)
    u = vsp_cartesian(polar, bt)
    assert u.shape == (angles.size, 5)
    np.testing.assert_allclose(u[:, 4], bt)
    back = vsp_polar(u)
    np.testing.assert_allclose(back[:, [0, 2]], polar[:, [0, 2]], atol=1e-14)
    dang = np.angle(np.exp(1j * (back[:, [1, 3]] - polar[:, [1, 3]])))  # equal modulo 2 pi
    np.testing.assert_allclose(dang, 0.0, atol=1e-13)
    assert np.all(back[:, [1, 3]] > -math.pi) and np.all(back[:, [1, 3]] <= math.pi)
    for k in range(0, angles.size, 17):  # against math.atan2 directly
        assert back[k, 1] == pytest.approx(math.atan2(u[k, 1], u[k, 0]), abs=1e-15)
    np.testing.assert_allclose(vsp_cartesian(vsp_polar(u), u[:, 4]), u, atol=1e-14)


def test_vsp_polar_rejects_bad_input():
    with pytest.raises(ShapeError, match="u_e"):
        vsp_polar((1.0, 2.0, 3.0))
    with pytest.raises(NonFiniteError, match="u_e"):
        vsp_polar((1.0, np.nan, 0, 0, 0))
    with pytest.raises(ParameterError, match="magnitudes"):
        vsp_cartesian((-1.0, 0.0, 1.0, 0.0))
    with pytest.raises(ShapeError, match="polar"):
        vsp_cartesian((1.0, 0.0, 1.0))
    with pytest.raises(NonFiniteError):
        vsp_cartesian((1.0, np.inf, 1.0, 0.0))
    with pytest.raises(ShapeError, match="bt"):
        vsp_cartesian(np.ones((3, 4)), bt=(1.0, 2.0))


# --------------------------------------------------------------------------------------------
# the constrained allocator: references
# --------------------------------------------------------------------------------------------


def _objective(u, tau, q=Q_DEFAULT, w=(1.0, 1.0, 1.0)) -> float:
    """J(u) = 1/2 u^T W u + sum_j q_j |(B u - tau)_j| of docs/allocation.md."""
    W = np.array([w[0], w[0], w[1], w[1], w[2]])
    return 0.5 * u @ (W * u) + np.abs(B_GEOM @ u - tau) @ np.asarray(q)


def _dual_value(mu, tau, w=(1.0, 1.0, 1.0)) -> float:
    """tau^T mu - max_{u in C} (mu^T B u - 1/2 u^T W u), written out per thruster.

    For |mu_j| <= q_j this is a lower bound on J (weak duality), so J(u) - dual = 0 proves u
    optimal.
    """
    v = B_GEOM.T @ mu
    total = 0.0
    for blk, ww, rr in ((v[0:2], w[0], VSP_MAX), (v[2:4], w[1], VSP_MAX), (v[4:5], w[2], BT_MAX)):
        n = float(np.linalg.norm(blk))
        # max over |x| <= rr of n |x| - ww x^2 / 2
        x = min(n / ww, rr)
        total += n * x - 0.5 * ww * x * x
    return float(tau @ mu) - total


def _slsqp(tau, q=Q_DEFAULT, w=(1.0, 1.0, 1.0), starts=None):
    """scipy's SLSQP on the same problem with slacks t >= |B u - tau|, best of a few starts."""
    W = np.array([w[0], w[0], w[1], w[1], w[2]])
    qa = np.asarray(q, dtype=float)
    scale = qa.max()
    cons = [
        {
            "type": "ineq",
            "fun": lambda z: np.concatenate([z[5:] - (B_GEOM @ z[:5] - tau), z[5:] + (B_GEOM @ z[:5] - tau)]),
            "jac": lambda z: np.block([[-B_GEOM, np.eye(3)], [B_GEOM, np.eye(3)]]),
        },
        {
            "type": "ineq",
            "fun": lambda z: np.array(
                [
                    VSP_MAX**2 - z[0] ** 2 - z[1] ** 2,
                    VSP_MAX**2 - z[2] ** 2 - z[3] ** 2,
                    BT_MAX - z[4],
                    BT_MAX + z[4],
                ]
            ),
            "jac": lambda z: np.array(
                [
                    [-2 * z[0], -2 * z[1], 0, 0, 0, 0, 0, 0],
                    [0, 0, -2 * z[2], -2 * z[3], 0, 0, 0, 0],
                    [0, 0, 0, 0, -1, 0, 0, 0],
                    [0, 0, 0, 0, 1, 0, 0, 0],
                ]
            ),
        },
    ]
    best = None
    for u0 in starts if starts is not None else (np.zeros(5),):
        z0 = np.concatenate([u0, np.abs(B_GEOM @ u0 - tau) + 1e-3])
        res = minimize(
            lambda z: (0.5 * z[:5] @ (W * z[:5]) + qa @ z[5:]) / scale,
            z0,
            jac=lambda z: np.concatenate([W * z[:5], qa]) / scale,
            constraints=cons,
            method="SLSQP",
            options={"ftol": 1e-15, "maxiter": 2000},
        )
        u = res.x[:5]
        # scipy may end a hair outside the discs: pull it in (only lowers nothing, costs 1e-12)
        for i in (0, 2):
            n = math.hypot(u[i], u[i + 1])
            if n > VSP_MAX:
                u[i : i + 2] *= VSP_MAX / n
        u[4] = min(max(u[4], -BT_MAX), BT_MAX)
        if best is None or _objective(u, tau, q, w) < _objective(best, tau, q, w):
            best = u
    return best


def _max_along(row, fixed_rows, fixed_values):
    """max_{u in C} B[row] u  s.t.  B[fixed_rows] u = fixed_values (scipy SLSQP, several starts)."""
    cons = [
        {
            "type": "eq",
            "fun": lambda u: B_GEOM[fixed_rows] @ u - fixed_values,
            "jac": lambda u: B_GEOM[fixed_rows],
        },
        {
            "type": "ineq",
            "fun": lambda u: np.array(
                [VSP_MAX**2 - u[0] ** 2 - u[1] ** 2, VSP_MAX**2 - u[2] ** 2 - u[3] ** 2]
            ),
        },
    ]
    best = -np.inf
    for a in np.linspace(-math.pi, math.pi, 8, endpoint=False):
        u0 = np.array([math.cos(a), math.sin(a), math.cos(a + 1), math.sin(a + 1), 0.0]) * 0.5
        res = minimize(
            lambda u: -B_GEOM[row] @ u,
            u0,
            jac=lambda u: -B_GEOM[row],
            constraints=cons,
            bounds=[(None, None)] * 4 + [(-BT_MAX, BT_MAX)],
            method="SLSQP",
            options={"ftol": 1e-14, "maxiter": 1000},
        )
        if res.success and np.all(np.abs(B_GEOM[fixed_rows] @ res.x - fixed_values) < 1e-9):
            best = max(best, -res.fun)
    return best


# --------------------------------------------------------------------------------------------
# the constrained allocator: feasible demands
# --------------------------------------------------------------------------------------------


def test_feasible_tau_inside_the_limits_gives_the_generalised_inverse():
    rng = np.random.default_rng(5)
    n = 0
    for tau in rng.normal(size=(300, 3)) * [0.6, 0.8, 0.3]:
        u_gi = generalized_inverse(tau)
        if not _in_limits(u_gi):
            continue
        n += 1
        a = allocate(tau)
        assert isinstance(a, Allocation)
        assert a.feasible and a.converged and a.iterations == 0
        np.testing.assert_allclose(a.u, u_gi, atol=1e-15)
        np.testing.assert_allclose(a.tau_achieved, tau, atol=1e-14)
        np.testing.assert_allclose(a.residual, a.tau_achieved - a.tau, atol=1e-16)
        assert a.saturated == ()
    assert n > 200


def test_feasible_tau_beyond_the_generalised_inverse_is_exact_and_least_norm():
    """tau = B u for some u inside the limits, where (C.1) would exceed them."""
    rng = np.random.default_rng(6)
    checked = 0
    while checked < 30:
        ang = rng.uniform(-math.pi, math.pi, 2)
        m = rng.uniform(0.3, 0.97, 2)
        u_in = np.array(
            [
                m[0] * math.cos(ang[0]),
                m[0] * math.sin(ang[0]),
                m[1] * math.cos(ang[1]),
                m[1] * math.sin(ang[1]),
                rng.uniform(-0.97, 0.97) * BT_MAX,
            ]
        )
        tau = B_GEOM @ u_in
        if _in_limits(generalized_inverse(tau)):
            continue
        checked += 1
        a = allocate(tau)
        assert a.feasible and a.converged
        assert _in_limits(a.u)
        np.testing.assert_allclose(B_GEOM @ a.u, tau, atol=1e-12)
        assert a.saturated  # (C.1) was outside, so the least-norm answer sits on a limit
        # least norm among all commands in the limits that give tau: scipy on that problem
        cons = [
            {"type": "eq", "fun": lambda u, tau=tau: B_GEOM @ u - tau, "jac": lambda u: B_GEOM},
            {
                "type": "ineq",
                "fun": lambda u: np.array(
                    [VSP_MAX**2 - u[0] ** 2 - u[1] ** 2, VSP_MAX**2 - u[2] ** 2 - u[3] ** 2]
                ),
            },
        ]
        ref = minimize(
            lambda u: 0.5 * u @ u,
            u_in,
            jac=lambda u: u,
            constraints=cons,
            bounds=[(None, None)] * 4 + [(-BT_MAX, BT_MAX)],
            method="SLSQP",
            options={"ftol": 1e-13, "maxiter": 500},
        )
        assert np.allclose(B_GEOM @ ref.x, tau, atol=1e-8) and _in_limits(ref.x, rel=1e-8)
        assert a.u @ a.u <= ref.x @ ref.x + 1e-9
        np.testing.assert_allclose(a.u, ref.x, atol=1e-4)


def test_zero_tau_gives_zero_commands():
    a = allocate((0.0, 0.0, 0.0))
    assert a.feasible and a.iterations == 0
    np.testing.assert_array_equal(a.u, np.zeros(5))


# --------------------------------------------------------------------------------------------
# the constrained allocator: infeasible demands and priorities
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("N_d", [-1.2, -0.6, 0.0, 0.3, 0.9])
def test_infeasible_sway_keeps_the_yaw_moment_and_maximises_sway(N_d):
    tau = np.array([0.0, 6.0, N_d])  # far more side force than the thrusters have (4.689 N)
    a = allocate(tau)
    assert not a.feasible and a.converged
    assert _in_limits(a.u)
    assert a.residual[2] == pytest.approx(0.0, abs=1e-9)  # N kept exactly
    assert a.residual[1] < -1.0  # Y saturates
    y_max = _max_along(1, [2], [N_d])
    assert a.tau_achieved[1] == pytest.approx(y_max, rel=1e-6)  # ... as far as it can go
    assert {"vsp1", "vsp2"} <= set(a.saturated) <= set(THRUSTER_NAMES)


def test_infeasible_yaw_is_limited_to_the_largest_moment():
    n_max = VSP_MAX * (math.hypot(VSP1[0], VSP1[1]) + math.hypot(VSP2[0], VSP2[1])) + BT_MAX * BT[0]
    for sign in (1, -1):
        a = allocate((0.0, 0.0, sign * 5.0))
        assert not a.feasible
        assert _in_limits(a.u)
        # at the tip of the attainable set the boundary is round, so finite priority ratios
        # trade a sliver of N (~(q_Y/q_N)^2) for the Y that N_max brings along
        assert a.tau_achieved[2] == pytest.approx(sign * n_max, rel=1e-5)
        assert abs(a.tau_achieved[2]) < n_max
        # without priority (weights comparable to the norm term) much less N is kept
        flat = allocate((0.0, 0.0, sign * 5.0), params=AllocationParams(priority=(1.0, 1.0, 1.0)))
        assert abs(flat.tau_achieved[2]) < 0.5 * n_max


def test_surge_is_given_up_before_sway():
    """X demanded beyond what is left once Y is met: Y is kept, X is what remains."""
    tau = np.array([2.0, 3.0, 0.0])
    a = allocate(tau)
    assert not a.feasible
    assert a.residual[1] == pytest.approx(0.0, abs=1e-9) and a.residual[2] == pytest.approx(0.0, abs=1e-9)
    x_max = _max_along(0, [1, 2], [3.0, 0.0])
    assert a.tau_achieved[0] == pytest.approx(x_max, rel=1e-6)
    assert a.tau_achieved[0] < 2.0 - 0.1


def test_priority_order_is_configurable():
    x_first = AllocationParams(priority=(1e7, 1e5, 1e3))  # X over Y over N
    # (2, 3, 0): X and Y can both be had if N is given up, which X-first does
    a = allocate((2.0, 3.0, 0.0), params=x_first)
    np.testing.assert_allclose(a.residual[:2], 0.0, atol=1e-9)
    assert a.residual[2] > 0.1
    b = allocate((2.0, 3.0, 0.0))  # the default gives up X instead
    np.testing.assert_allclose(b.residual[1:], 0.0, atol=1e-9)
    assert b.residual[0] < -0.1
    # (2, 4, 0): X = 2 leaves too little for Y = 4 whatever N does: Y as large as X = 2 allows
    c = allocate((2.0, 4.0, 0.0), params=x_first)
    assert c.residual[0] == pytest.approx(0.0, abs=1e-9)
    assert c.residual[1] < -0.1
    assert c.tau_achieved[1] == pytest.approx(_max_along(1, [0], [2.0]), rel=1e-5)


def test_thruster_weights_shift_the_load():
    tau = (0.5, 0.6, 0.1)
    cheap_bt = allocate(tau, params=AllocationParams(thruster_weights=(1.0, 1.0, 0.1)))
    dear_bt = allocate(tau, params=AllocationParams(thruster_weights=(1.0, 1.0, 10.0)))
    assert cheap_bt.feasible and dear_bt.feasible
    assert abs(cheap_bt.u[4]) > abs(dear_bt.u[4]) + 0.01
    Wc, Wd = np.array([1, 1, 1, 1, 0.1]), np.array([1, 1, 1, 1, 10.0])
    assert cheap_bt.u @ (Wc * cheap_bt.u) < dear_bt.u @ (Wc * dear_bt.u)
    assert dear_bt.u @ (Wd * dear_bt.u) < cheap_bt.u @ (Wd * cheap_bt.u)
    np.testing.assert_allclose(cheap_bt.u, generalized_inverse(tau, W=Wc), atol=1e-14)
    np.testing.assert_allclose(dear_bt.u, generalized_inverse(tau, W=Wd), atol=1e-14)


def test_allocation_is_optimal_against_scipy_and_a_duality_certificate():
    """200 random tau (half infeasible): same objective as scipy's SLSQP, zero duality gap, KKT."""
    rng = np.random.default_rng(7)
    taus = rng.normal(size=(200, 3)) * [1.5, 2.0, 0.8] * rng.choice([0.3, 1.0, 3.0], size=(200, 1))
    rel = []
    n_infeasible = 0
    for tau in taus:
        a = allocate(tau)
        assert a.converged and _in_limits(a.u)
        n_infeasible += not a.feasible
        J = _objective(a.u, tau)
        # scipy from two starts that do not come from the allocator
        u_sp = _slsqp(tau, starts=(np.zeros(5), np.clip(generalized_inverse(tau), -1.0, 1.0)))
        J_sp = _objective(u_sp, tau)
        rel.append((J - J_sp) / J_sp if J_sp > 0 else J)
        assert J <= J_sp * (1 + 1e-6) + 1e-12
        # weak duality: any mu in the box bounds J from below; ours closes the gap
        mu = a.multipliers
        assert np.all(np.abs(mu) <= np.asarray(Q_DEFAULT) * (1 + 1e-15))
        # (a round-off residual of 1e-16 |mu| N costs q_N 1e-16 |mu| in J: allowed for)
        assert J - _dual_value(mu, tau) <= 1e-7 * max(J, 1.0) + 1e-14 * sum(Q_DEFAULT) * (
            1 + np.abs(tau).max()
        )
        _check_kkt(a, tau)
    rel = np.array(rel)
    assert n_infeasible > 50
    assert np.mean(np.abs(rel) <= 1e-6) >= 0.95  # scipy itself converges that well in most cases
    assert rel.max() <= 1e-6


def _check_kkt(a: Allocation, tau, q=Q_DEFAULT, w=(1.0, 1.0, 1.0), tol=1e-9):
    """Stationarity of J at u with the multipliers mu: for each thruster, v_i - w_i u_i = nu_i u_i with
    v = B^T mu, nu_i >= 0 and nu_i = 0 off the limit; mu_j = -q_j sign(r_j) where r_j != 0."""
    mu = np.asarray(a.multipliers)
    r = B_GEOM @ a.u - tau
    for j in range(3):
        if abs(r[j]) > 1e-9:
            assert mu[j] == pytest.approx(-q[j] * np.sign(r[j]), rel=1e-12)
    v = B_GEOM.T @ mu
    for (i0, i1), ww, lim in (((0, 2), w[0], VSP_MAX), ((2, 4), w[1], VSP_MAX), ((4, 5), w[2], BT_MAX)):
        ui, vi = a.u[i0:i1], v[i0:i1]
        g = vi - ww * ui  # = nu * ui
        scale = max(1.0, float(np.linalg.norm(vi)))
        if np.linalg.norm(ui) < lim * (1 - 1e-9):
            assert np.linalg.norm(g) <= tol * scale
        else:
            nu = float(g @ ui) / float(ui @ ui)
            assert nu >= -tol * scale
            assert np.linalg.norm(g - nu * ui) <= tol * scale


def test_moderate_weights_agree_with_scipy_closely():
    """With small weights the norm term matters in J; scipy and the allocator still agree."""
    q = (1.0, 3.0, 10.0)
    params = AllocationParams(priority=q)
    rng = np.random.default_rng(8)
    for tau in rng.normal(size=(40, 3)) * [1.5, 2.0, 0.8] * 2:
        a = allocate(tau, params=params)
        J = _objective(a.u, tau, q)
        J_sp = _objective(_slsqp(tau, q), tau, q)
        assert J <= J_sp * (1 + 1e-8) + 1e-12
        assert J == pytest.approx(J_sp, rel=1e-6)
        assert J - _dual_value(a.multipliers, tau) <= 1e-10 * max(J, 1.0)
        _check_kkt(a, tau, q)


def test_unequal_thruster_weights_are_optimal_too():
    w = (2.0, 0.5, 1.5)
    params = AllocationParams(thruster_weights=w)
    rng = np.random.default_rng(10)
    for tau in rng.normal(size=(40, 3)) * [1.5, 2.0, 0.8] * 1.5:
        a = allocate(tau, params=params)
        assert a.converged and _in_limits(a.u)
        J = _objective(a.u, tau, w=w)
        J_sp = _objective(
            _slsqp(tau, w=w, starts=(np.zeros(5), np.clip(generalized_inverse(tau), -1, 1))), tau, w=w
        )
        assert J <= J_sp * (1 + 1e-6) + 1e-12
        gap = J - _dual_value(a.multipliers, tau, w)
        assert gap <= 1e-7 * max(J, 1.0) + 1e-14 * sum(Q_DEFAULT) * (1 + np.abs(tau).max())
        _check_kkt(a, tau, w=w)


# --------------------------------------------------------------------------------------------
# robustness, input errors
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "tau",
    [
        (1e6, -1e8, 1e12),
        (1e300, 1e300, -1e300),
        (-1e300, 0.0, 0.0),
        (0.0, 0.0, 1e-300),
        (5e-324, -5e-324, 0.0),
    ],
)
def test_huge_and_tiny_tau_give_finite_commands_in_the_limits(tau):
    a = allocate(tau)
    assert np.all(np.isfinite(a.u)) and np.all(np.isfinite(a.multipliers)) and a.converged
    assert _in_limits(a.u)
    assert np.all(np.isfinite(a.tau_achieved))


def test_demands_beyond_any_thrust_give_the_same_commands():
    """Beyond 2 T_j the size of a demand does not matter (it is clamped; docs/allocation.md)."""
    base = np.array([30.0, -40.0, 20.0])
    a = allocate(base)
    for k in (10.0, 1e6, 1e200):
        np.testing.assert_allclose(allocate(base * k).u, a.u, atol=1e-12)
    # and (within the same signs) the demand on one axis only matters while it is attainable
    np.testing.assert_allclose(allocate((0.2, -40.0, 0.1)).u, allocate((0.2, -4e5, 0.1)).u, atol=1e-12)


def test_allocate_rejects_bad_input():
    with pytest.raises(ShapeError, match="tau"):
        allocate((1.0, 2.0))
    with pytest.raises(ShapeError, match="tau"):
        allocate("abc")
    with pytest.raises(NonFiniteError, match="tau"):
        allocate((float("nan"), 0.0, 0.0))
    with pytest.raises(NonFiniteError, match="tau"):
        allocate((0.0, float("inf"), 0.0))
    with pytest.raises(ParameterError, match="limits"):
        allocate((1, 0, 0), limits=(1.03, 2.629))
    with pytest.raises(ParameterError, match="params"):
        allocate((1, 0, 0), params={"priority": (1, 2, 3)})
    with pytest.raises(ParameterError, match="layout or B_e"):
        allocate((1, 0, 0), layout=ThrusterLayout(), B_e=B_GEOM)
    with pytest.raises(ShapeError, match="B_e"):
        allocate((1, 0, 0), B_e=np.ones(5))
    with pytest.raises(ShapeError, match="warm_start"):
        allocate((1, 0, 0), warm_start=(1.0, 2.0))
    with pytest.raises(NonFiniteError, match="warm_start"):
        allocate((3, 0, 0), warm_start=(1.0, 2.0, np.nan))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"priority": (1.0, 0.0, 1.0)}, "q_Y"),
        ({"priority": (1.0, 1.0, -3.0)}, "q_N"),
        ({"priority": (1.0, 1.0)}, "priority"),
        ({"priority": (1.0, float("nan"), 1.0)}, "q_Y"),
        ({"thruster_weights": (1.0, 1.0, 0.0)}, "w_BT"),
        ({"thruster_weights": "111"}, "thruster_weights"),
        ({"tol": 0.0}, "tol"),
        ({"tol": 0.1}, "tol"),
        ({"max_iter": 0}, "max_iter"),
        ({"max_iter": 2.5}, "max_iter"),
    ],
)
def test_allocation_params_reject_bad_values(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        AllocationParams(**kwargs)


def test_results_are_read_only():
    a = allocate((2.0, 3.0, 0.5))
    with pytest.raises(ValueError):
        a.u[0] = 1.0
    with pytest.raises(AttributeError):
        a.feasible = True


def test_many_random_demands_converge_inside_the_limits():
    rng = np.random.default_rng(9)
    taus = rng.normal(size=(3000, 3)) * [1.5, 2.0, 0.8] * 10 ** rng.uniform(-1, 1.5, size=(3000, 1))
    worst_exact = 0.0
    for tau in taus:
        a = allocate(tau)
        assert a.converged and a.iterations <= 30
        assert _in_limits(a.u)
        exact = np.abs(a.residual[np.abs(a.multipliers) < np.asarray(Q_DEFAULT)])
        worst_exact = max(worst_exact, float(exact.max()) if exact.size else 0.0)
    assert worst_exact < 1e-8  # rows that are not given up are reproduced


def test_other_limits_and_layouts():
    lim = ThrusterLimits(vsp_max=0.5, bt_max=0.8)
    layout = ThrusterLayout(vsp1=(-0.5, -0.1), vsp2=(-0.5, 0.1), bt=(0.45, 0.0))
    B = _b_from_geometry((-0.5, -0.1), (-0.5, 0.1), (0.45, 0.0))
    for tau in [(0.3, 0.2, 0.05), (0.9, 0.6, 0.1), (0.0, 3.0, 0.2)]:
        a = allocate(tau, lim, layout)
        b = allocate(tau, lim, B_e=B)
        np.testing.assert_allclose(a.u, b.u, atol=1e-14)
        assert _in_limits(a.u, 0.5, 0.8)
        np.testing.assert_allclose(a.tau_achieved, B @ a.u, atol=1e-14)
        if a.feasible:
            np.testing.assert_allclose(B @ a.u, tau, atol=1e-12)


# --------------------------------------------------------------------------------------------
# the Allocator (warm start)
# --------------------------------------------------------------------------------------------


def test_allocator_warm_start_gives_the_same_answers_in_fewer_iterations():
    t = np.linspace(0.0, 20.0, 801)  # 40 Hz samples of a demand that sweeps into saturation
    taus = np.stack([2.2 * np.sin(0.3 * t), 5.0 * np.sin(0.2 * t + 1.0), 1.5 * np.cos(0.25 * t)], axis=1)
    warm = Allocator()
    cold_iters = warm_iters = 0
    for tau in taus:
        aw = warm(tau)
        ac = allocate(tau)
        np.testing.assert_allclose(aw.u, ac.u, atol=1e-9)
        assert aw.feasible == ac.feasible
        cold_iters += ac.iterations
        warm_iters += aw.iterations
    assert warm_iters < 0.7 * cold_iters
    warm.reset()
    np.testing.assert_allclose(warm(taus[5]).u, allocate(taus[5]).u, atol=1e-12)
    np.testing.assert_allclose(Allocator(warm=False)(taus[300]).u, allocate(taus[300]).u, atol=0)


def test_allocator_uses_the_simulators_thrust_matrix(sim):
    alloc = Allocator(limits=sim.limits, B_e=sim.thrust_matrix)
    np.testing.assert_allclose(alloc.thrust_matrix, thrust_configuration(), atol=1e-12)
    with pytest.raises(ShapeError, match="tau"):
        alloc((1.0, 2.0, 3.0, 4.0))


# --------------------------------------------------------------------------------------------
# end to end on the MuJoCo physics
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "tau",
    [(0.4, 0.1, 0.05), (1.5, -1.0, 0.6), (0.0, 6.0, 0.3), (3.0, 3.0, -1.5), (-2.0, 0.5, 2.5)],
)
def test_allocation_applied_to_the_mujoco_model_gives_tau_achieved(sim, tau):
    a = allocate(tau, sim.limits, B_e=sim.thrust_matrix)
    # the simulator's own saturation leaves the allocation untouched
    sim.reset(eta=(1.0, -2.0, 0.9), nu=(0.15, 0.02, 0.05))
    sim.step(u=a.u)
    np.testing.assert_allclose(sim.u, a.u, atol=1e-12)
    np.testing.assert_allclose(sim.tau, a.tau_achieved, atol=1e-12)
    # MuJoCo's generalised actuator force, rotated into {b}, is tau_achieved
    psi = sim.eta[2]
    sim.data.ctrl[:] = a.u
    mujoco.mj_forward(sim.model, sim.data)
    np.testing.assert_allclose(rotation(psi).T @ sim.data.qfrc_actuator, a.tau_achieved, atol=1e-12)
    # and the boat accelerates as under the body force tau_achieved
    np.testing.assert_allclose(sim.acceleration(u=a.u), sim.acceleration(tau=a.tau_achieved), atol=1e-10)
    if a.feasible:
        np.testing.assert_allclose(sim.acceleration(u=a.u), sim.acceleration(tau=tau), atol=1e-10)
    sim.reset()


def test_axis_limits_are_the_reach_along_each_axis():
    from cse1.control.allocation import Allocator

    X, Y, N = Allocator().axis_limits()
    # surge: both VSPs fully forward (2 x 1.03 N); the bow thruster cannot help
    assert X == pytest.approx(2.06, abs=1e-6)
    # every achieved component stays within the reach, and the reach is achieved
    alloc = Allocator()
    for j, lim in enumerate((X, Y, N)):
        for sign in (1.0, -1.0):
            t = np.zeros(3)
            t[j] = sign * 50.0
            a = alloc(t)
            assert abs(a.tau_achieved[j]) == pytest.approx(lim, rel=1e-6)
            t[j] = sign * 0.999 * lim  # just inside: reached exactly (N with the side force given up first)
            if j < 2:
                assert alloc(t).feasible
    # a yaw moment beyond the moment arms of the VSPs and the BT is impossible: N_max <= sum |arm| x thrust
    B = alloc.thrust_matrix
    assert N <= np.abs(B[2]) @ np.array([1.03, 1.03, 1.03, 1.03, 2.629]) + 1e-9
