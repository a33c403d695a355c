"""The exact optimum of the supportive model on tasks where the belief factorises (an upper bound).

On a sequential task whose preference is known (``p_preferences`` 0 or 1, no preference change)
and whose every leaf uses or consumes every object - the multitask ``sequence`` task - the robot
always knows the HTM position (a right hold and a wait always complete the subtask; every
``fail`` is observed), and the exogenous flips are independent per object. The exact belief is
then a product of per-object marginals, and each marginal is fixed by two numbers: the object's
last observed value ``v`` and the number ``k`` of noise steps since (``P(present) = 1/2 + (v -
1/2)(1 - 2 p_changed)^k``). A bring or a clear reveals its object (``not-found``, ``none`` and
``fail`` each tell the value); a subtask transition sets every object (used: present, consumed:
absent). So the belief MDP has the finite state ``(leaf, (v_i, k_i) per object)`` and is solved
exactly by value iteration, per leaf (after a transition the objects are known, so each leaf's
value is its own problem plus the next leaf's value at the known state).

:func:`solve_chain` returns the optimal expected return from the start belief - no policy
(scripted, POMCP or any other) can have a higher expected return under the model - together with
the optimal policy as a function of the factored belief (:class:`ChainPolicy`), which can be run
against the evaluation's world to see its return on the same episodes. Ages are capped at
``age_cap`` (a belief older than that is treated as that old); the optimal policy never lets a
needed object's belief get old, and the value is stable in the cap (checked in the tests).

How close POMCP and the scripted policies come to it: ``docs/decisions.md`` (section Planner).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrc_bridge.planner.htm import CONSUMES, USES
from hrc_bridge.planner.supportive import (
    A_ASK,
    A_HOLD_H,
    A_HOLD_V,
    A_WAIT,
    O_FAIL,
    O_NONE,
    SupportivePOMDP,
)


def _check(model: SupportivePOMDP) -> int:
    """The known preference bit; ValueError if the model's belief does not factorise."""
    p = model.params
    if model.n_pref != 1 or p.p_preferences[0] not in (0.0, 1.0) or p.p_change_preference > 0:
        raise ValueError("exact solution needs a known preference (p_H 0 or 1, no preference change)")
    if len(model.htm_init) != 1 or any(len(s) != 1 for s in model.leaf_successors):
        raise ValueError("exact solution needs a sequential task (one start leaf, one successor each)")
    for q, conds in enumerate(model.leaf_conditions):
        kinds = {i: k for k, i in conds}
        plain = all(k in (USES, CONSUMES) for k in kinds.values())
        if sorted(kinds) != list(range(model.n_objects)) or not plain:
            raise ValueError(f"exact solution needs every leaf to use or consume every object "
                             f"(leaf '{model.htm_names[q]}' does not)")
    if model.faithful:
        raise ValueError("exact solution is for the default model (no dead body bit)")
    return int(p.p_preferences[0])


@dataclass
class ChainSolution:
    """Optimal values of a factored sequential task (see the module docstring)."""

    value: float  # optimal expected return from the start belief
    leaf_values: list[float]  # optimal value at each leaf (and clean) from its entry belief
    policy: ChainPolicy


