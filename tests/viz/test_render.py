"""Offscreen rendering: frames, overlays at the right pixels, videos, lifetime, missing OSMesa."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import cse1
from cse1.errors import ParameterError, ShapeError
from cse1.guidance.overlays import Overlays, TargetShip
from cse1.viz import _gl, style

render = pytest.importorskip("cse1.viz.render")

needs_gl = pytest.mark.skipif(
    _gl.headless() and not _gl.osmesa_available() and _gl.backend() != "egl",
    reason="no OpenGL backend here (make installs OSMesa)",
)

W, H = 160, 120


def _changed(img, base, tol=30):
    """Pixels an overlay changed (lighting makes exact colours unreliable; differences are not)."""
    return np.abs(img.astype(int) - base.astype(int)).max(axis=-1) > tol


def _hue_matches(img, mask, name):
    """The changed pixels have the legend colour's hue (brightness may differ with lighting)."""
    want = np.array(style.rgba(name)[:3])
    got = img[mask].astype(float).mean(axis=0)
    cos = want @ got / (np.linalg.norm(want) * np.linalg.norm(got))
    return cos > 0.95


@needs_gl
def test_frames_have_the_right_shape_are_not_blank_and_follow_the_boat():
    with render.Renderer(width=W, height=H) as r:
        a = r.render((0.0, 0.0, 0.0), view="chase", annotate=False)
        b = r.render((0.0, 0.0, 1.2), view="chase", annotate=False)  # the chase camera turns
        c = r.render((0.0, 0.0, 0.0), view="chase", annotate=False)
        chart = r.render((5.0, 3.0, 0.0), view=render.ChartView((0.0, 0.0), 20.0), annotate=False)
    assert a.shape == (H, W, 3) and a.dtype == np.uint8
    assert a.std() > 5  # not blank
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 2  # the view changed with the boat
    np.testing.assert_array_equal(a, c)  # and is deterministic
    assert chart.std() > 5


@needs_gl
@pytest.mark.parametrize("i, j", [(1, 4), (4, 1)])
def test_obstacle_cell_is_drawn_north_up_east_right(i, j):
    """Cell (i, j) of a 3 m grid spans North [3i, 3i+3], East [3j, 3j+3]: check its pixels."""
    obs = np.zeros((6, 6), dtype=bool)
    obs[i, j] = True
    ov = Overlays(obstacles=obs, cell=(3.0, 3.0))
    view = render.ChartView(center=(9.0, 9.0), height=20.0)
    with render.Renderer(width=W, height=H) as r:
        img = r.render((-50.0, -50.0, 0.0), view=view, overlays=ov, annotate=False)  # boat far away
        base = r.render((-50.0, -50.0, 0.0), view=view, annotate=False)
    mask = _changed(img, base)
    # pixel box of the cell from the chart geometry
    corners = view.pixel([[3 * i, 3 * j], [3 * i + 3, 3 * j + 3]], W, H)
    r0, c0 = corners[1, 0], corners[0, 1]  # top (north edge), left (west edge)
    r1, c1 = corners[0, 0], corners[1, 1]
    inner = mask[int(r0) + 2 : int(r1) - 1, int(c0) + 2 : int(c1) - 1]
    assert inner.size > 20 and inner.mean() > 0.9
    assert _hue_matches(img, mask, "obstacle") or img[mask].mean() < 120  # dark grey
    # nothing obstacle-coloured outside the cell (allow a 2 px rim)
    outside = mask.copy()
    outside[max(0, int(r0) - 2) : int(r1) + 3, max(0, int(c0) - 2) : int(c1) + 3] = False
    assert outside.mean() < 0.002
    # and North is up: the cell with the larger i is higher in the image
    assert (r0 < H / 2) == (3 * i + 1.5 > 9.0)


