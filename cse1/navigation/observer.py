"""The nonlinear passive observer (thesis 5.1, after Værnø and Skjetne 2017) and its measurements.

:class:`PassiveObserver` is the design model (3.2.1) copied with injection terms (5.1.1a-c),
eta_bar = y - eta_hat (heading wrapped), R(psi) at the measured heading, estimating eta_hat,
nu_hat and the bias b_hat in {n} [N, N, N m]; without a measurement (``y=None``) it dead-reckons
(3.3). Gains :class:`ObserverGains` (L1, L2, L3); the error dynamics (5.1.2) are UGAS if
(1) D + D^T >= 0, (2) L1, L2, L3 are symmetric positive definite, (3) L1 L3 = L3 L1 and
(4) L1 L2 + L2 L1 - 2 L3 > 0 and L3^-1 L1 - L2^-1 > 0, which :func:`gain_conditions` checks.
The thesis' gains (6.5.1) violate 4 and Table A.2's damping violates 1; cse1's default gains
satisfy 2-4, and :func:`observer_model` raises the symmetric part of D to positive
semi-definite. :class:`GNSSCompass` makes the noisy measurements of 6.5.1 (seeded, a rate,
dropouts). Frames: {n} x North, y East, psi from North towards East; nu in {b} (x forward,
y starboard). Docs: ``docs/observer.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.physics.design_model import DesignModel
from cse1.physics.frames import wrap_angle

__all__ = [
    "GNSSCompass",
    "ObserverGains",
    "PassiveObserver",
    "gain_conditions",
    "observer_model",
]


_mat = checks.matrix3
_TWO_PI = 2.0 * math.pi
_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)


@dataclass(frozen=True, eq=False)
class ObserverGains(Params):
    """Injection gains L1 [1/s], L2 [N/m, N/m, N m/rad], L3 [N/(m s), ..] of (5.1.1).

    Defaults: L1 = diag(1, 1, 5), L2 = diag(4, 6, 8), L3 = 0.3 L1 L2 = diag(1.2, 1.8, 12):
    conditions 2-4 hold with margin (l1 l2 - l3 = 0.7 l1 l2 > 0). The heading gains are high
    because the compass is accurate (0.5 deg, 6.5.1) and a lagging heading estimate made the
    controller's yaw loop oscillate (13 deg with L1 = 0.5 in yaw); see docs/observer.md.
    """

    L1: np.ndarray = field(default_factory=lambda: np.diag([1.0, 1.0, 5.0]))
    L2: np.ndarray = field(default_factory=lambda: np.diag([4.0, 6.0, 8.0]))
    L3: np.ndarray = field(default_factory=lambda: np.diag([1.2, 1.8, 12.0]))

    def __post_init__(self) -> None:
        for name in ("L1", "L2", "L3"):
            L = _mat(getattr(self, name), name)
            L.setflags(write=False)
            object.__setattr__(self, name, L)

    @classmethod
    def thesis(cls) -> "ObserverGains":
        """6.5.1: L1 = I, L2 = diag(0.1, 0.1, 0.02), L3 = diag(0.1, 0.1, 0.05) (fail condition 4)."""
        return cls(np.eye(3), np.diag([0.1, 0.1, 0.02]), np.diag([0.1, 0.1, 0.05]))


def gain_conditions(gains: ObserverGains, D: ArrayLike | None = None) -> dict[str, bool]:
    """The stability conditions of 5.1 (list in ``docs/observer.md``), each True or False.

    Keys: "D + D^T >= 0" (only if D is given), "L1, L2, L3 symmetric positive definite",
    "L1 L3 = L3 L1", "L1 L2 + L2 L1 - 2 L3 > 0", "L3^-1 L1 - L2^-1 > 0".
    """
    if not isinstance(gains, ObserverGains):
        raise ParameterError(f"gains must be ObserverGains, got {type(gains).__name__}")
    L1, L2, L3 = gains.L1, gains.L2, gains.L3

    def spd(A, strict=True):
        if not np.allclose(A, A.T, atol=1e-12):
            return False
        ev = np.linalg.eigvalsh(0.5 * (A + A.T))
        return bool(np.all(ev > 1e-12)) if strict else bool(np.all(ev >= -1e-12))

    out: dict[str, bool] = {}
    if D is not None:
        D = _mat(D, "D")
        out["D + D^T >= 0"] = spd(D + D.T, strict=False)
    sym = all(spd(L) for L in (L1, L2, L3))
    out["L1, L2, L3 symmetric positive definite"] = sym
    out["L1 L3 = L3 L1"] = bool(np.allclose(L1 @ L3, L3 @ L1, atol=1e-12))
    A = L1 @ L2 + L2 @ L1 - 2 * L3
    out["L1 L2 + L2 L1 - 2 L3 > 0"] = spd(0.5 * (A + A.T)) if np.allclose(A, A.T) else False
    if sym:
        B = np.linalg.inv(L3) @ L1 - np.linalg.inv(L2)
        out["L3^-1 L1 - L2^-1 > 0"] = spd(0.5 * (B + B.T)) if np.allclose(B, B.T) else False
    else:
        out["L3^-1 L1 - L2^-1 > 0"] = False
    return out


def observer_model(model: DesignModel | None = None) -> DesignModel:
    """The design model with D replaced by the nearest D' with D' + D'^T >= 0 (condition 1).

    D' = D - S, S the symmetric matrix that removes the negative eigenvalues of (D + D^T)/2
    (its skew part, which does no work, is kept). For Table A.2 this changes only the
    sway-yaw coupling.
    """
    m = DesignModel.from_vessel() if model is None else model
    D = m.D
    sym = 0.5 * (D + D.T)
    w, V = np.linalg.eigh(sym)
    neg = V @ np.diag(np.minimum(w, 0.0)) @ V.T
    return DesignModel(m.M, D - neg)


class PassiveObserver:
    """State (eta_hat, nu_hat, b_hat) of the passive observer (5.1.1).

    Parameters
    ----------
    model : DesignModel, optional
        Default :func:`observer_model` of the vessel's design model.
    gains : ObserverGains, optional
    eta0 : (3,) initial eta_hat (e.g. the first measurement); nu_hat and b_hat start at zero.
    check : bool
        Raise ParameterError if the gains violate conditions 2-4 (default True).
    """

    def __init__(self, model: DesignModel | None = None, gains: ObserverGains | None = None,
                 eta0=(0.0, 0.0, 0.0), check: bool = True) -> None:
        self.model = observer_model() if model is None else model
        self.gains = ObserverGains() if gains is None else gains
        if not isinstance(self.model, DesignModel):
            raise ParameterError(f"model must be a DesignModel, got {type(self.model).__name__}")
        if check:
            bad = [k for k, v in gain_conditions(self.gains).items() if not v]
            if bad:
                raise ParameterError(f"observer gains violate the stability conditions of 5.1: {bad}")
        self._Minv = np.linalg.inv(self.model.M)
        self._MinvD = self._Minv @ self.model.D
        self._L1, self._L2, self._L3 = self.gains.L1, self.gains.L2, self.gains.L3
        self.reset(eta0)

    def reset(self, eta0: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        e = np.asarray(eta0, dtype=float)
        if e.shape != (3,) or not np.all(np.isfinite(e)):
            raise ShapeError(f"eta0 must be a finite (x, y, psi), got {eta0!r}")
        self.eta_hat = e.copy()
        self.nu_hat = np.zeros(3)
        self.b_hat = np.zeros(3)
        self._psi = float(e[2])

    def derivatives(self, y: ArrayLike | None, tau: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(eta_hat_dot, nu_hat_dot, b_hat_dot) of (5.1.1) for measurement y (or None) and tau."""
        tau = np.asarray(tau, dtype=float)
        if y is None:
            e = _ZERO3
            psi = float(self.eta_hat[2])
        else:
            y = np.asarray(y, dtype=float)
            e = y - self.eta_hat
            e[2] = (e[2] + math.pi) % _TWO_PI - math.pi  # wrapped to [-pi, pi)
            psi = float(y[2])
        c, s = math.cos(psi), math.sin(psi)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        eta_dot = R @ self.nu_hat + self._L1 @ e
        nu_dot = self._Minv @ (R.T @ (self.b_hat + self._L2 @ e) + tau) - self._MinvD @ self.nu_hat
        b_dot = self._L3 @ e
        return eta_dot, nu_dot, b_dot

    def update(self, y: ArrayLike | None, tau: ArrayLike, dt: float) -> None:
        """Advance by dt [s] with measurement y = (x, y, psi) (None: dead reckoning) and tau in {b}."""
        dt = checks.positive(dt, "dt", "s")
        if y is not None:
            ya = np.asarray(y, dtype=float)
            if ya.shape != (3,):
                raise ShapeError(f"y must be (x, y, psi), got shape {ya.shape}")
            if not math.isfinite(float(ya.sum())):
                raise NonFiniteError(f"y must be finite, got {ya.tolist()!r}")
        ta = np.asarray(tau, dtype=float)
        if ta.shape != (3,) or not math.isfinite(float(ta.sum())):
            raise ShapeError(f"tau must be a finite (X, Y, N), got {tau!r}")
        ed, nd, bd = self.derivatives(y, ta)
        self.eta_hat = self.eta_hat + dt * ed
        self.nu_hat = self.nu_hat + dt * nd
        self.b_hat = self.b_hat + dt * bd


