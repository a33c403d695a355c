"""``evaluate session``'s pieces that need no session: the baseline scripts, the statistics and the
table; and its command-line errors. (Whole sessions: tests/session/test_session_demo.py runs the
no-help robot; the cluster test runs episodes on Dask.)"""

from __future__ import annotations

import math
import subprocess
import sys
import threading

import pytest

from hrc_bridge.evaluate import policies, session


def test_the_scripts():
    scripted = policies.script("scripted")
    assert scripted[:4] == ["bring screws", "bring screwdriver", "bring joints", "bring top"]
    assert scripted.count("bring leg") == 4 and not any(a.startswith("hold") for a in scripted)
    assert scripted[-3:] == ["clear screws", "clear screwdriver", "clear joints"]
    hold = policies.script("always-hold")
    assert hold.count("hold H") == 4 and hold.count("hold V") == 4 and "wait" not in hold
    assert policies.script("no-help") == []
    with pytest.raises(policies.PolicyError, match="unknown policy 'x'"):
        policies.script("x")


def test_a_script_retries_a_bring_once_and_ends_when_she_is_done():
    done = threading.Event()
    p = policies.ScriptedPlanner("scripted", done)
    assert p.choose()[0] == "bring screws"
    p.update("bring screws", "not-found")
    assert p.choose()[0] == "bring screws"  # once more
    p.update("bring screws", "fail")
    assert p.choose()[0] == "bring screwdriver"  # then on
    while p.todo:
        p.update(p.choose()[0], "none")
    assert p.choose()[0] == "wait" and p.p_finished == 0.0  # the script is over, she is not
    done.set()
    assert p.p_finished == 1.0
    hold = policies.ScriptedPlanner("always-hold", done)
    for action in hold.todo.copy():
        if action.startswith("hold"):
            break
        hold.update(action, "none")
    hold.update(hold.choose()[0], "fail")  # a refused hold is not repeated
    assert hold.choose()[0] == "hold V" and hold.p_h == 1.0


def test_mean_ci_cells_and_table():
    assert all(math.isnan(v) for v in session.mean_ci([]))
    assert session.mean_ci([5.0]) == (5.0, 0.0)
    mean, ci = session.mean_ci([1.0, 2.0, 3.0])
    assert mean == 2.0 and abs(ci - 4.303 * 1.0 / 3**0.5) < 1e-9

    def s(policy, condition, seed, t):
        return {"policy": policy, "condition": condition, "seed": seed, "ok": True,
                "completion_time": t, "robot_actions": 10, "fetch_time": 20.0, "idle_time": 5.0,
                "hold_lost": 0.0, "holds_refused": 0, "holds": 0, "session_time": t + 50}

    rows = [s("pomcp", "A", 0, 400.0), s("pomcp", "A", 1, 420.0), s("pomcp", "B", 0, 480.0),
            s("pomcp", "B", 1, 500.0), {**s("no-help", "A", 0, 600.0), "ok": False}]
    cells = session.cells(rows)
    assert [(c["policy"], c["condition"], c["finished"]) for c in cells] == [
        ("pomcp", "A", 2), ("pomcp", "B", 2), ("no-help", "A", 0)]
    assert cells[0]["completion_time"]["mean"] == 410.0
    table = session.summary_table(cells)
    assert "410.0 +- 127.1 (paper 649)" in table and "(paper 14)" in table
    assert "pomcp: Condition A 16.3 % faster than B (paper 13.2 %)" in table
    assert "0/1" in table  # the unfinished no-help session is counted, not averaged


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seeds", "0"], "--seeds must be at least 1"),
        (["--policies", "pomcp,nobody"], "unknown policy: nobody"),
        (["--conditions", "C"], "unknown condition: C"),
    ],
)
def test_bad_arguments_are_one_line(tmp_path, args, message):
    proc = subprocess.run([sys.executable, "-m", "hrc_bridge", "evaluate", "session", *args,
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=60)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 1 and len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"hrc-bridge evaluate: error: {message}")


def test_the_gap_to_each_conditions_oracle_is_paired_by_seed_and_split():
    def s(policy, condition, seed, t, saved=0.0, lost=0.0, fetch=0.0, ok=True):
        return {"policy": policy, "condition": condition, "seed": seed, "ok": ok,
                "completion_time": t, "hold_saved": saved, "hold_lost": lost, "fetch_time": fetch,
                "idle_time": 10.0, "wall_time": 20.0, "sim_per_wall": t / 20.0, "session_time": t}

    rows = [s("pomcp", "A", 0, 430.0, saved=50.0), s("always-hold", "A", 0, 400.0, saved=70.0),
            s("pomcp", "A", 1, 450.0, saved=40.0), s("always-hold", "A", 1, 410.0, saved=70.0),
            s("pomcp", "B", 0, 480.0, lost=14.0), s("scripted", "B", 0, 470.0),
            s("pomcp", "B", 1, 490.0, lost=16.0), s("scripted", "B", 1, 470.0, ok=False),
            s("pomcp", "A", 2, 999.0)]  # no oracle session for seed 2: not paired
    text = session.oracle_gaps(rows)
    assert "Condition A: pomcp - always-hold (the oracle for A), paired over 2 seeds: " \
           "completion +35.0 +- 63.5 s" in text
    assert "her work saved by holds: oracle - pomcp [s]" in text and "+25.0 +- 63.5" in text
    assert "the rest (her work jitter, clutter) [s]" in text and "+10.0 +- 0.0" in text
    # B: seed 1's oracle did not finish, so one pair: no CI
    assert "Condition B: pomcp - scripted (the oracle for B), paired over 1 seeds: " \
           "completion +10.0 +- 0.0 s" in text
    assert "lost to unwanted holds (pomcp) [s]" in text and "+14.0 +- 0.0" in text
    assert session.speed_line(rows).startswith("speed per session: ")
