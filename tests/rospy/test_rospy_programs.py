"""Small rospy programs as ROS 1 users write them (``programs/``), run unmodified under
``hrc-bridge exec``; where Debian's ROS 1 runs the same program (``/usr/bin/python3`` and a real
``rosmaster``), both outputs are compared line for line (log lines with their timestamps aside).

Each entry of :data:`PROGRAMS`: the partner programs started first (left running), the checks of
our own output, and whether Debian's ROS runs it too.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import oracle
import pytest

PROGRAMS_DIR = Path(__file__).parent / "programs"
PACKAGES = PROGRAMS_DIR / "pkgs"


@dataclass(frozen=True)
class Program:
    """One program of the suite: ``expect`` lines must appear in its output."""

    script: str
    args: tuple[str, ...] = ()
    partners: tuple[tuple[str, ...], ...] = ()
    expect: tuple[str, ...] = ()
    oracle: bool = True
    xfail: str = ""
    extra: dict = field(default_factory=dict)


PROGRAMS = {
    "talker_listener": Program(
        "listener.py",
        partners=(("talker.py", "_count:=1000"),),
        expect=("I heard 3 messages starting with 'hello'",),
    ),
    "talker_listener_class": Program(
        "talker_listener_class.py", args=("numbers:=/remapped",), expect=("consecutive True 5 /remapped",)
    ),
    "add_two_ints": Program(
        "add_two_ints_client.py",
        args=("3", "4"),
        partners=(("add_two_ints_server.py",),),
        expect=("Requesting 3+4", "3 + 4 = 7"),
        oracle=False,
    ),
    "subscribe_notification": Program(
        "subscribe_notification.py",
        expect=("greeted True", "subscribe /greetings", "unsubscribe /greetings 0"),
    ),
    "connection_header": Program(
        "connection_header.py",
        expect=("received True", "cookies oatmeal callerid /cookie_jar topic /cookies"),
    ),
    "rostopic_list": Program("rostopic_list.py", expect=("getUri 1 True", "lookupNode unknown -1 ''")),
    "rosgraph_master": Program("rosgraph_master.py", expect=("MasterError MasterError True", "online True")),
    "params": Program("params.py", expect=("search /robot", "raw getParam missing -1")),
    "rospy_submodules": Program("rospy_submodules.py", expect=("pickle True True", "ParameterInvalid")),
    "tf_lookup": Program("tf_lookup.py", expect=("island ConnectivityException", "timeout False")),
    "tf_transform_point": Program("tf_transform_point.py", expect=("point base 0.500 0.800 1.500",)),
    "camera_sync": Program("camera_sync.py", expect=("synced True",)),
    "approximate_sync": Program("approximate_sync.py", expect=("exact [6000000000, 7000000000]",)),
    "point_cloud": Program("point_cloud.py", expect=("arrived True",)),
    "cv_bridge_image": Program("cv_bridge_image.py", expect=("passthrough (48, 64, 3) uint8 True",)),
}


def _comparable(out: str) -> list[str]:
    return [line for line in out.splitlines() if not line.startswith(("[INFO]", "[WARN]", "[DEBUG]"))]


def _hrc_exec(script: str, *args: str) -> list[str]:
    return [sys.executable, "-m", "hrc_bridge", "exec", "--", "python", str(PROGRAMS_DIR / script), *args]


def _run_ours(ros_graph, program: Program) -> str:
    env = {"HRC_BRIDGE_PACKAGE_PATH": str(PACKAGES)}
    for partner in program.partners:
        ros_graph.spawn(_hrc_exec(*partner), name=Path(partner[0]).stem, env=env, cwd=PROGRAMS_DIR)
    proc = ros_graph.spawn(
        _hrc_exec(program.script, *program.args), name=Path(program.script).stem, env=env, cwd=PROGRAMS_DIR
    )
    assert proc.wait(90) == 0, proc.stdout() + proc.stderr()
    return proc.stdout()


@pytest.fixture(scope="module")
def debian_master(tmp_path_factory):
    """One real ``rosmaster`` for the module's Debian runs (the programs use distinct names)."""
    if not oracle.ROS1:
        yield None
        return
    with oracle.roscore(tmp_path_factory.mktemp("roscore")) as env:
        yield env


def _run_debian(env: dict, program: Program) -> str:
    partners = [
        subprocess.Popen(
            [oracle.SYSTEM_PYTHON, str(PROGRAMS_DIR / p[0]), *p[1:]],
            env=env,
            cwd=PROGRAMS_DIR,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for p in program.partners
    ]
    try:
        run = subprocess.run(
            [oracle.SYSTEM_PYTHON, str(PROGRAMS_DIR / program.script), *program.args],
            env=env,
            cwd=PROGRAMS_DIR,
            capture_output=True,
            text=True,
            timeout=90,
        )
    finally:
        for p in partners:
            p.terminate()
            p.wait(10)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout


@pytest.mark.parametrize("name", sorted(PROGRAMS))
def test_rospy_program(name, ros_graph, debian_master, request):
    program = PROGRAMS[name]
    if program.xfail:
        request.applymarker(pytest.mark.xfail(reason=program.xfail, strict=False))
    out = _run_ours(ros_graph, program)
    for line in program.expect:
        assert line in out.splitlines(), f"{line!r} not in the output of {program.script}:\n{out}"
    if program.oracle and debian_master is not None:
        assert _comparable(out) == _comparable(_run_debian(debian_master, program))


#: launch files of ``programs/launch`` (the programs as nodes by pkg/type): lines their output must hold
LAUNCHES = {
    "talker_listener.launch": ("[listener] I heard 3 messages starting with 'hello'",),
    "add_two_ints.launch": ("[add_two_ints_client] 3 + 4 = 7",
                            "[add_two_ints_server] Ready to add two ints."),
    "cameras.launch": ("[camera_sync] synced True",),
    "tf.launch": ("[tf_user] island ConnectivityException", "[tf_user] timeout False"),
}


@pytest.mark.parametrize("launch_file", sorted(LAUNCHES))
def test_rospy_programs_from_a_launch_file(launch_file, ros_graph_nocore):
    env = {"HRC_BRIDGE_PACKAGE_PATH": f"{PROGRAMS_DIR}:{PACKAGES}"}
    proc = ros_graph_nocore.spawn([sys.executable, "-m", "hrc_bridge", "launch",
                                   str(PROGRAMS_DIR / "launch" / launch_file)], name="launch", env=env)
    assert proc.wait(150) == 0, proc.stdout() + proc.stderr()
    out = proc.stdout() + proc.stderr()
    for line in LAUNCHES[launch_file]:
        assert line in out.splitlines(), f"{line!r} not in the launch output:\n{out}"
