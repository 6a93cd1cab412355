"""Input checks shared by the cse1 modules: one place for "a finite number", "positive", ...

Each raises an exception of :mod:`cse1.errors` naming the argument and the bad value. A
non-finite number raises :class:`~cse1.errors.NonFiniteParameterError`, which is both a
``NonFiniteError`` and a ``ParameterError``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike

from cse1.errors import NonFiniteError, NonFiniteParameterError, ParameterError, ShapeError

__all__ = ["Params", "real", "positive", "non_negative", "integer", "matrix3", "vector", "array", "cell_size", "occupancy_grid",
           "as_points", "json_safe"]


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


def matrix3(value: ArrayLike, name: str) -> np.ndarray:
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


def integer(value: Any, name: str, minimum: int) -> int:
    """``value`` as an int >= ``minimum``; bools and floats are rejected."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    if int(value) < minimum:
        raise ParameterError(f"{name} must be at least {minimum}, got {value!r}")
    return int(value)


def array(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``value`` as a finite float array of exactly ``shape`` (``np.asarray``: no copy of a float
    array); a non-finite entry raises :class:`~cse1.errors.NonFiniteParameterError`."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        what = f"{shape[0]} numbers" if len(shape) == 1 else f"an array of shape {shape}"
        raise ShapeError(f"{name} must be {what}, got {value!r}") from None
    if a.shape != shape:
        raise ShapeError(f"{name} must have shape {shape}, got shape {a.shape}: {value!r}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteParameterError(f"{name} must be finite, got {value!r}")
    return a


def cell_size(cell: ArrayLike) -> tuple[float, float]:
    """``cell`` as a pair (dX, dY) of positive floats [m] (a grid's cell size)."""
    try:
        a, b = cell
    except (TypeError, ValueError):
        raise ShapeError(f"cell must be a pair (dX, dY) [m], got {cell!r}") from None
    return positive(a, "cell[0] (dX)", "m"), positive(b, "cell[1] (dY)", "m")


def occupancy_grid(occupancy: ArrayLike) -> np.ndarray:
    """``occupancy`` as a non-empty 2-D bool grid (0/1 accepted); ``grid[i, j]`` is the cell
    centred at ((i + 1/2) dX, (j + 1/2) dY)."""
    occ = np.asarray(occupancy)
    if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
        raise ShapeError(f"occupancy must be a non-empty 2-D (nx, ny) grid, got shape {occ.shape}")
    if occ.dtype != bool:
        if occ.dtype.kind not in "biuf" or not np.all(np.isin(occ, (0, 1))):
            raise ParameterError("occupancy must be a boolean grid (or 0/1), got other values")
        occ = occ.astype(bool)
    return occ


def vector(value: ArrayLike, n: int, name: str, what: str) -> tuple[float, ...]:
    """``value`` as a tuple of ``n`` finite floats; ``what`` describes it in the error."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be {what}, got {value!r}") from None
    if arr.shape != (n,):
        raise ShapeError(f"{name} must be {what}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, got {arr.tolist()}")
    return tuple(float(v) for v in arr)


def as_points(value: ArrayLike, name: str, allow_empty: bool = False) -> np.ndarray:
    """``value`` as a finite (n, 2) float array of North-East points (a read-only copy).

    Raises ShapeError / NonFiniteError naming ``name``; ``allow_empty`` accepts no points.
    """
    try:
        arr = np.array(value, dtype=float)  # a copy: later changes by the caller do not leak in
    except (TypeError, ValueError):
        raise ShapeError(f"{name} must be (n, 2) North-East points [m], got {value!r}") from None
    if allow_empty and arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.ndim == 1 and arr.size == 2:
        arr = arr.reshape(1, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ShapeError(f"{name} must be (n, 2) North-East points [m], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, found NaN or inf")
    if arr.shape[0] == 0 and not allow_empty:
        raise ShapeError(f"{name} must hold at least one point")
    arr.setflags(write=False)
    return arr


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None, recursively (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


class Params:
    """Base of cse1's frozen parameter dataclasses (``*Params``, ``*Gains``): defaults are the
    thesis' values, each subclass validates its fields in ``__post_init__``, and :meth:`replace`
    gives a validated copy.

    Examples
    --------
    >>> from cse1.guidance.los import LOSParams
    >>> LOSParams().replace(lookahead=4.0).lookahead
    4.0
    >>> LOSParams().replace(look_ahead=4.0)
    Traceback (most recent call last):
    ...
    cse1.errors.ParameterError: unknown field 'look_ahead' of LOSParams; its fields: ...
    """

    __slots__ = ()

    def replace(self, **changes: Any) -> Self:
        """A copy with some fields changed, validated like a new instance; an unknown field
        raises :class:`~cse1.errors.ParameterError` naming it."""
        known = [f.name for f in dataclasses.fields(self)]
        for k in changes:
            if k not in known:
                raise ParameterError(f"unknown field {k!r} of {type(self).__name__}; its fields: {', '.join(known)}")
        return dataclasses.replace(self, **changes)
