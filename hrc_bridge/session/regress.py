"""Regression of a recorded session: re-plan it offline and find the first decision that differs.

A planner built from the session's planner record (recorded seed and parameters) chooses an
action, which is compared with the recorded one, then gets the recorded observation, and so on
(:func:`hrc_bridge.planner.driver.replay`). Because the controller plans synchronously with a fixed
budget, an unchanged planner reproduces the recording exactly. Overrides change planner
parameters first, to see where a change would alter a session. The command line is
``hrc-bridge regress`` (:mod:`hrc_bridge.session.cli`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrc_bridge.planner.driver import Difference, Planner, planner_code_digest, replay
from hrc_bridge.session.recording import RecordedSession, load_session

__all__ = ["Difference", "RegressionResult", "regress"]


@dataclass
class RegressionResult:
    """The outcome of :func:`regress`."""

    session: RecordedSession
    compared: int
    difference: Difference | None = None
    replanned: list[tuple[str, float]] = field(default_factory=list)  # (action, p_H) per step

    @property
    def identical(self) -> bool:
        return self.difference is None

    def summary(self) -> str:
        if self.difference is None:
            return f"identical ({self.compared} decisions)"
        return f"first difference at {self.difference}" + self.code_note()

    def code_note(self) -> str:
        """Why a session may differ: the planner code is not the code it was recorded with."""
        recorded, now = self.session.planner_code, planner_code_digest()
        if recorded and recorded != now:
            return f" (the planner code changed since the recording: {recorded} -> {now})"
        return ""


def regress(
    path: str | Path | RecordedSession, overrides: Mapping[str, Any] | None = None, tolerance: float = 1e-6
) -> RegressionResult:
    """Re-plan a recorded session; ``overrides`` change planner parameters first.

    Raises:
        SessionError: ``path`` is not a readable session bag.
        RecordError: a bad override (unknown name, wrong type).
        ValueError: an override out of its range.
    """
    session = path if isinstance(path, RecordedSession) else load_session(path)
    planner = Planner.from_record(session.planner_record, overrides)
    outcome = replay(planner, session.decisions, tolerance)
    return RegressionResult(session, outcome.compared, outcome.difference, outcome.replanned)
