"""The BINN guidance map (cse1.guidance.binn): shunting model (4.1.1), landscape (4.2.1), dynamics.

Independent truth only: weights worked out by hand and from cell centres (the grid convention),
dense weight matrices built here cell by cell, (4.1.1) integrated by scipy's solve_ivp and
solved by fsolve, the printed and the corrected (4.2.1) written out here from the thesis, and
properties that follow from the equations (bounds, monotonicity in the obstacles, symmetry,
descent to the target). No timing asserts: the 256 x 256 case only has to finish.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from cse1.errors import Cse1Error, InputError, ParameterError, ShapeError
from cse1.guidance import binn
from cse1.guidance.binn import (
    BINN,
    BINNConvergenceError,
    BINNParams,
    euler_step,
    external_input,
    lateral_input,
    minimisation_rhs,
    shunting_rhs,
    weight_kernel,
)

# --------------------------------------------------------------------------------------------
# independent helpers
# --------------------------------------------------------------------------------------------


def dense_weights(shape, cell, mu, r0) -> np.ndarray:
    """W[a, b] = mu / d_ab for 0 < d_ab < r0, d the infinity-norm distance of the cell centres [m].

    Built cell by cell from the grid convention: cell (i, j) is centred at ((i+½)dX, (j+½)dY).
    """
    nx, ny = shape
    dX, dY = cell
    centres = [((i + 0.5) * dX, (j + 0.5) * dY) for i in range(nx) for j in range(ny)]
    n = nx * ny
    W = np.zeros((n, n))
    for a in range(n):
        for b in range(n):
            d = max(abs(centres[a][0] - centres[b][0]), abs(centres[a][1] - centres[b][1]))
            if 0 < d < r0:
                W[a, b] = mu / d
    return W


def inputs(shape, obstacles, target, kappa) -> np.ndarray:
    """I of (4.1.2): +kappa at the target, -kappa at obstacles, 0 otherwise (flattened)."""
    I = np.zeros(shape)
    I[obstacles] = -kappa
    I[target] = kappa
    return I.ravel()


def rhs_4_1_1(x, I, W, p: BINNParams) -> np.ndarray:
    """(4.1.1) on flattened arrays, written out from the thesis."""
    pos = lambda a: np.maximum(a, 0.0)
    neg = lambda a: np.maximum(-a, 0.0)
    return -p.A * x + (p.B - x) * (pos(I) + W @ pos(x)) - (p.D + x) * neg(I)


def rhs_4_2_1_printed(z, J, W, p: BINNParams) -> np.ndarray:
    """(4.2.1) exactly as printed: -Az - (D+z)([J]+ + sum w [z]+) + (B-z)[J]-, J of (4.2.2)."""
    pos = lambda a: np.maximum(a, 0.0)
    neg = lambda a: np.maximum(-a, 0.0)
    return -p.A * z - (p.D + z) * (pos(J) + W @ pos(z)) + (p.B - z) * neg(J)


def rhs_4_2_1_corrected(z, J, W, p: BINNParams) -> np.ndarray:
    """ERRATA's form: -Az - (B+z)([J]- + sum w [z]-) + (D-z)[J]+."""
    pos = lambda a: np.maximum(a, 0.0)
    neg = lambda a: np.maximum(-a, 0.0)
    return -p.A * z - (p.B + z) * (neg(J) + W @ neg(z)) + (p.D - z) * pos(J)


def integrate(rhs, x0, T, *args) -> np.ndarray:
    sol = solve_ivp(lambda t, y: rhs(y, *args), (0.0, T), x0, method="LSODA", rtol=1e-11, atol=1e-13)
    assert sol.success, sol.message
    return sol.y[:, -1]


def strictly_lower_neighbour(z, obstacles, cell_i, cell_j) -> bool:
    nx, ny = z.shape
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            a, b = cell_i + di, cell_j + dj
            if (di or dj) and 0 <= a < nx and 0 <= b < ny and not obstacles[a, b] and z[a, b] < z[cell_i, cell_j]:
                return True
    return False


def descend(z, obstacles, start, max_steps=10_000):
    """Steepest descent over the 8 neighbours (the minimisation form of (4.1.5)); the end cell."""
    nx, ny = z.shape
    c = start
    for _ in range(max_steps):
        i, j = c
        best = c
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if (di or dj) and 0 <= a < nx and 0 <= b < ny and not obstacles[a, b] and z[a, b] < z[best]:
                    best = (a, b)
        if best == c:
            return c
        c = best
    return c


