"""POMCP: reproducibility, background planning, serialisation, robustness, live behaviour."""

import json

import numpy as np
import pytest

from hrc_bridge.planner import driver, htm, pomcp, record
from hrc_bridge.planner import evaluation as ev
from hrc_bridge.planner import supportive as sp
from hrc_bridge.planner.belief import MaxSamplesReached


def _episode(runner, world, s, rs, n=60):
    m = runner.model
    out = []
    for _ in range(n):
        a = runner.get_action()
        s, o, _ = world.world_step(s, m.action_index(a), rs)
        runner.update(m.observations[o])
        out.append((a, m.observations[o], runner.p_preference))
        if world.is_final(s):
            break
    return out


def _live_world(pref):
    world = sp.SupportivePOMDP(htm.load_task("live"), sp.live_params().with_(p_change_preference=0.0))
    rs = np.random.RandomState(7)
    s = world.world_start(rs)
    s = (s | (1 << world.shift_pref)) if pref else (s & ~(1 << world.shift_pref))
    return world, s, rs


def _runner(seed=3, **kw):
    kw.setdefault("iterations", 300)
    kw.setdefault("warmup", 300)
    kw.setdefault("background_iterations", 100)
    return pomcp.make_runner("live", seed=seed, **kw)


def test_same_seed_same_decisions_with_and_without_background_thread():
    a = _runner()
    a.warm_up()
    world, s, rs = _live_world(1)
    plain = _episode(a, world, s, rs, 25)
    b = _runner()
    b.warm_up()
    world, s, rs = _live_world(1)
    with b:  # background planning between get_action and update
        threaded = _episode(b, world, s, rs, 25)
    assert b.background_done >= 100
    assert [x[:2] for x in plain] == [x[:2] for x in threaded]


def test_serialise_and_replay(tmp_path):
    r = _runner(seed=11)
    r.warm_up()
    world, s, rs = _live_world(0)
    _episode(r, world, s, rs, 12)
    path = tmp_path / "planner.json"
    path.write_text(json.dumps(r.to_dict()))
    doc = json.loads(path.read_text())
    again = pomcp.PolicyRunner.from_dict(doc)
    assert again.config == r.config and again.model.params == r.model.params
    history = record.history_of(doc)
    outcome = driver.replay(driver.Planner(again), driver.history_steps(history))
    assert outcome.difference is None and outcome.compared == len(history) > 0
    with pytest.raises(ValueError):
        pomcp.PolicyRunner.from_dict({"format": "other"})


def test_live_hold_condition():
    r = _runner()
    r.warm_up()
    world, s, rs = _live_world(1)
    steps = _episode(r, world, s, rs, 60)
    acts = [a for a, _, _ in steps]
    assert world.is_final(s) or acts[-1] == "wait"
    assert sum(a.startswith("hold") for a in acts) >= 4
    assert steps[-1][2] > 0.9  # p_H near 1 after successful holds
    first_hold = next(i for i, a in enumerate(acts) if a.startswith("hold"))
    assert {"bring screwdriver", "bring screws"} <= set(acts[:first_hold])
    assert {"clear screwdriver", "clear screws"} <= set(acts[-6:])
    assert r.p_finished > 0.8


def test_live_no_hold_condition():
    r = _runner()
    r.warm_up()
    world, s, rs = _live_world(0)
    steps = _episode(r, world, s, rs, 60)
    # the first answer that reveals the preference: a failed hold or a 'no' to 'ask hold'
    reveal = [i for i, (a, o, _) in enumerate(steps) if (a.startswith("hold") and o == "fail")
              or (a == "ask hold" and o == "no")]
    assert reveal, "the planner should find out the preference"
    i = reveal[0]
    assert steps[i][2] < 0.1
    assert not any(a.startswith("hold") for a, _, _ in steps[i + 1:])
    assert sum(a == "wait" for a, _, _ in steps) >= 7


