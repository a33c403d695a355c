"""``hrc-bridge action-provider``: the robot process (node ``/modular_action_provider``).

Serves the interfaces of the original's C++ modular-furniture action provider (names rooted
at ``/action_provider/``) on a simulated Baxter (``actions.Robot``), plus the robot's own topics:

- ``/action_provider/service_left|right`` (DoAction server): blocking, as the original;
- ``/action_provider/service_left_to_right|right_to_left`` (AskFeedback): "not implemented";
- ``/action_provider/left|right/state`` (ArmState, latched): each state change;
- ``/clock`` (rosgraph_msgs/Clock): every 10 ms of sim time, at least 4 ms of wall time apart;
- at ``--robot-rate`` (20 sim Hz; 1 Hz while nothing moves): ``/robot/joint_states``,
  ``/robot/limb/<arm>/endpoint_state``, ``/robot/limb/<arm>/joint_command`` (while busy),
  ``/robot/limb/<arm>/collision_detection_state``,
  ``/robot/range/<arm>_hand_range/state``, ``/robot/end_effector/<arm>_gripper/state``, ``/tf``
  (base -> ``<arm>_hand_camera``, ``<arm>_gripper``, ``<arm>_hand_range``);
- ``/robot/end_effector/<arm>_gripper/properties`` (latched, once), ``.../command`` (each command);
- ``/robot/digital_io/<arm>_<upper|lower>_button/state`` (DigitalIOState): on change, and at 1 Hz;
- ``/cameras/<arm>_hand_camera/image`` (bgr8 640x400) + ``camera_info``: at ``--camera-rate``
  (2 sim Hz), only while subscribed; re-rendered only when the camera or an object in its view
  moved (by a render worker process, ``render_worker``), an unchanged view at most 10 times a wall
  second;
- ``/svox_tts/speech`` (svox_tts/Speech) + ``/svox_tts/speech_output`` (String), see ``tts.py``;
- ``/robot/xdisplay`` (bgr8 1024x600): on change, only while subscribed.

Simulation interface (ours; for the simulated human and tests):

- subscribes ``/sim/digital_io/<arm>_<upper|lower>_button/state`` (DigitalIOState): a *press* of
  the simulated cuff button (state 1 = pressed, 0 = released). The robot merges it into its
  ``/robot/digital_io/...`` topics, exactly where a real press appears, and acts on it (upper = OK,
  lower = kill). At a ``pass``, the upper press also means "the human took it": the simulated hand
  takes the object from the gripper and carries it to the workspace.
- subscribes ``/sim/human`` (std_msgs/String JSON ``{"op": "carry", "object": name, "to": [x, y,
  yaw]}``, ``to`` optional: the object's workspace spot): the human's hand moves an object (the
  builder fetching something itself, or assembling a leg).
- publishes ``/sim/<arm>/waiting`` (std_msgs/String JSON, latched): ``{"wait": "pass" |
  "hold_start" | "hold_end", "action", "object", "timeout"}`` while that arm waits for an upper
  cuff press, ``{}`` otherwise.
- publishes ``/sim/objects`` (std_msgs/String JSON, latched): object name -> where it is
  (``left_pool``, ``right_pool``, ``workspace``, ``left_gripper``, ``right_gripper``, ``human``,
  ``floor``), on change.
- parameters read at every request (with ``internal_recovery``): ``/action_provider/sim/faults``
  ``{not_found, slip, ik, no_ir}`` probabilities, overriding the ``--fault-*`` options.

Time: the process owns the simulated clock. Physics runs at ``--real-time-factor`` times real time
(0 = as fast as it can); while nothing moves, at most ``--still-factor`` (100) times real time, so
that the other processes, which react in wall time, cost little sim time. Every duration of the
robot (motions, sleeps, cuff timeouts, speech) is in simulated time. It sets ``/use_sim_time`` to
true if nobody has set it, so nodes started after it follow ``/clock``. The ``objects_left|right``
parameters are read at start-up and set to the original launch file's values if missing;
``/robot_description`` is set to the model's URDF if missing.
"""

from __future__ import annotations

import argparse
import sys

from hrc_bridge import rospy

