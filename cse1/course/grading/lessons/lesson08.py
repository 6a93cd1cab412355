"""Graded tests of lesson 08 — Estimating the state (thesis 3.3, 5.1, 6.5.1).

The student's functions (``course/solutions/08_observer.ipynb``): ``observer_rhs(eta_hat,
nu_hat, b_hat, y, tau, M, D, L1, L2, L3)``, the passive observer (5.1.1) with R at the
measured heading, dead reckoning for ``y = None``; ``gain_conditions_hold(L1, L2, L3, D)``, the
conditions listed under (5.1.2), one bool each; ``choose_gains()``, gains meeting conditions
2-4 and accuracy targets with the 6.5.1 noise. Truth: hand values, invariants (injection,
2 pi, turning the scene), ``PassiveObserver.derivatives`` for random full matrices, closed loops
on the design model (3.2.1) written out here, eigenvalues by numpy. What each test checks and
how wrong versions fail: ``docs/course.md``.
"""

from __future__ import annotations

import math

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
B_THESIS = np.array([0.3, 0.1, 0.02])          # 6.5.1, [N, N, N m] in {n}
SIGMA = np.array([0.2, 0.2, math.radians(0.5)])  # 6.5.1, GNSS [m] and compass [rad]
KEYS = ("damping", "spd", "commute", "sum", "ratio")


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------





def _observer_D(D) -> np.ndarray:
    """D with the negative eigenvalues of its symmetric part removed (condition 1), skew part kept."""
    D = np.asarray(D, dtype=float)
    w, V = np.linalg.eigh(0.5 * (D + D.T))
    return D - V @ np.diag(np.minimum(w, 0.0)) @ V.T


D_OBS = _observer_D(D_CSEI)


def _truth_rhs(eta_hat, nu_hat, b_hat, y, tau, M, D, L1, L2, L3):
    """(5.1.1) by geometry: forces and velocities carried between the frames by the boat's own axes."""
    eta_hat, nu_hat, b_hat, tau = _a(eta_hat), _a(nu_hat), _a(b_hat), _a(tau)
    M, D, L1, L2, L3 = (_a(X) for X in (M, D, L1, L2, L3))
    if y is None:
        e = np.zeros(3)
        psi = float(eta_hat[2])
    else:
        y = _a(y)
        e = np.array([y[0] - eta_hat[0], y[1] - eta_hat[1], _wrap(y[2] - eta_hat[2])])
        psi = float(y[2])
    eta_dot = answers.to_ned(nu_hat, psi) + L1 @ e
    force = -D @ nu_hat + answers.to_body(b_hat, psi) + answers.to_body(L2 @ e, psi) + tau
    return eta_dot, np.linalg.solve(M, force), L3 @ e


# --------------------------------------------------------------------------------------------
# Exercise A: the observer's right-hand side (5.1.1)
# --------------------------------------------------------------------------------------------

def _call_rhs(ns, eta_hat, nu_hat, b_hat, y, tau, M, D, L1, L2, L3):
    call = (f"observer_rhs(eta_hat={_fmt(eta_hat)}, nu_hat={_fmt(nu_hat)}, b_hat={_fmt(b_hat)}, "
            f"y={'None' if y is None else _fmt(y)}, tau={_fmt(tau)}, M={_fmt(M)}, D={_fmt(D)}, L1={_fmt(L1)}, "
            f"L2={_fmt(L2)}, L3={_fmt(L3)})")
    args = [_a(eta_hat), _a(nu_hat), _a(b_hat), None if y is None else _a(y), _a(tau)] + [_a(X) for X in (M, D, L1, L2, L3)]
    names = ("eta_hat_dot", "nu_hat_dot", "b_hat_dot")
    parts = answers.parts(ns["observer_rhs"](*args), names, call)
    return tuple(answers.array(p, (3,), f"{call}[{k}] ({names[k]})") for k, p in enumerate(parts)), call


