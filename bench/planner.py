"""Planner speed: faithful and default POMCP against the original's figures (their published figures).

Run: ``python bench/planner.py [--quick] [--original PATH [--original-python PY]]``. Everything is
process CPU time (``time.process_time``), the metric of the spec. With ``--original PATH`` (a
checkout of ScazLab/task-models) the original planner runs in this same command, in a child
process under ``PY`` (default: this interpreter; it needs numpy), on the live-experiment model
(raw ``sample_transition`` loop; 20 it/decision, 200 particles, ``NHTMHorizon(3)``,
c 50, a warm-up, episodes seeded 1000 + k), and ratios are printed against it. Without it, the
original's figures are the spec's, printed as "spec figures, not measured here" with no ratio.
The original at the paper's settings (seconds per decision) is never run here: its figures are
always the spec's. Ratios against the faithful mode are measured in this run.

1. Raw simulator (one ``sample_transition``): spec 73 150 calls per CPU-second.
2. Faithful mode on the live model (20 iterations, 200 particles, HTM horizon 3, c = 50, 2000
   warm-up simulations, four episodes seeded 1000 + k): simulations per CPU-second (spec 107.0) and
   CPU ms per decision (spec 186.8). Twice: with the node beliefs drawn from the rejection
   sampler's exact law (the faithful default) and with the literal rejection sampler.
3. Faithful mode at the paper's settings (1000 iterations, 150 particles, 20 transitions) on the
   multitask ``sequence`` model: CPU s per decision (spec 5.8-7.3 s).
4. Default mode: CPU ms per decision on the live task (goal < 50 ms) and at the settings that
   give the paper-quality returns on the multitask tasks (goal < 100 ms), with those returns.
5. What is possible on ``sequence`` (not a speed figure): the exact optimum of the model
   (:mod:`hrc_bridge.planner.exact`), its optimal policy and *repeat* on the evaluation's 100
   episodes, and *repeat*'s expected return; the original POMCP's 328.5 (2 episodes) is above the
   optimum.
6. The live task's preference question (not a speed figure): after the brings of the first
   subtask (p_H 0.32), ``ask hold`` first against ``hold H`` first, each followed by the same
   Bayes-filter script (bring what is missing, hold the subtask's type while p_H >= 0.2, clear
   at the end), on the model itself with common random numbers: the paired difference says how
   far apart the two are by the model, next to the default planner's lookahead values.
7. Condition B on the paper's experiment model (no ``ask hold``; not a speed figure): in how many
   episodes the default planner holds again after the builder's first ``fail``, by the model's
   preference drift per step (the original's 1 %, and the 0.2 % of ``experiment_params``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hrc_bridge.planner import evaluation as ev
from hrc_bridge.planner import exact, htm, policies, pomcp
from hrc_bridge.planner import supportive as sp

# the original's published figures (another day and machine): never a measured ratio
SPEC = {"raw_calls_per_cpu_s": 73150.0, "live_sims_per_cpu_s": 107.0, "live_ms_per_decision": 186.8,
        "live_warmup_cpu_s": 25.1, "paper_s_per_decision": (5.8, 7.3)}


ORIGINAL = r"""
import json, sys, time
import numpy as np
from task_models.task import SequentialCombination, LeafCombination
from task_models.supportive import SupportivePOMDP, AssembleLeg, AssembleLegToTop, NHTMHorizon
from task_models.lib.pomcp import POMCPPolicyRunner
raw_n, warmup, episodes, cap = map(int, sys.argv[1:5])

def model():  # human_robot_collaboration/scripts/supportive.py's live model
    leg = "leg-{}".format
    htm = SequentialCombination([SequentialCombination([
        LeafCombination(AssembleLeg(leg(i))), LeafCombination(AssembleLegToTop(leg(i), bring_top=(i == 0)))])
        for i in range(4)])
    p = SupportivePOMDP(htm)
    p.r_subtask, p.r_preference, p.cost_hold, p.cost_get = 0., 20., 3., 20.
    return p

np.random.seed(0)
p = model()
acts = [int(a) for a in np.random.randint(p.n_actions, size=4096)]
s = p.sample_start()
t0 = time.process_time()
for i in range(raw_n):
    s, _, _ = p.sample_transition(acts[i & 4095], s)
    if p.is_final(s):
        s = p.sample_start()
