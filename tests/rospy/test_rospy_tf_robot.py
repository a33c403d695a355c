"""tf2_ros over our robot's real ``/tf``: ``hrc-bridge action-provider`` (the simulated Baxter)
publishes its links, a tf2 user program run under ``hrc-bridge exec`` looks them up."""

from __future__ import annotations

import sys
from pathlib import Path

PROGRAM = Path(__file__).parent / "programs" / "tf_robot.py"


def test_tf2_ros_looks_up_the_robots_tf(ros_graph):
    ros_graph.spawn([sys.executable, "-m", "hrc_bridge", "action-provider", "--no-render-worker", "--no-tts",
                     "--camera-rate", "1"], name="action_provider")
    user = ros_graph.spawn([sys.executable, "-m", "hrc_bridge", "exec", "--", "python", str(PROGRAM)],
                           name="tf_user")
    assert user.wait(150) == 0, user.stdout() + user.stderr()
    lines = user.stdout().splitlines()
    assert "latest base left_gripper True" in lines
    assert "at stamp equal True True" in lines
    assert any(line.startswith("hands apart ") for line in lines), lines
    assert "camera True" in lines
