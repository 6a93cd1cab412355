"""Systems: the closed loops and what judges them.

Modules: :mod:`~cse1.systems.pathfollow` (path + controller + allocation on MuJoCo),
:mod:`~cse1.systems.runner` (planner + LOS on a vessel), :mod:`~cse1.systems.gnc` (the full GNC
loop, 6.5), :mod:`~cse1.systems.scenarios` (scenario files), :mod:`~cse1.systems.evaluation`
(the thesis' planner tables, 6.4), :mod:`~cse1.systems.report`, :mod:`~cse1.systems.compliance`
(the COLREGs evaluator), :mod:`~cse1.systems.suites` and :mod:`~cse1.systems.sweep`.
May import every layer below it (``docs/architecture.md``).
"""

from cse1._lazy import attach

__getattr__, __dir__ = attach(__name__, ("pathfollow", "runner", "gnc", "scenarios", "evaluation", "report",
                                         "compliance", "suites", "sweep"))
