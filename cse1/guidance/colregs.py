"""COLREGs encounter classification (thesis 2.1, Rules 13-15 and 17; 4.2.5).

Given the poses and velocities of the ownship (OS) and one target ship (TS), :func:`classify`
tells which rule of the road applies to the OS (an :class:`Encounter`: HO, GW, SO, OTp, OTs),
following the geometric interpretation scheme of Tam and Bucknall (2010) as the thesis adopts
it (4.2.5, Fig. 4.2.5): the type is read off the relative heading psi_rel = wrap(psi_2 - psi_1)
(4.2.19) and the relative bearings beta (of the TS from the OS's bow) and alpha (of the OS from
the TS's bow), positive to starboard, in [-pi, pi) (:func:`geometry`, :class:`Geometry`).
:class:`EncounterTracker` holds a rule once it applies until the TS is past and clear (4.2.5;
the "safe state" machine of Eriksen, Bitar, et al. 2020). :func:`avoidance_region` and
:class:`RegionParams` give the avoidance regions of 4.2.5; grid helpers :func:`rectangle_cells`,
:func:`disk_cells`, :func:`point_cells`, :func:`escape_corridor`. Poses (x, y, psi) in {n}: x North, y East,
psi from North towards East [rad]; velocities in {n} [m/s]. OTp / OTs name the side on which the
OS passes (split on alpha); the rules, regions and their sizes: ``docs/colregs.md``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import NonFiniteError, ParameterError
from cse1.physics.frames import wrap_angle
from cse1.physics.vessel import LENGTH

__all__ = [
    "AvoidanceRegion",
    "ColregsParams",
    "Encounter",
    "EncounterTracker",
    "Geometry",
    "classify",
    "RegionParams",
    "avoidance_region",
    "beam_offsets",
    "disk_cells",
    "escape_corridor",
    "geometry",
    "point_cells",
    "rectangle_cells",
]

HULL_LENGTH = LENGTH  # Table 6.2.1a (cse1.physics.vessel)
"""Length over all of CSEI [m] (the value used in cse1.guidance.hybrid_astar and cse1.viz.plots)."""


class Encounter(enum.Enum):
    """Encounter type of the OS with respect to one TS (4.2.5). Values are the thesis' labels."""

    HEAD_ON = "HO"
    """Rule 14: reciprocal or nearly reciprocal courses; both alter to starboard, pass port to port."""
    GIVE_WAY = "GW"
    """Rule 15: crossing with the TS on the OS's starboard side; the OS keeps out of the way,
    avoiding passing ahead of the TS."""
    STAND_ON = "SO"
    """Rule 15/17 with the TS on the OS's port side, or Rule 13 with the TS overtaking the OS:
    the OS keeps course and speed (acting only if the TS does not)."""
    OVERTAKING_PORT = "OTp"
    """Rule 13: the OS overtakes the TS from its port quarter, passing on the TS's port side."""
    OVERTAKING_STARBOARD = "OTs"
    """Rule 13: the OS overtakes the TS from its starboard quarter, passing on its starboard side."""
    NONE = "none"
    """No rule applies: TS outside the detection region, range not closing, or CPA safe."""


def _check_float(name: str, value: float, *, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) and not (name in ("dcpa_max", "tcpa_max") and v == math.inf):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    if positive and not v > 0.0:
        raise ParameterError(f"{name} must be > 0, got {value!r}")
    return v


