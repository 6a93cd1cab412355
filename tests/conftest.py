"""Suite-wide settings.

Under pytest-xdist (``make test`` runs ``pytest -n auto --dist loadgroup``) the modules whose
tests share cached closed-loop runs are kept on one worker each, so a run is computed once.
"""

from __future__ import annotations

import pytest

#: modules whose tests share expensive cached runs (functools.lru_cache / module fixtures)
_SHARED_RUNS = {"test_runner", "test_gnc", "test_pathfollow", "test_report"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        module = getattr(item, "module", None)  # a doctest item has none
        name = module.__name__.rsplit(".", 1)[-1] if module is not None else ""
        if name in _SHARED_RUNS:
            item.add_marker(pytest.mark.xdist_group(name))
