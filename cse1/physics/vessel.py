"""CyberShip Enterprise I: parameters and the 3DOF maneuvering model of the thesis.

Plain numpy, after Fleischer (2020), App. A: :class:`VesselParams` holds the rigid-body,
added-mass and damping coefficients of Tables A.1 and A.2 (defaults = the thesis values;
:meth:`VesselParams.lab_code` the NTNU lab code's m and N_|v|v); :func:`mass_matrix`,
:func:`coriolis_matrix`, :func:`damping_matrix` are (A.1)-(A.4), with (A.4a)'s middle term
X_|u|u |u| (ERRATA.md); :func:`rotation` and :func:`skew` are (A.5) and (A.7);
:func:`acceleration` solves (3.1.5b) for the body acceleration; :func:`damping_power` and
:func:`kinetic_energy` give the power balance (Table A.2's damping is not passive). They serve
the MuJoCo callback (:mod:`cse1.physics.sim`), the scipy reference
(:mod:`cse1.physics.reference`), the observer and the controller. Frames: {n} x North, y East,
psi from North towards East; {b} x forward, y starboard, origin at CO (the CG x_g ahead);
eta [m, m, rad], nu [m/s, m/s, rad/s], tau [N, N, N m] in {b}. Docs: ``docs/parameters.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cse1.checks import Params
from cse1.errors import NonFiniteError, ParameterError, ShapeError

__all__ = [
    "LENGTH",
    "BEAM",
    "VesselParams",
    "rotation",
    "skew",
    "rigid_body_mass_matrix",
    "added_mass_matrix",
    "mass_matrix",
    "coriolis_rigid_body",
    "coriolis_added_mass",
    "coriolis_matrix",
    "damping_matrix",
    "damping_power",
    "kinetic_energy",
    "acceleration",
    "eta_dot",
    "as_vector3",
    "as_floats",
]


#: Length over all [m] (Table 6.2.1a).
LENGTH = 1.105
#: The thesis' smallest turning radius of CSEI, R_min = 3/2 L [m] (6.5, the text of Table 6.5.2).
R_MIN = 1.5 * LENGTH
#: Turning radius the planner and the kinematic vessel assume, R = R_min / 0.7 = 2.368 m: Fig. 6.4.3's
#: "turn rate 0.7 r_max" read as 70 % of the largest turn rate at the same speed
#: (:class:`cse1.guidance.hybrid_astar.HybridAStarParams`).
TURN_RADIUS = R_MIN / 0.7
#: Breadth [m] (Table 6.2.1a).
BEAM = 0.248


@dataclass(frozen=True)
class VesselParams(Params):
    """Rigid-body, added-mass and damping coefficients of CSEI.

    Defaults are Tables A.1 (rigid body and added mass) and A.2 (damping) of the thesis,
    adopted there from NTNU (2020). Naming: ``X_uu`` is X_{|u|u}, ``Y_vv`` is Y_{|v|v},
    ``Y_rv`` is Y_{|r|v}, ``Y_vr`` is Y_{|v|r}, and so on (the absolute-value factor is the first
    letter); ``X_uuu`` etc. are the cubic terms.

    Parameters
    ----------
    m : float
        Mass [kg] (Table A.1; equals the displacement of Table 6.2.1a).
    I_z : float
        Moment of inertia about the body z axis through the body origin CO [kg m^2] (Table A.1,
        the (3, 3) entry of M_RB in (A.1)).
    x_g : float
        Longitudinal position of the centre of gravity in {b} [m] (Table A.1; y_g = 0).
    X_udot, Y_vdot, Y_rdot, N_vdot, N_rdot : float
        Added-mass derivatives [kg, kg, kg m, kg m, kg m^2] (Table A.1).
    X_u, X_uu, X_uuu, X_v, X_vv, X_vvv : float
        Surge damping coefficients (Table A.2). ``X_v``, ``X_vv``, ``X_vvv`` are listed in the
        table but unused by (A.3)–(A.4).
    Y_v, Y_vv, Y_rv, Y_vvv, Y_r, Y_vr, Y_rr, Y_rrr : float
        Sway damping coefficients (Table A.2), entering d22 (A.4b) and d23 (A.4c).
    N_v, N_vv, N_rv, N_vvv, N_r, N_vr, N_rr, N_rrr : float
        Yaw damping coefficients (Table A.2), entering d32 (A.4d) and d33 (A.4e).
    """

    # Table A.1, rigid body
    m: float = 14.11
    I_z: float = 1.760
    x_g: float = 0.0375
    # Table A.1, added mass
    X_udot: float = -2.0
    Y_vdot: float = -10.0
    Y_rdot: float = -0.0
    N_vdot: float = -0.0
    N_rdot: float = -1.0
    # Table A.2, surge
    X_u: float = -0.6555
    X_uu: float = 0.3545
    X_uuu: float = -3.787
    X_v: float = 0.0
    X_vv: float = -2.443
    X_vvv: float = 0.0
    # Table A.2, sway
    Y_v: float = -1.33
    Y_vv: float = -2.776
    Y_rv: float = -0.805
    Y_vvv: float = -64.91
    Y_r: float = -7.25
    Y_vr: float = -0.845
    Y_rr: float = -3.45
    Y_rrr: float = 0.0
    # Table A.2, yaw
    N_v: float = 0.0
    N_vv: float = -2.088
    N_rv: float = 0.130
    N_vvv: float = 0.0
    N_r: float = -1.9
    N_vr: float = 0.080
    N_rr: float = -0.75
    N_rrr: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ParameterError(f"VesselParams.{f.name} must be a real number, got {value!r}")
            if not math.isfinite(float(value)):
                raise NonFiniteError(f"VesselParams.{f.name} must be finite, got {value!r}")
        if self.m <= 0:
            raise ParameterError(f"VesselParams.m must be positive, got {self.m!r} kg")
        if self.I_z <= 0:
            raise ParameterError(f"VesselParams.I_z must be positive, got {self.I_z!r} kg m^2")
        # The CG must leave a positive inertia about the CG itself (MuJoCo needs it).
        if self.I_z - self.m * self.x_g**2 <= 0:
            raise ParameterError(
                f"VesselParams: I_z = {self.I_z!r} kg m^2 is too small for x_g = {self.x_g!r} m "
                f"(inertia about the CG, I_z - m x_g^2, must be positive)"
            )
        if self.Y_rdot != self.N_vdot:
            raise ParameterError(
                f"VesselParams: Y_rdot = {self.Y_rdot!r} and N_vdot = {self.N_vdot!r} must be equal "
                "(M in (A.1) is symmetric)"
            )
        eig = np.linalg.eigvalsh(mass_matrix(self))
        if eig.min() <= 0:
            raise ParameterError(
                f"VesselParams: the mass matrix M = M_RB + M_A (A.1) is not positive definite "
                f"(eigenvalues {eig})"
            )

    @classmethod
    def lab_code(cls, **overrides: float) -> "VesselParams":
        """The parameter set of public NTNU lab code for CSEI.

        Same as the thesis except m = 14.79 kg and N_|v|v = -0.2088 (a factor 10 below the
        thesis' -2.088). Keyword arguments override further fields.
        """
        values = {"m": 14.79, "N_vv": -0.2088}
        values.update(overrides)
        return cls(**values)


def as_floats(value: ArrayLike, n: int, name: str) -> list[float]:
    """Return ``value`` as a list of ``n`` finite floats, or raise naming ``name``.

    Fast for tuples, lists and 1-D arrays (used in the simulator's step path).
    """
    if isinstance(value, (str, bytes)):
        raise ShapeError(f"{name} must be {n} numbers, got {value!r}")
    try:
        vals = [float(x) for x in value]
    except (TypeError, ValueError):
        shape = np.shape(value) if not isinstance(value, (int, float)) else ()
        raise ShapeError(f"{name} must have shape ({n},), got {value!r} (shape {shape})") from None
    if len(vals) != n:
        raise ShapeError(f"{name} must have shape ({n},), got {len(vals)} values: {value!r}")
    for x in vals:
        if not math.isfinite(x):
            raise NonFiniteError(f"{name} must be finite, got {vals!r}")
    return vals


def as_vector3(value: ArrayLike, name: str) -> np.ndarray:
    """Return ``value`` as a finite float array of shape (3,), or raise naming ``name``."""
    return np.array(as_floats(value, 3, name))


def rotation(psi: float) -> np.ndarray:
    """Rotation matrix R(psi) from {b} to {n} (A.5): eta_dot = R(psi) nu (3.1.5a)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(r: float) -> np.ndarray:
    """Skew-symmetric S(r) of (A.7), with d/dt R(psi) = R(psi) S(r) (A.6b)."""
    return np.array([[0.0, -r, 0.0], [r, 0.0, 0.0], [0.0, 0.0, 0.0]])


def rigid_body_mass_matrix(p: VesselParams) -> np.ndarray:
    """M_RB, the rigid-body part of (A.1) [kg, kg m, kg m^2]."""
    return np.array(
        [
            [p.m, 0.0, 0.0],
            [0.0, p.m, p.m * p.x_g],
            [0.0, p.m * p.x_g, p.I_z],
        ]
    )


def added_mass_matrix(p: VesselParams) -> np.ndarray:
    """M_A, the added-mass part of (A.1)."""
    return -np.array(
        [
            [p.X_udot, 0.0, 0.0],
            [0.0, p.Y_vdot, p.Y_rdot],
            [0.0, p.N_vdot, p.N_rdot],
        ]
    )


def mass_matrix(p: VesselParams) -> np.ndarray:
    """M = M_RB + M_A of (A.1), symmetric positive definite."""
    return rigid_body_mass_matrix(p) + added_mass_matrix(p)


def coriolis_rigid_body(nu: ArrayLike, p: VesselParams) -> np.ndarray:
    """C_RB(nu), the rigid-body part of (A.2)."""
    u, v, r = nu
    a = p.m * (p.x_g * r + v)
    b = p.m * u
    return np.array([[0.0, 0.0, -a], [0.0, 0.0, b], [a, -b, 0.0]])


def coriolis_added_mass(nu: ArrayLike, p: VesselParams) -> np.ndarray:
    """C_A(nu), the added-mass part of (A.2)."""
    u, v, r = nu
    a = p.Y_rdot * r + p.Y_vdot * v
    b = -p.X_udot * u
    return np.array([[0.0, 0.0, a], [0.0, 0.0, b], [-a, -b, 0.0]])


def coriolis_matrix(nu: ArrayLike, p: VesselParams) -> np.ndarray:
    """C(nu) = C_RB(nu) + C_A(nu) of (A.2); skew-symmetric."""
    return coriolis_rigid_body(nu, p) + coriolis_added_mass(nu, p)


def damping_matrix(nu: ArrayLike, p: VesselParams) -> np.ndarray:
    """D(nu) = D + D_n(nu) of (A.3) with the entries (A.4a)–(A.4e).

    (A.4a) is used with ``|u|`` on the X_|u|u term (an erratum of the printed thesis).
    """
    u, v, r = nu
    au, av, ar = abs(u), abs(v), abs(r)
    d11 = -p.X_u - p.X_uu * au - p.X_uuu * u * u
    d22 = -p.Y_v - p.Y_vv * av - p.Y_rv * ar - p.Y_vvv * v * v
    d23 = -p.Y_r - p.Y_vr * av - p.Y_rr * ar - p.Y_rrr * r * r
    d32 = -p.N_v - p.N_vv * av - p.N_rv * ar - p.N_vvv * v * v
    d33 = -p.N_r - p.N_vr * av - p.N_rr * ar - p.N_rrr * r * r
    return np.array([[d11, 0.0, 0.0], [0.0, d22, d23], [0.0, d32, d33]])


def damping_power(nu: ArrayLike, p: VesselParams) -> float:
    """Power dissipated by damping, nuᵀ D(nu) nu [W] (may be negative, see ``docs/parameters.md``)."""
    nu = np.asarray(nu, dtype=float)
    return float(nu @ damping_matrix(nu, p) @ nu)


def kinetic_energy(nu: ArrayLike, p: VesselParams) -> float:
    """Kinetic energy including added mass, ½ nuᵀ M nu [J]."""
    nu = np.asarray(nu, dtype=float)
    return float(0.5 * nu @ mass_matrix(p) @ nu)


def acceleration(nu: ArrayLike, tau: ArrayLike, p: VesselParams) -> np.ndarray:
    """Body acceleration nu_dot from (3.1.5b): M nu_dot + C(nu) nu + D(nu) nu = tau.

    Parameters
    ----------
    nu : array_like, shape (3,)
        Body velocity [u, v, r] in m/s, m/s, rad/s.
    tau : array_like, shape (3,)
        Body-frame generalised force [X, Y, N] in N, N, N m.
    p : VesselParams

    Returns
    -------
    numpy.ndarray, shape (3,)
        [u_dot, v_dot, r_dot] in m/s^2, m/s^2, rad/s^2.
    """
    nu = np.asarray(nu, dtype=float)
    tau = np.asarray(tau, dtype=float)
    rhs = tau - coriolis_matrix(nu, p) @ nu - damping_matrix(nu, p) @ nu
    return np.linalg.solve(mass_matrix(p), rhs)


def eta_dot(eta: ArrayLike, nu: ArrayLike) -> np.ndarray:
    """Kinematics (3.1.5a)/(2.1.1): eta_dot = R(psi) nu, in m/s, m/s, rad/s."""
    return rotation(float(eta[2])) @ np.asarray(nu, dtype=float)
