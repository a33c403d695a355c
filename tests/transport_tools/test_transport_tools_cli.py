"""``hrc-bridge topic|service|param|node`` against running nodes, with rostopic's output layout, and
the one-line errors of every subcommand."""

from __future__ import annotations

import re
import signal
import subprocess

import oracle

from hrc_bridge.transport import graph

# rostopic echo prints "field: " (with a trailing blank) before a nested message
POSE_ECHO = "".join(line + "\n" for line in [
    'header: ',
    '  seq: 1',
    '  stamp: ',
    '    secs: 0',
    '    nsecs:         0',
    '  frame_id: "base"',
    'pose: ',
    '  position: ',
    '    x: 1.5',
    '    y: 0.0',
    '    z: 0.0',
    '  orientation: ',
    '    x: 0.0',
    '    y: 0.0',
    '    z: 0.0',
    '    w: 1.0',
    '---',
])


def _start_talker(cli, ros_graph):
    talker = cli.exec_script("talker.py")
    ros_graph.wait_for(lambda: any(t.name == "/chatter" for t in graph.topics(definitions=False)), 30,
                       "talker on the graph")
    return talker


def test_topic_and_node_tools(cli, ros_graph):
    _start_talker(cli, ros_graph)
    listing, verbose, echo2, node_info = cli.run_many(
        ["topic", "list"], ["topic", "list", "-v"], ["topic", "echo", "-n", "2", "/chatter"],
        ["node", "info", "/talker"])
    info, pose, field, filtered, type_, find, nodes, plot = (cli.inproc(argv) for argv in (
        ["topic", "info", "/chatter"],
        ["topic", "echo", "-n", "1", "/pose"],
        ["topic", "echo", "-n", "1", "/pose/header/frame_id"],
        ["topic", "echo", "-n", "1", "--nostr", "--noarr", "/pose"],
        ["topic", "type", "/pose"],
        ["topic", "find", "std_msgs/String"],
        ["node", "list"],
        ["topic", "echo", "-n", "1", "-p", "/pose"],
    ))
    for r in (listing, verbose, info, echo2, pose, field, filtered, type_, find, nodes, node_info, plot):
        assert r.rc == 0 and r.err == "", r
    assert {"/chatter", "/pose", "/rosout"} <= set(listing.out.split())
    assert "\nPublished topics:\n" in verbose.out
    assert " * /chatter [std_msgs/String] 1 publisher\n" in verbose.out
    assert " * /pose [geometry_msgs/PoseStamped] 1 publisher\n" in verbose.out
    assert "\nSubscribed topics:\n" in verbose.out
    assert info.out.startswith("Type: std_msgs/String\n\nPublishers: \n * /talker\n")
    blocks = echo2.out.split("---\n")
    assert blocks[2:] == [""] and len(blocks) == 3
    assert all(re.fullmatch(r'data: "hello world \d+"\n', b) for b in blocks[:2]), echo2.out
    assert pose.out == POSE_ECHO  # rostopic echo's layout (seq rewritten to 1, like rospy)
    assert field.out == '"base"\n---\n'
    assert "frame_id" not in filtered.out and "orientation" in filtered.out
    assert type_.out == "geometry_msgs/PoseStamped\n"
    assert plot.out.splitlines() == [
        "%time,field.header.seq,field.header.stamp,field.header.frame_id,field.pose.position.x,"
        "field.pose.position.y,field.pose.position.z,field.pose.orientation.x,field.pose.orientation.y,"
        "field.pose.orientation.z,field.pose.orientation.w",
        "0,1,0,base,1.5,0.0,0.0,0.0,0.0,0.0,1.0"]
    assert find.out.split() == ["/chatter"]
    assert "/talker" in nodes.out.split()
    assert node_info.out.startswith("-" * 80 + "\nNode [/talker]\nPublications: \n")
    assert " * /chatter [std_msgs/String]\n" in node_info.out
    assert " * /rosout [rosgraph_msgs/Log]\n" in node_info.out
    assert re.search(r"\nPid: \d+\n", node_info.out)


