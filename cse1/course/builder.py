"""The course machinery: solution notebooks → student notebooks, fallbacks, fast mode.

``course/solutions/NN_name.ipynb`` are the source of truth: complete lessons whose solutions sit
between ``### BEGIN SOLUTION`` and ``### END SOLUTION`` (nbgrader's convention, :data:`BEGIN`,
:data:`END`) in code cells tagged ``exercise`` (:data:`EXERCISE_TAG`), with ``# HINT:`` lines.
:func:`build` (``cse1 course build``, ``make student``) generates ``lessons/NN_name.ipynb``:
each solution region becomes ``raise NotImplementedError(<hint>)`` (:func:`stub_source`,
:func:`student_notebook`), outputs are cleared and cells tagged ``solution``
(:data:`SOLUTION_TAG`) dropped. :func:`fallback` lets a stub notebook run end to end on the
``cse1`` reference implementation (with a notice) while the student's function raises
``NotImplementedError``; :func:`fast_mode` reads ``CSE1_FAST=1`` (short runs, tiny videos).
Paths: :func:`repo_root`, :func:`solutions_dir`, :func:`lessons_dir`. Docs: ``docs/course.md``.
"""

from __future__ import annotations

import copy
import json
import os
import re
from pathlib import Path
from typing import Callable

from cse1.errors import InputError, ParameterError

__all__ = [
    "BEGIN",
    "END",
    "EXERCISE_TAG",
    "SOLUTION_TAG",
    "fast_mode",
    "fallback",
    "stub_source",
    "student_notebook",
    "build",
    "repo_root",
    "solutions_dir",
    "lessons_dir",
    "CourseError",
]

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
HINT = "# HINT:"
EXERCISE_TAG = "exercise"
SOLUTION_TAG = "solution"  # cells kept only in the solution notebooks
STUB_MESSAGE = "Exercise not done yet: {hint}"


class CourseError(InputError):
    """A solution notebook does not follow the course conventions."""


def repo_root() -> Path:
    """The repository (or installed data) root holding ``course/`` and ``lessons/``."""
    return Path(__file__).resolve().parents[2]


def solutions_dir() -> Path:
    return repo_root() / "course" / "solutions"


def lessons_dir() -> Path:
    return repo_root() / "lessons"


def fast_mode() -> bool:
    """True when ``CSE1_FAST`` is set to a true value (short runs, tiny videos)."""
    return os.environ.get("CSE1_FAST", "").strip().lower() not in ("", "0", "false", "no", "off")


# --------------------------------------------------------------------------------------------
# fallbacks for unfinished exercises
# --------------------------------------------------------------------------------------------

_NOTICED: set[str] = set()


def fallback(student: Callable, reference: Callable, name: str | None = None) -> Callable:
    """Call ``student``; while it raises NotImplementedError, use ``reference`` instead.

    The first fallback of each function prints a notice, so it is visible that the reference
    (not the student's code) produced what follows.

    Parameters
    ----------
    student : callable
        The student's exercise function (may still be a stub).
    reference : callable
        The ``cse1`` function with the same signature and meaning.
    name : str, optional
        Name shown in the notice (default: the student function's name).
    """
    if not callable(student) or not callable(reference):
        raise ParameterError("fallback needs two callables (the student's function and the reference)")
    label = name or getattr(student, "__name__", "exercise")
    ref_label = f"{getattr(reference, '__module__', '')}.{getattr(reference, '__qualname__', 'reference')}".lstrip(".")

    code = getattr(student, "__code__", None)

    def call(*args, **kwargs):
        try:
            return student(*args, **kwargs)
        except NotImplementedError as exc:
            # fall back only for the student's own stub, not for a NotImplementedError raised
            # deeper down (e.g. by another unfinished function it calls)
            tb = exc.__traceback__
            while tb is not None and tb.tb_next is not None:
                tb = tb.tb_next
            if code is not None and tb is not None and tb.tb_frame.f_code is not code:
                raise
            if label not in _NOTICED:
                _NOTICED.add(label)
                print(f"NOTICE: {label}() is not implemented yet; using the reference {ref_label}() "
                      "so that the rest of the lesson runs. Solve the exercise and re-run to use yours.")
            return reference(*args, **kwargs)

    call.__name__ = label
    call.__doc__ = getattr(student, "__doc__", None)
    call.student, call.reference = student, reference  # type: ignore[attr-defined]
    return call


# --------------------------------------------------------------------------------------------
# solution -> student
# --------------------------------------------------------------------------------------------


def _lines(source) -> list[str]:
    if isinstance(source, list):
        source = "".join(source)
    return source.splitlines()


