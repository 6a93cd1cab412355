"""Seeing the boat: offscreen MuJoCo rendering, scene overlays, videos.

:class:`Renderer` (a context manager: it holds an OpenGL context) renders a simulator in the
views of :data:`VIEWS`: ``"chart"`` (orthographic, North up, East right, like the thesis' NE
plots; :meth:`ChartView.pixel` maps (x North, y East) to pixels), ``"chase"`` and ``"top"`` (the
cameras of ``mjcf/cse1.xml``). An :class:`cse1.guidance.overlays.Overlays` snapshot is drawn as
extra geoms in the scene, in the colours of :mod:`cse1.viz.style`, with a North arrow, a legend
and the time; target ships are drawn on the mocap hulls of
``cse1.physics.sim.load_model(target_ships=k)``. :func:`render_frames` and :func:`render_video`
render a logged run (:class:`cse1.physics.sim.SimResult`) at a frame rate of simulation time and
write MP4 or GIF (:func:`write_video`, :class:`VideoWriter`); :func:`show_video` shows one in a
notebook. Works without a display or GPU through OSMesa (:mod:`cse1.viz._gl`). Docs:
``docs/render.md``.
"""

from __future__ import annotations

import atexit
import copy
import functools
import math
import os
import sys
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterable, Iterator, Literal

import mujoco  # after cse1.viz._gl (imported by the line above through the package)
import numpy as np
from numpy.typing import ArrayLike

from cse1.checks import as_points
from cse1.errors import ParameterError, ShapeError, SystemDependencyError
from cse1.guidance.overlays import Overlays, TargetShip
from cse1.physics.frames import ned_to_mujoco
from cse1.viz import _gl, style

if TYPE_CHECKING:
    from cse1.physics.sim import Simulator

__all__ = [
    "ChartView",
    "Renderer",
    "VideoWriter",
    "render_frames",
    "render_video",
    "write_video",
    "video_frame_count",
    "show_video",
    "frame_times",
    "VIEWS",
]

VIEWS = ("chart", "chase", "top")

#: Geom group of hidden target-ship bodies (MjvOption draws groups 0-2 only, by default).
_HIDDEN_GROUP = 5

#: Height of overlays above the water [m] (flat things float just above the surface).
_Z = {"obstacle": 0.06, "region": 0.012, "detection": 0.008, "path": 0.05, "track": 0.045, "wp": 0.06}


# --------------------------------------------------------------------------------------------
# chart view geometry
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ChartView:
    """A North-up, East-right orthographic view of a rectangle of the NE plane.

    Parameters
    ----------
    center : (x, y)
        Point of {n} at the image centre [m] (North, East).
    height : float
        North extent shown, top to bottom [m]; the East extent is ``height * width_px /
        height_px``.
    """

    center: tuple[float, float]
    height: float

    def __post_init__(self) -> None:
        c = as_points(self.center, "center")
        if c.shape[0] != 1:
            raise ShapeError(f"center must be one point (x, y), got {self.center!r}")
        object.__setattr__(self, "center", (float(c[0, 0]), float(c[0, 1])))
        if not (isinstance(self.height, (int, float)) and math.isfinite(self.height) and self.height > 0):
            raise ParameterError(f"ChartView height must be a positive number of metres, got {self.height!r}")

    @classmethod
    def fit(cls, points: ArrayLike, margin: float = 0.08, min_height: float = 6.0,
            aspect: float = 4 / 3) -> "ChartView":
        """The smallest view holding ``points`` (n, 2) [m] with a relative ``margin``.

        ``aspect`` = image width / height (the East extent is ``aspect`` times the North one).
        """
        p = as_points(points, "points")
        lo, hi = p.min(axis=0), p.max(axis=0)
        north, east = hi[0] - lo[0], hi[1] - lo[1]
        h = max(north, east / aspect, min_height) * (1 + 2 * margin)
        return cls(center=(float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2)), height=float(h))

    def pixel(self, points: ArrayLike, width: int, height: int) -> np.ndarray:
        """Pixel (row, column) of NE points in a ``width`` x ``height`` image, (n, 2) floats.

        Row 0 is the top (North), column 0 the left (West).
        """
        p = as_points(points, "points")
        scale = height / self.height  # px per metre, the same both ways
        row = height / 2 - (p[:, 0] - self.center[0]) * scale
        col = width / 2 + (p[:, 1] - self.center[1]) * scale
        return np.column_stack([row, col])

    def metres_per_pixel(self, height_px: int) -> float:
        return self.height / height_px


# --------------------------------------------------------------------------------------------
# the renderer
# --------------------------------------------------------------------------------------------


#: Open renderers, closed at interpreter exit before Python tears modules down (PyOpenGL
#: cannot free a context then, and MuJoCo's Renderer would print errors from __del__).
_OPEN: "weakref.WeakSet[Renderer]" = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    for r in list(_OPEN):
        try:
            r.close()
        except Exception:
            pass


