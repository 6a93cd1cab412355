"""CSEI's thrusters: positions (Table 6.2.1b), the extended thrust matrix (C.5), thrust limits.

Two Voith-Schneider propellers (VSP1 to port, VSP2 to starboard, both astern) thrust in any
horizontal direction and a bow thruster (BT) pushes sideways; in the extended formulation of
App. C the command vector is u_e = [VSP1 x, VSP1 y, VSP2 x, VSP2 y, BT y] (forces in N along
{b}: x forward, y starboard), exactly the five MuJoCo actuators of ``mjcf/cse1.xml``
(:data:`ACTUATOR_NAMES`, gain 1), and tau = B_e u_e. :class:`ThrusterLayout` holds the
positions, :class:`ThrusterLimits` the limits (a disc per VSP, applied by :func:`saturate`);
:func:`extended_thrust_matrix` is B_e (C.5) with the moment row corrected to
[-y_VSP1, x_VSP1, -y_VSP2, x_VSP2, x_BT] (N = x F_y - y F_x; ERRATA.md, tested against MuJoCo);
:func:`vsp_polar` is (C.4). Values and sources: ``docs/parameters.md``; the sign check:
``docs/allocation.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cse1.errors import ParameterError, ShapeError
from cse1.physics.vessel import as_floats

__all__ = [
    "ACTUATOR_NAMES",
    "ThrusterLayout",
    "ThrusterLimits",
    "extended_thrust_matrix",
    "saturate",
    "vsp_polar",
]

#: Names of the five MuJoCo actuators, in the order of u_e (App. C).
ACTUATOR_NAMES = ("vsp1_x", "vsp1_y", "vsp2_x", "vsp2_y", "bt_y")


@dataclass(frozen=True)
class ThrusterLayout:
    """Thruster positions in {b} [m] (Table 6.2.1b): x forward, y starboard."""

    vsp1: tuple[float, float] = (-0.4574, -0.055)
    vsp2: tuple[float, float] = (-0.4574, 0.055)
    bt: tuple[float, float] = (0.3875, 0.0)


@dataclass(frozen=True)
class ThrusterLimits:
    """Thrust limits [N].

    The thesis plots the limits (Fig. 6.5.2) but gives no values. The defaults are the thrust
    coefficients of NTNU-MCS' own CSEI simulator (``cybership_software_suite``,
    ``cybership_enterprise1.py``: ``K = diag(2.629, 1.03, 1.03)`` for BT, VSP1, VSP2) times the
    full command of the lab handbook (``u_BT`` in [-1, 1], ``u_VSP`` in [0, 1] at any angle),
    i.e. 2.629 N for the bow thruster and 1.03 N per VSP at zero speed. The lab's HIL force
    maps agree (2.62 N, and 0.83–1.18 N for a VSP depending on the angle) and also show the BT
    losing thrust with forward speed, which is not modelled here. See ``docs/parameters.md``.

    Parameters
    ----------
    vsp_max : float
        Largest thrust magnitude of one VSP [N]; a VSP's (x, y) command is limited to the disc
        of this radius (the VSP can point its thrust in any direction).
    bt_max : float
        Largest bow-thruster force, either way [N].
    """

    vsp_max: float = 1.03
    bt_max: float = 2.629

    def __post_init__(self) -> None:
        for name in ("vsp_max", "bt_max"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ParameterError(f"ThrusterLimits.{name} must be a number, got {value!r}")
            if not math.isfinite(value) or value <= 0:
                raise ParameterError(f"ThrusterLimits.{name} must be positive and finite, got {value!r} N")

    def ctrlrange(self) -> np.ndarray:
        """Per-component box limits of the five actuators, shape (5, 2) [N].

        MuJoCo clamps each component to this box; the disc limit of each VSP is applied by
        :func:`saturate` before the command reaches MuJoCo.
        """
        v, b = self.vsp_max, self.bt_max
        return np.array([[-v, v], [-v, v], [-v, v], [-v, v], [-b, b]])


def extended_thrust_matrix(layout: ThrusterLayout = ThrusterLayout()) -> np.ndarray:
    """B_e of (C.5), shape (3, 5): tau = B_e u_e in {b}, with the moment row corrected.

    Row 3 is [-y_VSP1, x_VSP1, -y_VSP2, x_VSP2, x_BT] (N = x F_y - y F_x); see ``docs/allocation.md``.
    """
    (x1, y1), (x2, y2), (xb, _yb) = layout.vsp1, layout.vsp2, layout.bt
    return np.array(
        [
            [1.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 1.0, 1.0],
            [-y1, x1, -y2, x2, xb],
        ]
    )


def saturate(u: ArrayLike, limits: ThrusterLimits = ThrusterLimits()) -> np.ndarray:
    """Limit u_e to what the thrusters can give: each VSP to a disc, the BT to an interval.

    A VSP command outside its disc keeps its direction and is scaled onto the disc.

    Parameters
    ----------
    u : array_like, shape (5,)
        Extended command u_e [N].
    limits : ThrusterLimits

    Returns
    -------
    numpy.ndarray, shape (5,)
    """
    out = as_floats(u, 5, "u")
    vmax = limits.vsp_max
    for i in (0, 2):
        mag = math.hypot(out[i], out[i + 1])
        if mag > vmax:
            k = vmax / mag
            out[i] *= k
            out[i + 1] *= k
    out[4] = min(max(out[4], -limits.bt_max), limits.bt_max)
    return np.array(out)


def vsp_polar(u: ArrayLike) -> np.ndarray:
    """Magnitudes and angles of the VSPs from u_e (C.4): [u_1, alpha_1, u_2, alpha_2].

    alpha = atan2(u_y, u_x) in rad, 0 = thrust forward, pi/2 = thrust to starboard.
    """
    u = np.asarray(u, dtype=float)
    if u.shape[-1] != 5:
        raise ShapeError(f"u must have 5 components (u_e of App. C), got shape {u.shape}")
    return np.stack(
        [
            np.hypot(u[..., 0], u[..., 1]),
            np.arctan2(u[..., 1], u[..., 0]),
            np.hypot(u[..., 2], u[..., 3]),
            np.arctan2(u[..., 3], u[..., 2]),
        ],
        axis=-1,
    )
