"""Worlds of the thesis' simulations (Fleischer 2020, ch. 6), and scenario files.

:func:`evaluation_map` is the workspace of 6.4.1, on which the hybrid A* strategies are compared
(Table 6.4.2, Figs. 6.4.2/6.4.3). A :class:`Scenario` is one complete simulation set-up: the
static map, the own ship's (OS) start, goal and speed, the target ships (TS), the rule of the
road expected for each TS and the distance the OS must keep to every TS. Scenarios are TOML (or
JSON) files: :func:`load` takes a built-in name (:func:`available`) or a path, :func:`loads` a
string, :func:`dump` / :func:`dumps` write one; every error is a
:class:`cse1.errors.ScenarioError` naming the file, the key path and the bad value. The built-in
files (package data in ``cse1/systems/scenario_files/``) are the encounters of 6.4.2-6.4.3 with
Table 6.4.1. Frames: {n} x North, y East [m], psi from North towards East [rad]; ``grid[i, j]``
is the cell centred at ((i + 1/2) dX, (j + 1/2) dY). The file format (keys, defaults, the value
forms "3/4 pi", "2 L", "0.9 U") and the built-ins: ``docs/scenarios.md``.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from cse1.errors import InputError, ScenarioError
from cse1.guidance.world import DETECTION_RADIUS, MOTIONS, TS_RADIUS, U_THESIS, H, TargetShipSpec, World
from cse1.physics.vessel import LENGTH

__all__ = [
    "FORMATS",
    "RULES",
    "SAFE_DISTANCE",
    "Scenario",
    "available",
    "dump",
    "dumps",
    "evaluation_map",
    "load",
    "loads",
    "parse_angle",
]

#: The rules of the road a TS can be expected to give (thesis 4.2.5; the values of
#: :class:`cse1.guidance.colregs.Encounter`); "" in :attr:`Scenario.expected` means unspecified.
RULES = ("HO", "GW", "SO", "OTp", "OTs")
#: Default safe distance [m]: 2 L, the thesis' HO value (6.4.2), L = 1.105 m.
SAFE_DISTANCE = 2 * LENGTH
#: Scenario file formats, by file extension.
FORMATS = ("toml", "json")


def evaluation_map() -> tuple[
    np.ndarray, tuple[float, float], tuple[float, float, float], tuple[float, float]
]:
    """The static map of the hybrid A* evaluation (6.4.1), reconstructed.

    Table 6.4.1 gives the workspace (42 x 42 m), the cells (3 x 3 m, so 14 x 14 cells), the
    vessel's initial position (1.5, 40.5) m and heading 0 (North); the target (40.5, 1.5) m
    follows from the figures (``ERRATA.md``). The static obstacles are drawn only in Fig. 6.4.2,
    whose picture is not in the text, so the layout here is a **reconstruction**, not the
    thesis' map: three blocks that close the direct diagonal from the start (South-East
    corner) to the target (North-West corner), so that every strategy must detour,

    * a 4 x 4 island in the middle, rows 5-8, columns 5-8 (North 15-27 m, East 15-27 m);
    * a wall from the West shore, row 9, columns 0-4 (North 27-30 m, East 0-15 m), leaving the
      target reachable from the East and through a gap along the island's North side;
    * a 2 x 3 block ahead of the start, rows 3-4, columns 10-12 (North 9-15 m, East 30-39 m),
      which the vessel, starting North along the East shore, must clear first;
    * two single cells, (2, 7) and (11, 9), diagonally off the other blocks, which put obstacle
      corners near the straight primitives' lines (where the thesis' Bresenham-style check can
      fail, Fig. 6.4.2b).

    The thesis' evaluation also has a moving object; at the first step of a search it is a
    static obstacle like these (quasi-static, 4.2.1), and it is not part of this map.

    Returns
    -------
    occupancy : (14, 14) bool array
        Obstructed cells, ``occupancy[i, j]`` centred at ((i + 1/2) 3, (j + 1/2) 3) m.
    cell : (dX, dY)
        (3.0, 3.0) m.
    start : (x, y, psi)
        (1.5, 40.5, 0.0): m, m, rad (North).
    goal : (x, y)
        (40.5, 1.5) m.
    """
    occ = np.zeros((14, 14), dtype=bool)
    occ[5:9, 5:9] = True
    occ[9, 0:5] = True
    occ[3:5, 10:13] = True
    occ[2, 7] = True
    occ[11, 9] = True
    return occ, (3.0, 3.0), (1.5, 40.5, 0.0), (40.5, 1.5)


# ------------------------------------------------------------------------------------------------
# Scenario
# ------------------------------------------------------------------------------------------------


def _empty_map() -> np.ndarray:
    return np.zeros((14, 14), dtype=bool)


def _show(value: Any) -> str:
    """A value as the file would spell it (JSON-like), for error messages."""
    if isinstance(value, np.ndarray):
        return f"<array shape {value.shape}>"
    if isinstance(value, tuple):
        value = list(value)
    try:
        return json.dumps(value, ensure_ascii=False, allow_nan=True)
    except (TypeError, ValueError):
        return repr(value)


def _is_real(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


def _is_int(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, np.integer))


def _real(value: Any, name: str, unit: str, *, low: float | None = None, strict: bool = False) -> float:
    """``value`` as a finite float (>= low, or > low if strict); ScenarioError naming ``name``."""
    if not _is_real(value):
        raise ScenarioError(f"{name} must be a real number [{unit}], got {_show(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ScenarioError(f"{name} must be finite, got {_show(value)} {unit}")
    if low is not None and (v <= low if strict else v < low):
        raise ScenarioError(f"{name} must be {'>' if strict else '>='} {low:g} {unit}, got {_show(value)}")
    return v


def _reals(value: Any, n: int, name: str, what: str) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (Iterable, np.ndarray)):
        raise ScenarioError(f"{name} must be {what}, got {_show(value)}")
    items = list(value)
    if len(items) != n:
        raise ScenarioError(f"{name} must be {what} ({n} numbers), got {_show(items)}")
    return tuple(_real(v, f"{name}[{k}]", "m" if k < 2 else "rad") for k, v in enumerate(items))


def _point_problem(obstacles: np.ndarray, cell: tuple[float, float], x: float, y: float) -> str | None:
    """Why (x, y) [m] cannot be a start or goal (outside, or on an obstructed cell), or None.

    Obstructed cells are closed rectangles: a point on the edge or corner of one is in it.
    """
    nx, ny = obstacles.shape
    dx, dy = cell
    lx, ly = nx * dx, ny * dy
    if not (0.0 <= x < lx and 0.0 <= y < ly):
        return f"lies outside the workspace 0 <= x < {lx:g}, 0 <= y < {ly:g} m"
    fi, fj = x / dx, y / dy
    rows = {min(math.floor(fi), nx - 1)}
    cols = {min(math.floor(fj), ny - 1)}
    if fi == math.floor(fi) and fi > 0:
        rows.add(int(fi) - 1)
    if fj == math.floor(fj) and fj > 0:
        cols.add(int(fj) - 1)
    for i in sorted(rows):
        for j in sorted(cols):
            if obstacles[i, j]:
                return f"lies in the obstacle cell [{i}, {j}]"
    return None


@dataclass(frozen=True, eq=False)
class Scenario:
    """One simulation set-up: map, OS start / goal / speed, target ships, pass criteria.

    All values are validated on construction (:class:`cse1.errors.ScenarioError` naming the
    field and the value); ``obstacles`` is stored as a read-only copy. Defaults are Table 6.4.1.

    Parameters
    ----------
    name : str
        Non-empty label (for a built-in, its name in :func:`available`).
    description : str, default ""
        What the scenario shows, and where it comes from.
    obstacles : (nx, ny) bool array, default empty (14, 14)
        Static obstacle cells; ``obstacles[i, j]`` is centred at ((i + 1/2) dX, (j + 1/2) dY).
        The workspace is nx dX x ny dY [m].
    cell : (dX, dY), default (3.0, 3.0)
        Cell size [m] (> 0).
    start : (x, y, psi), default (1.5, 40.5, 0.0)
        OS initial position [m] and heading [rad]; inside the workspace, not on an obstructed
        cell (cells are closed: not on an edge of one either).
    goal : (x, y), default (40.5, 1.5)
        OS target [m]; same conditions as the start.
    speed : float, default 0.2
        OS speed U [m/s] (> 0).
    start_speed : float, default 0.0
        OS surge speed at t = 0 [m/s] (>= 0): 0 starts at rest (the thesis), U starts underway
        (encounter suites: the rules of the road presume ships under way).
    acceptance : float, default 0.5
        Radius of acceptance r [m] (> 0): the goal is reached within it.
    detection_radius : float, default 20.0
        Radius r_d of the detection region R_d [m] (> 0).
    ships : tuple of TargetShipSpec, default ()
        The target ships.
    safe_distance : float, default 2 L = 2.21
        Distance [m] (>= 0) between the OS and every TS centre that a run must keep at all times.
    expected : tuple of str, default ()
        The rule expected for each TS, one of :data:`RULES` or "" (unspecified); empty, or one
        entry per ship.
    T_max : float, default 600.0
        Longest simulated time [s] (> 0).
    seed : int, default 0
        Non-negative seed of the random TS motion (:class:`cse1.guidance.world.World`).
    h : float, default 0.01
        Elementary time step [s] (0 < h <= T_max).
    """

    name: str
    description: str = ""
    obstacles: np.ndarray = field(default_factory=_empty_map, repr=False)
    cell: tuple[float, float] = (3.0, 3.0)
    start: tuple[float, float, float] = (1.5, 40.5, 0.0)
    goal: tuple[float, float] = (40.5, 1.5)
    speed: float = U_THESIS
    start_speed: float = 0.0
    acceptance: float = 0.5
    detection_radius: float = DETECTION_RADIUS
    ships: tuple[TargetShipSpec, ...] = ()
    safe_distance: float = SAFE_DISTANCE
    expected: tuple[str, ...] = ()
    T_max: float = 600.0
    seed: int = 0
    h: float = H

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ScenarioError(f"Scenario.name must be a non-empty string, got {_show(self.name)}")
        if not isinstance(self.description, str):
            raise ScenarioError(f"Scenario.description must be a string, got {_show(self.description)}")
        self._check_map()
        self._check_scalars()
        self._check_ships()

    def _put(self, key: str, value: Any) -> None:
        object.__setattr__(self, key, value)

    def _check_map(self) -> None:
        """The obstacle grid, the cell, the start and the goal (inside the map, in free water)."""
        put = self._put
        try:
            obs = np.array(self.obstacles)
        except Exception:  # noqa: BLE001  (anything numpy cannot make an array of)
            raise ScenarioError(
                f"Scenario.obstacles must be an (nx, ny) bool array, got {self.obstacles!r}"
            ) from None
        if obs.ndim != 2 or 0 in obs.shape:
            raise ScenarioError(
                f"Scenario.obstacles must be a non-empty (nx, ny) grid, got shape {obs.shape}"
            )
        if obs.dtype != bool:
            if not np.issubdtype(obs.dtype, np.number) or not np.all(np.isin(obs, (0, 1))):
                raise ScenarioError("Scenario.obstacles must be boolean (or 0/1), got other values")
            obs = obs.astype(bool)
        obs.setflags(write=False)
        put("obstacles", obs)
        cell = _reals(self.cell, 2, "Scenario.cell", "a pair (dX, dY) [m]")
        for k, c in enumerate(cell):
            _real(c, f"Scenario.cell[{k}]", "m", low=0.0, strict=True)
        put("cell", cell)
        put("start", _reals(self.start, 3, "Scenario.start", "a pose (x, y, psi) [m, m, rad]"))
        put("goal", _reals(self.goal, 2, "Scenario.goal", "a point (x, y) [m]"))
        for key in ("start", "goal"):
            p = getattr(self, key)
            why = _point_problem(obs, cell, p[0], p[1])
            if why:
                raise ScenarioError(f"Scenario.{key} = {_show(p)} {why}")

    def _check_scalars(self) -> None:
        """Speeds, distances, times and the seed."""
        put = self._put
        put("speed", _real(self.speed, "Scenario.speed", "m/s", low=0.0, strict=True))
        put("start_speed", _real(self.start_speed, "Scenario.start_speed", "m/s", low=0.0))
        put("acceptance", _real(self.acceptance, "Scenario.acceptance", "m", low=0.0, strict=True))
        put(
            "detection_radius",
            _real(self.detection_radius, "Scenario.detection_radius", "m", low=0.0, strict=True),
        )
        put("safe_distance", _real(self.safe_distance, "Scenario.safe_distance", "m", low=0.0))
        put("T_max", _real(self.T_max, "Scenario.T_max", "s", low=0.0, strict=True))
        h = _real(self.h, "Scenario.h", "s", low=0.0, strict=True)
        if h > self.T_max:
            raise ScenarioError(f"Scenario.h = {h:g} s must not exceed T_max = {self.T_max:g} s")
        put("h", h)
        if not _is_int(self.seed) or self.seed < 0:
            raise ScenarioError(f"Scenario.seed must be a non-negative integer, got {_show(self.seed)}")
        put("seed", int(self.seed))

    def _check_ships(self) -> None:
        """The target ships (unique names) and the rules expected for them."""
        put = self._put
        if isinstance(self.ships, TargetShipSpec):
            put("ships", (self.ships,))
        if isinstance(self.ships, (str, bytes)) or not isinstance(self.ships, Iterable):
            raise ScenarioError(f"Scenario.ships must be a sequence of TargetShipSpec, got {self.ships!r}")
        ships = tuple(self.ships)
        seen: dict[str, int] = {}
        for k, s in enumerate(ships):
            if not isinstance(s, TargetShipSpec):
                raise ScenarioError(f"Scenario.ships[{k}] must be a TargetShipSpec, got {type(s).__name__}")
            if s.name:
                if s.name in seen:
                    raise ScenarioError(
                        f"Scenario.ships[{k}].name = {_show(s.name)} duplicates ships[{seen[s.name]}].name"
                    )
                seen[s.name] = k
        put("ships", ships)
        if isinstance(self.expected, str) or not isinstance(self.expected, Iterable):
            raise ScenarioError(f"Scenario.expected must be a tuple of rules, got {_show(self.expected)}")
        expected = tuple(self.expected)
        if expected and len(expected) != len(ships):
            raise ScenarioError(
                f"Scenario.expected = {_show(expected)} has {len(expected)} entries for {len(ships)} ships "
                "(give none, or one per ship)"
            )
        for k, r in enumerate(expected):
            if r != "" and r not in RULES:
                raise ScenarioError(
                    f"Scenario.expected[{k}] = {_show(r)} is not a rule; expected one of {RULES} or ''"
                )
        put("expected", expected)

    # -- value semantics (the array makes the generated ones unusable) -----------------------------
    def _key(self) -> tuple:
        return tuple(
            (self.obstacles.shape, self.obstacles.tobytes())
            if f.name == "obstacles"
            else getattr(self, f.name)
            for f in dataclasses.fields(self)
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    # -- derived -----------------------------------------------------------------------------------
    @property
    def extent(self) -> tuple[float, float]:
        """Workspace size (L_x, L_y) = (nx dX, ny dY) [m]."""
        return self.obstacles.shape[0] * self.cell[0], self.obstacles.shape[1] * self.cell[1]

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated like a new Scenario).

        Example: ``load("head_on").replace(seed=3, T_max=300.0)``. Changing ``ships`` to a
        different number of ships needs ``expected`` changed too (or ``expected=()``).
        """
        names = {f.name for f in dataclasses.fields(self)}
        for key in changes:
            if key not in names:
                hint = difflib.get_close_matches(key, names, n=1)
                raise ScenarioError(
                    f"Scenario has no field {key!r}" + (f"; did you mean {hint[0]!r}?" if hint else "")
                )
        return dataclasses.replace(self, **changes)

    def world(self, **kwargs: Any) -> World:
        """A fresh :class:`cse1.guidance.world.World` of this scenario at time 0.

        Ships, obstacles, cell, seed, h and detection radius come from the scenario;
        ``kwargs`` (``track_interval``, ``track_length``) go to :class:`~cse1.guidance.world.World`.
        """
        return World(
            self.ships,
            self.obstacles,
            self.cell,
            seed=self.seed,
            h=self.h,
            detection_radius=self.detection_radius,
            **kwargs,
        )

    # -- dictionaries ------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The file structure (see ``docs/scenarios.md``) with plain numbers in SI units.

        ``Scenario.from_dict(s.to_dict()) == s`` exactly; the obstacles are written as blocks
        (runs of cells along j, merged over consecutive rows i).
        """
        nx, ny = self.obstacles.shape
        d: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "speed": self.speed,
            "start_speed": self.start_speed,
            "start": list(self.start),
            "goal": list(self.goal),
            "acceptance": self.acceptance,
            "detection_radius": self.detection_radius,
            "safe_distance": self.safe_distance,
            "T_max": self.T_max,
            "seed": self.seed,
            "h": self.h,
            "workspace": {
                "size": [nx * self.cell[0], ny * self.cell[1]],
                "cell": list(self.cell),
                "blocks": _blocks(self.obstacles),
            },
            "ship": [],
        }
        for k, s in enumerate(self.ships):
            ship: dict[str, Any] = {
                "name": s.name,
                "x": s.x,
                "y": s.y,
                "psi": s.psi,
                "speed": s.speed,
                "radius": s.radius,
                "motion": s.motion,
                "walk_step": s.walk_step,
            }
            if self.expected:
                ship["expected"] = self.expected[k]
            d["ship"].append(ship)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], source: str = "<dict>") -> Scenario:
        """A Scenario from the file structure (parsed TOML / JSON, or :meth:`to_dict`).

        Parameters
        ----------
        d : mapping
            Keys and value forms as in ``docs/scenarios.md`` (angles, "k U", "k L" allowed).
        source : str
            Named at the start of every error message (the file name, for files).

        Raises
        ------
        ScenarioError
            ``"<source>: <key path> = <value>: <reason>"`` for the first problem found.
        """
        return _Parser(source).scenario(d)


def _blocks(obstacles: np.ndarray) -> list[list[int]]:
    """Inclusive blocks [i0, i1, j0, j1] covering exactly the True cells of ``obstacles``."""
    out: list[list[int]] = []
    open_blocks: dict[tuple[int, int], list[int]] = {}  # (j0, j1) -> block still growing in i
    for i in range(obstacles.shape[0]):
        row = obstacles[i]
        runs, j = [], 0
        while j < row.size:
            if row[j]:
                j0 = j
                while j + 1 < row.size and row[j + 1]:
                    j += 1
                runs.append((j0, j))
            j += 1
        grown = {}
        for run in runs:
            b = open_blocks.get(run)
            if b is not None and b[1] == i - 1:
                b[1] = i
            else:
                b = [i, i, run[0], run[1]]
                out.append(b)
            grown[run] = b
        open_blocks = grown
    return sorted(out)


# ------------------------------------------------------------------------------------------------
# parsing the file structure
# ------------------------------------------------------------------------------------------------

_NUM = r"(?:\d+(?:\.\d*)?|\.\d+)"
_ANGLE_PI = re.compile(
    rf"^(?P<sign>[+-]?)\s*(?:(?:(?P<p>\d+)\s*/\s*(?P<q>\d+)|(?P<c>{_NUM}))\s*\*?\s*)?pi(?:\s*/\s*(?P<d>\d+))?$"
)
_ANGLE_DEG = re.compile(rf"^(?P<sign>[+-]?)\s*(?P<c>{_NUM})\s*deg$")


def _factor(unit: str) -> re.Pattern[str]:
    return re.compile(rf"^(?P<k>{_NUM})?\s*\*?\s*{unit}$")


_TIMES_U = _factor("U")
_TIMES_L = _factor("L")

_TOP_KEYS = (
    "name", "description", "speed", "start_speed", "start", "goal", "acceptance", "detection_radius",
    "safe_distance", "T_max", "seed", "h", "workspace", "ship",
)  # fmt: skip
_WORKSPACE_KEYS = ("size", "cell", "blocks")
_SHIP_KEYS = ("name", "x", "y", "psi", "speed", "radius", "motion", "walk_step", "expected")
_SHIP_REQUIRED = ("x", "y", "psi", "speed")


def parse_angle(text: str) -> float | None:
    """The angle [rad] a string spells ("3/4 pi", "-pi", "pi/8", "0.5 pi", "1 deg"), else None."""
    s = text.strip()
    m = _ANGLE_PI.match(s)
    if m:
        if m["p"] is not None and m["d"] is not None:
            return None  # "1/2 pi/3": ambiguous
        sign = -1.0 if m["sign"] == "-" else 1.0
        if m["p"] is not None:
            p, q = int(m["p"]), int(m["q"])
        elif m["d"] is not None:
            p, q = (1 if m["c"] is None else float(m["c"])), int(m["d"])
        else:
            p, q = (1 if m["c"] is None else float(m["c"])), 1
        if q == 0:
            return None
        value = p * math.pi / q if q != 1 else p * math.pi
        return sign * value
    m = _ANGLE_DEG.match(s)
    if m:
        return (-1.0 if m["sign"] == "-" else 1.0) * math.radians(float(m["c"]))
    return None


class _Parser:
    """Reads the file structure, naming ``source`` and the key path in every error."""

    def __init__(self, source: str) -> None:
        self.source = str(source)

    def error(self, path: str, value: Any, why: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: {path} = {_show(value)}: {why}")

    # -- tables ----------------------------------------------------------------------------------
    def table(self, d: Any, path: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> Mapping:
        if not isinstance(d, Mapping):
            where = f"{path} " if path else "the top level "
            raise ScenarioError(f"{self.source}: {where}must be a table of keys, got {_show(d)}")
        prefix = f"{path}." if path else ""
        for key in d:
            if key not in allowed:
                hint = difflib.get_close_matches(str(key), allowed, n=1)
                raise ScenarioError(
                    f"{self.source}: unknown key {prefix}{key} = {_show(d[key])}"
                    + (f"; did you mean {prefix}{hint[0]}?" if hint else "")
                    + f" (allowed in {path or 'the top level'}: {', '.join(allowed)})"
                )
        for key in required:
            if key not in d:
                raise ScenarioError(f"{self.source}: missing required key {prefix}{key}")
        return d

    # -- values ----------------------------------------------------------------------------------
    def number(
        self, v: Any, path: str, unit: str, *, low: float | None = None, strict: bool = False
    ) -> float:
        if not _is_real(v):
            raise self.error(path, v, f"must be a number [{unit}]")
        x = float(v)
        if not math.isfinite(x):
            raise self.error(path, v, "must be finite")
        if low is not None and (x <= low if strict else x < low):
            raise self.error(path, v, f"must be {'>' if strict else '>='} {low:g} {unit}")
        return x

    def multiple(
        self, v: Any, path: str, regex: re.Pattern[str], base: float, symbol: str, unit: str
    ) -> float:
        """A number [unit] or "k <symbol>" (k times ``base``)."""
        if isinstance(v, str):
            m = regex.match(v.strip())
            if not m:
                example = {"U": "0.9 U", "L": "2 L"}.get(symbol, f"2 {symbol}")
                raise self.error(path, v, f'must be a number [{unit}] or "k {symbol}" (e.g. "{example}")')
            return (1.0 if m["k"] is None else float(m["k"])) * base
        return self.number(v, path, unit)

    def length(self, v: Any, path: str, *, strict: bool) -> float:
        x = self.multiple(v, path, _TIMES_L, LENGTH, "L", "m")
        if x < 0 or (strict and x == 0):
            raise self.error(path, v, f"must be {'>' if strict else '>='} 0 m")
        return x

    def angle(self, v: Any, path: str) -> float:
        if isinstance(v, str):
            a = parse_angle(v)
            if a is None:
                raise self.error(
                    path,
                    v,
                    'is not an angle: give a number [rad] or "p/q pi", "c pi", "pi/q", "-pi", "c deg"',
                )
            return a
        return self.number(v, path, "rad")

    def string(self, v: Any, path: str) -> str:
        if not isinstance(v, str):
            raise self.error(path, v, "must be a string")
        return v

    def array(self, v: Any, path: str, n: int | None, what: str) -> list:
        if not isinstance(v, list):
            raise self.error(path, v, f"must be an array {what}")
        if n is not None and len(v) != n:
            raise self.error(path, v, f"must be an array of {n} {what}")
        return v

    def integer(self, v: Any, path: str, low: int = 0) -> int:
        if not _is_int(v):
            raise self.error(path, v, "must be an integer")
        if v < low:
            raise self.error(path, v, f"must be >= {low}")
        return int(v)

    # -- the scenario ----------------------------------------------------------------------------
    def scenario(self, d: Any) -> Scenario:
        d = self.table(d, "", _TOP_KEYS, required=("name",))
        kw: dict[str, Any] = {}
        name = self.string(d["name"], "name")
        if not name.strip():
            raise self.error("name", name, "must not be empty")
        kw["name"] = name
        kw["description"] = self.string(d.get("description", ""), "description")
        speed = self.number(d.get("speed", U_THESIS), "speed", "m/s", low=0.0, strict=True)
        kw["speed"] = speed
        u0 = self.multiple(d.get("start_speed", 0.0), "start_speed", _TIMES_U, speed, "U", "m/s")
        if u0 < 0:
            raise self.error("start_speed", d["start_speed"], "must be >= 0 m/s")
        kw["start_speed"] = u0

        obstacles, cell, blocks = self.workspace(d.get("workspace", {}))
        kw["obstacles"], kw["cell"] = obstacles, cell

        start = self.array(d.get("start", [1.5, 40.5, 0.0]), "start", 3, "(x [m], y [m], psi [rad])")
        start = (self.number(start[0], "start[0]", "m"), self.number(start[1], "start[1]", "m"),
                 self.angle(start[2], "start[2]"))  # fmt: skip
        goal = self.array(d.get("goal", [40.5, 1.5]), "goal", 2, "(x [m], y [m])")
        goal = (self.number(goal[0], "goal[0]", "m"), self.number(goal[1], "goal[1]", "m"))
        for key, p in (("start", start), ("goal", goal)):
            why = _point_problem(obstacles, cell, p[0], p[1])
            if why:
                hits = [
                    f"workspace.blocks[{k}]"
                    for k, (i0, i1, j0, j1) in enumerate(blocks)
                    if i0 * cell[0] <= p[0] <= (i1 + 1) * cell[0]
                    and j0 * cell[1] <= p[1] <= (j1 + 1) * cell[1]
                ]
                raise self.error(key, d.get(key, list(p)), why + (f" ({', '.join(hits)})" if hits else ""))
        kw["start"], kw["goal"] = start, goal

        kw["acceptance"] = self.length(d.get("acceptance", 0.5), "acceptance", strict=True)
        kw["detection_radius"] = self.length(
            d.get("detection_radius", DETECTION_RADIUS), "detection_radius", strict=True
        )
        kw["safe_distance"] = self.length(d.get("safe_distance", "2 L"), "safe_distance", strict=False)
        kw["T_max"] = self.number(d.get("T_max", 600.0), "T_max", "s", low=0.0, strict=True)
        kw["h"] = self.number(d.get("h", H), "h", "s", low=0.0, strict=True)
        if kw["h"] > kw["T_max"]:
            raise self.error("h", d.get("h", kw["h"]), f"must not exceed T_max = {kw['T_max']:g} s")
        kw["seed"] = self.integer(d.get("seed", 0), "seed")

        ships_raw = d.get("ship", [])
        if not isinstance(ships_raw, list):
            raise self.error(
                "ship", ships_raw, "must be an array of tables ([[ship]] in TOML, a list in JSON)"
            )
        ships, expected, names = [], [], {}
        for k, raw in enumerate(ships_raw):
            spec, exp = self.ship(raw, f"ship[{k}]", speed)
            if spec.name:
                if spec.name in names:
                    raise self.error(
                        f"ship[{k}].name", spec.name, f"duplicates ship[{names[spec.name]}].name"
                    )
                names[spec.name] = k
            ships.append(spec)
            expected.append(exp)
        kw["ships"] = tuple(ships)
        any_expected = any(isinstance(r, Mapping) and "expected" in r for r in ships_raw)
        kw["expected"] = tuple(e or "" for e in expected) if any_expected else ()
        try:
            return Scenario(**kw)
        except InputError as e:  # a check only the dataclass makes (none known)
            raise ScenarioError(f"{self.source}: {e}") from None

    def workspace(self, w: Any) -> tuple[np.ndarray, tuple[float, float], list[list[int]]]:
        w = self.table(w, "workspace", _WORKSPACE_KEYS)
        cell_raw = self.array(w.get("cell", [3.0, 3.0]), "workspace.cell", 2, "(dX, dY) [m]")
        cell = tuple(
            self.number(c, f"workspace.cell[{k}]", "m", low=0.0, strict=True) for k, c in enumerate(cell_raw)
        )
        size_raw = self.array(w.get("size", [42.0, 42.0]), "workspace.size", 2, "(L_x, L_y) [m]")
        counts = []
        for k, s in enumerate(size_raw):
            length = self.number(s, f"workspace.size[{k}]", "m", low=0.0, strict=True)
            n = round(length / cell[k])
            if n < 1 or abs(n * cell[k] - length) > 1e-9 * max(length, cell[k]):
                raise self.error(
                    f"workspace.size[{k}]", s,
                    f"is not a whole number of cells of workspace.cell[{k}] = {cell[k]:g} m "
                    f"({length / cell[k]:.6g} cells)",
                )  # fmt: skip
            counts.append(n)
        nx, ny = counts
        obstacles = np.zeros((nx, ny), dtype=bool)
        blocks_raw = self.array(
            w.get("blocks", []), "workspace.blocks", None, "of blocks [i_first, i_last, j_first, j_last]"
        )
        blocks = []
        for k, b in enumerate(blocks_raw):
            path = f"workspace.blocks[{k}]"
            if not isinstance(b, list) or len(b) != 4 or not all(_is_int(v) for v in b):
                raise self.error(path, b, "must be 4 integers [i_first, i_last, j_first, j_last]")
            i0, i1, j0, j1 = (int(v) for v in b)
            for lo, hi, n, axis in ((i0, i1, nx, "i (North)"), (j0, j1, ny, "j (East)")):
                if not 0 <= lo <= hi < n:
                    raise self.error(
                        path, b, f"{axis} range {lo}..{hi} must satisfy 0 <= first <= last <= {n - 1} "
                        f"(the workspace has {n} cells along {axis[0]})",
                    )  # fmt: skip
            obstacles[i0 : i1 + 1, j0 : j1 + 1] = True
            blocks.append([i0, i1, j0, j1])
        return obstacles, cell, blocks  # type: ignore[return-value]

    def ship(self, s: Any, path: str, speed_u: float) -> tuple[TargetShipSpec, str]:
        s = self.table(s, path, _SHIP_KEYS, required=_SHIP_REQUIRED)
        name = self.string(s.get("name", ""), f"{path}.name")
        x = self.number(s["x"], f"{path}.x", "m")
        y = self.number(s["y"], f"{path}.y", "m")
        psi = self.angle(s["psi"], f"{path}.psi")
        u = self.multiple(s["speed"], f"{path}.speed", _TIMES_U, speed_u, "U", "m/s")
        if u < 0:
            raise self.error(f"{path}.speed", s["speed"], "must be >= 0 m/s")
        radius = self.length(s.get("radius", TS_RADIUS), f"{path}.radius", strict=True)
        motion = self.string(s.get("motion", "straight"), f"{path}.motion")
        if motion not in MOTIONS:
            raise self.error(f"{path}.motion", motion, f"must be one of {', '.join(map(repr, MOTIONS))}")
        walk_step = self.angle(s.get("walk_step", math.radians(1.0)), f"{path}.walk_step")
        if not 0.0 <= walk_step <= math.pi:
            raise self.error(f"{path}.walk_step", s.get("walk_step"), "must be in [0, pi] rad")
        expected = self.string(s.get("expected", ""), f"{path}.expected")
        if expected and expected not in RULES:
            raise self.error(
                f"{path}.expected", expected, f'is not a rule; use one of {", ".join(RULES)} or ""'
            )
        try:
            spec = TargetShipSpec(x, y, psi, u, radius=radius, motion=motion, walk_step=walk_step, name=name)
        except InputError as e:
            raise ScenarioError(f"{self.source}: {path}: {e}") from None
        return spec, expected


# ------------------------------------------------------------------------------------------------
# files
# ------------------------------------------------------------------------------------------------


def _data_dir():
    return resources.files("cse1.systems").joinpath("scenario_files")


def available() -> tuple[str, ...]:
    """Names of the built-in scenarios (the files ``cse1/systems/scenario_files/<name>.toml``), sorted."""
    return tuple(sorted(p.name[: -len(".toml")] for p in _data_dir().iterdir() if p.name.endswith(".toml")))


def loads(text: str, format: str = "toml", source: str = "<string>") -> Scenario:
    """A Scenario from the text of a scenario file.

    Parameters
    ----------
    text : str
        TOML or JSON text with the structure of ``docs/scenarios.md``.
    format : {"toml", "json"}
    source : str
        Named in error messages.

    Raises
    ------
    ScenarioError
        Syntax errors (with line and column), unknown or missing keys, bad values.
    """
    if format not in FORMATS:
        raise ScenarioError(f"format must be one of {FORMATS}, got {format!r}")
    if not isinstance(text, str):
        raise ScenarioError(f"{source}: the scenario text must be a str, got {type(text).__name__}")
    if format == "toml":
        try:
            d = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"{source}: invalid TOML: {e}") from None
    else:
        try:
            d = json.loads(text)
        except json.JSONDecodeError as e:
            raise ScenarioError(
                f"{source}: invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}"
            ) from None
    return Scenario.from_dict(d, source=source)


def _format_of(path: Path) -> str:
    ext = path.suffix.lower().lstrip(".")
    if ext not in FORMATS:
        raise ScenarioError(f"{path}: unknown scenario file type {path.suffix!r}; use .toml or .json")
    return ext


def _read(path: Path) -> Scenario:
    fmt = _format_of(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read the scenario file ({e.strerror or e})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {e.start})") from None
    return loads(text, fmt, source=str(path))


@cache
def _builtin(name: str) -> Scenario:
    res = _data_dir().joinpath(f"{name}.toml")
    return loads(res.read_text(encoding="utf-8"), "toml", source=str(res))


def load(name_or_path: str | os.PathLike[str] | Scenario) -> Scenario:
    """A scenario: a built-in name (:func:`available`), or a path to a .toml / .json file.

    A string is a built-in name unless it ends in .toml / .json or contains a path separator;
    a Scenario is returned as it is.

    Raises
    ------
    ScenarioError
        Unknown name (the message lists the built-ins), missing or unreadable file, or a bad
        file (see :func:`loads`).

    Examples
    --------
    >>> sc = load("head_on")                  # the thesis' head-on encounter (6.4.3)
    >>> sc.name, len(sc.ships), sc.expected
    ('head_on', 1, ('HO',))
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    if isinstance(name_or_path, os.PathLike):
        return _read(Path(name_or_path))
    if not isinstance(name_or_path, str):
        raise ScenarioError(f"load needs a scenario name or a file path, got {name_or_path!r}")
    s = name_or_path
    if s in available():
        return _builtin(s)
    if s.lower().endswith((".toml", ".json")) or "/" in s or os.sep in s:
        return _read(Path(s))
    hint = difflib.get_close_matches(s, available(), n=1)
    raise ScenarioError(
        f"unknown scenario {s!r}"
        + (f" (did you mean {hint[0]!r}?)" if hint else "")
        + f"; built-in scenarios: {', '.join(available())}; or give a path to a .toml / .json file"
    )


