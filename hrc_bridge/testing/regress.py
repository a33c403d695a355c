"""Regression tests on recorded sessions: the helpers behind the ``session_regress`` fixture.

A user who changes the planner keeps a few session bags (``bags/`` holds ours) and checks, in their
own test suite, that the planner still decides the same on the recorded observations, or exactly
where a deliberate change departs::

    def test_my_sessions(session_regress):
        session_regress.assert_identical("bags/session_A.bag")
        result = session_regress("bags/session_B.bag", cost_hold=10.0)
        assert not result.identical and result.difference.step >= 3

Enable the fixture with ``pytest_plugins = ["hrc_bridge.testing.plugin"]`` in a ``conftest.py``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hrc_bridge.session.recording import RecordedSession, load_session
from hrc_bridge.session.regress import Difference, RegressionResult, regress

__all__ = [
    "Difference",
    "RecordedSession",
    "RegressionResult",
    "SessionRegress",
    "load_session",
    "regress",
]


class SessionRegress:
    """Re-plan session bags: ``regress(bag, **overrides)`` and ``assert_identical(bag)``.

    Bags are parsed once and cached per instance (one instance per test).
    """

    def __init__(self) -> None:
        self._sessions: dict[str, RecordedSession] = {}

    def session(self, bag: str | Path) -> RecordedSession:
        key = str(Path(bag).resolve())
        if key not in self._sessions:
            self._sessions[key] = load_session(bag)
        return self._sessions[key]

    def __call__(self, bag: str | Path, tolerance: float = 1e-6, **overrides: Any) -> RegressionResult:
        return regress(self.session(bag), overrides or None, tolerance)

    def assert_identical(
        self, bag: str | Path, tolerance: float = 1e-6, **overrides: Any
    ) -> RegressionResult:
        """Fail the test with the first differing decision unless the re-planned session is identical."""
        result = self(bag, tolerance, **overrides)
        if not result.identical:
            raise AssertionError(f"{bag}: {result.summary()}")
        return result
