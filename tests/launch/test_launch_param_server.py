"""One parameter server per graph: core then launch, launch then core, two launches (real processes)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from hrc_bridge.testing.graph import free_port

HRC = [sys.executable, "-m", "hrc_bridge"]

PROBE = """\
import sys
import rospy

rospy.init_node("probe")
print("name", rospy.get_name(), flush=True)
print("argv", " ".join(sys.argv[1:]), flush=True)
print("param", rospy.get_param("/lp"), rospy.get_param("~priv"), flush=True)
rospy.spin()
"""


def _launch_file(tmp_path: Path, name: str, param: str, value: str) -> Path:
    (tmp_path / "probe.py").write_text(PROBE)
    path = tmp_path / name
    path.write_text(
        textwrap.dedent(
            f"""\
            <launch>
              <param name="{param}" value="{value}"/>
              <node pkg="hrc_bridge" type="exec" name="probe_{param}" output="screen"
                    args="python $(dirname)/probe.py">
                <remap from="in" to="/out"/>
                <param name="priv" value="p_{param}"/>
              </node>
            </launch>
            """
        )
    )
    return path


def _param_get(graph, name: str) -> str:
    proc = subprocess.run([*HRC, "param", "get", name], env=graph.env, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_core_then_launch_loads_into_the_running_server(ros_graph_nocore):
    g = ros_graph_nocore
    core = g.spawn([*HRC, "core"], name="core")
    core.wait_output("parameter server up", timeout=60)
    path = _launch_file(g.tmp_path, "lp.launch", "lp", "42")
    launch = g.spawn([*HRC, "launch", str(path)], name="launch")
    # the launched node sees the launch file's params (its private one too), and gets the ROS args
    out = launch.wait_output("[probe_lp] param 42 p_lp", timeout=60)
    assert "parameter server: the one running on the graph" in out
    assert "[probe_lp] name /probe_lp" in out and "[probe_lp] argv in:=/out __name:=probe_lp" in out
    assert _param_get(g, "/lp") == "42"
    assert _param_get(g, "/probe_lp/priv") == "p_lp"
    # the launcher leaves; the core (and the params it was given) stay
    launch.terminate()
    assert _param_get(g, "/lp") == "42"


def test_launch_then_core_refuses(ros_graph_nocore):
    g = ros_graph_nocore
    path = _launch_file(g.tmp_path, "lp.launch", "lp", "7")
    launch = g.spawn([*HRC, "launch", str(path)], name="launch")
    out = launch.wait_output("[probe_lp] param 7 p_lp", timeout=60)
    assert "parameter server: none on the graph, serving" in out
    proc = subprocess.run([*HRC, "core"], env=g.env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "another parameter server is already running on this graph" in proc.stderr
    assert _param_get(g, "/lp") == "7"


def test_two_launches_share_one_server(ros_graph_nocore):
    g = ros_graph_nocore
    first = g.spawn([*HRC, "launch", str(_launch_file(g.tmp_path, "a.launch", "lp", "1"))], name="a")
    first.wait_output("[probe_lp] param 1 p_lp", timeout=60)
    b = g.tmp_path / "b"
    b.mkdir()
    second = g.spawn([*HRC, "launch", str(_launch_file(b, "b.launch", "other", "2"))], name="b")
    # the second launch's node reads /lp, which only the first launch set: one server holds both
    out = second.wait_output("[probe_other] param 1 p_other", timeout=60)
    assert "parameter server: the one running on the graph" in out
    assert _param_get(g, "/lp") == "1" and _param_get(g, "/other") == "2"
    listing = subprocess.run([*HRC, "param", "list"], env=g.env, capture_output=True, text=True, timeout=60)
    assert {"/lp", "/other", "/probe_lp/priv", "/probe_other/priv"} <= set(listing.stdout.split())


@pytest.mark.parametrize("flag", ["--no-core"])
def test_no_core_without_a_server_is_one_line(ros_graph_nocore, flag):
    g = ros_graph_nocore
    path = _launch_file(g.tmp_path, "lp.launch", "lp", "1")
    proc = subprocess.run([*HRC, "launch", flag, str(path)], env=g.env, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 1 and "no parameter server on the graph" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_router_joining_a_graph_with_a_server_only_routes(ros_graph_nocore):
    g = ros_graph_nocore
    path = _launch_file(g.tmp_path, "lp.launch", "lp", "3")
    launch = g.spawn([*HRC, "launch", str(path)], name="launch")
    launch.wait_output("[probe_lp] param 3 p_lp", timeout=60)
    router_port = free_port()
    router = g.spawn(
        [*HRC, "core", "--router", "--listen", f"tcp/127.0.0.1:{router_port}", "--connect",
         f"tcp/127.0.0.1:{g.port}", "--param", "/from_router=5"],
        name="router",
    )
    router.wait_output("routing; the graph's parameter server is used", timeout=60)
    assert _param_get(g, "/from_router") == "5" and _param_get(g, "/lp") == "3"
