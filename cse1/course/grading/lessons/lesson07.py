"""Graded tests of lesson 07 — Backstepping and allocation (thesis 2.2.3, 3.2, 5.3, App. B, App. C).

The student's functions (``course/solutions/07_backstepping.ipynb``):
``alpha1(eta, eta_d, eta_d_s, v_d, K1)``, the stabilising function (B.3a) with z1 (B.1a);
``update_law(eta, eta_d, eta_d_s, v_d, mu)``, the unit-tangent gradient update law (5.3.3);
``generalized_inverse(B, tau, W=None)``, (C.1) and (C.2); ``vsp_magnitude_angle(ux, uy)``,
(C.4). Independent truth only: hand values, body-frame geometry and rotation invariance, the
least-norm property (null space, ``numpy.linalg.pinv``, the KKT system of (2.2.9)), polar round
trips, and a closed loop of the rest of App. B on (3.2.1) with Tables A.1-A.2, integrated here;
nothing from ``cse1.control``. What each test checks and how wrong versions fail:
``docs/course.md``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from cse1.course.grading import answers, graded
from cse1.course.grading.answers import floats as _a
from cse1.course.grading.answers import fmt as _fmt
from cse1.course.grading.answers import wrap as _wrap

PI = math.pi
TOL = 1e-9

# CSEI's control design model (3.2.1), from Table A.1 (m = 14.11 kg, I_z = 1.76 kg m^2,
# x_g = 0.0375 m, X_udot = -2, Y_vdot = -10, Y_rdot = N_vdot = 0, N_rdot = -1) and the linear
# damping of Table A.2 (X_u = -0.6555, Y_v = -1.33, Y_r = -7.25, N_v = 0, N_r = -1.9)
M_CSEI = np.array([[16.11, 0.0, 0.0], [0.0, 24.11, 14.11 * 0.0375], [0.0, 14.11 * 0.0375, 2.76]])
D_CSEI = np.array([[0.6555, 0.0, 0.0], [0.0, 1.33, 7.25], [0.0, 0.0, 1.9]])
# B_e of (C.5) with the corrected moment row (ERRATA.md): VSPs at (-0.4574, -+0.055) m, BT at 0.3875 m
B_CSEI = np.array([[1.0, 0.0, 1.0, 0.0, 0.0],
                   [0.0, 1.0, 0.0, 1.0, 1.0],
                   [0.055, -0.4574, -0.055, -0.4574, 0.3875]])


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------





def _body_error(eta, eta_d) -> np.ndarray:
    """z1 by geometry: the error's components along the boat's forward and starboard unit vectors."""
    return answers.to_body((eta[0] - eta_d[0], eta[1] - eta_d[1], _wrap(eta[2] - eta_d[2])), eta[2])


def _truth_alpha1(eta, eta_d, eta_d_s, v_d, K1) -> np.ndarray:
    z1 = _body_error(eta, eta_d)
    ff = answers.to_body(eta_d_s, eta[2])
    return -np.asarray(K1) @ z1 + ff * v_d


def _truth_sdot(eta, eta_d, eta_d_s, v_d, mu) -> float:
    e = np.array([eta[0] - eta_d[0], eta[1] - eta_d[1], _wrap(eta[2] - eta_d[2])])
    t = np.asarray(eta_d_s, dtype=float)
    return float(v_d + mu * (t @ e) / math.sqrt(float(t @ t)))


# --------------------------------------------------------------------------------------------
# Exercise A1: the stabilising function alpha1 (B.3a)
# --------------------------------------------------------------------------------------------

def _call_alpha1(ns, eta, eta_d, eta_d_s, v_d, K1):
    call = f"alpha1({_fmt(eta)}, {_fmt(eta_d)}, {_fmt(eta_d_s)}, {v_d:g}, K1={_fmt(K1)})"
    got = ns["alpha1"](_a(eta), _a(eta_d), _a(eta_d_s), float(v_d), _a(K1))
    return answers.array(got, (3,), call), call


def _alpha1_diagnose(got, eta, eta_d, eta_d_s, v_d, K1) -> str:
    eta, eta_d, eta_d_s, K1 = _a(eta), _a(eta_d), _a(eta_d_s), _a(K1)
    R = answers.rotation(eta[2])
    e = eta - eta_d
    ew = e.copy()
    ew[2] = _wrap(e[2])
    ff = R.T @ eta_d_s * v_d
    close = lambda x: np.allclose(got, x, atol=1e-7)  # noqa: E731
    if abs(ew[2] - e[2]) > 1e-9 and close(-K1 @ (R.T @ e) + ff):
        return (f" The heading error is not wrapped: psi - psi_d = {e[2]:.4f} rad is the same heading error as "
                f"{ew[2]:.4f} rad; wrap it to [-pi, pi) (e.g. (a + pi) % (2 pi) - pi) before using it.")
    if close(-K1 @ (R @ ew) + R @ eta_d_s * v_d) or close(-K1 @ (R @ ew) + ff):
        return (" R(psi) is used where R(psi)^T is needed: z1 = R(psi)^T (eta - eta_d) takes the NE-frame error "
                "into the body frame (x forward, y starboard).")
    if close(-K1 @ (R.T @ ew) + eta_d_s * v_d):
        return (" The feed-forward must be in the body frame too: R(psi)^T eta_d^s v_d, not eta_d^s v_d.")
    if close(K1 @ (R.T @ ew) + ff):
        return " The feedback has the wrong sign: alpha1 = -K1 z1 + ..., so a boat ahead of eta_d is slowed down."
    if close(-K1 @ (R.T @ ew)):
        return " The feed-forward term R(psi)^T eta_d^s v_d is missing: on the path the boat must still move along it."
    if not np.allclose(K1, np.diag(np.diag(K1))) and close(-np.diag(K1) * (R.T @ ew) + ff):
        return " K1 is a full matrix here: use the matrix product K1 @ z1, not only its diagonal."
    if close(-K1 @ (R.T @ (-ew)) + ff):
        return " z1 = R(psi)^T (eta - eta_d): the boat's pose minus the desired one, not the other way round."
    return (" Check each part: z1 = R(psi)^T (eta - eta_d) with the heading error wrapped, then "
            "alpha1 = -K1 @ z1 + R(psi)^T @ eta_d_s * v_d.")


@graded(points=2, timeout=10.0, function="alpha1",
        hint="z1 = R(psi)^T (eta - eta_d) with R(psi) = [[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]] at the boat's heading "
             "psi = eta[2], and the heading error wrapped to [-pi, pi); alpha1 = -K1 @ z1 + R(psi)^T @ eta_d_s * v_d")
def test_alpha1_by_hand(ns):
    """On the path, ahead, to starboard, heading East and South, the heading error across +-pi, a full K1."""
    K = np.diag([0.5, 0.5, 0.5])
    Kfull = np.array([[0.4, 0.1, 0.0], [0.1, 0.3, 0.05], [0.0, 0.05, 0.6]])
    cases = [
        # eta, eta_d, eta_d_s, v_d, K1, want, what
        ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.2, K, (0.2, 0.0, 0.0),
         "on a North-going straight path, heading North: only the feed-forward, 0.2 m/s ahead"),
        ((1.0, 2.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.2, K, (-0.3, -1.0, 0.0),
         "1 m ahead and 2 m to starboard of eta_d, heading North: z1 = (1, 2, 0)"),
        ((0.0, 1.0, PI / 2), (0.0, 0.0, PI / 2), (0.0, 1.0, 0.0), 0.2, K, (-0.3, 0.0, 0.0),
         "heading East on an East-going path, 1 m East of eta_d: that is 1 m ahead in the body frame, z1 = (1, 0, 0)"),
        ((-1.0, 0.0, PI / 2), (0.0, 0.0, PI / 2), (0.0, 2.0, 0.0), 0.1, K, (0.2, -0.5, 0.0),
         "heading East, 1 m South of eta_d: 1 m to starboard, z1 = (0, 1, 0); |eta_d^s| = 2 and v_d = 0.1 give 0.2 m/s"),
        ((4.0, 3.0, PI), (5.0, 3.0, PI), (-1.0, 0.0, 0.0), 0.2, K, (-0.3, 0.0, 0.0),
         "heading South, 1 m South of eta_d on a South-going path: 1 m ahead, z1 = (1, 0, 0)"),
        ((0.0, 0.0, 3.0), (0.0, 0.0, -3.0), (1.0, 0.0, 0.0), 0.0, K,
         (0.0, 0.0, -0.5 * _wrap(6.0)),
         "heading 3 rad, psi_d = -3 rad: the heading error is 6 - 2 pi = -0.283 rad (wrapped), not 6 rad"),
        ((0.0, 0.0, -3.0), (0.0, 0.0, 3.0), (0.0, 0.0, 0.5), 0.2, K,
         (0.0, 0.0, -0.5 * _wrap(-6.0) + 0.1),
         "heading -3 rad, psi_d = 3 rad: the error wraps to 2 pi - 6 = +0.283 rad; psi_d^s v_d = 0.1 rad/s"),
        ((1.0, 2.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.2, Kfull,
         (-0.4 - 0.2 + 0.2, -0.1 - 0.6, -0.1),
         "the same boat 1 m ahead, 2 m to starboard with a full symmetric K1: -K1 @ (1, 2, 0) + (0.2, 0, 0)"),
    ]
    for eta, eta_d, eta_d_s, v_d, K1, want, what in cases:
        got, call = _call_alpha1(ns, eta, eta_d, eta_d_s, v_d, K1)
        assert np.allclose(got, want, atol=TOL), (
            f"{call} should be {_fmt(want)}, got {_fmt(got)} ({what})." + _alpha1_diagnose(got, eta, eta_d, eta_d_s, v_d, K1))


@graded(points=1, timeout=10.0, function="alpha1",
        hint="alpha1 is a body-frame velocity: it depends only on where eta_d is seen from the boat (ahead, to starboard) "
             "and on the path's direction relative to the boat's heading, so use R(psi)^T with psi = eta[2] on both terms")
def test_alpha1_is_a_body_frame_velocity(ns):
    """Random scenes: alpha1 from the error's components along the boat's own axes; rotating the scene changes nothing."""
    rng = np.random.default_rng(707)
    for _ in range(200):
        eta = np.array([*rng.uniform(-20, 20, 2), rng.uniform(-PI, PI)])
        eta_d = np.array([*(eta[:2] + rng.uniform(-3, 3, 2)), _wrap(eta[2] + rng.uniform(-2.5, 2.5))])
        eta_d_s = np.array([*rng.uniform(-4, 4, 2), rng.uniform(-1, 1)])
        v_d = float(rng.uniform(0.0, 0.5))
        A = rng.uniform(-0.5, 0.5, (3, 3))
        K1 = A @ A.T + np.diag(rng.uniform(0.05, 1.0, 3))
        want = _truth_alpha1(eta, eta_d, eta_d_s, v_d, K1)
        got, call = _call_alpha1(ns, eta, eta_d, eta_d_s, v_d, K1)
        assert np.allclose(got, want, atol=1e-8), (
            f"{call}: the error eta - eta_d has the components {_fmt(_body_error(eta, eta_d))} (forward, starboard, "
            "heading) in the boat's own axes, "
            f"so alpha1 should be {_fmt(want)}, got {_fmt(got)}." + _alpha1_diagnose(got, eta, eta_d, eta_d_s, v_d, K1))
        # the whole scene rotated by theta about a point: positions and the path's tangent turn, headings add theta
        theta = float(rng.uniform(-PI, PI))
        c, s = math.cos(theta), math.sin(theta)
        Rt = np.array([[c, -s], [s, c]])
        pivot = rng.uniform(-10, 10, 2)
        eta2 = np.array([*(pivot + Rt @ (eta[:2] - pivot)), _wrap(eta[2] + theta)])
        eta_d2 = np.array([*(pivot + Rt @ (eta_d[:2] - pivot)), _wrap(eta_d[2] + theta)])
        eta_d_s2 = np.array([*(Rt @ eta_d_s[:2]), eta_d_s[2]])
        got2, call2 = _call_alpha1(ns, eta2, eta_d2, eta_d_s2, v_d, K1)
        assert np.allclose(got2, got, atol=1e-8), (
            f"the same scene turned by {theta:.3f} rad: {call2} = {_fmt(got2)}, but {call} = {_fmt(got)}; a body-frame "
            "velocity must not change when the whole picture (boat and path) is turned." + _alpha1_diagnose(
                got2, eta2, eta_d2, eta_d_s2, v_d, K1))


# --------------------------------------------------------------------------------------------
# Exercise A2: the unit-tangent gradient update law (5.3.3)
# --------------------------------------------------------------------------------------------

def _call_sdot(ns, eta, eta_d, eta_d_s, v_d, mu):
    call = f"update_law({_fmt(eta)}, {_fmt(eta_d)}, {_fmt(eta_d_s)}, {v_d:g}, {mu:g})"
    return answers.number(ns["update_law"](_a(eta), _a(eta_d), _a(eta_d_s), float(v_d), float(mu)), call), call


def _sdot_diagnose(got, eta, eta_d, eta_d_s, v_d, mu) -> str:
    eta, eta_d, t = _a(eta), _a(eta_d), _a(eta_d_s)
    e = eta - eta_d
    ew = e.copy()
    ew[2] = _wrap(e[2])
    n3, n2 = float(np.linalg.norm(t)), float(np.linalg.norm(t[:2]))
    close = lambda x: abs(got - x) < 1e-7  # noqa: E731
    if close(v_d - mu * (t @ ew) / n3):
        return (" The correction has the wrong sign: s_dot = v_d + mu eta_d^s^T (eta - eta_d) / |eta_d^s| (= v_d - mu V1^s / "
                "|eta_d^s|), so s speeds up when the boat is ahead of eta_d(s).")
    if close(v_d + mu * (t @ ew)):
        return " Divide by |eta_d^s|: the unit tangent eta_d^s / |eta_d^s| makes the gain independent of the path's parametrisation."
    if close(v_d + mu * (t @ ew) / n3 ** 2):
        return " Divide by |eta_d^s| once (a unit tangent), not by |eta_d^s|^2."
    if n2 > 0 and close(v_d + mu * (t @ ew) / n2):
        return " |eta_d^s| is the norm of the whole 3-vector (x_d^s, y_d^s, psi_d^s), as in (5.3.3), not of its position part."
    if abs(ew[2] - e[2]) > 1e-9 and close(v_d + mu * (t @ e) / n3):
        return (f" The heading error is not wrapped: {e[2]:.4f} rad is the same as {ew[2]:.4f} rad; wrap it to [-pi, pi) "
                "before the dot product.")
    if close(v_d + mu * (t[:2] @ ew[:2]) / n3):
        return " Use all three components of eta - eta_d, the heading error too (the dot product with eta_d^s is over x, y, psi)."
    if close(v_d):
        return " The gradient term is missing: with mu > 0 and the boat off eta_d(s) along the tangent, s_dot differs from v_d."
    return " s_dot = v_d + mu * (eta_d_s @ e) / |eta_d_s| with e = eta - eta_d, its heading component wrapped."


@graded(points=2, timeout=10.0, function="update_law",
        hint="s_dot = v_d + mu * dot(eta_d_s, e) / norm(eta_d_s) with e = eta - eta_d, e[2] wrapped to [-pi, pi), and "
             "norm the Euclidean norm of all three components of eta_d_s")
def test_update_law_by_hand(ns):
    """On the path, ahead and behind (any tangent length), across the path, on a circle with a heading error, the wrap."""
    cases = [
        # eta, eta_d, eta_d_s, v_d, mu, want, what
        ((3.0, 0.0, 0.0), (3.0, 0.0, 0.0), (4.0, 0.0, 0.0), 0.05, 0.5, 0.05, "on the path: s_dot = v_d"),
        ((3.5, 0.0, 0.0), (3.0, 0.0, 0.0), (4.0, 0.0, 0.0), 0.05, 0.5, 0.05 + 0.25,
         "0.5 m ahead along a straight North path: s_dot = v_d + mu * 0.5 whatever |eta_d^s| is"),
        ((2.0, 0.0, 0.0), (3.0, 0.0, 0.0), (0.5, 0.0, 0.0), 0.4, 0.2, 0.4 - 0.2,
         "1 m behind, |eta_d^s| = 0.5: s_dot = v_d - mu * 1"),
        ((3.0, 2.0, 0.0), (3.0, 0.0, 0.0), (4.0, 0.0, 0.0), 0.05, 0.5, 0.05,
         "2 m to the side of a North-going path: the tangent has no component across it, s_dot = v_d"),
        ((1.0, 5.0, 0.0), (0.0, 2.0, 0.0), (0.0, -3.0, 0.0), 0.1, 1.0, 0.1 - 3.0,
         "West-going path, the boat 3 m East (behind) and 1 m North (across): s_dot = v_d - mu * 3"),
        ((0.0, 0.0, 0.5), (0.0, 0.0, 0.3), (3.0, 0.0, 4.0), 0.1, 1.0, 0.1 + 4.0 * 0.2 / 5.0,
         "on a turning path with psi_d^s = 4, |eta_d^s| = |(3, 0, 4)| = 5, a heading error of 0.2 rad counts"),
        ((0.0, 0.0, 3.0), (0.0, 0.0, -3.0), (0.0, 0.0, 1.0), 0.0, 1.0, _wrap(6.0),
         "heading error 3 - (-3) = 6 rad is -0.283 rad once wrapped"),
        ((1.0, 1.0, -3.1), (0.0, 0.0, 3.1), (3.0, 4.0, 12.0), 0.2, 0.5, 0.2 + 0.5 * (7.0 + 12.0 * _wrap(-6.2)) / 13.0,
         "a diagonal tangent (3, 4, 12) of length 13, the heading error -6.2 rad wraps to +0.083 rad"),
    ]
    for eta, eta_d, eta_d_s, v_d, mu, want, what in cases:
        got, call = _call_sdot(ns, eta, eta_d, eta_d_s, v_d, mu)
        assert abs(got - want) < TOL, (f"{call} should be {want:.6g}, got {got:.6g} ({what})."
                                       + _sdot_diagnose(got, eta, eta_d, eta_d_s, v_d, mu))


# --------------------------------------------------------------------------------------------
# Exercise A: the closed loop on the control design model (3.2.1) with the rest of App. B
# --------------------------------------------------------------------------------------------

class _Circle:
    """Centre (0, R), starting at the origin heading North, turning to starboard: psi_d = s (rad)."""

    def __init__(self, R: float):
        self.R = R

    def __call__(self, s):
        R = self.R
        return (np.array([R * math.sin(s), R * (1.0 - math.cos(s)), s]),
                np.array([R * math.cos(s), R * math.sin(s), 1.0]),
                np.array([-R * math.sin(s), R * math.cos(s), 0.0]))


class _Line:
    """p0 + s L (cos chi, sin chi), psi_d = chi (given, not wrapped)."""

    def __init__(self, p0, chi: float, L: float):
        self.p0, self.chi, self.L = np.asarray(p0, dtype=float), chi, L

    def __call__(self, s):
        c, sn = math.cos(self.chi), math.sin(self.chi)
        return (np.array([self.p0[0] + s * self.L * c, self.p0[1] + s * self.L * sn, self.chi]),
                np.array([self.L * c, self.L * sn, 0.0]), np.zeros(3))


def _closed_loop(ns, path, eta0, s0, T, K1, K2, mu, b, U=0.2):
    """Integrate (3.2.1) under (B.7) with the student's alpha1 and update law; the rest of App. B is here."""
    from scipy.integrate import solve_ivp

    a1f, slf = ns["alpha1"], ns["update_law"]
    M, D = M_CSEI, D_CSEI
    Minv = np.linalg.inv(M)

    def law(x):
        eta, nu, s = x[:3], x[3:6], float(x[6])
        ed, eds, eds2 = path(s)
        vd = U / math.hypot(eds[0], eds[1])        # (2.2.6a); constant on a line or a circle: v_d^s = v_d^t = 0
        a1 = answers.array(a1f(eta.copy(), ed.copy(), eds.copy(), vd, K1.copy()), (3,), "alpha1(...) in the closed loop")
        sdot = answers.number(slf(eta.copy(), ed.copy(), eds.copy(), vd, mu), "update_law(...) in the closed loop")
        RT = answers.rotation(eta[2]).T
        r = nu[2]
        S = np.array([[0.0, -r, 0.0], [r, 0.0, 0.0], [0.0, 0.0, 0.0]])
        e = eta - ed
        e[2] = _wrap(e[2])
        z1 = RT @ e                                   # (B.1a)
        z1s = -RT @ eds                               # (B.1c)
        z1dot = -S @ z1 + nu + z1s * sdot             # (B.1b)
        a1dot = -K1 @ z1dot + S @ z1s * vd + RT @ eds2 * vd * sdot   # (B.3b) with v_d_dot = 0
        z2 = nu - a1                                  # (B.2a)
        tau = -z1 - K2 @ z2 + D @ a1 - RT @ b + M @ a1dot            # (B.7) with b_hat = b
        # the truth, for the checks
        a1_true = -K1 @ z1 - z1s * vd
        z2_true = nu - a1_true
        V2 = 0.5 * z1 @ z1 + 0.5 * z2_true @ M @ z2_true  # (B.6a)
        sdot_true = vd + mu * (eds @ e) / float(np.linalg.norm(eds))
        return tau, sdot, z1, V2, vd, sdot_true

    start = time.perf_counter()

    def rhs(t, x):
        eta, nu = x[:3], x[3:6]
        tau, sdot, z1, *_ = law(x)
        if not (np.all(np.isfinite(x)) and float(np.linalg.norm(z1)) < 50.0 and abs(float(x[6]) - s0) < 1e3):
            raise AssertionError(f"the closed loop diverged: at t = {t:.2f} s the boat is |z1| = "
                                 f"{float(np.linalg.norm(z1)):.3g} from eta_d(s) (it started within 1 m), s = {x[6]:.4g}; "
                                 "check the signs in alpha1 (-K1 z1, eta - eta_d) and in the update law")
        if time.perf_counter() - start > 25.0:
            raise AssertionError(f"the closed loop did not settle (at t = {t:.2f} s of {T:g} s the integrator is still "
                                 f"taking tiny steps; |z1| = {float(np.linalg.norm(z1)):.3g}): check alpha1 and update_law")
        c, s_ = math.cos(eta[2]), math.sin(eta[2])
        Rtb = np.array([c * b[0] + s_ * b[1], -s_ * b[0] + c * b[1], b[2]])
        return np.concatenate([[c * nu[0] - s_ * nu[1], s_ * nu[0] + c * nu[1], nu[2]],
                               Minv @ (-D @ nu + Rtb + tau), [sdot]])

    x0 = np.concatenate([np.asarray(eta0, dtype=float), np.zeros(3), [s0]])
    sol = solve_ivp(rhs, (0.0, T), x0, method="DOP853", rtol=1e-9, atol=1e-11, t_eval=np.linspace(0.0, T, 301))
    assert sol.success, f"the closed loop could not be integrated ({sol.message}): does alpha1 or update_law blow up?"
    rows = [law(x) for x in sol.y.T]
    return sol, rows


@graded(points=2, timeout=60.0, function=("alpha1", "update_law"),
        hint="if the boat does not settle on the path, check alpha1 (the frame R(psi)^T, the signs, the wrap) and the "
             "sign of the update law's correction: with the rest of App. B correct, V2 of (B.6a) must never increase")
def test_closed_loop_on_the_design_model(ns):
    """Your alpha1 and update law in (B.7) on (3.2.1), integrated by scipy: a circle with a bias, a South-going line."""
    K1 = np.diag([0.3, 0.3, 0.5])
    K2 = np.diag([20.0, 20.0, 5.0])
    mu = 0.5
    runs = [
        ("a circle of radius 3 m turning to starboard, the thesis' bias b = (0.3, 0.1, 0.02) compensated, the boat "
         "starting 0.6 m to port and 0.4 m behind", _Circle(3.0), (-0.4, -0.6, 0.3), 0.0, np.array([0.3, 0.1, 0.02])),
        ("a South-going line (psi_d = pi), the boat starting at psi = -3.0 rad (the heading error wraps) 0.8 m East of it",
         _Line((10.0, 0.0), PI, 2.0), (10.3, 0.8, -3.0), 0.0, np.zeros(3)),
    ]
    T = 80.0
    for what, path, eta0, s0, b in runs:
        sol, rows = _closed_loop(ns, path, eta0, s0, T, K1, K2, mu, b)
        V2 = np.array([r[3] for r in rows])
        z1 = np.array([r[2] for r in rows])
        grow = np.diff(V2)
        k = int(np.argmax(grow))
        assert grow[k] <= 1e-9 * max(1.0, V2[0]), (
            f"{what}: the Lyapunov function V2 = z1^T z1 / 2 + z2^T M z2 / 2 grew from {V2[k]:.6g} to {V2[k + 1]:.6g} "
            f"between t = {sol.t[k]:.2f} and {sol.t[k + 1]:.2f} s; with alpha1 of (B.3a) and the update law (5.3.3) "
            "(B.6b) says it never increases")
        zf = float(np.linalg.norm(z1[-1]))
        assert zf < 1e-3, (f"{what}: after {T:g} s the boat is still |z1| = {zf:.4f} from eta_d(s) "
                           f"(z1 = {_fmt(z1[-1])}, started at |z1| = {np.linalg.norm(z1[0]):.3f}); the geometric task "
                           "(2.2.7) asks z1 -> 0")
        sdot, vd, sdot_true = rows[-1][1], rows[-1][4], rows[-1][5]
        assert abs(sdot - vd) < 1e-4, (f"{what}: after {T:g} s your s_dot = {sdot:.6f} but v_d = {vd:.6f}; the dynamic "
                                       "task (2.2.8) asks s_dot -> v_d")
        assert abs(sdot - sdot_true) < 1e-6, (f"{what}: after {T:g} s your s_dot = {sdot:.6f}, (5.3.3) gives "
                                              f"{sdot_true:.6f}")
        eta_end = sol.y[:3, -1]
        if isinstance(path, _Circle):
            radius = math.hypot(eta_end[0], eta_end[1] - path.R)
            assert abs(radius - path.R) < 1e-3, (f"{what}: the boat ends {radius:.4f} m from the centre, not on the "
                                                 f"circle of radius {path.R} m")
        else:
            assert abs(eta_end[1]) < 1e-3 and abs(_wrap(eta_end[2] - PI)) < 1e-3, (
                f"{what}: the boat ends at y = {eta_end[1]:.4f} m, heading {eta_end[2]:.4f} rad; it should be on the line "
                "y = 0 heading South (pi, mod 2 pi)")
            turned = float(np.max(np.abs(sol.y[2] - eta0[2])))
            assert turned < PI / 2, (f"{what}: the boat turned through {turned:.2f} rad on its way to a heading "
                                     f"{abs(_wrap(eta0[2] - PI)):.2f} rad away, a needless full turn: the heading error "
                                     "must be wrapped")