def test_one_failed_hold_drops_p_h_and_stops_holds():
    r = _runner()
    r.warm_up()
    world, s, rs = _live_world(0)
    for a in ("bring screwdriver", "bring screws", "bring joints", "bring leg"):
        s, _, _ = world.world_step(s, r.model.action_index(a), rs)
        r.update("none", action=a)
    s, _, _ = world.world_step(s, r.model.action_index("hold H"), rs)
    r.update("fail", action="hold H")
    assert r.p_preference < 0.1
    steps = _episode(r, world, s, rs, 40)
    assert not any(a.startswith("hold") for a, _, _ in steps)
    assert world.is_final(s) or steps[-1][0] == "wait"


def test_unexpected_observation_never_crashes_default_but_faithful_raises():
    r = _runner(iterations=50, warmup=0, background_iterations=0)
    r.get_action()
    r.update("yes", action="bring leg")  # impossible under the model
    assert abs(r.belief.sum() - 1) < 1e-9
    r.get_action()
    f = pomcp.make_runner("live", faithful=True, seed=1, warmup=0, iterations=30, background_iterations=0)
    f.get_action()
    with pytest.raises(MaxSamplesReached):
        f.update("yes", action="bring leg")


def test_faithful_search_keeps_particle_sets():
    m = sp.SupportivePOMDP(htm.load_task("live"), sp.live_params(), faithful=True)
    p = pomcp.POMCP(m, pomcp.PlannerConfig.live(faithful=True, seed=5))
    p.search(200)
    assert p.n_simulations == 200 and len(p.node.particles) == 200
    children = [c for d in p.node.ch if d for c in d.values()]
    assert children and all(len(c.particles) == 200 for c in children)
    a = p.choose()
    assert 0 <= a < m.n_actions
    assert 0.0 <= p.p_preference <= 1.0


def test_preference_planner_beats_both_scripts_at_extremes_and_middle():
    cfg = pomcp.PlannerConfig(iterations=300, seed=1)
    for p_h in (0.0, 0.5, 1.0):
        cells = {job.policy: ev.run_job(job, 6, jobs=1) for job in ev.preference_jobs(False, cfg, [p_h])}
        best = max(cells["never-hold"]["mean"], cells["always-hold"]["mean"])
        assert cells["pomcp"]["mean"] >= best - 1e-9, (p_h, {k: v["mean"] for k, v in cells.items()})


def test_particle_belief_mode_reinvigorates_instead_of_crashing():
    m = sp.SupportivePOMDP(htm.load_task("preference"), sp.preference_params(0.5))
    cfg = pomcp.PlannerConfig(belief="particles", iterations=200, n_particles=100, seed=4)
    r = pomcp.PolicyRunner(m, cfg)
    r.get_action()
    r.update("yes", action="bring leg")  # no particle can explain it
    assert len(r.planner.node.particles) == 100
    assert abs(r.belief.sum() - 1) < 1e-9
    assert r.get_action() in m.actions


def test_runner_api_names():
    r = pomcp.make_runner("live", seed=0, iterations=50, warmup=0, background_iterations=0)
    a = r.get_action()
    assert a in r.model.actions
    r.update("none")
    info = r.decision_info()
    assert set(info) >= {"step", "history", "p_preference", "p_finished", "htm_belief", "planning_cpu_s"}
    assert abs(sum(r.htm_belief.values()) - 1) < 1e-9
    with pytest.raises(ValueError):
        r.update("maybe")
    assert issubclass(htm.HTMError, ValueError)


def _preference_decision(p_h, seed):
    """The planner's choice after the four brings of the preference task at p_H."""
    m = sp.SupportivePOMDP(htm.load_task("preference"), sp.preference_params(p_h))
    p = pomcp.POMCP(m, pomcp.PlannerConfig(iterations=300, seed=seed))
    for a in ("bring screws", "bring screwdriver", "bring joints", "bring leg"):
        p.step(m.action_index(a), m.observation_index("none"))
    return m.actions[p.get_action()], p


