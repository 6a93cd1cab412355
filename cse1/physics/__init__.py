"""The boat: CSEI's model (3.1.5, App. A) on MuJoCo, its thrusters, the current, trials.

Modules: :mod:`~cse1.physics.vessel` (parameters and matrices, App. A), :mod:`~cse1.physics.frames`
(NED and MuJoCo frames), :mod:`~cse1.physics.thrusters` (Table 6.2.1), :mod:`~cse1.physics.current`,
:mod:`~cse1.physics.sim` (the simulator), :mod:`~cse1.physics.design_model` (3.2.1),
:mod:`~cse1.physics.reference` (the same model integrated by scipy),
:mod:`~cse1.physics.manoeuvres` (turning circle, zig-zag) and :mod:`~cse1.physics.kinematic`
(the kinematic vessel). Imports no other layer of cse1 (``docs/architecture.md``).
"""

from cse1._lazy import attach

__getattr__, __dir__ = attach(__name__, ("vessel", "frames", "thrusters", "current", "sim", "design_model",
                                         "reference", "manoeuvres", "kinematic"))
