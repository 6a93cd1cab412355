"""Graded tests: registration, lookup, running them with time limits, and the reports.

A lesson's graded tests live in ``cse1/course/grading/lessons/lessonNN.py``; each is a function
of the student's namespace, registered with :func:`graded` (points, time limit, the student
functions it needs, a hint) in the module's list ``__graded_tests__``, in order of definition.
A test passes by returning and fails by raising (an ``AssertionError``'s message is shown to
the student); passing scores all its points, failing none. :func:`tests_for` and
:func:`available_lessons` find them, :func:`run_test` / :func:`run_tests` run them with
:func:`time_limit`, :func:`check` runs a lesson's tests in a notebook's kernel;
:class:`TestResult` and :class:`GradeReport` are the results. An example test and what the
graded tests of each lesson check: ``docs/course.md``.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import linecache
import math
import re
import signal
import sys
import threading
import time
import traceback
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import ModuleType

from cse1.errors import InputError, ParameterError

__all__ = [
    "graded",
    "GradedTest",
    "TestResult",
    "GradeReport",
    "GradingTimeout",
    "NotebookError",
    "check",
    "tests_for",
    "lesson_id",
    "lesson_module",
    "available_lessons",
    "run_test",
    "run_tests",
    "time_limit",
    "signals_usable",
]

REGISTRY = "__graded_tests__"  # name of the per-module list filled by @graded
LESSONS_PACKAGE = "cse1.course.grading.lessons"

#: Test statuses. Only "passed" scores points.
STATUSES = ("passed", "failed", "error", "not implemented", "timeout", "missing", "not run")

_MAX_MESSAGE = 1500


class GradingTimeout(BaseException):
    """Raised in student code when a time limit expires.

    A BaseException, so that the student's ``except Exception`` does not swallow it.
    """

    def __init__(self, seconds: float):
        super().__init__(f"time limit of {seconds:g} s exceeded")
        self.seconds = seconds


class NotebookError(InputError, FileNotFoundError):
    """The notebook to grade does not exist or cannot be read as a notebook."""


# --------------------------------------------------------------------------------------------
# registration
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GradedTest:
    """One registered graded test.

    Attributes
    ----------
    name : str
        The test function's name (the identifier used in reports and CSV columns).
    func : callable
        ``func(ns)``; passes by returning normally.
    points : float
        Score when it passes (0 when it fails).
    timeout : float
        Time limit of one run [s].
    functions : tuple of str
        Names the test needs in the student's namespace.
    hint : str
        What to check when it fails (shown to the student).
    description : str
        First line of the test's docstring ('' if none).
    """

    name: str
    func: Callable
    points: float
    timeout: float
    functions: tuple[str, ...]
    hint: str
    description: str


def _number(value, what: str, positive: bool) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"graded: {what} must be a number, got {value!r}") from None
    if not math.isfinite(x) or x < 0 or (positive and x == 0):
        raise ParameterError(f"graded: {what} must be {'> 0' if positive else '>= 0'} and finite, got {value!r}")
    return x


def graded(points: float, timeout: float = 10.0, function: str | tuple[str, ...] | None = None,
           hint: str = ""):
    """Decorator registering a graded test in its module's registry.

    The test is ``def test_x(ns): ...`` where ``ns`` is the student's namespace (a dict of the
    names their exercise cells defined). It passes by returning normally; it fails by raising
    ``AssertionError`` (its message is shown to the student) or any other exception.

    Parameters
    ----------
    points : float
        Points for passing (>= 0).
    timeout : float
        Time limit of the test [s] (> 0); a test that takes longer scores 0.
    function : str or tuple of str, optional
        The student function(s) the test needs: if one is missing from ``ns``, the test scores
        0 with "define <name> in the exercise cell" instead of running.
    hint : str
        What to check, shown when the test fails.

    Returns
    -------
    callable
        A decorator returning the test function unchanged (with a ``graded`` attribute).
    """
    if callable(points) and not isinstance(points, (int, float)):
        raise ParameterError("graded needs its points: write @graded(points=...) with parentheses")
    pts = _number(points, "points", positive=False)
    limit = _number(timeout, "timeout", positive=True)
    if function is None:
        functions: tuple[str, ...] = ()
    elif isinstance(function, str):
        functions = (function,)
    elif isinstance(function, (tuple, list)) and all(isinstance(f, str) for f in function):
        functions = tuple(function)
    else:
        raise ParameterError(f"graded: function must be a name or a tuple of names, got {function!r}")
    if not isinstance(hint, str):
        raise ParameterError(f"graded: hint must be a string, got {hint!r}")

    def register(func):
        if not callable(func):
            raise ParameterError(f"graded must decorate a function, got {func!r}")
        name = getattr(func, "__name__", None) or repr(func)
        doc = (getattr(func, "__doc__", None) or "").strip()
        test = GradedTest(name=name, func=func, points=pts, timeout=limit, functions=functions,
                          hint=hint.strip(), description=doc.splitlines()[0].strip() if doc else "")
        module_globals = getattr(func, "__globals__", None)
        if module_globals is None:
            module_globals = vars(sys.modules[func.__module__])
        registry = module_globals.setdefault(REGISTRY, [])
        for k, old in enumerate(registry):
            if old.name == name:  # re-definition (e.g. a reload): replace in place
                registry[k] = test
                break
        else:
            registry.append(test)
        func.graded = test
        return func

    return register


# --------------------------------------------------------------------------------------------
# finding a lesson's tests
# --------------------------------------------------------------------------------------------


def lesson_id(lesson) -> str:
    """The canonical lesson id: ``0``, ``"0"`` and ``"00"`` are all ``"00"``."""
    if isinstance(lesson, bool):
        raise ParameterError(f"unknown lesson {lesson!r}")
    if isinstance(lesson, int):
        if lesson < 0:
            raise ParameterError(f"unknown lesson {lesson!r}")
        return f"{lesson:02d}"
    if isinstance(lesson, str):
        s = lesson.strip()
        if s.isdigit():
            return s.zfill(2)
        if re.fullmatch(r"[A-Za-z0-9_]+", s):
            return s
    raise ParameterError(f"unknown lesson {lesson!r}: a lesson id is a number like '00' or '01'")


def available_lessons() -> list[str]:
    """Ids of the lessons that have graded tests (``cse1/course/grading/lessons/lessonNN.py``)."""
    folder = Path(__file__).resolve().parent / "lessons"
    return sorted(p.stem[len("lesson"):] for p in folder.glob("lesson*.py"))


def _module_from_file(path: Path) -> ModuleType:
    path = path.resolve()
    if not path.is_file():
        raise ParameterError(f"no graded tests module at {str(path)!r}")
    name = f"_cse1_graded_{re.sub(r'[^0-9A-Za-z_]', '_', path.stem)}_{zlib.crc32(str(path).encode()):08x}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ParameterError(f"cannot load graded tests from {str(path)!r}")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return mod


def lesson_module(lesson=None, module=None) -> ModuleType:
    """The module holding the graded tests of ``lesson``.

    ``module`` overrides the lookup: a module object, a dotted module name, or the path of a
    ``.py`` file (read afresh on every call), for example a test-only lesson.

    Raises
    ------
    ParameterError
        No graded tests exist for the lesson (the message names it and lists the known ones).
    """
    if module is not None:
        if isinstance(module, ModuleType):
            return module
        text = str(module)
        if text.endswith(".py") or "/" in text or "\\" in text or isinstance(module, Path):
            return _module_from_file(Path(text))
        try:
            return importlib.import_module(text)
        except ModuleNotFoundError as exc:
            raise ParameterError(f"no graded tests module {text!r} ({exc})") from None
    lid = lesson_id(lesson)
    name = f"{LESSONS_PACKAGE}.lesson{lid}"
    try:
        spec = importlib.util.find_spec(name)
    except ModuleNotFoundError:
        spec = None
    if spec is None:
        known = ", ".join(available_lessons()) or "none yet"
        raise ParameterError(f"unknown lesson {lesson!r}: no graded tests module {name} "
                             f"(lessons with graded tests: {known})")
    return importlib.import_module(name)


def tests_for(lesson=None, module=None) -> list[GradedTest]:
    """The graded tests of ``lesson`` in order of definition (see :func:`lesson_module`)."""
    mod = lesson_module(lesson, module)
    return list(vars(mod).get(REGISTRY, []))


def module_spec(module) -> dict:
    """How a child process finds the same tests module: ``{"name": ...}`` or ``{"path": ...}``."""
    if isinstance(module, ModuleType):
        file = getattr(module, "__file__", None)
        if module.__name__.startswith("_cse1_graded_") or module.__name__ == "__main__":
            if not file:
                raise ParameterError("the graded tests module has no file, so a child process cannot load it")
            return {"path": str(Path(file).resolve())}
        return {"name": module.__name__}
    text = str(module)
    if text.endswith(".py") or "/" in text or "\\" in text or isinstance(module, Path):
        return {"path": str(Path(text).resolve())}
    return {"name": text}


# --------------------------------------------------------------------------------------------
# results and reports
# --------------------------------------------------------------------------------------------


@dataclass
class TestResult:
    """The outcome of one graded test.

    ``status`` is one of ``passed``, ``failed`` (an assertion failed), ``error`` (another
    exception), ``not implemented`` (the exercise is still a stub), ``timeout``, ``missing``
    (a needed function is not defined) and ``not run`` (grading stopped before it).
    """

    __test__ = False  # not a pytest test class

    name: str
    points: float
    score: float = 0.0
    status: str = "not run"
    message: str = ""
    hint: str = ""
    description: str = ""
    duration: float = 0.0
    output: str = ""  # what the student code printed during the test (grade_notebook only)

    @property
    def max_score(self) -> float:
        return self.points

    @property
    def passed(self) -> bool:
        return self.status == "passed"

    def to_dict(self) -> dict:
        return asdict(self)


def _fmt(x: float) -> str:
    return f"{x:g}"


@dataclass
class GradeReport:
    """The graded tests' results for one lesson.

    Attributes
    ----------
    lesson : str
        Lesson id ("00", "01", ...).
    notebook : str or None
        The graded notebook (None for :func:`check` on a live namespace).
    tests : list of TestResult
        In the order the tests are defined.
    load_messages : list of str
        Problems loading the exercise cells (syntax errors, exceptions, time limits).
    notes : list of str
        Remarks about the grading itself (time limits off, grading stopped early).
    duration : float
        Wall time of the grading [s].
    score, max_score : float
        Total points scored and possible (properties).
    """

    lesson: str
    notebook: str | None
    tests: list[TestResult]
    load_messages: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    duration: float = 0.0

    @property
    def score(self) -> float:
        return float(sum(t.score for t in self.tests))

    @property
    def max_score(self) -> float:
        return float(sum(t.points for t in self.tests))

    def __repr__(self) -> str:
        return (f"GradeReport(lesson={self.lesson!r}, notebook={self.notebook!r}, "
                f"score={_fmt(self.score)}/{_fmt(self.max_score)})")

    def __str__(self) -> str:
        return self.text()

    def text(self, ascii: bool = False) -> str:
        """The friendly report: one line per test (✓/✗, points), why it failed and a hint."""
        ok, bad = ("+", "x") if ascii else ("\u2713", "\u2717")
        where = f": {Path(self.notebook).name}" if self.notebook else ""
        lines = [f"Lesson {self.lesson} graded tests{where}"]
        width = max([len(t.name) for t in self.tests] + [10])
        pts = [f"{_fmt(t.score)}/{_fmt(t.points)}" for t in self.tests]
        pw = max([len(p) for p in pts] + [3])
        for t, p in zip(self.tests, pts):
            desc = f"  {t.description}" if t.description else ""
            lines.append(f"  {ok if t.passed else bad} {t.name:<{width}}  {p:>{pw}}{desc}")
            if not t.passed:
                label = {"timeout": "timed out: ", "error": "error: "}.get(t.status, "")
                msg = t.message or "(no message)"
                first, *rest = msg.splitlines() or [""]
                lines.append(f"      {label}{first}")
                lines.extend(f"        {r}" for r in rest)
                if t.hint:
                    lines.append(f"      hint: {t.hint}")
        if self.load_messages:
            lines.append("Loading the exercise cells:")
            for m in self.load_messages:
                first, *rest = m.splitlines() or [""]
                lines.append(f"  ! {first}")
                lines.extend(f"    {r}" for r in rest)
        for n in self.notes:
            lines.append(f"Note: {n}")
        n_pass = sum(t.passed for t in self.tests)
        lines.append(f"Total: {_fmt(self.score)}/{_fmt(self.max_score)} points "
                     f"({n_pass} of {len(self.tests)} tests passed)")
        return "\n".join(lines)

    def to_gradescope(self) -> dict:
        """The report as a Gradescope ``results.json`` dict."""
        tests = []
        for t in self.tests:
            out = []
            if t.description:
                out.append(t.description)
            if t.passed:
                out.append("passed")
            else:
                out.append(f"{t.status}: {t.message}" if t.message else t.status)
                if t.hint:
                    out.append(f"hint: {t.hint}")
                if t.output:
                    out.append("printed output:\n" + t.output)
            tests.append({"name": t.name, "score": t.score, "max_score": t.points,
                          "status": "passed" if t.passed else "failed", "output": "\n".join(out)})
        summary = [f"Lesson {self.lesson}: {_fmt(self.score)}/{_fmt(self.max_score)} points"]
        if self.load_messages:
            summary.append("Problems loading the exercise cells:")
            summary.extend(f"- {m}" for m in self.load_messages)
        summary.extend(f"Note: {n}" for n in self.notes)
        return {"score": self.score, "max_score": self.max_score,
                "execution_time": round(self.duration, 3), "output": "\n".join(summary), "tests": tests}

    def to_dict(self) -> dict:
        """Everything in the report, JSON-ready."""
        return {"lesson": self.lesson, "notebook": self.notebook, "score": self.score,
                "max_score": self.max_score, "load_messages": list(self.load_messages),
                "notes": list(self.notes), "duration": self.duration,
                "tests": [t.to_dict() for t in self.tests]}


# --------------------------------------------------------------------------------------------
# time limits
# --------------------------------------------------------------------------------------------


def signals_usable() -> bool:
    """True when SIGALRM time limits can be set here (POSIX, main thread)."""
    return (hasattr(signal, "setitimer") and hasattr(signal, "SIGALRM")
            and threading.current_thread() is threading.main_thread())


@contextlib.contextmanager
def time_limit(seconds: float | None) -> Iterator[bool]:
    """Raise :class:`GradingTimeout` in the block after ``seconds`` (SIGALRM, main thread).

    Yields whether the limit is active: without signals (other threads, Windows) or with
    ``seconds=None`` the block runs unlimited. A SIGALRM timer set by someone else (e.g.
    pytest-timeout) is saved and restored, less the time spent.
    """
    if not seconds or not signals_usable():
        yield False
        return
    fired = [False]

    def on_alarm(signum, frame):
        if not fired[0]:
            fired[0] = True
            raise GradingTimeout(seconds)

    old_handler = signal.signal(signal.SIGALRM, on_alarm)
    old_delay, old_interval = signal.setitimer(signal.ITIMER_REAL, seconds)
    t0 = time.monotonic()
    try:
        yield True
    finally:
        try:
            signal.setitimer(signal.ITIMER_REAL, 0)
        finally:
            signal.signal(signal.SIGALRM, old_handler if old_handler is not None else signal.SIG_DFL)
            if old_delay > 0:
                left = old_delay - (time.monotonic() - t0)
                signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3), old_interval)


# --------------------------------------------------------------------------------------------
# running tests
# --------------------------------------------------------------------------------------------


def _is_student_file(filename: str) -> bool:
    return (filename.startswith(("<exercise cell", "<ipython-input"))
            or "/ipykernel_" in filename or "\\ipykernel_" in filename)


def _cell_name(filename: str) -> str:
    if filename.startswith("<exercise cell"):
        return filename.strip("<>")
    return "your notebook cell"


def _where(tb, test_file: str | None) -> str:
    """Where an exception came from: the deepest student frame, else the test's line."""
    frames = traceback.extract_tb(tb)
    for fr in reversed(frames):
        if _is_student_file(fr.filename):
            line = (fr.line or linecache.getline(fr.filename, fr.lineno)).strip()
            in_func = f" in {fr.name}()" if fr.name not in ("<module>", "") else ""
            text = f"{in_func}, line {fr.lineno} of {_cell_name(fr.filename)}"
            return f"{text.lstrip(', ')}: {line}" if line else text.lstrip(", ")
    for fr in reversed(frames):
        if test_file and fr.filename == test_file:
            return (fr.line or linecache.getline(fr.filename, fr.lineno)).strip()
    return ""