def thesis_like_map(n=14):
    """A 14 x 14 map of 3 m cells (42 x 42 m like the thesis' workspace): a block, a wall, a single cell."""
    obs = np.zeros((n, n), bool)
    obs[3:6, 3:6] = True
    obs[8:10, 7:12] = True
    obs[2, 10] = True
    return obs


TARGET = (13, 0)   # (40.5, 1.5) m, the thesis' target
START = (0, 13)    # (1.5, 40.5) m, the thesis' start


# --------------------------------------------------------------------------------------------
# weights (4.1.3)-(4.1.4) with the infinity norm (4.2.4)
# --------------------------------------------------------------------------------------------


def test_kernel_on_the_thesis_grid_is_the_8_neighbours_by_hand():
    K = weight_kernel(3.0, 3.0, 10.0, 6.0)   # Table 4.2.1: r0 = 2 max(dX, dY) = 6 m
    want = np.full((3, 3), 10.0 / 3.0)
    want[1, 1] = 0.0
    assert K.shape == (3, 3)
    np.testing.assert_allclose(K, want, rtol=1e-15)
    # diagonals weigh like the axis neighbours: the infinity norm, not the Euclidean (mu/(3 sqrt 2))
    assert K[0, 0] == K[0, 1] == K[1, 0]


def test_kernel_with_unequal_cells_uses_metres_and_the_infinity_norm():
    # dX = 3 m (North), dY = 1 m (East), r0 = 6 m: |p| <= 1 (3 m), |q| <= 5 (5 m < 6 m)
    K = weight_kernel(3.0, 1.0, 1.0, 6.0)
    assert K.shape == (3, 11)
    c = (1, 5)
    by_hand = {  # offset (p, q): d = max(3|p|, |q|)
        (0, 1): 1.0, (0, 2): 1 / 2, (0, 3): 1 / 3, (0, 4): 1 / 4, (0, 5): 1 / 5,
        (1, 0): 1 / 3, (1, 1): 1 / 3, (1, 3): 1 / 3, (1, 4): 1 / 4, (1, 5): 1 / 5, (-1, -5): 1 / 5,
        (0, 0): 0.0,
    }
    for (p, q), w in by_hand.items():
        assert K[c[0] + p, c[1] + q] == pytest.approx(w, rel=1e-14), (p, q)
    np.testing.assert_array_equal(K, K[::-1, ::-1])     # symmetric: w_ij = w_ji
    # transposing the cell swaps the kernel's axes
    np.testing.assert_allclose(weight_kernel(1.0, 3.0, 1.0, 6.0), K.T)


def test_kernel_cut_off_is_strict_and_round_off_safe():
    assert weight_kernel(3.0, 3.0, 1.0, 6.0).shape == (3, 3)           # d = r0 = 6 m: outside
    K = weight_kernel(3.0, 3.0, 1.0, 6.001)                            # now the second ring is in
    assert K.shape == (5, 5) and K[0, 0] == pytest.approx(1 / 6) and K[1, 1] == pytest.approx(1 / 3)
    assert weight_kernel(0.1, 0.1, 1.0, 0.2).shape == (3, 3)           # 2 * 0.1 = 0.2: outside
    assert weight_kernel(0.1, 0.1, 1.0, 0.3).shape == (5, 5)           # 3 * 0.1 = 0.30000000000000004
    K = weight_kernel(1.5, 3.0, 1.0, 3.0)                              # only the North-South neighbours
    np.testing.assert_allclose(K, [[1 / 1.5], [0.0], [1 / 1.5]])
    K = weight_kernel(3.0, 1.5, 2.0, 6.0)    # 2 * 1.5 m = 3 m: the same ring as 1 * 3 m
    assert K.shape == (3, 7)
    assert K[2, 3] == pytest.approx(2 / 3) and K[1, 5] == pytest.approx(2 / 3) and K[2, 5] == pytest.approx(2 / 3)
    assert K[1, 6] == pytest.approx(2 / 4.5)


