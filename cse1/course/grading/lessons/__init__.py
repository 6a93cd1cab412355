"""The graded tests of the lessons: ``lessonNN.py`` for lesson NN (``course/solutions/NN_*.ipynb``).

Each module defines its tests with :func:`cse1.course.grading.graded`; importing it registers them
in ``__graded_tests__`` in order of definition. :func:`cse1.course.grading.tests_for` finds a module
by lesson id.
"""
