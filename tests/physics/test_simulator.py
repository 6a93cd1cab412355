"""Simulator behaviour: several simulators in one process, the global callback, bad input."""

from __future__ import annotations

import gc
import math

import mujoco
import numpy as np
import pytest

import cse1
from cse1.errors import (
    Cse1Error,
    ModelError,
    ModelNotFoundError,
    NonFiniteError,
    ParameterError,
    ShapeError,
    SimulationDivergedError,
)
from cse1.physics import reference
from cse1.physics.vessel import VesselParams

TAU_A = (1.0, 0.3, 0.2)
TAU_B = (0.5, -0.4, -0.1)


def _ref(T, tau, params=None, eta0=(0, 0, 0)):
    return reference.simulate(T, eta0=eta0, tau=tau, params=params, dt_out=T)


def test_interleaved_simulators_do_not_disturb_each_other():
    a = cse1.Simulator()
    b = cse1.Simulator(params=VesselParams.lab_code())
    bare = cse1.Simulator(hydrodynamics=False)
    bare.reset(nu=(0.1, 0.0, 0.0))
    for k in range(2000):  # 20 s, stepping in turn
        a.step(tau=TAU_A)
        b.step(tau=TAU_B)
        bare.step()
        if k == 700:
            # compiling another model between steps must work (MuJoCo calls mjcb_passive
            # while compiling)
            mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    ra = _ref(20.0, TAU_A)
    rb = _ref(20.0, TAU_B, params=VesselParams.lab_code())
    np.testing.assert_allclose(a.eta, ra.eta[-1], atol=1e-6)
    np.testing.assert_allclose(b.eta, rb.eta[-1], atol=1e-6)
    # no water on the bare one: it coasts at constant speed
    np.testing.assert_allclose(bare.nu, (0.1, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(bare.eta, (2.0, 0.0, 0.0), atol=1e-9)


def test_without_water_forces_still_act():
    """hydrodynamics=False: a rigid body in vacuum, pushed by tau and by the thrusters."""
    from cse1.physics.vessel import rigid_body_mass_matrix

    p = VesselParams()
    bare = cse1.Simulator(hydrodynamics=False)
    nu_dot = bare.acceleration(tau=(1.0, 0.0, 0.0))
    np.testing.assert_allclose(nu_dot, np.linalg.solve(rigid_body_mass_matrix(p), [1.0, 0, 0]), atol=1e-12)
    bare.step(tau=(1.0, 0.0, 0.0), n=100)  # 1 N for 1 s: u = 1 / m
    assert bare.nu[0] == pytest.approx(1.0 / p.m, rel=1e-9)
    bare.reset()
    bare.step(u=(0.5, 0.0, 0.5, 0.0, 0.0), n=100)
    assert bare.nu[0] == pytest.approx(1.0 / p.m, rel=1e-9)


def test_closing_one_simulator_leaves_the_other_intact():
    a = cse1.Simulator()
    b = cse1.Simulator()
    a.step(tau=TAU_A, n=500)
    b.step(tau=TAU_A, n=500)
    a.close()
    with pytest.raises(ModelError, match="closed"):
        a.step()
    del a
    gc.collect()
    b.step(tau=TAU_A, n=500)
    np.testing.assert_allclose(b.eta, _ref(10.0, TAU_A).eta[-1], atol=1e-6)


def test_user_callback_is_restored_and_served():
    """A passive callback installed by other code keeps working for its own MjData."""
    calls = []
    other_model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><joint type='slide'/><geom size='.1'/></body></worldbody></mujoco>"
    )
    other_data = mujoco.MjData(other_model)
    sim = cse1.Simulator()  # created before the user's callback is installed

    def user_cb(m, d):
        calls.append(d._address)

    mujoco.set_mjcb_passive(user_cb)
    try:
        sim.step(tau=TAU_A, n=100)
        assert mujoco.get_mjcb_passive() is user_cb
        mujoco.mj_step(other_model, other_data)
        assert calls and all(c == other_data._address for c in calls)
        # the simulator still has its hydrodynamics
        np.testing.assert_allclose(sim.eta, _ref(1.0, TAU_A).eta[-1], atol=1e-8)
    finally:
        mujoco.set_mjcb_passive(None)


def test_raw_mujoco_stepping_inside_the_context_manager():
    sim = cse1.Simulator()
    sim.reset(nu=(0.3, 0.0, 0.0))
    with sim.hydrodynamics_installed():
        for _ in range(500):
            mujoco.mj_step(sim.model, sim.data)
    ref = reference.simulate(5.0, nu0=(0.3, 0, 0), dt_out=5.0)
    np.testing.assert_allclose(sim.eta, ref.eta[-1], atol=1e-8)
    assert mujoco.get_mjcb_passive() is None


def test_external_wrenches_get_the_added_mass_too():
    """qfrc_applied (joint space) and xfrc_applied (world wrench at the CG) on the hull move
    the boat exactly as the same force given as body-frame tau."""
    from cse1.physics.frames import ned_to_mujoco
    from cse1.physics.vessel import rotation

    psi = 0.6
    tau_b = np.array([0.8, -0.3, 0.0])  # a pure force at the CG: N = x_g * Y about CO
    p = VesselParams()
    tau_co = tau_b + np.array([0.0, 0.0, p.x_g * tau_b[1]])

    a = cse1.Simulator()
    a.reset(eta=(0, 0, psi), nu=(0.2, 0.05, 0.1))
    nu_dot_tau = a.acceleration(tau=tau_co)
    b = cse1.Simulator()
    b.reset(eta=(0, 0, psi), nu=(0.2, 0.05, 0.1))
    b.data.qfrc_applied[:] = rotation(psi) @ tau_co
    c = cse1.Simulator()
    c.reset(eta=(0, 0, psi), nu=(0.2, 0.05, 0.1))
    hull = mujoco.mj_name2id(c.model, mujoco.mjtObj.mjOBJ_BODY, "hull")
    c.data.xfrc_applied[hull, :3] = ned_to_mujoco(rotation(psi) @ tau_b)
    expected = cse1.physics.vessel.acceleration((0.2, 0.05, 0.1), tau_co, p)
    for sim in (a, b, c):
        nu_dot = nu_dot_tau if sim is a else sim.acceleration()
        np.testing.assert_allclose(nu_dot, expected, rtol=1e-10, atol=1e-13)
    # over a step they differ only by how the force is held: in {b}, in world joint space,
    # or at the CG, which turns with the hull
    a.step(tau=tau_co)
    b.step()
    c.step()
    np.testing.assert_allclose(b.nu, a.nu, atol=1e-6)  # O(|tau| r dt^2 / m)
    np.testing.assert_allclose(c.nu, b.nu, atol=1e-6)  # the CG (point of action) turns with the hull


def test_run_returns_consistent_time_series():
    sim = cse1.Simulator(dt=0.02)
    res = sim.run(tau_fn=lambda t, e, n: (1.0, 0.0, 0.1 * math.sin(t)), T=4.0)
    assert res.t.shape == (201,) and res.eta.shape == (201, 3) and res.nu.shape == (201, 3)
    np.testing.assert_allclose(np.diff(res.t), 0.02)
    np.testing.assert_allclose(res.tau[:-1, 2], 0.1 * np.sin(res.t[:-1]))
    assert sim.time == pytest.approx(4.0)


def test_reset_sets_state_and_time():
    sim = cse1.Simulator()
    sim.step(tau=TAU_A, n=10)
    sim.reset(eta=(1.0, 2.0, 0.5), nu=(0.1, 0.02, -0.01))
    assert sim.time == 0.0
    np.testing.assert_allclose(sim.eta, (1.0, 2.0, 0.5))
    np.testing.assert_allclose(sim.nu, (0.1, 0.02, -0.01), atol=1e-15)


# --------------------------------------------------------------------------------------------
# bad input: a clear error from cse1.errors naming the value
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, error, text",
    [
        ({"tau": (1.0, 2.0)}, ShapeError, "tau"),
        ({"tau": [[1, 2, 3]]}, ShapeError, "tau"),
        ({"tau": "abc"}, ShapeError, "tau"),
        ({"tau": (1.0, float("nan"), 0.0)}, NonFiniteError, "nan"),
        ({"u": (1.0, 2.0, 3.0, 4.0)}, ShapeError, "u"),
        ({"u": (0, 0, float("inf"), 0, 0)}, NonFiniteError, "inf"),
        ({"n": -1}, ParameterError, "-1"),
        ({"n": 1.5}, ParameterError, "1.5"),
    ],
)
def test_bad_step_input(kwargs, error, text):
    sim = cse1.Simulator()
    with pytest.raises(error, match=text):
        sim.step(**kwargs)
    assert sim.time == 0.0  # nothing happened