def _variants(eta_hat, nu_hat, b_hat, y, tau, M, D, L1, L2, L3):
    """Plausible slips, each (message, (eta_dot, nu_dot, b_dot)), for the diagnosis."""
    eta_hat, nu_hat, b_hat, tau = _a(eta_hat), _a(nu_hat), _a(b_hat), _a(tau)
    M, D, L1, L2, L3 = (_a(X) for X in (M, D, L1, L2, L3))
    Mi = np.linalg.inv(M)
    if y is None:
        return [(" With y = None there is no measurement: no injection terms (eta_bar = 0) and R at the estimated "
                 "heading eta_hat[2] (dead reckoning, 3.3).", None)]
    y = _a(y)
    raw = y - eta_hat
    e = raw.copy()
    e[2] = _wrap(raw[2])
    R, Rh = answers.rotation(y[2]), answers.rotation(eta_hat[2])
    RT = R.T

    def out(eta_dot, force, b_dot, Minv=Mi):
        return eta_dot, Minv @ force, b_dot

    good_force = -D @ nu_hat + RT @ b_hat + RT @ (L2 @ e) + tau
    v = []
    if abs(raw[2] - e[2]) > 1e-9:
        v.append((f" The heading error is not wrapped: y[2] - eta_hat[2] = {raw[2]:.4f} rad is the same heading error as "
                  f"{e[2]:.4f} rad; wrap it to [-pi, pi) before using it.",
                  out(R @ nu_hat + L1 @ raw, -D @ nu_hat + RT @ b_hat + RT @ (L2 @ raw) + tau, L3 @ raw)))
    v += [
        (" The injection error has the wrong sign: eta_bar = y - eta_hat (measurement minus estimate), so the "
         "estimate is pulled towards the measurement.",
         out(R @ nu_hat - L1 @ e, -D @ nu_hat + RT @ b_hat - RT @ (L2 @ e) + tau, -L3 @ e)),
        (" R(psi) is evaluated at the estimated heading eta_hat[2]; (5.1.1) uses the measured heading psi = y[2] "
         "(5.1: the compass is accurate, R(y3) = R(psi)).",
         out(Rh @ nu_hat + L1 @ e, -D @ nu_hat + Rh.T @ b_hat + Rh.T @ (L2 @ e) + tau, L3 @ e)),
        (" The kinematics take nu_hat from {b} to {n}: eta_hat_dot = R(psi) nu_hat + L1 eta_bar, not R(psi)^T nu_hat.",
         out(RT @ nu_hat + L1 @ e, good_force, L3 @ e)),
        (" b_hat and L2 eta_bar are forces in {n}; the body-frame equation needs them in {b}: R(psi)^T b_hat and "
         "R(psi)^T L2 eta_bar, not R(psi) ...",
         out(R @ nu_hat + L1 @ e, -D @ nu_hat + R @ b_hat + R @ (L2 @ e) + tau, L3 @ e)),
        (" The bias estimate is in {n}: rotate it into the body frame, R(psi)^T b_hat, before adding it to the forces.",
         out(R @ nu_hat + L1 @ e, -D @ nu_hat + b_hat + RT @ (L2 @ e) + tau, L3 @ e)),
        (" b_hat is rotated the wrong way: R(psi)^T b_hat takes the {n} bias into {b}.",
         out(R @ nu_hat + L1 @ e, -D @ nu_hat + R @ b_hat + RT @ (L2 @ e) + tau, L3 @ e)),
        (" L2 acts on eta_bar in {n} and the result is rotated: R(psi)^T (L2 eta_bar), not L2 (R(psi)^T eta_bar).",
         out(R @ nu_hat + L1 @ e, -D @ nu_hat + RT @ b_hat + L2 @ (RT @ e) + tau, L3 @ e)),
        (" The injection L2 eta_bar is a force in {n}: rotate it into {b} with R(psi)^T.",
         out(R @ nu_hat + L1 @ e, -D @ nu_hat + RT @ b_hat + L2 @ e + tau, L3 @ e)),
        (" nu_hat_dot is the acceleration: solve M nu_hat_dot = (...) for it, nu_hat_dot = M^-1 (...); you returned "
         "the force M nu_hat_dot.",
         out(R @ nu_hat + L1 @ e, good_force, L3 @ e, Minv=np.eye(3))),
        (" M is a full matrix (CSEI's sway and yaw are coupled): use M^-1 (or np.linalg.solve), not a division by "
         "its diagonal.",
         out(R @ nu_hat + L1 @ e, good_force, L3 @ e, Minv=np.diag(1.0 / np.diag(M)))),
        (" The damping has the wrong sign: M nu_hat_dot = -D nu_hat + ...",
         out(R @ nu_hat + L1 @ e, D @ nu_hat + RT @ b_hat + RT @ (L2 @ e) + tau, L3 @ e)),
        (" The control force tau is missing from (5.1.1b).",
         out(R @ nu_hat + L1 @ e, good_force - tau, L3 @ e)),
        (" The bias update (5.1.1c) stays in {n}: b_hat_dot = L3 eta_bar, without a rotation.",
         out(R @ nu_hat + L1 @ e, good_force, L3 @ (RT @ e))),
        (" The injection L1 eta_bar is missing from (5.1.1a).",
         out(R @ nu_hat, good_force, L3 @ e)),
    ]
    return v


def _rhs_diagnose(got, *args) -> str:
    for msg, cand in _variants(*args):
        if cand is None:
            return msg
        if all(np.allclose(g, c, atol=1e-8) for g, c in zip(got, cand)):
            return msg
    want = _truth_rhs(*args)
    names = ("eta_hat_dot", "nu_hat_dot", "b_hat_dot")
    wrong = [n for n, g, w in zip(names, got, want) if not np.allclose(g, w, atol=1e-8)]
    return (f" Wrong: {', '.join(wrong)}. (5.1.1): eta_bar = y - eta_hat (heading wrapped), R = R(y[2]); "
            "eta_hat_dot = R nu_hat + L1 eta_bar; nu_hat_dot = M^-1 (-D nu_hat + R^T b_hat + R^T L2 eta_bar + tau); "
            "b_hat_dot = L3 eta_bar.")


def _check_rhs(ns, args, want, what, atol=TOL):
    got, call = _call_rhs(ns, *args)
    ok = all(np.allclose(g, w, atol=atol, rtol=1e-9) for g, w in zip(got, want))
    assert ok, (f"{call} should be (eta_hat_dot, nu_hat_dot, b_hat_dot) = ({_fmt(want[0])}, {_fmt(want[1])}, "
                f"{_fmt(want[2])}), got ({_fmt(got[0])}, {_fmt(got[1])}, {_fmt(got[2])}) ({what})."
                + _rhs_diagnose(got, *args))
    return got


@graded(points=2, timeout=10.0, function="observer_rhs",
        hint="eta_bar = y - eta_hat with eta_bar[2] wrapped to [-pi, pi); R = R(y[2]) (the measured heading); "
             "eta_hat_dot = R @ nu_hat + L1 @ eta_bar; nu_hat_dot = solve(M, -D @ nu_hat + R.T @ b_hat + R.T @ (L2 @ eta_bar) + tau); "
             "b_hat_dot = L3 @ eta_bar")
