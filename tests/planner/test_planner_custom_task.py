"""Your own task: ``evaluate --task FILE.json`` and the planner front end on a user's HTM JSON."""

import json
import subprocess
import sys

import pytest

from hrc_bridge.evaluate.cli import main
from hrc_bridge.planner import driver, htm

#: A user's task in the bundled tasks' format: two legs, each screwed on with a vertical hold.
SHELF = {
    "name": "shelf",
    "objects": ["leg", "screwdriver", "screws", "top"],
    "nodes": {
        "name": "Shelf", "id": 0, "parent": None, "combination": "Sequential", "attributes": [],
        "children": [
            {"name": f"Mount leg-{i}", "id": i + 1, "parent": 0, "combination": None,
             "attributes": ["human"], "hold": "v", "children": [],
             "conditions": [["consumes", "leg"], ["uses", "screwdriver"], ["uses", "screws"]]}
            for i in range(2)
        ],
    },
}


@pytest.fixture
def shelf(tmp_path):
    path = tmp_path / "shelf.json"
    path.write_text(json.dumps(SHELF))
    return path


def evaluate(*argv, cwd):
    return subprocess.run([sys.executable, "-m", "hrc_bridge", "evaluate", *argv], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


def test_evaluate_live_on_a_custom_task(shelf, tmp_path, capsys):
    rc = main(["live", "--task", str(shelf), "--iterations", "100", "--warmup", "100", "--jobs", "1",
               "--out", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "Condition A (hold)" in out and "Condition B (no-hold)" in out
    doc = json.loads((tmp_path / "live.json").read_text())
    assert {c["task"] for c in doc["cells"]} == {"shelf"}
    actions = {a for c in doc["cells"] for ep in c["episodes_detail"] for a in ep["actions"]}
    assert "bring leg" in actions and not any("joints" in a for a in actions)  # the shelf's objects


def test_evaluate_multitask_on_a_custom_task(shelf, tmp_path):
    rc = main(["multitask", "--task", str(shelf), "--episodes", "2", "--iterations", "50", "--jobs", "1",
               "--policies", "pomcp", "--no-plot", "--out", str(tmp_path)])
    assert rc == 0
    doc = json.loads((tmp_path / "multitask.json").read_text())
    assert [c["label"] for c in doc["cells"]] == ["shelf/pomcp"] and doc["cells"][0]["episodes"] == 2


def test_evaluate_malformed_task_gives_one_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "nodes": {"name": "Root", ')
    proc = evaluate("live", "--task", str(bad), "--out", str(tmp_path), cwd=tmp_path)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(lines) == 1, proc.stderr
    assert lines[0].startswith("hrc-bridge evaluate: error:")
    assert "bad.json: malformed JSON at line 1" in lines[0]
    leafless = tmp_path / "leafless.json"
    leafless.write_text(json.dumps({"name": "y", "nodes": {"name": "Root", "combination": "Sequential",
                                                            "children": []}}))
    proc = evaluate("multitask", "--task", str(leafless), "--out", str(tmp_path), cwd=tmp_path)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(lines) == 1 and "Root" in lines[0], proc.stderr
    proc = evaluate("live", "--task", str(tmp_path / "missing.json"), "--out", str(tmp_path), cwd=tmp_path)
    assert proc.returncode == 1 and "missing.json: cannot read" in proc.stderr


def test_planner_front_end_plans_a_custom_task(shelf):
    task = htm.load_task(str(shelf))
    planner = driver.Planner.create(seed=0, overrides={"iterations": 100, "warmup": 100}, task=task)
    assert planner.record()["task"]["name"] == "shelf"
    planner.warm_up()
    action, _ = planner.choose()
    assert action in {"bring screwdriver", "bring screws", "bring leg"}