@dataclass(frozen=True)
class ColregsParams(Params):
    """Parameters of the encounter classification and the past-and-clear test.

    Parameters
    ----------
    head_on_half_width : float, default pi/8 (22.5 deg)  [rad]
        Half-width of the head-on sector, for both the relative bearing of the TS and the
        deviation of the relative heading from reciprocal (4.2.5: "a HO scenario is considered
        if the TS is approaching the fore of the OS at an angle less than 22.5 deg = pi/8",
        after Tam and Bucknall 2010). Must lie in (0, pi/2).
    overtaking_bearing : float, default 5 pi/8 (112.5 deg)  [rad]
        A vessel is overtaking when it bears more than this from the other's bow, i.e. it comes
        up "from a direction larger than 22.5 deg abaft" the beam (Rule 13, 2.1). Must lie in
        (head_on_half_width, pi).
    detection_radius : float, default 20.0  [m]
        Radius r_d of the detection region R_d (Table 6.4.1). Beyond it nothing is classified.
    clear_range : float, default 4 L = 4.42  [m]
        Past and clear: a held rule is released once one ship has crossed the other's beam
        since the rule began, the range is opening and larger than this. After a release the
        TS re-engages only on a new risk closer than ``rearm_distance``. (cse1.systems.compliance ends an encounter at
        max(4 L, safe distance), and the runner sets this to that, so that the planner lets go
        of a rule when the evaluator ends the encounter.) Must be < detection_radius.
    rearm_distance : float, default 2 L = 2.21  [m]
        After a release, a new rule needs a CPA closer than this: the safe distance (the runner
        sets the scenario's), as in cse1.systems.compliance.
    dcpa_max : float, default 10 L = 11.05  [m]
        Risk of collision: a closing TS gets a rule only if its predicted distance at the
        closest point of approach (straight-line motion) is below this, ...
    tcpa_max : float, default 180.0  [s]
        ... within this time. Both as in :class:`cse1.systems.compliance.ComplianceParams`, so that the
        planner takes up a rule at the moment the evaluator sees the risk. ``inf`` for both
        gives the thesis' behaviour, where every closing TS in R_d gets a rule (6.4.2: "in any
        situation where the OS detects a moving object but is not obliged to take action, the
        encounter type is here classified as SO").
    head_on_doubt : float, default radians(2.5)  [rad]
        Rule 14(c): "when a vessel is in any doubt as to whether such a situation exists she
        shall assume that it does exist": the head-on sector (bearing and reciprocal course)
        is widened by this when classifying. 0 gives the thesis' sector.
    """

    head_on_half_width: float = math.pi / 8
    overtaking_bearing: float = 5 * math.pi / 8
    detection_radius: float = 20.0
    clear_range: float = 4 * HULL_LENGTH
    rearm_distance: float = 2 * HULL_LENGTH
    dcpa_max: float = 10 * HULL_LENGTH
    tcpa_max: float = 180.0
    head_on_doubt: float = math.radians(2.5)

    def __post_init__(self) -> None:
        hw = _check_float("head_on_half_width", self.head_on_half_width, positive=True)
        ot = _check_float("overtaking_bearing", self.overtaking_bearing, positive=True)
        rd = _check_float("detection_radius", self.detection_radius, positive=True)
        rc = _check_float("clear_range", self.clear_range, positive=True)
        ra = _check_float("rearm_distance", self.rearm_distance, positive=True)
        dc = _check_float("dcpa_max", self.dcpa_max, positive=True)
        tc = _check_float("tcpa_max", self.tcpa_max, positive=True)
        hd = _check_float("head_on_doubt", self.head_on_doubt)
        if hd < 0.0 or hw + hd >= math.pi / 2:
            raise ParameterError(f"head_on_doubt must be >= 0 with head_on_half_width + head_on_doubt < pi/2, got {hd!r}")
        if not hw < math.pi / 2:
            raise ParameterError(f"head_on_half_width must be < pi/2 rad, got {hw!r}")
        if not hw < ot < math.pi:
            raise ParameterError(
                f"overtaking_bearing must lie in (head_on_half_width={hw!r}, pi) rad, got {ot!r}"
            )
        if not rc < rd:
            raise ParameterError(f"clear_range must be < detection_radius={rd!r} m, got {rc!r}")
        for name, v in (
            ("head_on_half_width", hw),
            ("overtaking_bearing", ot),
            ("detection_radius", rd),
            ("clear_range", rc),
            ("rearm_distance", ra),
            ("dcpa_max", dc),
            ("tcpa_max", tc),
            ("head_on_doubt", hd),
        ):
            object.__setattr__(self, name, v)


@dataclass(frozen=True)
class Geometry:
    """Relative geometry of a TS seen from the OS (all angles wrapped to [-pi, pi)).

    Attributes
    ----------
    range : float  [m]       distance |Delta p| between the ships
    range_rate : float  [m/s]  d|Delta p|/dt (< 0: closing)
    beta : float  [rad]       relative bearing of the TS from the OS (from the OS bow, + starboard)
    alpha : float  [rad]      relative bearing of the OS from the TS (from the TS bow, + starboard)
    psi_rel : float  [rad]    relative heading psi_2 - psi_1 (4.2.19)
    dcpa : float  [m]         distance at the closest point of approach (straight lines)
    tcpa : float  [s]         time to the CPA (<= 0: CPA already passed)
    """

    range: float
    range_rate: float
    beta: float
    alpha: float
    psi_rel: float
    dcpa: float
    tcpa: float


def geometry(os_pose: ArrayLike, os_velocity: ArrayLike, ts_pose: ArrayLike,
             ts_velocity: ArrayLike) -> Geometry:
    """Relative geometry of the TS with respect to the OS.

    Parameters
    ----------
    os_pose, ts_pose : array_like, shape (3,)
        ``(x, y, psi)`` [m, m, rad] of the OS and the TS in {n}.
    os_velocity, ts_velocity : array_like, shape (2,)
        NE-frame velocities ``(x_dot, y_dot)`` [m/s].

    Returns
    -------
    Geometry
        With Delta p = p_2 - p_1 and Delta v = v_2 - v_1: range |Delta p|, range rate
        Delta p . Delta v / |Delta p|, the bearings (see ``docs/colregs.md``), psi_rel (4.2.19),
        tcpa = -Delta p . Delta v / |Delta v|^2 and dcpa = |Delta p + tcpa Delta v| (tcpa = 0,
        dcpa = range when Delta v = 0).

    Raises
    ------
    ShapeError, NonFiniteError
        On a malformed or non-finite argument.
    ParameterError
        If the two positions coincide (the bearings are undefined).
    """
    p1 = checks.array(os_pose, (3,), "os_pose")
    v1 = checks.array(os_velocity, (2,), "os_velocity")
    p2 = checks.array(ts_pose, (3,), "ts_pose")
    v2 = checks.array(ts_velocity, (2,), "ts_velocity")
    dp = p2[:2] - p1[:2]
    dv = v2 - v1
    rng = float(math.hypot(dp[0], dp[1]))
    if rng == 0.0:
        raise ParameterError(
            f"ts_pose {p2.tolist()!r} is at the position of os_pose {p1.tolist()!r}: "
            "the bearings are undefined"
        )
    los = math.atan2(dp[1], dp[0])
    beta = float(wrap_angle(los - p1[2]))
    alpha = float(wrap_angle(los + math.pi - p2[2]))
    psi_rel = float(wrap_angle(p2[2] - p1[2]))
    dot = float(dp @ dv)
    dv2 = float(dv @ dv)
    tcpa = -dot / dv2 if dv2 > 0.0 else 0.0
    dcpa = float(np.hypot(*(dp + max(tcpa, 0.0) * dv)))
    return Geometry(rng, dot / rng, beta, alpha, psi_rel, dcpa, tcpa)