ARMS = ("left", "right")
NODE_NAME = "modular_action_provider"
ROOT = "/action_provider"
#: the original launch file's object databases (also in actions.DEFAULT_OBJECTS)
FAULTS = ("not_found", "slip", "ik", "no_ir")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge action-provider",
        description="The robot process: a simulated Baxter serving the modular-furniture action provider's "
        "ROS interfaces (/action_provider/service_left|right, ArmState, robot topics, /clock, svox_tts).",
    )
    parser.add_argument(
        "--real-time-factor",
        type=float,
        default=20.0,
        metavar="X",
        help="simulated seconds per wall second (0: as fast as possible; default 20)",
    )
    parser.add_argument(
        "--still-factor",
        type=float,
        default=100.0,
        metavar="X",
        help="while nothing moves (the robot idle or waiting for the human), at most X simulated "
        "seconds per wall second, also with --real-time-factor 0: the other processes react in wall "
        "time (0: no limit; default 100)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the robot's random choices and faults")
    parser.add_argument(
        "--robot-rate",
        type=float,
        default=20.0,
        metavar="HZ",
        help="rate (sim Hz) of joint/endpoint/range/gripper states and /tf (default 20)",
    )
    parser.add_argument(
        "--camera-rate",
        type=float,
        default=2.0,
        metavar="HZ",
        help="rate (sim Hz) of the hand camera images while subscribed; each 640x400 frame "
        "costs ~40 ms of rendering, unless nothing moved (default 2)",
    )
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="stop after this many simulated seconds (default: run until shut down)",
    )
    for name, text in (
        ("not-found", "objects not detected"),
        ("slip", "a slipping grasp"),
        ("ik", "an IK failure"),
        ("no-ir", "no IR callback"),
    ):
        parser.add_argument(
            f"--fault-{name}",
            type=float,
            default=0.0,
            metavar="P",
            help=f"probability per action of {text} (default 0)",
        )
    parser.add_argument(
        "--no-render-worker",
        action="store_true",
        help="render the published hand-camera frames in the simulation thread instead of a worker "
        "process (the same images, without using a second core)",
    )
    parser.add_argument("--no-tts", action="store_true", help="do not serve /svox_tts/speech")
    parser.add_argument(
        "--espeak", action="store_true", help="also speak aloud with espeak-ng when installed"
    )
    return parser


def _probability(value: float, name: str) -> float:
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"--fault-{name} must be a probability in [0, 1], got {value}")
    return value


def main(argv: list[str] | None = None) -> int:
    """Run the robot process until shut down (Ctrl-C or ``--duration``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    # ROS remapping arguments (name:=value, __name:=..., _param:=...) go to rospy, as with rosrun
    ros_argv = [a for a in argv if ":=" in a]
    args = build_parser().parse_args([a for a in argv if ":=" not in a])
    try:
        probabilities = {f: _probability(getattr(args, f"fault_{f}"), f.replace("_", "-")) for f in FAULTS}
        if min(args.real_time_factor, args.still_factor) < 0 or min(args.robot_rate, args.camera_rate) <= 0:
            raise ValueError("--real-time-factor and --still-factor must be >= 0 and the rates > 0")
    except ValueError as exc:
        print(f"hrc-bridge action-provider: {exc}", file=sys.stderr)
        return 2
    # the robot's modules load pybullet, which prints its build time on stderr: only once the
    # arguments are good, so that a usage error stays one line
    from hrc_bridge.baxter import actions as act
    from hrc_bridge.baxter.model import robot_description
    from hrc_bridge.baxter.robot_node import RobotNode

    faults = act.Faults(**probabilities)

    rospy.init_node(NODE_NAME, argv=ros_argv, disable_signals=True)
    try:
        if not rospy.has_param("/use_sim_time"):
            rospy.set_param("/use_sim_time", True)
    except rospy.ROSException as exc:  # no parameter server: run with the defaults
        rospy.logwarn(f"no parameter server ({exc}); using the default object databases")
    try:  # as Baxter's robot_state_publisher does; the original provider reads it for TRAC-IK
        if not rospy.has_param("/robot_description"):
            rospy.set_param("/robot_description", robot_description())
    except rospy.ROSException:
        pass
    objects: dict[str, dict[str, int]] = {}
    for arm in ARMS:
        db = rospy.get_param(f"{ROOT}/objects_{arm}", None)
        if db is None:
            db = dict(act.DEFAULT_OBJECTS[arm])
            try:
                rospy.set_param(f"{ROOT}/objects_{arm}", db)
            except rospy.ROSException:
                pass
        if not isinstance(db, dict):
            print(
                f"hrc-bridge action-provider: {ROOT}/objects_{arm} must be a dict name -> id", file=sys.stderr
            )
            return 2
        objects[arm] = {str(k): int(v) for k, v in db.items()}
    robot = act.Robot(seed=args.seed, objects=objects, faults=faults, sender=f"/{NODE_NAME}")
    node = RobotNode(rospy, robot, args)
    try:
        node.run(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        rospy.signal_shutdown("action provider stopped")
        node.close()
        robot.close()
    return 0