def _short(text: str, limit: int = _MAX_MESSAGE) -> str:
    text = text.strip()
    return text if len(text) <= limit else text[: limit - 20].rstrip() + " ... (message cut)"


_ONLY_EXERCISE = (" (only the cells tagged 'exercise' are graded: do the imports and definitions "
                  "your functions use inside those cells)")


def _exception_message(exc: BaseException, test: GradedTest, notebook: bool = False) -> tuple[str, str]:
    """(status, message) for an exception raised by a graded test."""
    test_file = getattr(getattr(test.func, "__code__", None), "co_filename", None)
    if isinstance(exc, GradingTimeout):
        return "timeout", (f"took longer than {_fmt(test.timeout)} s and was stopped "
                           "(an endless loop, or far too many steps?)")
    if isinstance(exc, NotImplementedError):
        return "not implemented", _short(str(exc) or "not implemented yet")
    if isinstance(exc, AssertionError):
        msg = str(exc)
        if msg:
            return "failed", _short(msg)
        where = _where(exc.__traceback__, test_file)
        return "failed", _short(f"check failed: {where}" if where else "check failed")
    if isinstance(exc, SystemExit):
        return "error", f"the code called sys.exit({'' if exc.code is None else repr(exc.code)}) / raise SystemExit"
    msg = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    if isinstance(exc, NameError) and notebook:
        msg += _ONLY_EXERCISE
    where = _where(exc.__traceback__, test_file)
    return "error", _short(f"{msg}\n{where}" if where else msg)


