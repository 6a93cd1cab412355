"""The course: solution notebooks → student notebooks (:mod:`~cse1.course.builder`) and the
grader (:mod:`~cse1.course.grading`). Sits on top of every other layer (``docs/architecture.md``).
"""

from cse1._lazy import attach

__getattr__, __dir__ = attach(__name__, ("builder", "grading"))