# -- writing ---------------------------------------------------------------------------------------


def _toml_str(s: str) -> str:
    out = json.dumps(s, ensure_ascii=False)  # escapes ", \ and control characters U+0000-U+001F
    return out.replace("\x7f", "\\u007F")


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if _is_int(v):
        return str(int(v))
    if _is_real(v):
        return repr(float(v))  # shortest round-trip form; always has "." or "e" (TOML float)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ScenarioError(f"cannot write {v!r} to TOML")


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, Mapping) for x in v)


def _to_toml(d: Mapping[str, Any]) -> str:
    lines = ["# cse1 scenario file (format: docs/scenarios.md)"]
    for k, v in d.items():
        if not isinstance(v, Mapping) and not _is_table_array(v):
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in d.items():
        if isinstance(v, Mapping):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
    for k, v in d.items():
        if _is_table_array(v):
            for item in v:
                lines += ["", f"[[{k}]]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


def dumps(scenario: Scenario, format: str = "toml") -> str:
    """The text of a scenario file (:meth:`Scenario.to_dict`, numbers in SI units).

    ``loads(dumps(s, f), f) == s`` for both formats.
    """
    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"dumps needs a Scenario, got {type(scenario).__name__}")
    if format not in FORMATS:
        raise ScenarioError(f"format must be one of {FORMATS}, got {format!r}")
    d = scenario.to_dict()
    if format == "json":
        return json.dumps(d, indent=2, ensure_ascii=False) + "\n"
    return _to_toml(d)


def dump(scenario: Scenario, path: str | os.PathLike[str]) -> Path:
    """Write a scenario file; the format follows the extension (.toml or .json). Returns the path."""
    p = Path(path)
    text = dumps(scenario, _format_of(p))
    try:
        p.write_text(text, encoding="utf-8")
    except OSError as e:
        raise ScenarioError(f"{p}: cannot write the scenario file ({e.strerror or e})") from None
    return p