def test_binn_kernel_matches_the_dense_matrix_from_cell_centres():
    for cell, r0 in (((3.0, 3.0), None), ((3.0, 2.0), None), ((2.0, 3.0), 7.0), ((1.5, 3.0), 3.5)):
        p = BINNParams(mu=1.3, r0=r0)
        shape = (6, 7)
        net = BINN(shape, cell=cell, params=p)
        assert net.r0 == (r0 if r0 is not None else 2 * max(cell))
        W = dense_weights(shape, cell, 1.3, net.r0)
        x = np.random.default_rng(3).normal(size=shape)
        want = (W @ np.maximum(x.ravel(), 0.0)).reshape(shape)
        np.testing.assert_allclose(lateral_input(x, net.kernel), want, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(net._lat(x), want, rtol=1e-12, atol=1e-13)  # the fast path


# --------------------------------------------------------------------------------------------
# the equations: (4.1.1), its steady state, and the minimisation form (4.2.1)
# --------------------------------------------------------------------------------------------


def test_rhs_and_euler_step_are_4_1_1():
    rng = np.random.default_rng(5)
    shape, cell = (5, 6), (3.0, 2.0)
    p = BINNParams(mu=2.0)
    net = BINN(shape, cell=cell, params=p)
    W = dense_weights(shape, cell, 2.0, net.r0)
    obs = np.zeros(shape, bool)
    obs[1, 2:4] = True
    I = net.inputs(obs, (4, 0))
    np.testing.assert_array_equal(I.ravel(), inputs(shape, obs, (4, 0), p.kappa))
    np.testing.assert_array_equal(external_input(obs, (4, 0), p.kappa), I)
    x = rng.uniform(-1, 1, shape)
    want = rhs_4_1_1(x.ravel(), I.ravel(), W, p).reshape(shape)
    np.testing.assert_allclose(shunting_rhs(x, I, net.kernel, p), want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(euler_step(x, I, net.kernel, p, 0.01), x + 0.01 * want, rtol=1e-12, atol=1e-12)


def _tiny_case():
    shape, cell = (4, 5), (3.0, 2.0)
    obs = np.zeros(shape, bool)
    obs[1, 1:4] = True
    obs[2, 3] = True
    return shape, cell, obs, (3, 0)


@pytest.mark.parametrize("params", [BINNParams(), BINNParams(mu=2.5, kappa=50.0), BINNParams.thesis()],
                         ids=["default", "mu2.5_kappa50", "thesis"])
def test_steady_state_is_minus_the_fixed_point_of_4_1_1(params):
    """z = -x*, x* the equilibrium of (4.1.1): solve_ivp from rest, and fsolve from there."""
    shape, cell, obs, target = _tiny_case()
    net = BINN(shape, cell=cell, params=params)
    W = dense_weights(shape, cell, params.mu, net.r0)
    I = inputs(shape, obs, target, params.kappa)
    x_ivp = integrate(rhs_4_1_1, np.zeros(I.size), 60.0, I, W, params)
    x_fs = fsolve(rhs_4_1_1, x_ivp, args=(I, W, params), xtol=1e-14)
    assert np.abs(rhs_4_1_1(x_fs, I, W, params)).max() < 1e-11
    z = net.steady_state(obs, target)
    assert z.shape == shape
    np.testing.assert_allclose(z.ravel(), -x_fs, rtol=0, atol=1e-9)
    np.testing.assert_allclose(z.ravel(), -x_ivp, rtol=0, atol=1e-8)
    np.testing.assert_array_equal(net.landscape, z)
    np.testing.assert_array_equal(net.activity, -z)
    assert net.state is not None and net.iterations > 0


def test_landscape_is_the_fixed_point_of_corrected_4_2_1_and_not_of_the_printed_one():
    p = BINNParams()
    shape, cell, obs, target = _tiny_case()
    net = BINN(shape, cell=cell, params=p)
    W = dense_weights(shape, cell, p.mu, net.r0)
    J = -inputs(shape, obs, target, p.kappa)      # (4.2.2): +kappa at obstacles, -kappa at the target
    z = net.steady_state(obs, target).ravel()
    # the corrected (4.2.1), written out here, vanishes at z; so does cse1's minimisation_rhs
    assert np.abs(rhs_4_2_1_corrected(z, J, W, p)).max() < 1e-8
    assert np.abs(minimisation_rhs(z.reshape(shape), J.reshape(shape), net.kernel, p)).max() < 1e-8
    # and integrating it from rest lands on z
    z_ivp = integrate(rhs_4_2_1_corrected, np.zeros(J.size), 60.0, J, W, p)
    np.testing.assert_allclose(z_ivp, z, atol=1e-8)
    # the exact negation, on random states and inputs
    rng = np.random.default_rng(2)
    for _ in range(5):
        zz, JJ = rng.uniform(-1, 1, shape), rng.choice([-10.0, 0.0, 10.0], shape)
        np.testing.assert_allclose(minimisation_rhs(zz, JJ, net.kernel, p),
                                   -shunting_rhs(-zz, -JJ, net.kernel, p), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(minimisation_rhs(zz, JJ, net.kernel, p).ravel(),
                                   rhs_4_2_1_corrected(zz.ravel(), JJ.ravel(), W, p), rtol=1e-12, atol=1e-12)
    # (4.2.1) as printed: obstacles settle NEGATIVE and the target positive (the erratum)
    z_printed = integrate(rhs_4_2_1_printed, np.zeros(J.size), 60.0, J, W, p)
    o, t = obs.ravel(), np.ravel_multi_index(target, shape)
    assert np.all(z_printed[o] < -0.4) and z_printed[t] > 0.4
    assert np.all(z[o] > 0.4) and z[t] < -0.4


# --------------------------------------------------------------------------------------------
# the landscape with sound parameters (the defaults)
# --------------------------------------------------------------------------------------------


def test_default_landscape_target_global_minimum_obstacles_positive_free_negative():
    obs = thesis_like_map()
    net = BINN(obs.shape, cell=(3.0, 3.0))
    assert net.sound and net.loop_gain == pytest.approx(8 * (1 / 3) / 10)
    z = net.steady_state(obs, TARGET)
    p = net.params
    free = ~obs
    free[TARGET] = False
    assert z[TARGET] < z[free].min()                                        # the global minimum
    assert z[TARGET] < -p.B * p.kappa / (p.A + p.kappa) + 1e-12             # at least the local input's
    assert np.all(z[obs] > 0) and np.all(z[obs] <= p.D)                     # z > 0 marks obstacles (4.2.6)
    assert np.all(z[free] < 0) and np.all(z >= -p.B)                        # free water below zero
    assert np.all(z[obs] > z[free].max())


def test_default_landscape_no_spurious_minima_and_descent_reaches_the_target():
    obs = thesis_like_map()
    z = BINN(obs.shape, cell=(3.0, 3.0)).steady_state(obs, TARGET)
    for i, j in np.argwhere(~obs):
        if (i, j) != TARGET:
            assert strictly_lower_neighbour(z, obs, i, j), f"free cell {(i, j)} is a local minimum"
            assert descend(z, obs, (i, j)) == TARGET
    assert descend(z, obs, START) == TARGET


def test_activity_rises_towards_obstacles_and_away_from_the_target():
    n = 12
    net = BINN((n, n), cell=(3.0, 3.0))
    empty = np.zeros((n, n), bool)
    z0 = net.steady_state(empty, (6, 0))
    # in open water z increases strictly with the distance from the target (along its row)
    assert np.all(np.diff(z0[6, :]) > 0)
    # adding an obstacle raises z everywhere (fewer excitatory neighbours), most next to it
    obs = empty.copy()
    obs[6, 4] = True
    z1 = net.steady_state(obs, (6, 0))
    assert np.all(z1 >= z0 - 1e-15)
    free = ~obs
    assert np.all(z1[free][(z1 - z0)[free] > 0] < 0)   # still free water
    assert (z1 - z0)[6, 5] > 0 and (z1 - z0)[5, 5] > 0  # the lee side of the obstacle rises
    rise = z1 - z0
    assert rise[6, 5] > rise[6, 8]                      # more near the obstacle than far from it


def test_axes_follow_the_grid_convention_with_unequal_cells():
    """Transposing the map and swapping dX, dY transposes the landscape (x North, y East)."""
    obs = thesis_like_map()[:, :11]
    a = BINN(obs.shape, cell=(3.0, 2.0)).steady_state(obs, (13, 0))
    b = BINN(obs.T.shape, cell=(2.0, 3.0)).steady_state(obs.T.copy(), (0, 13))
    np.testing.assert_allclose(b, a.T, rtol=1e-12, atol=1e-15)
    c = BINN(obs.shape, cell=(2.0, 3.0)).steady_state(obs, (13, 0))
    assert not np.allclose(c, a)                       # dX and dY are not interchangeable


# --------------------------------------------------------------------------------------------
# the thesis' values (Table 4.2.1) on the 3 m grid: saturation
# --------------------------------------------------------------------------------------------


def test_thesis_params_are_table_4_2_1():
    t = BINNParams.thesis()
    assert (t.A, t.B, t.D, t.mu, t.kappa, t.r0, t.eps_ss) == (10.0, 1.0, 1.0, 10.0, 10.0, None, 1e-10)
    d = BINNParams()
    assert (d.A, d.B, d.D, d.kappa, d.r0, d.eps_ss) == (10.0, 1.0, 1.0, 10.0, None, 1e-10) and d.mu == 1.0
    assert BINN((4, 4), cell=(3.0, 3.0), params=t).r0 == 6.0


def test_thesis_params_saturate_free_space_on_the_3m_grid():
    obs = thesis_like_map()
    net = BINN(obs.shape, cell=(3.0, 3.0), params=BINNParams.thesis())
    assert net.loop_gain == pytest.approx(80 / 30) and not net.sound
    z = net.steady_state(obs, TARGET)
    free = ~obs
    free[TARGET] = False
    # free water saturates: x = B S/(A + S) with S = sum w x gives x = B - A / sum w = 0.625 in the
    # interior, as far from the target as near it (empty 30 x 30 map, target in a corner)
    sat = 1.0 - 10.0 / (80.0 / 3.0)
    z_open = BINN((30, 30), cell=(3.0, 3.0), params=BINNParams.thesis()).steady_state(np.zeros((30, 30), bool), (29, 0))
    assert z_open[15, 15] == pytest.approx(-sat, abs=1e-6) and z_open[2, 27] == pytest.approx(-sat, abs=0.01)
    assert z_open[29, 0] > z_open.min()
    assert np.abs(z[free] + sat).min() < 0.01
    # the target (a corner cell, 3 neighbours) is not the global minimum any more
    assert z[TARGET] > z[free].min()
    # obstacles no longer read as obstructed (z > 0, 4.2.6): the single cell settles at z < 0
    assert z[2, 10] < 0 and z[2, 10] == pytest.approx(-0.154, abs=0.01)
    # and steepest descent from the thesis' start gets stuck on the plateau
    assert descend(z, obs, START) != TARGET


def test_thesis_params_have_more_than_one_equilibrium():
    """A walled-in pocket holds self-sustained activity (from a warm start) or none (from rest)."""
    n = 14
    obs = np.zeros((n, n), bool)
    obs[2:9, 2] = obs[2:9, 8] = obs[2, 2:9] = obs[8, 2:9] = True
    opened = obs.copy()
    opened[8, 5] = False
    net = BINN((n, n), cell=(3.0, 3.0), params=BINNParams.thesis())
    net.steady_state(opened, TARGET)
    warm = net.steady_state(obs, TARGET, warm_start=True)
    cold = net.steady_state(obs, TARGET)
    assert warm[5, 5] < -0.5 and cold[5, 5] == 0.0
    # the default parameters have one equilibrium: warm and cold agree
    net = BINN((n, n), cell=(3.0, 3.0))
    net.steady_state(opened, TARGET)
    np.testing.assert_allclose(net.steady_state(obs, TARGET, warm_start=True), net.steady_state(obs, TARGET), atol=1e-9)


def test_cold_start_is_the_equilibrium_the_network_reaches_from_rest():
    shape, cell, obs, target = _tiny_case()
    for p in (BINNParams(), BINNParams.thesis()):
        a = BINN(shape, cell=cell, params=p)
        z_rest = a.evolve(obs, target, 8.0, dt=0.02)
        z_cold = BINN(shape, cell=cell, params=p).steady_state(obs, target)
        np.testing.assert_allclose(z_rest, z_cold, atol=1e-8)


# --------------------------------------------------------------------------------------------
# the dynamic map
# --------------------------------------------------------------------------------------------


def test_evolve_matches_solve_ivp_and_is_second_order():
    shape, cell, obs, target = _tiny_case()
    p = BINNParams(mu=2.0)
    W = dense_weights(shape, cell, p.mu, BINN(shape, cell=cell, params=p).r0)
    I = inputs(shape, obs, target, p.kappa)
    x_true = integrate(rhs_4_1_1, np.zeros(I.size), 0.3, I, W, p)
    errs = []
    for dt in (0.02, 0.01, 0.005):
        net = BINN(shape, cell=cell, params=p)
        z = net.evolve(obs, target, 0.3, dt=dt)
        errs.append(np.abs(-z.ravel() - x_true).max())
        assert net.time == pytest.approx(0.3)
    assert errs[0] < 5e-4
    assert 3.0 < errs[0] / errs[1] < 5.0 and 3.0 < errs[1] / errs[2] < 5.0   # second order
    net = BINN(shape, cell=cell, params=p)
    assert np.abs(-net.evolve(obs, target, 0.3).ravel() - x_true).max() < 1e-4   # the default dt


def test_evolve_stays_in_bounds_with_huge_steps():
    shape, cell, obs, target = _tiny_case()
    p = BINNParams(kappa=1e4)
    net = BINN(shape, cell=cell, params=p)
    z = net.evolve(obs, target, 5.0, dt=5.0)
    assert np.all(np.isfinite(z)) and np.all(z >= -p.B) and np.all(z <= p.D)
    np.testing.assert_allclose(net.evolve(obs, target, 20.0, dt=1.0),
                               BINN(shape, cell=cell, params=p).steady_state(obs, target), atol=1e-8)


def test_moving_obstacle_warm_start_and_partway_evolution():
    n = 14
    net = BINN((n, n), cell=(3.0, 3.0))
    obs1 = np.zeros((n, n), bool)
    obs1[6:8, 3:5] = True              # a "target ship" ...
    obs2 = np.roll(obs1, 2, axis=1)    # ... two cells further East
    z1 = net.steady_state(obs1, TARGET)
    z2 = BINN((n, n), cell=(3.0, 3.0)).steady_state(obs2, TARGET)
    gap0 = np.abs(z1 - z2).max()
    assert gap0 > 0.5
    # a short evolution moves the landscape partway
    z_short = net.evolve(obs2, TARGET, 0.02)
    gap_short = np.abs(z_short - z2).max()
    assert 0.01 * gap0 < gap_short < 0.9 * gap0
    # the moved ship's new cells already read obstructed, the cells it left are turning free
    assert np.all(z_short[obs2 & ~obs1] > 0)
    # longer: converges to the new steady state
    z_long = net.evolve(obs2, TARGET, 3.0)
    assert np.abs(z_long - z2).max() < 1e-9
    assert net.time == pytest.approx(3.02)
    # and a warm-started steady state equals the cold one
    net.steady_state(obs1, TARGET)
    np.testing.assert_allclose(net.steady_state(obs2, TARGET, warm_start=True), z2, atol=1e-9)
    assert net.time == 0.0
    net.reset()
    assert net.state is None and net.landscape is None
    np.testing.assert_array_equal(net.evolve(obs2, TARGET, 0.0), np.zeros((n, n)))


# --------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------


def test_bad_map_inputs_raise_clear_errors():
    net = BINN((5, 6), cell=(3.0, 3.0))
    obs = np.zeros((5, 6), bool)
    obs[2, 3] = True
    with pytest.raises(InputError, match=r"\(2, 3\) is inside an obstacle"):
        net.steady_state(obs, (2, 3))
    for bad in ((5, 0), (0, 6), (-1, 0), (0, -1)):
        with pytest.raises(InputError, match="outside the grid"):
            net.steady_state(obs, bad)
    for bad in ((1.5, 2.0), (True, 0), "ab", 3, (1, 2, 3), None):
        with pytest.raises(InputError, match="target"):
            net.steady_state(obs, bad)
    with pytest.raises(ShapeError, match=r"shape \(5, 6\), got \(6, 5\)"):
        net.steady_state(obs.T, (0, 0))
    with pytest.raises(ShapeError, match="2-D"):
        net.steady_state(np.zeros(30, bool), (0, 0))
    with pytest.raises(ParameterError, match="boolean.*int"):
        net.steady_state(obs.astype(int), (0, 0))
    with pytest.raises(ParameterError, match="max_iter"):
        net.steady_state(obs, (0, 0), max_iter=0)
    with pytest.raises(ParameterError, match="T must be >= 0"):
        net.evolve(obs, (0, 0), -1.0)
    with pytest.raises(ParameterError, match="dt must be positive"):
        net.evolve(obs, (0, 0), 1.0, dt=0.0)
    with pytest.raises(ParameterError, match="1e6"):
        net.evolve(obs, (0, 0), 1e9)
    with pytest.raises(BINNConvergenceError, match="did not converge in 2 iterations"):
        BINN((5, 6), cell=(3.0, 3.0), params=BINNParams.thesis()).steady_state(obs, (0, 0), max_iter=2)
    assert issubclass(BINNConvergenceError, Cse1Error)


@pytest.mark.parametrize("kwargs, match", [
    ({"shape": (0, 4)}, "positive integers"),
    ({"shape": (4.0, 4)}, "positive integers"),
    ({"shape": 4}, "pair"),
    ({"cell": (0.0, 3.0)}, r"cell\[0\] \(dX\) must be positive"),
    ({"cell": (3.0, -1.0)}, r"cell\[1\] \(dY\) must be positive"),
    ({"cell": (3.0, math.nan)}, "finite"),
    ({"cell": ("3", 3.0)}, "number"),
    ({"cell": 3.0}, "pair"),
    ({"params": {"A": 10}}, "BINNParams"),
    ({"params": BINNParams(r0=2.0)}, "connects no neighbours"),
])
def test_bad_construction_raises(kwargs, match):
    args = {"shape": (4, 4), "cell": (3.0, 3.0), "params": None} | kwargs
    with pytest.raises(Cse1Error, match=match):
        BINN(args["shape"], cell=args["cell"], params=args["params"])


@pytest.mark.parametrize("field, value", [
    ("A", 0.0), ("A", -1.0), ("B", 0.0), ("D", -1.0), ("mu", -0.1), ("kappa", 0.0), ("r0", 0.0),
    ("eps_ss", 0.0), ("A", math.inf), ("B", math.nan), ("A", True), ("mu", "1"), ("r0", -6.0),
])
def test_bad_params_raise_naming_the_field(field, value):
    with pytest.raises(ParameterError, match=f"BINNParams.{field}"):
        BINNParams(**{field: value})
    with pytest.raises(ParameterError, match=f"BINNParams.{field}"):
        BINNParams().replace(**{field: value})


def test_bad_kernel_arguments_raise():
    with pytest.raises(ParameterError, match="dX"):
        weight_kernel(0.0, 3.0, 1.0, 6.0)
    with pytest.raises(ParameterError, match="r0"):
        weight_kernel(3.0, 3.0, 1.0, -6.0)
    with pytest.raises(ParameterError, match="kernel elements"):
        weight_kernel(0.001, 0.001, 1.0, 10.0)
    with pytest.raises(ShapeError, match="odd"):
        lateral_input(np.zeros((3, 3)), np.ones((2, 3)))
    with pytest.raises(ShapeError, match="I must have shape"):
        shunting_rhs(np.zeros((3, 3)), np.zeros((3, 4)), np.ones((3, 3)), BINNParams())


def test_mu_zero_is_allowed_and_local():
    net = BINN((3, 3), cell=(3.0, 3.0), params=BINNParams(mu=0.0))
    obs = np.zeros((3, 3), bool)
    obs[0, 0] = True
    z = net.steady_state(obs, (2, 2))
    assert z[2, 2] == pytest.approx(-0.5) and z[0, 0] == pytest.approx(0.5) and z[1, 1] == 0.0


# --------------------------------------------------------------------------------------------
# size
# --------------------------------------------------------------------------------------------


def test_256_by_256_steady_state_finishes():
    n = 256
    rng = np.random.default_rng(0)
    obs = np.zeros((n, n), bool)
    for i, j in rng.integers(0, n - 4, size=(n // 8, 2)):
        obs[i:i + 3, j:j + 3] = True
    obs[n - 1, 0] = False
    net = BINN((n, n), cell=(3.0, 3.0))
    z = net.steady_state(obs, (n - 1, 0))
    assert z.shape == (n, n) and z[n - 1, 0] == z.min() and np.all(z[obs] > 0)
    assert net.iterations < 100
    assert binn.BINN is BINN
