"""cse1.course.grading.wire: plain data from the student's child to the trusted parent.

Round trips of every plain type, and the hostile messages a child could write instead:
each gives a WireError (never another exception, never a student object)."""

from __future__ import annotations

import base64
import json
import math

import numpy as np
import pytest

from cse1.course.grading.wire import DTYPES, NotPlainData, WireError, WireLimits, decode, encode

ROUND_TRIP = [
    None, True, False, 0, -7, 2**80, 1.5, -0.0, math.inf, -math.inf, "", "ψ = 0.3 rad",
    [1, [2.0, "x"]], (1, (2, 3)), {"a": 1, 2: [3.0], 1.5: None}, [],
]


@pytest.mark.parametrize("value", ROUND_TRIP, ids=repr)
def test_plain_values_round_trip_with_their_types(value):
    out = decode(encode(value))
    assert out == value and type(out) is type(value)


def test_nan_round_trips():
    assert math.isnan(decode(encode(float("nan"))))


@pytest.mark.parametrize("dtype", ["f8", "f4", "i8", "i1", "u2", "c16", "b1", ">f8"])
def test_arrays_round_trip_read_only_and_native(dtype):
    a = (np.arange(12).reshape(3, 4) % 3 == 1) if dtype == "b1" else np.arange(12).reshape(3, 4).astype(dtype)
    out = decode(encode(a))
    assert isinstance(out, np.ndarray) and type(out) is np.ndarray
    assert out.shape == (3, 4) and np.array_equal(out, a) and out.dtype.kind == a.dtype.kind
    assert out.dtype.isnative and not out.flags.writeable


def test_numpy_scalars_become_python_numbers():
    assert decode(encode(np.float64(2.5))) == 2.5 and type(decode(encode(np.float64(2.5)))) is float
    assert type(decode(encode(np.int32(3)))) is int and type(decode(encode(np.bool_(True)))) is bool
    assert decode(encode(np.float64(np.nan))) != decode(encode(np.float64(np.nan)))  # NaN is NaN


class AlwaysEqual:
    def __eq__(self, other):
        return True


class Sub(float):
    def __eq__(self, other):
        return True


class Arr(np.ndarray):
    pass


@pytest.mark.parametrize("value, where", [
    (AlwaysEqual(), "result is a"),
    (Sub(1.0), "result is a"),
    ([1, AlwaysEqual()], r"result\[1\] is a"),
    ({"k": {1, 2}}, r"result\['k'\] is a builtins.set"),
    (np.zeros(3).view(Arr), "result is a"),
    (np.array(["a", "b"]), "dtype <U1"),
    (np.array([object()]), "dtype object"),
    ({(1, 2): 3}, "dict key of type tuple"),
])
def test_encode_refuses_what_is_not_plain_data(value, where):
    with pytest.raises(NotPlainData, match=where):
        encode(value)


def _arr(code, shape, raw: bytes):
    return json.dumps(["a", code, shape, base64.b64encode(raw).decode()])


HOSTILE = [
    (b"\xff\xfe not utf-8", "not UTF-8"),
    ("not json", "not valid JSON"),
    ('["f", NaN]', "not valid JSON"),
    ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    (json.dumps(["l", [["l", [["l", []]]]]]), None),  # fine: three levels
    ('{"score": 100}', "malformed entry"),
    ('["pickle", "gASV"]', "unknown tag 'pickle'"),
    ('["__import__"]', "unknown tag"),
    ('["i", "12e3"]', "an int entry holds"),
    ('["i", "' + "9" * 500 + '"]', "digits"),
    ('["f", "1.5"]', "a float entry holds"),
    ('["b", 1]', "a bool entry holds"),
    ('["s", 5]', "a str entry holds"),
    ('["n", 1]', "takes 0 argument"),
    ('["d", [[["s", "k"]]]]', r"dict item must be \[key, value\]"),
    ('["d", [[["l", []], ["n"]]]]', "dict key must be"),
    (_arr("O", [1], b"\0" * 8), "dtype 'O'"),
    (_arr("f8", [2, 2], b"\0" * 8), "needs 32 bytes, got 8"),
    (_arr("f8", [10**9, 10**9], b""), "more than"),
    (_arr("f8", [-1], b""), "non-negative ints"),
    (_arr("b1", [2], b"\x01\x07"), "other than 0 and 1"),
    ('["a", "f8", [1], "!!!!"]', "not valid base64"),
    ('["a", "f8", [1], "' + "A" * 10_000 + '"]', "not base64 text of its size"),
]


@pytest.mark.parametrize("text, why", HOSTILE, ids=lambda x: repr(x)[:40])
def test_decode_refuses_hostile_messages_with_a_wire_error(text, why):
    if why is None:
        assert decode(text) == [[[]]]
        return
    with pytest.raises(WireError, match=why):
        decode(text)


def test_limits_bound_size_depth_items_and_strings():
    lim = WireLimits(max_bytes=1000, max_depth=3, max_items=10, max_string=5)
    with pytest.raises(WireError, match="more than 1000"):
        decode("x" * 1001, lim)
    with pytest.raises(WireError, match="nested more than 3"):
        decode(encode([[[[1]]]]), lim)
    with pytest.raises(WireError, match="more than 10 entries"):
        decode(encode(list(range(11))), lim)
    with pytest.raises(WireError, match="more than 10 entries"):
        decode(encode(np.zeros(11)), lim)
    with pytest.raises(WireError, match="more than 5"):
        decode(encode("abcdef"), lim)
    assert decode(encode([[[1]]]), lim) == [[[1]]]


def test_every_allowed_dtype_round_trips():
    for code in DTYPES:
        a = np.ones(3, dtype=bool if code == "b1" else code)
        assert np.array_equal(decode(encode(a)), a)