def test_topic_pub_and_hz(cli, ros_graph):
    _start_talker(cli, ros_graph)
    echo = ros_graph.spawn(cli.argv("topic", "echo", "--wait", "-n", "1", "/cmd"), name="echo")
    echo_seq = ros_graph.spawn(cli.argv("topic", "echo", "--wait", "-n", "3", "/seq"), name="echo_seq")
    hz = ros_graph.spawn(cli.argv("topic", "hz", "/chatter"), name="hz")
    subscribed = {"/cmd", "/seq"}
    ros_graph.wait_for(lambda: subscribed <= {t.name for t in graph.subscriptions()}, 30, "echoes subscribed")
    docs = ros_graph.tmp_path / "headers.yaml"
    docs.write_text("".join(f"---\n{{stamp: now, frame_id: {f}}}\n" for f in "abc"))
    pub, pub_file = cli.run_many(
        ["topic", "pub", "-1", "/cmd", "geometry_msgs/Point", "1", "2", "3"],
        ["topic", "pub", "-r", "20", "-f", str(docs), "/seq", "std_msgs/Header"])
    assert pub.rc == 0 and pub.out == "publishing and latching message for 3.0 seconds\n", pub
    assert pub_file.rc == 0 and pub_file.out == "", pub_file
    assert echo.wait(20) == 0, echo.stderr()
    assert echo.stdout() == "x: 1.0\ny: 2.0\nz: 3.0\n---\n"
    assert echo_seq.wait(20) == 0, echo_seq.stderr()
    frames = re.findall(r'frame_id: "(\w)"', echo_seq.stdout())
    secs = [int(x) for x in re.findall(r"^  secs: (\d+)$", echo_seq.stdout(), re.MULTILINE)]
    assert frames == ["a", "b", "c"] and len(secs) == 3 and min(secs) > 1_000_000_000, echo_seq.stdout()
    out = hz.wait_output("window:", 20)
    hz.signal(signal.SIGINT)
    assert hz.wait(10) == 0, hz.stderr()
    assert out.startswith("subscribed to [/chatter]\naverage rate: ")
    rate = float(re.search(r"average rate: ([\d.]+)", out).group(1))
    assert 12 < rate < 28, out  # the talker publishes at 20 Hz
    assert re.search(r"\n\tmin: [\d.]+s max: [\d.]+s std dev: [\d.]+s window: \d+\n", out)


def test_service_tools(cli):
    server = cli.exec_script("doaction_server.py")
    server.wait_output("ready", 20)
    srv = "/action_provider/service_left"
    call_dict, listing = cli.run_many(["service", "call", srv, "{action: list_objects}"], ["service", "list"])
    nodes, type_, args, info, call_pos, call_waiting, bad_args = (cli.inproc(argv) for argv in (
        ["service", "list", "-n"],
        ["service", "type", srv],
        ["service", "args", srv],
        ["service", "info", srv],
        ["service", "call", srv, "get_pass", "[1]"],
        ["service", "call", "--wait", srv, "{action: get_pass, objects: [9]}"],
        ["service", "call", srv, "{act: home}"],
    ))
    assert listing.out.split() == [srv], listing
    assert nodes.out == f"{srv} /action_provider\n"
    assert type_.out == "human_robot_collaboration_msgs/DoAction\n"
    assert args.out == "action objects\n"
    assert info.out == ("Node: /action_provider\nType: human_robot_collaboration_msgs/DoAction\n"
                        "Args: action objects\n")
    assert call_dict.rc == 0 and call_dict.out == 'success: True\nresponse: "1 leg_1, 2 top"\n', call_dict
    assert call_pos.out == 'success: True\nresponse: "leg_1"\n', call_pos
    assert call_waiting.out == 'success: False\nresponse: "Requested object not available in DB"\n'
    assert bad_args.rc == 1 and len(bad_args.err.splitlines()) == 1
    assert "Incompatible arguments to call service: No field name [act]" in bad_args.err


