"""The faithful POMCP: the original ``POMCPPolicyRunner``'s search, semantics kept.

Each new observation node gets a particle belief built from its parent's particles by rejection
sampling (drawn from its exact law, see :mod:`hrc_bridge.planner.belief`;
``successor='rejection'`` runs the literal sampler); a simulation that reaches the horizon returns
the stored value of the node (bootstrapping); rollouts start from a state re-sampled from the new
node and use uniformly random actions; values are the original's recency-weighted averages
(``alpha``); the decision is argmax Q, a random untried action if some is untried; an observation
no particle explains raises :class:`~hrc_bridge.planner.belief.MaxSamplesReached`. The reported
belief is the node's particle histogram, as the original's.
"""

from __future__ import annotations

import math

import numpy as np

from hrc_bridge.planner.belief import (
    MaxSamplesReached,
    histogram,
    particle_successor,
    rejection_successor,
)
from hrc_bridge.planner.config import HorizonType, PlannerConfig, Successor
from hrc_bridge.planner.search import Node, Search
from hrc_bridge.planner.supportive import SupportivePOMDP

__all__ = ["FaithfulSearch"]


class FaithfulSearch(Search):
    """The original's POMCP (``PlannerConfig.faithful``); see the module docstring."""

    def __init__(self, model: SupportivePOMDP, config: PlannerConfig | None = None):
        if len(model.available_actions) < model.n_actions:
            raise ValueError(
                "faithful mode plans with the original's full action set: ask_hold must be true")
        super().__init__(model, config)

    def _simulate(self, root: Node, forced: int | None) -> None:
        m, cfg = self.model, self.config
        rnd, step = self._rnd, self._step
        n_actions = m.n_actions
        sh, final = m.shift_htm, m.htm_final
        htm_h = cfg.horizon_type is HorizonType.HTM
        gamma = m.params.discount
        alpha = cfg.alpha
        c = cfg.exploration
        parts = root.particles
        s = parts[int(rnd() * len(parts))]
        hz = cfg.horizon
        node = root
        path: list[tuple[Node, int, float]] = []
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
                child = Node(n_actions, belief)
                chd[o] = child
                tail, k = self._rollout(child, hz, s2 >> sh == final)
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
        if cfg.successor is Successor.REJECTION:
            return rejection_successor(self._step, particles, a, o, cfg.n_particles, self.rng)
        return particle_successor(self.model, particles, a, o, cfg.n_particles, self._rnd, self.gen)

    def _rollout(self, node: Node, hz: int, reached_final: bool) -> tuple[float, int]:
        if hz <= 0 or reached_final:
            return 0.0, 0
        m, cfg = self.model, self.config
        rnd, step = self._rnd, self._step
        n_actions = m.n_actions
        sh, final = m.shift_htm, m.htm_final
        htm_h = cfg.horizon_type is HorizonType.HTM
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

    def choose(self) -> int:
        """Argmax Q; a random untried action while some is untried."""
        node = self.node
        na = node.na
        untried = [a for a in range(len(na)) if na[a] == 0]
        if untried:
            return untried[int(self._rnd() * len(untried))]
        q = [node.qa[a] / na[a] for a in range(len(na))]
        return max(range(len(q)), key=lambda a: (q[a], -a))

    def q_values(self) -> list[float | None]:
        node = self.node
        return [node.qa[a] / node.na[a] if node.na[a] else None for a in range(len(node.na))]

    def _advance(self, prev: Node, a: int, o: int, p_before: float) -> None:
        m = self.model
        chd = prev.ch[a]
        child = chd.get(o) if chd is not None else None
        if child is None:
            belief = self._successor(prev.particles, a, o)
            child = Node(m.n_actions, belief)
            if chd is None:
                chd = prev.ch[a] = {}
            chd[o] = child
        self.node = child

    def real_belief(self) -> np.ndarray:
        """The node's particle histogram (as the original)."""
        return histogram(self.model, self.node.particles)
