"""MuJoCo physics against independent truth: the thesis model integrated by scipy.

The reference (:mod:`cse1.physics.reference`) integrates (3.1.5) with numpy matrices and DOP853; the
simulator runs MuJoCo's RK4 with the hydrodynamic callback. Bounds are those of the
foundation issue: <= 0.1 mm in position and <= 1e-4 rad in heading over 100 s at dt = 0.01 s.
"""

from __future__ import annotations

import numpy as np
import pytest

import cse1
from cse1.physics import reference
from cse1.physics.reference import PiecewiseConstant
from cse1.physics.thrusters import ThrusterLimits, extended_thrust_matrix
from cse1.physics.vessel import VesselParams, acceleration, rotation, skew

POS_TOL = 1e-4  # m
PSI_TOL = 1e-4  # rad
VEL_TOL = 1e-5  # m/s, rad/s


def run_piecewise(sim: cse1.Simulator, schedule: PiecewiseConstant, T: float, *, via_thrusters=None):
    """Run the simulator with a piecewise-constant input (direct tau, or thruster commands)."""
    def tau_fn(t, eta, nu):
        return None if via_thrusters is not None else schedule(t + 1e-9)

    def u_fn(t, eta, nu):
        return None if via_thrusters is None else via_thrusters(t + 1e-9)

    return sim.run(tau_fn=tau_fn, u_fn=u_fn, T=T)


def assert_matches_reference(res, ref):
    err_pos = np.abs(res.eta[:, :2] - ref.eta[:, :2]).max()
    err_psi = np.abs(res.eta[:, 2] - ref.eta[:, 2]).max()
    err_nu = np.abs(res.nu - ref.nu).max()
    assert err_pos <= POS_TOL, f"position error {err_pos:.3g} m"
    assert err_psi <= PSI_TOL, f"heading error {err_psi:.3g} rad"
    assert err_nu <= VEL_TOL, f"velocity error {err_nu:.3g}"


# --------------------------------------------------------------------------------------------
# manoeuvres, MuJoCo vs scipy (100 s each)
# --------------------------------------------------------------------------------------------

MANOEUVRES = {
    # name: (eta0, nu0, schedule of direct body forces)
    "constant": ((2.0, -1.0, 0.4), (0.05, 0.0, 0.0), PiecewiseConstant((0.0,), ((1.2, 0.2, 0.15),))),
    "switching": (
        (0.0, 0.0, -1.0),
        (0.0, 0.0, 0.0),
        PiecewiseConstant(
            (0.0, 20.0, 35.0, 60.0, 80.0),
            ((1.5, 0.0, 0.3), (1.5, 0.5, -0.4), (-0.5, -0.8, 0.2), (2.0, 0.0, 0.0), (0.0, 0.0, -0.3)),
        ),
    ),
    "coupled_sway_yaw": (
        (10.0, 5.0, 2.5),
        (0.0, 0.15, -0.1),
        PiecewiseConstant((0.0, 50.0), ((0.0, 0.6, -0.25), (0.0, -0.6, 0.25))),
    ),
}


@pytest.mark.parametrize("name", sorted(MANOEUVRES))
def test_direct_force_manoeuvres_match_reference(name):
    eta0, nu0, schedule = MANOEUVRES[name]
    sim = cse1.Simulator()
    sim.reset(eta=eta0, nu=nu0)
    res = run_piecewise(sim, schedule, 100.0)
    ref = reference.simulate(100.0, eta0=eta0, nu0=nu0, tau=schedule)
    assert res.t.shape == ref.t.shape
    # the manoeuvre must actually move the boat, or the comparison says little
    assert np.ptp(res.eta[:, 2]) > 0.3 and np.hypot(*np.ptp(res.eta[:, :2], axis=0)) > 3.0
    assert_matches_reference(res, ref)


