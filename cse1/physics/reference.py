"""Independent reference: the thesis model (3.1.5) integrated by scipy, no MuJoCo involved.

The truth the MuJoCo physics is tested against: :func:`simulate` integrates
eta_dot = R(psi) nu (3.1.5a) and M nu_dot + C(nu) nu + D(nu) nu = tau (3.1.5b) with the
matrices of :mod:`cse1.physics.vessel` (App. A) by DOP853 at tight tolerances, a
piecewise-constant input (:class:`PiecewiseConstant`) segment by segment so that no step
straddles a switch; :class:`ReferenceResult` holds the run, :func:`rhs` is the right-hand side.
With an ocean current (``current=``, a :class:`cse1.physics.current.Current`) it integrates
Fossen's (2021, ch. 10) model on nu_r = nu - nu_c (3.1.2), rigid body on nu and hydrodynamics on
nu_r (:func:`acceleration_in_current`, :func:`current_terms`, matrices written out from
(A.1)-(A.2)); ``form="thesis"`` integrates (3.1.1b) instead, which agrees for a current constant
in {n}. Frames as in :mod:`cse1.physics.vessel`. Docs: ``docs/physics.md``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Callable, Literal, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from cse1.errors import NonFiniteError, ParameterError, ShapeError, SimulationDivergedError
from cse1.physics.current import Current
from cse1.physics.thrusters import ThrusterLayout, ThrusterLimits, extended_thrust_matrix, saturate
from cse1.physics.vessel import VesselParams, acceleration, as_vector3, damping_matrix, rotation, skew

__all__ = ["PiecewiseConstant", "ReferenceResult", "simulate", "rhs", "acceleration_in_current", "current_terms"]


@dataclass(frozen=True)
class PiecewiseConstant:
    """A body force that is constant between switch times.

    ``values[k]`` holds on ``[times[k], times[k+1])`` (the last one until the end).

    Parameters
    ----------
    times : sequence of float, increasing, ``times[0] == 0`` [s]
    values : sequence of (3,) body forces [N, N, N m]
    """

    times: tuple[float, ...]
    values: tuple[tuple[float, float, float], ...]

    def __post_init__(self) -> None:
        times = tuple(float(t) for t in self.times)
        values = tuple(tuple(as_vector3(v, f"values[{k}]").tolist()) for k, v in enumerate(self.values))
        if len(times) != len(values) or not times:
            raise ShapeError(f"times ({len(times)}) and values ({len(values)}) must be equally many, at least one")
        if times[0] != 0.0:
            raise ParameterError(f"times must start at 0, got {times[0]!r}")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ParameterError(f"times must increase strictly, got {times!r}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @classmethod
    def from_thrusters(
        cls,
        times: Sequence[float],
        commands: Sequence[Sequence[float]],
        layout: ThrusterLayout = ThrusterLayout(),
        limits: ThrusterLimits = ThrusterLimits(),
    ) -> "PiecewiseConstant":
        """Body forces of thruster commands u_e (App. C): tau = B_e sat(u_e), B_e of (C.5)."""
        b_e = extended_thrust_matrix(layout)
        return cls(tuple(times), tuple(tuple(b_e @ saturate(u, limits)) for u in commands))

    def __call__(self, t: float) -> np.ndarray:
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        return np.array(self.values[max(k, 0)])


@dataclass
class ReferenceResult:
    """Reference trajectory: ``t`` (n,), ``eta`` (n, 3) in {n}, ``nu`` (n, 3) in {b}."""

    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray


_FORMS = ("fossen", "thesis")


def _m_rb(p: VesselParams) -> np.ndarray:
    """M_RB, the m and I_z entries of (A.1) as printed."""
    return np.array([[p.m, 0.0, 0.0], [0.0, p.m, p.m * p.x_g], [0.0, p.m * p.x_g, p.I_z]])


def _m_a(p: VesselParams) -> np.ndarray:
    """M_A, the added-mass entries of (A.1) as printed."""
    return np.array([[-p.X_udot, 0.0, 0.0], [0.0, -p.Y_vdot, -p.Y_rdot], [0.0, -p.N_vdot, -p.N_rdot]])


def _c_rb(nu: np.ndarray, p: VesselParams) -> np.ndarray:
    """C_RB(nu), the m terms of (A.2) as printed."""
    u, v, r = nu
    c13 = -p.m * p.x_g * r - p.m * v
    c23 = p.m * u
    return np.array([[0.0, 0.0, c13], [0.0, 0.0, c23], [-c13, -c23, 0.0]])


def _c_a(nu: np.ndarray, p: VesselParams) -> np.ndarray:
    """C_A(nu), the added-mass terms of (A.2) as printed."""
    u, v, r = nu
    c13 = p.Y_rdot * r + p.Y_vdot * v
    c23 = -p.X_udot * u
    return np.array([[0.0, 0.0, c13], [0.0, 0.0, c23], [-c13, -c23, 0.0]])


@functools.lru_cache(maxsize=16)
def _mass_matrices(p: VesselParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M_RB, M_A, M_RB + M_A) of ``p`` (cached: the parameters are immutable; treat as read-only)."""
    M_RB, M_A = _m_rb(p), _m_a(p)
    return M_RB, M_A, M_RB + M_A


