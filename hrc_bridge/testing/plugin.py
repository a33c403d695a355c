"""pytest plugin: the ``session_regress`` fixture (see :mod:`hrc_bridge.testing.regress`).

Enable it in a ``conftest.py`` with ``pytest_plugins = ["hrc_bridge.testing.plugin"]``.
"""

from __future__ import annotations

import pytest

from hrc_bridge.testing.regress import SessionRegress


@pytest.fixture
def session_regress() -> SessionRegress:
    """Re-plan recorded session bags: ``session_regress(bag, **overrides)`` -> RegressionResult,
    ``session_regress.assert_identical(bag)``."""
    return SessionRegress()