def test_observer_rhs_by_hand(ns):
    """A fix to the North heading North and heading East, moving East with a bias, the heading error across +-pi."""
    I = np.eye(3)
    Md = np.diag([10.0, 20.0, 5.0])
    Dd = np.diag([1.0, 2.0, 3.0])
    L1 = I
    L2 = np.diag([2.0, 3.0, 4.0])
    L3 = np.diag([0.5, 0.5, 0.5])
    z = (0.0, 0.0, 0.0)
    cases = [
        # (eta_hat, nu_hat, b_hat, y, tau, M, D, L1, L2, L3), (eta_dot, nu_dot, b_dot), what
        ((z, z, z, (1.0, 0.0, 0.0), z, Md, Dd, L1, L2, L3), ((1.0, 0.0, 0.0), (0.2, 0.0, 0.0), (0.5, 0.0, 0.0)),
         "at rest heading North, the fix 1 m North of the estimate: eta_bar = (1, 0, 0); L2 eta_bar = 2 N North is "
         "2 N ahead, over the surge mass 10 kg"),
        (((0.0, 0.0, PI / 2), z, z, (1.0, 0.0, PI / 2), z, Md, Dd, L1, L2, L3),
         ((1.0, 0.0, 0.0), (0.0, -0.1, 0.0), (0.5, 0.0, 0.0)),
         "heading East, the fix 1 m North of the estimate: 2 N North is 2 N to port, -2 N of sway over 20 kg"),
        (((0.0, 0.0, PI / 2), z, z, (0.0, 2.0, PI / 2), z, Md, Dd, L1, L2, L3),
         ((0.0, 2.0, 0.0), (0.6, 0.0, 0.0), (0.0, 1.0, 0.0)),
         "heading East, the fix 2 m East of the estimate: L2 eta_bar = 6 N East is 6 N ahead, over 10 kg"),
        (((5.0, 5.0, PI / 2), (0.2, 0.05, 0.01), (0.3, 0.1, 0.02), (5.0, 5.0, PI / 2), (0.5, 0.0, 0.0), Md, Dd, L1, L2, L3),
         ((-0.05, 0.2, 0.01), (0.04, -0.02, -0.002), (0.0, 0.0, 0.0)),
         "heading East, no injection, moving 0.2 m/s ahead and 0.05 m/s to starboard (= South): R^T b_hat = "
         "(0.1, -0.3, 0.02) (the 0.1 N East is ahead, the 0.3 N North to port); -D nu_hat + R^T b_hat + tau = "
         "(0.4, -0.4, -0.01)"),
        (((0.0, 0.0, 3.1), z, z, (0.0, 0.0, -3.1), z, Md, Dd, L1, L2, L3),
         ((0.0, 0.0, 2 * PI - 6.2), (0.0, 0.0, 4.0 * (2 * PI - 6.2) / 5.0), (0.0, 0.0, 0.5 * (2 * PI - 6.2))),
         "estimate 3.1 rad, compass -3.1 rad: the heading error is -6.2 + 2 pi = +0.083 rad (turn on through pi), "
         "not -6.2 rad"),
        (((0.0, 0.0, 0.0), (0.2, 0.0, 0.0), z, (0.0, 0.0, 0.5), z, I, np.zeros((3, 3)), L1, L2, L3),
         ((0.2 * math.cos(0.5), 0.2 * math.sin(0.5), 0.5), (0.0, 0.0, 2.0), (0.0, 0.0, 0.25)),
         "the compass says 0.5 rad, the estimate 0: R is taken at the measured heading, so 0.2 m/s ahead is "
         "0.2 (cos 0.5, sin 0.5) in {n}"),
    ]
    for args, want, what in cases:
        _check_rhs(ns, args, want, what)


@graded(points=1, timeout=10.0, function="observer_rhs",
        hint="at eta_hat = y the injection terms vanish and what is left is the design model (3.2.1); a compass "
             "heading 2 pi further round is the same heading; with y = None: eta_bar = 0 and R = R(eta_hat[2])")
def test_observer_rhs_injection_and_dead_reckoning(ns):
    """At eta_hat = y the observer is the design model; y[2] + 2 pi changes nothing; y = None dead-reckons."""
    rng = np.random.default_rng(808)
    for k in range(40):
        eta_hat = np.array([*rng.uniform(-10, 10, 2), rng.uniform(-PI, PI)])
        nu_hat = rng.uniform(-0.3, 0.3, 3)
        b_hat = rng.uniform(-0.5, 0.5, 3)
        tau = rng.uniform(-1, 1, 3)
        A = rng.uniform(-1, 1, (3, 3))
        L1, L2, L3 = (A @ A.T + np.diag(rng.uniform(0.1, 2, 3)) for _ in range(3))
        psi = float(eta_hat[2])
        model = (answers.to_ned(nu_hat, psi),
                 np.linalg.solve(M_CSEI, -D_CSEI @ nu_hat + answers.to_body(b_hat, psi) + tau), np.zeros(3))
        args = (eta_hat, nu_hat, b_hat, eta_hat.copy(), tau, M_CSEI, D_CSEI, L1, L2, L3)
        _check_rhs(ns, args, model, "y = eta_hat: no injection, the design model (3.2.1) with b = b_hat", atol=1e-8)
        args = (eta_hat, nu_hat, b_hat, None, tau, M_CSEI, D_CSEI, L1, L2, L3)
        _check_rhs(ns, args, model, "y = None: dead reckoning, the design model at the estimated heading", atol=1e-8)
        y = np.array([*(eta_hat[:2] + rng.uniform(-1, 1, 2)), _wrap(psi + rng.uniform(-0.4, 0.4))])
        base, _ = _call_rhs(ns, eta_hat, nu_hat, b_hat, y, tau, M_CSEI, D_CSEI, L1, L2, L3)
        turns = float(rng.choice([-2.0, -1.0, 1.0, 2.0]))
        y2 = y.copy()
        y2[2] += turns * 2 * PI
        args = (eta_hat, nu_hat, b_hat, y2, tau, M_CSEI, D_CSEI, L1, L2, L3)
        _check_rhs(ns, args, base, f"the compass heading {y[2]:.4f} rad + {turns:g} x 2 pi is the same heading, so the "
                   "same answer as for y[2] itself", atol=1e-8)


def _cse1_rhs(eta_hat, nu_hat, b_hat, y, tau, M, D, L1, L2, L3):
    from cse1.navigation.observer import ObserverGains, PassiveObserver
    from cse1.physics.design_model import DesignModel

    obs = PassiveObserver(model=DesignModel(M, D), gains=ObserverGains(L1, L2, L3), eta0=eta_hat, check=False)
    obs.nu_hat, obs.b_hat = _a(nu_hat), _a(b_hat)
    return obs.derivatives(None if y is None else _a(y), _a(tau))


@graded(points=1, timeout=20.0, function="observer_rhs",
        hint="every matrix can be full: use matrix products (@) and M^-1 (np.linalg.solve(M, ...)); L2 multiplies "
             "eta_bar first, then R(psi)^T takes the force into {b}")
def test_observer_rhs_with_full_matrices(ns):
    """Random states, measurements and full M, D, L1, L2, L3: the same as cse1's PassiveObserver.derivatives."""
    rng = np.random.default_rng(8081)
    for k in range(100):
        eta_hat = np.array([*rng.uniform(-20, 20, 2), rng.uniform(-PI, PI)])
        y = np.array([*(eta_hat[:2] + rng.uniform(-2, 2, 2)), _wrap(eta_hat[2] + rng.uniform(-3.0, 3.0))])
        nu_hat, b_hat, tau = rng.uniform(-0.4, 0.4, 3), rng.uniform(-0.5, 0.5, 3), rng.uniform(-2, 2, 3)
        A = rng.uniform(-1, 1, (3, 3))
        M = A @ A.T + np.diag(rng.uniform(1.0, 20.0, 3)) if k % 3 else M_CSEI
        D = rng.uniform(-1, 3, (3, 3)) if k % 3 else D_CSEI
        Ls = []
        for _ in range(3):
            A = rng.uniform(-1, 1, (3, 3))
            Ls.append(A @ A.T + np.diag(rng.uniform(0.1, 3.0, 3)))
        args = (eta_hat, nu_hat, b_hat, y, tau, M, D, *Ls)
        want = _cse1_rhs(*args)
        _check_rhs(ns, args, want, "cse1.navigation.observer.PassiveObserver.derivatives gives this", atol=1e-8)


@graded(points=1, timeout=20.0, function="observer_rhs",
        hint="the body-frame quantities (nu_hat_dot) do not care which way North is; the {n} quantities "
             "(eta_hat_dot, b_hat_dot) turn with the scene: use R(psi) from {b} to {n} and R(psi)^T from {n} to {b}")
def test_observer_rhs_turns_with_the_scene(ns):
    """Random problems turned by an angle about a point: eta_hat_dot and b_hat_dot turn with them, nu_hat_dot does not."""
    rng = np.random.default_rng(8082)
    for _ in range(100):
        eta_hat = np.array([*rng.uniform(-20, 20, 2), rng.uniform(-PI, PI)])
        y = np.array([*(eta_hat[:2] + rng.uniform(-2, 2, 2)), _wrap(eta_hat[2] + rng.uniform(-2.5, 2.5))])
        nu_hat, b_hat, tau = rng.uniform(-0.4, 0.4, 3), rng.uniform(-0.5, 0.5, 3), rng.uniform(-2, 2, 3)
        # gains that treat North and East alike (diag(l, l, l_psi)), so that turning the scene is a symmetry
        L1, L2, L3 = (np.diag([g, g, h]) for g, h in rng.uniform(0.1, 5.0, (3, 2)))
        args = (eta_hat, nu_hat, b_hat, y, tau, M_CSEI, D_CSEI, L1, L2, L3)
        got, call = _call_rhs(ns, *args)
        theta = float(rng.uniform(-PI, PI))
        Rt = answers.rotation(theta)
        pivot = np.array([*rng.uniform(-10, 10, 2), 0.0])
        turned = [pivot + Rt @ (p - pivot) + np.array([0.0, 0.0, theta]) for p in (eta_hat, y)]
        eta_hat2, y2 = turned
        eta_hat2[2], y2[2] = _wrap(eta_hat2[2]), _wrap(y2[2])
        args2 = (eta_hat2, nu_hat, Rt @ b_hat, y2, tau, M_CSEI, D_CSEI, L1, L2, L3)
        want = (Rt @ got[0], got[1], Rt @ got[2])
        got2, call2 = _call_rhs(ns, *args2)
        ok = all(np.allclose(g, w, atol=1e-8) for g, w in zip(got2, want))
        assert ok, (f"the same problem turned by {theta:.3f} rad (positions, headings and the {{n}} bias estimate turned, "
                    f"nu_hat and tau in {{b}} unchanged): {call2} = ({_fmt(got2[0])}, {_fmt(got2[1])}, {_fmt(got2[2])}), "
                    f"but turning the answer of {call} = ({_fmt(got[0])}, {_fmt(got[1])}, {_fmt(got[2])}) gives "
                    f"({_fmt(want[0])}, {_fmt(want[1])}, {_fmt(want[2])})." + _rhs_diagnose(got2, *args2))


