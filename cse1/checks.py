"""Input checks shared by the cse1 modules: one place for "a finite number", "positive", ...

Each raises an exception of :mod:`cse1.errors` naming the argument and the bad value. A
non-finite number raises :class:`~cse1.errors.NonFiniteParameterError`, which is both a
``NonFiniteError`` and a ``ParameterError``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import NonFiniteParameterError, ParameterError

__all__ = ["real", "positive", "non_negative"]


def real(value: Any, name: str, unit: str = "-") -> float:
    """``value`` as a finite float; bools, strings and arrays are rejected."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{name} must be a real number [{unit}], got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise NonFiniteParameterError(f"{name} must be finite, got {value!r} {unit}")
    return v


def positive(value: Any, name: str, unit: str = "-") -> float:
    """``value`` as a finite float > 0."""
    v = real(value, name, unit)
    if v <= 0.0:
        raise ParameterError(f"{name} must be positive, got {value!r} {unit}")
    return v


def non_negative(value: Any, name: str, unit: str = "-") -> float:
    """``value`` as a finite float >= 0."""
    v = real(value, name, unit)
    if v < 0.0:
        raise ParameterError(f"{name} must be non-negative, got {value!r} {unit}")
    return v
