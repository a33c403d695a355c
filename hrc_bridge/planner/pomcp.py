"""POMCP for the supportive model: the original's semantics (faithful) and an improved default.

Public API (what the planner process uses)::

    from hrc_bridge.planner import pomcp

    runner = pomcp.make_runner("live", faithful=False, seed=0)   # task name or HTM JSON path
    runner.warm_up()                          # 2000 simulations at the root (config.warmup)
    with runner:                              # starts the background planning thread
        action = runner.get_action()          # 'bring leg', 'hold H', 'wait', 'ask hold', ...
        # ... the robot executes it; meanwhile the runner keeps searching under that action ...
        runner.update("none")                 # 'none', 'fail', 'not-found', 'yes', 'no'
        runner.p_preference                   # P(the human wants holds), the paper's p_H
        runner.htm_belief                     # {'Assemble leg-0': .., ..., 'clean': .., 'final': ..}
        runner.p_finished                     # P(task finished); the original stopped above 0.8
        runner.decision_info()                # dict for logging: step, action, timing, beliefs
    doc = runner.to_dict()                    # full configuration + history (JSON-able)
    again = pomcp.PolicyRunner.from_dict(doc) # same seed + same observations => same decisions

``make_runner(task, faithful=False, seed=0, params=None, **overrides)`` is shorthand for::

    from hrc_bridge.planner.htm import load_task
    from hrc_bridge.planner.supportive import SupportivePOMDP, live_params
    model = SupportivePOMDP(load_task("live"), live_params(), faithful=False)
    runner = pomcp.PolicyRunner(model, pomcp.PlannerConfig.live(faithful=False, seed=0))

``PlannerConfig.live(faithful=True)`` is the original script (20 iterations per decision, c = 50,
200 particles, HTM horizon 3, warm-up 2000 simulations = its 100 ``get_action`` calls);
``PlannerConfig.live()`` the default (500 iterations, warm-up 1000, 500 background simulations per
executed action). Any field of :class:`PlannerConfig` can be overridden by keyword. Observations
other than the five names raise ``ValueError``; :meth:`PolicyRunner.update` takes ``action=`` to
attach an observation to an action the planner did not choose.

Two modes (``PlannerConfig.faithful``):

* **faithful** - the original ``POMCPPolicyRunner`` (``planner.md`` 3): each new observation node
  gets a particle belief built from its parent's particles by rejection sampling (drawn from its
  exact law, see :mod:`hrc_bridge.planner.belief`; ``successor='rejection'`` runs the literal
  sampler); a simulation that reaches the horizon returns
  the stored value of the node (bootstrapping); rollouts start from a state re-sampled from the new
  node and use uniformly random actions; values are the original's recency-weighted averages
  (alpha = 0.001); the decision is argmax Q, a random untried action if some is untried; an
  observation no particle explains raises :class:`~hrc_bridge.planner.belief.MaxSamplesReached`.
* **default** (improved; each point answers a weakness of ``planner.md`` 7.2):

  - standard POMCP: the simulated state flows down the tree (no per-node rejection sampling), each
    visited node accumulates its particles, values are plain running means, and the decision is
    the most visited action; the tree is re-rooted at every real step (the start node is kept
    for ``reset``);
  - the real belief is the exact Bayes filter (:class:`~hrc_bridge.planner.belief.ExactFilter`):
    the root samples its states from it, p_H and the HTM belief are exact, and an observation the
    model cannot produce leaves the prediction instead of crashing. With ``belief='particles'``
    the root keeps particles and re-invigorates them (rejection from the previous root, then
    prediction without the observation);
  - simulations run to the end of the task (horizon 100 transitions, ``max_steps`` cap) instead
    of a 20-step window that rewards rushing, and return 0 at the cap (no bootstrapping);
  - the search plans on the model without the exogenous flips (``search_noise=False``; the paper
    suggests removing such randomness from the planning model) while the exact belief keeps them,
    and charges ``step_cost`` per simulated step in their place, so that undiscounted plans do not
    procrastinate (a model without flips - the preference task - is searched as it is, with no
    step cost: there a delay costs nothing, and a charged one made ``ask hold`` look worse than
    waiting at p_H = 0.1, where asking is the better action by 1.7 return points);
  - the rollout is a belief-free task script (bring the current subtask's missing objects, hold
    in a fraction p_H of the rollouts with a guessed type, switching after a ``fail``, wait; clear
    the workspace at the end), so rollouts neither wander nor know the hidden preference;
  - pointless actions are not searched (``prune``): a bring of an object that is present, a clear
    of one that is absent, holds when the preference is almost surely absent, ``ask hold`` when it
    is known; ties (``tie_margin``) are decided by the task script's order;
  - a question about the hold preference (the choice between ``wait``, a hold and ``ask hold``
    while p_H is uncertain) is decided by an exact one-step lookahead: observation probabilities
    and expected rewards from the exact filter, each posterior valued by its own search with
    common random numbers (``lookahead_visits``; see :meth:`POMCP._lookahead`). UCB alone locked
    on to whichever of them looked best first, so the choice depended on the seed;
  - an answer that moves p_H by more than ``stale_p`` starts a fresh tree: the kept subtree's
    rollouts held as often as the old p_H said, so after a ``yes`` its values told the planner to
    wait where it should bring the last tool and hold (live condition A, 40 episodes: mean
    return 196 -> 210);
  - on a chain task (the live one) the rollout holds with the current subtask's own type: the
    robot knows which subtask it is in there, so guessing the type (as on tasks with
    alternatives) only added a loss that grew with the subtasks left, which biased every
    comparison between a plan one subtask ahead and one that first asks.

Both are seeded (``PlannerConfig.seed``) and make no other random calls, so a run is reproducible.
Background planning (:class:`PolicyRunner`): while the robot executes an action the runner's
thread searches below that action (the original's async runner). It has a fixed budget per step
(``background_iterations``) and runs in batches without sleeping; :meth:`PolicyRunner.update`
waits for the batch so that decisions stay deterministic. ``deterministic=False`` instead searches
until the observation arrives (more planning, not reproducible).
"""

