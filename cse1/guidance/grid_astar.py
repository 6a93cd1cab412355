"""Plain grid A* on an occupancy grid: the baseline for hybrid A* (Hart, Nilsson & Raphael 1968).

Nodes are the cell centres; moves go to the 8 neighbours with their metric length (dX, dY or
the diagonal). A diagonal move passes through the corner it shares with the two orthogonal
neighbours, so it is allowed only if both are free: the corner rule of
:mod:`cse1.guidance.hybrid_astar` (touching an obstructed cell, even at a corner, collides). Under that
rule the moves reach exactly the 4-connected free component of the start cell. The heuristic
is the octile distance, admissible and consistent, so the path is a shortest one among cell-
centre paths. This is the "traditional A*" of 4.1.2 that turns on the spot.

Grid convention: ``grid[i, j]`` is the cell centred at ((i + 1/2) dX, (j + 1/2) dY), x North,
y East, metres.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from cse1 import checks
from cse1.errors import InputError

__all__ = ["GridAStarResult", "grid_astar"]


@dataclass(frozen=True, eq=False)
class GridAStarResult:
    """Result of :func:`grid_astar`.

    Attributes
    ----------
    found : bool
    cells : (N, 2) int array
        The path's cells (i, j), start cell first.
    waypoints : (N, 2) array
        Their centres [m].
    path_length : float
        Length of the path through the cell centres [m].
    accumulated_turns : float
        sum |d psi| between consecutive moves [rad] (the first move's heading is free).
    expanded : int
        Cells expanded.
    computation_time : float
        Elapsed wall time [s].
    """

    found: bool
    cells: np.ndarray
    waypoints: np.ndarray
    path_length: float
    accumulated_turns: float
    expanded: int
    computation_time: float


def grid_astar(occupancy: ArrayLike, cell: ArrayLike, start: ArrayLike, goal: ArrayLike) -> GridAStarResult:
    """Shortest 8-connected cell-centre path from the start's cell to the goal's cell.

    Parameters
    ----------
    occupancy : (nx, ny) bool array
        Obstructed cells.
    cell : (dX, dY)
        Cell size [m].
    start : (x, y) or (x, y, psi)
        Start position [m] (a heading is ignored).
    goal : (x, y)
        Goal position [m].

    Returns
    -------
    GridAStarResult

    Raises
    ------
    InputError
        Start or goal outside the map or in an obstructed cell.

    Examples
    --------
    >>> import numpy as np
    >>> occ = np.zeros((10, 10), dtype=bool); occ[4:6, 2:8] = True   # a wall across the map
    >>> res = grid_astar(occ, (3.0, 3.0), (3.0, 15.0), (27.0, 15.0))
    >>> res.found, round(res.path_length, 2), res.expanded      # round the wall, 8-connected
    (True, 33.21, 25)
    """
    t0 = time.perf_counter()
    occ = checks.occupancy_grid(occupancy)
    dX, dY = checks.cell_size(cell)
    s = np.asarray(start, dtype=float).ravel()
    sx, sy = checks.vector(s[:2] if s.size in (2, 3) else s, 2, "start", "a position (x North m, y East m)")
    gx, gy = checks.vector(goal, 2, "goal", "a point (x North m, y East m)")
    nx, ny = occ.shape
    ends = []
    for name, (px, py) in (("start", (sx, sy)), ("goal", (gx, gy))):
        if not (0.0 <= px <= nx * dX and 0.0 <= py <= ny * dY):
            raise InputError(f"{name} ({px!r}, {py!r}) m is outside the map [0, {nx * dX!r}] x [0, {ny * dY!r}] m")
        i, j = min(int(px // dX), nx - 1), min(int(py // dY), ny - 1)
        if occ[i, j]:
            raise InputError(f"{name} ({px!r}, {py!r}) m lies in the obstructed cell {(i, j)}")
        ends.append((i, j))
    (si, sj), (ti, tj) = ends
    free = (~occ).tolist()
    diag = math.hypot(dX, dY)

    def h(i: int, j: int) -> float:
        """Octile distance [m]: the exact cost in free space (diagonal steps, then straight)."""
        a, b = abs(ti - i), abs(tj - j)
        k = min(a, b)
        return k * diag + (a - k) * dX + (b - k) * dY

    moves = [(di, dj, math.hypot(di * dX, dj * dY)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]
    g = {(si, sj): 0.0}
    parent: dict[tuple[int, int], tuple[int, int] | None] = {(si, sj): None}
    closed: set[tuple[int, int]] = set()
    heap = [(h(si, sj), 0, si, sj)]
    counter = 0
    expanded = 0
    found = False
    while heap:
        _, _, i, j = heapq.heappop(heap)
        if (i, j) in closed:
            continue
        if (i, j) == (ti, tj):
            found = True
            break
        closed.add((i, j))
        expanded += 1
        gij = g[(i, j)]
        for di, dj, c in moves:
            a, b = i + di, j + dj
            if not (0 <= a < nx and 0 <= b < ny) or not free[a][b] or (a, b) in closed:
                continue
            if di and dj and not (free[i][b] and free[a][j]):
                continue  # the diagonal would touch the two corner cells
            ng = gij + c
            if ng < g.get((a, b), math.inf):
                g[(a, b)] = ng
                parent[(a, b)] = (i, j)
                counter += 1
                heapq.heappush(heap, (ng + h(a, b), counter, a, b))
    if found:
        path = []
        node: tuple[int, int] | None = (ti, tj)
        while node is not None:
            path.append(node)
            node = parent[node]
        path.reverse()
    else:
        path = [(si, sj)]
    cells = np.array(path, dtype=int).reshape(-1, 2)
    wps = (cells + 0.5) * np.array([dX, dY])
    steps = np.diff(wps, axis=0)
    length = float(np.hypot(steps[:, 0], steps[:, 1]).sum()) if steps.size else 0.0
    turns = 0.0
    if steps.shape[0] > 1:
        ang = np.arctan2(steps[:, 1], steps[:, 0])
        d = (np.diff(ang) + math.pi) % (2 * math.pi) - math.pi
        turns = float(np.abs(d).sum())
    return GridAStarResult(found, cells, wps, length, turns, expanded, time.perf_counter() - t0)
