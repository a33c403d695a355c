"""Packages found as ROS finds them: $(find pkg), 'launch PKG FILE', rosrun, users' own nodes, the
stand-ins, and the original system's launch files (built in a temporary folder) run unmodified."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from hrc_bridge.launch import LaunchError, find_launch_file, load_launch
from hrc_bridge.launch.config import NODE_TYPES
from hrc_bridge.rospack import ON_PATH, STAND_IN, RosPack, find_node, stand_ins
from hrc_bridge.testing.graph import free_port

HRC = [sys.executable, "-m", "hrc_bridge"]


def _env(src: Path, **extra: str) -> dict[str, str]:
    drop = ("HRC_BRIDGE_ZENOH_CONFIG", "HRC_BRIDGE_PACKAGE_PATH")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(ROS_PACKAGE_PATH=str(src), HRC_BRIDGE_ZENOH_PORT=str(free_port()), PYTHONUNBUFFERED="1")
    env["HRC_BRIDGE_ROSBRIDGE_PORT"] = str(free_port())
    env.update(extra)
    return env


def _load(src: Path, file: str, **kw):
    rospack = RosPack([src])
    path, _ = find_launch_file(["human_robot_collaboration", file], rospack)
    return load_launch(path, rospack=rospack, **kw)


def test_stand_ins_ship_the_included_launch_files():
    assert stand_ins() == ["ros_speech2text", "rosbridge_server", "svox_tts"]
    rospack = RosPack([])
    for pkg, file in [
        ("rosbridge_server", "launch/rosbridge_websocket.launch"),
        ("svox_tts", "launch/svox_tts.launch"),
        ("ros_speech2text", "launch/ros_speech2text.launch"),
    ]:
        package = rospack.find(pkg)
        assert package.source == STAND_IN and (package.path / file).is_file()


def test_original_modular_furniture_resolves_packages_and_nodes(workspace):
    config = _load(workspace, "modular_furniture.launch", commands=lambda name: False)
    sources = {name: p.source for name, p in config.packages.items()}
    assert sources == {
        "human_robot_collaboration": ON_PATH,
        "rosbridge_server": STAND_IN,
        "svox_tts": STAND_IN,
        "ros_speech2text": STAND_IN,
    }
    names = [n.name for n in config.nodes]
    assert names == ["/baxter_aruco_left", "/hsv_detector", "/modular_action_provider"]
    skipped = {spec.name: why for spec, why in config.skipped}
    assert set(skipped) == {
        "/image_view_AR_left",
        "/baxter_display",
        "/rosbridge_websocket",
        "/rosapi",
        "/image_view_hsv",
        "/svox_tts",
        "/speech_to_text",
    }
    assert "'hrc-bridge rosbridge' is not available" in skipped["/rosbridge_websocket"]
    hrc = workspace / "human_robot_collaboration"
    assert config.params["/baxter_display/mic_icon_file"] == str(hrc / "img" / "mic_icon.jpg")
    assert config.params["/baxter_display/onscreen_duration"] == 16.0
    assert config.params["/rosbridge_websocket/address"] == "127.0.0.1"
    provider = config.node("modular_action_provider")
    assert provider.argv[2:4] == ["hrc_bridge", "action-provider"]
    assert "/markers/right:=/hsv_detector/objects" in provider.argv


def test_rosbridge_node_runs_our_server_once_registered(workspace):
    config = _load(workspace, "modular_furniture.launch", commands=lambda name: name == "rosbridge")
    node = config.node("rosbridge_websocket")
    assert node.argv[2:4] == ["hrc_bridge", "rosbridge"] and "__name:=rosbridge_websocket" in node.argv
    # its private params reach it through the parameter server, as for any node
    assert isinstance(config.params["/rosbridge_websocket/port"], int)


def test_real_package_on_the_path_wins_over_the_stand_in(workspace, package_xml):
    svox = workspace / "svox_tts"
    (svox / "launch").mkdir(parents=True)
    (svox / "package.xml").write_text(package_xml.format(name="svox_tts"))
    (svox / "launch" / "svox_tts.launch").write_text(
        '<launch>\n  <param name="svox_tts/real" value="1"/>\n'
        '  <node pkg="svox_tts" type="svox_tts" name="svox_tts"/>\n</launch>\n'
    )
    config = _load(workspace, "modular_furniture.launch", commands=lambda name: False)
    package = config.packages["svox_tts"]
    assert package.source == ON_PATH and package.path == svox
    assert package.describe() == f"svox_tts: {svox} (package path; wins over hrc_bridge's stand-in)"
    assert config.params["/svox_tts/real"] == 1 and "/svox_tts/pitch" not in config.params


@pytest.mark.parametrize(
    ("file", "node_type"),
    [
        ("flatpack_furniture.launch", "human_robot_collaboration/flatpack_action_provider"),
        ("tower_building.launch", "human_robot_collaboration/tower_action_provider"),
        ("chair_task.launch", "human_robot_collaboration/chair_task_action_provider"),
    ],
)
def test_other_original_tasks_stop_naming_the_node_type(workspace, file, node_type):
    proc = subprocess.run(
        [*HRC, "launch", "human_robot_collaboration", file, "--nodes"],
        env=_env(workspace),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr
    path = workspace / "human_robot_collaboration" / "launch" / file
    short = node_type.split("/")[1]
    line = 1 + next(i for i, text in enumerate(path.read_text().splitlines()) if f'type="{short}"' in text)
    expected = f"hrc-bridge launch: {path}:{line}: node type {node_type} has no counterpart"
    assert proc.stderr.startswith(expected)


def test_original_launch_and_rosrun_bring_up_robot_and_planner_script(workspace, tmp_path):
    """'launch human_robot_collaboration modular_furniture.launch' brings up the robot side; 'rosrun
    human_robot_collaboration supportive.py PATH USER' runs a planner script of the original's shape
    (catkin module import, DoAction and Speech services, the launch file's params) against it."""
    env = _env(workspace)
    log = tmp_path / "launch.out"
    with open(log, "wb") as out:
        launch = subprocess.Popen(
            [*HRC, "launch", "human_robot_collaboration", "modular_furniture.launch"],
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    try:
        run = subprocess.run(
            [*HRC, "rosrun", "human_robot_collaboration", "supportive.py", str(tmp_path), "u1"],
            env=env,
            capture_output=True,
            text=True,
            timeout=180,
        )
        transcript = log.read_text()
        assert run.returncode == 0, run.stderr[-3000:] + transcript[-3000:]
        assert "left actions: get, get_pass, home, pass, release" in run.stdout
        assert "right actions: cleanup, get, get_pass, hold_leg, hold_top, home, pass, release" in run.stdout
        assert "Found ['leg_1', 'leg_2', 'leg_3', 'leg_4', 'table_top'] on left" in run.stdout
        assert "said: True" in run.stdout
        assert '"node": "/supportive_controller"' in (tmp_path / "timer-u1.json").read_text()
        hrc = workspace / "human_robot_collaboration"
        assert f"[launch] package human_robot_collaboration: {hrc} (package path)" in transcript
        assert "[launch] package svox_tts: hrc_bridge's stand-in" in transcript
        assert "[launch] started /modular_action_provider" in transcript
    finally:
        launch.send_signal(2)
        try:
            launch.wait(60)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, 9)
            launch.wait()


USER_NODE = '''\
#!/usr/bin/env python3
import sys
import rospy
from my_pkg.msg import Note
from my_pkg.srv import Echo, EchoResponse

rospy.init_node("talker")
print("name", rospy.get_name(), "ns", rospy.get_namespace(), flush=True)
print("resolved", rospy.resolve_name("chatter"), flush=True)
print("private", rospy.get_param("~rate"), flush=True)
print("argv", " ".join(rospy.myargv(sys.argv)[1:]), flush=True)
print("types", Note._type, Echo._type, EchoResponse(text="x").text, flush=True)
'''


def _user_package(src: Path, package_xml: str) -> Path:
    pkg = src / "my_pkg"
    (pkg / "msg").mkdir(parents=True)
    (pkg / "srv").mkdir()
    (pkg / "scripts").mkdir()
    (pkg / "launch").mkdir()
    (pkg / "package.xml").write_text(package_xml.format(name="my_pkg"))
    (pkg / "msg" / "Note.msg").write_text("string text\nint32 level\n")
    (pkg / "srv" / "Echo.srv").write_text("string text\n---\nstring text\n")
    script = pkg / "scripts" / "talker.py"
    script.write_text(USER_NODE)
    script.chmod(0o755)
    (pkg / "launch" / "talk.launch").write_text(
        textwrap.dedent(
            """\
            <launch>
              <group ns="robot">
                <node pkg="my_pkg" type="talker.py" name="talker" args="--flag" output="log" required="true">
                  <remap from="chatter" to="/news"/>
                  <param name="~rate" value="$(eval 2 + 3)"/>
                </node>
              </group>
              <param name="where" value="$(find my_pkg)"/>
            </launch>
            """
        )
    )
    return pkg


def test_user_node_by_pkg_type_with_screen_remaps_and_private_params(tmp_path, package_xml):
    src = tmp_path / "src"
    pkg = _user_package(src, package_xml)
    assert find_node(pkg, "talker.py") == [pkg / "scripts" / "talker.py"]
    config = load_launch(pkg / "launch" / "talk.launch", rospack=RosPack([src]))
    assert config.params["/where"] == str(pkg)  # $(find pkg) of any package on the path
    proc = subprocess.run(
        [*HRC, "launch", "--screen", "my_pkg", "talk.launch"],
        env=_env(src),
        capture_output=True,
        text=True,
        timeout=120,
    )
    out = proc.stdout
    assert proc.returncode == 0, proc.stderr + out
    assert "[robot/talker] name /robot/talker ns /robot/" in out
    assert "[robot/talker] resolved /news" in out
    assert "[robot/talker] private 5" in out
    assert "[robot/talker] argv --flag" in out
    assert "[robot/talker] types my_pkg/Note my_pkg/Echo x" in out
    assert f"[launch] package my_pkg: {pkg} (package path)" in out
    # without --screen, output="log" stays off the screen
    quiet = subprocess.run(
        [*HRC, "launch", "my_pkg", "talk.launch"], env=_env(src), capture_output=True, text=True, timeout=120
    )
    assert quiet.returncode == 0 and "[robot/talker] name" not in quiet.stdout


def test_rosrun_forms_and_errors(tmp_path, package_xml):
    src = tmp_path / "src"
    _user_package(src, package_xml)
    env = _env(src)
    run = subprocess.run(
        [*HRC, "rosrun", "my_pkg", "talker.py", "__name:=other", "_rate:=3"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    # no parameter server runs: _rate:= sets ~rate as rospy does, locally for the node
    assert "name /other" in run.stdout, run.stderr
    mapped = subprocess.run(
        [*HRC, "rosrun", "human_robot_collaboration", "modular_action_provider", "--help"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert mapped.returncode == 0 and "hrc-bridge action-provider" in mapped.stdout
    for argv, message in [
        (["nope_pkg", "x"], "package 'nope_pkg' not found"),
        (["my_pkg", "missing.py"], "node type my_pkg/missing.py has no counterpart"),
        (["svox_tts", "svox_tts"], "svox_tts/svox_tts: /svox_tts/speech is served by the action provider"),
    ]:
        bad = subprocess.run([*HRC, "rosrun", *argv], env=env, capture_output=True, text=True, timeout=60)
        assert bad.returncode == 1 and bad.stderr.count("\n") == 1 and message in bad.stderr, bad.stderr


def test_launch_pkg_file_errors(workspace):
    rospack = RosPack([workspace])
    with pytest.raises(LaunchError, match=r"package 'nope' not found"):
        find_launch_file(["nope", "x.launch"], rospack)
    with pytest.raises(LaunchError, match=r"no launch file 'x\.launch' in package human_robot_collaboration"):
        find_launch_file(["human_robot_collaboration", "x.launch"], rospack)


def test_node_table_names_counterparts():
    mapped = {k for k, v in NODE_TYPES.items() if not v.skipped}
    assert ("aruco_ros", "marker_publisher") in mapped
    assert ("rosbridge_server", "rosbridge_websocket") in mapped
