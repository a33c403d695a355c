"""``hrc-bridge action-provider``: the robot process (node ``/modular_action_provider``).

Serves the original modular-furniture provider's interfaces (original_system.md 1.1, names rooted
at ``/action_provider/``) on a simulated Baxter (``actions.Robot``), plus the robot's own topics:

=============================================  ================================  ====================
name                                           type                              when
=============================================  ================================  ====================
``/action_provider/service_left|right``        DoAction (server)                 blocking, as the original
``/action_provider/service_left_to_right``,    AskFeedback (server)              "not implemented"
``/action_provider/service_right_to_left``
``/action_provider/left|right/state``          ArmState, latched                 each state change
``/clock``                                     rosgraph_msgs/Clock               every 10 ms of sim time
``/robot/joint_states``                        sensor_msgs/JointState            ``--robot-rate`` (sim Hz)
``/robot/limb/<arm>/endpoint_state``           baxter_core_msgs/EndpointState    ``--robot-rate``
``/robot/limb/<arm>/joint_command``            baxter_core_msgs/JointCommand     ``--robot-rate`` while busy
``/robot/limb/<arm>/collision_detection_state``  CollisionDetectionState         ``--robot-rate``
``/robot/range/<arm>_hand_range/state``        sensor_msgs/Range                 ``--robot-rate``
``/robot/end_effector/<arm>_gripper/state``    EndEffectorState                  ``--robot-rate``
``/robot/end_effector/<arm>_gripper/properties``  EndEffectorProperties, latched once
``/robot/end_effector/<arm>_gripper/command``  EndEffectorCommand                each gripper command
``/robot/digital_io/<arm>_<upper|lower>_button/state``  DigitalIOState           on change, and 1 Hz
``/cameras/<arm>_hand_camera/image``           sensor_msgs/Image bgr8 640x400    ``--camera-rate``, only while subscribed
``/cameras/<arm>_hand_camera/camera_info``     sensor_msgs/CameraInfo            with each image
``/tf``                                        tf2_msgs/TFMessage                ``--robot-rate``: base -> hand cameras, grippers
``/svox_tts/speech`` + ``/svox_tts/speech_output``  svox_tts/Speech + String     (``tts.py``)
``/robot/xdisplay``                            sensor_msgs/Image bgr8 1024x600   on change, only while subscribed
=============================================  ================================  ====================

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
(0 = as fast as it can); every duration of the robot (motions, sleeps, cuff timeouts, speech) is in
simulated time. It sets ``/use_sim_time`` to true if nobody has set it, so nodes started after it
follow ``/clock``. The ``objects_left|right`` parameters are read at start-up and set to the
original launch file's values if missing.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from typing import Any

import cv2

from hrc_bridge.baxter import actions as act
from hrc_bridge.baxter import arm as arm_mod
from hrc_bridge.baxter import gripper as grip_mod
from hrc_bridge.baxter.display import Display
from hrc_bridge.baxter.tts import Speech
from hrc_bridge.baxter.world import DT, pose_matrix
from hrc_bridge.msg import Time, get_message_class, get_service_class

ARMS = ("left", "right")
NODE_NAME = "modular_action_provider"
ROOT = "/action_provider"


def _msg(name: str) -> type:
    return get_message_class(name)


class RobotNode:
    """The transport side of the robot process: publishers, services and the simulation loop."""

    def __init__(self, rospy: Any, robot: act.Robot, args: argparse.Namespace) -> None:
        self.rospy = rospy
        self.robot = robot
        self.args = args
        self.display = Display()
        self._display_dirty = True
        self._lock = threading.Lock()
        self._time_cond = threading.Condition()
        pub = rospy.Publisher
        M = _msg
        self.pub_state = {a: pub(f"{ROOT}/{a}/state", M("human_robot_collaboration_msgs/ArmState"),
                                 latch=True, queue_size=3) for a in ARMS}
        self.pub_clock = pub("/clock", M("rosgraph_msgs/Clock"), queue_size=1)
        self.pub_joints = pub("/robot/joint_states", M("sensor_msgs/JointState"), queue_size=1)
        self.pub_endpoint = {a: pub(f"/robot/limb/{a}/endpoint_state", M("baxter_core_msgs/EndpointState"),
                                    queue_size=1) for a in ARMS}
        self.pub_command = {a: pub(f"/robot/limb/{a}/joint_command", M("baxter_core_msgs/JointCommand"),
                                   queue_size=1) for a in ARMS}
        self.pub_cd = {a: pub(f"/robot/limb/{a}/collision_detection_state",
                              M("baxter_core_msgs/CollisionDetectionState"), queue_size=1) for a in ARMS}
        self.pub_range = {a: pub(f"/robot/range/{a}_hand_range/state", M("sensor_msgs/Range"), queue_size=1)
                          for a in ARMS}
        self.pub_ee_state = {a: pub(f"/robot/end_effector/{a}_gripper/state", M("baxter_core_msgs/EndEffectorState"),
                                    queue_size=1) for a in ARMS}
        self.pub_ee_props = {a: pub(f"/robot/end_effector/{a}_gripper/properties",
                                    M("baxter_core_msgs/EndEffectorProperties"), latch=True, queue_size=1)
                             for a in ARMS}
        self.pub_ee_cmd = {a: pub(f"/robot/end_effector/{a}_gripper/command",
                                  M("baxter_core_msgs/EndEffectorCommand"), queue_size=10) for a in ARMS}
        self.pub_button = {(a, b): pub(f"/robot/digital_io/{a}_{b}_button/state", M("baxter_core_msgs/DigitalIOState"),
                                       queue_size=10) for a in ARMS for b in ("upper", "lower")}
        self.pub_image = {a: pub(f"/cameras/{a}_hand_camera/image", M("sensor_msgs/Image"), queue_size=1)
                          for a in ARMS}
        self.pub_info = {a: pub(f"/cameras/{a}_hand_camera/camera_info", M("sensor_msgs/CameraInfo"),
                                queue_size=1) for a in ARMS}
        self.pub_tf = pub("/tf", M("tf2_msgs/TFMessage"), queue_size=10)
        self.pub_wait = {a: pub(f"/sim/{a}/waiting", M("std_msgs/String"), latch=True, queue_size=3) for a in ARMS}
        self.pub_objects = pub("/sim/objects", M("std_msgs/String"), latch=True, queue_size=1)
        self.pub_xdisplay = pub("/robot/xdisplay", M("sensor_msgs/Image"), latch=True, queue_size=1)
        self.pub_speech = pub("/svox_tts/speech_output", M("std_msgs/String"), queue_size=10)
        self._sent_commands = {a: 0 for a in ARMS}
        self._last_objects = ""
        # listeners from the simulation thread
        robot.state_listeners.append(self._on_state)
        robot.wait_listeners.append(self._on_wait)
        robot.button_listeners.append(self._on_button)
        for a in ARMS:
            state = robot.controllers[a]
            self._on_state(a, state.state, state.action, state.object)
            self._on_wait(a, {})
            self._publish_properties(a)
        # inputs
        DIO = M("baxter_core_msgs/DigitalIOState")
        self._subs = [
            rospy.Subscriber(f"/sim/digital_io/{a}_{b}_button/state", DIO,
                             lambda m, a=a, b=b: robot.press(a, b, int(m.state)), queue_size=10)
            for a in ARMS for b in ("upper", "lower")
        ]
        self._subs.append(rospy.Subscriber("/sim/human", M("std_msgs/String"), self._on_human, queue_size=10))
        # services
        DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
        AskFeedback = get_service_class("human_robot_collaboration_msgs/AskFeedback")
        self.services = [
            rospy.Service(f"{ROOT}/service_{a}", DoAction, lambda req, a=a: self._do_action(a, req)) for a in ARMS
        ]
        self.services += [
            rospy.Service(f"{ROOT}/service_{a}_to_{o}", AskFeedback,
                          lambda req: AskFeedback._response_class(success=False, reply="not implemented"))
            for a, o in (("left", "right"), ("right", "left"))
        ]
        self.speech = None
        if not args.no_tts:
            Speech_srv = get_service_class("svox_tts/Speech")
            self.speech = Speech(publish=self._say, wait=self.wait_sim, espeak=args.espeak)
            self.services.append(rospy.Service("/svox_tts/speech", Speech_srv, self._on_speech))

    # helpers --------------------------------------------------------------------------------------

    def stamp(self) -> Time:
        return Time.from_sec(self.robot.time)

    def wait_sim(self, seconds: float) -> None:
        """Block the calling (non-simulation) thread for ``seconds`` of simulated time."""
        end = self.robot.time + seconds
        deadline = time.monotonic() + max(60.0, 10 * seconds)  # never hang if the simulation stops
        with self._time_cond:
            while self.robot.time < end and time.monotonic() < deadline and not self.rospy.is_shutdown():
                self._time_cond.wait(0.05)

    # inputs ---------------------------------------------------------------------------------------

    def _read_request_params(self) -> tuple[bool, act.Faults]:
        get = self.rospy.get_param
        try:
            recovery = bool(get(f"{ROOT}/internal_recovery", True))
        except Exception:
            recovery = True
        faults = act.Faults(**vars(self.robot.faults))
        try:
            override = get(f"{ROOT}/sim/faults", {}) or {}
        except Exception:
            override = {}
        if isinstance(override, dict):
            for key, value in override.items():
                if hasattr(faults, key):
                    try:
                        setattr(faults, key, float(value))
                    except (TypeError, ValueError):
                        self.rospy.logwarn(f"ignoring fault {key}={value!r}: not a probability")
        return recovery, faults

    def _do_action(self, arm: str, req: Any) -> Any:
        DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
        Response = DoAction._response_class
        objects = [int(o) for o in req.objects]
        if req.action in (act.LIST_ACTIONS, act.LIST_OBJECTS):
            reply = self.robot.request(arm, req.action, objects)
        else:
            recovery, faults = self._read_request_params()
            reply = self.robot.request(arm, req.action, objects, recovery=recovery, faults=faults)
        while not reply.wait(0.5):
            if self.rospy.is_shutdown():
                return Response(success=False, response=act.ACT_KILLED)
        return Response(success=reply.success, response=reply.response)

    def _on_human(self, m: Any) -> None:
        try:
            cmd = json.loads(m.data)
            name = str(cmd["object"])
            to = cmd.get("to")
            target = (float(to[0]), float(to[1]), float(to[2]) if len(to) > 2 else 0.0) if to else None
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            self.rospy.logwarn(f"/sim/human: ignoring {m.data!r}: {exc}")
            return
        self.robot.human(cmd.get("op", "carry"), name, target)

    def _on_speech(self, req: Any) -> Any:
        Speech_srv = get_service_class("svox_tts/Speech")
        ok, response, value = self.speech.handle(int(req.mode), req.string, int(req.value))
        return Speech_srv._response_class(success=ok, response=response, value=value)

    def _say(self, text: str) -> None:
        self.pub_speech.publish(_msg("std_msgs/String")(data=text))
        with self._lock:
            self.display.say(text, self.robot.time)
            self._display_dirty = True

    # simulation-thread listeners ------------------------------------------------------------------

    def _on_state(self, arm: str, state: str, action: str, obj: str) -> None:
        ArmState = _msg("human_robot_collaboration_msgs/ArmState")
        self.pub_state[arm].publish(ArmState(state=state, action=action, object=obj))
        with self._lock:
            self.display.set_state(arm, state, action, obj)
            self._display_dirty = True

    def _on_wait(self, arm: str, info: dict) -> None:
        self.pub_wait[arm].publish(_msg("std_msgs/String")(data=json.dumps(info, sort_keys=True)))

    def _on_button(self, arm: str, button: str, state: int) -> None:
        DIO = _msg("baxter_core_msgs/DigitalIOState")
        self.pub_button[(arm, button)].publish(DIO(state=state, isInputOnly=True))

    def _publish_properties(self, arm: str) -> None:
        g = self.robot.grippers[arm]
        props = _msg("baxter_core_msgs/EndEffectorProperties")(
            id=grip_mod.GRIPPER_IDS[g.kind], ui_type=grip_mod.UI_TYPE[g.kind], manufacturer="Rethink Research Robot",
            product="Suction Cup Gripper" if g.kind == grip_mod.SUCTION else "Electric Parallel Gripper",
            has_calibration=g.kind == grip_mod.ELECTRIC, controls_grip=True, senses_grip=True,
            controls_position=g.kind == grip_mod.ELECTRIC, senses_position=True,
        )
        self.pub_ee_props[arm].publish(props)

    # periodic publication (simulation thread) ------------------------------------------------------

    def publish_clock(self) -> None:
        self.pub_clock.publish(_msg("rosgraph_msgs/Clock")(clock=self.stamp()))
        with self._time_cond:
            self._time_cond.notify_all()

    def publish_robot(self) -> None:
        r = self.robot
        stamp = self.stamp()
        model = r.world.robot
        names = list(model.movable)
        js = _msg("sensor_msgs/JointState")()
        js.header.stamp = stamp
        js.name = names
        js.position = model.positions(names)
        js.velocity = model.velocities(names)
        js.effort = model.efforts(names)
        self.pub_joints.publish(js)
        transforms = []
        from hrc_bridge.vision.messages import tf_message, transform_stamped

        for arm in ARMS:
            a, g, c = r.arms[arm], r.grippers[arm], r.controllers[arm]
            pos, quat = a.endpoint()
            lin, ang = model.link_velocity(f"{arm}_gripper")
            ep = _msg("baxter_core_msgs/EndpointState")()
            ep.header.stamp = stamp
            ep.header.frame_id = "base"
            ep.pose.position.x, ep.pose.position.y, ep.pose.position.z = pos
            o = ep.pose.orientation
            o.x, o.y, o.z, o.w = quat
            ep.twist.linear.x, ep.twist.linear.y, ep.twist.linear.z = lin
            ep.twist.angular.x, ep.twist.angular.y, ep.twist.angular.z = ang
            self.pub_endpoint[arm].publish(ep)
            if c.busy():
                cmd = _msg("baxter_core_msgs/JointCommand")(mode=1, command=list(a.goal), names=list(a.joint_names))
                self.pub_command[arm].publish(cmd)
            cd = _msg("baxter_core_msgs/CollisionDetectionState")(collision_state=g.in_contact())
            cd.header.stamp = stamp
            self.pub_cd[arm].publish(cd)
            rng = _msg("sensor_msgs/Range")(radiation_type=1, field_of_view=0.5, min_range=arm_mod.IR_MIN,
                                            max_range=arm_mod.IR_MAX, range=a.range())
            rng.header.stamp = stamp
            rng.header.frame_id = f"{arm}_hand_range"
            self.pub_range[arm].publish(rng)
            st = _msg("baxter_core_msgs/EndEffectorState")(
                timestamp=stamp, id=grip_mod.GRIPPER_IDS[g.kind], enabled=1, calibrated=g.calibrated, ready=1,
                moving=int(g.moving()), gripping=g.gripping, missed=0, error=0, reverse=0,
                position=g.position(), force=30.0 if g.gripping else 0.0, state="{}",
            )
            if g.commands:
                last = g.commands[-1]
                st.command, st.command_sender, st.command_sequence = last.command, last.sender, last.sequence
            self.pub_ee_state[arm].publish(st)
            for link, frame in ((f"{arm}_hand_camera_link", f"{arm}_hand_camera"),
                                (f"{arm}_gripper", f"{arm}_gripper"),
                                (f"{arm}_hand_range_link", f"{arm}_hand_range")):
                transforms.append(transform_stamped(pose_matrix(*model.link_pose(link)), "base", frame, stamp))
        self.pub_tf.publish(tf_message(transforms))

    def publish_commands(self) -> None:
        for arm in ARMS:
            g = self.robot.grippers[arm]
            while self._sent_commands[arm] < len(g.commands):
                c = g.commands[self._sent_commands[arm]]
                self._sent_commands[arm] += 1
                self.pub_ee_cmd[arm].publish(_msg("baxter_core_msgs/EndEffectorCommand")(
                    id=grip_mod.GRIPPER_IDS[g.kind], command=c.command, args=c.args, sender=c.sender,
                    sequence=c.sequence))

    def publish_buttons(self) -> None:
        for (arm, button), state in self.robot.buttons.items():
            self._on_button(arm, button, state)

    def publish_objects(self) -> None:
        w = self.robot.world
        text = json.dumps({name: w.region(name) for name in w.objects}, sort_keys=True)
        if text != self._last_objects:
            self._last_objects = text
            self.pub_objects.publish(_msg("std_msgs/String")(data=text))

    def publish_cameras(self) -> None:
        from hrc_bridge.vision.messages import array_to_image, camera_info_message

        for arm in ARMS:
            if self.pub_image[arm].get_num_connections() == 0 and self.pub_info[arm].get_num_connections() == 0:
                continue
            stamp = self.stamp()
            camera = self.robot.world.cameras[arm]
            frame = f"{arm}_hand_camera"
            rgb = self.robot.world.camera_image(arm)
            self.pub_image[arm].publish(array_to_image(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), "bgr8", stamp, frame))
            self.pub_info[arm].publish(camera_info_message(camera, stamp, frame))

    def publish_display(self) -> None:
        with self._lock:
            if not self._display_dirty or self.pub_xdisplay.get_num_connections() == 0:
                return
            self._display_dirty = False
            img = self.display.render(self.robot.time)
        from hrc_bridge.vision.messages import array_to_image

        self.pub_xdisplay.publish(array_to_image(img, "bgr8", self.stamp(), ""))

    # the loop ---------------------------------------------------------------------------------------

    def run(self, duration: float | None = None) -> None:
        """Step the simulation (paced at the real-time factor) until shutdown or ``duration`` sim s."""
        a = self.args
        every = {
            "robot": max(1, round(1.0 / (a.robot_rate * DT))),
            "camera": max(1, round(1.0 / (a.camera_rate * DT))),
            "slow": round(1.0 / DT),
        }
        rtf = a.real_time_factor
        wall0, sim0 = time.monotonic(), self.robot.time
        tick = 0
        self.publish_clock()
        while not self.rospy.is_shutdown():
            if duration is not None and self.robot.time - sim0 >= duration:
                break
            self.robot.step()
            tick += 1
            self.publish_clock()
            self.publish_commands()
            if tick % every["robot"] == 0:
                self.publish_robot()
            if tick % every["camera"] == 0:
                self.publish_cameras()
            if tick % 10 == 0:
                self.publish_display()
            if tick % every["slow"] == 0:
                self.publish_buttons()
                self.publish_objects()
            if rtf > 0:
                ahead = (self.robot.time - sim0) / rtf - (time.monotonic() - wall0)
                if ahead > 0:
                    time.sleep(ahead)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge action-provider",
        description="The robot process: a simulated Baxter serving the modular-furniture action provider's "
        "ROS interfaces (/action_provider/service_left|right, ArmState, robot topics, /clock, svox_tts).",
    )
    parser.add_argument("--real-time-factor", type=float, default=20.0, metavar="X",
                        help="simulated seconds per wall second (0: as fast as possible; default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the robot's random choices and faults")
    parser.add_argument("--robot-rate", type=float, default=20.0, metavar="HZ",
                        help="rate (sim Hz) of joint/endpoint/range/gripper states and /tf (default 20)")
    parser.add_argument("--camera-rate", type=float, default=10.0, metavar="HZ",
                        help="rate (sim Hz) of the hand camera images while subscribed (default 10)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after this many simulated seconds (default: run until shut down)")
    for name, text in (("not-found", "objects not detected"), ("slip", "a slipping grasp"),
                       ("ik", "an IK failure"), ("no-ir", "no IR callback")):
        parser.add_argument(f"--fault-{name}", type=float, default=0.0, metavar="P",
                            help=f"probability per action of {text} (default 0)")
    parser.add_argument("--no-tts", action="store_true", help="do not serve /svox_tts/speech")
    parser.add_argument("--espeak", action="store_true", help="also speak aloud with espeak-ng when installed")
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
        faults = act.Faults(
            not_found=_probability(args.fault_not_found, "not-found"), slip=_probability(args.fault_slip, "slip"),
            ik=_probability(args.fault_ik, "ik"), no_ir=_probability(args.fault_no_ir, "no-ir"),
        )
        if args.real_time_factor < 0 or args.robot_rate <= 0 or args.camera_rate <= 0:
            raise ValueError("--real-time-factor must be >= 0 and the rates > 0")
    except ValueError as exc:
        print(f"hrc-bridge action-provider: {exc}", file=sys.stderr)
        return 2
    from hrc_bridge import rospy

    rospy.init_node(NODE_NAME, argv=ros_argv, disable_signals=True)
    try:
        if not rospy.has_param("/use_sim_time"):
            rospy.set_param("/use_sim_time", True)
    except rospy.ROSException as exc:  # no parameter server: run with the defaults
        rospy.logwarn(f"no parameter server ({exc}); using the default object databases")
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
            print(f"hrc-bridge action-provider: {ROOT}/objects_{arm} must be a dict name -> id", file=sys.stderr)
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
        robot.close()
    return 0
