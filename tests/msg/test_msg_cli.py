"""``hrc-bridge msg|srv show|md5|list|package|packages`` against Debian's rosmsg / rossrv."""

from __future__ import annotations

import json
import subprocess
import sys

import oracle
import pytest

import hrc_bridge.msg as m
from hrc_bridge.tools.rosmsg import msg_main, srv_main

SHOW_MSGS = ["sensor_msgs/Image", "baxter_core_msgs/EndEffectorState", "geometry_msgs/PoseArray",
             "sensor_msgs/JoyFeedbackArray", "human_robot_collaboration_msgs/ArmState",
             "aruco_msgs/MarkerArray", "baxter_core_msgs/EndpointState", "tf2_msgs/TFMessage"]
SHOW_SRVS = ["human_robot_collaboration_msgs/DoAction", "baxter_core_msgs/SolvePositionIK", "svox_tts/Speech"]


def _run(main, argv, capsys) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_msg_cli_show_md5_list(capsys):
    code, out, _ = _run(msg_main, ["show", "std_msgs/Header"], capsys)
    assert code == 0 and out == "uint32 seq\ntime stamp\nstring frame_id\n\n"
    code, out, _ = _run(msg_main, ["show", "geometry_msgs/PoseStamped"], capsys)
    assert "  geometry_msgs/Point position\n    float64 x\n" in out
    code, out, _ = _run(msg_main, ["md5", "sensor_msgs/Image"], capsys)
    assert out == "060021388200f6f0f447d0fcd9c64743\n"
    code, out, _ = _run(msg_main, ["list"], capsys)
    listed = out.split()
    assert "std_msgs/String" in listed and "nav_msgs/Odometry" in listed and listed == sorted(listed)
    assert "human_robot_collaboration_msgs/DoActionRequest" not in listed
    code, out, _ = _run(srv_main, ["list"], capsys)
    assert "human_robot_collaboration_msgs/DoAction" in out.split()
    code, out, _ = _run(msg_main, ["package", "aruco_msgs"], capsys)
    assert out == "aruco_msgs/Marker\naruco_msgs/MarkerArray\n"
    code, out, _ = _run(srv_main, ["packages"], capsys)
    assert "svox_tts" in out.split()
    code, out, _ = _run(msg_main, ["show", "Header"], capsys)
    assert out.startswith("[std_msgs/Header]:\nuint32 seq\n")
    code, out, _ = _run(srv_main, ["md5", "human_robot_collaboration_msgs/DoAction"], capsys)
    assert out == "471f026e42cf92381858b42e43351d2a\n"


@pytest.mark.parametrize(
    ("main", "argv", "needle"),
    [
        (msg_main, ["show", "nope_msgs/Nope"], "nope_msgs/Nope"),
        (msg_main, ["md5", "nope_msgs/Nope"], "nope_msgs/Nope"),
        (msg_main, ["show", "Nope"], "Nope"),
        (srv_main, ["show", "std_msgs/String"], "std_msgs/String"),
        (msg_main, ["show", "std_msgs::String"], "::"),
        (msg_main, ["package", "nope_msgs"], "nope_msgs"),
        (msg_main, ["show", "-b", "/nonexistent.bag", "std_msgs/String"], "does not exist"),
    ],
)
def test_msg_cli_errors_are_one_line(main, argv, needle, capsys):
    code, out, err = _run(main, argv, capsys)
    assert code == 1 and out == ""
    assert needle in err and err.count("\n") == 1


def test_msg_cli_usage_error_one_line():
    result = subprocess.run([sys.executable, "-m", "hrc_bridge", "msg", "bogus"], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 2 and result.stderr.count("\n") == 1


def test_msg_cli_show_from_bag(tmp_path, capsys):
    from rosbags.rosbag1 import Writer

    path = tmp_path / "t.bag"
    cls = m.get_message_class("aruco_msgs/MarkerArray")
    with Writer(path) as writer:
        conn = writer.add_connection("/markers", "aruco_msgs/msg/MarkerArray", msgdef=cls._full_text,
                                     md5sum=cls._md5sum)
        writer.write(conn, 1, m.serialize(cls()))
    code, out, _ = _run(msg_main, ["show", "-b", str(path), "aruco_msgs/MarkerArray"], capsys)
    expected = _run(msg_main, ["show", "aruco_msgs/MarkerArray"], capsys)[1]
    assert code == 0 and out == expected
    code, out, _ = _run(msg_main, ["show", "-r", "-b", str(path), "aruco_msgs/MarkerArray"], capsys)
    assert out == cls._full_text + "\n"


_ROSMSG_SIDE = r"""
import json, sys
import rosmsg, rospkg
types = json.loads(sys.stdin.read())
out = {'msg': {}, 'raw': {}, 'srv': {}, 'md5': {}}
rospack = rospkg.RosPack()
for t in types['msg']:
    out['msg'][t] = rosmsg.get_msg_text(t, rospack=rospack)
    out['raw'][t] = rosmsg.get_msg_text(t, raw=True, rospack=rospack)
for t in types['srv']:
    out['srv'][t] = rosmsg.get_srv_text(t, rospack=rospack)
print(json.dumps(out))
"""


@oracle.requires_ros1
def test_msg_cli_matches_rosmsg_and_rossrv(capsys):
    payload = json.dumps({"msg": SHOW_MSGS, "srv": SHOW_SRVS}).encode()
    result = oracle.run_py(_ROSMSG_SIDE, input=payload)
    assert result.returncode == 0, result.stderr.decode()[-2000:]
    theirs = json.loads(result.stdout)
    for t in SHOW_MSGS:
        # rosmsg show prints get_msg_text(...) with print(): one more newline
        assert _run(msg_main, ["show", t], capsys)[1] == theirs["msg"][t] + "\n", t
        assert _run(msg_main, ["show", "-r", t], capsys)[1] == theirs["raw"][t] + "\n", t
    for t in SHOW_SRVS:
        assert _run(srv_main, ["show", t], capsys)[1] == theirs["srv"][t] + "\n", t


@oracle.requires_ros1
def test_msg_cli_real_rosmsg_command_output(capsys):
    env = oracle.base_env()
    for tool, main, t in (("rosmsg", msg_main, "sensor_msgs/Image"),
                          ("rossrv", srv_main, "human_robot_collaboration_msgs/DoAction")):
        for verb in ("show", "md5"):
            real = subprocess.run([f"/usr/bin/{tool}", verb, t], capture_output=True, text=True, env=env,
                                  timeout=60)
            assert real.returncode == 0, real.stderr
            assert _run(main, [verb, t], capsys)[1] == real.stdout, (tool, verb)
