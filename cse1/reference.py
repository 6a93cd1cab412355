"""Independent reference: the thesis model (3.1.5) integrated by scipy, no MuJoCo involved.

This is the truth the MuJoCo physics is tested against. It integrates

    eta_dot = R(psi) nu                                   (3.1.5a)
    M nu_dot + C(nu) nu + D(nu) nu = tau                  (3.1.5b)

with the matrices of :mod:`cse1.vessel` (App. A) and a high-order adaptive scheme (DOP853 at
tight tolerances). Inputs may switch: a piecewise-constant input is integrated segment by
segment so that no step straddles a switch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from .errors import NonFiniteError, ParameterError, ShapeError, SimulationDivergedError
from .thrusters import ThrusterLayout, ThrusterLimits, extended_thrust_matrix, saturate
from .vessel import VesselParams, acceleration, as_vector3, rotation

__all__ = ["PiecewiseConstant", "ReferenceResult", "simulate", "rhs"]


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


def rhs(t: float, x: np.ndarray, tau: np.ndarray, p: VesselParams) -> np.ndarray:
    """State derivative of (3.1.5) for x = [eta, nu] (6,) and body force tau (3,)."""
    eta, nu = x[:3], x[3:]
    return np.concatenate([rotation(eta[2]) @ nu, acceleration(nu, tau, p)])


def simulate(
    T: float,
    eta0=(0.0, 0.0, 0.0),
    nu0=(0.0, 0.0, 0.0),
    tau: PiecewiseConstant | Callable[[float], object] | Sequence[float] = (0.0, 0.0, 0.0),
    params: VesselParams | None = None,
    dt_out: float = 0.01,
    rtol: float = 1e-11,
    atol: float = 1e-13,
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

    Returns
    -------
    ReferenceResult
    """
    p = VesselParams() if params is None else params
    if not math.isfinite(T) or T < 0:
        raise ParameterError(f"T must be a non-negative number of seconds, got {T!r}")
    if not math.isfinite(dt_out) or dt_out <= 0:
        raise ParameterError(f"dt_out must be positive, got {dt_out!r} s")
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

    x = np.concatenate([eta0, nu0])
    out = np.empty((n_out + 1, 6))
    out[0] = x
    for (t0, value), t1 in zip(segments, bounds[1:]):
        if callable(value):
            def f(t, y, value=value):
                return rhs(t, y, as_vector3(value(t), "tau(t)"), p)
        else:
            def f(t, y, value=value):
                return rhs(t, y, value, p)
        # outputs in (t0, t1], by index to avoid round-off on the grid, plus t1 itself
        k0 = int(math.floor(t0 / dt_out + 1e-9)) + 1
        k1 = int(math.floor(t1 / dt_out + 1e-9))
        t_eval = t_out[k0 : k1 + 1]
        grid = t_eval if (len(t_eval) and t_eval[-1] == t1) else np.append(t_eval, t1)
        sol = solve_ivp(f, (t0, t1), x, method="DOP853", rtol=rtol, atol=atol, t_eval=grid)
        if not sol.success:
            raise SimulationDivergedError(f"reference integration failed on [{t0}, {t1}] s: {sol.message}")
        out[k0 : k1 + 1] = sol.y.T[: len(t_eval)]
        x = sol.y[:, -1]
        if not np.all(np.isfinite(x)):
            raise NonFiniteError(f"reference state became non-finite at t = {t1} s")
    return ReferenceResult(t=t_out, eta=out[:, :3], nu=out[:, 3:])
