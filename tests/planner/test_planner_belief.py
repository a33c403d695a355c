"""Beliefs: the exact filter stays normalised and agrees with particle beliefs."""

import random

import numpy as np
import pytest

from hrc_bridge.planner import htm
from hrc_bridge.planner import supportive as sp
from hrc_bridge.planner.belief import (
    ExactFilter,
    MaxSamplesReached,
    histogram,
    particle_successor,
    rejection_successor,
)


def _model(name="preference", params=None, faithful=False):
    return sp.SupportivePOMDP(htm.load_task(name), params or sp.preference_params(0.5), faithful=faithful)


@pytest.mark.parametrize("name,params", [("preference", sp.preference_params(0.4)),
                                         ("live", sp.live_params()),
                                         ("alternative", sp.multitask_params("alternative"))])
def test_exact_filter_stays_normalised(name, params):
    m = _model(name, params)
    f = ExactFilter(m)
    rs = np.random.RandomState(0)
    b = f.initial()
    s = m.world_start(rs)
    for _ in range(40):
        a = int(rs.randint(m.n_actions))
        s, o, _ = m.world_step(s, a, rs)
        b, z = f.update(b, a, o)
        assert z > 0
        assert abs(b.sum() - 1) < 1e-9 and (b >= 0).all()
    # an observation the model cannot produce leaves a normalised prediction, no crash
    b2, z = f.update(b, m.action_index("bring leg"), sp.O_YES)
    assert z == 0 and abs(b2.sum() - 1) < 1e-9


def test_exact_filter_agrees_with_rejection_sampled_particles():
    m = _model("preference", sp.preference_params(0.5).with_(p_changed_by_human=0.02))
    f = ExactFilter(m)
    rng = random.Random(1)
    step = m.make_step(rng.random)
    n = 4000
    parts = [m.sample_start(rng.random) for _ in range(n)]
    b = f.initial()
    rs = np.random.RandomState(5)
    s = m.world_start(rs)
    plan = ["bring leg", "bring screws", "hold H", "bring joints", "ask hold", "wait"]
    for name in plan:
        a = m.action_index(name)
        s, o, _ = m.world_step(s, a, rs)
        b, _ = f.update(b, a, o)
        parts = rejection_successor(step, parts, a, o, n, rng)
        h = histogram(m, parts)
        assert abs(m.preference_marginals(h)[0] - m.preference_marginals(b)[0]) < 0.05
        assert np.abs(m.htm_marginal(h) - m.htm_marginal(b)).max() < 0.05
        assert 0.5 * np.abs(h - b).sum() < 0.12


def test_exact_law_successor_matches_rejection_sampling():
    m = _model("live", sp.live_params(), faithful=True)
    rng = random.Random(2)
    step = m.make_step(rng.random)
    gen = np.random.default_rng(2)
    parts = [m.sample_start(rng.random) for _ in range(200)]
    for name, o in [("bring leg", sp.O_NONE), ("hold H", sp.O_FAIL), ("bring leg", sp.O_NOT_FOUND)]:
        a = m.action_index(name)
        fast = particle_successor(m, parts, a, o, 6000, rng.random, gen)
        slow = rejection_successor(step, parts, a, o, 6000, rng)
        assert 0.5 * np.abs(histogram(m, fast) - histogram(m, slow)).sum() < 0.06
    with pytest.raises(MaxSamplesReached):
        particle_successor(m, parts, m.action_index("bring leg"), sp.O_YES, 200, rng.random, gen)
