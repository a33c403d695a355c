"""``hrc-bridge demo``: the paper's live experiment, Conditions A and B, in simulation.

Runs ``launch_scripts/supportive.launch`` (robot process with a pybullet Baxter, ArUco and HSV
detectors, the simulated builder, the planner and a recorder) once per condition, each on a
loopback graph of its own (a free port: no router, no ROS, nothing else on the machine disturbed).
Condition A's builder wants the robot to hold; Condition B's does not and presses the lower cuff
(the paper's error signal) when it holds. While a session runs, each decision is shown as it comes;
afterwards the demo prints the paper's history table (action, observation, p_H) per condition and
the results table (completion time in sim time, number of robot actions) beside the paper's
(649 s / 21 actions in A, 747 s / 14 in B), checks the outcome the paper reports, and writes the two
session bags to ``sessions/`` and a PNG of p_H over time.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO, Any

from hrc_bridge.bag import Bag
from hrc_bridge.launch import LaunchError, load_launch
from hrc_bridge.resources import launch_dir
from hrc_bridge.session.recording import SessionError, load_session

__all__ = ["ConditionResult", "main", "read_back", "run_condition"]

PAPER = {"A": {"time": 649.0, "actions": 21}, "B": {"time": 747.0, "actions": 14}}
SIMULATED = (
    "simulated here: the Baxter robot and its hand cameras (pybullet), the camera detectors running on "
    "rendered images, the human builder (seeded; her hold preference set by the condition), speech "
    "(text on /svox_tts/speech_output and /speech_to_text/transcript, no audio)"
)
STEP_LINE = re.compile(r"^\[supportive_controller\] (step \d+: .*)$")
TOOLS = ("screws", "screwdriver", "joints")
#: what she needs over the task: the parts and the tools
NEEDED = ("table_top", "leg_1", "leg_2", "leg_3", "leg_4", "screwdriver", "screws_box", "brackets_box")


@dataclass
class ConditionResult:
    """One condition's session, read back from its bag and its timer log."""

    condition: str
    seed: int
    bag: str
    exit_code: int
    exit_reason: str
    wall_time: float
    decisions: list[dict[str, Any]] = field(default_factory=list)
    completion_time: float = 0.0  # sim seconds from start to the planner's stop
    robot_actions: int = 0
    final_p_h: float = 0.0
    checks: dict[str, bool] = field(default_factory=dict)
    helpfulness: dict[str, bool] = field(default_factory=dict)  # what the robot did for her
    builder: dict[str, Any] = field(default_factory=dict)  # the builder's last /builder/state
    human: dict[str, Any] = field(default_factory=dict)  # who did what, her times (human_figures)
    problems: list[str] = field(default_factory=list)
    policy: str = "pomcp"

    @property
    def ok(self) -> bool:
        return self.exit_code == 0 and all(self.checks.values())

    step_walls: list[float] = field(default_factory=list)

    @property
    def sim_speed(self) -> float:
        """Sim time over wall time of the whole run, process start-up and shutdown included."""
        return self.completion_time / self.wall_time if self.wall_time else 0.0

    @property
    def session_speed(self) -> float:
        """Sim time over wall time from the first decision to the last (the session proper)."""
        if len(self.decisions) < 2 or len(self.step_walls) < 2:
            return 0.0
        wall = self.step_walls[-1] - self.step_walls[0]
        return (self.decisions[-1]["end"] - self.decisions[0]["end"]) / wall if wall > 0 else 0.0


