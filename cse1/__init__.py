"""cse1: a MuJoCo sandbox of CyberShip Enterprise I for guidance, navigation and control.

The packages follow the GNC blocks of Fleischer (NTNU 2020), one way from bottom to top
(``docs/architecture.md``): :mod:`cse1.physics` (the boat on MuJoCo, eq. 3.1.5 with App. A),
:mod:`cse1.guidance`, :mod:`cse1.navigation`, :mod:`cse1.control`, :mod:`cse1.systems` (the
closed loops and their judges), :mod:`cse1.viz` (charts and videos) and :mod:`cse1.course`.
Subpackages load on first use. Frames: x North, y East, psi from North towards East; body x
forward, y starboard; SI units, radians.
"""

from cse1 import errors
from cse1._lazy import attach
from cse1.physics.sim import SimResult, Simulator
from cse1.physics.thrusters import ThrusterLayout, ThrusterLimits
from cse1.physics.vessel import VesselParams
from cse1.viz import _gl  # noqa: F401  (must come first: chooses MUJOCO_GL before mujoco is imported)

__version__ = "0.1.0"

__all__ = ["Simulator", "SimResult", "VesselParams", "ThrusterLayout", "ThrusterLimits", "errors", "__version__"]

__getattr__, __dir__ = attach(
    __name__,
    ("physics", "guidance", "navigation", "control", "systems", "viz", "course", "checks", "cli"),
    eager=__all__,
)
