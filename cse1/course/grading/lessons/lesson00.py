"""Graded tests of lesson 00 — MuJoCo, frames and the Simulator.

The student's functions (``course/solutions/00_mujoco_frames.ipynb``):

* ``rotation_matrix(psi) -> (3, 3)``: R(psi) of (A.5);
* ``eta_dot(eta, nu) -> (3,)``: the kinematics (2.1.1)/(3.1.5a);
* ``body_point_to_ned(p_b, eta) -> (2,)``: a hull point of {b} in {n} (exercise 2b);
* ``froude_number(U, L, g=9.81)`` (6.2.1) and ``model_speed(U_ship, L_model, L_ship)`` (6.2.2).

Each test holds a function to a truth that does not come from the student: cases computed by
hand, properties of rotations ((A.6a), (A.6b), R(a) R(b) = R(a + b)), MuJoCo's own kinematics
(site positions and body velocities of the CSEI MJCF) and cse1's reference functions. None
compares with stored outputs.
"""

from __future__ import annotations

import math

import mujoco  # after cse1 (it picks MuJoCo's OpenGL backend first)
import numpy as np

import cse1
from cse1.course.grading import answers, graded

#: Table 6.2.1a/b: length over all [m] and thruster positions in {b} (x fwd, y stbd) [m]
L_CSEI = 1.105
SITES = {"vsp1": (-0.4574, -0.055), "vsp2": (-0.4574, 0.055), "bt": (0.3875, 0.0)}
KNOT = 1852.0 / 3600.0  # m/s

_MODEL: list = []


def _model():
    """The CSEI MJCF, compiled once per process."""
    if not _MODEL:
        _MODEL.append(cse1.physics.sim.load_model())
    return _MODEL[0]


def _R(ns, psi: float) -> np.ndarray:
    """The student's R(psi): ``rotation_matrix(psi)`` checked to be a finite (3, 3) array."""
    return answers.array(ns["rotation_matrix"](psi), (3, 3), f"rotation_matrix({psi:g})")


def _diagnose_heading(got_bow: np.ndarray, psi: float) -> str:
    """Why the bow points the wrong way: a guess at the usual mistakes."""
    c, s = math.cos(psi), math.sin(psi)
    if np.allclose(got_bow[:2], [c, -s], atol=1e-6):
        return " That is mirrored about North: is the matrix transposed, or are the signs of sin(psi) swapped?"
    d = math.radians(psi)
    if np.allclose(got_bow[:2], [math.cos(d), math.sin(d)], atol=1e-6) or np.allclose(
            got_bow[:2], [math.cos(d), -math.sin(d)], atol=1e-6):
        return " It looks like psi was converted to degrees: psi is already in radians."
    if np.allclose(got_bow[:2], [s, c], atol=1e-6) or np.allclose(got_bow[:2], [-s, c], atol=1e-6):
        return " Are cos and sin swapped?"
    return ""


# --------------------------------------------------------------------------------------------
# Exercise 1: R(psi)
# --------------------------------------------------------------------------------------------


@graded(points=2, timeout=5.0, function="rotation_matrix",
        hint="R(psi) of (A.5): [[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]], psi in radians")
def test_rotation_matrix_hand_cases(ns):
    """R(0) = I, and the bow points where the heading says (East at pi/2, South at pi, ...)."""
    R0 = _R(ns, 0.0)
    assert np.allclose(R0, np.eye(3), atol=1e-12), f"rotation_matrix(0) should be the identity, got\n{R0}"
    bow, stbd = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    cases = [  # heading, where the bow points in {n}, in words
        (math.pi / 2, [0.0, 1.0, 0.0], "East"),
        (math.pi, [-1.0, 0.0, 0.0], "South"),
        (-math.pi / 2, [0.0, -1.0, 0.0], "West"),
        (math.pi / 4, [math.sqrt(0.5), math.sqrt(0.5), 0.0], "North-East"),
    ]
    for psi, want, words in cases:
        got = _R(ns, psi) @ bow
        assert np.allclose(got, want, atol=1e-9), (
            f"heading psi = {psi:.4f} rad: the bow (body x, [1, 0, 0]) should point {words} "
            f"{np.round(want, 4).tolist()} in {{n}}, but rotation_matrix({psi:.4f}) @ [1, 0, 0] = "
            f"{np.round(got, 4).tolist()}.{_diagnose_heading(got, psi)}")
    got = _R(ns, math.pi / 2) @ stbd
    assert np.allclose(got, [-1.0, 0.0, 0.0], atol=1e-9), (
        f"heading East (pi/2), starboard (body y, [0, 1, 0]) should point South [-1, 0, 0], but "
        f"rotation_matrix(pi/2) @ [0, 1, 0] = {np.round(got, 4).tolist()}")
    R = _R(ns, 0.7)
    assert np.allclose(R[2], [0, 0, 1], atol=1e-12) and np.allclose(R[:, 2], [0, 0, 1], atol=1e-12), (
        f"the yaw rate is not rotated: the last row and column of R(psi) should be [0, 0, 1], got\n{R}")


