"""The recorded sessions in bags/: regression (re-planning), the pytest fixture, and live replay of a
recorded robot and human to a planner process (on one graph, and across two Zenoh routers)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from hrc_bridge.launch import free_port
from hrc_bridge.resources import bags_dir, launch_dir
from hrc_bridge.session.recording import load_session
from hrc_bridge.session.regress import regress
from hrc_bridge.testing.plugin import session_regress  # noqa: F401  (the fixture users enable)

BAGS = bags_dir()
SESSIONS = {"A": BAGS / "session_A.bag", "B": BAGS / "session_B.bag"}


def hrc(*args: str, env: dict[str, str] | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "hrc_bridge", *args], capture_output=True, text=True, timeout=timeout, env=env
    )


@pytest.mark.parametrize("condition", ["A", "B"])
def test_shipped_bags_are_complete_sessions(condition):
    session = load_session(SESSIONS[condition])
    d = session.decisions
    assert d[-1].p_finished > 0.8
    holds = [x for x in d if x.action.startswith("hold")]
    if condition == "A":
        assert any(x.observation == "none" for x in holds) and d[-1].p_h > 0.9
    else:
        # the paper's path: one hold, the builder's error signal, p_H drops at once, no hold after
        failed = [i for i, x in enumerate(d) if x.action.startswith("hold") and x.observation == "fail"]
        assert failed and d[failed[0]].p_h < 0.1
        assert not any(x.action.startswith("hold") for x in d[failed[0] + 1:])
        assert not any(x.action == "ask hold" for x in d) and d[-1].p_h < 0.1
    assert session.config["planner"]["planner"]["seed"] == session.seed


@pytest.mark.parametrize("condition", ["A", "B"])
def test_regress_cli_identical(condition):
    proc = hrc("regress", str(SESSIONS[condition]))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    n = len(load_session(SESSIONS[condition]).decisions)
    assert proc.stdout.strip() == f"{SESSIONS[condition]}: identical ({n} decisions)"


def test_regress_cli_reports_first_difference_when_a_parameter_changes():
    proc = hrc("regress", str(SESSIONS["B"]), "--set", "cost_hold=30", "--json")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    result = json.loads(proc.stdout)
    assert result["identical"] is False
    diff = result["difference"]
    recorded = load_session(SESSIONS["B"]).decisions
    assert diff["step"] == result["compared"]
    assert diff["field"].startswith("action")
    assert recorded[diff["step"]].action == diff["recorded"] != diff["replanned"]


def test_regress_bad_input(tmp_path):
    proc = hrc("regress", str(tmp_path / "missing.bag"))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "missing.bag" in proc.stderr
    proc = hrc("regress", str(SESSIONS["A"]), "--set", "no_such_parameter=1")
    assert proc.returncode == 2 and "no_such_parameter" in proc.stderr


def test_regress_set_values_are_checked_with_one_line_errors():
    for text, reason in [
        ("cost_hold=abc", "expected a number"),
        ("seed=1.5", "expected a whole number"),
        ("p_preferences=0.3", "expected a list of numbers"),
        ("faithful=yes", "expected true or false"),
        ("cost_hold", "expected NAME=VALUE"),
    ]:
        proc = hrc("regress", str(SESSIONS["B"]), "--set", text)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith(f"hrc-bridge regress: --set {text}: {reason}")
        assert proc.stderr.count("\n") == 1
    proc = hrc("regress", str(SESSIONS["B"]), "--set", "iterations=0")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "iterations must be at least 1" in proc.stderr


def test_regress_finds_the_shipped_bags_by_bare_name(tmp_path):
    """After a plain pip install there is no bags/ folder: a bare name is a shipped bag."""

    def regress_in(cwd, *args):
        return subprocess.run([sys.executable, "-m", "hrc_bridge", "regress", *args], capture_output=True,
                              text=True, timeout=120, cwd=cwd)

    proc = regress_in(tmp_path, "session_A.bag")
    n = len(load_session(SESSIONS["A"]).decisions)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"session_A.bag: identical ({n} decisions)"
    assert "bare name" in " ".join(regress_in(tmp_path, "--help").stdout.split())
    proc = regress_in(tmp_path, "session_Z.bag")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "session_Z.bag" in proc.stderr


def test_session_regress_fixture(session_regress):  # noqa: F811
    result = session_regress.assert_identical(SESSIONS["A"])
    assert result.compared == len(result.session.decisions)
    changed = session_regress(SESSIONS["A"], iterations=30)
    assert not changed.identical and changed.difference.step < changed.session.decisions[-1].step
    with pytest.raises(AssertionError, match="first difference at step"):
        session_regress.assert_identical(SESSIONS["A"], iterations=30)


def test_regress_api_matches_cli():
    result = regress(SESSIONS["B"], {"cost_hold": 30.0})
    assert not result.identical and "re-planned" in result.summary()


# --- live replay ---------------------------------------------------------------------------------

STEP = re.compile(r"\[supportive_controller\] step (\d+): (.+?) -> (\S+) ")


def _steps(output: str) -> list[tuple[str, str]]:
    return [(m.group(2), m.group(3)) for m in STEP.finditer(output)]


def test_replay_peer_reproduces_session_b(tmp_path):
    env = {**os.environ}
    env.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
    proc = hrc(
        "launch",
        "--isolated",
        str(launch_dir() / "replay.launch"),
        f"bag:={SESSIONS['B']}",
        "speed:=40",
        f"log_path:={tmp_path}",
        env=env,
        timeout=150,
    )
    recorded = [(d.action, d.observation) for d in load_session(SESSIONS["B"]).decisions]
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert _steps(proc.stdout) == recorded
    assert "diverged" not in proc.stdout
    log = json.loads((tmp_path / "timer-replay.json").read_text())
    assert log[-1]["value"] == "Stop"


def test_replay_peer_reports_a_departing_planner(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "HRC_BRIDGE_ZENOH_CONFIG"}
    diff = regress(SESSIONS["B"], {"cost_hold": 30.0}).difference
    proc = hrc(
        "launch",
        "--isolated",
        str(launch_dir() / "replay.launch"),
        f"bag:={SESSIONS['B']}",
        "speed:=40",
        f"log_path:={tmp_path}",
        "planner_args:=--set cost_hold=30",
        env=env,
        timeout=150,
    )
    assert proc.returncode == 1, proc.stdout[-3000:]
    assert "replay-peer: diverged:" in proc.stdout
    assert "required node /replay_peer exited with code 1" in proc.stdout
    # the live planner made the recorded decisions up to the one regress names
    recorded = [(d.action, d.observation) for d in load_session(SESSIONS["B"]).decisions]
    assert _steps(proc.stdout)[: diff.step] == recorded[: diff.step]


def test_planner_across_two_routers(tmp_path):
    """Multi-host layout: one 'hrc-bridge core --router' per host; the planner on host 1, the
    (recorded) robot and human on host 2; the routers connect over loopback ports."""
    p1, p2 = free_port(), free_port()
    base = {k: v for k, v in os.environ.items() if k != "HRC_BRIDGE_ZENOH_CONFIG"}
    params = [
        "--param",
        "/use_sim_time=true",
        "--param",
        "/action_provider/objects_left={table_top: 200, leg_1: 150, leg_2: 151, leg_3: 152, leg_4: 153}",
        "--param",
        "/action_provider/objects_right={screwdriver: 1, screws_box: 2, brackets_box: 3}",
    ]
    env1 = {**base, "HRC_BRIDGE_ZENOH_PORT": str(p1)}
    env2 = {**base, "HRC_BRIDGE_ZENOH_PORT": str(p2)}
    procs = []

    def start(args, env):
        p = subprocess.Popen(
            [sys.executable, "-m", "hrc_bridge", *args],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        procs.append(p)
        return p

    try:
        start(["core", "--router", "--listen", f"tcp/127.0.0.1:{p1}", *params], env1)
        start(
            [
                "core",
                "--router",
                "--listen",
                f"tcp/127.0.0.1:{p2}",
                "--connect",
                f"tcp/127.0.0.1:{p1}",
                *params,
            ],
            env2,
        )
        peer = start(["replay-peer", str(SESSIONS["A"]), "--speed", "40", "--idle-exit", "3"], env2)
        planner = start(
            [
                "supportive-controller",
                str(tmp_path),
                "multihost",
                "--from-bag",
                str(SESSIONS["A"]),
                "--service-timeout",
                "20",
            ],
            env1,
        )
        out, _ = planner.communicate(timeout=150)
        assert planner.returncode == 0, out[-3000:]
        recorded = [(d.action, d.observation) for d in load_session(SESSIONS["A"]).decisions]
        assert [(a, o) for a, o in re.findall(r"step \d+: (.+?) -> (\S+) ", out)] == recorded
        peer_out, _ = peer.communicate(timeout=30)
        assert peer.returncode == 0 and "no divergence" in peer_out, peer_out[-2000:]
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