class ChainPolicy:
    """The optimal policy of :func:`solve_chain`: track the factored belief, act greedily."""

    def __init__(self, model: SupportivePOMDP, age_cap: int, tables: dict[int, np.ndarray],
                 entry: list[tuple[int, ...]], start: tuple[int, ...]):
        self.model = model
        self.cap = age_cap
        self.tables = tables  # phase (leaf index or clean) -> best action per joint object state
        self.entry = entry  # per phase: the object states right after entering it
        self.start = start
        self.reset()

    def reset(self) -> None:
        self.q = self.model.htm_init[0]
        self.x = list(self.start)
        self.last: int | None = None

    def _index(self) -> int:
        s = 2 * (self.cap + 1)
        i = 0
        for j in self.x:
            i = i * s + j
        return i

    def get_action(self) -> int:
        self.last = int(self.tables[self.q].flat[self._index()])
        return self.last

    def step(self, a: int, o: int) -> None:
        m, cap = self.model, self.cap
        if a <= A_HOLD_V and o == O_NONE:  # a completed subtask, or the final wait in clean
            self.q = m.leaf_successors[self.q][0] if self.q < m.n_leaves else m.htm_final
            if self.q != m.htm_final:
                self.x = list(self.entry[self.q])
            return
        self.x = [(j // (cap + 1)) * (cap + 1) + min(j % (cap + 1) + 1, cap) for j in self.x]
        if a > A_ASK:  # the observation tells the object's value
            i = m.action_object[a]
            present = (o != O_FAIL) if m.action_is_bring[a] else (o == O_FAIL)
            self.x[i] = (cap + 1) if present else 0


def solve_chain(model: SupportivePOMDP, age_cap: int = 10, tol: float = 1e-9) -> ChainSolution:
    """Solve the factored belief MDP of a sequential, known-preference task exactly."""
    pref = _check(model)
    p = model.params
    n, cap = model.n_objects, age_cap
    size = 2 * (cap + 1)
    v_of = np.arange(size) // (cap + 1)
    k_of = np.arange(size) % (cap + 1)
    decay = 1.0 - 2.0 * p.p_changed_by_human
    pi = 0.5 + (v_of - 0.5) * decay ** (k_of + 1)  # P(present) after this step's noise
    aged = v_of * (cap + 1) + np.minimum(k_of + 1, cap)
    known_present, known_absent = cap + 1, 0
    shape = (size,) * n

    def axis(arr: np.ndarray, i: int) -> np.ndarray:
        sh = [1] * n
        sh[i] = size
        return arr.reshape(sh)

    p_present = [axis(pi, i) for i in range(n)]
    n_present = sum(p_present)  # expected number of objects present after the noise

    def age_all(v: np.ndarray) -> np.ndarray:
        return v[np.ix_(*([aged] * n))]

    def set_one(v: np.ndarray, i: int, j: int) -> np.ndarray:
        """V with object i set to state j and the others aged, broadcast along axis i."""
        idx = [aged] * n
        idx[i] = np.array([j])
        return v[np.ix_(*idx)]

    def solve_phase(q: int, cont: float) -> tuple[np.ndarray, np.ndarray]:
        """Values and best actions in leaf q (or clean), ``cont`` the value after its exit."""
        clean = q == model.htm_clean
        exits: dict[int, np.ndarray | float] = {}  # action -> its value when it leaves the phase
        stay_fail: dict[int, float] = {}  # action -> probability it stays (a failing hold)
        base_r: dict[int, float] = {}
        if clean:
            exits[A_WAIT] = p.r_final - p.cost_get * n_present
            for a in (A_HOLD_H, A_HOLD_V):  # a hold in clean always fails
                exits[a], stay_fail[a], base_r[a] = np.zeros(()), 1.0, -p.cost_hold
        else:
            h = model.leaf_hold[q]
            missing = sum(1.0 - p_present[i] for i in range(n))
            indep = (p.r_preference - p.cost_hold) if (p.reward_independent_preference and not pref) else 0.0
            trans = p.r_subtask - p.cost_get * missing + indep + cont
            for a in (A_WAIT, A_HOLD_H, A_HOLD_V):
                r0 = 0.0 if a == A_WAIT else -p.cost_hold
                match = pref and ((h == "h" and a == A_HOLD_H) or (h == "v" and a == A_HOLD_V))
                if a == A_WAIT or match:
                    exits[a] = r0 + (p.r_preference if match else 0.0) + trans
                else:
                    exits[a] = (1.0 - p.p_hold_fail) * (r0 + trans)
                    stay_fail[a] = p.p_hold_fail
                    base_r[a] = r0
        v = np.broadcast_to(exits[A_WAIT], shape).copy()
        acts = list(range(model.n_actions))
        for _ in range(10000):
            va = age_all(v)
            cand = []
            for a in acts:
                if a in exits:
                    val = np.broadcast_to(exits[a], shape)
                    if a in stay_fail:
                        val = val + stay_fail[a] * (base_r[a] + va)
                elif a == A_ASK:
                    val = -p.cost_intrinsic + va
                else:
                    i = model.action_object[a]
                    pr = p_present[i]
                    up, down = set_one(v, i, known_present), set_one(v, i, known_absent)
                    if model.action_is_bring[a]:
                        p_up = 1.0 - p.p_fail * (1.0 - pr)
                    else:
                        p_up = p.p_fail * pr
                    val = -p.cost_intrinsic + p_up * up + (1.0 - p_up) * down
                cand.append(np.broadcast_to(val, shape))
            stack = np.stack(cand)
            new = stack.max(axis=0)
            delta = float(np.abs(new - v).max())
            v = new
            if delta < tol:
                break
        return v, np.asarray(acts)[stack.argmax(axis=0)]

    def entry_state(q: int) -> tuple[int, ...]:
        """Object states right after the transition into phase q (q > start)."""
        prev = next(r for r in range(model.n_leaves) if model.leaf_successors[r][0] == q)
        kinds = {i: k for k, i in model.leaf_conditions[prev]}
        return tuple(known_present if kinds[i] == USES else known_absent for i in range(n))

    start = (1,) * n  # absent, one flip old (sample_start flips each object once)
    order = []
    q = model.htm_init[0]
    while q < model.n_leaves:
        order.append(q)
        q = model.leaf_successors[q][0]
    order.append(model.htm_clean)
    entries: list[tuple[int, ...]] = [start] * model.n_htm_states
    for q in order[1:]:
        entries[q] = entry_state(q)
    tables: dict[int, np.ndarray] = {}
    values: dict[int, float] = {}
    cont = 0.0
    cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
    for q in reversed(order):
        key = ("clean",) if q == model.htm_clean else (model.leaf_hold[q], tuple(model.leaf_conditions[q]))
        if key not in cache:
            cache[key] = solve_phase(q, 0.0)  # the continuation adds a constant to every exit
        v, best = cache[key]
        tables[q] = best
        values[q] = float(v[entries[q]]) + cont
        cont = values[q]
    policy = ChainPolicy(model, cap, tables, entries, start)
    return ChainSolution(values[order[0]], [values[q] for q in order], policy)
