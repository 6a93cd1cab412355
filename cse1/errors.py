"""Exceptions raised by cse1.

Every error that bad input can cause is one of these, and its message names the offending
value. They all derive from :class:`Cse1Error`, so ``except cse1.errors.Cse1Error`` catches
everything the library raises on purpose. Where a builtin category fits, the error also
derives from it (``ValueError``, ``FileNotFoundError``, ...), so generic handlers still work.
"""

from __future__ import annotations

__all__ = [
    "Cse1Error",
    "InputError",
    "ShapeError",
    "NonFiniteError",
    "ParameterError",
    "ScenarioError",
    "NonFiniteParameterError",
    "ModelError",
    "ModelNotFoundError",
    "SimulationDivergedError",
    "ConvergenceError",
    "SystemDependencyError",
    "RunTimeoutError",
]


class Cse1Error(Exception):
    """Base class of all errors raised by cse1."""


class InputError(Cse1Error, ValueError):
    """A value passed to a cse1 function is not acceptable."""


class ShapeError(InputError):
    """An array argument has the wrong shape."""


class NonFiniteError(InputError):
    """An argument contains NaN or infinity."""


class ParameterError(InputError):
    """A parameter (time step, mass, gain, limit, ...) is out of its valid range."""


class ScenarioError(InputError):
    """A scenario (a :class:`cse1.systems.scenarios.Scenario` or a scenario file) is not acceptable.

    Raised for files: the message names the file, the key path (e.g. ``ship[2].speed``) and
    the bad value.
    """


class NonFiniteParameterError(NonFiniteError, ParameterError):
    """A scalar parameter is NaN or infinite (both a NonFiniteError and a ParameterError)."""


class ModelError(Cse1Error):
    """A MuJoCo model does not have what cse1 needs (joints, actuators, bodies)."""


class ModelNotFoundError(ModelError, FileNotFoundError):
    """The MJCF file given as the model does not exist."""


class SimulationDivergedError(Cse1Error, FloatingPointError):
    """The simulated state became non-finite or left the physically plausible range."""


class ConvergenceError(Cse1Error, RuntimeError):
    """An iteration (a steady state, a search) did not converge within its limits."""


class SystemDependencyError(Cse1Error, RuntimeError):
    """A system library (for example OSMesa for offscreen rendering) is missing."""


class RunTimeoutError(Cse1Error, TimeoutError):
    """A simulation run exceeded the wall-clock time it was given (``wall_timeout``)."""
