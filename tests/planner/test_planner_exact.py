"""The exact optimum of the factored sequential tasks (an upper bound on every policy's return)."""

import numpy as np
import pytest

from hrc_bridge.planner import evaluation, exact, htm, policies
from hrc_bridge.planner import supportive as sp


def _model(name, params):
    return sp.SupportivePOMDP(htm.load_task(name), params)


def _mean_return(model, policy, episodes, seed0):
    rets = evaluation.scripted_returns(model, policy, episodes, seed0)
    return float(np.mean(rets)), float(np.std(rets, ddof=1) / np.sqrt(episodes))


def test_sequence_optimum_is_below_the_original_pomcp_figure():
    m = _model("sequence", sp.multitask_params("sequence"))
    sol = exact.solve_chain(m, age_cap=6)
    # 344 noise-free; the flips the robot cannot see in time cost about 23
    assert 320.5 < sol.value < 321.5 < 328.5
    assert abs(exact.solve_chain(m, age_cap=4).value - sol.value) < 1e-3  # stable in the age cap
    # the solution's own policy achieves its value, and repeat does not beat it (common seeds)
    opt, opt_se = _mean_return(m, lambda rs: sol.policy, 600, 7)
    rep, rep_se = _mean_return(m, lambda rs: policies.repeat(m, rs), 600, 7)
    assert abs(opt - sol.value) < 4 * opt_se
    assert rep < sol.value + 4 * rep_se


def test_known_preference_single_leaf_matches_the_analytic_value():
    # preference task, p_H = 0: 41 less the expected retries of 7 brings/clears failing w.p. 0.01
    m = _model("preference", sp.preference_params(0.0))
    sol = exact.solve_chain(m, age_cap=3)
    assert sol.value == pytest.approx(41 - 7 * (1 / 0.99 - 1), abs=1e-6)
    sol.policy.reset()
    assert m.actions[sol.policy.get_action()].startswith("bring")


def test_models_whose_belief_does_not_factorise_are_refused():
    with pytest.raises(ValueError, match="known preference"):
        exact.solve_chain(_model("live", sp.live_params()))
    with pytest.raises(ValueError, match="sequential"):
        exact.solve_chain(_model("alternative", sp.multitask_params("alternative")))
