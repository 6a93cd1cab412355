"""The world the own ship (OS) moves in: static obstacle cells and moving target ships (TS).

Thesis 4.2.4 and 6.4: the workspace is a grid of static obstacle cells (Table 6.4.1: 42 x 42 m,
3 x 3 m cells), and each TS is a disk moving along a straight line at constant speed (6.4.2)
or with a random heading (6.4.3); the OS sees a TS inside the detection region R_d, a disk of
radius r_d = :data:`DETECTION_RADIUS` = 20 m. :class:`World` holds both and steps the TS in
elementary steps h = :data:`H` = 0.01 s; :class:`TargetShipSpec` is one TS (motion one of
:data:`MOTIONS`: "straight", exact, or "random_walk", a seeded uniform heading change of at
most +-1 deg per step h); :func:`thesis_target_ship` gives the TS of 6.4.2
(:data:`THESIS_TARGET_SHIPS`). Frames: {n} x North, y East [m], psi from North towards East
[rad]; ``obstacles[i, j]`` is the cell centred at ((i + 1/2) dX, (j + 1/2) dY). The random
walk, its seeding and statistics: ``docs/world.md``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.guidance.overlays import Overlays, TargetShip
from cse1.physics.frames import wrap_angle
from cse1.physics.vessel import LENGTH as HULL_LENGTH

__all__ = [
    "DETECTION_RADIUS",
    "MOTIONS",
    "THESIS_TARGET_SHIPS",
    "TS_RADIUS",
    "U_THESIS",
    "H",
    "TargetShipSpec",
    "World",
    "thesis_target_ship",
]

#: Elementary time step h [s] (Table 6.4.1).
H = 0.01
#: OS speed U [m/s] (Table 6.4.1); TS speeds in 6.4.2 are fractions of it.
U_THESIS = 0.2
#: Radius r_d of the detection region R_d [m] (Table 6.4.1).
DETECTION_RADIUS = 20.0
#: Default TS disk radius [m]: half the CSEI length L = 1.105 m (Table 6.2.1), i.e. the disk
#: that encloses a TS of the OS's own size pivoting about its midship. The thesis gives no value;
#: its safe distances (2 L for HO, 5 L for GW, 6.4.2) are passing margins, not the TS's extent.
TS_RADIUS = HULL_LENGTH / 2
#: Supported TS motion models.
MOTIONS = ("straight", "random_walk")

_MAX_BLOCK = 100_000  # elementary steps vectorised at once (memory bound)


_number = checks.real
_positive = checks.positive


def _point(value, name: str) -> tuple[float, float]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a point (x North, y East) [m], got {value!r}") from None
    if arr.shape not in ((2,), (3,)):
        raise ShapeError(f"{name} must be (x, y) or (x, y, psi) [m, m, rad], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    return float(arr[0]), float(arr[1])


@dataclass(frozen=True)
class TargetShipSpec:
    """Initial state and motion model of one target ship (thesis 4.2.4, 6.4.2-6.4.3).

    Parameters
    ----------
    x, y : float
        Initial position in {n} [m] (North, East).
    psi : float
        Initial heading [rad], from North towards East (any finite value; not wrapped).
    speed : float
        Constant speed over ground U_ts >= 0 [m/s].
    radius : float, default TS_RADIUS = 1.105 / 2 = 0.5525
        Radius of the disk the TS occupies [m] (> 0).
    motion : {"straight", "random_walk"}
        Straight line at constant heading, or the random heading walk of 6.4.3.
    walk_step : float, default radians(1.0)
        Bound delta [rad] of the uniform heading change per elementary step h (6.4.3: +-1 deg);
        0 <= delta <= pi. Used only by ``"random_walk"``.
    name : str
        A label (e.g. "HO"); not used by the physics.
    """

    x: float
    y: float
    psi: float = 0.0
    speed: float = 0.0
    radius: float = TS_RADIUS
    motion: str = "straight"
    walk_step: float = math.radians(1.0)
    name: str = ""

    def __post_init__(self) -> None:
        for field_name, unit in (("x", "m"), ("y", "m"), ("psi", "rad")):
            object.__setattr__(
                self, field_name, _number(getattr(self, field_name), f"TargetShipSpec.{field_name}", unit)
            )
        speed = _number(self.speed, "TargetShipSpec.speed", "m/s")
        if speed < 0:
            raise ParameterError(f"TargetShipSpec.speed must be >= 0, got {self.speed!r} m/s")
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "radius", _positive(self.radius, "TargetShipSpec.radius", "m"))
        if self.motion not in MOTIONS:
            raise ParameterError(f"TargetShipSpec.motion must be one of {MOTIONS}, got {self.motion!r}")
        step = _number(self.walk_step, "TargetShipSpec.walk_step", "rad")
        if not 0 <= step <= math.pi:
            raise ParameterError(f"TargetShipSpec.walk_step must be in [0, pi] rad, got {self.walk_step!r}")
        object.__setattr__(self, "walk_step", step)
        if not isinstance(self.name, str):
            raise ParameterError(f"TargetShipSpec.name must be a string, got {self.name!r}")


#: The TS initial conditions of 6.4.2: (x [m], y [m], psi [rad], speed / U).
THESIS_TARGET_SHIPS: dict[str, tuple[float, float, float, float]] = {
    "HO": (38.0, 9.0, 3 * math.pi / 4, 0.9),
    "GW": (38.0, 33.0, -4 * math.pi / 5, 0.9),
    "OTp": (9.0, 36.0, -math.pi / 5, 0.4),
    "OTs": (8.0, 36.0, -math.pi / 8, 0.4),
    "SO": (4.0, 18.0, 2 * math.pi / 7, 0.9),
}


def thesis_target_ship(name: Literal["HO", "GW", "OTp", "OTs", "SO"],
                       motion: Literal["straight", "random_walk"] = "straight",
                       radius: float = TS_RADIUS) -> TargetShipSpec:
    """The TS of one thesis encounter scenario (6.4.2), speeds as fractions of U = 0.2 m/s.

    Parameters
    ----------
    name : {"HO", "GW", "OTp", "OTs", "SO"}
        Head-on (38, 9), 3pi/4, 0.9U; give-way (38, 33), -4pi/5, 0.9U; overtaking port
        (9, 36), -pi/5, 0.4U; overtaking starboard (8, 36), -pi/8, 0.4U; stand-on (4, 18),
        2pi/7, 0.9U.
    motion : {"straight", "random_walk"}
        ``"random_walk"`` gives the random-TS cases of 6.4.3 (Figs. 6.4.9-6.4.10: GW, HO).
    radius : float
        TS disk radius [m].
    """
    if name not in THESIS_TARGET_SHIPS:
        raise ParameterError(
            f"unknown thesis target ship {name!r}; expected one of {tuple(THESIS_TARGET_SHIPS)}"
        )
    x, y, psi, frac = THESIS_TARGET_SHIPS[name]
    return TargetShipSpec(x, y, psi, frac * U_THESIS, radius=radius, motion=motion, name=name)


class _Ship:
    """Mutable state of one TS: completed elementary steps k, p_k, psi_k, generator, track."""

    def __init__(self, spec: TargetShipSpec, rng: np.random.Generator, track_every: int, track_length: int):
        self.spec = spec
        self.rng = rng
        self.k = 0
        self.x, self.y, self.psi = spec.x, spec.y, spec.psi
        self.track_every = track_every
        self.track: deque[tuple[float, float]] = deque([(spec.x, spec.y)], maxlen=track_length)

    def _straight_at(self, t: float) -> tuple[float, float]:
        s = self.spec
        return s.x + s.speed * t * math.cos(s.psi), s.y + s.speed * t * math.sin(s.psi)

    def advance(self, n: int, h: float) -> None:
        """Do n elementary steps of length h [s]."""
        s = self.spec
        k0 = self.k
        if s.motion == "straight":
            first = (k0 // self.track_every + 1) * self.track_every
            for kk in range(first, k0 + n + 1, self.track_every):
                self.track.append(self._straight_at(kk * h))
            self.k = k0 + n
            self.x, self.y = self._straight_at(self.k * h)
            return
        while n > 0:
            m = min(n, _MAX_BLOCK)
            dpsi = s.walk_step * (2.0 * self.rng.random(m) - 1.0)
            psi = np.add.accumulate(np.concatenate(([self.psi], dpsi)))  # psi_k .. psi_{k+m}
            step = h * s.speed
            xs = np.add.accumulate(np.concatenate(([self.x], step * np.cos(psi[:-1]))))
            ys = np.add.accumulate(np.concatenate(([self.y], step * np.sin(psi[:-1]))))
            ks = self.k + np.arange(m + 1)
            for j in np.flatnonzero(ks[1:] % self.track_every == 0) + 1:
                self.track.append((float(xs[j]), float(ys[j])))
            self.k += m
            self.x, self.y, self.psi = float(xs[-1]), float(ys[-1]), float(psi[-1])
            n -= m

    def position(self, frac: float, h: float) -> tuple[float, float]:
        """Position at k h + frac [s], 0 <= frac < h."""
        if self.spec.motion == "straight":
            return self._straight_at(self.k * h + frac)
        d = self.spec.speed * frac
        return self.x + d * math.cos(self.psi), self.y + d * math.sin(self.psi)


class World:
    """Static obstacle cells and moving target ships, advanced in elementary steps of h.

    Parameters
    ----------
    ships : sequence of TargetShipSpec
        The target ships (any number, also none); index k in every answer is ``ships[k]``.
    obstacles : (nx, ny) bool array, optional
        Static obstacle cells, ``obstacles[i, j]`` centred at ((i + 1/2) dX, (j + 1/2) dY).
        Default: the empty 42 x 42 m workspace of Table 6.4.1, 14 x 14 cells.
    cell : (dX, dY), default (3.0, 3.0)
        Cell size [m] (Table 6.4.1).
    seed : int, default 0
        Non-negative seed of the random TS motion.
    h : float, default 0.01
        Elementary time step [s] (Table 6.4.1).
    detection_radius : float, default 20.0
        Radius r_d of the detection region R_d around the OS [m] (Table 6.4.1).
    track_interval : float, default 0.5
        Time between recorded TS track points [s]; rounded to a whole number of h steps (>= 1).
    track_length : int, default 2000
        Most track points kept per TS (older ones are dropped).
    """

    def __init__(
        self,
        ships: Sequence[TargetShipSpec] = (),
        obstacles: np.ndarray | None = None,
        cell: tuple[float, float] = (3.0, 3.0),
        seed: int = 0,
        h: float = H,
        detection_radius: float = DETECTION_RADIUS,
        track_interval: float = 0.5,
        track_length: int = 2000,
    ) -> None:
        if isinstance(ships, TargetShipSpec):
            ships = (ships,)
        try:
            specs = tuple(ships)
        except TypeError:
            raise ParameterError(f"ships must be a sequence of TargetShipSpec, got {ships!r}") from None
        for k, s in enumerate(specs):
            if not isinstance(s, TargetShipSpec):
                raise ParameterError(f"ships[{k}] must be a TargetShipSpec, got {type(s).__name__}")
        self.specs: tuple[TargetShipSpec, ...] = specs
        try:
            dx, dy = cell
        except (TypeError, ValueError):
            raise ShapeError(f"cell must be a pair (dX, dY) [m], got {cell!r}") from None
        self.cell = (_positive(dx, "cell[0]", "m"), _positive(dy, "cell[1]", "m"))
        if obstacles is None:
            obs = np.zeros((14, 14), dtype=bool)
        else:
            obs = np.array(obstacles)
            if obs.ndim != 2 or 0 in obs.shape:
                raise ShapeError(f"obstacles must be a non-empty 2-D (nx, ny) grid, got shape {obs.shape}")
            if obs.dtype != bool:
                if not np.issubdtype(obs.dtype, np.number) or not np.all(np.isin(obs, (0, 1))):
                    raise ParameterError("obstacles must be a boolean grid (or 0/1), got other values")
                obs = obs.astype(bool)
        obs.setflags(write=False)
        self.obstacles = obs
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        self.h = _positive(h, "h", "s")
        self.detection_radius = _positive(detection_radius, "detection_radius", "m")
        interval = _positive(track_interval, "track_interval", "s")
        self._track_every = max(1, round(interval / self.h))
        if (
            isinstance(track_length, bool)
            or not isinstance(track_length, (int, np.integer))
            or track_length < 1
        ):
            raise ParameterError(f"track_length must be a positive integer, got {track_length!r}")
        self._track_length = int(track_length)
        self.reset()

    # -- state ---------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to time 0: every TS at its initial state, random streams restarted from the seed."""
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(self.seed).spawn(len(self.specs))]
        self._ships = [_Ship(s, g, self._track_every, self._track_length) for s, g in zip(self.specs, rngs)]
        self._k = 0  # completed elementary steps
        self._frac = 0.0  # time past the last elementary step [s], in [0, h)

    @property
    def time(self) -> float:
        """Simulated time since the start / last reset [s]."""
        return self._k * self.h + self._frac

    @property
    def extent(self) -> tuple[float, float]:
        """Workspace size (L_x, L_y) = (nx dX, ny dY) [m]."""
        return self.obstacles.shape[0] * self.cell[0], self.obstacles.shape[1] * self.cell[1]

    def __len__(self) -> int:
        return len(self.specs)

    def step(self, dt: float | None = None) -> float:
        """Advance every TS by ``dt`` [s] (default one elementary step h); returns the new time.

        Time is counted in whole steps of h plus a remainder in [0, h) (a tolerance of 1e-9 h
        absorbs the rounding of dt = n h), so the state after a total time that is a multiple
        of h does not depend on how that time was split into calls.
        """
        dt = self.h if dt is None else _number(dt, "dt", "s")
        if dt < 0:
            raise ParameterError(f"dt must be >= 0, got {dt!r} s")
        total = self._frac + dt
        n = math.floor(total / self.h + 1e-9)
        frac = total - n * self.h
        self._frac = frac if frac > 1e-9 * self.h else 0.0
        if n > 0:
            for ship in self._ships:
                ship.advance(n, self.h)
            self._k += n
        return self.time

    # -- queries -------------------------------------------------------------------------------
    def target_ships(self) -> tuple[TargetShip, ...]:
        """Snapshots of all TS now (x, y [m], psi [rad] wrapped to [-pi, pi), radius [m], speed [m/s])."""
        out = []
        for ship in self._ships:
            x, y = ship.position(self._frac, self.h)
            out.append(TargetShip(x, y, float(wrap_angle(ship.psi)), ship.spec.radius, ship.spec.speed))
        return tuple(out)

    def velocities(self) -> np.ndarray:
        """NE velocities (x_dot, y_dot) of all TS now, (n, 2) [m/s]."""
        v = np.array([[s.spec.speed * math.cos(s.psi), s.spec.speed * math.sin(s.psi)] for s in self._ships])
        return v.reshape(len(self._ships), 2)

    def _distances(self, os_position) -> np.ndarray:
        x0, y0 = _point(os_position, "os_position")
        return np.array([math.hypot(ts.x - x0, ts.y - y0) for ts in self.target_ships()])

    def detected(self, os_position: ArrayLike, radius: float | None = None) -> tuple[int, ...]:
        """Indices of the TS in the detection region R_d of the OS.

        A TS is detected when the distance from the OS position to the TS centre is <= r_d
        (Table 6.4.1: r_d = 20 m; the world's ``detection_radius`` unless ``radius`` is given).
        ``os_position`` is (x, y) or a pose (x, y, psi) [m].
        """
        r = self.detection_radius if radius is None else _positive(radius, "radius", "m")
        d = self._distances(os_position)
        return tuple(int(k) for k in np.flatnonzero(d <= r))

    def collision(self, os_position: ArrayLike, os_radius: float) -> tuple[int, ...]:
        """Indices of the TS whose disk overlaps or touches the OS disk.

        Disks overlap when the centre distance is <= os_radius + TS radius [m] (touching counts).
        """
        r = _positive(os_radius, "os_radius", "m")
        d = self._distances(os_position)
        radii = np.array([s.spec.radius for s in self._ships])
        return tuple(int(k) for k in np.flatnonzero(d <= r + radii))

    def tracks(self) -> tuple[np.ndarray, ...]:
        """Recorded past positions of each TS, (m, 2) [m], ending with the current position."""
        out = []
        for ship in self._ships:
            pts = list(ship.track)
            cur = ship.position(self._frac, self.h)
            if not pts or pts[-1] != cur:
                pts.append(cur)
            out.append(np.array(pts, dtype=float).reshape(-1, 2))
        return tuple(out)

    def overlays(self, os_pose: ArrayLike | None = None, only_detected: bool = False, **extra) -> Overlays:
        """The guidance picture: obstacle cells, TS snapshots and tracks, and r_d.

        Parameters
        ----------
        os_pose : (x, y) or (x, y, psi), optional
            OS position [m]; needed for ``only_detected``.
        only_detected : bool
            Show only the TS in R_d of the OS (what the OS knows of).
        **extra
            Further :class:`cse1.guidance.overlays.Overlays` fields (target, waypoints, path, track,
            avoidance_regions).
        """
        ships, tracks = self.target_ships(), self.tracks()
        if only_detected:
            if os_pose is None:
                raise ParameterError("only_detected=True needs os_pose")
            keep = self.detected(os_pose)
            ships, tracks = tuple(ships[k] for k in keep), tuple(tracks[k] for k in keep)
        elif os_pose is not None:
            _point(os_pose, "os_pose")
        return Overlays(
            obstacles=self.obstacles,
            cell=self.cell,
            target_ships=ships,
            target_ship_tracks=tracks,
            detection_radius=self.detection_radius,
            **extra,
        )
