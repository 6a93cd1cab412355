"""The autograder (cse1.course.grading): graded tests, check(), grade_notebook in a child process, CLI.

Everything runs on a throwaway lesson: a graded tests module written into a temporary folder
(passed as ``module=`` / ``--tests``) and notebooks built with nbformat, whose scores are known
by construction (a correct notebook, stubs, endless loops, crashes, exits, syntax errors).
"""

from __future__ import annotations

import csv
import json
import signal
import textwrap
import threading
import time
from pathlib import Path

import pytest

from cse1.cli import main
from cse1.course import grading
from cse1.course.grading import GradeReport, check, grade_notebook, graded
from cse1.errors import Cse1Error, ParameterError

nbformat = pytest.importorskip("nbformat")
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

LESSON = '''
"""A throwaway lesson for the grader's tests."""
import numpy as np

from cse1.course.grading import graded


@graded(points=2, timeout=2, function="add", hint="use +")
def test_add(ns):
    """add(a, b) adds two numbers."""
    assert ns["add"](2, 3) == 5, "add(2, 3) should be 5"


@graded(points=3, timeout=2, function="scale", hint="multiply every entry by k")
def test_scale(ns):
    """scale(v, k) scales a vector."""
    assert np.allclose(ns["scale"](np.array([1.0, 2.0]), 3), [3.0, 6.0])


@graded(points=1, timeout=0.5, function="spin")
def test_spin(ns):
    assert ns["spin"](3) == 3


@graded(points=4, timeout=2)
def test_constant(ns):
    """G is set."""
    assert ns.get("G") == 9.81, "set G = 9.81"
'''
FULL = 10.0

ADD = "def add(a, b):\n    return a + b\n"
SCALE = "def scale(v, k):\n    return k * np.asarray(v)  # np is preloaded\n"
SPIN = "def spin(n):\n    i = 0\n    while i < n:\n        i += 1\n    return i\n"
CONST = "G = 9.81\n"
SPIN_FOREVER = "def spin(n):\n    while True:\n        pass\n"
# swallows the grader's time-limit exception: only killing the process stops it
SPIN_STUBBORN = textwrap.dedent("""\
    def spin(n):
        while True:
            try:
                while True:
                    pass
            except BaseException:
                pass
    """)


def ex(src: str):
    return new_code_cell(src, metadata={"tags": ["exercise"]})


def write_nb(path: Path, cells) -> Path:
    nbformat.write(new_notebook(cells=list(cells)), str(path))
    return path


def by_name(report: GradeReport) -> dict:
    return {t.name: t for t in report.tests}