raw = raw_n / (time.process_time() - t0)
decisions, warm = [], []
for k in range(episodes):
    np.random.seed(1000 + k)
    p = model()
    pol = POMCPPolicyRunner(p, iterations=20, horizon=NHTMHorizon.generator(p, n=3), exploration=50,
                            relative_exploration=False, belief_values=False, belief="particle",
                            belief_params={"n_particles": 200}, logger=lambda *a: None)
    t0 = time.process_time()
    for _ in range(warmup):
        pol.get_action()
    warm.append(time.process_time() - t0)
    s = p.sample_start()
    for _ in range(cap):
        t0 = time.process_time()
        a = pol.get_action()
        decisions.append(time.process_time() - t0)
        s, o, _ = p.sample_transition(p.actions.index(a) if not isinstance(a, int) else a, s)
        if p.is_final(s):
            break
        pol.step(p.observations[o])
mean = sum(decisions) / len(decisions)
print(json.dumps({"raw_calls_per_cpu_s": raw, "live_ms_per_decision": 1e3 * mean,
                  "live_sims_per_cpu_s": 20 / mean, "live_warmup_cpu_s": sum(warm) / len(warm),
                  "warmup_decisions": warmup, "decisions": len(decisions), "episodes": episodes}))
"""


def run_original(path: str, python: str, quick: bool) -> dict:
    """The original planner's figures, measured now in a child process (``SystemExit`` naming why not)."""
    if not (Path(path) / "task_models" / "supportive.py").is_file():
        raise SystemExit(f"bench/planner.py: --original {path}: not a task-models checkout "
                         "(no task_models/supportive.py)")
    args = (["100000", "10", "1", "15"] if quick else ["400000", "100", "4", "150"])
    env = dict(os.environ, PYTHONPATH=str(Path(path).resolve()))
    try:
        res = subprocess.run([python, "-c", ORIGINAL, *args], env=env, capture_output=True, text=True,
                             timeout=3600)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise SystemExit(f"bench/planner.py: the original planner did not run: {exc}") from None
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith("{")]
    if res.returncode or not lines:
        last = (res.stderr.strip().splitlines() or ["no output"])[-1]
        raise SystemExit(f"bench/planner.py: the original planner failed under {python}: {last}")
    return json.loads(lines[-1])


def raw_simulator(n: int) -> float:
    m = sp.SupportivePOMDP(htm.load_task("live"), sp.live_params(), faithful=True)
    import random

    rng = random.Random(0)
    step = m.make_step(rng.random)
    acts = [int(rng.random() * m.n_actions) for _ in range(4096)]
    s = m.sample_start(rng.random)
    final = m.htm_final
    t0 = time.process_time()
    for i in range(n):
        s, _, _ = step(s, acts[i & 4095])
        if s >> m.shift_htm == final:
            s = m.sample_start(rng.random)
    return n / (time.process_time() - t0)


def live_faithful(successor: str, episodes: int) -> dict[str, float]:
    m = sp.SupportivePOMDP(htm.load_task("live"), sp.live_params(), faithful=True)
    cpu, sims, warm = [], 0, []
    for k in range(episodes):
        cfg = pomcp.PlannerConfig.live(faithful=True, seed=1000 + k, successor=successor)
        p = pomcp.POMCP(m, cfg)
        t0 = time.process_time()
        p.search(cfg.warmup)
        warm.append(time.process_time() - t0)
        rs = np.random.RandomState(1000 + k)
        s = m.world_start(rs)
        for _ in range(150):
            t0 = time.process_time()
            a = p.get_action()
            cpu.append(time.process_time() - t0)
            sims += cfg.iterations
            s, o, _ = m.world_step(s, a, rs)
            try:
                p.step(a, o)
            except pomcp.MaxSamplesReached:
                break
            if m.is_final(s):
                break
    total = sum(cpu)
    return {"decisions": len(cpu), "ms_per_decision": 1000 * total / len(cpu),
            "ms_p90": 1000 * float(np.percentile(cpu, 90)), "sims_per_cpu_s": sims / total,
            "warmup_cpu_s": float(np.mean(warm))}


