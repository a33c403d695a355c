"""The rostopic/rosservice/rosnode verbs and habits scripts rely on, as real processes on one graph:
``echo`` waits for a late publisher, ``pub`` reads YAML documents on stdin, ``bw``, ``delay``,
``node ping``, ``node kill``, ``service find``, and every ``--help`` true (left-out verbs named)."""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import time

import oracle

from hrc_bridge.transport import graph


def _wait_topic(ros_graph, name: str, kind: str = "pub") -> None:
    def seen() -> bool:
        infos = graph.topics(definitions=False) if kind == "pub" else graph.subscriptions()
        return any(t.name == name for t in infos)

    ros_graph.wait_for(seen, 30, f"{kind} {name}")


def test_echo_waits_for_a_late_publisher_and_pub_reads_stdin(cli, ros_graph):
    """rostopic: ``echo`` of an unpublished topic warns and waits; ``pub /t TYPE`` with no values
    publishes each ``---``-separated YAML document of stdin (10 Hz), then exits at EOF."""
    echo = ros_graph.spawn(cli.argv("topic", "echo", "-n", "3", "/late"), name="echo")
    echo.wait_output("does not appear to be published yet", 30, stream="stderr")
    assert echo.returncode is None  # still waiting, not rc 1
    _wait_topic(ros_graph, "/late", "sub")
    docs = "data: a\n---\ndata: b\n---\ndata: c\n"
    pub = subprocess.run(cli.argv("topic", "pub", "/late", "std_msgs/String"), input=docs, env=ros_graph.env,
                         cwd=ros_graph.tmp_path, capture_output=True, text=True, timeout=60)
    assert pub.returncode == 0, pub.stderr
    assert echo.wait(30) == 0, echo.stderr()
    assert echo.stdout() == 'data: "a"\n---\ndata: "b"\n---\ndata: "c"\n---\n'
    assert echo.stderr() == "WARNING: topic [/late] does not appear to be published yet\n"
    # nothing on stdin: nothing published, one line saying so
    empty, = cli.run_many(["topic", "pub", "/late", "std_msgs/String"])
    assert empty.rc == 1 and len(empty.err.splitlines()) == 1 and "no messages" in empty.err, empty
    # bad YAML on stdin: one line
    bad = subprocess.run(cli.argv("topic", "pub", "/late", "std_msgs/String"), input="data: [\n",
                         env=ros_graph.env, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "invalid YAML" in bad.stderr and len(bad.stderr.splitlines()) == 1, bad


@oracle.requires_ros1
def test_echo_warning_is_rostopics(tmp_path):
    """Debian's rostopic prints the same warning, and keeps waiting."""
    with oracle.roscore(tmp_path) as env:
        proc = subprocess.Popen(["/usr/bin/rostopic", "echo", "/late"], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        # rostopic warns once it has imported and asked the master: seconds under load
        fd, raw = proc.stderr.fileno(), b""
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None and b"\n" not in raw:
            if select.select([fd], [], [], 0.2)[0]:
                raw += os.read(fd, 4096)
        err = raw.decode()
        time.sleep(1.0)
        assert proc.poll() is None, f"rostopic echo exited: {err}"
        proc.send_signal(signal.SIGINT)
        err += proc.communicate(timeout=20)[1]
    assert err.startswith("WARNING: topic [/late] does not appear to be published yet\n"), err


def test_topic_bw_and_delay(cli, ros_graph):
    """``bw`` prints rostopic's average/mean/min/max lines; ``delay`` the receipt-minus-stamp figures."""
    cli.exec_script("talker.py")
    _wait_topic(ros_graph, "/chatter")
    bw = ros_graph.spawn(cli.argv("topic", "bw", "/chatter"), name="bw")
    # a header topic stamped at publication: delay is small and positive
    stamped = ros_graph.spawn(cli.argv("topic", "pub", "-r", "20", "-s", "/stamped",
                                       "geometry_msgs/PointStamped", "{header: auto}"), name="stamped")
    _wait_topic(ros_graph, "/stamped")
    delay = ros_graph.spawn(cli.argv("topic", "delay", "/stamped"), name="delay")
    out_bw = bw.wait_output("window:", 30)
    out_delay = delay.wait_output("window:", 30)
    for proc in (bw, delay, stamped):
        proc.signal(signal.SIGINT)
        assert proc.wait(15) == 0, proc.stderr()
    assert out_bw.startswith("subscribed to [/chatter]\naverage: "), out_bw
    m = re.search(r"\naverage: ([\d.]+)B/s\n\tmean: ([\d.]+)B min: ([\d.]+)B max: ([\d.]+)B window: (\d+)\n",
                  out_bw)
    assert m, out_bw
    # "hello world N" is 4 length bytes + 13-15 characters; 20 Hz -> a few hundred bytes a second
    assert 17 <= float(m.group(3)) <= float(m.group(2)) <= float(m.group(4)) <= 19
    assert 100 < float(m.group(1)) < 800, out_bw
    assert out_delay.startswith("subscribed to [/stamped]\naverage delay: "), out_delay
    m = re.search(r"average delay: (-?[\d.]+)\n\tmin: (-?[\d.]+)s max: (-?[\d.]+)s std dev: [\d.]+s "
                  r"window: \d+", out_delay)
    assert m and 0 <= float(m.group(1)) < 0.5, out_delay
    # delay of a topic without a header: one line
    no_header, = cli.run_many(["topic", "delay", "/chatter"], timeout=60)
    assert no_header.rc == 1 and "does not have header" in no_header.err, no_header


def test_node_ping_kill_and_service_find(cli, ros_graph):
    talker = cli.exec_script("talker.py")
    server = cli.exec_script("doaction_server.py")
    server.wait_output("ready", 30)
    _wait_topic(ros_graph, "/chatter")
    ping, find, unknown = cli.run_many(["node", "ping", "-c", "2", "/talker"],
                                       ["service", "find", "human_robot_collaboration_msgs/DoAction"],
                                       ["node", "ping", "-c", "1", "/nobody"])
    assert ping.rc == 0, ping
    lines = ping.out.splitlines()
    assert lines[:2] == ["rosnode: node is [/talker]", "pinging /talker with a timeout of 3.0s"], ping.out
    assert all(re.fullmatch(r"reply from /talker\ttime=[\d.]+ms", line) for line in lines[2:4]), ping.out
    assert re.fullmatch(r"ping average: [\d.]+ms", lines[4]), ping.out
    assert find.rc == 0 and find.out.split() == ["/action_provider/service_left"], find
    assert unknown.rc == 1, unknown
    assert unknown.err == "hrc-bridge node: cannot ping [/nobody]: unknown node\n", unknown
    kill, = cli.run_many(["node", "kill", "/talker"])
    assert kill.rc == 0 and kill.out == "killing /talker\nkilled\n", kill
    assert talker.wait(20) is not None  # the rospy program's loop ended with its node
    assert "/talker" not in graph.nodes()
    again, = cli.run_many(["node", "kill", "/talker"])
    assert again.rc == 1 and again.err == "hrc-bridge node: Unknown node(s): /talker\n", again


def test_help_is_true_and_names_what_is_left_out(cli):
    """Every tool's --help runs (rc 0) and names the ROS verbs left out on purpose."""
    runs = cli.run_many(["topic", "--help"], ["service", "--help"], ["node", "--help"], ["param", "--help"],
                        ["topic", "bw", "--help"], ["topic", "delay", "--help"], ["node", "ping", "--help"],
                        ["node", "kill", "--help"], ["service", "find", "--help"], ["topic", "pub", "--help"])
    for r in runs:
        assert r.rc == 0 and r.err == "", r
    topic, service, node = (" ".join(r.out.split()) for r in runs[:3])
    for verb in ("list", "echo", "pub", "hz", "bw", "delay", "info", "type", "find"):
        assert verb in topic
    assert "Left out on purpose: -b BAG" in topic
    assert "find" in service and "Left out on purpose: uri" in service
    for verb in ("ping", "kill"):
        assert verb in node
    assert "Left out on purpose: machine" in node and "cleanup" in node
    assert "YAML documents from stdin" in " ".join(runs[9].out.split())
