"""Grading a student's notebook in a child process (the parent side).

:func:`grade_notebook` reads the notebook, takes its code cells tagged ``exercise`` and hands
them, with the lesson's graded tests, to a child Python process (:mod:`cse1.course.grading._child`).
The child loads the cells into one fresh namespace, one by one, then runs the tests, and
reports each step as one JSON line in an events file. The parent watches those events:

* every cell and every test has a time limit, enforced first by SIGALRM in the child and, if
  that does not stop it (C code, a student ``except BaseException``), by the parent killing the
  child; the parent then starts a new child that skips the culprit (a cell) or resumes after it
  (a test), so one hang costs one item, not the whole grade;
* the same holds for a child that dies (``os._exit``, a crash) inside a cell or a test;
* ``timeout_total`` bounds the whole grading: what has not run by then scores 0 with a message.

Nothing a notebook contains makes :func:`grade_notebook` raise.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cse1.course.grading.core import (
    GradedTest,
    GradeReport,
    NotebookError,
    TestResult,
    lesson_id,
    lesson_module,
    module_spec,
)
from cse1.errors import ParameterError

__all__ = ["grade_notebook", "exercise_cells", "lesson_from_filename", "lesson_from_metadata", "DEFAULT_LOAD_TIMEOUT"]

EXERCISE_TAG = "exercise"
DEFAULT_LOAD_TIMEOUT = 20.0  # per exercise cell [s]
_POLL = 0.02  # [s]


def _grace(limit: float) -> float:
    """How long past a limit the parent waits for the child's own SIGALRM before killing it."""
    return 0.5 + 0.1 * limit


def lesson_from_filename(path) -> str | None:
    """The lesson id of a notebook named ``NN_name.ipynb`` (None if the name has no prefix)."""
    m = re.match(r"(\d\d)_", Path(path).name)
    return m.group(1) if m else None


def lesson_from_metadata(nb: dict) -> str | None:
    """The lesson id a notebook carries in its metadata (``metadata.cse1.lesson``, or the
    ``NN_`` prefix of ``metadata.cse1.generated_from``, which ``cse1 course build`` writes into
    every student notebook); None if it carries none."""
    meta = nb.get("metadata") if isinstance(nb, dict) else None
    md = meta.get("cse1") if isinstance(meta, dict) else None
    if not isinstance(md, dict):
        return None
    lesson = md.get("lesson")
    if isinstance(lesson, str) and re.fullmatch(r"\d\d", lesson):
        return lesson
    source = md.get("generated_from")
    return lesson_from_filename(source) if isinstance(source, str) else None


def _read_notebook(path: Path) -> dict:
    if not path.exists():
        raise NotebookError(f"no notebook at {str(path)!r}")
    if not path.is_file():
        raise NotebookError(f"{str(path)!r} is not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise NotebookError(f"cannot read the notebook {str(path)!r}: {exc}") from None
    try:
        nb = json.loads(text)
    except json.JSONDecodeError as exc:
        raise NotebookError(f"{str(path)!r} is not a Jupyter notebook (not valid JSON: {exc})") from None
    if not isinstance(nb, dict) or not isinstance(nb.get("cells"), list):
        raise NotebookError(f"{str(path)!r} is not a Jupyter notebook (no list of 'cells'; nbformat 4 is needed)")
    return nb


def _source(cell: dict) -> str:
    src = cell.get("source", "")
    if isinstance(src, list):
        return "".join(s for s in src if isinstance(s, str))
    return src if isinstance(src, str) else ""


def _label(src: str) -> str:
    for line in src.splitlines():
        s = line.strip()
        if s and not s.startswith("#"):
            return s if len(s) <= 50 else s[:47] + "..."
    return "empty"


def exercise_cells(nb: dict) -> list[dict]:
    """The code cells tagged ``exercise``: ``{"n", "index", "label", "source"}`` each.

    ``n`` counts exercise cells from 1; ``index`` is the cell's position in the notebook from 1.
    """
    out = []
    for k, cell in enumerate(nb.get("cells", [])):
        if not isinstance(cell, dict) or cell.get("cell_type") != "code":
            continue
        meta = cell.get("metadata")
        tags = meta.get("tags", []) if isinstance(meta, dict) else []
        if not isinstance(tags, list) or EXERCISE_TAG not in tags:
            continue
        src = _source(cell)
        out.append({"n": len(out) + 1, "index": k + 1, "label": _label(src), "source": src})
    return out


def cell_title(cell: dict) -> str:
    """How reports name an exercise cell."""
    return f"exercise cell {cell['n']} (cell {cell['index']} of the notebook, '{cell['label']}')"


# --------------------------------------------------------------------------------------------
# the child process
# --------------------------------------------------------------------------------------------


def _child_env() -> dict:
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[3])  # the folder holding the cse1 package
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["MPLBACKEND"] = "Agg"
    env["CSE1_GRADING"] = "1"
    env.pop("PYTHONSTARTUP", None)
    return env