@graded(points=2, timeout=30.0, function="observer_rhs",
        hint="if the estimate does not converge in some heading only, look at the rotations: R(psi) nu_hat in (5.1.1a), "
             "R(psi)^T b_hat and R(psi)^T L2 eta_bar in (5.1.1b), psi = y[2]; a heading error is wrapped")
def test_observer_converges_on_the_design_model(ns):
    """Your observer on (3.2.1) with the thesis' bias, sailing North, East, South and West: every error -> 0, b_hat -> b."""
    rhs = ns["observer_rhs"]
    M, D = M_CSEI, D_OBS
    Minv = np.linalg.inv(M)
    L1, L2, L3 = np.diag([1.0, 1.0, 5.0]), np.diag([4.0, 6.0, 8.0]), np.diag([1.2, 1.8, 12.0])
    dt, T = 0.05, 60.0
    for name, psi0 in (("North", 0.0), ("East", PI / 2), ("South", PI), ("West", -PI / 2)):
        eta, nu = np.array([2.0, -1.0, psi0]), np.array([0.1, 0.0, 0.0])
        # the estimate starts 0.7 m off and 0.1 rad to port of the true heading (for South across +-pi)
        eta_hat = np.array([eta[0] + 0.5, eta[1] - 0.5, _wrap(psi0 - 0.1)])
        nu_hat, b_hat = np.zeros(3), np.zeros(3)
        for k in range(int(round(T / dt))):
            # the thrusters hold the course: 0.15 N ahead, and what cancels the bias (the observer must find b)
            tau = np.array([0.15, 0.0, 0.0]) - answers.to_body(B_THESIS, eta[2])
            y = np.array([eta[0], eta[1], _wrap(eta[2])])
            parts = rhs(eta_hat.copy(), nu_hat.copy(), b_hat.copy(), y, tau.copy(), M.copy(), D.copy(),
                        L1.copy(), L2.copy(), L3.copy())
            what = f"observer_rhs(...) in the closed loop ({name}, t = {k * dt:.2f} s)"
            ed, nd, bd = (answers.array(p, (3,), what) for p in parts)
            nu_dot = Minv @ (-D @ nu + answers.to_body(B_THESIS, eta[2]) + tau)
            eta = eta + dt * answers.to_ned(nu, eta[2])
            nu = nu + dt * nu_dot
            eta_hat, nu_hat, b_hat = eta_hat + dt * ed, nu_hat + dt * nd, b_hat + dt * bd
            err = max(abs(eta[0] - eta_hat[0]), abs(eta[1] - eta_hat[1]))
            assert math.isfinite(err) and err < 50.0, (
                f"sailing {name} (heading {psi0:.4f} rad), the observer diverged: at t = {k * dt:.2f} s the position "
                f"estimate is {err:.3g} m off (it started 0.7 m off), b_hat = {_fmt(b_hat)}")
        e_eta = np.array([eta[0] - eta_hat[0], eta[1] - eta_hat[1], _wrap(eta[2] - eta_hat[2])])
        e_nu, e_b = nu - nu_hat, B_THESIS - b_hat
        assert np.abs(e_eta).max() < 1e-3 and np.abs(e_nu).max() < 1e-3, (
            f"sailing {name} on the design model (no noise, known tau), after {T:g} s the estimate is still "
            f"eta - eta_hat = {_fmt(e_eta)}, nu - nu_hat = {_fmt(e_nu)}; with L1 = diag(1, 1, 5), L2 = diag(4, 6, 8), "
            "L3 = diag(1.2, 1.8, 12) the errors of (5.1.2) decay with time constants under 10 s")
        assert np.abs(e_b).max() < 3e-3, (
            f"sailing {name}, after {T:g} s b_hat = {_fmt(b_hat)}, but the bias is b = {_fmt(B_THESIS)} in {{n}} (N, N, N m)"
            + (" -- a mirror image of it: a rotation the wrong way round" if np.allclose(b_hat[:2], -B_THESIS[:2], atol=0.05)
               else ""))


# --------------------------------------------------------------------------------------------
# Exercise B: the stability conditions under (5.1.2)
# --------------------------------------------------------------------------------------------

def _sym_eigs(A) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    return np.linalg.eigvalsh(0.5 * (A + A.T))


def _truth_conditions(L1, L2, L3, D) -> dict:
    L1, L2, L3, D = (_a(X) for X in (L1, L2, L3, D))
    spd = all(np.abs(L - L.T).max() <= TOL and _sym_eigs(L).min() > TOL for L in (L1, L2, L3))
    out = {"damping": bool(np.linalg.eigvalsh(D + D.T).min() >= -TOL),
           "spd": bool(spd),
           "commute": bool(np.abs(L1 @ L3 - L3 @ L1).max() <= TOL),
           "sum": bool(_sym_eigs(L1 @ L2 + L2 @ L1 - 2 * L3).min() > TOL)}
    try:
        out["ratio"] = bool(_sym_eigs(np.linalg.inv(L3) @ L1 - np.linalg.inv(L2)).min() > TOL)
    except np.linalg.LinAlgError:
        out["ratio"] = None  # not defined: not graded
    return out


def _call_conditions(ns, L1, L2, L3, D):
    call = f"gain_conditions_hold(L1={_fmt(L1)}, L2={_fmt(L2)}, L3={_fmt(L3)}, D={_fmt(D)})"
    got = ns["gain_conditions_hold"](_a(L1), _a(L2), _a(L3), _a(D))
    assert isinstance(got, dict), f"{call} should return a dict with the keys {list(KEYS)}, got {type(got).__name__}: {got!r}"
    missing = [k for k in KEYS if k not in got]
    assert not missing, f"{call} returned a dict without the key(s) {missing}; the keys are {list(KEYS)}"
    for k in KEYS:
        assert isinstance(got[k], (bool, np.bool_)), f"{call}[{k!r}] should be True or False, got {got[k]!r}"
    return {k: bool(got[k]) for k in KEYS}, call


_MEANING = {"damping": "D + D^T >= 0 (all eigenvalues of D + D^T >= 0; equality allowed)",
            "spd": "L1, L2 and L3 each symmetric (L = L^T) with all eigenvalues > 0",
            "commute": "L1 L3 = L3 L1",
            "sum": "L1 L2 + L2 L1 - 2 L3 > 0 (all eigenvalues > 0, strictly)",
            "ratio": "L3^-1 L1 - L2^-1 > 0 (all eigenvalues of its symmetric part > 0, strictly)"}


def _conditions_diagnose(key, got_value, L1, L2, L3, D) -> str:
    L1, L2, L3, D = (_a(X) for X in (L1, L2, L3, D))
    if key == "damping":
        ev = np.linalg.eigvalsh(D + D.T)
        extra = ""
        if got_value is False and abs(ev.min()) <= 1e-9:
            extra = " The smallest eigenvalue is 0: >= 0 holds (semi-definite is enough for damping)."
        elif got_value is True and np.all(np.linalg.eigvals(D).real > 0):
            extra = (" The eigenvalues of D itself are all positive, but the condition is on the symmetric D + D^T "
                     "(z^T D z < 0 for some z when D + D^T has a negative eigenvalue).")
        return f" The eigenvalues of D + D^T are {_fmt(ev)}.{extra}"
    if key == "spd":
        asym = max(np.abs(L - L.T).max() for L in (L1, L2, L3))
        ev = [_fmt(_sym_eigs(L)) for L in (L1, L2, L3)]
        extra = (" One of them is not symmetric (L != L^T): its symmetric part's eigenvalues alone do not make it "
                 "symmetric." if asym > TOL else "")
        return f" The eigenvalues of (L + L^T)/2 for L1, L2, L3: {', '.join(ev)}.{extra}"
    if key == "commute":
        return f" L1 L3 - L3 L1 = {_fmt(L1 @ L3 - L3 @ L1)}."
    if key == "sum":
        ev = _sym_eigs(L1 @ L2 + L2 @ L1 - 2 * L3)
        extra = " The smallest is 0: > 0 is strict, so the condition fails." if abs(ev.min()) <= 1e-9 else ""
        return f" The eigenvalues of L1 L2 + L2 L1 - 2 L3 are {_fmt(ev)}.{extra}"
    ev = _sym_eigs(np.linalg.inv(L3) @ L1 - np.linalg.inv(L2))
    extra = " The smallest is 0: > 0 is strict, so the condition fails." if abs(ev.min()) <= 1e-9 else ""
    return f" The eigenvalues of (the symmetric part of) L3^-1 L1 - L2^-1 are {_fmt(ev)}.{extra}"


def _check_conditions(ns, L1, L2, L3, D, what, want=None):
    truth = _truth_conditions(L1, L2, L3, D)
    if want is not None:
        assert all(truth[k] == v for k, v in want.items()), f"internal: the hand values of '{what}' disagree with numpy"
    got, call = _call_conditions(ns, L1, L2, L3, D)
    for k in KEYS:
        if truth[k] is None:
            continue
        assert got[k] == truth[k], (f"{call}[{k!r}] should be {truth[k]} ({what}); {k!r} is {_MEANING[k]}."
                                    + _conditions_diagnose(k, got[k], L1, L2, L3, D))


@graded(points=2, timeout=10.0, function="gain_conditions_hold",
        hint="symmetric: max|L - L^T| <= 1e-9; positive definite: all eigenvalues (np.linalg.eigvalsh of the symmetric part) "
             "> 1e-9; D + D^T >= 0: all eigenvalues >= -1e-9; commute: max|L1 L3 - L3 L1| <= 1e-9; 'sum' and 'ratio' "
             "are strict (> 0)")