@graded(points=2, timeout=5.0, function="rotation_matrix",
        hint="a rotation is orthogonal (A.6a), has determinant +1, and d/dpsi R(psi) = R(psi) S(1) (A.6b)")
def test_rotation_matrix_is_a_rotation(ns):
    """R^T R = I (A.6a), det R = 1, R(a) R(b) = R(a + b), and dR/dpsi = R S(1) (A.6b)."""
    rng = np.random.default_rng(2020)
    angles = np.concatenate([rng.uniform(-4 * math.pi, 4 * math.pi, 12), [0.3, -2.5, 10.0]])
    S1 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # S(r = 1) of (A.7)
    eps = 1e-6
    for psi in angles:
        psi = float(psi)
        R = _R(ns, psi)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-9), (
            f"R(psi)^T R(psi) should be the identity (A.6a); at psi = {psi:.4f} it is\n{np.round(R.T @ R, 6)}")
        det = float(np.linalg.det(R))
        assert abs(det - 1.0) < 1e-9, f"det R(psi) should be +1 (a rotation, no mirror); at psi = {psi:.4f} it is {det:.6f}"
        dR = (_R(ns, psi + eps) - _R(ns, psi - eps)) / (2 * eps)
        assert np.allclose(dR, R @ S1, atol=1e-5), (
            f"d/dpsi R(psi) should be R(psi) S(1) (A.6b: R_dot = R S(r) with r = psi_dot); at psi = {psi:.4f} "
            f"it is\n{np.round(dR, 5)}\ninstead of\n{np.round(R @ S1, 5)}\n"
            "(transposed R gives -R S(1); degrees give R S(1) times pi/180)")
    for a, b in zip(angles[:-1], angles[1:]):
        a, b = float(a), float(b)
        assert np.allclose(_R(ns, a) @ _R(ns, b), _R(ns, a + b), atol=1e-9), (
            f"turning by a then by b is turning by a + b: R({a:.4f}) R({b:.4f}) should equal R({a + b:.4f})")


@graded(points=1, timeout=5.0, function="rotation_matrix",
        hint="compare your matrix with (A.5) entry by entry")
def test_rotation_matrix_matches_cse1(ns):
    """rotation_matrix(psi) equals cse1.physics.vessel.rotation(psi) for random headings."""
    rng = np.random.default_rng(7)
    for psi in rng.uniform(-20.0, 20.0, 25):
        for arg in (float(psi), np.float64(psi)):
            got = _R(ns, arg)
            want = cse1.physics.vessel.rotation(float(psi))
            assert np.allclose(got, want, atol=1e-12), (
                f"rotation_matrix({float(psi):.4f}) =\n{np.round(got, 6)}\nbut (A.5) gives\n{np.round(want, 6)}")


# --------------------------------------------------------------------------------------------
# Exercise 2: eta_dot
# --------------------------------------------------------------------------------------------


def _eta_dot(ns, eta, nu) -> np.ndarray:
    eta = np.array(eta, dtype=float)
    nu = np.array(nu, dtype=float)
    e0, n0 = eta.copy(), nu.copy()
    out = answers.array(ns["eta_dot"](eta, nu), (3,), "eta_dot(eta, nu)")
    assert np.array_equal(eta, e0) and np.array_equal(nu, n0), "eta_dot must not change its inputs eta and nu"
    return out


@graded(points=2, timeout=5.0, function="eta_dot",
        hint="(2.1.1): x_dot = u cos(psi) - v sin(psi), y_dot = u sin(psi) + v cos(psi), psi_dot = r")
def test_eta_dot_hand_cases(ns):
    """Heading East with pure surge moves East; sway to starboard heading North moves East; psi_dot = r."""
    cases = [  # eta, nu, expected eta_dot, in words
        ([0.0, 0.0, math.pi / 2], [0.2, 0.0, 0.0], [0.0, 0.2, 0.0], "heading East with pure surge 0.2 m/s, the boat moves East"),
        ([5.0, -3.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.1, 0.0], "heading North with sway 0.1 m/s to starboard, the boat moves East"),
        ([0.0, 0.0, math.pi / 2], [0.0, 0.1, 0.0], [-0.1, 0.0, 0.0], "heading East with sway 0.1 m/s to starboard, the boat moves South"),
        ([1.0, 2.0, math.pi], [0.3, 0.0, 0.05], [-0.3, 0.0, 0.05], "heading South with surge 0.3 m/s and r = 0.05 rad/s"),
        ([0.0, 0.0, math.pi / 4], [1.0, 0.0, -0.2], [math.sqrt(0.5), math.sqrt(0.5), -0.2], "heading North-East with surge 1 m/s"),
    ]
    for eta, nu, want, words in cases:
        got = _eta_dot(ns, eta, nu)
        assert np.allclose(got, want, atol=1e-9), (
            f"{words}: eta_dot({eta}, {nu}) should be {np.round(want, 4).tolist()}, "
            f"got {np.round(got, 4).tolist()}")