def classify(
    os_pose: ArrayLike, os_velocity: ArrayLike, ts_pose: ArrayLike, ts_velocity: ArrayLike,
    params: ColregsParams = ColregsParams()
) -> Encounter:
    """Encounter type of the OS with respect to the TS (Rules 13-15, 17; 4.2.5, Fig. 4.2.5).

    A pure function of the current geometry (no memory; see :class:`EncounterTracker`).

    Parameters
    ----------
    os_pose, ts_pose : array_like, shape (3,)
        ``(x, y, psi)`` [m, m, rad] in {n} (x North, y East, psi from North towards East).
    os_velocity, ts_velocity : array_like, shape (2,)
        NE-frame velocities ``(x_dot, y_dot)`` [m/s].
    params : ColregsParams
        Sectors and distances. With h = ``head_on_half_width`` + ``head_on_doubt``
        (22.5 + 2.5 deg) and o = ``overtaking_bearing`` (112.5 deg).

    Returns
    -------
    Encounter
        The first row of this table that matches (beta, alpha, psi_rel as in the module
        docstring, all in [-pi, pi); d the range, d_dot the range rate; intervals state
        exactly which side owns each border):

        ====  ===============================================  ===========================
        #     condition                                        result
        ====  ===============================================  ===========================
        1     d > r_d  (d = r_d is inside R_d)                 NONE (not detected)
        2     d_dot >= 0  (not closing)                        NONE (receding / parallel)
        3     dcpa >= dcpa_max or tcpa > tcpa_max              NONE (no risk of collision)
        4     alpha in [-pi, -o)   (|alpha| > o, port)         OVERTAKING_PORT (Rule 13)
        5     alpha in (o, pi)     (|alpha| > o, starboard)    OVERTAKING_STARBOARD (Rule 13)
        6     |beta| > o           (TS overtaking the OS)      STAND_ON (Rules 13, 17)
        7     |beta| < h  and  |wrap(psi_rel - pi)| < h        HEAD_ON (Rule 14)
        8     beta in [0, o]       (starboard, incl. dead      GIVE_WAY (Rule 15)
              ahead)
        9     beta in [-o, 0)      (port)                      STAND_ON (Rules 15, 17)
        ====  ===============================================  ===========================

        Rule 13 (rows 4-5) is checked first: it applies "notwithstanding" Rules 14-15, so an OS
        coming up from more than 22.5 deg abaft the TS's beam is overtaking whatever its
        heading. alpha = -pi (the OS dead astern of the TS) is OT_p by the [-pi, pi) wrap.
        The HO borders (|beta| = h or |psi_rel - pi| = h exactly) belong to crossing (the
        thesis says "less than 22.5 deg"); |alpha| = o and |beta| = o exactly are not
        overtaking ("more than 22.5 deg abaft the beam"). beta = 0 (dead ahead, not head-on)
        is GIVE_WAY: the cautious choice, as the OS cannot stand on a vessel it is heading at.

    Raises
    ------
    ShapeError, NonFiniteError
        On a malformed or non-finite pose or velocity.
    ParameterError
        If the two positions coincide, or ``params`` is not a :class:`ColregsParams`.
    """
    if not isinstance(params, ColregsParams):
        raise ParameterError(f"params must be a ColregsParams, got {params!r}")
    g = geometry(os_pose, os_velocity, ts_pose, ts_velocity)
    return _classify_geometry(g, params)


def _classify_geometry(g: Geometry, p: ColregsParams, dcpa_max: float | None = None) -> Encounter:
    h, o = p.head_on_half_width + p.head_on_doubt, p.overtaking_bearing
    limit = p.dcpa_max if dcpa_max is None else dcpa_max
    if g.range > p.detection_radius or g.range_rate >= 0.0 or g.dcpa >= limit or g.tcpa > p.tcpa_max:
        return Encounter.NONE
    if g.alpha < -o:
        return Encounter.OVERTAKING_PORT
    if g.alpha > o:
        return Encounter.OVERTAKING_STARBOARD
    if abs(g.beta) > o:
        return Encounter.STAND_ON
    if abs(g.beta) < h and abs(float(wrap_angle(g.psi_rel - math.pi))) < h:
        return Encounter.HEAD_ON
    if g.beta >= 0.0:
        return Encounter.GIVE_WAY
    return Encounter.STAND_ON


def beam_offsets(os_pose: ArrayLike, ts_pose: ArrayLike, heading_os: float) -> tuple[float, float]:
    """The two beam tests of past and clear [m]: the OS's position along the TS's heading (> 0:
    ahead of the TS's beam) and the TS's along ``heading_os`` [rad] (> 0: ahead of the OS's
    beam, taken at that heading so that the OS's own turns cannot flip it). A sign that changes
    since an onset means one ship has passed the other's beam."""
    dx, dy = float(ts_pose[0]) - float(os_pose[0]), float(ts_pose[1]) - float(os_pose[1])
    return (_in_ts_frame(os_pose, ts_pose)[0], dx * math.cos(heading_os) + dy * math.sin(heading_os))


def _in_ts_frame(os_xy, ts_pose) -> tuple[float, float]:
    """The OS position in the TS frame {t} [m]: along the TS heading (> 0 ahead of its beam) and
    across it (> 0 on its starboard side)."""
    ex, ey = float(os_xy[0]) - float(ts_pose[0]), float(os_xy[1]) - float(ts_pose[1])
    c, s = math.cos(float(ts_pose[2])), math.sin(float(ts_pose[2]))
    return ex * c + ey * s, -s * ex + c * ey


