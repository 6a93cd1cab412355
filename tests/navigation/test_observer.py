"""The passive observer (5.1) and the GNSS/compass measurements (6.5.1).

Truth: the gain conditions by hand for diagonal gains; the design model (3.2.1) itself as the
plant (integrated here), where the observer must converge exactly, bias included; and the
MuJoCo boat with noise and the thesis' bias sailing North, East, South and West (the thesis'
surge/sway estimates came out mirrored, 6.5.1 — a heading-dependent sign slip fails here).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cse1.control.autopilot import HeadingSpeedAutopilot
from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.navigation.observer import (
    GNSSCompass,
    ObserverGains,
    PassiveObserver,
    gain_conditions,
    observer_model,
)
from cse1.physics.design_model import DesignModel
from cse1.physics.frames import wrap_angle
from cse1.physics.sim import Simulator

B_THESIS = np.array([0.3, 0.1, 0.02])  # 6.5.1 [N, N, N m] in {n}
HEADINGS = [0.0, math.pi / 2, math.pi, -math.pi / 2]


def test_thesis_gains_violate_condition_4_and_table_a2_damping_condition_1():
    c = gain_conditions(ObserverGains.thesis(), DesignModel.from_vessel().D)
    assert c["L1, L2, L3 symmetric positive definite"] and c["L1 L3 = L3 L1"]
    # diagonal gains: both conditions read l1 l2 > l3; 1 * 0.1 = 0.1 (surge, sway), 1 * 0.02 < 0.05 (yaw)
    assert not c["L1 L2 + L2 L1 - 2 L3 > 0"] and not c["L3^-1 L1 - L2^-1 > 0"]
    assert not c["D + D^T >= 0"]


def test_default_gains_and_observer_model_satisfy_every_condition():
    g = ObserverGains()
    l1, l2, l3 = (np.diag(L) for L in (g.L1, g.L2, g.L3))
    assert np.all(l1 * l2 > l3)  # the hand condition for diagonal gains
    assert all(gain_conditions(g, observer_model().D).values())


def test_condition_checks_can_fail_each_way():
    # L1 and L3 that do not commute
    L1 = np.array([[1.0, 0.3, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 1.0]])
    c = gain_conditions(ObserverGains(L1, np.eye(3), np.diag([0.1, 0.2, 0.3])))
    assert not c["L1 L3 = L3 L1"]
    # l1 l2 just above / at l3
    assert gain_conditions(ObserverGains(np.eye(3), np.eye(3), 0.999 * np.eye(3)))["L1 L2 + L2 L1 - 2 L3 > 0"]
    assert not gain_conditions(ObserverGains(np.eye(3), np.eye(3), np.eye(3)))["L1 L2 + L2 L1 - 2 L3 > 0"]
    assert not gain_conditions(ObserverGains(-np.eye(3), np.eye(3), np.eye(3)))["L1, L2, L3 symmetric positive definite"]
    with pytest.raises(ParameterError, match="stability conditions"):
        PassiveObserver(gains=ObserverGains.thesis())


def test_observer_model_only_fixes_the_indefinite_part():
    D = DesignModel.from_vessel().D
    D2 = observer_model().D
    np.testing.assert_allclose(D - D.T, D2 - D2.T, atol=1e-12)  # the (workless) skew part is kept
    assert np.all(np.linalg.eigvalsh(D2 + D2.T) >= -1e-12)
    np.testing.assert_allclose(D2[0, 0], D[0, 0])  # surge untouched (decoupled)


def _design_plant_run(psi0, T=250.0, dt=0.01, dropout=None):
    """(3.2.1) with the observer's own model as the plant, a known bias and a known tau."""
    model = observer_model()
    Minv = np.linalg.inv(model.M)
    eta, nu = np.array([3.0, -2.0, psi0]), np.zeros(3)
    obs = PassiveObserver(model=model, eta0=eta + np.array([1.0, -1.0, 0.2]))
    errs = []
    for k in range(int(T / dt)):
        t = k * dt
        tau = np.array([0.6 + 0.2 * math.sin(0.05 * t), 0.1 * math.cos(0.07 * t), 0.05 * math.sin(0.03 * t)])
        y = None if dropout and dropout[0] <= t < dropout[1] else eta.copy()
        obs.update(y, tau, dt)
        c, s = math.cos(eta[2]), math.sin(eta[2])
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        nu_dot = Minv @ (-model.D @ nu + R.T @ B_THESIS + tau)
        eta = eta + dt * (R @ nu)
        nu = nu + dt * nu_dot
        e = np.concatenate([eta - obs.eta_hat, nu - obs.nu_hat, B_THESIS - obs.b_hat])
        e[2] = float(wrap_angle(e[2]))
        errs.append(e)
    return np.array(errs)


