"""The course gates: student notebooks are generated, leak nothing, run, and grade right.

* every committed student notebook in ``lessons/`` is exactly what ``cse1 course build`` makes
  from ``course/solutions/`` and contains no line of any solution region;
* every solution notebook scores full points with the grader, and every stub scores 0 on every
  graded test (so each graded test can fail);
* every lesson notebook executes end to end in fast mode, as solution and as stub.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest

from cse1 import course
from cse1.course import BEGIN, END, CourseError, stub_source, student_notebook

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = sorted((ROOT / "course" / "solutions").glob("[0-9][0-9]_*.ipynb"))
IDS = [p.stem for p in SOLUTIONS]


def _load(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def _source(cell) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def _solution_lines(nb: dict) -> set[str]:
    """Non-trivial lines inside the solution regions of a solution notebook."""
    lines = set()
    for cell in nb["cells"]:
        inside = False
        for line in _source(cell).splitlines():
            s = line.strip()
            if s.startswith(BEGIN):
                inside = True
            elif s.startswith(END):
                inside = False
            elif inside and len(s) > 12 and not s.startswith("#"):
                lines.add(s)
    return lines


# --------------------------------------------------------------------------------------------
# the generator itself
# --------------------------------------------------------------------------------------------

CELL = '''import numpy as np

def f(x):
    """Doc."""
    ### BEGIN SOLUTION
    # HINT: square it
    y = x * x
    return y
    ### END SOLUTION

class A:
    def g(self):
        ### BEGIN SOLUTION
        return 1
        ### END SOLUTION
'''


def test_stub_source_replaces_regions_at_their_indentation():
    out = stub_source(CELL)
    assert "y = x * x" not in out and "return 1" not in out
    assert "    raise NotImplementedError('Exercise not done yet: square it')" in out.splitlines()
    assert any(line.startswith("        raise NotImplementedError(") for line in out.splitlines())
    ns: dict = {}
    exec(out, ns)  # the stub is valid Python
    with pytest.raises(NotImplementedError, match="square it"):
        ns["f"](2)
    with pytest.raises(NotImplementedError, match="fill in"):
        ns["A"]().g()
    assert '"""Doc."""' in out  # the docstring stays


@pytest.mark.parametrize(
    "src, text",
    [
        ("def f():\n    ### BEGIN SOLUTION\n    x = 1\n", "without"),
        ("x = 1\n### END SOLUTION\n", "without"),
        ("def f():\n    ### BEGIN SOLUTION\n    ### BEGIN SOLUTION\n    ### END SOLUTION\n", "nested"),
        ("### BEGIN SOLUTION\nx = 1\n### END SOLUTION\n", "top level"),
    ],
)
def test_stub_source_rejects_broken_markers(src, text):
    with pytest.raises(CourseError, match=text):
        stub_source(src, where="cell 3")


def _nb(cells):
    return {"cells": cells, "metadata": {}, "nbformat": 4, "nbformat_minor": 5}


def _code(src, tags=(), outputs=()):
    return {"cell_type": "code", "source": src, "metadata": {"tags": list(tags)}, "outputs": list(outputs),
            "execution_count": 3}


def test_student_notebook_strips_outputs_solutions_and_solution_cells():
    nb = _nb([
        {"cell_type": "markdown", "source": "# Lesson", "metadata": {}},
        _code(CELL, tags=["exercise"], outputs=[{"output_type": "stream", "name": "stdout", "text": "secret"}]),
        _code("print('instructor only')", tags=["solution"]),
        _code("f(3)"),
    ])
    out = student_notebook(nb, "t.ipynb")
    assert len(out["cells"]) == 3
    assert all(c.get("outputs", []) == [] for c in out["cells"] if c["cell_type"] == "code")
    assert all(c.get("execution_count") is None for c in out["cells"] if c["cell_type"] == "code")
    text = json.dumps(out)
    assert "y = x * x" not in text and "secret" not in text and "instructor only" not in text
    assert nb["cells"][1]["outputs"]  # the input is not modified


def test_student_notebook_rejects_misplaced_markers():
    with pytest.raises(CourseError, match="not tagged"):
        student_notebook(_nb([_code(CELL)]), "t.ipynb")
    with pytest.raises(CourseError, match="no exercise"):
        student_notebook(_nb([_code("x = 1")]), "t.ipynb")
    with pytest.raises(CourseError, match="no '### BEGIN"):
        student_notebook(_nb([_code("x = 1", tags=["exercise"])]), "t.ipynb")


def test_build_writes_and_checks(tmp_path):
    sol, les = tmp_path / "solutions", tmp_path / "lessons"
    sol.mkdir()
    (sol / "00_demo.ipynb").write_text(json.dumps(_nb([_code(CELL, tags=["exercise"])])))
    written = course.build(sol, les)
    assert [p.name for p in written] == ["00_demo.ipynb"]
    course.build(sol, les, check=True)  # consistent
    (les / "00_demo.ipynb").write_text(json.dumps(_nb([_code("tampered", tags=["exercise"])])))
    with pytest.raises(CourseError, match="not what"):
        course.build(sol, les, check=True)
    course.build(sol, les)
    (les / "07_orphan.ipynb").write_text("{}")
    with pytest.raises(CourseError, match="07_orphan"):
        course.build(sol, les, check=True)


def test_fallback_uses_the_reference_with_a_notice(capsys):
    def student(x):
        raise NotImplementedError("todo")

    f = course.fallback(student, lambda x: 2 * x, name="double")
    assert f(3) == 6 and f(4) == 8
    out = capsys.readouterr().out
    assert out.count("NOTICE: double()") == 1  # once, visibly
    g = course.fallback(lambda x: x + 1, lambda x: 2 * x)
    assert g(3) == 4  # a solved exercise is used as is

    def unfinished_helper(x):
        raise NotImplementedError("Exercise not done yet: helper")

    def solved_but_calls_a_stub(x):
        return unfinished_helper(x) + 1

    h = course.fallback(solved_but_calls_a_stub, lambda x: 2 * x)
    with pytest.raises(NotImplementedError, match="helper"):
        h(3)  # not silently replaced by the reference


def test_fast_mode(monkeypatch):
    monkeypatch.setenv("CSE1_FAST", "1")
    assert course.fast_mode()
    monkeypatch.setenv("CSE1_FAST", "0")
    assert not course.fast_mode()


# --------------------------------------------------------------------------------------------
# the gates over the real lessons
# --------------------------------------------------------------------------------------------


def test_there_are_lessons():
    assert len(SOLUTIONS) >= 2, "course/solutions must hold the lesson notebooks 00 and 01"


def test_committed_student_notebooks_are_generated():
    course.build(check=True)  # raises naming the notebook that differs


@pytest.mark.parametrize("path", SOLUTIONS, ids=IDS)
def test_student_notebook_leaks_no_solution(path):
    sol = _load(path)
    student = (ROOT / "lessons" / path.name).read_text(encoding="utf-8")
    leaked = [line for line in _solution_lines(sol) if line in student]
    assert not leaked, f"{path.name}: solution text in the student notebook: {leaked[:3]}"
    assert BEGIN not in student and END not in student


@pytest.mark.parametrize("path", SOLUTIONS, ids=IDS)
def test_solution_scores_full_and_stub_scores_zero(path):
    from cse1 import grading

    full = grading.grade_notebook(path)
    assert full.max_score > 0 and len(full.tests) >= 3
    assert full.score == full.max_score, full.text()
    stub = grading.grade_notebook(ROOT / "lessons" / path.name)
    assert stub.max_score == full.max_score
    scored = [t.name for t in stub.tests if t.score > 0]
    assert not scored, f"these graded tests pass on the stub, so they cannot fail: {scored}"


def _execute(path: Path, workdir: Path, timeout: int = 240) -> float:
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(str(path), as_version=4)
    client = nbclient.NotebookClient(nb, timeout=timeout, kernel_name="python3",
                                     resources={"metadata": {"path": str(workdir)}})
    t0 = time.perf_counter()
    old = os.environ.get("CSE1_FAST")
    os.environ["CSE1_FAST"] = "1"
    try:
        client.execute()
    finally:
        if old is None:
            os.environ.pop("CSE1_FAST", None)
        else:
            os.environ["CSE1_FAST"] = old
    return time.perf_counter() - t0


@pytest.mark.parametrize("version", ["solution", "student"])
@pytest.mark.parametrize("path", SOLUTIONS, ids=IDS)
def test_notebook_executes_end_to_end_in_fast_mode(path, version, tmp_path):
    nb_path = path if version == "solution" else ROOT / "lessons" / path.name
    seconds = _execute(nb_path, tmp_path)
    assert seconds < 120, f"{nb_path.name} ({version}) took {seconds:.0f} s in fast mode"