@pytest.fixture(scope="module")
def lesson(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("lesson") / "lesson99.py"
    path.write_text(LESSON)
    return path


@pytest.fixture(scope="module")
def correct(tmp_path_factory, lesson):
    """A correct notebook with hostile non-exercise cells, graded once."""
    d = tmp_path_factory.mktemp("correct")
    nb = write_nb(d / "99_correct.ipynb", [
        new_markdown_cell("# Lesson 99"),
        new_code_cell("open('plot_cell_ran.txt', 'w').write('x')\nimport matplotlib.pyplot as plt\nplt.plot([1, 2])"),
        new_code_cell("raise SystemExit"),
        ex("%load_ext autoreload\n" + ADD),
        ex(SCALE),
        new_code_cell("import os\nos._exit(1)"),
        ex(SPIN),
        ex(CONST),
        new_code_cell("add = None  # not an exercise cell: must not run"),
    ])
    t0 = time.perf_counter()
    report = grade_notebook(nb, module=lesson)
    return nb, report, time.perf_counter() - t0


# --------------------------------------------------------------------------------------------
# registration and lookup
# --------------------------------------------------------------------------------------------


def test_tests_register_in_order_of_definition(lesson):
    tests = grading.tests_for("99", module=lesson)
    assert [t.name for t in tests] == ["test_add", "test_scale", "test_spin", "test_constant"]
    assert [t.points for t in tests] == [2, 3, 1, 4]
    assert tests[0].functions == ("add",) and tests[0].hint == "use +"
    assert tests[0].description == "add(a, b) adds two numbers."
    assert tests[3].functions == () and tests[2].timeout == 0.5


def test_graded_rejects_bad_arguments():
    with pytest.raises(ParameterError, match="parentheses"):
        graded(lambda ns: None)
    with pytest.raises(ParameterError, match="points"):
        graded(points=-1)
    with pytest.raises(ParameterError, match="timeout"):
        graded(points=1, timeout=0)
    with pytest.raises(ParameterError, match="function"):
        graded(points=1, function=3)


def test_unknown_lesson_is_a_parameter_error_naming_it(tmp_path):
    with pytest.raises(ParameterError, match="'77'"):
        grading.tests_for("77")
    with pytest.raises(ParameterError, match="77"):
        check("77", {})
    nb = write_nb(tmp_path / "77_nothing.ipynb", [ex(ADD)])
    with pytest.raises(ParameterError, match="77"):
        grade_notebook(nb)
    with pytest.raises(ParameterError, match="NN_name"):
        grade_notebook(write_nb(tmp_path / "homework.ipynb", [ex(ADD)]))


def test_missing_or_unreadable_notebook_is_a_cse1_error(tmp_path, lesson):
    with pytest.raises(Cse1Error, match="no notebook"):
        grade_notebook(tmp_path / "99_missing.ipynb", module=lesson)
    bad = tmp_path / "99_bad.ipynb"
    bad.write_text("{not json")
    with pytest.raises(Cse1Error, match="not a Jupyter notebook"):
        grade_notebook(bad, module=lesson)


# --------------------------------------------------------------------------------------------
# grade_notebook
# --------------------------------------------------------------------------------------------


def test_correct_notebook_scores_full(correct):
    nb, report, _ = correct
    assert report.score == report.max_score == FULL, report.text()
    assert all(t.passed for t in report.tests)
    assert report.load_messages == [] and report.notes == []
    assert report.lesson == "99" and report.notebook == str(nb)


def test_non_exercise_cells_are_not_executed(correct):
    nb, report, _ = correct
    # the plot cell would have written this file in the notebook's folder (the child's cwd);
    # `raise SystemExit`, os._exit(1) and `add = None` would have cost points
    assert not (nb.parent / "plot_cell_ran.txt").exists()
    assert by_name(report)["test_add"].passed


def test_stub_scores_zero_with_the_stub_message(tmp_path, lesson):
    stub = "raise NotImplementedError('Exercise not done yet: {}')"
    nb = write_nb(tmp_path / "99_stub.ipynb", [
        ex("def add(a, b):\n    " + stub.format("add a and b") + "\n"),
        ex("def scale(v, k):\n    " + stub.format("k times v") + "\n"),
        ex("def spin(n):\n    " + stub.format("count to n") + "\n"),
        ex("G = None  # set G\n"),
    ])
    r = grade_notebook(nb, module=lesson)
    assert r.score == 0 and r.max_score == FULL
    t = by_name(r)
    assert t["test_add"].status == "not implemented"
    assert t["test_add"].message == "Exercise not done yet: add a and b"
    assert "k times v" in t["test_scale"].message and "count to n" in t["test_spin"].message
    assert t["test_constant"].status == "failed" and t["test_constant"].message == "set G = 9.81"
    text = r.text()
    assert "Exercise not done yet: add a and b" in text and "hint: use +" in text
    assert "Total: 0/10 points" in text


@pytest.mark.timeout(120)  # a grader that did not stop the loop hangs here (no wall-clock assert: busy machines)
def test_endless_loop_in_a_function_times_out_and_the_others_score(tmp_path, lesson):
    nb = write_nb(tmp_path / "99_loop.ipynb", [ex(ADD), ex(SCALE), ex(SPIN_FOREVER), ex(CONST)])
    r = grade_notebook(nb, module=lesson)
    t = by_name(r)
    assert t["test_spin"].status == "timeout" and t["test_spin"].score == 0
    assert "longer than 0.5 s" in t["test_spin"].message
    assert r.score == FULL - 1


@pytest.mark.timeout(120)
def test_loop_that_swallows_the_time_limit_is_killed_and_grading_resumes(tmp_path, lesson):
    nb = write_nb(tmp_path / "99_stubborn.ipynb", [ex(ADD), ex(SCALE), ex(SPIN_STUBBORN), ex(CONST)])
    r = grade_notebook(nb, module=lesson)
    t = by_name(r)
    assert t["test_spin"].status == "timeout" and t["test_spin"].score == 0
    assert t["test_constant"].passed  # the test after the hang still ran, in a new process
    assert r.score == FULL - 1


@pytest.mark.timeout(120)
def test_endless_loop_at_load_time_hits_the_load_limit(tmp_path, lesson):
    nb = write_nb(tmp_path / "99_loadloop.ipynb", [ex("while True:\n    pass\n" + ADD + SCALE + SPIN + CONST)])
    r = grade_notebook(nb, module=lesson, load_timeout=0.5)
    assert r.score == 0 and r.max_score == FULL
    assert len(r.load_messages) == 1
    assert "exercise cell 1" in r.load_messages[0] and "longer than 0.5 s" in r.load_messages[0]
    assert by_name(r)["test_add"].message == "define add in the exercise cell"


def test_unstoppable_cell_is_skipped_and_the_other_cells_load(tmp_path, lesson):
    stubborn = "while True:\n    try:\n        while True:\n            pass\n    except BaseException:\n        pass\n"
    nb = write_nb(tmp_path / "99_loadstubborn.ipynb", [ex(ADD), ex(stubborn), ex(SCALE), ex(SPIN), ex(CONST)])
    r = grade_notebook(nb, module=lesson, load_timeout=0.5)
    assert r.score == FULL, r.text()
    assert len(r.load_messages) == 1 and r.load_messages[0].startswith("exercise cell 2 ")
    assert "stopped" in r.load_messages[0]


def test_syntax_error_cell_is_reported_and_the_others_load(tmp_path, lesson):
    nb = write_nb(tmp_path / "99_syntax.ipynb", [
        ex(ADD), ex("def scale(v, k):\n    return k * * v\n"), ex(SPIN), ex(CONST)])
    r = grade_notebook(nb, module=lesson)
    t = by_name(r)
    assert r.score == FULL - 3
    assert t["test_scale"].status == "missing"
    assert t["test_scale"].message == "define scale in the exercise cell"
    (msg,) = r.load_messages
    assert "exercise cell 2" in msg and "def scale(v, k):" in msg and "SyntaxError" in msg
    assert "line 2" in msg
    assert "exercise cell 2" in r.text()


def test_exits_and_crashes_in_student_code_do_not_stop_the_grader(tmp_path, lesson):
    nb = write_nb(tmp_path / "99_exits.ipynb", [
        ex("import sys\ndef add(a, b):\n    sys.exit(0)\n"),
        ex("import os\ndef scale(v, k):\n    os._exit(1)\n"),
        ex("import sys\nsys.exit(3)\n"),
        ex("import os\nos._exit(1)\n"),
        ex(SPIN),
        ex(CONST),
    ])
    r = grade_notebook(nb, module=lesson)
    t = by_name(r)
    assert t["test_add"].score == 0 and "sys.exit" in t["test_add"].message
    assert t["test_scale"].score == 0 and "exit code 1" in t["test_scale"].message
    assert t["test_spin"].passed and t["test_constant"].passed
    assert r.score == 5
    assert len(r.load_messages) == 2
    assert r.load_messages[0].startswith("exercise cell 3 ") and "sys.exit" in r.load_messages[0]
    assert r.load_messages[1].startswith("exercise cell 4 ") and "exit code 1" in r.load_messages[1]


def test_total_time_limit_stops_grading_with_a_report(tmp_path, lesson):
    nb = write_nb(tmp_path / "99_slow.ipynb", [ex(ADD), ex("import time\ntime.sleep(60)\n")])
    r = grade_notebook(nb, module=lesson, load_timeout=100, timeout_total=1.5)  # the sleep is 60 s: not run
    assert r.score == 0 and all(t.status == "not run" for t in r.tests)
    assert "total time limit of 1.5 s" in r.tests[0].message
    assert any("total time limit" in n for n in r.notes)


def test_gradescope_json_has_the_right_totals(correct, tmp_path, lesson):
    _, full, _ = correct
    gs = full.to_gradescope()
    json.dumps(gs)  # serialisable
    assert gs["score"] == FULL and gs["max_score"] == FULL
    assert [t["name"] for t in gs["tests"]] == ["test_add", "test_scale", "test_spin", "test_constant"]
    assert [t["max_score"] for t in gs["tests"]] == [2, 3, 1, 4]
    assert all(t["status"] == "passed" for t in gs["tests"])
    partial = GradeReport(lesson="99", notebook=None, tests=[
        grading.TestResult("a", 2, score=2, status="passed"),
        grading.TestResult("b", 3, status="failed", message="wrong sign", hint="check psi"),
    ])
    gs = partial.to_gradescope()
    assert gs["score"] == 2 and gs["max_score"] == 5
    assert gs["tests"][1] == {"name": "b", "score": 0, "max_score": 3, "status": "failed",
                              "output": "failed: wrong sign\nhint: check psi"}


# --------------------------------------------------------------------------------------------
# check(), in-process
# --------------------------------------------------------------------------------------------


def _add(a, b):
    return a + b


def test_check_runs_in_process_with_time_limits(lesson, capsys):
    def spin(n):
        while True:
            pass

    ns = {"add": _add, "scale": lambda v, k: [k * x for x in v], "spin": spin, "G": 9.81}
    before = signal.getsignal(signal.SIGALRM)  # pytest-timeout's handler, if any
    outer = signal.setitimer(signal.ITIMER_REAL, 0)  # stand in for an outer timer (pytest-timeout's)
    signal.signal(signal.SIGALRM, lambda *a: None)
    signal.setitimer(signal.ITIMER_REAL, 50.0)
    try:
        r = check("99", ns, module=lesson)
        left, _ = signal.getitimer(signal.ITIMER_REAL)
        assert 0 < left < 50  # the outer timer is restored (0: cleared), less the time spent
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, before)
        if outer[0] > 0:
            signal.setitimer(signal.ITIMER_REAL, *outer)
    t = by_name(r)
    assert t["test_spin"].status == "timeout"
    assert r.score == FULL - 1
    assert r.notebook is None and r.load_messages == []
    out = capsys.readouterr().out
    assert "\u2713 test_add" in out and "\u2717 test_spin" in out and "Total: 9/10 points" in out