def test_crash_stop_through_thrusters_matches_reference():
    """Full ahead on both VSPs for 40 s, then full astern: thrust via MuJoCo's actuators.

    The reference gets tau = B_e u from the geometry of Table 6.2.1b, not from MuJoCo.
    Straight-line motion of this model is directionally unstable (see
    test_straight_line_instability_grows_at_the_linearised_rate): round-off of order 1e-18 in
    v or r grows by e^(0.8 t) at full speed, so a perfectly straight crash stop is ill-posed as
    a comparison of two integrators. The bow thruster adds a steady turn, which is stable.
    """
    lim = ThrusterLimits()
    ahead = (lim.vsp_max, 0.0, lim.vsp_max, 0.0, 0.4)
    astern = (-lim.vsp_max, 0.0, -lim.vsp_max, 0.0, 0.4)
    times, cmds = (0.0, 40.0), (ahead, astern)
    schedule = PiecewiseConstant.from_thrusters(times, cmds)

    def u_of_t(t):
        return np.array(cmds[int(t >= 40.0)])

    sim = cse1.Simulator()
    sim.reset(eta=(3.0, -2.0, 0.7))
    res = run_piecewise(sim, schedule, 100.0, via_thrusters=u_of_t)
    ref = reference.simulate(100.0, eta0=(3.0, -2.0, 0.7), tau=schedule)
    assert res.nu[3990, 0] > 0.1  # it got going (slowed by the turn)
    assert res.nu[-1, 0] < 0.0  # and is going astern at the end
    assert_matches_reference(res, ref)


def test_straight_line_instability_grows_at_the_linearised_rate():
    """At u0 = 0.2 m/s the sway-yaw linearisation of (3.1.5) has one unstable eigenvalue.

    Independent truth: the eigenvalues of the linearised model (computed here from the App. A
    matrices by finite differences, no simulation). MuJoCo must show a small perturbation
    growing at that rate.
    """
    p = VesselParams()
    X = cse1.physics.vessel.damping_matrix((0.2, 0, 0), p)[0, 0] * 0.2  # thrust for steady 0.2 m/s
    h = 1e-7
    J = np.zeros((2, 2))
    for k in range(2):
        dnu = np.zeros(3)
        dnu[k + 1] = h
        f_p = acceleration(np.array([0.2, 0, 0]) + dnu, (X, 0, 0), p)
        f_m = acceleration(np.array([0.2, 0, 0]) - dnu, (X, 0, 0), p)
        J[:, k] = (f_p - f_m)[1:] / (2 * h)
    eig = np.linalg.eigvals(J)
    lam = eig.real.max()
    assert lam > 0.05  # unstable: an autopilot is needed to go straight
    sim = cse1.Simulator()
    sim.reset(nu=(0.2, 1e-6, 0.0))
    res = sim.run(tau_fn=lambda t, e, n: (X, 0, 0), T=30.0)
    growth = np.log(np.abs(res.nu[-1, 2]) / np.abs(res.nu[1000, 2])) / (res.t[-1] - res.t[1000])
    assert growth == pytest.approx(lam, rel=0.05)


def test_turning_on_thrusters_with_saturation_matches_reference():
    """VSPs angled and bow thruster pushing, commands beyond the limits (saturated)."""
    cmd = (1.0, 0.9, 1.0, 0.9, 5.0)  # VSP discs exceeded, BT beyond 2.629 N
    schedule = PiecewiseConstant.from_thrusters((0.0,), (cmd,))
    sim = cse1.Simulator()
    res = sim.run(u_fn=lambda t, e, n: cmd, T=100.0)
    np.testing.assert_allclose(np.hypot(res.u[:, 0], res.u[:, 1]), ThrusterLimits().vsp_max)
    np.testing.assert_allclose(res.u[:, 4], ThrusterLimits().bt_max)
    ref = reference.simulate(100.0, tau=schedule)
    assert abs(res.eta[-1, 2]) > 2 * np.pi  # several full turns
    assert_matches_reference(res, ref)


