"""What to draw on top of the boat: the guidance picture, shared by NE plots and 3D renders.

An :class:`Overlays` value is a snapshot, in {n} (x North, y East, metres), of everything the
GNC blocks want to show: obstructed grid cells, the target, waypoints and the planned path,
the vessel track, target ships, the detection region R_d and avoidance regions. It is plain
data (numpy arrays and floats, no MuJoCo, no matplotlib): :func:`cse1.viz.plots.plot_overlays`
draws it on a chart, :class:`cse1.viz.render.Renderer` draws it into the MuJoCo scene, both with
the colours of :mod:`cse1.viz.style`.

Grid convention (everywhere in cse1): ``obstacles[i, j]`` is the cell whose centre is
x = (i + ½)·dX (North), y = (j + ½)·dY (East).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import as_points
from cse1.errors import ParameterError, ShapeError

__all__ = ["TargetShip", "Overlays", "cell_centres"]


def _point(value, name: str) -> tuple[float, float]:
    arr = as_points(value, name)
    if arr.shape[0] != 1:
        raise ShapeError(f"{name} must be one point (x North, y East) [m], got {arr.shape[0]} points")
    return float(arr[0, 0]), float(arr[0, 1])



@dataclass(frozen=True)
class TargetShip:
    """A target ship (TS) at one instant.

    Parameters
    ----------
    x, y : float
        Position in {n} [m] (North, East).
    psi : float
        Heading [rad], from North towards East.
    radius : float
        Radius of the disk the TS occupies [m].
    speed : float
        Speed over ground [m/s] (for labels and velocity arrows).
    """

    x: float
    y: float
    psi: float = 0.0
    radius: float = 0.6
    speed: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "psi", "speed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
                raise ParameterError(f"TargetShip.{name} must be a finite number, got {v!r}")
        checks.positive(self.radius, "TargetShip.radius", "m")


@dataclass(frozen=True, eq=False)
class Overlays:
    """A snapshot of the guidance picture in {n}.

    Parameters
    ----------
    obstacles : (nx, ny) bool array or None
        Obstructed cells, ``obstacles[i, j]`` centred at ((i + ½)dX, (j + ½)dY).
    cell : (dX, dY)
        Cell size [m] (Table 6.4.1: 3 m).
    target : (x, y) or None
        The target position [m].
    waypoints : (n, 2) array or None
        Waypoints [m], in order; drawn as markers joined by the WP path.
    path : (n, 2) array or None
        A densely sampled planned path [m] (e.g. the Bézier path).
    track : (n, 2) array or None
        The vessel's track so far [m].
    target_ships : tuple of TargetShip
    target_ship_tracks : tuple of (n, 2) arrays
        Past positions of each TS (may be empty).
    detection_radius : float or None
        Radius of the detection region R_d around the own ship [m] (Table 6.4.1: 20 m).
    avoidance_regions : tuple of (n, 2) arrays
        Closed polygons [m] (later: the COLREGs avoidance regions of 4.2.5).

    Arrays are copied and made read-only, so a snapshot never changes after it is made;
    snapshots compare by identity (they hold arrays).
    """

    obstacles: np.ndarray | None = None
    cell: tuple[float, float] = (3.0, 3.0)
    target: tuple[float, float] | None = None
    waypoints: np.ndarray | None = None
    path: np.ndarray | None = None
    track: np.ndarray | None = None
    target_ships: tuple[TargetShip, ...] = ()
    target_ship_tracks: tuple[np.ndarray, ...] = ()
    detection_radius: float | None = None
    avoidance_regions: tuple[np.ndarray, ...] = field(default=())

    def __post_init__(self) -> None:
        dx, dy = (checks.positive(c, f"cell[{k}]", "m") for k, c in enumerate(_pair(self.cell, "cell")))
        object.__setattr__(self, "cell", (dx, dy))
        if self.obstacles is not None:
            obs = np.asarray(self.obstacles)
            if obs.ndim != 2:
                raise ShapeError(f"obstacles must be a 2-D (nx, ny) grid, got shape {obs.shape}")
            if obs.dtype != bool:
                if not np.all(np.isin(obs, (0, 1))):
                    raise ParameterError("obstacles must be a boolean grid (or 0/1), got other values")
                obs = obs.astype(bool)
            obs = obs.copy()
            obs.setflags(write=False)
            object.__setattr__(self, "obstacles", obs)
        if self.target is not None:
            object.__setattr__(self, "target", _point(self.target, "target"))
        for name in ("waypoints", "path", "track"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, as_points(v, name))
        ships = tuple(self.target_ships)
        for k, ts in enumerate(ships):
            if not isinstance(ts, TargetShip):
                raise ParameterError(f"target_ships[{k}] must be a TargetShip, got {type(ts).__name__}")
        object.__setattr__(self, "target_ships", ships)
        object.__setattr__(
            self, "target_ship_tracks",
            tuple(as_points(tr, f"target_ship_tracks[{k}]", allow_empty=True)
                  for k, tr in enumerate(self.target_ship_tracks)),
        )
        if self.detection_radius is not None:
            object.__setattr__(self, "detection_radius", checks.positive(self.detection_radius, "detection_radius", "m"))
        regions = []
        for k, poly in enumerate(self.avoidance_regions):
            p = as_points(poly, f"avoidance_regions[{k}]")
            if p.shape[0] < 3:
                raise ShapeError(f"avoidance_regions[{k}] must be a polygon of at least 3 points, got {p.shape[0]}")
            regions.append(p)
        object.__setattr__(self, "avoidance_regions", tuple(regions))

    def replace(self, **changes) -> "Overlays":
        """A copy with some fields changed (validated like a new instance)."""
        return replace(self, **changes)

    def obstacle_centres(self) -> np.ndarray:
        """Centres of the obstructed cells, (k, 2) [m], in {n}."""
        if self.obstacles is None:
            return np.zeros((0, 2))
        return cell_centres(np.argwhere(self.obstacles), self.cell)


def _pair(value, name: str) -> tuple:
    try:
        a, b = value
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a pair (dX, dY) [m], got {value!r}") from None
    return a, b


def cell_centres(ij: ArrayLike, cell: ArrayLike) -> np.ndarray:
    """Centres of grid cells ``ij`` (k, 2) integer indices: ((i + ½)dX, (j + ½)dY) [m]."""
    ij = np.asarray(ij, dtype=float).reshape(-1, 2)
    return (ij + 0.5) * np.asarray(cell, dtype=float)