def test_check_defaults_to_the_callers_globals(lesson, capsys):
    g = {"add": _add, "LESSON": str(lesson)}
    exec("from cse1.course.grading import check\nreport = check('99', module=LESSON, quiet=True)", g)
    r = g["report"]
    assert capsys.readouterr().out == ""
    t = by_name(r)
    assert t["test_add"].passed
    assert t["test_scale"].status == "missing" and t["test_scale"].message == "define scale in the exercise cell"
    assert r.score == 2


def test_check_off_the_main_thread_runs_without_limits(lesson):
    ns = {"add": _add, "G": 9.81}
    out = []
    th = threading.Thread(target=lambda: out.append(check("99", ns, module=lesson, quiet=True)))
    th.start()
    th.join(10)
    (r,) = out
    assert r.score == 6 and any("time limits are off" in n for n in r.notes)


def test_check_grades_the_students_function_behind_a_fallback(lesson):
    from cse1.course.builder import fallback

    def add(a, b):
        raise NotImplementedError("Exercise not done yet: add them")

    r = check("99", {"add": fallback(add, _add)}, module=lesson, quiet=True)
    assert by_name(r)["test_add"].status == "not implemented"


def test_check_reports_errors_with_where_they_happened(lesson):
    def scale(v, k):
        return v / undefined_name  # noqa: F821

    r = check("99", {"add": lambda a, b: a - b, "scale": scale}, module=lesson, quiet=True)
    t = by_name(r)
    assert t["test_add"].status == "failed" and t["test_add"].message == "add(2, 3) should be 5"
    assert t["test_scale"].status == "error" and "NameError" in t["test_scale"].message


