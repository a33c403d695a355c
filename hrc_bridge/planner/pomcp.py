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
    # replaying a history: hrc_bridge.planner.driver.replay(Planner(again), history_steps(...))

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

Two modes (``PlannerConfig.faithful``, :attr:`PlannerConfig.mode`), one protocol
(:class:`~hrc_bridge.planner.protocol.PlannerPolicy`, which the baselines implement too):

* **faithful** - the original ``POMCPPolicyRunner``: :mod:`hrc_bridge.planner.faithful`;
* **default** - the improved search: :mod:`hrc_bridge.planner.improved`.

The pieces: :mod:`~hrc_bridge.planner.config` (parameters and their mode enums),
:mod:`~hrc_bridge.planner.search` (what both searches share), :mod:`~hrc_bridge.planner.rollout`
(the per-model tables), :mod:`~hrc_bridge.planner.runner` (:class:`PolicyRunner`, background
planning) and :mod:`~hrc_bridge.planner.record` (the planner record). This module gathers their
public names.
"""

from __future__ import annotations

from hrc_bridge.planner.belief import MaxSamplesReached
from hrc_bridge.planner.config import (
    Backup,
    BeliefKind,
    HorizonType,
    PlannerConfig,
    Rollout,
    SearchMode,
    Successor,
)
from hrc_bridge.planner.faithful import FaithfulSearch
from hrc_bridge.planner.improved import ImprovedSearch
from hrc_bridge.planner.protocol import PlannerPolicy
from hrc_bridge.planner.record import FORMAT
from hrc_bridge.planner.rollout import needed_later, shared_filter
from hrc_bridge.planner.runner import PolicyRunner, clone, make_runner, make_search
from hrc_bridge.planner.search import Node, Search
from hrc_bridge.planner.supportive import A_ASK, OBSERVATIONS

#: ``POMCP(model, config)``: the search of the configuration's mode (:func:`make_search`).
POMCP = make_search

__all__ = [
    "A_ASK",
    "FORMAT",
    "OBSERVATIONS",
    "POMCP",
    "Backup",
    "BeliefKind",
    "FaithfulSearch",
    "HorizonType",
    "ImprovedSearch",
    "MaxSamplesReached",
    "Node",
    "PlannerConfig",
    "PlannerPolicy",
    "PolicyRunner",
    "Rollout",
    "Search",
    "SearchMode",
    "Successor",
    "clone",
    "make_runner",
    "make_search",
    "needed_later",
    "shared_filter",
]
