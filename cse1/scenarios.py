"""Worlds of the thesis' simulations (Fleischer 2020, ch. 6).

:func:`evaluation_map` is the workspace of 6.4.1, on which the hybrid A* strategies are compared
(Table 6.4.2, Figs. 6.4.2/6.4.3). Grid convention (everywhere in cse1): ``grid[i, j]`` is the
cell centred at ((i + 1/2) dX, (j + 1/2) dY), x North, y East, metres.
"""

from __future__ import annotations

import numpy as np

__all__ = ["evaluation_map"]


def evaluation_map() -> tuple[np.ndarray, tuple[float, float], tuple[float, float, float], tuple[float, float]]:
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