class EncounterTracker:
    """The active rule with respect to one TS, held until past and clear (4.2.5).

    A small state machine after Eriksen, Bitar, et al. (2020, ch. 4.2.1), which the thesis
    proposes and leaves to future work. ``NONE`` is the safe state; every transition between
    rules goes through it:

    * In ``NONE``: the state becomes :func:`classify` of the current geometry.
    * In a rule: the rule is kept, whatever the bearings do ("regardless of any subsequent
      changes in bearing", Rule 13; 4.2.5), until the TS is past and clear, or has left R_d
      (d > ``detection_radius``). Past and clear: one ship has crossed the other's beam since
      the rule began — the OS the TS's beam line, or the TS the beam line of the OS *at the
      heading it had when the rule began*, so that the OS's own turns cannot fake it (a
      turning OS swings the bearing of a TS that has not moved past it) — and the range is
      opening (d_dot > 0) and larger than ``clear_range``; or the range is opening beyond
      ``dcpa_max`` (no risk of collision any more; not in an overtaking, which Rule 13(d) holds
      until past and clear). Then the state returns to ``NONE``, and
      the same update classifies afresh (so a TS already receding or out of range gives
      ``NONE``).
    * Released (past and clear, still inside R_d): a new rule needs a new risk of collision,
      a CPA ahead closer than ``rearm_distance``. Without this, an OS turning back onto its
      course just behind a TS it has passed would make the range close again and flip
      through rules at close range. Leaving R_d ends the release.

    One tracker per TS. Parameters are those of :class:`ColregsParams`.

    Attributes
    ----------
    state : Encounter
        The active rule (``NONE`` before the first update).
    released : bool
        A rule was released (past and clear) and the TS has not left R_d since.
    passed : bool
        One ship has crossed the other's beam since the rule began.
    onset : Geometry or None
        The geometry when the rule began; ``onset_heading`` the OS heading then [rad].
    renewed : int
        How often the held rule began anew: after the range had opened to within L/2 of
        ``dcpa_max`` (where the evaluator, sampling more often, may have ended the encounter), a
        new risk closer than ``rearm_distance`` came (a new onset; the planner's duties toward
        the TS start afresh).
    releases : int
        How many rules were let go while the TS was in R_d (past and clear, or the range
        opening beyond ``dcpa_max``).
    last_geometry : Geometry or None
        The geometry of the last update.
    """

    def __init__(self, params: ColregsParams = ColregsParams()) -> None:
        if not isinstance(params, ColregsParams):
            raise ParameterError(f"params must be a ColregsParams, got {params!r}")
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Back to the safe state ``NONE``."""
        self.state = Encounter.NONE
        self.released = False
        self.passed = False
        self.last_geometry: Geometry | None = None
        self.onset: Geometry | None = None
        self.onset_heading: float | None = None
        self.renewed = 0
        self.releases = 0
        self._opened = False
        self._signs = (0.0, 0.0)

    def _renew(self, g: Geometry, os_pose, ts_pose, opening: bool) -> None:
        """A held rule begins anew (a new onset) when, after the range had opened to within L/2 of
        ``dcpa_max``, a new risk closer than ``rearm_distance`` comes: the evaluator, sampling
        more often than the planner, may have ended the encounter there and begun another."""
        p = self.params
        if opening and g.range >= p.dcpa_max - HULL_LENGTH / 2:
            self._opened = True
        elif self._opened and 0.0 < g.tcpa <= p.tcpa_max and g.dcpa < p.rearm_distance:
            self._onset(g, os_pose, ts_pose)
            self.renewed += 1

    def _onset(self, g: Geometry, os_pose, ts_pose) -> None:
        self.onset, self.onset_heading, self.passed, self._opened = g, float(os_pose[2]), False, False
        along = beam_offsets(os_pose, ts_pose, self.onset_heading)
        self._signs = tuple(math.copysign(1.0, a) for a in along)

    @property
    def overtaking(self) -> bool:
        """The held rule is an overtaking, the OS's or the TS's (see :meth:`_overtaking`)."""
        return self._overtaking()

    def _overtaking(self) -> bool:
        """The held rule is an overtaking (either ship overtaking the other): Rule 13(d) holds it
        until past and clear, not only while the range closes."""
        if self.state in (Encounter.OVERTAKING_PORT, Encounter.OVERTAKING_STARBOARD):
            return True
        o = self.params.overtaking_bearing
        return self.state is Encounter.STAND_ON and self.onset is not None and abs(self.onset.beta) > o

    def update(self, os_pose: ArrayLike, os_vel: ArrayLike, ts_pose: ArrayLike,
               ts_vel: ArrayLike) -> Encounter:
        """Advance the state machine with the current geometry and return the active rule.

        Parameters
        ----------
        os_pose, ts_pose : array_like, shape (3,)
            ``(x, y, psi)`` [m, m, rad].
        os_vel, ts_vel : array_like, shape (2,)
            NE-frame velocities [m/s].

        Returns
        -------
        Encounter
            The rule now in force for the OS with respect to this TS.

        Raises
        ------
        ShapeError, NonFiniteError, ParameterError
            As :func:`classify`; the state is unchanged then.
        """
        g = geometry(os_pose, os_vel, ts_pose, ts_vel)
        p = self.params
        if g.range > p.detection_radius:
            self.released = False
        if self.state is not Encounter.NONE:
            along = beam_offsets(os_pose, ts_pose, self.onset_heading)
            flipped = any(math.copysign(1.0, a) != s for a, s in zip(along, self._signs))
            self.passed = self.passed or flipped
            opening = g.range_rate > 0.0
            beyond = opening and g.range >= p.dcpa_max and not self._overtaking()
            if (self.passed and opening and g.range > p.clear_range) or beyond or g.range > p.detection_radius:
                self.state = Encounter.NONE
                self.released = g.range <= p.detection_radius
                self.releases += self.released
            else:
                self._renew(g, os_pose, ts_pose, opening)
        if self.state is Encounter.NONE:
            # after a release only a new risk closer than the safe distance re-engages
            new = _classify_geometry(g, p, p.rearm_distance if self.released else None)
            if new is not Encounter.NONE:
                self._onset(g, os_pose, ts_pose)
            self.state = new
        self.last_geometry = g
        return self.state

    def take_side(self, os_pose: ArrayLike, ts_pose: ArrayLike, band: float) -> Encounter:
        """A held overtaking passes on the side the OS is on: OT_p becomes OT_s once the OS is
        more than ``band`` [m] to the TS's starboard of its track (and the mirror). Rule 13
        leaves the side to the overtaking vessel; an OS put on the other side (by a give-way
        action for another TS) would otherwise face a closed side that widens as it goes.
        The onset, and so the past-and-clear test, is kept. Returns the rule now held."""
        p1, p2 = checks.array(os_pose, (3,), "os_pose"), checks.array(ts_pose, (3,), "ts_pose")
        band = checks.non_negative(band, "band", "m")
        if self.state not in (Encounter.OVERTAKING_PORT, Encounter.OVERTAKING_STARBOARD):
            return self.state
        y_o = _in_ts_frame(p1, p2)[1]  # + starboard of the TS
        if self.state is Encounter.OVERTAKING_PORT and y_o > band:
            self.state = Encounter.OVERTAKING_STARBOARD
        elif self.state is Encounter.OVERTAKING_STARBOARD and y_o < -band:
            self.state = Encounter.OVERTAKING_PORT
        return self.state


# ============================================================================================
# Adaptive avoidance regions (4.2.5, eq. 4.2.20) and the trap fix
# ============================================================================================


@dataclass(frozen=True)
class RegionParams(Params):
    """Shape of the adaptive avoidance regions (4.2.5).

    The thesis describes the regions in words only ("in a HO situation, it will cover an area
    in front of the TS and be extended to its starboard side"; rectangles after Chiang and
    Tapia 2018; "adjusted according to the sensed velocity of the approaching TS and the
    distance between the two vessels relative to the OS body-fixed frame", (4.2.20); "shifted
    slightly ahead of the object" for OT) and gives no dimensions. These are cse1's choices,
    explained in ``docs/colregs.md``.

    Every region is a rectangle in the TS frame {t} (x_t along the TS heading, y_t to its
    starboard), ``x_t in [-c, c + l]``, ``y_t in [-c - s_p, c + s_s]``, around the TS disk
    with half-width ``c = r_ts + clearance`` and a forward extension ``l = U_ts t_ahead`` (the
    TS's progress while the OS gets there).

    Parameters
    ----------
    clearance_head_on : float, default 2 L = 2.21  [m]
        Rule 14. 6.4.2: "a safe distance of at least 2 times its ship length".
    clearance_give_way : float, default 5 L = 5.525  [m]
        Rule 15. 6.4.2: "a margin of 5 times the OS length".
    clearance_overtaking : float, default L = 1.105  [m]
        Rule 13 (not stated in the thesis; its OT_p passes "by a relatively small margin").
    side_extension : float, default 0.5  [-]
        HO: the blocked (starboard) side reaches ``c + max(side_extension * d, y_os + c)``
        from the TS (d the range, y_os the OS's lateral offset on that side, from (4.2.20)),
        so that the rule-breaking side is also the long way round. OT: ``c + max(d, y_os + c)``
        (the region starts at the TS's stern, so a wide blocked side never covers an OS
        coming up from astern).
    head_on_port_margin : float, default L = 1.105  [m]
        HO: the port side of the region (the side the OS passes on) is widened by this, so
        that the OS's alteration to starboard is "large enough to be readily apparent" (Rule
        8(b)): with the 2 L clearance alone an OS already 3 m off the TS's track kept its
        course and passed port to port without turning.
    horizon : float, default 60.0  [s]
        Longest look-ahead t_ahead for the forward extension.
    stand_on_act_time, stand_on_act_range : float, default 30.0 s, 10.0 m
        Rule 17(a)(ii): a stand-on OS keeps course and speed while the TS can still act; once
        the time to the CPA is below ``stand_on_act_time`` or the range below
        ``stand_on_act_range``, and the CPA is still closer than the safe distance + L + the TS
        radius, the OS acts (an apparent alteration to starboard, never to port for a vessel on
        its port side, 17(c); or a stop where that is safe). The same permission as
        :class:`cse1.systems.compliance.ComplianceParams` ``act_tcpa``, ``act_range``.
    core_clearance : float, default L / 2  [m]
        Radius added to the TS disk for its *core*: cells an escape corridor never crosses.
    escape : bool, default True
        The trap fix (module docs): no region covers the cells the OS is in, and if the OS is
        inside a region an escape corridor of cells to free water, away from the TS and never
        through its core, is cut out of it. ``False`` gives the thesis' behaviour (the OS can
        be trapped, Fig. 6.4.10).
    rasterise : {"centre", "overlap"}, default "centre"
        Which cells a region blocks: those whose centre lies in it (the thesis: "nodes located
        within the avoidance region are classified as obstacles"), or every cell it overlaps
        (more conservative; on 3 m cells it can wall a vessel into a corner).
    """

    clearance_head_on: float = 2 * HULL_LENGTH
    clearance_give_way: float = 5 * HULL_LENGTH
    clearance_overtaking: float = HULL_LENGTH
    side_extension: float = 0.5
    head_on_port_margin: float = HULL_LENGTH
    horizon: float = 60.0
    stand_on_act_time: float = 30.0
    stand_on_act_range: float = 10.0
    core_clearance: float = HULL_LENGTH / 2
    escape: bool = True
    rasterise: str = "centre"

    def __post_init__(self) -> None:
        for name in ("clearance_head_on", "clearance_give_way", "clearance_overtaking", "core_clearance"):
            object.__setattr__(self, name, checks.non_negative(getattr(self, name), f"RegionParams.{name}", "m"))
        object.__setattr__(self, "head_on_port_margin",
                           checks.non_negative(self.head_on_port_margin, "RegionParams.head_on_port_margin", "m"))
        object.__setattr__(self, "side_extension",
                           checks.non_negative(self.side_extension, "RegionParams.side_extension", "-"))
        object.__setattr__(self, "horizon", checks.non_negative(self.horizon, "RegionParams.horizon", "s"))
        object.__setattr__(self, "stand_on_act_time",
                           checks.non_negative(self.stand_on_act_time, "RegionParams.stand_on_act_time", "s"))
        object.__setattr__(self, "stand_on_act_range",
                           checks.non_negative(self.stand_on_act_range, "RegionParams.stand_on_act_range", "m"))
        if not isinstance(self.escape, bool):
            raise ParameterError(f"RegionParams.escape must be True or False, got {self.escape!r}")
        if self.rasterise not in ("centre", "overlap"):
            raise ParameterError(f"RegionParams.rasterise must be 'centre' or 'overlap', got {self.rasterise!r}")

    def clearance(self, rule: Encounter) -> float:
        """The clearance [m] of a rule's region (0 for rules without a region)."""
        if rule is Encounter.HEAD_ON:
            return self.clearance_head_on
        if rule is Encounter.GIVE_WAY:
            return self.clearance_give_way
        if rule in (Encounter.OVERTAKING_PORT, Encounter.OVERTAKING_STARBOARD):
            return self.clearance_overtaking
        return 0.0


@dataclass(frozen=True)
class AvoidanceRegion:
    """A rectangular avoidance region in the frame {t} of one TS (4.2.5).

    Attributes
    ----------
    rule : Encounter
        The rule it enforces.
    ts_pose : (x, y, psi)
        The TS pose in {n} [m, m, rad]; {t} has its origin at the TS centre, x_t along psi,
        y_t to the TS's starboard.
    x_aft, x_fore : float  [m]
        Extent along x_t (x_aft < 0 < x_fore).
    y_port, y_stbd : float  [m]
        Extent along y_t (y_port < 0 < y_stbd).
    """

    rule: Encounter
    ts_pose: tuple[float, float, float]
    x_aft: float
    x_fore: float
    y_port: float
    y_stbd: float

    def to_ts_frame(self, points: ArrayLike) -> np.ndarray:
        """NE points (n, 2) [m] in {t} (x_t forward, y_t starboard of the TS)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        x0, y0, psi = self.ts_pose
        c, s = math.cos(psi), math.sin(psi)
        d = p - (x0, y0)
        return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])

    def corners(self) -> np.ndarray:
        """The four corners in {n}, (4, 2) [m]: aft-port, fore-port, fore-starboard, aft-starboard
        (clockwise on a North-up, East-right chart)."""
        x0, y0, psi = self.ts_pose
        c, s = math.cos(psi), math.sin(psi)
        loc = np.array([[self.x_aft, self.y_port], [self.x_fore, self.y_port],
                        [self.x_fore, self.y_stbd], [self.x_aft, self.y_stbd]])
        return np.column_stack([x0 + c * loc[:, 0] - s * loc[:, 1], y0 + s * loc[:, 0] + c * loc[:, 1]])

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether NE points (n, 2) [m] lie in the closed rectangle (bool array (n,))."""
        q = self.to_ts_frame(points)
        return ((q[:, 0] >= self.x_aft) & (q[:, 0] <= self.x_fore)
                & (q[:, 1] >= self.y_port) & (q[:, 1] <= self.y_stbd))

    def cells(self, shape: tuple[int, int], cell: tuple[float, float],
              rasterise: Literal["centre", "overlap"] = "centre") -> np.ndarray:
        """Grid cells (``grid[i, j]`` centred at ((i+1/2) dX, (j+1/2) dY)) the region blocks.

        ``rasterise="centre"``: the cells whose centre lies in the closed rectangle (the
        thesis' "nodes located within the avoidance region"). ``"overlap"``: the cells that
        share an area with it (separating axis test; touching along an edge or at a corner
        does not count), more conservative.
        """
        if rasterise == "overlap":
            return rectangle_cells(self.corners(), shape, cell)
        if rasterise != "centre":
            raise ParameterError(f"rasterise must be 'centre' or 'overlap', got {rasterise!r}")
        nx, ny = int(shape[0]), int(shape[1])
        cx, cy = np.meshgrid((np.arange(nx) + 0.5) * cell[0], (np.arange(ny) + 0.5) * cell[1], indexing="ij")
        return self.contains(np.column_stack([cx.ravel(), cy.ravel()])).reshape(nx, ny)


def rectangle_cells(corners: ArrayLike, shape: tuple[int, int], cell: tuple[float, float]) -> np.ndarray:
    """Cells of an (nx, ny) grid whose area overlaps the rectangle ``corners`` (4, 2), in order.

    Only rectangles: the test uses the directions of the first two edges as the separating
    axes, which covers a general quadrilateral only when opposite edges are parallel and
    adjacent ones perpendicular.

    Separating axis test, vectorised over all cells: the rectangle and a cell are disjoint iff
    their projections are disjoint on one of the four axes (x, y and the rectangle's two edge
    directions). Overlap must be positive (> 1e-9 m) on every axis.
    """
    P = np.asarray(corners, dtype=float).reshape(4, 2)
    nx, ny = int(shape[0]), int(shape[1])
    dX, dY = float(cell[0]), float(cell[1])
    eps = 1e-9
    x_lo = np.arange(nx)[:, None] * dX + np.zeros((1, ny))
    y_lo = np.zeros((nx, 1)) + np.arange(ny)[None, :] * dY
    x_hi, y_hi = x_lo + dX, y_lo + dY
    hit = (x_hi > P[:, 0].min() + eps) & (x_lo < P[:, 0].max() - eps)
    hit &= (y_hi > P[:, 1].min() + eps) & (y_lo < P[:, 1].max() - eps)
    cell_corners = np.stack([np.stack([x_lo, y_lo], -1), np.stack([x_hi, y_lo], -1),
                             np.stack([x_hi, y_hi], -1), np.stack([x_lo, y_hi], -1)], axis=-2)
    for k in (0, 1):
        edge = P[k + 1] - P[k]
        n = np.hypot(*edge)
        if n == 0.0:
            continue
        a = edge / n
        proj_r = P @ a
        proj_c = cell_corners @ a
        hit &= (proj_c.max(-1) > proj_r.min() + eps) & (proj_c.min(-1) < proj_r.max() - eps)
    return hit


def avoidance_region(
    rule: Encounter,
    os_pose: ArrayLike,
    os_speed: float,
    ts_pose: ArrayLike,
    ts_speed: float,
    ts_radius: float,
    params: RegionParams = RegionParams(),
    *,
    distance: float | None = None,
) -> AvoidanceRegion | None:
    """The adaptive avoidance region a rule demands (4.2.5), or None (SO, NONE).

    Parameters
    ----------
    rule : Encounter
        The active rule of the OS with respect to this TS.
    os_pose, ts_pose : (x, y, psi)
        Poses in {n} [m, m, rad].
    os_speed : float
        OS speed U [m/s] (the planned cruise speed, > 0).
    ts_speed, ts_radius : float
        TS speed [m/s] (>= 0) and disk radius [m] (> 0).
    params : RegionParams
    distance : float, optional
        The distance d [m] that sizes the region; default |Delta p| of the poses. A smaller d
        gives the region the OS will meet when closer (the planner's overtaking goal, docs/colregs.md).

    Returns
    -------
    AvoidanceRegion or None
        With d = |Delta p| = |Delta p_1| (4.2.20) unless ``distance`` is given, c = r_ts + clearance(rule), the OS position
        (x_o, y_o) in {t}:

        ======  ===================================  ==========================================
        rule    forward extension l = U_ts t_ahead   blocked side
        ======  ===================================  ==========================================
        HO      t_ahead = d / (U + U_ts) (meeting)   starboard: y_stbd = c + max(k d, y_o + c);
                                                     port: y_port = -c - head_on_port_margin
        GW      t_ahead = d / U, and l >= d + c       none (the OS must pass astern)
        OTp     t_ahead = d / (U - U_ts)             starboard: y_stbd = c + max(d, y_o + c)
        OTs     t_ahead = d / (U - U_ts)             port: y_port = -c - max(d, -y_o + c)
        ======  ===================================  ==========================================

        t_ahead is capped at ``horizon`` (and is the cap when U <= U_ts); k = ``side_extension``.
        The aft edge is x_t = -c, except for OT (the OS comes from astern and passes
        alongside): x_t = -(r_ts + ``core_clearance``).
        The blocked side of HO and OT_p is the TS's starboard side, so the OS passes along the
        TS's port side (port to port in HO, Rule 14; OT_p as in :class:`Encounter`); OT_s
        mirrors it. In GW the region covers the TS and its track ahead, so the short way
        round is astern (Rule 15). SO and NONE have no region: a stand-on OS keeps its course
        (the planner decides when it must act, Rule 17).
    """
    if not isinstance(rule, Encounter):
        raise ParameterError(f"rule must be an Encounter, got {rule!r}")
    if not isinstance(params, RegionParams):
        raise ParameterError(f"params must be a RegionParams, got {params!r}")
    p1 = checks.array(os_pose, (3,), "os_pose")
    p2 = checks.array(ts_pose, (3,), "ts_pose")
    U = checks.positive(os_speed, "os_speed", "m/s")
    Uts = checks.non_negative(ts_speed, "ts_speed", "m/s")
    r_ts = checks.positive(ts_radius, "ts_radius", "m")
    if rule in (Encounter.NONE, Encounter.STAND_ON):
        return None
    dp = p2[:2] - p1[:2]
    d = float(math.hypot(dp[0], dp[1]))  # = |Delta p_1| = |R(psi_1)^T Delta p| (4.2.20)
    if distance is not None:
        d = checks.non_negative(distance, "distance", "m")
    c = r_ts + params.clearance(rule)
    if rule is Encounter.HEAD_ON:
        closing = U + Uts
    elif rule is Encounter.GIVE_WAY:
        closing = U
    else:
        closing = U - Uts
    t_ahead = params.horizon if closing <= 0 else min(d / closing, params.horizon)
    fore = c + Uts * t_ahead
    if rule is Encounter.GIVE_WAY:
        # the track ahead is closed at least as far as the OS is away, so that crossing ahead
        # of the TS is never the short way round (Rule 15)
        fore = max(fore, d + 2 * c)
    y_o = _in_ts_frame(p1, p2)[1]  # OS lateral offset in {t} (+ starboard of the TS)
    y_port, y_stbd = -c, c
    k = params.side_extension
    if rule is Encounter.HEAD_ON:
        y_stbd = c + max(k * d, y_o + c)
        y_port = -c - params.head_on_port_margin
    elif rule is Encounter.OVERTAKING_PORT:
        y_stbd = c + max(d, y_o + c)
    elif rule is Encounter.OVERTAKING_STARBOARD:
        y_port = -c - max(d, -y_o + c)
    # overtaking: the OS comes from astern and passes alongside, so the region starts at the
    # TS's stern (its disk plus the core clearance), not a full clearance behind it
    aft = -(r_ts + params.core_clearance) if rule in (Encounter.OVERTAKING_PORT, Encounter.OVERTAKING_STARBOARD) else -c
    return AvoidanceRegion(rule, (float(p2[0]), float(p2[1]), float(p2[2])), aft, fore, y_port, y_stbd)


def disk_cells(centre: ArrayLike, radius: float, shape: tuple[int, int],
               cell: tuple[float, float]) -> np.ndarray:
    """Cells whose closed rectangle meets the closed disk (centre [m], radius [m])."""
    cx, cy = float(centre[0]), float(centre[1])
    nx, ny = int(shape[0]), int(shape[1])
    dX, dY = float(cell[0]), float(cell[1])
    xs = np.arange(nx) * dX
    ys = np.arange(ny) * dY
    qx = np.clip(cx, xs, xs + dX)[:, None]
    qy = np.clip(cy, ys, ys + dY)[None, :]
    return (qx - cx) ** 2 + (qy - cy) ** 2 <= radius**2


def point_cells(point: ArrayLike, shape: tuple[int, int], cell: tuple[float, float],
                tol: float = 1e-9) -> np.ndarray:
    """Cells whose closed rectangle contains the point (1, 2 or 4 cells; none if outside)."""
    return disk_cells(point, tol, shape, cell)


def escape_corridor(
    blocked: np.ndarray,
    forbidden: np.ndarray,
    start_cells: np.ndarray,
    away_from: ArrayLike,
    cell: tuple[float, float],
) -> np.ndarray | None:
    """Cells to cut out of avoidance regions so the OS can leave them (the trap fix).

    A breadth-first search over 4-connected cells from the OS's cells through ``blocked``
    cells that are not ``forbidden`` (static obstacles, TS cores), until a cell that is not
    blocked is reached. Among the shortest corridors it prefers cells far from ``away_from``
    (the TS position [m]): neighbours are visited farthest first.

    Parameters
    ----------
    blocked : (nx, ny) bool
        Region cells (the cells the corridor may cross).
    forbidden : (nx, ny) bool
        Cells it must not cross (and cannot end in).
    start_cells : (nx, ny) bool
        The cells the OS is in.
    away_from : (x, y)
        Point the corridor should lead away from [m].
    cell : (dX, dY)

    Returns
    -------
    (nx, ny) bool or None
        The corridor (start cells included, the free cell reached excluded), or None if free
        water cannot be reached without crossing a forbidden cell.
    """
    nx, ny = blocked.shape
    centres_x = (np.arange(nx) + 0.5) * cell[0]
    centres_y = (np.arange(ny) + 0.5) * cell[1]
    ax, ay = float(away_from[0]), float(away_from[1])
    parent: dict[tuple[int, int], tuple[int, int] | None] = {}
    frontier = []
    for i, j in np.argwhere(start_cells):
        key = (int(i), int(j))
        parent[key] = None
        frontier.append(key)
    # start cells farthest from the TS first (the OS on a cell edge is in two or four cells)
    frontier.sort(key=lambda ab: -((centres_x[ab[0]] - ax) ** 2 + (centres_y[ab[1]] - ay) ** 2))
    if not frontier:
        return None
    # a start cell that is already free: nothing to cut
    for key in frontier:
        if not blocked[key] and not forbidden[key]:
            return np.zeros_like(blocked)
    while frontier:
        nxt = []
        for i, j in frontier:
            nbrs = [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)]
            nbrs = [(a, b) for a, b in nbrs if 0 <= a < nx and 0 <= b < ny and (a, b) not in parent]
            nbrs.sort(key=lambda ab: -((centres_x[ab[0]] - ax) ** 2 + (centres_y[ab[1]] - ay) ** 2))
            for a, b in nbrs:
                if forbidden[a, b]:
                    continue
                parent[(a, b)] = (i, j)
                if not blocked[a, b]:
                    out = np.zeros_like(blocked)
                    node = parent[(a, b)]
                    while node is not None:
                        out[node] = True
                        node = parent[node]
                    return out
                nxt.append((a, b))
        frontier = nxt
    return None