from __future__ import annotations

import bisect
import copy
import math
import random
import threading
import time
from typing import Any

import numpy as np

from hrc_bridge.planner import record
from hrc_bridge.planner.belief import (
    ExactFilter,
    MaxSamplesReached,
    histogram,
    particle_successor,
    rejection_successor,
)
from hrc_bridge.planner.config import PlannerConfig
from hrc_bridge.planner.htm import CONSUMES, HTM, load_task
from hrc_bridge.planner.supportive import (
    A_ASK,
    A_HOLD_H,
    A_HOLD_V,
    A_WAIT,
    OBSERVATIONS,
    SupportiveParams,
    SupportivePOMDP,
    live_params,
)


class _Node:
    """An observation node: per-action visit counts, values and children (dict obs -> node)."""

    __slots__ = ("acts", "ch", "n", "na", "particles", "qa", "refined", "total")

    def __init__(self, n_actions: int, particles: list[int] | None = None):
        self.n = 0
        self.total = 0.0
        self.na = [0] * n_actions
        self.qa = [0.0] * n_actions  # faithful: running totals; default: means
        self.ch: list[dict[int, _Node] | None] = [None] * n_actions
        self.particles = particles if particles is not None else []
        self.acts: list[int] | None = None  # default mode: the actions considered here
        self.refined: dict[int, float] | None = None  # default mode: lookahead values (decision)


