"""Ocean currents (thesis 3.1.1-3.1.2, nu_r = nu - nu_c): MuJoCo against the scipy reference,
physical invariants, the seeded Gauss-Markov current, bad input.

Runs that only check an invariant (not against the reference) use dt = 0.05 s or 0.1 s to stay fast.
"""

from __future__ import annotations

import dataclasses
import math
import pickle

import mujoco
import numpy as np
import pytest

import cse1
from cse1.errors import NonFiniteError, ParameterError
from cse1.physics import reference
from cse1.physics.current import Current
from cse1.physics.reference import PiecewiseConstant
from cse1.physics.vessel import VesselParams, damping_matrix, mass_matrix, rigid_body_mass_matrix, rotation

POS_TOL = 1e-4  # m, as tests/physics/test_physics.py
PSI_TOL = 1e-4  # rad
VEL_TOL = 1e-5  # m/s, rad/s

GM = {  # a slowly varying current that still varies visibly within 100 s
    "speed": 0.06, "direction": 0.5, "speed_std": 0.015, "direction_std": 0.4, "time_constant": 30.0,
    "speed_bounds": (0.02, 0.1), "seed": 11, "grid_step": 2.0,
}


def run_chunks(sim: cse1.Simulator, T: int, tau_of_t=None, u_of_t=None):
    """Step whole seconds (inputs constant within each second); eta, nu at t = 0, 1, ..., T."""
    n = round(1.0 / sim.dt)
    etas, nus = [sim.eta], [sim.nu]
    for k in range(T):
        sim.step(tau=None if tau_of_t is None else tau_of_t(k + 1e-9), u=None if u_of_t is None else u_of_t(k + 1e-9), n=n)
        etas.append(sim.eta)
        nus.append(sim.nu)
    return np.array(etas), np.array(nus)


def assert_close_to_reference(eta, nu, ref):
    err_pos = np.abs(eta[:, :2] - ref.eta[:, :2]).max()
    err_psi = np.abs(eta[:, 2] - ref.eta[:, 2]).max()
    err_nu = np.abs(nu - ref.nu).max()
    assert err_pos <= POS_TOL, f"position error {err_pos:.3g} m"
    assert err_psi <= PSI_TOL, f"heading error {err_psi:.3g} rad"
    assert err_nu <= VEL_TOL, f"velocity error {err_nu:.3g}"


# --------------------------------------------------------------------------------------------
# MuJoCo vs scipy, 100 s
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("beta", [0.4, 2.3, -1.9])
def test_constant_current_with_thrust_and_turning_matches_reference(beta):
    """Thrusters ahead with the bow thruster turning, then a harder turn: full turns in a current."""
    cmds = ((0.9, 0.2, 0.9, -0.1, 0.8), (0.6, 0.5, 0.7, 0.4, -1.5))
    schedule = PiecewiseConstant.from_thrusters((0.0, 40.0), cmds)
    cur = Current(speed=0.06, direction=beta)
    eta0 = (3.0, -2.0, 0.7)
    sim = cse1.Simulator(current=cur)
    sim.reset(eta=eta0)
    eta, nu = run_chunks(sim, 100, u_of_t=lambda t: cmds[int(t >= 40.0)])
    ref = reference.simulate(100.0, eta0=eta0, tau=schedule, current=cur, dt_out=1.0)
    assert_close_to_reference(eta, nu, ref)
    assert np.ptp(eta[:, 2]) > 2 * np.pi  # it turned
    # the relative motion is that in calm water from the same relative velocity (-nu_c at rest),
    # so the current moves the track by v_c t (looser tolerances: this only has to tell 1e-5 m)
    calm = reference.simulate(100.0, eta0=eta0, nu0=-cur.velocity_body(0.0, eta0[2]), tau=schedule, dt_out=100.0,
                              rtol=1e-9, atol=1e-11)
    drift = eta[-1] - calm.eta[-1]
    np.testing.assert_allclose(drift, 0.06 * 100.0 * np.array([math.cos(beta), math.sin(beta), 0.0]), atol=1e-5)


