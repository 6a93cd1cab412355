"""Standard encounter suites: Imazu's 22 cases and congested multi-ship cases, as scenarios.

Public names: :data:`IMAZU_TABLE` (the geometry, :class:`ImazuShip` rows), :func:`imazu`,
:data:`CONGESTED` (:class:`CongestedCase` of :class:`CongestedShip`), :func:`congested`,
:data:`SUITES`, :func:`suite` and :func:`write_suite_files` (the built-in files
``cse1/systems/scenario_files/imazu_NN.toml``, ``congested_*.toml``). Reference: ``docs/suites.md``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from cse1 import checks
from cse1.errors import ParameterError, ScenarioError
from cse1.guidance.world import DETECTION_RADIUS, U_THESIS, TargetShipSpec
from cse1.physics.frames import wrap_angle
from cse1.systems.scenarios import SAFE_DISTANCE, Scenario, dumps, load

__all__ = [
    "CONGESTED",
    "CONGESTED_MEETING",
    "IMAZU_R",
    "IMAZU_TABLE",
    "IMAZU_U",
    "SUITES",
    "CongestedCase",
    "CongestedShip",
    "ImazuShip",
    "congested",
    "imazu",
    "suite",
    "write_suite_files",
]

# ------------------------------------------------------------------------------------------------
# Imazu (1987), as tabulated by Sawada, Sato & Majima (2021), Appendix 1, Table 4
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ImazuShip:
    """One target ship of an Imazu case, relative to the own ship (OS) and the collision point C.

    Parameters
    ----------
    course : float  [deg]
        TS course relative to the OS course, + clockwise (-90: heading across from starboard).
    speed : float  [-]
        Speed ratio k = U_TS / U.
    distance : float  [-]
        Start distance from C as a multiple of R (1, except the overtaken TS and case 16 TS1).
    """

    course: float
    speed: float = 1.0
    distance: float = 1.0


_S = ImazuShip
_HO = _S(180.0)  # head-on, from 2R dead ahead
_OT = _S(0.0, 0.7, 0.7)  # the slower ship 0.3 R dead ahead, which the OS overtakes

#: Sawada et al. (2021) Table 4, cases 1-22 (index 0 is case 1); TS in the published order.
#: Cases 8 = 5 and 22 = 15 are duplicates in the table and are kept as published.
IMAZU_TABLE: tuple[tuple[ImazuShip, ...], ...] = (
    (_HO,),  # 1
    (_S(-90.0),),  # 2
    (_OT,),  # 3
    (_S(45.0),),  # 4
    (_HO, _S(-90.0)),  # 5
    (_S(-10.0), _S(-45.0)),  # 6
    (_OT, _S(-45.0)),  # 7
    (_HO, _S(-90.0)),  # 8 (= 5)
    (_S(-30.0), _S(-90.0)),  # 9
    (_S(-90.0), _S(15.0)),  # 10
    (_S(90.0), _S(-30.0)),  # 11
    (_S(-45.0), _S(-10.0)),  # 12
    (_HO, _S(10.0), _S(45.0)),  # 13
    (_S(-10.0), _S(-45.0), _S(-90.0)),  # 14
    (_OT, _S(-45.0), _S(-90.0)),  # 15
    (_S(45.0, 0.7, 0.7), _S(90.0), _S(-90.0)),  # 16 (TS1: 0.7 R from C; speed 0.7 inferred)
    (_OT, _S(10.0), _S(-45.0)),  # 17
    (_S(-135.0), _S(-15.0), _S(-30.0)),  # 18
    (_S(15.0), _S(-15.0), _S(-135.0)),  # 19
    (_OT, _S(-15.0), _S(-90.0)),  # 20
    (_S(-15.0), _S(15.0), _S(-90.0)),  # 21
    (_OT, _S(-45.0), _S(-90.0)),  # 22 (= 15)
)

#: Distance from the OS start to C [m] (Imazu: 6 NM).
IMAZU_R = 45.0
#: OS speed U [m/s] (thesis Table 6.4.1; Imazu: 12 kn).
IMAZU_U = U_THESIS
_CELL = 3.0  # m
_MARGIN = 4.5  # m between the OS start / goal and the map edge
_T_MAX_FACTOR = 4.0  # T_max = 4 R / U: twice the time of the undisturbed route

_DUPLICATES = {8: 5, 22: 15}


def _unit(deg: float) -> tuple[float, float]:
    """(cos, sin) of an angle in degrees, exact for multiples of 90 deg."""
    quarter, rest = divmod(deg, 90.0)
    if rest == 0.0:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[int(quarter) % 4]
    a = math.radians(deg)
    return math.cos(a), math.sin(a)


def _towards(
    point: tuple[float, float], course: float, speed: float, distance: float, name: str
) -> TargetShipSpec:
    """A straight-running TS on ``course`` [deg] that is ``distance`` [m] short of ``point``."""
    c, s = _unit(course)
    psi = float(wrap_angle(math.radians(course)))
    return TargetShipSpec(point[0] - distance * c, point[1] - distance * s, psi, speed, name=name)


def _imazu_rule(ship: ImazuShip) -> str:
    """The OS's rule: HO reciprocal, GW from starboard, SO from port, "" when it overtakes."""
    if abs(ship.course) == 180.0:
        return "HO"
    if ship.course == 0.0:
        return ""
    return "GW" if ship.course < 0.0 else "SO"


