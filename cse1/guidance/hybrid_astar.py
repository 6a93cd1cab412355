"""Hybrid A* path search on the guidance grid (thesis 4.1.2, 4.2.2, 4.2.6, 6.4.1).

:func:`plan` runs Algorithm 4.1.1 in the continuous state (x, y, psi), CLOSED per grid cell and
heading bin, and returns a :class:`PlanResult` (waypoints, primitives, search tree, the KPIs of
4.2.6); parameters :class:`HybridAStarParams`. Primitives: ``"straight"`` segments of length
(4.2.7) at 0 and +-beta, or ``"kinematic"`` arcs (4.2.10)-(4.2.13) on the turn radius, ended
just past their analytic cell exit; near the goal a ``goal_shot`` ends on it. Collisions are
checked exactly for the whole segment or arc (:func:`primitive_cells`, :func:`primitive_collides`)
under the corner rule: an obstructed cell is a closed rectangle, so touching its edge or corner
collides; ``collision="thesis"`` keeps (4.2.8)-(4.2.9) (:func:`thesis_segment_cells`).
Heuristics: ``"euclidean"``, (4.1.9) minus the acceptance radius, and ``"neural"`` (4.2.2), its
turn penalty in the path cost and :func:`turn_lower_bound` in h (both admissible).
:mod:`cse1.systems.evaluation` gives Table 6.4.2. Frames: x North, y East, psi from North towards
East; ``grid[i, j]`` centred at ((i + 1/2) dX, (j + 1/2) dY). Docs: ``docs/hybrid_astar.md``.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.checks import Params
from cse1.errors import InputError, NonFiniteError, ParameterError, ShapeError
from cse1.physics.vessel import LENGTH, R_MIN, TURN_RADIUS

__all__ = [
    "HULL_LENGTH",
    "R_MIN",
    "HybridAStarParams",
    "PlanResult",
    "plan",
    "straight_segment_length",
    "primitive_point",
    "primitive_cells",
    "primitive_collides",
    "cell_exit_length",
    "thesis_segment_cells",
    "euclidean_heuristic",
    "neural_heuristic",
    "turn_lower_bound",
    "occupancy_from_activity",
]

#: Length over all of CSEI [m] (Table 6.2.1a).
HULL_LENGTH = LENGTH  # Table 6.2.1a (cse1.physics.vessel)
_TWO_PI = 2.0 * math.pi

# --------------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------------


_number = checks.real
_positive = checks.positive


@dataclass(frozen=True)
class HybridAStarParams(Params):
    """Parameters of the hybrid A* search (defaults: the thesis' values where it gives them).

    Parameters
    ----------
    beta : float
        Relative angle between straight-line primitives [rad] (4.2.2; Fig. 6.4.2: +-30 deg).
        Must be a multiple of the heading step 2 pi / ``heading_bins`` (4.1.2).
    heading_bins : int
        Number of discrete headings of the CLOSED set (4.1.2); the thesis does not state it.
        24 (15 deg steps, beta = 2 steps).
    segment_length : float or None
        Length of the straight-line primitives [m]; None: (4.2.7), sqrt(dX^2 + dY^2 + 1e-5),
        slightly more than the cell diagonal, so a primitive always leaves its cell. Must exceed
        the cell diagonal.
    turn_radius : float
        Radius R of the kinematic arcs [m]. Fig. 6.4.3: "turn rate 0.7 r_max with r_max = 3/2 L";
        read as 70 % of the largest turn rate at the same speed, R = R_min / 0.7 with
        R_min = 3/2 L = 1.6575 m (L = 1.105 m, Table 6.2.1a), i.e. 2.368 m. (The other reading,
        R = 0.7 R_min = 1.16 m, would turn tighter than the vessel can.) R >= R_min is not
        enforced: a tighter radius is a legitimate experiment.
    goal_radius : float
        Radius of acceptance r around the target [m] (Table 6.4.1: 0.5 m): the search ends at
        the first node within r of the goal (Algorithm 4.1.1, line 3).
    turn_penalty : float
        lambda [m/rad]: weight of the heading changes in the path cost of the neural variant,
        g = length + lambda sum |d psi| (4.2.2; the thesis gives no value). Unused by
        ``heuristic="euclidean"``. 4 m/rad (a 30 deg turn costs about half a primitive): of
        0.5, 1, 2, 4 and 8, the value for which the neural search most often turned less than
        the Euclidean one on 40 seeded 14 x 14 maps (docs/hybrid_astar.md).
    goal_shot : bool
        Near the goal (within one straight primitive length), also try one final primitive that
        ends exactly on the goal: a straight segment if the bearing is within +-beta
        (straight primitives), or the arc tangent to the heading through the goal if its
        curvature is at most 1/R and it turns less than 90 deg (kinematic). Not in the thesis;
        it lets fixed-length primitives meet a 0.5 m acceptance radius far more often.
    check_chords : bool
        Kinematic primitives: also require the chord (the WP path segment) to be free.
    collision : {"exact", "thesis"}
        "exact": the whole primitive against the closed obstructed cells (``docs/hybrid_astar.md``).
        "thesis": the Bresenham-style check of (4.2.8)-(4.2.9) for segments and the sampled
        cells of (4.2.12) for arcs (reproduces Fig. 6.4.2b; can cut obstructed cells).
    max_expansions : int
        Cap on the number of expanded nodes; the search returns ``found=False`` when reached.
        (Without it the search is still finite: at most one expansion per cell and heading.)
    connectivity_check : bool
        Before searching, check that a free cell touching the acceptance disc is 4-connected to
        the start cell through free cells (a necessary condition for any collision-free path
        under the corner rule); if not, return ``found=False`` at once.
    exit_margin : float
        How far past the cell boundary a kinematic primitive ends [m].
    contact_tol : float
        Obstructed cells are inflated by this much when deciding contacts [m].
    """

    beta: float = math.pi / 6.0
    heading_bins: int = 24
    segment_length: float | None = None
    turn_radius: float = TURN_RADIUS
    goal_radius: float = 0.5
    turn_penalty: float = 4.0
    goal_shot: bool = True
    check_chords: bool = True
    collision: str = "exact"
    max_expansions: int = 200_000
    connectivity_check: bool = True
    exit_margin: float = 1e-6
    contact_tol: float = 1e-9

    def __post_init__(self) -> None:
        beta = _positive(self.beta, "beta", "rad")
        bins = checks.integer(self.heading_bins, "heading_bins", 4)
        if beta >= math.pi / 2:
            raise ParameterError(f"beta must be below pi/2, got {self.beta!r} rad")
        step = _TWO_PI / bins
        k = beta / step
        if abs(k - round(k)) > 1e-9 * max(1.0, k):
            raise ParameterError(
                f"beta = {self.beta!r} rad is not a multiple of the heading step 2 pi / heading_bins "
                f"= {step!r} rad (heading_bins = {bins})"
            )
        if self.segment_length is not None:
            object.__setattr__(self, "segment_length", _positive(self.segment_length, "segment_length", "m"))
        object.__setattr__(self, "beta", beta)
        object.__setattr__(self, "heading_bins", bins)
        object.__setattr__(self, "turn_radius", _positive(self.turn_radius, "turn_radius", "m"))
        object.__setattr__(self, "goal_radius", _positive(self.goal_radius, "goal_radius", "m"))
        lam = _number(self.turn_penalty, "turn_penalty", "m/rad")
        if lam < 0:
            raise ParameterError(f"turn_penalty must be >= 0, got {self.turn_penalty!r} m/rad")
        object.__setattr__(self, "turn_penalty", lam)
        for name in ("goal_shot", "check_chords", "connectivity_check"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.collision not in ("exact", "thesis"):
            raise ParameterError(f"collision must be 'exact' or 'thesis', got {self.collision!r}")
        object.__setattr__(self, "max_expansions", checks.integer(self.max_expansions, "max_expansions", 1))
        object.__setattr__(self, "exit_margin", _positive(self.exit_margin, "exit_margin", "m"))
        tol = _number(self.contact_tol, "contact_tol", "m")
        if tol < 0:
            raise ParameterError(f"contact_tol must be >= 0, got {self.contact_tol!r} m")
        object.__setattr__(self, "contact_tol", tol)

    @property
    def heading_step(self) -> float:
        """Heading discretisation step 2 pi / heading_bins [rad]."""
        return _TWO_PI / self.heading_bins


def straight_segment_length(cell: tuple[float, float]) -> float:
    """Length of the straight-line primitives, d = sqrt(dX^2 + dY^2 + 1e-5) [m] (4.2.7)."""
    dX, dY = checks.cell_size(cell)
    return math.sqrt(dX * dX + dY * dY + 1e-5)


# --------------------------------------------------------------------------------------------
# primitive geometry: a primitive is (x0, y0, psi0, kappa, length)
# --------------------------------------------------------------------------------------------
# kappa = signed curvature [1/m] (> 0 turns to starboard, psi grows), 0 for a straight line;
# psi0 = heading at its start; the heading along it is psi(s) = psi0 + kappa s. With
# R = 1/kappa the turn centre is p0 + R [cos(psi0 + pi/2), sin(psi0 + pi/2)] (4.2.11) and the
# point at central angle theta = psi - pi/2 is centre + R [cos theta, sin theta] (4.2.10).


def primitive_point(x0: float, y0: float, psi0: float, kappa: float, s: float) -> tuple[float, float]:
    """Position [m] at arc length ``s`` [m] along a primitive (4.2.10)-(4.2.11).

    x(s) = x0 + (sin psi(s) - sin psi0) / kappa, y(s) = y0 - (cos psi(s) - cos psi0) / kappa
    with psi(s) = psi0 + kappa s (the straight line for kappa = 0), so dx/ds = cos psi and
    dy/ds = sin psi: heading psi from North towards East.
    """
    if kappa == 0.0:
        return x0 + s * math.cos(psi0), y0 + s * math.sin(psi0)
    psi = psi0 + kappa * s
    return x0 + (math.sin(psi) - math.sin(psi0)) / kappa, y0 - (math.cos(psi) - math.cos(psi0)) / kappa


def _coordinate_roots(x0: float, y0: float, psi0: float, kappa: float, length: float,
                      axis: int, value: float) -> list[float]:
    """All s in [0, length] where coordinate ``axis`` (0: x North, 1: y East) equals ``value``."""
    if kappa == 0.0:
        c = math.cos(psi0) if axis == 0 else math.sin(psi0)
        if c == 0.0:
            return []
        s = (value - (x0 if axis == 0 else y0)) / c
        return [s] if 0.0 <= s <= length else []
    if axis == 0:  # sin(phi) = sin(psi0) + kappa (X - x0)
        a = math.sin(psi0) + kappa * (value - x0)
        if abs(a) > 1.0:
            if abs(a) > 1.0 + 1e-12:
                return []
            a = math.copysign(1.0, a)
        base = (math.asin(a), math.pi - math.asin(a))
    else:  # cos(phi) = cos(psi0) - kappa (Y - y0)
        b = math.cos(psi0) - kappa * (value - y0)
        if abs(b) > 1.0:
            if abs(b) > 1.0 + 1e-12:
                return []
            b = math.copysign(1.0, b)
        base = (math.acos(b), -math.acos(b))
    lo, hi = (psi0, psi0 + kappa * length) if kappa > 0 else (psi0 + kappa * length, psi0)
    out = []
    for phi in base:
        phi += _TWO_PI * math.ceil((lo - phi) / _TWO_PI)
        while phi <= hi:
            s = (phi - psi0) / kappa
            if 0.0 <= s <= length:
                out.append(s)
            phi += _TWO_PI
    return out


def _bbox(x0: float, y0: float, psi0: float, kappa: float, length: float) -> tuple[float, float, float, float]:
    """Exact bounding box (xmin, xmax, ymin, ymax) of a primitive [m]."""
    x1, y1 = primitive_point(x0, y0, psi0, kappa, length)
    xmin, xmax = min(x0, x1), max(x0, x1)
    ymin, ymax = min(y0, y1), max(y0, y1)
    if kappa != 0.0:
        lo, hi = (psi0, psi0 + kappa * length) if kappa > 0 else (psi0 + kappa * length, psi0)
        # extremes where the heading is a multiple of pi/2 (cos or sin of psi vanishes)
        k = math.ceil(lo / (0.5 * math.pi))
        while k * 0.5 * math.pi <= hi:
            s = (k * 0.5 * math.pi - psi0) / kappa
            x, y = primitive_point(x0, y0, psi0, kappa, min(max(s, 0.0), length))
            xmin, xmax = min(xmin, x), max(xmax, x)
            ymin, ymax = min(ymin, y), max(ymax, y)
            k += 1
    return xmin, xmax, ymin, ymax


def _cells_at(x: float, y: float, dX: float, dY: float, tol: float) -> list[tuple[int, int]]:
    """Cells (i, j) whose closed rectangle, inflated by ``tol``, contains the point (x, y)."""
    i_lo, i_hi = math.ceil((x - tol) / dX) - 1, math.floor((x + tol) / dX)
    j_lo, j_hi = math.ceil((y - tol) / dY) - 1, math.floor((y + tol) / dY)
    i_lo = max(i_lo, i_hi - 1)  # a point is within tol of at most two rows (tol << cell)
    j_lo = max(j_lo, j_hi - 1)
    out = []
    for i in range(i_lo, i_hi + 1):
        if i * dX - tol <= x <= (i + 1) * dX + tol:
            for j in range(j_lo, j_hi + 1):
                if j * dY - tol <= y <= (j + 1) * dY + tol:
                    out.append((i, j))
    return out


def primitive_cells(x0: float, y0: float, psi0: float, kappa: float, length: float,
                    cell: tuple[float, float], tol: float = 1e-9) -> set[tuple[int, int]]:
    """Every grid cell a primitive touches (supercover, closed cells, corner touches included).

    Parameters
    ----------
    x0, y0 : float
        Start point [m] (North, East).
    psi0 : float
        Heading at the start [rad], from North towards East.
    kappa : float
        Signed curvature [1/m] (0: straight segment; > 0: turning to starboard).
    length : float
        Arc length [m] (>= 0).
    cell : (dX, dY)
        Cell size [m].
    tol : float
        Cells are inflated by ``tol`` [m]: a cell within ``tol`` of the primitive counts as
        touched (0 gives the mathematically exact closed-cell set, subject to round-off).

    Returns
    -------
    set of (i, j)
        Indices of all cells whose closed rectangle North [i dX, (i+1) dX] x East
        [j dY, (j+1) dY] (inflated by ``tol``) has a point in common with the primitive. Not
        clipped to any map (indices may be negative).

    Notes
    -----
    Between two consecutive parameters s at which the primitive crosses one of the lines
    x = m dX +- tol, y = n dY +- tol, the set of (inflated) cells containing the point is
    constant; evaluating it at those crossings (found analytically: a linear equation for a
    segment, asin/acos for an arc), at the midpoints between them and at both ends is
    therefore exact. This includes corner passages (all four cells at the corner) and a
    segment running along a grid line (the cells on both sides).
    """
    dX, dY = checks.cell_size(cell)
    length = float(length)
    if not length >= 0.0:
        raise ParameterError(f"length must be >= 0, got {length!r} m")
    xmin, xmax, ymin, ymax = _bbox(x0, y0, psi0, kappa, length)
    params = [0.0, length]
    for m in range(math.ceil((xmin - tol) / dX), math.floor((xmax + tol) / dX) + 1):
        for X in ((m * dX - tol, m * dX + tol) if tol > 0 else (m * dX,)):
            params.extend(_coordinate_roots(x0, y0, psi0, kappa, length, 0, X))
    for n in range(math.ceil((ymin - tol) / dY), math.floor((ymax + tol) / dY) + 1):
        for Y in ((n * dY - tol, n * dY + tol) if tol > 0 else (n * dY,)):
            params.extend(_coordinate_roots(x0, y0, psi0, kappa, length, 1, Y))
    params.sort()
    samples = []
    prev = None
    for s in params:
        if prev is not None and s > prev:
            samples.append(0.5 * (prev + s))
        samples.append(s)
        prev = s
    out: set[tuple[int, int]] = set()
    for s in samples:
        x, y = primitive_point(x0, y0, psi0, kappa, s)
        out.update(_cells_at(x, y, dX, dY, tol))
    return out


def thesis_segment_cells(p_parent: ArrayLike, p_child: ArrayLike,
                         cell: tuple[float, float]) -> set[tuple[int, int]]:
    """Cells the thesis' Bresenham-style check looks at for a straight primitive (4.2.8)-(4.2.9).

    With a = (x_c - x_p) / (y_c - y_p) (4.2.8): if |a| >= 1, x is the major dimension and the
    checked point is x_m = x_c - sign(x_c - x_p) dX, y_m = y_c - (x_c - x_m) / a (4.2.9);
    otherwise the same with x and y swapped. The check looks at the child's cell and at the
    cell of (x_m, y_m) (the parent's cell is free: it holds an expanded node). A segment that
    cuts through a third cell near a corner is not seen (Fig. 6.4.2b); compare
    :func:`primitive_cells`.

    Returns
    -------
    set of (i, j)
        The child's cell and the cell of (x_m, y_m).
    """
    dX, dY = checks.cell_size(cell)
    xp, yp = (float(v) for v in p_parent)
    xc, yc = (float(v) for v in p_child)
    dx, dy = xc - xp, yc - yp
    if abs(dx) >= abs(dy):
        if dx == 0.0:
            xm, ym = xc, yc
        else:
            xm = xc - math.copysign(dX, dx)
            ym = yc - (xc - xm) * dy / dx
    else:
        ym = yc - math.copysign(dY, dy)
        xm = xc - (yc - ym) * dx / dy
    return {(math.floor(xc / dX), math.floor(yc / dY)), (math.floor(xm / dX), math.floor(ym / dY))}


def _thesis_arc_cells(x0, y0, psi0, kappa, length, dX, dY) -> set[tuple[int, int]]:
    """Cells of the points sampled along an arc every dX/12 of arc length (4.2.12) and its end."""
    step = dX / 12.0  # d(theta) R = dX / 12 (4.2.12)
    n = max(1, math.ceil(length / step))
    out = set()
    for k in range(1, n + 1):
        x, y = primitive_point(x0, y0, psi0, kappa, min(k * step, length))
        out.add((math.floor(x / dX), math.floor(y / dY)))
    return out


def primitive_collides(occupancy: ArrayLike, cell: tuple[float, float], x0: float, y0: float, psi0: float,
                       kappa: float, length: float, tol: float = 1e-9) -> bool:
    """Whether a primitive touches an obstructed cell or leaves the map (exact, closed cells).

    Parameters
    ----------
    occupancy : (nx, ny) bool array
        Obstructed cells, ``occupancy[i, j]`` centred at ((i + 1/2) dX, (j + 1/2) dY).
    cell : (dX, dY)
        Cell size [m].
    x0, y0, psi0, kappa, length
        The primitive (see :func:`primitive_cells`).
    tol : float
        Contact tolerance [m] (obstructed cells inflated by it).

    Returns
    -------
    bool
        True if any point of the primitive lies in a closed obstructed cell (within ``tol``) or
        outside the closed map [0, nx dX] x [0, ny dY] (by more than ``tol``).
    """
    occ = checks.occupancy_grid(occupancy)
    return _Checker(occ, checks.cell_size(cell), tol).collides(x0, y0, psi0, kappa, length)


class _Checker:
    """Collision checks against one occupancy grid (summed-area table for a quick reject)."""

    def __init__(self, occ: np.ndarray, cell: tuple[float, float], tol: float):
        self.nx, self.ny = occ.shape
        self.dX, self.dY = cell
        self.tol = tol
        self.occ = occ.tolist()
        sat = np.zeros((self.nx + 1, self.ny + 1), dtype=np.int64)
        sat[1:, 1:] = np.cumsum(np.cumsum(occ.astype(np.int64), axis=0), axis=1)
        self.sat = sat.tolist()
        self.xmax, self.ymax = self.nx * self.dX, self.ny * self.dY

    def _count(self, xmin, xmax, ymin, ymax) -> int:
        """Obstructed cells that may touch the box [xmin, xmax] x [ymin, ymax] (inflated)."""
        t = 2.0 * self.tol
        i0 = max(0, math.ceil((xmin - t) / self.dX) - 1)
        i1 = min(self.nx - 1, math.floor((xmax + t) / self.dX))
        j0 = max(0, math.ceil((ymin - t) / self.dY) - 1)
        j1 = min(self.ny - 1, math.floor((ymax + t) / self.dY))
        if i1 < i0 or j1 < j0:
            return 0
        s = self.sat
        return s[i1 + 1][j1 + 1] - s[i0][j1 + 1] - s[i1 + 1][j0] + s[i0][j0]

    def outside(self, xmin, xmax, ymin, ymax) -> bool:
        t = self.tol
        return xmin < -t or ymin < -t or xmax > self.xmax + t or ymax > self.ymax + t

    def point_blocked(self, x: float, y: float) -> tuple[int, int] | None:
        """An obstructed cell the point touches (closed, inflated), or None."""
        for i, j in _cells_at(x, y, self.dX, self.dY, self.tol):
            if 0 <= i < self.nx and 0 <= j < self.ny and self.occ[i][j]:
                return (i, j)
        return None

    def collides(self, x0, y0, psi0, kappa, length, chord_end=None) -> bool:
        """Exact check of the primitive and, if ``chord_end`` is given, of its chord."""
        box = _bbox(x0, y0, psi0, kappa, length)
        if self.outside(*box):
            return True
        if self._count(*box) == 0:
            return False  # no obstructed cell near the box (the chord lies inside it too)
        occ, nx, ny = self.occ, self.nx, self.ny
        cell = (self.dX, self.dY)
        for i, j in primitive_cells(x0, y0, psi0, kappa, length, cell, self.tol):
            if 0 <= i < nx and 0 <= j < ny and occ[i][j]:
                return True
        if chord_end is not None:
            xc, yc = chord_end
            cl = math.hypot(xc - x0, yc - y0)
            if cl > 0.0:
                for i, j in primitive_cells(x0, y0, math.atan2(yc - y0, xc - x0), 0.0, cl, cell, self.tol):
                    if 0 <= i < nx and 0 <= j < ny and occ[i][j]:
                        return True
        return False

    def collides_thesis(self, x0, y0, psi0, kappa, length, chord_end=None) -> bool:
        box = _bbox(x0, y0, psi0, kappa, length)
        if self.outside(*box):
            return True
        if kappa == 0.0:
            cells = thesis_segment_cells((x0, y0), primitive_point(x0, y0, psi0, 0.0, length), (self.dX, self.dY))
        else:
            cells = _thesis_arc_cells(x0, y0, psi0, kappa, length, self.dX, self.dY)
        occ, nx, ny = self.occ, self.nx, self.ny
        for i, j in cells:
            if 0 <= i < nx and 0 <= j < ny and occ[i][j]:
                return True
        return False


def cell_exit_length(x0: float, y0: float, psi0: float, kappa: float, cell: tuple[float, float],
                     margin: float = 1e-6) -> float:
    """Arc length [m] at which a primitive first leaves the cell it starts in (exact).

    The cell is the one containing the point at s = margin/2 (so a start on a cell boundary
    counts in the cell the primitive moves into). The exit is the smallest root s > margin/2
    of x(s) = i dX, x(s) = (i+1) dX, y(s) = j dY or y(s) = (j+1) dY at which the point moves
    outwards (a tangential touch from inside is not an exit). This replaces the thesis'
    incremental growth of the central angle by d(theta) = dX / (12 |R|) (4.2.12), which ends up
    to dX/12 of arc length past the boundary.

    Returns
    -------
    float
        The exit arc length [m], ``math.inf`` if an arc never leaves the cell (a turn circle
        that fits inside it).
    """
    dX, dY = checks.cell_size(cell)
    return _exit_length(x0, y0, psi0, kappa, dX, dY, 0.5 * _positive(margin, "margin", "m"))


def _exit_length(x0: float, y0: float, psi0: float, kappa: float, dX: float, dY: float, h: float) -> float:
    """:func:`cell_exit_length` without input checks (the search's hot path)."""
    if kappa == 0.0:
        c, s_ = math.cos(psi0), math.sin(psi0)
        xs, ys = x0 + h * c, y0 + h * s_
        i, j = math.floor(xs / dX), math.floor(ys / dY)
        best = math.inf
        if c > 0.0:
            best = ((i + 1) * dX - x0) / c
        elif c < 0.0:
            best = (i * dX - x0) / c
        if s_ > 0.0:
            best = min(best, ((j + 1) * dY - y0) / s_)
        elif s_ < 0.0:
            best = min(best, (j * dY - y0) / s_)
        return best
    xs, ys = primitive_point(x0, y0, psi0, kappa, h)
    i, j = math.floor(xs / dX), math.floor(ys / dY)
    # turning angle tau = |kappa| s in (0, 2 pi]; phi = psi0 + sigma tau
    sigma = 1.0 if kappa > 0.0 else -1.0
    ak = abs(kappa)
    sp, cp = math.sin(psi0), math.cos(psi0)
    tau_h = ak * h
    best = math.inf
    for axis, value, sign in ((0, i * dX, -1.0), (0, (i + 1) * dX, 1.0), (1, j * dY, -1.0), (1, (j + 1) * dY, 1.0)):
        if axis == 0:  # x(s) = X  <=>  sin(phi) = sin(psi0) + kappa (X - x0)
            a = sp + kappa * (value - x0)
            if not -1.0 < a < 1.0:
                continue  # no crossing (|a| = 1 is a tangency, not an exit)
            r0 = math.asin(a)
            roots = (r0, math.pi - r0)
        else:  # y(s) = Y  <=>  cos(phi) = cos(psi0) - kappa (Y - y0)
            b = cp - kappa * (value - y0)
            if not -1.0 < b < 1.0:
                continue
            r0 = math.acos(b)
            roots = (r0, -r0)
        for phi in roots:
            tau = (sigma * (phi - psi0)) % _TWO_PI
            if tau <= tau_h:
                tau += _TWO_PI  # the same crossing one turn later (never earlier than h)
            s = tau / ak
            if s >= best:
                continue
            ph = psi0 + kappa * s
            rate = math.cos(ph) if axis == 0 else math.sin(ph)
            if rate * sign > 0.0:
                best = s
    return best if best <= _TWO_PI / ak else math.inf


# --------------------------------------------------------------------------------------------
# heuristics
# --------------------------------------------------------------------------------------------


def _wrap(a: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % _TWO_PI - math.pi


def euclidean_heuristic(x: float, y: float, goal: ArrayLike, goal_radius: float = 0.0) -> float:
    """Euclidean estimate of the remaining path length [m] (4.1.9), reduced by the acceptance radius.

    h = max(0, sqrt((x_t - x)^2 + (y_t - y)^2) - r). With r = 0 this is (4.1.9). Any path
    from (x, y) that ends within r of the target is at least this long, so h is admissible;
    it is also consistent (a 1-Lipschitz function of the position).
    """
    d = math.hypot(float(goal[0]) - x, float(goal[1]) - y)
    return max(0.0, d - goal_radius)


def turn_lower_bound(x: float, y: float, psi: float, goal: ArrayLike, goal_radius: float = 0.0) -> float:
    """Least total heading change [rad] any path from the pose must make to reach the goal disc.

    Let alpha = |wrap(bearing to the goal - psi)| and D the distance. Any path from (x, y)
    leaving along psi and ending at a point q with |q - goal| <= r has
    sum |d psi| >= max(0, alpha - asin(r / D)) (0 if D <= r): the chord q - p is a positive
    combination of the path's tangent directions, so if the directions the path turns through
    span less than pi, the chord's direction lies among them, and the turning from psi to it
    is at least the angle between them; the bearing of q differs from the goal's by at most
    asin(r / D). Otherwise the path turns by pi or more >= alpha.
    """
    dx, dy = float(goal[0]) - x, float(goal[1]) - y
    d = math.hypot(dx, dy)
    if d <= goal_radius:
        return 0.0
    alpha = abs(_wrap(math.atan2(dy, dx) - psi))
    return max(0.0, alpha - math.asin(min(1.0, goal_radius / d)))


def neural_heuristic(x: float, y: float, psi: float, goal: ArrayLike, z: float, goal_radius: float = 0.0,
                     turn_penalty: float = 1.0) -> float:
    """The neural-activity heuristic of 4.2.2 with an admissible heading term [m].

    h = (1 + z)/2 * max(0, |p_t - p| - r) + lambda * turn_lower_bound(p, psi),

    z the neural activity of the node's cell (clipped to [-1, 1], the range of the BINN with
    B = D = 1, Table 4.2.1: the factor (1 + z)/2 is then in [0, 1], so the first term never
    exceeds (4.1.9)). The thesis adds a penalty on heading changes to the heuristic, which
    may overestimate; here the penalty lambda sum |d psi| belongs to the path cost g, and the
    heuristic's heading term is the least turn still needed (:func:`turn_lower_bound`). Both
    terms are lower bounds of the remaining cost length + lambda sum |d psi|: admissible.
    Not consistent (z changes from cell to cell).
    """
    zc = min(1.0, max(-1.0, float(z)))
    return 0.5 * (1.0 + zc) * euclidean_heuristic(x, y, goal, goal_radius) + turn_penalty * turn_lower_bound(
        x, y, psi, goal, goal_radius
    )


def occupancy_from_activity(activity: ArrayLike) -> np.ndarray:
    """Obstructed cells of a minimisation landscape, z > 0 (4.2.6), as a bool array."""
    z = np.asarray(activity, dtype=float)
    if z.ndim != 2:
        raise ShapeError(f"activity must be a 2-D (nx, ny) grid, got shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise NonFiniteError("activity must be finite, found NaN or inf")
    return z > 0.0


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------------
# the search
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PlanResult:
    """The outcome of :func:`plan` with the KPIs of 4.2.6.

    Attributes
    ----------
    found : bool
        A path to within ``goal_radius`` of the goal was found.
    reason : str
        "goal reached", "open set exhausted", "max expansions reached" or
        "goal not connected to start" (the 4-connectivity pre-check).
    waypoints : (N, 2) array
        Node positions [m] from the start position to the last node (within the acceptance
        radius of the goal); (1, 2) with the start only if not found.
    headings : (N,) array
        Heading [rad] at each waypoint: the start heading, then the heading at the end of each
        primitive (continuous: for arcs psi0 + theta, not rounded to the heading grid).
    primitives : (N-1, 5) array
        The path's primitives [x0 m, y0 m, psi0 rad, kappa 1/m, length m] (psi0 the heading along
        a segment, or at the start of an arc).
    search_tree : (E, 5) array
        Every primitive that added or improved a node in OPEN, same columns (for plotting the
        tree like Figs. 6.4.2/6.4.3; see :meth:`tree_polylines`). Empty if not recorded.
    expanded : int
        Nodes expanded (moved to CLOSED), the KPI "nodes expanded".
    generated : int
        Children that were collision-free and entered or improved OPEN.
    path_length : float
        Length of the path along the primitives [m] (arc length for arcs) (4.2.6).
    polyline_length : float
        Length of the piecewise linear WP path through the waypoints [m].
    accumulated_turns : float
        sum |d psi| along the path [rad] (4.2.6): the turn at each straight-primitive joint
        (including the first, from the start heading), the central angle of each arc.
    computation_time : float
        Elapsed wall time of the :func:`plan` call [s] (4.2.6).
    cost : float
        The path cost g the search minimised (length, plus lambda sum |d psi| for "neural").
    start : (3,) tuple, goal : (2,) tuple
    primitives_kind : str, heuristic : str, params : HybridAStarParams
    """

    found: bool
    reason: str
    waypoints: np.ndarray
    headings: np.ndarray
    primitives: np.ndarray
    search_tree: np.ndarray
    expanded: int
    generated: int
    path_length: float
    polyline_length: float
    accumulated_turns: float
    computation_time: float
    cost: float
    start: tuple[float, float, float]
    goal: tuple[float, float]
    primitives_kind: str
    heuristic: str
    params: HybridAStarParams

    @property
    def nodes_expanded(self) -> int:
        """Alias of :attr:`expanded` (the KPI's name in 4.2.6)."""
        return self.expanded

    def kpis(self) -> dict[str, float]:
        """The KPIs of 4.2.6: path length [m], computation time [s], turns [rad], nodes expanded."""
        return {
            "path_length": self.path_length,
            "computation_time": self.computation_time,
            "accumulated_turns": self.accumulated_turns,
            "nodes_expanded": float(self.expanded),
        }

    def sample_path(self, step: float = 0.05) -> np.ndarray:
        """Points along the path's primitives at most ``step`` [m] apart, (M, 2) [m]."""
        return _sample_primitives(self.primitives, step, self.waypoints[:1])

    def tree_polylines(self, points_per_arc: int = 8) -> list[np.ndarray]:
        """The search tree as polylines [(k, 2) arrays, m]: 2 points per segment, more per arc."""
        out = []
        for x0, y0, psi0, kappa, length in self.search_tree:
            n = 2 if kappa == 0.0 else max(2, int(points_per_arc))
            s = np.linspace(0.0, length, n)
            out.append(np.array([primitive_point(x0, y0, psi0, kappa, float(v)) for v in s]))
        return out

    def merged_waypoints(self, min_distance: float) -> np.ndarray:
        """Waypoints with those closer than ``min_distance`` [m] to the previous kept one dropped.

        4.2.2: with kinematic primitives "two successive WPs that are sufficiently close to
        another are merged together". The first and the last waypoint are always kept.
        """
        d = _positive(min_distance, "min_distance", "m")
        wp = self.waypoints
        if wp.shape[0] <= 2:
            return wp.copy()
        keep = [0]
        for k in range(1, wp.shape[0] - 1):
            if math.hypot(*(wp[k] - wp[keep[-1]])) >= d:
                keep.append(k)
        if keep[-1] != 0 and math.hypot(*(wp[-1] - wp[keep[-1]])) < d:
            keep.pop()
        keep.append(wp.shape[0] - 1)
        return wp[keep].copy()


def _sample_primitives(prims: np.ndarray, step: float, first: np.ndarray) -> np.ndarray:
    pts = [np.asarray(first, dtype=float).reshape(1, 2)]
    for x0, y0, psi0, kappa, length in prims:
        n = max(1, math.ceil(length / step))
        s = np.linspace(0.0, length, n + 1)[1:]
        if kappa == 0.0:
            p = np.stack([x0 + s * math.cos(psi0), y0 + s * math.sin(psi0)], axis=1)
        else:
            psi = psi0 + kappa * s
            p = np.stack([x0 + (np.sin(psi) - math.sin(psi0)) / kappa, y0 - (np.cos(psi) - math.cos(psi0)) / kappa], 1)
        pts.append(p)
    return np.concatenate(pts, axis=0)


def _free_component_reaches(occ: np.ndarray, cell, start_xy, goal_xy, r: float) -> bool:
    """Whether a free cell touching the goal disc is 4-connected to the start cell."""
    from scipy import ndimage

    labels, _ = ndimage.label(~occ)  # default structure: 4-connectivity
    dX, dY = cell
    nx, ny = occ.shape
    si = min(max(math.floor(start_xy[0] / dX), 0), nx - 1)
    sj = min(max(math.floor(start_xy[1] / dY), 0), ny - 1)
    lab = labels[si, sj]
    if lab == 0:
        return False
    gx, gy = goal_xy
    for i in range(max(0, math.floor((gx - r) / dX)), min(nx - 1, math.floor((gx + r) / dX)) + 1):
        for j in range(max(0, math.floor((gy - r) / dY)), min(ny - 1, math.floor((gy + r) / dY)) + 1):
            # distance from the goal to the closed cell
            ex = max(i * dX - gx, 0.0, gx - (i + 1) * dX)
            ey = max(j * dY - gy, 0.0, gy - (j + 1) * dY)
            if math.hypot(ex, ey) <= r and labels[i, j] == lab:
                return True
    return False


def plan(
    occupancy: ArrayLike,
    cell: ArrayLike,
    start: ArrayLike,
    goal: ArrayLike,
    primitives: Literal["straight", "kinematic"] = "straight",
    heuristic: Literal["euclidean", "neural"] = "euclidean",
    activity: ArrayLike | None = None,
    params: HybridAStarParams | None = None,
    *,
    record_tree: bool = True,
    **overrides: Any,
) -> PlanResult:
    """Hybrid A* from a continuous pose to a goal point (Algorithm 4.1.1, 4.2.2).

    Parameters
    ----------
    occupancy : (nx, ny) bool array
        Obstructed cells, ``occupancy[i, j]`` centred at ((i + 1/2) dX, (j + 1/2) dY) (for a
        BINN landscape z: ``z > 0``, (4.2.6), see :func:`occupancy_from_activity`).
    cell : (dX, dY)
        Cell size [m] (Table 6.4.1: 3 m).
    start : (x, y, psi)
        The vessel's pose: position [m] in {n} and heading [rad] from North towards East.
    goal : (x, y)
        Target position [m].
    primitives : {"straight", "kinematic"}
        Straight segments of length (4.2.7) at 0, +-beta, or arcs on ``turn_radius`` and the
        straight-ahead line, each to the cell exit (4.2.10)-(4.2.13).
    heuristic : {"euclidean", "neural"}
        (4.1.9) with path-length cost, or the neural-activity variant with heading-change
        penalty (4.2.2; needs ``activity``). Both admissible (``docs/hybrid_astar.md``).
    activity : (nx, ny) array, optional
        Neural activity z of the minimisation landscape (4.2.1), in [-1, 1]; values outside are
        clipped for the factor (1 + z)/2.
    params : HybridAStarParams, optional
        Search parameters (defaults: thesis values).
    record_tree : bool
        Keep the search tree (``PlanResult.search_tree``) for plotting.
    **overrides
        Fields of :class:`HybridAStarParams` to change, e.g. ``collision="thesis"``.

    Returns
    -------
    PlanResult
        ``found``, ``waypoints`` (first = start position, last within ``goal_radius`` of the
        goal), ``headings``, ``expanded``, ``search_tree`` and the KPIs. An unreachable goal
        gives ``found=False``: at once if no free cell near the goal is 4-connected to the
        start, otherwise when OPEN is exhausted (at most one expansion per cell and heading)
        or ``max_expansions`` is reached.

    Raises
    ------
    ShapeError, NonFiniteError, ParameterError
        Bad occupancy, cell, start, goal, activity or parameters.
    InputError
        Start or goal outside the map, or touching an obstructed cell (closed cells).

    Examples
    --------
    >>> import numpy as np
    >>> occ = np.zeros((10, 10), dtype=bool); occ[4:6, 2:8] = True   # a wall across the map
    >>> res = plan(occ, (3.0, 3.0), start=(3.0, 15.0, 0.0), goal=(27.0, 15.0))
    >>> res.found, res.reason
    (True, 'goal reached')
    >>> bool(res.path_length > 24.0)     # round the wall, longer than the straight 24 m
    True
    """
    t_start = time.perf_counter()
    problem = _Problem.checked(occupancy, cell, start, goal, primitives, heuristic, activity, params, overrides)
    search = _Search(problem, record_tree)
    search.run()
    return search.result(time.perf_counter() - t_start)


@dataclass(frozen=True, eq=False)
class _Problem:
    """The checked inputs of one search."""

    occ: np.ndarray
    cell: tuple[float, float]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    primitives: str
    heuristic: str
    act: list | None  # the clipped activity as nested lists (the neural heuristic), else None
    params: HybridAStarParams
    checker: _Checker

    @classmethod
    def checked(cls, occupancy, cell, start, goal, primitives, heuristic, activity, params, overrides) -> "_Problem":
        occ = checks.occupancy_grid(occupancy)
        dX, dY = checks.cell_size(cell)
        x0, y0, psi0 = checks.vector(start, 3, "start", "a pose (x North m, y East m, psi rad)")
        gx, gy = checks.vector(goal, 2, "goal", "a point (x North m, y East m)")
        if primitives not in ("straight", "kinematic"):
            raise ParameterError(f"primitives must be 'straight' or 'kinematic', got {primitives!r}")
        if heuristic not in ("euclidean", "neural"):
            raise ParameterError(f"heuristic must be 'euclidean' or 'neural', got {heuristic!r}")
        if params is None:
            params = HybridAStarParams()
        elif not isinstance(params, HybridAStarParams):
            raise ParameterError(f"params must be a HybridAStarParams, got {type(params).__name__}")
        if overrides:
            params = params.replace(**overrides)
        act = _activity(activity, occ.shape, heuristic == "neural")
        checker = _Checker(occ, (dX, dY), params.contact_tol)
        nx, ny = occ.shape
        Lx, Ly = nx * dX, ny * dY
        for name, (px, py) in (("start", (x0, y0)), ("goal", (gx, gy))):
            if not (0.0 <= px <= Lx and 0.0 <= py <= Ly):
                raise InputError(
                    f"{name} ({px!r}, {py!r}) m is outside the map [0, {Lx!r}] x [0, {Ly!r}] m "
                    f"({nx} x {ny} cells of {dX!r} x {dY!r} m)"
                )
            hit = checker.point_blocked(px, py)
            if hit is not None:
                raise InputError(f"{name} ({px!r}, {py!r}) m lies in or on the obstructed cell {hit}")
        return cls(occ, (dX, dY), (x0, y0, psi0), (gx, gy), primitives, heuristic, act, params, checker)


def _activity(activity, shape: tuple[int, int], needed: bool) -> list | None:
    """The neural activity clipped to [-1, 1] as nested lists when the heuristic needs it;
    otherwise only its shape is checked (None)."""
    if needed:
        if activity is None:
            raise InputError("heuristic='neural' needs the neural activity landscape: pass activity=z")
        z = np.asarray(activity, dtype=float)
        if z.shape != shape:
            raise ShapeError(f"activity must have the occupancy's shape {shape}, got {z.shape}")
        if not np.all(np.isfinite(z)):
            raise NonFiniteError("activity must be finite, found NaN or inf")
        return np.clip(z, -1.0, 1.0).tolist()
    if activity is not None:
        z = np.asarray(activity, dtype=float)
        if z.shape != shape:
            raise ShapeError(f"activity must have the occupancy's shape {shape}, got {z.shape}")
    return None


class _Search:
    """One hybrid A* search: the nodes (parallel lists), OPEN (a heap), the closed set per cell
    and heading bin; :meth:`run` expands, :meth:`children` makes a node's primitives,
    :meth:`result` reads the path back."""

    def __init__(self, problem: _Problem, record_tree: bool) -> None:
        P = problem.params
        self.problem, self.record_tree = problem, record_tree
        (self.dX, self.dY), (self.nx, self.ny) = problem.cell, problem.occ.shape
        self.gx, self.gy = problem.goal
        self.r = P.goal_radius
        self.lam = P.turn_penalty if problem.heuristic == "neural" else 0.0
        self.bins, self.hstep, self.beta = P.heading_bins, P.heading_step, P.beta
        dX, dY = self.dX, self.dY
        self.d_seg = P.segment_length if P.segment_length is not None else math.sqrt(dX * dX + dY * dY + 1e-5)
        if self.d_seg <= math.hypot(dX, dY):
            raise ParameterError(
                f"segment_length {self.d_seg!r} m must exceed the cell diagonal {math.hypot(dX, dY)!r} m so that "
                "a straight primitive always leaves its cell (4.2.7)"
            )
        self.kappa_turn = 1.0 / P.turn_radius
        self.margin = P.exit_margin
        exact = P.collision == "exact"
        self.collides = problem.checker.collides if exact else problem.checker.collides_thesis
        self.check_chords = P.check_chords and exact
        self.straight = problem.primitives == "straight"
        x0, y0, psi0 = problem.start
        i0, j0 = self.cell_of(x0, y0)
        start_key = (i0 * self.ny + j0) * self.bins + round(psi0 / self.hstep) % self.bins
        self.X, self.Y, self.PSI, self.G = [x0], [y0], [psi0], [0.0]
        self.PARENT, self.PRIM, self.KEY = [-1], [None], [start_key]
        self.tree: list[tuple[float, float, float, float, float]] = []
        self.best: dict[int, int] = {start_key: 0}
        self.closed = bytearray(self.nx * self.ny * self.bins)
        self.start_is_goal = math.hypot(self.gx - x0, self.gy - y0) <= self.r
        if self.start_is_goal:
            self.KEY[0] = -1
        self.heap: list[tuple[float, int, int]] = [(self.h_of(x0, y0, psi0, i0, j0), 0, 0)]
        self.counter = self.expanded = self.generated = 0
        self.found_node, self.reason = -1, "open set exhausted"
        if P.connectivity_check and not self.start_is_goal and not _free_component_reaches(
            problem.occ, problem.cell, (x0, y0), problem.goal, self.r
        ):
            self.heap.clear()
            self.reason = "goal not connected to start"

    def h_of(self, x: float, y: float, psi: float, i: int, j: int) -> float:
        """The heuristic at a node in cell (i, j): (4.1.9) minus r, or the neural variant inlined."""
        dxg, dyg = self.gx - x, self.gy - y
        d = math.hypot(dxg, dyg)
        r = self.r
        e = d - r if d > r else 0.0
        act = self.problem.act
        if act is None:
            return e
        h = 0.5 * (1.0 + act[i][j]) * e  # act is clipped to [-1, 1]
        if self.lam > 0.0 and d > r:  # + lambda * turn_lower_bound (inlined)
            alpha = abs((math.atan2(dyg, dxg) - psi + math.pi) % _TWO_PI - math.pi) - math.asin(r / d)
            if alpha > 0.0:
                h += self.lam * alpha
        return h

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        nx, ny = self.nx, self.ny
        i = math.floor(x / self.dX)
        j = math.floor(y / self.dY)
        return (0 if i < 0 else nx - 1 if i >= nx else i), (0 if j < 0 else ny - 1 if j >= ny else j)

    def children(self, xn: float, yn: float, psin: float) -> list[tuple[float, float, float, float, float, bool]]:
        """A node's primitives: (heading at the start, kappa, length, turn, end heading, ends on
        the goal) — the three straight ones or arcs to the cell exit, plus the goal shot."""
        out: list[tuple[float, float, float, float, float, bool]] = []
        beta, kappa_turn = self.beta, self.kappa_turn
        if self.straight:
            for dl in (-beta, 0.0, beta):
                psic = psin + dl
                out.append((psic, 0.0, self.d_seg, abs(dl), psic, False))
        else:
            for kap in (-kappa_turn, 0.0, kappa_turn):
                length = _exit_length(xn, yn, psin, kap, self.dX, self.dY, 0.5 * self.margin)
                if length == math.inf:
                    continue  # a turn circle inside the cell never reaches a neighbour
                length += self.margin
                out.append((psin, kap, length, abs(kap) * length, psin + kap * length, False))
        if self.problem.params.goal_shot:
            dxg, dyg = self.gx - xn, self.gy - yn
            dist = math.hypot(dxg, dyg)
            if self.r < dist <= self.d_seg:
                alpha = _wrap(math.atan2(dyg, dxg) - psin)
                if self.straight:
                    if abs(alpha) <= beta * (1.0 + 1e-12):
                        out.append((psin + alpha, 0.0, dist, abs(alpha), psin + alpha, True))
                elif abs(alpha) < 0.5 * math.pi:
                    kap = 2.0 * math.sin(alpha) / dist
                    if abs(kap) <= kappa_turn * (1.0 + 1e-12):
                        length = dist if alpha == 0.0 else dist * alpha / math.sin(alpha)
                        out.append((psin, kap, length, 2.0 * abs(alpha), psin + 2.0 * alpha, True))
        return out

    def run(self) -> None:
        """Expand the cheapest node until a terminal one is popped (Algorithm 4.1.1)."""
        heap, KEY, best, closed = self.heap, self.KEY, self.best, self.closed
        max_exp = self.problem.params.max_expansions
        pop = heapq.heappop
        while heap:
            _, _, n = pop(heap)
            key = KEY[n]
            if key < 0:  # within the acceptance radius (Algorithm 4.1.1, line 3)
                self.found_node, self.reason = n, "goal reached"
                break
            if closed[key] or best[key] != n:
                continue  # stale entry: superseded by a cheaper node in the same cell and heading
            if self.expanded >= max_exp:
                self.reason = "max expansions reached"
                break
            closed[key] = 1
            self.expanded += 1
            self.expand(n)

    def expand(self, n: int) -> None:
        """Push node n's children that are new or cheaper and collision free."""
        X, Y, PSI, G, KEY, best, closed = self.X, self.Y, self.PSI, self.G, self.KEY, self.best, self.closed
        gx, gy, r, lam, ny, bins, hstep = self.gx, self.gy, self.r, self.lam, self.ny, self.bins, self.hstep
        xn, yn, psin, gn = X[n], Y[n], PSI[n], G[n]
        for p0, kap, length, turn, psic, on_goal in self.children(xn, yn, psin):
            if on_goal:
                xc, yc = gx, gy
            elif kap == 0.0:
                xc, yc = xn + length * math.cos(p0), yn + length * math.sin(p0)
            else:
                xc, yc = primitive_point(xn, yn, p0, kap, length)
            gc = gn + length + lam * turn
            if on_goal or math.hypot(gx - xc, gy - yc) <= r:
                kc = -1  # terminal: kept apart from the cell-and-heading slots
                ic = jc = 0
            else:
                ic, jc = self.cell_of(xc, yc)
                kc = (ic * ny + jc) * bins + round(psic / hstep) % bins
                if closed[kc]:
                    continue
                old = best.get(kc)
                if old is not None and G[old] <= gc:
                    continue
            if self.collides(xn, yn, p0, kap, length, (xc, yc) if self.check_chords and kap != 0.0 else None):
                continue
            m = len(X)
            X.append(xc)
            Y.append(yc)
            PSI.append(psic)
            G.append(gc)
            self.PARENT.append(n)
            self.PRIM.append((xn, yn, p0, kap, length, turn))
            KEY.append(kc)
            if kc >= 0:
                best[kc] = m
            self.generated += 1
            if self.record_tree:
                self.tree.append((xn, yn, p0, kap, length))
            self.counter += 1
            heapq.heappush(self.heap, (gc if kc < 0 else gc + self.h_of(xc, yc, psic, ic, jc), self.counter, m))

    def result(self, elapsed: float) -> PlanResult:
        """The path read back from the goal node (or the start alone), with its KPIs."""
        if self.found_node < 0 and self.start_is_goal:
            self.found_node, self.reason = 0, "goal reached"
        found, X, Y, PSI, PRIM = self.found_node, self.X, self.Y, self.PSI, self.PRIM
        chain = []
        n = found
        while n >= 0:
            chain.append(n)
            n = self.PARENT[n]
        chain.reverse()
        if found < 0:
            chain = [0]
        wps = np.array([[X[k], Y[k]] for k in chain], dtype=float)
        heads = np.array([PSI[k] for k in chain], dtype=float)
        prims = np.array([PRIM[k][:5] for k in chain[1:]], dtype=float).reshape(-1, 5)
        turns = float(sum(PRIM[k][5] for k in chain[1:]))
        length = float(prims[:, 4].sum()) if prims.size else 0.0
        poly = float(np.sum(np.hypot(*np.diff(wps, axis=0).T))) if wps.shape[0] > 1 else 0.0
        tree_arr = np.array(self.tree, dtype=float).reshape(-1, 5)
        for arr in (wps, heads, prims, tree_arr):
            arr.setflags(write=False)
        p = self.problem
        return PlanResult(
            found=found >= 0, reason=self.reason, waypoints=wps, headings=heads, primitives=prims,
            search_tree=tree_arr, expanded=self.expanded, generated=self.generated, path_length=length,
            polyline_length=poly, accumulated_turns=turns, computation_time=elapsed,
            cost=float(self.G[found]) if found >= 0 else math.inf, start=p.start, goal=p.goal,
            primitives_kind=p.primitives, heuristic=p.heuristic, params=p.params,
        )
