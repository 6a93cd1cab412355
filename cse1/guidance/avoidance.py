"""Course alterations by the rules: the give-way manoeuvre, the stand-on action, the MRM.

:func:`choose_manoeuvre` predicts, for a set of candidate alterations of course (and a stop),
the OS's track (a turn at its turn rate, then straight at its speed) against every TS on its
straight line, and picks the smallest alteration that is large enough to be readily apparent
(Rule 8(b)), keeps every TS beyond the target distance, keeps off static obstacles and honours
what the OS owes each TS (:class:`Duty`): pass port to port in a head-on encounter (Rule 14),
not cross ahead of a crossing or overtaken vessel (Rules 15, 13), not turn to port for a vessel
crossing from port while standing on (Rule 17(c)). When no candidate honours everything, the
duties are dropped in a documented order, safety last (``docs/colregs.md``, "Manoeuvres").

Public: :class:`Duty`, :data:`DUTIES`, :class:`ManoeuvreParams`, :class:`Manoeuvre`,
:func:`predict`, :func:`holds`, :func:`choose_manoeuvre`.
Frames: {n} x North, y East [m], heading from North towards East [rad]; + alteration = starboard.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import ParameterError
from cse1.physics.vessel import LENGTH

__all__ = ["DUTIES", "Duty", "ManoeuvreParams", "Manoeuvre", "predict", "holds", "choose_manoeuvre"]

#: What the OS owes one TS: give way in a head-on encounter / to a crossing vessel / when
#: overtaking; stand on for a vessel crossing from port (no port turn, 17(c)) / otherwise; none.
DUTIES = ("head-on", "crossing", "overtaking", "stand-on-port", "stand-on", "none")
_GIVE_WAY = ("head-on", "crossing", "overtaking")


@dataclass(frozen=True)
class Duty:
    """One TS as the manoeuvre sees it.

    Attributes
    ----------
    position : (x, y)  [m]
    velocity : (x_dot, y_dot)  [m/s]   over ground in {n}
    radius : float  [m]
    duty : str                          one of :data:`DUTIES`
    """

    position: tuple[float, float]
    velocity: tuple[float, float]
    radius: float
    duty: str

    def __post_init__(self) -> None:
        if self.duty not in DUTIES:
            raise ParameterError(f"Duty.duty must be one of {DUTIES}, got {self.duty!r}")


@dataclass(frozen=True)
class ManoeuvreParams(Params):
    """Parameters of :func:`choose_manoeuvre`.

    Parameters
    ----------
    alterations : tuple of float, default 35, 45, 60, 75, 90, 120, 150 deg  [rad]
        Candidate alterations of course (each to both sides; 180 deg once).
    min_alteration : float, default radians(35)  [rad]
        Rule 8(b): the smallest alteration that is readily apparent (30 deg, Woerner et al.
        2019; cse1.systems.compliance), with 5 deg for a heading loop that approaches its set point
        from one side; smaller ones are not candidates (a stop is the other apparent action).
    horizon : float, default 120.0  [s]
        How far ahead the tracks are predicted.
    step : float, default 1.0  [s]
        Prediction step.
    turn_radius : float, default 1.5 * 2.368  [m]
        Radius of the predicted turn (the kinematic vessel's 2.368 m, with margin for the
        slower turn of the hull on MuJoCo).
    stop_time : float, default 8.0  [s]
        Time constant of the predicted speed decay of a stop.
    obstacle_horizon : float, default 40.0  [s]
        How far ahead the track must keep off static obstacle cells.
    os_radius : float, default L / 2  [m]
    cross_ahead_range : float, default 20.0  [m]
        A crossing of a TS's track line closer ahead of it than this counts as crossing ahead.
    near_horizon : float, default 60.0  [s]
        The horizon of the bare safe distance (tiers 3 and 4 of :func:`choose_manoeuvre`).
    """

    alterations: tuple[float, ...] = tuple(math.radians(a) for a in (35, 45, 60, 75, 90, 120, 150))
    min_alteration: float = math.radians(35.0)
    horizon: float = 120.0
    step: float = 1.0
    turn_radius: float = 1.5 * 2.368
    stop_time: float = 8.0
    obstacle_horizon: float = 40.0
    os_radius: float = LENGTH / 2
    cross_ahead_range: float = 20.0
    near_horizon: float = 60.0

    def __post_init__(self) -> None:
        alts = tuple(checks.positive(a, "ManoeuvreParams.alterations[]", "rad") for a in self.alterations)
        if not alts or any(a >= math.pi for a in alts):
            raise ParameterError(f"ManoeuvreParams.alterations must be angles in (0, pi), got {self.alterations!r}")
        object.__setattr__(self, "alterations", alts)
        for name in ("min_alteration", "horizon", "step", "turn_radius", "stop_time", "obstacle_horizon",
                     "os_radius", "cross_ahead_range", "near_horizon"):
            object.__setattr__(self, name, checks.positive(getattr(self, name), f"ManoeuvreParams.{name}"))


@dataclass(frozen=True)
class Manoeuvre:
    """The chosen action.

    Attributes
    ----------
    alteration : float  [rad]   change of heading, + starboard (0 with ``stop``)
    heading : float  [rad]      the heading to steer
    stop : bool                 reduce speed to zero instead of altering course
    min_distance : tuple of float  [m]  predicted closest approach per TS
    tier : int                  0: everything honoured; higher: duties dropped (see
                                :func:`choose_manoeuvre`)
    reason : str
    """

    alteration: float
    heading: float
    stop: bool
    min_distance: tuple[float, ...]
    tier: int
    reason: str


def predict(pose: ArrayLike, speed: float, alteration: float, stop: bool, params: ManoeuvreParams,
            speed0: float | None = None) -> np.ndarray:
    """The OS's predicted positions (n, 2) [m] at t = 0, step, ..., horizon.

    From the speed ``speed0`` [m/s] (default ``speed``): a turn by ``alteration`` at the rate
    u / turn_radius while the speed goes to ``speed`` (time constant ``stop_time``), then
    straight; with ``stop`` the heading is kept and the speed decays as exp(-t / stop_time).
    """
    t = np.arange(0.0, params.horizon + 1e-9, params.step)
    x0, y0, psi0 = (float(v) for v in pose)
    u0 = speed if speed0 is None else max(float(speed0), 0.0)
    decay = np.exp(-t / params.stop_time)
    u = u0 * decay if stop else speed - (speed - u0) * decay
    if stop or alteration == 0.0:
        psi = np.full_like(t, psi0)
    else:
        rate = np.maximum(u, 0.05) / params.turn_radius
        turned = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
        psi = psi0 + math.copysign(1.0, alteration) * np.minimum(turned, abs(alteration))
    # trapezoidal integration of the velocity
    vx, vy = u * np.cos(psi), u * np.sin(psi)
    dx = np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * np.diff(t))])
    dy = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * np.diff(t))])
    return np.column_stack([x0 + dx, y0 + dy])


def _judge(track: np.ndarray, psi_end: float, ships: Sequence[Duty], safe: float, params: ManoeuvreParams,
           t: np.ndarray, near: list[float] | None = None) -> tuple[list[float], list[bool]]:
    """Per TS: predicted closest distance, and whether the duty toward it is honoured (and in
    ``near``, if given, the closest distance within ``near_horizon``)."""
    dmins, oks = [], []
    n_near = int(params.near_horizon / params.step) + 1
    for s in ships:
        ts = np.asarray(s.position, float) + t[:, None] * np.asarray(s.velocity, float)
        d = track - ts
        dist = np.hypot(d[:, 0], d[:, 1])
        k = int(np.argmin(dist))
        dmins.append(float(dist[k]))
        if near is not None:
            near.append(float(dist[:n_near].min()))
        ok = True
        spd = math.hypot(*s.velocity)
        if s.duty in ("crossing", "overtaking") and spd > 1e-6:
            c, sn = s.velocity[0] / spd, s.velocity[1] / spd
            x_t = d[:, 0] * c + d[:, 1] * sn
            y_t = -d[:, 0] * sn + d[:, 1] * c
            idx = np.flatnonzero(np.sign(y_t[1:]) * np.sign(y_t[:-1]) < 0)
            limit = params.cross_ahead_range if s.duty == "crossing" else 2.0 * safe + 2.0 * LENGTH
            for i in idx:
                w = y_t[i] / (y_t[i] - y_t[i + 1])
                xc = x_t[i] + w * (x_t[i + 1] - x_t[i])
                if 0.0 < xc <= limit:
                    ok = False
                    break
        elif s.duty == "head-on" and dist[k] < 4.0 * safe and spd > 1e-6:
            # at the closest approach the TS must be on the OS's port side and vice versa
            rel = -d[k]  # TS relative to the OS
            beta = math.atan2(rel[1], rel[0]) - psi_end
            beta = (beta + math.pi) % (2 * math.pi) - math.pi
            c, sn = s.velocity[0] / spd, s.velocity[1] / spd
            y_t = -d[k, 0] * sn + d[k, 1] * c
            ok = beta < 0.0 and y_t < 0.0
        oks.append(ok)
    return dmins, oks


def _blocked(track: np.ndarray, obstacles: np.ndarray | None, cell, n_check: int, r: float) -> tuple[bool, bool]:
    """(hits an obstacle cell, leaves the map) within the first ``n_check`` samples."""
    if obstacles is None:
        return False, False
    pts = track[:n_check]
    nx, ny = obstacles.shape
    dX, dY = cell
    outside = bool(np.any((pts[:, 0] < 0) | (pts[:, 1] < 0) | (pts[:, 0] > nx * dX) | (pts[:, 1] > ny * dY)))
    hit = False
    for ox, oy in ((-r, -r), (-r, r), (r, -r), (r, r), (0.0, 0.0)):
        i = np.floor((pts[:, 0] + ox) / dX).astype(int)
        j = np.floor((pts[:, 1] + oy) / dY).astype(int)
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        if np.any(obstacles[i[inside], j[inside]]):
            hit = True
            break
    return hit, outside


_TIER_NOTES = ("", " (leaves the map)", " (at the bare safe distance)", " (17(c) dropped: no other way)",
               " (at the bare safe distance, 17(c) dropped)", " (give-way duties dropped: safety first, Rule 2(b))",
               " (no safe option: the largest distance)")


def _assess(pose, U: float, alt: float, stop: bool, ships: Sequence[Duty], safe: float, target: float, obs,
            cell, prefer: float, speed0: float | None, p: ManoeuvreParams) -> tuple[int, list[float], bool]:
    """(tier, predicted closest distance per TS, hits an obstacle) of one candidate (the tiers of
    :func:`choose_manoeuvre`)."""
    t = np.arange(0.0, p.horizon + 1e-9, p.step)
    track = predict(pose, U, alt, stop, p, speed0)
    near: list[float] = []
    dmins, oks = _judge(track, float(pose[2]) + alt, ships, safe, p, t, near)
    hit, outside = _blocked(track, obs, cell, int(p.obstacle_horizon / p.step) + 1, p.os_radius + 0.1)
    side = 0.0 if alt == 0.0 else math.copysign(1.0, alt)
    if outside and prefer != 0.0 and side == prefer:
        outside = False  # the map's edge is open water: it does not outrank the preferred side
    far = all(d >= target for d in dmins)
    safe_soon = all(d >= safe for d in near)  # the measure of cse1.systems.compliance's Rule 2(b)
    # Rule 14: alter to starboard; Rule 15: pass astern of a vessel crossing from starboard,
    # which a turn to port (running ahead of her) does not do; 17(c): never to port
    starboard = any(s.duty in ("head-on", "crossing") for s in ships)
    give_ok = all(ok for s, ok in zip(ships, oks) if s.duty in _GIVE_WAY) and not (starboard and alt < 0.0)
    side_ok = not (any(s.duty == "stand-on-port" for s in ships) and alt < 0.0)
    if hit:
        return 6, dmins, True
    for tier, ok in enumerate((far and give_ok and side_ok and not outside, far and give_ok and side_ok,
                               safe_soon and give_ok and side_ok, far and give_ok, safe_soon and give_ok, far)):
        if ok:
            return tier, dmins, False
    return 6, dmins, False


def holds(pose: ArrayLike, speed: float, ships: Sequence[Duty], safe_distance: float, *,
          target_distance: float | None = None, obstacles: ArrayLike | None = None,
          cell: ArrayLike = (3.0, 3.0), speed0: float | None = None,
          params: ManoeuvreParams | None = None) -> bool:
    """Whether keeping the heading of ``pose`` at ``speed`` honours every duty with every TS beyond
    the target distance (tier 0 or 1 of :func:`choose_manoeuvre`, the candidate "no alteration")."""
    p = ManoeuvreParams() if params is None else params
    safe = checks.non_negative(safe_distance, "safe_distance", "m")
    target = safe + LENGTH if target_distance is None else float(target_distance)
    obs = None if obstacles is None else np.asarray(obstacles, dtype=bool)
    tier, _, _ = _assess(pose, speed, 0.0, False, list(ships), safe, target, obs, cell, 0.0, speed0, p)
    return tier <= 1


def choose_manoeuvre(pose: ArrayLike, speed: float, ships: Sequence[Duty], safe_distance: float, *,
                     target_distance: float | None = None, obstacles: ArrayLike | None = None,
                     cell: ArrayLike = (3.0, 3.0), prefer: float = 0.0, prefer_stop: bool = False,
                     speed0: float | None = None,
                     params: ManoeuvreParams | None = None) -> Manoeuvre:
    """The smallest apparent alteration of course (or a stop) that honours the duties.

    Parameters
    ----------
    pose : (x, y, psi)
        OS pose [m, m, rad].
    speed : float  [m/s]
        The OS's cruise speed U (the predicted tracks use it).
    ships : sequence of Duty
        Every TS to keep clear of, with what the OS owes it.
    safe_distance : float  [m]
        The distance to keep to every TS.
    target_distance : float, optional  [m]
        The predicted closest approach aimed for (default: safe distance + L, a margin for
        the prediction's error).
    obstacles : (nx, ny) bool array, optional
        Static obstacle cells; the track must keep off them for ``obstacle_horizon`` s.
    cell : (dX, dY)
    prefer : float, default 0
        The side to alter to when the duties leave it free (overtaking: the side of the
        overtaken ship the OS is on), ranked before the size of the alteration within a tier:
        +1 starboard, -1 port, 0 none (then the side with the larger predicted distance).
    prefer_stop : bool, default False
        Rank a stop before the alterations of its tier (a stand-on vessel that must act
        for a ship converging from port at a fine angle: letting it pass ahead resolves the
        encounter, an alteration to starboard only runs alongside it).
    speed0 : float, optional  [m/s]
        The OS's speed now (default: ``speed``): the predictions start from it.
    params : ManoeuvreParams

    Returns
    -------
    Manoeuvre
        Candidates are ranked by tier, then by the size of the alteration (a stop after the
        alterations): tier 0 honours everything (every TS beyond the target distance, every
        duty, no obstacle, inside the map); tier 1 may leave the map; tier 2 keeps only the
        bare safe distance over ``near_horizon`` instead of the target distance over the
        horizon; tier 3 drops the stand-on duties (17(c)) with the target distance, tier 4 with
        the bare safe distance (the measure of the evaluator's Rule 2(b) excuse); tier 5
        drops the give-way duties too (passing side, crossing ahead, Rule 14's starboard
        alteration: a departure to avoid immediate danger, Rule 2(b) — only when no candidate
        honouring them keeps the safe distance over ``near_horizon``, the measure by which
        :mod:`cse1.systems.compliance` excuses a departure) and keeps the target distance and the
        obstacles; tier 6 is the candidate with the largest smallest predicted distance
        (safety first).
    """
    p = ManoeuvreParams() if params is None else params
    if not isinstance(p, ManoeuvreParams):
        raise ParameterError(f"params must be a ManoeuvreParams, got {type(p).__name__}")
    safe = checks.non_negative(safe_distance, "safe_distance", "m")
    target = safe + LENGTH if target_distance is None else checks.non_negative(target_distance, "target_distance", "m")
    U = checks.positive(speed, "speed", "m/s")
    ships = list(ships)
    for k, s in enumerate(ships):
        if not isinstance(s, Duty):
            raise ParameterError(f"ships[{k}] must be a cse1.guidance.avoidance.Duty, got {type(s).__name__}")
    obs = None if obstacles is None else np.asarray(obstacles, dtype=bool)
    cands: list[tuple[float, bool]] = []
    for a in p.alterations:
        if a + 1e-12 < p.min_alteration:
            continue
        cands += [(a, False), (-a, False)]
    cands += [(math.pi, False), (0.0, True)]
    best = None
    for alt, stop in cands:
        tier, dmins, hit = _assess(pose, U, alt, stop, ships, safe, target, obs, cell, prefer, speed0, p)
        side = 0.0 if alt == 0.0 else math.copysign(1.0, alt)
        worst = min(dmins) if dmins else math.inf
        pref = 0.0 if prefer == 0.0 or side == prefer else 1.0
        late = (0 if stop else 1) if prefer_stop else (1 if stop else 0)
        key = (tier, hit, -worst if tier == 6 else 0.0, late, pref, abs(alt), -worst)
        if best is None or key < best[0]:
            best = (key, alt, stop, tuple(dmins), tier)
    _, alt, stop, dmins, tier = best
    what = "stop" if stop else f"alter {math.degrees(abs(alt)):.0f} deg to {'starboard' if alt > 0 else 'port'}"
    reason = (f"{what}: predicted closest approach {min(dmins):.2f} m" if dmins else what)
    reason += _TIER_NOTES[tier]
    heading = float(pose[2]) + alt
    return Manoeuvre(alteration=float(alt), heading=float(heading), stop=bool(stop), min_distance=dmins,
                     tier=int(tier), reason=reason)
