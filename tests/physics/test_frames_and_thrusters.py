"""Frame signs, the MJCF geometry, and thruster forces against Table 6.2.1 and App. C."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import cse1
from cse1.physics import frames
from cse1.physics.thrusters import (
    ACTUATOR_NAMES,
    ThrusterLayout,
    ThrusterLimits,
    extended_thrust_matrix,
    saturate,
    vsp_polar,
)
from cse1.physics.vessel import VesselParams, rotation

# --------------------------------------------------------------------------------------------
# frames
# --------------------------------------------------------------------------------------------


def test_positive_yaw_moment_turns_to_starboard():
    sim = cse1.Simulator()
    sim.step(tau=(0.0, 0.0, 0.5), n=100)
    assert sim.eta[2] > 0.01  # psi grows: clockwise seen from above, North towards East
    assert sim.nu[2] > 0


def test_heading_north_with_positive_sway_moves_east():
    sim = cse1.Simulator()
    sim.reset(eta=(0.0, 0.0, 0.0), nu=(0.0, 0.1, 0.0))
    sim.step(n=50)
    x, y, _ = sim.eta
    assert y > 0.03 and abs(x) < 1e-3 * y


@pytest.mark.parametrize(
    "psi, direction",
    [(0.0, (1, 0)), (math.pi / 2, (0, 1)), (math.pi, (-1, 0)), (-math.pi / 2, (0, -1))],
)
def test_surge_moves_along_the_heading(psi, direction):
    sim = cse1.Simulator()
    sim.reset(eta=(0.0, 0.0, psi), nu=(0.2, 0.0, 0.0))
    sim.step(n=20)
    d = sim.eta[:2] / np.linalg.norm(sim.eta[:2])
    np.testing.assert_allclose(d, direction, atol=1e-9)


def test_mujoco_world_pose_maps_to_eta():
    """The hull body's MuJoCo position and orientation, mapped by cse1.physics.frames, give eta."""
    sim = cse1.Simulator()
    eta = (4.0, -7.0, 2.2)
    sim.reset(eta=eta)
    hull = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, "hull")
    np.testing.assert_allclose(frames.mujoco_to_ned(sim.data.xpos[hull])[:2], eta[:2])
    np.testing.assert_allclose(sim.data.xquat[hull], frames.heading_to_mujoco_quat(eta[2]), atol=1e-12)
    # the bow points along the heading, the starboard VSP is to starboard
    bow = frames.mujoco_to_ned(sim.data.site_xpos[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "bt")])
    vsp2 = frames.mujoco_to_ned(sim.data.site_xpos[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "vsp2")])
    heading = np.array([math.cos(eta[2]), math.sin(eta[2])])
    starboard = np.array([-math.sin(eta[2]), math.cos(eta[2])])
    rel_bow = bow[:2] - np.array(eta[:2])
    rel_vsp2 = vsp2[:2] - np.array(eta[:2])
    assert rel_bow @ heading == pytest.approx(0.3875)
    assert rel_vsp2 @ starboard == pytest.approx(0.055)
    assert rel_vsp2 @ heading == pytest.approx(-0.4574)


def test_frame_maps_are_their_own_inverse():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(frames.mujoco_to_ned(frames.ned_to_mujoco(p)), p)
    np.testing.assert_allclose(frames.mujoco_to_body(frames.body_to_mujoco(p)), p)
    np.testing.assert_allclose(frames.ned_to_mujoco([1.0, 2.0]), [1.0, -2.0, 0.0])


def test_rotation_matrix_properties():
    for psi in np.linspace(-4, 4, 9):
        R = rotation(psi)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)  # (A.6a)
        assert np.linalg.det(R) == pytest.approx(1.0)


# --------------------------------------------------------------------------------------------
# the MJCF
# --------------------------------------------------------------------------------------------


def _hull_extent(model):
    """Bounding box of the hull body's geoms in its own frame (axis-aligned primitives)."""
    hull = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hull")
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != hull:
            continue
        t, size, pos = model.geom_type[g], model.geom_size[g], model.geom_pos[g]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, model.geom_quat[g])
        R = R.reshape(3, 3)
        if t == mujoco.mjtGeom.mjGEOM_BOX or t == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            half = np.abs(R) @ size
        elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
            half = np.abs(R) @ np.array([size[0], size[0], size[1]])
        else:
            continue
        lo, hi = np.minimum(lo, pos - half), np.maximum(hi, pos + half)
    return lo, hi


def test_mjcf_main_dimensions_are_table_6_2_1a():
    model = cse1.physics.sim.load_model()
    lo, hi = _hull_extent(model)
    assert hi[0] - lo[0] == pytest.approx(1.105, abs=1e-6)  # L over all
    assert hi[1] - lo[1] == pytest.approx(0.248, abs=1e-6)  # B


