"""Plain data between the grading parent and the student's child process (issue 15, step 1).

:func:`encode` (in the child) turns what a student's function returned into JSON text that
holds only plain data: None, bools, ints, floats (NaN and infinities included), strings,
lists, tuples, dicts and numpy arrays of numbers or bools. :func:`decode` (in the trusted
parent) is the strict decoder: it never calls back into student code, never unpickles, bounds
the size, the nesting and every array, and raises :class:`WireError` naming what was wrong.
A student's object that is not plain data (an ``__eq__`` that is always true, an array
subclass) is refused by :func:`encode` (:class:`NotPlainData`). Docs: ``docs/course.md``.
"""

from __future__ import annotations

import base64
import binascii
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["WireLimits", "WireError", "NotPlainData", "encode", "decode"]

#: Array dtypes that cross the wire (numpy's ``dtype.str`` without the byte order): bools,
#: signed and unsigned integers, floats and complex numbers.
DTYPES = ("b1", "i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8", "f2", "f4", "f8", "c8", "c16")
_SPECIAL = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


class WireError(ValueError):
    """A message from the child that is not well-formed plain data (the parent's verdict)."""


class NotPlainData(TypeError):
    """A value the child cannot send: not one of the plain types (see the module docstring)."""


@dataclass(frozen=True)
class WireLimits:
    """Bounds the parent puts on one decoded value.

    Parameters
    ----------
    max_bytes : int, default 16 MiB
        Length of the JSON text.
    max_depth : int, default 32
        Nesting of lists, tuples and dicts.
    max_items : int, default 2_000_000
        Container entries and array elements, all together.
    max_string : int, default 100_000
        Characters of one string.
    max_int_digits : int, default 100
        Decimal digits of one integer.
    """

    max_bytes: int = 16 * 2**20
    max_depth: int = 32
    max_items: int = 2_000_000
    max_string: int = 100_000
    max_int_digits: int = 100


# -- the child's side ---------------------------------------------------------------------------
def encode(value: Any) -> str:
    """JSON text of ``value`` as tagged plain data.

    Every value is a JSON list whose first entry is its tag: ``["n"]`` None, ``["b", bool]``,
    ``["i", "digits"]``, ``["f", number or "nan"/"inf"/"-inf"]``, ``["s", text]``,
    ``["l", [...]]`` list, ``["t", [...]]`` tuple, ``["d", [[key, value], ...]]`` dict (keys
    str, int or float), ``["a", dtype, shape, base64]`` array (C order, little endian).
    Only the exact built-in types and numpy's numeric scalars and arrays are taken (subclasses
    are refused: they could behave unlike what they claim to be).

    Raises
    ------
    NotPlainData
        ``value`` holds something else, naming its type and where it is.
    """
    return json.dumps(_enc(value, "result", 0), allow_nan=False, separators=(",", ":"))


def _enc(v: Any, where: str, depth: int) -> list:
    if depth > 64:
        raise NotPlainData(f"{where}: nested more than 64 levels deep")
    t = type(v)
    if v is None:
        return ["n"]
    if t is bool or t is np.bool_:
        return ["b", bool(v)]
    if t is int or isinstance(v, np.integer) and t.__module__ == "numpy":
        return ["i", str(int(v))]
    if t is float or isinstance(v, np.floating) and t.__module__ == "numpy":
        x = float(v)
        return ["f", x if math.isfinite(x) else ("nan" if math.isnan(x) else ("inf" if x > 0 else "-inf"))]
    if t is str:
        return ["s", v]
    if t is list or t is tuple:
        return ["l" if t is list else "t", [_enc(x, f"{where}[{k}]", depth + 1) for k, x in enumerate(v)]]
    if t is dict:
        items = []
        for k, x in v.items():
            if type(k) not in (str, int, float):
                raise NotPlainData(f"{where}: a dict key of type {type(k).__name__} (only str, int, float)")
            items.append([_enc(k, f"{where} key", depth + 1), _enc(x, f"{where}[{k!r}]", depth + 1)])
        return ["d", items]
    if t is np.ndarray:
        return _enc_array(v, where)
    if isinstance(v, (np.complexfloating,)) and t.__module__ == "numpy":
        return _enc_array(np.asarray(v), where)
    raise NotPlainData(f"{where} is a {t.__module__}.{t.__qualname__}, not plain data "
                       "(numbers, strings, lists, tuples, dicts, numpy arrays)")


def _enc_array(a: np.ndarray, where: str) -> list:
    code = a.dtype.str[1:] if a.dtype.kind != "b" else "b1"
    if code not in DTYPES:
        raise NotPlainData(f"{where} is an array of dtype {a.dtype}, not of numbers or bools")
    data = np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<") if a.dtype.kind != "b" else bool)
    return ["a", code, list(a.shape), base64.b64encode(data.tobytes()).decode("ascii")]


# -- the parent's side --------------------------------------------------------------------------
def decode(text: str | bytes, limits: WireLimits = WireLimits()) -> Any:
    """The plain value of a message from :func:`encode`, checked against ``limits``.

    Returns None, bool, int, float, str, list, tuple, dict or a read-only ``numpy.ndarray``
    (dtype one of :data:`DTYPES`), built by this function alone.

    Raises
    ------
    WireError
        Not UTF-8, not JSON, too large, too deep, an unknown tag, a malformed entry, or an
        array whose data does not match its dtype and shape.
    """
    if isinstance(text, (bytes, bytearray)):
        if len(text) > limits.max_bytes:
            raise WireError(f"the message has {len(text)} bytes, more than {limits.max_bytes}")
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as e:
            raise WireError(f"the message is not UTF-8 ({e.reason} at byte {e.start})") from None
    if not isinstance(text, str):
        raise WireError(f"the message must be text, got {type(text).__name__}")
    if len(text) > limits.max_bytes:
        raise WireError(f"the message has {len(text)} characters, more than {limits.max_bytes}")
    try:
        tree = json.loads(text, parse_constant=_no_constant)
    except RecursionError:  # json's parser recurses; the interpreter's limit stops it
        raise WireError("the message is nested too deeply to parse") from None
    except ValueError as e:
        raise WireError(f"the message is not valid JSON ({e})") from None
    return _Decoder(limits).value(tree, 0)