def _kill(proc: subprocess.Popen) -> None:
    """Kill the child and everything it started (its own session)."""
    try:
        if hasattr(os, "killpg"):
            os.killpg(proc.pid, signal.SIGKILL)
        else:  # pragma: no cover - Windows
            proc.kill()
    except (ProcessLookupError, PermissionError, OSError):
        pass


class _Run:
    """One child process: its events, and how it ended."""

    def __init__(self):
        self.events: list[dict] = []
        self.current: tuple | None = None  # ("cell", n, limit) or ("test", i, limit)
        self.started = 0.0
        self.done = False
        self.fatal = ""
        self.killed = ""  # "", "item" (a per-item deadline) or "total"
        self.returncode: int | None = None
        self.stderr = ""


def _run_child(job: dict, workdir: Path, cwd: Path, tests: list[GradedTest], deadline: float,
               on_event) -> _Run:
    attempt = job["attempt"]
    events = workdir / f"events-{attempt}.jsonl"
    events.write_text("")
    job = dict(job, events=str(events))
    job_file = workdir / f"job-{attempt}.json"
    job_file.write_text(json.dumps(job))
    err_path = workdir / f"stderr-{attempt}.txt"
    run = _Run()
    with open(err_path, "wb") as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "cse1.course.grading._child", str(job_file)],
            cwd=str(cwd), env=_child_env(), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=err, start_new_session=True,
        )
    pos = 0
    buf = b""

    def read_events():
        nonlocal pos, buf
        try:
            with open(events, "rb") as f:
                f.seek(pos)
                chunk = f.read()
        except OSError:
            return
        pos += len(chunk)
        buf += chunk
        *lines, buf = buf.split(b"\n")
        for line in lines:
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            if not isinstance(ev, dict) or ev.get("pid") != proc.pid:
                continue  # a process forked by the student code, or garbage
            kind = ev.get("ev")
            if kind == "cell_start":
                run.current, run.started = ("cell", ev["n"], job["load_timeout"]), time.monotonic()
            elif kind == "test_start":
                i = ev["i"]
                run.current, run.started = ("test", i, tests[i].timeout), time.monotonic()
            elif kind in ("cell_done", "test_done"):
                run.current = None
            elif kind == "fatal":
                run.fatal = str(ev.get("message", ""))
            elif kind == "done":
                run.done = True
            run.events.append(ev)
            on_event(ev)

    try:
        while True:
            read_events()
            if run.done:
                break
            rc = proc.poll()
            if rc is not None:
                read_events()
                break
            now = time.monotonic()
            if now > deadline:
                run.killed = "total"
                break
            if run.current is not None and now > run.started + run.current[2] + _grace(run.current[2]):
                run.killed = "item"
                break
            time.sleep(_POLL)
    finally:
        _kill(proc)
        proc.wait()
    run.returncode = proc.returncode
    try:
        run.stderr = err_path.read_text(encoding="utf-8", errors="replace")[-2000:]
    except OSError:
        pass
    return run


