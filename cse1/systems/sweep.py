"""Monte Carlo COLREGs sweeps: many encounters run in parallel and judged by the rules.

A sweep is a :class:`SweepSpec` (random encounters or a suite of scenarios, the vessel, the
limits) expanded into tasks; :func:`run_task` runs one (planner + LOS on the kinematic or
MuJoCo vessel, or the full GNC loop) and judges it with :func:`cse1.systems.compliance.evaluate_run`;
:func:`sweep` runs them all on a local pool of processes (or a Dask cluster), resumably, and
:func:`report` sums the records up (rates with Wilson intervals, per rule and per encounter
type). The random encounter distribution (:func:`draw_encounter`) is timed so that every TS
is a real risk of collision: see ``docs/sweeps.md``, which also has the spec file format.
Public: :class:`SweepSpec`, :func:`load_spec`, :class:`TSDraw`, :class:`EncounterDraw`,
:func:`draw_encounter`, :func:`encounter_scenario`, :func:`no_avoidance_cpa`, :class:`SweepTask`,
:func:`make_tasks`, :func:`task_scenario`, :func:`run_task`, :func:`sweep`, :class:`SweepResult`,
:func:`report`, :class:`SweepReport`, :class:`Proportion`, :func:`write_report`,
:func:`wilson_interval`, :data:`TYPES`, :data:`VESSELS`. Frames: {n} x North, y East [m],
heading from North towards East [rad]; SI units.
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import json
import logging
import math
import multiprocessing as mp
import os
import re
import time
import tomllib
from collections import Counter, deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import wait as _wait
from pathlib import Path
from typing import Any

import numpy as np

from cse1.checks import json_safe
from cse1.errors import (
    Cse1Error,
    InputError,
    ParameterError,
    RunTimeoutError,
    ScenarioError,
    SystemDependencyError,
)
from cse1.physics.vessel import LENGTH
from cse1.systems.compliance import RULES, TYPES

__all__ = [
    "TYPES",
    "VESSELS",
    "EncounterDraw",
    "Proportion",
    "SweepReport",
    "SweepResult",
    "SweepSpec",
    "SweepTask",
    "TSDraw",
    "draw_encounter",
    "encounter_scenario",
    "load_spec",
    "make_tasks",
    "no_avoidance_cpa",
    "report",
    "run_task",
    "sweep",
    "task_scenario",
    "wilson_interval",
    "write_report",
]

log = logging.getLogger("cse1.systems.sweep")

#: Vessels a sweep can run on: planner + LOS on the kinematic model or on the MuJoCo physics,
#: or the full GNC loop on MuJoCo (:func:`cse1.systems.gnc.run_gnc`).
VESSELS = ("kinematic", "mujoco", "gnc")
#: Default wall-clock limit per run [s].
DEFAULT_TIMEOUT = {"kinematic": 300.0, "mujoco": 1800.0, "gnc": 1800.0}
#: Sources of encounters.
SOURCES = ("random", "suite")
#: Values of ``SweepSpec.ships``.
SHIPS = (1, 2, 3, "1-3")

# -- the random encounter distribution (docs/sweeps.md) -------------------------------------------
#: OS start (x, y, psi) [m, m, rad] and goal (x, y) [m] of the template: the straight diagonal.
START = (1.5, 40.5, -math.pi / 4)
GOAL = (40.5, 1.5)
#: Route length D [m] and course chi [rad] (the planner flies the diagonal within 1e-11 m).
ROUTE_LENGTH = math.hypot(GOAL[0] - START[0], GOAL[1] - START[1])
ROUTE_COURSE = math.atan2(GOAL[1] - START[1], GOAL[0] - START[0])
#: Per intended type: the relative course psi_rel [deg] and speed factor k ranges (uniform).
TYPE_DRAWS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "head-on": ((165.0, 195.0), (0.5, 1.2)),
    "crossing-give-way": ((-150.0, -30.0), (0.5, 1.2)),
    "crossing-stand-on": ((30.0, 150.0), (0.5, 1.2)),
    "overtaking": ((-20.0, 20.0), (0.3, 0.6)),
    "overtaken": ((-20.0, 20.0), (1.4, 2.0)),
}
#: Meeting fraction f of the route, and the miss distance b as a multiple of the safe distance.
FRACTION = (0.35, 0.75)
MISS = 0.9
#: A TS starts at least this far from the OS start / from every other TS's start [m].
MIN_RANGE_OS = 8.0
MIN_RANGE_TS = 3.0
MAX_TRIES = 200
#: Environment variable of the test-only fault hook of :func:`run_task`.
FAULT_ENV = "CSE1_SWEEP_FAULT"
#: Sampling interval of the downsampled tracks of failing runs [s].
TRACK_INTERVAL = 2.0


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a proportion k / n (95 % for z = 1.96).

    Parameters
    ----------
    k, n : int
        Successes and trials, 0 <= k <= n; n = 0 gives (0, 1) (nothing known).
    z : float, default 1.96
        The normal quantile of the confidence level (> 0).

    Returns
    -------
    (lo, hi) : tuple of float
        Bounds in [0, 1].
    """
    for name, v in (("k", k), ("n", n)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ParameterError(f"wilson_interval: {name} must be a non-negative integer, got {v!r}")
    if k > n:
        raise ParameterError(f"wilson_interval: k = {k} must not exceed n = {n}")
    if isinstance(z, bool) or not isinstance(z, (int, float)) or not math.isfinite(z) or z <= 0:
        raise ParameterError(f"wilson_interval: z must be a positive number, got {z!r}")
    if n == 0:
        return 0.0, 1.0
    p, z2 = k / n, z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


# ------------------------------------------------------------------------------------------------
# the spec
# ------------------------------------------------------------------------------------------------


def _show(value: Any) -> str:
    if isinstance(value, tuple):
        value = list(value)
    try:
        return json.dumps(value, ensure_ascii=False)
    except (TypeError, ValueError):
        return repr(value)


def _bad(path: str, value: Any, why: str) -> ScenarioError:
    return ScenarioError(f"{path} = {_show(value)}: {why}")


def _is_int(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, np.integer))


def _is_real(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float, np.integer, np.floating))


def _check_str(v: Any, path: str, choices: tuple | None = None) -> str:
    if not isinstance(v, str) or not v.strip():
        raise _bad(path, v, "must be a non-empty string")
    if choices is not None and v not in choices:
        raise _bad(path, v, f"must be one of {', '.join(map(_show, choices))}")
    return v


def _check_int(v: Any, path: str, low: int, optional: bool = False) -> int | None:
    if v is None and optional:
        return None
    if not _is_int(v) or v < low:
        raise _bad(path, v, f"must be an integer >= {low}")
    return int(v)


def _check_real(v: Any, path: str, unit: str, optional: bool = False) -> float | None:
    if v is None and optional:
        return None
    if not _is_real(v) or not math.isfinite(float(v)) or float(v) <= 0:
        raise _bad(path, v, f"must be a positive number [{unit}]")
    return float(v)


def _check_ships(v: Any, path: str) -> int | str:
    if not ((_is_int(v) and v in (1, 2, 3)) or v == "1-3"):
        raise _bad(path, v, 'must be 1, 2, 3 or "1-3"')
    return v if isinstance(v, str) else int(v)


def _check_types(v: Any, path: str) -> tuple[str, ...]:
    if isinstance(v, str) or not isinstance(v, Iterable):
        raise _bad(path, v, f"must be a list of encounter types out of {', '.join(TYPES)}")
    items = tuple(v)
    if not items:
        raise _bad(path, list(items), "must name at least one type")
    for k, t in enumerate(items):
        if t not in TYPES:
            hint = difflib.get_close_matches(str(t), TYPES, n=1)
            raise _bad(f"{path}[{k}]", t, f"is not a type; use one of {', '.join(TYPES)}"
                       + (f" (did you mean {hint[0]!r}?)" if hint else ""))
        if t in items[:k]:
            raise _bad(f"{path}[{k}]", t, "is given twice")
    return items


