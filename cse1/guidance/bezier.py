"""Septic Bezier path generator: eta_d(s), its s-derivatives and the speed assignment (thesis 5.2, 2.2.4-2.2.6).

One septic Bezier curve (5.2.1)-(5.2.3) per WP segment, joined C^3 at the WPs ((5.2.7), third
row corrected), kept in straight corridors (5.2.8), the free control points placed
pragmatically (5.2.9)-(5.2.10) or by optimisation (5.2.11): the hybrid parametric path (2.2.4)
eta_d(s) = [x_d, y_d, psi_d], psi_d = atan2(y_d^s, x_d^s) (5.2.4), with the speed assignment
v_d(s, t) = U_ref(t) / |p_d^s(s)| (2.2.6a) that the maneuvering controller (5.3, App. B) follows.
:class:`BezierParams`: Table 6.5.1's defaults and cse1's switches (``method`` "pragmatic",
"brute" or "slsqp"; ``heading`` "bisector" or the thesis' "leg", ``BezierParams.thesis()``).
:class:`BezierPath`: the path, extendable WP by WP (``eta_d(s)`` to ``eta_d_s3(s)``,
``evaluate``, ``speed``, ``speed_profile``, curvature, ``closest``, ``deviation`` (6.5.2)).
Functions: :func:`bernstein`, :func:`bezier_point`, :func:`c3_next_points`,
:func:`heading_derivatives`, :func:`corridor_breadth`, :func:`pragmatic_points`,
:func:`leg_heading`, :func:`bisector_heading`. Frames: x North, y East, psi from North towards
East, wrapped to [-pi, pi); kappa > 0 turns to starboard. Derivations, differences: ``docs/bezier.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from math import comb
from typing import Any, NamedTuple

import numpy as np

from cse1 import checks
from cse1.checks import Params
from cse1.errors import InputError, NonFiniteError, ParameterError, ShapeError

__all__ = [
    "DEGREE",
    "POWER_MATRIX",
    "THESIS_C3_MATRIX",
    "BezierParams",
    "BezierPath",
    "BezierSegment",
    "CurvatureInfeasibleError",
    "Deviation",
    "PathReference",
    "PathSample",
    "SpeedAssignment",
    "bernstein",
    "bezier_point",
    "bisector_heading",
    "c3_next_points",
    "c3_next_points_as_printed",
    "corridor_breadth",
    "corridor_lhs",
    "curvature_from_derivatives",
    "heading_derivatives",
    "in_corridor",
    "leg_heading",
    "power_coefficients",
    "pragmatic_points",
]

#: Degree of the segments: septic, n = 7, eight control points P0..P7 (5.2.1; the text's "n = 8"
#: is a slip, ERRATA.md).
DEGREE = 7
_N1 = DEGREE + 1
_TWO_PI = 2.0 * math.pi

#: (5.2.3b): b_ij = (-1)^(i-j) C(n, i) C(i, j); B(theta) = [1, theta, ..., theta^n] M P (5.2.3a).
POWER_MATRIX = np.array(
    [[(-1) ** (i - j) * comb(DEGREE, i) * comb(i, j) if j <= i else 0 for j in range(_N1)] for i in range(_N1)],
    dtype=float,
)

#: The matrix of (5.2.7) as printed (it is right; the slip is in the third row's right-hand side).
THESIS_C3_MATRIX = np.array([[1.0, 0.0, 0.0], [-2.0, 1.0, 0.0], [3.0, -3.0, 1.0]])

_MAX_ORDER = 4  # psi_d^{3s} needs p_d^{4s}


class CurvatureInfeasibleError(ParameterError):
    """No placement of the free control points meets kappa_max (with the corridor, if enforced).

    A :class:`~cse1.errors.ParameterError` (and so an ``InputError`` and a ``ValueError``): the
    message names kappa_max, the best curvature found and the segment.
    """


# ------------------------------------------------------------------------------------------------
# Parameters
# ------------------------------------------------------------------------------------------------

_METHODS = ("pragmatic", "brute", "slsqp")
_HEADINGS = ("leg", "bisector")
_ON_INFEASIBLE = ("raise", "relax")


@dataclass(frozen=True)
class BezierParams(Params):
    """Parameters of the path generator (defaults: Table 6.5.1 on the 3 m grid, dX = 3 m).

    Parameters
    ----------
    kappa_max : float
        Upper bound on the path curvature [1/m] (Table 6.5.1: 3, both approaches; the thesis
        notes that 2 was too restrictive for its optimal approach). Enforced for every segment
        on a grid of ``n_check`` points per segment; see ``on_infeasible``.
    zeta : float
        Corridor breadth zeta [m] when none is given per leg (Table 6.5.1: dX/2 = 1.5 m). The
        corridor is the set of points within zeta/2 of the WP segment (5.2.8).
    mu : float
        Scaling factor of the pragmatic placement (5.2.9) (Table 6.5.1a: 6), >= 1.
    delta_min : float
        Cap on delta in (5.2.10) [m] (Table 6.5.1a: "delta_min" = 2 m; read as the delta_c of
        (5.2.10), see ``docs/bezier.md``).
    n_ss : int
        Number of feasible candidates of the brute-force optimisation (Table 6.5.1b: 40).
    delta_max : float
        Upper bound on the distance between two WPs, Delta_max [m] (Table 6.5.1b: 2 dX = 6 m):
        the length of the artificial next leg of the worst-case curvature check (5.2.11d).
    method : {"pragmatic", "brute", "slsqp"}
        Placement of P4..P6: (5.2.9)-(5.2.10); (5.2.11) by brute force over ``n_ss`` candidates
        (the thesis' "optimal" approach); or (5.2.11) by scipy's SLSQP started from the brute
        force's best candidate.
    heading : {"bisector", "leg"}
        Desired heading at the next WP. "leg": the leg direction (5.2.6, corrected) - the thesis,
        which knows one WP ahead. "bisector" (default, beyond the thesis, Fig. 7.2.1): when the WP
        after it is known, the bisector of the two legs, and the exact corridor of the next leg;
        without it, the same as "leg". On Table 6.5.1's corridor the thesis heading makes the
        pragmatic placement infeasible at kappa_max = 3 on the evaluation WPs (docs/bezier.md).
    corridor : bool
        Enforce the corridor: the convex hull of each segment's control points within zeta/2
        of its leg ((5.2.8) where the next leg is unknown). False: only kappa_max and the
        ordering constraints of (5.2.11b).
    on_infeasible : {"raise", "relax"}
        If no placement meets kappa_max: raise :class:`CurvatureInfeasibleError`, or relax - drop
        the corridor for that segment and, if kappa_max is still exceeded, keep the least curved
        placement found; the segment records ``corridor_ok`` and ``feasible``.
    min_leg : float
        WPs closer than this to the previous WP [m] are merged (dropped): a segment needs room.
    n_check : int
        Points per segment (theta grid) of the curvature checks.
    worst_case_next : bool
        Apply (5.2.11d) (the worst-case next segment, a +-90 deg turn) in the optimisation.
    """

    kappa_max: float = 3.0
    zeta: float = 1.5
    mu: float = 6.0
    delta_min: float = 2.0
    n_ss: int = 40
    delta_max: float = 6.0
    method: str = "pragmatic"
    heading: str = "bisector"
    corridor: bool = True
    on_infeasible: str = "raise"
    min_leg: float = 0.1
    n_check: int = 129
    worst_case_next: bool = True

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "kappa_max", checks.positive(self.kappa_max, "kappa_max", "1/m"))
        set_(self, "zeta", checks.positive(self.zeta, "zeta", "m"))
        mu = checks.real(self.mu, "mu", "-")
        if mu < 1.0:
            raise ParameterError(f"mu must be >= 1 (P5, P6 between P4 and P7, (5.2.9)), got {self.mu!r}")
        set_(self, "mu", mu)
        set_(self, "delta_min", checks.positive(self.delta_min, "delta_min", "m"))
        set_(self, "delta_max", checks.positive(self.delta_max, "delta_max", "m"))
        set_(self, "min_leg", checks.positive(self.min_leg, "min_leg", "m"))
        for name, low in (("n_ss", 1), ("n_check", 9)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or int(v) < low:
                raise ParameterError(f"{name} must be an integer >= {low}, got {v!r}")
            set_(self, name, int(v))
        for name, allowed in (("method", _METHODS), ("heading", _HEADINGS), ("on_infeasible", _ON_INFEASIBLE)):
            if getattr(self, name) not in allowed:
                raise ParameterError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        for name in ("corridor", "worst_case_next"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} must be True or False, got {getattr(self, name)!r}")

    @classmethod
    def thesis(cls, **changes: Any) -> BezierParams:
        """The thesis' switches: heading along the leg (5.2.6), one WP ahead; Table 6.5.1 values.

        Note that with the corridor enforced, the pragmatic placement is infeasible at
        kappa_max = 3 on the evaluation WPs (the thesis' own pragmatic delta = delta_min = 2 m
        could not have met (5.2.8) with zeta = 1.5 m); ``corridor=False`` reproduces that run.
        """
        return cls(heading="leg", **changes)


# ------------------------------------------------------------------------------------------------
# Input helpers
# ------------------------------------------------------------------------------------------------


def _point(value: Any, name: str) -> np.ndarray:
    try:
        p = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a point (x North m, y East m), got {value!r}") from None
    if p.shape != (2,):
        raise ShapeError(f"{name} must be a point of shape (2,) (x North, y East) [m], got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    return p


def _points(value: Any, name: str) -> np.ndarray:
    try:
        p = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an (N, 2) array of points [m], got {value!r}") from None
    if p.ndim == 1 and p.shape == (2,):
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 2:
        raise ShapeError(f"{name} must have shape (N, 2) (x North, y East) [m], got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        bad = np.argwhere(~np.isfinite(p))[0]
        raise NonFiniteError(f"{name} must be finite, found {p[tuple(bad)]!r} at index {tuple(int(b) for b in bad)}")
    return p


def _ctrl(value: Any, name: str = "control_points") -> np.ndarray:
    P = np.asarray(value, dtype=float)
    if P.ndim < 2 or P.shape[-1] != 2:
        raise ShapeError(f"{name} must have shape (..., n+1, 2), got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        raise NonFiniteError(f"{name} must be finite")
    return P


def _theta(value: Any) -> np.ndarray:
    th = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(th)):
        raise NonFiniteError(f"theta must be finite, got {value!r}")
    if np.any(th < 0.0) or np.any(th > 1.0):
        raise InputError(f"theta must lie in [0, 1], got values in [{th.min()!r}, {th.max()!r}]")
    return th


def _order(order: Any, n: int) -> int:
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ParameterError(f"order must be a non-negative integer, got {order!r}")
    return int(order)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / math.hypot(v[0], v[1])


def _wrap(a):
    return (np.asarray(a) + np.pi) % _TWO_PI - np.pi


# ------------------------------------------------------------------------------------------------
# Bernstein basis and Bezier curves (5.2.1)-(5.2.3)
# ------------------------------------------------------------------------------------------------


def bernstein(theta, n: int = DEGREE, order: int = 0) -> np.ndarray:
    """Bernstein polynomials b_i^n(theta) (5.2.2), or their derivatives, for i = 0..n.

    d^r/dtheta^r b_i^n = n!/(n-r)! sum_{k=0}^{r} (-1)^(r-k) C(r, k) b_{i-k}^{n-r}, with
    b_j^m = 0 for j < 0 or j > m (the derivative of a degree-n Bernstein polynomial is a
    combination of degree n-r ones).

    Parameters
    ----------
    theta : float or array
        Curve parameter(s) in [0, 1].
    n : int
        Degree (default 7).
    order : int
        Derivative order r >= 0 (orders above n give zeros).

    Returns
    -------
    (..., n+1) array
        ``out[..., i]`` = the r-th derivative of b_i^n at theta.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ParameterError(f"n must be a non-negative integer, got {n!r}")
    r = _order(order, n)
    th = _theta(theta)
    out = np.zeros(th.shape + (n + 1,))
    if r > n:
        return out
    m = n - r
    # degree-m basis
    i = np.arange(m + 1)
    coef = np.array([comb(m, k) for k in range(m + 1)], dtype=float)
    base = coef * th[..., None] ** i * (1.0 - th[..., None]) ** (m - i)
    fac = math.factorial(n) / math.factorial(m)
    for k in range(r + 1):
        out[..., k:k + m + 1] += fac * (-1) ** (r - k) * comb(r, k) * base
    return out


def bezier_point(control_points, theta, order: int = 0) -> np.ndarray:
    """A Bezier curve (5.2.1) or its r-th derivative, B^(r)(theta) = sum_i b_i^n(r)(theta) P_i.

    Parameters
    ----------
    control_points : (n+1, 2) array
        P_0..P_n [m].
    theta : float or array in [0, 1]
    order : int
        Derivative order r (d^r B / dtheta^r).

    Returns
    -------
    (..., 2) array [m]
    """
    P = _ctrl(control_points)
    if P.ndim != 2:
        raise ShapeError(f"control_points must have shape (n+1, 2), got {P.shape}")
    return bernstein(theta, P.shape[0] - 1, order) @ P


def power_coefficients(control_points) -> np.ndarray:
    """Coefficients a_j of B(theta) = sum_j a_j theta^j, a = M P with M of (5.2.3): (8, 2) [m]."""
    P = _ctrl(control_points)
    if P.shape[-2] != _N1:
        raise ShapeError(f"control_points must have 8 rows (septic curve), got shape {P.shape}")
    return POWER_MATRIX @ P


# derivative of the power basis: coefficient of theta^j in d^r/dtheta^r sum_k a_k theta^k is
# a_{j+r} (j+r)!/j!.  _DERIV[r] maps a (8,) -> (8,) coefficients of the r-th derivative.
_DERIV = np.zeros((_MAX_ORDER + 1, _N1, _N1))
for _r in range(_MAX_ORDER + 1):
    for _j in range(_N1 - _r):
        _DERIV[_r, _j, _j + _r] = math.factorial(_j + _r) / math.factorial(_j)
# (8 ctrl) -> (8 powers, 5 orders) : _EVAL[j, r, i] = coefficient of theta^j in B^(r) per P_i
_EVAL = np.einsum("rjk,ki->jri", _DERIV, POWER_MATRIX)


def _segment_table(P: np.ndarray) -> np.ndarray:
    """(8, 10) matrix C so that [1, th, ..., th^7] @ C = [B, B', B'', B''', B''''] flattened (x, y)."""
    return np.einsum("jri,id->jrd", _EVAL, P).reshape(_N1, 2 * (_MAX_ORDER + 1))


# ------------------------------------------------------------------------------------------------
# C^3 continuity (5.2.7)
# ------------------------------------------------------------------------------------------------


def c3_next_points(previous) -> np.ndarray:
    """P1, P2, P3 of the next segment that make the joint C^3 (derived; (5.2.7) corrected).

    Both segments are septic and span one unit of s each, so C^r at the joint means
    Q^(r)(0) = P^(r)(1), i.e. forward differences of Q equal backward differences of P::

        r = 1:  7 (Q1 - Q0) = 7 (P7 - P6)                       ->  Q1 = 2 P7 - P6
        r = 2:  42 (Q2 - 2 Q1 + Q0) = 42 (P7 - 2 P6 + P5)       ->  Q2 = 4 P7 - 4 P6 + P5
        r = 3:  210 (Q3 - 3 Q2 + 3 Q1 - Q0)
                  = 210 (P7 - 3 P6 + 3 P5 - P4)                  ->  Q3 = 8 P7 - 12 P6 + 6 P5 - P4

    with Q0 = P7. In the matrix form of (5.2.7), [[1,0,0],[-2,1,0],[3,-3,1]] [Q1,Q2,Q3] =
    [2P7 - P6, -2P6 + P5, 2P7 - 3P6 + 3P5 - P4]: the thesis prints "- 3P5" in the third row.

    Parameters
    ----------
    previous : (8, 2) array
        The previous segment's control points (only P4..P7 are used).

    Returns
    -------
    (3, 2) array
        Q1, Q2, Q3 [m].
    """
    P = _ctrl(previous, "previous")
    if P.shape[-2] != _N1:
        raise ShapeError(f"previous must have 8 control points, got shape {P.shape}")
    P4, P5, P6, P7 = P[..., 4, :], P[..., 5, :], P[..., 6, :], P[..., 7, :]
    return np.stack([2 * P7 - P6, 4 * P7 - 4 * P6 + P5, 8 * P7 - 12 * P6 + 6 * P5 - P4], axis=-2)


def c3_next_points_as_printed(previous) -> np.ndarray:
    """Q1..Q3 from (5.2.7) exactly as printed (third row 2P7 - 3P6 - 3P5 - P4): for comparison only.

    The first two rows are right (C^1, C^2 hold); the third derivative jumps by 210 * 6 P5.
    """
    P = _ctrl(previous, "previous")
    P4, P5, P6, P7 = P[4], P[5], P[6], P[7]
    rhs = np.stack([2 * P7 - P6, -2 * P6 + P5, 2 * P7 - 3 * P6 - 3 * P5 - P4])
    return np.linalg.solve(THESIS_C3_MATRIX, rhs)


# ------------------------------------------------------------------------------------------------
# Heading and curvature from the path derivatives (5.2.4)-(5.2.5)
# ------------------------------------------------------------------------------------------------


def heading_derivatives(d1, d2, d3, d4=None):
    """psi_d = atan2(y^s, x^s) (5.2.4) and its s-derivatives (5.2.5), in closed form.

    With c = x^s y^2s - x^2s y^s and q = |p^s|^2 (so psi^s = c / q)::

        psi^s   = c / q                                                      (5.2.5a)
        psi^2s  = c' / q - c q' / q^2                                        (5.2.5b)
        psi^3s  = c'' / q - 2 c' q' / q^2 - c q'' / q^2 + 2 c q'^2 / q^3     (cse1)

    c' = x^s y^3s - x^3s y^s, c'' = x^2s y^3s + x^s y^4s - x^4s y^s - x^3s y^2s,
    q' = 2 (x^s x^2s + y^s y^2s), q'' = 2 (|p^2s|^2 + x^s x^3s + y^s y^3s). (5.2.5b) as printed
    is the second line with q' written out.

    Parameters
    ----------
    d1, d2, d3 : (..., 2) arrays
        p^s, p^2s, p^3s.
    d4 : (..., 2) array, optional
        p^4s; needed only for psi^3s (returned as None without it).

    Returns
    -------
    psi, psi_s, psi_s2, psi_s3 : arrays of shape (...)
        psi wrapped to [-pi, pi). Where p^s = 0 the heading is undefined: NaN (no warning).
    """
    d1, d2, d3 = (np.asarray(v, dtype=float) for v in (d1, d2, d3))
    x1, y1, x2, y2, x3, y3 = d1[..., 0], d1[..., 1], d2[..., 0], d2[..., 1], d3[..., 0], d3[..., 1]
    c = x1 * y2 - x2 * y1
    q = x1 * x1 + y1 * y1
    c1 = x1 * y3 - x3 * y1
    q1 = 2.0 * (x1 * x2 + y1 * y2)
    with np.errstate(divide="ignore", invalid="ignore"):
        psi = np.where(q > 0, _wrap(np.arctan2(y1, x1)), np.nan)
        psi_s = c / q
        psi_s2 = c1 / q - c * q1 / q**2
        psi_s3 = None
        if d4 is not None:
            d4 = np.asarray(d4, dtype=float)
            x4, y4 = d4[..., 0], d4[..., 1]
            c2 = x2 * y3 + x1 * y4 - x4 * y1 - x3 * y2
            q2 = 2.0 * (x2 * x2 + y2 * y2 + x1 * x3 + y1 * y3)
            psi_s3 = c2 / q - 2.0 * c1 * q1 / q**2 - c * q2 / q**2 + 2.0 * c * q1**2 / q**3
    return psi, psi_s, psi_s2, psi_s3


def curvature_from_derivatives(d1, d2) -> np.ndarray:
    """Signed curvature kappa = (x' y'' - x'' y') / |p'|^3 [1/m] (> 0 turning to starboard).

    Parameter-independent (any regular parametrisation). Where p' = 0: +-inf or NaN, no warning.
    """
    d1 = np.asarray(d1, dtype=float)
    d2 = np.asarray(d2, dtype=float)
    c = d1[..., 0] * d2[..., 1] - d2[..., 0] * d1[..., 1]
    q = d1[..., 0] ** 2 + d1[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        return c / q**1.5


# ------------------------------------------------------------------------------------------------
# Headings at the WPs (5.2.6) and corridors (5.2.8)
# ------------------------------------------------------------------------------------------------


def leg_heading(p_k, p_k1) -> float:
    """Desired heading at p_{k+1}: the leg direction atan2(y_{k+1} - y_k, x_{k+1} - x_k) (5.2.6, corrected).

    The thesis prints atan2(x_{k+1} - x_k, y_{k+1} - y_k) (ERRATA.md). Raises InputError for a
    zero-length leg.
    """
    a, b = _point(p_k, "p_k"), _point(p_k1, "p_k1")
    d = b - a
    if math.hypot(d[0], d[1]) == 0.0:
        raise InputError(f"p_k and p_k1 coincide at {a.tolist()}: a zero-length leg has no heading")
    return float(_wrap(math.atan2(d[1], d[0])))


def bisector_heading(p_k, p_k1, p_k2) -> float:
    """Heading at p_{k+1} along the bisector of the legs k -> k+1 and k+1 -> k+2 (beyond the thesis).

    The direction of u_k + u_{k+1} (unit leg vectors): the tangent turns half-way at the WP, so
    the turn is split between the two segments instead of being made entirely in the next one.
    For a reversal (u_k + u_{k+1} = 0) it falls back to the leg direction (5.2.6).
    """
    a, b, c = _point(p_k, "p_k"), _point(p_k1, "p_k1"), _point(p_k2, "p_k2")
    u1, u2 = b - a, c - b
    n1, n2 = math.hypot(*u1), math.hypot(*u2)
    if n1 == 0.0 or n2 == 0.0:
        raise InputError("bisector_heading: consecutive WPs coincide (zero-length leg)")
    t = u1 / n1 + u2 / n2
    if math.hypot(*t) < 1e-9:
        t = u1
    return float(_wrap(math.atan2(t[1], t[0])))


def corridor_lhs(control_points) -> np.ndarray:
    """Left-hand sides of (5.2.8a-c): |P7 - P6|, |3P7 - 4P6 + P5|, |7P7 - 12P6 + 6P5 - P4| [m].

    They equal |Q_i - Q0|, i = 1, 2, 3, for the next segment's C^3 points (:func:`c3_next_points`):
    (5.2.8) keeps those within zeta/2 of the WP. Compare with zeta_{k+1}/2.
    """
    P = _ctrl(control_points)
    P4, P5, P6, P7 = P[..., 4, :], P[..., 5, :], P[..., 6, :], P[..., 7, :]
    v = np.stack([P7 - P6, 3 * P7 - 4 * P6 + P5, 7 * P7 - 12 * P6 + 6 * P5 - P4], axis=-2)
    return np.hypot(v[..., 0], v[..., 1])


def _dist_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    L2 = float(ab @ ab)
    ap = points - a
    if L2 == 0.0:
        return np.hypot(ap[..., 0], ap[..., 1])
    f = np.clip((ap @ ab) / L2, 0.0, 1.0)
    d = ap - f[..., None] * ab
    return np.hypot(d[..., 0], d[..., 1])


def in_corridor(points, p_k, p_k1, zeta: float, tol: float = 1e-9) -> np.ndarray:
    """Whether points lie in the corridor of breadth zeta: within zeta/2 of the segment [p_k, p_k1].

    The corridor (Fig. 5.2.1) is convex, so a Bezier segment whose control points are all in it
    lies in it entirely (convex hull property). Returns a bool array of shape (N,).
    """
    P = _points(points, "points")
    z = checks.positive(zeta, "zeta", "m")
    return _dist_to_segment(P, _point(p_k, "p_k"), _point(p_k1, "p_k1")) <= 0.5 * z + tol


def corridor_breadth(p_k, p_k1, occupancy, cell, *, outside_obstructed: bool = True, scale: float = 1.0) -> float:
    """Corridor breadth zeta of a WP leg from an occupancy grid (Fig. 5.2.1; "future work" in 6.5.2).

    zeta = ``scale`` x the shortest distance from the segment [p_k, p_k1] to an obstructed cell,
    each cell the closed square [i dX, (i+1) dX] x [j dY, (j+1) dY] (``occupancy[i, j]``). With
    scale = 1 (Fig. 5.2.1's caption read literally) the corridor, of half-width zeta/2, keeps the
    path at least zeta/2 from every obstructed cell; scale = 2 lets it touch the nearest one.

    Parameters
    ----------
    p_k, p_k1 : (2,) points [m]
    occupancy : (nx, ny) bool array
    cell : (dX, dY) [m]
    outside_obstructed : bool
        Count the outside of the map as obstructed (the map edge is a shore), as cse1's hybrid
        A* does. False: only the obstructed cells.
    scale : float > 0

    Returns
    -------
    float
        zeta [m]: 0 if the segment touches an obstructed cell (or leaves the map); +inf if there is
        nothing obstructed at all. A zeta of 0 makes every placement infeasible - the caller
        (the planner) should not send such a leg.
    """
    a, b = _point(p_k, "p_k"), _point(p_k1, "p_k1")
    occ = np.asarray(occupancy)
    if occ.ndim != 2:
        raise ShapeError(f"occupancy must be a 2-D array, got shape {occ.shape}")
    occ = occ.astype(bool)
    try:
        dX, dY = (float(v) for v in cell)
    except (TypeError, ValueError):
        raise InputError(f"cell must be (dX, dY) [m], got {cell!r}") from None
    dX = checks.positive(dX, "cell[0] (dX)", "m")
    dY = checks.positive(dY, "cell[1] (dY)", "m")
    sc = checks.positive(scale, "scale", "-")
    best = math.inf
    if outside_obstructed:
        Lx, Ly = occ.shape[0] * dX, occ.shape[1] * dY
        for p in (a, b):
            best = min(best, max(0.0, min(p[0], Lx - p[0], p[1], Ly - p[1])))
    ij = np.argwhere(occ)
    if ij.size:
        lo = ij * np.array([dX, dY])
        hi = lo + np.array([dX, dY])
        best = min(best, float(_segment_box_distance(a, b, lo, hi).min()))
    return sc * best


def _segment_box_distance(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance from segment [a, b] to each axis-aligned box [lo, hi] (K, 2): (K,), 0 on contact."""
    d = b - a
    # Liang-Barsky: does the segment meet the box?
    t0 = np.zeros(lo.shape[0])
    t1 = np.ones(lo.shape[0])
    hit = np.ones(lo.shape[0], dtype=bool)
    for k in range(2):
        if d[k] == 0.0:
            hit &= (a[k] >= lo[:, k]) & (a[k] <= hi[:, k])
        else:
            ta = (lo[:, k] - a[k]) / d[k]
            tb = (hi[:, k] - a[k]) / d[k]
            t0 = np.maximum(t0, np.minimum(ta, tb))
            t1 = np.minimum(t1, np.maximum(ta, tb))
    hit &= t0 <= t1
    # disjoint convex sets: the distance is between a vertex of one and the other set
    def point_box(p):
        dx = np.maximum(np.maximum(lo[:, 0] - p[0], 0.0), p[0] - hi[:, 0])
        dy = np.maximum(np.maximum(lo[:, 1] - p[1], 0.0), p[1] - hi[:, 1])
        return np.hypot(dx, dy)

    dist = np.minimum(point_box(a), point_box(b))
    corners = np.stack([lo, np.c_[lo[:, 0], hi[:, 1]], hi, np.c_[hi[:, 0], lo[:, 1]]], axis=1)  # (K, 4, 2)
    dist = np.minimum(dist, _dist_to_segment(corners.reshape(-1, 2), a, b).reshape(-1, 4).min(axis=1))
    return np.where(hit, 0.0, dist)


# ------------------------------------------------------------------------------------------------
# Placement of P4..P6 (5.2.9)-(5.2.11)
# ------------------------------------------------------------------------------------------------


class Placement(NamedTuple):
    """Result of a placement (internal, also stored on the segment).

    d = (d4, d5, d6): P4, P5, P6 as distances back from the WP along its heading t
    (P_i = p_{k+1} - d_i t); kappa [1/m] the max |kappa| of the segment, kappa_next that of the
    worst-case next segment (5.2.11d) (NaN if not evaluated); length [m]; feasible = kappa <=
    kappa_max; candidates = number of candidates evaluated.
    """

    d: tuple[float, float, float]
    control_points: np.ndarray
    kappa: float
    kappa_next: float
    length: float
    feasible: bool
    candidates: int


def pragmatic_points(p_k1, psi: float, delta: float, mu: float) -> np.ndarray:
    """P4, P5, P6 of (5.2.9): p_{k+1} - (delta, delta/mu, delta/(2 mu)) [cos psi, sin psi]. (3, 2) [m]."""
    p = _point(p_k1, "p_k1")
    t = np.array([math.cos(psi), math.sin(psi)])
    return p - np.outer([delta, delta / mu, delta / (2.0 * mu)], t)


@dataclass(frozen=True, eq=False)
class _Geometry:
    """Everything a placement of segment k needs (internal)."""

    head: np.ndarray           # (4, 2) P0..P3 (fixed by the start or by (5.2.7))
    p_k: np.ndarray
    p_k1: np.ndarray
    t: np.ndarray              # unit heading at p_{k+1}
    u_k: np.ndarray            # unit vector of leg k
    L: float                   # leg length
    u_next: np.ndarray | None  # unit vector of the next leg, if known
    L_next: float
    zeta: float                # corridor of this leg
    zeta_next: float           # corridor assumed for the next leg

    @property
    def cross(self) -> float:
        return abs(self.t[0] * self.u_k[1] - self.t[1] * self.u_k[0])

    @property
    def next_dot(self) -> float:
        return float(self.t @ self.u_next) if self.u_next is not None else -1.0

    @property
    def next_cross(self) -> float:
        return abs(self.t[0] * self.u_next[1] - self.t[1] * self.u_next[0]) if self.u_next is not None else 1.0


# a = (a1, a2, a3) = A_Q d: the next segment's |Q_i - Q0| along t, from (5.2.7)
_A_Q = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 4.0], [1.0, -6.0, 12.0]])


def _a3_cap(g: _Geometry, cap_unknown: float) -> float:
    """Largest a3 = |Q3 - Q0|: half the next leg's length if known, else ``cap_unknown``.

    (Q3 within the disc of radius |p_{k+2} - p_{k+1}|/2 around the WP leaves room for the next
    segment's P4 whatever its end heading turns out to be - the counterpart of d4 <= L/2.)
    """
    if g.u_next is not None:
        return 0.5 * g.L_next
    return cap_unknown


def _linear_constraints(g: _Geometry, params: BezierParams, corridor: bool) -> tuple[np.ndarray, np.ndarray]:
    """A d <= b for d = (d4, d5, d6) (rows 3 and 4 are the upper bounds of d4; see ``_place_optimal``)."""
    L = g.L
    eps = 1e-3 * L
    rows = [[0.0, 0.0, -1.0], [0.0, -1.0, 1.0], [-1.0, 1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0],
            [0.0, 1.0, -3.0], [-1.0, 5.0, -8.0], list(_A_Q[2])]
    rhs = [-eps, 0.0, 0.0,
           0.5 * L * float(g.t @ g.u_k),              # P4..P6 in the second half of the leg (as (5.2.10))
           float(g.t @ (g.p_k1 - g.head[3])),         # P3 before P4 along t
           0.0, 0.0,                                  # Q1 <= Q2 <= Q3 (next segment, via (5.2.7))
           _a3_cap(g, 0.5 * params.delta_max)]        # Q3 within half the next leg (<= Delta_max)
    if corridor:
        if math.isfinite(g.zeta):
            rows.append([g.cross, 0.0, 0.0])           # P4 (the farthest) within zeta/2 of this leg
            rhs.append(0.5 * g.zeta)
        if math.isfinite(g.zeta_next):
            if g.u_next is not None and g.next_dot > 0.0:
                rows.append(list(g.next_cross * _A_Q[2]))  # Q3 within zeta'/2 of the (known) next leg
            else:
                rows.append(list(_A_Q[2]))               # (5.2.8c); (a), (b) follow from Q1 <= Q2 <= Q3
            rhs.append(0.5 * g.zeta_next)
    return np.array(rows), np.array(rhs)


def _assemble(g: _Geometry, D: np.ndarray) -> np.ndarray:
    """Control points (K, 8, 2) for distances D (K, 3)."""
    C = np.empty((D.shape[0], _N1, 2))
    C[:, :4] = g.head
    C[:, 4:7] = g.p_k1 - D[:, :, None] * g.t
    C[:, 7] = g.p_k1
    return C


def _next_worst(g: _Geometry, D: np.ndarray, params: BezierParams, corridor: bool) -> np.ndarray:
    """Control points (K, 8, 2) of the artificial worst-case next segment of (5.2.11d).

    Q0..Q3 from (5.2.7) (so from the candidate), then a 90 deg turn: an artificial WP Delta_max
    away at right angles to t, with pragmatic points (delta = min(Delta_max/2, delta_min, and
    zeta/2 with the corridor)) along that leg. The mirror turn has the same |kappa|.
    """
    a = D @ _A_Q.T
    n = np.array([-g.t[1], g.t[0]])
    W = g.p_k1 + params.delta_max * n
    da = min(0.5 * params.delta_max, params.delta_min)
    if corridor and math.isfinite(g.zeta_next):
        da = min(da, 0.5 * g.zeta_next)
    C = np.empty((D.shape[0], _N1, 2))
    C[:, 0] = g.p_k1
    C[:, 1:4] = g.p_k1 + a[:, :, None] * g.t
    C[:, 4:7] = W - np.outer([da, da / params.mu, da / (2 * params.mu)], n)
    C[:, 7] = W
    return C


@lru_cache(maxsize=8)
def _grid_basis(n: int) -> np.ndarray:
    """(2, n, 8): first and second derivatives of the degree-7 basis on n points of [0, 1]."""
    th = np.linspace(0.0, 1.0, n)
    return np.stack([bernstein(th, DEGREE, 1), bernstein(th, DEGREE, 2)])


@lru_cache(maxsize=1)
def _gauss() -> tuple[np.ndarray, np.ndarray]:
    """16-point Gauss-Legendre on [0, 1]: weights (16,) and the basis derivative there (16, 8)."""
    x, w = np.polynomial.legendre.leggauss(16)
    return 0.5 * w, bernstein(0.5 * (x + 1.0), DEGREE, 1)


def _kappa_max_of(C: np.ndarray, n: int) -> np.ndarray:
    """max |kappa| over an n-point theta grid for control points (K, 8, 2): (K,) (inf at a cusp)."""
    B = _grid_basis(n)
    K = C.shape[0]
    d = (B.reshape(2 * n, _N1) @ C.transpose(1, 0, 2).reshape(_N1, 2 * K)).reshape(2, n, K, 2)
    d1, d2 = d[0], d[1]
    c = np.abs(d1[..., 0] * d2[..., 1] - d2[..., 0] * d1[..., 1])
    q = d1[..., 0] ** 2 + d1[..., 1] ** 2
    k = np.divide(c, q * np.sqrt(q), out=np.full_like(c, np.inf), where=q > 0.0)
    return k.max(axis=0)


def _length_of(C: np.ndarray) -> np.ndarray:
    """Arc length of Bezier segments (K, 8, 2), 16-point Gauss-Legendre: the cost (5.2.11a). (K,)"""
    w, B1 = _gauss()
    K = C.shape[0]
    d1 = (B1 @ C.transpose(1, 0, 2).reshape(_N1, 2 * K)).reshape(-1, K, 2)
    return w @ np.sqrt(d1[..., 0] ** 2 + d1[..., 1] ** 2)


def _in_capsule(C: np.ndarray, a: np.ndarray, b: np.ndarray, zeta: float) -> np.ndarray:
    """Control points (K, 8, 2) all within zeta/2 of [a, b]: (K,) bool."""
    if not math.isfinite(zeta):
        return np.ones(C.shape[0], dtype=bool)
    d = _dist_to_segment(C.reshape(-1, 2), a, b).reshape(C.shape[0], -1)
    return np.all(d <= 0.5 * zeta * (1 + 1e-9) + 1e-12, axis=1)


def _pragmatic_delta(g: _Geometry, params: BezierParams, corridor: bool) -> float:
    """delta of (5.2.10) with the corridor: see ``_place_pragmatic``."""
    delta = min(0.5 * g.L, params.delta_min)
    delta = min(delta, _a3_cap(g, math.inf))                    # a3 = delta
    if corridor:
        if g.cross > 0.0 and math.isfinite(g.zeta):
            delta = min(delta, 0.5 * g.zeta / g.cross)          # P4 within zeta/2 of this leg
        if math.isfinite(g.zeta_next):
            c = g.next_cross if (g.u_next is not None and g.next_dot > 0.0) else 1.0
            if c > 0.0:
                delta = min(delta, 0.5 * g.zeta_next / c)       # (5.2.8c), or exact with the next leg
    return delta


def _place_pragmatic(g: _Geometry, params: BezierParams, corridor: bool) -> Placement:
    """Pragmatic placement (5.2.9)-(5.2.10): d = (delta, delta/mu, delta/(2 mu)).

    delta = min{ |p_{k+1} - p_k|/2, delta_min, delta_Q, delta_zeta }:

    * |p_{k+1} - p_k|/2 and delta_min: (5.2.10), Table 6.5.1a's delta_min as its delta_c;
    * delta_Q: these P4..P6 make the next segment's Q_i - Q0 = (delta/(2 mu), delta/mu, delta) t
      (the joint is mirror-symmetric, with p^2s = 0 there), so, when the next leg is known,
      delta <= |p_{k+2} - p_{k+1}|/2 keeps Q3 within half the next leg (unequal WP spacing no
      longer winds the path, Fig. 6.5.4);
    * delta_zeta (corridor enforced): (5.2.8) reads delta <= zeta_{k+1}/2 - or, with the next
      leg known, delta |t x u_{k+1}| <= zeta_{k+1}/2 - and P4 within zeta_k/2 of this leg,
      delta |t x u_k| <= zeta_k/2 (always true for the leg heading).

    Only this segment's curvature is checked (the thesis applies no worst-case check here).
    """
    delta = _pragmatic_delta(g, params, corridor)
    mu = params.mu
    D = np.array([[delta, delta / mu, delta / (2 * mu)]])
    C = _assemble(g, D)
    kap = float(_kappa_max_of(C, params.n_check)[0])
    return Placement((delta, delta / mu, delta / (2 * mu)), C[0], kap, math.nan, float(_length_of(C)[0]),
                     kap <= params.kappa_max, 1)


@lru_cache(maxsize=4)
def _halton(n: int) -> np.ndarray:
    """First n points of the 3-D Halton sequence (bases 2, 3, 5), skipping 0: (n, 3) in (0, 1)."""
    out = np.empty((n, 3))
    for col, base in enumerate((2, 3, 5)):
        i = np.arange(1, n + 1)
        r = np.zeros(n)
        f = 1.0
        while np.any(i > 0):
            f /= base
            r += f * (i % base)
            i //= base
        out[:, col] = r
    return out


def _brute_candidates(g: _Geometry, params: BezierParams, corridor: bool) -> np.ndarray:
    """Up to n_ss candidates d meeting the linear constraints, plus the pragmatic d if it does.

    Halton points x in (0, 1)^3 map to d4 = x1 d4_hi, d5 = x2 d4, d6 = d5 (1/3 + 2 x3/3) (so
    d4 >= d5 >= d6 and Q1 <= Q2 are built in); those meeting every linear constraint are kept in
    sequence order until n_ss are found (at most 64 n_ss are drawn).
    """
    A, b = _linear_constraints(g, params, corridor)
    d_hi = max(min(b[3], b[4]), 0.0)
    for draw in (4, 16, 64):  # draw more only if too few candidates are admissible
        X = _halton(draw * params.n_ss)
        D = np.empty_like(X)
        D[:, 0] = X[:, 0] * d_hi
        D[:, 1] = X[:, 1] * D[:, 0]
        D[:, 2] = D[:, 1] * (1.0 / 3.0 + 2.0 * X[:, 2] / 3.0)
        D = D[np.all(D @ A.T <= b + 1e-12, axis=1)]
        if D.shape[0] >= params.n_ss:
            break
    D = D[: params.n_ss]
    mu = params.mu
    delta = _pragmatic_delta(g, params, corridor)
    prag = np.array([delta, delta / mu, delta / (2 * mu)])
    if np.all(A @ prag <= b + 1e-12):
        D = np.vstack([D, prag[None]])
    return D


def _place_optimal(g: _Geometry, params: BezierParams, method: str, corridor: bool) -> Placement:
    """Optimisation approach (5.2.11): minimise the segment length over d = (d4, d5, d6).

    Constraints (linear in d except the curvature):

    * (5.2.11b) P3 <= P4 <= P5 <= P6 <= P7 along the WP heading t, P4 within the second half of
      the leg (as (5.2.10)), d6 > 0 (a regular joint); and for the next segment, through (5.2.7),
      Q0 <= Q1 <= Q2 <= Q3 (d5 <= 3 d6, 5 d5 <= 8 d6 + d4) with |Q3 - Q0| at most half the next
      leg (if known; else Delta_max/2);
    * the corridor (5.2.8) if enforced (see ``_place_pragmatic``);
    * (5.2.11c) kappa_k(theta) <= kappa_max on the ``n_check`` grid (hard);
    * (5.2.11d) with ``worst_case_next``: kappa <= kappa_max also on an artificial next segment
      (``_next_worst``: a 90 deg turn to a WP Delta_max away). Soft in cse1: if no candidate
      meets it, the one with the smallest worst-case curvature among those meeting (5.2.11c)
      is taken (with Table 6.5.1's zeta = 1.5 m no Q1..Q3 allowed by (5.2.8) gets that turn
      below 4.3 1/m, so the hard constraint would reject every segment).

    ``method="brute"`` (the thesis): N_ss candidates (``_brute_candidates``); the shortest
    feasible one wins. ``method="slsqp"``: scipy's SLSQP started from the brute force's best
    (curvature on 33 points inside the solver, verified on ``n_check``); the brute-force result
    is kept if SLSQP fails or does not shorten it.
    """
    worst = params.worst_case_next
    D = _brute_candidates(g, params, corridor)
    if D.shape[0] == 0:
        pl = _place_pragmatic(g, params, corridor)
        return pl._replace(feasible=False, candidates=0)
    C = _assemble(g, D)
    kap = _kappa_max_of(C, params.n_check)
    length = _length_of(C)
    kmax = params.kappa_max
    ok_c = kap <= kmax
    if worst:
        kn = _kappa_max_of(_next_worst(g, D, params, corridor), params.n_check)
    else:
        kn = np.zeros_like(kap)
    ok_d = ok_c & (kn <= kmax)
    if np.any(ok_d):
        i = int(np.argmin(np.where(ok_d, length, np.inf)))
    elif np.any(ok_c):
        i = int(np.argmin(np.where(ok_c, kn, np.inf)))
    else:
        i = int(np.argmin(kap))
    d = D[i]
    if method == "slsqp" and ok_c[i]:
        # keep (5.2.11d) at least as well met as by the brute force's choice (it is soft)
        k_next = max(kmax, float(kn[i])) if worst else math.inf
        d = _slsqp(g, params, corridor, k_next, d, float(length[i]))
    Dd = np.asarray(d, dtype=float).reshape(1, 3)
    Cd = _assemble(g, Dd)
    k1 = float(_kappa_max_of(Cd, params.n_check)[0])
    k2 = float(_kappa_max_of(_next_worst(g, Dd, params, corridor), params.n_check)[0]) if worst else math.nan
    return Placement(tuple(float(v) for v in Dd[0]), Cd[0], k1, k2, float(_length_of(Cd)[0]), k1 <= kmax,
                     int(D.shape[0]))


def _slsqp(g: _Geometry, params: BezierParams, corridor: bool, k_next: float, d0: np.ndarray,
           L0: float) -> np.ndarray:
    """SLSQP on (5.2.11) from d0 (worst-case next curvature <= k_next); d0 unless a feasible, shorter d is found."""
    from scipy.optimize import minimize

    A, b = _linear_constraints(g, params, corridor)
    kmax = params.kappa_max
    worst = math.isfinite(k_next)
    B = _grid_basis(33)

    def length(d):
        return float(_length_of(_assemble(g, d.reshape(1, 3)))[0])

    def kappa_slack(d):
        D = d.reshape(1, 3)
        Cs = [_assemble(g, D)] + ([_next_worst(g, D, params, corridor)] if worst else [])
        out = []
        for C, bound in zip(Cs, (kmax, k_next)):
            d1, d2 = (B[0] @ C)[0], (B[1] @ C)[0]
            c = np.abs(d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1])
            q = d1[:, 0] ** 2 + d1[:, 1] ** 2
            k = np.divide(c, q * np.sqrt(q), out=np.full_like(c, 1e6), where=q > 0.0)
            out.append(bound - np.minimum(k, 1e6))
        return np.concatenate(out)

    cons = [{"type": "ineq", "fun": lambda d: b - A @ d, "jac": lambda d: -A},
            {"type": "ineq", "fun": kappa_slack}]
    try:
        res = minimize(length, np.asarray(d0, dtype=float), method="SLSQP", constraints=cons,
                       options={"maxiter": 100, "ftol": 1e-10})
    except (ValueError, ArithmeticError):  # pragma: no cover - scipy internals
        return d0
    d = np.asarray(res.x, dtype=float)
    if not np.all(np.isfinite(d)) or np.any(A @ d > b + 1e-9):
        return d0
    D = d.reshape(1, 3)
    C = _assemble(g, D)
    ok = _kappa_max_of(C, params.n_check)[0] <= kmax
    if worst:
        ok = ok and _kappa_max_of(_next_worst(g, D, params, corridor), params.n_check)[0] <= k_next * (1 + 1e-9)
    if ok and _length_of(C)[0] < L0:
        return d
    return d0


# ------------------------------------------------------------------------------------------------
# Segments and the path
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class BezierSegment:
    """One septic segment of the path, from WP p_k (P0) to WP p_{k+1} (P7).

    Attributes
    ----------
    control_points : (8, 2) array
        P0..P7 [m] (read-only).
    zeta : float
        Corridor breadth of this leg [m] (inf if unbounded).
    method : str
        "first" / "pragmatic" / "brute" / "slsqp", plus "+relaxed" if the corridor was dropped.
    d : (3,) tuple
        P4, P5, P6 as distances back from p_{k+1} along its heading [m].
    heading : float
        Desired heading at p_{k+1} [rad] (the direction of P7 - P6).
    kappa_max : float
        max |kappa| on the segment (``n_check`` grid) [1/m].
    kappa_next : float
        max |kappa| of the worst-case next segment of (5.2.11d) [1/m] (NaN if not evaluated:
        pragmatic placement, or ``worst_case_next=False``).
    length : float
        Arc length [m].
    feasible : bool
        kappa_max <= the parameter's kappa_max.
    corridor_ok : bool
        Every control point within zeta/2 of the leg, so the whole segment is (convex hull).
    candidates : int
        Candidates evaluated by the placement (1 for pragmatic).
    time : float
        Wall time of the placement [s].
    """

    control_points: np.ndarray
    zeta: float
    method: str
    d: tuple[float, float, float]
    heading: float
    kappa_max: float
    kappa_next: float
    length: float
    feasible: bool
    corridor_ok: bool
    candidates: int = 1
    time: float = 0.0

    def point(self, theta, order: int = 0) -> np.ndarray:
        """B^(order)(theta) [m] (vectorised over theta in [0, 1])."""
        return bezier_point(self.control_points, theta, order)

    def curvature(self, theta) -> np.ndarray:
        """Signed curvature at theta [1/m]."""
        return curvature_from_derivatives(self.point(theta, 1), self.point(theta, 2))


class PathReference(NamedTuple):
    """eta_d and its s-derivatives at s: each (3,) (or (N, 3) for N values of s).

    Columns (x_d [m], y_d [m], psi_d [rad]) and their derivatives per unit of s.
    """

    eta: np.ndarray
    eta_s: np.ndarray
    eta_s2: np.ndarray
    eta_s3: np.ndarray


class SpeedAssignment(NamedTuple):
    """The speed assignment (2.2.6) at (s, t): v_d [1/s], v_d^s = dv_d/ds [1/s], v_d^t = dv_d/dt [1/s^2]."""

    v_d: float | np.ndarray
    v_d_s: float | np.ndarray
    v_d_t: float | np.ndarray


class PathSample(NamedTuple):
    """Samples of the path at the s values ``s``: eta (N, 3), signed kappa (N,), arc length (N,)."""

    s: np.ndarray
    eta: np.ndarray
    kappa: np.ndarray
    arc_length: np.ndarray


class Deviation(NamedTuple):
    """Deviation KPIs of (6.5.2): mean and max distance [m], per-point distances and path s."""

    mean: float
    max: float
    distances: np.ndarray
    s: np.ndarray


_FINE = 257


class BezierPath:
    """The hybrid parametric path (2.2.4) of septic Bezier segments, extendable WP by WP.

    State: the list of segments (and the WPs). The path starts at the vessel's position with its
    heading; each :meth:`add_waypoint` appends one segment, C^3 with the previous one (5.2.7), as
    the planner forwards WPs. s runs from 0 to m (the number of segments); s = l - 1 + s' with
    s' in [0, 1) on segment l (at s = m, the last segment's end).

    Parameters
    ----------
    start : (2,) point
        Start position p_0 [m] (the vessel's position).
    psi0 : float, optional
        Start heading [rad]; None: the direction of the first leg.
    params : BezierParams, optional
    **overrides
        Fields of :class:`BezierParams` to change.

    Evaluation (all accept a scalar s or an array of s; out-of-range s raises InputError):

    ``eta_d(s)``, ``eta_d_s(s)``, ``eta_d_s2(s)``, ``eta_d_s3(s)``   (3,) or (N, 3) each;
    ``evaluate(s)``  all four as a :class:`PathReference`;
    ``speed(s, u_ref, u_ref_dot=0)``  :class:`SpeedAssignment` (2.2.6);
    ``speed_profile(u_ref)``  a callable (s, t) -> SpeedAssignment for the controller.
    """

    def __init__(self, start, psi0: float | None = None, params: BezierParams | None = None, **overrides: Any):
        if params is None:
            params = BezierParams()
        elif not isinstance(params, BezierParams):
            raise ParameterError(f"params must be a BezierParams, got {type(params).__name__}")
        if overrides:
            params = params.replace(**overrides)
        self.params = params
        self._start = _point(start, "start")
        self._psi0 = None if psi0 is None else checks.real(psi0, "psi0", "rad")
        self._wps: list[np.ndarray] = [self._start]
        self._segments: list[BezierSegment] = []
        self._tables: list[np.ndarray] = []
        self._stack: np.ndarray | None = None
        self._last: tuple[float, PathReference] | None = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_waypoints(cls, waypoints, psi0: float | None = None, params: BezierParams | None = None, *,
                       zetas=None, occupancy=None, cell=None, **overrides: Any) -> BezierPath:
        """The path through ``waypoints`` (the first is the start), e.g. a hybrid A* result.

        With ``heading="bisector"`` every WP but the last gets the bisector heading (the WP after
        it is known). Corridor breadths: ``zetas`` (one per leg), or from ``occupancy`` and
        ``cell`` by :func:`corridor_breadth`, or ``params.zeta``. WPs closer than ``min_leg`` to
        the previous one are merged. Raises InputError for fewer than two distinct WPs.

        Examples
        --------
        >>> path = BezierPath.from_waypoints([(0, 0), (10, 0), (20, 10)], psi0=0.0)   # heading North
        >>> path.n_segments, path.eta_d(path.s_max).round(4).tolist()   # ends at the last WP, heading 45 deg
        (2, [20.0, 10.0, 0.7854])
        """
        W = _points(waypoints, "waypoints")
        path = cls(W[0], psi0, params, **overrides)
        W = path._merge(W)
        if W.shape[0] < 2:
            raise InputError(
                f"a path needs a start and at least one WP at least min_leg = {path.params.min_leg} m away; "
                f"got {np.asarray(waypoints).shape[0] if np.ndim(waypoints) == 2 else 1} point(s) {W.tolist()}"
            )
        m = W.shape[0] - 1
        if zetas is not None:
            Z = np.asarray(zetas, dtype=float).reshape(-1)
            if Z.shape[0] != m:
                raise ShapeError(f"zetas must have one value per leg ({m} after merging), got {Z.shape[0]}")
        elif occupancy is not None:
            if cell is None:
                raise InputError("occupancy needs cell=(dX, dY)")
            Z = np.array([corridor_breadth(W[k], W[k + 1], occupancy, cell) for k in range(m)])
        else:
            Z = np.full(m, path.params.zeta)
        for k in range(m):
            nxt = W[k + 2] if (path.params.heading == "bisector" and k + 2 <= m) else None
            zn = Z[k + 1] if k + 1 < m else None
            path.add_waypoint(W[k + 1], next_wp=nxt, zeta=Z[k], next_zeta=zn)
        return path

    def _merge(self, W: np.ndarray) -> np.ndarray:
        """Drop WPs closer than min_leg to the previous one kept; the start and the last WP (the
        goal) stay: a kept WP too close to the goal gives way to it (a lone start and goal
        closer than min_leg leave one point: the caller raises)."""
        keep = [W[0]]
        for p in W[1:]:
            if math.hypot(*(p - keep[-1])) >= self.params.min_leg:
                keep.append(p)
        last = W[-1]
        if len(keep) > 1 and keep[-1] is not last:
            keep[-1] = last
        return np.array(keep)

    def add_waypoint(self, wp, *, next_wp=None, zeta: float | None = None, next_zeta: float | None = None,
                     method: str | None = None) -> BezierSegment | None:
        """Append the segment from the last WP to ``wp``; returns it (None if ``wp`` was merged).

        Parameters
        ----------
        wp : (2,) point
            The next WP p_{k+1} [m].
        next_wp : (2,) point, optional
            The WP after it, if the planner knows it: used for the bisector heading
            (``heading="bisector"``) and for the exact corridor of the next segment.
        zeta : float, optional
            Corridor breadth of this leg [m] (default ``params.zeta``; inf: unbounded).
        next_zeta : float, optional
            Corridor breadth of the next leg, if known; else ``zeta`` is assumed for it.
        method : str, optional
            Override ``params.method`` for this segment.

        Raises
        ------
        ShapeError, NonFiniteError
            Bad points.
        ParameterError
            zeta <= 0 (or NaN), or an unknown method.
        CurvatureInfeasibleError
            No placement meets kappa_max and ``on_infeasible="raise"``.
        """
        t0 = time.perf_counter()
        p = self.params
        wp = _point(wp, "wp")
        method = p.method if method is None else method
        if method not in _METHODS:
            raise ParameterError(f"method must be one of {_METHODS}, got {method!r}")
        zeta = p.zeta if zeta is None else _zeta(zeta, "zeta")
        next_zeta = zeta if next_zeta is None else _zeta(next_zeta, "next_zeta")
        p_k = self._wps[-1]
        dv = wp - p_k
        L = math.hypot(dv[0], dv[1])
        if L < p.min_leg:
            return None  # documented merge: a WP on top of the last one adds nothing
        u_k = dv / L
        u_next, L_next = None, 0.0
        if next_wp is not None:
            nw = _point(next_wp, "next_wp")
            dn = nw - wp
            L_next = math.hypot(dn[0], dn[1])
            if L_next >= p.min_leg:
                u_next = dn / L_next
        if p.heading == "bisector" and u_next is not None and math.hypot(*(u_k + u_next)) > 1e-9:
            t = _unit(u_k + u_next)
        else:
            t = u_k
        head, first = self._head_points(p_k, u_k, L, zeta)
        g = _Geometry(head, p_k, wp, t, u_k, L, u_next, L_next, zeta, next_zeta)
        pl, label = self._placement(g, method)
        C = pl.control_points
        seg = BezierSegment(
            control_points=_readonly(C),
            zeta=float(zeta),
            method=("first/" if first else "") + label,
            d=pl.d,
            heading=float(_wrap(math.atan2(t[1], t[0]))),
            kappa_max=pl.kappa,
            kappa_next=pl.kappa_next,
            length=pl.length,
            feasible=bool(pl.feasible),
            corridor_ok=bool(_in_capsule(C[None], p_k, wp, zeta)[0]),
            candidates=pl.candidates,
            time=time.perf_counter() - t0,
        )
        self._segments.append(seg)
        self._tables.append(_segment_table(C))
        self._stack = None
        self._last = None
        self._wps.append(wp)
        return seg

    def _head_points(self, p_k: np.ndarray, u_k: np.ndarray, L: float, zeta: float) -> tuple[np.ndarray, bool]:
        """P0..P3 of the next segment and whether it is the first: C^3 with the previous
        segment ((5.2.7), corrected: :func:`c3_next_points`), or for the first one along the
        initial heading, delta_min (or half the leg, or the corridor) from the start."""
        p = self.params
        head = np.empty((4, 2))
        head[0] = p_k
        if self._segments:
            Pp = self._segments[-1].control_points
            head[1] = 2 * Pp[7] - Pp[6]
            head[2] = 4 * Pp[7] - 4 * Pp[6] + Pp[5]
            head[3] = 8 * Pp[7] - 12 * Pp[6] + 6 * Pp[5] - Pp[4]  # (5.2.7) corrected, c3_next_points
            return head, False
        psi0 = self._psi0 if self._psi0 is not None else math.atan2(u_k[1], u_k[0])
        t0v = np.array([math.cos(psi0), math.sin(psi0)])
        d0 = min(0.5 * L, p.delta_min)
        if p.corridor:
            cr = abs(t0v[0] * u_k[1] - t0v[1] * u_k[0]) if float(t0v @ u_k) > 0 else 1.0
            if cr > 0:
                d0 = min(d0, 0.5 * zeta / cr)
        head[1:4] = p_k + np.outer([d0 / (2 * p.mu), d0 / p.mu, d0], t0v)
        return head, True

    def _placement(self, g: "_Geometry", method: str) -> tuple[Placement, str]:
        """P4..P7 by ``method`` within the corridor; if no placement meets kappa_max: raise
        (``on_infeasible="raise"``) or take the least curved with the corridor dropped."""
        p = self.params

        def place(corr: bool) -> Placement:
            if method == "pragmatic":
                return _place_pragmatic(g, p, corr)
            return _place_optimal(g, p, method, corr)

        pl, label = place(p.corridor), method
        if not pl.feasible:
            if p.on_infeasible == "raise":
                raise CurvatureInfeasibleError(
                    f"segment {len(self._segments) + 1} ({g.p_k.tolist()} -> {g.p_k1.tolist()}): no {method} placement "
                    f"meets kappa_max = {p.kappa_max} 1/m (least curved found: {pl.kappa:.4g} 1/m"
                    f"{f', corridor zeta = {g.zeta:g} m' if p.corridor else ''}). Raise kappa_max, widen the corridor, "
                    f"use heading='bisector' or method='brute', or on_infeasible='relax'."
                )
            if p.corridor:
                pl2 = place(False)
                if pl2.feasible or pl2.kappa < pl.kappa:
                    pl, label = pl2, method + "+relaxed"
        return pl, label

    def extend(self, waypoints, **kwargs: Any) -> list[BezierSegment]:
        """Add several WPs in order (each with :meth:`add_waypoint`; with ``heading="bisector"`` the
        following WP of the list is passed as ``next_wp``). Returns the new segments."""
        W = _points(waypoints, "waypoints")
        out = []
        for k in range(W.shape[0]):
            nxt = W[k + 1] if (self.params.heading == "bisector" and k + 1 < W.shape[0]) else None
            seg = self.add_waypoint(W[k], next_wp=nxt, **kwargs)
            if seg is not None:
                out.append(seg)
        return out

    def truncate(self, n_segments: int) -> None:
        """Keep the first ``n_segments`` segments (e.g. before re-extending with replanned WPs)."""
        if isinstance(n_segments, bool) or not isinstance(n_segments, (int, np.integer)) or not (
                0 <= n_segments <= len(self._segments)):
            raise ParameterError(f"n_segments must be an integer in [0, {len(self._segments)}], got {n_segments!r}")
        del self._segments[n_segments:]
        del self._tables[n_segments:]
        del self._wps[n_segments + 1:]
        self._stack = None
        self._last = None

    # ------------------------------------------------------------------ properties
    @property
    def segments(self) -> tuple[BezierSegment, ...]:
        return tuple(self._segments)

    @property
    def n_segments(self) -> int:
        """m, the number of segments (2.2.4)."""
        return len(self._segments)

    @property
    def s_max(self) -> float:
        """The largest path parameter, m."""
        return float(len(self._segments))

    @property
    def waypoints(self) -> np.ndarray:
        """The start and the WPs of the segments, (m + 1, 2) [m]."""
        return np.array(self._wps)

    @property
    def control_points(self) -> np.ndarray:
        """All segments' control points, (m, 8, 2) [m]."""
        return np.array([s.control_points for s in self._segments]).reshape(-1, _N1, 2)

    def __repr__(self) -> str:
        return f"BezierPath(m={self.n_segments}, start={self._start.tolist()}, method={self.params.method!r})"

    # ------------------------------------------------------------------ evaluation
    def split(self, s):
        """(l, s'): the segment index l (1-based) and the segment parameter s' for s (2.2.4).

        s' in [0, 1) except at s = m (l = m, s' = 1). Scalar in, scalars out; arrays in, arrays out.
        """
        sa = self._s(s)
        l0 = np.minimum(np.floor(sa), self.n_segments - 1).astype(int)
        sp = sa - l0
        if np.ndim(sa) == 0:
            return int(l0) + 1, float(sp)
        return l0 + 1, sp

    def _s(self, s) -> np.ndarray:
        if not self._segments:
            raise InputError("the path has no segments yet: add a waypoint first")
        sa = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(sa)):
            raise NonFiniteError(f"s must be finite, got {s!r}")
        m = self.n_segments
        tol = 1e-9 * max(1.0, m)
        if np.any(sa < -tol) or np.any(sa > m + tol):
            bad = sa.reshape(-1)[np.argmax((sa.reshape(-1) < -tol) | (sa.reshape(-1) > m + tol))]
            raise InputError(f"s = {float(bad)!r} is outside the path's range [0, {m}] (m = {m} segments)")
        return np.clip(sa, 0.0, float(m))

    def _tables_stack(self) -> np.ndarray:
        if self._stack is None:
            self._stack = np.array(self._tables)
        return self._stack

    def derivatives(self, s, max_order: int = 4) -> np.ndarray:
        """p_d and its s-derivatives up to ``max_order`` (<= 4): (max_order+1, 2) or (N, max_order+1, 2) [m]."""
        r = _order(max_order, 4)
        if r > _MAX_ORDER:
            raise ParameterError(f"max_order must be <= {_MAX_ORDER}, got {max_order!r}")
        sa = self._s(s)
        m = self.n_segments
        if sa.ndim == 0:
            sv = float(sa)
            l0 = min(int(sv), m - 1)
            th = sv - l0
            T = th ** np.arange(_N1)
            return (T @ self._tables[l0]).reshape(_MAX_ORDER + 1, 2)[: r + 1]
        flat = sa.reshape(-1)
        l0 = np.minimum(np.floor(flat).astype(int), m - 1)
        th = flat - l0
        T = th[:, None] ** np.arange(_N1)
        out = np.einsum("nj,njk->nk", T, self._tables_stack()[l0]).reshape(-1, _MAX_ORDER + 1, 2)
        return out[:, : r + 1].reshape(sa.shape + (r + 1, 2))

    def position(self, s, order: int = 0) -> np.ndarray:
        """p_d^{order s}(s): the position (order 0) or its s-derivative, (2,) or (..., 2) [m]."""
        r = _order(order, 4)
        if r > _MAX_ORDER:
            raise ParameterError(f"order must be <= {_MAX_ORDER}, got {order!r}")
        return self.derivatives(s, r)[..., r, :]

    def evaluate(self, s) -> PathReference:
        """eta_d, eta_d^s, eta_d^2s, eta_d^3s at s (2.2.4), (5.2.4)-(5.2.5): a :class:`PathReference`.

        Each field is (3,) for scalar s, (..., 3) for an array: (x_d, y_d, psi_d) and their
        derivatives with respect to s. psi_d is wrapped to [-pi, pi).
        """
        if np.ndim(s) == 0:
            if self._last is not None and self._last[0] == s:
                return self._last[1]
            out = self._evaluate_scalar(s)
            self._last = (float(s), out)
            return out
        D = self.derivatives(s, 4)
        psi, ps1, ps2, ps3 = heading_derivatives(D[..., 1, :], D[..., 2, :], D[..., 3, :], D[..., 4, :])
        out = PathReference(
            np.concatenate([D[..., 0, :], np.asarray(psi)[..., None]], axis=-1),
            np.concatenate([D[..., 1, :], np.asarray(ps1)[..., None]], axis=-1),
            np.concatenate([D[..., 2, :], np.asarray(ps2)[..., None]], axis=-1),
            np.concatenate([D[..., 3, :], np.asarray(ps3)[..., None]], axis=-1),
        )
        return out

    def _scalar(self, s) -> tuple[float, ...]:
        """(x, y, x', y', ..., x, y) at one s, in scalar arithmetic (the controller's hot path)."""
        if not self._segments:
            raise InputError("the path has no segments yet: add a waypoint first")
        if isinstance(s, bool) or not isinstance(s, (int, float, np.integer, np.floating, np.ndarray)):
            raise InputError(f"s must be a real number, got {s!r}")
        sv = float(s)
        m = len(self._segments)
        if not math.isfinite(sv):
            raise NonFiniteError(f"s must be finite, got {s!r}")
        if sv < 0.0 or sv > m:
            if sv < -1e-9 * max(1.0, m) or sv > m * (1.0 + 1e-9):
                raise InputError(f"s = {sv!r} is outside the path's range [0, {m}] (m = {m} segments)")
            sv = min(max(sv, 0.0), float(m))
        l0 = min(int(sv), m - 1)
        th = sv - l0
        th2 = th * th
        th4 = th2 * th2
        T = np.array([1.0, th, th2, th2 * th, th4, th4 * th, th4 * th2, th4 * th2 * th])
        return tuple((T @ self._tables[l0]).tolist())

    def _evaluate_scalar(self, s) -> PathReference:
        x0, y0, x1, y1, x2, y2, x3, y3, x4, y4 = self._scalar(s)
        q = x1 * x1 + y1 * y1
        if q == 0.0:
            psi = ps1 = ps2 = ps3 = math.nan
        else:
            c = x1 * y2 - x2 * y1
            c1 = x1 * y3 - x3 * y1
            c2 = x2 * y3 + x1 * y4 - x4 * y1 - x3 * y2
            q1 = 2.0 * (x1 * x2 + y1 * y2)
            q2 = 2.0 * (x2 * x2 + y2 * y2 + x1 * x3 + y1 * y3)
            qq = q * q
            psi = (math.atan2(y1, x1) + math.pi) % _TWO_PI - math.pi
            ps1 = c / q
            ps2 = c1 / q - c * q1 / qq
            ps3 = c2 / q - 2.0 * c1 * q1 / qq - c * q2 / qq + 2.0 * c * q1 * q1 / (qq * q)
        return PathReference(np.array([x0, y0, psi]), np.array([x1, y1, ps1]), np.array([x2, y2, ps2]),
                             np.array([x3, y3, ps3]))

    def eta_d(self, s) -> np.ndarray:
        """eta_d(s) = (x_d, y_d, psi_d) [m, m, rad] (2.2.4), (5.2.4)."""
        return self.evaluate(s).eta

    def eta_d_s(self, s) -> np.ndarray:
        """eta_d^s(s) = (x_d^s, y_d^s, psi_d^s) (5.2.5a)."""
        return self.evaluate(s).eta_s

    def eta_d_s2(self, s) -> np.ndarray:
        """eta_d^2s(s) = (x_d^2s, y_d^2s, psi_d^2s) (5.2.5b)."""
        return self.evaluate(s).eta_s2

    def eta_d_s3(self, s) -> np.ndarray:
        """eta_d^3s(s) = (x_d^3s, y_d^3s, psi_d^3s) (psi_d^3s: :func:`heading_derivatives`)."""
        return self.evaluate(s).eta_s3

    def curvature(self, s) -> np.ndarray | float:
        """Signed curvature kappa(s) [1/m] (> 0 turning to starboard)."""
        D = self.derivatives(s, 2)
        k = curvature_from_derivatives(D[..., 1, :], D[..., 2, :])
        return float(k) if np.ndim(k) == 0 else k

    def max_curvature(self, n_per_segment: int = _FINE) -> tuple[float, float]:
        """(max |kappa| [1/m], the s where it occurs), on ``n_per_segment`` points per segment."""
        n = int(n_per_segment)
        if n < 2:
            raise ParameterError(f"n_per_segment must be >= 2, got {n_per_segment!r}")
        s = (np.arange(self.n_segments)[:, None] + np.linspace(0.0, 1.0, n)[None, :]).reshape(-1)
        k = np.abs(np.asarray(self.curvature(s)))
        i = int(np.nanargmax(k))
        return float(k[i]), float(s[i])

    # ------------------------------------------------------------------ speed assignment (2.2.5)-(2.2.6)
    def speed(self, s, u_ref: float, u_ref_dot: float = 0.0) -> SpeedAssignment:
        """The speed assignment (2.2.6) for a desired along-path speed U_ref(t) [m/s].

        v_d(s, t)   = U_ref(t) / |p_d^s(s)|                          (2.2.6a)  [1/s]
        v_d^s(s, t) = -U_ref(t) p_d^s . p_d^2s / |p_d^s|^3            (2.2.6b)  [1/s]
        v_d^t(s, t) = U_ref_dot(t) / |p_d^s(s)|                                 [1/s^2]

        so that s_dot = v_d gives |p_d_dot| = |p_d^s| s_dot = U_ref (2.2.5). |p_d^s| is the
        position part only (not the heading). U_ref >= 0 (forward motion only, 2.2.2).
        """
        u = checks.non_negative(u_ref, "u_ref", "m/s")
        ud = checks.real(u_ref_dot, "u_ref_dot", "m/s^2")
        if np.ndim(s) == 0:
            _, _, x1, y1, x2, y2 = self._scalar(s)[:6]
            n = math.hypot(x1, y1)
            if n == 0.0:
                raise InputError(f"p_d^s = 0 at s = {s!r}: no speed assignment (a degenerate path)")
            return SpeedAssignment(u / n, -u * (x1 * x2 + y1 * y2) / n**3, ud / n)
        D = self.derivatives(s, 2)
        d1, d2 = D[..., 1, :], D[..., 2, :]
        n = np.hypot(d1[..., 0], d1[..., 1])
        dot = d1[..., 0] * d2[..., 0] + d1[..., 1] * d2[..., 1]
        v, vs, vt = u / n, -u * dot / n**3, ud / n
        if np.ndim(v) == 0:
            return SpeedAssignment(float(v), float(vs), float(vt))
        return SpeedAssignment(v, vs, vt)

    def speed_profile(self, u_ref: float | Callable[[float], float],
                      u_ref_dot: Callable[[float], float] | None = None) -> Callable[[float, float], SpeedAssignment]:
        """A callable ``speed(s, t) -> SpeedAssignment`` (the controller's interface).

        ``u_ref``: a constant [m/s] or a function of t; ``u_ref_dot``: its time derivative (a
        function of t; default 0). s is clipped to [0, m] (the controller may overshoot the end).
        """
        if callable(u_ref):
            U, Ud = u_ref, (u_ref_dot if u_ref_dot is not None else (lambda t: 0.0))
        else:
            u0 = checks.non_negative(u_ref, "u_ref", "m/s")
            U, Ud = (lambda t: u0), (u_ref_dot if u_ref_dot is not None else (lambda t: 0.0))

        def speed(s: float, t: float) -> SpeedAssignment:
            return self.speed(min(max(float(s), 0.0), self.s_max), U(t), Ud(t))

        return speed

    # ------------------------------------------------------------------ arc length, samples
    def _seg_lengths(self) -> np.ndarray:
        return np.array([seg.length for seg in self._segments])

    def length(self) -> float:
        """Total arc length [m]."""
        return float(self._seg_lengths().sum()) if self._segments else 0.0

    def arc_length(self, s) -> np.ndarray | float:
        """Arc length from s = 0 to s [m] (24-point Gauss-Legendre on the partial segment)."""
        sa = self._s(s)
        flat = sa.reshape(-1)
        m = self.n_segments
        l0 = np.minimum(np.floor(flat).astype(int), m - 1)
        th = flat - l0
        cum = np.concatenate([[0.0], np.cumsum(self._seg_lengths())])
        x, w = np.polynomial.legendre.leggauss(24)
        nodes = 0.5 * (x[None, :] + 1.0) * th[:, None]                        # (N, 24)
        sn = (l0[:, None] + nodes).reshape(-1)
        d1 = self.derivatives(sn, 1)[:, 1, :].reshape(-1, 24, 2)
        part = (np.hypot(d1[..., 0], d1[..., 1]) @ (0.5 * w)) * th
        out = (cum[l0] + part).reshape(sa.shape)
        return float(out) if out.ndim == 0 else out

    def s_at_arc_length(self, length) -> np.ndarray | float:
        """The s at which the arc length from 0 equals ``length`` [m] (Newton on a sampled guess)."""
        La = np.asarray(length, dtype=float)
        if not np.all(np.isfinite(La)):
            raise NonFiniteError(f"length must be finite, got {length!r}")
        total = self.length()
        if np.any(La < -1e-9) or np.any(La > total + 1e-9):
            raise InputError(f"length must lie in [0, {total}] m, got {length!r}")
        grid = np.linspace(0.0, self.s_max, 16 * self.n_segments + 1)
        s = np.interp(np.clip(La, 0, total), self.arc_length(grid), grid)
        for _ in range(4):
            d1 = self.derivatives(s, 1)[..., 1, :]
            sp = np.hypot(d1[..., 0], d1[..., 1])
            s = np.clip(s - (self.arc_length(s) - La) / np.maximum(sp, 1e-12), 0.0, self.s_max)
        return float(s) if np.ndim(s) == 0 else s

    def sample(self, n: int = 200) -> PathSample:
        """``n`` points evenly spaced in s over [0, m]: s, eta (n, 3), signed kappa, arc length."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise ParameterError(f"n must be an integer >= 2, got {n!r}")
        s = np.linspace(0.0, self.s_max, int(n))
        return PathSample(s, self.eta_d(s), np.asarray(self.curvature(s)), np.asarray(self.arc_length(s)))

    # ------------------------------------------------------------------ closest point, deviation KPIs
    def closest(self, points, n_per_segment: int = 64) -> tuple[np.ndarray, np.ndarray]:
        """Closest points on the path: (s, distance) for each point, (N,) each.

        A global search over a polyline of ``n_per_segment`` chords per segment (so the nearest
        branch is found even where the path comes back near itself), then Newton steps on
        (p_d(s) - x) . p_d^s(s) = 0 within the neighbouring chords; the better of the polyline's
        curve point and the refined one is returned (the distances are to the curve itself).
        """
        X = _points(points, "points")
        if not self._segments:
            raise InputError("the path has no segments yet")
        n = int(n_per_segment)
        sv = np.linspace(0.0, self.s_max, n * self.n_segments + 1)
        V = self.position(sv)
        A, B = V[:-1], V[1:]
        AB = B - A
        L2 = np.maximum(np.einsum("kd,kd->k", AB, AB), 1e-300)
        s_out = np.empty(X.shape[0])
        d_out = np.empty(X.shape[0])
        ds = sv[1] - sv[0]
        for lo in range(0, X.shape[0], 1024):
            x = X[lo:lo + 1024]
            AP = x[:, None, :] - A[None]
            f = np.clip(np.einsum("nkd,kd->nk", AP, AB) / L2, 0.0, 1.0)
            diff = AP - f[..., None] * AB
            d2 = np.einsum("nkd,nkd->nk", diff, diff)
            j = np.argmin(d2, axis=1)
            s0 = sv[j] + f[np.arange(x.shape[0]), j] * ds
            s = s0.copy()
            lo_s, hi_s = np.maximum(sv[j] - ds, 0.0), np.minimum(sv[j] + 2 * ds, self.s_max)
            for _ in range(6):
                D = self.derivatives(s, 2)
                r = D[:, 0] - x
                g = np.einsum("nd,nd->n", r, D[:, 1])
                h = np.einsum("nd,nd->n", D[:, 1], D[:, 1]) + np.einsum("nd,nd->n", r, D[:, 2])
                step = np.where(h > 0, g / np.where(h > 0, h, 1.0), 0.0)
                s = np.clip(s - step, lo_s, hi_s)
            p_ref = self.position(s) - x
            p_0 = self.position(s0) - x
            dr = np.hypot(p_ref[:, 0], p_ref[:, 1])
            d0 = np.hypot(p_0[:, 0], p_0[:, 1])
            better = dr <= d0
            s_out[lo:lo + 1024] = np.where(better, s, s0)
            d_out[lo:lo + 1024] = np.where(better, dr, d0)
        return s_out, d_out

    def deviation(self, track, s=None) -> Deviation:
        """The deviation KPIs of (6.5.2) for a vessel track (N, 2) [m].

        With ``s`` None (default): |p_k - p_d| to the closest point of the path (the deviation
        from the path; see :meth:`closest`). With ``s`` given (the path parameter at each sample):
        |p_d(s_k) - p_k| literally as (6.5.2) writes it (the error to the reference point, which
        also contains the along-path lag). Returns mean (6.5.2a) and max (6.5.2b).
        """
        X = _points(track, "track")
        if s is None:
            sv, d = self.closest(X)
        else:
            sv = np.asarray(s, dtype=float).reshape(-1)
            if sv.shape[0] != X.shape[0]:
                raise ShapeError(f"s must have one value per track point ({X.shape[0]}), got {sv.shape[0]}")
            r = self.position(sv) - X
            d = np.hypot(r[:, 0], r[:, 1])
        return Deviation(float(d.mean()), float(d.max()), d, sv)

    def corridor_check(self) -> np.ndarray:
        """Per segment: every control point within zeta/2 of its leg (so the segment is), (m,) bool."""
        return np.array([s.corridor_ok for s in self._segments], dtype=bool)


def _zeta(value: Any, name: str) -> float:
    if isinstance(value, (float, np.floating)) and math.isinf(value) and value > 0:
        return math.inf
    v = checks.real(value, name, "m")
    if v <= 0.0:
        raise ParameterError(f"{name} must be positive (the corridor breadth), got {value!r} m")
    return v


def _readonly(a: np.ndarray) -> np.ndarray:
    b = np.array(a, dtype=float, copy=True)
    b.setflags(write=False)
    return b