def _imazu_phrase(ship: ImazuShip) -> str:
    if abs(ship.course) == 180.0:
        return "head-on"
    if ship.course == 0.0:
        return f"a slower ship ({ship.speed:g} U) {1 - ship.distance:g} R dead ahead, overtaken by the OS"
    side = "starboard" if ship.course < 0.0 else "port"
    extra = f" at {ship.speed:g} U from {ship.distance:g} R" if ship.distance != 1.0 else ""
    return f"crossing from {side} at {abs(ship.course):g} deg{extra}"


def _case_number(case: object) -> int:
    if isinstance(case, bool) or not isinstance(case, int) or not 1 <= case <= len(IMAZU_TABLE):
        raise ParameterError(f"Imazu case must be an integer 1..{len(IMAZU_TABLE)}, got {case!r}")
    return case


def _imazu_description(case: int, R: float, U: float, centre: tuple[float, float]) -> str:
    ships = "; ".join(f"TS{k} {_imazu_phrase(s)}" for k, s in enumerate(IMAZU_TABLE[case - 1], 1))
    dup = f" As published, a duplicate of case {_DUPLICATES[case]}." if case in _DUPLICATES else ""
    return (
        f"Imazu case {case} (Imazu 1987; geometry of Sawada et al. 2021, Table 4), scaled to CSEI "
        f"(R = {R:g} m, U = {U:g} m/s): {ships}. Every TS is on an exact collision course: with no "
        f"avoidance all ships reach C = ({centre[0]:g}, {centre[1]:g}) m at t = R/U = {R / U:g} s."
        f"{dup}"
    )


def imazu(case: int, *, R: float = IMAZU_R, U: float = IMAZU_U) -> Scenario:
    """Imazu's encounter ``case`` (1-22), scaled so that C lies R ahead of the OS at speed U.

    The OS starts heading North, R [m] short of the collision point C in the middle of an
    empty square map (3 m cells, at least 4.5 m of margin) and has its goal R past C. Each TS of
    :data:`IMAZU_TABLE` starts at C - distance R (cos chi, sin chi) on course chi = psi_OS +
    course at speed k U, so with no avoidance every ship reaches C at T = R / U. The OS starts
    under way (``start_speed`` = U), as the construction presumes. T_max = 4 T;
    r_d = 20 m, the safe distance 2 L and h = 0.01 s do not scale. The defaults give the
    built-in files ``imazu_NN`` (99 x 99 m, C = (49.5, 49.5) m, T = 225 s).

    Parameters
    ----------
    case : int
        1 to 22 (Sawada et al. 2021 numbering).
    R : float, default 45.0  [m]
        Distance from the OS start to C (> 0).
    U : float, default 0.2  [m/s]
        OS speed (> 0).

    Raises
    ------
    ParameterError
        ``case`` not an integer in 1..22, or R, U not finite and positive.
    """
    case = _case_number(case)
    R, U = checks.positive(R, "R", "m"), checks.positive(U, "U", "m/s")
    cells = math.ceil((2.0 * (R + _MARGIN)) / _CELL - 1e-9)
    centre = (cells * _CELL / 2.0, cells * _CELL / 2.0)
    table = IMAZU_TABLE[case - 1]
    ships = tuple(
        _towards(centre, s.course, s.speed * U, s.distance * R, f"TS{k}") for k, s in enumerate(table, 1)
    )
    return Scenario(
        name=f"imazu_{case:02d}",
        description=_imazu_description(case, R, U, centre),
        obstacles=np.zeros((cells, cells), dtype=bool),
        cell=(_CELL, _CELL),
        start=(centre[0] - R, centre[1], 0.0),
        goal=(centre[0] + R, centre[1]),
        speed=U,
        start_speed=U,
        acceptance=0.5,
        detection_radius=DETECTION_RADIUS,
        ships=ships,
        safe_distance=SAFE_DISTANCE,
        expected=tuple(_imazu_rule(s) for s in table),
        T_max=_T_MAX_FACTOR * R / U,
    )


