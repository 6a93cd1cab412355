"""Backstepping maneuvering controller with a unit-tangent gradient update law (thesis 5.3, App. B).

The maneuvering problem (2.2.7)-(2.2.8): follow a path eta_d(s) with the path speed
s_dot -> v_d(s, t). Designed on the control design model (3.2.1), eta_dot = R(psi) nu,
M nu_dot = -D nu + R(psi)^T b + tau, b_dot = 0, in two backstepping steps (5.3.1)-(5.3.8):
:func:`backstepping_law` implements App. B term by term, z1 (B.1a), alpha1 (B.3a) and its
derivative (B.3b), z2 (B.2a), tau (B.7), and the update law (5.3.3);
:class:`ManeuveringController` runs it step by step on a path and a speed assignment, with
gains :class:`BacksteppingGains` (``BacksteppingGains.thesis()`` for 6.5.1's) and output
:class:`BacksteppingOutput`. The CLF decreases (B.6b) when K2 + (D + D^T)/2 > 0, which cse1
checks: CSEI's linear damping (Table A.2) is not symmetric positive definite. Frames: {n}
x North, y East, psi from North towards East; nu and tau = (X, Y, N) [N, N, N m] in {b}
(x forward, y starboard). The App. B table, tuning for CSEI: ``docs/backstepping.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import ParameterError
from cse1.physics.design_model import DesignModel

__all__ = [
    "BacksteppingGains",
    "BacksteppingOutput",
    "ManeuveringController",
    "backstepping_law",
]


_mat3 = checks.matrix3
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, eq=False)
class BacksteppingGains(Params):
    """Gains of the maneuvering controller (5.3.2), (5.3.3), (5.3.8).

    Parameters
    ----------
    K1 : (3,) or (3, 3), default diag(0.3, 0.3, 0.5)  [1/s]
        Step-1 gain (symmetric positive definite).
    K2 : (3,) or (3, 3), default diag(20, 20, 5)  [kg/s, kg/s, kg m^2/s]
        Step-2 gain (symmetric positive definite; with the model's D, K2 + (D + D^T)/2 must be
        positive definite, checked by :class:`ManeuveringController`).
    mu : float, default 0.5  [1/s]
        Scaling of the unit-tangent gradient update law (5.3.3), >= 0 (0: pure tracking).

    The thesis used K1 = 0.01 I, K2 = 20 I (6.5.1; mu not stated): :meth:`thesis`. Its
    commands oscillated and saturated in sway (Fig. 6.5.2); the defaults are cse1's tuning
    (docs/backstepping.md).
    """

    K1: np.ndarray = field(default_factory=lambda: np.array([0.3, 0.3, 0.5]))
    K2: np.ndarray = field(default_factory=lambda: np.array([20.0, 20.0, 5.0]))
    mu: float = 0.5

    def __post_init__(self) -> None:
        for name in ("K1", "K2"):
            K = _mat3(getattr(self, name), name)
            if not np.allclose(K, K.T):
                raise ParameterError(f"{name} must be symmetric")
            if np.any(np.linalg.eigvalsh(K) <= 0):
                raise ParameterError(f"{name} must be positive definite, eigenvalues {np.linalg.eigvalsh(K)}")
            K.setflags(write=False)
            object.__setattr__(self, name, K)
        object.__setattr__(self, "mu", checks.non_negative(self.mu, "mu", "1/s"))

    @classmethod
    def thesis(cls, mu: float = 0.5) -> "BacksteppingGains":
        """The gains of 6.5.1: K1 = 0.01 I, K2 = 20 I (mu is not stated; default 0.5)."""
        return cls(K1=np.full(3, 0.01), K2=np.full(3, 20.0), mu=mu)


@dataclass(frozen=True)
class BacksteppingOutput:
    """One evaluation of the control law (App. B); all vectors (3,) in {b} unless stated."""

    tau: np.ndarray
    s_dot: float
    z1: np.ndarray
    z2: np.ndarray
    alpha1: np.ndarray
    alpha1_dot: np.ndarray
    omega: float
    V1: float
    V1_s: float


def backstepping_law(
    eta: ArrayLike,
    nu: ArrayLike,
    eta_d: ArrayLike,
    eta_d_s: ArrayLike,
    eta_d_s2: ArrayLike,
    v_d: float,
    v_d_s: float = 0.0,
    v_d_t: float = 0.0,
    b_hat: ArrayLike = (0.0, 0.0, 0.0),
    *,
    model: DesignModel,
    gains: BacksteppingGains,
) -> BacksteppingOutput:
    """The control law (B.7) with the update law (5.3.3) at one instant (App. B).

    Parameters
    ----------
    eta : (x, y, psi)
        Pose in {n} [m, m, rad] (measured or estimated).
    nu : (u, v, r)
        Body velocity [m/s, m/s, rad/s].
    eta_d, eta_d_s, eta_d_s2 : (3,)
        The path at the current s and its first two derivatives with respect to s.
    v_d, v_d_s, v_d_t : float
        Speed assignment v_d(s, t) [1/s] and its partial derivatives in s and t (2.2.6).
    b_hat : (3,)
        Bias estimate in {n} [N, N, N m] (from the observer, 5.1).
    model : DesignModel
    gains : BacksteppingGains

    Returns
    -------
    BacksteppingOutput
        tau (B.7), s_dot (5.3.3), and the intermediate signals.
    """
    eta = checks.array(eta, (3,), "eta")
    nu = checks.array(nu, (3,), "nu")
    eta_d = checks.array(eta_d, (3,), "eta_d")
    eta_d_s = checks.array(eta_d_s, (3,), "eta_d_s")
    eta_d_s2 = checks.array(eta_d_s2, (3,), "eta_d_s2")
    b_hat = checks.array(b_hat, (3,), "b_hat")
    v_d = checks.real(v_d, "v_d", "1/s")
    v_d_s = checks.real(v_d_s, "v_d_s", "1/s")
    v_d_t = checks.real(v_d_t, "v_d_t", "1/s^2")
    return _law(eta, nu, eta_d, eta_d_s, eta_d_s2, v_d, v_d_s, v_d_t, b_hat, model, gains)


def _law(eta: np.ndarray, nu: np.ndarray, eta_d: np.ndarray, eta_d_s: np.ndarray, eta_d_s2: np.ndarray,
         v_d: float, v_d_s: float, v_d_t: float, b_hat: np.ndarray, model: DesignModel,
         gains: BacksteppingGains) -> BacksteppingOutput:
    """:func:`backstepping_law` on validated float arrays (the controller's hot path)."""
    K1, K2, M, D = gains.K1, gains.K2, model.M, model.D

    psi, r = float(eta[2]), float(nu[2])
    c, s = math.cos(psi), math.sin(psi)
    RT = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    S = np.array([[0.0, -r, 0.0], [r, 0.0, 0.0], [0.0, 0.0, 0.0]])

    e = eta - eta_d
    e[2] = (e[2] + math.pi) % _TWO_PI - math.pi  # wrap to [-pi, pi)
    z1 = RT @ e                                   # (B.1a)
    z1_s = -RT @ eta_d_s                          # (B.1c)
    V1 = 0.5 * float(z1 @ z1)                     # (B.5a)
    V1_s = -float(eta_d_s @ e)                    # (B.5c)
    norm = math.sqrt(float(eta_d_s @ eta_d_s))
    if norm == 0.0:
        raise ParameterError("eta_d_s is zero: the path has no tangent at this s (a degenerate path)")
    s_dot = v_d - gains.mu * V1_s / norm          # (5.3.3)
    omega = s_dot - v_d                           # (B.4a)
    alpha1 = -K1 @ z1 - z1_s * v_d                # (B.3a): R^T eta_d^s v_d = -z1^s v_d
    z1_dot = -S @ z1 + nu + z1_s * s_dot          # (B.1b)
    v_d_dot = v_d_s * s_dot + v_d_t
    alpha1_dot = -K1 @ z1_dot + S @ z1_s * v_d + RT @ eta_d_s2 * (v_d * s_dot) - z1_s * v_d_dot  # (B.3b)
    z2 = nu - alpha1                              # (B.2a)
    tau = -z1 - K2 @ z2 + D @ alpha1 - RT @ b_hat + M @ alpha1_dot  # (B.7)
    return BacksteppingOutput(tau, float(s_dot), z1, z2, alpha1, alpha1_dot, float(omega), V1, V1_s)


class ManeuveringController:
    """The maneuvering controller with its path parameter s as state (5.3).

    Parameters
    ----------
    path
        An object with ``eta_d(s)``, ``eta_d_s(s)``, ``eta_d_s2(s)`` (each (3,) at a scalar
        s), e.g. :class:`cse1.guidance.bezier.BezierPath`.
    speed
        The speed assignment: a callable ``speed(s, t) -> (v_d, v_d_s, v_d_t)`` [1/s, 1/s,
        1/s^2] (2.2.6).
    model : DesignModel, optional
        Default :meth:`DesignModel.from_vessel` (Table A.1/A.2, U = 0).
    gains : BacksteppingGains, optional
    s0 : float
        Initial path parameter.
    s_max : float, optional
        s is not advanced past this (the end of the path known so far). Nor is it moved
        below 0 (the start of the path) by the update law.

    Raises
    ------
    ParameterError
        If K2 + (D + D^T)/2 is not positive definite (the step-2 CLF would not decrease).
    """

    def __init__(self, path, speed, model: DesignModel | None = None, gains: BacksteppingGains | None = None,
                 s0: float = 0.0, s_max: float | None = None) -> None:
        for name in ("eta_d", "eta_d_s", "eta_d_s2"):
            if not callable(getattr(path, name, None)):
                raise ParameterError(f"path must have a method {name}(s), got {type(path).__name__}")
        if not callable(speed):
            raise ParameterError(f"speed must be a callable speed(s, t) -> (v_d, v_d_s, v_d_t), got {speed!r}")
        self.path = path
        self.speed = speed
        self.model = DesignModel.from_vessel() if model is None else model
        self.gains = BacksteppingGains() if gains is None else gains
        if not isinstance(self.model, DesignModel):
            raise ParameterError(f"model must be a DesignModel, got {type(self.model).__name__}")
        if not isinstance(self.gains, BacksteppingGains):
            raise ParameterError(f"gains must be BacksteppingGains, got {type(self.gains).__name__}")
        D = self.model.D
        sym = self.gains.K2 + 0.5 * (D + D.T)
        if np.any(np.linalg.eigvalsh(0.5 * (sym + sym.T)) <= 0):
            raise ParameterError(
                "K2 + (D + D^T)/2 must be positive definite (eigenvalues "
                f"{np.linalg.eigvalsh(0.5 * (sym + sym.T))}): raise K2"
            )
        self.s = checks.real(s0, "s0", "-")
        self.s_min = 0.0 if self.s >= 0.0 else self.s
        self.s_max = None if s_max is None else checks.real(s_max, "s_max", "-")
        self.last: BacksteppingOutput | None = None
        #: eta_d at the s of the last evaluation (x_d, y_d, psi_d) [m, m, rad]
        self.reference: np.ndarray | None = None
        #: its s-derivative eta_d^s there
        self.reference_s: np.ndarray | None = None

    def output(self, eta: ArrayLike, nu: ArrayLike, t: float,
               b_hat: ArrayLike = (0.0, 0.0, 0.0)) -> BacksteppingOutput:
        """The control law at the current s (no state change)."""
        s = self.s
        v_d, v_d_s, v_d_t = self.speed(s, t)
        evaluate = getattr(self.path, "evaluate", None)
        if evaluate is not None:  # one evaluation for eta_d and its derivatives (a BezierPath)
            ref = evaluate(s)
            ed, eds, eds2 = ref[0], ref[1], ref[2]
        else:
            ed, eds, eds2 = self.path.eta_d(s), self.path.eta_d_s(s), self.path.eta_d_s2(s)
        try:
            x = np.concatenate([np.asarray(a, dtype=float).reshape(3) for a in (eta, nu, ed, eds, eds2, b_hat)])
            vs = (float(v_d), float(v_d_s), float(v_d_t))
            ok = math.isfinite(float(x.sum()) + sum(vs))
        except (TypeError, ValueError):
            ok = False
        if not ok:  # raises the descriptive error
            return backstepping_law(eta, nu, ed, eds, eds2, v_d, v_d_s, v_d_t, b_hat, model=self.model,
                                    gains=self.gains)
        args = (x[0:3], x[3:6], x[6:9], x[9:12], x[12:15])
        b = x[15:18]
        self.reference, self.reference_s = args[2], args[3]
        return _law(*args, *vs, b, self.model, self.gains)

    def update(self, eta: ArrayLike, nu: ArrayLike, t: float, dt: float,
               b_hat: ArrayLike = (0.0, 0.0, 0.0)) -> np.ndarray:
        """tau [N, N, N m] for this step, then advance s by s_dot dt (forward Euler). Returns tau."""
        dt = checks.non_negative(dt, "dt", "s")
        out = self.output(eta, nu, t, b_hat)
        self.last = out
        s_new = max(self.s + out.s_dot * dt, self.s_min)
        if self.s_max is not None:
            s_new = min(s_new, self.s_max)
        self.s = s_new
        return out.tau
