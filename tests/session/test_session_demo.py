"""The demo's read-back, checks, tables and plot on the recorded sessions (a full demo run is the
README's first command, too long for the suite), and its command-line errors."""

from __future__ import annotations

import subprocess
import sys

from hrc_bridge import demo
from hrc_bridge.resources import bags_dir

BAGS = bags_dir()


def test_read_back_tables_and_plot(tmp_path):
    results = []
    for condition in ("A", "B"):
        r = demo.ConditionResult(condition, 0, str(BAGS / f"session_{condition}.bag"), 0, "done", 60.0)
        demo.read_back(r, tmp_path / "no-timer.json")
        assert r.decisions and r.robot_actions == sum(1 for d in r.decisions if d["robot_action"])
        assert r.completion_time > 100
        assert r.builder.get("done") is True
        assert r.ok, r.checks
        # who did what: what the robot passed her and what she fetched are told apart
        h = r.human
        assert h["brought"] and set(h["brought"]) | set(h["fetched"]) == set(demo.NEEDED)
        assert r.helpfulness["the robot brought every part and tool"] == (not h["fetched"])
        assert h["completion_time"] > 100 and h["work_time"] > 0
        if condition == "A":
            assert h["hold_saved"] > 0 and h["hold_lost"] == 0 and h["holds_accepted"] >= 1
        else:
            assert h["hold_saved"] == 0 and h["hold_lost"] > 0 and h["holds_refused"] == 1
        results.append(r)
    table = demo.history_table(results)
    assert table.splitlines()[0].startswith("Condition A (hold)") and "Condition B (no-hold)" in table
    assert len(table.splitlines()) == 3 + max(len(r.decisions) for r in results)
    summary = demo.results_table(results)
    assert "(paper 649)" in summary and "(paper 14)" in summary
    assert "fetched by her" in summary and "lost to unwanted holds [s]" in summary
    plot = tmp_path / "p.png"
    demo.plot_p_h(results, plot)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_bad_arguments():
    proc = subprocess.run(
        [sys.executable, "-m", "hrc_bridge", "demo", "--realtime", "-1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and proc.stderr.strip() == "hrc-bridge demo: --realtime must be >= 0"


def test_a_robot_that_only_waits(tmp_path):
    """A whole session with the no-help robot (it only asks "Tell me when you are done." and
    listens): the helpfulness checks fail, she fetches every part and tool herself, and her
    completion time is her unaided work plus the cost of all those fetches (plus her short waits
    for a robot that never brings anything)."""
    r = demo.run_condition("A", 3, tmp_path, show=False, policy="no-help", timeout=900)
    assert r.exit_code == 0, (r.exit_reason, r.problems)
    assert r.decisions and all(d["action"] == "wait" for d in r.decisions) and r.robot_actions == 0
    assert r.helpfulness and not any(r.helpfulness.values()), r.helpfulness
    h = r.human
    assert h["brought"] == [] and h["fetched"] == sorted(demo.NEEDED)
    assert h["hold_saved"] == 0 and h["hold_lost"] == 0 and h["holds_accepted"] == 0
    unaided = 4 * 45.0 + 4 * 30.0  # the builder's default leg and top times
    assert 0.85 * unaided <= h["work_time"] <= 1.15 * unaided
    assert h["fetch_time"] >= 8 * 20.0 * 0.85  # eight walks to the pools (fetch time 20 s, jitter 15 %)
    assert h["completion_time"] >= h["work_time"] + h["fetch_time"]
    assert h["idle_time"] <= 8 * (10.0 + 6.0)  # per subtask: the grace for the robot, then she goes
    summary = demo.results_table([r])
    print(f"\nthe robot that only waits (Condition A, seed 3):\n{summary}\nhelpfulness: {r.helpfulness}")
    assert "fetched by her" in summary and "0/8" in summary and "8/8" in summary