def _check_names(v: Any, path: str) -> tuple[str, ...]:
    if isinstance(v, str) or not isinstance(v, Iterable):
        raise _bad(path, v, "must be a list of scenario names or files")
    items = tuple(v)
    for k, s in enumerate(items):
        _check_str(s, f"{path}[{k}]")
    return items


def _check_share(v: Any, path: str) -> float:
    if not _is_real(v) or not 0.0 <= float(v) <= 1.0:
        raise _bad(path, v, "must be a number in [0, 1]")
    return float(v)


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs (validated; errors name the field and the value).

    Parameters
    ----------
    name : str, default "sweep"
        A label (report titles, scenario names).
    source : {"random", "suite"}
        Random encounters (:func:`draw_encounter`) or the scenarios of a suite.
    suite : str, optional
        With ``source = "suite"``: a suite of :mod:`cse1.systems.suites` ("thesis", "imazu",
        "congested"), or a label for ``scenarios``.
    scenarios : tuple of str, default ()
        With ``source = "suite"``: built-in scenario names or scenario files to run instead of
        a named suite.
    n : int, optional
        Random: the number of encounters (required, >= 1). Suite: run only the first n.
    seed : int, optional
        Random: the root seed (default 0; encounter i draws from ``SeedSequence(seed,
        spawn_key=(i,))``). Suite: overrides every scenario's seed (default: their own).
    ships : {1, 2, 3, "1-3"}, default 1
        Random: TS per encounter ("1-3": uniform).
    types : tuple of str, default all of :data:`TYPES`
        Random: the intended encounter types, drawn uniformly.
    vessel : {"kinematic", "mujoco", "gnc"}, default "kinematic"
        Planner + LOS on the kinematic model or on MuJoCo, or the full GNC loop (:data:`VESSELS`).
    T_max : float, optional  [s]
        Simulated time limit (default: 600 s for random encounters, the scenario's for a suite).
    wall_timeout : float, optional  [s]
        Wall-clock limit per run (default :data:`DEFAULT_TIMEOUT`: 300 s kinematic, 1800 s
        mujoco / gnc); see :attr:`run_timeout`.
    walk_share : float, default 0.0
        Random: the share of TS that do the 6.4.3 random walk instead of going straight.
    """

    name: str = "sweep"
    source: str = "random"
    suite: str | None = None
    scenarios: tuple[str, ...] = ()
    n: int | None = None
    seed: int | None = None
    ships: int | str = 1
    types: tuple[str, ...] = TYPES
    vessel: str = "kinematic"
    T_max: float | None = None
    wall_timeout: float | None = None
    walk_share: float = 0.0

    def __post_init__(self) -> None:
        p = "SweepSpec."
        checks: dict[str, Callable[[Any, str], Any]] = {
            "name": _check_str, "source": lambda v, q: _check_str(v, q, SOURCES),
            "suite": lambda v, q: None if v is None else _check_str(v, q), "scenarios": _check_names,
            "n": lambda v, q: _check_int(v, q, 1, optional=True),
            "seed": lambda v, q: _check_int(v, q, 0, optional=True), "ships": _check_ships,
            "types": _check_types, "vessel": lambda v, q: _check_str(v, q, VESSELS),
            "T_max": lambda v, q: _check_real(v, q, "s", optional=True),
            "wall_timeout": lambda v, q: _check_real(v, q, "s", optional=True), "walk_share": _check_share,
        }  # fmt: skip
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, checks[f.name](getattr(self, f.name), p + f.name))
        self._check_source(p)

    def _check_source(self, p: str) -> None:
        if self.source == "random":
            if self.n is None:
                raise _bad(p + "n", None, "a random sweep needs the number of encounters n >= 1")
            for key in ("suite", "scenarios"):
                if getattr(self, key):
                    raise _bad(p + key, getattr(self, key), 'only goes with source = "suite"')
            return
        if not self.suite and not self.scenarios:
            raise _bad(p + "suite", self.suite, 'source = "suite" needs a suite name (or scenarios)')
        for key, default in (("ships", 1), ("types", TYPES), ("walk_share", 0.0)):
            if getattr(self, key) != default:
                raise _bad(p + key, getattr(self, key), 'only goes with source = "random"')

    @property
    def run_timeout(self) -> float:
        """The wall-clock limit per run [s]: ``wall_timeout`` or the vessel's default."""
        return self.wall_timeout if self.wall_timeout is not None else DEFAULT_TIMEOUT[self.vessel]

    @property
    def label(self) -> str:
        """The suite's label (its name, or "custom" for a list of scenarios)."""
        return self.suite or "custom"

    def replace(self, **changes: Any) -> SweepSpec:
        """A copy with some fields changed (validated like a new spec)."""
        names = [f.name for f in dataclasses.fields(self)]
        for key in changes:
            if key not in names:
                hint = difflib.get_close_matches(key, names, n=1)
                raise ScenarioError(f"SweepSpec has no field {key!r}"
                                    + (f"; did you mean {hint[0]!r}?" if hint else ""))
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """The fields as plain JSON types (the ``[sweep]`` table of a spec file)."""
        d = dataclasses.asdict(self)
        d["scenarios"], d["types"] = list(self.scenarios), list(self.types)
        return d

    @classmethod
    def from_dict(cls, d: Any, source: str = "<dict>") -> SweepSpec:
        """A spec from the file structure ``{"sweep": {...}}``; errors name ``source`` and the key path."""
        if not isinstance(d, Mapping) or set(d) != {"sweep"} or not isinstance(d["sweep"], Mapping):
            raise ScenarioError(f"{source}: a sweep spec is one table [sweep] of keys, got top-level keys "
                                f"{_show(sorted(map(str, d)) if isinstance(d, Mapping) else d)}")
        table = d["sweep"]
        names = [f.name for f in dataclasses.fields(cls)]
        for key in table:
            if key not in names:
                hint = difflib.get_close_matches(str(key), names, n=1)
                raise ScenarioError(f"{source}: unknown key sweep.{key} = {_show(table[key])}"
                                    + (f"; did you mean sweep.{hint[0]}?" if hint else "")
                                    + f" (allowed: {', '.join(names)})")
        try:
            return cls(**dict(table))
        except ScenarioError as e:
            raise ScenarioError(f"{source}: " + str(e).replace("SweepSpec.", "sweep.")) from None

    def first_difference(self, other: SweepSpec) -> tuple[str, Any, Any] | None:
        """The first field (name, own value, other's value) in which two specs differ, or None."""
        a, b = self.as_dict(), other.as_dict()
        return next(((k, a[k], b[k]) for k in a if a[k] != b[k]), None)


def load_spec(path: str | os.PathLike[str]) -> SweepSpec:
    """A :class:`SweepSpec` from a TOML or JSON file with one ``[sweep]`` table (``docs/sweeps.md``).

    Raises
    ------
    ScenarioError
        Missing or unreadable file, bad syntax, an unknown key or a bad value (the message
        names the file, the key path such as ``sweep.ships`` and the value).
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in (".toml", ".json"):
        raise ScenarioError(f"{p}: unknown sweep spec file type {p.suffix!r}; use .toml or .json")
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{p}: no such sweep spec file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f"{p}: cannot read the sweep spec ({e})") from None
    try:
        d = tomllib.loads(text) if ext == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as e:
        raise ScenarioError(f"{p}: invalid {ext[1:].upper()}: {e}") from None
    return SweepSpec.from_dict(d, source=str(p))


# ------------------------------------------------------------------------------------------------
# the random encounters
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TSDraw:
    """One drawn TS of a random encounter.

    Attributes
    ----------
    type : str                  the intended encounter type (one of :data:`TYPES`)
    psi_rel : float  [rad]      TS course relative to the route's course chi
    k : float                   TS speed factor (speed k U)
    f : float                   meeting fraction of the route
    b : float  [m]              signed miss distance (the CPA would be abs(b))
    t_meet : float  [s]         f D / U, when the CPA would be
    x, y, psi, speed : float    the TS start [m], course [rad] and speed [m/s]
    motion : str                "straight" or "random_walk"
    tries : int                 draws of (k, f, b) until the start was acceptable
    cpa, tcpa : float  [m], [s] the no-avoidance CPA and its time (:func:`no_avoidance_cpa`)
    """

    type: str
    psi_rel: float
    k: float
    f: float
    b: float
    t_meet: float
    x: float
    y: float
    psi: float
    speed: float
    motion: str
    tries: int
    cpa: float
    tcpa: float

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["psi_rel_deg"] = math.degrees(self.psi_rel)
        return d


@dataclass(frozen=True)
class EncounterDraw:
    """Random encounter ``index`` of a spec: the TS and the scenario's seed."""

    index: int
    world_seed: int
    ships: tuple[TSDraw, ...]


def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def no_avoidance_cpa(x: float, y: float, psi: float, speed: float, U: float = 0.2) -> tuple[float, float]:
    """CPA [m] and its time [s] of a straight TS and the OS flying the straight route at U.

    The OS runs from :data:`START` to :data:`GOAL` (course chi, length D) and the run ends when
    it arrives, at D / U: the CPA is the exact minimum of the centre distance over [0, D / U].

    Parameters
    ----------
    x, y, psi, speed : float
        TS start [m], course [rad] and speed [m/s].
    U : float, default 0.2
        OS speed [m/s].
    """
    r0 = np.array([x - START[0], y - START[1]])
    v = speed * _unit(psi) - U * _unit(ROUTE_COURSE)
    vv = float(v @ v)
    t = 0.0 if vv == 0 else min(max(-float(r0 @ v) / vv, 0.0), ROUTE_LENGTH / U)
    return float(np.linalg.norm(r0 + t * v)), t


def _place(rng: np.random.Generator, kind: str, psi_rel: float, others: list[np.ndarray], U: float,
           safe: float) -> tuple[float, float, float, float, np.ndarray, int]:
    """Draw (k, f, b) until the TS starts far enough from the OS and the other TS."""
    k_range = TYPE_DRAWS[kind][1]
    S, chi = np.array(START[:2]), ROUTE_COURSE
    for tries in range(1, MAX_TRIES + 1):
        k = float(rng.uniform(*k_range))
        f = float(rng.uniform(*FRACTION))
        b = float(rng.uniform(-MISS * safe, MISS * safe))
        t_m = f * ROUTE_LENGTH / U
        d_ts = _unit(chi + psi_rel)
        v_rel = k * U * d_ts - U * _unit(chi)
        w = np.array([-v_rel[1], v_rel[0]]) / float(np.linalg.norm(v_rel))
        p0 = S + f * ROUTE_LENGTH * _unit(chi) + b * w - k * U * t_m * d_ts
        if np.linalg.norm(p0 - S) >= MIN_RANGE_OS and all(np.linalg.norm(p0 - q) >= MIN_RANGE_TS for q in others):
            return k, f, b, t_m, p0, tries
    raise ScenarioError(f"no acceptable start for a {kind} TS (psi_rel = {math.degrees(psi_rel):.1f} deg) in "
                        f"{MAX_TRIES} draws: it must start >= {MIN_RANGE_OS:g} m from the OS and "
                        f">= {MIN_RANGE_TS:g} m from the other TS")


def _draw_ts(rng: np.random.Generator, spec: SweepSpec, others: list[np.ndarray]) -> TSDraw:
    from cse1.physics.frames import wrap_angle

    U, safe = 0.2, 2 * LENGTH
    kind = spec.types[int(rng.integers(len(spec.types)))]
    psi_rel = math.radians(float(rng.uniform(*TYPE_DRAWS[kind][0])))
    k, f, b, t_m, p0, tries = _place(rng, kind, psi_rel, others, U, safe)
    walk = bool(rng.random() < spec.walk_share)
    psi = float(wrap_angle(ROUTE_COURSE + psi_rel))
    cpa, tcpa = no_avoidance_cpa(float(p0[0]), float(p0[1]), psi, k * U, U)
    return TSDraw(kind, float(wrap_angle(psi_rel)), k, f, b, t_m, float(p0[0]), float(p0[1]), psi, k * U,
                  "random_walk" if walk else "straight", tries, cpa, tcpa)


def draw_encounter(spec: SweepSpec, index: int) -> EncounterDraw:
    """Random encounter ``index`` of ``spec``: a pure function of (spec, index), not of N.

    From ``default_rng(SeedSequence(spec.seed or 0, spawn_key=(index,)))``: the number of TS
    (``spec.ships``; "1-3" uniform), then per TS its intended type (uniform over
    ``spec.types``), psi_rel (:data:`TYPE_DRAWS`), then (k, f, b) together until the start is
    acceptable, then its motion (a uniform number below ``walk_share``: random walk); last the
    scenario's seed. The placement and its reasons are in ``docs/sweeps.md``.

    Raises
    ------
    ScenarioError
        ``spec`` is not a random sweep, or no acceptable start was found in 200 draws.
    """
    if not isinstance(spec, SweepSpec) or spec.source != "random":
        raise ScenarioError(f"draw_encounter needs a random SweepSpec, got {spec!r}")
    if not _is_int(index) or index < 0:
        raise ScenarioError(f"draw_encounter: index must be a non-negative integer, got {index!r}")
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed or 0, spawn_key=(int(index),)))
    n_ts = int(rng.integers(1, 4)) if spec.ships == "1-3" else int(spec.ships)
    ships: list[TSDraw] = []
    for m in range(n_ts):
        try:
            ships.append(_draw_ts(rng, spec, [np.array([s.x, s.y]) for s in ships]))
        except ScenarioError as e:
            raise ScenarioError(f"encounter {index} (seed {spec.seed or 0}), TS {m}: {e}") from None
    return EncounterDraw(int(index), int(rng.integers(0, 2**31 - 1)), tuple(ships))