def test_varying_current_matches_reference():
    cur = Current(**GM)
    schedule = PiecewiseConstant((0.0, 30.0, 60.0), ((1.2, 0.1, 0.2), (0.8, -0.3, -0.25), (1.5, 0.2, 0.1)))
    eta0 = (1.0, -2.0, 0.3)
    sim = cse1.Simulator(current=cur)
    sim.reset(eta=eta0)
    eta, nu = run_chunks(sim, 100, tau_of_t=schedule)
    ref = reference.simulate(100.0, eta0=eta0, tau=schedule, current=cur, dt_out=1.0)
    assert_close_to_reference(eta, nu, ref)
    # the variation matters: a constant current at the mean gives another track
    VB = np.array([cur.speed_direction(t) for t in np.arange(0.0, 100.0, 0.25)])
    assert np.ptp(VB[:, 0]) > 0.02 and np.ptp(VB[:, 1]) > 0.5
    mean = reference.simulate(100.0, eta0=eta0, tau=schedule, current=Current(speed=0.06, direction=0.5), dt_out=1.0,
                              rtol=1e-6, atol=1e-8)
    assert np.abs(mean.eta[:, :2] - ref.eta[:, :2]).max() > 0.2


def test_varying_current_is_evaluated_at_the_rk4_stage_times():
    """MuJoCo's RK4 calls the callback at t, t + h/2, t + h/2, t + h; the current must follow."""
    seen = []

    @dataclasses.dataclass(frozen=True)
    class Recording(Current):
        def sample(self, t):
            seen.append(t)
            return super().sample(t)

    sim = cse1.Simulator(current=Recording(**GM))
    seen.clear()  # (the callback's set-up samples t = 0 once)
    sim.step(tau=(1.0, 0.0, 0.1), n=3)
    h = sim.dt
    expected = [k * h + c * h for k in range(3) for c in (0.0, 0.5, 0.5, 1.0)]
    np.testing.assert_allclose(seen, expected, rtol=0, atol=1e-15)


# --------------------------------------------------------------------------------------------
# the acceleration itself, state by state; the two formulations of the model
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("cur", [Current(speed=0.08, direction=-2.2), Current(**GM)], ids=["constant", "varying"])
def test_mujoco_acceleration_equals_the_model_in_a_current(cur):
    rng = np.random.default_rng(3)
    sim = cse1.Simulator(current=cur)
    b_e = sim.thrust_matrix
    for _ in range(40):
        eta = rng.uniform([-20, -20, -4], [20, 20, 4])
        nu = rng.uniform([-0.8, -0.4, -0.6], [0.8, 0.4, 0.6])
        tau, u = rng.uniform(-2, 2, 3), rng.uniform(-0.7, 0.7, 5)
        t = float(rng.uniform(0.0, 200.0))
        sim.reset(eta=eta, nu=nu)
        sim.data.time = t
        nu_dot = sim.acceleration(tau=tau, u=u)
        expected = reference.acceleration_in_current(t, eta, nu, tau + b_e @ u, sim.params, cur)
        np.testing.assert_allclose(nu_dot, expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(sim.nu_r, nu - cur.velocity_body(t, eta[2]), atol=1e-15)


def test_thesis_form_equals_fossen_form_for_a_constant_current_only():
    """(3.1.1b) as the thesis writes it vs the rigid body on nu: the same for a constant current,
    different by M^-1 M_RB R^T dv_c/dt when the current varies."""
    rng = np.random.default_rng(5)
    p = VesselParams()
    const, varying = Current(speed=0.1, direction=1.0), Current(**GM)
    for _ in range(50):
        eta = rng.uniform([-5, -5, -4], [5, 5, 4])
        nu, tau, t = rng.uniform(-0.5, 0.5, 3), rng.uniform(-2, 2, 3), float(rng.uniform(0, 100))
        a = reference.acceleration_in_current(t, eta, nu, tau, p, const, "fossen")
        b = reference.acceleration_in_current(t, eta, nu, tau, p, const, "thesis")
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)
        a = reference.acceleration_in_current(t, eta, nu, tau, p, varying, "fossen")
        b = reference.acceleration_in_current(t, eta, nu, tau, p, varying, "thesis")
        dv = np.append(varying.acceleration_ne(t), 0.0)
        extra = np.linalg.solve(mass_matrix(p), rigid_body_mass_matrix(p) @ rotation(eta[2]).T @ dv)
        assert np.abs(extra).max() > 1e-5  # the current's acceleration is not negligible here
        np.testing.assert_allclose(b - a, extra, rtol=0, atol=1e-14)