# --------------------------------------------------------------------------------------------
# Exercise B1: the generalised inverse (C.1)-(C.2)
# --------------------------------------------------------------------------------------------

def _call_ginv(ns, B, tau, W=None):
    B, tau = _a(B), _a(tau)
    call = f"generalized_inverse(B={_fmt(B)}, tau={_fmt(tau)}" + (")" if W is None else f", W={_fmt(W)})")
    got = ns["generalized_inverse"](B.copy(), tau.copy(), None if W is None else _a(W))
    return answers.array(got, (B.shape[1],), call), call


def _ginv_diagnose(got, B, tau, W) -> str:
    B, tau = _a(B), _a(tau)
    Wm = np.eye(B.shape[1]) if W is None else _a(W)
    Wi = np.linalg.inv(Wm)
    if not np.allclose(B @ got, tau, atol=1e-7):
        return (f" B @ u = {_fmt(B @ got)} is not tau: the generalised inverse reproduces tau exactly; "
                "u = W^-1 B^T (B W^-1 B^T)^-1 tau.")
    if W is not None and np.allclose(got, B.T @ np.linalg.solve(B @ B.T, tau), atol=1e-7):
        return " The weights are ignored: with W given, u = W^-1 B^T (B W^-1 B^T)^-1 tau (None means W = I)."
    if W is not None and np.allclose(got, Wm @ B.T @ np.linalg.solve(B @ Wm @ B.T, tau), atol=1e-7):
        return " W is used where W^-1 is needed: a larger weight must make a command more expensive, i.e. smaller."
    return " It gives tau but is not the least (weighted) norm command: u = W^-1 B^T (B W^-1 B^T)^-1 tau."