@pytest.mark.parametrize(
    "kwargs, error, text",
    [
        ({"eta": (0.0, float("nan"), 0.0)}, NonFiniteError, "eta"),
        ({"eta": (0.0, 0.0)}, ShapeError, "eta"),
        ({"nu": (0.0, 0.0, float("inf"))}, NonFiniteError, "nu"),
        ({"eta": (1e9, 0.0, 0.0)}, ParameterError, "1e"),
    ],
)
def test_bad_reset_input(kwargs, error, text):
    sim = cse1.Simulator()
    with pytest.raises(error, match=text):
        sim.reset(**kwargs)


@pytest.mark.parametrize("dt", [-0.01, 0.0, float("nan"), float("inf"), "0.01", 2.0])
def test_bad_dt(dt):
    with pytest.raises(ParameterError, match="dt"):
        cse1.Simulator(dt=dt)


def test_unknown_model_path():
    with pytest.raises(ModelNotFoundError, match="no_such_boat.xml"):
        cse1.Simulator(model="/tmp/no_such_boat.xml")


def test_model_without_the_boat():
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>")
    with pytest.raises(ModelError, match="north"):
        cse1.Simulator(model=m)


def test_broken_mjcf(tmp_path):
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelError, match="broken.xml"):
        cse1.Simulator(model=bad)


def test_unknown_integrator():
    with pytest.raises(ParameterError, match="RK45"):
        cse1.Simulator(integrator="RK45")


def test_diverging_state_raises():
    sim = cse1.Simulator()
    with pytest.raises(SimulationDivergedError, match="diverged"):
        sim.step(tau=(1e7, 0.0, 0.0), n=200)


def test_bad_run_duration():
    sim = cse1.Simulator()
    with pytest.raises(ParameterError, match="-3"):
        sim.run(T=-3.0)


@pytest.mark.parametrize(
    "changes, text",
    [
        ({"m": -1.0}, "m"),
        ({"I_z": 0.0}, "I_z"),
        ({"X_u": float("nan")}, "X_u"),
        ({"Y_vdot": 100.0}, "positive definite"),
        ({"Y_rdot": -0.5}, "symmetric"),
        ({"m": "heavy"}, "heavy"),
    ],
)
def test_bad_vessel_params(changes, text):
    with pytest.raises((ParameterError, NonFiniteError), match=text):
        VesselParams(**changes)


def test_all_errors_are_cse1_errors():
    for err in (ModelError, ModelNotFoundError, NonFiniteError, ParameterError, ShapeError, SimulationDivergedError):
        assert issubclass(err, Cse1Error)