@pytest.mark.parametrize("x_g", [0.0, 0.0375, 0.3])
def test_rigid_body_identity_holds_for_both_parametrisations(x_g):
    """M_RB nu_dot + C_RB(nu) nu = M_RB nu_r_dot + C_RB(nu_r) nu_r for a current constant in {n},
    with (A.2)'s skew C_RB and with the linear-velocity-independent one, for any x_g."""
    p = VesselParams(x_g=x_g)
    M_RB = rigid_body_mass_matrix(p)

    def c_skew(nu):  # (A.2), rigid-body part
        u, v, r = nu
        return np.array([[0, 0, -p.m * (x_g * r + v)], [0, 0, p.m * u], [p.m * (x_g * r + v), -p.m * u, 0]])

    def c_indep(nu):  # depends on r only
        r = nu[2]
        return p.m * np.array([[0, -r, -x_g * r], [r, 0, 0], [x_g * r, 0, 0]])

    rng = np.random.default_rng(9)
    for _ in range(30):
        nu, nu_dot, psi = rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.2, 0.2, 3), rng.uniform(-3, 3)
        v_n = np.append(rng.uniform(-0.2, 0.2, 2), 0.0)
        nu_c = rotation(psi).T @ v_n
        nu_c_dot = np.array([nu[2] * nu_c[1], -nu[2] * nu_c[0], 0.0])
        nu_r, nu_r_dot = nu - nu_c, nu_dot - nu_c_dot
        for C in (c_skew, c_indep):
            lhs = M_RB @ nu_dot + C(nu) @ nu
            np.testing.assert_allclose(M_RB @ nu_r_dot + C(nu_r) @ nu_r, lhs, rtol=0, atol=1e-14)
        # but evaluating C_RB at nu_r and multiplying nu breaks it (the one way it can fail)
        assert np.abs(M_RB @ nu_r_dot + c_skew(nu_r) @ nu - (M_RB @ nu_dot + c_skew(nu) @ nu)).max() > 1e-6


def test_reference_matrices_are_those_of_the_vessel_module():
    """The reference writes (A.1)-(A.2) out by itself; they must be cse1.physics.vessel's."""
    p = VesselParams.lab_code(x_g=0.05)
    nu = np.array([0.3, -0.1, 0.2])
    np.testing.assert_array_equal(reference._m_rb(p) + reference._m_a(p), mass_matrix(p))
    np.testing.assert_allclose(reference._c_rb(nu, p) + reference._c_a(nu, p), cse1.physics.vessel.coriolis_matrix(nu, p), atol=1e-15)


# --------------------------------------------------------------------------------------------
# invariants
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("beta", [0.0, math.pi / 2, math.pi, -math.pi / 2], ids=["N", "E", "S", "W"])
def test_without_thrust_the_boat_drifts_with_the_current(beta):
    cur = Current(speed=0.08, direction=beta)
    sim = cse1.Simulator(dt=0.1, current=cur)
    sim.reset(eta=(0.0, 0.0, 0.3))
    sim.step(n=3000)  # 300 s
    v_ground = sim.eta_dot
    np.testing.assert_allclose(v_ground[:2], 0.08 * np.array([math.cos(beta), math.sin(beta)]), atol=1e-6)
    np.testing.assert_allclose(sim.nu_r, 0.0, atol=1e-6)
    assert abs(v_ground[2]) < 1e-6


def test_speed_over_ground_is_speed_through_water_plus_current_on_a_straight_course():
    """Heading North at constant thrust, current from astern (towards North)."""
    from scipy.optimize import brentq

    p, X, Vc = VesselParams(), 2.0, 0.07
    u_ss = brentq(lambda u: damping_matrix((u, 0, 0), p)[0, 0] * u - X, 0.0, 5.0)  # speed through water
    sim = cse1.Simulator(dt=0.1, current=Current(speed=Vc, direction=0.0))
    sim.step(tau=(X, 0.0, 0.0), n=3000)  # 300 s
    assert sim.nu_r[0] == pytest.approx(u_ss, rel=1e-6)
    assert sim.nu[0] == pytest.approx(u_ss + Vc, rel=1e-6)  # over ground
    assert sim.eta[0] > 300.0 * u_ss  # and it got there