def current_terms(t: float, psi: float, r: float, current: Current) -> tuple[np.ndarray, np.ndarray]:
    """nu_c and nu_c_dot in {b} (3.1.2) of ``current`` at time ``t`` [s] for heading psi, yaw rate r.

    nu_c = R(psi)^T [v_c^n; 0] and, from d/dt R^T = -S(r) R^T ((A.6b), (A.7)),
    nu_c_dot = R(psi)^T [dv_c^n/dt; 0] - S(r) nu_c (= [r v_c, -r u_c, 0] for a constant current).
    """
    R = rotation(psi)
    vn, ve, an, ae = current.sample(current._check_time(t))
    nu_c = R.T @ np.array([vn, ve, 0.0])
    return nu_c, R.T @ np.array([an, ae, 0.0]) - skew(r) @ nu_c


def acceleration_in_current(
    t: float, eta: ArrayLike, nu: ArrayLike, tau: ArrayLike, p: VesselParams, current: Current,
    form: Literal["fossen", "thesis"] = "fossen"
) -> np.ndarray:
    """Body acceleration nu_dot [m/s^2, m/s^2, rad/s^2] of CSEI in ``current``.

    ``form="fossen"``: M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r = tau
    (the simulator's model). ``form="thesis"``: (3.1.1b) in 3DOF,
    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau. In both nu_r = nu - nu_c (3.1.2) and
    nu_r_dot = nu_dot - nu_c_dot (see :func:`current_terms`).
    """
    if form not in _FORMS:
        raise ParameterError(f"form must be one of {_FORMS}, got {form!r}")
    nu = np.asarray(nu, dtype=float)
    tau = np.asarray(tau, dtype=float)
    nu_c, nu_c_dot = current_terms(t, float(eta[2]), float(nu[2]), current)
    nu_r = nu - nu_c
    _, M_A, M = _mass_matrices(p)
    hydro = _c_a(nu_r, p) @ nu_r + damping_matrix(nu_r, p) @ nu_r
    if form == "fossen":
        b = tau - _c_rb(nu, p) @ nu + M_A @ nu_c_dot - hydro
        return np.linalg.solve(M, b)
    b = tau - _c_rb(nu_r, p) @ nu_r - hydro
    return nu_c_dot + np.linalg.solve(M, b)


def rhs(
    t: float, x: np.ndarray, tau: np.ndarray, p: VesselParams, current: Current | None = None,
    form: Literal["fossen", "thesis"] = "fossen"
) -> np.ndarray:
    """State derivative of (3.1.5) for x = [eta, nu] (6,) and body force tau (3,).

    With ``current`` (a :class:`cse1.physics.current.Current`) the hydrodynamics act on nu_r
    (:func:`acceleration_in_current`, ``form`` as there); eta_dot = R(psi) nu stays the velocity
    over ground. ``current=None``: (3.1.5) exactly as without the argument.
    """
    eta, nu = x[:3], x[3:]
    if current is None:
        return np.concatenate([rotation(eta[2]) @ nu, acceleration(nu, tau, p)])
    return np.concatenate([rotation(eta[2]) @ nu, acceleration_in_current(t, eta, nu, tau, p, current, form)])


