"""The search's tables, computed once per model: the exact filter, the task script per state (the
rollout policy and the tie-breaker of the improved search) and the actions worth searching.

All are pure functions of a :class:`~hrc_bridge.planner.supportive.SupportivePOMDP`, shared by the
faithful and the improved search (:mod:`hrc_bridge.planner.faithful`,
:mod:`hrc_bridge.planner.improved`).
"""

from __future__ import annotations

from hrc_bridge.planner.belief import ExactFilter
from hrc_bridge.planner.htm import CONSUMES
from hrc_bridge.planner.supportive import A_ASK, A_WAIT, SupportivePOMDP

__all__ = ["HOLD", "needed_later", "shared_filter", "task_rollout_table", "useful_actions"]


def shared_filter(model: SupportivePOMDP) -> ExactFilter:
    """The exact filter of ``model``, built once per model (its tables are read-only)."""
    f = model.__dict__.get("_exact_filter")
    if f is None:
        f = model.__dict__["_exact_filter"] = ExactFilter(model)
    return f


def needed_later(model: SupportivePOMDP) -> list[set[int]]:
    """Per HTM index, the objects that the current subtask or any later one needs (clean and
    final: none). Clearing such an object is dominated: it costs an action and must be undone."""
    memo: dict[int, set[int]] = {}

    def need(q: int) -> set[int]:
        if q >= model.n_leaves:
            return set()
        if q not in memo:
            memo[q] = set()  # the DAG has no cycles; this only guards the recursion
            out = {i for _, i in model.leaf_conditions[q]}
            for n in model.leaf_successors[q]:
                out |= need(n)
            memo[q] = out
        return memo[q]

    return [need(q) for q in range(model.n_htm_states)]


def useful_actions(model: SupportivePOMDP) -> list[list[int]]:
    """Per state, the actions a tree node first reached in that state considers: not a bring of
    a present object, a clear of an absent one or of one still needed, nor a bring once the task
    is over. In the noise-free search the objects below a node are fixed by the history, so its
    first state tells."""
    needed = needed_later(model)
    table = []
    for s in range(model.n_states):
        q = s >> model.shift_htm
        over = q >= model.n_leaves
        acts = []
        for a in model.available_actions:
            if a > A_ASK:
                i = model.action_object[a]
                present = (s >> i) & 1
                if model.action_is_bring[a] and (present or over):
                    continue
                if not model.action_is_bring[a] and (not present or i in needed[q]):
                    continue
            acts.append(a)
        table.append(acts)
    return table


HOLD = -1  # rollout table marker: "the hold phase of a subtask that a hold helps"


def task_rollout_table(model: SupportivePOMDP) -> list[int]:
    """The task script per state: bring the current subtask's first missing object, then the hold
    phase (:data:`HOLD`) if a hold helps this subtask, else wait; in *clean*, clear the first
    object left on the workspace, then wait."""
    table = [A_WAIT] * model.n_states
    for s in range(model.n_states):
        q = s >> model.shift_htm
        if q == model.htm_clean:
            for i in reversed(range(model.n_objects)):  # the original scripts' clearing order
                if (s >> i) & 1:
                    table[s] = model.clear_action[i] if model.clear_action[i] >= 0 else A_WAIT
                    if table[s] != A_WAIT:
                        break
            continue
        if q >= model.n_leaves:
            continue
        a = -1
        conds = model.leaf_conditions[q]
        # tools (used) first, last listed first as the original scripts bring them, then parts
        order = [i for k, i in reversed(conds) if k != CONSUMES] + [i for k, i in conds if k == CONSUMES]
        for i in order:
            if not (s >> i) & 1:
                a = model.bring_action[i]
                break
        if a < 0:
            a = HOLD if model.leaf_hold[q] is not None else A_WAIT
        table[s] = a
    return table
