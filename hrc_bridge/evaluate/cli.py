"""``hrc-bridge evaluate multitask|preference|live``: the paper's offline evaluation.

* ``multitask`` - the three task structures (sequence, uniform, alternative) with POMCP and the
  scripted repeat / random-hold policies: a results table, ``multitask.json`` and a box plot
  ``multitask.png`` (the paper's first figure).
* ``preference`` - the single assemble-leg task at 21 values of p_H with POMCP, always-hold and
  never-hold: ``preference.json`` and ``preference.png`` (mean and spread against p_H).
* ``live`` - one episode of the live task in condition A (the human wants holds) and B (does not):
  the paper's history table (action, observation, p_H estimate) for each, and ``live.json``.
* ``session`` - the live experiment in simulation (robot process, detectors, builder, planner or a
  baseline robot): seeds x policies x conditions, a Table I with 95 % CIs, ``session.json`` and
  ``session.png`` (:mod:`hrc_bridge.evaluate.session`).

``--faithful`` runs the original's model and POMCP semantics and settings; the default is the
improved planner. Episodes are seeded (``--seed``, ``--episode-seed``) and spread over processes
(``--jobs``); a progress bar is shown on stderr when it is a terminal. ``--task FILE.json`` runs
an experiment on your own task (an HTM JSON file in the bundled tasks' format) instead of the
shipped one(s).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.evaluate import cluster, session
from hrc_bridge.planner import evaluation as ev
from hrc_bridge.planner.htm import HTM, load_task


@dataclass(frozen=True)
class Verb:
    """One ``evaluate`` verb: its help line, the options it adds, and what runs it.

    Attributes:
        help: the one-line help shown by ``hrc-bridge evaluate --help``.
        add_arguments: adds the verb's options to its subparser.
        run: runs the parsed arguments; returns the exit code. It raises ``ValueError``,
            ``HrcBridgeError`` or ``OSError`` for bad input, which :func:`main` prints as one line.
    """

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def _paper_arguments(p: argparse.ArgumentParser) -> None:
    """The options the paper's experiments (multitask, preference, live) share."""
    p.add_argument("--episodes", type=int, default=None,
                   help="episodes per cell (default 100; live: 1 per condition)")
    p.add_argument("--iterations", type=int, default=None, help="POMCP simulations per decision")
    p.add_argument("--particles", type=int, default=None, help="particles per belief")
    p.add_argument("--exploration", type=float, default=None, help="UCB exploration constant c")
    p.add_argument("--horizon", type=int, default=None,
                   help="search horizon (default mode: 100 transitions; faithful: 20 transitions, "
                   "live faithful: 3 subtasks)")
    p.add_argument("--warmup", type=int, default=None, help="simulations at the root before the episodes")
    p.add_argument("--faithful", action="store_true", help="the original model and POMCP semantics")
    p.add_argument("--seed", type=int, default=1, help="planner seed (default 1, as the spec)")
    p.add_argument("--episode-seed", type=int, default=ev.EPISODE_SEED,
                   help=f"world seed of episode 0 (episode i uses this + i; default {ev.EPISODE_SEED})")
    p.add_argument("--jobs", type=int, default=0, help="worker processes (default: one per CPU)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the episodes on this Dask scheduler (tcp://host:port) instead")
    p.add_argument("--tasks", default=None, help="multitask: comma-separated subset of tasks")
    p.add_argument("--task", type=Path, default=None, metavar="FILE.json",
                   help="your own task instead of the shipped ones: an HTM JSON file in the format of "
                   "the bundled tasks (hrc_bridge/planner/tasks/*.json)")
    p.add_argument("--policies", default=None, help="comma-separated subset of policies")
    p.add_argument("--p-values", default=None, help="preference: comma-separated p_H values")
    p.add_argument("--out", type=Path, default=Path("evaluation"), help="output folder (JSON, PNG)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG plot")


def _csv(text: str | None, allowed: list[str] | None, what: str) -> list[str] | None:
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    if allowed is not None:
        bad = [t for t in items if t not in allowed]
        if bad:
            raise ValueError(f"unknown {what}: {', '.join(bad)} (choose from {', '.join(allowed)})")
    return items


