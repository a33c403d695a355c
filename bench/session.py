"""Speed of a full supportive session: simulated time over wall time (goal: at least 10x).

Runs ``launch_scripts/supportive.launch`` (robot, detectors, builder, planner, recorder) for one
condition, exactly as ``hrc-bridge demo`` does, and prints the completion time in sim time, the wall
time, and their ratio; the baseline is real time (ratio 1). ``--realtime`` is the robot process's
real-time factor (0: as fast as the machine allows).

    python bench/session.py [--condition A|B] [--seed N] [--realtime F] [--policy NAME]

``--policy`` runs a baseline robot (scripted, always-hold, no-help) in place of the planner. The
machine's load average is printed beside the figures (the session's processes share its cores).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from hrc_bridge.demo import run_condition


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--condition", choices=("A", "B"), default="A")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realtime", type=float, default=0.0)
    parser.add_argument("--timeout", type=float, default=1800.0)
    parser.add_argument("--policy", default="pomcp", help="pomcp, scripted, always-hold or no-help")
    opts = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="hrc_bench_session_") as tmp:
        r = run_condition(opts.condition, opts.seed, Path(tmp), opts.realtime, opts.timeout, show=False,
                          policy=opts.policy)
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
    return 0 if r.exit_code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