# --------------------------------------------------------------------------------------------
# the command line
# --------------------------------------------------------------------------------------------


def test_cli_grade_prints_the_report_and_writes_gradescope_json(tmp_path, lesson, capsys):
    nb = write_nb(tmp_path / "99_cli.ipynb", [ex(ADD), ex(SPIN)])
    out = tmp_path / "results.json"
    assert main(["grade", str(nb), "--tests", str(lesson), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "Lesson 99" in text and "Total: 3/10 points" in text and "define scale" in text
    gs = json.loads(out.read_text())
    assert gs["score"] == 3 and gs["max_score"] == FULL and len(gs["tests"]) == 4


def test_cli_grade_exit_codes(tmp_path, lesson, capsys):
    assert main(["grade", str(tmp_path / "99_nope.ipynb"), "--tests", str(lesson)]) == 2
    assert "no notebook" in capsys.readouterr().err
    nb = write_nb(tmp_path / "55_x.ipynb", [ex(ADD)])
    assert main(["grade", str(nb)]) == 2
    assert "unknown lesson '55'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # usage errors are argparse's
        main(["grade", "--folder", str(tmp_path)])
    assert e.value.code == 2


def test_cli_grade_folder_writes_csv_and_json(tmp_path, lesson, capsys):
    d = tmp_path / "class"
    d.mkdir()
    write_nb(d / "99_alice.ipynb", [ex(ADD), ex(SCALE), ex(SPIN), ex(CONST)])
    write_nb(d / "99_bob.ipynb", [ex(ADD)])
    (d / "99_carol.ipynb").write_text("garbage")
    out_csv, out_json = tmp_path / "grades.csv", tmp_path / "all.json"
    rc = main(["grade", "--folder", str(d), "--csv", str(out_csv), "--json", str(out_json), "--tests", str(lesson)])
    assert rc == 2  # carol's notebook could not be graded
    rows = list(csv.reader(out_csv.open()))
    assert rows[0] == ["notebook", "lesson", "score", "max_score", "test_add", "test_scale", "test_spin",
                       "test_constant"]
    assert rows[1] == ["99_alice.ipynb", "99", "10", "10", "2", "3", "1", "4"]
    assert rows[2] == ["99_bob.ipynb", "99", "2", "10", "2", "0", "0", "0"]
    assert rows[3][:3] == ["99_carol.ipynb", "", "0"]
    doc = json.loads(out_json.read_text())
    assert [r["score"] for r in doc["reports"]] == [10, 2]
    assert doc["not_graded"][0]["notebook"] == "99_carol.ipynb"
    assert "99_carol.ipynb: not graded" in capsys.readouterr().err


def _solution_nb(body: str) -> dict:
    cell = new_code_cell(f"def f(x):\n    ### BEGIN SOLUTION\n    # HINT: {body}\n    return x * x\n    ### END SOLUTION\n",
                         metadata={"tags": ["exercise"]})
    return new_notebook(cells=[new_markdown_cell("# Demo"), cell])


def test_cli_course_build_and_check(tmp_path, capsys):
    sol, les = tmp_path / "solutions", tmp_path / "lessons"
    sol.mkdir()
    nbformat.write(_solution_nb("square it"), str(sol / "00_demo.ipynb"))
    assert main(["course", "build", "--solutions", str(sol), "--lessons", str(les)]) == 0
    assert f"wrote {les / '00_demo.ipynb'}" in capsys.readouterr().out
    student = json.loads((les / "00_demo.ipynb").read_text())
    assert "return x * x" not in json.dumps(student) and "square it" in json.dumps(student)
    assert main(["course", "build", "--check", "--solutions", str(sol), "--lessons", str(les)]) == 0
    assert "all up to date" in capsys.readouterr().out
    nbformat.write(_solution_nb("cube it"), str(sol / "00_demo.ipynb"))  # solution changed, student not rebuilt
    assert main(["course", "build", "--check", "--solutions", str(sol), "--lessons", str(les)]) == 2
    assert "00_demo.ipynb" in capsys.readouterr().err
    assert main(["course", "build", "--check", "--solutions", str(tmp_path / "none"), "--lessons", str(les)]) == 2


# --------------------------------------------------------------------------------------------
# the lesson from the notebook's metadata (issue 15)
# --------------------------------------------------------------------------------------------


def test_lesson_from_metadata():
    from cse1.course.grading import lesson_from_metadata

    assert lesson_from_metadata({"metadata": {"cse1": {"lesson": "07"}}}) == "07"
    assert lesson_from_metadata({"metadata": {"cse1": {"generated_from": "03_hybrid_astar.ipynb"}}}) == "03"
    assert lesson_from_metadata({"metadata": {"cse1": {"lesson": "7", "generated_from": "05_x.ipynb"}}}) == "05"
    for nb in ({}, {"metadata": {}}, {"metadata": {"cse1": "03"}}, {"metadata": {"cse1": {"lesson": 3}}}, []):
        assert lesson_from_metadata(nb) is None


def test_a_renamed_student_notebook_is_graded_by_the_lesson_in_its_metadata(tmp_path):
    root = Path(__file__).resolve().parents[2]
    src = root / "lessons" / "00_mujoco_frames.ipynb"
    nb = json.loads(src.read_text(encoding="utf-8"))
    assert nb["metadata"]["cse1"]["lesson"] == "00"  # written by `cse1 course build`
    renamed = tmp_path / "my homework.ipynb"
    renamed.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    report = grade_notebook(renamed)
    assert report.lesson == "00" and report.score == 0 and report.max_score > 0  # the stub: 0 of all


def test_without_metadata_or_prefix_the_error_says_both(tmp_path):
    with pytest.raises(ParameterError, match="no lesson in its metadata and no NN_ prefix"):
        grade_notebook(write_nb(tmp_path / "homework.ipynb", [ex(ADD)]))
