"""Checks on what a student's function returned, shared by the graded tests of every lesson.

Each raises AssertionError with a message for the student (the grader shows it), never a
traceback from deep inside the test.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["array", "number"]


def number(value, what: str, kind: str = "a number") -> float:
    """``value`` as one finite float; ``what`` names the call, ``kind`` what was expected."""
    if isinstance(value, (bool, np.bool_)):
        raise AssertionError(f"{what} should return {kind}, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"{what} should return {kind}, got {type(value).__name__}: {value!r}") from None
    assert arr.size == 1, f"{what} should return one number, got {value!r}"
    x = float(arr.reshape(()))
    assert math.isfinite(x), f"{what} returned {x!r} (NaN or inf)"
    return x


def array(value, shape: tuple, what: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape``; ``what`` names the call."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"{what} should return numbers (a numpy array of shape {shape}), "
                             f"got {type(value).__name__}: {value!r}") from None
    assert arr.shape == shape, f"{what} should return an array of shape {shape}, got shape {arr.shape}: {arr!r}"
    assert np.all(np.isfinite(arr)), f"{what} returned NaN or inf: {arr!r}"
    return arr
