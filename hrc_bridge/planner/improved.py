"""The improved POMCP (the default mode): standard POMCP on the exact belief, with the fixes of the
original's weaknesses.

* The simulated state flows down the tree (no per-node rejection sampling), each visited node
  accumulates its particles, values are plain running means, and the decision is the most visited
  action; the tree is re-rooted at every real step (the start node is kept for ``reset``).
* The real belief is the exact Bayes filter: the root samples its states from it, p_H and the HTM
  belief are exact, and an observation the model cannot produce leaves the prediction instead of
  crashing. With ``belief='particles'`` the root keeps particles and re-invigorates them
  (rejection from the previous root, then prediction without the observation).
* Simulations run to the end of the task (``horizon`` transitions, ``max_steps`` cap) and return
  0 at the cap (no bootstrapping).
* The search plans on the model without the exogenous flips (``search_noise=False``) while the
  exact belief keeps them, and charges ``step_cost`` per simulated step in their place, so that
  undiscounted plans do not procrastinate; a model without flips is searched as it is, with no
  step cost.
* The rollout is a belief-free task script (:mod:`hrc_bridge.planner.rollout`): bring the current
  subtask's missing objects, hold in a fraction p_H of the rollouts, wait; clear at the end.
* Pointless actions are not searched (``prune``); ties (``tie_margin``) are decided by the task
  script's order.
* A question about the hold preference (``wait``, a hold or ``ask hold`` while p_H is uncertain)
  is decided by an exact one-step lookahead with common random numbers (``lookahead_visits``).
* An answer that moves p_H by more than ``stale_p`` starts a fresh tree.
* On a chain task the rollout holds with the current subtask's own type.

Why each of these, with the figures measured: ``docs/decisions.md`` (section Planner).
"""

from __future__ import annotations

import math

import numpy as np

from hrc_bridge.planner.belief import histogram
from hrc_bridge.planner.config import Backup, BeliefKind, HorizonType, Rollout
from hrc_bridge.planner.rollout import HOLD, needed_later, task_rollout_table, useful_actions
from hrc_bridge.planner.search import Node, Search
from hrc_bridge.planner.supportive import A_ASK, A_HOLD_H, A_HOLD_V, A_WAIT, SupportivePOMDP

__all__ = ["ImprovedSearch"]