def paper_faithful(decisions: int) -> dict[str, float]:
    m = sp.SupportivePOMDP(htm.load_task("sequence"), sp.multitask_params("sequence"), faithful=True)
    cfg = pomcp.PlannerConfig.original(seed=1)
    p = pomcp.POMCP(m, cfg)
    t0 = time.process_time()
    p.search(cfg.warmup)
    warm = time.process_time() - t0
    rs = np.random.RandomState(100000)
    s = m.world_start(rs)
    cpu = []
    for _ in range(decisions):
        t0 = time.process_time()
        a = p.get_action()
        cpu.append(time.process_time() - t0)
        s, o, _ = m.world_step(s, a, rs)
        p.step(a, o)
    return {"decisions": decisions, "s_per_decision": float(np.mean(cpu)), "warmup_cpu_s": warm,
            "sims_per_cpu_s": cfg.iterations * decisions / sum(cpu)}


def default_live(episodes: int) -> dict[str, float]:
    cpu = []
    for job in ev.live_jobs(False, pomcp.PlannerConfig.live(seed=1)):
        res = ev.run_job(job, episodes, jobs=1)
        cpu += [c for e in res["episodes_detail"] for c in e["decision_cpu_s"]]
    return {"decisions": len(cpu), "ms_per_decision": 1000 * float(np.mean(cpu)),
            "ms_p90": 1000 * float(np.percentile(cpu, 90))}


def default_paper(episodes: int) -> list[dict[str, float]]:
    out = []
    cfg = pomcp.PlannerConfig(seed=1)
    for job in ev.multitask_jobs(False, cfg, policies=["pomcp"]):
        res = ev.run_job(job, episodes, jobs=1)
        out.append({"task": job.task, "episodes": episodes, "mean_return": res["mean"],
                    "ms_per_decision": res["decision_cpu_ms_mean"], "ms_p90": res["decision_cpu_ms_p90"]})
    return out


def sequence_bound(expected_episodes: int) -> dict[str, float]:
    m = sp.SupportivePOMDP(htm.load_task("sequence"), sp.multitask_params("sequence"))
    t0 = time.process_time()
    sol = exact.solve_chain(m)
    solve_s = time.process_time() - t0
    opt = ev.scripted_returns(m, lambda rs: sol.policy, 100, ev.EPISODE_SEED)
    rep = ev.scripted_returns(m, lambda rs: policies.repeat(m, rs), 100, ev.EPISODE_SEED)
    rep_exp = ev.scripted_returns(m, lambda rs: policies.repeat(m, rs), expected_episodes, 1)
    sem = float(np.std(opt, ddof=1) / np.sqrt(len(opt)))
    return {"optimum": sol.value, "solve_s": solve_s, "optimal_100": float(np.mean(opt)),
            "optimal_100_sem": sem,
            "repeat_100": float(np.mean(rep)), "repeat_expected": float(np.mean(rep_exp)),
            "repeat_expected_sem": float(np.std(rep_exp, ddof=1) / np.sqrt(len(rep_exp))),
            "expected_episodes": expected_episodes}