@needs_gl
def test_target_ship_and_waypoints_land_where_the_chart_says():
    view = render.ChartView(center=(0.0, 0.0), height=24.0)
    ov = Overlays(target_ships=(TargetShip(x=6.0, y=-8.0, psi=0.0, radius=1.5),), waypoints=[[-6.0, 8.0]])
    with render.Renderer(width=W, height=H) as r:
        base = r.render((-30.0, 30.0, 0.0), view=view, annotate=False)
        ts_mask = _changed(r.render((-30.0, 30.0, 0.0), view=view, overlays=ov.replace(waypoints=None), annotate=False), base)
        img = r.render((-30.0, 30.0, 0.0), view=view, overlays=ov.replace(target_ships=()), annotate=False)
        wp_mask = _changed(img, base)
    assert _hue_matches(img, wp_mask, "waypoint")
    (ts_r, ts_c), (wp_r, wp_c) = view.pixel([[6.0, -8.0], [-6.0, 8.0]], W, H)
    rows, cols = np.nonzero(ts_mask)
    assert rows.size and abs(np.median(rows) - ts_r) < 6 and abs(np.median(cols) - ts_c) < 6
    rows, cols = np.nonzero(wp_mask)
    assert rows.size and abs(np.median(rows) - wp_r) < 3 and abs(np.median(cols) - wp_c) < 3
    # the TS (north-west) is up-left of the waypoint (south-east)
    assert ts_r < H / 2 < wp_r and ts_c < W / 2 < wp_c


@needs_gl
def test_top_camera_is_north_up_east_right():
    """The MJCF's fixed camera over the thesis workspace: North up, East right."""
    with render.Renderer(width=W, height=H) as r:
        base = r.render((-90.0, -90.0, 0.0), view="top", annotate=False)
        ne = r.render((-90.0, -90.0, 0.0), view="top", overlays=Overlays(target=(38.0, 38.0)), annotate=False)
        sw = r.render((-90.0, -90.0, 0.0), view="top", overlays=Overlays(target=(4.0, 4.0)), annotate=False)
    for img, (up, right) in ((ne, (True, True)), (sw, (False, False))):
        rows, cols = np.nonzero(_changed(img, base))
        assert rows.size
        assert (np.median(rows) < H / 2) == up
        assert (np.median(cols) > W / 2) == right


@needs_gl
def test_rendering_twice_and_from_two_simulators():
    a, b = cse1.Simulator(), cse1.Simulator()
    a.reset(eta=(0, 0, 0.0))
    b.reset(eta=(0, 0, 2.0))
    with render.Renderer(width=W, height=H) as r1:
        ia = r1.render(a, view="chase", annotate=False)
    with render.Renderer(width=W, height=H) as r2:  # a second context in the same process
        ib = r2.render(b, view="chase", annotate=False)
        ia2 = r2.render(a, view="chase", annotate=False)
    np.testing.assert_array_equal(ia, ia2)
    assert np.abs(ia.astype(int) - ib.astype(int)).mean() > 2
    # rendering does not disturb the physics
    a.step(tau=(1, 0, 0), n=10)
    assert a.nu[0] > 0


@needs_gl
def test_mp4_has_the_expected_frame_count(tmp_path):
    sim = cse1.Simulator(dt=0.05)
    res = sim.run(u_fn=lambda t, e, n: (0.8, 0.0, 0.8, 0.0, 0.5), T=3.0)
    path = tmp_path / "clip.mp4"
    n = render.render_video(res, path, fps=10, speed=1.0, width=W, height=H, inset="chase")
    expected = len(render.frame_times(0.0, 3.0, 10, 1.0))
    assert n == expected == 31
    assert render.video_frame_count(path) == expected  # counted by decoding with ffmpeg
    gif = tmp_path / "clip.gif"
    assert render.render_video(res, gif, fps=5, speed=3.0, width=64, height=48) == 6
    assert render.video_frame_count(gif) == 6


def test_frame_times_follow_simulation_time():
    t = render.frame_times(0.0, 10.0, fps=30, speed=2.0)
    np.testing.assert_allclose(np.diff(t), 2.0 / 30)
    assert t[0] == 0.0 and t[-1] <= 10.0 and len(t) == 151
    with pytest.raises(ParameterError, match="fps"):
        render.frame_times(0.0, 1.0, fps=0)


