"""cse1.checks: the shared validators and the parameters base (one way to validate)."""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil

import numpy as np
import pytest

import cse1
from cse1 import checks
from cse1.errors import Cse1Error, NonFiniteError, ParameterError, ShapeError


def _parameter_classes():
    out = []
    for m in pkgutil.walk_packages(cse1.__path__, "cse1."):
        if ".grading." in m.name or m.name.endswith("__main__"):
            continue
        mod = importlib.import_module(m.name)
        for name, obj in vars(mod).items():
            if (isinstance(obj, type) and obj.__module__ == mod.__name__ and dataclasses.is_dataclass(obj)
                    and name.endswith(("Params", "Gains"))):
                out.append(obj)
    return out


CLASSES = _parameter_classes()


def test_every_parameter_class_is_found():
    names = {c.__name__ for c in CLASSES}
    assert {"VesselParams", "HybridAStarParams", "PlannerParams", "ObserverGains", "GNCParams"} <= names
    assert len(CLASSES) >= 17


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_parameter_class_has_the_validated_replace(cls):
    assert issubclass(cls, checks.Params) and cls.__dataclass_params__.frozen
    p = cls()
    field = dataclasses.fields(cls)[0].name
    assert p.replace() == p or not cls.__dataclass_params__.eq  # a copy, unchanged
    with pytest.raises(ParameterError, match=f"unknown field 'no_such_field' of {cls.__name__}"):
        p.replace(no_such_field=1)
    with pytest.raises(Cse1Error):  # validated like a new instance (a string is nobody's value)
        p.replace(**{field: "not a value"})


def test_replace_returns_a_changed_copy():
    from cse1.guidance.los import LOSParams

    a = LOSParams()
    b = a.replace(lookahead=4.5)
    assert (a.lookahead, b.lookahead) == (3.0, 4.5) and type(b) is LOSParams


def test_grid_validators():
    assert checks.cell_size((3, 2.5)) == (3.0, 2.5)
    with pytest.raises(ParameterError, match=r"cell\[1\] \(dY\)"):
        checks.cell_size((3.0, -1.0))
    with pytest.raises(ShapeError, match="pair"):
        checks.cell_size(3.0)
    occ = checks.occupancy_grid([[0, 1], [1, 0]])
    assert occ.dtype == bool and occ.tolist() == [[False, True], [True, False]]
    with pytest.raises(ParameterError, match="boolean"):
        checks.occupancy_grid([[0, 2]])
    with pytest.raises(ShapeError, match="2-D"):
        checks.occupancy_grid([1, 0])
    assert checks.vector([1, 2], 2, "p", "a point") == (1.0, 2.0)
    with pytest.raises(NonFiniteError, match="p must be finite"):
        checks.vector([1, np.nan], 2, "p", "a point")
    assert checks.integer(np.int64(5), "n", 1) == 5
    for bad in (True, 2.0, 0):
        with pytest.raises(ParameterError, match="n must be"):
            checks.integer(bad, "n", 1)


def test_as_points():
    pts = checks.as_points([1.0, 2.0], "wp")
    assert pts.shape == (1, 2) and not pts.flags.writeable
    assert checks.as_points([], "wp", allow_empty=True).shape == (0, 2)
    with pytest.raises(ShapeError, match="wp must hold at least one point"):
        checks.as_points(np.zeros((0, 2)), "wp")
    with pytest.raises(ShapeError, match=r"wp must be \(n, 2\)"):
        checks.as_points([[1, 2, 3]], "wp")


def test_array():
    a = checks.array([1, 2, 3], (3,), "eta")
    assert a.dtype == float and a.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ShapeError, match=r"eta must have shape \(3,\), got shape \(2,\)"):
        checks.array([1, 2], (3,), "eta")
    with pytest.raises(ShapeError, match="eta must be 3 numbers"):
        checks.array("abc", (3,), "eta")
    with pytest.raises(NonFiniteError, match="eta must be finite"):
        checks.array([1, np.inf, 0], (3,), "eta")
    with pytest.raises(ParameterError):  # also a ParameterError (NonFiniteParameterError)
        checks.array([np.nan, 0, 0], (3,), "eta")
