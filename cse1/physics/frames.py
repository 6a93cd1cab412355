"""The one place where cse1's North-East frames meet MuJoCo's z-up world.

cse1 speaks the thesis' frames (section 2.1): the North-East(-Down) frame {n}, x North, y East,
z down, heading psi from North towards East; the body frame {b}, x forward, y starboard, z down.
MuJoCo's world is z-up: a world point (x_N, y_E, z_D) is (x_N, -y_E, -z_D) there (x North,
y West, z up) and a body vector (fwd, stbd, down) is (fwd, -stbd, -down). The MJCF joints
(slide +x, slide -y, hinge about -z) make the hull's qpos eta = (x, y, psi) itself and its qvel
eta_dot. The functions here are the only conversions between the two conventions, used by the
simulator and the renderer alike; every mapping is its own inverse. Docs: ``docs/physics.md``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "ned_to_mujoco",
    "mujoco_to_ned",
    "body_to_mujoco",
    "mujoco_to_body",
    "heading_to_mujoco_quat",
    "wrap_angle",
    "BODY_TO_MUJOCO",
]

#: Diagonal map of a {b} (or {n}) vector to MuJoCo's body (or world) frame: y and z flip.
BODY_TO_MUJOCO = np.diag([1.0, -1.0, -1.0])


def ned_to_mujoco(p: ArrayLike) -> np.ndarray:
    """World point or vector in {n} (x North, y East[, z down]) to MuJoCo world coordinates.

    Accepts shape (2,), (3,) or (..., 2/3); a 2-vector gets z = 0 (the water surface).
    """
    p = np.asarray(p, dtype=float)
    if p.shape[-1] == 2:
        p = np.concatenate([p, np.zeros(p.shape[:-1] + (1,))], axis=-1)
    return p * np.array([1.0, -1.0, -1.0])


def mujoco_to_ned(p: ArrayLike) -> np.ndarray:
    """MuJoCo world point or vector to {n} (x North, y East, z down); inverse of the above."""
    p = np.asarray(p, dtype=float)
    return p * np.array([1.0, -1.0, -1.0])


def body_to_mujoco(v: ArrayLike) -> np.ndarray:
    """Vector in {b} (x forward, y starboard, z down) to MuJoCo's body frame (y port, z up)."""
    v = np.asarray(v, dtype=float)
    return v * np.array([1.0, -1.0, -1.0])


def mujoco_to_body(v: ArrayLike) -> np.ndarray:
    """Vector in MuJoCo's body frame to {b}; inverse of :func:`body_to_mujoco`."""
    return body_to_mujoco(v)


def heading_to_mujoco_quat(psi: float) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) of a body with heading psi [rad] in {n}.

    A heading psi (clockwise seen from above) is a rotation by -psi about MuJoCo's +z.
    """
    half = -0.5 * float(psi)
    return np.array([np.cos(half), 0.0, 0.0, np.sin(half)])


def wrap_angle(a: ArrayLike):
    """Angle(s) [rad] wrapped to [-pi, pi) (headings, bearings, heading errors)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi
