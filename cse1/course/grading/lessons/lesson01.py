"""Graded tests of lesson 01 — CSEI dynamics.

The student's functions (``course/solutions/01_dynamics.ipynb``): ``damping_matrix(nu, p)``,
D(nu) of (A.3) with (A.4a)-(A.4e), (A.4a) with |u|; ``coriolis_added_mass(nu, p)``, C_A(nu) of
(A.2); ``fit_surge_damping(t, u, m11) -> (d_lin, d_quad)``, a least-squares fit of a
coast-down (``p`` a :class:`cse1.physics.vessel.VesselParams`). Independent truth only: entries
worked out by hand from Tables A.1 and A.2, the model's symmetries, ``cse1.physics.vessel`` on
random states and other parameter sets, coast-downs integrated here by scipy. What each test
checks and how wrong versions fail: ``docs/course.md``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from cse1.course.grading import answers, graded
from cse1.physics import vessel
from cse1.physics.vessel import VesselParams

#: the example velocity of the hand-computed cases [m/s, m/s, rad/s]
NU_HAND = (0.3, -0.2, 0.1)


def _D(ns, nu, p: VesselParams) -> np.ndarray:
    nu = np.array(nu, dtype=float)
    return answers.array(ns["damping_matrix"](nu.copy(), p), (3, 3), f"damping_matrix({np.round(nu, 4).tolist()}, p)")


def _CA(ns, nu, p: VesselParams) -> np.ndarray:
    nu = np.array(nu, dtype=float)
    return answers.array(ns["coriolis_added_mass"](nu.copy(), p), (3, 3),
                        f"coriolis_added_mass({np.round(nu, 4).tolist()}, p)")


def _show(a: np.ndarray) -> str:
    return np.array2string(np.asarray(a), precision=5, suppress_small=True)


def _other_params() -> VesselParams:
    """A parameter set unlike the thesis': every coefficient changed, the thesis' zeros too.

    Built on the lab-code set (m = 14.79 kg, N_|v|v = -0.2088); X_v, X_|v|v and X_vvv are
    changed as well, although (A.3) does not use them.
    """
    return VesselParams.lab_code(
        I_z=1.9, x_g=0.05,
        X_udot=-3.1, Y_vdot=-8.3, Y_rdot=-0.45, N_vdot=-0.45, N_rdot=-1.4,
        X_u=-0.9, X_uu=-0.6, X_uuu=-2.1, X_v=0.7, X_vv=-1.9, X_vvv=0.4,
        Y_v=-1.7, Y_vv=-3.3, Y_rv=-0.6, Y_vvv=-40.0, Y_r=-5.5, Y_vr=-1.1, Y_rr=-2.9, Y_rrr=-0.8,
        N_v=-0.35, N_vv=-1.3, N_rv=0.21, N_vvv=-0.9, N_r=-2.4, N_vr=0.15, N_rr=-0.95, N_rrr=-0.3,
    )


def _random_nus(seed: int, n: int = 25) -> np.ndarray:
    rng = np.random.default_rng(seed)
    nus = rng.uniform([-1.0, -0.5, -1.0], [1.0, 0.5, 1.0], size=(n, 3))
    # signs mixed on purpose, plus states with zeros
    return np.vstack([nus, [[0.0, 0.0, 0.0], [0.4, 0.0, 0.0], [0.0, -0.3, 0.0], [0.0, 0.0, 0.6]]])


# --------------------------------------------------------------------------------------------
# Exercise 1: D(nu)
# --------------------------------------------------------------------------------------------


@graded(points=2, timeout=10.0, function="damping_matrix",
        hint="each entry of (A.4a)-(A.4e) is minus a sum: -X_u - X_|u|u |u| - X_uuu u^2, and so on; "
             "only d11, d22, d23, d32, d33 are non-zero (A.3)")
def test_damping_entries_by_hand(ns):
    """D(nu) at nu = (0.3, -0.2, 0.1) with Table A.2, every entry worked out by hand."""
    u, v, r = NU_HAND
    # Table A.2 (the thesis), written out number by number:
    d11 = 0.6555 - 0.3545 * abs(u) + 3.787 * u**2                                  # = 0.88998
    d22 = 1.33 + 2.776 * abs(v) + 0.805 * abs(r) + 64.91 * v**2                     # = 4.56210
    d23 = 7.25 + 0.845 * abs(v) + 3.45 * abs(r) + 0.0 * r**2                        # = 7.76400
    d32 = 0.0 + 2.088 * abs(v) - 0.130 * abs(r) - 0.0 * v**2                        # = 0.40460
    d33 = 1.9 - 0.080 * abs(v) + 0.75 * abs(r) - 0.0 * r**2                         # = 1.95900
    want = np.array([[d11, 0.0, 0.0], [0.0, d22, d23], [0.0, d32, d33]])
    got = _D(ns, NU_HAND, VesselParams())
    names = [["d11", "d12", "d13"], ["d21", "d22", "d23"], ["d31", "d32", "d33"]]
    wrong = [f"{names[i][j]} = {got[i, j]:.5f} (should be {want[i, j]:.5f})"
             for i in range(3) for j in range(3) if not math.isclose(got[i, j], want[i, j], rel_tol=1e-9, abs_tol=1e-12)]
    assert not wrong, (
        f"D(nu) at nu = {list(NU_HAND)} with the thesis' parameters is wrong in: {', '.join(wrong)}.\n"
        f"got\n{_show(got)}\nexpected (Table A.2 by hand)\n{_show(want)}")


@graded(points=1, timeout=10.0, function="damping_matrix",
        hint="(A.4a) as printed lacks |u|: use d11 = -X_u - X_|u|u |u| - X_uuu u^2; |v| and |r| likewise in (A.4b)-(A.4e)")
def test_damping_corrected_A4a_and_sign_symmetry(ns):
    """(A.4a) with |u|: d11(-u) = d11(u) = the corrected value; D(-nu) = D(nu) for every nu."""
    p = VesselParams()
    for u in (0.3, 0.05, 0.7):
        want = 0.6555 - 0.3545 * u + 3.787 * u**2  # corrected (A.4a), u > 0
        ahead, astern = _D(ns, (u, 0.0, 0.0), p)[0, 0], _D(ns, (-u, 0.0, 0.0), p)[0, 0]
        printed = 0.6555 - 0.3545 + 3.787 * u**2
        extra = (" That is (A.4a) as printed, without |u|: X_|u|u needs the factor |u|."
                 if math.isclose(ahead, printed, rel_tol=1e-9) else "")
        assert math.isclose(ahead, want, rel_tol=1e-9), (
            f"d11 at u = {u} m/s should be -X_u - X_|u|u |u| - X_uuu u^2 = {want:.6f}, got {ahead:.6f}.{extra}")
        assert math.isclose(astern, want, rel_tol=1e-9), (
            f"d11 at u = {-u} m/s (astern) should equal d11 at u = {u} m/s, {want:.6f}, got {astern:.6f}: "
            "damping depends on |u|, not on the sign of u (X_|u|u multiplies |u|, not u)")
    for nu in _random_nus(11, 10):
        a, b = _D(ns, nu, p), _D(ns, -nu, p)
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12), (
            f"D(nu) should depend on |u|, |v|, |r| and squares only, so D(-nu) = D(nu); at nu = "
            f"{np.round(nu, 4).tolist()}\nD(nu) =\n{_show(a)}\nD(-nu) =\n{_show(b)}")


@graded(points=2, timeout=10.0, function="damping_matrix",
        hint="use the fields of p (p.X_u, p.X_uu, p.Y_rv, ...), never the numbers of Table A.2; "
             "X_v, X_|v|v, X_vvv are not part of (A.3)")
def test_damping_matches_cse1_on_random_states_and_other_params(ns):
    """Equal to cse1.physics.vessel.damping_matrix on random nu, for the thesis and for a different parameter set."""
    for label, p in (("the thesis parameters", VesselParams()), ("another parameter set (all coefficients changed)", _other_params())):
        for nu in _random_nus(2020):
            got, want = _D(ns, nu, p), vessel.damping_matrix(nu, p)
            assert np.allclose(got, want, rtol=1e-10, atol=1e-12), (
                f"with {label}, at nu = {np.round(nu, 4).tolist()}:\ngot\n{_show(got)}\nexpected\n{_show(want)}"
                + ("\n(are numbers typed in instead of read from p?)" if label.startswith("another") else ""))


# --------------------------------------------------------------------------------------------
# Exercise 2: C_A(nu)
# --------------------------------------------------------------------------------------------


@graded(points=1, timeout=10.0, function="coriolis_added_mass",
        hint="C_A(nu) has entries only in row and column 3: the X_udot, Y_vdot, Y_rdot terms of (A.2) (no m, no x_g), "
             "and row 3 = -(column 3)")
def test_coriolis_added_mass_by_hand(ns):
    """C_A(nu) at nu = (0.3, -0.2, 0.1), worked out by hand from Table A.1 (and with Y_rdot = N_vdot = -0.5)."""
    u, v, r = NU_HAND
    cases = (
        # (label, params, c13 = Y_rdot r + Y_vdot v, c23 = -X_udot u)
        ("the thesis (Table A.1)", VesselParams(), -0.0 * r + (-10.0) * v, 2.0 * u),          # 2.0, 0.6
        ("Table A.1 with Y_rdot = N_vdot = -0.5", VesselParams(Y_rdot=-0.5, N_vdot=-0.5), -0.5 * r + (-10.0) * v, 2.0 * u),  # 1.95, 0.6
    )
    for label, p, c13, c23 in cases:
        want = np.array([[0.0, 0.0, c13], [0.0, 0.0, c23], [-c13, -c23, 0.0]])
        got = _CA(ns, NU_HAND, p)
        if np.allclose(got, want.T, atol=1e-12):
            extra = "\nThat is the transpose (= minus) of C_A: check the signs of row 3 against column 3 in (A.2)."
        elif np.allclose(got, vessel.coriolis_rigid_body(NU_HAND, p), atol=1e-12):
            extra = "\nThat is C_RB(nu), the rigid-body part: C_A holds the added-mass terms X_udot, Y_vdot, Y_rdot only."
        elif np.allclose(got, vessel.coriolis_matrix(NU_HAND, p), atol=1e-12):
            extra = "\nThat is the whole C(nu) = C_RB + C_A: keep only the added-mass terms."
        else:
            extra = ""
        assert np.allclose(got, want, rtol=1e-10, atol=1e-12), (
            f"C_A(nu) at nu = {list(NU_HAND)} with {label}:\ngot\n{_show(got)}\nexpected\n{_show(want)}{extra}")


@graded(points=1, timeout=10.0, function="coriolis_added_mass",
        hint="C_A(nu) = -C_A(nu)^T, C_A(0) = 0, it does no work (nu^T C_A nu = 0), and it is made of added mass only (not m, x_g, I_z)")
def test_coriolis_added_mass_is_skew_workless_and_added_mass_only(ns):
    """Skew-symmetric, zero at rest, energy-neutral, non-zero in motion; unchanged by m, x_g, I_z; linear in the added mass."""
    p = VesselParams()
    zero = _CA(ns, (0.0, 0.0, 0.0), p)
    assert np.allclose(zero, 0.0, atol=1e-14), f"C_A(0) should be the zero matrix, got\n{_show(zero)}"
    heavy = p.replace(m=20.0, x_g=0.08, I_z=2.5)
    scaled = p.replace(X_udot=2 * p.X_udot, Y_vdot=2 * p.Y_vdot, Y_rdot=-0.4, N_vdot=-0.4, N_rdot=2 * p.N_rdot)
    half = p.replace(Y_rdot=-0.2, N_vdot=-0.2)
    for nu in _random_nus(7)[:-4]:
        C = _CA(ns, nu, p)
        assert np.abs(C).max() > 1e-6, f"C_A(nu) should not vanish when the boat moves: at nu = {np.round(nu, 4).tolist()} it is\n{_show(C)}"
        assert np.allclose(C, -C.T, atol=1e-12), (
            f"C_A(nu) should be skew-symmetric (C_A = -C_A^T); at nu = {np.round(nu, 4).tolist()} it is\n{_show(C)}")
        work = float(nu @ C @ nu)
        assert abs(work) < 1e-12, f"nu^T C_A(nu) nu should be 0 (no work); at nu = {np.round(nu, 4).tolist()} it is {work:.3g}"
        Ch = _CA(ns, nu, heavy)
        assert np.allclose(Ch, C, atol=1e-12), (
            f"C_A(nu) must not depend on the rigid body (m, x_g, I_z): with m = 20, x_g = 0.08, I_z = 2.5 "
            f"it changed at nu = {np.round(nu, 4).tolist()} from\n{_show(C)}\nto\n{_show(Ch)}\n(is it using M_RB or M instead of M_A?)")
        C2, C1 = _CA(ns, nu, scaled), _CA(ns, nu, half)
        assert np.allclose(C2, 2 * C1, rtol=1e-10, atol=1e-12), (
            f"C_A(nu) is linear in the added-mass coefficients: doubling X_udot, Y_vdot, Y_rdot (= N_vdot) "
            f"should double it; at nu = {np.round(nu, 4).tolist()}\n{_show(C1)}\nbecame\n{_show(C2)}")


@graded(points=2, timeout=10.0, function="coriolis_added_mass",
        hint="read X_udot, Y_vdot, Y_rdot from p, never numbers typed in from Table A.1")
def test_coriolis_added_mass_matches_cse1_on_random_states_and_other_params(ns):
    """Equal to cse1.physics.vessel.coriolis_added_mass on random nu, for the thesis and for different added mass."""
    for label, p in (("the thesis parameters", VesselParams()), ("another parameter set (other added mass)", _other_params())):
        for nu in _random_nus(1701):
            got, want = _CA(ns, nu, p), vessel.coriolis_added_mass(nu, p)
            assert np.allclose(got, want, rtol=1e-10, atol=1e-12), (
                f"with {label}, at nu = {np.round(nu, 4).tolist()}:\ngot\n{_show(got)}\nexpected\n{_show(want)}"
                + ("\n(are numbers typed in instead of read from p?)" if label.startswith("another") else ""))
            munk = (p.X_udot - p.Y_vdot) * nu[0] * nu[1] - p.Y_rdot * nu[0] * nu[2]
            assert math.isclose(float((got @ nu)[2]), munk, rel_tol=1e-9, abs_tol=1e-12), (
                f"the yaw row of C_A(nu) nu (the Munk moment) should be {munk:.6f} at nu = {np.round(nu, 4).tolist()}, got {(got @ nu)[2]:.6f}")


# --------------------------------------------------------------------------------------------
# Exercise 3: the coast-down fit
# --------------------------------------------------------------------------------------------


def _coast_down(d_lin: float, d_quad: float, m11: float, u0: float, T: float, dt: float):
    """Samples of m11 u_dot = -(d_lin + d_quad |u|) u from u(0) = u0, integrated by scipy (DOP853)."""
    t = np.arange(round(T / dt) + 1) * dt
    sol = solve_ivp(lambda _t, y: [-(d_lin + d_quad * abs(y[0])) * y[0] / m11], (0.0, float(t[-1])), [u0],
                    method="DOP853", t_eval=t, rtol=1e-12, atol=1e-14)
    assert sol.success, f"test set-up: integration failed ({sol.message})"
    return t, sol.y[0]


def _fit(ns, t, u, m11, what: str) -> tuple[float, float]:
    res = ns["fit_surge_damping"](np.array(t, dtype=float), np.array(u, dtype=float), float(m11))
    try:
        vals = [float(x) for x in res]
    except (TypeError, ValueError):
        raise AssertionError(f"fit_surge_damping should return a tuple (d_lin, d_quad) of two numbers, "
                             f"got {type(res).__name__}: {res!r}") from None
    assert len(vals) == 2, f"fit_surge_damping should return two numbers (d_lin, d_quad), got {len(vals)}: {res!r}"
    assert all(math.isfinite(x) for x in vals), f"fit_surge_damping returned {vals} for {what}"
    return vals[0], vals[1]


def _diagnose_fit(got, want, m11) -> str:
    (a, b), (a0, b0) = got, want
    if math.isclose(a, -a0, rel_tol=0.05) and math.isclose(b, -b0, rel_tol=0.1):
        return " Both signs are flipped: the model is m11 u_dot = -(d_lin + d_quad |u|) u, so d_lin > 0 for a damped hull."
    if math.isclose(a * m11, a0, rel_tol=0.05) or math.isclose(a, a0 * m11, rel_tol=0.05):
        return " Off by the factor m11: the force is m11 u_dot, not u_dot."
    return ""


#: (d_lin, d_quad, m11, u0): the thesis' surge (d_quad < 0), and a strongly quadratic hull
FIT_CASES = ((0.6555, -0.3545, 16.11, 0.6), (0.8, 1.5, 20.0, 0.5))


@graded(points=2, timeout=10.0, function="fit_surge_damping",
        hint="u_dot by finite differences of u over t (np.gradient(u, t)), then least squares of "
             "m11 u_dot = -d_lin u - d_quad |u| u for (d_lin, d_quad)")
def test_fit_recovers_known_coefficients_noise_free(ns):
    """Noise-free synthetic coast-downs (dt = 0.02 s and 0.05 s): d_lin and d_quad within 2 % each.

    2 % leaves room for first-order (forward or backward) differences, whose bias is 0.5 % here.
    """
    for d_lin, d_quad, m11, u0 in FIT_CASES:
        for dt in (0.02, 0.05):
            t, u = _coast_down(d_lin, d_quad, m11, u0, T=40.0, dt=dt)
            what = f"a coast-down from u0 = {u0} m/s with d_lin = {d_lin}, d_quad = {d_quad}, m11 = {m11} kg, dt = {dt} s"
            got = _fit(ns, t, u, m11, what)
            ok = math.isclose(got[0], d_lin, rel_tol=0.02) and math.isclose(got[1], d_quad, rel_tol=0.02)
            assert ok, (f"for {what} (noise-free), the fit should give ({d_lin}, {d_quad}) within 2 %, "
                        f"got ({got[0]:.5f}, {got[1]:.5f}).{_diagnose_fit(got, (d_lin, d_quad), m11)}")


@graded(points=1, timeout=10.0, function="fit_surge_damping",
        hint="the quadratic regressor is |u| u, not u^2: they differ when the boat coasts astern (u < 0)")
def test_fit_coast_down_astern(ns):
    """Coasting astern (u < 0): the model's |u| u must be fitted as |u| u; within 2 %."""
    d_lin, d_quad, m11 = 0.8, 1.5, 20.0
    t, u = _coast_down(d_lin, d_quad, m11, u0=-0.5, T=40.0, dt=0.05)
    got = _fit(ns, t, u, m11, "a coast-down astern")
    extra = (" d_quad has the wrong sign: is the regressor u^2 (or u |u| with the sign lost) instead of |u| u?"
             if math.isclose(got[1], -d_quad, rel_tol=0.05) else _diagnose_fit(got, (d_lin, d_quad), m11))
    assert math.isclose(got[0], d_lin, rel_tol=0.02) and math.isclose(got[1], d_quad, rel_tol=0.02), (
        f"for a coast-down astern (u from -0.5 m/s towards 0) with d_lin = {d_lin}, d_quad = {d_quad}, m11 = {m11} kg, "
        f"the fit should give ({d_lin}, {d_quad}) within 2 %, got ({got[0]:.5f}, {got[1]:.5f}).{extra}")


