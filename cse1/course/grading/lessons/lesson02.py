"""Graded tests of lesson 02 — the BINN map.

The student's functions (``course/solutions/02_binn.ipynb``): ``weights(dX, dY, mu, r0)``, the
lateral weights (4.1.3)-(4.1.4) with the infinity-norm distance (4.2.4) in metres as a kernel
array; ``binn_step(x, I, kernel, params, dt)``, one explicit Euler step of the shunting equation
(4.1.1) on a grid, no neurons outside it. Independent truth only: kernels worked out by hand,
(4.1.1) evaluated cell by cell with plain loops (never ``cse1.guidance.binn``), kernels written
here so the two exercises are graded apart; each test names the mistakes it sees. What each
test checks and how wrong versions fail: ``docs/course.md``.
"""

from __future__ import annotations

import math

import numpy as np

from cse1.course.grading import graded
from cse1.guidance.binn import BINNParams

# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def _show(a) -> str:
    return np.array2string(np.asarray(a, dtype=float), precision=4, suppress_small=True, max_line_width=120)


def _kernel(ns, dX, dY, mu, r0) -> np.ndarray:
    call = f"weights({dX}, {dY}, {mu}, {r0})"
    res = ns["weights"](dX, dY, mu, r0)
    try:
        K = np.array(res, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"{call} should return a 2-D numpy array, got {type(res).__name__}: {res!r}") from None
    assert K.ndim == 2, f"{call} should return a 2-D array (North offsets x East offsets), got shape {K.shape}"
    assert np.all(np.isfinite(K)), f"{call} returned NaN or inf (did you divide by the zero distance of the centre?):\n{_show(K)}"
    assert K.shape[0] % 2 == 1 and K.shape[1] % 2 == 1, (
        f"{call} should have odd sizes (2a + 1, 2b + 1) with the cell itself in the middle, got shape {K.shape}")
    # tolerate extra rings of zeros around the kernel
    while K.shape[0] > 1 and not K[0].any() and not K[-1].any():
        K = K[1:-1]
    while K.shape[1] > 1 and not K[:, 0].any() and not K[:, -1].any():
        K = K[:, 1:-1]
    return K


def _by_hand(dX, dY, mu, r0, norm="inf", cutoff="lt", weight_in="m") -> np.ndarray:
    """The kernel written out offset by offset (also with the usual mistakes, for diagnoses).

    ``norm`` "inf" (4.2.4) or "2"; ``cutoff`` "lt" (4.1.4) or "le"; ``weight_in`` "m" (d in metres)
    or "cells" (the mistake: mu / d with d counted in cells).
    """
    inside = (lambda d: 0 < d < r0) if cutoff == "lt" else (lambda d: 0 < d <= r0)
    a = 0
    while inside((a + 1) * dX):
        a += 1
    b = 0
    while inside((b + 1) * dY):
        b += 1
    K = np.zeros((2 * a + 1, 2 * b + 1))
    for p in range(-a, a + 1):
        for q in range(-b, b + 1):
            if norm == "inf":
                d, d_cells = max(abs(p) * dX, abs(q) * dY), max(abs(p), abs(q))
            else:
                d, d_cells = math.hypot(p * dX, q * dY), math.hypot(p, q)
            if inside(d):
                K[a + p, b + q] = mu / (d if weight_in == "m" else d_cells)
    return K


def _diagnose_kernel(K, dX, dY, mu, r0) -> str:
    def same(A, B):
        return A.shape == B.shape and np.allclose(A, B, rtol=1e-9, atol=1e-12)

    if same(K, _by_hand(dX, dY, mu, r0, norm="2")) or same(K, _by_hand(dX, dY, mu, r0, norm="2", cutoff="le")):
        return (" That is the Euclidean distance: (4.2.4) uses the infinity norm, d = max(|p| dX, |q| dY), "
                "so diagonal neighbours weigh as much as the others.")
    if same(K, _by_hand(dX, dY, mu, r0, weight_in="cells")) or same(K, _by_hand(1.0, 1.0, mu, r0)):
        return " d_ij must be in metres (|p| dX, |q| dY), not counted in cells."
    if same(K, _by_hand(dX, dY, mu, r0, cutoff="le")):
        return f" Neurons at exactly d = r0 = {r0:g} m are outside the receptive field: (4.1.4) has 0 < d < r0 (strict)."
    if same(K.T, _by_hand(dX, dY, mu, r0)):
        return (" The axes are swapped: the first index is the North offset p (cells of dX), "
                "the second the East offset q (cells of dY).")
    if same(K, -_by_hand(dX, dY, mu, r0)):
        return " The sign is wrong: w_ij = +mu / d_ij."
    return ""