class _Progress(io.TextIOBase):
    """The launcher's output sink: keeps everything in a log, shows the planner's steps live."""

    def __init__(self, condition: str, log: IO[str], show: bool, out: IO[str]):
        self.condition, self.log, self.show, self.out = condition, log, show, out
        self.buffer_ = ""
        self.lock = threading.Lock()
        self.steps = 0
        self.exit_reason = ""
        self.step_walls: list[float] = []  # wall clock of each decision line

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        with self.lock:
            self.log.write(text)
            self.buffer_ += text
            while "\n" in self.buffer_:
                line, self.buffer_ = self.buffer_.split("\n", 1)
                match = STEP_LINE.match(line)
                if line.startswith("[launch] shutting down: "):
                    self.exit_reason = line[len("[launch] shutting down: ") :]
                if match:
                    self.steps += 1
                    self.step_walls.append(time.monotonic())
                    if self.show:
                        self.out.write(f"  [{self.condition}] {match.group(1)}\n")
                        self.out.flush()
                elif self.show and (" has died" in line or "respawning" in line or "Traceback" in line):
                    self.out.write(f"  [{self.condition}] {line}\n")
        return len(text)

    def flush(self) -> None:
        self.log.flush()


def run_condition(
    condition: str,
    seed: int,
    out_dir: Path,
    realtime: float = 0.0,
    timeout: float = 1800.0,
    show: bool = True,
    out: IO[str] | None = None,
    extra_args: dict[str, str] | None = None,
    policy: str = "pomcp",
    name: str | None = None,
) -> ConditionResult:
    """One session of supportive.launch, launched on a graph of its own; its bag read back.

    The launcher runs as a subprocess (``hrc-bridge launch --isolated``) so that each condition has
    its own Zenoh session and port, and the demo process stays off the graph.
    """
    out = out or sys.stdout
    out_dir.mkdir(parents=True, exist_ok=True)
    name = name or f"session_{condition}"
    bag = out_dir / f"{name}.bag"
    for stale in (bag, bag.with_name(bag.name + ".active")):
        if stale.exists():
            stale.unlink()
    args = {
        "condition": condition,
        "seed": str(seed),
        "realtime": str(realtime),
        "bag": str(bag),
        "log_path": str(out_dir),
        "user": f"demo_{condition}",
        "policy": policy,
        **(extra_args or {}),
    }
    launch_file = launch_dir() / "supportive.launch"
    load_launch(launch_file, args)  # bad arguments fail here, with file and line, before anything starts
    cmd = [
        sys.executable,
        "-m",
        "hrc_bridge",
        "launch",
        "--isolated",
        "--sigint-timeout",
        "20",
        str(launch_file),
        *(f"{k}:={v}" for k, v in args.items()),
    ]
    reason = ""
    with open(out_dir / f"{name}.log", "w") as log:
        progress = _Progress(condition, log, show, out)
        start = time.monotonic()
        proc = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL
        )
        assert proc.stdout is not None
        reader = threading.Thread(target=_pump, args=(proc.stdout, progress), daemon=True)
        reader.start()
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            reason = f"timed out after {timeout:g} s"
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)
        except KeyboardInterrupt:
            proc.send_signal(signal.SIGINT)
            proc.wait(60)
            raise
        finally:
            reader.join(10)
        wall = time.monotonic() - start
    code = proc.returncode if not reason else 124
    result = ConditionResult(
        condition, seed, str(bag), code, reason or progress.exit_reason or f"exit {code}", wall
    )
    result.step_walls = progress.step_walls
    result.policy = policy
    read_back(result, Path(args["log_path"]) / f"timer-{args['user']}.json")
    return result


def _pump(stream: IO[bytes], sink: _Progress) -> None:
    for raw in iter(stream.readline, b""):
        sink.write(raw.decode(errors="replace"))
    stream.close()


