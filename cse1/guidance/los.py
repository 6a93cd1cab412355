"""Line-of-sight (LOS) path following along a list of waypoints (Fleischer 2020, 5.4).

The thesis' "simple LOS path-following law" after Fossen (2011): lookahead-based steering along
the straight segment from the last visited waypoint p_k to the next one p_{k+1}, without
current: psi_d = psi_p + atan(-e / Delta) (5.4.1a, c), psi_p = atan2(y_{k+1} - y_k,
x_{k+1} - x_k) (5.4.1b), [s, e]^T = R_p(psi_p)^T (p - p_k) (5.4.2), switching in the circle of
acceptance (5.4.3). Pure functions :func:`path_tangential_angle`, :func:`along_cross_track`,
:func:`los_heading`, :func:`in_acceptance`; :class:`LOSGuidance` manages the waypoints
(:class:`LOSParams`: lookahead 3 m, acceptance 0.5 m of Table 6.4.1), and beyond the thesis a
waypoint also counts as reached once passed along its segment (``pass_switching``);
:func:`turning_speed` is an optional speed helper (not in the thesis). Frames: x North, y East,
headings from North towards East, wrapped to [-pi, pi); e > 0 on the starboard side of the
path; s is measured from p_k. Signs, the pass rule, zero-length segments: ``docs/los.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import InputError, NonFiniteError, ParameterError, ShapeError

__all__ = [
    "MIN_SEGMENT_LENGTH",
    "LOSParams",
    "LOSCommand",
    "LOSGuidance",
    "path_tangential_angle",
    "along_cross_track",
    "los_heading",
    "in_acceptance",
    "turning_speed",
]

#: Segments shorter than this [m] count as zero-length (no path-tangential angle).
MIN_SEGMENT_LENGTH = 1e-9

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    """Scalar angle [rad] wrapped to [-pi, pi) (same convention as cse1.physics.frames.wrap_angle)."""
    return (a + _PI) % _TWO_PI - _PI


# --------------------------------------------------------------------------------------------
# parameters and commands
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LOSParams(Params):
    """Parameters of the LOS guidance (thesis 5.4).

    Parameters
    ----------
    lookahead : float, default 3.0
        Lookahead distance Delta [m] of (5.4.1c), > 0; k_p = 1 / Delta. The thesis gives no
        value; 3.0 m is about 2.7 L (L = 1.105 m, Table 6.2.1a), as in
        :func:`cse1.control.autopilot.follow_waypoints`.
    acceptance : float, default 0.5
        Radius r of the circle of acceptance (5.4.3) [m], > 0 (Table 6.4.1).
    pass_switching : bool, default True
        Also switch to the next waypoint once the boat is past the active one along its segment
        (s >= L). Not in the thesis (see ``docs/los.md``); False gives the thesis' rule.
    """

    lookahead: float = 3.0
    acceptance: float = 0.5
    pass_switching: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "lookahead", checks.positive(self.lookahead, "LOSParams.lookahead", "m"))
        object.__setattr__(self, "acceptance", checks.positive(self.acceptance, "LOSParams.acceptance", "m"))
        if not isinstance(self.pass_switching, (bool, np.bool_)):
            raise ParameterError(
                f"LOSParams.pass_switching must be True or False, got {self.pass_switching!r}"
            )
        object.__setattr__(self, "pass_switching", bool(self.pass_switching))

    @property
    def k_p(self) -> float:
        """Proportional gain k_p = 1 / Delta of (5.4.1c) [1/m]."""
        return 1.0 / self.lookahead


class LOSCommand(NamedTuple):
    """Output of one :meth:`LOSGuidance.update` (immutable; a NamedTuple, cheap to make).

    Attributes
    ----------
    psi_d : float
        Desired heading (5.4.1a) [rad] in [-pi, pi), from North towards East.
    e : float
        Cross-track error (5.4.2) [m] from the active segment, > 0 to starboard of the path.
    s : float
        Along-track distance (5.4.2) [m] from the start p_k of the active segment.
    k : int
        Index of the active waypoint in the current path (the end of the active segment);
        equals the number of waypoints reached, so ``k == len(waypoints)`` once finished.
    finished : bool
        The last waypoint has been reached. psi_d, e, s then refer to the last segment.
    switched : bool
        At least one waypoint was reached during this update.
    """

    psi_d: float
    e: float
    s: float
    k: int
    finished: bool
    switched: bool


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------


def _as_xy(value: Any, name: str) -> tuple[np.ndarray, bool]:
    """``value`` as a finite float array of shape (2,) or (N, 2); also says whether it was (2,)."""
    if isinstance(value, (str, bytes)):
        raise ShapeError(f"{name} must be a point (x North, y East) [m] or (N, 2) points, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(
            f"{name} must be a point (x North, y East) [m] or (N, 2) points, got {value!r}"
        ) from None
    if arr.ndim not in (1, 2) or arr.shape[-1] != 2:
        raise ShapeError(
            f"{name} must have shape (2,) or (N, 2) (x North, y East) [m], got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, got {value!r}")
    return arr, arr.ndim == 1


def _scalar_xy(value: Any, name: str, allow_heading: bool = False) -> tuple[float, ...]:
    """A single point (x, y) [m] (or (x, y, psi) if ``allow_heading``) as floats, cheaply."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise ShapeError(f"{name} must be a point (x North, y East) [m], got {value!r}")
    n = len(value)
    if n != 2 and not (allow_heading and n == 3):
        what = "(x, y) or (x, y, psi)" if allow_heading else "(x, y)"
        raise ShapeError(f"{name} must be {what} [m, m, rad], got {n} values: {value!r}")
    out = []
    for i in range(n):
        v = value[i]
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ShapeError(f"{name} must hold real numbers, got {value!r}")
        f = float(v)
        if not math.isfinite(f):
            raise NonFiniteError(f"{name} must be finite, got {value!r}")
        out.append(f)
    return tuple(out)