def _check_kernel(ns, dX, dY, mu, r0) -> None:
    K = _kernel(ns, dX, dY, mu, r0)
    want = _by_hand(dX, dY, mu, r0)
    call = f"weights(dX={dX}, dY={dY}, mu={mu}, r0={r0})"
    assert K.shape == want.shape, (
        f"{call} should have shape {want.shape} (all neighbours with d < r0 and no more), got {K.shape}:\n{_show(K)}\n"
        f"expected\n{_show(want)}{_diagnose_kernel(K, dX, dY, mu, r0)}")
    assert np.allclose(K, want, rtol=1e-9, atol=1e-12), (
        f"{call} is wrong:\ngot\n{_show(K)}\nexpected\n{_show(want)}{_diagnose_kernel(K, dX, dY, mu, r0)}")


def _step_truth(x, I, K, p: BINNParams, dt) -> np.ndarray:
    """x + dt (4.1.1), cell by cell, neighbours by index arithmetic, none outside the grid."""
    nx, ny = x.shape
    a, b = (K.shape[0] - 1) // 2, (K.shape[1] - 1) // 2
    out = np.empty((nx, ny))
    for i in range(nx):
        for j in range(ny):
            s = 0.0
            for dp in range(-a, a + 1):
                for dq in range(-b, b + 1):
                    ii, jj = i + dp, j + dq
                    if 0 <= ii < nx and 0 <= jj < ny:
                        s += K[a + dp, b + dq] * max(x[ii, jj], 0.0)
            xi, Ii = x[i, j], I[i, j]
            exc, inh = max(Ii, 0.0), max(-Ii, 0.0)
            out[i, j] = xi + dt * (-p.A * xi + (p.B - xi) * (exc + s) - (p.D + xi) * inh)
    return out


def _step(ns, x, I, K, p, dt) -> np.ndarray:
    x_in, I_in, K_in = np.array(x, dtype=float), np.array(I, dtype=float), np.array(K, dtype=float)
    res = ns["binn_step"](x_in, I_in, K_in, p, dt)
    try:
        out = np.array(res, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"binn_step should return a numpy array like x, got {type(res).__name__}: {res!r}") from None
    assert out.shape == x.shape, f"binn_step should return an array of the shape of x, {x.shape}, got {out.shape}"
    assert np.all(np.isfinite(out)), f"binn_step returned NaN or inf:\n{_show(out)}"
    assert np.array_equal(x_in, x) and np.array_equal(I_in, I) and np.array_equal(K_in, K), (
        "binn_step must not change its arguments (x, I or the kernel) in place; return a new array")
    return out


def _ring(w: float) -> np.ndarray:
    K = np.full((3, 3), w)
    K[1, 1] = 0.0
    return K


def _diagnose_step(got, x, I, K, p, dt) -> str:
    """Name the mistake if ``got`` equals a common wrong variant of (4.1.1)."""
    def variant(inh_sign=-1.0, inh_D=1.0, lateral_pos=True, wrap=False):
        nx, ny = x.shape
        a, b = (K.shape[0] - 1) // 2, (K.shape[1] - 1) // 2
        xs = np.maximum(x, 0.0) if lateral_pos else x
        s = np.zeros_like(x)
        for dp in range(-a, a + 1):
            for dq in range(-b, b + 1):
                if K[a + dp, b + dq] == 0:
                    continue
                if wrap:
                    s += K[a + dp, b + dq] * np.roll(xs, (-dp, -dq), axis=(0, 1))
                else:
                    sh = np.zeros_like(x)
                    src = xs[max(dp, 0):nx + min(dp, 0), max(dq, 0):ny + min(dq, 0)]
                    sh[max(-dp, 0):nx + min(-dp, 0), max(-dq, 0):ny + min(-dq, 0)] = src
                    s += K[a + dp, b + dq] * sh
        exc, inh = np.maximum(I, 0.0), np.maximum(-I, 0.0)
        return x + dt * (-p.A * x + (p.B - x) * (exc + s) + inh_sign * (inh_D * p.D + x) * inh)

    checks = (
        ({"inh_sign": +1.0}, " The inhibitory term has the wrong sign: it is -(D + x_i)[I_i]^-, which pulls an obstacle "
                              "cell down towards -D."),
        ({"inh_D": -1.0}, " The inhibitory term is -(D + x_i)[I_i]^-, not -(x_i - D)[I_i]^-: its lower bound is -D."),
        ({"lateral_pos": False}, " The lateral sum uses [x_j]^+ = max(x_j, 0): neighbours with negative activity "
                                  "(obstacles) do not inhibit."),
        ({"wrap": True}, " The grid wraps around (np.roll?): there are no neurons outside the grid, so cells beyond "
                          "the edge contribute nothing (pad with zeros)."),
    )
    for kw, text in checks:
        if np.allclose(got, variant(**kw), rtol=1e-9, atol=1e-12):
            return text
    neg_I = _step_truth(x, -I, K, p, dt)
    if np.allclose(got, neg_I, rtol=1e-9, atol=1e-12):
        return " [I]^+ and [I]^- are swapped: [a]^+ = max(a, 0) is the excitation (target), [a]^- = max(-a, 0) the inhibition."
    if dt and np.allclose(got - x, (_step_truth(x, I, K, p, dt) - x) / dt, rtol=1e-9, atol=1e-12):
        return " The step is missing the factor dt: x_new = x + dt * dx/dt."
    return ""