def test_preference_question_is_decided_by_its_value_of_information():
    # exact values at the leaf (the preference job): wait 10 + 28 (1 - p); a hold
    # first 38 p + 36 (1 - p); asking costs 1 and its answer is uninformative 10 % / 5 % of the
    # time, so at p_H = 0.1 asking is best by about 0.7 over a hold and 1.7 over a wait
    for seed in (0, 1, 2):
        action, p = _preference_decision(0.1, seed)
        assert action == "ask hold", (seed, p.node.refined)
        assert p.step_cost == 0.0  # no flips to stand in for: the search sees the true objective
    assert _preference_decision(0.9, 0)[0] == "hold H"  # a failed hold costs 2 (1 - p) = 0.2
    assert _preference_decision(0.01, 0)[0] == "wait"  # asking costs 1, waiting 28 p = 0.28


def test_exact_filter_outcomes_match_the_model():
    m = sp.SupportivePOMDP(htm.load_task("live"), sp.live_params())
    p = pomcp.POMCP(m, pomcp.PlannerConfig(seed=0))
    assert p.step_cost == 2.0
    b = p.filter.initial()
    for a in range(m.n_actions):
        out = p.filter.outcomes(b, a)
        assert abs(sum(z for z, _ in out.values()) - 1) < 1e-9
        bn = p.filter.noise(b)
        mean = sum(bn[s] * pr * r for s in np.nonzero(bn)[0] for pr, _, _, r in m.effects(a, int(s)))
        assert abs(sum(z * r for z, r in out.values()) - mean) < 1e-9


def test_live_preference_question_ask_and_hold_h_are_a_near_tie_above_the_rest():
    # by the model, asking first is better than holding H first by about 0.3 (Monte Carlo with
    # a Bayes-filter script as continuation): a near-tie, far above a wait or a hold V on the
    # first subtask (a hold H one)
    for seed in (0, 1):
        r = pomcp.make_runner("live", seed=seed)
        r.warm_up()
        for _ in range(8):
            a = r.get_action()
            if r.planner.node.refined:
                break
            r.update("none")
        vals = {r.model.actions[k]: v for k, v in r.planner.node.refined.items()}
        assert a in ("ask hold", "hold H"), (seed, vals)
        assert abs(vals["ask hold"] - vals["hold H"]) < 3, vals
        assert min(vals["ask hold"], vals["hold H"]) > max(vals["wait"], vals["hold V"]) + 10, vals


def test_an_answer_that_moves_p_h_starts_a_fresh_tree():
    m = sp.SupportivePOMDP(htm.load_task("live"), sp.live_params())
    p = pomcp.POMCP(m, pomcp.PlannerConfig.live(seed=2))
    p.search(400, m.action_index("bring leg"))
    p.step(m.action_index("bring leg"), m.observation_index("none"))
    assert p.node.n > 0  # p_H barely moved: the searched subtree is kept
    p.search(400, m.action_index("ask hold"))
    p.step(m.action_index("ask hold"), m.observation_index("yes"))
    assert p.p_preference > 0.9 and p.node.n == 0  # its values were estimated at p_H 0.3


def test_paper_experiment_model_learns_no_hold_from_one_failed_hold():
    # The paper's action list has no question: in Condition B the planner finds the preference
    # out by holding once; the builder's fail drops p_H below 0.1 and no hold follows.
    m = sp.SupportivePOMDP(htm.load_task("live"), sp.experiment_params())
    assert "ask hold" not in [m.actions[a] for a in m.available_actions]
    for seed in (0, 1, 2):
        r = pomcp.make_runner("live", seed=seed, params=sp.experiment_params(), iterations=300,
                              warmup=300, background_iterations=0)
        r.warm_up()
        world, s, rs = _live_world(0)
        steps = _episode(r, world, s, rs, 60)
        acts = [a for a, _, _ in steps]
        assert "ask hold" not in acts
        holds = [i for i, a in enumerate(acts) if a.startswith("hold")]
        assert holds and steps[holds[0]][1] == "fail", (seed, steps)
        assert steps[holds[0]][2] < 0.1
        assert holds == [holds[0]], (seed, steps)
        assert world.is_final(s) or acts[-1] == "wait"


def test_faithful_mode_rejects_a_reduced_action_set():
    with pytest.raises(ValueError, match="ask_hold"):
        pomcp.make_runner("live", faithful=True, params=sp.experiment_params(), warmup=0)