def test_mjcf_file_inertia_is_table_A1():
    model = cse1.physics.sim.load_model()  # the file as written, before the Simulator touches it
    p = VesselParams()
    hull = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hull")
    assert model.body_mass[hull] == pytest.approx(p.m)
    np.testing.assert_allclose(model.body_ipos[hull], [p.x_g, 0, 0])
    # I_z about the body origin CO = inertia about the CG + m x_g^2 (parallel axes)
    assert model.body_inertia[hull][2] + p.m * p.x_g**2 == pytest.approx(p.I_z, rel=1e-7)


def test_simulator_mass_matrix_is_M_RB_of_table_A1():
    for p in (VesselParams(), VesselParams.lab_code()):
        sim = cse1.Simulator(params=p)
        M = np.zeros((3, 3))
        mujoco.mj_fullM(sim.model, sim.data, M)  # at eta = 0, joint space is {b}
        np.testing.assert_allclose(M, cse1.physics.vessel.rigid_body_mass_matrix(p), rtol=1e-12, atol=1e-12)


def test_mjcf_thruster_sites_are_table_6_2_1b():
    model = cse1.physics.sim.load_model()
    layout = ThrusterLayout()
    for name, (x, y) in (("vsp1", layout.vsp1), ("vsp2", layout.vsp2), ("bt", layout.bt)):
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        pos_b = frames.mujoco_to_body(model.site_pos[sid])
        np.testing.assert_allclose(pos_b[:2], (x, y))


def test_mjcf_has_water_light_and_top_camera():
    model = cse1.physics.sim.load_model()
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "water") >= 0
    assert model.nlight >= 1
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "top")
    assert cam >= 0
    # the top camera looks straight down with North up and East right in the image
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.cam_quat[cam])
    R = R.reshape(3, 3)  # columns: camera x (image right), y (image up), z (backwards)
    np.testing.assert_allclose(frames.mujoco_to_ned(R[:, 0]), [0, 1, 0], atol=1e-9)  # East
    np.testing.assert_allclose(frames.mujoco_to_ned(R[:, 1]), [1, 0, 0], atol=1e-9)  # North
    np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-9)  # looks down


# --------------------------------------------------------------------------------------------
# thrusters
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("k", range(5))
@pytest.mark.parametrize("psi", [0.0, 1.1, -2.5])
def test_each_actuator_alone_gives_the_force_the_geometry_says(k, psi):
    """MuJoCo's actuator force (joint space, mapped to {b}) equals a column of B_e (C.5)."""
    sim = cse1.Simulator()
    sim.reset(eta=(1.0, 2.0, psi))
    f = 0.7
    sim.data.ctrl[:] = 0.0
    sim.data.ctrl[k] = f
    mujoco.mj_forward(sim.model, sim.data)
    tau_b = rotation(psi).T @ sim.data.qfrc_actuator
    b_e = extended_thrust_matrix(ThrusterLayout())
    np.testing.assert_allclose(tau_b, f * b_e[:, k], atol=1e-12)
    assert mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_ACTUATOR, k) == ACTUATOR_NAMES[k]


def test_moment_row_of_C5_as_printed_has_the_wrong_sign():
    """Forward thrust on the port VSP1 alone turns the boat to starboard (N > 0)."""
    layout = ThrusterLayout()
    printed_row = np.array([layout.vsp1[1], layout.vsp1[0], layout.vsp2[1], layout.vsp2[0], layout.bt[0]])
    b_e = extended_thrust_matrix(layout)
    assert b_e[2, 0] == pytest.approx(0.055) and printed_row[0] == pytest.approx(-0.055)
    sim = cse1.Simulator()
    sim.step(u=(1.0, 0.0, 0.0, 0.0, 0.0), n=200)
    assert sim.eta[2] > 0  # turned to starboard: the corrected sign


def test_saturation_keeps_direction_and_limits():
    lim = ThrusterLimits()
    u = saturate((3.0, 4.0, 0.1, -0.2, -10.0), lim)
    assert math.hypot(u[0], u[1]) == pytest.approx(lim.vsp_max)
    assert u[1] / u[0] == pytest.approx(4.0 / 3.0)
    np.testing.assert_allclose(u[2:4], (0.1, -0.2))  # inside the disc: untouched
    assert u[4] == -lim.bt_max
    polar = vsp_polar(u)
    assert polar[0] == pytest.approx(lim.vsp_max)
    assert polar[1] == pytest.approx(math.atan2(4, 3))


def test_thruster_limits_reach_mujoco():
    lim = ThrusterLimits(vsp_max=0.5, bt_max=0.8)
    sim = cse1.Simulator(limits=lim)
    np.testing.assert_allclose(sim.model.actuator_ctrlrange[:, 1], [0.5, 0.5, 0.5, 0.5, 0.8])
    sim.step(u=(5, 0, 5, 0, 5))
    np.testing.assert_allclose(sim.u, [0.5, 0, 0.5, 0, 0.8])
    np.testing.assert_allclose(sim.tau, extended_thrust_matrix() @ sim.u)