class ImprovedSearch(Search):
    """The improved POMCP (``PlannerConfig.faithful=False``); see the module docstring."""

    def _search_model(self) -> SupportivePOMDP:
        # The default search plans on the model without the exogenous flips (the paper's "remove
        # part of the randomness" of the planning model): they are rare, unobservable events the
        # robot cannot act on, and they drown differences of one action's cost in noise. The real
        # belief (exact filter) keeps them, so the root samples the states they lead to.
        model, cfg = self.model, self.config
        p = model.params
        noisy = p.p_changed_by_human > 0 or p.p_change_preference > 0
        # The step cost stands in for the flips the noise-free search leaves out (each step risks
        # a needed tool moving away): with no flip removed there is nothing to stand in for.
        self.step_cost = cfg.step_cost if noisy and not cfg.search_noise else 0.0
        if not cfg.search_noise and noisy:
            return SupportivePOMDP(
                model.htm, p.with_(p_changed_by_human=0.0, p_change_preference=0.0),
                faithful=model.faithful)
        return model

    def _prepare(self) -> None:
        model = self.model
        self._rollout_table = task_rollout_table(model)
        self._needed = needed_later(model)
        self._useful = useful_actions(model) if self.config.prune > 0 else [
            list(model.available_actions)] * model.n_states
        holds = [h for h in model.leaf_hold if h is not None]
        self._frac_h = holds.count("h") / len(holds) if holds else 0.5
        # On a chain (one start leaf, one successor each) the robot knows which subtask it is
        # in - a wait or a successful hold completes it, a failed hold is observed - so the
        # rollout may hold with the subtask's own type; with alternatives it must guess.
        chain = len(model.htm_init) == 1 and all(len(x) == 1 for x in model.leaf_successors)
        self._rollout_hold = ([A_HOLD_H if h == "h" else A_HOLD_V if h == "v" else -1
                               for h in model.leaf_hold] if chain else None)

    def _root_particles(self) -> bool:
        return self.config.belief is BeliefKind.PARTICLES

    def _sample_root(self) -> int:
        if self.config.belief is BeliefKind.PARTICLES:
            parts = self.node.particles
            return parts[int(self._rnd() * len(parts))]
        return super()._sample_root()

    def _after_search(self) -> None:
        """Decide a preference question by an exact one-step lookahead (value of information).

        When the hold preference is uncertain and the search's choice is ``wait``, a hold or
        ``ask hold``, the tree's values of those actions are not comparable: UCB locks on to
        the one that looked best early, deepens its subtree, and leaves the others with a
        handful of visits and rollout-only values (on the live task the search chose ask, hold H
        or hold V depending on the seed). Here each candidate ``a`` is valued as
        ``sum_o P(o | b, a) (E[r | b, a, o] - step_cost + V(b_ao))``: the observation
        probabilities and expected rewards come from the exact filter, and each posterior
        ``b_ao`` (the preference almost settled: ``fail``/``no`` against ``none``/``yes``) gets
        its own search of ``lookahead_visits`` simulations from a fresh node, all with the same
        random numbers, so that the differences between candidates are not drowned in sampling
        noise. ``V`` is the value of the posterior search's choice. The decision is the best
        candidate (:meth:`choose`); the tree itself is left as it was.
        """
        node, cfg, m = self.node, self.config, self.model
        if node.n == 0 or node.acts is None or cfg.lookahead_visits <= 0:
            return
        eps = max(cfg.prune, 1e-9)
        if not eps < self._p_hold < 1 - eps:
            return
        info = (A_WAIT, A_HOLD_H, A_HOLD_V, A_ASK)
        if self.choose() not in info:
            return
        cands = [a for a in info if a in node.acts]
        # the task script's action (e.g. bring the part the current subtask consumes) competes
        # too: UCB may have starved it, and a decision among the questions alone cannot bring
        scripted = self._rollout_action_for_belief()
        if scripted in node.acts and scripted not in cands:
            cands.append(scripted)
        if len(cands) < 2:
            return
        saved = (self.belief, self.node, self._root_states, self._root_cum, self._root_total,
                 self._p_hold)
        seed = int(self._rnd() * 2**31)
        after = int(self._rnd() * 2**31)
        values = {}
        try:
            for a in cands:
                q = 0.0
                for o, (p_o, r_o) in self.filter.outcomes(saved[0], a).items():
                    self.belief = self.filter.update(saved[0], a, o)[0]
                    self._set_root_sampler()
                    child = Node(m.n_actions)
                    child.acts = acts = self._root_actions()  # under the posterior just set
                    self.node = child
                    self.rng.seed(seed)  # common random numbers across the posteriors
                    for _ in range(cfg.lookahead_visits):
                        self._simulate(child, None)
                    self.n_simulations += cfg.lookahead_visits
                    best = max(acts, key=lambda x: (child.na[x], -x))
                    q += p_o * (r_o - self.step_cost + child.qa[best])
                values[a] = q
        finally:
            (self.belief, self.node, self._root_states, self._root_cum, self._root_total,
             self._p_hold) = saved
            self.rng.seed(after)
        node.refined = values

    def choose(self) -> int:
        """The decision at the current node without further search."""
        node = self.node
        na = node.na
        if node.n == 0:
            return self._rollout_action_for_belief()
        if node.refined:
            vals = node.refined
            return max(vals, key=lambda a: (vals[a], -a))
        acts = node.acts or range(len(na))
        best = max(acts, key=lambda a: (na[a], node.qa[a] if na[a] else -math.inf, -a))
        # Ties: actions whose values differ by less than tie_margin (e.g. the order in which the
        # tools are brought, all worth the same in the noise-free search) are decided by the task
        # script - tools first, in the original script's order, then parts - so that equal plans
        # come out the same way every time (and like the scripted baselines).
        scripted = self._rollout_action_for_belief()
        if (scripted != best and scripted in acts and na[scripted] >= 3
                and node.qa[scripted] >= node.qa[best] - self.config.tie_margin):
            return scripted
        return best

    def _rollout_action_for_belief(self) -> int:
        """With no search at all, the task heuristic's action in the most likely state."""
        s = self._root_states[int(np.argmax(np.diff([0.0, *self._root_cum])))]
        a = self._rollout_table[s]
        if a == HOLD:
            own = self._rollout_hold  # on a chain: the subtask's own hold type, as the rollout
            q = s >> self.model.shift_htm
            if own is not None and q < len(own) and own[q] >= 0:
                a = own[q]
            else:
                a = A_HOLD_H if self._frac_h >= 0.5 else A_HOLD_V
            return a if self.p_preference_exact >= 0.5 else A_WAIT
        return a

    def q_values(self) -> list[float | None]:
        node = self.node
        return [node.qa[a] if node.na[a] else None for a in range(len(node.na))]

    def _simulate(self, root: Node, forced: int | None) -> None:
        m, cfg = self.model, self.config
        rnd, step = self._rnd, self._step
        n_actions = m.n_actions
        sh, final = m.shift_htm, m.htm_final
        htm_h = cfg.horizon_type is HorizonType.HTM
        gamma = m.params.discount
        c = cfg.exploration
        cap = cfg.n_particles
        useful = self._useful
        max_backup = cfg.backup is Backup.MAX
        step_cost = self.step_cost
        s = self._sample_root()
        hz = cfg.horizon
        steps = cfg.max_steps
        node = root
        if node.acts is None:
            node.acts = self._root_actions()
        path: list[tuple[Node, list[int], int, float]] = []  # (node, its actions, action, reward)
        tail = 0.0
        calls = 0
        a_forced = forced
        while hz > 0 and steps > 0:
            na = node.na
            acts = node.acts
            if a_forced is not None:
                a, a_forced = a_forced, None
            elif node.n < len(acts) and 0 in [na[x] for x in acts]:
                # untried actions first, the task script's choice before the others
                a = self._rollout_table[s]
                if a < 0 or na[a] != 0 or a not in acts:
                    untried = [x for x in acts if na[x] == 0]
                    a = untried[int(rnd() * len(untried))]
            else:
                qa = node.qa
                if cfg.relative_exploration:
                    c = cfg.exploration * max(1e-9, max(qa[x] for x in acts) - min(qa[x] for x in acts))
                logn = math.log(node.n)
                best, a = -math.inf, acts[0]
                for x in acts:
                    k = na[x]
                    v = qa[x] + c * math.sqrt(logn / k) if k else math.inf
                    if v > best:
                        best, a = v, x
            s2, o, r = step(s, a)
            r -= step_cost
            calls += 1
            steps -= 1
            if (s2 >> sh) == final:
                hz = 0
            elif htm_h:
                if (s2 >> sh) != (s >> sh):
                    hz -= 1
            else:
                hz -= 1
            path.append((node, acts, a, r))
            chd = node.ch[a]
            if chd is None:
                chd = node.ch[a] = {}
            child = chd.get(o)
            if child is None:
                child = chd[o] = Node(n_actions, [s2])
                child.acts = useful[s2]
                if hz > 0 and steps > 0:
                    tail, k = self._rollout_default(s2, hz, steps)
                    calls += k
                break
            if len(child.particles) < cap:
                child.particles.append(s2)
            node = child
            s = s2
        # With cfg.backup == 'max', above each node the return continues with the node's best
        # action value rather than this simulation's exploring return: with plain means, UCB's
        # exploration at every depth of a long supportive episode pulls all root values together.
        ret = tail
        for nd, nd_acts, a, r in reversed(path):
            ret = r + gamma * ret
            nd.n += 1
            na, qa = nd.na, nd.qa
            k = na[a] + 1
            na[a] = k
            qa[a] += (ret - qa[a]) / k
            if max_backup and nd.n >= len(nd_acts):
                ret = max(qa[x] for x in nd_acts if na[x])
        self.n_simulator_calls += calls

    def _root_actions(self) -> list[int]:
        """The actions worth considering under the real belief (``PlannerConfig.prune``).

        A bring (clear) is dropped when its object is present (absent) with probability above
        ``1 - prune``, or the task is over (bring), or the object is still needed (clear);
        holds when the preference is almost surely absent; ``ask hold`` when the preference is
        almost surely known. Those actions only cost and would reveal nothing the belief does not
        already say; with them in the tree, the search spends its budget telling apart actions
        that differ by one reward point.
        """
        m, eps = self.model, self.config.prune
        acts = list(m.available_actions)
        if eps <= 0:
            return acts
        b = self.belief
        low = np.arange(m.n_states)
        p_pref = m.preference_marginals(b)[0]
        q = low >> m.shift_htm
        p_task = float(b[q < m.n_leaves].sum())
        marg = m.htm_marginal(b)
        needed = self._needed
        out = []
        for a in acts:
            if a in (A_HOLD_H, A_HOLD_V):
                if p_pref < eps * 0.1 or p_task < eps:
                    continue
            elif a == A_ASK:
                if not eps < p_pref < 1 - eps:
                    continue
            elif a > A_ASK:
                i = m.action_object[a]
                p_present = float(b[((low >> i) & 1) == 1].sum())
                if m.action_is_bring[a] and (p_present > 1 - eps or p_task < eps):
                    continue
                if not m.action_is_bring[a]:
                    p_free = sum(float(marg[h]) for h in range(m.n_htm_states) if i not in needed[h])
                    if p_present < eps or p_free < eps:
                        continue
            out.append(a)
        return out

    def _rollout_default(self, s: int, hz: int, steps: int) -> tuple[float, int]:
        """The task rollout: a belief-free script, so that rollouts do not know what the robot
        cannot know. It brings the current subtask's missing objects and, when the subtask has a
        hold type, holds - but only in a fraction p_H (the root's estimate) of the rollouts, with
        the hold type guessed (H first with the task's share of H subtasks), switching type after
        a ``fail`` and giving holds up after both types failed. In *clean* it clears what is left."""
        m, cfg = self.model, self.config
        rnd, step = self._rnd, self._step
        sh, final = m.shift_htm, m.htm_final
        htm_h = cfg.horizon_type is HorizonType.HTM
        gamma = m.params.discount
        table = self._rollout_table
        uniform = cfg.rollout is Rollout.UNIFORM
        avail = m.available_actions
        n_avail = len(avail)
        frac_h = self._frac_h
        own = self._rollout_hold
        step_cost = self.step_cost
        attempt = rnd() < self._p_hold
        cur_q, tried, first = -1, 0, A_HOLD_H
        ret, disc = 0.0, 1.0
        calls = 0
        while hz > 0 and steps > 0:
            if uniform:
                a = avail[int(rnd() * n_avail)]
            else:
                q = s >> sh
                if q != cur_q:
                    cur_q, tried = q, 0
                    first = A_HOLD_H if rnd() < frac_h else A_HOLD_V
                    if own is not None and q < len(own) and own[q] >= 0:
                        first = own[q]
                a = table[s]
                if a == HOLD:
                    if not attempt or tried == 3:
                        a = A_WAIT
                    elif tried == 0:
                        a = first
                    else:
                        a = A_HOLD_V if tried == 1 else A_HOLD_H
            s2, o, r = step(s, a)
            calls += 1
            steps -= 1
            ret += disc * (r - step_cost)
            disc *= gamma
            if o == 1 and (a == A_HOLD_H or a == A_HOLD_V):
                tried |= 1 if a == A_HOLD_H else 2
                if tried == 3:
                    attempt = False
            if (s2 >> sh) == final:
                break
            if htm_h:
                if (s2 >> sh) != (s >> sh):
                    hz -= 1
            else:
                hz -= 1
            s = s2
        return ret, calls

    def _advance(self, prev: Node, a: int, o: int, p_before: float) -> None:
        m, cfg = self.model, self.config
        chd = prev.ch[a]
        child = chd.get(o) if chd is not None else None
        # The rollouts below the kept subtree held in a fraction p_H of them, p_H as it was at the
        # root then: after an answer that moved p_H (a 'yes', a 'no', a failed hold) those values
        # are stale - a bring valued by rollouts that seldom held looks worse than a wait that the
        # tree had deepened - so the search starts afresh there.
        stale = abs(self._p_hold - p_before) > cfg.stale_p
        if child is None or not cfg.reuse_tree or stale:
            child = Node(m.n_actions)
        child.acts = None  # recomputed from the new real belief at the next search
        # re-root: the rest of the tree is dropped (the original kept the whole history tree)
        self.node = child
        if cfg.belief is BeliefKind.PARTICLES:
            self._reinvigorate(prev, a, o)

    def _reinvigorate(self, prev: Node, a: int, o: int) -> None:
        """Top the new root's particles up to n_particles: rejection from the previous root, then
        (if nothing matched) prediction without the observation."""
        cfg = self.config
        parts = self.node.particles
        src = prev.particles or [self._sample_root()]
        tries = 20 * cfg.n_particles
        while len(parts) < cfg.n_particles and tries > 0:
            s2, o2, _ = self._step(src[int(self._rnd() * len(src))], a)
            tries -= 1
            if o2 == o:
                parts.append(s2)
        while len(parts) < cfg.n_particles:
            parts.append(self._step(src[int(self._rnd() * len(src))], a)[0])

    def real_belief(self) -> np.ndarray:
        """The exact filter's belief (the root particles' histogram with ``belief='particles'``)."""
        if self.config.belief is BeliefKind.PARTICLES:
            return histogram(self.model, self.node.particles)
        return self.belief
