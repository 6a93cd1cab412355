"""What the graded tests of every lesson (``lessons/lessonNN.py``) share.

Checks on what a student's function returned (:func:`number`, :func:`array`, :func:`parts`,
:func:`numbers`) raise AssertionError with a message for the student (the grader shows it),
never a traceback from deep inside the test. The truths (:func:`rotation`, :func:`to_body`,
:func:`to_ned`, :func:`wrap`, :func:`same_angle`) are built here from their definitions, not
taken from cse1. :func:`floats` and :func:`fmt` make test inputs and messages.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

__all__ = ["array", "floats", "fmt", "number", "numbers", "parts", "rotation", "same_angle", "to_body",
           "to_ned", "wrap"]

_COUNT = {2: "a pair", 3: "three values", 4: "four values"}


# --------------------------------------------------------------------------------------------
# checks on a student's return value
# --------------------------------------------------------------------------------------------

def number(value, what: str, kind: str = "a number") -> float:
    """A student's return value as one finite float.

    Parameters
    ----------
    value
        What the student's function returned: a number, or anything numpy reads as exactly one
        number (``[2.0]``, a 0-d array). A bool is refused.
    what : str
        The call, for the message (``"froude_number(0.2, 1.105)"``).
    kind : str
        What was expected, for the message (``"a number (an angle in rad)"``).

    Returns
    -------
    float

    Raises
    ------
    AssertionError
        ``value`` is a bool, not numeric, not exactly one number, NaN or inf.
    """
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


def array(value, shape: tuple[int, ...], what: str) -> np.ndarray:
    """A student's return value as a new finite float array of an exact shape.

    Parameters
    ----------
    value
        What the student's function returned (an array, a list, a tuple ...). It is copied, so
        a student's buffer changed by a later call does not change what was checked.
    shape : tuple of int
        The shape it must have: ``(3,)`` for a vector of three numbers, ``(3, 3)`` for a matrix.
    what : str
        The call (or the part of its result), for the message.

    Returns
    -------
    numpy.ndarray
        Of ``shape``, dtype float.

    Raises
    ------
    AssertionError
        ``value`` is not numeric, has another shape, or holds NaN or inf.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise AssertionError(f"{what} should return numbers (a numpy array of shape {shape}), "
                             f"got {type(value).__name__}: {value!r}") from None
    sep = "\n" if arr.ndim >= 2 else " "  # a matrix is shown on its own lines
    assert arr.shape == shape, f"{what} should return an array of shape {shape}, got shape {arr.shape}:{sep}{arr!r}"
    assert np.all(np.isfinite(arr)), f"{what} returned NaN or inf:{sep}{arr!r}"
    return arr


def parts(value, names: Sequence[str], what: str) -> tuple:
    """The items of a tuple a student's function returned, as ``a, b = value`` unpacks them.

    Parameters
    ----------
    value
        What the student's function returned: a tuple, a list, an array, any iterable.
    names : sequence of str
        The items' names in order, for the message (``("dcpa", "tcpa")``); their number is the
        number of items required.
    what : str
        The call, for the message.

    Returns
    -------
    tuple
        The ``len(names)`` items, unchecked.

    Raises
    ------
    AssertionError
        ``value`` is not iterable, or has fewer or more items than ``names``.
    """
    n = len(names)
    expected = f"{_COUNT.get(n, f'{n} values')} ({', '.join(names)})"
    try:
        items = tuple(itertools.islice(value, n + 1))  # at most one item too many, as unpacking reads
    except (TypeError, ValueError):
        items = None
    if items is None or len(items) != n:
        raise AssertionError(f"{what} should return {expected}, got {type(value).__name__}: {value!r}")
    return items


def numbers(value, names: Sequence[str], what: str) -> tuple[float, ...]:
    """A tuple of numbers a student's function returned: :func:`parts`, then :func:`number` of each.

    Parameters
    ----------
    value
        What the student's function returned.
    names : sequence of str
        The numbers' names in order (``("lo", "hi")``).
    what : str
        The call; item ``k`` is named ``f"{what}[k] (name)"`` in the messages.

    Returns
    -------
    tuple of float

    Raises
    ------
    AssertionError
        As :func:`parts`, or an item is not one finite number.
    """
    items = parts(value, names, what)
    return tuple(number(v, f"{what}[{k}] ({name})") for k, (v, name) in enumerate(zip(items, names)))