@graded(points=1, timeout=10.0, function="generalized_inverse",
        hint="u = W^-1 B^T (B W^-1 B^T)^-1 tau (C.1b) with W = identity when W is None; np.linalg.solve or inv for the "
             "(m x m) matrix in the middle; note the transpose the thesis' print lost")
def test_generalized_inverse_by_hand(ns):
    """Square B, a split thruster pair, a Lagrange hand case with weights, CSEI's surge force shared by the VSPs."""
    B4 = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]]
    cases = [
        # B, tau, W, want, what
        ([[2.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 5.0]], (2.0, 4.0, 5.0), None, (1.0, 1.0, 1.0),
         "a square invertible B: u = B^-1 tau"),
        (B4, (1.0, 2.0, 4.0), None, (1.0, 2.0, 2.0, 2.0),
         "the third force shared by two equal actuators: 2 + 2 has the least norm"),
        (B4, (1.0, 2.0, 4.0), np.diag([1.0, 1.0, 1.0, 3.0]), (1.0, 2.0, 3.0, 1.0),
         "min u3^2 + 3 u4^2 with u3 + u4 = 4: the Lagrange condition u3 = 3 u4 gives (3, 1)"),
        (B4, (0.0, 0.0, 1.0), np.diag([5.0, 7.0, 4.0, 1.0]), (0.0, 0.0, 0.2, 0.8),
         "min 4 u3^2 + u4^2 with u3 + u4 = 1: 4 u3 = u4 gives (0.2, 0.8)"),
        (B_CSEI, (2.0, 0.0, 0.0), None, (1.0, 0.0, 1.0, 0.0, 0.0),
         "CSEI, 2 N ahead: the two VSPs push 1 N each (by symmetry, no moment)"),
        (B_CSEI, (0.0, 0.0, 0.0), None, (0.0, 0.0, 0.0, 0.0, 0.0), "no force, no command"),
    ]
    for B, tau, W, want, what in cases:
        got, call = _call_ginv(ns, B, tau, W)
        assert np.allclose(got, want, atol=1e-9), (f"{call} should be {_fmt(want)}, got {_fmt(got)} ({what})."
                                                   + _ginv_diagnose(got, B, tau, W))


