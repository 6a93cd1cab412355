"""The course gates: student notebooks are generated, leak nothing, run, and grade right.

* every committed student notebook in ``lessons/`` is exactly what ``cse1 course build`` makes
  from ``course/solutions/`` and contains no line of any solution region;
* every solution notebook scores full points with the grader, and every stub scores 0 on every
  graded test (so each graded test can fail);
* every lesson notebook executes end to end in fast mode, as solution and as stub;
* every deliberately wrong version of an exercise listed in ``WRONG_VERSIONS`` fails at least one
  graded test of its function (so the tests tell it from a correct one).
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

import numpy as np
import pytest

from cse1.course import builder as course
from cse1.course.builder import BEGIN, END, CourseError, stub_source, student_notebook

ROOT = Path(__file__).resolve().parents[2]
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
    from cse1.course import grading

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
@pytest.mark.timeout(600)  # a hang fails here; how long a lesson takes is not asserted (busy machines)
def test_notebook_executes_end_to_end_in_fast_mode(path, version, tmp_path):
    nb_path = path if version == "solution" else ROOT / "lessons" / path.name
    _execute(nb_path, tmp_path)  # raises on the first failing cell


# --------------------------------------------------------------------------------------------
# deliberately wrong versions: each must fail a graded test of its function
# --------------------------------------------------------------------------------------------

#: Per lesson id: (exercise function, what is wrong, edit). The edit is either (old, new), a text
#: that occurs exactly once in the solution's exercise cell defining the function and what replaces
#: it, or the source of a whole wrong definition, run after the solution's exercise cells.
WRONG_VERSIONS = {
    "10": [
        ('cpa_tcpa', 'tcpa sign flipped',
         ('-dot / np.where',
          'dot / np.where')),
        ('cpa_tcpa', 'dcpa is the present range (at t = 0)',
         ('rel = dp + np.maximum(tcpa, 0.0)[..., None] * dv',
          'rel = dp')),
        ('cpa_tcpa', 'no clamp of a negative tcpa in dcpa',
         ('np.maximum(tcpa, 0.0)[..., None]',
          'tcpa[..., None]')),
        ('cpa_tcpa', 'the returned tcpa clamped at 0',
         ('return dcpa, tcpa',
          'return dcpa, np.maximum(tcpa, 0.0)')),
        ('cpa_tcpa', 'dv = v_os - v_ts (the other way round from dp)',
         ('dv = np.asarray(v_ts, dtype=float) - np.asarray(v_os, dtype=float)',
          'dv = np.asarray(v_os, dtype=float) - np.asarray(v_ts, dtype=float)')),
        ('cpa_tcpa', 'divides by |dv| instead of |dv|^2',
         ('np.where(moving, speed2, 1.0)',
          'np.sqrt(np.where(moving, speed2, 1.0))')),
        ('cpa_tcpa', 'products summed over axis 0 (wrong broadcasting)',
         ('dot = np.sum(dp * dv, axis=-1)',
          'dot = np.sum(dp * dv, axis=0)')),
        ('cpa_tcpa', 'scalar-only code (indexes [0] and [1] of the first axis)',
         ('dot = np.sum(dp * dv, axis=-1)',
          'dot = dp[0] * dv[0] + dp[1] * dv[1]')),
        ('cpa_tcpa', 'no guard for dv = 0 (0 / 0)',
         ('tcpa = np.where(moving, -dot / np.where(moving, speed2, 1.0), 0.0)',
          'tcpa = -dot / speed2')),
        ('cpa_tcpa', 'dcpa 0 when dv = 0',
         ('return dcpa, tcpa',
          'return np.where(moving, dcpa, 0.0), tcpa')),
        ('cpa_tcpa', 'dcpa squared (no square root)',
         ('dcpa = np.sqrt(np.sum(rel * rel, axis=-1))',
          'dcpa = np.sum(rel * rel, axis=-1)')),
        ('cpa_tcpa', '(tcpa, dcpa) returned in the wrong order',
         ('return dcpa, tcpa',
          'return tcpa, dcpa')),
        ('cpa_tcpa', 'dcpa as the distance to the line of relative motion (|dp x dv| / |dv|, never clamped)',
         ('dcpa = np.sqrt(np.sum(rel * rel, axis=-1))',
          ('cross = np.abs(dp[..., 0] * dv[..., 1] - dp[..., 1] * dv[..., 0])\n'
           '    dcpa = np.where(moving, cross / np.sqrt(np.where(moving, speed2, 1.0)), np.sqrt(np.sum(dp * dp, axis=-1)))'))),
        ('cpa_tcpa', 'a Python float for the one-scene case only (math on the first row)',
         ('dp = np.asarray(p_ts, dtype=float) - np.asarray(p_os, dtype=float)',
          'dp = (np.asarray(p_ts, dtype=float) - np.asarray(p_os, dtype=float)).reshape(-1, 2)[0]')),
        ('rule17_keeps_course', 'no wrap of the heading change',
         ('change = (psi - psi[k_ref] + math.pi) % (2.0 * math.pi) - math.pi',
          'change = psi - psi[k_ref]')),
        ('rule17_keeps_course', 'reference heading at the first sample, not at the onset',
         ('k_ref = int(np.argmax(t >= t_onset))',
          'k_ref = 0')),
        ('rule17_keeps_course', 'reference heading interpolated at t_onset',
         ('change = (psi - psi[k_ref] + math.pi)',
          'change = (psi - np.interp(t_onset, t, np.unwrap(psi)) + math.pi)')),
        ('rule17_keeps_course', 'reference at the last sample before the onset',
         ('k_ref = int(np.argmax(t >= t_onset))',
          'k_ref = max(0, int(np.argmax(t >= t_onset)) - (0 if t_onset in t else 1))')),
        ('rule17_keeps_course', 't_act judged too (t <= t_act)',
         ('(t < t_act)',
          '(t <= t_act)')),
        ('rule17_keeps_course', 'no end to the window (turns after t_act count)',
         ('(t >= t_onset) & (t < t_act)',
          '(t >= t_onset)')),
        ('rule17_keeps_course', 'only turns to port count',
         ('np.abs(change) > tolerance',
          '-change > tolerance')),
        ('rule17_keeps_course', 'only turns to starboard count',
         ('np.abs(change) > tolerance',
          'change > tolerance')),
        ('rule17_keeps_course', 'tolerance taken as degrees',
         ('np.abs(change) > tolerance',
          'np.abs(change) > math.radians(tolerance)')),
        ('rule17_keeps_course', 'threshold the wrong way round',
         ('np.abs(change) > tolerance',
          'np.abs(change) < tolerance')),
        ('rule17_keeps_course', 'heading change in degrees against a tolerance in radians',
         ('np.abs(change) > tolerance',
          'np.degrees(np.abs(change)) > tolerance')),
        ('rule17_keeps_course', 'the time of the largest deviation, not the first',
         ('return False, float(t[int(np.argmax(bad))])',
          'return False, float(t[int(np.argmax(np.where(window, np.abs(change), -1.0)))])')),
        ('rule17_keeps_course', 'the index of the first failing sample, not its time',
         ('return False, float(t[int(np.argmax(bad))])',
          'return False, float(int(np.argmax(bad)))')),
        ('wilson_interval', 'the normal (Wald) approximation',
         (
          'def wilson_interval(k, n, z=1.96):\n'
          '    if n == 0:\n'
          '        return 0.0, 1.0\n'
          '    p = k / n\n'
          '    h = z * math.sqrt(p * (1 - p) / n)\n'
          '    return p - h, p + h\n'
         )),
        ('wilson_interval', 'the Wald interval clipped to [0, 1]',
         (
          'def wilson_interval(k, n, z=1.96):\n'
          '    if n == 0:\n'
          '        return 0.0, 1.0\n'
          '    p = k / n\n'
          '    h = z * math.sqrt(p * (1 - p) / n)\n'
          '    return max(0.0, p - h), min(1.0, p + h)\n'
         )),
        ('wilson_interval', 'no z^2 / (4 n^2) term under the root',
         (' + z * z / (4.0 * n * n)',
          '')),
        ('wilson_interval', 'centred on k / n',
         ('centre = (p_hat + z * z / (2.0 * n)) / scale',
          'centre = p_hat')),
        ('wilson_interval', 'z fixed at 1.96 (the argument ignored)',
         ('p_hat = k / n',
          'p_hat = k / n\n    z = 1.96')),
        ('wilson_interval', 'n = 0 not handled (ZeroDivisionError)',
         ('    if n == 0:\n        return 0.0, 1.0\n',
          '')),
        ('wilson_interval', 'n = 0 gives (0, 0)',
         ('return 0.0, 1.0',
          'return 0.0, 0.0')),
        ('wilson_interval', 'z^2 / n in the centre without the 2',
         ('(p_hat + z * z / (2.0 * n))',
          '(p_hat + z * z / n)')),
        ('wilson_interval', 'the Agresti-Coull interval',
         (
          'def wilson_interval(k, n, z=1.96):\n'
          '    if n == 0:\n'
          '        return 0.0, 1.0\n'
          '    m = n + z * z\n'
          '    p = (k + z * z / 2) / m\n'
          '    h = z * math.sqrt(p * (1 - p) / m)\n'
          '    return max(0.0, p - h), min(1.0, p + h)\n'
         )),
        ('wilson_interval', 'the Clopper-Pearson (exact) interval',
         (
          'def wilson_interval(k, n, z=1.96):\n'
          '    from scipy.stats import beta\n'
          '    if n == 0:\n'
          '        return 0.0, 1.0\n'
          '    lo = 0.0 if k == 0 else float(beta.ppf(0.025, k, n - k + 1))\n'
          '    hi = 1.0 if k == n else float(beta.ppf(0.975, k + 1, n - k))\n'
          '    return lo, hi\n'
         )),
        ('wilson_interval', 'Wilson with a continuity correction',
         (
          'def wilson_interval(k, n, z=1.96):\n'
          '    if n == 0:\n'
          '        return 0.0, 1.0\n'
          '    p = k / n\n'
          '    d = 2 * (n + z * z)\n'
          '    r_lo = z * math.sqrt(z * z - 2 - 1 / n + 4 * p * (n * (1 - p) + 1))\n'
          '    r_hi = z * math.sqrt(z * z + 2 - 1 / n + 4 * p * (n * (1 - p) - 1))\n'
          '    lo = 0.0 if k == 0 else (2 * n * p + z * z - 1 - r_lo) / d\n'
          '    hi = 1.0 if k == n else (2 * n * p + z * z + 1 + r_hi) / d\n'
          '    return max(0.0, lo), min(1.0, hi)\n'
         )),
    ],
}
WRONG_CASES = [(lesson, *wrong) for lesson, wrongs in WRONG_VERSIONS.items() for wrong in wrongs]


def _wrong_id(case) -> str:
    lesson, function, what, _ = case
    return f"lesson{lesson}-{function}-" + re.sub(r"[^0-9A-Za-z]+", "_", what).strip("_")


def _exercise_namespace(lesson: str, function: str | None = None, edit=None) -> tuple[dict, str]:
    """The solution's exercise cells of ``lesson`` run into a fresh namespace (as the grader's child
    does: numpy preloaded), with ``edit`` applied to the cell defining ``function``."""
    from cse1.course.grading import exercise_cells

    (path,) = [p for p in SOLUTIONS if p.name.startswith(f"{lesson}_")]
    cells = [c["source"] for c in exercise_cells(_load(path))]
    if isinstance(edit, tuple):
        old, new = edit
        (k,) = [i for i, src in enumerate(cells) if f"def {function}(" in src]
        assert cells[k].count(old) == 1, (f"{path.name}: {old!r} should occur once in the exercise cell of {function}; "
                                          "the solution changed, so update WRONG_VERSIONS")
        cells[k] = cells[k].replace(old, new)
    elif edit is not None:
        cells.append(edit)
    ns: dict = {"np": np, "__name__": "__main__"}
    for n, src in enumerate(cells, 1):
        exec(compile(src, f"<{path.name} exercise cell {n}>", "exec"), ns)  # noqa: S102 (the solution's own cells)
    return ns, path.name


@pytest.mark.parametrize("lesson", sorted(WRONG_VERSIONS), ids=[f"lesson{x}" for x in sorted(WRONG_VERSIONS)])
def test_solution_passes_the_graded_tests_in_process(lesson):
    """The starting point of the wrong versions: the solution's own cells pass every test of each function."""
    from cse1.course.grading import tests_for
    from cse1.course.grading.core import run_tests

    ns, name = _exercise_namespace(lesson)
    functions = {w[0] for w in WRONG_VERSIONS[lesson]}
    tests = [t for t in tests_for(lesson) if functions & set(t.functions)]
    failed = [(r.name, r.message) for r in run_tests(tests, ns) if not r.passed]
    assert not failed, f"{name}: the solution fails {failed}"


@pytest.mark.parametrize("case", WRONG_CASES, ids=[_wrong_id(c) for c in WRONG_CASES])
def test_wrong_version_is_caught(case):
    from cse1.course.grading import tests_for
    from cse1.course.grading.core import run_tests

    lesson, function, what, edit = case
    ns, name = _exercise_namespace(lesson, function, edit)
    tests = [t for t in tests_for(lesson) if function in t.functions]
    assert tests, f"lesson {lesson} has no graded test of {function}"
    results = run_tests(tests, ns)
    assert any(not r.passed for r in results), (
        f"{name}: a wrong {function} ({what}) passes every graded test of it ({[r.name for r in results]})")
