"""COLREGs compliance from trajectories alone: encounters, Rules 8, 13-17 and safety.

:func:`evaluate` judges a run from the sampled tracks of the own ship (OS) and every target
ship (TS) — time, position, heading, velocity — and nothing of the planner that produced
them, so it judges any planner (a user's too). Per TS it finds each *encounter*: from the
first moment of risk (CPA closer than the risk distance within a TCPA horizon, inside the
detection range) to past and clear; classifies it at that moment; and gives a
:class:`Verdict` per applicable rule: a deterministic test with stated thresholds
(:class:`ComplianceParams`), a score in [0, 1], and when it fails, the time and the reason.
In the spirit of Woerner et al. (2019, "Quantifying protocol evaluation for autonomous
collision avoidance"); the tests, thresholds and their reasons are in ``docs/compliance.md``.
Public: :class:`Track`, :class:`ComplianceParams`, :class:`Verdict`, :class:`EncounterRecord`,
:class:`Evaluation`, :func:`evaluate`, :func:`evaluate_run`, :func:`cpa_tcpa`,
:func:`classify_encounter`, :data:`RULES`, :data:`TYPES`. Frames: {n} x North, y East [m],
heading from North towards East [rad]; SI units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import NonFiniteError, ParameterError, ShapeError
from cse1.physics.frames import wrap_angle
from cse1.physics.vessel import LENGTH

__all__ = [
    "RULES",
    "TYPES",
    "GIVE_WAY_TYPES",
    "STAND_ON_TYPES",
    "ComplianceParams",
    "Track",
    "Verdict",
    "EncounterRecord",
    "Evaluation",
    "cpa_tcpa",
    "classify_encounter",
    "evaluate",
    "evaluate_run",
]

#: The rules judged, in report order ("safety" is the minimum distance to every TS).
RULES = ("safety", "8", "13", "14", "15", "16", "17")
#: Encounter types, from the OS's point of view.
TYPES = ("head-on", "crossing-give-way", "crossing-stand-on", "overtaking", "overtaken")
#: Types in which the OS must keep out of the way (Rules 13-16) / stand on (Rule 17).
GIVE_WAY_TYPES = ("head-on", "crossing-give-way", "overtaking")
STAND_ON_TYPES = ("crossing-stand-on", "overtaken")
#: Which rules apply to each type (besides safety, which applies to every TS).
_APPLIES = {
    "head-on": ("8", "14", "16"),
    "crossing-give-way": ("8", "15", "16"),
    "overtaking": ("8", "13", "16"),
    "crossing-stand-on": ("17",),
    "overtaken": ("17",),
}


@dataclass(frozen=True)
class ComplianceParams(Params):
    """Thresholds of the compliance tests (reasons in ``docs/compliance.md``).

    Distances scale with the CSEI length L = 1.105 m; angles and fractions are scale-free
    (Woerner et al. 2019 use the same 30 deg / 50 % for "readily apparent").

    Parameters
    ----------
    detection_range : float, default 20.0  [m]
        Encounters begin only inside it (r_d of Table 6.4.1: the OS cannot act on a TS it
        has not seen).
    risk_distance : float, default 10 L = 11.05  [m]
        Risk of collision: predicted CPA closer than max(risk_distance, the TS's safe distance)
        (twice the thesis' give-way margin of 5 L, 6.4.2).
    clear_distance : float, default 4 L = 4.42  [m]
        Past and clear: one ship has crossed the other's beam, the range opens and is larger
        than max(clear_distance, safe distance) — or the range opens beyond the risk distance
        (not in an overtaking, which Rule 13(d) holds until past and clear).
        After that, a new encounter with the same TS needs a new risk closer than the safe
        distance (a ship the OS has met and passed does not start a new encounter each time
        their tracks converge again at a few lengths), until the TS has been beyond the
        detection range.
    tcpa_max : float, default 180.0  [s]
        ... within this time (0 < TCPA <= tcpa_max).
    head_on_sector : float, default pi/8 (22.5 deg)  [rad]
        Head-on: the TS within this of the OS's bow and the courses reciprocal within this.
    overtaking_sector : float, default 5 pi/8 (112.5 deg)  [rad]
        Overtaking: a ship more than this from the other's bow (22.5 deg abaft the beam).
    doubt_margin : float, default radians(5)  [rad]
        Within this of a sector border the type is in doubt and the behaviour of either
        neighbouring type is accepted (Rules 13(c), 14(c)).
    apparent_course, apparent_speed : float, default radians(30), 0.5
        Rule 8(b): an alteration of course of at least ``apparent_course`` or a speed
        reduction of at least this fraction is "readily apparent".
    starboard_turn : float, default radians(20)  [rad]
        Rule 14(a): the least alteration to starboard in a head-on encounter.
    course_tolerance : float, default radians(10)  [rad]
        Rules 14 and 17: a heading change below this is not an alteration (to port, or
        away from the stand-on course); heading noise and autopilot overshoot stay below it.
    speed_tolerance : float, default 0.25
        Rule 17(a)(i): speed kept within this fraction of the speed at the onset.
    early_fraction, reaction_time : float, default 0.5, 10.0 s
        Rule 16: the apparent action must be reached within this fraction of the time from
        the onset of risk to the closest approach, or within ``reaction_time`` of the onset if
        that is later (a vessel needs some seconds to see, decide and turn 30 deg). An
        encounter over within ``reaction_time`` at a safe distance asks for no action (Rules 8,
        16 and the starboard alteration of 14 are not judged).
    act_range, act_tcpa : float, default 10.0 m, 30.0 s
        Rule 17(a)(ii): the stand-on vessel may act once the range is below ``act_range``
        or the TCPA below ``act_tcpa`` with the risk still there.
    excuse_horizon, turn_rate : float, default 60.0 s, radians(4) [rad/s]
        Rule 2(b), a departure to avoid immediate danger: a failed directional test (a turn
        to port in a head-on encounter or for a vessel crossing from port, too small a
        starboard alteration, a course not kept, a crossing ahead) is excused when every
        action that would have honoured it — predicted from the OS's state ``reaction_time``
        before the failure, turning at ``turn_rate`` and then straight at the speed it makes
        good, every other TS straight — comes within the safe distance of another TS within
        ``excuse_horizon``.
    """

    detection_range: float = 20.0
    risk_distance: float = 10 * LENGTH
    clear_distance: float = 4 * LENGTH
    tcpa_max: float = 180.0
    head_on_sector: float = math.pi / 8
    overtaking_sector: float = 5 * math.pi / 8
    doubt_margin: float = math.radians(5.0)
    apparent_course: float = math.radians(30.0)
    apparent_speed: float = 0.5
    starboard_turn: float = math.radians(20.0)
    course_tolerance: float = math.radians(10.0)
    speed_tolerance: float = 0.25
    early_fraction: float = 0.5
    reaction_time: float = 10.0
    act_range: float = 10.0
    act_tcpa: float = 30.0
    excuse_horizon: float = 60.0
    turn_rate: float = math.radians(4.0)

    def __post_init__(self) -> None:
        for name in ("detection_range", "risk_distance", "clear_distance", "tcpa_max", "head_on_sector", "overtaking_sector",
                     "apparent_course", "starboard_turn", "course_tolerance", "act_range", "act_tcpa",
                     "excuse_horizon", "turn_rate"):
            object.__setattr__(self, name, checks.positive(getattr(self, name), f"ComplianceParams.{name}"))
        for name in ("doubt_margin", "speed_tolerance", "reaction_time"):
            object.__setattr__(self, name, checks.non_negative(getattr(self, name), f"ComplianceParams.{name}"))
        for name in ("apparent_speed", "early_fraction"):
            v = checks.positive(getattr(self, name), f"ComplianceParams.{name}")
            if v > 1.0:
                raise ParameterError(f"ComplianceParams.{name} must lie in (0, 1], got {v!r}")
            object.__setattr__(self, name, v)
        if not self.head_on_sector + self.doubt_margin < math.pi / 2 < self.overtaking_sector - self.doubt_margin:
            raise ParameterError(
                "ComplianceParams: need head_on_sector + doubt_margin < pi/2 < overtaking_sector - doubt_margin, got "
                f"{self.head_on_sector!r}, {self.doubt_margin!r}, {self.overtaking_sector!r}")
        if self.overtaking_sector + self.doubt_margin >= math.pi:
            raise ParameterError(f"ComplianceParams.overtaking_sector + doubt_margin must be < pi, got "
                                 f"{self.overtaking_sector!r} + {self.doubt_margin!r}")


# ----------------------------------------------------------------------------------------------
# tracks
# ----------------------------------------------------------------------------------------------


def _array(value, name: str, shape: tuple) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a numeric array of shape {shape}, got {type(value).__name__}") from None
    if a.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} must be finite; first bad sample at index {int(np.argmin(np.isfinite(a).reshape(len(a), -1).all(1)))}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Track:
    """The sampled trajectory of one vessel in {n}.

    Attributes
    ----------
    t : (n,) array  [s]     strictly increasing sample times
    p : (n, 2) array  [m]   positions (x North, y East)
    psi : (n,) array  [rad] headings (the bow's direction; any branch, need not be wrapped)
    v : (n, 2) array  [m/s] velocities over ground in {n}; if not given, central differences
                             of ``p`` (np.gradient)
    radius : float  [m]      radius of the disk the vessel occupies (collision test)
    name : str
    """

    t: np.ndarray
    p: np.ndarray
    psi: np.ndarray
    v: np.ndarray | None = None
    radius: float = LENGTH / 2
    name: str = ""

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=float).reshape(-1) if np.ndim(self.t) else np.zeros(0)
        n = t.shape[0]
        if n < 2:
            raise ShapeError(f"Track {self.name!r}: t must have at least 2 samples, got {n}")
        t = _array(t, f"Track {self.name!r}: t", (n,))
        if not np.all(np.diff(t) > 0):
            k = int(np.argmin(np.diff(t) > 0))
            # float(): the repr of a numpy scalar is "np.float64(1.0)" under numpy 2
            raise ParameterError(f"Track {self.name!r}: t must increase strictly; t[{k}] = {float(t[k])!r}, "
                                 f"t[{k + 1}] = {float(t[k + 1])!r}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "p", _array(self.p, f"Track {self.name!r}: p", (n, 2)))
        object.__setattr__(self, "psi", _array(self.psi, f"Track {self.name!r}: psi", (n,)))
        v = np.gradient(self.p, t, axis=0) if self.v is None else self.v
        object.__setattr__(self, "v", _array(v, f"Track {self.name!r}: v", (n, 2)))
        object.__setattr__(self, "radius", checks.positive(self.radius, f"Track {self.name!r}: radius", "m"))

    @property
    def speed(self) -> np.ndarray:
        """Speed over ground [m/s], (n,)."""
        return np.hypot(self.v[:, 0], self.v[:, 1])

    def at(self, t: np.ndarray) -> "Track":
        """This track linearly interpolated at the times ``t`` (which must lie within its own)."""
        t = np.asarray(t, dtype=float)
        if t[0] < self.t[0] - 1e-9 or t[-1] > self.t[-1] + 1e-9:
            raise ParameterError(f"Track {self.name!r}: times {float(t[0])!r}..{float(t[-1])!r} s outside "
                                 f"{float(self.t[0])!r}..{float(self.t[-1])!r} s")  # float(): as above
        col = lambda a: np.interp(t, self.t, a)  # noqa: E731
        psi = np.unwrap(self.psi)
        return Track(t, np.column_stack([col(self.p[:, 0]), col(self.p[:, 1])]), col(psi),
                     np.column_stack([col(self.v[:, 0]), col(self.v[:, 1])]), self.radius, self.name)


# ----------------------------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------------------------


def cpa_tcpa(p_os: ArrayLike, v_os: ArrayLike, p_ts: ArrayLike,
             v_ts: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Distance at and time to the closest point of approach, both ships on straight lines.

    Parameters
    ----------
    p_os, v_os, p_ts, v_ts : array_like, (..., 2)
        Positions [m] and velocities over ground [m/s] in {n}; broadcast together.

    Returns
    -------
    dcpa : ndarray  [m]
        |dp + tcpa dv| with dp = p_ts - p_os, dv = v_ts - v_os (the present range when
        tcpa <= 0, i.e. the CPA is past).
    tcpa : ndarray  [s]
        -dp.dv / |dv|^2 (0 when dv = 0: the range never changes). Negative: the CPA is past.

    Examples
    --------
    >>> d, t = cpa_tcpa((0, 0), (1, 0), (10, 5), (-1, 0))   # meet head-on, 5 m abeam
    >>> float(d), float(t)
    (5.0, 5.0)
    """
    dp = np.asarray(p_ts, dtype=float) - np.asarray(p_os, dtype=float)
    dv = np.asarray(v_ts, dtype=float) - np.asarray(v_os, dtype=float)
    dv2 = np.sum(dv * dv, axis=-1)
    dot = np.sum(dp * dv, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        tcpa = np.where(dv2 > 0.0, -dot / np.where(dv2 > 0.0, dv2, 1.0), 0.0)
    rel = dp + np.maximum(tcpa, 0.0)[..., None] * dv
    return np.hypot(rel[..., 0], rel[..., 1]), tcpa


def _bearing(p_from: np.ndarray, psi_from: np.ndarray, p_to: np.ndarray) -> np.ndarray:
    """Relative bearing [rad] of ``p_to`` from a ship at ``p_from`` heading ``psi_from``: + starboard."""
    d = p_to - p_from
    return wrap_angle(np.arctan2(d[..., 1], d[..., 0]) - psi_from)


def classify_encounter(beta: float, alpha: float, psi_rel: float,
                       params: ComplianceParams = ComplianceParams()) -> tuple[str, tuple[str, ...]]:
    """Encounter type from the bearings, and the types in doubt (Rules 13-15, 17).

    Parameters
    ----------
    beta : float  [rad]
        Bearing of the TS from the OS's bow (+ starboard).
    alpha : float  [rad]
        Bearing of the OS from the TS's bow (+ starboard).
    psi_rel : float  [rad]
        TS heading minus OS heading.
    params : ComplianceParams
        h = ``head_on_sector``, o = ``overtaking_sector``, m = ``doubt_margin``.

    Returns
    -------
    (type, admissible) : (str, tuple of str)
        The first matching row: |alpha| > o -> "overtaking" (Rule 13 applies notwithstanding
        14-15); |beta| > o -> "overtaken"; |beta| < h and |psi_rel - pi| < h -> "head-on";
        beta >= 0 -> "crossing-give-way"; else "crossing-stand-on". ``admissible`` lists the
        type and every other type the geometry lies within m of (the border in doubt), e.g.
        ("crossing-stand-on", "head-on") for a TS 24 deg on the port bow on a reciprocal course.

    Examples
    --------
    >>> import math
    >>> classify_encounter(0.0, 0.0, math.pi)
    ('head-on', ('head-on',))
    >>> classify_encounter(math.radians(45), math.radians(-45), -math.pi / 2)
    ('crossing-give-way', ('crossing-give-way',))
    """
    beta = float(wrap_angle(checks.real(beta, "beta", "rad")))
    alpha = float(wrap_angle(checks.real(alpha, "alpha", "rad")))
    psi_rel = float(wrap_angle(checks.real(psi_rel, "psi_rel", "rad")))
    nominal = _type_of(beta, alpha, psi_rel, params.head_on_sector, params.overtaking_sector)
    m = params.doubt_margin
    seen = [nominal]
    for dh in (-m, m):
        for do in (-m, m):
            other = _type_of(beta, alpha, psi_rel, params.head_on_sector + dh, params.overtaking_sector + do)
            if other not in seen:
                seen.append(other)
    return nominal, tuple(seen)


def _type_of(beta: float, alpha: float, psi_rel: float, h: float, o: float) -> str:
    if abs(alpha) > o:
        return "overtaking"
    if abs(beta) > o:
        return "overtaken"
    if abs(beta) < h and abs(float(wrap_angle(psi_rel - math.pi))) < h:
        return "head-on"
    return "crossing-give-way" if beta >= 0.0 else "crossing-stand-on"


# ----------------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Verdict:
    """The outcome of one rule's test.

    Attributes
    ----------
    rule : str           one of :data:`RULES`
    passed : bool
    score : float        in [0, 1]; 1 when passed with room to spare
    time : float or None [s] when it failed (None if it passed)
    reason : str         what was measured, against which threshold
    excused : bool       the test failed, but every action that would have honoured it would
                         have run into another TS (Rule 2(b), :func:`evaluate`); then passed
    """

    rule: str
    passed: bool
    score: float
    time: float | None
    reason: str
    excused: bool = False


@dataclass(frozen=True)
class EncounterRecord:
    """One encounter of the OS with one TS, from the first moment of risk to past and clear.

    Attributes
    ----------
    ship : int                      index of the TS
    type : str                      the type judged (one of :data:`TYPES`)
    nominal : str                   the type of the geometry at the onset (may differ from
                                    ``type`` when the type was in doubt)
    admissible : tuple of str       the types in doubt at the onset (``nominal`` first)
    t_start, t_end : float  [s]     first moment of risk; past and clear (or the end of the run)
    t_cpa : float  [s]              the closest approach within the encounter
    range0, dcpa0, tcpa0 : float    range [m], predicted CPA [m] and TCPA [s] at the onset
    beta0, alpha0, psi_rel0 : float bearings and relative heading at the onset [rad]
    min_distance : float  [m]       centre distance at ``t_cpa``
    safe_distance : float  [m]
    verdicts : dict                 rule -> :class:`Verdict`, the rules of the type judged
    waived : tuple of (float, float)
        Intervals [s] in which a stand-on duty was waived because the OS had to give way to
        another TS at the same time (precedence, ``docs/compliance.md``).
    """

    ship: int
    type: str
    nominal: str
    admissible: tuple[str, ...]
    t_start: float
    t_end: float
    t_cpa: float
    range0: float
    dcpa0: float
    tcpa0: float
    beta0: float
    alpha0: float
    psi_rel0: float
    min_distance: float
    safe_distance: float
    verdicts: dict
    waived: tuple = ()

    @property
    def compliant(self) -> bool:
        """Every rule judged in this encounter passed."""
        return all(v.passed for v in self.verdicts.values())

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("ship", "type", "nominal", "t_start", "t_end", "t_cpa", "range0",
                                             "dcpa0", "tcpa0", "beta0", "alpha0", "psi_rel0", "min_distance",
                                             "safe_distance")}
        d["admissible"] = list(self.admissible)
        d["waived"] = [list(w) for w in self.waived]
        d["verdicts"] = {r: v.__dict__.copy() for r, v in self.verdicts.items()}
        return d


@dataclass(frozen=True)
class Evaluation:
    """The compliance of one run: the encounters and the safety of every TS.

    Attributes
    ----------
    encounters : tuple of EncounterRecord   in order of onset
    safety : tuple of Verdict                one per TS (minimum distance over the whole run)
    min_distance : tuple of float  [m]       per TS
    collisions : tuple of int                TS whose disk touched the OS's
    params : ComplianceParams
    """

    encounters: tuple[EncounterRecord, ...]
    safety: tuple[Verdict, ...]
    min_distance: tuple[float, ...]
    collisions: tuple[int, ...]
    params: ComplianceParams = field(default_factory=ComplianceParams)

    def rule_verdicts(self) -> dict[str, Verdict | None]:
        """Per rule, the run's verdict: the worst over its encounters (None: never applied)."""
        out: dict[str, Verdict | None] = {}
        for rule in RULES:
            vs = list(self.safety) if rule == "safety" else [e.verdicts[rule] for e in self.encounters
                                                              if rule in e.verdicts]
            out[rule] = min(vs, key=lambda v: (v.passed, v.score)) if vs else None
        return out

    @property
    def compliant(self) -> bool:
        """Every rule that applied passed, safety included."""
        return all(v is None or v.passed for v in self.rule_verdicts().values())

    def failures(self) -> list[tuple[int | None, Verdict]]:
        """(TS index, verdict) of every failed test."""
        out: list[tuple[int | None, Verdict]] = [(m, v) for m, v in enumerate(self.safety) if not v.passed]
        for e in self.encounters:
            out += [(e.ship, v) for v in e.verdicts.values() if not v.passed]
        return out

    def as_dict(self) -> dict:
        return {
            "compliant": self.compliant,
            "encounters": [e.as_dict() for e in self.encounters],
            "safety": [v.__dict__.copy() for v in self.safety],
            "min_distance": list(self.min_distance),
            "collisions": list(self.collisions),
            "rules": {r: (None if v is None else v.__dict__.copy()) for r, v in self.rule_verdicts().items()},
        }

    def table(self) -> str:
        """A Markdown table: one row per encounter, one column per rule (pass / FAIL / -)."""
        head = "| TS | type | onset [s] | CPA [m] | " + " | ".join(f"R{r}" if r != "safety" else r for r in RULES)
        lines = [head + " |", "|" + "---|" * (4 + len(RULES))]
        for e in self.encounters:
            cells = []
            for r in RULES:
                v = self.safety[e.ship] if r == "safety" else e.verdicts.get(r)
                cells.append("-" if v is None else ("pass" if v.passed else "FAIL"))
            lines.append(f"| {e.ship} | {e.type} | {e.t_start:.1f} | {e.min_distance:.2f} | " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def summary(self) -> str:
        """One line per encounter and per failure."""
        lines = [f"compliant: {'yes' if self.compliant else 'NO'}; {len(self.encounters)} encounter(s); "
                 f"min distance " + ", ".join(f"{d:.2f}" for d in self.min_distance) + " m"]
        for e in self.encounters:
            doubt = f" (in doubt: {'/'.join(e.admissible)})" if len(e.admissible) > 1 else ""
            lines.append(f"  TS {e.ship}: {e.type}{doubt} from t = {e.t_start:.1f} s (range {e.range0:.1f} m, "
                         f"CPA {e.dcpa0:.2f} m in {e.tcpa0:.0f} s) to {e.t_end:.1f} s; closest {e.min_distance:.2f} m")
        for m, v in self.failures():
            lines.append(f"  FAIL TS {m} rule {v.rule} at t = {v.time:.1f} s: {v.reason}")
        return "\n".join(lines)


# ----------------------------------------------------------------------------------------------
# the evaluation
# ----------------------------------------------------------------------------------------------


class _Pair:
    """The OS and one TS sampled at the same times: relative geometry at every sample."""

    def __init__(self, own: Track, ts: Track) -> None:
        self.own, self.ts = own, ts
        self.t = own.t
        self.dp = ts.p - own.p
        self.range = np.hypot(self.dp[:, 0], self.dp[:, 1])
        self.dcpa, self.tcpa = cpa_tcpa(own.p, own.v, ts.p, ts.v)
        self.opening = np.sum(self.dp * (ts.v - own.v), axis=1) > 0.0
        self.beta = _bearing(own.p, own.psi, ts.p)
        self.alpha = _bearing(ts.p, ts.psi, own.p)
        self.psi_rel = wrap_angle(ts.psi - own.psi)
        c, s = np.cos(ts.psi), np.sin(ts.psi)
        self.x_t = -(c * self.dp[:, 0] + s * self.dp[:, 1])  # OS along the TS's heading (+ ahead of it)
        self.y_t = -(-s * self.dp[:, 0] + c * self.dp[:, 1])  # OS to the TS's starboard (+)
        self.psi_os = np.unwrap(own.psi)
        self.speed_os = own.speed
        self.cruise = float(np.percentile(self.speed_os, 95))  # the speed it makes good

    def risk(self, d_risk: float, p: ComplianceParams) -> np.ndarray:
        return (self.range <= p.detection_range) & (self.tcpa > 0.0) & (self.tcpa <= p.tcpa_max) & (self.dcpa < d_risk)

    def x_ref(self, k0: int) -> np.ndarray:
        """The TS along the OS's heading at sample k0 (+ ahead of that beam line)."""
        h = self.psi_os[k0]
        return self.dp[:, 0] * math.cos(h) + self.dp[:, 1] * math.sin(h)


def _segment_min_distance(rel: np.ndarray) -> tuple[float, int]:
    """Smallest |r| on the polyline of relative positions ``rel`` (n, 2), and the nearest sample."""
    a, b = rel[:-1], rel[1:]
    d = b - a
    dd = np.sum(d * d, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip(np.where(dd > 0, -np.sum(a * d, axis=1) / np.where(dd > 0, dd, 1.0), 0.0), 0.0, 1.0)
    q = a + s[:, None] * d
    dist = np.hypot(q[:, 0], q[:, 1])
    i = int(np.argmin(dist))
    return float(dist[i]), i + int(s[i] > 0.5)


def _safety(pair: _Pair, m: int, safe: float) -> tuple[Verdict, float, bool]:
    d, k = _segment_min_distance(-pair.dp)
    r_col = pair.own.radius + pair.ts.radius
    collided = d <= r_col
    if d >= safe:
        return Verdict("safety", True, 1.0, None, f"closest {d:.2f} m >= safe distance {safe:.2f} m"), d, collided
    score = 0.0 if collided else (d - r_col) / max(safe - r_col, 1e-12)
    what = "collision (the disks touched)" if collided else "near miss"
    return (Verdict("safety", False, float(np.clip(score, 0.0, 1.0)), float(pair.t[k]),
                    f"{what}: closest {d:.2f} m < safe distance {safe:.2f} m"), d, collided)


@dataclass
class _Episode:
    """Indices of one encounter in a pair's samples."""

    pair: _Pair
    k0: int
    k_end: int
    k_cpa: int
    d_risk: float
    safe: float

    def changes(self, a: int, b: int, k_ref: int) -> tuple[np.ndarray, np.ndarray]:
        """Heading change [rad] and relative speed change over samples a..b (inclusive) from k_ref."""
        P = self.pair
        dpsi = P.psi_os[a:b + 1] - P.psi_os[k_ref]
        u0 = P.speed_os[k_ref]
        # relative to the speed then, but at least 0.05 m/s (a ship nearly at rest has no speed to keep)
        du = (P.speed_os[a:b + 1] - u0) / max(u0, 0.05)
        return dpsi, du


def _episodes(pair: _Pair, safe: float, p: ComplianceParams) -> list[_Episode]:
    d_risk, d_clear = max(p.risk_distance, safe), max(p.clear_distance, safe)
    risk = pair.risk(d_risk, p)
    again = pair.risk(safe, p)  # after past and clear: only a new risk closer than the safe distance ...
    left = pair.range > p.detection_range  # ... until the TS has been out of sight
    n = len(pair.t)
    out = []
    k = 0
    while k < n:
        if out:
            gone = np.flatnonzero(left[k:])
            j = k + int(gone[0]) if gone.size else n
            hits = np.concatenate([k + np.flatnonzero(again[k:j]), j + np.flatnonzero(risk[j:])])
        else:
            hits = k + np.flatnonzero(risk[k:])
        if hits.size == 0:
            break
        k0 = int(hits[0])
        _, admissible = classify_encounter(float(pair.beta[k0]), float(pair.alpha[k0]), float(pair.psi_rel[k0]), p)
        end = _end_of(pair, k0, d_clear, d_risk, p, until_passed=all(a in _OVERTAKING for a in admissible))
        seg = pair.range[k0:end + 1]
        k_cpa = k0 + int(np.argmin(seg))
        out.append(_Episode(pair, k0, end, k_cpa, d_risk, safe))
        k = end + 1
    return out


_OVERTAKING = ("overtaking", "overtaken")


def _end_of(pair: _Pair, k0: int, d_clear: float, d_risk: float, p: ComplianceParams,
            until_passed: bool = False) -> int:
    """Past and clear: one ship has crossed the other's beam since k0 (the OS's beam taken at its
    heading at k0, so its own turns cannot fake it), the range opens and exceeds ``d_clear``; or
    the range opens beyond ``d_risk`` (no risk of collision any more; not for an overtaking
    encounter, ``until_passed``: Rule 13(d) keeps the duty "until she is finally past and
    clear", whatever the bearing does meanwhile); or the TS is out of the detection range. The
    last sample if none happens."""
    xt = pair.x_t[k0:]
    xr = pair.x_ref(k0)[k0:]
    crossed_t = np.sign(xt) != np.sign(xt[0])
    crossed_r = np.sign(xr) != np.sign(xr[0])
    passed = np.logical_or.accumulate(crossed_t | crossed_r)
    rng, opening = pair.range[k0:], pair.opening[k0:]
    done = (passed & opening & (rng >= d_clear)) | (rng > p.detection_range)
    if not until_passed:
        done |= opening & (rng >= d_risk)
    done[0] = False
    idx = np.flatnonzero(done)
    return k0 + int(idx[0]) if idx.size else len(pair.t) - 1


def _deg(x: float) -> str:
    return f"{math.degrees(x):.1f} deg"


# --- the tests, one function per rule ------------------------------------------------------------


def _apparent_time(ep: _Episode, p: ComplianceParams) -> tuple[int | None, float, float]:
    """First sample in the encounter at which the action is readily apparent (Rule 8(b)), and
    the largest alteration [rad] and speed reduction [-] in it. The whole encounter counts, not
    only the time to the closest approach: an action taken at once ends the closing of the
    range within seconds, long before it has grown to its size; *when* it must be apparent is
    Rule 16's test."""
    dpsi, du = ep.changes(ep.k0, ep.k_end, ep.k0)
    alt, red = np.abs(dpsi), np.maximum(-du, 0.0)
    ok = (alt >= p.apparent_course) | (red >= p.apparent_speed)
    k = ep.k0 + int(np.argmax(ok)) if ok.any() else None
    return k, float(alt.max()), float(red.max())


def _rule8(ep: _Episode, p: ComplianceParams) -> Verdict:
    k, alt, red = _apparent_time(ep, p)
    score = min(1.0, max(alt / p.apparent_course, red / p.apparent_speed))
    if k is not None:
        return Verdict("8", True, 1.0, None, f"apparent action: alteration {_deg(alt)}, speed reduction "
                                              f"{100 * red:.0f} %")
    return Verdict("8", False, score, float(ep.pair.t[ep.k_end]),
                   f"no readily apparent action: largest alteration {_deg(alt)} "
                   f"(< {_deg(p.apparent_course)}), speed reduction {100 * red:.0f} % (< {100 * p.apparent_speed:.0f} %)")


def _rule16(ep: _Episode, p: ComplianceParams) -> Verdict:
    P = ep.pair
    k, _, _ = _apparent_time(ep, p)
    t0, t_cpa = float(P.t[ep.k0]), float(P.t[ep.k_cpa])
    span = t_cpa - t0
    deadline = t0 + max(p.early_fraction * span, p.reaction_time)
    d_min = float(P.range[ep.k_cpa])
    clear = min(1.0, d_min / ep.safe) if ep.safe > 0 else 1.0
    if k is None:
        return Verdict("16", False, 0.0, float(P.t[ep.k_cpa]), "no substantial action in the encounter")
    t_act = float(P.t[k])
    late = max(0.0, t_act - deadline) / max(span * (1.0 - p.early_fraction), 1e-9)
    early = float(np.clip(1.0 - late, 0.0, 1.0))
    if t_act > deadline:
        return Verdict("16", False, min(early, clear), t_act,
                       f"action apparent only {t_act - t0:.1f} s after the onset of risk, later than "
                       f"{p.early_fraction:.0%} of the {span:.1f} s to the closest approach (or "
                       f"{p.reaction_time:.0f} s; deadline {deadline - t0:.1f} s)")
    if d_min < ep.safe:
        return Verdict("16", False, min(early, clear), float(P.t[ep.k_cpa]),
                       f"did not keep well clear: {d_min:.2f} m < safe distance {ep.safe:.2f} m")
    return Verdict("16", True, 1.0, None, f"action apparent {t_act - t0:.1f} s after the onset "
                                          f"(deadline {deadline - t0:.1f} s); closest {d_min:.2f} m")


def _crossing_ahead(ep: _Episode, p: ComplianceParams) -> tuple[float, float] | None:
    """(t, x_t) of the first crossing of the TS's track line ahead of it within the encounter."""
    P = ep.pair
    a, b = ep.k0, ep.k_end
    y, x = P.y_t[a:b + 1], P.x_t[a:b + 1]
    # a sample exactly on the track line (y = 0) is a crossing too: the sign product (0 on both sides
    # of such a sample) missed it, so an OS sampled on the TS's track line had never crossed it
    idx = np.flatnonzero(((y[:-1] > 0) & (y[1:] <= 0)) | ((y[:-1] < 0) & (y[1:] >= 0)))
    for i in idx:
        w = y[i] / (y[i] - y[i + 1])
        xc = x[i] + w * (x[i + 1] - x[i])
        if 0.0 < xc <= p.detection_range:
            return float(P.t[a + i + 1]), float(xc)
    return None


def _no_crossing_ahead(rule: str, ep: _Episode, p: ComplianceParams, why: str) -> Verdict:
    hit = _crossing_ahead(ep, p)
    if hit is None:
        return Verdict(rule, True, 1.0, None, f"never crossed ahead of the TS ({why})")
    t, x = hit
    return Verdict(rule, False, 0.0, t, f"crossed the TS's track {x:.2f} m ahead of it ({why})")


def _rule13(ep: _Episode, p: ComplianceParams) -> Verdict:
    return _no_crossing_ahead("13", ep, p, "the overtaking vessel keeps out of the way until past and clear")


def _rule15(ep: _Episode, p: ComplianceParams) -> Verdict:
    return _no_crossing_ahead("15", ep, p, "the give-way vessel avoids crossing ahead")


def _rule14(ep: _Episode, p: ComplianceParams, brief: bool = False) -> Verdict:
    P = ep.pair
    # no port alteration before the CPA; the starboard one counted up to the CPA or, for a CPA
    # within the reaction time of the onset (the action ended the closing at once), to then
    k_turn = max(ep.k_cpa, min(ep.k_end, int(np.searchsorted(P.t, P.t[ep.k0] + p.reaction_time))))
    dpsi, _ = ep.changes(ep.k0, ep.k_cpa, ep.k0)
    stbd, port = float(ep.changes(ep.k0, k_turn, ep.k0)[0].max()), float(-dpsi.min())
    beta, alpha = float(P.beta[ep.k_cpa]), float(P.alpha[ep.k_cpa])
    s_stbd = min(1.0, max(stbd, 0.0) / p.starboard_turn)
    s_port = float(np.clip(1.0 - max(0.0, port - p.course_tolerance) / p.apparent_course, 0.0, 1.0))
    s_side = 1.0 if (beta < 0.0 and alpha < 0.0) else 0.0
    score = min(s_stbd, s_port, s_side)
    if port > p.course_tolerance:
        k = ep.k0 + int(np.argmax(-dpsi > p.course_tolerance))
        return Verdict("14", False, score, float(P.t[k]), f"altered {_deg(port)} to port (> {_deg(p.course_tolerance)})")
    if stbd < p.starboard_turn and not brief:
        return Verdict("14", False, score, float(P.t[ep.k_cpa]),
                       f"altered only {_deg(max(stbd, 0.0))} to starboard (< {_deg(p.starboard_turn)})")
    if s_side == 0.0:
        return Verdict("14", False, score, float(P.t[ep.k_cpa]),
                       f"not port to port: at the CPA the TS bore {_deg(beta)} and the OS {_deg(alpha)} from the TS")
    return Verdict("14", True, 1.0, None, f"altered {_deg(stbd)} to starboard, passed port to port")


def _segments(a: int, b: int, t: np.ndarray, waived: Sequence[tuple[float, float]]) -> list[tuple[int, int]]:
    """Sample ranges [i, j] within [a, b] outside the waived time intervals."""
    free = np.ones(b - a + 1, dtype=bool)
    for w0, w1 in waived:
        free &= ~((t[a:b + 1] >= w0) & (t[a:b + 1] <= w1))
    out, i = [], None
    for k, f in enumerate(free):
        if f and i is None:
            i = k
        if not f and i is not None:
            out.append((a + i, a + k - 1))
            i = None
    if i is not None:
        out.append((a + i, b))
    return out


def _permission(ep: _Episode, p: ComplianceParams) -> int:
    """Rule 17(a)(ii): the first sample at which the stand-on vessel may act (the range below
    ``act_range`` or the TCPA below ``act_tcpa``, with the risk still there); ``k_end`` if never."""
    P = ep.pair
    risk = P.risk(ep.d_risk, p)
    may = risk & ((P.range <= p.act_range) | ((P.tcpa > 0) & (P.tcpa <= p.act_tcpa)))
    idx = np.flatnonzero(may[ep.k0:ep.k_end + 1])
    return ep.k0 + int(idx[0]) if idx.size else ep.k_end


def _rule17(ep: _Episode, p: ComplianceParams, kind: str, waived: Sequence[tuple[float, float]]) -> Verdict:
    P = ep.pair
    k_act = _permission(ep, p)
    worst: Verdict | None = None
    # 17(a)(i): course and speed kept until the stand-on may act, 17(a)(ii)
    for a, b in _segments(ep.k0, max(ep.k0, k_act - 1), P.t, waived):
        dpsi, du = ep.changes(a, b, a)
        dev, dsp = np.abs(dpsi), np.abs(du)
        score = float(np.clip(1.0 - max(0.0, dev.max() - p.course_tolerance) / p.apparent_course, 0.0, 1.0))
        if dev.max() > p.course_tolerance:
            k = a + int(np.argmax(dev > p.course_tolerance))
            v = Verdict("17", False, score, float(P.t[k]), f"did not keep her course: {_deg(float(dev.max()))} "
                        f"off before she could act (tolerance {_deg(p.course_tolerance)}), 17(a)(i)")
            worst = v if worst is None or v.score < worst.score else worst
        elif dsp.max() > p.speed_tolerance:
            k = a + int(np.argmax(dsp > p.speed_tolerance))
            v = Verdict("17", False, float(np.clip(1.0 - (dsp.max() - p.speed_tolerance), 0.0, 1.0)), float(P.t[k]),
                        f"did not keep her speed: changed {100 * dsp.max():.0f} % before she could act "
                        f"(tolerance {100 * p.speed_tolerance:.0f} %), 17(a)(i)")
            worst = v if worst is None or v.score < worst.score else worst
    # 17(c): in a crossing, no alteration to port for a vessel on her own port side
    if kind == "crossing-stand-on":
        for a, b in _segments(ep.k0, ep.k_end, P.t, waived):
            psi = P.psi_os[a:b + 1]
            ref = np.maximum.accumulate(psi)
            drop = ref - psi
            # the TS's side is judged from the heading the alteration is measured from (ref): a port
            # turn swings the relative bearing to starboard by itself, so with the bearing at the current
            # heading a TS fine on the port bow was "starboard" by the time the drop exceeded the tolerance
            side = wrap_angle(P.beta[a:b + 1] + psi - ref)
            bad = (drop > p.course_tolerance) & (side < 0.0)
            if bad.any():
                k = a + int(np.argmax(bad))
                v = Verdict("17", False, 0.0, float(P.t[k]), f"altered course {_deg(float(drop[k - a]))} to port "
                            "for a vessel on her own port side, 17(c)")
                worst = v if worst is None or v.score < worst.score else worst
    if worst is not None:
        return worst
    acted = "acted after she was allowed to" if k_act < ep.k_end else "never needed to act"
    return Verdict("17", True, 1.0, None, f"kept course and speed until she could act at "
                                          f"t = {float(P.t[k_act]):.1f} s; {acted}")


def _stand_on_action(ep: _Episode, p: ComplianceParams, waived) -> _Episode | None:
    """The part of a stand-on encounter in which the OS acted for this TS, as an episode to
    judge Rule 8 on, or None. An action begins before the closest approach (a change after it
    is no action to avoid collision) and outside the waivers, each stretch measured from its
    own start; an action cut short by a waiver within ``reaction_time`` (superseded by the
    duty toward another TS) is not judged."""
    P = ep.pair
    for a, b in _segments(ep.k0, ep.k_end, P.t, waived):
        if a > ep.k_cpa:
            break  # after the closest approach, a change of course is no action to avoid collision
        dpsi, du = ep.changes(a, min(b, ep.k_cpa), a)
        off = (np.abs(dpsi) > p.course_tolerance) | (-du > p.speed_tolerance)  # getting under way is no action
        if not off.any():
            continue
        k_first = a + int(np.argmax(off))
        if b < ep.k_end and float(P.t[b] - P.t[k_first]) < p.reaction_time:
            return None
        return _Episode(P, a, b, b, ep.d_risk, ep.safe)
    return None


def _brief(ep: _Episode, p: ComplianceParams) -> bool:
    """The encounter was over within the reaction time, at a safe distance: no action could be
    asked for (the risk vanished by itself, e.g. a ship getting under way changed the CPA)."""
    P = ep.pair
    return float(P.t[ep.k_end] - P.t[ep.k0]) < p.reaction_time and float(P.range[ep.k_cpa]) >= ep.safe


def _verdicts(ep: _Episode, kind: str, p: ComplianceParams, waived) -> dict[str, Verdict]:
    out: dict[str, Verdict] = {}
    brief = _brief(ep, p)
    if kind in GIVE_WAY_TYPES:
        if not brief:
            out["8"] = _rule8(ep, p)
    else:
        acted = _stand_on_action(ep, p, waived)
        if acted is not None:
            out["8"] = _rule8(acted, p)
    if kind == "overtaking":
        out["13"] = _rule13(ep, p)
    elif kind == "head-on":
        out["14"] = _rule14(ep, p, brief)
    elif kind == "crossing-give-way":
        out["15"] = _rule15(ep, p)
    if kind in GIVE_WAY_TYPES and not brief:
        out["16"] = _rule16(ep, p)
    if kind in STAND_ON_TYPES:
        out["17"] = _rule17(ep, p, kind, waived)
    return dict(sorted(out.items(), key=lambda kv: RULES.index(kv[0])))


def _judge(ep: _Episode, admissible: tuple[str, ...], p: ComplianceParams, waived) -> tuple[str, dict]:
    """The verdicts of the admissible type that fares best (the nominal one on a tie)."""
    best = None
    for kind in admissible:
        v = _verdicts(ep, kind, p, waived)
        key = (sum(x.passed for x in v.values()) == len(v), sum(x.score for x in v.values()) / max(len(v), 1))
        if best is None or key > best[0]:
            best = (key, kind, v)
    return best[1], best[2]


#: The compliant alternatives of a failed directional test: heading offsets [deg] from the OS's
#: heading at the decision (+ starboard), "stop" = keep the heading and stop.
_ALTERNATIVES = {
    "port": (0, 20, 35, 60, 90),             # 17(c): keep the course or alter to starboard
    "starboard": (20, 35, 60, 90),           # Rule 14: an alteration to starboard
    "keep": (0,),                            # 17(a)(i): keep course and speed
    "ahead": (0, 35, 60, 90, -35, -60, -90, "stop"),  # Rules 13, 15: whatever does not cross ahead
}


def _failure_kind(v: Verdict) -> str | None:
    """Which directional duty a failed verdict is about (None: not excusable)."""
    r = v.reason
    if v.rule == "17" and "17(c)" in r:
        return "port"
    if v.rule == "14" and ("to port" in r or "to starboard" in r):
        return "starboard"
    if v.rule == "17" and "17(a)(i)" in r:
        return "keep"
    if v.rule in ("13", "15") and "ahead" in r:
        return "ahead"
    return None


def _alternative(P: _Pair, k: int, offset, t: np.ndarray, p: ComplianceParams) -> np.ndarray:
    """The OS's predicted positions at times ``t`` (from sample k) for one alternative."""
    u0 = float(P.speed_os[k])
    cruise = max(u0, P.cruise)  # under way again at the speed the OS makes good (a ship at rest gets going)
    psi0 = float(P.psi_os[k])
    if offset == "stop":
        u_t = u0 * np.exp(-t / 8.0)
        psi = np.full_like(t, psi0)
    else:
        a = math.radians(offset)
        u_t = cruise - (cruise - u0) * np.exp(-t / 8.0)
        psi = psi0 + math.copysign(1.0, a) * np.minimum(p.turn_rate * t, abs(a)) if a else np.full_like(t, psi0)
    dt = np.diff(t, prepend=t[0])
    x = P.own.p[k, 0] + np.cumsum(u_t * np.cos(psi) * dt)
    y = P.own.p[k, 1] + np.cumsum(u_t * np.sin(psi) * dt)
    return np.column_stack([x, y])


def _honours(track: np.ndarray, kind: str, P: _Pair, k: int, t: np.ndarray, p: ComplianceParams) -> bool:
    """Whether an alternative track honours the duty toward the encounter's own TS."""
    if kind != "ahead":
        return True
    ts = P.ts.p[k] + t[:, None] * P.ts.v[k]
    c, s_ = math.cos(P.ts.psi[k]), math.sin(P.ts.psi[k])
    d = track - ts
    x_t, y_t = d[:, 0] * c + d[:, 1] * s_, -d[:, 0] * s_ + d[:, 1] * c
    hit = np.flatnonzero(np.sign(y_t[1:]) * np.sign(y_t[:-1]) <= 0)
    return not np.any((x_t[hit] > 0.0) & (x_t[hit] <= p.detection_range))


def _excuse(v: Verdict, m: int, ep: _Episode, pairs: list[_Pair], safe: list[float], p: ComplianceParams) -> Verdict:
    """Rule 2(b): a failed directional test is excused when every action that would have honoured
    it runs within the safe distance of another TS (``ComplianceParams.excuse_horizon``)."""
    kind = _failure_kind(v) if not v.passed else None
    others = [(pr, s) for j, (pr, s) in enumerate(zip(pairs, safe)) if j != m]
    if kind is None or not others:
        return v
    P = ep.pair
    k = max(ep.k0, int(np.searchsorted(P.t, v.time - p.reaction_time)))
    t = np.arange(0.0, p.excuse_horizon + 1e-9, 1.0)
    closest = []
    for offset in _ALTERNATIVES[kind]:
        track = _alternative(P, k, offset, t, p)
        if not _honours(track, kind, P, k, t, p):
            continue
        d = [(float(np.min(np.hypot(*(track - (pr.ts.p[k] + t[:, None] * pr.ts.v[k])).T))), j, s)
             for j, (pr, s) in enumerate(others)]
        worst = min(d, key=lambda x: x[0] - x[2])
        if worst[0] >= worst[2]:
            return v  # this alternative was safe: no excuse
        closest.append(worst)
    if not closest:
        return v
    d, j, s = min(closest, key=lambda x: x[0])
    j = [i for i in range(len(pairs)) if i != m][j]
    return replace(v, passed=True, excused=True,
                   reason=f"excused (Rule 2(b)): {v.reason}; every action honouring it from "
                          f"t = {float(P.t[k]):.1f} s would have come within the safe distance of TS {j} "
                          f"(closest {d:.2f} m)")


def _as_tracks(ships) -> list[Track]:
    ships = list(ships)
    for m, s in enumerate(ships):
        if not isinstance(s, Track):
            raise ParameterError(f"ships[{m}] must be a cse1.systems.compliance.Track, got {type(s).__name__}")
    return ships


def evaluate(own: Track, ships: Sequence[Track], safe_distance: float | Sequence[float] = 2 * LENGTH,
             params: ComplianceParams | None = None) -> Evaluation:
    """Judge a run by the rules, from the tracks of the OS and the TS alone.

    Parameters
    ----------
    own : Track
        The OS.
    ships : sequence of Track
        The TS. Tracks with other sample times are interpolated at ``own.t`` (they must cover it).
    safe_distance : float or sequence of float, default 2 L  [m]
        The distance the OS must keep to each TS (one value for all, or one per TS).
    params : ComplianceParams, optional

    Returns
    -------
    Evaluation
        Per TS the safety verdict; per encounter (onset of risk to past and clear) its type
        and the verdicts of Rules 8, 13-17 that apply to it (``docs/compliance.md``).

    Raises
    ------
    ParameterError, ShapeError, NonFiniteError
        Bad tracks, distances or parameters.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 100.0, 0.5)
    >>> own = Track(t, np.column_stack([0.2 * t, 0 * t]), 0 * t)                   # North at 0.2 m/s
    >>> ts = Track(t, np.column_stack([30 - 0.2 * t, 0 * t + 12]), 0 * t + np.pi)  # reciprocal, 12 m East
    >>> ev = evaluate(own, [ts])
    >>> ev.encounters, ev.compliant      # a CPA of 12 m is no risk of collision (risk distance 10 L)
    ((), True)
    >>> ts = Track(t, np.column_stack([30 - 0.2 * t, 0 * t + 1]), 0 * t + np.pi)   # 1 m East: head-on
    >>> ev = evaluate(own, [ts])
    >>> ev.encounters[0].type, ev.compliant, sorted(r for r, v in ev.encounters[0].verdicts.items() if not v.passed)
    ('head-on', False, ['14', '16', '8'])
    """
    p = ComplianceParams() if params is None else params
    if not isinstance(p, ComplianceParams):
        raise ParameterError(f"params must be a ComplianceParams, got {type(p).__name__}")
    if not isinstance(own, Track):
        raise ParameterError(f"own must be a cse1.systems.compliance.Track, got {type(own).__name__}")
    ships = [s if np.array_equal(s.t, own.t) else s.at(own.t) for s in _as_tracks(ships)]
    safe = _safe_distances(safe_distance, len(ships))
    pairs = [_Pair(own, s) for s in ships]
    safety, dmin, coll = [], [], []
    for m, (pair, s) in enumerate(zip(pairs, safe)):
        v, d, hit = _safety(pair, m, s)
        safety.append(v)
        dmin.append(d)
        if hit:
            coll.append(m)
    eps = [(m, ep) for m, (pair, s) in enumerate(zip(pairs, safe)) for ep in _episodes(pair, s, p)]
    eps.sort(key=lambda me: me[1].k0)
    kinds = {}
    for m, ep in eps:
        P = ep.pair
        kinds[id(ep)] = classify_encounter(float(P.beta[ep.k0]), float(P.alpha[ep.k0]), float(P.psi_rel[ep.k0]), p)
    records = []
    for m, ep in eps:
        nominal, admissible = kinds[id(ep)]
        waived = _waived(m, ep, eps, kinds, own.t, p)
        kind, verdicts = _judge(ep, admissible, p, waived)
        verdicts = {r: _excuse(v, m, ep, pairs, safe, p) for r, v in verdicts.items()}
        P = ep.pair
        records.append(EncounterRecord(
            ship=m, type=kind, nominal=nominal, admissible=admissible, t_start=float(P.t[ep.k0]),
            t_end=float(P.t[ep.k_end]), t_cpa=float(P.t[ep.k_cpa]), range0=float(P.range[ep.k0]),
            dcpa0=float(P.dcpa[ep.k0]), tcpa0=float(P.tcpa[ep.k0]), beta0=float(P.beta[ep.k0]),
            alpha0=float(P.alpha[ep.k0]), psi_rel0=float(P.psi_rel[ep.k0]), min_distance=float(P.range[ep.k_cpa]),
            safe_distance=ep.safe, verdicts=verdicts, waived=tuple(waived)))
    return Evaluation(tuple(records), tuple(safety), tuple(dmin), tuple(coll), p)


def _safe_distances(value, n: int) -> list[float]:
    if np.ndim(value) == 0:
        return [checks.positive(value, "safe_distance", "m")] * n
    vals = list(value)
    if len(vals) != n:
        raise ShapeError(f"safe_distance must be one number or {n} (one per TS), got {len(vals)}")
    return [checks.positive(v, f"safe_distance[{m}]", "m") for m, v in enumerate(vals)]


def _waived(m: int, ep: _Episode, eps, kinds, t: np.ndarray, p: ComplianceParams) -> list[tuple[float, float]]:
    """Intervals in which a duty toward another TS takes precedence over standing on for this
    one: from the onset of a give-way encounter with another TS to its closest approach, and
    from the moment the OS may act for another stand-on encounter (17(a)(ii)) to its closest
    approach (it cannot act for one and keep her course for the other)."""
    if kinds[id(ep)][0] not in STAND_ON_TYPES:
        return []
    a, b = float(t[ep.k0]), float(t[ep.k_end])
    out = []
    for m2, ep2 in eps:
        if m2 == m:
            continue
        if kinds[id(ep2)][0] in GIVE_WAY_TYPES:
            k_from = ep2.k0
        elif ep2.k_cpa > (k_perm := _permission(ep2, p)):
            k_from = k_perm
        else:
            continue
        w0, w1 = max(a, float(t[k_from])), min(b, float(t[ep2.k_cpa]))
        if w0 < w1:
            out.append((w0, w1))
    return sorted(out)


def evaluate_run(log, params: ComplianceParams | None = None) -> Evaluation:
    """:func:`evaluate` of a :class:`cse1.systems.runner.RunLog` (or a :class:`cse1.systems.gnc.GNCLog`).

    The OS track is the logged true pose ``eta`` with the velocity over ground from ``nu``; each
    TS track its logged pose with the velocity from the positions; the safe distance is the
    scenario's; the TS disks have the scenario's radii, the OS the planner's (L/2).
    """
    run = getattr(log, "run", log)
    for name in ("t", "eta", "nu", "ts", "scenario"):
        if not hasattr(run, name):
            raise ParameterError(f"log must be a cse1.systems.runner.RunLog or a cse1.systems.gnc.GNCLog, got {type(log).__name__}")
    eta, nu = run.eta, run.nu
    c, s = np.cos(eta[:, 2]), np.sin(eta[:, 2])
    v = np.column_stack([c * nu[:, 0] - s * nu[:, 1], s * nu[:, 0] + c * nu[:, 1]])
    own = Track(run.t, eta[:, :2], eta[:, 2], v, radius=LENGTH / 2, name="OS")
    radii = run.ts_radius or tuple(sh.radius for sh in run.scenario.ships)
    ships = [Track(run.t, run.ts[:, m, :2], run.ts[:, m, 2], None, radius=radii[m],
                   name=getattr(run.scenario.ships[m], "name", "") or f"TS{m}")
             for m in range(run.ts.shape[1])]
    return evaluate(own, ships, run.scenario.safe_distance, params)