def _null_space(B: np.ndarray) -> np.ndarray:
    _, sv, Vt = np.linalg.svd(B)
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    return Vt[rank:].T


@graded(points=1, timeout=20.0, function="generalized_inverse",
        hint="with W = None the answer is the Moore-Penrose solution: it gives B u = tau and has no component in the null "
             "space of B (u = B^T lambda for some lambda)")
def test_generalized_inverse_is_the_least_norm_solution(ns):
    """Random full-rank B (3 x 3 to 3 x 7) and CSEI's B_e: B u = tau, u orthogonal to the null space, = numpy's pinv."""
    rng = np.random.default_rng(7071)
    for k in range(120):
        if k % 4 == 0:
            B = B_CSEI.copy()
        else:
            B = rng.uniform(-2, 2, (3, int(rng.integers(3, 8))))
        tau = rng.uniform(-3, 3, 3)
        got, call = _call_ginv(ns, B, tau)
        assert np.allclose(B @ got, tau, atol=1e-8), (f"{call}: B @ u = {_fmt(B @ got)}, but it must give tau = "
                                                      f"{_fmt(tau)} exactly." + _ginv_diagnose(got, B, tau, None))
        Nul = _null_space(B)
        if Nul.size:
            leak = float(np.max(np.abs(Nul.T @ got)))
            assert leak < 1e-8, (f"{call}: u has a component {leak:.3g} along the null space of B (commands that cancel "
                                 "each other); the least-norm solution has none, so it wastes thrust."
                                 + _ginv_diagnose(got, B, tau, None))
        want = np.linalg.pinv(B) @ tau
        assert np.allclose(got, want, atol=1e-8), f"{call} should be numpy.linalg.pinv(B) @ tau = {_fmt(want)}, got {_fmt(got)}"


