"""``hrc-bridge evaluate``: outputs, the history table, one-line errors."""

import json
import subprocess
import sys

from hrc_bridge.evaluate.cli import main


def test_multitask_small_run_writes_json_and_png(tmp_path, capsys):
    rc = main(["multitask", "--episodes", "2", "--tasks", "alternative", "--iterations", "60",
               "--jobs", "2", "--out", str(tmp_path)])
    assert rc == 0
    doc = json.loads((tmp_path / "multitask.json").read_text())
    cells = {c["policy"]: c for c in doc["cells"]}
    assert set(cells) == {"pomcp", "repeat", "random"}
    assert all(c["episodes"] == 2 and len(c["returns"]) == 2 for c in cells.values())
    assert cells["pomcp"]["planner"]["iterations"] == 60
    assert (tmp_path / "multitask.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "alternative/pomcp" in capsys.readouterr().out


def test_preference_faithful_baselines(tmp_path):
    rc = main(["preference", "--faithful", "--episodes", "10", "--p-values", "0.5",
               "--policies", "never-hold,always-hold", "--out", str(tmp_path), "--jobs", "1"])
    assert rc == 0
    doc = json.loads((tmp_path / "preference-faithful.json").read_text())
    means = {c["policy"]: c["mean"] for c in doc["cells"]}
    # the original's reference figures: first ten episodes at p_H = 0.5
    assert means["always-hold"] == sum([41, 40, -26, 41, 41, 40, -26, -26, 41, -26]) / 10
    assert means["never-hold"] == sum([13, 12, 40, 13, 13, 12, 41, 41, 13, 41]) / 10
    assert (tmp_path / "preference-faithful.png").exists()


def test_live_prints_history_table(tmp_path, capsys):
    rc = main(["live", "--iterations", "200", "--warmup", "200", "--out", str(tmp_path), "--jobs", "1"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "Condition A (hold)" in out and "Condition B (no-hold)" in out
    header = [line for line in out.splitlines() if line.startswith("action")]
    assert len(header) == 2 and "obs" in header[0] and "p_H" in header[0]


def test_bad_arguments_give_one_line_errors(tmp_path):
    for argv in (["multitask", "--episodes", "0"], ["multitask", "--tasks", "chair"],
                 ["preference", "--p-values", "1.5"]):
        proc = subprocess.run([sys.executable, "-m", "hrc_bridge", "evaluate", *argv, "--out", str(tmp_path)],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode != 0
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hrc-bridge evaluate: error:"), proc.stderr