def test_turning_in_a_current_is_the_calm_water_turn_plus_the_drift():
    """Galilean invariance of (1)/(2): same relative motion; the track moves by v_c t; in the
    steady turn the speed over ground swings between U_water - V_c and U_water + V_c."""
    cmd = (0.8, 0.1, 0.8, 0.0, 1.2)
    beta, Vc, psi0, T = 2.0, 0.05, 0.4, 200.0
    cur = Current(speed=Vc, direction=beta)
    calm = cse1.Simulator(dt=0.05)
    calm.reset(eta=(0.0, 0.0, psi0))
    wet = cse1.Simulator(dt=0.05, current=cur)
    wet.reset(eta=(0.0, 0.0, psi0), nu=cur.velocity_body(0.0, psi0))  # at rest in the water
    speeds_water, speeds_ground = [], []
    for k in range(int(T / 0.25)):  # sampled every 0.25 s
        calm.step(u=cmd, n=5)
        wet.step(u=cmd, n=5)
        if k * 0.25 >= T - 60.0:
            speeds_water.append(math.hypot(*calm.nu[:2]))
            speeds_ground.append(math.hypot(*wet.eta_dot[:2]))
    shift = Vc * wet.time * np.array([math.cos(beta), math.sin(beta), 0.0])
    np.testing.assert_allclose(wet.eta, calm.eta + shift, atol=1e-6)
    np.testing.assert_allclose(wet.nu_r, calm.nu, atol=1e-8)
    U = np.mean(speeds_water)
    assert np.ptp(speeds_water) < 1e-6 * U  # a steady turn (the last 60 s: more than one turn)
    assert abs(calm.nu[2]) * 60.0 > 2 * math.pi
    assert max(speeds_ground) == pytest.approx(U + Vc, abs=2e-4)
    assert min(speeds_ground) == pytest.approx(U - Vc, abs=2e-4)


# --------------------------------------------------------------------------------------------
# no current: the physics of today, bit for bit
# --------------------------------------------------------------------------------------------

def _bits(sim: cse1.Simulator) -> bytes:
    sim.reset(eta=(1.0, 2.0, 0.4), nu=(0.0, 0.0, 0.0))
    out = []
    for k in range(300):
        sim.step(tau=(1.0, 0.2, 0.1) if k < 150 else None, u=(0.3, 0.1, 0.3, -0.1, 0.5) if k > 50 else None)
        out.append(np.concatenate([sim.data.qpos, sim.data.qvel, sim.data.qacc, sim.data.qfrc_passive]))
    return np.array(out).tobytes()


def test_speed_zero_is_bit_identical_to_no_current():
    base = _bits(cse1.Simulator())
    assert _bits(cse1.Simulator(current=Current())) == base
    assert _bits(cse1.Simulator(current=Current(speed=0.0, direction=2.7))) == base
    # a "varying" current held at speed 0 runs the current callback itself: same bits
    zero_gm = Current(speed=0.0, direction=2.0, speed_std=0.01, direction_std=0.5, speed_bounds=(0.0, 0.0))
    assert zero_gm.varying and not zero_gm.is_zero
    assert _bits(cse1.Simulator(current=zero_gm)) == base
    # and back from a current to none
    sim = cse1.Simulator(current=Current(speed=0.1, direction=1.0))
    assert _bits(sim) != base
    sim.set_current(None)
    assert _bits(sim) == base


def test_reference_with_a_zero_current_is_the_reference_without():
    schedule = PiecewiseConstant((0.0, 8.0), ((1.0, 0.2, 0.1), (0.5, -0.3, -0.2)))
    plain = reference.simulate(15.0, eta0=(1, 2, 0.3), tau=schedule, dt_out=1.0)
    none = reference.simulate(15.0, eta0=(1, 2, 0.3), tau=schedule, dt_out=1.0, current=None)
    zero = reference.simulate(15.0, eta0=(1, 2, 0.3), tau=schedule, dt_out=1.0, current=Current())
    np.testing.assert_array_equal(none.eta, plain.eta)
    np.testing.assert_allclose(zero.eta, plain.eta, atol=1e-10)


# --------------------------------------------------------------------------------------------
# the Simulator's current API
# --------------------------------------------------------------------------------------------