@pytest.mark.parametrize("psi0", HEADINGS)
def test_exact_convergence_on_the_design_model_with_bias(psi0):
    e = _design_plant_run(psi0)
    assert np.abs(e[0]).max() > 0.1
    assert np.abs(e[-1, :3]).max() < 1e-3 and np.abs(e[-1, 3:6]).max() < 1e-3
    assert np.abs(e[-1, 6:]).max() < 2e-3  # b_hat -> b (the thesis' bias), not a mirror of it


def test_dead_reckoning_through_a_dropout():
    e_ok = _design_plant_run(0.3, T=150.0)
    e_drop = _design_plant_run(0.3, T=150.0, dropout=(100.0, 110.0))
    k0, k1 = int(100 / 0.01), int(110 / 0.01)
    drift = np.abs(e_drop[k0:k1, :2]).max()
    assert drift < 0.05  # converged before: dead reckoning holds the estimate
    assert np.abs(e_drop[-1, :3]).max() < 2 * np.abs(e_ok[k0, :3]).max() + 1e-3  # and it recovers


@pytest.mark.parametrize("psi", HEADINGS, ids=["North", "East", "South", "West"])
def test_mujoco_boat_with_noise_and_bias_in_every_heading(psi):
    sim = Simulator()
    sim.reset(eta=(0.0, 0.0, psi))
    ap = HeadingSpeedAutopilot(sim)
    sens = GNSSCompass(seed=7)
    obs = PassiveObserver(eta0=sim.eta)
    errs = []
    for k in range(int(150 / 0.01)):
        t = sim.time
        eta, nu = sim.eta, sim.nu
        u = ap(eta, nu, psi, 0.2, 0.01)
        c, s = math.cos(eta[2]), math.sin(eta[2])
        tau_bias = np.array([c * B_THESIS[0] + s * B_THESIS[1], -s * B_THESIS[0] + c * B_THESIS[1], B_THESIS[2]])
        obs.update(sens.measure(t, eta), sim.thrust_matrix @ u, 0.01)
        sim.step(tau=tau_bias, u=u)
        if t > 100:
            e = np.concatenate([sim.eta - obs.eta_hat, sim.nu - obs.nu_hat, B_THESIS - obs.b_hat])
            e[2] = float(wrap_angle(e[2]))
            errs.append(np.abs(e))
    errs = np.array(errs)
    # after 100 s: position within 0.1 m, heading within 1 deg, velocities within 0.03 m/s, 0.01 rad/s
    assert errs[:, :2].max() < 0.1 and errs[:, 2].max() < math.radians(1.0)
    assert errs[:, 3:5].max() < 0.03 and errs[:, 5].max() < 0.01
    # the bias estimate lumps the thesis' bias with the model's linear-damping error (5.1: b_hat
    # is "nonphysical"): within 0.1 N of b in surge and sway
    assert errs[:, 6:8].mean(axis=0).max() < 0.1


def test_gnss_compass_noise_rate_and_dropouts():
    sens = GNSSCompass(sigma_position=0.2, sigma_heading=math.radians(0.5), rate=10.0, dropouts=((5.0, 6.0),), seed=3)
    ys, ts = [], []
    for k in range(2000):
        t = 0.01 * k
        y = sens.measure(t, (1.0, 2.0, 0.5))
        if y is not None:
            ys.append(y)
            ts.append(t)
    ys = np.array(ys)
    assert len(ys) == 190  # 10 Hz for 20 s, minus the 1 s dropout
    assert not any(5.0 <= t < 6.0 for t in ts)
    assert np.std(ys[:, 0]) == pytest.approx(0.2, rel=0.15) and np.std(ys[:, 2]) == pytest.approx(math.radians(0.5), rel=0.15)
    again = GNSSCompass(rate=10.0, dropouts=((5.0, 6.0),), seed=3)
    assert np.array_equal(again.measure(0.0, (1.0, 2.0, 0.5)), ys[0])


def test_bad_inputs():
    obs = PassiveObserver()
    with pytest.raises(ShapeError):
        obs.update((0.0, 0.0), np.zeros(3), 0.01)
    with pytest.raises(NonFiniteError):
        obs.update((0.0, math.nan, 0.0), np.zeros(3), 0.01)
    with pytest.raises(ParameterError):
        obs.update(None, np.zeros(3), -0.01)
    with pytest.raises(ShapeError):
        ObserverGains(L1=np.eye(2))
    with pytest.raises(ParameterError):
        GNSSCompass(rate=0.0)
