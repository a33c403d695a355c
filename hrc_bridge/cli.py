"""The ``hrc-bridge`` command: one dispatcher over the rooms' own command modules.

Each subcommand lives beside the code it drives (``hrc_bridge/<room>/...:main``) and takes its own
``argv``; this module only finds it, so that importing ``hrc-bridge bag`` never loads pybullet and a
broken room cannot break the others. Nothing imports this module.
``HRC_BRIDGE_DEBUG=1`` shows tracebacks instead of one-line errors.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from hrc_bridge import subcommands

# subcommand -> ("module:function", one-line help), see hrc_bridge.subcommands
COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("hrc_bridge.demo:main", "run a complete simulated supportive session (conditions A and B)"),
    "core": ("hrc_bridge.transport.core:main", "parameter server and /rosout aggregation (roscore)"),
    "exec": ("hrc_bridge.transport.execute:main", "run an unmodified rospy program on hrc_bridge"),
    "topic": ("hrc_bridge.tools.rostopic:main", "rostopic: list, echo, pub, hz, bw, delay, info, type, find"),
    "service": ("hrc_bridge.tools.rosservice:main", "rosservice: list, call, type, info, args, find"),
    "param": ("hrc_bridge.tools.rosparam:main", "rosparam: get, set, list, load, dump, delete"),
    "node": ("hrc_bridge.tools.rosnode:main", "rosnode: list, info, ping, kill"),
    "msg": ("hrc_bridge.tools.rosmsg:msg_main", "rosmsg: show, info, md5, list, package, packages"),
    "srv": ("hrc_bridge.tools.rosmsg:srv_main", "rossrv: show, info, md5, list, package, packages"),
    "bag": ("hrc_bridge.bag.cli:main", "rosbag: info, play, record, filter, check, reindex, ..."),
    "evaluate": ("hrc_bridge.evaluate.cli:main", "offline evaluation of the supportive planner"),
    "supportive-controller": ("hrc_bridge.controller.cli:main", "the planner process"),
    "policy-controller": ("hrc_bridge.evaluate.policies:main", "a baseline robot"),
    "action-provider": ("hrc_bridge.baxter.action_provider:main", "the robot process (pybullet Baxter)"),
    "builder": ("hrc_bridge.baxter.builder:main", "the simulated human builder"),
    "aruco-detector": ("hrc_bridge.vision.nodes:aruco_main", "ArUco marker detector node"),
    "hsv-detector": ("hrc_bridge.vision.nodes:hsv_main", "HSV colour object detector node"),
    "launch": ("hrc_bridge.launch.cli:main", "roslaunch: start the processes of a launch file"),
    "rosrun": ("hrc_bridge.launch.cli:rosrun_main", "rosrun: run an executable of a ROS package"),
    "regress": ("hrc_bridge.session.cli:regress_main", "re-run the planner on a recorded session bag"),
    "replay-peer": ("hrc_bridge.session.cli:peer_main", "serve a recorded robot and human to a live planner"),
    "ros1-bridge": ("hrc_bridge.ros1_bridge:main", "bridge a live ROS 1 graph to hrc_bridge"),
    "rosbridge": ("hrc_bridge.rosbridge.server:main", "rosbridge v2 websocket server (rosapi, live view)"),
    "view": ("hrc_bridge.rosbridge.view.command:main", "live view of a session in the browser (or of a bag)"),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hrc-bridge`` as a process: returns the exit code, or exits (see ``_finish``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in {"-h", "--help", "help"}:
        sys.stdout.write(subcommands.usage("hrc-bridge <command> [args ...]", COMMANDS))
        return 0
    if args[0] == "--version":
        from hrc_bridge import __version__

        print(f"hrc-bridge {__version__}")
        return 0
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"hrc-bridge: unknown command '{name}' (see 'hrc-bridge --help')", file=sys.stderr)
        return 2
    try:
        func = subcommands.load(COMMANDS, name)
    except (ImportError, AttributeError) as exc:
        print(f"hrc-bridge {name}: not available: {exc}", file=sys.stderr)
        return 2
    try:
        code = int(func(rest) or 0)
    except KeyboardInterrupt:
        code = 130
    except BrokenPipeError:
        code = 0
    except Exception as exc:  # the last line of defence: one line, never a traceback
        if os.environ.get("HRC_BRIDGE_DEBUG"):
            raise
        print(f"hrc-bridge {name}: error: {exc}", file=sys.stderr)
        code = 1
    return _finish(code)


def _finish(code: int) -> int:
    """The exit code, or for a process that used the transport its exit (see
    :func:`hrc_bridge.transport.session.exit_process`)."""
    if "hrc_bridge.transport.session" not in sys.modules:
        return code
    from hrc_bridge.transport.session import exit_process

    exit_process(code)