def _unwrap_fallbacks(ns: dict, names: Sequence[str]) -> dict:
    """``ns`` with the tested names that are :func:`cse1.course.builder.fallback` wrappers replaced by
    the student's function they wrap (else a stub would pass on the reference's answers)."""
    wrapped = {n: ns[n].student for n in names
               if hasattr(ns[n], "student") and hasattr(ns[n], "reference") and callable(ns[n].student)}
    return {**ns, **wrapped} if wrapped else ns


def run_test(test: GradedTest, ns: dict, *, limits: bool = True, reraise_interrupt: bool = True,
             grading_notebook: bool = False) -> TestResult:
    """Run one graded test on ``ns`` with its time limit; never raises (but KeyboardInterrupt)."""
    res = TestResult(name=test.name, points=test.points, hint=test.hint, description=test.description)
    missing = [f for f in test.functions if f not in ns]
    if missing:
        res.status = "missing"
        res.message = "; ".join(f"define {f} in the exercise cell" for f in missing)
        return res
    ns = _unwrap_fallbacks(ns, test.functions)
    t0 = time.perf_counter()
    try:
        with time_limit(test.timeout if limits else None):
            test.func(ns)
    except KeyboardInterrupt:
        if reraise_interrupt:
            raise
        res.status, res.message = "error", "interrupted (KeyboardInterrupt)"
    except BaseException as exc:  # noqa: BLE001 -- anything the student code does is a failure
        res.status, res.message = _exception_message(exc, test, notebook=grading_notebook)
    else:
        res.status, res.score = "passed", test.points
    res.duration = time.perf_counter() - t0
    return res