def test_semi_implicit_euler_is_not_enough():
    """The claim in the docs: MuJoCo's semi-implicit Euler misses the bound that RK4 meets."""
    eta0, nu0, schedule = MANOEUVRES["switching"]
    sim = cse1.Simulator(integrator="Euler")
    sim.reset(eta=eta0, nu=nu0)
    res = run_piecewise(sim, schedule, 100.0)
    ref = reference.simulate(100.0, eta0=eta0, nu0=nu0, tau=schedule)
    assert np.abs(res.eta[:, :2] - ref.eta[:, :2]).max() > 10 * POS_TOL


def test_lab_code_parameters_match_their_reference():
    p = VesselParams.lab_code()
    eta0, nu0, schedule = MANOEUVRES["coupled_sway_yaw"]
    sim = cse1.Simulator(params=p)
    sim.reset(eta=eta0, nu=nu0)
    res = run_piecewise(sim, schedule, 60.0)
    ref = reference.simulate(60.0, eta0=eta0, nu0=nu0, tau=schedule, params=p)
    ref_thesis = reference.simulate(60.0, eta0=eta0, nu0=nu0, tau=schedule)
    assert_matches_reference(res, ref)
    # and the parameters matter: the thesis set gives a visibly different track
    assert np.abs(ref.eta - ref_thesis.eta).max() > 0.05


# --------------------------------------------------------------------------------------------
# the acceleration itself: MuJoCo's qacc is the thesis' nu_dot, state by state
# --------------------------------------------------------------------------------------------


def test_mujoco_acceleration_equals_thesis_model_at_random_states():
    rng = np.random.default_rng(7)
    sim = cse1.Simulator()
    p = sim.params
    b_e = extended_thrust_matrix()
    for _ in range(50):
        eta = rng.uniform([-20, -20, -4], [20, 20, 4])
        nu = rng.uniform([-0.8, -0.4, -0.6], [0.8, 0.4, 0.6])
        tau = rng.uniform(-2, 2, 3)
        u = rng.uniform(-0.7, 0.7, 5)
        sim.reset(eta=eta, nu=nu)
        nu_dot_mj = sim.acceleration(tau=tau, u=u)
        # cross-check the conversion by hand: q_ddot = R nu_dot + R S(r) nu
        qacc = sim.data.qacc.copy()
        np.testing.assert_allclose(rotation(eta[2]).T @ qacc - skew(nu[2]) @ nu, nu_dot_mj, atol=1e-12)
        nu_dot_ref = acceleration(nu, tau + b_e @ u, p)
        np.testing.assert_allclose(nu_dot_mj, nu_dot_ref, rtol=1e-9, atol=1e-12)


def test_added_mass_is_not_dropped():
    """A sway push accelerates the boat as m - Y_vdot (24.11 kg), not as the bare 14.11 kg."""
    sim = cse1.Simulator()
    sim.step(tau=(0.0, 1.0, 0.0))
    # over one step from rest the sway acceleration is ~ Y / (effective mass)
    p = sim.params
    M = cse1.physics.vessel.mass_matrix(p)
    expected = np.linalg.solve(M, [0.0, 1.0, 0.0])[1]
    v_dot = sim.nu[1] / sim.dt
    assert v_dot == pytest.approx(expected, rel=2e-3)
    assert v_dot < 1.0 / (p.m - 5.0)  # far from the rigid-body-only 1/14.11


# --------------------------------------------------------------------------------------------
# energy: the power balance is exact; the kinetic energy decays where damping dissipates
# --------------------------------------------------------------------------------------------