# ------------------------------------------------------------------------------------------------
# congested multi-ship cases (thesis ch. 7, further work)
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CongestedShip:
    """One TS of a congested case: a collision course onto C, arrival staggered by ``delay``.

    Parameters
    ----------
    name : str
        Label ("HO", "GW", ...).
    course : float  [deg]
        TS course relative to the OS course, + clockwise.
    speed : float  [-]
        Speed ratio k = U_TS / U.
    delay : float, default 0.0  [s]
        The TS reaches C this long after the OS does (< 0: before it).
    expected : str
        The OS's rule for this TS ("HO", "GW", "SO", or "" when the OS overtakes).
    """

    name: str
    course: float
    speed: float
    delay: float = 0.0
    expected: str = ""


@dataclass(frozen=True)
class CongestedCase:
    """A designed multi-ship case: what it tests, and its target ships."""

    description: str
    ships: tuple[CongestedShip, ...]


#: The OS reaches C at this time [s]: 28 m along the 55.2 m diagonal (51 %).
CONGESTED_MEETING = 140.0
_C_START = (1.5, 40.5, -math.pi / 4)  # Table 6.4.1 position, heading straight at the goal
_C_GOAL = (40.5, 1.5)
_C_COURSE = -45.0  # deg, the OS course

_HO_C = CongestedShip("HO", 180.0, 0.9, 0.0, "HO")

#: The congested cases, by scenario name.
CONGESTED: dict[str, CongestedCase] = {
    "congested_head_on_give_way": CongestedCase(
        "A head-on ship and a ship crossing from starboard at once: both rules (14 and 15) call for "
        "a starboard alteration, and one manoeuvre must clear both ships.",
        (_HO_C, CongestedShip("GW", -70.0, 0.9, 5.0, "GW")),
    ),
    "congested_head_on_stand_on": CongestedCase(
        "A head-on ship and a ship crossing from port at once: the OS gives way to the head-on "
        "ship while it is the stand-on vessel for the crossing one, so its starboard alteration "
        "must not run into the crosser's path.",
        (_HO_C, CongestedShip("SO", 60.0, 0.9, -5.0, "SO")),
    ),
    "congested_both_sides": CongestedCase(
        "Ships crossing from both sides at once: the OS gives way to the one on its starboard "
        "side and stands on for the one on its port side, which arrives a few seconds later.",
        (CongestedShip("GW", -90.0, 0.9, 0.0, "GW"), CongestedShip("SO", 90.0, 0.9, 6.0, "SO")),
    ),
    "congested_overtaken_head_on": CongestedCase(
        "A fast ship (1.5 U) overtaking the OS from its starboard quarter while a head-on ship "
        "comes: the OS is the stand-on vessel for the overtaker but must alter to starboard, "
        "towards it, for the head-on ship.",
        (CongestedShip("OT", -10.0, 1.5, 0.0, "SO"), CongestedShip("HO", 180.0, 0.9, 4.0, "HO")),
    ),
    "congested_four_ships": CongestedCase(
        "Four ships at once: a head-on ship, ships crossing from starboard and from port, and a "
        "slow ship ahead that the OS is overtaking, all converging on the same point within 6 s.",
        (
            _HO_C,
            CongestedShip("GW", -60.0, 0.9, 6.0, "GW"),
            CongestedShip("SO", 75.0, 0.9, -6.0, "SO"),
            CongestedShip("AH", 0.0, 0.4, -3.0, ""),
        ),
    ),
}


def _meeting_point() -> tuple[float, float]:
    c, s = _unit(_C_COURSE)
    d = U_THESIS * CONGESTED_MEETING
    return _C_START[0] + d * c, _C_START[1] + d * s


