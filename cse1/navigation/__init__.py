"""Navigation: the nonlinear passive observer (5.1) and its GNSS/compass measurements (6.5.1).

Module: :mod:`~cse1.navigation.observer`. Imports only :mod:`cse1.physics` and the top-level
helpers (``docs/architecture.md``).
"""

from cse1._lazy import attach

__getattr__, __dir__ = attach(__name__, ("observer",))
