"""The README's recipes, run as written.

Every fenced ``sh`` block that follows a ``<!-- recipe: NAME -->`` line in README.md is one recipe.
The test runs it with ``bash -e`` in a temporary folder that looks like a checkout (``bags/`` is the
shipped bags), on a loopback graph of its own (``HRC_BRIDGE_ZENOH_PORT``), and checks what it
printed. Variables the recipes leave to the user (``BAG``, ``ROS_MASTER_URI``, ``PLANNER_ARGS``)
are set here the way a user would set them. Every process a recipe starts is stopped afterwards.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import oracle
import pytest

from hrc_bridge.resources import bags_dir

README = Path(__file__).resolve().parents[2] / "README.md"
HERE = Path(__file__).resolve().parent
RECIPE = re.compile(r"<!-- recipe: (\w+) -->\n```sh\n(.*?)```", re.S)


def recipes() -> dict[str, str]:
    """NAME -> shell text of every recipe in README.md."""
    return dict(RECIPE.findall(README.read_text(encoding="utf-8")))


def run_recipe(name: str, tmp_path: Path, env: dict[str, str] | None = None,
               timeout: float = 240) -> subprocess.CompletedProcess:
    """Run recipe ``name`` in ``tmp_path`` (holding ``bags/``); kill whatever it left running."""
    (tmp_path / "bags").symlink_to(bags_dir(), target_is_directory=True)
    full_env = {**os.environ, "HRC_BRIDGE_ZENOH_PORT": str(oracle.free_port()), **(env or {})}
    out_path, err_path = tmp_path / f"{name}.out", tmp_path / f"{name}.err"
    with open(out_path, "w") as out_file, open(err_path, "w") as err_file:
        proc = subprocess.Popen(["bash", "-e", "-c", recipes()[name]], cwd=tmp_path, env=full_env,
                                stdout=out_file, stderr=err_file, start_new_session=True)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        printed = f"{out_path.read_text()}\n{err_path.read_text()}"
        pytest.fail(f"recipe {name} did not finish in {timeout} s:\n{printed}")
    finally:
        _stop_group(proc)
    out, err = out_path.read_text(), err_path.read_text()
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _stop_group(proc: subprocess.Popen) -> None:
    """SIGTERM the recipe's process group (a launcher then stops its own nodes), SIGKILL what is left."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    deadline = time.monotonic() + 15.0
    while _group_alive(proc.pid) and time.monotonic() < deadline:
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=0.2)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def test_readme_has_the_recipes():
    assert set(recipes()) >= {"replay_baxter_bag", "replay_session", "planner_on_ros1", "regress_cli",
                              "regress_pytest"}


def test_replay_a_bag_recorded_on_a_real_baxter(tmp_path):
    bag = tmp_path / "baxter.bag"
    subprocess.run([sys.executable, str(HERE / "baxter_bag.py"), str(bag)], check=True, timeout=120,
                   capture_output=True)
    work = tmp_path / "work"
    work.mkdir()
    done = run_recipe("replay_baxter_bag", work, {"BAG": str(bag)})
    assert done.returncode == 0, done.stderr
    assert re.search(r"^3$", done.stdout, re.M), done.stdout  # grep -c: the marker in all 3 arrays
    markers = (work / "markers.txt").read_text()
    # stamped with the bag's time (2017), not the wall clock
    assert re.findall(r"secs: (\d+)", markers)[0].startswith("15000000"), markers


def test_replay_a_recorded_session_against_the_planner(tmp_path):
    done = run_recipe("replay_session", tmp_path, timeout=400)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]


ROS_ROBOT = (HERE.parent / "ros1_bridge" / "test_ros1_bridge_planner.py").read_text()


@oracle.requires_ros1
def test_the_planner_against_a_robot_on_a_ros1_graph(tmp_path):
    robot_code = re.search(r'ROS_ROBOT = r"""(.*?)"""', ROS_ROBOT, re.S).group(1)
    left = {"table_top": 200, "leg_1": 150, "leg_2": 151, "leg_3": 152, "leg_4": 153}
    right = {"screwdriver": 1, "screws_box": 2, "brackets_box": 3}
    with oracle.roscore(tmp_path) as ros_env:
        argv = [oracle.SYSTEM_PYTHON, "-c", robot_code, json.dumps(left), json.dumps(right)]
        robot = subprocess.Popen(argv, env=ros_env, stdout=subprocess.PIPE, text=True, start_new_session=True)
        try:
            assert robot.stdout.readline().strip() == "ready"
            work = tmp_path / "work"
            work.mkdir()
            done = run_recipe("planner_on_ros1", work, {
                "ROS_MASTER_URI": ros_env["ROS_MASTER_URI"], "ROS_HOME": ros_env["ROS_HOME"],
                "PLANNER_ARGS": "--max-steps 3 --service-timeout 30 --call-timeout 30"})
        finally:
            os.killpg(robot.pid, signal.SIGKILL)
            robot_calls = robot.communicate()[0]
    # --max-steps 3 ends the session early: the controller says so and exits 1
    assert "aborting: no end after 3 decisions" in done.stdout + done.stderr, done.stdout + done.stderr
    assert "step 2:" in done.stdout + done.stderr
    assert "call left" in robot_calls or "call right" in robot_calls, robot_calls


def test_regress_from_the_command_line(tmp_path):
    done = run_recipe("regress_cli", tmp_path)
    assert done.returncode == 0, done.stderr
    assert "identical" in done.stdout
    assert "differs: exit 1" in done.stdout


def test_regress_with_the_pytest_plugin(tmp_path):
    done = run_recipe("regress_pytest", tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "1 passed" in done.stdout
