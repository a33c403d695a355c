"""The paper's offline evaluation (the paper's Section V): seeded episodes, several processes, plots.

Protocol (the spec's section 5.0, made reproducible): the planner is built and warmed up in the
parent with ``seed``; episode ``i`` runs in a worker process from a copy of that warmed-up planner,
the world (the model itself, as in the original) on a legacy numpy generator seeded
``episode_seed + i`` and the planner reseeded with ``seed * 1_000_003 + i``. Scripted baselines share
the episode's generator with the world, exactly as the original shared numpy's global one, so they
reproduce the original's episodes seed for seed on the tasks whose leaf order is deterministic
(``sequence``, ``preference``; the original ordered the ``uniform``/``alternative`` start leaves by
Python set iteration). Returns are plain sums (the original accumulated them reversed-discounted,
with discount 1). Per-decision CPU time is measured with ``time.process_time`` (the original read a
1 s wall clock from ``ps``).
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from hrc_bridge.planner.belief import MaxSamplesReached
from hrc_bridge.planner.config import PlannerConfig
from hrc_bridge.planner.htm import HTM, load_task
from hrc_bridge.planner.policies import BASELINES, UnexpectedObservation
from hrc_bridge.planner.protocol import PlannerPolicy
from hrc_bridge.planner.runner import clone, make_search
from hrc_bridge.planner.search import Search
from hrc_bridge.planner.supportive import (
    SupportiveParams,
    SupportivePOMDP,
    experiment_params,
    live_params,
    multitask_params,
    preference_params,
)

MULTITASK_TASKS = ["sequence", "uniform", "alternative"]
MULTITASK_POLICIES = ["pomcp", "repeat", "random"]
PREFERENCE_POLICIES = ["never-hold", "always-hold", "pomcp"]
P_PREFERENCE = [round(0.05 * i, 2) for i in range(21)]
EPISODE_SEED = 100000


@dataclass
class EpisodeResult:
    episode: int
    seed: int
    ret: float
    steps: int
    reached_final: bool
    actions: list[str]
    observations: list[str]
    rewards: list[float]
    p_preference: list[float] = field(default_factory=list)
    decision_cpu_s: list[float] = field(default_factory=list)
    simulator_calls: int = 0
    error: str | None = None


@dataclass
class Job:
    """One evaluation cell: a model, a policy name and (for POMCP) a planner configuration."""

    task: str
    policy: str
    model: SupportivePOMDP
    max_steps: int
    config: PlannerConfig | None = None
    faithful: bool = False
    world: SupportivePOMDP | None = None
    start_preference: int | None = None
    label: str = ""


def run_episode(job: Job, episode: int, planner: Search | None, episode_seed: int = EPISODE_SEED,
                trace: bool = False) -> EpisodeResult:
    """One episode of ``job``; ``planner`` is the warmed-up planner (copied, not modified)."""
    m = job.model
    world = job.world or m
    seed = episode_seed + episode
    rs = np.random.RandomState(seed)
    acts, obs, rews, pref, cpu = [], [], [], [], []
    calls0 = 0
    pol: PlannerPolicy
    if job.policy == "pomcp":
        assert planner is not None
        pol = clone(planner)
        pol.reseed((job.config.seed if job.config else 0) * 1_000_003 + episode)
        pol.reset()
        calls0 = pol.n_simulator_calls
    else:
        pol = BASELINES[job.policy](m, rs, faithful=job.faithful)
        pol.reset()
    s = world.world_start(rs)
    if job.start_preference is not None:
        mask = 1 << world.shift_pref
        s = (s | mask) if job.start_preference else (s & ~mask)
    total = 0.0
    error = None
    steps = 0
    for _ in range(job.max_steps):
        t0 = time.process_time()
        a = pol.get_action()
        cpu.append(time.process_time() - t0)
        s, o, r = world.world_step(s, a, rs)
        total += r
        steps += 1
        acts.append(m.actions[a])
        obs.append(m.observations[o])
        rews.append(r)
        try:
            pol.step(a, o)
            if isinstance(pol, Search):
                pref.append(round(pol.p_preference, 4))
        except (MaxSamplesReached, UnexpectedObservation) as exc:
            error = f"{type(exc).__name__}: {exc}"
            break
        if world.is_final(s):
            break
    return EpisodeResult(episode, seed, total, steps, world.is_final(s), acts, obs, rews, pref,
                         cpu if job.policy == "pomcp" else [],
                         (pol.n_simulator_calls - calls0) if isinstance(pol, Search) else steps, error)


def scripted_returns(model: SupportivePOMDP, make_policy: Callable[[np.random.RandomState], Any],
                     episodes: int, seed0: int, max_steps: int = 200) -> list[float]:
    """Returns of a scripted policy (``get_action()``/``step(o)``/``reset()``) over seeded episodes.

    ``make_policy(rs)`` builds the policy of an episode from that episode's random state, so a
    policy and a baseline compared on the same ``seed0`` meet the same world noise.
    """
    out = []
    for ep in range(episodes):
        rs = np.random.RandomState(seed0 + ep)
        pol = make_policy(rs)
        pol.reset()
        s, total = model.world_start(rs), 0.0
        for _ in range(max_steps):
            a = pol.get_action()
            s, o, r = model.world_step(s, a, rs)
            total += r
            pol.step(a, o)
            if model.is_final(s):
                break
        out.append(total)
    return out


# ------------------------------------------------------------------------- running over processes
_WORKER: dict[str, Any] = {}


def _worker_episode(args: tuple[int, int]) -> dict[str, Any]:
    episode, episode_seed = args
    return asdict(run_episode(_WORKER["job"], episode, _WORKER["planner"], episode_seed))


def _default_signals() -> None:
    """Pool workers die on SIGTERM (``Pool.terminate``) even when the parent installed handlers.

    A forked worker inherits the parent's Python signal handlers; a process that ran a node (its
    SIGTERM handler only requests shutdown) would otherwise leave workers that survive terminate()
    and a pool that never exits.
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_job(job: Job, episodes: int, jobs: int = 0, episode_seed: int = EPISODE_SEED,
            progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """All episodes of one cell, spread over ``jobs`` processes (0: one per CPU)."""
    planner = None
    warm_cpu = 0.0
    if job.policy == "pomcp":
        assert job.config is not None
        planner = make_search(job.model, job.config)
        t0 = time.process_time()
        planner.search(job.config.warmup)
        warm_cpu = time.process_time() - t0
    n_proc = jobs or os.cpu_count() or 1
    n_proc = max(1, min(n_proc, episodes))
    results: list[dict[str, Any]] = []
    args = [(i, episode_seed) for i in range(episodes)]
    if n_proc == 1 or "fork" not in multiprocessing.get_all_start_methods():
        _WORKER.update(job=job, planner=planner)
        for a in args:
            results.append(_worker_episode(a))
            if progress:
                progress(1)
    else:
        _WORKER.update(job=job, planner=planner)  # inherited by the forked workers
        ctx = multiprocessing.get_context("fork")
        with ctx.Pool(n_proc, initializer=_default_signals) as pool:
            for res in pool.imap_unordered(_worker_episode, args):
                results.append(res)
                if progress:
                    progress(1)
    results.sort(key=lambda r: r["episode"])
    return summarize(job, results, warm_cpu)


def summarize(job: Job, results: list[dict[str, Any]], warm_cpu: float = 0.0) -> dict[str, Any]:
    rets = np.array([r["ret"] for r in results], dtype=float)
    n = len(rets)
    cpu = [c for r in results for c in r["decision_cpu_s"]]
    calls = [r["simulator_calls"] / max(r["steps"], 1) for r in results]
    out = {
        "task": job.task, "policy": job.policy, "label": job.label, "faithful": job.faithful,
        "episodes": n, "mean": float(rets.mean()) if n else math.nan,
        "std": float(rets.std(ddof=1)) if n > 1 else 0.0,
        "sem": float(rets.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0,
        "median": float(np.median(rets)) if n else math.nan,
        "min": float(rets.min()) if n else math.nan, "max": float(rets.max()) if n else math.nan,
        "mean_steps": float(np.mean([r["steps"] for r in results])) if n else math.nan,
        "reached_final": float(np.mean([r["reached_final"] for r in results])) if n else math.nan,
        "errors": sum(1 for r in results if r["error"]),
        "decision_cpu_ms_mean": 1000 * float(np.mean(cpu)) if cpu else None,
        "decision_cpu_ms_p90": 1000 * float(np.percentile(cpu, 90)) if cpu else None,
        "simulator_calls_per_step": float(np.mean(calls)) if calls else None,
        "warmup_cpu_s": warm_cpu,
        "model": job.model.describe()["params"],
        "planner": job.config.to_dict() if job.config else None,
        "returns": [r["ret"] for r in results],
        "episodes_detail": results,
    }
    return out


# ------------------------------------------------------------------------------------- the jobs
def planner_config(faithful: bool, **overrides: Any) -> PlannerConfig:
    """Evaluation planner settings: the original's (faithful) or the improved default."""
    clean = {k: v for k, v in overrides.items() if v is not None}
    if faithful:
        return PlannerConfig.original(**clean)
    return PlannerConfig(**clean)


def multitask_jobs(faithful: bool, config: PlannerConfig, tasks: Sequence[str | HTM] = MULTITASK_TASKS,
                   policies: Sequence[str] = MULTITASK_POLICIES, max_steps: int = 200) -> list[Job]:
    """The multitask cells: each task (a shipped name or the user's :class:`HTM`) x each policy."""
    out = []
    for task in tasks:
        htm = task if isinstance(task, HTM) else load_task(task)
        model = SupportivePOMDP(htm, multitask_params(htm.name), faithful=faithful)
        for pol in policies:
            out.append(Job(htm.name, pol, model, max_steps, config if pol == "pomcp" else None, faithful,
                           label=f"{htm.name}/{pol}"))
    return out


def preference_jobs(faithful: bool, config: PlannerConfig, p_values: Sequence[float] = P_PREFERENCE,
                    policies: Sequence[str] = PREFERENCE_POLICIES, max_steps: int = 15,
                    task: HTM | None = None) -> list[Job]:
    """The preference cells: each p_H x each policy, on the single-subtask task (or ``task``)."""
    out = []
    task = task or load_task("preference")
    for p in p_values:
        model = SupportivePOMDP(task, preference_params(p), faithful=faithful)
        for pol in policies:
            out.append(Job(f"preference p_H={p:.2f}", pol, model, max_steps,
                           config if pol == "pomcp" else None, faithful, label=f"{p:.2f}/{pol}"))
    return out


def live_jobs(faithful: bool, config: PlannerConfig, params: SupportiveParams | None = None,
              max_steps: int = 150, task: HTM | None = None) -> list[Job]:
    """The live task in the paper's two conditions: A (the human wants holds) and B (does not).

    The model is the one the supportive controller plans with: the paper's experiment
    (:func:`experiment_params`) in default mode, the original script's (:func:`live_params`) in
    faithful mode. The world keeps the human's preference fixed (the model lets it drift).
    ``task`` replaces the live task by the user's own HTM, with the same model parameters.
    """
    params = params or (live_params() if faithful else experiment_params())
    task = task or load_task("live")
    model = SupportivePOMDP(task, params, faithful=faithful)
    world = SupportivePOMDP(task, params.with_(p_change_preference=0.0), faithful=faithful)
    return [Job(task.name, "pomcp", model, max_steps, config, faithful, world, 1, "A (hold)"),
            Job(task.name, "pomcp", model, max_steps, config, faithful, world, 0, "B (no-hold)")]


# ---------------------------------------------------------------------------------- presenting
def history_table(result: EpisodeResult | dict[str, Any], title: str = "") -> str:
    """The paper's history table: action, observation, p_H estimate, one row per step."""
    r = result if isinstance(result, dict) else asdict(result)
    rows = [f"{'action':<20} {'obs':<10} {'p_H':>5}"]
    for a, o, p in zip(r["actions"], r["observations"], r["p_preference"] or [math.nan] * len(r["actions"]),
                       strict=False):
        rows.append(f"{a:<20} {o:<10} {p:5.2f}")
    head = f"{title}\n" if title else ""
    return head + "\n".join(rows) + f"\nreturn {r['ret']:.0f} in {r['steps']} steps\n"


def results_table(cells: list[dict[str, Any]]) -> str:
    rows = [f"{'cell':<30} {'n':>4} {'mean':>9} {'sem':>6} {'median':>7} {'steps':>6} {'final':>6} "
            f"{'ms/dec':>7} {'calls/step':>10}"]
    for c in cells:
        ms = f"{c['decision_cpu_ms_mean']:.1f}" if c["decision_cpu_ms_mean"] is not None else "-"
        calls = f"{c['simulator_calls_per_step']:.0f}" if c["simulator_calls_per_step"] is not None else "-"
        rows.append(f"{c['task'] + '/' + c['policy']:<30} {c['episodes']:>4} {c['mean']:>9.2f} "
                    f"{c['sem']:>6.2f} {c['median']:>7.1f} {c['mean_steps']:>6.1f} "
                    f"{100 * c['reached_final']:>5.0f}% {ms:>7} {calls:>10}")
    return "\n".join(rows)


def plot_multitask(cells: list[dict[str, Any]], path: Path, exclude_repeat: bool = True) -> None:
    """Box plots of returns per policy, one panel per task (the paper's first figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(c["task"] for c in cells))
    fig, axes = plt.subplots(1, len(tasks), figsize=(4 * len(tasks), 4), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        mine = [c for c in cells if c["task"] == task
                and not (exclude_repeat and c["policy"] == "repeat" and task != "sequence")]
        ax.boxplot([c["returns"] for c in mine])
        ax.set_xticks(range(1, len(mine) + 1), [c["policy"] for c in mine])
        ax.set_title(task)
        ax.set_ylabel("return")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_preference(cells: list[dict[str, Any]], path: Path) -> None:
    """Mean return and standard deviation against p_H per policy (the paper's second figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"pomcp": "tab:red", "always-hold": "tab:green", "never-hold": "tab:blue"}
    fig, ax = plt.subplots(figsize=(6, 4))
    for pol in dict.fromkeys(c["policy"] for c in cells):
        mine = [c for c in cells if c["policy"] == pol]
        xs = [float(c["task"].split("=")[1]) for c in mine]
        ax.errorbar(xs, [c["mean"] for c in mine], yerr=[c["std"] for c in mine], label=pol,
                    color=colours.get(pol), capsize=2, marker="o", markersize=3)
    ax.set_xlabel("$p_H$")
    ax.set_ylabel("return")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_json(path: Path, doc: Any) -> None:
    path.write_text(json.dumps(doc, indent=1) + "\n")


def progress_bar(total: int, desc: str):
    """A tqdm bar on stderr when it is a terminal, else a silent counter."""
    return tqdm(total=total, desc=desc, file=sys.stderr, disable=not sys.stderr.isatty(), leave=False)