def test_gain_conditions_by_hand(ns):
    """The thesis' gains and CSEI's damping, cse1's gains, equality cases (>= vs >), asymmetric and non-commuting gains."""
    I = np.eye(3)
    d = np.diag
    thesis = (I, d([0.1, 0.1, 0.02]), d([0.1, 0.1, 0.05]))
    defaults = (d([1.0, 1.0, 5.0]), d([4.0, 6.0, 8.0]), d([1.2, 1.8, 12.0]))
    D_diag = d([0.6555, 1.33, 1.9])
    skew = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 2.0], [0.0, -2.0, 0.0]])
    rot = np.array([[1.0, 0.3, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1.0]])
    L2_full = np.array([[1.0, 0.45, 0.0], [0.45, 1.0, 0.0], [0.0, 0.0, 1.0]])
    cases = [
        (*thesis, D_CSEI, {"damping": False, "spd": True, "commute": True, "sum": False, "ratio": False},
         "the thesis' gains (6.5.1) with CSEI's damping (Table A.2): l1 l2 = 0.1 = l3 in surge and sway (not >), "
         "0.02 < 0.05 in yaw, and D + D^T has a negative eigenvalue (the sway-yaw coupling 7.25)"),
        (*defaults, D_diag, {"damping": True, "spd": True, "commute": True, "sum": True, "ratio": True},
         "cse1's gains: l1 l2 - l3 = 0.7 l1 l2 > 0 on every axis; a diagonal positive damping"),
        (*defaults, skew, {"damping": True},
         "a skew-symmetric D: D + D^T = 0, which is >= 0 (it does no work)"),
        (*defaults, np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 3.0], [0.0, 0.0, 1.0]]), {"damping": False},
         "D upper triangular with a coupling 3: all its own eigenvalues are 1, but D + D^T has 2 - 3 < 0"),
        (I, I, 0.999 * I, D_diag, {"sum": True, "ratio": True},
         "L1 = L2 = I, L3 = 0.999 I: l1 l2 > l3 on every axis"),
        (I, I, I, D_diag, {"spd": True, "sum": False, "ratio": False},
         "L1 = L2 = L3 = I: l1 l2 = l3, the matrices are 0, not positive definite"),
        (I, I, 1.001 * I, D_diag, {"sum": False, "ratio": False}, "L3 = 1.001 I: l1 l2 < l3"),
        (d([1.0, 2.0, 1.0]), I, d([0.5, 0.5, 0.5]), D_diag, {"spd": True, "commute": True},
         "diagonal gains always commute"),
        (rot, I, d([0.1, 0.2, 0.3]), D_diag, {"spd": True, "commute": False},
         "a symmetric L1 with a coupling and a diagonal L3 with different entries do not commute"),
        (rot, I, 0.3 * I, D_diag, {"commute": True}, "a multiple of I commutes with anything"),
        (np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), I, 0.5 * I, D_diag, {"spd": False},
         "L1 not symmetric (its symmetric part is positive definite, but L1 != L1^T)"),
        (I, I, -0.5 * I, D_diag, {"spd": False}, "L3 negative definite"),
        (d([1.0, 1.0, 2.0]), d([1.0, 1.0, -1.0]), 0.5 * I, D_diag, {"spd": False}, "L2 with a negative entry"),
        (I, np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), 0.5 * I, D_diag, {"spd": False},
         "L2 symmetric with only positive entries, but an eigenvalue 1 - 2 = -1: positive entries are not positive "
         "definiteness"),
        (d([1.0, 4.0, 1.0]), L2_full, d([0.5, 2.0, 0.5]), D_diag, {"spd": True, "commute": True, "sum": False, "ratio": True},
         "here the two parts of condition 4 differ: the eigenvalues of L2 (0.55, 1, 1.45) are > 0.5, so "
         "L3^-1 L1 - L2^-1 = 2 I - L2^-1 > 0, but L1 L2 + L2 L1 - 2 L3 has the sway-surge block [[1, 2.25], [2.25, 4]], "
         "determinant < 0"),
    ]
    for L1, L2, L3, D, want, what in cases:
        _check_conditions(ns, L1, L2, L3, D, what, want)


@graded(points=1, timeout=20.0, function="gain_conditions_hold",
        hint="compute each condition from its matrix, not from the diagonals: full symmetric gains, gains that share "
             "eigenvectors (so they commute) and gains that do not")
def test_gain_conditions_random(ns):
    """Random diagonal, commuting full and non-commuting gains and dampings: every condition as numpy's eigenvalues say."""
    rng = np.random.default_rng(8083)
    n = 0
    while n < 150:
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        kind = n % 4
        if kind == 0:      # diagonal
            L1, L2, L3 = (np.diag(rng.uniform(0.05, 5.0, 3)) for _ in range(3))
        elif kind == 1:    # L1, L3 sharing eigenvectors: they commute; L2 full
            L1 = Q @ np.diag(rng.uniform(0.05, 5.0, 3)) @ Q.T
            L3 = Q @ np.diag(rng.uniform(0.05, 5.0, 3)) @ Q.T
            A = rng.uniform(-1, 1, (3, 3))
            L2 = A @ A.T + np.diag(rng.uniform(0.05, 3.0, 3))
        elif kind == 2:    # all full, generally not commuting
            As = [rng.uniform(-1, 1, (3, 3)) for _ in range(3)]
            L1, L2, L3 = (A @ A.T + np.diag(rng.uniform(0.05, 2.0, 3)) for A in As)
        else:              # a sign or an asymmetry somewhere
            L1, L2, L3 = (np.diag(rng.uniform(0.05, 5.0, 3)) for _ in range(3))
            which = int(rng.integers(3))
            L = [L1, L2, L3][which].copy()
            if rng.random() < 0.5:
                L[int(rng.integers(3)), int(rng.integers(3))] *= -1.0
            else:
                L[0, 1] += 0.3
            L1, L2, L3 = [L if j == which else X for j, X in enumerate((L1, L2, L3))]
        D = rng.uniform(-1.0, 3.0, (3, 3)) if rng.random() < 0.5 else np.diag(rng.uniform(0.1, 3.0, 3))
        # stay away from the boundaries, where a tolerance would decide
        mats = [D + D.T, L1 @ L2 + L2 @ L1 - 2 * L3, *(0.5 * (L + L.T) for L in (L1, L2, L3))]
        try:
            mats.append(np.linalg.inv(L3) @ L1 - np.linalg.inv(L2))
        except np.linalg.LinAlgError:
            continue
        if min(float(np.abs(_sym_eigs(A)).min()) for A in mats) < 1e-4:
            continue
        n += 1
        _check_conditions(ns, L1, L2, L3, D, "computed with numpy's eigenvalues")