def test_param_tools(cli, ros_graph):
    tree = ros_graph.tmp_path / "params.yaml"
    tree.write_text("robot:\n  arms: [left, right]\n  speed: 0.5\nname: baxter\n")
    sets = cli.run_many(["param", "set", "/a", "1"], ["param", "set", "/b/c", "hello"],
                        ["param", "set", "/b/d", "[1, 2.5, x]"],
                        ["param", "set", "/e", "{f: 1, g: {h: true}}"],
                        ["param", "load", str(tree), "/ns"])
    assert all(r.rc == 0 and r.out == r.err == "" for r in sets), sets
    listing, scalar = cli.run_many(["param", "list", "/"], ["param", "get", "/a"])
    nested, pretty, dumped, subtree = (cli.inproc(argv) for argv in (
        ["param", "get", "/b"], ["param", "get", "-p", "/e"], ["param", "dump", "-", "/ns"],
        ["param", "list", "/ns/robot"]))
    assert {"/a", "/b/c", "/b/d", "/e/f", "/e/g/h", "/ns/name", "/ns/robot/arms"} <= set(listing.out.split())
    assert scalar.out == "1\n"
    assert nested.out == "c: hello\nd:\n- 1\n- 2.5\n- x\n\n"  # rosparam's yaml.dump + newline
    assert pretty.out == "f: 1\ng:\n  h: True\n" or pretty.out == "f: 1\ng:\n  h: true\n", pretty.out
    assert dumped.out == "name: baxter\nrobot:\n  arms:\n  - left\n  - right\n  speed: 0.5\n"
    assert subtree.out.split() == ["/ns/robot/arms", "/ns/robot/speed"]
    # a dict value updates key by key (rosparam), delete removes
    upd, dele = cli.inproc(["param", "set", "/e", "{g: {i: 2}}"]), cli.inproc(["param", "delete", "/a"])
    assert upd.rc == dele.rc == 0
    after, gone = cli.inproc(["param", "get", "/e"]), cli.inproc(["param", "get", "/a"])
    assert after.out == "f: 1\ng:\n  h: true\n  i: 2\n\n"
    assert gone.rc == 1 and gone.err.strip() == "hrc-bridge param: Parameter [/a] is not set"


def test_every_subcommand_fails_in_one_line(cli, ros_graph):
    bad_yaml = ros_graph.tmp_path / "bad.yaml"
    bad_yaml.write_text("x: [1\n")
    cases = [
        # (echo, hz, bw and delay of an unpublished topic wait for it, as rostopic)
        (["topic", "info", "/nonexistent"], "/nonexistent"),
        (["topic", "type", "/nonexistent"], "/nonexistent"),
        (["topic", "pub", "-1", "/x", "std_msgs/NoSuchType", "data: 1"], "std_msgs/NoSuchType"),
        (["topic", "pub", "-1", "/x", "std_msgs/String", "{data: [1"], "Argument error"),
        (["topic", "pub", "-1", "/x", "std_msgs/String", "{dat: 1}"], "No field name [dat]"),
        (["topic", "pub", "-1", "/x", "std_msgs/String", "{data: 1}"], "data"),
        (["topic", "pub", "-1", "-f", str(bad_yaml), "/x", "std_msgs/String"], "bad.yaml"),
        (["topic", "echo", "-n", "0", "/rosout"], "-n"),
        (["service", "call", "/nonexistent"], "/nonexistent"),
        (["service", "type", "/nonexistent"], "/nonexistent"),
        (["param", "load", str(bad_yaml)], "bad.yaml"),
        (["param", "load", str(ros_graph.tmp_path / "missing.yaml")], "missing.yaml"),
        (["param", "set", "/x", "{a: [1"], "invalid value"),
        (["param", "get", "/nonexistent"], "/nonexistent"),
        (["param", "delete", "/nonexistent"], "/nonexistent"),
        (["node", "info", "/nonexistent"], "/nonexistent"),
        (["topic", "frobnicate"], "invalid choice"),
        (["service", "call"], "required"),
    ]
    for argv, needle in cases:
        r = cli.inproc(argv)
        assert r.rc != 0, r
        lines = r.err.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.err, r
        assert lines[0].startswith("hrc-bridge "), r
        assert needle in lines[0], r
    # and end to end, as a fresh process that has to discover the graph first
    type_, = cli.run_many(["topic", "type", "/nonexistent"])
    assert type_.rc == 1 and type_.err == "hrc-bridge topic: topic [/nonexistent] is not published\n", type_


def test_param_tools_without_parameter_server(cli_nocore, ros_graph_nocore):
    good = ros_graph_nocore.tmp_path / "good.yaml"
    good.write_text("a: 1\n")
    results = cli_nocore.run_many(["param", "get", "/x"], ["param", "set", "/x", "1"], ["param", "list"],
                                  ["param", "dump", "-"], ["param", "load", str(good)],
                                  ["param", "delete", "/x"])
    for r in results:
        assert r.rc == 1 and r.out == "", r
        lines = r.err.strip().splitlines()
        assert len(lines) == 1 and "no parameter server" in lines[0], r
    assert results[2].err.endswith(": cannot list parameters\n"), results[2]  # not "cannot names"
    assert results[0].err.endswith(": cannot get parameter [/x]\n"), results[0]


