"""``hrc-bridge evaluate session``: the live experiment as an evaluation.

Runs N seeds x policies x conditions A/B of the simulated session (``launch_scripts/
supportive.launch`` through :func:`hrc_bridge.demo.run_condition`: the robot process, the camera
detectors, the builder and the planner or a baseline, each session on a loopback graph of its own
with its own port), several at a time (``--jobs``) or on a Dask cluster (``--scheduler``).

Policies: ``pomcp`` (the supportive planner), ``scripted`` (brings everything in order, never
holds), ``always-hold`` and ``no-help`` (:mod:`hrc_bridge.evaluate.policies`). Per cell: her
completion time, robot actions, her fetch and idle time, time lost to unwanted holds, holds
refused, each as a mean with a 95 % confidence interval (Student's t over the seeds). Output:
``session.json`` (every session and the cells), ``session.png`` (completion time per cell) and a
table laid out like the paper's Table I with the paper's figures beside ours.

A session is a pure function of (policy, condition, seed, human model): the planner decides with a
fixed budget and everything is seeded, so a cluster run gives the same figures as a local one.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from hrc_bridge.demo import PAPER, ConditionResult, read_back, run_condition
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.evaluate.cluster import connect
from hrc_bridge.evaluate.policies import POLICIES

__all__ = ["METRICS", "SessionJob", "add_arguments", "cells", "run", "run_session", "summary_table"]

ALL_POLICIES = ("pomcp", *POLICIES)
CONDITIONS = ("A", "B")
#: per-session figures summarised per cell (key, label)
METRICS = (
    ("completion_time", "her completion time [s]"),
    ("robot_actions", "robot actions"),
    ("fetch_time", "her fetch time [s]"),
    ("idle_time", "her idle time [s]"),
    ("hold_lost", "lost to unwanted holds [s]"),
    ("holds_refused", "holds refused"),
    ("holds", "robot holds"),
    ("session_time", "session (planner) time [s]"),
)


#: the recorder keeps only what the figures are read from (decisions, configuration, her state):
#: the robot's joint states, TF and the rest would cost the session's cores
RECORD_ONLY = "^(?!/supportive_controller/|/builder/state)"


#: a session folder's wall time (JSON), written when the session ends
WALL_FILE = "wall.json"


class SessionEvaluationError(HrcBridgeError):
    """Bad arguments of ``evaluate session`` (one line)."""


@dataclass(frozen=True)
class SessionJob:
    """One session: which robot, which builder, which seed, and where it writes its bag and logs."""

    policy: str
    condition: str
    seed: int
    out_dir: str
    builder_args: str = ""
    timeout: float = 1800.0

    @property
    def label(self) -> str:
        return f"{self.policy}/{self.condition}/seed{self.seed}"


def run_session(job: SessionJob) -> dict[str, Any]:
    """Run one session (a launch subprocess on its own graph) and return its figures (JSON-able)."""
    out = Path(job.out_dir) / f"{job.policy}_{job.condition}_{job.seed}"
    extra = {"record_exclude": RECORD_ONLY}
    if job.builder_args:
        extra["builder_args"] = job.builder_args
    start = time.monotonic()
    r: ConditionResult = run_condition(
        job.condition, job.seed, out, timeout=job.timeout, show=False, extra_args=extra, policy=job.policy
    )
    result = figures(job, r, time.monotonic() - start)
    # its wall time, which the bag does not hold, for --from-sessions on a run that was stopped
    (out / WALL_FILE).write_text(json.dumps({"wall_time": result["wall_time"]}))
    return result


def read_session(folder: Path) -> dict[str, Any]:
    """The figures of a finished session from its folder (``--keep-bags``: ``POLICY_COND_SEED/``
    holding ``session_COND.bag`` and its timer log), read back as a live run reads them."""
    policy, condition, seed = folder.name.rsplit("_", 2)
    r = ConditionResult(condition, int(seed), str(folder / f"session_{condition}.bag"), 0, "read back", 0.0)
    r.policy = policy
    read_back(r, folder / f"timer-demo_{condition}.json")
    r.exit_code = 0 if r.decisions else 1
    wall = folder / WALL_FILE
    seconds = float(json.loads(wall.read_text())["wall_time"]) if wall.is_file() else 0.0
    return figures(SessionJob(policy, condition, int(seed), str(folder.parent)), r, seconds)


def figures(job: SessionJob, r: ConditionResult, wall: float) -> dict[str, Any]:
    """One session's figures (JSON-able): hers from /builder/state, the robot's from its decisions."""
    h = r.human
    holds = [d for d in r.decisions if d["action"].startswith("hold")]
    return {
        **asdict(job),
        "ok": r.exit_code == 0 and bool(h.get("completion_time")),
        "exit": r.exit_reason,
        "completion_time": h.get("completion_time", 0.0),
        "session_time": r.completion_time,
        "robot_actions": r.robot_actions,
        "fetch_time": h.get("fetch_time", 0.0),
        "idle_time": h.get("idle_time", 0.0),
        "hold_lost": h.get("hold_lost", 0.0),
        "hold_saved": h.get("hold_saved", 0.0),
        "clutter_time": h.get("clutter_time", 0.0),
        "holds_refused": h.get("holds_refused", 0),
        "holds": len(holds),
        "brought": h.get("brought", []),
        "fetched": h.get("fetched", []),
        "helpfulness": r.helpfulness,
        "checks": r.checks,
        "actions": [f"{d['action']}:{d['observation']}" for d in r.decisions],
        "wall_time": wall,
        "sim_per_wall": r.completion_time / wall if wall else 0.0,
        "bag": r.bag,
    }


# statistics ---------------------------------------------------------------------------------------

#: two-sided 95 % Student t quantiles by degrees of freedom (beyond 30: the normal's 1.96)
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
        10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110,
        18: 2.101, 19: 2.093, 20: 2.086, 25: 2.060, 30: 2.042}


def mean_ci(values: Sequence[float]) -> tuple[float, float]:
    """Mean and the half-width of its 95 % confidence interval (0 for fewer than two values)."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan
    mean = sum(values) / n
    if n < 2:
        return mean, 0.0
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    df = n - 1
    t = _T95.get(df) or (_T95[max(k for k in _T95 if k <= df)] if df <= 30 else 1.96)
    return mean, t * sd / math.sqrt(n)