# --------------------------------------------------------------------------------------------
# Exercise 1: the weight kernel
# --------------------------------------------------------------------------------------------


@graded(points=2, timeout=10.0, function="weights",
        hint="(4.1.4): w = mu / d for 0 < d < r0; (4.2.4): d = max(|p| dX, |q| dY) in metres; on 3 m cells "
             "with r0 = 6 m that is the 8 neighbours, all mu/3, and 0 in the centre")
def test_weights_on_the_thesis_grid(ns):
    """Table 4.2.1 on the 3 m grid: a 3 x 3 kernel with mu/3 on all 8 neighbours (mu = 10 and mu = 1)."""
    for mu in (10.0, 1.0):
        _check_kernel(ns, 3.0, 3.0, mu, 6.0)
    K = _kernel(ns, 3.0, 3.0, 10.0, 6.0)
    assert K[1, 1] == 0.0, "the centre (d = 0) must be 0: a neuron is not its own neighbour (0 < d in (4.1.4))"


@graded(points=2, timeout=10.0, function="weights",
        hint="with dX != dY the receptive field is a rectangle of cells: a = how many whole dX fit strictly below r0, "
             "b likewise with dY; the first axis is the North offset p, the second the East offset q")
def test_weights_with_unequal_cells(ns):
    """dX = 3 m, dY = 1 m, r0 = 6 m: a 3 x 11 kernel (weights by hand); and the transposed cell."""
    _check_kernel(ns, 3.0, 1.0, 1.0, 6.0)
    K = _kernel(ns, 3.0, 1.0, 1.0, 6.0)
    # a few entries by hand: offset (p, q) -> 1 / max(3|p|, |q|)
    for (p, q), w in {(0, 1): 1.0, (0, 5): 0.2, (1, 0): 1 / 3, (1, 2): 1 / 3, (1, 4): 0.25, (-1, -5): 0.2}.items():
        assert math.isclose(K[1 + p, 5 + q], w, rel_tol=1e-9), (
            f"weights(3, 1, 1, 6): the weight of offset (p, q) = ({p}, {q}) should be 1 / max(3|p|, |q|) = {w:.4f}, "
            f"got {K[1 + p, 5 + q]:.4f}")
    _check_kernel(ns, 1.0, 3.0, 1.0, 6.0)
    _check_kernel(ns, 2.0, 3.0, 2.5, 7.0)


@graded(points=1, timeout=10.0, function="weights",
        hint="r0 is a radius in metres with a strict cut-off: d = r0 is outside; a larger r0 adds rings of weight mu / d")
def test_weights_other_radii(ns):
    """r0 = 7 m on 3 m cells adds the ring at 6 m (mu/6); r0 = 9 m does not add the ring at 9 m; r0 = 3.5 m."""
    for r0 in (7.0, 9.0, 3.5):
        _check_kernel(ns, 3.0, 3.0, 2.0, r0)
    _check_kernel(ns, 1.5, 1.5, 1.0, 3.0)


# --------------------------------------------------------------------------------------------
# Exercise 2: one Euler step of (4.1.1)
# --------------------------------------------------------------------------------------------


@graded(points=1, timeout=10.0, function="binn_step",
        hint="x_new = x + dt * (-A x + (B - x)([I]^+ + sum_j w_ij [x_j]^+) - (D + x)[I]^-); a corner cell has only "
             "3 neighbours")
