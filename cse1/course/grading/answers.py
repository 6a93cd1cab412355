"""Checks on what a student's function returned, shared by the graded tests of every lesson.

Each raises AssertionError with a message for the student (the grader shows it), never a
traceback from deep inside the test.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["array", "floats", "fmt", "number", "wrap"]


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


def wrap(a: float) -> float:
    """An angle [rad] wrapped to [-pi, pi) (as :func:`cse1.physics.frames.wrap_angle`), in scalar arithmetic."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def floats(v) -> np.ndarray:
    """``v`` as a new float array (test inputs)."""
    return np.array(v, dtype=float)


def fmt(v, digits: int = 6) -> str:
    """A vector as "(a, b, c)", a matrix as "diag(a, b, c)" or "[(..), (..)]", for messages."""
    arr = np.asarray(v, dtype=float)
    if arr.ndim == 2:
        if arr.shape[0] == arr.shape[1] and np.allclose(arr, np.diag(np.diag(arr))):
            return "diag" + fmt(np.diag(arr), digits)
        return "[" + ", ".join(fmt(row, digits) for row in arr) + "]"
    return "(" + ", ".join(f"{float(x):.{digits}g}" for x in arr.reshape(-1)) + ")"