PARAM_SETS = [["/t/a", "1"], ["/t/b/c", "hello"], ["/t/b/d", "[1, 2.5, x]"], ["/t/e", "{f: 1, g: {h: true}}"],
              ["/t/s", "two\nlines"], ["/t/z", "-3.25"]]
PARAM_READS = [["get", "/t/a"], ["get", "/t/b"], ["get", "/t"], ["get", "-p", "/t"], ["get", "/t/s"],
               ["list", "/t"], ["get", "/t/z"]]


@oracle.requires_ros1
def test_param_output_matches_rosparam(cli, ros_graph):
    """Same values through Debian's rosparam (on a private rosmaster) and ours: same text out."""
    with oracle.roscore(ros_graph.tmp_path) as env:

        def rosparam(*argvs: list[str]) -> list[subprocess.CompletedProcess]:
            procs = [subprocess.Popen(["/usr/bin/rosparam", *a], env=env, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True) for a in argvs]
            return [subprocess.CompletedProcess(p.args, p.wait(30), *p.communicate()) for p in procs]

        assert all(p.returncode == 0 for p in rosparam(*(["set", *kv] for kv in PARAM_SETS)))
        real = rosparam(*PARAM_READS, ["dump", str(ros_graph.tmp_path / "real.yaml"), "/t"])
    for kv in PARAM_SETS:
        assert cli.inproc(["param", "set", *kv]).rc == 0
    ours = [cli.inproc(["param", *argv]) for argv in PARAM_READS]
    assert cli.inproc(["param", "dump", str(ros_graph.tmp_path / "ours.yaml"), "/t"]).rc == 0
    for argv, theirs, mine in zip(PARAM_READS, real, ours, strict=False):
        assert theirs.returncode == 0 == mine.rc, (argv, theirs.stderr, mine.err)
        assert mine.out == theirs.stdout, argv
    assert ours[2].out.startswith("a: 1\nb:\n  c: hello\n") and ours[5].out.split()[0] == "/t/a"
    assert (ros_graph.tmp_path / "ours.yaml").read_text() == (ros_graph.tmp_path / "real.yaml").read_text()


ROS1_ECHO = """
import json, genpy, rostopic
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
m = JointState(Header(5, genpy.Time(3, 4), "j"), ["a", "b"], [1.0, 2.5], [], [0.5])
out = {}
for nostr in (False, True):
    for noarr in (False, True):
        f = rostopic.create_field_filter(nostr, noarr)
        text = genpy.message.strify_message(m, field_filter=f)
        out[f"{nostr} {noarr}"] = [text, rostopic._str_plot_fields(m, "field", f),
                                   rostopic._str_plot(m, field_filter=f)]
print(json.dumps(out))
"""


@oracle.requires_ros1
def test_echo_field_filters_and_plot_match_rostopic():
    """``--nostr``/``--noarr`` leave out the same fields as rostopic's filter; ``-p`` gives its CSV."""
    import json

    from hrc_bridge.msgs.sensor_msgs.msg import JointState
    from hrc_bridge.msgs.std_msgs.msg import Header

    from hrc_bridge.msg import Time
    from hrc_bridge.tools import message_text as tools

    proc = oracle.run_py(ROS1_ECHO)
    assert proc.returncode == 0, proc.stderr
    real = json.loads(proc.stdout)
    m = JointState(Header(5, Time(3, 4), "j"), ["a", "b"], [1.0, 2.5], [], [0.5])
    for key, (text, plot_header, plot_row) in real.items():
        nostr, noarr = (flag == "True" for flag in key.split())
        filt = tools.make_field_filter(nostr, noarr)
        assert tools.strify(m, "", None, filt) == text, key
        assert tools.plot_header(m, filt) == plot_header, key  # echo -p
        assert tools.plot_row(m, Time(99, 0), None, filt) == plot_row, key
    assert "frame_id" not in real["True False"][0] and "position" not in real["False True"][0]