def test_set_current_takes_effect_and_is_reported():
    cur = Current(speed=0.05, direction=-0.7)
    a = cse1.Simulator(current=cur)
    b = cse1.Simulator()
    assert b.current == Current() and b.current.is_zero and a.current is cur
    b.set_current(cur)
    assert b.current is cur
    for s in (a, b):
        s.reset(eta=(0, 0, 0.2))
        s.step(tau=(1.0, 0.0, 0.1), n=200)
    assert a.eta.tobytes() == b.eta.tobytes()
    # inside a raw MuJoCo loop the switch is immediate
    c, d = cse1.Simulator(), cse1.Simulator(current=cur)
    with d.hydrodynamics_installed():
        for _ in range(200):
            mujoco.mj_step(d.model, d.data)
    with c.hydrodynamics_installed():
        c.set_current(cur)
        for _ in range(200):
            mujoco.mj_step(c.model, c.data)
    assert mujoco.get_mjcb_passive() is None
    assert np.hypot(*c.eta[:2]) > 1e-3  # it drifted
    assert c.eta.tobytes() == d.eta.tobytes()


def test_current_time_is_simulation_time_from_reset():
    cur = Current(**GM)
    sim = cse1.Simulator(current=cur)
    sim.step(n=500)
    sim.reset()
    np.testing.assert_array_equal(sim.nu_r, -cur.velocity_body(0.0, 0.0))


# --------------------------------------------------------------------------------------------
# the Gauss-Markov current
# --------------------------------------------------------------------------------------------

def test_gauss_markov_is_reproducible_whatever_the_order_of_queries():
    times = np.concatenate([[5000.0, 0.0], np.linspace(0.0, 3000.0, 997)])
    a, b = Current(**GM), Current(**GM)
    va = np.array([a.velocity_ne(t) for t in times])  # far end first: the grid grows at once
    vb = np.array([b.velocity_ne(t) for t in times[::-1]])[::-1]
    np.testing.assert_array_equal(va, vb)
    c = pickle.loads(pickle.dumps(a))
    np.testing.assert_array_equal(np.array([c.velocity_ne(t) for t in times]), va)
    assert a == b and hash(a) == hash(b)
    other = Current(**{**GM, "seed": 12})
    vo = np.array([other.velocity_ne(t) for t in times])
    assert np.abs(vo - va).max() > 0.01 and other != a
    np.testing.assert_array_equal(va[1], [GM["speed"] * math.cos(GM["direction"]), GM["speed"] * math.sin(GM["direction"])])


def test_gauss_markov_stays_within_its_bounds_and_has_its_statistics():
    # wide bounds: the statistics of the process itself (100 correlation times)
    cur = Current(speed=1.0, direction=0.0, speed_std=0.1, direction_std=0.2, time_constant=20.0, seed=4, speed_bounds=(0.0, 5.0))
    t = np.arange(0.0, 2000.0, 0.5)
    VB = np.array([cur.speed_direction(x) for x in t])
    assert np.std(VB[:, 0]) == pytest.approx(0.1, rel=0.25)
    assert np.std(VB[:, 1]) == pytest.approx(0.2, rel=0.25)
    x = VB[:, 0] - VB[:, 0].mean()
    lag = int(20.0 / 0.5)
    rho = np.dot(x[:-lag], x[lag:]) / np.dot(x, x)
    assert rho == pytest.approx(math.exp(-1.0), abs=0.15)  # correlation time T
    # tight bounds: reached often, never crossed (also between the grid nodes)
    tight = Current(speed=0.05, direction=1.0, speed_std=0.03, direction_std=0.5, time_constant=10.0,
                    speed_bounds=(0.03, 0.06), direction_bounds=(0.8, 1.3), seed=1)
    t = np.arange(0.0, 1000.0, 0.07)
    VB = np.array([tight.speed_direction(x) for x in t])
    assert VB[:, 0].min() >= 0.03 and VB[:, 0].max() <= 0.06
    assert VB[:, 1].min() >= 0.8 and VB[:, 1].max() <= 1.3
    assert np.mean(VB[:, 0] == 0.06) > 0.05 and np.mean(VB[:, 1] == 0.8) > 0.05  # the bounds bite
    np.testing.assert_allclose(np.hypot(*np.array([tight.velocity_ne(x) for x in t[:200]]).T), VB[:200, 0], rtol=1e-14)