def read_back(result: ConditionResult, timer_path: Path) -> None:
    try:
        session = load_session(result.bag)
    except SessionError as exc:
        result.problems.append(str(exc))
        result.checks["session recorded"] = False
        return
    result.decisions = [asdict(d) for d in session.decisions]
    decisions = session.decisions
    holds = [d for d in decisions if d.action.startswith("hold")]
    result.robot_actions = sum(1 for d in decisions if d.robot_action)
    result.final_p_h = decisions[-1].p_h
    result.completion_time = decisions[-1].end - decisions[0].start
    if timer_path.is_file():
        records = json.loads(timer_path.read_text())
        stops = [r for r in records if r["value"] == "Stop"]
        if stops:
            result.completion_time = float(stops[-1]["elapsed"])
    ok = [d for d in decisions if d.observation == "none"]
    cleared = {d.action.split(" ", 1)[1] for d in ok if d.action.startswith("clear ")}
    builder = _builder_state(result.bag)
    result.builder = builder
    result.checks["task finished (P(done) > 0.8)"] = result.exit_code == 0 and decisions[-1].p_finished > 0.8
    result.checks["all 8 subtasks done by the builder"] = (
        bool(builder.get("done")) and builder.get("subtask") == 8
    )
    result.human = human_figures(builder)
    brought = set(result.human["brought"])
    result.helpfulness["the robot brought every part and tool"] = set(NEEDED) <= brought
    result.helpfulness["she fetched nothing herself"] = not result.human["fetched"]
    result.helpfulness["the robot cleared every tool"] = all(t in cleared for t in TOOLS)
    if result.policy != "pomcp":
        return  # the paper's outcome checks are the supportive planner's
    result.checks["workspace cleared"] = all(t in cleared for t in TOOLS)
    if result.condition == "A":
        result.checks["the robot holds"] = any(d.observation == "none" for d in holds)
        result.checks["final p_H > 0.9"] = result.final_p_h > 0.9
    else:
        first_fail = next(
            (i for i, d in enumerate(decisions) if d.action.startswith("hold") and d.observation == "fail"),
            None,
        )
        asked_no = any(d.action == "ask hold" and d.observation == "no" for d in decisions)
        if first_fail is None and asked_no:  # --faithful: the original's model may ask instead
            result.checks["told 'no' when it asked, and no hold"] = not holds
        elif first_fail is None:  # the paper's path: a hold, the builder's error signal
            result.checks["a hold the builder signals as failed"] = False
        else:
            result.checks["p_H < 0.1 after the failed hold"] = decisions[first_fail].p_h < 0.1
            result.checks["no hold after the failed hold"] = not any(
                d.action.startswith("hold") for d in decisions[first_fail + 1 :]
            )


def human_figures(builder: dict[str, Any]) -> dict[str, Any]:
    """Who did what, from the builder's last ``/builder/state``: parts and tools the robot brought
    (she took them from its hand) and those she fetched herself; her completion time (first
    subtask started to last finished) and how it splits: work, fetching, time lost to unwanted
    holds, clutter, and idle (the rest: waiting for the robot)."""
    completion = float(builder.get("finished_at", 0.0)) - float(builder.get("started_at", 0.0))
    if not builder.get("done"):
        completion = 0.0
    parts = {k: float(builder.get(k, 0.0)) for k in ("work_time", "fetch_time", "hold_lost", "clutter_time")}
    return {
        "brought": sorted(set(builder.get("taken", [])) & set(NEEDED)),
        "fetched": sorted(set(builder.get("fetched", []))),
        "completion_time": completion,
        **parts,
        "hold_saved": float(builder.get("hold_saved", 0.0)),
        "idle_time": max(0.0, completion - sum(parts.values())) if completion else 0.0,
        "holds_accepted": int(builder.get("holds_accepted", 0)),
        "holds_refused": int(builder.get("holds_refused", 0)),
    }


def _builder_state(bag: str) -> dict[str, Any]:
    """The simulated builder's last progress report (subtasks done, objects taken and fetched)."""
    state: dict[str, Any] = {}
    with Bag(bag) as b:
        for _, msg, _ in b.read_messages(topics=["/builder/state"]):
            state = json.loads(msg.data)
    return state


# -------------------------------------------------------------------------------------------------
# Output


