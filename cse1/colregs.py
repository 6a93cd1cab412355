"""COLREGs encounter classification (thesis 2.1, Rules 13-15 and 17; 4.2.5).

Given the poses and velocities of the ownship (OS) and one target ship (TS), :func:`classify`
tells which rule of the road applies to the OS, following the geometric interpretation scheme
of Tam and Bucknall (2010) as the thesis adopts it (4.2.5, Fig. 4.2.5): the encounter type is
read off the relative heading (4.2.19) and the relative bearings of the two ships.
:class:`EncounterTracker` holds a rule once it applies until the TS is past and clear
(4.2.5, last paragraph; the "safe state" machine of Eriksen, Bitar, et al. 2020, ch. 4.2.1).

Conventions
-----------
* {n}: x North, y East [m]; heading ``psi`` from North towards East [rad].
* A pose is ``(x, y, psi)`` [m, m, rad]; a velocity is the NE-frame velocity ``(x_dot, y_dot)``
  [m/s] (not body-frame), used for the range rate only.
* Relative bearing of B seen from A: the direction of the line of sight A -> B measured from
  A's bow, positive to starboard, wrapped to [-pi, pi) [rad]::

      beta_AB = wrap(atan2(y_B - y_A, x_B - x_A) - psi_A)

  ``beta`` is the bearing of the TS from the OS, ``alpha`` the bearing of the OS from the TS.
* Relative heading (4.2.19): ``psi_rel = wrap(psi_2 - psi_1)``, psi_1 the OS heading,
  psi_2 the TS heading.

Overtaking on port / starboard
------------------------------
OT_p / OT_s name the side on which the OS (the overtaking vessel) passes the TS, i.e. the
turn it makes (6.4.2: the initial conditions (9, 36, -pi/5) and (8, 36, -pi/8) "incite port and
starboard turns, respectively"; Fig. 2.1.3 (b)):

* ``OVERTAKING_PORT`` (OT_p): the OS comes up on the TS's *port* quarter (alpha < 0); it passes
  along the TS's port side, turning to port, leaving the TS on its own starboard side.
* ``OVERTAKING_STARBOARD`` (OT_s): the OS comes up on the TS's *starboard* quarter
  (alpha > 0); it passes along the TS's starboard side, turning to starboard, leaving the TS on
  its own port side.

In both thesis OT scenarios the TS is fine on the OS's starboard bow (beta = +14 deg and
+10 deg); only the side of the TS's stern the OS is on (alpha = -175 deg and +168 deg)
separates them, which is why the split is on alpha.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from .errors import NonFiniteError, ParameterError, ShapeError
from .frames import wrap_angle
from .vessel import LENGTH

__all__ = [
    "ColregsParams",
    "Encounter",
    "EncounterTracker",
    "Geometry",
    "classify",
    "geometry",
]

HULL_LENGTH = LENGTH  # Table 6.2.1a (cse1.vessel)
"""Length over all of CSEI [m] (the value used in cse1.hybrid_astar and cse1.plots)."""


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
    if not math.isfinite(v) and not (name == "dcpa_max" and v == math.inf):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    if positive and not v > 0.0:
        raise ParameterError(f"{name} must be > 0, got {value!r}")
    return v


@dataclass(frozen=True)
class ColregsParams:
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
    clear_range : float, default 2 * 1.105 = 2.21  [m]
        Past-and-clear distance: a held rule is released once the range is opening and larger
        than this. Default: the smallest safe distance of 6.4.2 (HO: "at least 2 times its ship
        length"), with the CSEI length 1.105 m. Must be < detection_radius.
    dcpa_max : float, default inf  [m]
        Risk-of-collision filter: a closing TS whose predicted distance at the closest point
        of approach (straight-line motion) exceeds this gets ``NONE``. The default keeps the
        thesis' behaviour, where every closing TS in R_d gets a rule (6.4.2: "in any situation
        where the OS detects a moving object but is not obliged to take action, the encounter
        type is here classified as SO").
    """

    head_on_half_width: float = math.pi / 8
    overtaking_bearing: float = 5 * math.pi / 8
    detection_radius: float = 20.0
    clear_range: float = 2 * HULL_LENGTH
    dcpa_max: float = math.inf

    def __post_init__(self) -> None:
        hw = _check_float("head_on_half_width", self.head_on_half_width, positive=True)
        ot = _check_float("overtaking_bearing", self.overtaking_bearing, positive=True)
        rd = _check_float("detection_radius", self.detection_radius, positive=True)
        rc = _check_float("clear_range", self.clear_range, positive=True)
        dc = _check_float("dcpa_max", self.dcpa_max, positive=True)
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
            ("dcpa_max", dc),
        ):
            object.__setattr__(self, name, v)


