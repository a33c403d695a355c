"""``hrc_bridge.actionlib`` is laid out as ROS actionlib: the same modules, the same public names,
and it stands on the transport layer (never on the ``rospy`` facade)."""

from __future__ import annotations

import ast
import importlib
import json
import shutil
import subprocess
from pathlib import Path

import pytest

import hrc_bridge.actionlib as ours

PACKAGE = Path(ours.__file__).parent
#: ROS actionlib's modules (``msg`` is the message package; ``handle_tracker_deleter`` has no
#: counterpart here: a server goal's handle is never garbage collected, see status_tracker)
ROS_MODULES = ("action_client", "action_server", "exceptions", "goal_id_generator", "server_goal_handle",
               "simple_action_client", "simple_action_server", "status_tracker")
ROS_NAMES = """
import actionlib, json, pkgutil
print(json.dumps({"modules": sorted(m.name for m in pkgutil.iter_modules(actionlib.__path__)),
                  "names": sorted(n for n in dir(actionlib) if not n.startswith("_") and n[0].isupper()
                                  or n in ("get_name_of_constant", "nop_cb"))}))
"""


def test_actionlib_has_ros_modules_and_names():
    for name in ROS_MODULES:
        importlib.import_module(f"hrc_bridge.actionlib.{name}")
    for name in ("SimpleActionServer", "SimpleActionClient", "ActionServer", "ActionClient", "GoalStatus",
                 "CommState", "SimpleGoalState", "TerminalState", "ClientGoalHandle", "ServerGoalHandle",
                 "GoalIDGenerator", "StatusTracker", "CommStateMachine", "GoalManager", "ActionException"):
        assert name in ours.__all__ and getattr(ours, name) is not None, name
    assert ours.GoalStatus.to_string(ours.GoalStatus.SUCCEEDED) == "SUCCEEDED"
    assert ours.CommState.to_string(ours.CommState.LOST) == "LOST"


@pytest.mark.skipif(shutil.which("/usr/bin/python3") is None, reason="no Debian python")
def test_actionlib_names_match_debian_actionlib():
    run = subprocess.run(["/usr/bin/python3", "-c", ROS_NAMES], capture_output=True, text=True, timeout=60)
    if run.returncode != 0:
        pytest.skip(f"Debian's actionlib is not installed: {run.stderr.strip()[-200:]}")
    ros = json.loads(run.stdout)
    missing_modules = set(ros["modules"]) - set(ROS_MODULES) - {"msg", "handle_tracker_deleter"}
    assert not missing_modules
    missing = set(ros["names"]) - set(dir(ours)) - {"HandleTrackerDeleter"}
    assert not missing, missing


def test_actionlib_imports_the_transport_not_the_rospy_facade():
    for path in sorted(PACKAGE.glob("*.py")):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                names = [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            assert not any(n == "hrc_bridge.rospy" or n.startswith("hrc_bridge.rospy.") for n in names), path
            if isinstance(node, ast.ImportFrom) and node.module == "hrc_bridge":
                assert "rospy" not in {a.name for a in node.names}, path
        top = {id(n) for n in tree.body}
        nested = [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))
                  and id(n) not in top and not _under_type_checking(tree, n)]
        assert not nested, f"{path.name}: imports inside functions"


def _under_type_checking(tree: ast.Module, target: ast.AST) -> bool:
    for node in tree.body:
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            if any(child is target for child in ast.walk(node)):
                return True
    return False
