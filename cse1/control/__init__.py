"""Control: the backstepping maneuvering controller (5.3, App. B), thrust allocation (App. C)
and a simple waypoint autopilot.

Modules: :mod:`~cse1.control.backstepping`, :mod:`~cse1.control.allocation`,
:mod:`~cse1.control.autopilot`. Imports only :mod:`cse1.physics` and the top-level helpers
(``docs/architecture.md``).
"""

from cse1._lazy import attach

__getattr__, __dir__ = attach(__name__, ("backstepping", "allocation", "autopilot"))
