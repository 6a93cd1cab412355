"""The child process of :func:`cse1.course.grading.grade_notebook` (``python -m cse1.course.grading._child JOB``).

Reads the job (JSON: tests module, exercise cells, limits), loads the cells into a fresh
``__main__`` namespace and runs the graded tests, writing one JSON line per step to the events
file, which the parent watches. Student code's prints go to a bounded buffer (kept per test),
never to the real stdout. The process ends with ``os._exit`` so that threads or ``atexit``
hooks left by student code cannot keep it alive.
"""

from __future__ import annotations

import builtins
import json
import linecache
import os
import sys
import time
import traceback
import types

from cse1.course.grading.core import GradingTimeout, lesson_module, run_test, signals_usable, time_limit

_open = builtins.open
_dumps = json.dumps
_getpid = os.getpid
_exit = os._exit

_MAX_OUTPUT = 4000


class _Capture:
    """A write-only text stream keeping the first characters written to it."""

    encoding = "utf-8"
    errors = "replace"

    def __init__(self, limit: int = _MAX_OUTPUT):
        self.limit = limit
        self.parts: list[str] = []
        self.size = 0
        self.cut = False

    def write(self, s) -> int:
        s = str(s)
        room = self.limit - self.size
        if room > 0:
            self.parts.append(s[:room])
            self.size += min(len(s), room)
        if len(s) > room:
            self.cut = True
        return len(s)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False

    def writable(self) -> bool:
        return True

    def take(self) -> str:
        text = "".join(self.parts) + ("\n... (more output cut)" if self.cut else "")
        self.parts, self.size, self.cut = [], 0, False
        return text


class _Events:
    def __init__(self, path: str):
        self.path = path

    def __call__(self, ev: str, **data) -> None:
        data.update(ev=ev, pid=_getpid())
        line = _dumps(data) + "\n"
        with _open(self.path, "a", encoding="utf-8") as f:
            f.write(line)
            f.flush()


def _python_source(src: str) -> str:
    """IPython magics and shell lines (``%...``, ``!...``) become ``pass`` (same line numbers)."""
    out = []
    for line in src.splitlines():
        s = line.lstrip()
        if s.startswith(("%", "!")):
            out.append(line[: len(line) - len(s)] + "pass  # IPython line skipped by the grader")
        else:
            out.append(line)
    return "\n".join(out)


def _compile(src: str, filename: str):
    try:
        return compile(src, filename, "exec")
    except SyntaxError:
        alt = _python_source(src)
        if alt != src:
            try:
                return compile(alt, filename, "exec")
            except SyntaxError:
                pass
        raise


def _cell_error(exc: BaseException, filename: str) -> str:
    if isinstance(exc, SyntaxError):
        where = f" at line {exc.lineno}" if exc.lineno else ""
        text = (exc.text or "").strip()
        code = f": {text}" if text else ""
        return (f"{type(exc).__name__}{where}{code} ({exc.msg}); nothing of this cell was loaded, "
                "the other cells were")
    if isinstance(exc, GradingTimeout):
        return (f"took longer than {exc.seconds:g} s to run and was stopped (an endless loop at the top "
                "level of the cell?); what it defined before that was kept")
    if isinstance(exc, SystemExit):
        what = "the cell called sys.exit() / raise SystemExit"
    else:
        what = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    line = ""
    for fr in reversed(traceback.extract_tb(exc.__traceback__)):
        if fr.filename == filename:
            line = f" (line {fr.lineno}: {(fr.line or '').strip()})"
            break
    return f"{what}{line}; the lines after it did not run, the other cells still loaded"


def main(argv: list[str]) -> None:
    with _open(argv[0], encoding="utf-8") as f:
        job = json.load(f)
    emit = _Events(job["events"])
    capture = _Capture()
    sys.stdout = sys.stderr = capture
    try:
        module = job["module"]
        mod = lesson_module(module=module["path"] if "path" in module else module["name"])
        tests = list(vars(mod).get("__graded_tests__", []))
        names = [t.name for t in tests]
        if names != job["test_names"]:
            emit("fatal", message=f"the graded tests differ between processes: {names} != {job['test_names']}")
            _exit(3)
        main_mod = types.ModuleType("__main__")
        main_mod.__dict__["__builtins__"] = builtins
        import numpy as np

        main_mod.__dict__["np"] = np
        sys.modules["__main__"] = main_mod
        ns = main_mod.__dict__
        limits = signals_usable()
    except BaseException:  # noqa: BLE001
        emit("fatal", message=traceback.format_exc(limit=-3))
        _exit(3)
    emit("ready", tests=names)
    skip = set(job["skip"])
    for cell in job["cells"]:
        n = cell["n"]
        if n in skip:
            continue
        filename = f"<exercise cell {n}>"
        emit("cell_start", n=n)
        message = ""
        try:
            code = _compile(cell["source"], filename)
            src = cell["source"]
            linecache.cache[filename] = (len(src), None, src.splitlines(True), filename)
            with time_limit(job["load_timeout"] if limits else None):
                exec(code, ns)
        except BaseException as exc:  # noqa: BLE001 - anything in a cell is the student's
            message = _cell_error(exc, filename)
        capture.take()
        emit("cell_done", n=n, message=message)
    for i in range(job["start"], len(tests)):
        emit("test_start", i=i)
        t0 = time.perf_counter()
        res = run_test(tests[i], ns, limits=limits, reraise_interrupt=False, grading_notebook=True)
        res.duration = time.perf_counter() - t0
        res.output = capture.take()
        emit("test_done", i=i, result=res.to_dict())
    emit("done")
    _exit(0)


if __name__ == "__main__":
    main(sys.argv[1:])
