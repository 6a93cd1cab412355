"""The control design model of CSEI (3.2.1): M nu_dot = -D nu + R(psi)^T b + tau, b_dot = 0.

:class:`DesignModel` holds M (M_RB + M_A of App. A) and a linear damping D; the maneuvering
controller (:mod:`cse1.control.backstepping`, 5.3) is designed on it and the passive observer
(:mod:`cse1.navigation.observer`, 5.1) estimates on it. Frames: nu = (u, v, r) in {b}; b is
the North-East bias [N, N, N m]. Docs: ``docs/backstepping.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.errors import ParameterError
from cse1.physics.vessel import VesselParams, damping_matrix, mass_matrix

__all__ = ["DesignModel"]

_mat3 = checks.matrix3


@dataclass(frozen=True, eq=False)
class DesignModel:
    """The control design model (3.2.1): M nu_dot = -D nu + R^T b + tau.

    Attributes
    ----------
    M : (3, 3) array
        Mass matrix M_RB + M_A [kg, kg m, kg m^2] (App. A).
    D : (3, 3) array
        Linear damping [kg/s, ...] of the model.
    """

    M: np.ndarray
    D: np.ndarray

    def __post_init__(self) -> None:
        M = _mat3(self.M, "M")
        D = _mat3(self.D, "D")
        if np.any(np.linalg.eigvalsh(0.5 * (M + M.T)) <= 0):
            raise ParameterError("M must be positive definite")
        M.setflags(write=False)
        D.setflags(write=False)
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "_Minv", np.linalg.inv(M))

    @classmethod
    def from_vessel(cls, params: VesselParams | None = None, U: float = 0.0) -> "DesignModel":
        """(3.2.1) for CSEI: M of App. A and D = D(nu) of (A.3)-(A.4) at nu = (U, 0, 0).

        U = 0 gives the linear damping of Table A.2 (the model of low-speed maneuvering; the
        thesis' (3.2.1) "linearized about v = r = 0 and u = U"). At U > 0 the surge entry also
        holds the quadratic and cubic surge damping at U.
        """
        p = VesselParams() if params is None else params
        if not isinstance(p, VesselParams):
            raise ParameterError(f"params must be a VesselParams, got {type(p).__name__}")
        U = checks.non_negative(U, "U", "m/s")
        return cls(mass_matrix(p), damping_matrix(np.array([U, 0.0, 0.0]), p))

    def nu_dot(self, nu: ArrayLike, tau: ArrayLike, b: ArrayLike = (0.0, 0.0, 0.0),
               psi: float = 0.0) -> np.ndarray:
        """nu_dot of (3.2.1b) [m/s^2, m/s^2, rad/s^2]; b is the NE-frame bias [N, N, N m]."""
        c, s = math.cos(psi), math.sin(psi)
        b = np.asarray(b, dtype=float)
        Rtb = np.array([c * b[0] + s * b[1], -s * b[0] + c * b[1], b[2]])
        return self._Minv @ (-self.D @ np.asarray(nu, dtype=float) + Rtb + np.asarray(tau, dtype=float))
