"""Speed of a full supportive session: simulated time over wall time, and where the CPU goes.

Runs ``launch_scripts/supportive.launch`` (robot, detectors, builder, planner, recorder) for one
condition, exactly as ``hrc-bridge demo`` does, and prints the completion time in sim time, the wall
time, and their ratio; the baseline is real time (ratio 1). ``--realtime`` is the robot process's
real-time factor (0: as fast as the machine allows).

While the session runs, the CPU seconds of every process under it (read from ``/proc`` every 0.3
s, Linux) are summed per program: the profile of a session by process, which does not depend on
the machine's load as wall time does. ``sim s per CPU s`` is the figure that sets how many
sessions fit on a machine (``evaluate session`` runs one per core).

    python bench/session.py [--condition A|B] [--seed N] [--realtime F] [--policy NAME] [--evaluate]

``--policy`` runs a baseline robot (scripted, always-hold, no-help) in place of the planner;
``--evaluate`` records only what ``evaluate session`` records. The machine's load average is
printed beside the figures (the session's processes share its cores).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
from pathlib import Path

from hrc_bridge.demo import run_condition
from hrc_bridge.evaluate.session import RECORD_ONLY

_TICK = os.sysconf("SC_CLK_TCK")


def _children(pid: int) -> list[int]:
    out: list[int] = []
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            try:
                out += [int(c) for c in (task / "children").read_text().split()]
            except OSError:
                pass
    except OSError:
        pass
    return out


def _program(pid: int) -> str:
    """A short name for a process: the hrc-bridge subcommand or module it runs."""
    try:
        argv = [a.decode() for a in Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0") if a]
    except OSError:
        return "?"
    for i, arg in enumerate(argv):
        if arg in ("hrc_bridge", "hrc-bridge") or arg.endswith("/hrc-bridge"):
            return " ".join(argv[i + 1 : i + 2]) or "hrc-bridge"
        if arg == "-m" and i + 1 < len(argv) and argv[i + 1] != "hrc_bridge":
            return argv[i + 1].rsplit(".", 1)[-1]
    return Path(argv[0]).name if argv else "?"


class CpuMonitor(threading.Thread):
    """Samples the user + system CPU seconds of every process below ``root`` (not ``root`` itself)."""

    def __init__(self, root: int, period: float = 0.3) -> None:
        super().__init__(daemon=True)
        self.root, self.period = root, period
        self.cpu: dict[int, float] = {}
        self.names: dict[int, str] = {}
        self.done = threading.Event()

    def run(self) -> None:
        while not self.done.is_set():
            todo = _children(self.root)
            while todo:
                pid = todo.pop()
                todo += _children(pid)
                try:
                    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
                except OSError:
                    continue
                self.cpu[pid] = (int(fields[11]) + int(fields[12])) / _TICK
                self.names.setdefault(pid, _program(pid))
            self.done.wait(self.period)

    def by_program(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for pid, seconds in self.cpu.items():
            out[self.names[pid]] = out.get(self.names[pid], 0.0) + seconds
        return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--condition", choices=("A", "B"), default="A")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realtime", type=float, default=0.0)
    parser.add_argument("--timeout", type=float, default=1800.0)
    parser.add_argument("--policy", default="pomcp", help="pomcp, scripted, always-hold or no-help")
    parser.add_argument("--evaluate", action="store_true",
                        help="record only what evaluate session records (its recorder filter)")
    opts = parser.parse_args()
    load_before = os.getloadavg()
    monitor = CpuMonitor(os.getpid())
    monitor.start()
    extra = {"record_exclude": RECORD_ONLY} if opts.evaluate else None
    with tempfile.TemporaryDirectory(prefix="hrc_bench_session_") as tmp:
        r = run_condition(opts.condition, opts.seed, Path(tmp), opts.realtime, opts.timeout, show=False,
                          policy=opts.policy, extra_args=extra)
    monitor.done.set()
    monitor.join()
    load_after = os.getloadavg()
    print(f"session {opts.condition} {opts.policy} (seed {opts.seed}, real-time factor setting "
          f"{opts.realtime:g}): {r.exit_reason}")
    print(f"  load average (1 min) {load_before[0]:.1f} before, {load_after[0]:.1f} after, "
          f"on {os.cpu_count()} cores")
    print(f"  decisions {len(r.decisions)}, robot actions {r.robot_actions}")
    print(f"  sim time  {r.completion_time:8.1f} s")
    print(f"  wall time {r.wall_time:8.1f} s (including start-up and shutdown of every process)")
    print(f"  sim/wall  {r.sim_speed:8.1f}x   whole run (baseline: real time = 1.0x; goal >= 10x)")
    print(f"  sim/wall  {r.session_speed:8.1f}x   first to last decision (the session proper)")
    programs = monitor.by_program()
    total = sum(programs.values())
    print("  CPU seconds by process (the session's profile):")
    for name, seconds in programs.items():
        print(f"    {seconds:7.1f} s  {100 * seconds / total if total else 0:5.1f} %  {name}")
    print(f"    {total:7.1f} s  total: {r.completion_time / total if total else 0:.1f} sim s per CPU s")
    return 0 if r.exit_code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
