"""``hrc-bridge supportive-controller``: the command line of the supportive controller node.

It builds the planner (:mod:`hrc_bridge.planner.driver`): the live task, the user's own HTM JSON
(``--task``) or the configuration recorded in a session bag (``--from-bag``), with ``--set``
overrides checked against the parameters' types; then starts node ``/supportive_controller``
(:mod:`hrc_bridge.controller.node`) and runs the session. Bad input gives one line on stderr and
exit code 2; a session that had to stop early exits 1.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from pathlib import Path

from hrc_bridge import rospy
from hrc_bridge.controller.mapping import ControllerError, ObjectDB
from hrc_bridge.controller.node import ControllerOptions, RobotLink, SupportiveController
from hrc_bridge.controller.timer import Timer
from hrc_bridge.planner.driver import Planner
from hrc_bridge.planner.htm import HTMError, load_task
from hrc_bridge.planner.record import RecordError, parse_overrides
from hrc_bridge.session.recording import NODE_NAME, OBJECTS_PARAM, SessionError, load_session

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge supportive-controller",
        description="The supportive planner process (node /supportive_controller, the original "
        "scripts/supportive.py): plans with POMCP on the paper's experiment model (no 'ask hold'; "
        "--set ask_hold=true gives it back) and drives the robot until the task is done.",
    )
    parser.add_argument(
        "path", nargs="?", default=None, help="directory for timer-<user>.json (none: no log)"
    )
    parser.add_argument("user", nargs="?", default="user", help="user name in the log file names")
    parser.add_argument(
        "--faithful", action="store_true",
        help="the original script's model (12 actions, 1 %%/step preference drift), semantics and settings",
    )
    parser.add_argument("--seed", type=int, default=0, help="planner random seed (default 0)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a planner parameter (JSON value, checked against the parameter's type); repeatable",
    )
    parser.add_argument(
        "--task",
        metavar="FILE.json",
        help="plan your own task: an HTM JSON file in the format of the bundled tasks "
        "(hrc_bridge/planner/tasks/live.json); the live task's model parameters apply",
    )
    parser.add_argument(
        "--from-bag",
        metavar="BAG",
        help="use the planner configuration and seed recorded in a session bag "
        "(with replay-peer: re-run a recorded session live); a bare name that is not a file, "
        "e.g. session_A.bag, is one of the bags shipped with hrc_bridge",
    )
    parser.add_argument("--max-steps", type=int, default=200, help="abort after this many decisions")
    parser.add_argument("--call-timeout", type=float, default=900.0, help="wall seconds per DoAction call")
    parser.add_argument(
        "--service-timeout", type=float, default=60.0, help="wall seconds to wait for the robot's services"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge supportive-controller [path] [user] [options] [name:=remap ...]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = [a for a in argv if ":=" in a]
    opts = build_parser().parse_args([a for a in argv if ":=" not in a])
    options = ControllerOptions(
        call_timeout=opts.call_timeout, service_timeout=opts.service_timeout, max_steps=opts.max_steps
    )

    def log(text: str) -> None:
        print(text, flush=True)

    if opts.from_bag and opts.task:
        print("hrc-bridge supportive-controller: --task and --from-bag exclude each other "
              "(a session bag records its task)", file=sys.stderr)
        return 2
    try:
        overrides = parse_overrides(opts.overrides)
        if opts.from_bag:
            planner = Planner.from_record(load_session(opts.from_bag).planner_record, overrides)
        else:
            task = load_task(opts.task) if opts.task else None
            planner = Planner.create(opts.faithful, opts.seed, overrides, task)
    except (SessionError, RecordError, HTMError) as exc:
        print(f"hrc-bridge supportive-controller: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, KeyError) as exc:
        print(f"hrc-bridge supportive-controller: bad planner configuration: {exc}", file=sys.stderr)
        return 2
    rospy.init_node(NODE_NAME, argv=[NODE_NAME, *ros_args], disable_signals=True)
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        stop.set()
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        try:
            objects_left = rospy.get_param(OBJECTS_PARAM.format(arm="left"))
            objects_right = rospy.get_param(OBJECTS_PARAM.format(arm="right"))
        except KeyError as exc:
            print(
                f"hrc-bridge supportive-controller: parameter {exc} is not set (is the robot side "
                "launched? see launch_scripts/modular_furniture.launch)",
                file=sys.stderr,
            )
            return 2
        db = ObjectDB(objects_left, objects_right)
        timer_path = Path(opts.path) / f"timer-{opts.user}.json" if opts.path else None
        timer = Timer(timer_path, lambda: rospy.get_rostime().to_nsec())
        link = RobotLink(rospy, options, log)
        controller = SupportiveController(rospy, planner, link, db, timer, options, log)
        log(
            f"supportive controller: {'faithful' if opts.faithful else 'default'} planner, seed {opts.seed}; "
            f"objects left {db.left}, right {db.right}"
        )
        code = controller.run()
        time.sleep(0.3)  # let the last decision reach the recorder
        return code
    except KeyboardInterrupt:
        return 130
    except ControllerError as exc:
        print(f"hrc-bridge supportive-controller: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a transport or parameter error: one line, the timer log is saved
        print(f"hrc-bridge supportive-controller: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        rospy.signal_shutdown("supportive controller exiting")