def _no_constant(name: str):
    raise ValueError(f"bare {name} is not allowed")


class _Decoder:
    """One decoding, counting what it has built against the limits."""

    def __init__(self, limits: WireLimits) -> None:
        self.limits, self.items = limits, 0

    def _count(self, n: int) -> None:
        self.items += n
        if self.items > self.limits.max_items:
            raise WireError(f"the message holds more than {self.limits.max_items} entries")

    def value(self, node: Any, depth: int) -> Any:
        if depth > self.limits.max_depth:
            raise WireError(f"the value is nested more than {self.limits.max_depth} levels deep")
        if type(node) is not list or not node or type(node[0]) is not str:
            raise WireError(f"malformed entry {_short(node)}")
        tag, args = node[0], node[1:]
        method = getattr(self, "_" + tag, None) if tag in "nbifsltda" and len(tag) == 1 else None
        if method is None:
            raise WireError(f"unknown tag {tag!r}")
        return method(args, depth)

    def _n(self, args: list, depth: int) -> None:
        _arity(args, 0, "n")
        return None

    def _b(self, args: list, depth: int) -> bool:
        _arity(args, 1, "b")
        if type(args[0]) is not bool:
            raise WireError(f"a bool entry holds {_short(args[0])}")
        return args[0]

    def _i(self, args: list, depth: int) -> int:
        _arity(args, 1, "i")
        s = args[0]
        digits = s[1:] if type(s) is str and s.startswith("-") else s
        if type(s) is not str or not digits.isascii() or not digits.isdigit():
            raise WireError(f"an int entry holds {_short(s)}")
        if len(digits) > self.limits.max_int_digits:
            raise WireError(f"an int of {len(digits)} digits, more than {self.limits.max_int_digits}")
        return int(s)

    def _f(self, args: list, depth: int) -> float:
        _arity(args, 1, "f")
        x = args[0]
        if type(x) is str and x in _SPECIAL:
            return _SPECIAL[x]
        if type(x) not in (int, float) or (type(x) is float and not math.isfinite(x)):
            raise WireError(f"a float entry holds {_short(x)}")
        return float(x)

    def _s(self, args: list, depth: int) -> str:
        _arity(args, 1, "s")
        if type(args[0]) is not str:
            raise WireError(f"a str entry holds {_short(args[0])}")
        if len(args[0]) > self.limits.max_string:
            raise WireError(f"a string of {len(args[0])} characters, more than {self.limits.max_string}")
        return args[0]

    def _items(self, args: list, tag: str) -> list:
        _arity(args, 1, tag)
        if type(args[0]) is not list:
            raise WireError(f"a {tag} entry holds {_short(args[0])}")
        self._count(len(args[0]))
        return args[0]

    def _l(self, args: list, depth: int) -> list:
        return [self.value(x, depth + 1) for x in self._items(args, "l")]

    def _t(self, args: list, depth: int) -> tuple:
        return tuple(self.value(x, depth + 1) for x in self._items(args, "t"))

    def _d(self, args: list, depth: int) -> dict:
        out = {}
        for pair in self._items(args, "d"):
            if type(pair) is not list or len(pair) != 2:
                raise WireError(f"a dict item must be [key, value], got {_short(pair)}")
            key = self.value(pair[0], depth + 1)
            if type(key) not in (str, int, float):
                raise WireError(f"a dict key must be str, int or float, got {type(key).__name__}")
            out[key] = self.value(pair[1], depth + 1)
        return out

    def _a(self, args: list, depth: int) -> np.ndarray:
        _arity(args, 3, "a")
        code, shape, data = args
        if type(code) is not str or code not in DTYPES:
            raise WireError(f"an array of dtype {_short(code)}; allowed: {', '.join(DTYPES)}")
        if (type(shape) is not list or len(shape) > self.limits.max_depth
                or any(type(n) is not int or n < 0 for n in shape)):
            raise WireError(f"an array shape must be a list of non-negative ints, got {_short(shape)}")
        size = math.prod(shape)
        self._count(size)
        dtype = np.dtype(bool) if code == "b1" else np.dtype("<" + code)
        if type(data) is not str or len(data) > 4 * (size * dtype.itemsize + 2) // 3 + 4:
            raise WireError("an array's data is not base64 text of its size")
        try:
            raw = base64.b64decode(data, validate=True)
        except (binascii.Error, ValueError):
            raise WireError("an array's data is not valid base64") from None
        need = size * dtype.itemsize
        if len(raw) != need:
            raise WireError(f"an array of shape {tuple(shape)} and dtype {code} needs {need} bytes, "
                            f"got {len(raw)}")
        if code == "b1" and not np.all(np.frombuffer(raw, dtype=np.uint8) <= 1):
            raise WireError("a bool array holds bytes other than 0 and 1")
        a = np.frombuffer(raw, dtype=dtype).reshape(shape).astype(dtype.newbyteorder("="), copy=True)
        a.setflags(write=False)
        return a


def _arity(args: list, n: int, tag: str) -> None:
    if len(args) != n:
        raise WireError(f"a {tag!r} entry takes {n} argument(s), got {len(args)}")


def _short(x: Any) -> str:
    r = repr(x)
    return r if len(r) <= 60 else r[:57] + "..."