def live_question(episodes: int) -> dict[str, float]:
    """Paired Monte Carlo of ask-first against hold-H-first on the live model (section 6)."""
    from hrc_bridge.planner.belief import ExactFilter

    m = sp.SupportivePOMDP(htm.load_task("live"), sp.live_params())
    filt = ExactFilter(m)
    low = np.arange(m.n_states)

    def script(b: np.ndarray) -> int:
        q = int(np.argmax(m.htm_marginal(b)))
        present = [float(b[((low >> i) & 1) == 1].sum()) for i in range(m.n_objects)]
        if q < m.n_leaves:
            for _, i in reversed(m.leaf_conditions[q]):
                if present[i] < 0.5:
                    return m.bring_action[i]
            if m.preference_marginals(b)[0] >= 0.2:
                return sp.A_HOLD_H if m.leaf_hold[q] == "h" else sp.A_HOLD_V
            return sp.A_WAIT
        if q == m.htm_clean:
            for i in reversed(range(m.n_objects)):
                if present[i] > 0.5 and m.clear_action[i] >= 0:
                    return m.clear_action[i]
        return sp.A_WAIT

    b0 = filt.initial()
    for a in ("bring leg", "bring screws", "bring screwdriver", "bring joints"):
        b0 = filt.update(b0, m.action_index(a), 0)[0]
    rets: dict[int, list[float]] = {sp.A_ASK: [], sp.A_HOLD_H: []}
    for e in range(episodes):
        for first in rets:
            rs = np.random.RandomState(e)
            s = int(rs.choice(m.n_states, p=b0))
            b, a, total = b0, first, 0.0
            for _ in range(150):
                s, o, r = m.world_step(s, a, rs)
                total += r
                b = filt.update(b, a, o)[0]
                if m.is_final(s):
                    break
                a = script(b)
            rets[first].append(total)
    d = np.array(rets[sp.A_ASK]) - np.array(rets[sp.A_HOLD_H])
    p = pomcp.POMCP(m, pomcp.PlannerConfig.live(seed=0))
    p.search(p.config.warmup)
    for a in ("bring leg", "bring screws", "bring screwdriver", "bring joints"):
        p.search(p.config.iterations)
        p.step(m.action_index(a), 0)
    choice = m.actions[p.get_action()]
    vals = {m.actions[k]: v for k, v in (p.node.refined or {}).items()}
    return {"p_h": m.preference_marginals(b0)[0], "diff": float(d.mean()),
            "diff_sem": float(d.std(ddof=1) / np.sqrt(episodes)), "episodes": episodes,
            "choice": choice, "lookahead": vals}