def _template(spec: SweepSpec):
    from cse1.systems.scenarios import Scenario

    # underway at U from t = 0: the route (and the no-avoidance CPA) is flown from the start
    return Scenario(name=spec.name, start=START, goal=GOAL, start_speed=0.2, T_max=spec.T_max or 600.0)


def encounter_scenario(spec: SweepSpec, index: int, draw: EncounterDraw | None = None):
    """The :class:`cse1.systems.scenarios.Scenario` of random encounter ``index`` (drawn unless given)."""
    from cse1.guidance.world import TargetShipSpec

    d = draw_encounter(spec, index) if draw is None else draw
    ships = tuple(TargetShipSpec(s.x, s.y, s.psi, s.speed, motion=s.motion, name=f"TS{m}")
                  for m, s in enumerate(d.ships))
    what = "; ".join(f"TS{m} {s.type} psi_rel {math.degrees(s.psi_rel):.1f} deg, {s.k:.2f} U, meets at "
                     f"f = {s.f:.2f}, miss {s.b:+.2f} m" for m, s in enumerate(d.ships))
    return _template(spec).replace(
        name=f"{spec.name}_{index:05d}", ships=ships, seed=d.world_seed,
        description=f"cse1 sweep {spec.name!r}, random encounter {index} (seed {spec.seed or 0}): {what}")


# ------------------------------------------------------------------------------------------------
# tasks
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepTask:
    """One run of a sweep: its key, its index and the spec (with the scenario of a suite entry)."""

    key: str
    index: int
    spec: SweepSpec
    scenario: dict | None = None


def _suite_scenarios(spec: SweepSpec) -> tuple:
    from cse1.systems.scenarios import load

    if spec.scenarios:
        return tuple(load(s) for s in spec.scenarios)
    try:
        from cse1.systems import suites
    except ImportError:
        raise ScenarioError(f"sweep.suite = {spec.suite!r}: the suites module cse1.systems.suites is not available; "
                            "give the scenarios instead (sweep.scenarios)") from None
    if spec.suite not in suites.SUITES:
        raise _bad("sweep.suite", spec.suite, f"is not a suite; use one of {', '.join(suites.SUITES)}")
    return tuple(suites.suite(spec.suite))