def congested(
    name: Literal["congested_head_on_give_way", "congested_head_on_stand_on", "congested_both_sides",
                  "congested_overtaken_head_on", "congested_four_ships"],
) -> Scenario:
    """The congested case ``name`` (a key of :data:`CONGESTED`).

    Thesis workspace (42 x 42 m, 3 m cells, empty); the OS starts at (1.5, 40.5) m heading -pi/4
    straight at the goal (40.5, 1.5) m, under way at U = 0.2 m/s from t = 0. C lies
    U * 140 s = 28 m along that route. Each TS runs straight at k U on course psi_OS + course
    and reaches C at 140 s + delay [s], so with no avoidance every TS passes within a metre of
    the OS. T_max = 600 s, safe distance 2 L.

    Raises
    ------
    ScenarioError
        Unknown name (the message lists the known ones).
    """
    if name not in CONGESTED:
        raise ScenarioError(f"unknown congested case {name!r}; known: {', '.join(CONGESTED)}")
    case, point = CONGESTED[name], _meeting_point()
    ships = tuple(
        _towards(point, _C_COURSE + s.course, s.speed * U_THESIS,
                 s.speed * U_THESIS * (CONGESTED_MEETING + s.delay), s.name)
        for s in case.ships
    )  # fmt: skip
    return Scenario(
        name=name,
        description=case.description,
        start=_C_START,
        goal=_C_GOAL,
        start_speed=U_THESIS,
        ships=ships,
        expected=tuple(s.expected for s in case.ships),
    )


# ------------------------------------------------------------------------------------------------
# suites and files
# ------------------------------------------------------------------------------------------------

#: Scenario names (built-ins of :func:`cse1.systems.scenarios.available`) per suite.
SUITES: dict[str, tuple[str, ...]] = {
    "thesis": (
        "head_on", "give_way", "overtaking_port", "overtaking_starboard", "stand_on",
        "random_head_on", "random_give_way", "crossing_and_head_on", "gnc_crossing",
    ),
    "imazu": tuple(f"imazu_{k:02d}" for k in range(1, len(IMAZU_TABLE) + 1)),
    "congested": tuple(CONGESTED),
}  # fmt: skip


def suite(name: Literal["thesis", "imazu", "congested"]) -> tuple[Scenario, ...]:
    """The scenarios of suite ``name`` ("thesis", "imazu" or "congested"), loaded from the files.

    Raises
    ------
    ScenarioError
        Unknown suite (the message lists the known ones).
    """
    if name not in SUITES:
        raise ScenarioError(f"unknown suite {name!r}; known suites: {', '.join(SUITES)}")
    return tuple(load(n) for n in SUITES[name])


def _generated() -> Iterable[tuple[Scenario, str]]:
    """Every generated scenario with the header comment of its file."""
    note = "# Generated by cse1.systems.suites.write_suite_files: edit cse1/systems/suites.py, not this file.\n"
    T = IMAZU_R / IMAZU_U
    for case in range(1, len(IMAZU_TABLE) + 1):
        yield imazu(case), (
            f"# Imazu case {case} of 22 (Imazu 1987), geometry of Sawada, Sato & Majima (2021),\n"
            "# J. Mar. Sci. Technol. 26:509-524, Appendix 1, Table 4: exact collision courses.\n"
            f"# Scaled to CSEI: C lies R = {IMAZU_R:g} m ahead, U = {IMAZU_U:g} m/s, T = R/U = {T:g} s "
            "(original: 6 NM, 12 kn, 30 min).\n" + note
        )
    for name in CONGESTED:
        yield congested(name), (
            "# Congested multi-ship case (cse1 design after the thesis' further work, ch. 7), built\n"
            "# like Imazu's cases (Sawada et al. 2021, Table 4): exact collision courses onto one point C,\n"
            f"# the OS there at t = {CONGESTED_MEETING:g} s, TS arrivals staggered by a few seconds.\n" + note
        )


def write_suite_files(directory: str | Path) -> tuple[Path, ...]:
    """(Re)write the files of the Imazu and congested suites into ``directory``; their paths.

    Each file is a header comment naming the source and the scaling, then
    :func:`cse1.systems.scenarios.dumps` of the scenario. The built-in files are
    ``write_suite_files("cse1/systems/scenario_files")``.

    Raises
    ------
    ScenarioError
        ``directory`` cannot be created or a file cannot be written.
    """
    folder = Path(directory)
    paths = []
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for scenario, header in _generated():
            path = folder / f"{scenario.name}.toml"
            path.write_text(header + dumps(scenario), encoding="utf-8")
            paths.append(path)
    except OSError as e:
        raise ScenarioError(f"{folder}: cannot write the suite files ({e.strerror or e})") from None
    return tuple(paths)
