"""What the faithful and the improved POMCP search share: the tree node, the real belief, seeding
and the planner protocol's calls.

:class:`Search` keeps one planning agent's tree and real belief (the exact Bayes filter,
:class:`~hrc_bridge.planner.belief.ExactFilter`); its subclasses,
:class:`~hrc_bridge.planner.faithful.FaithfulSearch` and
:class:`~hrc_bridge.planner.improved.ImprovedSearch`, implement one simulation, the decision at a
node and what a real step does to the tree. Both are seeded (``PlannerConfig.seed``) and make no
other random calls, so a run is reproducible.
"""

from __future__ import annotations

import abc
import bisect
import random
from typing import Any

import numpy as np

from hrc_bridge.planner.config import PlannerConfig
from hrc_bridge.planner.rollout import shared_filter
from hrc_bridge.planner.supportive import SupportivePOMDP

__all__ = ["Node", "Search"]


class Node:
    """An observation node: per-action visit counts, values and children (dict obs -> node)."""

    __slots__ = ("acts", "ch", "n", "na", "particles", "qa", "refined", "total")

    def __init__(self, n_actions: int, particles: list[int] | None = None):
        self.n = 0
        self.total = 0.0
        self.na = [0] * n_actions
        self.qa = [0.0] * n_actions  # faithful: running totals; default: means
        self.ch: list[dict[int, Node] | None] = [None] * n_actions
        self.particles = particles if particles is not None else []
        self.acts: list[int] | None = None  # default mode: the actions considered here
        self.refined: dict[int, float] | None = None  # default mode: lookahead values (decision)


class Search(abc.ABC):
    """The search tree and the real belief of one planning agent (a planner protocol policy).

    Args:
        model: the POMDP the agent plans on and tracks its belief with.
        config: the search parameters (default: the improved mode's defaults).
    """

    def __init__(self, model: SupportivePOMDP, config: PlannerConfig | None = None):
        self.model = model
        self.config = config or PlannerConfig()
        self.n_simulations = 0
        self.n_simulator_calls = 0
        self.n_depletions = 0  # faithful: successor beliefs that could not be built
        self.filter = shared_filter(model)
        self.search_model = self._search_model()
        self._seed(self.config.seed)
        self._prepare()
        self.reset()

    # ---------------------------------------------------------------------------- hooks
    def _search_model(self) -> SupportivePOMDP:
        """The model the simulations run on (the improved search may drop the exogenous flips)."""
        return self.model

    def _prepare(self) -> None:
        """Per-model tables of the search, built once after seeding (none by default)."""
        return None

    def _root_particles(self) -> bool:
        """Whether the start node holds particles."""
        return True

    @abc.abstractmethod
    def _simulate(self, root: Node, forced: int | None) -> None:
        """One simulation from ``root`` (its first action ``forced`` when given)."""

    def _after_search(self) -> None:
        """Refine the decision after the simulations of :meth:`get_action` (nothing by default)."""
        return None

    @abc.abstractmethod
    def choose(self) -> int:
        """The decision at the current node without further search."""

    @abc.abstractmethod
    def _advance(self, prev: Node, a: int, o: int, p_before: float) -> None:
        """Move the tree to the child of ``(a, o)`` after the real belief was updated."""

    @abc.abstractmethod
    def real_belief(self) -> np.ndarray:
        """The belief the mode reports."""

    @abc.abstractmethod
    def q_values(self) -> list[float | None]:
        """The value estimate of every action at the current node (None: never tried)."""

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
            n = cfg.n_particles if self._root_particles() else 0
            parts = [m.sample_start(self._rnd) for _ in range(n)]
            self.tree_root = Node(m.n_actions, parts)
        # the start node (warmed up) is kept for reset(); below it the tree is re-rooted at each step
        self.node = self.tree_root
        self.node.acts = None  # the improved search recomputes them from the real belief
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
        """A state drawn from the real (exact) belief."""
        i = bisect.bisect_right(self._root_cum, self._rnd() * self._root_total)
        return self._root_states[min(i, len(self._root_states) - 1)]

    # ------------------------------------------------------------------------------- the protocol
    def search(self, n: int, forced_action: int | None = None) -> None:
        """Run ``n`` simulations from the current node (the first action forced if given)."""
        sim = self._simulate
        node = self.node
        for _ in range(n):
            sim(node, forced_action)
        self.n_simulations += n

    def get_action(self, iterations: int | None = None) -> int:
        """Search ``iterations`` (default ``config.iterations``) simulations, then decide."""
        self.node.refined = None
        self.search(self.config.iterations if iterations is None else iterations)
        self._after_search()
        return self.choose()

    def step(self, a: int, o: int) -> None:
        """Advance the real belief and the tree after doing ``a`` and observing ``o``."""
        prev = self.node
        self.history.append((a, o))
        p_before = self._p_hold
        self.belief, _ = self.filter.update(self.belief, a, o)
        self._set_root_sampler()
        self._advance(prev, a, o, p_before)

    def visits(self) -> list[int]:
        return list(self.node.na)

    # ----------------------------------------------------------------------------- estimates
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