def test_gauss_markov_is_smooth_and_its_derivative_is_right():
    cur = Current(**GM)
    t = np.linspace(0.0, 60.0, 1201)[1:] - 0.013  # not on a grid node (the second derivative jumps there)
    eps = 1e-6
    fd = np.array([(cur.velocity_ne(x + eps) - cur.velocity_ne(x - eps)) / (2 * eps) for x in t])
    an = np.array([cur.acceleration_ne(x) for x in t])
    np.testing.assert_allclose(an, fd, atol=1e-8)
    assert np.abs(an).max() > 1e-3
    # continuous at the grid nodes (value and slope)
    for node in (2.0, 18.0, 42.0):
        np.testing.assert_allclose(cur.velocity_ne(node - 1e-12), cur.velocity_ne(node), atol=1e-12)
        np.testing.assert_allclose(cur.acceleration_ne(node - 1e-12), cur.acceleration_ne(node), atol=1e-9)
    np.testing.assert_array_equal(cur.acceleration_ne(0.0), [0.0, 0.0])  # starts at rest
    np.testing.assert_array_equal(Current(speed=0.1, direction=1.0).acceleration_ne(7.0), [0.0, 0.0])


def test_breakpoints_are_the_grid_nodes():
    np.testing.assert_allclose(Current(**GM).breakpoints(7.0), [2.0, 4.0, 6.0])
    assert Current(speed=0.1).breakpoints(100.0).size == 0


# --------------------------------------------------------------------------------------------
# bad input: a clear error naming the value
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize(
    "kwargs, text",
    [
        ({"speed": -0.1}, "-0.1"),
        ({"speed": 11.0}, "11.0"),
        ({"speed": float("nan")}, "nan"),
        ({"speed": "fast"}, "fast"),
        ({"speed": True}, "True"),
        ({"direction": float("inf")}, "inf"),
        ({"speed_std": -0.01}, "-0.01"),
        ({"direction_std": float("inf")}, "inf"),
        ({"time_constant": 0.0}, "0.0"),
        ({"time_constant": -5.0}, "-5.0"),
        ({"speed_bounds": (0.2, 0.1)}, r"\(0.2, 0.1\)"),
        ({"speed_bounds": (-0.1, 1.0)}, r"-0.1"),
        ({"speed_bounds": 0.5}, "0.5"),
        ({"speed": 0.5, "speed_bounds": (0.0, 0.3)}, "0.5"),
        ({"direction": 2.0, "direction_bounds": (-1.0, 1.0)}, "2.0"),
        ({"seed": -3}, "-3"),
        ({"seed": 1.5}, "1.5"),
        ({"grid_step": 0.0}, "0.0"),
        ({"grid_step": 20.0}, "20.0"),
    ],
)
def test_bad_current_parameters(kwargs, text):
    with pytest.raises(ParameterError, match=text):
        Current(**kwargs)


def test_bad_current_uses():
    with pytest.raises(ParameterError, match="-1.0"):
        Current(**GM).velocity_ne(-1.0)
    with pytest.raises(ParameterError, match="nan"):
        Current(speed=0.1).velocity_ne(float("nan"))
    with pytest.raises(ParameterError, match="1000000000000.0"):
        Current(**GM).velocity_ne(1e12)
    with pytest.raises(ParameterError, match="'north'"):
        cse1.Simulator(current="north")
    with pytest.raises(ParameterError, match="hydrodynamics=False"):
        cse1.Simulator(hydrodynamics=False, current=Current(speed=0.1))
    with pytest.raises(ParameterError, match="hydrodynamics=False"):
        cse1.Simulator(hydrodynamics=False).set_current(Current(speed=0.1))
    with pytest.raises(ParameterError, match="0.3"):
        cse1.Simulator().set_current(0.3)
    with pytest.raises(ParameterError, match="0.3"):
        reference.simulate(1.0, current=0.3)
    with pytest.raises(ParameterError, match="bogus"):
        reference.simulate(1.0, current=Current(speed=0.1), form="bogus")
    with pytest.raises(NonFiniteError, match="nan"):  # NaN is also a NonFiniteError
        Current(speed=float("nan"))
