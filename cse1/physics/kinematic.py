"""A kinematic vessel: the thesis' transit kinematics (2.1.2) with a heading and speed loop.

p_dot = U [cos psi, sin psi]^T (2.1.2a), psi_dot = r (2.1.2b): in transit U ~ u (no sway) and,
without current, the course is the heading. :class:`KinematicVessel` drives it with a desired
heading psi_d and surge speed u_d (what :mod:`cse1.guidance.los` produces), for planning
studies and Monte Carlo runs without the hydrodynamics of :mod:`cse1.physics.sim`: the yaw rate
r = clip(k_psi wrap(psi_d - psi), +-U_min / R), held over each step, so the track's radius is
never below the turn radius R (a vessel at rest cannot turn); the surge speed a first-order lag
T_u u_dot = u_d - u; both integrated exactly over the step (an arc when u is constant).
:class:`KinematicParams`: R = :data:`DEFAULT_TURN_RADIUS` (the hybrid A* arcs' R_min / 0.7 =
2.368 m, Fig. 6.4.3), k_psi = 1 1/s and T_u = 1 s (not in the thesis); :class:`KinematicRun`
is a logged run. Frames: x North, y East, psi from North towards East [rad] (continuous, not
wrapped); nu = (u, 0, r); SI units. The step in closed form and its tests: ``docs/los.md``.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import NonFiniteError, ParameterError, ShapeError, SimulationDivergedError
from cse1.physics.vessel import TURN_RADIUS

__all__ = ["DEFAULT_TURN_RADIUS", "KinematicParams", "KinematicVessel", "KinematicRun"]

#: Minimum turn radius R [m]: that of the hybrid A* kinematic primitives (R_min / 0.7 = 2.368 m).
DEFAULT_TURN_RADIUS: float = TURN_RADIUS

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_SERIES = 0.05  # |z| below which phi1(z) = (e^z - 1)/z is summed as a series


@dataclass(frozen=True)
class KinematicParams(Params):
    """Limits and gains of :class:`KinematicVessel`.

    Parameters
    ----------
    turn_radius : float, default DEFAULT_TURN_RADIUS = 2.368
        Minimum turn radius R [m], > 0; the yaw rate is limited to r_max = U / R. Default: the
        hybrid A* arc radius R_min / 0.7, R_min = 3/2 L (Fig. 6.4.3; docs/hybrid_astar.md).
    heading_gain : float, default 1.0
        k_psi [1/s], > 0: r = k_psi wrap(psi_d - psi) before the limit. Not in the thesis.
        k_psi dt must be <= 1 (no overshoot of the sampled heading loop).
    speed_time_constant : float, default 1.0
        T_u [s], >= 0, of the surge lag T_u u_dot = u_d - u; 0 = the speed follows at once.
        Not in the thesis.
    """

    turn_radius: float = DEFAULT_TURN_RADIUS
    heading_gain: float = 1.0
    speed_time_constant: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "turn_radius", checks.positive(self.turn_radius, "KinematicParams.turn_radius", "m")
        )
        object.__setattr__(
            self, "heading_gain", checks.positive(self.heading_gain, "KinematicParams.heading_gain", "1/s")
        )
        object.__setattr__(
            self,
            "speed_time_constant",
            checks.non_negative(self.speed_time_constant, "KinematicParams.speed_time_constant", "s"),
        )


@dataclass(frozen=True)
class KinematicRun:
    """Time series of :meth:`KinematicVessel.run` (row k: the state at t[k], the command from t[k]).

    Attributes
    ----------
    t : (n,) array [s]
    eta : (n, 3) array, (x_N m, y_E m, psi rad) in {n} (psi continuous)
    nu : (n, 3) array, (u m/s, 0, r rad/s) in {b}; r is the rate of the step that ended at t[k]
    psi_d : (n,) array [rad], u_d : (n,) array [m/s]
        The command applied from t[k] (the last row repeats the last command).
    """

    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    psi_d: np.ndarray
    u_d: np.ndarray


def _pose(value: Any, name: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)):
        raise ShapeError(f"{name} must be (x North, y East, psi) [m, m, rad], got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be (x North, y East, psi) [m, m, rad], got {value!r}") from None
    if arr.shape != (3,):
        raise ShapeError(f"{name} must be (x North, y East, psi) [m, m, rad], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


def _phi1(z: complex) -> complex:
    """(e^z - 1) / z, accurate for small |z|."""
    if abs(z) < _SERIES:
        return 1.0 + z * (0.5 + z * (1 / 6 + z * (1 / 24 + z * (1 / 120 + z * (1 / 720 + z / 5040)))))
    return (cmath.exp(z) - 1.0) / z


class KinematicVessel:
    """The kinematic vessel (2.1.2) following a heading and surge-speed command.

    Mirrors :class:`cse1.physics.sim.Simulator`: ``step(psi_d, u_d, n)`` advances ``n`` steps of
    ``dt`` with a command held constant; ``eta``, ``nu``, ``time``, ``dt``, ``reset``.

    Parameters
    ----------
    eta0 : array_like (3,)
        Initial pose (x_N [m], y_E [m], psi [rad]) in {n}.
    dt : float
        Time step [s], > 0 (Table 6.4.1: 0.01 s); ``params.heading_gain * dt <= 1``.
    params : KinematicParams or None
        Turn radius, heading gain, speed time constant (default :class:`KinematicParams`).
    u0 : float
        Initial surge speed [m/s], >= 0.

    Notes
    -----
    Per step (see ``docs/los.md``): u follows u_d with the exact first-order lag; the yaw
    rate r = clip(k_psi wrap(psi_d - psi), +-min(u_start, u_end) / R) is held over the step;
    position and heading are integrated in closed form. The heading error is wrapped, so the
    vessel turns the short way round. The per-step work is scalar ``math`` (no numpy): of the
    order of 10^6 steps/s for one ``step(..., n)`` with large n and 10^5 calls/s of
    ``step(psi_d, u_d)`` on one core (CPython 3.11+).

    Examples
    --------
    >>> v = KinematicVessel((0.0, 0.0, 0.0), u0=0.2)
    >>> v.step(psi_d=0.0, u_d=0.2, n=100)   # 1 s due North at 0.2 m/s
    >>> round(float(v.eta[0]), 12), v.time
    (0.2, 1.0)
    """

    def __init__(
        self,
        eta0: Any = (0.0, 0.0, 0.0),
        dt: float = 0.01,
        params: KinematicParams | None = None,
        u0: float = 0.0,
    ) -> None:
        if params is None:
            params = KinematicParams()
        if not isinstance(params, KinematicParams):
            raise ParameterError(f"params must be a KinematicParams, got {type(params).__name__}")
        self._dt = checks.positive(dt, "dt", "s")
        if params.heading_gain * self._dt > 1.0:
            raise ParameterError(
                f"heading_gain * dt = {params.heading_gain!r} 1/s * {dt!r} s = "
                f"{params.heading_gain * self._dt:g} > 1: the sampled heading loop would overshoot; "
                "lower the gain or the time step"
            )
        self._params = params
        self._k = params.heading_gain
        self._inv_R = 1.0 / params.turn_radius
        T = params.speed_time_constant
        self._lag = T > 0.0
        self._a = math.exp(-self._dt / T) if T > 0.0 else 0.0  # u decay factor per step
        self._b = -self._dt / T if T > 0.0 else 0.0  # real part of z in phi1
        self.reset(eta0, u0)

    # ---------------------------------------------------------------- state
    def reset(self, eta: ArrayLike = (0.0, 0.0, 0.0), u: float = 0.0) -> None:
        """Set the pose ``eta`` = (x, y, psi) [m, m, rad] and surge speed ``u`` >= 0 [m/s]; t = 0, r = 0."""
        x, y, psi = _pose(eta, "eta")
        self._u = checks.non_negative(u, "u", "m/s")
        self._x, self._y, self._psi = x, y, psi
        self._r = 0.0
        self._steps = 0
        self._psi_d = psi
        self._u_d = self._u

    @property
    def params(self) -> KinematicParams:
        return self._params

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return self._dt

    @property
    def time(self) -> float:
        """Time since the last reset [s] (step count times dt)."""
        return self._steps * self._dt

    @property
    def eta(self) -> np.ndarray:
        """Pose (x_N [m], y_E [m], psi [rad]) in {n}; psi continuous (not wrapped)."""
        return np.array([self._x, self._y, self._psi])

    @property
    def nu(self) -> np.ndarray:
        """Body velocity (u [m/s], v = 0, r [rad/s]); r is the yaw rate of the last step."""
        return np.array([self._u, 0.0, self._r])

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, psi) as floats (no array allocation; for tight loops)."""
        return self._x, self._y, self._psi

    @property
    def speed(self) -> float:
        """Surge speed u = U [m/s]."""
        return self._u

    @property
    def r_max(self) -> float:
        """Yaw-rate limit U / R at the current speed [rad/s]."""
        return self._u * self._inv_R

    # ---------------------------------------------------------------- stepping
    def step(self, psi_d: float, u_d: float, n: int = 1) -> None:
        """Advance ``n`` steps of ``dt`` with desired heading ``psi_d`` and surge speed ``u_d``.

        Parameters
        ----------
        psi_d : float
            Desired heading [rad] in {n} (any finite value; the error is wrapped).
        u_d : float
            Desired surge speed [m/s], >= 0.
        n : int
            Number of steps with this command, >= 0.
        """
        # fast path for plain finite floats (x - x == 0 fails for NaN and inf), else the checks
        if not (type(psi_d) is float and psi_d - psi_d == 0.0):
            psi_d = checks.real(psi_d, "psi_d", "rad")
        if not (type(u_d) is float and u_d >= 0.0 and u_d - u_d == 0.0):
            u_d = checks.non_negative(u_d, "u_d", "m/s")
        if type(n) is not int or n < 0:
            if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 0:
                raise ParameterError(f"n must be a non-negative integer number of steps, got {n!r}")
            n = int(n)
        self._psi_d, self._u_d = psi_d, u_d
        x, y, psi, u, r = self._x, self._y, self._psi, self._u, self._r
        dt, k, inv_R = self._dt, self._k, self._inv_R
        lag, a, b = self._lag, self._a, self._b
        cos, sin = math.cos, math.sin
        for _ in range(n):
            if lag:
                u1 = u_d + (u - u_d) * a
                du = u - u_d
            else:
                u = u1 = u_d
                du = 0.0
            r_max = (u if u < u1 else u1) * inv_R  # noqa: FURB136 (min() is slower)
            r = k * ((psi_d - psi + _PI) % _TWO_PI - _PI)
            if r > r_max:
                r = r_max
            elif r < -r_max:
                r = -r_max
            th = r * dt
            h = 0.5 * th
            # integral of u_d e^{i psi(t)} over the step: chord along the mid-step heading
            sinc = 1.0 - h * h / 6.0 if abs(h) < 1e-4 else sin(h) / h
            c = u_d * dt * sinc
            m = psi + h
            x += c * cos(m)
            y += c * sin(m)
            if du != 0.0:
                # plus (u - u_d) times the integral of e^{-t/T_u} e^{i psi(t)}
                w = du * dt * _phi1(complex(b, th)) * complex(cos(psi), sin(psi))
                x += w.real
                y += w.imag
            psi += th
            u = u1
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(psi)):
            raise SimulationDivergedError(f"kinematic vessel state became non-finite: ({x}, {y}, {psi})")
        self._x, self._y, self._psi, self._u, self._r = x, y, psi, u, r
        self._steps += n

    def run(
        self,
        command_fn: Callable[[float, np.ndarray, np.ndarray], tuple[float, float]],
        T: float,
    ) -> KinematicRun:
        """Simulate ``T`` seconds with the command ``(psi_d, u_d) = command_fn(t, eta, nu)``.

        The command is evaluated at the start of every step (zero-order hold), as
        :meth:`cse1.physics.sim.Simulator.run` does with its inputs.

        Parameters
        ----------
        command_fn : callable ``(t, eta, nu) -> (psi_d [rad], u_d [m/s])``
        T : float
            Duration [s], >= 0; rounded to a whole number of steps.

        Returns
        -------
        KinematicRun
            The states at every step, including the start.
        """
        T = checks.non_negative(T, "T", "s")
        if not callable(command_fn):
            raise ParameterError(f"command_fn must be callable, got {command_fn!r}")
        nsteps = round(T / self._dt)
        t = np.empty(nsteps + 1)
        eta = np.empty((nsteps + 1, 3))
        nu = np.empty((nsteps + 1, 3))
        psi_d = np.empty(nsteps + 1)
        u_d = np.empty(nsteps + 1)
        t0, dt = self.time, self._dt
        for i in range(nsteps + 1):
            t[i] = t0 + i * dt
            eta[i] = self._x, self._y, self._psi
            nu[i] = self._u, 0.0, self._r
            if i == nsteps:
                break
            cmd = command_fn(t[i], eta[i].copy(), nu[i].copy())
            try:
                pd, ud = cmd
            except (TypeError, ValueError):
                raise ShapeError(f"command_fn must return (psi_d, u_d), got {cmd!r}") from None
            self.step(pd, ud)
            psi_d[i], u_d[i] = self._psi_d, self._u_d
        if nsteps:
            psi_d[-1], u_d[-1] = psi_d[-2], u_d[-2]
        else:
            psi_d[-1], u_d[-1] = self._psi_d, self._u_d
        return KinematicRun(t=t, eta=eta, nu=nu, psi_d=psi_d, u_d=u_d)

    def __repr__(self) -> str:
        return (
            f"KinematicVessel(eta=({self._x:.6g}, {self._y:.6g}, {self._psi:.6g}), u={self._u:.6g}, "
            f"t={self.time:.6g}, dt={self._dt!r})"
        )
