"""``hrc-bridge policy-controller``: the live experiment's baseline robots as controller processes.

The supportive POMCP is ``hrc-bridge supportive-controller``. The baselines of ``hrc-bridge evaluate
session`` drive the same robot through the same controller loop
(:class:`hrc_bridge.controller.node.SupportiveController`: the same DoAction mapping,
observations, decision messages, timer log and session bag), with a script in place of the planner:

* ``scripted`` - brings everything in order and never holds (the paper's *repeat* idea, live):
  the three tools, the table top, then a leg per leg subtask and ``wait`` for each subtask;
  clears the tools at the end.
* ``always-hold`` - the same, with a hold for every subtask (``hold H`` on the leg, ``hold V`` to
  the top) in place of the waits.
* ``no-help`` - only waits (asks "Tell me when you are done." and listens), never acts.

A bring that fails (``fail``/``not-found``) is tried once more; a refused hold is not repeated. A
script does not believe anything: the session ends when the script is over and the builder has
reported the table built on ``/builder/state`` (the experimenter stops the session then; ``p_H``
in the decisions is the policy's constant: 1 for always-hold, 0 otherwise).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from collections import deque
from pathlib import Path
from typing import Any

from hrc_bridge import rospy
from hrc_bridge.controller.mapping import ControllerError, ObjectDB
from hrc_bridge.controller.node import ControllerOptions, RobotLink, SupportiveController
from hrc_bridge.controller.timer import Timer
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import get_message_class
from hrc_bridge.session.recording import NODE_NAME

__all__ = ["POLICIES", "PolicyError", "ScriptedPlanner", "main", "script"]

TOOLS = ("screws", "screwdriver", "joints")
POLICIES = ("scripted", "always-hold", "no-help")
RETRIED = ("fail", "not-found")


class PolicyError(HrcBridgeError):
    """A policy name that does not exist."""


def script(policy: str) -> list[str]:
    """The planner actions of a baseline, in order (``no-help``: none; it only waits)."""
    if policy == "no-help":
        return []
    if policy not in POLICIES:
        raise PolicyError(f"unknown policy {policy!r} (choose from {', '.join(POLICIES)})")
    hold = policy == "always-hold"
    actions = [f"bring {t}" for t in TOOLS] + ["bring top"]
    for _ in range(4):
        actions += ["bring leg", "hold H" if hold else "wait", "hold V" if hold else "wait"]
    return actions + [f"clear {t}" for t in TOOLS]


class ScriptedPlanner:
    """A script behind the controller's planner interface (choose, update, beliefs, record).

    Args:
        policy: one of :data:`POLICIES`.
        builder_done: tells whether the builder has reported the table built.
    """

    def __init__(self, policy: str, builder_done: threading.Event) -> None:
        self.policy = policy
        self.todo: deque[str] = deque(script(policy))
        self.builder_done = builder_done
        self.history: list[str] = []
        self._retried = False

    def record(self) -> dict[str, Any]:
        """The session record's planner part: the script, no search (seed 0, not faithful)."""
        planner = {"policy": self.policy, "seed": 0, "faithful": False}
        return {"planner": planner, "script": script(self.policy)}

    @property
    def faithful(self) -> bool:
        return False

    @property
    def seed(self) -> int:
        return 0

    def warm_up(self) -> None:
        """Nothing to plan."""

    def start(self) -> None:
        """Nothing to plan."""

    def stop(self) -> None:
        """Nothing to plan."""

    def choose(self) -> tuple[str, float]:
        return (self.todo[0] if self.todo else "wait"), 0.0

    def update(self, action: str, observation: str) -> None:
        self.history += [action, observation]
        if not self.todo or action != self.todo[0]:
            return
        if action.startswith("bring") and observation in RETRIED and not self._retried:
            self._retried = True  # once more
            return
        self._retried = False
        self.todo.popleft()

    @property
    def p_h(self) -> float:
        return 1.0 if self.policy == "always-hold" else 0.0

    @property
    def p_finished(self) -> float:
        return 1.0 if not self.todo and self.builder_done.is_set() else 0.0

    def htm_belief(self) -> tuple[list[str], list[float]]:
        return [], []

    def belief(self) -> list[float]:
        return []


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge policy-controller",
        description="A baseline robot of the live experiment (node /supportive_controller): "
        "scripted (brings everything in order, never holds), always-hold, or no-help (only waits).",
    )
    parser.add_argument("path", nargs="?", default=None, help="directory for timer-<user>.json")
    parser.add_argument("user", nargs="?", default="user", help="user name in the log file names")
    parser.add_argument("--policy", default="scripted", help=f"one of {', '.join(POLICIES)}")
    parser.add_argument("--max-steps", type=int, default=200, help="abort after this many decisions")
    parser.add_argument("--service-timeout", type=float, default=60.0, help="wall s to wait for the robot")
    return parser


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge policy-controller [path] [user] --policy NAME [name:=remap ...]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = [a for a in argv if ":=" in a]
    opts = build_parser().parse_args([a for a in argv if ":=" not in a])
    if opts.policy not in POLICIES:
        print(
            f"hrc-bridge policy-controller: unknown policy {opts.policy!r} "
            f"(choose from {', '.join(POLICIES)})",
            file=sys.stderr,
        )
        return 2
    options = ControllerOptions(service_timeout=opts.service_timeout, max_steps=opts.max_steps)

    def log(text: str) -> None:
        print(text, flush=True)

    builder_done = threading.Event()
    planner = ScriptedPlanner(opts.policy, builder_done)  # before the subscriber that sets its flag
    rospy.init_node(NODE_NAME, argv=["supportive_controller", *ros_args], disable_signals=True)

    def on_builder(msg: Any) -> None:
        try:
            if json.loads(msg.data).get("done"):
                builder_done.set()
        except (ValueError, AttributeError):
            pass

    def on_signal(signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        rospy.Subscriber("/builder/state", get_message_class("std_msgs/String"), on_builder, queue_size=5)
        try:
            left = rospy.get_param("/action_provider/objects_left")
            db = ObjectDB(left, rospy.get_param("/action_provider/objects_right"))
        except KeyError as exc:
            print(f"hrc-bridge policy-controller: parameter {exc} is not set (is the robot side launched?)",
                  file=sys.stderr)
            return 2
        timer_path = Path(opts.path) / f"timer-{opts.user}.json" if opts.path else None
        timer = Timer(timer_path, lambda: rospy.get_rostime().to_nsec())
        link = RobotLink(rospy, options, log)
        controller = SupportiveController(rospy, planner, link, db, timer, options, log)  # type: ignore[arg-type]
        log(f"policy controller: {opts.policy}; script {script(opts.policy)}")
        code = controller.run()
        time.sleep(0.3)  # let the last decision reach the recorder
        return code
    except KeyboardInterrupt:
        return 130
    except ControllerError as exc:
        print(f"hrc-bridge policy-controller: {exc}", file=sys.stderr)
        return 1
    finally:
        rospy.signal_shutdown("policy controller exiting")