def history_table(results: list[ConditionResult]) -> str:
    """The paper's Table II: per condition, action / observation / p_H, side by side."""
    cols = []
    for r in results:
        rows = [(d["action"], d["observation"], f"{d['p_h']:.2f}") for d in r.decisions]
        cols.append((f"Condition {r.condition} ({'hold' if r.condition == 'A' else 'no-hold'})", rows))
    height = max(len(rows) for _, rows in cols) if cols else 0
    widths = [(18, 9, 5)] * len(cols)
    head1 = "  ".join(f"{title:<{sum(w) + 4}}" for (title, _), w in zip(cols, widths, strict=True))
    head2 = "  ".join(f"{'action':<{w[0]}}  {'obs':<{w[1]}}  {'p_H':>{w[2]}}" for w in widths)
    lines = [head1.rstrip(), head2, "  ".join("-" * (sum(w) + 4) for w in widths)]
    for i in range(height):
        cells = []
        for (_, rows), w in zip(cols, widths, strict=True):
            a, o, p = rows[i] if i < len(rows) else ("", "", "")
            cells.append(f"{a:<{w[0]}}  {o:<{w[1]}}  {p:>{w[2]}}")
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)


def results_table(results: list[ConditionResult]) -> str:
    """The paper's Table I beside ours."""
    lines = [f"{'':<30}" + "".join(f"{'Condition ' + r.condition:>22}" for r in results)]
    lines.append(
        f"{'completion time (sim) [s]':<30}"
        + "".join(f"{r.completion_time:>12.0f} (paper {PAPER[r.condition]['time']:.0f})" for r in results)
    )
    lines.append(
        f"{'robot actions':<30}"
        + "".join(f"{r.robot_actions:>13d} (paper {PAPER[r.condition]['actions']:d})" for r in results)
    )
    def row(label: str, fmt: str, key: str) -> None:
        lines.append(f"{label:<30}" + "".join(f"{format(r.human.get(key, 0), fmt):>22}" for r in results))

    row("her completion time [s]", ".0f", "completion_time")
    lines.append(
        f"{'brought by the robot':<30}"
        + "".join(f"{len(r.human.get('brought', [])):>20d}/8" for r in results)
    )
    lines.append(
        f"{'fetched by her':<30}" + "".join(f"{len(r.human.get('fetched', [])):>20d}/8" for r in results)
    )
    row("her fetch time [s]", ".0f", "fetch_time")
    row("her idle time [s]", ".0f", "idle_time")
    row("lost to unwanted holds [s]", ".0f", "hold_lost")
    row("saved by wanted holds [s]", ".0f", "hold_saved")
    row("lost to clutter [s]", ".0f", "clutter_time")
    lines.append(f"{'decisions':<30}" + "".join(f"{len(r.decisions):>22d}" for r in results))
    lines.append(f"{'final p_H':<30}" + "".join(f"{r.final_p_h:>22.2f}" for r in results))
    lines.append(f"{'wall time [s]':<30}" + "".join(f"{r.wall_time:>22.1f}" for r in results))
    lines.append(f"{'sim / wall (whole run)':<30}" + "".join(f"{r.sim_speed:>21.1f}x" for r in results))
    lines.append(f"{'sim / wall (decisions)':<30}" + "".join(f"{r.session_speed:>21.1f}x" for r in results))
    return "\n".join(lines)