def stub_source(source: str, where: str = "cell") -> str:
    """The student version of an exercise cell's source: solution regions become stubs.

    Each ``### BEGIN SOLUTION`` … ``### END SOLUTION`` region is replaced by
    ``raise NotImplementedError("Exercise not done yet: <hint>")`` at the indentation of the
    BEGIN line; the hint is the text of the region's ``# HINT:`` lines (joined), or a generic one.

    Raises
    ------
    CourseError
        Unbalanced or nested markers (``where`` names the cell in the message).
    """
    out: list[str] = []
    inside = False
    indent = ""
    hints: list[str] = []
    for k, line in enumerate(_lines(source), 1):
        stripped = line.strip()
        if stripped.startswith(BEGIN):
            if inside:
                raise CourseError(f"{where}, line {k}: nested '{BEGIN}'")
            inside, hints = True, []
            indent = line[: len(line) - len(line.lstrip())]
            if not indent:
                raise CourseError(
                    f"{where}, line {k}: '{BEGIN}' at the top level of the cell; put solution regions "
                    "inside function bodies, so that the stub raises when called, not when the cell runs"
                )
            continue
        if stripped.startswith(END):
            if not inside:
                raise CourseError(f"{where}, line {k}: '{END}' without '{BEGIN}'")
            inside = False
            hint = " ".join(hints) if hints else "fill in this function (see the text above)"
            out.append(f"{indent}raise NotImplementedError({STUB_MESSAGE.format(hint=hint)!r})")
            continue
        if inside:
            if stripped.startswith(HINT):
                hints.append(stripped[len(HINT):].strip())
            continue
        out.append(line)
    if inside:
        raise CourseError(f"{where}: '{BEGIN}' without '{END}'")
    return "\n".join(out)


def _tags(cell) -> list[str]:
    return list(cell.get("metadata", {}).get("tags", []))


def student_notebook(nb: dict, name: str = "notebook") -> dict:
    """The student version of a solution notebook (a new dict; the input is not changed)."""
    if not isinstance(nb, dict) or "cells" not in nb:
        raise CourseError(f"{name} is not a Jupyter notebook (no 'cells')")
    out = copy.deepcopy(nb)
    cells = []
    n_exercises = 0
    for k, cell in enumerate(out["cells"]):
        tags = _tags(cell)
        if SOLUTION_TAG in tags:
            continue
        src = "".join(cell.get("source", []) if isinstance(cell.get("source"), list) else cell.get("source", ""))
        if cell.get("cell_type") == "code":
            if EXERCISE_TAG in tags:
                if BEGIN not in src:
                    raise CourseError(f"{name}, cell {k}: tagged '{EXERCISE_TAG}' but has no '{BEGIN}' region")
                src = stub_source(src, where=f"{name}, cell {k}")
                n_exercises += 1
            elif BEGIN in src or END in src:
                raise CourseError(f"{name}, cell {k}: solution markers in a cell not tagged '{EXERCISE_TAG}'")
            cell["outputs"] = []
            cell["execution_count"] = None
        elif BEGIN in src or END in src:
            raise CourseError(f"{name}, cell {k}: solution markers in a {cell.get('cell_type')} cell")
        cell["source"] = src
        cell.get("metadata", {}).pop("execution", None)
        cells.append(cell)
    if n_exercises == 0:
        raise CourseError(f"{name} has no exercise cells (code cells tagged '{EXERCISE_TAG}')")
    out["cells"] = cells
    out.setdefault("metadata", {})["cse1"] = {"lesson": name[:2], "generated_from": name,
                                             "note": "generated by `cse1 course build`; edit the solution notebook instead"}
    return out


def _dumps(nb: dict) -> str:
    return json.dumps(nb, indent=1, ensure_ascii=False, sort_keys=True) + "\n"


def build(solutions: str | os.PathLike | None = None, lessons: str | os.PathLike | None = None,
          check: bool = False) -> list[Path]:
    """Generate ``lessons/NN_*.ipynb`` from ``course/solutions/NN_*.ipynb``.

    Parameters
    ----------
    solutions, lessons : path, optional
        Source and target folders (default: the repository's).
    check : bool
        Do not write; raise CourseError if a committed student notebook differs from what would
        be generated (used by the tests).

    Returns
    -------
    list of Path
        The student notebooks written (or checked).
    """
    src_dir = Path(solutions) if solutions is not None else solutions_dir()
    dst_dir = Path(lessons) if lessons is not None else lessons_dir()
    if not src_dir.is_dir():
        raise CourseError(f"no solutions folder at {str(src_dir)!r}")
    sources = sorted(p for p in src_dir.glob("*.ipynb") if re.match(r"\d\d_", p.name))
    if not sources:
        raise CourseError(f"no lesson notebooks (NN_name.ipynb) in {str(src_dir)!r}")
    if check:
        expected = {p.name for p in sources}
        stale = sorted(p.name for p in dst_dir.glob("*.ipynb") if re.match(r"\d\d_", p.name) and p.name not in expected)
        if stale:
            raise CourseError(f"student notebooks without a solution notebook in {str(dst_dir)!r}: {stale}")
    written = []
    for src in sources:
        nb = json.loads(src.read_text(encoding="utf-8"))
        text = _dumps(student_notebook(nb, name=src.name))
        dst = dst_dir / src.name
        if check:
            if not dst.is_file():
                raise CourseError(f"student notebook {str(dst)!r} is missing; run `cse1 course build`")
            if dst.read_text(encoding="utf-8") != text:
                raise CourseError(f"student notebook {str(dst)!r} is not what `cse1 course build` makes from {src.name}")
        else:
            dst_dir.mkdir(parents=True, exist_ok=True)
            dst.write_text(text, encoding="utf-8")
        written.append(dst)
    return written
