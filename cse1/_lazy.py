"""Lazy submodules for cse1's packages: ``cse1.viz.plots`` loads matplotlib only when used.

:func:`attach` gives a package the module-level ``__getattr__`` and ``__dir__`` (PEP 562) that
import a listed submodule on first access and show it to tab completion.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable

__all__ = ["attach"]


def attach(package: str, submodules: Iterable[str], eager: Iterable[str] = ()) -> tuple[Callable, Callable]:
    """``(__getattr__, __dir__)`` for ``package`` whose ``submodules`` load on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    submodules : iterable of str
        Submodule names imported on first attribute access.
    eager : iterable of str
        Further public names the package defines itself (shown by ``dir``).
    """
    names = tuple(submodules)
    shown = sorted(set(names) | set(eager))

    def __getattr__(name: str):
        if name in names:
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return list(shown)

    return __getattr__, __dir__