@dataclass
class GNSSCompass:
    """GNSS position and compass heading with white noise (6.5.1), seeded, with dropouts.

    Parameters
    ----------
    sigma_position : float, default 0.2  [m]
    sigma_heading : float, default radians(0.5)  [rad]
    rate : float, default 100.0  [Hz]
        Measurement rate; :meth:`measure` returns None between samples.
    dropouts : sequence of (t_start, t_end), default ()  [s]
        Intervals with no measurement (dead reckoning, 3.3).
    seed : int, default 0
    """

    sigma_position: float = 0.2
    sigma_heading: float = math.radians(0.5)
    rate: float = 100.0
    dropouts: tuple = ()
    seed: int = 0

    def __post_init__(self) -> None:
        self.sigma_position = checks.non_negative(self.sigma_position, "sigma_position", "m")
        self.sigma_heading = checks.non_negative(self.sigma_heading, "sigma_heading", "rad")
        self.rate = checks.positive(self.rate, "rate", "Hz")
        self.dropouts = tuple((checks.real(a, "dropout start", "s"), checks.real(b, "dropout end", "s"))
                              for a, b in self.dropouts)
        self._rng = np.random.default_rng(self.seed)
        self._next = 0.0

    def measure(self, t: float, eta: ArrayLike) -> np.ndarray | None:
        """The measurement at time t [s] of the true pose eta, or None (no sample / dropout)."""
        if t + 1e-12 < self._next:
            return None
        self._next = t + 1.0 / self.rate - 1e-12
        if any(a <= t < b for a, b in self.dropouts):
            return None
        n = self._rng.standard_normal(3)
        e = np.asarray(eta, dtype=float)
        return np.array([e[0] + self.sigma_position * n[0], e[1] + self.sigma_position * n[1],
                         float(wrap_angle(e[2] + self.sigma_heading * n[2]))])
