"""Manoeuvring trials: the measurement against analytic truth, the physics against its symmetries.

* The figure extraction is checked on hand-made tracks whose figures are known exactly: a
  straight approach into a circle of radius R (advance = transfer = R, tactical and steady
  diameter = 2R, times = arc / speed) and piecewise sinusoidal heading series (overshoots,
  reversal instants and period in closed form), sampled so that no event falls on a sample.
* The trials on the MuJoCo physics are checked against what must hold whatever the model's
  coefficients: the sign of the turn, mirror symmetry of port and starboard, invariance under
  rotation and translation of the initial pose, the zig-zag switching law, and the steady
  speed of the surge balance.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import matplotlib
import numpy as np
import pytest

import cse1
from cse1.cli import main
from cse1.errors import ParameterError, ShapeError
from cse1.physics import manoeuvres as mv
from cse1.viz.plots import HULL_BEAM, HULL_LENGTH, hull_polygon, plot_manoeuvres, plot_track

# a brisk trial on the physics: 1 N forward (0.58 m/s), 0.5 N m turning moment
X_FWD, N_TURN = 1.0, 0.5


# --------------------------------------------------------------------------------------------
# synthetic truth
# --------------------------------------------------------------------------------------------


def circle_track(R, U, psi0, direction, p_start, t_execute, T, dt):
    """Straight at speed U along psi0, then from t_execute an exact circle of radius R, no drift."""
    t = np.arange(0.0, T, dt)
    c, s = math.cos(psi0), math.sin(psi0)
    course, stbd = np.array([c, s]), np.array([-s, c])
    p0 = np.asarray(p_start, float) + U * t_execute * course
    tau = np.clip(t - t_execute, 0.0, None)
    theta = U * tau / R
    straight = t < t_execute
    along = np.where(straight, U * (t - t_execute), R * np.sin(theta))
    across = np.where(straight, 0.0, direction * R * (1.0 - np.cos(theta)))
    pos = p0 + along[:, None] * course + across[:, None] * stbd
    psi = psi0 + direction * theta
    eta = np.column_stack([pos, psi])
    nu = np.column_stack([np.full_like(t, U), np.zeros_like(t), np.where(straight, 0.0, direction * U / R)])
    return t, eta, nu


@pytest.mark.parametrize(
    "psi0, direction, p_start",
    [(0.0, 1, (0.0, 0.0)), (1.3, 1, (4.0, -7.0)), (-2.5, -1, (-3.0, 2.0)), (0.7, -1, (0.0, 0.0))],
)
def test_turning_figures_of_an_exact_circle(psi0, direction, p_start):
    # the execute is a sample (as in a simulation, where the input changes at a step); R and U
    # put the 90/180/360/540 deg crossings between samples
    R, U, dt = 2.0, 0.5, 0.01
    t_ex = np.arange(0.0, 10.0, dt)[503]
    t, eta, nu = circle_track(R, U, psi0, direction, p_start, t_ex, 5.0 + 2.0 * math.pi * R * 1.6 / U, dt)
    f = mv.turning_figures(t, eta, nu, t_ex)
    assert f.direction == direction
    tol = 2e-5  # m: linear interpolation of a chord of U dt = 5 mm on R = 2 m
    assert f.advance == pytest.approx(R, abs=tol)
    assert f.transfer == pytest.approx(R, abs=tol)
    assert f.tactical_diameter == pytest.approx(2 * R, abs=tol)
    assert f.steady_diameter == pytest.approx(2 * R, abs=tol)
    assert f.time_to_90 == pytest.approx(0.5 * math.pi * R / U, abs=1e-4)
    assert f.time_to_180 == pytest.approx(math.pi * R / U, abs=1e-4)
    assert f.steady_speed == pytest.approx(U, rel=1e-12)
    assert f.steady_yaw_rate == pytest.approx(direction * U / R, rel=1e-5)
    assert f.steady_drift_angle == pytest.approx(0.0, abs=1e-12)
    assert f.approach_speed == pytest.approx(U)


def test_turning_figures_quarter_circle_not_far_enough_gives_nan():
    t, eta, nu = circle_track(1.0, 0.5, 0.0, 1, (0, 0), 1.0, 1.0 + 0.75 * math.pi / 0.5, 0.01)  # 135 deg
    f = mv.turning_figures(t, eta, nu, 1.0)
    assert f.advance == pytest.approx(1.0, abs=1e-4)
    assert math.isnan(f.tactical_diameter) and math.isnan(f.steady_diameter) and math.isnan(f.time_to_180)


def sine_heading(amplitudes, omega, psi0, direction, t_execute, T, dt):
    """psi0 + direction * A_k sin(omega tau), A_k changing at each zero crossing (tau = t - t_ex).

    ``t_execute`` must be a multiple of ``dt`` (the samples are k dt).
    """
    t = np.arange(0.0, T, dt)
    tau = np.clip(t - t_execute, 0.0, None)
    half = np.minimum((omega * tau // math.pi).astype(int), len(amplitudes) - 1)
    A = np.asarray(amplitudes)[half]
    return t, psi0 + direction * A * np.sin(omega * tau)


@pytest.mark.parametrize("direction, psi0", [(1, 0.0), (-1, 2.0)])
def test_zigzag_figures_of_a_piecewise_sine(direction, psi0):
    omega, t_ex, ps = 0.4, 3.0, math.radians(10.0)  # 0.4 rad/s: no event on a sample
    A1, A2, A3 = math.radians(25.0), math.radians(18.0), math.radians(30.0)
    t, psi = sine_heading([A1, A2, A3, A3], omega, psi0, direction, t_ex, 3.0 + 4.5 * math.pi / omega, 0.05)
    f = mv.zigzag_figures(t, psi, ps, t_ex, direction=direction)
    a = lambda A: math.asin(ps / A)  # noqa: E731
    # samples every 0.05 s: nearest-sample answers would be off by up to 0.025 s and ~1e-4 rad
    assert f.initial_turning_time == pytest.approx(a(A1) / omega, abs=3e-4)
    assert f.switch_times == pytest.approx(
        [a(A1) / omega, (math.pi + a(A2)) / omega, (2 * math.pi + a(A3)) / omega], abs=3e-4
    )
    assert f.period == pytest.approx((2 * math.pi + a(A3) - a(A1)) / omega, abs=5e-4)
    # the peaks: parabolic refinement through the three samples around the largest
    assert f.first_overshoot == pytest.approx(A1 - ps, abs=1e-7)
    assert f.second_overshoot == pytest.approx(A2 - ps, abs=1e-7)
    assert f.first_overshoot_deg == pytest.approx(15.0, abs=1e-5)
    assert f.second_overshoot_deg == pytest.approx(8.0, abs=1e-5)
    assert f.time_first_overshoot == pytest.approx(0.5 * math.pi / omega, abs=1e-5)
    assert f.time_second_overshoot == pytest.approx(1.5 * math.pi / omega, abs=1e-5)
    assert f.complete


def test_zigzag_figures_incomplete_gives_nan():
    t, psi = sine_heading([0.5], 0.4, 0.0, 1, 0.0, 0.6 * math.pi / 0.4, 0.01)  # never back to -psi_s
    f = mv.zigzag_figures(t, psi, math.radians(10), 0.0)
    assert math.isfinite(f.initial_turning_time)
    assert math.isnan(f.first_overshoot) and math.isnan(f.period) and not f.complete


# --------------------------------------------------------------------------------------------
# thruster commands and the steady approach
# --------------------------------------------------------------------------------------------


def test_thruster_command_is_forward_thrust_plus_pure_moment():
    sim = cse1.Simulator()
    for X, N in [(1.0, 0.5), (0.15, -0.3), (0.0, 1.2)]:
        u = mv.thruster_command(X, N, sim.thrust_matrix, sim.limits)
        assert sim.thrust_matrix @ u == pytest.approx([X, 0.0, N], abs=1e-12)
    nmax = mv.max_turn_moment(1.0, sim.thrust_matrix, sim.limits)
    mv.thruster_command(1.0, nmax * (1 - 1e-9), sim.thrust_matrix, sim.limits)
    with pytest.raises(ParameterError, match=r"turn_command = 1\.6"):
        mv.thruster_command(1.0, 1.6, sim.thrust_matrix, sim.limits)
    with pytest.raises(ParameterError, match=r"speed_command = 2\.5"):
        mv.thruster_command(2.5, 0.1, sim.thrust_matrix, sim.limits)


def test_steady_surge_speed_is_where_the_physics_settles():
    sim = cse1.Simulator(dt=0.02)
    u_ss = mv.steady_surge_speed(1.0, sim.params)
    sim.reset(nu=(0.9 * u_ss, 0.0, 0.0))
    res = sim.run(T=120.0, u_fn=lambda t, e, n: [0.5, 0.0, 0.5, 0.0, 0.0])
    assert res.nu[-1, 0] == pytest.approx(u_ss, rel=1e-6)
    assert mv.steady_surge_speed(0.0) == 0.0


# --------------------------------------------------------------------------------------------
# the trials on the physics
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def turns():
    with cse1.Simulator() as sim:
        stbd = mv.turning_circle(sim, X_FWD, N_TURN, approach_time=3.0)
        port = mv.turning_circle(sim, X_FWD, -N_TURN, approach_time=3.0)
        turned = mv.turning_circle(sim, X_FWD, N_TURN, eta0=(1.5, -2.0, 1.3), approach_time=3.0)
    return stbd, port, turned


def _figures(f: mv.TurningFigures) -> np.ndarray:
    return np.array(
        [f.advance, f.transfer, f.tactical_diameter, f.steady_diameter, f.time_to_90, f.time_to_180,
         f.steady_speed, abs(f.steady_yaw_rate), f.steady_drift_angle * f.direction, f.approach_speed]
    )


def test_starboard_turn_signs(turns):
    stbd, _, _ = turns
    res, f = stbd.sim, stbd.figures
    turn = res.t >= stbd.t_execute
    assert f.direction == 1 and f.steady_yaw_rate > 0
    assert res.eta[turn, 2][-1] - res.eta[turn, 2][0] >= 3 * math.pi  # heading increases by 540 deg
    assert np.all(res.nu[turn, 2][1:] > 0)  # r > 0 throughout the turn
    # steady turn: the track curves to starboard, e.g. East while heading/moving North: the
    # course over ground chi = atan2(y_dot, x_dot) increases, clockwise on a North-up chart
    steady = res.t >= stbd.t_execute + f.time_to_180
    vel = np.gradient(res.eta[:, :2], res.t, axis=0)[steady]
    acc = np.gradient(np.gradient(res.eta[:, :2], res.t, axis=0), res.t, axis=0)[steady]
    curvature = vel[:, 0] * acc[:, 1] - vel[:, 1] * acc[:, 0]  # x_dot y_ddot - y_dot x_ddot
    assert np.all(curvature > 0)
    north = np.abs(np.arctan2(vel[:, 1], vel[:, 0])) < 0.2  # moving North (course within 0.2 rad)
    assert north.any() and np.all(acc[north, 1] > 0)  # ... and accelerating East
    assert f.steady_diameter > 0 and f.advance > 0 and 0 < f.time_to_90 < f.time_to_180


def test_port_and_starboard_turns_mirror(turns):
    stbd, port, _ = turns
    assert port.figures.direction == -1
    np.testing.assert_allclose(_figures(port.figures), _figures(stbd.figures), rtol=1e-9, atol=1e-9)
    assert port.figures.steady_yaw_rate == pytest.approx(-stbd.figures.steady_yaw_rate, rel=1e-9)
    mirror = stbd.sim.eta * np.array([1.0, -1.0, -1.0])  # (x, y, psi) -> (x, -y, -psi)
    np.testing.assert_allclose(port.sim.eta, mirror, atol=1e-8)


def test_turning_figures_do_not_depend_on_the_initial_pose(turns):
    stbd, _, turned = turns
    np.testing.assert_allclose(_figures(turned.figures), _figures(stbd.figures), rtol=1e-7, atol=1e-7)
    # and the whole track is the same one, rotated by 1.3 rad about and shifted to (1.5, -2.0)
    c, s = math.cos(1.3), math.sin(1.3)
    xy = stbd.sim.eta[:, :2] @ np.array([[c, s], [-s, c]]) + [1.5, -2.0]
    np.testing.assert_allclose(turned.sim.eta[:, :2], xy, atol=1e-6)


def test_zigzag_on_the_physics_follows_the_switching_law_and_mirrors():
    ps = 10.0
    with cse1.Simulator() as sim:
        z = mv.zigzag(sim, 1.0, ps, X_FWD, approach_time=2.0)
        zp = mv.zigzag(sim, -1.0, ps, X_FWD, eta0=(0.0, 0.0, -0.8), approach_time=2.0)
    f, res = z.figures, z.sim
    assert f.complete and len(f.switch_times) == 3
    assert f.first_overshoot > 0 and f.second_overshoot > 0
    assert 0 < f.initial_turning_time < f.time_first_overshoot < f.switch_times[1] < f.time_second_overshoot
    assert f.period == pytest.approx(f.switch_times[2] - f.switch_times[0])
    # the 'rudder' is a pure yaw moment of +-1 N m, reversed within one step of each crossing
    after = res.t >= z.t_execute
    np.testing.assert_allclose(np.abs(res.tau[after, 2]), 1.0, rtol=1e-12)
    np.testing.assert_allclose(res.tau[:, :2], np.tile([X_FWD, 0.0], (res.t.size, 1)), atol=1e-12)
    flips = np.nonzero(np.diff(np.sign(res.tau[:, 2])) != 0)[0] + 1
    t_flip = res.t[flips] - z.t_execute
    assert t_flip[1:] - np.array(f.switch_times) == pytest.approx([0, 0, 0], abs=sim.dt + 1e-9)
    # port first, from another heading: the mirror image
    zf = zp.figures
    assert zf.direction == -1
    for name in ("first_overshoot", "second_overshoot", "period", "initial_turning_time",
                 "time_first_overshoot", "time_second_overshoot"):
        assert getattr(zf, name) == pytest.approx(getattr(f, name), rel=1e-6, abs=1e-8), name


def test_incomplete_trials_raise_naming_T():
    with pytest.raises(ParameterError, match=r"T = 5\.0 s"):
        mv.turning_circle(None, X_FWD, N_TURN, T=5.0, approach_time=0.0)
    with pytest.raises(ParameterError, match=r"T = 4\.0 s"):
        mv.zigzag(None, 1.0, 10.0, X_FWD, T=4.0, approach_time=0.0)


# --------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"T": 0.0}, r"T must be positive, got 0\.0"),
        ({"T": -3.0}, r"T must be positive, got -3\.0"),
        ({"T": float("nan")}, r"T must be finite.*nan"),
        ({"T": True}, r"T must be a real number.*True"),
        ({"turn_command": 0.0}, r"turn_command must be non-zero.*0\.0"),
        ({"speed_command": 0.0}, r"speed_command must be positive, got 0\.0"),
        ({"speed_command": -1.0}, r"speed_command must be positive, got -1\.0"),
        ({"turn_command": 5.0}, r"turn_command = 5\.0 N m.*exceeds the thrust limits"),
        ({"approach_time": -1.0}, r"approach_time must be non-negative, got -1\.0"),
        ({"sim": "boat"}, r"sim must be a cse1.Simulator.*str"),
    ],
)
def test_turning_circle_bad_input(kwargs, pattern):
    with pytest.raises(ParameterError, match=pattern):
        mv.turning_circle(**kwargs)


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"psi_switch_deg": 0.0}, r"psi_switch_deg must be in \(0, 90\) deg, got 0\.0"),
        ({"psi_switch_deg": 90.0}, r"got 90\.0"),
        ({"psi_switch_deg": -10.0}, r"got -10\.0"),
        ({"psi_switch_deg": 120}, r"got 120"),
        ({"delta": 0.0}, r"delta must be non-zero.*0\.0"),
        ({"delta": -4.0}, r"delta = -4\.0 N m exceeds the thrust limits"),
        ({"T": -1.0}, r"T must be positive, got -1\.0"),
        ({"speed_command": 0.0}, r"speed_command must be positive, got 0\.0"),
    ],
)
def test_zigzag_bad_input(kwargs, pattern):
    with pytest.raises(ParameterError, match=pattern):
        mv.zigzag(**kwargs)


def test_bad_shapes_and_series():
    with pytest.raises(ShapeError, match="eta0"):
        mv.turning_circle(eta0=(0.0, 0.0))
    t, eta, nu = circle_track(1.0, 0.5, 0.0, 1, (0, 0), 1.0, 20.0, 0.1)
    with pytest.raises(ShapeError, match=r"shape"):
        mv.turning_figures(t, eta[:, :2], nu, 1.0)
    with pytest.raises(ShapeError, match=r"rows like t"):
        mv.turning_figures(t[:-1], eta, nu, 1.0)
    with pytest.raises(ParameterError, match=r"t_execute = 99\.0 s is outside"):
        mv.turning_figures(t, eta, nu, 99.0)
    t_bad = t.copy()
    t_bad[5] = t_bad[4]
    with pytest.raises(ParameterError, match=r"strictly increasing.*t\[4\]"):
        mv.turning_figures(t_bad, eta, nu, 1.0)
    with pytest.raises(ParameterError, match=r"psi_switch must be in \(0, pi/2\) rad, got 2\.0"):
        mv.zigzag_figures(t, eta[:, 2], 2.0, 1.0)
    with pytest.raises(ParameterError, match=r"direction must be \+1.*got 0"):
        mv.zigzag_figures(t, eta[:, 2], 0.2, 1.0, direction=0)
    with pytest.raises(ShapeError, match=r"eta must have shape \(n, 3\)"):
        plot_track(None, np.zeros((4, 2)))


# --------------------------------------------------------------------------------------------
# plots and the command line
# --------------------------------------------------------------------------------------------


def test_hull_polygon_points_along_the_heading():
    bow = hull_polygon([1.0, 2.0, 0.0])
    assert bow[0] == pytest.approx([1.0 + HULL_LENGTH / 2, 2.0])  # heading North: bow North
    assert bow[1][1] == pytest.approx(2.0 + HULL_BEAM / 2)  # starboard side is East
    east = hull_polygon([0.0, 0.0, math.pi / 2])
    assert east[0] == pytest.approx([0.0, HULL_LENGTH / 2])  # heading East: bow East
    assert east[1][0] == pytest.approx(-HULL_BEAM / 2, abs=1e-12)  # starboard is then South


def test_plot_track_is_north_up_east_right():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    eta = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.3], [2.0, 2.0, 0.9]])
    plot_track(ax, eta, "track", t=np.array([0.0, 1.0, 2.0]), outline_times=[0.5])
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_xdata(), eta[:, 1])  # horizontal = East
    np.testing.assert_allclose(line.get_ydata(), eta[:, 0])  # vertical = North
    assert ax.get_xlabel() == "East y [m]" and ax.get_ylabel() == "North x [m]"
    assert ax.get_aspect() == 1.0
    with pytest.raises(ParameterError, match=r"outline time 5"):
        plot_track(ax, eta, t=np.array([0.0, 1.0, 2.0]), outline_times=[5])
    plt.close(fig)


def test_demo_quick_writes_json_and_png(tmp_path, capsys):
    assert main(["demo", "--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    out = capsys.readouterr().out
    png, js = tmp_path / "demo_manoeuvres.png", tmp_path / "demo_figures.json"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    data = json.loads(js.read_text())
    tc, zz = data["turning_circle"], data["zigzag"]
    for key in ("advance_m", "transfer_m", "tactical_diameter_m", "steady_diameter_m", "time_to_90_s"):
        assert math.isfinite(tc[key])
    for key in ("first_overshoot_deg", "second_overshoot_deg", "period_s", "initial_turning_time_s"):
        assert math.isfinite(zz[key]) and zz[key] > 0
    assert f"advance {tc['advance_m']:.3f} m" in out
    assert str(png) in out and str(js) in out
    # the full GNC loop on gnc_crossing (quick: its first 40 s), both generators
    kp = data["gnc_crossing"]
    assert set(kp) == {"pragmatic", "optimal"}
    for k in kp.values():
        assert k["time"] == pytest.approx(40.0) and k["collisions"] == [] and k["mean_deviation"] < 0.2
    for name in ("demo_ne.png", "demo_observer.png", "demo_control.png"):
        f = tmp_path / name
        assert str(f) in out and f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f.stat().st_size > 20_000
    md = (tmp_path / "demo_kpis.md").read_text()
    assert "| Path length | m |" in md and "thesis pragmatic" in md
    assert json.loads((tmp_path / "demo_kpis.json").read_text())["runs"]["optimal"]["generator"] == "optimal"
    assert "summary: gnc_crossing" in out.splitlines()[-1]
    # the rendered video and still (offscreen MuJoCo)
    from cse1.viz.render import video_frame_count

    mp4, still = tmp_path / "demo.mp4", tmp_path / "demo.png"
    assert str(mp4) in out and str(still) in out
    assert video_frame_count(mp4) == 11  # 40 s at 20x real time, 5 frames/s: t = 0, 4, ..., 40
    assert still.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_video_writes_a_gif(tmp_path):
    from cse1.viz.render import video_frame_count

    gif = tmp_path / "turn.gif"
    args = ["video", "turning", "--quick", "--out", str(gif), "--fps", "2", "--speed", "20",
            "--width", "96", "--height", "72", "--inset", "none", "--no-progress"]
    assert main(args) == 0
    assert video_frame_count(gif) >= 3


def test_cli_video_rejects_a_bad_file_type(tmp_path, capsys):
    assert main(["video", "zigzag", "--quick", "--out", str(tmp_path / "x.avi"), "--no-progress"]) == 2
    assert "x.avi" in capsys.readouterr().err


def test_python_dash_m_cse1_runs():
    done = subprocess.run([sys.executable, "-m", "cse1", "--version"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "cse1" in done.stdout


def test_plot_manoeuvres_rejects_wrong_types():
    assert matplotlib.get_backend()  # a backend is usable here (Agg when headless)
    with pytest.raises(ParameterError, match="turning must be a TurningCircleResult"):
        plot_manoeuvres("a", "b")
