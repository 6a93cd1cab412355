"""Autograding of the course notebooks.

Graded tests
    ``cse1/course/grading/lessons/lessonNN.py`` holds lesson NN's graded tests, each a function of the
    student's namespace registered with :func:`graded` (points, time limit, the student
    functions it needs, a hint). See :mod:`cse1.course.grading.core`.
Checking yourself
    The last cell of a lesson calls ``check("NN")``: the tests run on the notebook's own
    namespace, in the kernel, each with its time limit, and a report is printed.
Grading a notebook
    :func:`grade_notebook` (``cse1 grade NOTEBOOK``) loads only the code cells tagged
    ``exercise`` into a fresh namespace in a child process and runs the tests there, so that
    nothing in the notebook can hang or kill the grader; ``GradeReport.to_gradescope()`` gives
    Gradescope's ``results.json``. ``cse1 grade --folder DIR --csv FILE`` grades a class.
"""

from cse1.course.grading.core import (
    GradedTest,
    GradeReport,
    GradingTimeout,
    NotebookError,
    TestResult,
    available_lessons,
    check,
    graded,
    lesson_id,
    lesson_module,
    tests_for,
)
from cse1.course.grading.notebook import (
    exercise_cells,
    grade_notebook,
    lesson_from_filename,
    lesson_from_metadata,
)

__all__ = [
    "graded",
    "check",
    "grade_notebook",
    "tests_for",
    "GradeReport",
    "TestResult",
    "GradedTest",
    "GradingTimeout",
    "NotebookError",
    "available_lessons",
    "lesson_id",
    "lesson_module",
    "exercise_cells",
    "lesson_from_filename",
    "lesson_from_metadata",
]