def run_tests(tests: Sequence[GradedTest], ns: dict, *, limits: bool = True,
              reraise_interrupt: bool = True) -> list[TestResult]:
    """Run graded tests in order on one namespace."""
    return [run_test(t, ns, limits=limits, reraise_interrupt=reraise_interrupt) for t in tests]


# --------------------------------------------------------------------------------------------
# the 'check yourself' cell
# --------------------------------------------------------------------------------------------


def check(lesson: str, ns: dict | None = None, *, quiet: bool = False, module=None) -> GradeReport:
    """Run lesson ``lesson``'s graded tests on ``ns`` here, in this process, and print a report.

    For the 'check yourself' cell of a lesson: ``check("00")`` tests the functions defined in
    the notebook (the caller's globals). Each test runs with its time limit (SIGALRM, on the
    main thread; where signals are not available the tests run without limits, and the report
    says so).

    Parameters
    ----------
    lesson : str
        Lesson id ("00", "01", ...).
    ns : dict, optional
        The namespace to test (default: the caller's globals).
    quiet : bool
        Do not print the report.
    module : optional
        Graded tests module overriding the lookup by lesson (see :func:`lesson_module`).

    Returns
    -------
    GradeReport

    Raises
    ------
    ParameterError
        Unknown lesson.
    """
    tests = tests_for(lesson, module)
    if ns is None:
        ns = sys._getframe(1).f_globals
    if not isinstance(ns, dict):
        raise ParameterError(f"check: ns must be a dict of names, got {type(ns).__name__}")
    t0 = time.perf_counter()
    limits = signals_usable()
    results = run_tests(tests, ns, limits=limits)
    notes = [] if limits else ["time limits are off here (not on the main thread); a hanging test hangs"]
    try:
        lid = lesson_id(lesson)
    except ParameterError:
        lid = str(lesson)
    report = GradeReport(lesson=lid, notebook=None,
                         tests=results, notes=notes, duration=time.perf_counter() - t0)
    if not quiet:
        _print(report)
    return report


def _print(report: GradeReport, file=None) -> None:
    file = file if file is not None else sys.stdout
    try:
        print(report.text(), file=file)
    except UnicodeEncodeError:
        print(report.text(ascii=True), file=file)