def test_step_by_hand(ns):
    """A 3 x 3 grid, no inputs, one active cell: the centre and a corner worked out by hand."""
    p = BINNParams(A=10.0, B=1.0, D=1.0)
    x = np.zeros((3, 3))
    x[0, 0] = 0.5
    K = _ring(1.0 / 3.0)
    got = _step(ns, x, np.zeros((3, 3)), K, p, 0.01)
    # the active corner: -A x + (B - x) * 0 = -5 -> 0.5 - 0.05
    assert math.isclose(got[0, 0], 0.45, rel_tol=1e-9), f"cell (0, 0) with x = 0.5 and no input should become 0.45, got {got[0, 0]:.6f}"
    # its neighbour (1, 1): (B - 0) * (1/3 * 0.5) = 1/6 -> 0.01/6
    assert math.isclose(got[1, 1], 0.01 / 6, rel_tol=1e-9), (
        f"cell (1, 1) next to it should become dt * B * w * [x]^+ = 0.01 * 1 * (1/3) * 0.5 = {0.01 / 6:.6f}, got {got[1, 1]:.6f}")
    assert got[2, 2] == 0.0 and got[0, 2] == 0.0, (
        f"cells (2, 2) and (0, 2) are not neighbours of (0, 0) and should stay 0, got {got[2, 2]:.3g}, {got[0, 2]:.3g}"
        + (" (wrap-around at the edges? there are no neurons outside the grid)" if got[2, 2] or got[0, 2] else ""))
    # a target input and an obstacle input on their own
    I = np.zeros((3, 3))
    I[2, 2], I[0, 2] = 10.0, -10.0
    got = _step(ns, np.zeros((3, 3)), I, K, p, 0.01)
    assert math.isclose(got[2, 2], 0.1, rel_tol=1e-9), f"a target cell (I = +10) from x = 0 should become dt * B * 10 = 0.1, got {got[2, 2]:.6f}"
    assert math.isclose(got[0, 2], -0.1, rel_tol=1e-9), (
        f"an obstacle cell (I = -10) from x = 0 should become -dt * D * 10 = -0.1, got {got[0, 2]:.6f}"
        + (" (the inhibitory term is -(D + x)[I]^-)" if math.isclose(got[0, 2], 0.1, rel_tol=1e-9) else ""))


@graded(points=2, timeout=15.0, function="binn_step",
        hint="check the three terms of (4.1.1) separately; [a]^+ = max(a, 0), [a]^- = max(-a, 0); use params.A, "
             "params.B, params.D; the kernel can be any (2a + 1, 2b + 1) array")
def test_step_random_states_other_params_and_kernels(ns):
    """Random states and inputs on 6 x 7 grids, three parameter sets, 3 x 3 and 3 x 11 kernels, two dt."""
    rng = np.random.default_rng(2002)
    K_wide = np.zeros((3, 11))
    for dp in (-1, 0, 1):
        for dq in range(-5, 6):
            d = max(3.0 * abs(dp), 1.0 * abs(dq))
            if 0 < d < 6.0:
                K_wide[1 + dp, 5 + dq] = 1.0 / d
    cases = ((BINNParams(), _ring(1 / 3)), (BINNParams(A=4.0, B=2.0, D=0.5, mu=3.0), _ring(1.0)),
             (BINNParams(A=12.0, B=0.8, D=1.5), K_wide))
    for p, K in cases:
        for dt in (0.01, 0.002):
            x = rng.uniform(-1.0, 1.0, (6, 7))
            I = rng.choice([-10.0, 0.0, 0.0, 0.0, 10.0], size=(6, 7))
            got = _step(ns, x, I, K, p, dt)
            want = _step_truth(x, I, K, p, dt)
            assert np.allclose(got, want, rtol=1e-9, atol=1e-12), (
                f"with A = {p.A}, B = {p.B}, D = {p.D}, a {K.shape[0]} x {K.shape[1]} kernel and dt = {dt}, "
                f"the step is wrong in {int(np.sum(~np.isclose(got, want, rtol=1e-9, atol=1e-12)))} of 42 cells; "
                f"largest error {np.abs(got - want).max():.3g}.{_diagnose_step(got, x, I, K, p, dt)}")


@graded(points=2, timeout=10.0, function="binn_step",
        hint="the inhibition is -(D + x_i)[I_i]^- (an obstacle is pulled towards -D), and only [x_j]^+ of the "
             "neighbours excites: negative neighbours count as 0")