def _ended(run: _Run) -> str:
    """What ended the child, in the student's terms."""
    rc = run.returncode
    if rc is None:
        return "the grading process ended"
    if rc < 0:
        try:
            name = signal.Signals(-rc).name
        except ValueError:
            name = f"signal {-rc}"
        tail = [line for line in run.stderr.strip().splitlines() if line.strip()][-3:]
        extra = ("\n" + "\n".join(tail)) if tail else ""
        return f"crashed the grading process (killed by {name}){extra}"
    return f"ended the grading process with exit code {rc} (does the code call os._exit()?)"


# --------------------------------------------------------------------------------------------
# grade_notebook
# --------------------------------------------------------------------------------------------


def grade_notebook(path, lesson: str | None = None, *, timeout_total: float = 300.0, module=None,
                   load_timeout: float = DEFAULT_LOAD_TIMEOUT) -> GradeReport:
    """Grade a student's notebook: its exercise cells against the lesson's graded tests.

    The code cells tagged ``exercise`` (``metadata.tags``) are loaded, each on its own, into
    one fresh namespace that has ``np`` (numpy) preloaded; nothing else of the notebook runs.
    A cell with a syntax error or an exception is reported (naming the cell) and the others
    still load; a cell running longer than ``load_timeout`` is stopped. Then the lesson's
    graded tests run, each with its own time limit. All of it happens in a child process, so
    that endless loops, crashes, ``sys.exit`` or ``os._exit`` in student code cannot take the
    grader down; un-run tests score 0 with a message saying why.

    Parameters
    ----------
    path : path
        The notebook (``.ipynb``).
    lesson : str, optional
        Lesson id; default from the file name prefix ``NN_``.
    timeout_total : float
        Limit of the whole grading [s].
    module : optional
        Graded tests module overriding the lookup by lesson: a module, dotted name or ``.py``
        path (see :func:`cse1.course.grading.core.lesson_module`).
    load_timeout : float
        Time limit of loading one exercise cell [s].

    Returns
    -------
    GradeReport

    Raises
    ------
    NotebookError
        The file is missing or is not a readable notebook.
    ParameterError
        Unknown lesson, no lesson in the file name, or a bad limit.
    """
    t_start = time.monotonic()
    p = Path(path)
    for what, value in (("timeout_total", timeout_total), ("load_timeout", load_timeout)):
        try:
            ok = float(value) > 0
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ParameterError(f"grade_notebook: {what} must be a number > 0 [s], got {value!r}")
    nb = _read_notebook(p)
    if lesson is None:
        lesson = lesson_from_metadata(nb) or lesson_from_filename(p)
        if lesson is None and module is None:
            raise ParameterError(f"cannot tell the lesson of {p.name!r}: no lesson in its metadata and no NN_ "
                                 "prefix in its name (NN_name.ipynb); give the lesson (--lesson NN)")
    lid = lesson_id(lesson) if lesson is not None else "?"
    mod = lesson_module(lid, module)
    tests: list[GradedTest] = list(vars(mod).get("__graded_tests__", []))
    grading = _Grading(tests, exercise_cells(nb), module_spec(module if module is not None else mod),
                       float(timeout_total), float(load_timeout), t_start + float(timeout_total))
    grading.run(p.resolve().parent)
    return GradeReport(lesson=lid, notebook=str(p), tests=grading.final(), load_messages=grading.load_messages(),
                       notes=grading.notes, duration=time.monotonic() - t_start)