# --------------------------------------------------------------------------------------------
# truths: frames and angles
# --------------------------------------------------------------------------------------------

def rotation(psi: float, dim: int = 3) -> np.ndarray:
    """R(psi) of (A.5), from the body frame {b} to {n}.

    Parameters
    ----------
    psi : float
        Heading [rad].
    dim : {3, 2}
        3: the matrix of (A.5) acting on (x, y, psi); 2: its planar block acting on (x, y).

    Returns
    -------
    numpy.ndarray
        ``[[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]]``, or ``[[cos, -sin], [sin, cos]]``.
    """
    c, s = math.cos(psi), math.sin(psi)
    if dim == 2:
        return np.array([[c, -s], [s, c]])
    if dim == 3:
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    raise ValueError(f"dim should be 2 or 3, got {dim!r}")


def to_body(v, psi: float) -> np.ndarray:
    """An {n} vector (North, East, z) as components along the boat's forward and starboard axes.

    R(psi)^T v by geometry, from the boat's unit vectors in {n}, not from :func:`rotation`.

    Parameters
    ----------
    v : sequence of 3 floats
        A force, a velocity or an error in {n}; its third component (yaw) is kept.
    psi : float
        The boat's heading [rad].

    Returns
    -------
    numpy.ndarray
        (forward, starboard, z).
    """
    fwd = (math.cos(psi), math.sin(psi))
    stb = (-math.sin(psi), math.cos(psi))
    return np.array([v[0] * fwd[0] + v[1] * fwd[1], v[0] * stb[0] + v[1] * stb[1], v[2]])


def to_ned(v, psi: float) -> np.ndarray:
    """A body vector (forward, starboard, z) in {n}: forward * fwd + starboard * stb.

    R(psi) v by geometry, the inverse of :func:`to_body`.

    Parameters
    ----------
    v : sequence of 3 floats
        A velocity or a force in the body frame; its third component (yaw) is kept.
    psi : float
        The boat's heading [rad].

    Returns
    -------
    numpy.ndarray
        (North, East, z).
    """
    fwd = (math.cos(psi), math.sin(psi))
    stb = (-math.sin(psi), math.cos(psi))
    return np.array([v[0] * fwd[0] + v[1] * stb[0], v[0] * fwd[1] + v[1] * stb[1], v[2]])


def wrap(a: float) -> float:
    """An angle wrapped to [-pi, pi), as :func:`cse1.physics.frames.wrap_angle`, in scalar arithmetic.

    Parameters
    ----------
    a : float
        Angle [rad].

    Returns
    -------
    float
        ``(a + pi) % (2 pi) - pi``.
    """
    return (a + math.pi) % (2 * math.pi) - math.pi


def same_angle(a: float, b: float, tol: float = 1e-9) -> bool:
    """Whether two angles [rad] are the same heading: ``|wrap(a - b)| < tol``.

    Parameters
    ----------
    a, b : float
        Angles [rad], wrapped or not.
    tol : float
        Tolerance [rad].

    Returns
    -------
    bool
    """
    return abs(wrap(a - b)) < tol


# --------------------------------------------------------------------------------------------
# test inputs and messages
# --------------------------------------------------------------------------------------------

def floats(v) -> np.ndarray:
    """A test input as a new float array.

    Parameters
    ----------
    v
        Numbers, nested lists or an array.

    Returns
    -------
    numpy.ndarray
        A copy, dtype float, so the student's function cannot change the test's own data.
    """
    return np.array(v, dtype=float)


def fmt(v, digits: int = 6) -> str:
    """A vector or a matrix for a message.

    Parameters
    ----------
    v
        A vector, or a 2-D matrix.
    digits : int
        Significant digits of each entry.

    Returns
    -------
    str
        ``"(a, b, c)"`` for a vector, ``"diag(a, b, c)"`` for a diagonal square matrix,
        ``"[(..), (..)]"`` for any other matrix.
    """
    arr = np.asarray(v, dtype=float)
    if arr.ndim == 2:
        if arr.shape[0] == arr.shape[1] and np.allclose(arr, np.diag(np.diag(arr))):
            return "diag" + fmt(np.diag(arr), digits)
        return "[" + ", ".join(fmt(row, digits) for row in arr) + "]"
    return "(" + ", ".join(f"{float(x):.{digits}g}" for x in arr.reshape(-1)) + ")"