def _position(value: Any) -> tuple[float, float]:
    """(x, y) [m] of a position (x, y) or pose (x, y, psi); fast for floats, else checked."""
    t = type(value)
    if t is np.ndarray and value.ndim == 1:
        value = value.tolist()
        t = list
    if (t is tuple or t is list) and 2 <= len(value) <= 3:
        x, y = value[0], value[1]
        finite_xy = type(x) is float and type(y) is float and x - x == 0.0 and y - y == 0.0
        if finite_xy and (len(value) == 2 or (type(value[2]) is float and value[2] - value[2] == 0.0)):
            return x, y
    xy = _scalar_xy(value, "position", allow_heading=True)
    return xy[0], xy[1]


def _segment(p_k: Any, p_k1: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Segment start, end and length (broadcast), and whether all inputs were single points."""
    a, a1 = _as_xy(p_k, "p_k")
    b, b1 = _as_xy(p_k1, "p_k1")
    try:
        a, b = np.broadcast_arrays(a, b)
    except ValueError:
        raise ShapeError(f"p_k {a.shape} and p_k1 {b.shape} do not broadcast") from None
    d = b - a
    length = np.hypot(d[..., 0], d[..., 1])
    if np.any(length < MIN_SEGMENT_LENGTH):
        bad = np.flatnonzero(np.atleast_1d(length < MIN_SEGMENT_LENGTH))
        i = int(bad[0])
        pa, pb = np.atleast_2d(a)[i].tolist(), np.atleast_2d(b)[i].tolist()
        raise InputError(
            f"zero-length segment: p_k = {pa} and p_k1 = {pb} m coincide (closer than "
            f"{MIN_SEGMENT_LENGTH:g} m), so the path-tangential angle (5.4.1b) is undefined"
        )
    return a, b, length, a1 and b1


# --------------------------------------------------------------------------------------------
# pure functions
# --------------------------------------------------------------------------------------------


def path_tangential_angle(p_k: ArrayLike, p_k1: ArrayLike) -> float | np.ndarray:
    """Path-tangential angle psi_p (5.4.1b) of the segment from ``p_k`` to ``p_k1`` [rad].

    Parameters
    ----------
    p_k, p_k1 : array_like, shape (2,) or (N, 2)
        Segment start and end in {n} (x North, y East) [m]; broadcast against each other.

    Returns
    -------
    float or (N,) ndarray
        ``atan2(dy_East, dx_North)`` in [-pi, pi] (North = 0, East = pi/2; a South-going
        segment gives pi).

    Raises
    ------
    InputError
        A segment of zero length (shorter than :data:`MIN_SEGMENT_LENGTH`).
    ShapeError, NonFiniteError
        Bad shapes or NaN/inf.
    """
    a, b, _, single = _segment(p_k, p_k1)
    psi = np.arctan2(b[..., 1] - a[..., 1], b[..., 0] - a[..., 0])
    return float(psi) if single else psi


def along_cross_track(
    p: ArrayLike, p_k: ArrayLike, p_k1: ArrayLike
) -> tuple[float, float] | tuple[np.ndarray, np.ndarray]:
    """Along-track distance s and cross-track error e (5.4.2) of ``p`` from a segment [m].

    ``[s, e]^T = R_p(psi_p)^T (p - p_k)``: s from ``p_k`` along the segment (negative before
    ``p_k``, larger than the segment length past ``p_k1``); e > 0 when ``p`` is to starboard of
    the path (East of a North-going segment).

    Parameters
    ----------
    p : array_like, shape (2,) or (N, 2)
        Boat position(s) in {n} [m].
    p_k, p_k1 : array_like, shape (2,) or (N, 2)
        Segment start and end in {n} [m]; broadcast against ``p``.

    Returns
    -------
    (s, e) : floats, or (N,) arrays if any input has a leading dimension

    Raises
    ------
    InputError
        A zero-length segment. ShapeError / NonFiniteError for bad shapes or NaN.
    """
    q, q1 = _as_xy(p, "p")
    a, b, _, single = _segment(p_k, p_k1)
    try:
        q, a, b = np.broadcast_arrays(q, a, b)
    except ValueError:
        raise ShapeError(f"p {q.shape} does not broadcast with the segment {a.shape}") from None
    length = np.hypot(b[..., 0] - a[..., 0], b[..., 1] - a[..., 1])
    c = (b[..., 0] - a[..., 0]) / length  # cos psi_p
    sn = (b[..., 1] - a[..., 1]) / length  # sin psi_p
    dx, dy = q[..., 0] - a[..., 0], q[..., 1] - a[..., 1]
    s = c * dx + sn * dy
    e = -sn * dx + c * dy
    if single and q1:
        return float(s), float(e)
    return s, e


def los_heading(p: ArrayLike, p_k: ArrayLike, p_k1: ArrayLike, lookahead: float = 3.0) -> float | np.ndarray:
    """Desired heading psi_d = psi_p + atan(-e / Delta) of the LOS law (5.4.1) [rad].

    Parameters
    ----------
    p : array_like, shape (2,) or (N, 2)
        Boat position(s) in {n} [m].
    p_k, p_k1 : array_like, shape (2,) or (N, 2)
        Segment start and end in {n} [m].
    lookahead : float
        Lookahead distance Delta > 0 [m] (:class:`LOSParams` default 3.0 m).

    Returns
    -------
    float or (N,) ndarray
        psi_d wrapped to [-pi, pi). The relative angle psi_r = wrap(psi_d - psi_p) lies in
        (-pi/2, pi/2) and has the sign of -e (the boat is steered back towards the path).

    Raises
    ------
    ParameterError
        ``lookahead`` not positive (NonFiniteParameterError if NaN/inf).
    InputError
        A zero-length segment. ShapeError / NonFiniteError for bad shapes or NaN.
    """
    delta = checks.positive(lookahead, "lookahead", "m")
    _, e = along_cross_track(p, p_k, p_k1)
    psi_p = path_tangential_angle(p_k, p_k1)
    psi_d = (np.asarray(psi_p) + np.arctan(-np.asarray(e) / delta) + _PI) % _TWO_PI - _PI
    return float(psi_d) if np.ndim(psi_d) == 0 else psi_d


def in_acceptance(p: ArrayLike, wp: ArrayLike, r: float = 0.5) -> bool | np.ndarray:
    """Whether ``p`` is inside the circle of acceptance (5.4.3) of radius ``r`` about ``wp``.

    ``(x_wp - x)^2 + (y_wp - y)^2 <= r^2`` (the boundary counts as inside).

    Parameters
    ----------
    p : array_like, shape (2,) or (N, 2)
        Boat position(s) in {n} [m].
    wp : array_like, shape (2,) or (N, 2)
        Waypoint(s) in {n} [m].
    r : float
        Radius of acceptance [m], >= 0 (Table 6.4.1: 0.5 m).

    Returns
    -------
    bool or (N,) bool ndarray
    """
    radius = checks.non_negative(r, "r", "m")
    q, q1 = _as_xy(p, "p")
    w, w1 = _as_xy(wp, "wp")
    try:
        d = w - q
    except ValueError:
        raise ShapeError(f"p {q.shape} and wp {w.shape} do not broadcast") from None
    inside = d[..., 0] ** 2 + d[..., 1] ** 2 <= radius * radius
    return bool(inside) if (q1 and w1) else inside


def turning_speed(speed: float, heading_error: float, floor: float = 0.25) -> float:
    """Surge speed reduced while turning: ``speed * max(floor, cos(heading_error))`` [m/s].

    Not part of the thesis' LOS law (5.4), which sails at constant U (Table 6.4.1: 0.2 m/s);
    the same rule as :func:`cse1.control.autopilot.follow_waypoints`. It shortens the turn onto a new
    segment and so helps to meet the small circle of acceptance.

    Parameters
    ----------
    speed : float
        Cruise speed U >= 0 [m/s].
    heading_error : float
        psi_d - psi [rad] (any value; only its cosine is used).
    floor : float
        Smallest fraction of ``speed`` kept, in [0, 1].
    """
    u = checks.non_negative(speed, "speed", "m/s")
    err = checks.real(heading_error, "heading_error", "rad")
    f = checks.non_negative(floor, "floor", "-")
    if f > 1.0:
        raise ParameterError(f"floor must be in [0, 1], got {floor!r}")
    return u * max(f, math.cos(err))


# --------------------------------------------------------------------------------------------
# stateful guidance along a (replaceable) waypoint list
# --------------------------------------------------------------------------------------------


class LOSGuidance:
    """LOS guidance along a list of waypoints that a (replanning) planner may replace.

    The path is ``origin -> waypoints[0] -> waypoints[1] -> ...``: the first segment starts at
    ``origin``, normally the boat's position when the path was given. Each :meth:`update`
    first advances the active waypoint index k past every waypoint that is reached -- inside
    its circle of acceptance (5.4.3), or (``pass_switching``) past it along its segment, s >= L
    -- possibly several in one update, then returns the LOS heading (5.4.1) for the active
    segment. A zero-length segment is reached as soon as it becomes active.

    Once the last waypoint is reached, the guidance is *finished* and stays so until the next
    :meth:`set_path`: psi_d is then the angle of the last segment of non-zero length (the boat
    holds its final course), and e, s refer to that segment. If no segment has non-zero
    length (every waypoint coincides with the origin), the heading given with ``origin`` is
    held instead, so ``origin`` must then be (x, y, psi).

    Parameters
    ----------
    params : LOSParams or None
        Lookahead, acceptance radius and switching rule (default :class:`LOSParams`).

    Examples
    --------
    >>> g = LOSGuidance()
    >>> g.set_path([(10.0, 0.0), (10.0, 10.0)], origin=(0.0, 0.0))
    >>> cmd = g.update((0.0, 1.0))          # 1 m East of a North-going segment
    >>> cmd.psi_d < 0, cmd.e, cmd.k
    (True, 1.0, 0)
    """

    def __init__(self, params: LOSParams | None = None) -> None:
        if params is None:
            params = LOSParams()
        if not isinstance(params, LOSParams):
            raise ParameterError(f"params must be a LOSParams, got {type(params).__name__}")
        self._params = params
        self._delta = params.lookahead
        self._r2 = params.acceptance * params.acceptance
        self._pass = params.pass_switching
        self._wps: np.ndarray | None = None
        self._pts: list[tuple[float, float]] = []
        self._k = 0
        self._origin: tuple[float, float] = (0.0, 0.0)
        self._hold: tuple[float, float, float, float, float] | None = None  # finished: x0, y0, c, s, psi

    # ---------------------------------------------------------------- path
    @property
    def params(self) -> LOSParams:
        return self._params

    def set_path(self, waypoints: ArrayLike, origin: ArrayLike) -> None:
        """Replace the path: ``origin -> waypoints[0] -> ... -> waypoints[-1]``; k = 0.

        Parameters
        ----------
        waypoints : array_like, shape (N, 2) or (2,)
            Waypoints in {n} (x North, y East) [m], N >= 1.
        origin : array_like, (x, y) or (x, y, psi)
            Start of the first segment [m] (the boat's position now). The heading psi [rad]
            is needed only when every waypoint coincides with the origin (then it is the heading
            held); it is ignored otherwise.

        Raises
        ------
        ShapeError, NonFiniteError
            Bad shapes (including no waypoints) or NaN/inf.
        InputError
            Every waypoint coincides with ``origin`` and no heading was given.
        """
        wps, _ = _as_xy(waypoints, "waypoints")
        wps = np.array(wps.reshape(-1, 2), dtype=float)
        if wps.shape[0] == 0:
            raise ShapeError("waypoints must hold at least one point")
        o = _scalar_xy(origin, "origin", allow_heading=True)
        pts = [(float(x), float(y)) for x, y in wps.tolist()]
        # the segment the boat holds once finished: the last one of non-zero length
        hold = None
        prev = [(o[0], o[1])] + pts[:-1]
        for (x0, y0), (x1, y1) in zip(reversed(prev), reversed(pts)):
            length = math.hypot(x1 - x0, y1 - y0)
            if length >= MIN_SEGMENT_LENGTH:
                c, sn = (x1 - x0) / length, (y1 - y0) / length
                hold = (x0, y0, c, sn, math.atan2(y1 - y0, x1 - x0))
                break
        if hold is None:
            if len(o) < 3:
                raise InputError(
                    f"every waypoint coincides with origin {list(o[:2])} m, so the path has no "
                    "direction; give origin as (x, y, psi) to define the heading to hold"
                )
            psi = o[2]
            hold = (o[0], o[1], math.cos(psi), math.sin(psi), _wrap(psi))
        wps.setflags(write=False)
        self._wps = wps
        self._pts = pts
        self._origin = (o[0], o[1])
        self._hold = hold
        self._k = 0

    @property
    def waypoints(self) -> np.ndarray:
        """The current path's waypoints (N, 2) [m] (read-only); (0, 2) before :meth:`set_path`."""
        return self._wps if self._wps is not None else np.zeros((0, 2))

    @property
    def origin(self) -> np.ndarray:
        """Start of the first segment (x, y) [m]."""
        return np.array(self._origin)

    @property
    def k(self) -> int:
        """Index of the active waypoint (= number reached; N once finished)."""
        return self._k

    @property
    def finished(self) -> bool:
        """The last waypoint has been reached (False before :meth:`set_path`)."""
        return self._wps is not None and self._k >= len(self._pts)

    @property
    def active_waypoint(self) -> np.ndarray | None:
        """The waypoint steered towards (2,) [m], or None when finished or without a path."""
        if self._wps is None or self._k >= len(self._pts):
            return None
        return np.array(self._pts[self._k])

    @property
    def segment_start(self) -> np.ndarray | None:
        """Start p_k of the active segment (the origin or the last reached waypoint) [m]."""
        if self._wps is None or self._k >= len(self._pts):
            return None
        return np.array(self._pts[self._k - 1] if self._k > 0 else self._origin)

    @property
    def remaining(self) -> np.ndarray:
        """Waypoints not reached yet, the active one first, shape (M, 2) [m] (M may be 0)."""
        if self._wps is None:
            return np.zeros((0, 2))
        return np.array(self._wps[self._k :])

    # ---------------------------------------------------------------- guidance
    def update(self, position: ArrayLike) -> LOSCommand:
        """Advance the waypoint index for the boat at ``position`` and return the LOS command.

        Parameters
        ----------
        position : array_like, (x, y) or (x, y, psi)
            Boat position in {n} [m]; a pose eta = (x, y, psi) is accepted and psi ignored.

        Returns
        -------
        LOSCommand

        Raises
        ------
        InputError
            No path yet (call :meth:`set_path` first).
        ShapeError, NonFiniteError
            Bad position.
        """
        if self._wps is None:
            raise InputError("LOSGuidance has no path: call set_path(waypoints, origin) first")
        x, y = _position(position)
        pts, k, n = self._pts, self._k, len(self._pts)
        k0 = k
        r2, pass_rule = self._r2, self._pass
        while k < n:
            x0, y0 = pts[k - 1] if k > 0 else self._origin
            x1, y1 = pts[k]
            dx, dy = x1 - x0, y1 - y0
            length = math.hypot(dx, dy)
            if length < MIN_SEGMENT_LENGTH:  # zero-length segment: reached with its start
                k += 1
                continue
            if (x1 - x) ** 2 + (y1 - y) ** 2 <= r2:  # circle of acceptance (5.4.3)
                k += 1
                continue
            s = ((x - x0) * dx + (y - y0) * dy) / length
            if pass_rule and s >= length:  # past the waypoint along its segment
                k += 1
                continue
            break
        self._k = k
        if k < n:
            psi_p = math.atan2(dy, dx)  # (5.4.1b)
            c, sn = dx / length, dy / length
        else:
            x0, y0, c, sn, psi_p = self._hold
        ddx, ddy = x - x0, y - y0
        s = c * ddx + sn * ddy  # (5.4.2)
        e = -sn * ddx + c * ddy
        psi_d = _wrap(psi_p + math.atan(-e / self._delta)) if k < n else _wrap(psi_p)  # (5.4.1)
        return LOSCommand(psi_d, e, s, k, k >= n, k > k0)  # positional: faster

    def __repr__(self) -> str:
        n = len(self._pts)
        return f"LOSGuidance(params={self._params!r}, k={self._k}, waypoints={n})"
