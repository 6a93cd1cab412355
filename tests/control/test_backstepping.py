"""The backstepping maneuvering controller (5.3, App. B) on the control design model (3.2.1).

Truth is independent of cse1's path generator: analytic paths (straight lines in the four
compass directions, a circle) written here, and the closed loop integrated by scipy's
solve_ivp. Asserted: z1, z2 -> 0 and s_dot -> v_d (the geometric and dynamic tasks of
(2.2.7)-(2.2.8)), the Lyapunov function V2 never increases (B.6b), the terms of App. B against
finite differences, and clear errors on bad input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cse1.control.backstepping import (
    BacksteppingGains,
    DesignModel,
    ManeuveringController,
    backstepping_law,
)
from cse1.errors import ParameterError, ShapeError
from cse1.physics.frames import wrap_angle

MODEL = DesignModel.from_vessel()
GAINS = BacksteppingGains()
U_D = 0.2  # desired speed along the path [m/s]


class Line:
    """eta_d(s) = p0 + s (cos chi, sin chi), psi_d = chi (s in metres)."""

    def __init__(self, chi: float, p0=(0.0, 0.0)):
        self.chi, self.p0 = chi, np.asarray(p0, float)

    def eta_d(self, s):
        return np.array([self.p0[0] + s * math.cos(self.chi), self.p0[1] + s * math.sin(self.chi), self.chi])

    def eta_d_s(self, s):
        return np.array([math.cos(self.chi), math.sin(self.chi), 0.0])

    def eta_d_s2(self, s):
        return np.zeros(3)


class Circle:
    """Starting North at the origin, turning to starboard (East) on radius R: psi_d = s."""

    def __init__(self, R: float):
        self.R = R

    def eta_d(self, s):
        return np.array([self.R * math.sin(s), self.R * (1 - math.cos(s)), s])

    def eta_d_s(self, s):
        return np.array([self.R * math.cos(s), self.R * math.sin(s), 1.0])

    def eta_d_s2(self, s):
        return np.array([-self.R * math.sin(s), self.R * math.cos(s), 0.0])


def speed_for(path):
    """v_d = U_D / |p_d^s| (constant for these paths)."""
    def speed(s, t):
        ps = path.eta_d_s(s)[:2]
        return U_D / float(np.hypot(*ps)), 0.0, 0.0
    return speed


def closed_loop(path, eta0, nu0, s0, T, b=(0.0, 0.0, 0.0), b_hat=None, gains=GAINS, model=MODEL):
    """Integrate (3.2.1) with tau from backstepping_law, s from (5.3.3)."""
    b = np.asarray(b, float)
    b_hat = b if b_hat is None else np.asarray(b_hat, float)
    speed = speed_for(path)

    def law(t, x):
        eta, nu, s = x[:3], x[3:6], x[6]
        vd, vds, vdt = speed(s, t)
        return backstepping_law(eta, nu, path.eta_d(s), path.eta_d_s(s), path.eta_d_s2(s), vd, vds, vdt, b_hat,
                                model=model, gains=gains)

    def rhs(t, x):
        eta, nu = x[:3], x[3:6]
        out = law(t, x)
        c, s_ = math.cos(eta[2]), math.sin(eta[2])
        eta_dot = np.array([c * nu[0] - s_ * nu[1], s_ * nu[0] + c * nu[1], nu[2]])
        return np.concatenate([eta_dot, model.nu_dot(nu, out.tau, b, eta[2]), [out.s_dot]])

    x0 = np.concatenate([eta0, nu0, [s0]])
    sol = solve_ivp(rhs, (0.0, T), x0, method="DOP853", rtol=1e-9, atol=1e-11, dense_output=True,
                    t_eval=np.linspace(0.0, T, 401))
    assert sol.success
    outs = [law(t, x) for t, x in zip(sol.t, sol.y.T)]
    return sol, outs


@pytest.mark.parametrize("chi, name", [(0.0, "North"), (math.pi / 2, "East"), (math.pi, "South"), (-math.pi / 2, "West")])
def test_straight_line_in_every_direction_converges(chi, name):
    path = Line(chi)
    # start 2 m to the path's port side, 1 m back, heading 40 deg off, at rest
    port = np.array([-math.sin(chi), math.cos(chi)]) * -1.0
    p0 = 2.0 * port - 1.0 * np.array([math.cos(chi), math.sin(chi)])
    sol, outs = closed_loop(path, np.array([p0[0], p0[1], chi + 0.7]), np.zeros(3), 0.0, 120.0)
    z1 = np.array([o.z1 for o in outs])
    z2 = np.array([o.z2 for o in outs])
    assert np.linalg.norm(z1[0]) > 1.0
    assert np.linalg.norm(z1[-1]) < 1e-3 and np.linalg.norm(z2[-1]) < 1e-3, name
    # the dynamic task: s_dot -> v_d = U_D (|p_d^s| = 1), so the boat moves along the line at U_D
    assert outs[-1].s_dot == pytest.approx(U_D, abs=1e-4)
    eta_end = sol.y[:3, -1]
    assert abs(wrap_angle(eta_end[2] - chi)) < 1e-3
    # it really travels in the named direction (catches a North/East mix-up)
    d = eta_end[:2] - p0
    assert d @ np.array([math.cos(chi), math.sin(chi)]) > 0.8 * U_D * 120.0


def test_circle_with_a_known_bias_converges_and_V2_never_increases():
    path = Circle(4.0)
    b = np.array([0.3, 0.1, 0.02])  # the thesis' bias (6.5.1), N, N, N m in {n}
    sol, outs = closed_loop(path, np.array([-1.0, 1.0, 0.3]), np.array([0.1, 0.0, 0.0]), 0.0, 150.0, b=b)
    z1 = np.array([o.z1 for o in outs])
    z2 = np.array([o.z2 for o in outs])
    M = MODEL.M
    V2 = 0.5 * np.einsum("ij,ij->i", z1, z1) + 0.5 * np.einsum("ij,jk,ik->i", z2, M, z2)
    assert np.all(np.diff(V2) <= 1e-9 * max(1.0, V2[0]))
    assert np.linalg.norm(z1[-1]) < 1e-3 and np.linalg.norm(z2[-1]) < 1e-3
    assert outs[-1].s_dot == pytest.approx(U_D / 4.0, abs=1e-5)


def test_bias_estimate_error_leaves_an_offset():
    """With b_hat != b the equilibrium shifts (the law cancels only R^T b_hat): the observer matters."""
    path = Line(0.0)
    sol, outs = closed_loop(path, np.zeros(3), np.zeros(3), 0.0, 150.0, b=(0.0, 0.5, 0.0), b_hat=(0.0, 0.0, 0.0))
    assert np.linalg.norm(outs[-1].z1) > 1e-3


def test_update_law_pure_tracking_and_gradient():
    """(5.3.3): mu = 0 gives s_dot = v_d; mu > 0 moves s towards the closest point."""
    path = Line(0.0)
    eta = np.array([3.0, 0.0, 0.0])  # 3 m ahead of eta_d(0) along the path
    out0 = backstepping_law(eta, np.zeros(3), path.eta_d(0), path.eta_d_s(0), path.eta_d_s2(0), 0.2,
                            model=MODEL, gains=BacksteppingGains(mu=0.0))
    assert out0.s_dot == pytest.approx(0.2) and out0.omega == 0.0
    out1 = backstepping_law(eta, np.zeros(3), path.eta_d(0), path.eta_d_s(0), path.eta_d_s2(0), 0.2,
                            model=MODEL, gains=BacksteppingGains(mu=0.5))
    # V1^s = -eta_d^s . (eta - eta_d) = -3; s_dot = v_d + mu * 3 / |eta_d^s| = 0.2 + 1.5
    assert out1.V1_s == pytest.approx(-3.0)
    assert out1.s_dot == pytest.approx(0.2 + 1.5)
    assert out1.omega * out1.V1_s <= 0  # rho omega <= 0 (5.3.6)


def test_alpha1_dot_matches_finite_differences_along_a_trajectory():
    """(B.3b) is the time derivative of (B.3a) along the closed loop."""
    path = Circle(3.0)
    sol, _ = closed_loop(path, np.array([0.5, -0.5, 0.2]), np.array([0.05, 0.02, 0.01]), 0.0, 20.0)
    speed = speed_for(path)

    def alpha(t):
        x = sol.sol(t)
        eta, nu, s = x[:3], x[3:6], x[6]
        vd, vds, vdt = speed(s, t)
        return backstepping_law(eta, nu, path.eta_d(s), path.eta_d_s(s), path.eta_d_s2(s), vd, vds, vdt,
                                model=MODEL, gains=GAINS)

    for t in (2.0, 7.0, 13.0):
        h = 1e-4
        fd = (alpha(t + h).alpha1 - alpha(t - h).alpha1) / (2 * h)
        np.testing.assert_allclose(alpha(t).alpha1_dot, fd, rtol=1e-5, atol=1e-8)


def test_heading_error_is_wrapped():
    path = Line(math.pi)
    eta = np.array([0.0, 0.0, -math.pi + 0.1])  # 0.1 rad from the path heading pi, not 2 pi - 0.1
    out = backstepping_law(eta, np.zeros(3), path.eta_d(0), path.eta_d_s(0), path.eta_d_s2(0), 0.2,
                           model=MODEL, gains=GAINS)
    assert out.z1[2] == pytest.approx(0.1)


def test_controller_class_advances_s_and_respects_s_max():
    path = Line(0.0)
    ctl = ManeuveringController(path, speed_for(path), s0=0.0, s_max=0.5)
    for k in range(100):
        ctl.update(np.array([ctl.s, 0.0, 0.0]), np.array([0.2, 0.0, 0.0]), t=0.01 * k, dt=0.01)
    assert ctl.s == pytest.approx(0.2, rel=1e-6)  # 1 s at 0.2 m/s on a unit-speed path
    for k in range(1000):
        ctl.update(np.array([ctl.s, 0.0, 0.0]), np.array([0.2, 0.0, 0.0]), t=1.0 + 0.01 * k, dt=0.01)
    assert ctl.s == 0.5


def test_bad_inputs():
    path = Line(0.0)
    with pytest.raises(ShapeError, match="eta"):
        backstepping_law((0, 0), np.zeros(3), path.eta_d(0), path.eta_d_s(0), path.eta_d_s2(0), 0.2,
                         model=MODEL, gains=GAINS)
    with pytest.raises(ParameterError, match="finite"):
        backstepping_law((0, math.nan, 0), np.zeros(3), path.eta_d(0), path.eta_d_s(0), path.eta_d_s2(0), 0.2,
                         model=MODEL, gains=GAINS)
    with pytest.raises(ParameterError, match="tangent"):
        backstepping_law(np.zeros(3), np.zeros(3), path.eta_d(0), np.zeros(3), np.zeros(3), 0.2,
                         model=MODEL, gains=GAINS)
    with pytest.raises(ParameterError, match="positive definite"):
        BacksteppingGains(K1=(1.0, -1.0, 1.0))
    with pytest.raises(ParameterError, match="symmetric"):
        BacksteppingGains(K2=[[1, 2, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ParameterError, match="K2"):
        ManeuveringController(path, speed_for(path), gains=BacksteppingGains(K2=np.full(3, 1e-3)),
                              model=DesignModel(np.eye(3), np.diag([-1.0, -1.0, -1.0])))
    with pytest.raises(ParameterError, match="eta_d"):
        ManeuveringController(object(), speed_for(path))