class _Grading:
    """One notebook's grading: the child process started again after every cell or test that
    crashed or hung it (that item skipped or scored 0), until every test has run or the total
    time is up. Holds the verdicts as the child reports them."""

    def __init__(self, tests: list[GradedTest], cells: list[dict], spec, timeout_total: float,
                 load_timeout: float, deadline: float) -> None:
        self.tests, self.cells, self.spec = tests, cells, spec
        self.timeout_total, self.load_timeout, self.deadline = timeout_total, load_timeout, deadline
        self.titles = {c["n"]: cell_title(c) for c in cells}
        self.results: dict[int, TestResult] = {}
        self.load: dict[int, str] = {}
        self.notes: list[str] = []
        self.skip: list[int] = []
        self.start = 0
        if not cells:
            self.notes.append(f"no code cells tagged '{EXERCISE_TAG}' in the notebook, so none of it was graded "
                              "(were the cell tags removed?)")

    def on_event(self, ev: dict) -> None:
        if ev.get("ev") == "cell_done" and ev.get("message"):
            self.load.setdefault(int(ev["n"]), f"{self.titles.get(int(ev['n']), 'exercise cell')}: {ev['message']}")
        elif ev.get("ev") == "test_done":
            i = int(ev["i"])
            self.results.setdefault(i, TestResult(**ev["result"]))

    def run(self, folder: Path) -> None:
        """Run the child until the tests are done, the time is up or the grader itself fails."""
        attempt = 0
        with tempfile.TemporaryDirectory(prefix="cse1-grade-") as tmp:
            while self.start < len(self.tests) or attempt == 0:
                attempt += 1
                job = {"attempt": attempt, "module": self.spec, "cells": self.cells, "skip": self.skip,
                       "load_timeout": self.load_timeout, "start": self.start, "n_tests": len(self.tests),
                       "test_names": [t.name for t in self.tests]}
                run = _run_child(job, Path(tmp), folder, self.tests, self.deadline, self.on_event)
                if run.done or not self._after(run):
                    break
                if attempt > len(self.cells) + len(self.tests) + 2:  # cannot happen; a safety net
                    self.notes.append("grading stopped: too many restarts of the grading process")
                    break

    def _after(self, run) -> bool:
        """Record why the child stopped short; True to start it again past the item."""
        cur = run.current
        if run.killed == "total":
            limit_text = f"the total time limit of {self.timeout_total:g} s was reached"
            if cur is not None and cur[0] == "cell":
                self.load.setdefault(cur[1], f"{self.titles.get(cur[1])}: still running when {limit_text}")
            self.notes.append(f"grading stopped: {limit_text}")
            return False
        if cur is None:  # died outside a cell or a test: a grader problem, not the notebook's
            tail = "\n".join(run.stderr.strip().splitlines()[-5:])
            why = run.fatal or (_ended(run) + (f"\n{tail}" if tail else ""))
            self.notes.append(f"the grader could not run the tests: {why}")
            return False
        kind, key, limit = cur
        if kind == "cell":
            if run.killed == "item":
                msg = (f"took longer than {limit:g} s to run and was stopped (an endless loop at the "
                       "top level of the cell?); nothing of this cell was kept")
            else:
                msg = f"{_ended(run)}; nothing of this cell was kept"
            self.load[key] = f"{self.titles.get(key)}: {msg}"
            self.skip = sorted(set(self.skip) | {key})
        else:
            t = self.tests[key]
            if run.killed == "item":
                status, msg = "timeout", (f"took longer than {t.timeout:g} s and was stopped (an endless "
                                          "loop, or far too many steps?)")
            else:
                status, msg = "error", _ended(run)
            elapsed = time.monotonic() - run.started
            self.results[key] = TestResult(name=t.name, points=t.points, status=status, message=msg,
                                           hint=t.hint, description=t.description, duration=elapsed)
            self.start = key + 1
        return True

    def final(self) -> list[TestResult]:
        """A result per test; one that never ran scores 0 with the reason."""
        out = []
        for i, t in enumerate(self.tests):
            r = self.results.get(i)
            if r is None:
                why = self.notes[-1] if self.notes else "grading stopped before this test"
                r = TestResult(name=t.name, points=t.points, status="not run", message=why,
                               hint=t.hint, description=t.description)
            out.append(r)
        return out

    def load_messages(self) -> list[str]:
        return [self.load[n] for n in sorted(self.load)]