def test_chart_view_pixels():
    v = render.ChartView(center=(10.0, 20.0), height=10.0)
    (r, c), (r2, c2) = v.pixel([[10.0, 20.0], [15.0, 25.0]], 200, 100)
    assert (r, c) == (50.0, 100.0)
    assert (r2, c2) == (0.0, 150.0)  # 5 m North = half the height up, 5 m East = 50 px right
    fit = render.ChartView.fit([[0, 0], [30, 60]], margin=0.0, aspect=2.0)
    assert fit.height == pytest.approx(30.0) and fit.center == (15.0, 30.0)


def test_bad_render_input():
    with pytest.raises(ParameterError, match="width"):
        render.Renderer(width=10)
    with pytest.raises(ParameterError, match="mp4 or .gif"):
        render.VideoWriter("/tmp/x.avi")
    with pytest.raises(ParameterError, match="height"):
        render.ChartView((0, 0), -1.0)
    with pytest.raises(ShapeError):
        render.VideoWriter("/tmp/x.mp4").append(np.zeros((4, 4), dtype=np.uint8))


@needs_gl
def test_bad_view_and_pose():
    with render.Renderer(width=W, height=H) as r:
        with pytest.raises(ParameterError, match="sideways"):
            r.render((0, 0, 0), view="sideways")
        with pytest.raises(ShapeError):
            r.render((0, 0), view="chase")
    with pytest.raises(ParameterError, match="closed"):
        r.render((0, 0, 0))


def _run_python(code: str, **env):
    full_env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    full_env.update(env)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env=full_env, timeout=120)


def test_missing_osmesa_gives_a_clear_error():
    """Pretend the OSMesa library is not installed: physics works, rendering explains the fix."""
    code = """
        import ctypes.util
        _find = ctypes.util.find_library
        ctypes.util.find_library = lambda name: None if "OSMesa" in name else _find(name)
        import cse1
        sim = cse1.Simulator(); sim.step(tau=(1, 0, 0))   # the physics does not need OpenGL
        from cse1.viz.render import Renderer
        from cse1.errors import SystemDependencyError
        try:
            Renderer(width=64, height=48)
        except SystemDependencyError as exc:
            print("ERROR:", exc)
    """
    r = _run_python(code)
    assert r.returncode == 0, r.stderr
    assert "ERROR:" in r.stdout and "apt-get install -y libosmesa6" in r.stdout
    assert "Traceback" not in r.stderr


@needs_gl
def test_rendering_works_when_mujoco_was_imported_first():
    code = """
        import mujoco          # before cse1: MuJoCo picks its GL backend now (GLFW)
        import cse1
        from cse1.viz.render import Renderer
        with Renderer(width=64, height=48) as r:
            img = r.render((0, 0, 0), view="chase")
        print("ok", img.shape, img.std() > 5)
    """
    r = _run_python(code)
    assert r.returncode == 0, r.stderr
    assert "ok (48, 64, 3) True" in r.stdout


@needs_gl
def test_no_noise_at_interpreter_exit():
    """A renderer left open is freed quietly, and MUJOCO_GL the user set is honoured."""
    code = """
        import cse1, os
        from cse1.viz.render import Renderer
        r = Renderer(width=64, height=48)
        r.render((0, 0, 0), view="chase")
        print("backend", os.environ.get("MUJOCO_GL"))
    """
    r = _run_python(code)
    assert r.returncode == 0 and r.stderr.strip() == "", r.stderr
    assert "backend osmesa" in r.stdout
    r = _run_python("import cse1, os; print(os.environ['MUJOCO_GL'])", MUJOCO_GL="egl")
    assert r.stdout.strip() == "egl"  # the user's choice wins


def test_show_video_embeds_for_notebooks(tmp_path):
    pytest.importorskip("IPython")
    from IPython.display import Image, Video

    frames = [np.full((16, 16, 3), k * 20, dtype=np.uint8) for k in range(4)]
    mp4 = render.write_video(frames, tmp_path / "a.mp4", fps=4)
    gif = render.write_video(frames, tmp_path / "a.gif", fps=4)
    v = render.show_video(mp4)
    assert isinstance(v, Video) and "base64" in v._repr_html_()
    assert isinstance(render.show_video(gif), Image)
    with pytest.raises(ParameterError, match="no video file"):
        render.show_video(tmp_path / "missing.mp4")