@graded(points=1, timeout=20.0, function="generalized_inverse",
        hint="the weighted inverse solves min u^T W u subject to B u = tau (2.2.9): u = W^-1 B^T (B W^-1 B^T)^-1 tau, with "
             "the inverse of W (a heavier weight means a smaller command), W any symmetric positive definite matrix")
def test_weighted_generalized_inverse(ns):
    """Random diagonal and full SPD weights: the Lagrange (KKT) system of (2.2.9), and no other solution is cheaper."""
    rng = np.random.default_rng(7072)
    for k in range(120):
        B = B_CSEI.copy() if k % 3 == 0 else rng.uniform(-2, 2, (3, int(rng.integers(4, 8))))
        r = B.shape[1]
        if k % 2 == 0:
            W = np.diag(rng.uniform(0.2, 5.0, r))
        else:
            A = rng.uniform(-1, 1, (r, r))
            W = A @ A.T + np.diag(rng.uniform(0.2, 2.0, r))
        tau = rng.uniform(-3, 3, 3)
        got, call = _call_ginv(ns, B, tau, W)
        # KKT of min u^T W u s.t. B u = tau: 2 W u + B^T lam = 0, B u = tau
        K = np.block([[2.0 * W, B.T], [B, np.zeros((3, 3))]])
        want = np.linalg.solve(K, np.concatenate([np.zeros(r), tau]))[:r]
        assert np.allclose(B @ got, tau, atol=1e-8), (f"{call}: B @ u = {_fmt(B @ got)}, not tau."
                                                      + _ginv_diagnose(got, B, tau, W))
        assert np.allclose(got, want, atol=1e-8), (f"{call} should be {_fmt(want)} (the solution of the Lagrange "
                                                   f"conditions of min u^T W u s.t. B u = tau), got {_fmt(got)}."
                                                   + _ginv_diagnose(got, B, tau, W))
        Nul = _null_space(B)
        cost = float(got @ W @ got)
        for _ in range(5):
            other = got + Nul @ rng.normal(size=Nul.shape[1])
            assert float(other @ W @ other) >= cost - 1e-9, f"{call}: another solution of B u = tau is cheaper in u^T W u"