def _run_paper(args: argparse.Namespace) -> int:
    """Run one of the paper's experiments (``args.experiment``) and write its JSON and plot."""
    for name in ("episodes", "iterations", "particles", "horizon"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise ValueError(f"--{name} must be at least 1")
    overrides: dict[str, Any] = dict(iterations=args.iterations, n_particles=args.particles,
                                     exploration=args.exploration, horizon=args.horizon,
                                     warmup=args.warmup, seed=args.seed)
    config = ev.planner_config(args.faithful, **overrides)
    args.out.mkdir(parents=True, exist_ok=True)
    mode = "faithful" if args.faithful else "default"
    task = load_task(str(args.task)) if args.task is not None else None
    if task is not None and args.tasks is not None:
        raise ValueError("--task and --tasks exclude each other")
    if args.experiment == "multitask":
        tasks: list[str | HTM] = ([task] if task is not None else
                                  list(_csv(args.tasks, ev.MULTITASK_TASKS, "task") or ev.MULTITASK_TASKS))
        pols = _csv(args.policies, ev.MULTITASK_POLICIES, "policy") or ev.MULTITASK_POLICIES
        jobs = ev.multitask_jobs(args.faithful, config, tasks, pols)
    elif args.experiment == "preference":
        pols = _csv(args.policies, ev.PREFERENCE_POLICIES, "policy") or ev.PREFERENCE_POLICIES
        pv = ([float(x) for x in _csv(args.p_values, None, "p_H") or []] or ev.P_PREFERENCE)
        if any(not 0 <= p <= 1 for p in pv):
            raise ValueError("--p-values must be probabilities in [0, 1]")
        jobs = ev.preference_jobs(args.faithful, config, pv, pols, task=task)
    else:
        jobs = ev.live_jobs(args.faithful, ev.PlannerConfig.live(
            faithful=args.faithful, **{k: v for k, v in overrides.items() if v is not None}), task=task)
    episodes = args.episodes or (1 if args.experiment == "live" else 100)
    cells = []
    bar = ev.progress_bar(episodes * len(jobs), f"{args.experiment} ({mode})")
    client = cluster.connect(args.scheduler) if args.scheduler else None
    with bar:
        for job in jobs:
            bar.set_postfix_str(job.label)
            if client is not None:
                cells.append(cluster.run_job(client, job, episodes, args.episode_seed, bar.update))
            else:
                cells.append(ev.run_job(job, episodes, args.jobs, args.episode_seed, bar.update))
    if client is not None:
        client.close()
    doc = {"experiment": args.experiment, "mode": mode, "episodes": episodes,
           "planner": config.to_dict(), "cells": cells}
    path = args.out / f"{args.experiment}{'-faithful' if args.faithful else ''}.json"
    ev.write_json(path, doc)
    if args.experiment == "live":
        for cell in cells:
            for ep in cell["episodes_detail"]:
                print(ev.history_table(ep, f"Condition {cell['label']} (episode {ep['episode']})"))
    print(ev.results_table(cells))
    if not args.no_plot and args.experiment != "live":
        png = path.with_suffix(".png")
        (ev.plot_multitask if args.experiment == "multitask" else ev.plot_preference)(cells, png)
        print(f"plot: {png}")
    print(f"results: {path}")
    return 0


# verb -> how it runs; a new verb is one entry here (its module adds its options and its runner)
VERBS: dict[str, Verb] = {
    "multitask": Verb("the three task structures with POMCP and the scripted policies (box plot)",
                      _paper_arguments, _run_paper),
    "preference": Verb("the assemble-leg task at 21 values of p_H (mean and spread plot)",
                       _paper_arguments, _run_paper),
    "live": Verb("one episode of the live task in conditions A and B (history tables)",
                 _paper_arguments, _run_paper),
    "session": Verb("live sessions in simulation: seeds x policies x conditions (Table I with CIs)",
                    session.add_arguments, session.main_args),
}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hrc-bridge evaluate", description=__doc__.replace("``", ""),
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="options of a verb: hrc-bridge evaluate VERB --help")
    sub = p.add_subparsers(dest="experiment", metavar="{" + ",".join(VERBS) + "}", required=True)
    for name, verb in VERBS.items():
        verb.add_arguments(sub.add_parser(name, help=verb.help, description=verb.help))
    return p


def main(argv: list[str]) -> int:
    """Run ``hrc-bridge evaluate VERB ...``; bad input gives one line on stderr and exit code 1."""
    args = _parser().parse_args(argv)
    try:
        return VERBS[args.experiment].run(args)
    except (ValueError, HrcBridgeError, OSError) as exc:
        print(f"hrc-bridge evaluate: error: {exc}", file=sys.stderr)
        return 1
