"""pytest set-up shared by tests/ and the doctests of domain/."""

from __future__ import annotations

import pytest

#: Modules whose doctests run the compiled simulation engine (about 20 s to compile afresh).
_ENGINE_DOCTESTS = (
    "domain.simulation",
    "domain.simulated_level.with_simulated_levels",
    "domain.equations_of_motion",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if isinstance(item, pytest.DoctestItem) and item.name.startswith(_ENGINE_DOCTESTS):
            item.add_marker(pytest.mark.slow)