class POMCP:
    """The search tree and the real belief of one planning agent; see the module docstring."""

    def __init__(self, model: SupportivePOMDP, config: PlannerConfig | None = None):
        self.model = model
        self.config = config or PlannerConfig()
        if self.config.faithful and len(model.available_actions) < model.n_actions:
            raise ValueError(
                "faithful mode plans with the original's full action set: ask_hold must be true")
        self.n_simulations = 0
        self.n_simulator_calls = 0
        self.n_depletions = 0  # faithful: successor beliefs that could not be built
        self.filter = shared_filter(model)
        # The default search plans on the model without the exogenous flips (the paper's "remove
        # part of the randomness" of the planning model): they are rare, unobservable events the
        # robot cannot act on, and they drown differences of one action's cost in noise. The real
        # belief (exact filter) keeps them, so the root samples the states they lead to.
        self.search_model = model
        p = model.params
        noisy = p.p_changed_by_human > 0 or p.p_change_preference > 0
        # The step cost stands in for the flips the noise-free search leaves out (each step risks
        # a needed tool moving away): with no flip removed there is nothing to stand in for.
        self.step_cost = self.config.step_cost if noisy and not self.config.search_noise else 0.0
        if not self.config.faithful and not self.config.search_noise and noisy:
            self.search_model = SupportivePOMDP(
                model.htm, p.with_(p_changed_by_human=0.0, p_change_preference=0.0),
                faithful=model.faithful)
        self._seed(self.config.seed)
        self._rollout_table = _task_rollout_table(model)
        self._needed = needed_later(model)
        self._useful = _useful_actions(model) if self.config.prune > 0 else [
            list(model.available_actions)] * model.n_states
        holds = [h for h in model.leaf_hold if h is not None]
        self._frac_h = holds.count("h") / len(holds) if holds else 0.5
        # On a chain (one start leaf, one successor each) the robot knows which subtask it is
        # in - a wait or a successful hold completes it, a failed hold is observed - so the
        # rollout may hold with the subtask's own type; with alternatives it must guess.
        chain = len(model.htm_init) == 1 and all(len(x) == 1 for x in model.leaf_successors)
        self._rollout_hold = ([A_HOLD_H if h == "h" else A_HOLD_V if h == "v" else -1
                               for h in model.leaf_hold] if chain else None)
        self.reset()

    # ---------------------------------------------------------------------------- bookkeeping
    def _seed(self, seed: int) -> None:
        self.rng = random.Random(seed)
        self.gen = np.random.default_rng(seed)
        self._bind()

    def reseed(self, seed: int) -> None:
        """Reseed the search's generators (the tree is kept)."""
        self._seed(seed)

    def _bind(self) -> None:
        self._rnd = self.rng.random
        self._step = self.search_model.make_step(self._rnd)

    def __getstate__(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d.pop("_rnd", None)
        d.pop("_step", None)
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d)
        self._bind()

    def reset(self) -> None:
        """Back to the start belief and the start node (its statistics kept, as the original)."""
        m, cfg = self.model, self.config
        self.belief = self.filter.initial()
        self.history: list[tuple[int, int]] = []
        if getattr(self, "tree_root", None) is None:
            parts = ([m.sample_start(self._rnd) for _ in range(cfg.n_particles)] if cfg.faithful
                     or cfg.belief == "particles" else [])
            self.tree_root = _Node(m.n_actions, parts)
        # the start node (warmed up) is kept for reset(); below it the tree is re-rooted at each step
        self.node = self.tree_root
        if not cfg.faithful:
            self.node.acts = None
        self._set_root_sampler()

    def _set_root_sampler(self) -> None:
        b = self.belief
        support = np.nonzero(b > 1e-12)[0]
        self._root_states = [int(s) for s in support]
        cum = np.cumsum(b[support])
        self._root_cum = [float(x) for x in cum]
        self._root_total = float(cum[-1]) if len(cum) else 0.0
        self._p_hold = self.model.preference_marginals(b)[0]

    def _sample_root(self) -> int:
        cfg = self.config
        if not cfg.faithful and cfg.belief == "particles":
            parts = self.node.particles
            return parts[int(self._rnd() * len(parts))]
        i = bisect.bisect_right(self._root_cum, self._rnd() * self._root_total)
        return self._root_states[min(i, len(self._root_states) - 1)]

    # ------------------------------------------------------------------------------- searching
    def search(self, n: int, forced_action: int | None = None) -> None:
        """Run ``n`` simulations from the current node (the first action forced if given)."""
        sim = self._simulate_faithful if self.config.faithful else self._simulate_default
        node = self.node
        for _ in range(n):
            sim(node, forced_action)
        self.n_simulations += n

    def get_action(self, iterations: int | None = None) -> int:
        """Search ``iterations`` (default ``config.iterations``) simulations, then decide."""
        self.node.refined = None
        self.search(self.config.iterations if iterations is None else iterations)
        if not self.config.faithful:
            self._lookahead()
        return self.choose()

    def _lookahead(self) -> None:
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
                    child = _Node(m.n_actions)
                    self.node = child
                    self.rng.seed(seed)  # common random numbers across the posteriors
                    for _ in range(cfg.lookahead_visits):
                        self._simulate_default(child, None)
                    self.n_simulations += cfg.lookahead_visits
                    best = max(child.acts, key=lambda x: (child.na[x], -x))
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
        if self.config.faithful:
            untried = [a for a in range(len(na)) if na[a] == 0]
            if untried:
                return untried[int(self._rnd() * len(untried))]
            q = [node.qa[a] / na[a] for a in range(len(na))]
            return max(range(len(q)), key=lambda a: (q[a], -a))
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
        if a == _HOLD:
            a = A_HOLD_H if self._frac_h >= 0.5 else A_HOLD_V
            return a if self.p_preference_exact >= 0.5 else A_WAIT
        return a

    def q_values(self) -> list[float | None]:
        node = self.node
        if self.config.faithful:
            return [node.qa[a] / node.na[a] if node.na[a] else None for a in range(len(node.na))]
        return [node.qa[a] if node.na[a] else None for a in range(len(node.na))]

    def visits(self) -> list[int]:
        return list(self.node.na)

    # ---------------------------------------------------------------------- the faithful search
    def _simulate_faithful(self, root: _Node, forced: int | None) -> None:
        m, cfg = self.model, self.config
        rnd, step = self._rnd, self._step
        n_actions = m.n_actions
        sh, final = m.shift_htm, m.htm_final
        htm_h = cfg.horizon_type == "htm"
        gamma = m.params.discount
        alpha = cfg.alpha
        c = cfg.exploration
        parts = root.particles
        s = parts[int(rnd() * len(parts))]
        hz = cfg.horizon
        node = root
        path: list[tuple[_Node, int, float]] = []
        tail = 0.0
        calls = 0
        a_forced = forced
        while True:
            if hz <= 0:
                tail = node.total / node.n if node.n else 0.0  # the original's bootstrap
                break
            if a_forced is not None:
                a, a_forced = a_forced, None
            else:
                na = node.na
                untried = [x for x in range(n_actions) if na[x] == 0]
                if untried:
                    a = untried[int(rnd() * len(untried))]
                else:
                    qa = node.qa
                    q = [qa[x] / na[x] for x in range(n_actions)]
                    cc = c * (max(q) - min(q)) if cfg.relative_exploration else c
                    logn = math.log(node.n) if node.n > 0 else 0.0
                    best, a = -math.inf, 0
                    for x in range(n_actions):
                        v = q[x] + cc * math.sqrt(logn / na[x])
                        if v > best:
                            best, a = v, x
            s2, o, r = step(s, a)
            calls += 1
            if (s2 >> sh) == final:
                hz = 0
            elif htm_h:
                if (s2 >> sh) != (s >> sh):
                    hz -= 1
            else:
                hz -= 1
            path.append((node, a, r))
            chd = node.ch[a]
            if chd is None:
                chd = node.ch[a] = {}
            child = chd.get(o)
            if child is None:
                try:
                    belief = self._successor(node.particles, a, o)
                except MaxSamplesReached:
                    self.n_depletions += 1
                    tail = 0.0
                    break
                child = _Node(n_actions, belief)
                chd[o] = child
                tail, k = self._rollout_faithful(child, hz, s2 >> sh == final)
                calls += k
                break
            node = child
            s = s2
        ret = tail
        for nd, a, r in reversed(path):
            ret = r + gamma * ret
            # the original's _ValueAverage on the action node and on the observation node
            nd.qa[a] = (nd.qa[a] + ret) * (1 - alpha) + alpha * (nd.na[a] + 1) * ret
            nd.na[a] += 1
            nd.total = (nd.total + ret) * (1 - alpha) + alpha * (nd.n + 1) * ret
            nd.n += 1
        self.n_simulator_calls += calls

    def _successor(self, particles: list[int], a: int, o: int) -> list[int]:
        cfg = self.config
        if cfg.successor == "rejection":
            return rejection_successor(self._step, particles, a, o, cfg.n_particles, self.rng)
        return particle_successor(self.model, particles, a, o, cfg.n_particles, self._rnd, self.gen)

    def _rollout_faithful(self, node: _Node, hz: int, reached_final: bool) -> tuple[float, int]:
        if hz <= 0 or reached_final:
            return 0.0, 0
        m, cfg = self.model, self.config
        rnd, step = self._rnd, self._step
        n_actions = m.n_actions
        sh, final = m.shift_htm, m.htm_final
        htm_h = cfg.horizon_type == "htm"
        gamma = m.params.discount
        total = 0.0
        calls = 0
        parts = node.particles
        for _ in range(cfg.rollout_iterations):
            s = parts[int(rnd() * len(parts))]
            h = hz
            ret, disc = 0.0, 1.0
            while h > 0:
                s2, _, r = step(s, int(rnd() * n_actions))
                calls += 1
                ret += disc * r
                disc *= gamma
                if (s2 >> sh) == final:
                    h = 0  # NHTM: drops to 0 in final; FinishedOrN: stops
                elif htm_h:
                    if (s2 >> sh) != (s >> sh):
                        h -= 1
                else:
                    h -= 1
                s = s2
            total += ret
        avg = total / cfg.rollout_iterations
        alpha = cfg.alpha
        node.total = (node.total + avg) * (1 - alpha) + alpha * (node.n + 1) * avg
        node.n += 1
        return avg, calls

    # ----------------------------------------------------------------------- the default search
    def _simulate_default(self, root: _Node, forced: int | None) -> None:
        m, cfg = self.model, self.config
        rnd, step = self._rnd, self._step
        n_actions = m.n_actions
        sh, final = m.shift_htm, m.htm_final
        htm_h = cfg.horizon_type == "htm"
        gamma = m.params.discount
        c = cfg.exploration
        cap = cfg.n_particles
        useful = self._useful
        max_backup = cfg.backup == "max"
        step_cost = self.step_cost
        s = self._sample_root()
        hz = cfg.horizon
        steps = cfg.max_steps
        node = root
        if node.acts is None:
            node.acts = self._root_actions()
        path: list[tuple[_Node, int, float]] = []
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
            path.append((node, a, r))
            chd = node.ch[a]
            if chd is None:
                chd = node.ch[a] = {}
            child = chd.get(o)
            if child is None:
                child = chd[o] = _Node(n_actions, [s2])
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
        for nd, a, r in reversed(path):
            ret = r + gamma * ret
            nd.n += 1
            na, qa = nd.na, nd.qa
            k = na[a] + 1
            na[a] = k
            qa[a] += (ret - qa[a]) / k
            if max_backup and nd.n >= len(nd.acts):
                ret = max(qa[x] for x in nd.acts if na[x])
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
        htm_h = cfg.horizon_type == "htm"
        gamma = m.params.discount
        table = self._rollout_table
        uniform = cfg.rollout == "uniform"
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
                if a == _HOLD:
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

    # ------------------------------------------------------------------------------ real steps
    def step(self, a: int, o: int) -> None:
        """Advance the real belief and the tree after doing ``a`` and observing ``o``."""
        m, cfg = self.model, self.config
        prev = self.node
        self.history.append((a, o))
        p_before = self._p_hold
        self.belief, _ = self.filter.update(self.belief, a, o)
        self._set_root_sampler()
        chd = prev.ch[a]
        child = chd.get(o) if chd is not None else None
        if cfg.faithful:
            if child is None:
                belief = self._successor(prev.particles, a, o)
                child = _Node(m.n_actions, belief)
                if chd is None:
                    prev.ch[a] = {}
                prev.ch[a][o] = child
            self.node = child
            return
        # The rollouts below the kept subtree held in a fraction p_H of them, p_H as it was at the
        # root then: after an answer that moved p_H (a 'yes', a 'no', a failed hold) those values
        # are stale - a bring valued by rollouts that seldom held looks worse than a wait that the
        # tree had deepened - so the search starts afresh there.
        stale = abs(self._p_hold - p_before) > cfg.stale_p
        if child is None or not cfg.reuse_tree or stale:
            child = _Node(m.n_actions)
        child.acts = None  # recomputed from the new real belief at the next search
        # re-root: the rest of the tree is dropped (the original kept the whole history tree)
        self.node = child
        if cfg.belief == "particles":
            self._reinvigorate(prev, a, o)

    def _reinvigorate(self, prev: _Node, a: int, o: int) -> None:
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

    # ----------------------------------------------------------------------------- estimates
    def real_belief(self) -> np.ndarray:
        """The belief the mode reports: faithful = the node's particle histogram (as the original),
        default = the exact filter (or the root particles with ``belief='particles'``)."""
        if self.config.faithful or self.config.belief == "particles":
            return histogram(self.model, self.node.particles)
        return self.belief

    @property
    def p_preference(self) -> float:
        return self.model.preference_marginals(self.real_belief())[0]

    @property
    def p_preference_exact(self) -> float:
        return self.model.preference_marginals(self.belief)[0]

    @property
    def p_finished(self) -> float:
        return float(self.model.htm_marginal(self.real_belief())[self.model.htm_final])

    def htm_belief(self) -> dict[str, float]:
        return self.model.htm_leaf_marginal(self.real_belief())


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