def _safe_key(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("._") or "scenario"


def make_tasks(spec: SweepSpec, scenarios: Sequence | None = None) -> list[SweepTask]:
    """The tasks of a spec, in order: keys ``r00000``... (random) or ``000-<name>``... (suite).

    ``scenarios`` (Scenario objects) replaces the suite's for ``source = "suite"``.
    """
    if not isinstance(spec, SweepSpec):
        raise ScenarioError(f"spec must be a SweepSpec, got {type(spec).__name__}")
    if spec.source == "random":
        if scenarios is not None:
            raise ScenarioError("scenarios go with a suite sweep, not a random one")
        return [SweepTask(f"r{i:05d}", i, spec) for i in range(spec.n)]
    scs = _suite_scenarios(spec) if scenarios is None else tuple(scenarios)
    scs = scs[: spec.n] if spec.n else scs
    return [SweepTask(f"{j:03d}-{_safe_key(sc.name)}", j, spec, sc.to_dict()) for j, sc in enumerate(scs)]


def task_scenario(task: SweepTask):
    """(scenario, draw or None) of a task, with the spec's T_max and seed applied."""
    from cse1.systems.scenarios import Scenario

    spec = task.spec
    if task.scenario is None:
        draw = draw_encounter(spec, task.index)
        return encounter_scenario(spec, task.index, draw), draw
    sc = Scenario.from_dict(task.scenario, source=f"suite entry {task.key}")
    changes = {k: v for k, v in (("T_max", spec.T_max), ("seed", spec.seed)) if v is not None}
    return (sc.replace(**changes) if changes else sc), None


# ------------------------------------------------------------------------------------------------
# one run
# ------------------------------------------------------------------------------------------------


def _fault_hook(task: SweepTask) -> None:
    """Test-only: ``CSE1_SWEEP_FAULT="hang=I,raise=J,exit=K"`` makes task index I sleep an hour
    (past any timeout), J raise a RuntimeError, K kill its process (os._exit(3))."""
    spec = os.environ.get(FAULT_ENV, "")
    for item in filter(None, (s.strip() for s in spec.split(","))):
        action, _, idx = item.partition("=")
        if idx.strip() != str(task.index):
            continue
        if action == "hang":
            time.sleep(3600.0)
        elif action == "raise":
            raise RuntimeError(f"injected fault ({FAULT_ENV}) in task {task.key}")
        elif action == "exit":
            os._exit(3)


def _simulate(sc, spec: SweepSpec):
    """The log of one run on the spec's vessel."""
    if spec.vessel == "gnc":
        from cse1.systems.gnc import run_gnc

        return run_gnc(sc, wall_timeout=spec.run_timeout)
    from cse1.systems.runner import run

    return run(sc, vessel=spec.vessel, wall_timeout=spec.run_timeout)


def _first_rules(rules: np.ndarray) -> list[str]:
    return [next((str(r) for r in rules[:, m] if str(r) != "none"), "none") for m in range(rules.shape[1])]


def _verdict(v) -> dict:
    if v is None:
        return {"applies": False, "passed": None, "score": None, "time": None, "reason": ""}
    return {"applies": True, "passed": bool(v.passed), "score": float(v.score), "time": v.time, "reason": v.reason,
            "excused": bool(v.excused)}


def _track(run) -> dict:
    """OS and TS positions every TRACK_INTERVAL (and the last sample), rounded to mm."""
    n = len(run.t)
    stride = max(1, round(TRACK_INTERVAL / run.scenario.h))
    idx = list(range(0, n, stride)) + ([n - 1] if (n - 1) % stride else [])

    def mm(a: np.ndarray) -> list:
        return np.round(a, 3).tolist()

    return {"t": mm(run.t[idx]), "extent": list(run.scenario.extent), "os": mm(run.eta[idx, :2]),
            "ts": [mm(run.ts[idx, m, :2]) for m in range(run.ts.shape[1])]}


def _summarise(log_, ev) -> dict:
    """The record fields of a finished run."""
    run = getattr(log_, "run", log_)
    o = run.outcome
    failures = [{"ship": m, "rule": v.rule, "time": v.time, "reason": v.reason} for m, v in ev.failures()]
    rec = {
        "reached": bool(o.reached), "time": float(o.time), "path_length": float(o.path_length),
        "collisions": list(o.collisions), "trapped": bool(o.trapped), "no_way_out": int(o.no_way_out),
        "min_distance": list(o.min_distance), "planner_rule": _first_rules(run.rules),
        "rules": {r: _verdict(v) for r, v in ev.rule_verdicts().items()},
        "encounters": [{"ship": e.ship, "type": e.type, "nominal": e.nominal, "t_start": e.t_start,
                        "min_distance": e.min_distance,
                        "verdicts": {r: bool(v.passed) for r, v in e.verdicts.items()},
                        "failed": [r for r, v in e.verdicts.items() if not v.passed],
                        "excused": [r for r, v in e.verdicts.items() if v.excused]} for e in ev.encounters],
        "failures": failures,
    }  # fmt: skip
    rec["failed"] = bool(failures or o.collisions or o.trapped or not o.reached)
    if rec["failed"]:
        rec["track"] = _track(run)
    return rec


def _base_record(task: SweepTask) -> dict:
    spec = task.spec
    name = f"{spec.name}_{task.index:05d}" if task.scenario is None else task.scenario.get("name")
    return {"key": task.key, "index": task.index, "scenario": name, "source": spec.source, "seed": None,
            "vessel": spec.vessel, "status": "ok", "error": None, "safe_distance": 2 * LENGTH, "draws": None}


def _error(kind: str, message: str) -> dict:
    return {"type": kind, "message": message}


def run_task(task: SweepTask) -> dict:
    """Run one task and judge it: a small JSON-safe record (``docs/sweeps.md`` lists its fields).

    Builds the scenario (the random draw or the suite entry), runs it on the spec's vessel with
    its wall-clock limit, evaluates it with :func:`cse1.systems.compliance.evaluate_run`. Nothing
    escapes: an exception becomes ``status = "error"`` (with its type and message), a
    :class:`cse1.errors.RunTimeoutError` ``status = "timeout"``. A failing run (collision,
    trap, not reached, a failed rule, an error) carries its track every 2 s.

    Test-only hook: the environment variable ``CSE1_SWEEP_FAULT`` (``"hang=I,raise=J,exit=K"``)
    makes the task of index I hang, J raise, K kill its worker process.
    """
    t0 = time.perf_counter()
    rec = _base_record(task)
    try:
        _fault_hook(task)
        sc, draw = task_scenario(task)
        rec.update(scenario=sc.name, seed=sc.seed, safe_distance=sc.safe_distance,
                   draws=None if draw is None else [s.as_dict() for s in draw.ships])
        from cse1.systems.compliance import evaluate_run

        lg = _simulate(sc, task.spec)
        rec.update(_summarise(lg, evaluate_run(lg)))
    except RunTimeoutError as e:
        rec.update(status="timeout", error=_error(type(e).__name__, str(e)), failed=True)
    except Exception as e:  # noqa: BLE001  (a sweep records every failure and carries on)
        rec.update(status="error", error=_error(type(e).__name__, str(e)), failed=True)
    rec["wall_time"] = time.perf_counter() - t0
    return json_safe(rec)


# ------------------------------------------------------------------------------------------------
# executors
# ------------------------------------------------------------------------------------------------


def _worker_main(conn, vessel: str) -> None:
    """A pool worker: import what a run needs, say "ready", then run the tasks the parent sends
    until it sends None (so a task's time limit does not include the start-up)."""
    from cse1.systems import compliance, runner  # noqa: F401  (warm imports)

    if vessel == "gnc":
        from cse1.systems import gnc  # noqa: F401
    conn.send("ready")
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        record = run_task(task)
        try:
            conn.send(record)
        except OSError:  # the parent is gone (interrupted): nothing to report to
            return


class _Worker:
    """One worker process with its own pipe; ``ready`` once started, ``task``/``started`` while busy."""

    def __init__(self, ctx, vessel: str) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, vessel), daemon=True)
        self.proc.start()
        child.close()
        self.ready = False
        self.task: SweepTask | None = None
        self.started = 0.0

    def check_ready(self) -> bool:
        """Take the worker's "ready" if it came; SystemDependencyError if it died starting up."""
        if not self.ready and self.conn.poll():
            try:
                self.ready = self.conn.recv() == "ready"
            except (EOFError, OSError):
                pass
        if not self.ready and not self.proc.is_alive():
            raise SystemDependencyError(f"a sweep worker process died while starting (exit code "
                                        f"{self.proc.exitcode}); run one task with cse1.systems.sweep.run_task to see why")
        return self.ready

    def send(self, task: SweepTask) -> None:
        self.task, self.started = task, time.perf_counter()
        self.conn.send(task)

    def stop(self, kill: bool = False) -> None:
        if kill:
            self.proc.kill()
        else:
            try:
                self.conn.send(None)
            except (OSError, ValueError):
                self.proc.kill()
        self.proc.join(5.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(5.0)
        self.conn.close()


def _lost(task: SweepTask, status: str, kind: str, message: str, wall: float) -> dict:
    rec = _base_record(task)
    rec.update(status=status, error=_error(kind, message), failed=True, wall_time=wall)
    return json_safe(rec)


def _poll(w: _Worker, limit: float) -> tuple[dict | None, bool]:
    """(record, worker lost) of a busy worker: the record once its task is over (done, the worker
    died, or past ``limit``), else None."""
    wall = time.perf_counter() - w.started
    if w.conn.poll():
        try:
            return w.conn.recv(), False
        except (EOFError, OSError):
            pass
    if not w.proc.is_alive():
        msg = f"the worker process died (exit code {w.proc.exitcode})"
        return _lost(w.task, "crash", "WorkerDied", msg, wall), True
    if wall > limit:
        msg = f"killed after {wall:.0f} s of wall time (limit {limit:g} s)"
        return _lost(w.task, "timeout", "HardTimeout", msg, wall), True
    return None, False


def _feed(pool: list[_Worker], pending: deque, ctx, vessel: str) -> None:
    """Give each idle, ready worker the next pending task; replace one that died while idle."""
    for w in list(pool):
        if w.task is not None:
            continue
        if w.ready and not w.proc.is_alive():
            w.stop(kill=True)
            pool.remove(w)
            if pending:
                pool.append(_Worker(ctx, vessel))
        elif w.check_ready() and pending:
            w.send(pending.popleft())


def _run_local(tasks: Sequence[SweepTask], on_record: Callable[[dict], None], workers: int,
               limit: float) -> None:
    """Run ``tasks`` on ``workers`` spawned processes; a hung or dead worker is replaced."""
    ctx = mp.get_context("spawn")
    pending = deque(tasks)
    vessel = tasks[0].spec.vessel if tasks else "kinematic"
    pool = [_Worker(ctx, vessel) for _ in range(min(workers, len(pending)))]
    try:
        while pending or any(w.task for w in pool):
            _feed(pool, pending, ctx, vessel)
            watched = [w for w in pool if w.task is not None or not w.ready]
            _wait([w.conn for w in watched] + [w.proc.sentinel for w in watched], timeout=0.5)
            for w in [w for w in pool if w.task is not None]:
                rec, lost = _poll(w, limit)
                if rec is None:
                    continue
                on_record(rec)
                w.task = None
                if lost:  # replace a hung or dead worker (if there is work left)
                    w.stop(kill=True)
                    pool.remove(w)
                    if pending:
                        pool.append(_Worker(ctx, vessel))
    finally:
        for w in pool:
            w.stop(kill=w.task is not None)


def _run_dask(tasks: Sequence[SweepTask], on_record: Callable[[dict], None], dask) -> None:
    """Run ``tasks`` on a Dask cluster (a ``distributed.Client`` or a scheduler address)."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError("--dask needs the Dask 'distributed' package: pip install 'cse1[cluster]'") from None
    own = not isinstance(dask, Client)
    try:
        client = Client(dask) if own else dask
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(f"cannot connect to the Dask scheduler at {dask!r}: {e}") from None
    try:
        futures = {client.submit(run_task, t, pure=False): t for t in tasks}
        for fut in as_completed(futures):
            task = futures[fut]
            try:
                rec = fut.result()
            except Exception as e:  # noqa: BLE001  (KilledWorker: the worker was lost)
                rec = _lost(task, "crash", type(e).__name__, str(e) or "the Dask worker was lost", math.nan)
            on_record(rec)
            fut.release()
    finally:
        if own:
            client.close()


# ------------------------------------------------------------------------------------------------
# the sweep directory
# ------------------------------------------------------------------------------------------------


def _read_records(path: Path) -> list[dict]:
    """The records of OUT/records.jsonl; a torn last line (an interrupted write) is cut off."""
    if not path.exists():
        return []
    data = path.read_bytes()
    records, good = [], 0
    for line in data.splitlines(keepends=True):
        try:
            records.append(json.loads(line))
        except (json.JSONDecodeError, UnicodeDecodeError):
            break
        good += len(line)
    if good < len(data):
        log.warning("%s: cutting off a torn record at byte %d", path, good)
        with path.open("r+b") as f:
            f.truncate(good)
        if good and not data[:good].endswith(b"\n"):
            with path.open("ab") as f:
                f.write(b"\n")
    return records


def _check_spec_file(out: Path, spec: SweepSpec) -> None:
    p = out / "spec.json"
    if not p.exists():
        p.write_text(json.dumps({"sweep": spec.as_dict()}, indent=2) + "\n", encoding="utf-8")
        return
    try:
        old = SweepSpec.from_dict(json.loads(p.read_text(encoding="utf-8")), source=str(p))
    except (json.JSONDecodeError, OSError) as e:
        raise ScenarioError(f"{p}: unreadable sweep spec ({e}); use another output directory") from None
    diff = old.first_difference(spec)
    if diff:
        key, was, now = diff
        raise ScenarioError(f"{out} holds a different sweep: sweep.{key} = {_show(was)} there, {_show(now)} now; "
                            "use another output directory (or the same spec to resume)")


def _append_log(out: Path, entry: dict) -> None:
    with (out / "sweep.log").open("a", encoding="utf-8") as f:
        f.write(json.dumps(json_safe(entry)) + "\n")


def _sessions_elapsed(out: Path) -> float:
    p = out / "sweep.log"
    if not p.exists():
        return 0.0
    total = 0.0
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            total += float(json.loads(line).get("elapsed") or 0.0)
        except (json.JSONDecodeError, TypeError, ValueError, AttributeError):
            continue
    return total


@dataclass(frozen=True)
class SweepResult:
    """What :func:`sweep` did: every record (in task order), the report, and the files written."""

    out: Path
    records: tuple[dict, ...]
    report: SweepReport
    ran: int
    skipped: int
    files: dict[str, Path] = field(default_factory=dict)


def _bar(total: int, done: int, spec: SweepSpec, progress: bool):
    from tqdm.auto import tqdm

    return tqdm(total=total + done, initial=done, desc=f"sweep {spec.name}", unit="run", disable=not progress,
                dynamic_ncols=True)


def sweep(spec: SweepSpec, out: str | os.PathLike[str], *, workers: int | None = None, dask: Any = None,
          progress: bool = True, scenarios: Sequence | None = None, kill_margin: float = 60.0) -> SweepResult:
    """Run a sweep into the directory ``out`` (resumable) and write its report.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output directory: ``spec.json``, ``records.jsonl`` (one JSON line per finished run),
        ``sweep.log`` (one line per session), the report files and ``failures/<key>.toml``.
        A re-run with the same spec skips the keys already recorded.
    workers : int, optional
        Local pool size (default ``os.cpu_count()``).
    dask : distributed.Client or str, optional
        Run on this Dask cluster (a client or a scheduler address) instead of the local pool.
    progress : bool, default True
        A tqdm bar on stderr (runs, collisions and failed runs in its postfix).
    scenarios : sequence of Scenario, optional
        For a suite spec: these scenarios instead of the named suite's.
    kill_margin : float, default 60.0  [s]
        Local pool: a worker still busy ``spec.run_timeout + kill_margin`` after it got its task
        is killed, the task recorded ``"timeout"`` and a new worker started.

    Raises
    ------
    ScenarioError
        ``out`` holds a sweep with a different spec (the first differing field is named), or
        the suite cannot be built.
    """
    if not isinstance(spec, SweepSpec):
        raise ScenarioError(f"spec must be a SweepSpec, got {type(spec).__name__}")
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    if not _is_int(n_workers) or n_workers < 1:
        raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
    margin = _check_real(kill_margin, "kill_margin", "s")
    tasks = make_tasks(spec, scenarios)
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    _check_spec_file(outdir, spec)
    store = outdir / "records.jsonl"
    done = {r.get("key"): r for r in _read_records(store)}
    todo = [t for t in tasks if t.key not in done]
    executor = f"dask {dask!r}" if dask is not None and isinstance(dask, str) else (
        "dask" if dask is not None else f"local pool of {min(n_workers, max(1, len(todo)))}")
    skipped = sum(t.key in done for t in tasks)
    log.info("sweep %s in %s: %d tasks, %d already done, %d to run on the %s", spec.name, outdir, len(tasks),
             skipped, len(todo), executor)
    t0 = time.perf_counter()
    _run_todo(spec, todo, done, store, n_workers, dask, progress, margin, skipped)
    elapsed = time.perf_counter() - t0
    _append_log(outdir, {"started": time.strftime("%Y-%m-%dT%H:%M:%S"), "tasks": len(tasks), "skipped": skipped,
                         "ran": len(todo), "executor": executor, "elapsed": elapsed})
    records = tuple(done[t.key] for t in tasks if t.key in done)
    rep = report(records, name=spec.name, out=outdir, elapsed=_sessions_elapsed(outdir))
    files = write_report(rep, records, outdir)
    files.update(_dump_failures(outdir, tasks, records))
    return SweepResult(outdir, records, rep, len(todo), skipped, files)


def _run_todo(spec, todo, done, store, workers, dask, progress, margin, skipped) -> None:
    counts = Counter()
    for r in done.values():
        counts["collisions"] += bool(r.get("collisions"))
        counts["failed"] += bool(r.get("failed"))
    bar = _bar(len(todo), skipped, spec, progress)

    def on_record(rec: dict) -> None:
        with store.open("a", encoding="utf-8") as f:
            f.write(json.dumps(rec) + "\n")
        done[rec["key"]] = rec
        counts["collisions"] += bool(rec.get("collisions"))
        counts["failed"] += bool(rec.get("failed"))
        bar.set_postfix(collisions=counts["collisions"], failed=counts["failed"], refresh=False)
        bar.update(1)

    try:
        if not todo:
            return
        if dask is not None:
            _run_dask(todo, on_record, dask)
        else:
            _run_local(todo, on_record, workers, spec.run_timeout + margin)
    finally:
        bar.close()


def _dump_failures(out: Path, tasks: Sequence[SweepTask], records: Sequence[dict]) -> dict[str, Path]:
    """Write ``failures/<key>.toml`` (a scenario that replays the run) for every failing record."""
    from cse1.systems.scenarios import dump

    by_key = {t.key: t for t in tasks}
    files = {}
    for rec in records:
        task = by_key.get(rec["key"])
        if not rec.get("failed") or task is None:
            continue
        try:
            sc, _ = task_scenario(task)
        except Cse1Error:
            continue  # the scenario itself could not be built: the record says why
        (out / "failures").mkdir(exist_ok=True)
        note = f"\nReplay: {_replay_command(out / 'failures' / f'{task.key}.toml', rec['vessel'])}"
        files[f"failure:{task.key}"] = dump(sc.replace(description=sc.description + note),
                                            out / "failures" / f"{task.key}.toml")
    return files


def _replay_command(path: Path | str, vessel: str) -> str:
    if vessel == "gnc":
        return f"cse1 run {path} --loop gnc --generator pragmatic"
    return f"cse1 run {path} --vessel {vessel}"


# ------------------------------------------------------------------------------------------------
# the report
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Proportion:
    """k of n, the rate k / n (nan for n = 0) and its 95 % Wilson interval."""

    k: int
    n: int
    rate: float
    lo: float
    hi: float

    @classmethod
    def of(cls, k: int, n: int) -> Proportion:
        lo, hi = wilson_interval(int(k), int(n))
        return cls(int(k), int(n), k / n if n else math.nan, lo, hi)

    def text(self, pct: bool = True) -> str:
        if not self.n:
            return f"{self.k}/{self.n}"
        f = (lambda x: f"{100 * x:.1f} %") if pct else (lambda x: f"{x:.3f}")
        return f"{self.k}/{self.n} = {f(self.rate)} [{f(self.lo)}, {f(self.hi)}]"


@dataclass(frozen=True)
class SweepReport:
    """The sums of a sweep's records (:func:`report`); ``markdown()``, ``summary()``, ``as_dict()``.

    Attributes
    ----------
    name : str
    vessel : str
    runs : int
    status : dict            status -> count ("ok", "error", "timeout", "crash")
    outcomes : dict          "collisions", "traps", "not_reached", "failed_runs" -> Proportion (of ok runs)
    rules : dict             rule -> Proportion of passes among the ok runs it applied to
    type_rule : dict         judged encounter type -> rule -> Proportion (per encounter)
    intended : dict          intended type -> judged type of its first encounter ("none") -> count
    cpa : dict               the draws' no-avoidance CPA: n, below_safe (Proportion), min, median, max [m]
    min_distance : dict      per TS of the ok runs: n, min, p5, median [m], below_safe (Proportion)
    wall : dict              run_time (sum) [s], elapsed [s], runs_per_minute, encounters_per_minute
    failing : list of dict   key, scenario, status, reasons, file, replay
    """

    name: str
    vessel: str
    runs: int
    status: dict
    outcomes: dict
    rules: dict
    type_rule: dict
    intended: dict
    cpa: dict
    min_distance: dict
    wall: dict
    failing: list

    def as_dict(self) -> dict:
        def plain(v):
            if isinstance(v, Proportion):
                return dataclasses.asdict(v)
            if isinstance(v, dict):
                return {k: plain(x) for k, x in v.items()}
            if isinstance(v, list):
                return [plain(x) for x in v]
            return v

        return json_safe({f.name: plain(getattr(self, f.name)) for f in dataclasses.fields(self)})

    def summary(self) -> str:
        """The short table the CLI prints."""
        lines = [f"sweep {self.name} ({self.vessel}): {self.runs} runs, {_status_text(self.status)}"]
        for key, label in _OUTCOME_LABELS:
            lines.append(f"  {label.split(' (')[0]:<18s} {self.outcomes[key].text()}")
        lines.append("  compliance per rule (passed/applicable, 95 % Wilson interval):")
        lines += [f"    {_rule_name(r):<8s} {p.text()}" for r, p in self.rules.items()]
        w = self.wall
        lines.append(f"  wall time {w['elapsed']:.1f} s ({w['run_time']:.1f} s of runs); "
                     f"{w['runs_per_minute']:.2f} encounters per minute")
        return "\n".join(lines)

    def markdown(self) -> str:
        """The report as Markdown (OUT/report.md)."""
        parts = (_md_head, _md_rules, _md_types, _md_draws, _md_failing)
        return "\n".join(line for part in parts for line in part(self)) + "\n"


_OUTCOME_LABELS = (("collisions", "collisions"), ("traps", "traps (held position with no way out)"),
                   ("not_reached", "target not reached"),
                   ("failed_runs", "failing runs (any of these, or a failed rule)"))


def _status_text(status: dict) -> str:
    return ", ".join(f"{status.get(k, 0)} {k}" for k in ("ok", "error", "timeout", "crash"))


def _rule_name(r: str) -> str:
    return "safety" if r == "safety" else f"Rule {r}"


def _pct(x: float) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


def _ci(p: Proportion) -> str:
    return f"[{_pct(p.lo)}, {_pct(p.hi)}]"


def _table(head: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return out + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]


def _md_head(r: SweepReport) -> list[str]:
    w = r.wall
    ps = [(label, r.outcomes[key]) for key, label in _OUTCOME_LABELS]
    rows = [(label, p.k, p.n, _pct(p.rate), _ci(p)) for label, p in ps]
    return [
        f"# Sweep `{r.name}`", "", f"Vessel **{r.vessel}**; {r.runs} runs: {_status_text(r.status)}.", "",
        "## Outcomes (of the ok runs)", "",
        *_table(("outcome", "count", "runs", "rate", "95 % Wilson"), rows), "",
        (f"Wall time: {w['elapsed']:.1f} s elapsed, {w['run_time']:.1f} s in runs; "
         f"{w['runs_per_minute']:.2f} encounters (runs) per minute, "
         f"{w['encounters_per_minute']:.2f} judged TS encounters per minute."), "",
    ]  # fmt: skip


def _md_rules(r: SweepReport) -> list[str]:
    rows = [(_rule_name(rule), p.n, p.k, _pct(p.rate), _ci(p)) for rule, p in r.rules.items()]
    return [
        "## Compliance per rule", "",
        ("A run passes a rule when every encounter it applied to passed (safety: every TS stayed "
         "beyond the safe distance)."), "",
        *_table(("rule", "applicable", "passed", "compliance", "95 % Wilson"), rows), "",
    ]  # fmt: skip


def _md_types(r: SweepReport) -> list[str]:
    def cell(kind: str, rule: str) -> str:
        p = r.type_rule.get(kind, {}).get(rule)
        return f"{p.k}/{p.n}" if p and p.n else "-"

    out = ["## Encounter type x rule", "",
           ("Passed / judged encounters of each type (the type the evaluator judged; safety: the "
            "encounter's CPA beyond the safe distance)."), "",
           *_table(("type", *map(_rule_name, RULES)), [(k, *(cell(k, x) for x in RULES)) for k in TYPES]), ""]
    if r.intended:
        judged = (*TYPES, "none")
        rows = [(kind, *(row.get(j, 0) for j in judged)) for kind, row in r.intended.items()]
        out += [("Intended type of each drawn TS (rows) against the type judged at its first encounter "
                 "(none: no risk of collision was seen):"), "", *_table(("intended", *judged), rows), ""]
    return out


def _md_draws(r: SweepReport) -> list[str]:
    out = ["## Distances", ""]
    c, m = r.cpa, r.min_distance
    if c.get("n"):
        out.append(f"No-avoidance CPA of the {c['n']} drawn TS (both on course): min {c['min']:.2f} m, "
                   f"median {c['median']:.2f} m, max {c['max']:.2f} m; below the safe distance: "
                   f"{c['below_safe'].text()}.")
    if m.get("n"):
        out.append(f"Realised minimum distance per TS ({m['n']} TS): min {m['min']:.2f} m, 5th percentile "
                   f"{m['p5']:.2f} m, median {m['median']:.2f} m; below the safe distance: "
                   f"{m['below_safe'].text()}.")
    return out + [""]


def _md_failing(r: SweepReport) -> list[str]:
    out = [f"## Failing runs ({len(r.failing)})", ""]
    if not r.failing:
        return out + ["None.", ""]
    rows = [(f["key"], f["status"], "; ".join(f["reasons"]).replace("|", "/"), f"`{f['replay']}`")
            for f in r.failing]
    return out + _table(("key", "status", "why", "replay"), rows) + [""]


def _ok(records: Sequence[dict]) -> list[dict]:
    return [r for r in records if r.get("status") == "ok"]


def _outcomes(ok: list[dict]) -> dict[str, Proportion]:
    n = len(ok)
    return {
        "collisions": Proportion.of(sum(bool(r["collisions"]) for r in ok), n),
        "traps": Proportion.of(sum(bool(r["trapped"]) for r in ok), n),
        "not_reached": Proportion.of(sum(not r["reached"] for r in ok), n),
        "failed_runs": Proportion.of(sum(bool(r["failed"]) for r in ok), n),
    }


def _rules(ok: list[dict]) -> dict[str, Proportion]:
    out = {}
    for rule in RULES:
        vs = [r["rules"][rule] for r in ok if r["rules"].get(rule, {}).get("applies")]
        out[rule] = Proportion.of(sum(bool(v["passed"]) for v in vs), len(vs))
    return out


def _type_rule(ok: list[dict]) -> dict[str, dict[str, Proportion]]:
    tally: dict[str, dict[str, list[int]]] = {}
    for r in ok:
        for e in r["encounters"]:
            row = tally.setdefault(e["type"], {})
            safe = e["min_distance"] >= r["safe_distance"]
            for rule, passed in [("safety", safe), *e["verdicts"].items()]:
                kp = row.setdefault(rule, [0, 0])
                kp[0] += bool(passed)
                kp[1] += 1
    return {t: {rule: Proportion.of(*kp) for rule, kp in row.items()} for t, row in tally.items()}


def _intended(ok: list[dict]) -> dict[str, dict[str, int]]:
    out: dict[str, Counter] = {}
    for r in ok:
        for m, d in enumerate(r.get("draws") or []):
            first = next((e["type"] for e in r["encounters"] if e["ship"] == m), "none")
            out.setdefault(d["type"], Counter())[first] += 1
    return {k: dict(out[k]) for k in TYPES if k in out}


def _distance_stats(values: list[float], safe: list[float], extra: bool) -> dict:
    if not values:
        return {"n": 0}
    a = np.asarray(values, float)
    d = {"n": len(a), "min": float(a.min()), "median": float(np.median(a)),
         "below_safe": Proportion.of(int(np.sum(a < np.asarray(safe))), len(a))}
    d.update({"p5": float(np.percentile(a, 5))} if extra else {"max": float(a.max())})
    return d


def _failing(records: Sequence[dict], out: Path | None) -> list[dict]:
    rows = []
    for r in records:
        if not r.get("failed"):
            continue
        path = (out / "failures" if out is not None else Path("failures")) / f"{r['key']}.toml"
        rows.append({"key": r["key"], "scenario": r.get("scenario"), "status": r["status"], "reasons": _reasons(r),
                     "file": str(path), "replay": _replay_command(path, r["vessel"])})
    return rows


def _reasons(r: dict) -> list[str]:
    if r["status"] != "ok":
        e = r.get("error") or {}
        return [f"{r['status']}: {e.get('type', '')}: {e.get('message', '')}"]
    out = [f"collision with TS {m}" for m in r["collisions"]]
    if r["trapped"]:
        out.append("trapped (held position with no way out)")
    if not r["reached"]:
        out.append(f"target not reached by t = {r['time']:.0f} s")
    for f in r["failures"]:
        at = "" if f["time"] is None else f" at t = {f['time']:.1f} s"
        out.append(f"TS {f['ship']} {_rule_name(f['rule'])}{at}: {f['reason']}")
    return out


def report(records: Sequence[dict], *, name: str = "sweep", out: str | os.PathLike[str] | None = None,
           elapsed: float | None = None) -> SweepReport:
    """Sum up a sweep's records (the dicts of :func:`run_task`).

    Parameters
    ----------
    records : sequence of dict
    name : str
        The report's title.
    out : path, optional
        The sweep directory (for the paths of the failure files in the replay commands).
    elapsed : float, optional  [s]
        Wall-clock time of the sweep (default: the sum of the runs' wall times).

    Returns
    -------
    SweepReport
        Rates are of the ok runs (status "ok"), each with its 95 % Wilson interval.
    """
    records = list(records)
    ok = _ok(records)
    run_time = float(sum(r.get("wall_time") or 0.0 for r in records))
    wall = elapsed if elapsed else run_time
    n_enc = sum(len(r["encounters"]) for r in ok)
    draws = [(d["cpa"], r["safe_distance"]) for r in records for d in (r.get("draws") or [])]
    dists = [(d, r["safe_distance"]) for r in ok for d in r["min_distance"]]
    vessels = sorted({r.get("vessel", "?") for r in records})
    return SweepReport(
        name=name, vessel=", ".join(vessels) or "-", runs=len(records),
        status=dict(Counter(r["status"] for r in records)),
        outcomes=_outcomes(ok), rules=_rules(ok), type_rule=_type_rule(ok), intended=_intended(ok),
        cpa=_distance_stats([c for c, _ in draws], [s for _, s in draws], extra=False),
        min_distance=_distance_stats([d for d, _ in dists], [s for _, s in dists], extra=True),
        wall={"run_time": run_time, "elapsed": wall, "runs_per_minute": 60 * len(records) / wall if wall else 0.0,
              "encounters_per_minute": 60 * n_enc / wall if wall else 0.0},
        failing=_failing(records, None if out is None else Path(out)),
    )  # fmt: skip


# -- files ------------------------------------------------------------------------------------------

def _joined(values: Iterable, fmt: str = "{}") -> str:
    return ";".join(fmt.format(v) for v in values)


def _csv_row(r: dict) -> dict[str, Any]:
    """One run as a flat row (lists joined with ";", one column per rule and field)."""
    ok, draws, e = r["status"] == "ok", r.get("draws") or [], r.get("error") or {}
    encounters, dists = r.get("encounters", []), r.get("min_distance", [])
    row = {k: r.get(k, "") for k in ("key", "index", "scenario", "seed", "vessel", "status")}
    row["error"] = f"{e.get('type')}: {e.get('message')}" if e else ""
    row.update({k: r.get(k, "") for k in ("reached", "time", "path_length")})
    row.update(n_ships=len(dists) if ok else len(draws), collisions=_joined(r.get("collisions", [])),
               trapped=r.get("trapped", ""), no_way_out=r.get("no_way_out", ""),
               min_distance=min(dists, default=""), min_distances=_joined(dists, "{:.4f}"),
               planner_rules=_joined(r.get("planner_rule", [])), intended_types=_joined(d["type"] for d in draws),
               no_avoidance_cpa=_joined((d["cpa"] for d in draws), "{:.4f}"), n_encounters=len(encounters),
               encounter_types=_joined(x["type"] for x in encounters), failed=r.get("failed", ""),
               failed_rules=_joined(sorted({f["rule"] for f in r.get("failures", [])})))
    for rule in RULES:
        v = (r.get("rules") or {}).get(rule) or {}
        row.update({f"rule_{rule}_{c}": v.get(c, "") for c in ("applies", "passed", "score")})
    row["wall_time"] = r.get("wall_time", "")
    return row


def _write_csv(path: Path, records: Sequence[dict]) -> None:
    rows = [_csv_row(r) for r in records]
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["key"])
        w.writeheader()
        w.writerows(rows)


def write_report(rep: SweepReport, records: Sequence[dict], out: str | os.PathLike[str]) -> dict[str, Path]:
    """Write report.md, report.json, records.csv and the PNG plots into ``out``; returns {what: path}."""
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    files = {"report_md": outdir / "report.md", "report_json": outdir / "report.json",
             "csv": outdir / "records.csv"}
    files["report_md"].write_text(rep.markdown(), encoding="utf-8")
    files["report_json"].write_text(json.dumps(rep.as_dict(), indent=2) + "\n", encoding="utf-8")
    _write_csv(files["csv"], records)
    files.update(_plots(rep, records, outdir))
    return files


def _plots(rep: SweepReport, records: Sequence[dict], out: Path) -> dict[str, Path]:
    from matplotlib.figure import Figure

    files = {}
    ok = _ok(records)
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    _plot_min_distance(fig.add_subplot(), ok)
    files["min_distance_png"] = out / "min_distance.png"
    fig.savefig(files["min_distance_png"], dpi=110)
    fig = Figure(figsize=(10.0, 4.0), layout="constrained")
    a, b = fig.subplots(1, 2)
    _plot_rules(a, rep)
    _plot_types(b, rep)
    files["verdicts_png"] = out / "verdicts.png"
    fig.savefig(files["verdicts_png"], dpi=110)
    tracked = [r for r in records if r.get("track")]
    if tracked:
        files["failures_png"] = out / "failures.png"
        _plot_failures(tracked, files["failures_png"])
    return files


def _plot_min_distance(ax, ok: list[dict]) -> None:
    d = [x for r in ok for x in r["min_distance"]]
    safe = ok[0]["safe_distance"] if ok else 2 * LENGTH
    if d:
        ax.hist(d, bins=max(5, min(40, len(d) // 3 or 5)), color="C0", alpha=0.8)
    ax.axvline(safe, color="C3", linestyle="--", label=f"safe distance {safe:.2f} m")
    ax.axvline(LENGTH, color="k", linestyle=":", label=f"collision (disks touch) {LENGTH:.2f} m")
    ax.set_xlabel("minimum distance OS-TS [m]")
    ax.set_ylabel("TS")
    ax.set_title(f"minimum distance per TS ({len(d)} TS)")
    ax.legend()


def _stacked(ax, labels: list[str], passed: list[int], failed: list[int], title: str) -> None:
    x = np.arange(len(labels))
    ax.bar(x, passed, color="C2", label="passed")
    ax.bar(x, failed, bottom=passed, color="C3", label="failed")
    ax.set_xticks(x, labels, rotation=30, ha="right")
    ax.set_title(title)
    ax.legend()


def _plot_rules(ax, rep: SweepReport) -> None:
    rules = list(rep.rules)
    _stacked(ax, [_rule_name(r) for r in rules], [rep.rules[r].k for r in rules],
             [rep.rules[r].n - rep.rules[r].k for r in rules], "run verdicts per rule")
    ax.set_ylabel("runs")


def _plot_types(ax, rep: SweepReport) -> None:
    kinds = [t for t in TYPES if t in rep.type_rule]
    passed = [sum(p.k for p in rep.type_rule[t].values()) for t in kinds]
    total = [sum(p.n for p in rep.type_rule[t].values()) for t in kinds]
    _stacked(ax, kinds, passed, [n - k for n, k in zip(total, passed)], "rule verdicts per encounter type")
    ax.set_ylabel("verdicts")


def _plot_failures(records: list[dict], path: Path, most: int = 12) -> None:
    """The failing runs' tracks on North-up, East-right charts (up to ``most``)."""
    from matplotlib.figure import Figure

    from cse1.viz.style import LEGEND

    shown = records[:most]
    cols = min(4, len(shown))
    rows = math.ceil(len(shown) / cols)
    fig = Figure(figsize=(3.2 * cols, 3.2 * rows + 0.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, r in zip(axes, shown):
        tr = r["track"]
        os_ = np.asarray(tr["os"], float).reshape(-1, 2)
        ax.plot(os_[:, 1], os_[:, 0], color=LEGEND["track"].rgba, lw=1.5)
        ax.plot(os_[-1, 1], os_[-1, 0], "o", color=LEGEND["own_ship"].rgba, ms=4)
        for ts in tr["ts"]:
            p = np.asarray(ts, float).reshape(-1, 2)
            ax.plot(p[:, 1], p[:, 0], "--", color=LEGEND["target_ship_track"].rgba, lw=1.0)
            ax.plot(p[-1, 1], p[-1, 0], "o", color=LEGEND["target_ship"].rgba, ms=4)
        lx, ly = tr.get("extent") or (42.0, 42.0)
        ax.plot([0, ly, ly, 0, 0], [0, 0, lx, lx, 0], color="0.6", lw=0.8)  # the workspace's edge
        ax.set_title(f"{r['key']}\n{_short_reason(r)}", fontsize=7)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("East y [m]", fontsize=8)
        ax.set_ylabel("North x [m]", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes[len(shown):]:
        ax.set_visible(False)
    fig.suptitle(f"failing runs ({len(shown)} of {len(records)} shown): OS solid, TS dashed, dots at the end")
    fig.savefig(path, dpi=100)


def _short_reason(r: dict) -> str:
    first = _reasons(r)[0].split(":")[0]
    return first[:40] + (f" (+{len(_reasons(r)) - 1} more)" if len(_reasons(r)) > 1 else "")