@graded(points=1, timeout=10.0, function="fit_surge_damping",
        hint="use all samples in one least-squares fit (it averages the noise out); do not divide by tiny speeds")
def test_fit_with_small_measurement_noise(ns):
    """Gaussian noise of 1e-4 m/s on u (dt = 0.05 s, 3 seeds): d_lin within 5 %, d_quad within 10 %."""
    for d_lin, d_quad, m11, u0 in FIT_CASES:
        t, u = _coast_down(d_lin, d_quad, m11, u0, T=40.0, dt=0.05)
        for seed in (1, 2, 3):
            noisy = u + np.random.default_rng(seed).normal(0.0, 1e-4, u.size)
            got = _fit(ns, t, noisy, m11, "a noisy coast-down")
            ok = math.isclose(got[0], d_lin, rel_tol=0.05) and math.isclose(got[1], d_quad, rel_tol=0.10)
            assert ok, (f"for a coast-down from u0 = {u0} m/s with d_lin = {d_lin}, d_quad = {d_quad}, m11 = {m11} kg "
                        f"and noise of 1e-4 m/s on u (seed {seed}), the fit should give d_lin within 5 % and "
                        f"d_quad within 10 %, got ({got[0]:.5f}, {got[1]:.5f}).{_diagnose_fit(got, (d_lin, d_quad), m11)}")