def _useful_actions(model: SupportivePOMDP) -> list[list[int]]:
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


_HOLD = -1  # rollout table marker: "the hold phase of a subtask that a hold helps"


def _task_rollout_table(model: SupportivePOMDP) -> list[int]:
    """The task script per state: bring the current subtask's first missing object, then the hold
    phase (:data:`_HOLD`) if a hold helps this subtask, else wait; in *clean*, clear the first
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
            a = _HOLD if model.leaf_hold[q] is not None else A_WAIT
        table[s] = a
    return table


# ===================================================================================== the runner
class PolicyRunner:
    """Thread-safe planner with the paper's action/observation names and background planning."""

    def __init__(self, model: SupportivePOMDP, config: PlannerConfig | None = None):
        self.model = model
        self.config = config or PlannerConfig()
        self.planner = POMCP(model, self.config)
        self._lock = threading.RLock()
        self._job = threading.Condition(self._lock)
        self._pending = 0  # background simulations still to run for this step
        self._forced: int | None = None
        self._open_ended = False
        self._thread: threading.Thread | None = None
        self._stop = False
        self.last_action: int | None = None
        self.step_index = 0
        self.history: list[tuple[str, str]] = []
        self.last_decision_cpu = 0.0
        self.last_decision_wall = 0.0
        self.background_done = 0

    # ------------------------------------------------------------------------------- lifecycle
    def warm_up(self, simulations: int | None = None) -> None:
        """Search at the start belief (the original's warm-up); ``config.warmup`` by default."""
        with self._lock:
            self.planner.search(self.config.warmup if simulations is None else simulations)

    def start(self) -> PolicyRunner:
        """Start the background planning thread (idempotent)."""
        with self._lock:
            if self._thread is None:
                self._stop = False
                self._thread = threading.Thread(target=self._loop, name="pomcp-background", daemon=True)
                self._thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the background thread (finishing its current batch)."""
        with self._lock:
            self._stop = True
            self._job.notify_all()
            t, self._thread = self._thread, None
        if t is not None:
            t.join(timeout)

    def __enter__(self) -> PolicyRunner:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _loop(self) -> None:
        batch = 8
        while True:
            with self._lock:
                while not self._stop and self._pending <= 0 and not self._open_ended:
                    self._job.wait(1.0)
                if self._stop:
                    return
                n = batch if self._open_ended else min(batch, self._pending)
                self.planner.search(n, self._forced)
                self.background_done += n
                if not self._open_ended:
                    self._pending -= n
                    if self._pending <= 0:
                        self._job.notify_all()
            # the lock is released between batches so that readers and update() get in

    def _drain(self) -> None:
        """Finish this step's background budget (in this thread if no background thread runs)."""
        with self._lock:
            self._open_ended = False
            if self._thread is None or not self._thread.is_alive():
                if self._pending > 0:
                    self.planner.search(self._pending, self._forced)
                    self.background_done += self._pending
                self._pending = 0
                return
            while self._pending > 0:
                self._job.wait(1.0)

    # ---------------------------------------------------------------------------- deciding
    def get_action(self) -> str:
        """Plan and return the next action name; background search then explores below it."""
        with self._lock:
            self._drain()
            t0, w0 = time.process_time(), time.perf_counter()
            a = self.planner.get_action()
            self.last_decision_cpu = time.process_time() - t0
            self.last_decision_wall = time.perf_counter() - w0
            self.last_action = a
            if self.config.background_iterations > 0:
                self._forced = a
                if self.config.deterministic:
                    self._pending = self.config.background_iterations
                else:
                    self._open_ended = True
                self._job.notify_all()
            return self.model.actions[a]

    def update(self, observation: str, action: str | None = None) -> None:
        """Tell the planner what the last action (or ``action``) observed."""
        o = self.model.observation_index(observation)
        with self._lock:
            if action is not None:
                a = self.model.action_index(action)
            elif self.last_action is None:
                raise ValueError("update() before get_action(): no action to attach the observation to")
            else:
                a = self.last_action
            self._drain()
            self._forced = None
            self.planner.step(a, o)
            self.history.append((self.model.actions[a], observation))
            self.step_index += 1
            self.last_action = None

    def reset(self) -> None:
        with self._lock:
            self._drain()
            self._forced = None
            self.planner.reset()
            self.history = []
            self.step_index = 0
            self.last_action = None

    # ------------------------------------------------------------------------------ reading
    @property
    def p_preference(self) -> float:
        with self._lock:
            return self.planner.p_preference

    @property
    def htm_belief(self) -> dict[str, float]:
        with self._lock:
            return self.planner.htm_belief()

    @property
    def p_finished(self) -> float:
        with self._lock:
            return self.planner.p_finished

    @property
    def belief(self) -> np.ndarray:
        with self._lock:
            return self.planner.real_belief().copy()

    def decision_info(self) -> dict[str, Any]:
        """What the controller logs/publishes per decision."""
        with self._lock:
            return {"step": self.step_index, "history": [list(h) for h in self.history],
                    "p_preference": self.planner.p_preference, "p_finished": self.planner.p_finished,
                    "htm_belief": self.planner.htm_belief(),
                    "planning_cpu_s": self.last_decision_cpu, "planning_wall_s": self.last_decision_wall,
                    "simulations": self.planner.n_simulations}

    # ---------------------------------------------------------------------- serialisation
    def to_dict(self) -> dict[str, Any]:
        """The planner record (:mod:`hrc_bridge.planner.record`): task, model, search, history."""
        with self._lock:
            return record.encode(self.model, self.config, self.history)

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> PolicyRunner:
        """A fresh runner (same seed, no history) from a planner record; ``RecordError`` if bad."""
        return cls(*record.decode(doc))


def make_runner(task: str | HTM = "live", faithful: bool = False, seed: int = 0,
                params: SupportiveParams | None = None, **overrides: Any) -> PolicyRunner:
    """A runner for a shipped task name, an HTM JSON path or an :class:`HTM`; live settings."""
    htm = task if isinstance(task, HTM) else load_task(task)
    if params is None:
        params = live_params() if htm.name == "live" else SupportiveParams()
    model = SupportivePOMDP(htm, params, faithful=faithful)
    return PolicyRunner(model, PlannerConfig.live(faithful=faithful, seed=seed, **overrides))


def clone(planner: POMCP) -> POMCP:
    """An independent copy (tree, beliefs, generators)."""
    return copy.deepcopy(planner)


__all__ = [
    "A_ASK",
    "OBSERVATIONS",
    "POMCP",
    "MaxSamplesReached",
    "PlannerConfig",
    "PolicyRunner",
    "clone",
    "make_runner",
]