def _vector(name: str, value, n: int) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be {n} numbers, got {value!r}") from None
    if a.shape != (n,):
        raise ShapeError(f"{name} must have shape ({n},), got shape {a.shape}: {value!r}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    return a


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


def geometry(os_pose, os_velocity, ts_pose, ts_velocity) -> Geometry:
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
        Delta p . Delta v / |Delta p|, the bearings (see the module docstring), psi_rel (4.2.19),
        tcpa = -Delta p . Delta v / |Delta v|^2 and dcpa = |Delta p + tcpa Delta v| (tcpa = 0,
        dcpa = range when Delta v = 0).

    Raises
    ------
    ShapeError, NonFiniteError
        On a malformed or non-finite argument.
    ParameterError
        If the two positions coincide (the bearings are undefined).
    """
    p1 = _vector("os_pose", os_pose, 3)
    v1 = _vector("os_velocity", os_velocity, 2)
    p2 = _vector("ts_pose", ts_pose, 3)
    v2 = _vector("ts_velocity", ts_velocity, 2)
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
    os_pose, os_velocity, ts_pose, ts_velocity, params: ColregsParams = ColregsParams()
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
        Sectors and distances. With h = ``head_on_half_width`` (22.5 deg) and
        o = ``overtaking_bearing`` (112.5 deg).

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
        3     dcpa > dcpa_max                                  NONE (no risk of collision)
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


def _classify_geometry(g: Geometry, p: ColregsParams) -> Encounter:
    h, o = p.head_on_half_width, p.overtaking_bearing
    if g.range > p.detection_radius or g.range_rate >= 0.0 or g.dcpa > p.dcpa_max:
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


class EncounterTracker:
    """The active rule with respect to one TS, held until past and clear (4.2.5).

    A small state machine after Eriksen, Bitar, et al. (2020, ch. 4.2.1), which the thesis
    proposes and leaves to future work. ``NONE`` is the safe state; every transition between
    rules goes through it:

    * In ``NONE``: the state becomes :func:`classify` of the current geometry.
    * In a rule: the rule is kept, whatever the bearings do ("regardless of any subsequent
      changes in bearing", Rule 13; 4.2.5), until the TS is past and clear, i.e. the range is
      opening (d_dot > 0) and larger than ``clear_range``, or the TS has left R_d
      (d > ``detection_radius``). Then the state returns to ``NONE``, and the same update
      classifies afresh (so a TS already receding or out of range gives ``NONE``).

    One tracker per TS. Parameters are those of :class:`ColregsParams`.

    Attributes
    ----------
    state : Encounter
        The active rule (``NONE`` before the first update).
    last_geometry : Geometry or None
        The geometry of the last update.
    """

    def __init__(self, params: ColregsParams = ColregsParams()) -> None:
        if not isinstance(params, ColregsParams):
            raise ParameterError(f"params must be a ColregsParams, got {params!r}")
        self.params = params
        self.state = Encounter.NONE
        self.last_geometry: Geometry | None = None

    def reset(self) -> None:
        """Back to the safe state ``NONE``."""
        self.state = Encounter.NONE
        self.last_geometry = None

    def update(self, os_pose, os_vel, ts_pose, ts_vel) -> Encounter:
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
        if self.state is not Encounter.NONE:
            past_and_clear = g.range_rate > 0.0 and g.range > p.clear_range
            if past_and_clear or g.range > p.detection_radius:
                self.state = Encounter.NONE
        if self.state is Encounter.NONE:
            self.state = _classify_geometry(g, p)
        self.last_geometry = g
        return self.state