@graded(points=2, timeout=10.0, function="eta_dot",
        hint="eta_dot = R(psi) nu (3.1.5a), psi = eta[2] in radians; x and y of eta do not matter")
def test_eta_dot_matches_mujoco_and_cse1(ns):
    """For random poses and velocities, eta_dot agrees with MuJoCo's joint velocities and with cse1.physics.vessel.eta_dot."""
    m = _model()
    d = mujoco.MjData(m)
    hull = m.body("hull").id
    vel = np.zeros(6)
    rng = np.random.default_rng(11)
    for _ in range(20):
        eta = np.array([rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-15, 15)])
        qvel = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5)])
        # MuJoCo: joints north, east, yaw have qpos = eta and qvel = eta_dot; read the body velocity
        d.qpos[:] = eta
        d.qvel[:] = qvel
        mujoco.mj_forward(m, d)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, hull, vel, 1)  # [ang; lin], body axes
        lin_b = cse1.physics.frames.mujoco_to_body(vel[3:])
        ang_b = cse1.physics.frames.mujoco_to_body(vel[:3])
        nu = np.array([lin_b[0], lin_b[1], ang_b[2]])
        got = _eta_dot(ns, eta, nu)
        assert np.allclose(got, qvel, atol=1e-9), (
            f"at eta = {np.round(eta, 4).tolist()} MuJoCo moves the boat with body velocity nu = "
            f"{np.round(nu, 4).tolist()} at eta_dot = {np.round(qvel, 4).tolist()}, but your "
            f"eta_dot gives {np.round(got, 4).tolist()}")
        want = cse1.physics.vessel.eta_dot(eta, nu)
        assert np.allclose(got, want, atol=1e-9), (
            f"eta_dot({np.round(eta, 4).tolist()}, {np.round(nu, 4).tolist()}) = {np.round(got, 4).tolist()}, "
            f"but R(psi) nu = {np.round(want, 4).tolist()}")


# --------------------------------------------------------------------------------------------
# Exercise 2b: a hull point in {n}
# --------------------------------------------------------------------------------------------


@graded(points=2, timeout=10.0, function="body_point_to_ned",
        hint="p_n = eta[:2] + R_2(psi) p_b, R_2 the upper-left 2x2 block of (A.5); body y is starboard")
def test_body_point_to_ned_matches_mujoco_sites(ns):
    """The thruster sites of Table 6.2.1b land where MuJoCo puts them, for several poses."""
    f = ns["body_point_to_ned"]
    # by hand: heading East at (10, 20), the bow thruster 0.3875 m forward is 0.3875 m further East
    got = answers.array(f(np.array(SITES["bt"]), np.array([10.0, 20.0, math.pi / 2])), (2,), "body_point_to_ned(p_b, eta)")
    assert np.allclose(got, [10.0, 20.3875], atol=1e-9), (
        f"heading East at (10, 20), the bow thruster (0.3875 m forward) should be at [10, 20.3875], "
        f"got {np.round(got, 4).tolist()}")
    m = _model()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    poses = [np.array([0.0, 0.0, 0.0]), np.array([3.0, 2.0, 0.5]), np.array([-1.0, 4.0, -2.0])]
    poses += [np.array([rng.uniform(-40, 40), rng.uniform(-40, 40), rng.uniform(-10, 10)]) for _ in range(6)]
    for eta in poses:
        d.qpos[:] = eta
        mujoco.mj_kinematics(m, d)
        for name, p_b in SITES.items():
            want = cse1.physics.frames.mujoco_to_ned(d.site(name).xpos)[:2]
            p = np.array(p_b)
            e = eta.copy()
            got = answers.array(f(p, e), (2,), "body_point_to_ned(p_b, eta)")
            assert np.array_equal(p, np.array(p_b)) and np.array_equal(e, eta), \
                "body_point_to_ned must not change its inputs"
            assert np.allclose(got, want, atol=1e-9), (
                f"with the boat at eta = {np.round(eta, 4).tolist()}, MuJoCo puts the {name.upper()} site "
                f"{list(p_b)} (Table 6.2.1b) at {np.round(want, 4).tolist()} (North, East), your "
                f"body_point_to_ned gives {np.round(got, 4).tolist()}")


