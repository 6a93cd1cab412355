"""Guidance: where to go. The world, the BINN map (4.2.1), hybrid and grid A* (4.2.2), the
COLREGs rules and regions (4.2.5), the receding-horizon planner, Bézier paths (5.2), LOS (5.4).

Modules: :mod:`~cse1.guidance.world`, :mod:`~cse1.guidance.overlays` (the guidance picture as
plain data), :mod:`~cse1.guidance.binn`, :mod:`~cse1.guidance.hybrid_astar`,
:mod:`~cse1.guidance.grid_astar`, :mod:`~cse1.guidance.colregs`, :mod:`~cse1.guidance.avoidance`,
:mod:`~cse1.guidance.planner`, :mod:`~cse1.guidance.bezier`, :mod:`~cse1.guidance.los`.
Imports only :mod:`cse1.physics` and the top-level helpers (``docs/architecture.md``).
"""

from cse1._lazy import attach

__getattr__, __dir__ = attach(__name__, ("world", "overlays", "binn", "hybrid_astar", "grid_astar", "colregs",
                                         "avoidance", "planner", "bezier", "los"))