def _make_context_error(exc: BaseException) -> SystemDependencyError:
    backend = _gl.backend() or "default (GLFW)"
    if not _gl.osmesa_available():
        how = (
            f"offscreen rendering needs the OSMesa library, which is not installed. Install it with:\n"
            f"    {_gl.INSTALL_OSMESA}\n"
            "(`make demo` / `make test` do this when run as root), then restart Python."
        )
    elif "mujoco" in sys.modules and not _gl.CHOSEN_BY_CSE1 and _gl.backend() == "":
        how = (
            "MuJoCo was imported before cse1, so cse1 could not select OSMesa. Set MUJOCO_GL=osmesa "
            "in the environment (or import cse1 before mujoco) and restart Python."
        )
    else:
        how = "check that the OpenGL backend works here, or set MUJOCO_GL=osmesa (software rendering)."
    return SystemDependencyError(f"cannot create an OpenGL context (MUJOCO_GL = {backend}): {exc}. {how}")


class Renderer:
    """Offscreen renderer of CSEI scenes with overlays.

    Parameters
    ----------
    model : mujoco.MjModel, optional
        The model to draw (default: the bundled CSEI). A copy is used, so the simulator's model
        is never changed by rendering.
    width, height : int
        Image size [px] (default 640 x 480). The offscreen buffer of the model is enlarged when
        needed.
    max_geom : int
        Room for overlay geoms in the scene.

    Notes
    -----
    If the model has target-ship bodies (``ts0``, ``ts1``, ...; ``cse1.physics.sim.load_model(
    target_ships=k)``), :meth:`render` places them at the target ships of the overlays (in order),
    or at a simulator's (:meth:`cse1.Simulator.set_target_ships`) when no overlays are given, and
    hides the bodies not used; :meth:`set_target_ships` sets them by hand.

    Examples
    --------
    >>> with Renderer() as r:                     # doctest: +SKIP
    ...     img = r.render(sim, view="chart", overlays=Overlays(target=(40.5, 1.5)))
    """

    def __init__(self, model: "mujoco.MjModel | None" = None, width: int = 640, height: int = 480, max_geom: int = 10000):
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not (16 <= v <= 4096):
                raise ParameterError(f"{name} must be an integer number of pixels in [16, 4096], got {v!r}")
        if model is None:
            from cse1.physics.sim import load_model

            model = load_model()
        elif not isinstance(model, mujoco.MjModel):
            raise ParameterError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        self._model = copy.copy(model)
        vis = self._model.vis.global_
        vis.offwidth = max(int(vis.offwidth), int(width))
        vis.offheight = max(int(vis.offheight), int(height))
        self.width, self.height = int(width), int(height)
        self._data = mujoco.MjData(self._model)
        self._renderer = None
        # target-ship mocap bodies: their geoms, and the groups they are shown in (checked before an
        # OpenGL context exists: a bad model raises without leaking one)
        from cse1.physics.sim import target_ship_bodies

        m = self._model
        self._ts_bodies = target_ship_bodies(m)
        self._ts_mocap = tuple(int(m.body_mocapid[b]) for b in self._ts_bodies)
        self._ts_geoms = tuple(np.arange(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]) for b in self._ts_bodies)
        self._ts_group = tuple(m.geom_group[g].copy() for g in self._ts_geoms)
        self._ts_shown = 0
        self._place_ts(np.zeros((0, 3)))
        if _gl.headless() and _gl.backend() not in ("osmesa", "egl"):
            _gl.late_osmesa()
        if _gl.headless() and _gl.backend() not in ("osmesa", "egl"):
            raise _make_context_error(RuntimeError("no display, and no offscreen backend selected"))
        try:
            self._renderer = mujoco.Renderer(self._model, self.height, self.width, max_geom=max_geom)
        except Exception as exc:  # MuJoCo/PyOpenGL raise many kinds here
            raise _make_context_error(exc) from exc
        _OPEN.add(self)
        self._hull = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, "hull")
        self._qadr = [int(self._model.jnt_qposadr[mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_JOINT, n)])
                      for n in ("north", "east", "yaw")]
        self._cam = mujoco.MjvCamera()
        self._opt = mujoco.MjvOption()

    # ---------------------------------------------------------------- lifetime
    def close(self) -> None:
        """Free the OpenGL resources (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # a safety net; prefer `with` or close()
        try:
            self.close()
        except Exception:
            pass

    @property
    def model(self) -> "mujoco.MjModel":
        return self._model

    @property
    def target_ship_count(self) -> int:
        """Number of target-ship bodies (``ts0`` ..) of the model."""
        return len(self._ts_bodies)

    def set_target_ships(self, ships: ArrayLike | Iterable[TargetShip]) -> None:
        """Place the target-ship bodies for the next render (no physics).

        ``ships``: (n, 3) NE poses (x North, y East, psi) [m, m, rad], or a sequence of
        :class:`~cse1.guidance.overlays.TargetShip`; n <= :attr:`target_ship_count`, the other bodies are
        hidden. A later :meth:`render` with overlays places them from the overlays instead.
        """
        from cse1.physics.sim import _as_ts_poses

        ships = list(ships) if not isinstance(ships, np.ndarray) else ships
        if len(ships) and all(isinstance(ts, TargetShip) for ts in ships):
            ships = [(ts.x, ts.y, ts.psi) for ts in ships]
        self._place_ts(_as_ts_poses(ships, len(self._ts_bodies)))
        mujoco.mj_kinematics(self._model, self._data)
        mujoco.mj_camlight(self._model, self._data)

    def _place_ts(self, poses: np.ndarray) -> None:
        """Target-ship bodies at ``poses`` (n, 3), n <= count (not validated); hide the rest."""
        from cse1.physics.sim import _place_target_ships

        n = len(poses)
        _place_target_ships(self._data, self._ts_mocap, poses)
        m = self._model
        for k, geoms in enumerate(self._ts_geoms):
            # hidden: in a geom group the renderer's MjvOption does not draw (never in the scene)
            m.geom_group[geoms] = self._ts_group[k] if k < n else _HIDDEN_GROUP
        self._ts_shown = n

    def _ts_from(self, source, overlays: "Overlays | None") -> "np.ndarray | None":
        """Target-ship poses for a frame: the overlays', a simulator's, or None (unchanged)."""
        if not self._ts_bodies:
            return None
        if overlays is not None:
            ships = overlays.target_ships[: len(self._ts_bodies)]
            return np.array([(ts.x, ts.y, ts.psi) for ts in ships], dtype=float).reshape(-1, 3)
        poses = getattr(source, "target_ship_poses", None) if hasattr(source, "step") else None
        if poses is None:
            return None
        return np.asarray(poses, dtype=float).reshape(-1, 3)[: len(self._ts_bodies)]

    # ---------------------------------------------------------------- state
    def set_pose(self, eta: ArrayLike) -> None:
        """Put the boat at eta = (x_N, y_E, psi) for the next render (no physics)."""
        eta = np.asarray(eta, dtype=float)
        if eta.shape != (3,) or not np.all(np.isfinite(eta)):
            raise ShapeError(f"eta must be 3 finite numbers (x, y, psi), got {eta!r}")
        d = self._data
        for k, a in enumerate(self._qadr):
            d.qpos[a] = eta[k]
        mujoco.mj_kinematics(self._model, d)
        mujoco.mj_camlight(self._model, d)

    # ---------------------------------------------------------------- drawing
    def render(
        self,
        source: Simulator | ArrayLike | None = None,
        view: Literal["chart", "chase", "top"] | ChartView = "chart",
        overlays: Overlays | None = None,
        *,
        annotate: bool = True,
        time: float | None = None,
        line_width: float | None = None,
    ) -> np.ndarray:
        """Render one frame.

        Parameters
        ----------
        source : cse1.Simulator, (3,) eta, or None
            What pose to draw the boat in: a simulator's current pose, an eta, or the last pose
            set with :meth:`set_pose`.
        view : "chart", "chase", "top" or ChartView
            ``"chart"`` fits the overlays, the track and the boat.
        overlays : Overlays or None
        annotate : bool
            Draw the North arrow, the legend and the time on the image (2D).
        time : float or None
            Time shown in the annotation [s] (default: the simulator's time, if given one).
        line_width : float or None
            Width of drawn lines [m]; default: 3 px in the chart view.

        Returns
        -------
        numpy.ndarray, (height, width, 3) uint8
        """
        if self._renderer is None:
            raise ParameterError("this Renderer is closed")
        ts_poses = self._ts_from(source, overlays)
        if ts_poses is not None:
            self._place_ts(ts_poses)
        eta = self._pose_from(source)
        if ts_poses is not None and source is None:  # _pose_from ran no kinematics
            mujoco.mj_kinematics(self._model, self._data)
            mujoco.mj_camlight(self._model, self._data)
        if time is None and hasattr(source, "time"):
            time = float(source.time)
        chart = None
        if isinstance(view, ChartView):
            chart = view
        elif view == "chart":
            chart = self._fit_chart(eta, overlays)
        elif view in ("chase", "top"):
            chart = None
        else:
            raise ParameterError(f"view must be one of {VIEWS} or a ChartView, got {view!r}")

        r = self._renderer
        if chart is not None:
            cam = self._cam
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.orthographic = 1
            cam.lookat[:] = ned_to_mujoco(chart.center)
            cam.lookat[2] = 0.0
            cam.distance = 100.0
            cam.azimuth = 0.0  # with elevation -90: image up = +x (North), right = -y (East)
            cam.elevation = -90.0
            self._model.vis.global_.fovy = chart.height  # orthographic: frustum height in metres
            r.update_scene(self._data, cam, self._opt)
            width_m = line_width if line_width is not None else 3.0 * chart.metres_per_pixel(self.height)
        else:
            r.update_scene(self._data, view, self._opt)
            width_m = line_width if line_width is not None else 0.05
        if overlays is not None:
            _add_overlays(r.scene, overlays, eta, width_m, ts_bodies=self._ts_shown)
        if chart is not None:
            # the 1.1 m boat is a few pixels on a chart: mark it, at least 28 px long
            length = 28 * chart.metres_per_pixel(self.height)
            if length > 1.105:
                _own_ship_marker(r.scene, eta, length, width_m)
        img = r.render()
        if annotate:
            img = _annotate(img, overlays, time=time, north_up=chart is not None, view=view if chart is None else "chart")
        return img

    def _pose_from(self, source) -> np.ndarray:
        if source is None:
            return np.array([self._data.qpos[a] for a in self._qadr])
        if hasattr(source, "eta") and hasattr(source, "step"):
            eta = np.asarray(source.eta, dtype=float)
        else:
            eta = np.asarray(source, dtype=float)
        self.set_pose(eta)
        return eta

    def _fit_chart(self, eta, overlays: Overlays | None) -> ChartView:
        pts = np.vstack([np.asarray(eta[:2]).reshape(1, 2), _overlay_points(overlays)])
        return ChartView.fit(pts, aspect=self.width / self.height)


def _overlay_points(ov: Overlays | None) -> np.ndarray:
    """Points (k, 2) that a chart view of ``ov`` should contain."""
    pts = [np.zeros((0, 2))]
    if ov is None:
        return pts[0]
    for arr in (ov.waypoints, ov.path, ov.track):
        if arr is not None:
            pts.append(arr)
    if ov.target is not None:
        pts.append(np.array([ov.target]))
    if ov.obstacles is not None:
        nx, ny = ov.obstacles.shape
        pts.append(np.array([[0.0, 0.0], [nx * ov.cell[0], ny * ov.cell[1]]]))
    for ts in ov.target_ships:
        pts.append(np.array([[ts.x - ts.radius, ts.y - ts.radius], [ts.x + ts.radius, ts.y + ts.radius]]))
    for tr in ov.target_ship_tracks:
        pts.append(tr)
    for poly in ov.avoidance_regions:
        pts.append(poly)
    return np.vstack(pts)


# --------------------------------------------------------------------------------------------
# scene overlays (user geoms, not part of the model)
# --------------------------------------------------------------------------------------------

_IDENT = np.eye(3).flatten()
_OBJ_UNKNOWN = int(mujoco.mjtObj.mjOBJ_UNKNOWN)


def _room(scene, n: int = 1) -> bool:
    return scene.ngeom + n <= scene.maxgeom


def _geom(scene, gtype, size, pos, mat=_IDENT, rgba=(1, 1, 1, 1)) -> None:
    if not _room(scene):
        return
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, gtype, np.asarray(size, dtype=float), np.asarray(pos, dtype=float),
                        np.asarray(mat, dtype=float).flatten(), np.asarray(rgba, dtype=np.float32))
    g.category = mujoco.mjtCatBit.mjCAT_DECOR
    g.objtype = _OBJ_UNKNOWN  # mjv_initGeom keeps what the slot held last frame (a model geom's id)
    g.objid = -1
    scene.ngeom += 1


def _segment(scene, a_ne, b_ne, z, width, rgba) -> None:
    """A straight line of ``width`` [m] from a to b (NE points), as a thin flat box.

    Boxes are a dozen triangles; capsules would cost ~30x more in software rendering. The box is
    made half a width longer at each end so that consecutive segments join without gaps.
    """
    if not _room(scene):
        return
    a = ned_to_mujoco(a_ne)
    b = ned_to_mujoco(b_ne)
    d = b - a
    d[2] = 0.0
    length = float(np.hypot(d[0], d[1]))
    if length <= 1e-12:
        return
    ex = d / length
    ey = np.array([-ex[1], ex[0], 0.0])
    mat = np.column_stack([ex, ey, [0.0, 0.0, 1.0]])
    pos = 0.5 * (a + b)
    pos[2] = z
    _geom(scene, mujoco.mjtGeom.mjGEOM_BOX, (0.5 * length + 0.5 * width, 0.5 * width, 0.002), pos, mat, rgba)


def _simplify(pts: np.ndarray, min_step: float) -> np.ndarray:
    """Drop points closer than ``min_step`` [m] (along the line) to the last kept one.

    Segments shorter than a few pixels add geoms without adding anything visible; the first
    and the last point are always kept.
    """
    if len(pts) < 3 or min_step <= 0:
        return pts
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    bins = np.floor(s / min_step)
    keep = np.r_[True, bins[1:] != bins[:-1]]
    keep[-1] = True
    return pts[keep]


def _polyline(scene, pts, z, width, rgba, max_segments=400, dashed=False) -> None:
    pts = np.asarray(pts, dtype=float)
    if len(pts) < 2:
        return
    if not dashed:
        pts = _simplify(pts, 3.0 * width)
    if len(pts) > max_segments + 1:  # decimate, always keeping the last point
        idx = np.unique(np.r_[np.linspace(0, len(pts) - 1, max_segments + 1).astype(int), len(pts) - 1])
        pts = pts[idx]
    step = 2 if dashed else 1
    for k in range(0, len(pts) - 1, step):
        _segment(scene, pts[k], pts[k + 1], z, width, rgba)


def _dashed(pts, dash: float) -> np.ndarray:
    """Resample a polyline into points every ``dash`` metres (for dashed drawing)."""
    pts = np.asarray(pts, dtype=float)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    if s[-1] <= 0:
        return pts
    n = max(2, int(s[-1] / dash) + 1)
    si = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(si, s, pts[:, 0]), np.interp(si, s, pts[:, 1])])


def _triangle(scene, p0, p1, p2, z, rgba) -> None:
    """Filled triangle of NE points (mjGEOM_TRIANGLE spans p0, p0 + e1, p0 + e2)."""
    if not _room(scene):
        return
    a, b, c = (ned_to_mujoco(p) for p in (p0, p1, p2))
    e1, e2 = b - a, c - a
    e1[2] = e2[2] = 0.0
    mat = np.column_stack([e1, e2, [0.0, 0.0, 1.0]])
    a[2] = z
    _geom(scene, mujoco.mjtGeom.mjGEOM_TRIANGLE, (1.0, 1.0, 1.0), a, mat, rgba)


def _polygon(scene, poly, z, rgba) -> None:
    """Filled polygon (fan triangulation: exact for convex and star-shaped-from-vertex-0)."""
    poly = np.asarray(poly, dtype=float)
    for k in range(1, len(poly) - 1):
        _triangle(scene, poly[0], poly[k], poly[k + 1], z, rgba)


def _disk(scene, centre_ne, radius, z, rgba, thickness=0.004) -> None:
    pos = ned_to_mujoco(centre_ne)
    pos[2] = z
    _geom(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, (radius, thickness, 0.0), pos, rgba=rgba)


def _ring(scene, centre_ne, radius, z, width, rgba, n=72) -> None:
    n = int(min(n, max(12, 2 * np.pi * radius / (4 * width))))  # dashes of about 4 line widths
    a = np.linspace(0, 2 * np.pi, n + 1)
    pts = np.column_stack([centre_ne[0] + radius * np.cos(a), centre_ne[1] + radius * np.sin(a)])
    _polyline(scene, pts, z, width, rgba, dashed=True)


def _obstacle_boxes(obstacles: np.ndarray) -> list[tuple[int, int, int]]:
    """Runs of obstructed cells along each row i: (i, j_start, j_end_exclusive)."""
    runs = []
    for i in np.flatnonzero(obstacles.any(axis=1)):
        row = np.r_[False, obstacles[i], False].astype(np.int8)
        d = np.diff(row)
        starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
        runs.extend((int(i), int(s), int(e)) for s, e in zip(starts, ends))
    return runs


def _add_overlays(scene, ov: Overlays, eta, width: float, ts_bodies: int = 0) -> None:
    """Append the overlay geoms of ``ov`` to a MuJoCo scene (drawn in {n} via cse1.physics.frames).

    The first ``ts_bodies`` target ships are shown by mocap bodies of the model: they get no
    overlay hull (disk, ring and heading arrow only).
    """
    dX, dY = ov.cell
    if ov.detection_radius is not None:
        _disk(scene, eta[:2], ov.detection_radius, _Z["detection"], style.rgba("detection_region"))
        c = style.rgba("detection_region")
        _ring(scene, eta[:2], ov.detection_radius, _Z["detection"] + 0.002, width, (c[0], c[1], c[2], 0.9))
    for poly in ov.avoidance_regions:
        _polygon(scene, poly, _Z["region"], style.rgba("avoidance_region"))
        c = style.rgba("avoidance_region")
        _polyline(scene, np.vstack([poly, poly[:1]]), _Z["region"] + 0.002, width, (c[0], c[1], c[2], 0.9))
    if ov.obstacles is not None:
        rgba = style.rgba("obstacle")
        h = 0.5 * _Z["obstacle"] + 0.03
        for i, j0, j1 in _obstacle_boxes(ov.obstacles):
            centre = ((i + 0.5) * dX, 0.5 * (j0 + j1) * dY)
            pos = ned_to_mujoco(centre)
            pos[2] = h - 0.03
            _geom(scene, mujoco.mjtGeom.mjGEOM_BOX, (0.5 * dX, 0.5 * (j1 - j0) * dY, h), pos, rgba=rgba)
    if ov.track is not None:
        _polyline(scene, ov.track, _Z["track"], width, style.rgba("track"))
    for tr in ov.target_ship_tracks:
        _polyline(scene, _dashed(tr, 4 * width), _Z["track"], width, style.rgba("target_ship_track"), dashed=True)
    if ov.path is not None:
        _polyline(scene, ov.path, _Z["path"], width, style.rgba("path"))
    if ov.waypoints is not None:
        wps = ov.waypoints
        if len(wps) >= 2:
            _polyline(scene, _dashed(wps, 4 * width), _Z["wp"], 0.8 * width, style.rgba("wp_path"), dashed=True)
        for p in wps:
            pos = ned_to_mujoco(p)
            pos[2] = _Z["wp"]
            _geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, (2.0 * width, 0, 0), pos, rgba=style.rgba("waypoint"))
    if ov.target is not None:
        pos = ned_to_mujoco(ov.target)
        c = style.rgba("target")
        _disk(scene, ov.target, max(0.5, 4 * width), _Z["wp"], c, thickness=0.01)
        pos[2] = 0.5
        _geom(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, (0.05, 0.5, 0), pos, rgba=c)  # a pole, seen in 3D
    for k, ts in enumerate(ov.target_ships):
        _target_ship(scene, ts, width, hull=k >= ts_bodies)


def _own_ship_marker(scene, eta, length: float, width: float) -> None:
    """A hull-shaped marker of the own ship, ``length`` [m] long, pointing along its heading."""
    c = style.rgba("own_ship")
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    fwd = ned_to_mujoco((cp, sp))
    stbd = ned_to_mujoco((-sp, cp))
    mat = np.column_stack([fwd, stbd, np.cross(fwd, stbd)])
    pos = ned_to_mujoco(eta[:2])
    pos[2] = 0.3
    _geom(scene, mujoco.mjtGeom.mjGEOM_ELLIPSOID, (0.5 * length, 0.16 * length, 0.05), pos, mat, (c[0], c[1], c[2], 0.85))
    bow = np.asarray(eta[:2]) + 0.5 * length * np.array([cp, sp])
    _segment(scene, bow, bow + 0.5 * length * np.array([cp, sp]), 0.31, 1.2 * width, c)


def _target_ship(scene, ts: TargetShip, width: float, hull: bool = True) -> None:
    """Disk and ring of a TS, an arrow along its heading and (``hull``) an ellipsoid hull.

    ``hull=False``: a mocap body of the model is the hull (about CSEI's 1.105 m).
    """
    c = style.rgba("target_ship")
    centre = np.array([ts.x, ts.y])
    _disk(scene, centre, ts.radius, _Z["region"] + 0.004, (c[0], c[1], c[2], 0.22))
    _ring(scene, centre, ts.radius, _Z["region"] + 0.006, 0.7 * width, c, n=48)
    # hull: an ellipsoid along the heading, and an arrow showing it
    half_len = 0.5 * max(1.105, 1.2 * ts.radius) if hull else 0.5 * 1.105
    cp, sp = math.cos(ts.psi), math.sin(ts.psi)
    if hull:
        fwd = ned_to_mujoco((cp, sp))
        stbd = ned_to_mujoco((-sp, cp))
        mat = np.column_stack([fwd, stbd, np.cross(fwd, stbd)])
        pos = ned_to_mujoco(centre)
        pos[2] = 0.05
        _geom(scene, mujoco.mjtGeom.mjGEOM_ELLIPSOID, (half_len, 0.23 * half_len, 0.08), pos, mat, c)
    tip = centre + (half_len + max(ts.radius, 1.0)) * np.array([cp, sp])
    _segment(scene, centre + half_len * np.array([cp, sp]), tip, 0.09, width, c)


# --------------------------------------------------------------------------------------------
# 2D annotation: North arrow, legend, time
# --------------------------------------------------------------------------------------------


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: fixed bitmap font
        return ImageFont.load_default()


def _legend_entries(ov: Overlays | None) -> list[str]:
    names = ["own_ship"]
    if ov is None:
        return names
    present = {
        "track": ov.track is not None,
        "obstacle": ov.obstacles is not None and bool(np.any(ov.obstacles)),
        "target": ov.target is not None,
        "waypoint": ov.waypoints is not None,
        "path": ov.path is not None,
        "target_ship": bool(ov.target_ships),
        "detection_region": ov.detection_radius is not None,
        "avoidance_region": bool(ov.avoidance_regions),
    }
    return names + [k for k, v in present.items() if v]


def _annotate(img: np.ndarray, ov: Overlays | None, *, time: float | None, north_up: bool, view: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    h, w = img.shape[:2]
    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im, "RGBA")
    compact = h < 240 or w < 320  # small previews: North arrow and time only, no legend
    fs = max(8, h // 36)
    font = _font(fs)
    # legend, top left
    entries = [] if compact else _legend_entries(ov)
    pad, sw = fs // 2, fs
    box_w = int(fs * 11)
    box_h = pad * 2 + len(entries) * (fs + 4)
    if entries:
        draw.rectangle([4, 4, 4 + box_w, 4 + box_h], fill=(255, 255, 255, 190))
    for k, name in enumerate(entries):
        el = style.LEGEND[name]
        y = 4 + pad + k * (fs + 4)
        col = tuple(int(255 * c) for c in el.rgba[:3]) + (255,)
        draw.rectangle([4 + pad, y + 2, 4 + pad + sw, y + fs - 2], fill=col)
        draw.text((4 + 2 * pad + sw, y - 1), el.label, fill=(20, 20, 20, 255), font=font)
    # North arrow, top right (in the chart view North is straight up)
    if north_up:
        cx, top = w - 3 * fs, 6
        draw.rectangle([cx - 1.6 * fs, top, cx + 1.6 * fs, top + 4.2 * fs], fill=(255, 255, 255, 190))
        draw.polygon([(cx, top + 1.3 * fs), (cx - 0.7 * fs, top + 3.6 * fs), (cx, top + 3.0 * fs),
                      (cx + 0.7 * fs, top + 3.6 * fs)], fill=(20, 20, 20, 255))
        draw.text((cx - 0.35 * fs, top + 0.1 * fs), "N", fill=(20, 20, 20, 255), font=font)
    caption = "" if compact else f"{view} view" + ("  (North up, East right)" if north_up else "")
    if time is not None:
        caption = f"t = {time:6.1f} s   " + caption
    caption = caption.strip()
    if not caption:
        return np.asarray(im)
    draw.rectangle([4, h - fs - 10, 8 + int(0.62 * fs * len(caption)), h - 4], fill=(255, 255, 255, 190))
    draw.text((8, h - fs - 8), caption, fill=(20, 20, 20, 255), font=font)
    return np.asarray(im)


# --------------------------------------------------------------------------------------------
# videos
# --------------------------------------------------------------------------------------------


def frame_times(t0: float, t1: float, fps: float, speed: float = 1.0) -> np.ndarray:
    """Simulation times of the frames of a video of [t0, t1] at ``fps`` frames per second.

    ``speed`` simulated seconds pass per second of video (2 = twice as fast).
    """
    for name, v in (("fps", fps), ("speed", speed)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be positive, got {v!r}")
    if not (math.isfinite(t0) and math.isfinite(t1)) or t1 < t0:
        raise ParameterError(f"need t0 <= t1, got t0 = {t0!r}, t1 = {t1!r}")
    dt = speed / fps
    n = int(math.floor((t1 - t0) / dt + 1e-9)) + 1
    return t0 + dt * np.arange(n)


def _interp_pose(t: np.ndarray, eta: np.ndarray, tq: np.ndarray) -> np.ndarray:
    """eta at times tq, linear between samples (psi is continuous in a SimResult)."""
    return np.column_stack([np.interp(tq, t, eta[:, k]) for k in range(3)])


def _progress(k: int, n: int, label: str) -> None:
    """A progress bar on stderr: redrawn in place on a terminal, a line per 10 % otherwise."""
    if n <= 0:
        return
    tty = sys.stderr.isatty()
    every = max(1, n // (50 if tty else 10))
    if k % every and k != n:
        return
    bar = "#" * int(30 * k / n)
    text = f"  {label} [{bar:<30}] {k}/{n} frames"
    if tty:
        print("\r" + text, end="\n" if k == n else "", file=sys.stderr, flush=True)
    else:
        print(text, file=sys.stderr, flush=True)


def render_frames(
    result,
    *,
    fps: float = 30.0,
    speed: float = 1.0,
    view: Literal["chart", "chase", "top"] | ChartView = "chart",
    overlays_at: "Callable[[float, np.ndarray], Overlays | None] | Overlays | None" = None,
    width: int = 640,
    height: int = 480,
    model: "mujoco.MjModel | None" = None,
    inset: Literal["chase", "top"] | None = None,
    progress: str | None = None,
) -> Iterator[np.ndarray]:
    """Frames of a logged run, one per 1/fps of video time (``speed`` simulated s per video s).

    Parameters
    ----------
    result : cse1.physics.sim.SimResult (or anything with ``t`` (n,) and ``eta`` (n, 3))
    fps, speed : float
        Frames per second of video; simulated seconds per second of video.
    view : "chart", "chase", "top" or ChartView
        ``"chart"`` is one fixed view over the whole run (it fits the track and the overlays).
    overlays_at : callable ``(t, eta) -> Overlays``, an Overlays, or None
        What to draw at each frame. The track so far is added unless the overlays have one.
    width, height : int
        Frame size [px].
    model : mujoco.MjModel or None
        The model to draw. With target-ship bodies (``cse1.physics.sim.load_model(target_ships=k)``) it
        shows the overlays' target ships as hulls (the first k of them). None: the bundled
        CSEI, with target-ship bodies (in multiples of 4) whenever the overlays have target
        ships, so every target ship gets a hull.
    inset : "chase", "top" or None
        A small picture-in-picture of another view in the lower right corner.
    progress : str or None
        If given, a progress bar with this label is printed to stderr.

    Yields
    ------
    numpy.ndarray, (height, width, 3) uint8
    """
    t = np.asarray(result.t, dtype=float)
    eta = np.asarray(result.eta, dtype=float)
    if t.ndim != 1 or t.size < 1 or eta.shape != (t.size, 3):
        raise ShapeError(f"result must have t (n,) and eta (n, 3), got {t.shape} and {eta.shape}")
    if inset is not None and inset not in ("chase", "top"):
        raise ParameterError(f"inset must be 'chase', 'top' or None, got {inset!r}")
    times = frame_times(float(t[0]), float(t[-1]), fps, speed)
    poses = _interp_pose(t, eta, times)

    def overlays_for(k: int) -> Overlays:
        if callable(overlays_at):
            ov = overlays_at(float(times[k]), poses[k])
        elif isinstance(overlays_at, Overlays):
            ov = overlays_at
        elif overlays_at is None:
            ov = None
        else:
            raise ParameterError(f"overlays_at must be an Overlays, a callable or None, got {type(overlays_at).__name__}")
        ov = Overlays() if ov is None else ov
        if ov.track is None:
            upto = int(np.searchsorted(t, times[k], side="right"))
            ov = ov.replace(track=np.vstack([eta[:upto, :2], poses[k, :2]]))
        return ov

    chart = view
    if view == "chart":  # one fixed view for the whole video
        pts = np.vstack([eta[:, :2], _overlay_points(overlays_for(0)), _overlay_points(overlays_for(len(times) - 1))])
        chart = ChartView.fit(pts, aspect=width / height)

    r = small = None
    slots = -1  # target-ship bodies of the renderers' model (model None: grown on demand)
    try:
        for k in range(len(times)):
            ov = overlays_for(k)
            need = _ts_slots(len(ov.target_ships)) if model is None else 0
            if r is None or need > slots:
                for old in (r, small):
                    if old is not None:
                        old.close()
                r = small = None
                m = model if model is not None or need == 0 else _ts_model(need)
                slots = need
                r = Renderer(m, width=width, height=height)
                if inset:
                    small = Renderer(m, width=2 * (width // 6), height=2 * (height // 6))
            img = r.render(poses[k], view=chart, overlays=ov, time=float(times[k]))
            if small is not None:
                pip = small.render(poses[k], view=inset, overlays=ov, annotate=False)
                ph, pw = pip.shape[:2]
                img = img.copy()
                img[-ph - 8 : -4, -pw - 8 : -4] = 255  # white frame
                img[-ph - 6 : -6, -pw - 6 : -6] = pip
            if progress:
                _progress(k + 1, len(times), progress)
            yield img
    finally:
        for rr in (small, r):
            if rr is not None:
                rr.close()


def _ts_slots(n: int) -> int:
    """Target-ship bodies to build for ``n`` target ships: 0, or n rounded up to a multiple of 4."""
    return 0 if n <= 0 else 4 * ((n + 3) // 4)


@functools.lru_cache(maxsize=8)
def _ts_model(k: int) -> "mujoco.MjModel":
    """The bundled CSEI with ``k`` target-ship bodies (cached; renderers copy it)."""
    from cse1.physics.sim import load_model

    return load_model(target_ships=k)


def render_video(result, path: "str | os.PathLike", *, fps: float = 30.0, progress: bool = False, **kw) -> int:
    """Render a logged run to ``path`` (.mp4 or .gif); returns the number of frames.

    Keyword arguments are those of :func:`render_frames`.
    """
    path = Path(path)
    n = 0
    with VideoWriter(path, fps=fps) as w:
        for frame in render_frames(result, fps=fps, progress=f"rendering {path.name}" if progress else None, **kw):
            w.append(frame)
            n += 1
    return n


class VideoWriter:
    """Write RGB frames ((h, w, 3) uint8) one by one to ``.mp4`` (H.264) or ``.gif``.

    MP4 frames stream to ffmpeg (imageio-ffmpeg's bundled binary), so long videos need no
    memory; GIF frames are collected and written on close (keep GIFs short).
    """

    def __init__(self, path: "str | os.PathLike", fps: float = 30.0) -> None:
        self.path = Path(path)
        self.suffix = self.path.suffix.lower()
        if self.suffix not in (".mp4", ".gif"):
            raise ParameterError(f"video file must end in .mp4 or .gif, got {str(self.path)!r}")
        if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
            raise ParameterError(f"fps must be positive, got {fps!r}")
        self.fps = float(fps)
        self.frames = 0
        self._writer = None
        self._gif: list = []
        self._shape = None
        self.path.parent.mkdir(parents=True, exist_ok=True)

    def append(self, frame: np.ndarray) -> None:
        frame = np.ascontiguousarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise ShapeError(f"frames must be (h, w, 3) uint8 RGB arrays, got {frame.shape} {frame.dtype}")
        if self._shape is None:
            self._shape = frame.shape
            if self.suffix == ".mp4":
                h, w = frame.shape[:2]
                if h % 2 or w % 2:
                    raise ShapeError(f"H.264 needs an even frame size, got {w} x {h}")
                import imageio.v2 as imageio

                self._writer = imageio.get_writer(
                    self.path, fps=self.fps, codec="libx264", quality=7, pixelformat="yuv420p",
                    macro_block_size=2, ffmpeg_log_level="error",
                )
        elif frame.shape != self._shape:
            raise ShapeError(f"all frames must have the shape of the first, {self._shape}; got {frame.shape}")
        if self._writer is not None:
            self._writer.append_data(frame)
        else:
            self._gif.append(frame)
        self.frames += 1

    def close(self) -> Path:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        elif self._gif:
            from PIL import Image

            ims = [Image.fromarray(f) for f in self._gif]
            ims[0].save(self.path, save_all=True, append_images=ims[1:], duration=int(round(1000 / self.fps)), loop=0)
            self._gif = []
        return self.path

    def __enter__(self) -> "VideoWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def write_video(frames: Iterable[np.ndarray], path: "str | os.PathLike", fps: float = 30.0) -> Path:
    """Write RGB frames (each (h, w, 3) uint8) to ``.mp4`` (H.264) or ``.gif``."""
    with VideoWriter(path, fps=fps) as w:
        for f in frames:
            w.append(f)
    if w.frames == 0:
        raise ParameterError("no frames to write")
    return w.path


def video_frame_count(path: "str | os.PathLike") -> int:
    """Number of frames in a video file, counted by decoding (MP4 via ffmpeg, GIF via Pillow)."""
    path = Path(path)
    if path.suffix.lower() == ".gif":
        from PIL import Image

        with Image.open(path) as im:
            return int(im.n_frames)
    import imageio_ffmpeg

    n, _secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    return int(n)


def show_video(path: "str | os.PathLike", width: int = 640):
    """Display a video inline in a Jupyter notebook (MP4 embedded, GIF as an image)."""
    from IPython.display import Image, Video

    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"no video file at {str(path)!r}")
    if path.suffix.lower() == ".gif":
        return Image(filename=str(path), width=width)
    if path.suffix.lower() == ".mp4":
        return Video(str(path), embed=True, width=width, html_attributes="controls loop autoplay muted")
    raise ParameterError(f"show_video takes .mp4 or .gif, got {str(path)!r}")
