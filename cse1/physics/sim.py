"""MuJoCo physics of CSEI with the thesis' hydrodynamics, exact added mass included.

:class:`Simulator` steps MuJoCo's rigid body (mass, inertia, rigid-body Coriolis) with the
passive-force callback of :mod:`cse1.physics.hydrodynamics`, so that the hull moves by the
3DOF maneuvering model (3.1.5) with App. A, in still water or a current (3.1.2); thrusters
are MuJoCo actuators (Table 6.2.1). :class:`SimResult` holds a run's time series;
:func:`load_model` and :func:`default_model_path` load ``mjcf/cse1.xml`` (optionally with
target-ship bodies, :func:`target_ship_bodies`). The callback is installed only while a
simulator steps, so any number coexist. Frames: qpos of the hull is eta = [x_N, y_E, psi]
and qvel is eta_dot (:mod:`cse1.physics.frames`). How and why: ``docs/physics.md``.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from cse1.errors import (
    ModelError,
    ModelNotFoundError,
    NonFiniteError,
    ParameterError,
    ShapeError,
    SimulationDivergedError,
)
from cse1.physics import hydrodynamics as _hydro
from cse1.physics.current import Current
from cse1.physics.frames import heading_to_mujoco_quat
from cse1.physics.thrusters import ACTUATOR_NAMES, ThrusterLimits, saturate
from cse1.physics.vessel import VesselParams, as_floats, as_vector3, rotation

__all__ = ["Simulator", "SimResult", "default_model_path", "load_model", "target_ship_bodies", "TS_PARK"]

_INTEGRATORS = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}

_ZERO5 = np.zeros(5)

#: Speeds beyond these are not a 1 m model boat any more: the state is taken as diverged.
MAX_SPEED = 50.0  # m/s
MAX_YAW_RATE = 200.0  # rad/s
MAX_DISTANCE = 1.0e6  # m


def default_model_path() -> Path:
    """Path of the CSEI MJCF (``mjcf/cse1.xml`` of the repository, or of the installed package)."""
    here = Path(__file__).resolve().parents[1]  # the cse1 package
    candidates = (
        here.parent / "mjcf" / "cse1.xml",  # source tree / editable install
        Path(sys.prefix) / "share" / "cse1" / "mjcf" / "cse1.xml",  # wheel install (data-files)
    )
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise ModelNotFoundError(f"cannot find the CSEI model cse1.xml (looked in {[str(c) for c in candidates]})")


def load_model(path: str | os.PathLike | None = None, target_ships: int = 0) -> mujoco.MjModel:
    """Load an MJCF file (default: CSEI) into a ``mujoco.MjModel`` with a clear error.

    ``target_ships`` = k > 0 adds k mocap bodies ``ts0`` .. ``ts{k-1}``: target ships (other
    vessels) drawn as tug-like hulls of primitives (grey-blue hull, white superstructure), with
    no degrees of freedom and no collisions, so the own ship's qpos, qvel and physics are those
    of the model without them. They start parked below the water (:data:`TS_PARK`); place them
    with :meth:`Simulator.set_target_ships` (or :class:`cse1.viz.render.Renderer`, from overlays).
    """
    k = _ts_count_arg(target_ships)
    p = default_model_path() if path is None else Path(path)
    if not p.is_file():
        raise ModelNotFoundError(f"model file not found: {str(p)!r}")
    try:
        base = mujoco.MjModel.from_xml_path(str(p))
    except ValueError as exc:  # MuJoCo's XML/compile errors
        raise ModelError(f"MuJoCo could not load {str(p)!r}: {exc}") from exc
    if k == 0:
        return base
    try:
        spec = mujoco.MjSpec.from_file(str(p))
    except ValueError as exc:
        raise ModelError(f"MuJoCo could not load {str(p)!r}: {exc}") from exc
    if spec.body("ts0") is not None:
        raise ModelError(f"{str(p)!r} already has a body named 'ts0'; cannot add target ships to it")
    _add_target_ship_bodies(spec, k)
    try:
        m = spec.compile()
    except ValueError as exc:
        raise ModelError(f"MuJoCo could not compile {str(p)!r} with {k} target ships: {exc}") from exc
    # The TS bodies must not change any model constant of the own ship's world: keep the
    # statistics (extent: znear/zfar of renders; mean mass/inertia/size) of the model without.
    m.stat.extent = base.stat.extent
    m.stat.center[:] = base.stat.center
    m.stat.meaninertia = base.stat.meaninertia
    m.stat.meanmass = base.stat.meanmass
    m.stat.meansize = base.stat.meansize
    return m


# --------------------------------------------------------------------------------------------
# target ships: mocap bodies (visual only)
# --------------------------------------------------------------------------------------------

#: Where unused target-ship bodies wait, in MuJoCo world coordinates [m]: under the (opaque)
#: water surface below the origin. ``mj_resetData`` puts them back here.
TS_PARK = (0.0, 0.0, -10.0)

#: Most target ships a model can be given.
MAX_TARGET_SHIPS = 256

# A tug-like hull of primitives, about CSEI's size (L = 1.105 m, B = 0.248 m over the fender
# band), in the body frame of MuJoCo (x forward, y port, z up; z = 0 is the waterline):
# (name, type, size, pos, rgba). Colours: grey-blue hull, white superstructure, a funnel with a
# band in the legend colour of target ships.
_TS_HULL = (0.36, 0.44, 0.54, 1.0)
_TS_DARK = (0.10, 0.11, 0.13, 1.0)
_TS_DECK = (0.27, 0.33, 0.41, 1.0)
_TS_WHITE = (0.95, 0.95, 0.93, 1.0)
_TS_WINDOW = (0.08, 0.14, 0.22, 1.0)
_TS_BAND = (0.85, 0.15, 0.12, 1.0)  # cse1.viz.style "target_ship"
_BOX = mujoco.mjtGeom.mjGEOM_BOX
_ELL = mujoco.mjtGeom.mjGEOM_ELLIPSOID
_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER
_TS_GEOMS = (
    ("hull_mid", _BOX, (0.36425, 0.12, 0.06), (-0.06425, 0.0, 0.0), _TS_HULL),
    ("hull_bow", _ELL, (0.2485, 0.12, 0.06), (0.30, 0.0, 0.0), _TS_HULL),
    ("hull_stern", _CYL, (0.12, 0.06, 0.0), (-0.4285, 0.0, 0.0), _TS_HULL),
    ("fender_mid", _BOX, (0.36425, 0.124, 0.012), (-0.06425, 0.0, 0.062), _TS_DARK),
    ("fender_bow", _ELL, (0.2525, 0.124, 0.012), (0.30, 0.0, 0.062), _TS_DARK),
    ("fender_stern", _CYL, (0.124, 0.012, 0.0), (-0.4285, 0.0, 0.062), _TS_DARK),
    ("deck", _BOX, (0.40, 0.112, 0.004), (-0.09, 0.0, 0.072), _TS_DECK),
    ("deck_bow", _ELL, (0.235, 0.112, 0.004), (0.30, 0.0, 0.072), _TS_DECK),
    ("deckhouse", _BOX, (0.19, 0.075, 0.04), (0.07, 0.0, 0.116), _TS_WHITE),
    ("wheelhouse", _BOX, (0.08, 0.08, 0.05), (0.18, 0.0, 0.206), _TS_WHITE),
    ("windows", _BOX, (0.082, 0.082, 0.014), (0.18, 0.0, 0.228), _TS_WINDOW),
    ("mast", _CYL, (0.008, 0.09, 0.0), (0.16, 0.0, 0.346), _TS_WHITE),
    ("funnel", _CYL, (0.034, 0.06, 0.0), (-0.08, 0.0, 0.216), _TS_WHITE),
    ("funnel_band", _CYL, (0.0345, 0.018, 0.0), (-0.08, 0.0, 0.258), _TS_BAND),
    ("winch", _BOX, (0.05, 0.06, 0.02), (-0.30, 0.0, 0.096), _TS_DARK),
)


def _ts_count_arg(k) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not (0 <= k <= MAX_TARGET_SHIPS):
        raise ParameterError(f"target_ships must be an integer in [0, {MAX_TARGET_SHIPS}], got {k!r}")
    return int(k)


def _add_target_ship_bodies(spec: "mujoco.MjSpec", k: int) -> None:
    """Add mocap bodies ``ts0`` .. ``ts{k-1}`` (visual geoms only) to the world of ``spec``."""
    for i in range(k):
        body = spec.worldbody.add_body(name=f"ts{i}", mocap=True, pos=list(TS_PARK), quat=[1.0, 0.0, 0.0, 0.0])
        for name, gtype, size, pos, rgba in _TS_GEOMS:
            body.add_geom(
                name=f"ts{i}_{name}", type=gtype, size=list(size), pos=list(pos), rgba=list(rgba),
                contype=0, conaffinity=0, group=0,
            )


def target_ship_bodies(model: mujoco.MjModel) -> tuple[int, ...]:
    """Body ids of the target ships ``ts0``, ``ts1``, ... of ``model`` (consecutive names).

    Raises ModelError if one of them is not a mocap body.
    """
    ids = []
    while True:
        name = f"ts{len(ids)}"
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            return tuple(ids)
        if model.body_mocapid[bid] < 0:
            raise ModelError(f"target-ship body {name!r} must be a mocap body (see cse1.physics.sim.load_model)")
        ids.append(bid)


def _as_ts_poses(poses, count: int) -> np.ndarray:
    """``poses`` as a finite (n, 3) float array of NE poses with n <= ``count``, or raise."""
    try:
        arr = np.array(poses, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"target-ship poses must be an (n, 3) array of (x North, y East, psi), got {poses!r}") from None
    if arr.size == 0:
        arr = arr.reshape(0, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ShapeError(f"target-ship poses must be an (n, 3) array of (x North, y East, psi), got shape {arr.shape}")
    if arr.shape[0] > count:
        raise ParameterError(
            f"got {arr.shape[0]} target-ship poses, but the model has {count} target-ship bodies "
            f"(make it with load_model(target_ships={arr.shape[0]}) or Simulator(target_ships={arr.shape[0]}))"
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        raise NonFiniteError(f"target-ship pose [{i}] must be finite, got {arr[i].tolist()} (column {j})")
    far = np.abs(arr[:, :2]) > MAX_DISTANCE
    if far.any():
        i = int(np.argwhere(far)[0][0])
        raise ParameterError(f"target-ship pose [{i}] position {arr[i, :2].tolist()} m is out of range (|x|, |y| <= {MAX_DISTANCE:g})")
    return arr


def _place_target_ships(d: mujoco.MjData, mocap_ids, poses: np.ndarray) -> None:
    """Write NE poses (n, 3) to the mocap bodies ``mocap_ids``; park the rest (no validation)."""
    n = len(poses)
    for k, mid in enumerate(mocap_ids):
        if k < n:
            x, y, psi = poses[k]
            d.mocap_pos[mid] = (x, -y, 0.0)  # {n} (North, East) -> MuJoCo (x North, y West)
            d.mocap_quat[mid] = heading_to_mujoco_quat(psi)  # -psi about +z
        else:
            d.mocap_pos[mid] = TS_PARK
            d.mocap_quat[mid] = (1.0, 0.0, 0.0, 0.0)


def _current_arg(current) -> Current:
    """``current`` as a :class:`Current` (None = none), or raise ParameterError."""
    if current is None:
        return Current()
    if not isinstance(current, Current):
        raise ParameterError(f"current must be a cse1.physics.current.Current or None, got {current!r}")
    return current


# --------------------------------------------------------------------------------------------
# the simulator
# --------------------------------------------------------------------------------------------


@dataclass
class SimResult:
    """Time series of a simulation run.

    Attributes
    ----------
    t : (n,) array, s
    eta : (n, 3) array, [x_N m, y_E m, psi rad]   (psi not wrapped: continuous)
    nu : (n, 3) array, [u m/s, v m/s, r rad/s] in {b}
    tau : (n, 3) array, total thruster + direct force in {b} [N, N, N m] applied from t[k]
    u : (n, 5) array, actuator commands after saturation [N] applied from t[k]
    """

    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    tau: np.ndarray
    u: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))


class Simulator:
    """CSEI on MuJoCo with the thesis' hydrodynamics (3.1.5, App. A).

    Parameters
    ----------
    model : str, os.PathLike, mujoco.MjModel or None
        MJCF path or a compiled model with CSEI's joints (``north``, ``east``, ``yaw``), hull
        body (``hull``) and actuators (:data:`cse1.physics.thrusters.ACTUATOR_NAMES`). Default: the
        bundled ``mjcf/cse1.xml``. A given ``MjModel`` is modified in place (time step, mass
        properties, control ranges).
    dt : float
        Physics time step [s] (Table 6.4.1: 0.01 s).
    params : VesselParams
        Hydrodynamic and rigid-body parameters. The hull's mass, CG and inertia in the MuJoCo
        model are set from these, so the physics and the equations never disagree.
    limits : ThrusterLimits
        Thrust limits; actuator control ranges are set from them.
    hydrodynamics : bool
        If False, no water: a bare rigid body in vacuum (for benchmarks and for lessons that
        compare). Thrusters and the direct force ``tau`` still act.
    integrator : {"RK4", "Euler", "implicit", "implicitfast"}
        MuJoCo integrator. RK4 (default) reproduces (3.1.5) to ~1e-10 m over 100 s; the
        semi-implicit Euler integrator is first order and does not.
    target_ships : int or None
        Number of target-ship mocap bodies (``ts0``, ``ts1``, ...; see :func:`load_model`). With a
        path or None as ``model``, the model is loaded with that many; a given ``MjModel`` must
        have exactly that many. None (default): whatever the model has (none in the bundled
        MJCF). Place them with :meth:`set_target_ships`; they never act on the own ship.
    current : cse1.physics.current.Current or None
        Ocean current (thesis (3.1.1b)-(3.1.2)): the hydrodynamics act on the velocity relative
        to the water, nu_r = nu - nu_c. None (default) = no current, the physics of (3.1.5)
        exactly. See :attr:`current`, :meth:`set_current`, :attr:`nu_r` and docs/physics.md.
        Needs ``hydrodynamics=True``.

    Notes
    -----
    ``step(tau, u)`` applies ``tau`` (a body-frame force [X, Y, N]) and the thruster commands
    ``u`` for one step; ``None`` means zero. ``tau`` is held constant *in the body frame*
    through the RK4 stages, like the thesis model's input. Each VSP command (x, y) is limited to
    the disc of radius ``limits.vsp_max`` and the BT to ``±limits.bt_max`` before it reaches
    MuJoCo; :attr:`u` tells what was applied.

    Examples
    --------
    >>> with Simulator() as sim:
    ...     sim.step(tau=(1.0, 0.0, 0.0), n=100)      # 1 s of a 1 N surge force from rest
    ...     round(float(sim.nu[0]), 3)                # u [m/s]
    0.061
    """

    def __init__(
        self,
        model: str | os.PathLike | mujoco.MjModel | None = None,
        dt: float = 0.01,
        params: VesselParams | None = None,
        limits: ThrusterLimits | None = None,
        hydrodynamics: bool = True,
        integrator: str = "RK4",
        target_ships: int | None = None,
        current: Current | None = None,
    ) -> None:
        if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating)):
            raise ParameterError(f"dt must be a number of seconds, got {dt!r}")
        if not math.isfinite(dt) or dt <= 0:
            raise ParameterError(f"dt must be positive and finite, got {dt!r} s")
        if dt > 0.5:
            raise ParameterError(f"dt = {dt!r} s is too large for CSEI's dynamics (use <= 0.5 s)")
        if integrator not in _INTEGRATORS:
            raise ParameterError(f"integrator must be one of {sorted(_INTEGRATORS)}, got {integrator!r}")
        self.params = VesselParams() if params is None else params
        self.limits = ThrusterLimits() if limits is None else limits
        if not isinstance(self.params, VesselParams):
            raise ParameterError(f"params must be a VesselParams, got {type(self.params).__name__}")
        if not isinstance(self.limits, ThrusterLimits):
            raise ParameterError(f"limits must be a ThrusterLimits, got {type(self.limits).__name__}")

        n_ts = None if target_ships is None else _ts_count_arg(target_ships)
        if isinstance(model, mujoco.MjModel):
            m = model
        elif model is None or isinstance(model, (str, os.PathLike)):
            m = load_model(model, target_ships=n_ts or 0)
        else:
            raise ModelError(f"model must be an MJCF path or a mujoco.MjModel, got {type(model).__name__}")
        ts_bodies = target_ship_bodies(m)
        if n_ts is not None and len(ts_bodies) != n_ts:
            raise ParameterError(
                f"target_ships = {n_ts}, but the given model has {len(ts_bodies)} target-ship bodies "
                f"(make it with cse1.physics.sim.load_model(target_ships={n_ts}))"
            )
        self._ts_bodies = ts_bodies
        self._ts_mocap = tuple(int(m.body_mocapid[b]) for b in ts_bodies)
        self._ts_poses = np.zeros((0, 3))
        self._model = m
        m.opt.timestep = float(dt)
        m.opt.integrator = _INTEGRATORS[integrator]
        self._dofs = self._find_joints(m)
        self._hull = self._find_body(m, "hull")
        self._act_ids = self._find_actuators(m)
        ids = list(self._act_ids)
        self._act_index = slice(None) if ids == list(range(m.nu)) else ids
        self._set_mass_properties(m)
        m.actuator_ctrlrange[list(self._act_ids)] = self.limits.ctrlrange()
        m.actuator_ctrllimited[list(self._act_ids)] = 1

        self._data = d = mujoco.MjData(m)
        mujoco.mj_setConst(m, d)
        self._b_e = self._actuator_matrix(m, d)
        self._tau_user = [0.0, 0.0, 0.0]
        self._u = np.zeros(5)
        self._qpos = d.qpos
        self._qvel = d.qvel
        self._ctrl = d.ctrl
        self._warnings0 = 0
        self._closed = False
        self.hydrodynamics = bool(hydrodynamics)
        self._current = _current_arg(current)
        if not self.hydrodynamics and not self._current.is_zero:
            raise ParameterError(
                f"a current ({self._current!r}) needs the water: this Simulator was made with hydrodynamics=False"
            )
        if self.hydrodynamics:
            clamp = np.array(m.actuator_ctrlrange, dtype=float)
            if m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL:
                clamp[:] = [-np.inf, np.inf]
            chain: list = [None]
            self._hydro_args = (
                d.qpos, d.qvel, d.ctrl, d.qfrc_applied, d.qfrc_passive,
                d.xfrc_applied[self._hull], d.xipos[self._hull], d.xpos[self._hull], self._dofs, self._act_ids, self._b_e, clamp, self._tau_user, self.params,
                d._address, chain,
            )
            self._installed = _hydro.Installed(self._hydro_handler(self._current), chain)
        else:
            self._installed = None
        # without hydrodynamics, a light callback still applies the direct force tau
        chain2: list = [None]
        self._bare_installed = _hydro.Installed(
            _hydro.make_tau_handler(d.qpos, d.qfrc_passive, self._dofs, self._tau_user, d._address, chain2), chain2
        )
        self.reset()

    # ---------------------------------------------------------------- the current
    def _hydro_handler(self, current: Current):
        """The hydrodynamic callback for ``current``."""
        return _hydro.make_hydro_handler(*self._hydro_args, current)

    @property
    def current(self) -> Current:
        """The ocean current (:class:`cse1.physics.current.Current`; ``Current()`` = none) acting on the hull."""
        return self._current

    def set_current(self, current: Current | None) -> None:
        """Use ``current`` (None = no current) from now on; the state is kept.

        A varying current is a function of the simulation time (:attr:`time`, which
        :meth:`reset` sets to 0). Inside ``with sim.hydrodynamics_installed():`` it takes effect
        at once.
        """
        self._check_open()
        cur = _current_arg(current)
        if self._installed is None:
            if not cur.is_zero:
                raise ParameterError(
                    f"a current ({cur!r}) needs the water: this Simulator was made with hydrodynamics=False"
                )
        else:
            self._installed.swap(self._hydro_handler(cur))
        self._current = cur

    @property
    def nu_r(self) -> np.ndarray:
        """Velocity relative to the water, nu_r = nu - nu_c (3.1.2) [m/s, m/s, rad/s] in {b}, now."""
        return self.nu - self._current.velocity_body(self.time, float(self.eta[2]))

    # ---------------------------------------------------------------- model checks and set-up
    @staticmethod
    def _find_joints(m: mujoco.MjModel) -> tuple[int, int, int]:
        want = {
            "north": (mujoco.mjtJoint.mjJNT_SLIDE, (1.0, 0.0, 0.0)),
            "east": (mujoco.mjtJoint.mjJNT_SLIDE, (0.0, -1.0, 0.0)),
            "yaw": (mujoco.mjtJoint.mjJNT_HINGE, (0.0, 0.0, -1.0)),
        }
        dofs = []
        for name, (jtype, axis) in want.items():
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ModelError(f"model has no joint named {name!r} (CSEI needs north, east, yaw)")
            if m.jnt_type[jid] != jtype or not np.allclose(m.jnt_axis[jid], axis):
                raise ModelError(
                    f"joint {name!r} must be a {'slide' if jtype == mujoco.mjtJoint.mjJNT_SLIDE else 'hinge'} "
                    f"with axis {axis} (so that qpos = eta), got type {int(m.jnt_type[jid])} axis "
                    f"{m.jnt_axis[jid].tolist()}"
                )
            dofs.append(int(m.jnt_dofadr[jid]))
        if m.nv != 3:
            raise ModelError(f"model must have exactly 3 degrees of freedom (surge, sway, yaw), has {m.nv}")
        return tuple(dofs)  # type: ignore[return-value]

    @staticmethod
    def _find_body(m: mujoco.MjModel, name: str) -> int:
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise ModelError(f"model has no body named {name!r}")
        return bid

    @staticmethod
    def _find_actuators(m: mujoco.MjModel) -> tuple[int, ...]:
        ids = []
        for name in ACTUATOR_NAMES:
            aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if aid < 0:
                raise ModelError(f"model has no actuator named {name!r} (needs {ACTUATOR_NAMES})")
            plain = (
                m.actuator_dyntype[aid] == mujoco.mjtDyn.mjDYN_NONE
                and m.actuator_gaintype[aid] == mujoco.mjtGain.mjGAIN_FIXED
                and m.actuator_biastype[aid] == mujoco.mjtBias.mjBIAS_NONE
                and not m.actuator_forcelimited[aid]
            )
            if not plain:
                raise ModelError(
                    f"actuator {name!r} must be a plain motor (no dynamics, fixed gain, no bias, no "
                    "forcerange): the added-mass callback has to know its force before MuJoCo does"
                )
            ids.append(aid)
        if m.nu != len(ids):
            raise ModelError(f"model must have exactly the actuators {ACTUATOR_NAMES}, has {m.nu}")
        return tuple(ids)

    def _set_mass_properties(self, m: mujoco.MjModel) -> None:
        p, b = self.params, self._hull
        i_cg = p.I_z - p.m * p.x_g**2  # parallel-axis theorem: Table A.1's I_z is about CO
        m.body_mass[b] = p.m
        m.body_ipos[b] = [p.x_g, 0.0, 0.0]
        m.body_iquat[b] = [1.0, 0.0, 0.0, 0.0]
        # roll and pitch have no joints; their inertias only need to be valid
        m.body_inertia[b] = [0.25 * i_cg, i_cg, i_cg]

    def _actuator_matrix(self, m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
        """Body-frame generalised force per unit command of each actuator, from MuJoCo itself.

        At eta = 0 the joint space is {b}; the moment arms times the gain give B_e.
        """
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        moment = np.zeros((m.nu, m.nv))
        mujoco.mju_sparse2dense(moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
        gains = m.actuator_gainprm[:, 0]
        b = (moment * gains[:, None]).T  # (nv, nu)
        return b[list(self._dofs)][:, list(self._act_ids)]

    # ---------------------------------------------------------------- state
    @property
    def model(self) -> mujoco.MjModel:
        """The ``mujoco.MjModel`` (treat as read-only; its mass and ranges come from params)."""
        return self._model

    @property
    def data(self) -> mujoco.MjData:
        """The ``mujoco.MjData`` of this simulator."""
        return self._data

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return float(self._model.opt.timestep)

    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self._data.time)

    @property
    def eta(self) -> np.ndarray:
        """Pose [x_N m, y_E m, psi rad] in {n} (psi continuous, not wrapped)."""
        q = self._qpos
        return np.array([q[self._dofs[0]], q[self._dofs[1]], q[self._dofs[2]]])

    @property
    def eta_dot(self) -> np.ndarray:
        """d eta / dt = R(psi) nu [m/s, m/s, rad/s]."""
        v = self._qvel
        return np.array([v[self._dofs[0]], v[self._dofs[1]], v[self._dofs[2]]])

    @property
    def nu(self) -> np.ndarray:
        """Body velocity [u m/s, v m/s, r rad/s] in {b} (x forward, y starboard), over ground.

        In a current the velocity through the water is :attr:`nu_r`.
        """
        eta = self.eta
        return rotation(eta[2]).T @ self.eta_dot

    @property
    def u(self) -> np.ndarray:
        """Actuator commands applied in the last step, after saturation [N], shape (5,)."""
        return self._u.copy()

    @property
    def tau(self) -> np.ndarray:
        """Total body force of the last step's inputs: B_e u + tau [N, N, N m]."""
        return self._b_e @ self._u + np.array(self._tau_user)

    # ---------------------------------------------------------------- target ships
    @property
    def target_ship_count(self) -> int:
        """Number of target-ship bodies (``ts0`` ..) in the model."""
        return len(self._ts_bodies)

    @property
    def target_ship_poses(self) -> np.ndarray:
        """The poses last given to :meth:`set_target_ships`, (n, 3) [m, m, rad] (a copy)."""
        return self._ts_poses.copy()

    def set_target_ships(self, poses: ArrayLike) -> None:
        """Place the target ships: ``poses`` (n, 3) of (x North, y East, psi) [m, m, rad] in {n}.

        Row k goes to body ``ts{k}``; n may be less than :attr:`target_ship_count` (the other
        bodies are parked below the water, :data:`TS_PARK`), not more. Writes ``data.mocap_pos``
        = (x, -y, 0) and ``data.mocap_quat`` = rotation by -psi about MuJoCo's +z (heading
        clockwise from North); MuJoCo's body poses (``data.xpos``) follow at the next step or
        ``mj_forward``. Mocap bodies have no degrees of freedom and no contacts: the own ship's
        motion is exactly that without them. :meth:`reset` parks them again.
        """
        self._check_open()
        arr = _as_ts_poses(poses, len(self._ts_bodies))
        _place_target_ships(self._data, self._ts_mocap, arr)
        arr.setflags(write=False)
        self._ts_poses = arr

    @property
    def thrust_matrix(self) -> np.ndarray:
        """B_e of the model as MuJoCo sees it, shape (3, 5): tau = B_e u in {b}."""
        return self._b_e.copy()

    def reset(self, eta: ArrayLike = (0.0, 0.0, 0.0), nu: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Set the state: pose ``eta`` = (x_N, y_E, psi) in {n} and body velocity ``nu``; t = 0."""
        self._check_open()
        eta = as_vector3(eta, "eta")
        nu = as_vector3(nu, "nu")
        if np.any(np.abs(eta[:2]) > MAX_DISTANCE):
            raise ParameterError(f"eta position {eta[:2].tolist()} m is out of range (|x|, |y| <= {MAX_DISTANCE:g})")
        d = self._data
        mujoco.mj_resetData(self._model, d)
        qd = rotation(eta[2]) @ nu
        for k, i in enumerate(self._dofs):
            d.qpos[i] = eta[k]
            d.qvel[i] = qd[k]
        self._tau_user[:] = [0.0, 0.0, 0.0]
        self._u[:] = 0.0
        d.ctrl[:] = 0.0
        self._ts_poses = np.zeros((0, 3))  # mj_resetData parked the target ships
        mujoco.mj_forward(self._model, d)
        self._warnings0 = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)

    # ---------------------------------------------------------------- stepping
    def step(self, tau: ArrayLike | None = None, u: ArrayLike | None = None, n: int = 1) -> None:
        """Advance ``n`` steps of ``dt`` with body force ``tau`` and thruster commands ``u``.

        Parameters
        ----------
        tau : array_like (3,) or None
            Body-frame generalised force [X N, Y N, N N m], applied directly (not through the
            thrusters, so not limited). None = zero.
        u : array_like (5,) or None
            Extended thruster commands u_e = [VSP1 x, VSP1 y, VSP2 x, VSP2 y, BT y] [N] in {b};
            saturated to the thrust limits. None = zero.
        n : int
            Number of steps with these inputs.
        """
        self._check_open()
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ParameterError(f"n must be a non-negative integer number of steps, got {n!r}")
        tau_v = (0.0, 0.0, 0.0) if tau is None else as_floats(tau, 3, "tau")
        u_v = _ZERO5 if u is None else saturate(u, self.limits)
        self._tau_user[:] = tau_v
        self._u[:] = u_v
        d, m = self._data, self._model
        d.ctrl[self._act_index] = u_v
        step = mujoco.mj_step
        if self._installed is None:
            if any(tau_v):  # no water, but the direct force still acts (held in {b})
                with self._bare_installed:
                    for _ in range(int(n)):
                        step(m, d)
            else:
                for _ in range(int(n)):
                    step(m, d)
        else:
            with self._installed:
                for _ in range(int(n)):
                    step(m, d)
        self._check_state()

    def acceleration(self, tau: ArrayLike | None = None, u: ArrayLike | None = None) -> np.ndarray:
        """Body acceleration nu_dot [m/s^2, m/s^2, rad/s^2] that MuJoCo computes now.

        Runs MuJoCo's forward dynamics (``mj_forward``, hydrodynamics included) at the current
        state with inputs ``tau`` and ``u`` as in :meth:`step`, without advancing time, and
        converts MuJoCo's joint acceleration: q_ddot = R(psi) nu_dot + R(psi) S(r) nu.
        The inputs become those of the next :meth:`step` only if passed there again.
        """
        self._check_open()
        tau_v = (0.0, 0.0, 0.0) if tau is None else tuple(as_vector3(tau, "tau").tolist())
        u_v = np.zeros(5) if u is None else saturate(u, self.limits)
        saved_tau, saved_ctrl = list(self._tau_user), self._data.ctrl.copy()
        d, m = self._data, self._model
        try:
            self._tau_user[:] = tau_v
            d.ctrl[list(self._act_ids)] = u_v
            if self._installed is None:
                with self._bare_installed:
                    mujoco.mj_forward(m, d)
            else:
                with self._installed:
                    mujoco.mj_forward(m, d)
            qacc = np.array([d.qacc[i] for i in self._dofs])
        finally:
            self._tau_user[:] = saved_tau
            d.ctrl[:] = saved_ctrl
        nu = self.nu
        psi = self.eta[2]
        return rotation(psi).T @ qacc - np.array([-nu[2] * nu[1], nu[2] * nu[0], 0.0])

    def hydrodynamics_installed(self):
        """Context manager that installs this simulator's hydrodynamics callback.

        For driving MuJoCo directly (``mujoco.mj_step(sim.model, sim.data)``,
        ``mujoco.mj_forward``, rollouts) with the water's forces; :meth:`step` does this for
        you. Other code's ``mjcb_passive`` is restored on exit.

        Example
        -------
        >>> sim = Simulator()
        >>> with sim.hydrodynamics_installed():
        ...     for _ in range(100):
        ...         mujoco.mj_step(sim.model, sim.data)
        """
        self._check_open()
        if self._installed is None:
            raise ModelError("this Simulator was made with hydrodynamics=False")
        return self._installed

    def _check_state(self) -> None:
        d = self._data
        bad_acc = int(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number) != self._warnings0
        q = self._qpos.tolist()
        v = self._qvel.tolist()
        ix, iy, ip = self._dofs
        ok = (
            not bad_acc
            and abs(q[ix]) < MAX_DISTANCE
            and abs(q[iy]) < MAX_DISTANCE
            and abs(q[ip]) < 1e6
            and math.hypot(v[ix], v[iy]) < MAX_SPEED
            and abs(v[ip]) < MAX_YAW_RATE
        )
        if not ok:
            raise SimulationDivergedError(
                f"simulation diverged at t = {d.time:.3f} s: eta = {[q[ix], q[iy], q[ip]]}, "
                f"eta_dot = {[v[ix], v[iy], v[ip]]}"
                + (" (MuJoCo reported a bad acceleration and reset the state)" if bad_acc else "")
                + "; check the inputs, the parameters and dt"
            )

    def run(
        self,
        tau_fn: Callable[[float, np.ndarray, np.ndarray], object] | None = None,
        T: float = 10.0,
        u_fn: Callable[[float, np.ndarray, np.ndarray], object] | None = None,
        progress: bool = False,
    ) -> SimResult:
        """Simulate ``T`` seconds from the current state with inputs from callables.

        Parameters
        ----------
        tau_fn : callable ``(t, eta, nu) -> tau`` or None
            Direct body force [X, Y, N] for the step starting at ``t`` (zero-order hold).
        T : float
            Duration [s]; rounded to a whole number of steps.
        u_fn : callable ``(t, eta, nu) -> u`` or None
            Thruster commands (5,) for the step starting at ``t``.
        progress : bool
            Print a progress line to stderr.

        Returns
        -------
        SimResult
            ``t``, ``eta``, ``nu`` at every step, including the start; ``tau`` and ``u`` hold
            the inputs applied from each sample (the last row repeats the last input).
        """
        if isinstance(T, bool) or not isinstance(T, (int, float, np.floating)) or not math.isfinite(T) or T < 0:
            raise ParameterError(f"T must be a non-negative number of seconds, got {T!r}")
        nsteps = int(round(T / self.dt))
        t = np.empty(nsteps + 1)
        eta = np.empty((nsteps + 1, 3))
        nu = np.empty((nsteps + 1, 3))
        taus = np.zeros((nsteps + 1, 3))
        us = np.zeros((nsteps + 1, 5))
        every = max(1, nsteps // 20)
        t0, dt = self.time, self.dt
        for k in range(nsteps + 1):
            # time from the step count, not MuJoCo's accumulated sum (which drifts by ~1e-12 s)
            t[k], eta[k], nu[k] = t0 + k * dt, self.eta, self.nu
            if k == nsteps:
                break
            tau = None if tau_fn is None else tau_fn(t[k], eta[k].copy(), nu[k].copy())
            u = None if u_fn is None else u_fn(t[k], eta[k].copy(), nu[k].copy())
            self.step(tau, u)
            taus[k], us[k] = self.tau, self._u
            if progress and (k % every == 0):
                print(f"\r  simulating {100 * k / nsteps:5.1f} %  (t = {t[k]:7.2f} s)", end="", file=sys.stderr)
        if nsteps:
            taus[-1], us[-1] = taus[-2], us[-2]
        if progress:
            print(f"\r  simulating 100.0 %  (t = {t[-1]:7.2f} s)", file=sys.stderr)
        return SimResult(t=t, eta=eta, nu=nu, tau=taus, u=us)

    # ---------------------------------------------------------------- lifetime
    def _check_open(self) -> None:
        if self._closed:
            raise ModelError("this Simulator is closed")

    def close(self) -> None:
        """Release this simulator; further use raises. Other simulators are unaffected."""
        self._installed = None
        self._closed = True

    def __enter__(self) -> "Simulator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else f"t={self.time:.2f}s eta={np.round(self.eta, 3).tolist()}"
        return f"<cse1.Simulator dt={self.dt} {state}>"