def cells(sessions: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (policy, condition): every metric's mean and 95 % CI over the sessions that finished."""
    out = []
    for policy in ALL_POLICIES:
        for condition in CONDITIONS:
            group = [s for s in sessions if s["policy"] == policy and s["condition"] == condition]
            if not group:
                continue
            done = [s for s in group if s["ok"]]
            cell: dict[str, Any] = {"policy": policy, "condition": condition, "sessions": len(group),
                                    "finished": len(done)}
            for key, _ in METRICS:
                mean, ci = mean_ci([float(s[key]) for s in done])
                cell[key] = {"mean": mean, "ci95": ci}
            out.append(cell)
    return out


def summary_table(cell_list: Sequence[dict[str, Any]]) -> str:
    """The paper's Table I layout (conditions as columns), one block per policy, paper beside POMCP."""
    lines = []
    for policy in ALL_POLICIES:
        row = {c["condition"]: c for c in cell_list if c["policy"] == policy}
        if not row:
            continue
        conds = [c for c in CONDITIONS if c in row]
        lines.append(f"{policy:<30}" + "".join(f"{'Condition ' + c:>30}" for c in conds))
        for key, label in METRICS:
            cells_text = []
            for c in conds:
                m = row[c][key]
                text = f"{m['mean']:.1f} +- {m['ci95']:.1f}" if not math.isnan(m["mean"]) else "-"
                if policy == "pomcp" and key == "completion_time":
                    text += f" (paper {PAPER[c]['time']:.0f})"
                elif policy == "pomcp" and key == "robot_actions":
                    text += f" (paper {PAPER[c]['actions']})"
                cells_text.append(f"{text:>30}")
            lines.append(f"  {label:<28}" + "".join(cells_text))
        lines.append(f"  {'sessions finished':<28}" + "".join(
            f"{str(row[c]['finished']) + '/' + str(row[c]['sessions']):>30}" for c in conds))
        lines.append("")
    pomcp = {c["condition"]: c["completion_time"]["mean"] for c in cell_list if c["policy"] == "pomcp"}
    if "A" in pomcp and "B" in pomcp and pomcp["B"]:
        gain = 100.0 * (pomcp["B"] - pomcp["A"]) / pomcp["B"]
        lines.append(f"pomcp: Condition A {gain:.1f} % faster than B (paper 13.2 %)")
    return "\n".join(lines).rstrip()


#: per condition, the baseline that is an oracle for it: it does what that condition's builder
#: wants from the first subtask on (holds in A, never a hold in B), with nothing to learn
ORACLE = {"A": "always-hold", "B": "scripted"}
#: what the gap to the oracle is made of, per condition: (label, figure of one session pair)
_GAP_PARTS: dict[str, tuple[tuple[str, Callable[[dict[str, Any], dict[str, Any]], float]], ...]] = {
    "A": (("her work saved by holds: oracle - pomcp [s]", lambda p, o: o["hold_saved"] - p["hold_saved"]),
          ("her fetch time: pomcp - oracle [s]", lambda p, o: p["fetch_time"] - o["fetch_time"]),
          ("her idle time: pomcp - oracle [s]", lambda p, o: p["idle_time"] - o["idle_time"])),
    "B": (("lost to unwanted holds (pomcp) [s]", lambda p, o: p["hold_lost"] - o["hold_lost"]),
          ("her fetch time: pomcp - oracle [s]", lambda p, o: p["fetch_time"] - o["fetch_time"]),
          ("her idle time: pomcp - oracle [s]", lambda p, o: p["idle_time"] - o["idle_time"])),
}


def oracle_gaps(sessions: Sequence[dict[str, Any]]) -> str:
    """POMCP's completion time minus its condition's oracle's (``ORACLE``), paired by seed, with
    95 % CIs, and what the difference is made of (her time saved by holds, fetching, idle, lost
    to unwanted holds): the cost of learning the preference, against a policy that knows it."""
    lines = []
    for condition, oracle in ORACLE.items():
        ok = {(s["policy"], s["seed"]): s for s in sessions if s["condition"] == condition and s["ok"]}
        pairs = [(ok[("pomcp", seed)], ok[(oracle, seed)]) for pol, seed in ok
                 if pol == "pomcp" and (oracle, seed) in ok]
        if not pairs:
            continue
        gap, ci = mean_ci([p["completion_time"] - o["completion_time"] for p, o in pairs])
        lines.append(f"Condition {condition}: pomcp - {oracle} (the oracle for {condition}), paired over "
                     f"{len(pairs)} seeds: completion {gap:+.1f} +- {ci:.1f} s")
        rest = [p["completion_time"] - o["completion_time"] for p, o in pairs]
        for label, part in _GAP_PARTS[condition]:
            values = [part(p, o) for p, o in pairs]
            rest = [r - v for r, v in zip(rest, values, strict=True)]
            m, c = mean_ci(values)
            lines.append(f"  {label:<46} {m:+8.1f} +- {c:.1f}")
        m, c = mean_ci(rest)
        lines.append(f"  {'the rest (her work jitter, clutter) [s]':<46} {m:+8.1f} +- {c:.1f}")
    return "\n".join(lines)


def speed_line(sessions: Sequence[dict[str, Any]]) -> str:
    """The sessions' speed: sim seconds of her session per wall second, and wall s per session."""
    done = [s for s in sessions if s["wall_time"] > 0]
    if not done:
        return ""
    speed, sci = mean_ci([s["sim_per_wall"] for s in done])
    wall, wci = mean_ci([s["wall_time"] for s in done])
    sim, _ = mean_ci([s["session_time"] for s in done])
    return (f"speed per session: {speed:.1f} +- {sci:.1f} sim s per wall s ({sim:.0f} sim s in "
            f"{wall:.1f} +- {wci:.1f} wall s, start-up and shutdown included)")


def plot(cell_list: Sequence[dict[str, Any]], path: Path) -> None:
    """Bar chart: her completion time per policy and condition with 95 % CIs, the paper's as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4), dpi=100)
    width = 0.38
    for j, condition in enumerate(CONDITIONS):
        xs, ys, es = [], [], []
        for i, policy in enumerate(ALL_POLICIES):
            for c in cell_list:
                if c["policy"] == policy and c["condition"] == condition:
                    xs.append(i + (j - 0.5) * width)
                    ys.append(c["completion_time"]["mean"])
                    es.append(c["completion_time"]["ci95"])
        ax.bar(xs, ys, width, yerr=es, capsize=3, label=f"Condition {condition}")
        ax.axhline(PAPER[condition]["time"], ls="--", lw=0.8, color=f"C{j}",
                   label=f"paper, Condition {condition}")
    ax.set_xticks(range(len(ALL_POLICIES)), ALL_POLICIES)
    ax.set_ylabel("her completion time [sim s]")
    ax.set_title("Live sessions: completion time per policy (mean, 95 % CI)")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# running ------------------------------------------------------------------------------------------


def run(
    jobs: Sequence[SessionJob],
    parallel: int = 2,
    scheduler: str | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the sessions: ``parallel`` at a time here, or on the Dask cluster at ``scheduler``.

    Results come back in the order of ``jobs`` either way."""
    if scheduler:
        from dask.distributed import as_completed

        with connect(scheduler) as client:
            futures = client.map(run_session, list(jobs), pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            results: list[dict[str, Any] | None] = [None] * len(futures)
            for future in as_completed(futures):
                results[index[future.key]] = future.result()
                if progress:
                    progress(results[index[future.key]])  # type: ignore[arg-type]
        return [r for r in results if r is not None]
    with ThreadPoolExecutor(max_workers=max(1, parallel)) as pool:
        futures = [pool.submit(run_session, job) for job in jobs]
        out = []
        for future in futures:
            out.append(future.result())
            if progress:
                progress(out[-1])
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``evaluate session``."""
    p.add_argument("--seeds", type=int, default=3, help="seeds per cell (seed 0..N-1; default 3)")
    p.add_argument("--policies", default=",".join(ALL_POLICIES),
                   help=f"comma-separated subset of {', '.join(ALL_POLICIES)}")
    p.add_argument("--conditions", default="A,B", help="comma-separated subset of A,B")
    p.add_argument("--jobs", type=int, default=2, help="sessions at a time (local runs; default 2)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the sessions on this Dask scheduler (tcp://host:port) instead")
    p.add_argument("--builder-args", default="", help="human model flags for every builder, "
                   "as --builder-args='--hold-saving 0.3' (see hrc-bridge builder --help)")
    p.add_argument("--timeout", type=float, default=1800.0, help="wall seconds allowed per session")
    p.add_argument("--out", type=Path, default=Path("evaluation"), help="output folder (JSON, PNG)")
    p.add_argument("--keep-bags", action="store_true", help="keep each session's bag and logs in --out")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG plot")
    p.add_argument("--from-sessions", type=Path, default=None, metavar="DIR",
                   help="run nothing: tabulate the finished sessions kept in DIR (--keep-bags's "
                   "OUT/sessions), e.g. of a run that was stopped")


def _csv(text: str, allowed: Sequence[str], what: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in items if t not in allowed]
    if bad or not items:
        raise SessionEvaluationError(f"unknown {what}: {', '.join(bad) or '(none)'} "
                                     f"(choose from {', '.join(allowed)})")
    return items


def main_args(args: argparse.Namespace) -> int:
    """Run ``evaluate session`` from parsed arguments; writes session.json and session.png."""
    if args.seeds < 1:
        raise SessionEvaluationError("--seeds must be at least 1")
    if args.jobs < 1:
        raise SessionEvaluationError("--jobs must be at least 1")
    policies = _csv(args.policies, ALL_POLICIES, "policy")
    conditions = _csv(args.conditions, CONDITIONS, "condition")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.from_sessions is not None:
        if not args.from_sessions.is_dir():
            raise SessionEvaluationError(f"{args.from_sessions}: no such folder")
        folders = sorted(f for f in args.from_sessions.iterdir()
                         if f.is_dir() and (f / f"session_{f.name.rsplit('_', 2)[-2]}.bag").is_file())
        return _report(args, [read_session(f) for f in folders], policies, conditions, 0.0)
    work = Path(args.out) / "sessions" if args.keep_bags else Path(tempfile.mkdtemp(prefix="hrc-eval-"))
    jobs = [SessionJob(p, c, s, str(work), args.builder_args, args.timeout)
            for s in range(args.seeds) for p in policies for c in conditions]
    start = time.monotonic()

    def progress(s: dict[str, Any]) -> None:
        print(f"  {s['policy']}/{s['condition']}/seed {s['seed']}: {s['exit']}, her completion "
              f"{s['completion_time']:.0f} s, {s['robot_actions']} robot actions, "
              f"wall {s['wall_time']:.0f} s ({s['sim_per_wall']:.1f}x)", flush=True)

    where = f"on {args.scheduler}" if args.scheduler else f"{args.jobs} at a time"
    print(f"evaluate session: {len(jobs)} sessions ({args.seeds} seeds x {len(policies)} policies x "
          f"{len(conditions)} conditions), {where}", flush=True)
    sessions = run(jobs, args.jobs, args.scheduler, progress)
    return _report(args, sessions, policies, conditions, time.monotonic() - start)


def _report(args: argparse.Namespace, sessions: list[dict[str, Any]], policies: list[str],
            conditions: list[str], wall: float) -> int:
    """Write session.json and the plot, print the table; 0 if every session finished."""
    cell_list = cells(sessions)
    doc = {"seeds": args.seeds, "policies": policies, "conditions": conditions,
           "builder_args": args.builder_args, "wall_time": wall, "load_average": os.getloadavg(),
           "paper": PAPER,
           "cells": cell_list, "sessions": sessions}
    path = args.out / "session.json"
    path.write_text(json.dumps(doc, indent=1))
    print(summary_table(cell_list))
    gaps = oracle_gaps(sessions)
    if gaps:
        print(gaps)
    load = os.getloadavg()
    print(speed_line(sessions))
    run = (f"wall time {wall:.0f} s for {len(sessions)} sessions" if wall else
           f"{len(sessions)} sessions read back (the run's own wall time is not kept)")
    print(f"{run} (load average {load[0]:.1f} / {load[2]:.1f} over 1 / 15 min, {os.cpu_count()} cores)")
    if not args.no_plot:
        plot(cell_list, args.out / "session.png")
        print(f"plot: {args.out / 'session.png'}")
    print(f"results: {path}")
    return 0 if all(s["ok"] for s in sessions) else 1