def simulate(
    T: float,
    eta0: ArrayLike = (0.0, 0.0, 0.0),
    nu0: ArrayLike = (0.0, 0.0, 0.0),
    tau: PiecewiseConstant | Callable[[float], object] | ArrayLike = (0.0, 0.0, 0.0),
    params: VesselParams | None = None,
    dt_out: float = 0.01,
    rtol: float = 1e-11,
    atol: float = 1e-13,
    current: Current | None = None,
    form: Literal["fossen", "thesis"] = "fossen",
) -> ReferenceResult:
    """Integrate (3.1.5) from (eta0, nu0) for ``T`` seconds.

    Parameters
    ----------
    T : float
        Duration [s].
    eta0, nu0 : array_like (3,)
        Initial pose in {n} and body velocity in {b}.
    tau : PiecewiseConstant, callable ``t -> (3,)`` or array_like (3,)
        Body force [X N, Y N, N N m]. A callable must be smooth (it is sampled by the
        adaptive integrator); use :class:`PiecewiseConstant` for switching inputs.
    params : VesselParams
    dt_out : float
        Output sampling [s]; outputs at k * dt_out, k = 0 .. round(T / dt_out).
    rtol, atol : float
        Tolerances of DOP853.
    current : cse1.physics.current.Current or None
        Ocean current; None = none (then the integration is exactly that without it).
        Its time is the simulation time from 0.
    form : {"fossen", "thesis"}
        Which current model (see :func:`acceleration_in_current`); ignored without a current.

    Returns
    -------
    ReferenceResult

    Examples
    --------
    >>> res = simulate(10.0, nu0=(0.2, 0.0, 0.0))      # coasting from 0.2 m/s: damping slows the boat
    >>> float(res.t[-1]), round(float(res.nu[-1, 0]), 4)
    (10.0, 0.1296)
    """
    p = VesselParams() if params is None else params
    if not math.isfinite(T) or T < 0:
        raise ParameterError(f"T must be a non-negative number of seconds, got {T!r}")
    if not math.isfinite(dt_out) or dt_out <= 0:
        raise ParameterError(f"dt_out must be positive, got {dt_out!r} s")
    if current is not None and not isinstance(current, Current):
        raise ParameterError(f"current must be a cse1.physics.current.Current or None, got {current!r}")
    if form not in _FORMS:
        raise ParameterError(f"form must be one of {_FORMS}, got {form!r}")
    eta0 = as_vector3(eta0, "eta0")
    nu0 = as_vector3(nu0, "nu0")
    n_out = int(round(T / dt_out))
    t_out = np.arange(n_out + 1) * dt_out

    if isinstance(tau, PiecewiseConstant):
        segments = [(t0, np.array(v)) for t0, v in zip(tau.times, tau.values)]
    elif callable(tau):
        segments = [(0.0, tau)]
    else:
        segments = [(0.0, as_vector3(tau, "tau"))]
    bounds = [s[0] for s in segments if s[0] < t_out[-1]] + [float(t_out[-1])]
    segments = segments[: len(bounds) - 1]
    if current is not None and current.varying and t_out[-1] > 0:
        # also stop where the current's cubic pieces join (each piece of the input is split)
        knots = current.breakpoints(float(t_out[-1])).tolist()
        split, split_bounds = [], []
        for (t0, value), t1 in zip(segments, bounds[1:]):
            inner = [k for k in knots if t0 < k < t1]
            for a in [t0] + inner:
                split.append((a, value))
                split_bounds.append(a)
        segments, bounds = split, split_bounds + [bounds[-1]]

    x = np.concatenate([eta0, nu0])
    out = np.empty((n_out + 1, 6))
    out[0] = x
    for (t0, value), t1 in zip(segments, bounds[1:]):
        if callable(value):
            def f(t, y, value=value):
                return rhs(t, y, as_vector3(value(t), "tau(t)"), p, current, form)
        else:
            def f(t, y, value=value):
                return rhs(t, y, value, p, current, form)
        # outputs in (t0, t1], by index to avoid round-off on the grid, plus t1 itself
        k0 = int(math.floor(t0 / dt_out + 1e-9)) + 1
        k1 = int(math.floor(t1 / dt_out + 1e-9))
        t_eval = np.minimum(t_out[k0 : k1 + 1], t1)  # k dt_out may exceed t1 by an ulp
        grid = t_eval if (len(t_eval) and t_eval[-1] == t1) else np.append(t_eval, t1)
        sol = solve_ivp(f, (t0, t1), x, method="DOP853", rtol=rtol, atol=atol, t_eval=grid)
        if not sol.success:
            raise SimulationDivergedError(f"reference integration failed on [{t0}, {t1}] s: {sol.message}")
        out[k0 : k1 + 1] = sol.y.T[: len(t_eval)]
        x = sol.y[:, -1]
        if not np.all(np.isfinite(x)):
            raise NonFiniteError(f"reference state became non-finite at t = {t1} s")
    return ReferenceResult(t=t_out, eta=out[:, :3], nu=out[:, 3:])
