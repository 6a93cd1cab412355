"""The full GNC loop on MuJoCo: planner -> Bézier -> backstepping on the observer's estimates
(noise and the thesis' bias) -> allocation -> thrusters -> sensors -> observer.

Asserted on the thesis' 6.5 scenario (``gnc_crossing``: static obstacles and the give-way TS)
with both generators, and on the static evaluation map: the target is reached, the TS is
passed astern with the give-way safe distance after an alteration to starboard, the deviation
(6.5.2) beats the thesis' 0.065 m / 0.21 m (Table 6.5.2, whose path derivatives were mirrored),
the observer tracks the truth, b_hat finds the bias, tau stays within the thrusters' reach;
the log is checked against independent recomputation (the path at the logged s, the thrust
matrix, the measurement pattern); dead reckoning in a dropout.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from cse1.errors import ParameterError
from cse1.navigation.observer import ObserverGains
from cse1.physics.frames import wrap_angle
from cse1.physics.vessel import LENGTH
from cse1.systems.gnc import GNCParams, compare_generators, deviation_kpis, run_gnc

L = LENGTH


@functools.lru_cache(maxsize=None)
def _crossing():
    return compare_generators("gnc_crossing", ("pragmatic", "optimal"))


@functools.lru_cache(maxsize=None)
def _run(name):
    return run_gnc(name)


def _hull_touches_obstacle(log, every: int = 5):
    """The first time [s] CSEI's hull outline (plots.hull_polygon, edges sampled every ~2 cm)
    is inside an obstructed cell, or None."""
    from cse1.viz.plots import hull_polygon

    sc = log.scenario
    dX, dY = sc.cell
    w = np.linspace(0.0, 1.0, 40)[:, None]
    for k in range(0, len(log.t), every):
        poly = hull_polygon(log.eta[k])
        pts = np.vstack([a + w * (b - a) for a, b in zip(poly[:-1], poly[1:])])
        i, j = np.floor(pts[:, 0] / dX).astype(int), np.floor(pts[:, 1] / dY).astype(int)
        ok = (i >= 0) & (i < sc.obstacles.shape[0]) & (j >= 0) & (j < sc.obstacles.shape[1])
        if sc.obstacles[i[ok], j[ok]].any():
            return float(log.t[k])
    return None


@pytest.mark.parametrize("generator", ["pragmatic", "optimal"])
def test_gnc_crossing_end_to_end(generator):
    log = _crossing()[generator]
    k = log.kpis()
    sc = log.scenario
    assert k["reached"], log.summary()
    assert k["collisions"] == [] and not k["trapped"], log.summary()
    assert min(k["min_distance"]) >= sc.safe_distance == pytest.approx(5 * L), log.summary()
    assert "GW" in set(log.rules[:, 0])
    # Rule 15: the OS crosses the TS's track only astern of it
    crossings = log.run.track_crossings(0, within=math.inf)
    assert crossings and all(x_t < 0 for _, x_t in crossings), crossings
    # Fig. 6.5.3: "as the OS detects the moving object on its starboard side, the course is
    # altered to starboard": the first heading change of more than 5 deg after detection
    k0 = int(np.flatnonzero(log.rules[:, 0] == "GW")[0])
    dpsi = wrap_angle(log.eta[k0:, 2] - log.eta[k0, 2])
    first = int(np.flatnonzero(np.abs(dpsi) > math.radians(5))[0])
    assert dpsi[first] > 0, "the first alteration after detecting the GW ship is to port"
    # static obstacles: the hull outline never touches an obstructed cell
    assert _hull_touches_obstacle(log) is None
    # Table 6.5.2: the deviation (6.5.2) from the desired position beats the thesis'
    assert k["mean_deviation"] < 0.065 and k["max_deviation"] < 0.21, log.summary()
    # the observer on noisy measurements with the 6.5.1 bias
    ob = k["observer"]
    assert ob["position_rms"] < 0.05 and ob["heading_rms"] < math.radians(0.5), ob
    assert max(abs(v) for v in ob["bias_error_final"][:2]) < 0.1, ob
    # the thrusters reach the commanded tau (almost) always
    assert k["thrusters"]["infeasible_fraction"] < 0.01, k["thrusters"]


def test_generators_compare_as_in_table_6_5_2():
    logs = _crossing()
    p, o = (logs[g].kpis() for g in ("pragmatic", "optimal"))
    # the thesis' findings: on the same waypoints the optimal (brute-force) path is shorter
    # and more curved (the first path of each run: both start from the same first plan); both
    # stay below kappa_max = 3 (Table 6.5.1); the distance sailed is near the thesis' 59.4 /
    # 59.3 m (the give-way turn is a heading leg, not a generated path, so the followed path
    # alone is shorter than the track by about that leg)
    first = {g: logs[g].paths[0][1] for g in ("pragmatic", "optimal")}
    np.testing.assert_allclose(first["pragmatic"].waypoints, first["optimal"].waypoints)
    assert first["optimal"].length() < first["pragmatic"].length()
    # (the curvature on the first paths: later ones include the heading legs' turns on R_MIN,
    # the same for both generators)
    kmax = {g: float(np.max(np.abs(first[g].curvature(np.linspace(0.0, first[g].s_max, 4000)))))
            for g in first}
    assert kmax["pragmatic"] < kmax["optimal"] <= 3.0
    assert max(p["max_curvature"], o["max_curvature"]) <= 3.0
    for k in (p, o):
        assert 52.0 < k["track_length"] < 66.0, k["track_length"]
        assert 0.7 * k["track_length"] < k["path_length"] < k["track_length"], k
        assert 0.0 < k["generator_time"] < math.inf  # measured; its speed is benchmarks/gnc.py's
        assert k["path_build_time"] > 0.0
    # same seed, same noise: the observer sees the same measurement noise in both runs
    a, b = logs["pragmatic"], logs["optimal"]
    n = 100
    np.testing.assert_allclose(a.y[:n] - a.eta[:n], b.y[:n] - b.eta[:n], atol=1e-12)


def test_log_agrees_with_independent_recomputation():
    log = _crossing()["pragmatic"]
    n = len(log.t)
    for a in (log.eta_hat, log.nu_hat, log.b_hat, log.y, log.eta_d, log.tau, log.tau_achieved):
        assert a.shape == (n, 3)
    assert log.u.shape == (n, 5) and log.s.shape == (n,) and log.path_index.shape == (n,)
    # eta_d is the path at the logged s (the controller's reference, before its s update)
    rng = np.random.default_rng(0)
    for k in rng.choice(np.flatnonzero(log.path_index >= 0), 50, replace=False):
        path = log.paths[int(log.path_index[k])][1]
        np.testing.assert_allclose(log.eta_d[k], path.eta_d(log.s[k]), atol=1e-12)
    # the allocation's tau is what the actuators give: tau_achieved = B_e u
    from cse1.control.allocation import Allocator

    B = Allocator().thrust_matrix
    np.testing.assert_allclose(log.tau_achieved, log.u @ B.T, atol=1e-9)
    assert np.all(np.hypot(log.u[:, 0], log.u[:, 1]) <= 1.03 + 1e-9) and np.all(np.abs(log.u[:, 4]) <= 2.629 + 1e-9)
    # 100 Hz measurements at h = 0.01 s: every sample measured, noise of the stated size
    assert np.isfinite(log.y).all()
    e = log.y[:, :2] - log.eta[:, :2]
    assert 0.18 < e.std() < 0.22
    assert math.degrees(np.std(wrap_angle(log.y[:, 2] - log.eta[:, 2]))) == pytest.approx(0.5, rel=0.1)
    # the KPIs by hand
    dev = np.hypot(*(log.eta[:, :2] - log.eta_d[:, :2]).T)[log.mode == "path"]
    k = log.kpis()
    assert k["mean_deviation"] == pytest.approx(dev.mean()) and k["max_deviation"] == pytest.approx(dev.max())
    assert k["track_length"] == pytest.approx(np.hypot(*np.diff(log.eta[:, :2], axis=0).T).sum())
    # the generator's paths start at the estimated position when they were made
    for t0, path, _ in log.paths:
        k0 = int(round(t0 / log.scenario.h))
        np.testing.assert_allclose(path.eta_d(0.0)[:2], log.eta_hat[k0, :2], atol=1e-9)
    # the planner-level log is the same run
    assert log.run.vessel == "gnc" and log.run.outcome.reached == k["reached"]
    assert set(k["block_time_per_step"]) == {"observer", "planner", "generator", "controller", "allocation", "physics"}
    assert k["realtime_factor"] > 1.0
    # overlays carry the active Bézier path
    ov = log.overlays_at(100.0)
    assert ov.path is not None and ov.path.shape[1] == 2 and ov.target_ships


def test_evaluation_map_with_observer_noise_and_bias():
    log = _run("evaluation")
    k = log.kpis()
    assert k["reached"], log.summary()
    assert k["mean_deviation"] < 0.065 and k["max_deviation"] < 0.21, log.summary()
    assert k["observer"]["position_rms"] < 0.05
    assert max(abs(v) for v in k["observer"]["bias_error_final"][:2]) < 0.1
    assert k["thrusters"]["infeasible_fraction"] == 0.0
    # the controller never saw the truth
    assert np.max(np.abs(log.eta - log.eta_hat)) > 0.01


def test_a_current_is_taken_up_by_the_bias_estimate():
    # 3.1.2 in the physics (nu_r = nu - nu_c), unknown to the controller: b_hat must absorb the
    # current's force on the still-water model, f_b = C_A(nu)nu + D(nu)nu - C_A(nu_r)nu_r
    # - D(nu_r)nu_r + M_A nu_c_dot (in {b}), computed here from the logged true states with
    # cse1.physics.vessel's App. A matrices; b_hat is compared with the run without the current
    from cse1.physics.current import Current
    from cse1.physics.vessel import (
        VesselParams,
        added_mass_matrix,
        coriolis_added_mass,
        damping_matrix,
        rotation,
    )

    cur = Current(speed=0.05, direction=math.pi)  # 5 cm/s flowing South
    log = run_gnc("evaluation", params=GNCParams(current=cur), T_max=150.0)
    base = _run("evaluation")
    k = log.kpis()
    assert k["mean_deviation"] < 0.065 and k["max_deviation"] < 0.21, log.summary()
    assert k["thrusters"]["infeasible_fraction"] < 0.01
    late, late0 = log.t >= 75.0, (base.t >= 75.0) & (base.t <= 150.0)
    db = log.b_hat[late].mean(axis=0) - base.b_hat[late0].mean(axis=0)
    p = VesselParams()
    MA = added_mass_matrix(p)
    vc = np.array([*cur.velocity_ne(), 0.0])
    f = []
    for eta, nu in zip(log.eta[late][::10], log.nu[late][::10]):
        R = rotation(eta[2])
        nuc = R.T @ vc
        nur = nu - nuc
        nucdot = np.array([nu[2] * nuc[1], -nu[2] * nuc[0], 0.0])
        fb = (coriolis_added_mass(nu, p) @ nu + damping_matrix(nu, p) @ nu
              - coriolis_added_mass(nur, p) @ nur - damping_matrix(nur, p) @ nur + MA @ nucdot)
        f.append(R @ fb)
    f = np.mean(f, axis=0)
    assert f[0] < -0.04  # the current pushes the boat South
    np.testing.assert_allclose(db, f, atol=0.01)


def test_dead_reckoning_through_a_measurement_dropout():
    params = GNCParams(dropouts=((20.0, 30.0),))
    log = run_gnc("evaluation", params=params, T_max=40.0)
    t = log.t
    gap = (t >= 20.0) & (t < 30.0)
    assert np.isnan(log.y[gap]).all() and np.isfinite(log.y[~gap]).all()
    err = np.hypot(*(log.eta[:, :2] - log.eta_hat[:, :2]).T)
    # without measurements the estimate drifts (dead reckoning on the design model), but stays usable
    assert err[gap].max() > err[(t >= 10.0) & (t < 20.0)].mean()
    assert err[gap].max() < 0.3
    # and converges again once measurements are back
    assert err[t >= 37.0].max() < 0.1


def test_deviation_kpis_by_hand():
    p = np.zeros((4, 2))
    p_d = np.array([[3.0, 4.0], [0.0, 1.0], [np.nan, np.nan], [10.0, 0.0]])
    following = np.array([True, True, True, False])
    assert deviation_kpis(p, p_d, following) == (3.0, 5.0)  # |(3, 4)| = 5, |(0, 1)| = 1; NaN and not-following out
    assert all(math.isnan(v) for v in deviation_kpis(p, p_d, np.zeros(4, bool)))
    with pytest.raises(ParameterError, match="shape"):
        deviation_kpis(p, p_d[:3], following)


def test_bad_params():
    with pytest.raises(ParameterError, match="bias"):
        GNCParams(bias=(1.0, 2.0))
    with pytest.raises(ParameterError, match="generator"):
        GNCParams(generator="fastest")
    with pytest.raises(ParameterError, match="dropouts"):
        GNCParams(dropouts=(1.0,))
    with pytest.raises(ParameterError, match="current"):
        GNCParams(current=0.1)
    with pytest.raises(ParameterError, match="update_interval"):
        GNCParams(update_interval=0.0)
    with pytest.raises(ParameterError, match="stability conditions"):
        GNCParams(observer=ObserverGains.thesis())
    GNCParams(observer=ObserverGains.thesis(), check_observer=False)  # allowed on request
    with pytest.raises(ParameterError, match="scenario"):
        run_gnc(42)
    with pytest.raises(ParameterError, match="params"):
        run_gnc("evaluation", params={"bias": (0, 0, 0)})


@pytest.mark.parametrize("psi0, psi1", [(0.0, 0.6), (0.0, -1.2), (2.0, 2.0 + math.pi / 2), (-3.0, 3.0), (1.0, 1.05),
                                        (0.3, 0.3 + math.radians(20.0))])
def test_heading_leg_turns_on_a_circle_then_runs_straight(psi0, psi1):
    from cse1.systems.gnc import HEADING_LEG, heading_leg

    R, chord = 1.66, 1.0
    p0 = np.array([5.0, -3.0])
    wps = heading_leg(p0, psi0, psi1, R, min_chord=chord)
    d = float(wrap_angle(psi1 - psi0))
    u1 = np.array([math.cos(psi1), math.sin(psi1)])
    np.testing.assert_allclose(wps[-1] - wps[-2], HEADING_LEG * u1, atol=1e-12)  # the straight leg along psi1
    if abs(d) < math.radians(10.0):
        assert len(wps) == 2
        return
    # the turn's end E lies on a circle tangent to psi0 at the start, on the side of the turn,
    # of radius R, or larger where the chord p0-E would be shorter than min_chord
    r = max(R, chord / (2 * math.sin(abs(d) / 2)))
    side = math.copysign(1.0, d)
    centre = p0 + side * r * np.array([-math.sin(psi0), math.cos(psi0)])
    assert np.hypot(*(wps[1] - centre)) == pytest.approx(r)
    assert np.hypot(*(wps[1] - p0)) >= chord - 1e-9
    # ... where the circle's tangent is psi1: the radius there is normal to it
    assert abs(float(np.dot(wps[1] - centre, u1))) < 1e-9
    # one chord further along psi1 a WP fixes the heading there (the bisector of two legs on psi1)
    np.testing.assert_allclose(wps[2] - wps[1], chord * u1, atol=1e-12)
    assert len(wps) == 4