def live_rehold(drift: float, episodes: int) -> dict[str, float]:
    """Condition B episodes of the live task (section 7): holds after the first failed one."""
    params = sp.experiment_params().with_(p_change_preference=drift)
    job = ev.live_jobs(False, pomcp.PlannerConfig.live(), params)[1]
    cell = ev.run_job(job, episodes, 1, 0, lambda *_: None)
    rehold, peak = 0, 0.0
    for ep in cell["episodes_detail"]:
        acts, obs, ps = ep["actions"], ep["observations"], ep["p_preference"]
        fails = [i for i, a in enumerate(acts) if a.startswith("hold") and obs[i] == "fail"]
        if fails:
            rehold += any(a.startswith("hold") for a in acts[fails[0] + 1:])
            peak = max(peak, max(ps[fails[0]:]))
    return {"drift": drift, "episodes": episodes, "rehold": rehold, "peak_p_h": peak}


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer episodes and decisions")
    ap.add_argument("--original", metavar="PATH",
                    help="a checkout of ScazLab/task-models: run the original planner as the baseline")
    ap.add_argument("--original-python", metavar="PY", default=sys.executable,
                    help="the Python that runs the original (needs numpy; default: this one)")
    args = ap.parse_args(argv)
    q = args.quick
    print("planner benchmark (process CPU time; the machine may be shared)\n")
    orig = None
    if args.original:
        orig = run_original(args.original, args.original_python, q)
        print(f"original planner measured here ({args.original}, {args.original_python}): "
              f"{orig['decisions']} decisions over {orig['episodes']} episodes, "
              f"warm-up {orig['warmup_decisions']} decisions each\n")
    else:
        print("no --original checkout: the original's figures are the published ones ("
              "another day and machine): spec figures, not measured here, so no ratio\n")

    def versus(key: str, mine: float, higher_better: bool, fmt: str) -> str:
        if orig is None:
            return f"spec figure, not measured here: {format(SPEC[key], fmt)}"
        ratio = mine / orig[key] if higher_better else orig[key] / mine
        return f"original measured here {format(orig[key], fmt)}: x{ratio:.1f}"

    raw = raw_simulator(100_000 if q else 400_000)
    print(f"raw simulator: {raw:,.0f} calls/CPU-s   ({versus('raw_calls_per_cpu_s', raw, True, ',.0f')})\n")

    print("faithful POMCP, live model (20 it/decision, 200 particles, HTM horizon 3, c 50, warm-up 2000):")
    lf = live_faithful("exact-law", 1 if q else 4)
    lr = live_faithful("rejection", 1)
    for name, r in (("exact-law beliefs (faithful default)", lf), ("literal rejection sampler", lr)):
        warm_ref = (f"original measured here {orig['live_warmup_cpu_s']:.1f} s for "
                    f"{orig['warmup_decisions'] * 20} simulations" if orig is not None else
                    f"spec figure, not measured here: {SPEC['live_warmup_cpu_s']:.1f}")
        print(f"  {name:<38} {r['sims_per_cpu_s']:8.0f} sims/CPU-s "
              f"({versus('live_sims_per_cpu_s', r['sims_per_cpu_s'], True, '.0f')})   "
              f"{r['ms_per_decision']:6.2f} ms/decision "
              f"({versus('live_ms_per_decision', r['ms_per_decision'], False, '.0f')})"
              f"   warm-up {r['warmup_cpu_s']:.2f} s ({warm_ref})"
              f"   [{r['decisions']} decisions]")
    print(f"  exact-law vs literal rejection, same run: x{lf['sims_per_cpu_s'] / lr['sims_per_cpu_s']:.2f}\n")

    pf = paper_faithful(3 if q else 8)
    lo, hi = SPEC["paper_s_per_decision"]
    print("faithful POMCP, paper settings (sequence, 1000 it, 150 particles, 20 transitions):")
    print(f"  {pf['s_per_decision'] * 1000:8.1f} ms/decision (original: spec figures, not measured here: "
          f"{lo}-{hi} s)   {pf['sims_per_cpu_s']:.0f} sims/CPU-s   warm-up {pf['warmup_cpu_s']:.2f} s "
          f"(original: spec figures, not measured here: 17-22 s)\n")

    dl = default_live(1)
    print("default planner, live task (500 it/decision, exact belief), conditions A and B:")
    print(f"  {dl['ms_per_decision']:8.1f} ms/decision (p90 {dl['ms_p90']:.1f})   goal < 50 ms: "
          f"{'met' if dl['ms_per_decision'] < 50 else 'NOT met'}   vs faithful live here "
          f"x{lf['ms_per_decision'] / dl['ms_per_decision']:.2f}"
          + (f", vs original measured here x{orig['live_ms_per_decision'] / dl['ms_per_decision']:.0f}"
             if orig is not None else "") + "\n")

    print("default planner at paper quality (1000 it/decision), multitask tasks:")
    for r in default_paper(2 if q else 4):
        print(f"  {r['task']:<12} {r['ms_per_decision']:8.1f} ms/decision (p90 {r['ms_p90']:.1f})  "
              f"goal < 100 ms: {'met' if r['ms_per_decision'] < 100 else 'NOT met'}   "
              f"vs faithful paper settings here x{pf['s_per_decision'] * 1000 / r['ms_per_decision']:.0f}"
              f"   mean return {r['mean_return']:.1f} over {r['episodes']} episodes")

    b = sequence_bound(1000 if q else 4000)
    print("\nsequence: what any policy can reach (exact optimum of the factored belief MDP, planner.exact):")
    print(f"  optimal expected return {b['optimum']:.2f} (solved in {b['solve_s']:.2f} CPU-s; "
          f"noise-free 344; the original POMCP's 328.5 on 2 episodes is above it)")
    print(f"  on the evaluation's 100 episodes: optimal policy {b['optimal_100']:.2f} +- "
          f"{b['optimal_100_sem']:.2f}, repeat {b['repeat_100']:.2f}; repeat's expected return "
          f"{b['repeat_expected']:.2f} +- {b['repeat_expected_sem']:.2f} ({b['expected_episodes']} episodes)")

    lq = live_question(1000 if q else 4000)
    print(f"\nlive task, preference question at p_H {lq['p_h']:.2f} (after the first subtask's brings):")
    print(f"  by the model, ask first - hold H first = {lq['diff']:+.2f} +- {lq['diff_sem']:.2f} "
          f"({lq['episodes']} paired episodes, Bayes-filter script after the first action)")
    looks = ", ".join(f"{k} {v:.1f}" for k, v in lq["lookahead"].items())
    print(f"  default planner (seed 0): {lq['choice']}; lookahead values {looks}")

    print("\nCondition B, paper's experiment model (no 'ask hold'): holds again after the first fail")
    for drift in (0.01, 0.002):
        r = live_rehold(drift, 5 if q else 20)
        print(f"  preference drift {100 * drift:.1f} %/step: {r['rehold']} of {r['episodes']} episodes "
              f"(highest p_H after the fail {r['peak_p_h']:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
