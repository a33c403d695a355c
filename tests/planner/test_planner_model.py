"""The supportive POMDP: distributions, analytic values, seed-exact baselines, reachability."""

import random
from collections import Counter

import numpy as np
import pytest

from hrc_bridge.planner import evaluation as ev
from hrc_bridge.planner import htm, policies
from hrc_bridge.planner import supportive as sp


def _model(name, params=None, faithful=False):
    return sp.SupportivePOMDP(htm.load_task(name), params or sp.SupportiveParams(), faithful=faithful)


@pytest.mark.parametrize("faithful", [False, True])
def test_effects_are_distributions(faithful):
    for name, params in [("live", sp.live_params()), ("alternative", sp.multitask_params("alternative"))]:
        m = _model(name, params, faithful)
        for a in range(m.n_actions):
            for s in range(m.n_states):
                outs = m.effects(a, s)
                assert outs and abs(sum(p for p, *_ in outs) - 1) < 1e-12


def _tv(counts, dist):
    n = sum(counts.values())
    keys = set(counts) | set(dist)
    return 0.5 * sum(abs(counts.get(k, 0) / n - dist.get(k, 0.0)) for k in keys)


def _exact(m, s, a):
    return {(o, s2): p for o, (states, cum, _) in m.outcome_distribution(s, a).items()
            for s2, p in zip(states, np.diff([0.0, *cum]), strict=True)}


@pytest.mark.parametrize("action", ["hold H", "wait", "ask hold", "bring leg", "clear screws"])
def test_fast_sampler_and_legacy_world_match_the_exact_law(action):
    m = _model("live", sp.live_params().with_(p_changed_by_human=0.05, p_change_preference=0.1))
    a = m.action_index(action)
    s = m.encode(0, (1,), (1, 1, 0, 1, 0))
    rng = random.Random(3)
    step = m.make_step(rng.random)
    rs = np.random.RandomState(3)
    n = 20000
    fast = Counter((o, s2) for s2, o, _ in (step(s, a) for _ in range(n)))
    legacy = Counter((o, s2) for s2, o, _ in (m.world_step(s, a, rs) for _ in range(n)))
    exact = _exact(m, s, a)
    assert _tv(fast, exact) < 0.03
    assert _tv(legacy, exact) < 0.03


def test_analytic_best_cases():
    # the original's reference figures
    assert sp.expected_best_case(_model("preference", sp.preference_params(0.0))) == 41
    assert sp.expected_best_case(_model("preference", sp.preference_params(1.0))) == 41
    assert sp.expected_best_case(_model("sequence", sp.multitask_params("sequence"))) == 344
    assert sp.expected_best_case(_model("alternative", sp.multitask_params("alternative"))) == 72


def _noise_free(p_h):
    return sp.preference_params(p_h).with_(p_fail=0.0, p_hold_fail=1.0)


@pytest.mark.parametrize("p_h,policy,expected", [(0.0, "never-hold", 41), (1.0, "always-hold", 41),
                                                  (1.0, "never-hold", 13), (0.0, "always-hold", -26)])
def test_scripted_noise_free_returns(p_h, policy, expected):
    m = _model("preference", _noise_free(p_h))
    job = ev.Job("preference", policy, m, 15)
    assert ev.run_episode(job, 0, None).ret == expected


# the original's reference figures: first ten returns, episode i seeded 100000 + i
SPEC_FIRST_TEN = {
    ("sequence", "random"): [251, 276, 289, 285, 265, 238, 237, 232, 219, 250],
    ("sequence", "repeat"): [344, 328, 328, 328, 299, 297, 299, 329, 298, 329],
    (0.5, "always-hold"): [41, 40, -26, 41, 41, 40, -26, -26, 41, -26],
    (0.5, "never-hold"): [13, 12, 40, 13, 13, 12, 41, 41, 13, 41],
    (0.25, "never-hold"): [41, 12, 40, 41, 41, 40, 41, 41, 41, 41],
}


@pytest.mark.parametrize("key", list(SPEC_FIRST_TEN))
def test_faithful_baselines_reproduce_the_original_seed_for_seed(key):
    task, policy = key
    if isinstance(task, float):
        m = _model("preference", sp.preference_params(task), faithful=True)
        job = ev.Job("preference", policy, m, 15, faithful=True)
    else:
        m = _model(task, sp.multitask_params(task), faithful=True)
        job = ev.Job(task, policy, m, 200, faithful=True)
    assert [ev.run_episode(job, i, None).ret for i in range(10)] == SPEC_FIRST_TEN[key]


def test_repeat_never_ends_on_alternative_in_faithful_mode_but_does_in_default():
    m = _model("alternative", sp.multitask_params("alternative"), faithful=True)
    r = ev.run_episode(ev.Job("alternative", "repeat", m, 200, faithful=True), 0, None)
    assert r.steps == 200 and not r.reached_final and r.ret < -1500
    assert policies.repeat(_model("alternative")).n_tasks == 4


def test_every_reachable_state_has_a_legal_action():
    from hrc_bridge.planner.rollout import useful_actions as _useful_actions

    for name, params in [("live", sp.live_params()), ("alternative", sp.multitask_params("alternative"))]:
        m = _model(name, params)
        reach = m.reachable_states()
        assert m.start_distribution().nonzero()[0].size > 0 and len(reach) > 10
        useful = _useful_actions(m)
        for s in reach:
            assert sp.A_WAIT in useful[s]
            assert all(m.effects(a, s) for a in range(m.n_actions))
        final = [s for s in reach if m.is_final(s)]
        assert final, "the final state must be reachable"


def test_state_string_and_marginals():
    m = _model("live", faithful=True)
    s = m.encode(0, (1,), ())
    assert m.state_str(s) == "<  64: 0 1 0 00000>"
    b = m.start_distribution()
    assert m.preference_marginals(b)[0] == pytest.approx(0.3)
    assert m.htm_marginal(b)[0] == pytest.approx(1.0)
