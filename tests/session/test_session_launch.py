"""hrc_bridge.launch: the roslaunch XML subset, its errors, and process supervision (real processes)."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from hrc_bridge import launch
from hrc_bridge.launch import LaunchConfig, Launcher, LaunchError, NodeSpec, load_launch
from hrc_bridge.resources import launch_dir

SCRIPTS = launch_dir()


def write(tmp_path: Path, name: str, body: str) -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body).lstrip())
    return path


# --- the shipped launch files -------------------------------------------------------------------


def test_supportive_launch_mirrors_the_original():
    config = load_launch(SCRIPTS / "supportive.launch", {"condition": "B", "seed": "7"})
    names = [n.name for n in config.nodes]
    assert names == [
        "/record_session",
        "/baxter_aruco_left",
        "/hsv_detector",
        "/modular_action_provider",
        "/builder",
        "/supportive_controller",
    ]
    p = config.params
    assert config.get("/action_provider/objects_left") == {
        "table_top": 200,
        "leg_1": 150,
        "leg_2": 151,
        "leg_3": 152,
        "leg_4": 153,
    }
    assert config.get("/action_provider/objects_right") == {
        "screwdriver": 1,
        "screws_box": 2,
        "brackets_box": 3,
    }
    assert config.get("/hsv_detector/objects_db")["screwdriver"]["HSV"]["H"] == [160, 10]
    assert p["/hsv_detector/area_threshold"] == 250
    assert p["/baxter_aruco_left/marker_size"] == 0.05
    assert p["/baxter_aruco_left/image_is_rectified"] is True
    assert p["/baxter_display/onscreen_duration"] == 16.0
    assert p["/print_level"] == 0 and p["/action_provider/use_robot"] is True
    provider = config.node("modular_action_provider")
    assert "/markers/left:=/baxter_aruco_left/markers" in provider.argv
    assert "/markers/right:=/hsv_detector/objects" in provider.argv
    assert provider.argv[provider.argv.index("-m") + 2] == "action-provider" and provider.respawn
    aruco = config.node("baxter_aruco_left")
    assert "image:=/cameras/left_hand_camera/image" in aruco.argv and aruco.respawn
    planner = config.node("supportive_controller")
    assert planner.required and "--faithful" not in planner.argv
    assert ["--condition", "B", "--seed", "7"] == config.node("builder").argv[4:8]
    skipped = {spec.name for spec, _ in config.skipped}
    assert {
        "/image_view_hsv",
        "/image_view_AR_left",
        "/baxter_display",
        "/svox_tts",
        "/speech_to_text",
    } == skipped
    assert {"hrc_bridge", "svox_tts", "ros_speech2text"} <= set(config.packages)
    faithful = load_launch(SCRIPTS / "supportive.launch", {"faithful": "true", "record": "false"})
    assert "--faithful" in faithful.node("supportive_controller").argv
    assert "/record_session" not in [n.name for n in faithful.nodes]


# --- the XML subset -----------------------------------------------------------------------------


def test_args_params_groups_includes(tmp_path, monkeypatch):
    monkeypatch.setenv("HRC_TEST_LAUNCH_VAR", "from-env")
    write(
        tmp_path,
        "inner.launch",
        """
        <launch>
          <arg name="who"/>
          <arg name="fixed" value="1"/>
          <param name="who" value="$(arg who)" type="str"/>
          <node pkg="hrc_bridge" type="builder" name="b" ns="deep"/>
        </launch>
    """,
    )
    top = write(
        tmp_path,
        "top.launch",
        """
        <launch>
          <arg name="arm" default="left"/>
          <arg name="n" default="3"/>
          <param name="a/int" value="$(arg n)"/>
          <param name="a/float" value="1e-3"/>
          <param name="a/str" value="007x"/>
          <param name="a/forced" value="12" type="str"/>
          <param name="a/env" value="$(env HRC_TEST_LAUNCH_VAR)-$(optenv HRC_NOT_SET fallback word)"/>
          <param name="a/eval" value="$(eval int(n) * 2 + len(arm))"/>
          <param name="a/dir" value="$(dirname)"/>
          <param name="skipped" value="x" if="false"/>
          <param name="kept" value="y" unless="false"/>
          <rosparam param="db">
            "leg_1": 150
            <!-- a comment splits the text -->
            "leg_2": 151
          </rosparam>
          <rosparam ns="yaml">{x: [1, 2], y: {z: true}}</rosparam>
          <group ns="g1">
            <remap from="in" to="/out"/>
            <env name="HRC_X" value="1"/>
            <node pkg="hrc_bridge" type="builder" name="n1" args="--a 'b c'">
              <param name="~priv" value="2"/>
              <param name="rel" value="3"/>
              <rosparam>{k: v}</rosparam>
            </node>
            <include file="inner.launch" ns="inc"><arg name="who" value="$(arg arm)"/></include>
          </group>
        </launch>
    """,
    )
    config = load_launch(top, {"n": "5"})
    p = config.params
    assert p["/a/int"] == 5 and p["/a/float"] == 0.001 and p["/a/str"] == "007x" and p["/a/forced"] == "12"
    assert p["/a/env"] == "from-env-fallback word"
    assert p["/a/eval"] == 14 and p["/a/dir"] == str(tmp_path)
    assert "/skipped" not in p and p["/kept"] == "y"
    assert config.get("/db") == {"leg_1": 150, "leg_2": 151}
    assert p["/yaml/x"] == [1, 2] and config.get("/yaml/y") == {"z": True}
    assert p["/g1/n1/priv"] == 2 and p["/g1/n1/rel"] == 3 and p["/g1/n1/k"] == "v"
    assert p["/g1/inc/who"] == "left"
    n1 = config.node("/g1/n1")
    assert n1.argv[-5:] == ["--a", "b c", "in:=/out", "__name:=n1", "__ns:=/g1"]
    assert n1.env == {"HRC_X": "1", "ROS_NAMESPACE": "/g1"}
    inner = config.node("/g1/inc/deep/b")
    assert "in:=/out" in inner.argv and inner.env["ROS_NAMESPACE"] == "/g1/inc/deep"
    assert config.args == {"arm": "left", "n": "5"}


@pytest.mark.parametrize(
    ("body", "line", "message"),
    [
        (
            '<launch>\n  <node pkg="nope" type="thing" name="x"/>\n</launch>',
            2,
            "unknown node type nope/thing",
        ),
        (
            '<launch>\n\n  <param name="a" value="$(arg missing)"/>\n</launch>',
            3,
            "arg 'missing' is not declared",
        ),
        (
            '<launch>\n  <arg name="need"/>\n  <param name="a" value="$(arg need)"/>\n</launch>',
            3,
            "arg 'need' is required: pass need:=VALUE",
        ),
        ('<launch>\n  <node pkg="hrc_bridge" type="builder" name="x">\n</launch>', 3, "malformed XML"),
        ("<launch>\n  <frobnicate/>\n</launch>", 2, "unknown tag <frobnicate>"),
        ('<launch>\n  <param name="a" value="x" type="int"/>\n</launch>', 2, "is not a valid int"),
        ('<launch>\n  <param name="a" command="xacro x"/>\n</launch>', 2, "command= is not supported"),
        ('<launch>\n  <node pkg="hrc_bridge" type="builder"/>\n</launch>', 2, "needs a 'name' attribute"),
        ('<launch>\n  <include file="missing.launch"/>\n</launch>', 2, "does not exist"),
        ("<launch>\n  <rosparam>\n    a: [1\n  </rosparam>\n</launch>", 4, "invalid YAML"),
        (
            '<launch>\n  <node pkg="hrc_bridge" type="builder" name="x" respawn="maybe"/>\n</launch>',
            2,
            "is not a boolean",
        ),
        (
            '<launch>\n  <param name="a" value="$(foo bar)"/>\n</launch>',
            2,
            "unknown or malformed substitution",
        ),
    ],
)
def test_bad_input_names_file_and_line(tmp_path, body, line, message):
    path = tmp_path / "bad.launch"
    path.write_text(body)
    with pytest.raises(LaunchError) as info:
        load_launch(path)
    assert str(info.value).startswith(f"{path}:{line}: "), str(info.value)
    assert message in str(info.value)
    # the command prints the same as one line and exits non-zero, without a traceback
    proc = subprocess.run(
        [sys.executable, "-m", "hrc_bridge", "launch", str(path), "--nodes"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 1
    assert (
        proc.stderr.count("\n") == 1 and f"{path}:{line}: " in proc.stderr and "Traceback" not in proc.stderr
    )


def test_arg_passing_errors(tmp_path):
    write(
        tmp_path,
        "child.launch",
        '<launch>\n<arg name="fixed" value="1"/>\n<arg name="free" default="2"/>\n</launch>',
    )
    top = write(
        tmp_path,
        "top.launch",
        """
        <launch>
          <include file="child.launch">
            <arg name="typo" value="1"/>
          </include>
        </launch>
    """,
    )
    with pytest.raises(LaunchError, match=r"top.launch:2: unused args \[typo\]"):
        load_launch(top)
    top.write_text(
        '<launch>\n<include file="child.launch"><arg name="fixed" value="3"/></include>\n</launch>'
    )
    with pytest.raises(LaunchError, match=r"child.launch:2: arg 'fixed' has a fixed value"):
        load_launch(top)
    with pytest.raises(LaunchError, match=r"unused args \[nope\]"):
        load_launch(tmp_path / "child.launch", {"nope": "1"})
    with pytest.raises(LaunchError, match="expected NAME:=VALUE"):
        launch.parse_cli_args(["oops"])


def test_cli_dump_params_and_pkg_file_form():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "hrc_bridge",
            "launch",
            "hrc_bridge",
            "modular_furniture.launch",
            "--dump-params",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "/action_provider/objects_right/screwdriver: 1\n" in proc.stdout


# --- supervision: real processes, no parameter server needed ----------------------------------


def _spec(name: str, code: str, **kw) -> NodeSpec:
    return NodeSpec(
        name=name, pkg="test", type="python", argv=[sys.executable, "-c", code], output="screen", **kw
    )


def _run(config: LaunchConfig, timeout: float, **kw) -> tuple[Launcher, str, float]:
    out = io.StringIO()
    launcher = Launcher(config, param_server="off", out=out, **kw)
    start = time.monotonic()
    try:
        launcher.start()
        launcher.spin(timeout=timeout)
    finally:
        launcher.shutdown()
    return launcher, out.getvalue(), time.monotonic() - start


def test_required_node_stops_the_launch_and_output_is_prefixed(tmp_path):
    config = LaunchConfig(
        nodes=[
            _spec("/sleeper", "import time; time.sleep(60)"),
            _spec("/main", "print('hello from main', flush=True); import sys; sys.exit(3)", required=True),
        ]
    )
    launcher, out, took = _run(config, timeout=30, log_dir=tmp_path)
    assert launcher.exit_code == 3 and "required node /main" in launcher.exit_reason
    assert "[main] hello from main" in out
    assert took < 20
    assert (tmp_path / "main.log").read_text() == "hello from main\n"
    assert all(p.popen is None or p.popen.poll() is not None for p in launcher.procs)


def test_respawn_restarts_a_dying_node(tmp_path):
    counter = tmp_path / "count"
    code = f"p = {str(counter)!r}; open(p, 'a').write('x'); raise SystemExit(len(open(p).read()))"
    config = LaunchConfig(
        nodes=[
            _spec("/flaky", code, respawn=True, respawn_delay=0.1),
            _spec(
                "/main",
                f"import os, time\np = {str(counter)!r}\n"
                "while len(open(p).read() if os.path.exists(p) else '') < 3: time.sleep(0.05)",
                required=True,
            ),
        ]
    )
    launcher, out, _ = _run(config, timeout=30)
    assert launcher.exit_code == 0, out
    assert launcher.restarts("flaky") >= 2
    assert "respawning /flaky" in out


def test_shutdown_escalates_sigint_sigterm_sigkill():
    stubborn = (
        "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); "
        "signal.signal(signal.SIGTERM, signal.SIG_IGN); print('ready', flush=True); time.sleep(60)"
    )
    polite = ("import time\ntry:\n print('ready', flush=True)\n time.sleep(60)\nexcept KeyboardInterrupt:\n"
              " print('bye', flush=True)")
    config = LaunchConfig(nodes=[_spec("/stubborn", stubborn), _spec("/polite", polite)])
    out = io.StringIO()
    launcher = Launcher(config, param_server="off", out=out, sigint_timeout=0.5, sigterm_timeout=0.5)
    launcher.start()
    deadline = time.monotonic() + 20
    while not ("[stubborn] ready" in out.getvalue() and "[polite] ready" in out.getvalue()) and (
        time.monotonic() < deadline
    ):
        time.sleep(0.05)
    time.sleep(0.3)
    pids = [p.popen.pid for p in launcher.procs]
    start = time.monotonic()
    launcher.shutdown()
    assert time.monotonic() - start < 10
    assert "[polite] bye" in out.getvalue()
    assert "sending SIGTERM" in out.getvalue() and "sending SIGKILL" in out.getvalue()
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
