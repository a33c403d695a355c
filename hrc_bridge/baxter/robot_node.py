"""The robot process's transport side: ``RobotNode`` publishes, serves and runs the simulation loop.

See ``action_provider`` for the interfaces (the table of topics and the simulation interface).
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
from hrc_bridge.baxter.render_worker import RenderWorker, RenderWorkerError
from hrc_bridge.baxter.tts import Speech
from hrc_bridge.baxter.world import DT, pose_matrix
from hrc_bridge.msg import Time, get_message_class, get_service_class
from hrc_bridge.vision.messages import array_to_image, camera_info_message, tf_message, transform_stamped

ARMS = ("left", "right")
ROOT = "/action_provider"
#: wall seconds between two frames of an unchanged hand-camera view (10 a second keep the topic
#: and the detectors' outputs live; more would only repeat the same picture)
STILL_FRAME_PERIOD = 0.1
#: wall seconds between two /clock messages, at least (0.04 sim s at 10x real time)
CLOCK_PERIOD = 0.004
#: wall seconds the paced clock may fall behind its schedule before the lag is dropped: a starved
#: robot process must not race to make up lost time, or the humans' and the planner's wall-time
#: reactions would see their sim-time windows (a cuff wait of 60 sim s, say) shrink
MAX_LAG = 0.05


def _msg(name: str) -> type:
    return get_message_class(name)


def _wanted(pub: Any) -> bool:
    """Somebody subscribes to ``pub`` (a cheap check: the transport keeps it up to date)."""
    return bool(pub.has_subscribers())


def _param(rospy: Any, name: str, default: Any) -> Any:
    """A parameter, or ``default`` when it is unset or no parameter server answers."""
    try:
        return rospy.get_param(name, default)
    except Exception:
        return default


class RobotNode:
    """The transport side of the robot process: publishers, services and the simulation loop."""

    def __init__(self, rospy: Any, robot: act.Robot, args: argparse.Namespace) -> None:
        self.rospy = rospy
        self.robot = robot
        self.args = args
        self.display = Display(
            onscreen_duration=float(_param(rospy, "/baxter_display/onscreen_duration", 16.0))
        )
        self._display_dirty = True
        self._lock = threading.Lock()
        self._time_cond = threading.Condition()
        pub = rospy.Publisher
        M = _msg

        def per_arm(topic: str, type_name: str, queue_size: int = 1, **kw: Any) -> dict[str, Any]:
            """One publisher per arm; ``topic`` has ``{a}`` where the arm's name goes."""
            return {a: pub(topic.format(a=a), M(type_name), queue_size=queue_size, **kw) for a in ARMS}

        self.pub_state = per_arm(
            f"{ROOT}/{{a}}/state", "human_robot_collaboration_msgs/ArmState", latch=True, queue_size=3
        )
        self.pub_clock = pub("/clock", M("rosgraph_msgs/Clock"), queue_size=1)
        self.pub_joints = pub("/robot/joint_states", M("sensor_msgs/JointState"), queue_size=1)
        self.pub_endpoint = per_arm("/robot/limb/{a}/endpoint_state", "baxter_core_msgs/EndpointState")
        self.pub_command = per_arm("/robot/limb/{a}/joint_command", "baxter_core_msgs/JointCommand")
        self.pub_cd = per_arm(
            "/robot/limb/{a}/collision_detection_state", "baxter_core_msgs/CollisionDetectionState"
        )
        self.pub_range = per_arm("/robot/range/{a}_hand_range/state", "sensor_msgs/Range")
        self.pub_ee_state = per_arm(
            "/robot/end_effector/{a}_gripper/state", "baxter_core_msgs/EndEffectorState"
        )
        self.pub_ee_props = per_arm(
            "/robot/end_effector/{a}_gripper/properties",
            "baxter_core_msgs/EndEffectorProperties",
            latch=True,
        )
        self.pub_ee_cmd = per_arm(
            "/robot/end_effector/{a}_gripper/command", "baxter_core_msgs/EndEffectorCommand", queue_size=10
        )
        self.pub_button = {
            (a, b): pub(
                f"/robot/digital_io/{a}_{b}_button/state", M("baxter_core_msgs/DigitalIOState"), queue_size=10
            )
            for a in ARMS
            for b in ("upper", "lower")
        }
        self.pub_image = per_arm("/cameras/{a}_hand_camera/image", "sensor_msgs/Image")
        self.pub_info = per_arm("/cameras/{a}_hand_camera/camera_info", "sensor_msgs/CameraInfo")
        self.pub_tf = pub("/tf", M("tf2_msgs/TFMessage"), queue_size=10)
        self.pub_wait = per_arm("/sim/{a}/waiting", "std_msgs/String", latch=True, queue_size=3)
        self.pub_objects = pub("/sim/objects", M("std_msgs/String"), latch=True, queue_size=1)
        self.pub_xdisplay = pub("/robot/xdisplay", M("sensor_msgs/Image"), latch=True, queue_size=1)
        self.pub_speech = pub("/svox_tts/speech_output", M("std_msgs/String"), queue_size=10)
        self._sent_commands = {a: 0 for a in ARMS}
        self._last_objects = ""
        self._camera_msgs: dict[str, tuple[bytes, Any, Any]] = {}  # arm -> (frame key, image, info)
        self._camera_sent = {a: 0.0 for a in ARMS}  # wall time of each camera's last frame
        self._camera_pending: dict[str, tuple[bytes, Time]] = {}  # arm -> (key, stamp) being rendered
        self.render_worker: RenderWorker | None = None
        if not args.no_render_worker:
            try:
                self.render_worker = RenderWorker(list(robot.world.objects))
            except OSError as exc:
                rospy.logwarn(f"no render worker ({exc}): rendering the cameras in the simulation thread")
        # listeners from the simulation thread
        robot.state_listeners.append(self._on_state)
        robot.wait_listeners.append(self._on_wait)
        robot.button_listeners.append(self._on_button)
        robot.log_listeners.append(self._log)
        for a in ARMS:
            state = robot.controllers[a]
            self._on_state(a, state.state, state.action, state.object)
            self._on_wait(a, {})
            self._publish_properties(a)
        # inputs
        DIO = M("baxter_core_msgs/DigitalIOState")
        self._subs = [
            rospy.Subscriber(
                f"/sim/digital_io/{a}_{b}_button/state",
                DIO,
                lambda m, a=a, b=b: robot.press(a, b, int(m.state)),
                queue_size=10,
            )
            for a in ARMS
            for b in ("upper", "lower")
        ]
        self._subs.append(rospy.Subscriber("/sim/human", M("std_msgs/String"), self._on_human, queue_size=10))
        # services
        DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
        AskFeedback = get_service_class("human_robot_collaboration_msgs/AskFeedback")
        self.services = [
            rospy.Service(f"{ROOT}/service_{a}", DoAction, lambda req, a=a: self._do_action(a, req))
            for a in ARMS
        ]
        self.services += [
            rospy.Service(
                f"{ROOT}/service_{a}_to_{o}",
                AskFeedback,
                lambda req: AskFeedback._response_class(success=False, reply="not implemented"),
            )
            for a, o in (("left", "right"), ("right", "left"))
        ]
        self.speech: Speech | None = None
        if not args.no_tts:
            Speech_srv = get_service_class("svox_tts/Speech")
            self.speech = Speech(publish=self._say, wait=self.wait_sim, espeak=args.espeak)
            # the svox_tts launch file's parameters, when set
            for key in ("pitch", "speed", "language"):
                value = _param(rospy, f"/svox_tts/{key}", None)
                if value is not None:
                    self.speech.settings[key] = value if key == "language" else int(value)
            self.services.append(rospy.Service("/svox_tts/speech", Speech_srv, self._on_speech))

    # helpers --------------------------------------------------------------------------------------

    def _log(self, text: str) -> None:
        line = f"[{self.robot.time:9.2f}] {text}"
        print(line, file=sys.stderr, flush=True)
        self.rospy.loginfo(line)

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
        assert self.speech is not None  # the service is advertised only with the speech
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
            id=grip_mod.GRIPPER_IDS[g.kind],
            ui_type=grip_mod.UI_TYPE[g.kind],
            manufacturer="Rethink Research Robot",
            product="Suction Cup Gripper" if g.kind == grip_mod.SUCTION else "Electric Parallel Gripper",
            has_calibration=g.kind == grip_mod.ELECTRIC,
            controls_grip=True,
            senses_grip=True,
            controls_position=g.kind == grip_mod.ELECTRIC,
            senses_position=True,
        )
        self.pub_ee_props[arm].publish(props)

    # periodic publication (simulation thread) ------------------------------------------------------

    def publish_clock(self) -> None:
        self.pub_clock.publish(_msg("rosgraph_msgs/Clock")(clock=self.stamp()))
        with self._time_cond:
            self._time_cond.notify_all()

    def publish_robot(self) -> None:
        """The robot's state topics; one that nobody subscribes to is neither built nor sent (each
        is read from the simulation when it is published, so a late subscriber gets the next one,
        as from a real robot)."""
        r = self.robot
        stamp = self.stamp()
        model = r.world.robot
        if _wanted(self.pub_joints):
            names = list(model.movable)
            js = _msg("sensor_msgs/JointState")()
            js.header.stamp = stamp
            js.name = names
            js.position = model.positions(names)
            js.velocity = model.velocities(names)
            js.effort = model.efforts(names)
            self.pub_joints.publish(js)
        transforms = []
        tf = _wanted(self.pub_tf)
        for arm in ARMS:
            a, g, c = r.arms[arm], r.grippers[arm], r.controllers[arm]
            if _wanted(self.pub_endpoint[arm]):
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
            if c.busy() and _wanted(self.pub_command[arm]):
                cmd = _msg("baxter_core_msgs/JointCommand")(
                    mode=1, command=list(a.goal), names=list(a.joint_names)
                )
                self.pub_command[arm].publish(cmd)
            if _wanted(self.pub_cd[arm]):
                cd = _msg("baxter_core_msgs/CollisionDetectionState")(collision_state=g.in_contact())
                cd.header.stamp = stamp
                self.pub_cd[arm].publish(cd)
            if _wanted(self.pub_range[arm]):
                rng = _msg("sensor_msgs/Range")(
                    radiation_type=1,
                    field_of_view=0.5,
                    min_range=arm_mod.IR_MIN,
                    max_range=arm_mod.IR_MAX,
                    range=a.range(),
                )
                rng.header.stamp = stamp
                rng.header.frame_id = f"{arm}_hand_range"
                self.pub_range[arm].publish(rng)
            if _wanted(self.pub_ee_state[arm]):
                st = _msg("baxter_core_msgs/EndEffectorState")(
                    timestamp=stamp,
                    id=grip_mod.GRIPPER_IDS[g.kind],
                    enabled=1,
                    calibrated=g.calibrated,
                    ready=1,
                    moving=int(g.moving()),
                    gripping=g.gripping,
                    missed=0,
                    error=0,
                    reverse=0,
                    position=g.position(),
                    force=30.0 if g.gripping else 0.0,
                    state="{}",
                )
                if g.commands:
                    last = g.commands[-1]
                    st.command, st.command_sender, st.command_sequence = (
                        last.command, last.sender, last.sequence
                    )
                self.pub_ee_state[arm].publish(st)
            if tf:
                for link, frame in (
                    (f"{arm}_hand_camera_link", f"{arm}_hand_camera"),
                    (f"{arm}_gripper", f"{arm}_gripper"),
                    (f"{arm}_hand_range_link", f"{arm}_hand_range"),
                ):
                    transforms.append(
                        transform_stamped(pose_matrix(*model.link_pose(link)), "base", frame, stamp)
                    )
        if tf:
            self.pub_tf.publish(tf_message(transforms))

    def publish_commands(self) -> None:
        for arm in ARMS:
            g = self.robot.grippers[arm]
            while self._sent_commands[arm] < len(g.commands):
                c = g.commands[self._sent_commands[arm]]
                self._sent_commands[arm] += 1
                self.pub_ee_cmd[arm].publish(
                    _msg("baxter_core_msgs/EndEffectorCommand")(
                        id=grip_mod.GRIPPER_IDS[g.kind],
                        command=c.command,
                        args=c.args,
                        sender=c.sender,
                        sequence=c.sequence,
                    )
                )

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
        """Both hand cameras' image and camera_info, for a camera only while somebody subscribes.

        A changed view is rendered by the render worker (``render_worker``: the other core) and
        published when it is ready, stamped with the sim time of the view; at most one frame per
        camera is in flight (the next waits for it), so every due frame goes out. A view that did
        not change (``World.frame_key``: camera and the objects in view still) is neither rendered
        nor converted again: the last message goes out with the new stamp, and at most every
        ``STILL_FRAME_PERIOD`` wall seconds. While nothing moves the simulation runs many times
        faster than real time, and re-sending the same picture hundreds of times a wall second
        would only load the detectors with identical work; a changed view always goes out.
        """
        now = time.monotonic()
        world = self.robot.world
        for arm in ARMS:
            if (
                self.pub_image[arm].get_num_connections() == 0
                and self.pub_info[arm].get_num_connections() == 0
            ):
                continue
            key = world.frame_key(arm)
            pending = self._camera_pending.get(arm)
            if pending is not None and pending[0] == key:
                continue  # this very view is being rendered
            cached = self._camera_msgs.get(arm)
            if cached is not None and cached[0] == key:
                if now - self._camera_sent[arm] >= STILL_FRAME_PERIOD:
                    self._send_frame(arm, cached, self.stamp())
                continue
            if pending is not None:
                self.collect_frames(block=True, only=arm)
            stamp = self.stamp()
            if self.render_worker is not None:
                try:
                    self.render_worker.submit(
                        arm, world.cameras[arm], world.camera_pose(arm), world.object_poses()
                    )
                    self._camera_pending[arm] = (key, stamp)
                    continue
                except RenderWorkerError as exc:
                    self._drop_worker(exc)
            self._frame_ready(arm, key, stamp, cv2.cvtColor(world.camera_image(arm), cv2.COLOR_RGB2BGR))

    def collect_frames(self, block: bool = False, only: str | None = None) -> None:
        """Publish the frames the render worker has finished (waiting for them with ``block``)."""
        for arm in [only] if only else list(self._camera_pending):
            if arm not in self._camera_pending or self.render_worker is None:
                continue
            try:
                bgr = self.render_worker.wait(arm, 30.0) if block else self.render_worker.result(arm)
            except RenderWorkerError as exc:
                self._drop_worker(exc)
                return
            if bgr is not None:
                key, stamp = self._camera_pending.pop(arm)
                self._frame_ready(arm, key, stamp, bgr)

    def _drop_worker(self, exc: Exception) -> None:
        """The render worker failed: render in this process from now on."""
        self.rospy.logwarn(f"{exc}; rendering the hand cameras in the simulation thread")
        self.render_worker = None
        self._camera_pending.clear()

    def _frame_ready(self, arm: str, key: bytes, stamp: Time, bgr: Any) -> None:
        frame = f"{arm}_hand_camera"
        image = array_to_image(bgr, "bgr8", stamp, frame)
        cached = (key, image, camera_info_message(self.robot.world.cameras[arm], stamp, frame))
        self._camera_msgs[arm] = cached
        self._send_frame(arm, cached, stamp)

    def _send_frame(self, arm: str, cached: tuple[bytes, Any, Any], stamp: Time) -> None:
        _, image, info = cached
        image.header.stamp = info.header.stamp = stamp
        self.pub_image[arm].publish(image)
        self.pub_info[arm].publish(info)
        self._camera_sent[arm] = time.monotonic()

    def publish_display(self) -> None:
        with self._lock:
            if not self._display_dirty or self.pub_xdisplay.get_num_connections() == 0:
                return
            self._display_dirty = False
            img = self.display.render(self.robot.time)
        self.pub_xdisplay.publish(array_to_image(img, "bgr8", self.stamp(), ""))

    # the loop ---------------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the render worker."""
        if self.render_worker is not None:
            self.render_worker.close()
            self.render_worker = None

    def run(self, duration: float | None = None) -> None:
        """Step the simulation (paced at the real-time factor) until shutdown or ``duration`` sim s."""
        a = self.args
        every = {
            "robot": max(1, round(1.0 / (a.robot_rate * DT))),
            "camera": max(1, round(1.0 / (a.camera_rate * DT))),
            "slow": round(1.0 / DT),
        }
        rtf, cap = a.real_time_factor, a.still_factor
        wall0, sim0 = time.monotonic(), self.robot.time
        still_wall = wall0
        tick = 0
        was_still = False
        self.publish_clock()
        last_clock = time.monotonic()
        while not self.rospy.is_shutdown():
            if duration is not None and self.robot.time - sim0 >= duration:
                break
            self.robot.step()
            tick += 1
            # /clock every tick, but at most every CLOCK_PERIOD of wall time: at 10-100x real time a
            # message per tick would be thousands a second, and every node on sim time (each loop
            # paced by rospy.Rate in sim time) would wake for each of them
            now = time.monotonic()
            if now - last_clock >= CLOCK_PERIOD:
                self.publish_clock()
                last_clock = now
            self.publish_commands()
            # robot states: at --robot-rate while anything moves, at 1 Hz (sim) while nothing does
            # (the robot sleeps, or an arm waits for the human), and once as it comes to rest
            still = self.robot.still
            if tick % (every["slow"] if still else every["robot"]) == 0 or (still and not was_still):
                self.publish_robot()
            was_still = still
            if tick % every["camera"] == 0:
                self.publish_cameras()
            elif self._camera_pending:
                self.collect_frames()
            if tick % 10 == 0:
                self.publish_display()
            if tick % every["slow"] == 0:
                self.publish_buttons()
                self.publish_objects()
            ahead = 0.0
            if rtf > 0:
                ahead = (self.robot.time - sim0) / rtf - (time.monotonic() - wall0)
                if ahead < -MAX_LAG:
                    wall0 -= ahead + MAX_LAG
                    ahead = -MAX_LAG
            if still and cap > 0 and (rtf == 0 or rtf > cap):
                # nothing moves: at most --still-factor times real time. The planner and the
                # builder react in wall time; a clock racing at thousands of times real time
                # would turn their milliseconds into seconds of simulated time
                still_wall = max(still_wall + DT / cap, time.monotonic() - 0.05)
                ahead = max(ahead, still_wall - time.monotonic())
            else:
                still_wall = time.monotonic()
            if ahead > 0.002 or (ahead > 0 and rtf > 0):
                time.sleep(ahead)
                if time.monotonic() - last_clock >= CLOCK_PERIOD:
                    self.publish_clock()
                    last_clock = time.monotonic()
