"""Thrust allocation for CSEI: the extended formulation of App. C and a saturation-aware allocator.

The generalised force tau = [X, Y, N] in {b} is allocated to u_e = [VSP1 x, VSP1 y, VSP2 x,
VSP2 y, BT y] [N] along {b} (x forward, y starboard; K_e = I, so B_e = T_e and u = f).
:func:`thrust_configuration` is B_e (C.5) with the corrected moment row
(:func:`cse1.physics.thrusters.extended_thrust_matrix`); :func:`generalized_inverse_matrix` and
:func:`generalized_inverse` are T_W^dagger (C.1b) and u_e = T_W^dagger tau (C.1a), the
Moore-Penrose inverse (C.2) for W = I; :func:`vsp_polar` and :func:`vsp_cartesian` are (C.4)
and (C.3). Beyond the thesis, :func:`allocate` (and :class:`Allocator`, precomputed and
warm-started; weights :class:`AllocationParams`, result :class:`Allocation`) solves the convex
problem (*) within the thrust limits (a disc per VSP, an interval for the BT): tau exactly
whenever the thrusters can, otherwise X given up before Y before N, by a projected Newton
method on the 3-dimensional dual. Problem (*), the solver, where App. C is misprinted
(ERRATA.md) and the measured speed: ``docs/allocation.md``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from cse1.checks import Params, positive
from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.physics.thrusters import ThrusterLayout, ThrusterLimits, extended_thrust_matrix
from cse1.physics.thrusters import vsp_polar as _vsp_polar
from cse1.physics.vessel import as_floats

__all__ = [
    "THRUSTER_NAMES",
    "Allocation",
    "AllocationParams",
    "Allocator",
    "allocate",
    "generalized_inverse",
    "generalized_inverse_matrix",
    "thrust_configuration",
    "vsp_cartesian",
    "vsp_polar",
]

#: Names of the three thrusters, in the order of their columns in u_e.
THRUSTER_NAMES = ("vsp1", "vsp2", "bt")


# --------------------------------------------------------------------------------------------
# (C.5): the extended thrust configuration
# --------------------------------------------------------------------------------------------


def thrust_configuration(layout: ThrusterLayout = ThrusterLayout()) -> np.ndarray:
    """B_e = T_e K_e of (C.5), shape (3, 5), from the thruster positions: tau = B_e u_e.

    Columns: VSP1 x, VSP1 y, VSP2 x, VSP2 y, BT y (unit forces along {b}); rows X, Y, N. A unit
    force (F_x, F_y) at (x, y) gives N = x F_y - y F_x, so the moment row is
    [-y_VSP1, x_VSP1, -y_VSP2, x_VSP2, x_BT]: the printed (C.5) has +y_VSP under the x-forces
    (see ``ERRATA.md``). K_e = I (commands are forces in N). This is
    :func:`cse1.physics.thrusters.extended_thrust_matrix`, the single definition the simulator's
    MuJoCo model is checked against.

    Parameters
    ----------
    layout : ThrusterLayout
        Positions in {b} [m] (Table 6.2.1b by default).

    Returns
    -------
    numpy.ndarray, shape (3, 5)
    """
    if not isinstance(layout, ThrusterLayout):
        raise ParameterError(f"layout must be a cse1.physics.thrusters.ThrusterLayout, got {layout!r}")
    for name in ("vsp1", "vsp2", "bt"):
        pos = getattr(layout, name)
        as_floats(pos, 2, f"layout.{name}")
    return extended_thrust_matrix(layout)


# --------------------------------------------------------------------------------------------
# (C.1)-(C.2): the generalised inverse
# --------------------------------------------------------------------------------------------


def _as_thrust_matrix(B_e) -> np.ndarray:
    if B_e is None:
        return thrust_configuration()
    try:
        B = np.array(B_e, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"B_e must be a (3, 5) array of numbers, got {B_e!r}") from None
    if B.shape != (3, 5):
        raise ShapeError(f"B_e must have shape (3, 5) (rows X, Y, N; columns of u_e), got shape {B.shape}")
    if not np.all(np.isfinite(B)):
        raise NonFiniteError(f"B_e must be finite, got {B.tolist()}")
    return B


def _weighted_transpose(B: np.ndarray, W) -> np.ndarray:
    """W^-1 B^T for W of (C.1b): None = I, shape (5,) a diagonal, (5, 5) symmetric positive definite."""
    if W is None:
        return B.T.copy()
    try:
        Wa = np.array(W, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"W must be a (5,) or (5, 5) array of numbers, got {W!r}") from None
    if Wa.shape not in ((5,), (5, 5)):
        raise ShapeError(f"W must have shape (5,) (a diagonal) or (5, 5), got shape {Wa.shape}")
    if not np.all(np.isfinite(Wa)):
        raise NonFiniteError(f"W must be finite, got {Wa.tolist()}")
    if Wa.ndim == 1:
        if not np.all(Wa > 0.0):
            raise ParameterError(f"W must be positive definite (all diagonal weights > 0), got {Wa.tolist()}")
        return B.T / Wa[:, None]
    if np.max(np.abs(Wa - Wa.T)) > 1e-12 * np.max(np.abs(Wa)):
        raise ParameterError(f"W must be symmetric, got {Wa.tolist()}")
    try:
        L = np.linalg.cholesky(Wa)
    except np.linalg.LinAlgError:
        raise ParameterError(
            f"W must be positive definite, its eigenvalues are {np.linalg.eigvalsh(Wa).tolist()}"
        ) from None
    d = np.diag(L)
    if d.min() ** 2 <= 1e-12 * d.max() ** 2:
        raise ParameterError(
            f"W must be positive definite, its eigenvalues are {np.linalg.eigvalsh(Wa).tolist()}"
        )
    return np.linalg.solve(Wa, B.T)


def generalized_inverse_matrix(B_e: ArrayLike | None = None, W: ArrayLike | None = None) -> np.ndarray:
    """T_W^dagger = W^-1 B_e^T (B_e W^-1 B_e^T)^-1 of (C.1b), shape (5, 3).

    With W = I this is the Moore-Penrose pseudoinverse (C.2). (The thesis prints
    (T W^-1 T)^-1; the transpose is needed for the product to exist.)

    Parameters
    ----------
    B_e : array_like, shape (3, 5), optional
        Extended thrust configuration (default: :func:`thrust_configuration` of Table 6.2.1b).
    W : array_like, shape (5,) or (5, 5), optional
        Symmetric positive-definite weights of the commands (a vector is a diagonal);
        default I. A larger weight makes a command more expensive.

    Returns
    -------
    numpy.ndarray, shape (5, 3)

    Raises
    ------
    ShapeError, NonFiniteError, ParameterError
        Bad shapes, non-finite entries, W not symmetric positive definite, or B_e without
        full row rank (then no inverse exists: some tau cannot be produced at all).
    """
    B = _as_thrust_matrix(B_e)
    WinvBT = _weighted_transpose(B, W)  # (5, 3)
    G = B @ WinvBT  # symmetric positive semidefinite 3 x 3
    ev = np.linalg.eigvalsh(G)
    if not ev[0] > 1e-12 * ev[-1]:
        raise ParameterError(
            f"B_e must have full row rank 3 (B W^-1 B^T has eigenvalues {ev.tolist()}): no generalised inverse"
        )
    return np.linalg.solve(G, WinvBT.T).T  # W^-1 B^T G^-1 (G symmetric)


def generalized_inverse(tau: ArrayLike, B_e: ArrayLike | None = None,
                        W: ArrayLike | None = None) -> np.ndarray:
    """u_e = W^-1 B_e^T (B_e W^-1 B_e^T)^-1 tau, the generalised inverse allocation (C.1).

    The solution of (2.2.9) with f = u_e: the command of least weighted norm u^T W u that gives
    B_e u = tau exactly. The thrust limits are ignored (see :func:`allocate`).

    Parameters
    ----------
    tau : array_like, shape (3,) or (n, 3)
        Generalised force(s) [X N, Y N, N N m] in {b}.
    B_e : array_like, shape (3, 5), optional
        Default :func:`thrust_configuration` (Table 6.2.1b, corrected (C.5)).
    W : array_like, shape (5,) or (5, 5), optional
        Weights (default I: the Moore-Penrose inverse (C.2)).

    Returns
    -------
    numpy.ndarray, shape (5,) or (n, 5)
        u_e = [VSP1 x, VSP1 y, VSP2 x, VSP2 y, BT y] [N].
    """
    T = _default_pinv() if B_e is None and W is None else generalized_inverse_matrix(B_e, W)
    t = _as_tau_array(tau)
    return t @ T.T


@functools.lru_cache(maxsize=1)
def _default_pinv() -> np.ndarray:
    T = generalized_inverse_matrix()
    T.flags.writeable = False
    return T


def _as_rows(value, n: int, name: str, what: str) -> np.ndarray:
    """``value`` as a finite (n,) or (k, n) float array, else ShapeError / NonFiniteError naming it."""
    if isinstance(value, (str, bytes)):
        raise ShapeError(f"{name} must be {what}, got {value!r}")
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be {what}, got {value!r}") from None
    if a.ndim not in (1, 2) or a.shape[-1] != n:
        raise ShapeError(f"{name} must have shape ({n},) or (k, {n}), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} must be finite, got {a.tolist()}")
    return a


def _as_tau_array(tau) -> np.ndarray:
    return _as_rows(tau, 3, "tau", "3 numbers [X, Y, N] or an (n, 3) array")


# --------------------------------------------------------------------------------------------
# (C.3)-(C.4): VSP magnitudes and angles
# --------------------------------------------------------------------------------------------


def vsp_polar(u_e: ArrayLike) -> np.ndarray:
    """VSP thrust magnitudes and angles from u_e (C.4): [u_1, alpha_1, u_2, alpha_2].

    u_i = sqrt(u_ix^2 + u_iy^2) [N] and alpha_i = atan2(u_iy, u_ix) [rad] in (-pi, pi], measured
    from the body x axis (forward) towards starboard: 0 pushes the boat ahead, pi/2 to
    starboard, +-pi astern. (The BT, u_e[4], has no angle.)

    Parameters
    ----------
    u_e : array_like, shape (5,) or (n, 5)

    Returns
    -------
    numpy.ndarray, shape (4,) or (n, 4)
    """
    u = _as_u_array(u_e)
    return _vsp_polar(u)


def vsp_cartesian(polar: ArrayLike, bt: ArrayLike = 0.0) -> np.ndarray:
    """u_e from VSP magnitudes and angles, the inverse of :func:`vsp_polar` (C.3).

    u_ix = u_i cos(alpha_i), u_iy = u_i sin(alpha_i) (K_i = 1: magnitudes are forces in N).

    Parameters
    ----------
    polar : array_like, shape (4,) or (n, 4)
        [u_1 N, alpha_1 rad, u_2 N, alpha_2 rad], magnitudes >= 0.
    bt : float or array_like, shape () or (n,)
        Bow-thruster force u_BT [N] (starboard positive), put into u_e[4].

    Returns
    -------
    numpy.ndarray, shape (5,) or (n, 5)
    """
    if isinstance(polar, (str, bytes)):
        raise ShapeError(f"polar must be [u_1, alpha_1, u_2, alpha_2], got {polar!r}")
    try:
        p = np.array(polar, dtype=float)
        b = np.array(bt, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(
            f"polar must be [u_1, alpha_1, u_2, alpha_2] numbers and bt a number, got {polar!r}, {bt!r}"
        ) from None
    if p.ndim not in (1, 2) or p.shape[-1] != 4:
        raise ShapeError(f"polar must have shape (4,) or (n, 4), got shape {p.shape}")
    if b.shape not in ((), p.shape[:-1]):
        raise ShapeError(f"bt must be a number or have shape {p.shape[:-1]}, got shape {b.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(b))):
        raise NonFiniteError(f"polar and bt must be finite, got {p.tolist()}, {b.tolist()}")
    if np.any(p[..., [0, 2]] < 0):
        raise ParameterError(f"VSP thrust magnitudes must be >= 0 (C.4a), got {p[..., [0, 2]].tolist()}")
    m1, a1, m2, a2 = p[..., 0], p[..., 1], p[..., 2], p[..., 3]
    return np.stack(
        [m1 * np.cos(a1), m1 * np.sin(a1), m2 * np.cos(a2), m2 * np.sin(a2), np.broadcast_to(b, m1.shape)],
        axis=-1,
    )


def _as_u_array(u_e) -> np.ndarray:
    return _as_rows(u_e, 5, "u_e", "5 numbers (App. C) or an (n, 5) array")


# --------------------------------------------------------------------------------------------
# the saturation-aware allocator
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AllocationParams(Params):
    """Weights and tolerances of :func:`allocate`, problem (*) of ``docs/allocation.md``.

    Parameters
    ----------
    priority : (float, float, float)
        q = (q_X, q_Y, q_N), weights of the |X|, |Y|, |N| residual in (*) [N, N, N/m: q_j |r_j|
        is compared with 1/2 u^T W u in N^2]. Their ratios set the priority when tau cannot be
        produced (default: N over Y over X by factors of 100); their size sets how close to
        the edge of what the thrusters can do tau is still reproduced exactly (the
        multipliers of the exact problem must stay below q, and they grow as tau nears the
        edge; see ``docs/allocation.md``). Larger values also cost accuracy: the reproduced
        rows are exact to about 1e-16 |mu| <= 1e-16 q. Weights of the order of the forces
        (e.g. all 1) give no priority and no exact reproduction.
    thruster_weights : (float, float, float)
        (w_VSP1, w_VSP2, w_BT): W = diag(w1, w1, w2, w2, w_BT) of the norm term 1/2 u^T W u and
        of the generalised inverse (C.1b). A VSP's two components share one weight (the disc
        limit is round).
    tol : float
        Convergence tolerance: the rows that are reproduced have |B_e u - tau| <=
        max(tol (1 + max |tau|), round-off floor) [N or N m]; also the threshold of
        ``Allocation.feasible``.
    max_iter : int
        Newton iterations before the allocator gives up (it then returns its last iterate,
        inside the limits, with ``converged=False``; this has not been seen in tests).
    """

    priority: tuple[float, float, float] = (1.0e3, 1.0e5, 1.0e7)
    thruster_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    tol: float = 1.0e-14
    max_iter: int = 60

    def __post_init__(self) -> None:
        for name, labels, unit in (
            ("priority", ("q_X", "q_Y", "q_N"), "-"),
            ("thruster_weights", ("w_VSP1", "w_VSP2", "w_BT"), "-"),
        ):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
                raise ParameterError(f"AllocationParams.{name} must be 3 numbers {labels}, got {value!r}")
            vals = tuple(
                positive(v, f"AllocationParams.{name}[{k}] ({labels[k]})", unit) for k, v in enumerate(value)
            )
            object.__setattr__(self, name, vals)
        tol = positive(self.tol, "AllocationParams.tol")
        if tol >= 1e-3:
            raise ParameterError(f"AllocationParams.tol must be < 1e-3, got {self.tol!r}")
        object.__setattr__(self, "tol", tol)
        m = self.max_iter
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
            raise ParameterError(f"AllocationParams.max_iter must be a positive integer, got {m!r}")
        object.__setattr__(self, "max_iter", int(m))


@dataclass(frozen=True, slots=True)
class Allocation:
    """Result of :func:`allocate`.

    Attributes
    ----------
    u : numpy.ndarray, shape (5,)
        u_e [N], inside the limits (each VSP in its disc, the BT in its interval).
    tau : numpy.ndarray, shape (3,)
        The requested generalised force [N, N, N m].
    tau_achieved : numpy.ndarray, shape (3,)
        B_e u: what the thrusters give.
    residual : numpy.ndarray, shape (3,)
        tau_achieved - tau.
    feasible : bool
        tau is reproduced: |residual| <= tol (1 + max |tau|) in every row (or the round-off
        floor, 1e-16 |mu|, if that is larger).
    saturated : tuple of str
        Thrusters at their limit, among :data:`THRUSTER_NAMES` ("vsp1", "vsp2", "bt").
    multipliers : numpy.ndarray, shape (3,)
        Dual variables mu (|mu_j| <= q_j; mu_j = -q_j sign(residual_j) in a row that is given
        up). Pass them as ``warm_start`` to the next call for a faster solve.
    iterations : int
        Newton iterations (0: the start was optimal - the generalised inverse inside the
        limits, or every row beyond reach).
    converged : bool
        The optimality conditions hold to ``tol``.
    """

    u: np.ndarray
    tau: np.ndarray
    tau_achieved: np.ndarray
    residual: np.ndarray
    feasible: bool
    saturated: tuple[str, ...]
    multipliers: np.ndarray
    iterations: int
    converged: bool = True

    @property
    def polar(self) -> np.ndarray:
        """VSP magnitudes and angles (C.4) of :attr:`u`: [u_1 N, alpha_1 rad, u_2 N, alpha_2 rad]."""
        return _vsp_polar(self.u)


class _Problem:
    """Constants of (*) for one B_e, limits and params, and the solver working on floats."""

    __slots__ = ("B", "extent", "limits", "params", "pinv", "q", "radius", "rows", "sat_edge", "solve", "ulp")

    def __init__(self, B: np.ndarray, limits: ThrusterLimits, params: AllocationParams) -> None:
        w1, w2, wb = params.thruster_weights
        r1 = r2 = float(limits.vsp_max)
        rb = float(limits.bt_max)
        Wd = np.array([w1, w1, w2, w2, wb])
        self.B = B
        self.rows = tuple(tuple(float(x) for x in B[j]) for j in range(3))
        self.ulp = _round_off(B, (w1, w2, wb))
        self.limits = limits
        self.params = params
        self.pinv = generalized_inverse_matrix(B, Wd)
        self.q = params.priority
        self.radius = (r1, r2, rb)
        # "saturated" = within 1e-9 (relative) of the limit
        self.sat_edge = ((r1 * (1.0 - 1e-9)) ** 2, (r2 * (1.0 - 1e-9)) ** 2, rb * (1.0 - 1e-9))
        # T_j = max over C of |(B u)_j|: the support function of C in the direction of row j
        self.extent = tuple(
            float(r1 * math.hypot(B[j, 0], B[j, 1]) + r2 * math.hypot(B[j, 2], B[j, 3]) + rb * abs(B[j, 4]))
            for j in range(3)
        )
        G = np.linalg.inv(B @ np.diag(1.0 / Wd) @ B.T)  # mu0 = G tau: dual of the generalised inverse
        self.solve = _make_solver(
            tuple(float(x) for x in B.ravel()),
            tuple(float(x) for x in G.ravel()),
            (r1, r2, rb),
            (w1, w2, wb),
            self.q,
            self.extent,
        )


@functools.lru_cache(maxsize=32)
def _problem_cached(B_key: tuple, limits: ThrusterLimits, params: AllocationParams) -> _Problem:
    return _Problem(np.array(B_key, dtype=float).reshape(3, 5), limits, params)


_DEFAULT_PROBLEM: list = []  # the problem of allocate(tau) with all defaults, once built


def _problem(B_e, layout, limits, params) -> _Problem:
    if B_e is None and layout is None and limits is None and params is None:
        if not _DEFAULT_PROBLEM:
            _DEFAULT_PROBLEM.append(_problem(None, ThrusterLayout(), ThrusterLimits(), AllocationParams()))
        return _DEFAULT_PROBLEM[0]
    if limits is None:
        limits = ThrusterLimits()
    elif not isinstance(limits, ThrusterLimits):
        raise ParameterError(f"limits must be a cse1.physics.thrusters.ThrusterLimits, got {limits!r}")
    if params is None:
        params = AllocationParams()
    elif not isinstance(params, AllocationParams):
        raise ParameterError(f"params must be a cse1.control.allocation.AllocationParams, got {params!r}")
    if B_e is not None and layout is not None:
        raise ParameterError("give either layout or B_e, not both")
    if B_e is None:
        key = _layout_key(ThrusterLayout() if layout is None else layout)
    else:
        key = tuple(_as_thrust_matrix(B_e).ravel().tolist())
    return _problem_cached(key, limits, params)


@functools.lru_cache(maxsize=32)
def _layout_key(layout: ThrusterLayout) -> tuple:
    return tuple(thrust_configuration(layout).ravel().tolist())


def _round_off(B: np.ndarray, weights) -> float:
    """Round-off floor of the residual per unit |mu|_1.

    u is computed from v = B^T mu, so it carries about eps_machine |mu| max|B| / min(w) of
    absolute error, and B u about max|B| times that: with large priority weights (|mu| up to
    q) the reproduced rows are exact to ~1e-16 q, not to 1e-16.
    """
    bmax = float(np.max(np.abs(B)))
    return 8.0 * 2.220446049250313e-16 * bmax * bmax / min(weights)


def _make_solver(b, g, radius, weights, q, extent):
    """The projected Newton method on the dual of (*), as a closure over float constants.

    Returns ``solve(t0, t1, t2, warm, tol, max_iter)`` -> (u0..u4, mu0, mu1, mu2, iterations,
    converged). ``t`` is the (clamped) demand, ``warm`` None or 3 multipliers.
    """
    (bx0, bx1, bx2, bx3, bx4, by0, by1, by2, by3, by4, bn0, bn1, bn2, bn3, bn4) = b
    (g00, g01, g02, g10, g11, g12, g20, g21, g22) = g
    r1, r2, rb = radius
    w1, w2, wb = weights
    iw1, iw2, iwb = 1.0 / w1, 1.0 / w2, 1.0 / wb
    q0, q1, q2 = q
    T0, T1, T2 = extent
    # the disc and interval edges in v = B^T mu: |v_VSPi| = w_i r_i, |v_BT| = w_BT r_BT
    e1sq, e2sq, eb = (w1 * r1) ** 2, (w2 * r2) ** 2, wb * rb
    ulp = _round_off(np.array(b).reshape(3, 5), weights)
    hypot = math.hypot

    def evaluate(m0, m1, m2, t0, t1, t2):
        """u(mu) = P_C(W^-1 B^T mu), the Jacobian blocks of the projection, r = B u - t."""
        # VSP1: disc of radius r1
        a = (bx0 * m0 + by0 * m1 + bn0 * m2) * iw1
        c = (bx1 * m0 + by1 * m1 + bn1 * m2) * iw1
        s = hypot(a, c)
        if s <= r1:
            u0, u1, A1, B1, C1 = a, c, iw1, 0.0, iw1
        else:
            e0 = a / s
            e1 = c / s
            u0, u1 = r1 * e0, r1 * e1
            k = r1 / (w1 * s)  # J = (r / |v|) (I - e e^T)
            A1, B1, C1 = k * e1 * e1, -k * e0 * e1, k * e0 * e0
        # VSP2
        a = (bx2 * m0 + by2 * m1 + bn2 * m2) * iw2
        c = (bx3 * m0 + by3 * m1 + bn3 * m2) * iw2
        s = hypot(a, c)
        if s <= r2:
            u2, u3, A2, B2, C2 = a, c, iw2, 0.0, iw2
        else:
            e0 = a / s
            e1 = c / s
            u2, u3 = r2 * e0, r2 * e1
            k = r2 / (w2 * s)
            A2, B2, C2 = k * e1 * e1, -k * e0 * e1, k * e0 * e0
        # BT: interval
        a = (bx4 * m0 + by4 * m1 + bn4 * m2) * iwb
        if a > rb:
            u4, D = rb, 0.0
        elif a < -rb:
            u4, D = -rb, 0.0
        else:
            u4, D = a, iwb
        return (
            u0,
            u1,
            u2,
            u3,
            u4,
            A1,
            B1,
            C1,
            A2,
            B2,
            C2,
            D,
            bx0 * u0 + bx1 * u1 + bx2 * u2 + bx3 * u3 + bx4 * u4 - t0,
            by0 * u0 + by1 * u1 + by2 * u2 + by3 * u3 + by4 * u4 - t1,
            bn0 * u0 + bn1 * u1 + bn2 * u2 + bn3 * u3 + bn4 * u4 - t2,
        )

    def solve(t0, t1, t2, warm, tol, max_iter):
        # ---- fast path: the generalised inverse (C.1), with dual mu0 = (B W^-1 B^T)^-1 tau
        m0 = g00 * t0 + g01 * t1 + g02 * t2
        m1 = g10 * t0 + g11 * t1 + g12 * t2
        m2 = g20 * t0 + g21 * t1 + g22 * t2
        if -q0 <= m0 <= q0 and -q1 <= m1 <= q1 and -q2 <= m2 <= q2:
            v0 = (bx0 * m0 + by0 * m1 + bn0 * m2) * iw1
            v1 = (bx1 * m0 + by1 * m1 + bn1 * m2) * iw1
            v2 = (bx2 * m0 + by2 * m1 + bn2 * m2) * iw2
            v3 = (bx3 * m0 + by3 * m1 + bn3 * m2) * iw2
            v4 = (bx4 * m0 + by4 * m1 + bn4 * m2) * iwb
            if v0 * v0 + v1 * v1 <= r1 * r1 and v2 * v2 + v3 * v3 <= r2 * r2 and -rb <= v4 <= rb:
                return v0, v1, v2, v3, v4, m0, m1, m2, 0, True
        if warm is not None:
            m0, m1, m2 = warm
        else:
            # a row the thrusters cannot give at all (|t_j| > T_j) ends at its bound
            # mu_j = q_j sign(t_j); scale the start so that the largest of them is there
            k = 0.0
            if (t0 > T0 or t0 < -T0) and m0 != 0.0:
                k = max(k, q0 / abs(m0))
            if (t1 > T1 or t1 < -T1) and m1 != 0.0:
                k = max(k, q1 / abs(m1))
            if (t2 > T2 or t2 < -T2) and m2 != 0.0:
                k = max(k, q2 / abs(m2))
            if k > 1.0:
                m0, m1, m2 = k * m0, k * m1, k * m2
                if t0 > T0 or t0 < -T0:
                    m0 = q0 if t0 > 0.0 else -q0
                if t1 > T1 or t1 < -T1:
                    m1 = q1 if t1 > 0.0 else -q1
                if t2 > T2 or t2 < -T2:
                    m2 = q2 if t2 > 0.0 else -q2
        m0 = q0 if m0 > q0 else (-q0 if m0 < -q0 else m0)
        m1 = q1 if m1 > q1 else (-q1 if m1 < -q1 else m1)
        m2 = q2 if m2 > q2 else (-q2 if m2 < -q2 else m2)
        eps = tol * (1.0 + max(abs(t0), abs(t1), abs(t2)))
        ev = evaluate(m0, m1, m2, t0, t1, t2)
        it = 0
        converged = False
        while True:
            u0, u1, u2, u3, u4, A1, B1, C1, A2, B2, C2, D, r0, r1_, r2_ = ev
            # free rows: not held at a bound by a gradient pointing out of the box
            f0 = not ((m0 >= q0 and r0 < 0.0) or (m0 <= -q0 and r0 > 0.0))
            f1 = not ((m1 >= q1 and r1_ < 0.0) or (m1 <= -q1 and r1_ > 0.0))
            f2 = not ((m2 >= q2 and r2_ < 0.0) or (m2 <= -q2 and r2_ > 0.0))
            err = max(abs(r0) if f0 else 0.0, abs(r1_) if f1 else 0.0, abs(r2_) if f2 else 0.0)
            if err <= eps or err <= ulp * (1.0 + abs(m0) + abs(m1) + abs(m2)):
                converged = True
                break
            if it >= max_iter:
                break
            it += 1
            # generalised Hessian H = B J B^T (symmetric 3 x 3)
            px0, px1 = A1 * bx0 + B1 * bx1, B1 * bx0 + C1 * bx1
            py0, py1 = A1 * by0 + B1 * by1, B1 * by0 + C1 * by1
            pn0, pn1 = A1 * bn0 + B1 * bn1, B1 * bn0 + C1 * bn1
            sx0, sx1 = A2 * bx2 + B2 * bx3, B2 * bx2 + C2 * bx3
            sy0, sy1 = A2 * by2 + B2 * by3, B2 * by2 + C2 * by3
            sn0, sn1 = A2 * bn2 + B2 * bn3, B2 * bn2 + C2 * bn3
            hxx = bx0 * px0 + bx1 * px1 + bx2 * sx0 + bx3 * sx1 + D * bx4 * bx4
            hxy = by0 * px0 + by1 * px1 + by2 * sx0 + by3 * sx1 + D * bx4 * by4
            hxn = bn0 * px0 + bn1 * px1 + bn2 * sx0 + bn3 * sx1 + D * bx4 * bn4
            hyy = by0 * py0 + by1 * py1 + by2 * sy0 + by3 * sy1 + D * by4 * by4
            hyn = bn0 * py0 + bn1 * py1 + bn2 * sy0 + bn3 * sy1 + D * by4 * bn4
            hnn = bn0 * pn0 + bn1 * pn1 + bn2 * sn0 + bn3 * sn1 + D * bn4 * bn4
            # Newton direction on the free rows; a free row at its bound whose Newton step
            # points out of the box is held there (and the others solved again)
            while True:
                d0, d1, d2 = _newton(f0, f1, f2, hxx, hxy, hxn, hyy, hyn, hnn, r0, r1_, r2_, q0, q1, q2)
                out0 = f0 and ((m0 >= q0 and d0 > 0.0) or (m0 <= -q0 and d0 < 0.0))
                out1 = f1 and ((m1 >= q1 and d1 > 0.0) or (m1 <= -q1 and d1 < 0.0))
                out2 = f2 and ((m2 >= q2 and d2 > 0.0) or (m2 <= -q2 and d2 < 0.0))
                if not (out0 or out1 or out2):
                    break
                if f0 + f1 + f2 - out0 - out1 - out2 == 0:  # all would leave: steepest descent
                    d0 = -r0 * q0 if f0 else 0.0
                    d1 = -r1_ * q1 if f1 else 0.0
                    d2 = -r2_ * q2 if f2 else 0.0
                    break
                f0, f1, f2 = f0 and not out0, f1 and not out1, f2 and not out2
            s0 = r0 * d0 + r1_ * d1 + r2_ * d2
            if not s0 < 0.0:  # not a descent direction (round-off): steepest descent
                d0, d1, d2 = (-r0 * q0 if f0 else 0.0), (-r1_ * q1 if f1 else 0.0), (-r2_ * q2 if f2 else 0.0)
                s0 = r0 * d0 + r1_ * d1 + r2_ * d2
                if not s0 < 0.0:
                    break
            # longest step ab before a moving row meets its bound (row ``hit``)
            ab = math.inf
            hit = -1
            if d0 != 0.0:
                ab, hit = ((q0 - m0) / d0 if d0 > 0.0 else (-q0 - m0) / d0), 0
            if d1 != 0.0:
                a = (q1 - m1) / d1 if d1 > 0.0 else (-q1 - m1) / d1
                if a < ab:
                    ab, hit = a, 1
            if d2 != 0.0:
                a = (q2 - m2) / d2 if d2 > 0.0 else (-q2 - m2) / d2
                if a < ab:
                    ab, hit = a, 2
            # ---- line search on s(a) = r(mu + a d) . d, the derivative of psi along d:
            # continuous and nondecreasing (psi is convex), smooth between the breakpoints
            # where a thruster meets or leaves its limit (known in closed form). Take a with
            # -|s(0)|/10 <= s(a) <= |s(0)|/100 (an almost exact line search that rather stops
            # short than overshoots), or ab if s < 0 up to there.
            small = 0.1 * -s0
            over = 0.01 * -s0
            lo, slo, ev_lo = 0.0, s0, ev
            a = 1.0 if ab > 1.0 else ab
            while True:  # a = 1 (the Newton step), then extrapolate while s < 0, up to ab
                if a == ab:
                    n0, n1, n2 = _to_bound(m0, m1, m2, d0, d1, d2, ab, hit, q0, q1, q2)
                else:
                    n0, n1, n2 = m0 + a * d0, m1 + a * d1, m2 + a * d2
                ev_a = evaluate(n0, n1, n2, t0, t1, t2)
                s = ev_a[12] * d0 + ev_a[13] * d1 + ev_a[14] * d2
                if s >= -small or a == ab:
                    break
                # secant through (lo, slo), (a, s) for the root, at least 4 a, at most ab
                grow = a + s * (lo - a) / (s - slo) if s > slo else math.inf
                lo, slo, ev_lo = a, s, ev_a
                a = 4.0 * a if grow < 4.0 * a else (1.5 * grow if 1.5 * grow < ab else ab)
                a = min(a, ab)
            if s <= 0.0 or (s <= over and not _breakpoints(m0, m1, m2, d0, d1, d2, lo, a, b, e1sq, e2sq, eb)):
                # s(a) in [-small, 0] (or s < 0 all the way to the bound ab), or a little
                # past the minimum on a smooth piece: take a
                m0, m1, m2, ev = n0, n1, n2, ev_a
                continue
            hi, shi, ev_hi = a, s, ev_a
            # bisect over the breakpoints in (lo, hi) for the smooth piece where s changes sign
            bps = _breakpoints(m0, m1, m2, d0, d1, d2, lo, hi, b, e1sq, e2sq, eb)
            i, j = 0, len(bps)
            while i < j:
                k = (i + j) // 2
                x = bps[k]
                evx = evaluate(m0 + x * d0, m1 + x * d1, m2 + x * d2, t0, t1, t2)
                sx = evx[12] * d0 + evx[13] * d1 + evx[14] * d2
                if sx < 0.0:
                    lo, slo, ev_lo, i = x, sx, evx, k + 1
                else:
                    hi, shi, ev_hi, j = x, sx, evx, k
            if slo >= -small and lo > 0.0:
                a, ev = lo, ev_lo
            elif shi <= over and hi < a:
                a, ev = hi, ev_hi
            else:
                # s is smooth on (lo, hi): Newton with s' = dv^T J dv, kept in the bracket
                dv0 = bx0 * d0 + by0 * d1 + bn0 * d2
                dv1 = bx1 * d0 + by1 * d1 + bn1 * d2
                dv2 = bx2 * d0 + by2 * d1 + bn2 * d2
                dv3 = bx3 * d0 + by3 * d1 + bn3 * d2
                dv4 = bx4 * d0 + by4 * d1 + bn4 * d2
                a = lo - slo * (hi - lo) / (shi - slo)
                side = stall = 0
                for _ in range(100):
                    ev = evaluate(m0 + a * d0, m1 + a * d1, m2 + a * d2, t0, t1, t2)
                    s = ev[12] * d0 + ev[13] * d1 + ev[14] * d2
                    if -small <= s <= over:
                        break
                    width = hi - lo
                    if s < 0.0:
                        lo, slo, ev_lo = a, s, ev
                        if side < 0:  # Illinois: the end kept twice counts half
                            shi *= 0.5
                        side = -1
                    else:
                        hi, shi, ev_hi = a, s, ev
                        if side > 0:
                            slo *= 0.5
                        side = 1
                    if hi - lo <= 1e-15 * hi:  # s is steeper than round-off resolves
                        a, ev = (lo, ev_lo) if lo > 0.0 else (hi, ev_hi)
                        break
                    sp = (
                        ev[5] * dv0 * dv0
                        + 2.0 * ev[6] * dv0 * dv1
                        + ev[7] * dv1 * dv1
                        + ev[8] * dv2 * dv2
                        + 2.0 * ev[9] * dv2 * dv3
                        + ev[10] * dv3 * dv3
                        + ev[11] * dv4 * dv4
                    )
                    stall = stall + 1 if hi - lo > 0.5 * width else 0
                    a_new = a - s / sp if sp > 0.0 else -1.0  # Newton
                    if not lo < a_new < hi:
                        a_new = lo - slo * (hi - lo) / (shi - slo)  # regula falsi (Illinois)
                    if stall >= 2 or not lo < a_new < hi:
                        # the bracket has not halved twice running (s flat at one end): bisect
                        a_new = 0.5 * (lo + hi)
                        stall = 0
                    a = a_new
                else:
                    a, ev = (lo, ev_lo) if lo > 0.0 else (hi, ev_hi)
            if a == ab:
                m0, m1, m2 = _to_bound(m0, m1, m2, d0, d1, d2, ab, hit, q0, q1, q2)
            else:
                m0, m1, m2 = m0 + a * d0, m1 + a * d1, m2 + a * d2
        return u0, u1, u2, u3, u4, m0, m1, m2, it, converged

    return solve


def _breakpoints(m0, m1, m2, d0, d1, d2, lo, hi, b, e1sq, e2sq, eb) -> list[float]:
    """Steps a in (lo, hi), sorted, where v = B^T (mu + a d) crosses a thruster's limit.

    A VSP meets its disc where |v_i + a dv_i|^2 = (w_i r_i)^2 (a quadratic in a), the BT an
    edge of its interval where v_BT + a dv_BT = +-w_BT r_BT.
    """
    bx4, by4, bn4 = b[4], b[9], b[14]
    out = []
    for c0, c1, e2 in ((0, 1, e1sq), (2, 3, e2sq)):
        p0 = b[c0] * m0 + b[5 + c0] * m1 + b[10 + c0] * m2
        p1 = b[c1] * m0 + b[5 + c1] * m1 + b[10 + c1] * m2
        z0 = b[c0] * d0 + b[5 + c0] * d1 + b[10 + c0] * d2
        z1 = b[c1] * d0 + b[5 + c1] * d1 + b[10 + c1] * d2
        qa = z0 * z0 + z1 * z1
        if qa > 0.0:
            qb = p0 * z0 + p1 * z1
            disc = qb * qb - qa * (p0 * p0 + p1 * p1 - e2)
            if disc > 0.0:
                root = math.sqrt(disc)
                for x in ((-qb - root) / qa, (-qb + root) / qa):
                    if lo < x < hi:
                        out.append(x)
    p = bx4 * m0 + by4 * m1 + bn4 * m2
    z = bx4 * d0 + by4 * d1 + bn4 * d2
    if z != 0.0:
        for x in ((eb - p) / z, (-eb - p) / z):
            if lo < x < hi:
                out.append(x)
    out.sort()
    return out


def _to_bound(m0, m1, m2, d0, d1, d2, a, hit, q0, q1, q2):
    """mu + a d where row ``hit`` meets its bound at a: put it exactly there, clip the rest."""
    n0, n1, n2 = m0 + a * d0, m1 + a * d1, m2 + a * d2
    n0 = q0 if n0 > q0 else (-q0 if n0 < -q0 else n0)
    n1 = q1 if n1 > q1 else (-q1 if n1 < -q1 else n1)
    n2 = q2 if n2 > q2 else (-q2 if n2 < -q2 else n2)
    if hit == 0:
        n0 = q0 if d0 > 0.0 else -q0
    elif hit == 1:
        n1 = q1 if d1 > 0.0 else -q1
    else:
        n2 = q2 if d2 > 0.0 else -q2
    return n0, n1, n2


def _newton(f0, f1, f2, hxx, hxy, hxn, hyy, hyn, hnn, r0, r1, r2, q0, q1, q2):
    """Solve (H_FF + delta I) d_F = -r_F on the free rows F; d = 0 elsewhere.

    delta = 1e-12 max diag(H_FF) keeps the step finite where H is singular (all thrusters
    saturated: psi is then linear along mu); the line search stops it at the box. Where
    H_FF vanishes, the direction is the gradient scaled to reach the box.
    """
    if f0 and f1 and f2:
        dmax = max(hxx, hyy, hnn)
        if dmax <= 0.0:
            return -r0 * q0, -r1 * q1, -r2 * q2
        delta = 1e-12 * dmax
        a, b, c, d, e, f = hxx + delta, hxy, hxn, hyy + delta, hyn, hnn + delta
        # symmetric 3 x 3 by cofactors
        c00 = d * f - e * e
        c01 = c * e - b * f
        c02 = b * e - c * d
        det = a * c00 + b * c01 + c * c02
        if not det > 0.0:
            return -r0 * q0, -r1 * q1, -r2 * q2
        c11 = a * f - c * c
        c12 = b * c - a * e
        c22 = a * d - b * b
        return (
            -(c00 * r0 + c01 * r1 + c02 * r2) / det,
            -(c01 * r0 + c11 * r1 + c12 * r2) / det,
            -(c02 * r0 + c12 * r1 + c22 * r2) / det,
        )
    if f0 + f1 + f2 == 2:
        if not f2:
            a, b, c, ra, rc, qa, qc = hxx, hxy, hyy, r0, r1, q0, q1
        elif not f1:
            a, b, c, ra, rc, qa, qc = hxx, hxn, hnn, r0, r2, q0, q2
        else:
            a, b, c, ra, rc, qa, qc = hyy, hyn, hnn, r1, r2, q1, q2
        dmax = max(a, c)
        if dmax <= 0.0:
            x, y = -ra * qa, -rc * qc
        else:
            delta = 1e-12 * dmax
            a += delta
            c += delta
            det = a * c - b * b
            if not det > 0.0:
                x, y = -ra * qa, -rc * qc
            else:
                x, y = -(c * ra - b * rc) / det, -(a * rc - b * ra) / det
        if not f2:
            return x, y, 0.0
        if not f1:
            return x, 0.0, y
        return 0.0, x, y
    if f0 + f1 + f2 == 1:
        if f0:
            return (-r0 / hxx if hxx > 0.0 else -r0 * q0), 0.0, 0.0
        if f1:
            return 0.0, (-r1 / hyy if hyy > 0.0 else -r1 * q1), 0.0
        return 0.0, 0.0, (-r2 / hnn if hnn > 0.0 else -r2 * q2)
    return 0.0, 0.0, 0.0


def _result(P: _Problem, tau: list[float], out) -> Allocation:
    u0, u1, u2, u3, u4, m0, m1, m2, it, converged = out
    t0, t1, t2 = tau
    (x0, x1, x2, x3, x4), (y0, y1, y2, y3, y4), (n0, n1, n2, n3, n4) = P.rows
    a0 = x0 * u0 + x1 * u1 + x2 * u2 + x3 * u3 + x4 * u4
    a1 = y0 * u0 + y1 * u1 + y2 * u2 + y3 * u3 + y4 * u4
    a2 = n0 * u0 + n1 * u1 + n2 * u2 + n3 * u3 + n4 * u4
    e0, e1, e2 = a0 - t0, a1 - t1, a2 - t2
    eps = P.params.tol * (1.0 + max(abs(t0), abs(t1), abs(t2)))
    floor = P.ulp * (1.0 + abs(m0) + abs(m1) + abs(m2))
    eps = max(eps, floor)
    s1, s2, sb = P.sat_edge
    sat = ()
    if u0 * u0 + u1 * u1 >= s1:
        sat += ("vsp1",)
    if u2 * u2 + u3 * u3 >= s2:
        sat += ("vsp2",)
    if abs(u4) >= sb:
        sat += ("bt",)
    # one read-only buffer, five views of it
    buf = np.array((u0, u1, u2, u3, u4, t0, t1, t2, a0, a1, a2, e0, e1, e2, m0, m1, m2))
    buf.flags.writeable = False
    return Allocation(
        buf[0:5],
        buf[5:8],
        buf[8:11],
        buf[11:14],
        abs(e0) <= eps and abs(e1) <= eps and abs(e2) <= eps,
        sat,
        buf[14:17],
        it,
        converged,
    )


def _clamped(P: _Problem, tau: list[float]) -> tuple[float, float, float]:
    """tau with each row beyond what the thrusters can give at all moved to +-2 T_j (same answer)."""
    out = []
    for tj, Tj in zip(tau, P.extent):
        lim = 2.0 * Tj
        out.append(lim if tj > lim else (-lim if tj < -lim else tj))
    return out[0], out[1], out[2]


def _warm(warm_start) -> tuple[float, float, float] | None:
    if warm_start is None:
        return None
    m = as_floats(warm_start, 3, "warm_start")
    return m[0], m[1], m[2]


def allocate(
    tau: ArrayLike,
    limits: ThrusterLimits | None = None,
    layout: ThrusterLayout | None = None,
    params: AllocationParams | None = None,
    *,
    B_e: ArrayLike | None = None,
    warm_start: ArrayLike | None = None,
) -> Allocation:
    """Thruster commands u_e for tau within the thrust limits: problem (*) of ``docs/allocation.md``.

    * If the generalised inverse (C.1) of tau is inside the limits, it is the answer.
    * Else, if the thrusters can give tau, the answer gives it exactly, with the least
      weighted norm u^T W u among all commands inside the limits that do.
    * Else tau is given up in priority order (by default X first, then Y; N is kept exactly if
      it can be, see ``docs/allocation.md`` for the one exception): the minimiser of
      1/2 u^T W u + sum_j q_j |(B_e u - tau)_j| over the limits.

    Parameters
    ----------
    tau : array_like, shape (3,)
        Commanded generalised force [X N, Y N, N N m] in {b} (x forward, y starboard, N
        positive turning to starboard).
    limits : ThrusterLimits, optional
        Each VSP's (x, y) in a disc of radius ``vsp_max``, |BT| <= ``bt_max`` (defaults).
    layout : ThrusterLayout, optional
        Thruster positions (Table 6.2.1b); B_e = :func:`thrust_configuration` (layout).
    params : AllocationParams, optional
        Priority and thruster weights, tolerance.
    B_e : array_like, shape (3, 5), keyword-only, optional
        Use this B_e instead of one from ``layout`` (e.g. ``sim.thrust_matrix``); columns in
        the order of u_e (a VSP's two columns must be its x and y force).
    warm_start : array_like, shape (3,), keyword-only, optional
        Dual variables to start from, e.g. ``previous.multipliers`` (see :class:`Allocator`).

    Returns
    -------
    Allocation

    Raises
    ------
    ShapeError, NonFiniteError, ParameterError
        For bad tau, warm_start, limits, layout, B_e or params (the message names the value).
    """
    P = _problem(B_e, layout, limits, params)
    t = as_floats(tau, 3, "tau")
    c0, c1, c2 = _clamped(P, t)
    p = P.params
    out = P.solve(c0, c1, c2, _warm(warm_start), p.tol, p.max_iter)
    return _result(P, t, out)


@dataclass
class Allocator:
    """:func:`allocate` with its constants prepared once and a warm start from the last call.

    The state is the previous call's dual variables: at 100 Hz the commanded tau changes
    little between calls, and starting the Newton iteration there saves most iterations when
    the thrusters saturate (see ``benchmarks/allocation.py``). The result does not depend on
    the warm start (the problem has one solution); only the time to find it does.

    Parameters
    ----------
    limits : ThrusterLimits
    layout : ThrusterLayout
    params : AllocationParams
    B_e : array_like (3, 5), optional
        Instead of ``layout`` (e.g. ``sim.thrust_matrix``).
    warm : bool
        Start from the previous call's multipliers (default True).

    Examples
    --------
    >>> alloc = Allocator()
    >>> a = alloc((1.0, 0.5, 0.2))
    >>> a.feasible
    True
    """

    limits: ThrusterLimits = field(default_factory=ThrusterLimits)
    layout: ThrusterLayout | None = None
    params: AllocationParams = field(default_factory=AllocationParams)
    B_e: np.ndarray | None = None
    warm: bool = True

    def __post_init__(self) -> None:
        self._problem = _problem(self.B_e, self.layout, self.limits, self.params)
        self._mu: tuple[float, float, float] | None = None

    @property
    def thrust_matrix(self) -> np.ndarray:
        """The B_e this allocator uses, shape (3, 5)."""
        return self._problem.B.copy()

    def reset(self) -> None:
        """Forget the warm start."""
        self._mu = None

    def axis_limits(self) -> tuple[float, float, float]:
        """The largest |X| [N], |Y| [N], |N| [N m] the thrusters reach, one axis at a time.

        Found by allocating a request far out of reach along each axis (+ and -) and reading
        the achieved component (CSEI: 2.06 N, 4.50 N, 1.97 N m; the yaw moment comes with a
        side force, which the allocator gives up first). Not warm-started, not cached.
        """
        P = self._problem
        best = [0.0, 0.0, 0.0]
        big = 1e3
        for j in range(3):
            for sign in (1.0, -1.0):
                t = [0.0, 0.0, 0.0]
                t[j] = sign * big
                c0, c1, c2 = _clamped(P, t)
                out = P.solve(c0, c1, c2, None, P.params.tol, P.params.max_iter)
                best[j] = max(best[j], abs(float(_result(P, t, out).tau_achieved[j])))
        return tuple(best)

    def __call__(self, tau) -> Allocation:
        """Allocate ``tau`` [X N, Y N, N N m]; see :func:`allocate`."""
        P = self._problem
        t = as_floats(tau, 3, "tau")
        c0, c1, c2 = _clamped(P, t)
        p = P.params
        out = P.solve(c0, c1, c2, self._mu if self.warm else None, p.tol, p.max_iter)
        if self.warm:
            self._mu = (out[5], out[6], out[7])
        return _result(P, t, out)