def _energy_and_dissipation(res, p):
    M = cse1.physics.vessel.mass_matrix(p)
    E = 0.5 * np.einsum("ni,ij,nj->n", res.nu, M, res.nu)
    P_d = np.array([cse1.physics.vessel.damping_power(n, p) for n in res.nu])
    P_in = np.einsum("ni,ni->n", res.tau, res.nu)
    return E, P_d, P_in


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_power_balance_with_tau_zero(seed):
    from scipy.integrate import cumulative_simpson

    rng = np.random.default_rng(seed)
    nu0 = rng.uniform([-0.6, -0.3, -0.5], [0.6, 0.3, 0.5])
    sim = cse1.Simulator()
    sim.reset(eta=(0, 0, rng.uniform(-3, 3)), nu=nu0)
    res = sim.run(T=30.0)
    E, P_d, _ = _energy_and_dissipation(res, sim.params)
    # dE/dt = -nu^T D(nu) nu  =>  E(t) - E(0) = -int P_d
    lost = cumulative_simpson(P_d, x=res.t, initial=0.0)
    np.testing.assert_allclose(E - E[0], -lost, atol=1e-6 * E[0])
    # the kinetic energy never increases while the damping dissipates
    dE = np.diff(E)
    dissipating = (P_d[:-1] > 0) & (P_d[1:] > 0)
    assert np.all(dE[dissipating] <= 1e-12)
    assert E[-1] < 0.2 * E[0]


def test_energy_can_grow_briefly_because_table_A2_damping_is_not_passive():
    """Documented in cse1.physics.vessel: v and r of opposite sign make nu^T D nu negative."""
    p = VesselParams()
    nu0 = (0.0, 0.1, -0.05)
    assert cse1.physics.vessel.damping_power(nu0, p) < 0
    sim = cse1.Simulator()
    sim.reset(nu=nu0)
    res = sim.run(T=2.0)
    E, _, _ = _energy_and_dissipation(res, p)
    assert E[10] > E[0]
    # and the reference says the same, so it is the model, not the simulator
    ref = reference.simulate(2.0, nu0=nu0)
    E_ref = 0.5 * np.einsum("ni,ij,nj->n", ref.nu, cse1.physics.vessel.mass_matrix(p), ref.nu)
    assert E_ref[10] > E_ref[0]


def test_power_balance_with_thrust():
    from scipy.integrate import cumulative_simpson

    sim = cse1.Simulator()
    cmd = (0.8, 0.3, 0.8, -0.2, 0.5)
    res = sim.run(u_fn=lambda t, e, n: cmd, T=20.0)
    E, P_d, P_in = _energy_and_dissipation(res, sim.params)
    work = cumulative_simpson(P_in - P_d, x=res.t, initial=0.0)
    np.testing.assert_allclose(E - E[0], work, atol=1e-6 * E.max())


# --------------------------------------------------------------------------------------------
# reference checks of its own (so that it is a truth worth testing against)
# --------------------------------------------------------------------------------------------


def test_reference_against_closed_form_linear_surge():
    p = VesselParams(X_uu=0.0, X_uuu=0.0)
    m11 = p.m - p.X_udot
    ref = reference.simulate(30.0, nu0=(0.5, 0.0, 0.0), params=p)
    expected = 0.5 * np.exp(p.X_u * ref.t / m11)
    np.testing.assert_allclose(ref.nu[:, 0], expected, rtol=1e-8)
    np.testing.assert_allclose(ref.eta[:, 0], 0.5 * m11 / -p.X_u * (1 - np.exp(p.X_u * ref.t / m11)), rtol=1e-8)


def test_reference_reaches_the_steady_speed_of_the_damping_law():
    from scipy.optimize import brentq

    p = VesselParams()
    X = 2.0
    u_ss = brentq(lambda u: cse1.physics.vessel.damping_matrix((u, 0, 0), p)[0, 0] * u - X, 0.0, 5.0)
    ref = reference.simulate(300.0, tau=(X, 0.0, 0.0), dt_out=1.0)
    assert ref.nu[-1, 0] == pytest.approx(u_ss, rel=1e-6)
    # and MuJoCo gets there too
    sim = cse1.Simulator()
    sim.step(tau=(X, 0.0, 0.0), n=30000)
    assert sim.nu[0] == pytest.approx(u_ss, rel=1e-6)
