"""Scripted baseline policies of the paper's offline evaluation.

All four are the original's ``PolicyLongSupportiveSequence`` script with a different list of
"next" actions: bring the three tools (screws, screwdriver, joints), then per subtask ``bring leg``
followed by a "next" action drawn from the list until it succeeds, then clear the tools and wait.
Failed actions are retried.

* :func:`repeat` - next = [hold H] (the multitask *repeat* policy);
* :func:`random_hold` - next = [hold H, hold V], the hold type drawn at each attempt (the
  multitask *random* policy: not a uniformly random policy);
* :func:`always_hold` - next = [hold H] on the preference task;
* :func:`never_hold` - next = [wait]. The original crashed here (it assigned to a read-only
  property); this is its evident intended behaviour, the one the spec's numbers were measured with.

Every policy draws its "next" action with ``rs.choice`` on the generator it is given, as the
original did on numpy's global generator, so that an episode that shares one legacy generator
between the world and the policy reproduces the original's episodes seed for seed.

``n_tasks`` is the number of subtasks the script performs. The original used the number of DAG
leaves (16 on ``alternative``, 64 on ``uniform``, so *repeat* never stops there and hits the
200-step cap); ``faithful=True`` keeps that, the default uses the number of subtasks on a path
through the task (a bug fix; the spec lists it in 7.3.4).
"""

from __future__ import annotations

import numpy as np

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.planner.supportive import O_FAIL, O_NONE, O_NOT_FOUND, OBSERVATIONS, SupportivePOMDP


class UnexpectedObservation(HrcBridgeError, RuntimeError):
    """A scripted policy got an observation its script has no answer to."""


def path_length(model: SupportivePOMDP) -> int:
    """The number of subtasks on the longest path through the task DAG."""
    memo: dict[int, int] = {}

    def length(q: int) -> int:
        if q >= model.n_leaves:
            return 0
        if q not in memo:
            memo[q] = 1 + max(length(n) for n in model.leaf_successors[q])
        return memo[q]

    return max(length(q) for q in model.htm_init)


class SupportiveSequencePolicy:
    """The original ``PolicyLongSupportiveSequence`` script; see the module docstring."""

    name = "sequence-script"

    def __init__(self, model: SupportivePOMDP, next_actions: list[str], n_tasks: int,
                 rs: np.random.RandomState | None = None):
        self.model = model
        idx = model.action_index
        self.tool_brings = [idx(f"bring {o}") for o in ("screws", "screwdriver", "joints")]
        self.tool_clears = [idx(f"clear {o}") for o in ("screws", "screwdriver", "joints")]
        self.bring_leg = idx("bring leg")
        self.wait = idx("wait")
        self.next_actions = [idx(a) for a in next_actions]
        self.n_tasks = n_tasks
        self.rs = rs if rs is not None else np.random.RandomState(0)
        self.reset()

    def reset(self) -> None:
        self.to_bring = list(self.tool_brings)
        self.to_clear = list(self.tool_clears)
        self.needs_leg = True
        self.done = 0
        self.last: int | None = None

    def get_action(self) -> int:
        if self.to_bring:
            a = self.to_bring[0]
        elif self.done < self.n_tasks:
            a = self.bring_leg if self.needs_leg else int(self.rs.choice(self.next_actions))
        elif self.to_clear:
            a = self.to_clear[0]
        else:
            a = self.wait
        self.last = a
        return a

    def step(self, a: int, o: int) -> None:
        if o == O_FAIL:
            return
        if o not in (O_NONE, O_NOT_FOUND):
            raise UnexpectedObservation(f"{self.model.actions[a]} answered {OBSERVATIONS[o]}")
        if a in self.to_bring:
            self.to_bring.remove(a)
        elif a in self.to_clear:
            self.to_clear.remove(a)
        elif a == self.bring_leg:
            self.needs_leg = False
        elif a in self.next_actions and o == O_NONE:
            self.done += 1
            self.needs_leg = True
        elif a != self.wait:
            raise UnexpectedObservation(f"{self.model.actions[a]} answered {OBSERVATIONS[o]}")


def _n_tasks(model: SupportivePOMDP, faithful: bool) -> int:
    return model.n_leaves if faithful else path_length(model)


def repeat(model: SupportivePOMDP, rs: np.random.RandomState | None = None,
           faithful: bool = False) -> SupportiveSequencePolicy:
    p = SupportiveSequencePolicy(model, ["hold H"], _n_tasks(model, faithful), rs)
    p.name = "repeat"
    return p


def random_hold(model: SupportivePOMDP, rs: np.random.RandomState | None = None,
                faithful: bool = False) -> SupportiveSequencePolicy:
    # the original's random policy was always given the number of subtasks per episode
    p = SupportiveSequencePolicy(model, ["hold H", "hold V"], path_length(model), rs)
    p.name = "random"
    return p


def always_hold(model: SupportivePOMDP, rs: np.random.RandomState | None = None,
                faithful: bool = False) -> SupportiveSequencePolicy:
    p = SupportiveSequencePolicy(model, ["hold H"], _n_tasks(model, faithful), rs)
    p.name = "always-hold"
    return p


def never_hold(model: SupportivePOMDP, rs: np.random.RandomState | None = None,
               faithful: bool = False) -> SupportiveSequencePolicy:
    p = SupportiveSequencePolicy(model, ["wait"], _n_tasks(model, faithful), rs)
    p.name = "never-hold"
    return p


BASELINES = {"repeat": repeat, "random": random_hold, "always-hold": always_hold, "never-hold": never_hold}