# --------------------------------------------------------------------------------------------
# Exercise B2: VSP magnitude and angle (C.4)
# --------------------------------------------------------------------------------------------

def _call_polar(ns, ux, uy):
    call = f"vsp_magnitude_angle({ux:g}, {uy:g})"
    res = ns["vsp_magnitude_angle"](float(ux), float(uy))
    u, a = answers.numbers(res, ("u", "alpha"), call)
    return u, a, call


def _polar_diagnose(u, a, ux, uy) -> str:
    m, want = math.hypot(ux, uy), math.atan2(uy, ux)
    if abs(u - m * m) < 1e-9 and abs(m - 1.0) > 1e-6:
        return " u is the magnitude sqrt(ux^2 + uy^2), not its square."
    swapped = abs(a - math.atan2(ux, uy)) < 1e-9 and abs(want - math.atan2(ux, uy)) > 1e-9
    lost = ux != 0 and abs(a - math.atan(uy / ux)) < 1e-9 and abs(want - math.atan(uy / ux)) > 1e-9
    if swapped and lost:
        return (" Either the arguments of atan2 are swapped or atan(uy / ux) lost the quadrant: alpha = atan2(uy, ux), "
                "y (starboard) first, so (0, 1) is +pi/2 and (-1, 0) is pi.")
    if swapped:
        return (" The arguments of atan2 are swapped: alpha = atan2(uy, ux) is measured from the body x axis (forward) "
                "towards starboard, so (0, 1) is +pi/2.")
    if abs(a - math.degrees(want)) < 1e-9 and abs(want) > 1e-9:
        return " alpha in radians, please (math.atan2 already gives radians)."
    if abs(a - want % (2 * PI)) < 1e-9 and want < 0:
        return " alpha is in (-pi, pi]: (0, -1) is -pi/2 (port), not 3 pi/2. math.atan2 gives that range."
    if ux != 0 and abs(a - math.atan(uy / ux)) < 1e-9:
        return " atan(uy / ux) loses the quadrant (astern looks like ahead): use atan2(uy, ux)."
    return " u = sqrt(ux^2 + uy^2), alpha = atan2(uy, ux) (C.4)."


