"""Input checks shared by the cse1 modules: one place for "a finite number", "positive", ...

Each raises an exception of :mod:`cse1.errors` naming the argument and the bad value. A
non-finite number raises :class:`~cse1.errors.NonFiniteParameterError`, which is both a
``NonFiniteError`` and a ``ParameterError``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from cse1.errors import NonFiniteError, NonFiniteParameterError, ParameterError, ShapeError

__all__ = ["real", "positive", "non_negative", "matrix3", "json_safe"]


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


def matrix3(value: Any, name: str) -> np.ndarray:
    """``value`` as a finite 3x3 float matrix; a (3,) vector is taken as its diagonal."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be a 3x3 matrix or its diagonal (3,), got {value!r}") from None
    if a.shape == (3,):
        a = np.diag(a)
    if a.shape != (3, 3):
        raise ShapeError(f"{name} must be a 3x3 matrix or its diagonal (3,), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{name} must be finite, got {a.tolist()!r}")
    return a


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None, recursively (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj
