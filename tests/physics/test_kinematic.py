"""Tests of cse1.physics.kinematic: the kinematic vessel (2.1.2) with its heading and speed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cse1.errors import NonFiniteError, NonFiniteParameterError, ParameterError, ShapeError
from cse1.guidance.hybrid_astar import R_MIN, HybridAStarParams
from cse1.physics.kinematic import DEFAULT_TURN_RADIUS, KinematicParams, KinematicRun, KinematicVessel


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


# -- parameters ----------------------------------------------------------------------------------
def test_default_parameters():
    p = KinematicParams()
    assert p.turn_radius == HybridAStarParams().turn_radius == DEFAULT_TURN_RADIUS
    assert p.turn_radius == pytest.approx(1.5 * 1.105 / 0.7) == pytest.approx(R_MIN / 0.7)
    assert p.heading_gain == 1.0 and p.speed_time_constant == 1.0
    with pytest.raises(AttributeError):
        p.turn_radius = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        ({"turn_radius": 0.0}, ParameterError, "turn_radius"),
        ({"turn_radius": -1.0}, ParameterError, "-1.0"),
        ({"turn_radius": float("nan")}, NonFiniteParameterError, "turn_radius"),
        ({"heading_gain": 0.0}, ParameterError, "heading_gain"),
        ({"heading_gain": float("inf")}, NonFiniteParameterError, "heading_gain"),
        ({"speed_time_constant": -0.5}, ParameterError, "-0.5"),
        ({"speed_time_constant": "1"}, ParameterError, "'1'"),
        ({"heading_gain": True}, ParameterError, "True"),
    ],
)
def test_params_reject_bad_values(kwargs, exc, text):
    with pytest.raises(exc, match=text):
        KinematicParams(**kwargs)


@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        ({"eta0": (0.0, 0.0)}, ShapeError, "shape"),
        ({"eta0": (0.0, 0.0, 0.0, 0.0)}, ShapeError, "shape"),
        ({"eta0": "north"}, ShapeError, "north"),
        ({"eta0": (0.0, float("nan"), 0.0)}, NonFiniteError, "eta"),
        ({"dt": 0.0}, ParameterError, "dt"),
        ({"dt": -0.01}, ParameterError, "dt"),
        ({"dt": float("nan")}, NonFiniteParameterError, "dt"),
        ({"dt": 2.0}, ParameterError, "overshoot"),  # k_psi dt = 2 > 1
        ({"u0": -0.1}, ParameterError, "-0.1"),
        ({"params": HybridAStarParams()}, ParameterError, "KinematicParams"),
    ],
)
def test_vessel_rejects_bad_construction(kwargs, exc, text):
    with pytest.raises(exc, match=text):
        KinematicVessel(**kwargs)


@pytest.mark.parametrize(
    "args, exc, text",
    [
        ((float("nan"), 0.2), NonFiniteParameterError, "psi_d"),
        ((0.0, float("inf")), NonFiniteParameterError, "u_d"),
        ((0.0, -0.2), ParameterError, "u_d"),
        (("0", 0.2), ParameterError, "psi_d"),
        ((0.0, 0.2, -1), ParameterError, "n"),
        ((0.0, 0.2, 1.5), ParameterError, "1.5"),
        ((0.0, 0.2, True), ParameterError, "True"),
    ],
)
def test_step_rejects_bad_commands_and_leaves_state(args, exc, text):
    v = KinematicVessel((1.0, 2.0, 0.3), u0=0.1)
    before = (v.eta.copy(), v.nu.copy(), v.time)
    with pytest.raises(exc, match=text):
        v.step(*args)
    assert np.array_equal(v.eta, before[0]) and np.array_equal(v.nu, before[1]) and v.time == before[2]


# -- exactness -----------------------------------------------------------------------------------
def _truth(eta0, u0, psi_d_fn, u_d_fn, dt, nsteps, params: KinematicParams):
    """(2.1.2) with u_dot = (u_d - u)/T_u, r held per step by the same law, integrated by DOP853."""
    x, y, psi, u = *eta0, u0
    T = params.speed_time_constant
    out = [(x, y, psi, u)]
    for k in range(nsteps):
        t = k * dt
        psi_d, u_d = psi_d_fn(t), u_d_fn(t)
        if T == 0:
            u = u_end = u_d
        else:
            u_end = u_d + (u - u_d) * math.exp(-dt / T)
        r_max = min(u, u_end) / params.turn_radius
        r = max(-r_max, min(r_max, params.heading_gain * _wrap(psi_d - psi)))

        def f(_t, s, r=r, u_d=u_d):
            du = 0.0 if T == 0 else (u_d - s[3]) / T
            return [s[3] * math.cos(s[2]), s[3] * math.sin(s[2]), r, du]

        sol = solve_ivp(f, (0.0, dt), [x, y, psi, u], method="DOP853", rtol=1e-13, atol=1e-15)
        x, y, psi, u = sol.y[:, -1]
        if T == 0:
            u = u_d
        out.append((x, y, psi, u))
    return np.array(out)


@pytest.mark.parametrize("T_u", [1.0, 0.0, 7.0])
def test_exact_step_matches_solve_ivp(T_u):
    params = KinematicParams(speed_time_constant=T_u, heading_gain=1.5)
    dt, nsteps = 0.05, 400

    def psi_d_fn(t):  # swings across +-pi, so the wrap and both limits are exercised
        return 3.0 * math.sin(0.35 * t) + 0.5

    def u_d_fn(t):
        return 0.2 + 0.15 * math.sin(0.7 * t)

    eta0, u0 = (1.0, -2.0, 2.9), 0.05
    truth = _truth(eta0, u0, psi_d_fn, u_d_fn, dt, nsteps, params)
    v = KinematicVessel(eta0, dt=dt, params=params, u0=u0)
    got = [(*v.eta, v.speed)]
    saturated = 0
    for k in range(nsteps):
        v.step(psi_d_fn(k * dt), u_d_fn(k * dt))
        got.append((*v.eta, v.speed))
        saturated += abs(abs(v.nu[2]) - v.r_max) < 1e-12 or abs(v.nu[2]) > 0.99 * v.r_max
    got = np.array(got)
    assert saturated > 20  # the rate limit was active in a good part of the run
    assert np.max(np.abs(got - truth)) < 1e-9
    assert v.time == pytest.approx(nsteps * dt, abs=1e-12)


def test_full_circle_command_flies_the_minimum_radius():
    U = 0.2
    p = KinematicParams(speed_time_constant=0.0)
    v = KinematicVessel((0.0, 0.0, 0.0), params=p, u0=U)
    pts = [v.eta[:2].copy()]
    for _ in range(10_000):  # 100 s: more than one full circle (2 pi R / U = 74 s)
        v.step(v.pose[2] + 2.0, U)  # always 2 rad to starboard: the rate limit U / R is active
        pts.append(v.eta[:2].copy())
    pts = np.array(pts)
    assert v.nu[2] == pytest.approx(U / p.turn_radius, rel=1e-12)
    # starting North and turning to starboard: the centre is R to the East
    centre = np.array([0.0, p.turn_radius])
    radius = np.hypot(*(pts - centre).T)
    assert np.max(np.abs(radius - p.turn_radius)) < 1e-9
    assert v.pose[2] > 2 * math.pi  # turned more than once; psi is continuous
    # a least-squares circle through the points has the same radius (independent of the centre)
    A = np.c_[2 * pts, np.ones(len(pts))]
    (cx, cy, c0), *_ = np.linalg.lstsq(A, (pts**2).sum(axis=1), rcond=None)
    assert math.sqrt(c0 + cx**2 + cy**2) == pytest.approx(p.turn_radius, rel=1e-9)


def _menger_curvature(a, b, c):
    ab, bc, ca = np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T)
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    return 2 * np.abs(cross) / (ab * bc * ca)


def test_turn_radius_never_below_the_minimum_under_random_commands():
    rng = np.random.default_rng(3)
    p = KinematicParams(turn_radius=1.7, heading_gain=5.0, speed_time_constant=0.8)
    v = KinematicVessel((0.0, 0.0, 0.0), dt=0.02, params=p, u0=0.1)
    pts, rates, speeds = [v.eta[:2].copy()], [], [v.speed]
    for _ in range(500):
        psi_d, u_d = rng.uniform(-4, 4), rng.uniform(0.0, 0.4)
        for _ in range(10):
            v.step(psi_d, u_d)
            pts.append(v.eta[:2].copy())
            rates.append(v.nu[2])
            speeds.append(v.speed)
    pts, rates, speeds = np.array(pts), np.array(rates), np.array(speeds)
    # |r| never above min(u at start, u at end of the step) / R
    assert np.all(np.abs(rates) <= np.minimum(speeds[:-1], speeds[1:]) / p.turn_radius * (1 + 1e-12))
    assert np.max(np.abs(rates) * p.turn_radius / np.maximum(speeds[1:], 1e-12)) > 0.99  # limit reached
    # the track itself: circles through consecutive points are never tighter than R
    moving = np.hypot(*np.diff(pts, axis=0).T) > 1e-6
    ok = moving[:-1] & moving[1:]
    kappa = _menger_curvature(pts[:-2][ok], pts[1:-1][ok], pts[2:][ok])
    assert kappa.max() <= (1 + 1e-6) / p.turn_radius
    assert kappa.max() > 0.95 / p.turn_radius


def test_zero_speed_means_no_motion_and_no_turning():
    v = KinematicVessel((3.0, -4.0, 1.0), u0=0.0)
    v.step(psi_d=-2.0, u_d=0.0, n=1000)
    assert np.array_equal(v.eta, [3.0, -4.0, 1.0])
    assert np.array_equal(v.nu, [0.0, 0.0, 0.0])
    assert v.time == pytest.approx(10.0)
    # also with an instantaneous speed loop
    w = KinematicVessel((3.0, -4.0, 1.0), params=KinematicParams(speed_time_constant=0.0), u0=0.3)
    w.step(-2.0, 0.0, 500)
    assert np.array_equal(w.eta, [3.0, -4.0, 1.0])


def test_surge_lag_on_a_straight_line_is_exact():
    T, u_d, psi = 1.3, 0.25, 0.7
    v = KinematicVessel((1.0, 2.0, psi), params=KinematicParams(speed_time_constant=T), u0=0.05)
    for n in (1, 37, 262, 700):  # chunking does not matter
        v.step(psi, u_d, n)
    t = v.time
    assert t == pytest.approx(10.0)
    dist = u_d * t + (0.05 - u_d) * T * (1 - math.exp(-t / T))
    assert v.eta[0] == pytest.approx(1.0 + dist * math.cos(psi), abs=1e-12)
    assert v.eta[1] == pytest.approx(2.0 + dist * math.sin(psi), abs=1e-12)
    assert v.eta[2] == psi
    assert v.speed == pytest.approx(u_d + (0.05 - u_d) * math.exp(-t / T), abs=1e-14)


def test_instantaneous_speed_and_deadbeat_heading():
    p = KinematicParams(speed_time_constant=0.0, heading_gain=100.0, turn_radius=0.005)
    v = KinematicVessel((0.0, 0.0, 0.0), dt=0.01, params=p, u0=0.0)
    v.step(0.4, 0.3)  # k dt = 1 and the limit U/R = 60 rad/s is above 40 rad/s: one step reaches psi_d
    assert v.speed == 0.3
    assert v.eta[2] == pytest.approx(0.4, abs=1e-15)
    assert v.nu[2] == pytest.approx(40.0)
    # the chord of the arc of 0.4 rad at 0.3 m/s over 0.01 s, along the mid heading 0.2 rad
    chord = 0.3 * 0.01 * math.sin(0.2) / 0.2
    assert v.eta[:2] == pytest.approx([chord * math.cos(0.2), chord * math.sin(0.2)], abs=1e-15)


def test_heading_tracking_turns_the_short_way_through_pi():
    v = KinematicVessel((0.0, 0.0, 3.0), u0=0.2)
    psis = []
    for _ in range(6000):
        v.step(-3.0, 0.2)
        psis.append(v.eta[2])
    psis = np.array(psis)
    assert np.all(np.diff(psis) >= 0)  # always turning to starboard, across +pi
    assert psis[-1] == pytest.approx(2 * math.pi - 3.0, abs=1e-9)  # continuous, not wrapped
    assert _wrap(psis[-1]) == pytest.approx(-3.0, abs=1e-9)


def test_heading_error_decays_with_the_gain_when_not_rate_limited():
    k, dt = 0.8, 0.01
    v = KinematicVessel(
        (0.0, 0.0, 0.0), dt=dt, params=KinematicParams(heading_gain=k, speed_time_constant=0.0), u0=0.2
    )
    v.step(0.02, 0.2)  # 0.8 * 0.02 = 0.016 < r_max = 0.084: linear
    errs = []
    for _ in range(200):
        v.step(0.02, 0.2)
        errs.append(0.02 - v.eta[2])
    ratios = np.array(errs[1:]) / np.array(errs[:-1])
    assert ratios == pytest.approx(1 - k * dt, rel=1e-9)


def test_reset_time_and_properties():
    v = KinematicVessel((1.0, 2.0, 0.5), dt=0.02, u0=0.1)
    assert v.dt == 0.02 and v.time == 0.0
    assert np.array_equal(v.eta, [1.0, 2.0, 0.5]) and np.array_equal(v.nu, [0.1, 0.0, 0.0])
    assert v.pose == (1.0, 2.0, 0.5) and v.speed == 0.1
    assert v.r_max == pytest.approx(0.1 / DEFAULT_TURN_RADIUS)
    v.step(1.0, 0.2, 50)
    assert v.time == pytest.approx(1.0) and not np.array_equal(v.eta, [1.0, 2.0, 0.5])
    e = v.eta
    e[0] = 99.0  # a copy: the state is not changed
    assert v.eta[0] != 99.0
    v.reset((5.0, 6.0, -1.0), u=0.3)
    assert v.time == 0.0 and np.array_equal(v.eta, [5.0, 6.0, -1.0]) and np.array_equal(v.nu, [0.3, 0.0, 0.0])
    with pytest.raises(ShapeError):
        v.reset((1.0, 2.0))
    with pytest.raises(ParameterError):
        v.reset((1.0, 2.0, 0.0), u=-1.0)


def test_run_logs_the_same_as_stepping():
    def cmd(t, eta, nu):
        return 0.5 * math.sin(t), 0.2

    a = KinematicVessel((0.0, 0.0, 0.0), u0=0.1)
    res = a.run(cmd, T=5.0)
    assert isinstance(res, KinematicRun)
    assert res.t.shape == (501,) and res.eta.shape == (501, 3) and res.nu.shape == (501, 3)
    assert res.t[-1] == pytest.approx(5.0)
    b = KinematicVessel((0.0, 0.0, 0.0), u0=0.1)
    for k in range(500):
        assert np.array_equal(res.eta[k], b.eta)
        b.step(*cmd(k * 0.01, None, None))
    assert np.array_equal(res.eta[-1], b.eta) and np.array_equal(a.eta, b.eta)
    assert res.psi_d[3] == pytest.approx(0.5 * math.sin(0.03)) and np.all(res.u_d == 0.2)
    with pytest.raises(ParameterError):
        a.run(cmd, T=-1.0)
    with pytest.raises(ShapeError):
        a.run(lambda t, eta, nu: 0.3, T=0.1)