def test_step_inhibition_and_positive_part(ns):
    """An obstacle cell with positive activity, and negative neighbours that must not inhibit."""
    p = BINNParams(A=10.0, B=1.0, D=1.0)
    K = _ring(1.0 / 3.0)
    # obstacle in the centre at x = +0.4, its neighbours at 0: dx/dt = -4 - (1 + 0.4) * 10 = -18
    x = np.zeros((3, 3))
    x[1, 1] = 0.4
    I = np.zeros((3, 3))
    I[1, 1] = -10.0
    got = _step(ns, x, I, K, p, 0.01)
    assert math.isclose(got[1, 1], 0.4 - 0.18, rel_tol=1e-9), (
        f"an obstacle cell (I = -10) at x = 0.4 should move by dt * (-A x - (D + x) * 10) = -0.18 to 0.22, "
        f"got {got[1, 1]:.6f}.{_diagnose_step(got, x, I, K, p, 0.01)}")
    # a free cell at 0.2 surrounded by obstacle cells at -0.6: they contribute nothing
    x = np.full((3, 3), -0.6)
    x[1, 1] = 0.2
    got = _step(ns, x, np.zeros((3, 3)), K, p, 0.01)
    assert math.isclose(got[1, 1], 0.2 - 0.02, rel_tol=1e-9), (
        f"a free cell at x = 0.2 whose neighbours all have x = -0.6 should only decay, to 0.2 - dt * A * 0.2 = 0.18, "
        f"got {got[1, 1]:.6f}.{_diagnose_step(got, x, np.zeros((3, 3)), K, p, 0.01)}")
    # a target next to negative cells, with D != B
    p2 = BINNParams(A=10.0, B=1.0, D=2.0)
    x = np.array([[-0.5, 0.3], [0.1, -1.2]])
    I = np.array([[-10.0, 10.0], [0.0, -10.0]])
    K2 = _ring(0.5)
    got = _step(ns, x, I, K2, p2, 0.005)
    want = _step_truth(x, I, K2, p2, 0.005)
    assert np.allclose(got, want, rtol=1e-9, atol=1e-12), (
        f"with D = 2 on a 2 x 2 grid x = {x.tolist()}, I = {I.tolist()}: got\n{_show(got)}\nexpected\n{_show(want)}"
        f"{_diagnose_step(got, x, I, K2, p2, 0.005)}")


@graded(points=1, timeout=10.0, function="binn_step",
        hint="no neurons outside the grid: pad [x]^+ with zeros (np.pad) instead of wrapping around (np.roll); "
             "x_new - x is proportional to dt")
def test_step_edges_and_dt(ns):
    """Activity at the North edge does not reach the South edge (or East to West); x_new - x is dt times (4.1.1)."""
    p = BINNParams()
    K = _ring(1.0 / 3.0)
    x = np.zeros((6, 6))
    x[0, 0:3] = 0.5      # on the North edge (row i = 0), western half
    x[3:6, 5] = 0.5      # on the East edge (column j = 5), southern half
    got = _step(ns, x, np.zeros((6, 6)), K, p, 0.01)
    far = np.ones((6, 6), bool)   # cells not within one cell of an active one
    for i, j in np.argwhere(x > 0):
        far[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2] = False
    assert np.all(got[far] == 0.0), (
        f"cells more than one cell away from every active cell must stay 0, but got\n{_show(got)}\n"
        "(wrap-around? the South edge must not feel the North edge, nor West the East: there are no neurons "
        "outside the grid)")
    want = _step_truth(x, np.zeros((6, 6)), K, p, 0.01)
    assert np.allclose(got, want, rtol=1e-9, atol=1e-12), (
        f"got\n{_show(got)}\nexpected\n{_show(want)}{_diagnose_step(got, x, np.zeros((6, 6)), K, p, 0.01)}")
    rng = np.random.default_rng(7)
    x = rng.uniform(-1, 1, (4, 4))
    I = rng.choice([-10.0, 0.0, 10.0], size=(4, 4))
    d1 = _step(ns, x, I, K, p, 0.001) - x
    d2 = _step(ns, x, I, K, p, 0.004) - x
    assert np.allclose(d2, 4.0 * d1, rtol=1e-8, atol=1e-13), (
        "x_new - x should be dt * dx/dt: quadrupling dt should quadruple the change"
        f"{_diagnose_step(_step(ns, x, I, K, p, 0.004), x, I, K, p, 0.004)}")
    assert np.allclose(_step(ns, x, I, K, p, 0.0), x), "with dt = 0 the state must not change"
    got, want = _step(ns, x, I, K, p, 0.004), _step_truth(x, I, K, p, 0.004)
    assert np.allclose(got, want, rtol=1e-9, atol=1e-12), (
        f"on a random 4 x 4 state with inputs, dt = 0.004: got\n{_show(got)}\nexpected\n{_show(want)}"
        f"{_diagnose_step(got, x, I, K, p, 0.004)}")