@graded(points=1, timeout=10.0, function="vsp_magnitude_angle",
        hint="u = sqrt(ux^2 + uy^2), alpha = math.atan2(uy, ux): y (starboard) first; 0 is ahead, pi/2 starboard, "
             "pi astern, -pi/2 port")
def test_vsp_polar_by_hand(ns):
    """Ahead, starboard, astern, port, a 3-4-5 thrust in each quadrant, and no thrust at all."""
    at = math.atan2(4.0, 3.0)
    cases = [
        ((1.0, 0.0), (1.0, 0.0), "ahead"), ((0.0, 0.5), (0.5, PI / 2), "to starboard"),
        ((-2.0, 0.0), (2.0, PI), "astern: +pi (the range is (-pi, pi])"), ((0.0, -1.0), (1.0, -PI / 2), "to port"),
        ((0.3, 0.4), (0.5, at), "ahead and to starboard"), ((-0.3, 0.4), (0.5, PI - at), "astern and to starboard"),
        ((-0.3, -0.4), (0.5, at - PI), "astern and to port"), ((0.3, -0.4), (0.5, -at), "ahead and to port"),
        ((0.0, 0.0), (0.0, 0.0), "no thrust: u = 0 (and atan2(0, 0) = 0)"),
    ]
    for (ux, uy), (wu, wa), what in cases:
        u, a, call = _call_polar(ns, ux, uy)
        assert abs(u - wu) < TOL and abs(a - wa) < TOL, (
            f"{call} should be (u, alpha) = ({wu:.6g}, {wa:.6g}) ({what}), got ({u:.6g}, {a:.6g})."
            + _polar_diagnose(u, a, ux, uy))


@graded(points=1, timeout=10.0, function="vsp_magnitude_angle",
        hint="(C.3) takes (u, alpha) back to ux = u cos(alpha), uy = u sin(alpha); u >= 0 and alpha in (-pi, pi]")
def test_vsp_polar_round_trip(ns):
    """Random thrusts in all four quadrants and sizes: (C.3) of your (u, alpha) gives (ux, uy) back, alpha in (-pi, pi]."""
    rng = np.random.default_rng(7073)
    for k in range(400):
        size = 10.0 ** rng.uniform(-3, 1)
        ang = rng.uniform(-PI, PI)
        ux, uy = size * math.cos(ang), size * math.sin(ang)
        if k < 8:   # each quadrant and each half-axis at least once
            ux, uy = [(1, 1), (-1, 1), (-1, -1), (1, -1), (1, 0), (0, 1), (-1, 0), (0, -1)][k]
            ux, uy = 0.7 * ux, 0.7 * uy
        u, a, call = _call_polar(ns, ux, uy)
        assert u >= 0 and -PI < a <= PI, (f"{call} returned (u, alpha) = ({u:.6g}, {a:.6g}): u must be >= 0 and alpha in "
                                          "(-pi, pi]." + _polar_diagnose(u, a, ux, uy))
        back = (u * math.cos(a), u * math.sin(a))
        assert abs(back[0] - ux) < 1e-9 * max(1.0, size) and abs(back[1] - uy) < 1e-9 * max(1.0, size), (
            f"{call} returned ({u:.6g}, {a:.6g}), and u (cos alpha, sin alpha) = ({back[0]:.6g}, {back[1]:.6g}) is not "
            f"the thrust ({ux:.6g}, {uy:.6g}) (C.3)." + _polar_diagnose(u, a, ux, uy))
