"""Target ships as MuJoCo mocap bodies: model, pose mapping, untouched physics, rendering."""

from __future__ import annotations

import math
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

import cse1
from cse1.errors import ModelError, NonFiniteError, ParameterError, ShapeError
from cse1.guidance.overlays import Overlays, TargetShip
from cse1.physics.frames import heading_to_mujoco_quat
from cse1.physics.sim import TS_PARK, load_model, target_ship_bodies
from cse1.viz import _gl

needs_gl = pytest.mark.skipif(
    _gl.headless() and not _gl.osmesa_available() and _gl.backend() != "egl",
    reason="no OpenGL backend here (make installs OSMesa)",
)

W, H = 160, 120


def _body_extent(m, bid):
    """Axis-aligned extent (lo, hi) of a body's box/ellipsoid/cylinder geoms in its frame."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in range(m.body_geomadr[bid], m.body_geomadr[bid] + m.body_geomnum[bid]):
        size, pos = m.geom_size[g], m.geom_pos[g]
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            half = np.array([size[0], size[0], size[1]])
        else:
            half = size
        lo, hi = np.minimum(lo, pos - half), np.maximum(hi, pos + half)
    return lo, hi


# ------------------------------------------------------------------------------------ model


def test_model_has_named_mocap_bodies_and_the_same_dofs():
    base = load_model()
    m = load_model(target_ships=3)
    assert m.nbody == base.nbody + 3 and m.nmocap == 3 and base.nmocap == 0
    assert (m.nq, m.nv, m.nu, m.njnt) == (base.nq, base.nv, base.nu, base.njnt) == (3, 3, 5, 3)
    ids = target_ship_bodies(m)
    assert [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in ids] == ["ts0", "ts1", "ts2"]
    assert [int(m.body_mocapid[b]) for b in ids] == [0, 1, 2]
    assert target_ship_bodies(base) == ()
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hull") == mujoco.mj_name2id(base, mujoco.mjtObj.mjOBJ_BODY, "hull")
    for b in ids:
        assert m.body_parentid[b] == 0 and m.body_dofnum[b] == 0
        geoms = range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b])
        assert len(geoms) >= 8
        assert all(m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 for g in geoms)
        assert all(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g).startswith(
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) + "_") for g in geoms)
        lo, hi = _body_extent(m, b)
        assert hi[0] - lo[0] == pytest.approx(1.105, abs=1e-6)  # CSEI's length over all
        assert hi[1] - lo[1] == pytest.approx(0.248, abs=1e-6)  # and breadth
        # a grey-blue hull, not the own ship's red
        hull_rgba = m.geom_rgba[m.body_geomadr[b]]
        assert hull_rgba[2] > hull_rgba[0]
    # the model statistics (render near/far planes) are those of the model without target ships
    assert m.stat.extent == base.stat.extent and m.stat.meanmass == base.stat.meanmass
    # they start parked below the water
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.mocap_pos, np.tile(TS_PARK, (3, 1)))
    assert np.all(d.xpos[list(ids), 2] < -1.0)


def test_zero_target_ships_is_the_plain_model():
    m = load_model(target_ships=0)
    assert m.nbody == load_model().nbody and m.nmocap == 0


@pytest.mark.parametrize("bad", [-1, 1.5, True, "2", 10_000])
def test_bad_target_ship_count(bad):
    with pytest.raises(ParameterError, match="target_ships"):
        load_model(target_ships=bad)
    with pytest.raises(ParameterError, match="target_ships"):
        cse1.Simulator(target_ships=bad)


def test_adding_target_ships_twice_is_refused(tmp_path):
    spec = mujoco.MjSpec.from_file(str(cse1.physics.sim.default_model_path()))
    spec.worldbody.add_body(name="ts0", mocap=True)
    path = tmp_path / "with_ts.xml"
    path.write_text(spec.to_xml())
    with pytest.raises(ModelError, match="ts0"):
        load_model(path, target_ships=1)


def test_simulator_ways_to_get_target_ships():
    assert cse1.Simulator().target_ship_count == 0
    assert cse1.Simulator(target_ships=2).target_ship_count == 2
    assert cse1.Simulator(model=load_model(target_ships=3)).target_ship_count == 3
    assert cse1.Simulator(model=cse1.physics.sim.default_model_path(), target_ships=1).target_ship_count == 1
    assert cse1.Simulator(model=load_model(target_ships=2), target_ships=2).target_ship_count == 2
    with pytest.raises(ParameterError, match="has 3 target-ship bodies"):
        cse1.Simulator(model=load_model(target_ships=3), target_ships=2)


# ------------------------------------------------------------------------------ pose mapping


@pytest.mark.parametrize("psi", [0.0, 0.4, math.pi / 2, 2.5, -1.0, 7.0])
def test_pose_maps_north_east_to_mujoco(psi):
    sim = cse1.Simulator(target_ships=2)
    x, y = 12.5, -3.25
    sim.set_target_ships([(x, y, psi), (-1.0, 4.0, 0.0)])
    d, m = sim.data, sim.model
    np.testing.assert_allclose(d.mocap_pos[0], (x, -y, 0.0))
    np.testing.assert_allclose(d.mocap_quat[0], heading_to_mujoco_quat(psi))
    mujoco.mj_forward(m, d)
    b0, b1 = target_ship_bodies(m)
    np.testing.assert_allclose(d.xpos[b0], (x, -y, 0.0), atol=1e-12)
    R = d.xmat[b0].reshape(3, 3)
    # body x (forward) along the heading (cos psi, sin psi) in {n} = (cos psi, -sin psi, 0) in MuJoCo
    np.testing.assert_allclose(R[:, 0], (math.cos(psi), -math.sin(psi), 0.0), atol=1e-12)
    # body y is port: starboard in {n} is (-sin psi, cos psi), so port in MuJoCo is (sin psi, cos psi, 0)
    np.testing.assert_allclose(R[:, 1], (math.sin(psi), math.cos(psi), 0.0), atol=1e-12)
    np.testing.assert_allclose(R[:, 2], (0.0, 0.0, 1.0), atol=1e-12)
    np.testing.assert_allclose(d.xpos[b1], (-1.0, -4.0, 0.0), atol=1e-12)
    np.testing.assert_array_equal(sim.target_ship_poses, [(x, y, psi), (-1.0, 4.0, 0.0)])


def test_heading_matches_the_own_ship_convention():
    """A TS and the own ship at the same eta have the same MuJoCo pose."""
    sim = cse1.Simulator(target_ships=1)
    eta = (3.0, 4.0, 0.9)
    sim.reset(eta=eta)
    sim.set_target_ships([eta])
    mujoco.mj_forward(sim.model, sim.data)
    hull = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, "hull")
    (ts,) = target_ship_bodies(sim.model)
    np.testing.assert_allclose(sim.data.xpos[ts], sim.data.xpos[hull], atol=1e-12)
    np.testing.assert_allclose(sim.data.xmat[ts], sim.data.xmat[hull], atol=1e-12)


def test_fewer_poses_park_the_rest_and_reset_parks_all():
    sim = cse1.Simulator(target_ships=3)
    sim.set_target_ships([(1, 2, 0), (3, 4, 0), (5, 6, 0)])
    sim.set_target_ships([(7.0, 8.0, 0.5)])
    np.testing.assert_allclose(sim.data.mocap_pos[0], (7.0, -8.0, 0.0))
    np.testing.assert_allclose(sim.data.mocap_pos[1:], np.tile(TS_PARK, (2, 1)))
    np.testing.assert_allclose(sim.data.mocap_quat[1:], np.tile((1.0, 0, 0, 0), (2, 1)))
    assert sim.target_ship_poses.shape == (1, 3)
    sim.set_target_ships(np.zeros((0, 3)))
    np.testing.assert_allclose(sim.data.mocap_pos, np.tile(TS_PARK, (3, 1)))
    sim.set_target_ships([(7.0, 8.0, 0.5)])
    sim.reset()
    np.testing.assert_allclose(sim.data.mocap_pos, np.tile(TS_PARK, (3, 1)))
    assert sim.target_ship_poses.shape == (0, 3)


# ----------------------------------------------------------------------------------- physics


@pytest.mark.parametrize("hydrodynamics", [True, False])
def test_moving_target_ships_leaves_the_physics_bit_for_bit(hydrodynamics):
    plain = cse1.Simulator(hydrodynamics=hydrodynamics)
    with_ts = cse1.Simulator(target_ships=3, hydrodynamics=hydrodynamics)
    for s in (plain, with_ts):
        s.reset(eta=(1.0, -2.0, 0.3), nu=(0.2, 0.05, 0.1))
    for k in range(600):
        u = (0.8, 0.2 * math.sin(k / 30), 0.7, -0.1, 0.5 * math.cos(k / 50))
        tau = (0.1, 0.02, 0.01 * math.sin(k / 40))
        # the TS jump around every step, one of them onto the own ship
        with_ts.set_target_ships([(0.01 * k, -0.02 * k, 0.003 * k), tuple(with_ts.eta), (-3.0, 1.0, 2.0 + k)])
        plain.step(tau=tau, u=u)
        with_ts.step(tau=tau, u=u)
    np.testing.assert_array_equal(with_ts.data.qpos, plain.data.qpos)
    np.testing.assert_array_equal(with_ts.data.qvel, plain.data.qvel)
    np.testing.assert_array_equal(with_ts.acceleration(tau=(0.3, 0, 0)), plain.acceleration(tau=(0.3, 0, 0)))
    assert with_ts.model.nv == plain.model.nv == 3


# -------------------------------------------------------------------------------- bad input


def test_bad_target_ship_poses():
    sim = cse1.Simulator(target_ships=2)
    with pytest.raises(ShapeError, match=r"shape \(3,\)"):
        sim.set_target_ships([1.0, 2.0, 0.0])  # one pose must still be (1, 3)
    with pytest.raises(ShapeError, match=r"shape \(2, 2\)"):
        sim.set_target_ships([[1.0, 2.0], [3.0, 4.0]])
    with pytest.raises(ShapeError):
        sim.set_target_ships("north")
    with pytest.raises(ShapeError):
        sim.set_target_ships([[1.0, 2.0, 0.0], [1.0, 2.0]])
    with pytest.raises(NonFiniteError, match=r"\[1\].*nan"):
        sim.set_target_ships([[1.0, 2.0, 0.0], [1.0, float("nan"), 0.0]])
    with pytest.raises(NonFiniteError, match="inf"):
        sim.set_target_ships([[1.0, 2.0, float("inf")]])
    with pytest.raises(ParameterError, match="3 target-ship poses.*has 2 target-ship bodies"):
        sim.set_target_ships(np.zeros((3, 3)))
    with pytest.raises(ParameterError, match="out of range"):
        sim.set_target_ships([[2e6, 0.0, 0.0]])
    # a failed call changes nothing
    np.testing.assert_allclose(sim.data.mocap_pos, np.tile(TS_PARK, (2, 1)))
    sim.close()
    with pytest.raises(ModelError, match="closed"):
        sim.set_target_ships([[0.0, 0.0, 0.0]])


def test_model_without_target_ships_names_the_count():
    sim = cse1.Simulator()
    assert sim.target_ship_count == 0
    sim.set_target_ships([])  # nothing to place: fine
    sim.set_target_ships(np.zeros((0, 3)))
    with pytest.raises(ParameterError, match="has 0 target-ship bodies"):
        sim.set_target_ships([[1.0, 2.0, 0.0]])


def test_non_mocap_body_named_like_a_target_ship_is_refused():
    spec = mujoco.MjSpec.from_file(str(cse1.physics.sim.default_model_path()))
    spec.worldbody.add_body(name="ts0").add_geom(size=[0.1, 0, 0], contype=0, conaffinity=0)
    with pytest.raises(ModelError, match="mocap"):
        cse1.Simulator(model=spec.compile())
    from cse1.viz.render import Renderer

    with pytest.raises(ModelError, match="mocap"):  # before any OpenGL context is made
        Renderer(spec.compile(), width=W, height=H)


# --------------------------------------------------------------------------------- rendering


def _changed(img, base, tol=30):
    return np.abs(img.astype(int) - base.astype(int)).max(axis=-1) > tol


def _project(r, point, cam_name="chase"):
    """Pixel (row, col) of a MuJoCo world point seen by a named camera of the renderer."""
    m, d = r.model, r._data
    cid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, cam_name)
    c, R = d.cam_xpos[cid], d.cam_xmat[cid].reshape(3, 3)
    v = R.T @ (np.asarray(point) - c)  # camera frame: x right, y up, looking along -z
    f = 0.5 * r.height / math.tan(math.radians(m.cam_fovy[cid]) / 2)
    return r.height / 2 - f * v[1] / -v[2], r.width / 2 + f * v[0] / -v[2]


@needs_gl
def test_chase_frame_shows_the_target_ship_hull():
    from cse1.viz.render import Renderer

    ts = (3.0, 0.3, 0.8)  # ahead of the own ship, which looks North
    with Renderer(load_model(target_ships=2), width=W, height=H) as r:
        assert r.target_ship_count == 2
        r.set_target_ships([ts])
        shown = r.render((0.0, 0.0, 0.0), view="chase", annotate=False)
        r.set_target_ships([(200.0, 200.0, 0.0)])  # far away, out of the picture
        away = r.render((0.0, 0.0, 0.0), view="chase", annotate=False)
        r.set_target_ships([])
        hidden = r.render((0.0, 0.0, 0.0), view="chase", annotate=False)
        row, col = _project(r, (ts[0], -ts[1], 0.1))
    with Renderer(width=W, height=H) as plain:
        base = plain.render((0.0, 0.0, 0.0), view="chase", annotate=False)
    np.testing.assert_array_equal(hidden, base)  # hidden bodies leave no trace
    np.testing.assert_array_equal(away, base)
    mask = _changed(shown, base)
    rows, cols = np.nonzero(mask)
    assert rows.size > 30  # a hull of some pixels, ...
    assert abs(np.median(rows) - row) < 6 and abs(np.median(cols) - col) < 6  # where it should be
    assert rows.min() > 0.1 * H and rows.max() < 0.6 * H  # in the upper half, ahead of the own ship


@needs_gl
@pytest.mark.parametrize("psi", [0.5, -0.5, 1.9])
def test_chart_frame_puts_the_hull_at_the_pose_along_the_heading(psi):
    from cse1.viz.render import ChartView, Renderer

    view = ChartView(center=(0.0, 0.0), height=4.0)  # 30 px per metre
    with Renderer(load_model(target_ships=1), width=W, height=H) as r:
        base = r.render((-30.0, 30.0, 0.0), view=view, annotate=False)
        r.set_target_ships([TargetShip(0.4, -0.6, psi=psi)])  # TargetShip snapshots work too
        img = r.render((-30.0, 30.0, 0.0), view=view, annotate=False)
    rows, cols = np.nonzero(_changed(img, base, tol=15))
    (want_r, want_c), = view.pixel([[0.4, -0.6]], W, H)
    assert rows.size > 200
    assert abs(rows.mean() - want_r) < 2.5 and abs(cols.mean() - want_c) < 2.5
    # the long axis of the hull's pixels is the heading: (d row, d col) = (-cos psi, sin psi)
    cov = np.cov(np.vstack([rows, cols]))
    axis = np.linalg.eigh(cov)[1][:, -1]
    assert abs(axis @ np.array([-math.cos(psi), math.sin(psi)])) > math.cos(math.radians(8))
    length = 4 * math.sqrt(np.linalg.eigh(cov)[0][-1])  # ~ length of a uniform bar
    assert 0.8 * 1.105 * 30 < length < 1.25 * 1.105 * 30


@needs_gl
def test_overlay_target_ships_drive_the_bodies():
    from cse1.viz.render import Renderer

    ov = Overlays(target_ships=(TargetShip(3.0, 0.3, 0.8, radius=1.0), TargetShip(4.0, -2.0, 0.0),
                                TargetShip(5.0, 2.0, 1.0)))
    with Renderer(load_model(target_ships=2), width=W, height=H) as r:
        r.render((0.0, 0.0, 0.0), view="chase", overlays=ov, annotate=False)
        d, m = r._data, r.model
        ids = target_ship_bodies(m)
        np.testing.assert_allclose(d.xpos[ids[0]], (3.0, -0.3, 0.0), atol=1e-12)
        np.testing.assert_allclose(d.xpos[ids[1]], (4.0, 2.0, 0.0), atol=1e-12)
        scene = r._renderer.scene
        drawn = {int(scene.geoms[i].objid) for i in range(scene.ngeom)
                 if scene.geoms[i].objtype == mujoco.mjtObj.mjOBJ_GEOM
                 and scene.geoms[i].category != mujoco.mjtCatBit.mjCAT_DECOR}
        ts_geoms = {g for b in ids for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b])}
        assert ts_geoms <= drawn  # both bodies are in the scene
        # the third TS has no body: it keeps the overlay's ellipsoid hull, the others do not
        ell = [g for g in (scene.geoms[i] for i in range(scene.ngeom))
               if g.type == mujoco.mjtGeom.mjGEOM_ELLIPSOID and g.category == mujoco.mjtCatBit.mjCAT_DECOR]
        assert len(ell) == 1
        np.testing.assert_allclose(ell[0].pos[:2], (5.0, -2.0), atol=1e-6)
        # one TS left: the second body is hidden (not in the scene at all)
        r.render((0.0, 0.0, 0.0), view="chase", overlays=ov.replace(target_ships=ov.target_ships[:1]), annotate=False)
        drawn = {int(scene.geoms[i].objid) for i in range(scene.ngeom)
                 if scene.geoms[i].objtype == mujoco.mjtObj.mjOBJ_GEOM
                 and scene.geoms[i].category != mujoco.mjtCatBit.mjCAT_DECOR}
        b1 = set(range(m.body_geomadr[ids[1]], m.body_geomadr[ids[1]] + m.body_geomnum[ids[1]]))
        assert not (b1 & drawn)


@needs_gl
def test_rendering_a_simulator_shows_its_target_ships():
    from cse1.viz.render import Renderer

    sim = cse1.Simulator(target_ships=1)
    sim.set_target_ships([(3.0, 0.3, 0.8)])
    with Renderer(sim.model, width=W, height=H) as r:
        img = r.render(sim, view="chase", annotate=False)
        np.testing.assert_allclose(r._data.xpos[target_ship_bodies(r.model)[0]], (3.0, -0.3, 0.0), atol=1e-12)
        sim.set_target_ships([])
        empty = r.render(sim, view="chase", annotate=False)
    assert _changed(img, empty).sum() > 30
    # rendering copies the model: the simulator's stays as it was
    assert np.all(sim.model.geom_group[sim.model.body_geomadr[target_ship_bodies(sim.model)[0]]] == 0)


def _result(T=2.0):
    t = np.linspace(0.0, T, 21)
    eta = np.column_stack([0.2 * t, 0.0 * t, 0.05 * t])
    return SimpleNamespace(t=t, eta=eta)


@needs_gl
def test_render_frames_builds_a_model_with_target_ships():
    from cse1.viz import render

    res = _result()
    ov = Overlays(target_ships=(TargetShip(3.0, 0.3, 0.8, radius=1.0), TargetShip(4.0, -1.5, -0.4)))
    frames = list(render.render_frames(res, fps=2, view="chase", overlays_at=ov, width=W, height=H))
    assert len(frames) == 5
    poses = render._interp_pose(res.t, res.eta, render.frame_times(0.0, 2.0, 2))
    assert render._ts_model(4) is render._ts_model(4)  # cached by count
    with render.Renderer(render._ts_model(4), width=W, height=H) as r:
        want = r.render(poses[2], view="chase", overlays=ov, time=1.0)
    np.testing.assert_array_equal(frames[2], want)
    # and it differs from a model without target-ship bodies (overlay ellipsoids only)
    plain = list(render.render_frames(res, fps=2, view="chase", overlays_at=ov, width=W, height=H, model=load_model()))
    assert _changed(frames[2], plain[2]).sum() > 30
    # the cached model is not changed by rendering
    m4 = render._ts_model(4)
    assert np.all(m4.geom_group == 0)


@needs_gl
def test_render_frames_grows_the_model_when_more_target_ships_appear():
    from cse1.viz import render

    res = _result()
    ships = [TargetShip(3.0 + 0.5 * k, -3.0 + k, 0.3 * k) for k in range(6)]

    def overlays_at(t, eta):  # none at first, then more and more
        return Overlays(target_ships=tuple(ships[: int(round(2.5 * t))]))

    frames = list(render.render_frames(res, fps=2, view="chase", overlays_at=overlays_at, inset="top",
                                       width=W, height=H))
    times = render.frame_times(0.0, 2.0, 2)
    poses = render._interp_pose(res.t, res.eta, times)
    with render.Renderer(render._ts_model(8), width=W, height=H) as r:
        for k in (0, 2, 4):  # 0, 2 and 5 target ships: all drawn as hulls, like with 8 bodies
            want = r.render(poses[k], view="chase", overlays=overlays_at(times[k], poses[k]), time=float(times[k]))
            pip_free = (slice(None, -2 * (H // 6) - 10), slice(None))  # outside the inset
            np.testing.assert_array_equal(frames[k][pip_free], want[pip_free])
