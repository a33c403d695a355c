"""The planner protocol: what every policy the evaluation runs implements.

The faithful and the improved POMCP (:class:`~hrc_bridge.planner.search.Search`), the scripted
baselines (:mod:`hrc_bridge.planner.policies`) and the exact optimum
(:class:`~hrc_bridge.planner.exact.ChainPolicy`) all act through these three calls, on the model's
action and observation indices.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["PlannerPolicy"]


@runtime_checkable
class PlannerPolicy(Protocol):
    """A policy of the supportive POMDP."""

    def reset(self) -> None:
        """Back to the start of an episode."""

    def get_action(self) -> int:
        """The next action (an index of ``model.actions``)."""
        ...

    def step(self, a: int, o: int) -> None:
        """Action ``a`` was done and observation ``o`` (an index of ``model.observations``) came back."""
