"""``hrc-bridge exec``: unmodified rospy scripts (tutorial talker/listener, a DoAction server and
client using DoAction.srv's constants) run as real processes on hrc_bridge."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import sys

from hrc_bridge.launch import execute


def test_exec_talker_listener(cli, ros_graph):
    talker = cli.exec_script("talker.py")
    # the ``script.py`` form (no interpreter named), with ROS remapping and a plain argument
    script = ros_graph.tmp_path / "listener.py"
    shutil.copy(cli.data / "listener.py", script)
    argv = cli.argv("exec", "--", str(script), "extra-arg", "__name:=ears")
    listener = ros_graph.spawn(argv, name="listener")
    assert listener.wait(30) == 0, listener.stderr()
    heard = [line.split(" ", 1)[1] for line in listener.stdout().splitlines() if line.startswith("heard ")]
    assert len(heard) == 3
    numbers = [int(h.rsplit(" ", 1)[1]) for h in heard]
    assert all(h.startswith("hello world ") for h in heard)
    assert numbers == sorted(numbers) and len(set(numbers)) == 3
    assert "argv extra-arg" in listener.stdout()  # myargv strips the remapping
    assert talker.returncode is None  # still talking


def test_exec_doaction_server_and_client(cli):
    server = cli.exec_script("doaction_server.py")
    server.wait_output("ready", 20)
    client = cli.exec_script("doaction_client.py")
    assert client.wait(30) == 0, client.stderr()
    assert client.stdout().splitlines() == [
        "list_objects [] -> True '1 leg_1, 2 top'",
        "home [] -> True ''",
        "get_pass [1] -> True 'leg_1'",
        "get_pass [] -> False 'No object detected'",
        "get_pass [7] -> False 'Requested object not available in DB'",
        "dance [] -> False 'Requested action not available in DB'",
        "release -> False 'Requested action not available in DB'",
    ]


def test_exec_forms_and_bad_commands(cli, ros_graph):
    code = ("import sys, rospy, actionlib, std_msgs.msg, genpy; from actionlib.msg import TwoIntsAction; "
            "from hrc_test_actions.msg import CountdownAction; "
            "print(rospy.__name__, actionlib.__name__, TwoIntsAction._md5sum, CountdownAction._type, "
            "sys.argv[1:])")
    script = ros_graph.tmp_path / "shebang_node"
    script.write_text("#!/usr/bin/env python3\nimport rospy\nprint('via shebang', rospy.__name__)\n")
    os.chmod(script, 0o755)
    shell = ros_graph.tmp_path / "run.sh"
    inner = "import rospy; print(\"via sitecustomize\", rospy.__name__)"
    shell.write_text(f"#!/bin/sh\nexec {sys.executable} -c '{inner}'\n")
    os.chmod(shell, 0o755)
    ok_c, ok_shebang, ok_shell = cli.run_many(
        ["exec", "--package-path", str(cli.data), "--", "python3", "-u", "-c", code, "a", "b"],
        ["exec", "--", str(script)],
        ["exec", "--", str(shell)],
    )
    # refused before anything is started: checked in this process (exec never returns on success)
    missing, nocmd, empty, badpath, badopt = (_exec_inproc(argv) for argv in (
        ["--", "python", "no_such_script.py"],
        ["--", "no-such-command-xyz"],
        [],
        ["--package-path", str(ros_graph.tmp_path / "nowhere"), "--", "python", "-c", "pass"],
        ["--", "python", "--frobnicate", "x.py"],
    ))
    assert ok_c.rc == 0, ok_c
    assert ok_c.out.split() == ["hrc_bridge.rospy", "actionlib", "6d1aa538c4bd6183a2dfb7fcac41ee50",
                                "hrc_test_actions/CountdownAction", "['a',", "'b']"]
    assert ok_shebang.rc == 0 and ok_shebang.out.strip() == "via shebang hrc_bridge.rospy", ok_shebang
    # a non-Python program: Pythons it starts get the hook through sitecustomize (if it is ours)
    assert ok_shell.rc == 0 and ok_shell.out.strip() == "via sitecustomize hrc_bridge.rospy", ok_shell
    for (rc, err), code_ in ((missing, 127), (nocmd, 127), (empty, 2), (badpath, 2), (badopt, 2)):
        assert rc == code_, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hrc-bridge exec: "), err
    assert "no_such_script.py" in missing[1] and "no-such-command-xyz" in nocmd[1]
    assert "--frobnicate" in badopt[1]


def _exec_inproc(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = execute.main(argv)
    return rc, err.getvalue()