# --------------------------------------------------------------------------------------------
# Exercise C: gains that do better than cse1's on the design model
# --------------------------------------------------------------------------------------------

def _design_run(L1, L2, L3, seed: int, T: float = 40.0, dt: float = 0.01) -> np.ndarray:
    """The design model with the thesis' bias and the 6.5.1 noise at 100 Hz, observed by (5.1.1) written out here.

    Rows: t, eta - eta_hat (heading wrapped), b - b_hat.
    """
    rng = np.random.default_rng(seed)
    M, D = M_CSEI, D_OBS
    Minv = np.linalg.inv(M)
    eta, nu = np.array([0.0, 0.0, 0.3]), np.zeros(3)
    eta_hat = eta + np.array([1.0, -1.0, 0.2])
    nu_hat, b_hat = np.zeros(3), np.zeros(3)
    n = int(round(T / dt))
    noise = rng.standard_normal((n, 3)) * SIGMA
    out = np.empty((n, 7))
    for k in range(n):
        t = k * dt
        tau = np.array([0.3 + 0.1 * math.sin(0.1 * t), 0.05 * math.cos(0.07 * t), 0.02 * math.sin(0.05 * t)])
        y = eta + noise[k]
        e = y - eta_hat
        e[2] = _wrap(e[2])
        R = answers.rotation(y[2])
        eta_hat_dot = R @ nu_hat + L1 @ e
        nu_hat_dot = Minv @ (-D @ nu_hat + R.T @ b_hat + R.T @ (L2 @ e) + tau)
        b_hat_dot = L3 @ e
        Rt = answers.rotation(eta[2])
        nu_dot = Minv @ (-D @ nu + Rt.T @ B_THESIS + tau)
        eta, nu = eta + dt * (Rt @ nu), nu + dt * nu_dot
        eta_hat, nu_hat, b_hat = eta_hat + dt * eta_hat_dot, nu_hat + dt * nu_hat_dot, b_hat + dt * b_hat_dot
        out[k, 0] = t + dt
        out[k, 1:4] = eta - eta_hat
        out[k, 3] = _wrap(out[k, 3])
        out[k, 4:7] = B_THESIS - b_hat
        if not np.all(np.isfinite(out[k])) or np.abs(out[k, 1:]).max() > 1e3:
            raise AssertionError(f"with these gains the observer diverged on the design model (at t = {t:.2f} s, "
                                 f"b - b_hat = {_fmt(out[k, 4:7])}); are they too large for a 0.01 s step?")
    return out


@graded(points=2, timeout=30.0, function="choose_gains",
        hint="keep l1 l2 - l3 well above 0 on every axis (e.g. L3 = 0.2 to 0.3 L1 L2); a larger L3 makes b_hat faster but "
             "noisier, a larger L1 passes more of the GNSS noise into eta_hat; try them with design_run() in the notebook")
def test_chosen_gains_beat_the_requirements(ns):
    """Your gains: conditions 2-4, and on the design model with noise b_hat within 0.1 N / 0.02 N m of b from 20 s on."""
    parts = answers.parts(ns["choose_gains"](), ("L1", "L2", "L3"), "choose_gains()")
    L1, L2, L3 = (answers.array(p, (3, 3), f"choose_gains()[{k}] (L{k + 1})") for k, p in enumerate(parts))
    c = _truth_conditions(L1, L2, L3, D_OBS)
    bad = [_MEANING[k] for k in ("spd", "commute", "sum", "ratio") if not c[k]]
    assert not bad, (f"choose_gains() = (L1={_fmt(L1)}, L2={_fmt(L2)}, L3={_fmt(L3)}) violates the condition(s): "
                     + "; ".join(bad))
    for seed in (81, 82):
        out = _design_run(L1, L2, L3, seed)
        late = out[:, 0] > 20.0
        b_err = np.abs(out[late, 4:7]).max(axis=0)
        pos = float(np.sqrt(np.mean(out[late, 1] ** 2 + out[late, 2] ** 2)))
        hdg = math.degrees(float(np.sqrt(np.mean(out[late, 3] ** 2))))
        where = (f"on the design model with the thesis' bias and the 6.5.1 noise (seed {seed}), from t = 20 to 40 s, "
                 f"with L1={_fmt(L1)}, L2={_fmt(L2)}, L3={_fmt(L3)}")
        assert b_err[0] < 0.1 and b_err[1] < 0.1 and b_err[2] < 0.02, (
            f"{where}: |b - b_hat| reaches {_fmt(b_err)} (N, N, N m); the requirement is < 0.1 N in surge and sway and "
            "< 0.02 N m in yaw (slow convergence or a noisy bias estimate)")
        assert pos < 0.05, f"{where}: the position estimate is {pos:.3f} m rms off; the requirement is < 0.05 m"
        assert hdg < 0.2, f"{where}: the heading estimate is {hdg:.3f} deg rms off; the requirement is < 0.2 deg"