# --------------------------------------------------------------------------------------------
# Exercise 3: Froude scaling
# --------------------------------------------------------------------------------------------


@graded(points=1, timeout=5.0, function="froude_number",
        hint="(6.2.1): Fr = U / sqrt(g L), with g = 9.81 m/s^2 unless given")
def test_froude_number(ns):
    """Fr of CSEI at 0.2 m/s is 0.0607; the ship at 0.2 sqrt(50) m/s has the same; g is used."""
    f = ns["froude_number"]
    # by hand: 0.2 / sqrt(9.81 * 1.105) = 0.2 / 3.29242 = 0.060746
    got = answers.number(f(0.2, L_CSEI), "froude_number(0.2, 1.105)")
    assert abs(got - 0.0607455338) < 1e-6, (
        f"CSEI (L = 1.105 m) at U = 0.2 m/s: Fr = 0.2 / sqrt(9.81 * 1.105) = 0.06075, got {got:.6g}"
        + (" (the square root is missing?)" if abs(got - 0.2 / (9.81 * L_CSEI)) < 1e-9 else ""))
    got = answers.number(f(0.2 * math.sqrt(50.0), 50 * L_CSEI), "froude_number(1.414, 55.25)")
    assert abs(got - 0.0607455338) < 1e-6, (
        f"the 55.25 m tug at U = 0.2 sqrt(50) = 1.414 m/s has the model's Fr = 0.06075, got {got:.6g}")
    got = answers.number(f(3.0, 2.0, g=1.62), "froude_number(3.0, 2.0, g=1.62)")
    assert abs(got - 3.0 / math.sqrt(3.24)) < 1e-9, (
        f"with g = 1.62 m/s^2 (the Moon), U = 3 m/s, L = 2 m: Fr = 3 / sqrt(1.62 * 2) = 1.6667, got {got:.6g} "
        "(is g used?)")
    got = answers.number(f(math.sqrt(9.81 * 4.0), 4.0), "froude_number(sqrt(9.81*4), 4)")
    assert abs(got - 1.0) < 1e-9, f"U = sqrt(g L) is Fr = 1, got {got:.6g}"


@graded(points=2, timeout=5.0, function="model_speed",
        hint="(6.2.2): U_model = sqrt(L_model / L_ship) U_ship; the smaller model runs slower")
def test_model_speed(ns):
    """The 55.25 m tug at 1.414 m/s is CSEI at 0.2 m/s; 4 kn is 0.291 m/s; equal lengths keep the speed."""
    f = ns["model_speed"]
    L_ship = 50 * L_CSEI
    got = answers.number(f(0.2 * math.sqrt(50.0), L_CSEI, L_ship), "model_speed(1.414, 1.105, 55.25)")
    hint = ""
    if abs(got - 0.2 * 50.0) < 1e-6:
        hint = " That is 50 times too fast: are L_model and L_ship swapped?"
    elif abs(got - 0.2 * math.sqrt(50.0) / 50.0) < 1e-6:
        hint = " That is scaled with the length ratio: the speed scales with its square root."
    assert abs(got - 0.2) < 1e-9, (
        f"the tug (L_ship = 55.25 m) at U_ship = 0.2 sqrt(50) = 1.414 m/s corresponds to CSEI "
        f"(L_model = 1.105 m) at 0.2 m/s, got {got:.6g} m/s.{hint}")
    got = answers.number(f(4 * KNOT, L_CSEI, L_ship), "model_speed(4 kn, 1.105, 55.25)")
    assert abs(got - 4 * KNOT / math.sqrt(50.0)) < 1e-9, (
        f"4 kn = 2.0578 m/s at full scale is 2.0578 / sqrt(50) = 0.2910 m/s for CSEI, got {got:.6g} m/s")
    got = answers.number(f(1.7, 3.0, 3.0), "model_speed(1.7, 3.0, 3.0)")
    assert abs(got - 1.7) < 1e-9, f"a model as long as the ship runs at the ship's speed: expected 1.7, got {got:.6g}"
    # same Froude number (6.2.1), computed here: U_m / sqrt(g L_m) = U_s / sqrt(g L_s)
    for U_s, L_m, L_s in ((2.5, 2.0, 80.0), (7.0, 0.5, 120.0), (1.0, 10.0, 40.0)):
        U_m = answers.number(f(U_s, L_m, L_s), f"model_speed({U_s}, {L_m}, {L_s})")
        assert abs(U_m / math.sqrt(9.81 * L_m) - U_s / math.sqrt(9.81 * L_s)) < 1e-9, (
            f"model_speed({U_s}, {L_m}, {L_s}) = {U_m:.6g} m/s does not give the ship's Froude number "
            f"{U_s / math.sqrt(9.81 * L_s):.6g}")