def plot_p_h(results: list[ConditionResult], path: Path) -> None:
    """p_H (after each observation) over sim time, one line per condition, holds marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4), dpi=100)
    for r in results:
        if not r.decisions:
            continue
        t0 = r.decisions[0]["start"]
        xs = [0.0] + [d["end"] - t0 for d in r.decisions]
        ys = [r.decisions[0]["p_h_before"]] + [d["p_h"] for d in r.decisions]
        (line,) = ax.step(xs, ys, where="post", label=f"Condition {r.condition}")
        holds = [
            (d["end"] - t0, d["p_h"], d["observation"]) for d in r.decisions if d["action"].startswith("hold")
        ]
        for x, y, o in holds:
            ax.plot(x, y, "x" if o == "fail" else "o", color=line.get_color())
    ax.set_xlabel("sim time [s]")
    ax.set_ylabel("p_H (belief: the human wants holds)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Hold preference estimate during the session (o hold, x failed hold)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# -------------------------------------------------------------------------------------------------
# CLI


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge demo [--condition A|B|both] [--seed N] [--realtime F] [--json] [--out DIR]``."""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge demo",
        description="Run the paper's live experiment in simulation: Condition A (the builder wants "
        "holds) then Condition B (she does not), each a full session of supportive.launch on a "
        "loopback graph of its own. Prints the history and results tables, writes the session bags "
        "and a PNG of p_H to the output directory.",
    )
    parser.add_argument("--condition", choices=("A", "B", "both"), default="both")
    parser.add_argument("--seed", type=int, default=0, help="seed of the world, the builder and the planner")
    parser.add_argument(
        "--realtime",
        type=float,
        default=0.0,
        help="real-time factor of the robot simulation (default 0 = as fast as possible, at most 100x "
        "while nothing moves; 1 = real time)",
    )
    parser.add_argument("--json", action="store_true", help="print the results as JSON instead of tables")
    parser.add_argument(
        "--out",
        default=os.environ.get("HRC_BRIDGE_SESSIONS", "sessions"),
        help="output directory for bags, logs and the plot (default: sessions)",
    )
    parser.add_argument("--timeout", type=float, default=1800.0, help="wall seconds allowed per condition")
    parser.add_argument(
        "--faithful", action="store_true", help="the original planner (see supportive-controller)"
    )
    opts = parser.parse_args(argv)
    if opts.realtime < 0:
        print("hrc-bridge demo: --realtime must be >= 0", file=sys.stderr)
        return 2
    out_dir = Path(opts.out)
    conditions = ["A", "B"] if opts.condition == "both" else [opts.condition]
    show = not opts.json
    say = (lambda text: print(text, flush=True)) if show else (lambda text: None)
    say(
        f"hrc-bridge demo: the paper's supportive session, Condition{'s' if len(conditions) > 1 else ''} "
        f"{' and '.join(conditions)} (seed {opts.seed}, "
        f"{'as fast as possible' if not opts.realtime else f'{opts.realtime:g}x real time'})"
    )
    say(f"  {SIMULATED}; nothing else is simulated: planner, transport, launch and recorder are the product.")
    results = []
    for condition in conditions:
        say(f"\nCondition {condition}: the builder {'wants' if condition == 'A' else 'does not want'} holds")
        try:
            result = run_condition(
                condition,
                opts.seed,
                out_dir,
                opts.realtime,
                opts.timeout,
                show,
                extra_args={"faithful": "true"} if opts.faithful else None,
            )
        except LaunchError as exc:
            print(f"hrc-bridge demo: {exc}", file=sys.stderr)
            return 2
        results.append(result)
        say(
            f"  -> {result.exit_reason}; {len(result.decisions)} decisions, bag {result.bag}, "
            f"log {out_dir / f'session_{condition}.log'}"
        )
    plot = out_dir / "p_hold.png"
    if any(r.decisions for r in results):
        plot_p_h(results, plot)
    if opts.json:
        print(
            json.dumps(
                {
                    "results": [
                        {
                            **asdict(r),
                            "ok": r.ok,
                            "sim_speed": r.sim_speed,
                            "session_speed": r.session_speed,
                            "paper": PAPER[r.condition],
                        }
                        for r in results
                    ],
                    "plot": str(plot),
                    "simulated": SIMULATED,
                },
                indent=1,
            )
        )
    else:
        say("\nHistories (the paper's Table II):\n" + history_table(results))
        say("\nResults (the paper's Table I):\n" + results_table(results))
        for r in results:
            for check, passed in r.checks.items():
                say(f"  [{'ok' if passed else 'FAILED'}] Condition {r.condition}: {check}")
            for check, passed in r.helpfulness.items():
                say(f"  [{'ok' if passed else 'no'}] Condition {r.condition} helpfulness: {check}")
            h = r.human
            say(
                f"  Condition {r.condition}: the robot brought "
                f"{', '.join(h.get('brought', [])) or 'nothing'}; "
                f"she fetched {', '.join(h.get('fetched', [])) or 'nothing'}"
            )
            for problem in r.problems:
                say(f"  [FAILED] Condition {r.condition}: {problem}")
        say(f"\nbags: {', '.join(r.bag for r in results)}; plot: {plot}")
    return 0 if all(r.ok for r in results) else 1
