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
        demo._read_back(r, tmp_path / "no-timer.json")
        assert r.decisions and r.robot_actions == sum(1 for d in r.decisions if d["robot_action"])
        assert r.completion_time > 100
        assert r.builder.get("done") is True
        assert r.ok, r.checks
        results.append(r)
    table = demo.history_table(results)
    assert table.splitlines()[0].startswith("Condition A (hold)") and "Condition B (no-hold)" in table
    assert len(table.splitlines()) == 3 + max(len(r.decisions) for r in results)
    summary = demo.results_table(results)
    assert "(paper 649)" in summary and "(paper 14)" in summary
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
