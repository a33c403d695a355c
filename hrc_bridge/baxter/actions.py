"""The modular-furniture action provider's arm controllers, without any transport.

``Robot`` is the whole simulated robot side: the world, both arms and grippers, the in-process
perception, and one ``ArmController`` per arm that implements the original ``ArmCtrl`` /
``ArmPerceptionCtrl`` / modular ``LeftCtrl``/``RightCtrl`` behaviour (original_system.md 3):

- action DBs exactly as the original's ``list_actions`` (left: ``get, get_pass, home, pass,
  release``; right: ``cleanup, get, get_pass, hold_leg, hold_top, home, pass, release``), the
  object DBs of ``modular_furniture.launch``, the object-DB gate before the action check;
- the step sequences of 3.6, the response strings of ``DoAction`` and ``success`` semantics;
- the ArmState timeline of 3.3: ``{prev state, action, ""}`` at setAction, ``{WORKING, action,
  selected}``, optionally ``{KILLED, ...}``, then ``{DONE|ERROR, action, chosen}``;
- the reply comes at least 0.5 s after the request, as soon as the state is START/DONE/ERROR, so
  a failure replies while the internal recovery (``internal_recovery``) is still moving the arm.

Fixes of the original's bugs (each also named where it is implemented):

- **G14 concurrency**: a request to a busy arm no longer resets the running action's object and
  sub-state. Requests queue per arm (FIFO, at most ``QUEUE_LIMIT`` waiting) and each starts when
  the previous one, recovery included, has finished, which is what the original's thread join made
  clients wait for; a request beyond the queue limit gets ``success=false, "Action failed"`` at
  once. ``list_actions``/``list_objects`` are answered immediately and change nothing.
- **G5 hold timeouts**: ``hold_leg``/``hold_top`` honour the request's ids as the two cuff timeouts
  when two or more are given (supportive.py sends ``[60, 180]``), else 30 s / 180 s.
- **G13 stale detections**: each action starts with an empty list of visible ids, so a part that is
  no longer in the pool gives "No object detected" instead of a blind pick at its old position.
- Motion loops time out (``arm.MOTION_TIMEOUT``) instead of hanging forever.
- The electric gripper's ``close()`` is followed by a wait (at most 0.5 s) for the fingers to stop
  before the arm lifts: the real gripper closed faster than the arm started rising; in simulation
  the fingers would otherwise leave the object behind.

Adaptations to the simulated robot (not bugs of the original, but of its geometry):

- the modular left pass carries legs to (0.50, 0.90, 0.2) instead of (0.50, 0.93, 0.2), which our
  model's left arm cannot reach with the pool orientation (``LEG_DROP``);
- the screwdriver's grasp offsets are 0 (``_offsets``); the boxes' are the original's;
- at a ``pass`` the upper-cuff press is also the human taking the object: the simulated hand takes
  it from the gripper (``_hand_to_human``); boxes are put down on the table by the arm instead.

The simulated robot has no IR dropout, so ``No callback from the IR sensor`` only appears when the
IR fault is injected. Faults on demand (``Faults``): object not found, slipping grasp, IK failure,
each a probability per action, drawn from the robot's seeded RNG.

Everything runs in the simulation thread: ``Robot.step()`` drains the inbox (requests, button
presses) filled by other threads, advances each arm's action generator by one control tick and
steps the physics.
"""

from __future__ import annotations

import queue
import random
import threading
from collections import deque
from collections.abc import Callable, Generator
from dataclasses import dataclass, field

import numpy as np

from hrc_bridge.baxter import arm as arm_mod
from hrc_bridge.baxter.arm import LOOSE, Arm, IKSolver
from hrc_bridge.baxter.gripper import ELECTRIC, Gripper
from hrc_bridge.baxter.layout import WORKSPACE_SPOTS
from hrc_bridge.baxter.perception import PerceptionClient
from hrc_bridge.baxter.world import DT, World

Action = Generator[None, None, bool]

# DoAction constants (human_robot_collaboration_msgs/DoAction)
LIST_OBJECTS, LIST_ACTIONS, ACTION_HOME, ACTION_RELEASE = "list_objects", "list_actions", "home", "release"
NO_IR_SENSOR = "No callback from the IR sensor"
OBJ_NOT_IN_DB = "Requested object not available in DB"
NO_OBJ = "No object detected"
ACT_KILLED = "Action killed by user"
ACT_NOT_IN_DB = "Requested action not available in DB"
ACT_NOT_IMPL = "Action not implemented"
ACT_FAILED = "Action failed"
INV_KIN_FAILED = "Inverse Kinematics failed"

# states (robot_utils/utils.h)
START, WORKING, DONE, ERROR, KILLED, STOPPED, RECOVER = (
    "START",
    "WORKING",
    "DONE",
    "ERROR",
    "KILLED",
    "STOPPED",
    "RECOVER",
)

#: objects of modular_furniture.launch (``/action_provider/objects_left|right``)
OBJECTS_LEFT = {"table_top": 200, "leg_1": 150, "leg_2": 151, "leg_3": 152, "leg_4": 153}
OBJECTS_RIGHT = {"screwdriver": 1, "screws_box": 2, "brackets_box": 3}
DEFAULT_OBJECTS = {"left": OBJECTS_LEFT, "right": OBJECTS_RIGHT}

ACTIONS = {
    "left": ("get", "get_pass", "home", "pass", "release"),
    "right": ("cleanup", "get", "get_pass", "hold_leg", "hold_top", "home", "pass", "release"),
}
#: actions that skip the object-DB gate (ArmCtrl::serviceCb)
NO_OBJECT_ACTIONS = {"home", "release", "hold", "hold_leg", "hold_top", "start_hold", "end_hold"}

REPLY_DELAY = 0.5  # s: serviceCb sleeps this long before polling the state
CUFF_TIMEOUT_PASS = 60.0
HOLD_TIMEOUTS = (30.0, 180.0)
QUEUE_LIMIT = 8
#: objects released in place by the modular left pass (others are carried to LEG_DROP first)
RELEASE_IN_PLACE = {"seat", "chair_back", "table_top"}
#: the modular left pass carries legs to (0.50, 0.93, 0.2); our model's left arm (electric-gripper
#: fingers as the suction cup) reaches y = 0.90 at that height and orientation, not 0.93
LEG_DROP = (0.50, 0.90, 0.20)
BOXES = {"screws_box", "brackets_box"}


@dataclass
class Faults:
    """Per-action probabilities of injected failures (0 = never)."""

    not_found: float = 0.0  # the camera does not see the requested objects -> "No object detected"
    slip: float = 0.0  # the grasp slips after the lift -> "Action failed"
    ik: float = 0.0  # IK finds no solution -> "Inverse Kinematics failed"
    no_ir: float = 0.0  # no IR callback -> "No callback from the IR sensor"


@dataclass
class Reply:
    """The pending answer to a DoAction request; ``event`` is set when it is ready."""

    success: bool = False
    response: str = ""
    event: threading.Event = field(default_factory=threading.Event)

    def set(self, success: bool, response: str) -> None:
        self.success, self.response = success, response
        self.event.set()

    def wait(self, timeout: float) -> bool:
        """Block until the reply is ready (True) or ``timeout`` wall seconds pass (False)."""
        return self.event.wait(timeout)


@dataclass
class Request:
    """One DoAction request; ``recovery``/``faults`` override the robot's (read by the caller)."""

    action: str
    objects: list[int]
    reply: Reply = field(default_factory=Reply)
    recovery: bool | None = None
    faults: Faults | None = None


StateListener = Callable[[str, str, str, str], None]  # (arm, state, action, object)
WaitListener = Callable[[str, dict], None]  # (arm, {"wait": ..., "action": ..., "object": ...} or {})


class ArmController:
    """``ArmCtrl`` of one arm: state machine, action and object DBs, and the actions themselves."""

    def __init__(self, robot: Robot, side: str, objects: dict[str, int]) -> None:
        self.robot = robot
        self.side = side
        self.arm: Arm = robot.arms[side]
        self.gripper: Gripper = robot.grippers[side]
        self.perception: PerceptionClient = robot.perception[side]
        # ArmCtrl keeps std::map<int, string>: sorted by id; insert never overwrites
        self.objects: dict[int, str] = {}
        for name, oid in objects.items():
            self.objects.setdefault(int(oid), str(name))
        self.objects = dict(sorted(self.objects.items()))
        self.actions: dict[str, Callable[[], Action]] = {
            "get": self._get,
            "get_pass": self._get_pass,
            "home": self._home,
            "pass": self._pass,
            "release": self._release,
        }
        if side == "right":
            self.actions.update({"cleanup": self._cleanup, "hold_leg": self._hold, "hold_top": self._hold})
        self.actions = dict(sorted(self.actions.items()))
        self.state = START
        self.action = ""
        self.object = ""
        self.sub_state = ""
        self.prev_action = ""
        self.object_ids: list[int] = []
        self.selected = -1
        self.pick_position: np.ndarray | None = None
        self.queue: deque[Request] = deque()
        self._worker: Generator[None, None, None] | None = None
        self._pending_reply: tuple[float, Request] | None = None
        self._upper_presses = 0
        self._slip = False
        self.step = ""  # the step of the running action (for failure logs)
        self.publish(START, "", "")

    # listings -----------------------------------------------------------------------------------

    def list_actions(self) -> str:
        """The ``list_actions`` reply: action keys in std::map order joined by ", "."""
        return ", ".join(self.actions)

    def list_objects(self) -> str:
        """The ``list_objects`` reply: "[id] name, ..." sorted by id, "" for an empty DB."""
        return ", ".join(f"[{oid}] {name}" for oid, name in self.objects.items())

    # state --------------------------------------------------------------------------------------

    def publish(self, state: str, action: str, obj: str) -> None:
        self.state, self.action, self.object = state, action, obj
        for listener in self.robot.state_listeners:
            listener(self.side, state, action, obj)

    def set_state(self, state: str) -> None:
        """``ArmCtrl::setState`` with its side effects on the sub-state."""
        if state == KILLED and self.state != WORKING:
            return
        if state == DONE:
            self.sub_state = self.action
        elif state == KILLED:
            self.sub_state = ACT_KILLED
        elif state == ERROR and self.sub_state in ("", "check_obj_ids"):
            self.sub_state = ACT_FAILED
        self.arm.killed = state == KILLED
        self.publish(state, self.action, self.objects.get(self.selected, ""))

    def busy(self) -> bool:
        return self._worker is not None

    # requests -----------------------------------------------------------------------------------

    def submit(self, request: Request) -> None:
        """Queue a request (simulation thread)."""
        if len(self.queue) >= QUEUE_LIMIT:
            request.reply.set(False, ACT_FAILED)
            return
        self.queue.append(request)

    def kill(self) -> None:
        """Lower cuff press: KILLED, only while WORKING."""
        self.set_state(KILLED)

    def upper_pressed(self) -> None:
        self._upper_presses += 1

    def tick(self) -> None:
        """One control period: start the next request if idle, advance the running one."""
        if self._worker is None and self.queue:
            self._worker = self._serve(self.queue.popleft())
        if self._worker is not None:
            try:
                next(self._worker)
            except StopIteration:
                self._worker = None
        if self._pending_reply is not None:
            due, request = self._pending_reply
            if self.robot.time + 1e-9 >= due:
                self._pending_reply = None
                self._send_reply(request)

    def _send_reply(self, request: Request) -> None:
        success = self.state in (START, DONE)
        request.reply.set(success, "" if success else self.sub_state)

    def _serve(self, request: Request) -> Generator[None, None, None]:
        t_request = self.robot.time
        # ArmCtrl::serviceCb: reset, setAction, object check
        self.sub_state = ""
        self.object_ids = []
        self.selected = -1
        self.prev_action = self.action
        self.publish(self.state, request.action, "")
        if request.action not in NO_OBJECT_ACTIONS:
            valid = [oid for oid in request.objects if oid in self.objects]
            if not valid:
                request.reply.set(False, OBJ_NOT_IN_DB)
                return
            self.object_ids = list(request.objects)
            self.selected = valid[0]
        else:
            # G5 fix: keep the request's ids (the hold timeouts)
            self.object_ids = list(request.objects)
        # the worker thread (ArmCtrl::InternalThreadEntry)
        recovery = self.robot.internal_recovery() if request.recovery is None else request.recovery
        faults = self.robot.draw_faults(request.faults)
        self.perception.hidden = set(self.objects) if faults.not_found else set()
        self.arm.ik_fault = faults.ik
        self._slip = faults.slip
        self._no_ir = faults.no_ir
        # G13 fix: detections are those of this action; the original kept the visible ids of earlier
        # actions (an empty detector message does not clear them) and picked blindly at stale poses
        self.perception.reset()
        self.step = "start"
        self.set_state(WORKING)
        fn = self.actions.get(request.action)
        if fn is None:
            self.sub_state = ACT_NOT_IN_DB
            ok = False
            yield
        else:
            ok = yield from fn()
        self.arm.ik_fault = False
        self.perception.hidden = set()
        if self.state == KILLED:
            ok = False
        self.set_state(DONE if ok else ERROR)
        self.arm.killed = False
        if not ok:
            self.robot.log(
                f"{self.side} {request.action} {request.objects}: {self.sub_state} (at step '{self.step}')"
            )
        self._pending_reply = (max(self.robot.time, t_request + REPLY_DELAY), request)
        if not ok and recovery and request.action not in (ACTION_HOME, ACTION_RELEASE):
            yield from self._recover(request.action)
        # the next request starts only after the reply went out (the thread join)
        while self._pending_reply is not None:
            yield

    # helpers ------------------------------------------------------------------------------------

    def ok(self) -> bool:
        return self.arm.ok()

    def _go(self, pos, quat, mode: str = LOOSE) -> Action:
        """``ArmCtrl::goToPose``: sets INV_KIN_FAILED on failure unless killed."""
        ok = yield from self.arm.go_to_pose(pos, quat, mode)
        if not ok and self.state != KILLED:
            self.sub_state = INV_KIN_FAILED
        return ok

    def _close(self) -> Action:
        self.gripper.close()
        if self.gripper.kind == ELECTRIC:
            for _ in range(int(0.5 / DT)):  # fix: let the fingers close before lifting
                yield
                if not self.gripper.moving():
                    break
        return True

    def _wait_cuff_upper(self, timeout: float, what: str) -> Action:
        """``waitForUserCuffUpperFb``: only a press after the wait starts counts."""
        presses = self._upper_presses
        self.step = f"wait for the upper cuff ({what})"
        info = {
            "wait": what,
            "action": self.action,
            "object": self.objects.get(self.selected, ""),
            "timeout": timeout,
        }
        self.robot.notify_wait(self.side, info)
        try:
            for _ in range(max(1, round(timeout / DT))):
                if not self.ok():
                    return False
                if self._upper_presses > presses:
                    return True
                yield
            return False
        finally:
            self.robot.notify_wait(self.side, {})

    def _object_name(self) -> str:
        return self.objects.get(self.selected, "")

    # actions ------------------------------------------------------------------------------------

    def _home(self) -> Action:
        ok = yield from self.arm.home_pose_strict()
        self.gripper.open()
        return ok

    def _release(self) -> Action:
        ok = self.gripper.open()
        yield
        return ok

    def _select_object_for_pickup(self) -> Action:
        """``selectObject4PickUp``: a random visible id among the requested ones."""
        self.sub_state = "check_obj_ids"
        if not (yield from self.perception.wait_for_ok(self.ok)):
            self.sub_state = NO_OBJ
            return False
        if not (yield from self.perception.wait_for_objs_found(self.ok)):
            self.sub_state = NO_OBJ
            return False
        candidates = [
            oid for oid in self.object_ids if oid in self.objects and oid in self.perception.visible
        ]
        if not candidates:
            self.sub_state = NO_OBJ
            return False
        self.selected = self.robot.rng.choice(candidates)
        self.sub_state = ""
        return True

    def _offsets(self) -> tuple[float, float]:
        """Grasp offsets of the modular right arm. The boxes' are the original's (a finger each side
        of a wall); the screwdriver's (+1 cm get, -1 cm cleanup) are calibrated to 0 for our gripper:
        its open fingers leave 4.2 cm around the 3 cm handle, so a 1 cm offset lands a finger on it."""
        name = self._object_name()
        if self.side == "left" or name == "screwdriver":
            return 0.0, 0.0
        if self.action == "cleanup":
            return 0.020, -0.058
        return 0.06, 0.0

    def _orientation(self):
        if self.action == "cleanup":
            return arm_mod.VERTICAL_ORI[self.side]
        return arm_mod.POOL_ORI[self.side]

    def _contact(self) -> bool:
        """``determineContactCondition``."""
        if self.arm.has_collided_ir(arm_mod.STRICT):
            return True
        if self.gripper.in_contact():
            pos, quat = self.arm.endpoint()
            self.arm.go_to_pose_no_check((pos[0], pos[1], pos[2] + 0.002), quat)
            return True
        z = self.arm.endpoint()[0][2]
        if self.side == "left":
            return self.action in ("get", "get_pass") and z < -0.28
        if self._object_name() == "screwdriver":
            return False
        return z < (-0.17 if self.action == "cleanup" else -0.28)

    def _pick_up_object(self) -> Action:
        """``pickUpObject``: approach, then descend while re-estimating the object's position."""
        if self._no_ir:
            self.sub_state = NO_IR_SENSOR
            return False
        oid = self.selected
        self.step = "detect"
        if not (yield from self.perception.wait_for_data(oid, self.ok)):
            self.sub_state = NO_OBJ if self.state != KILLED else self.sub_state
            return False
        dx, dy = self._offsets()
        quat = self._orientation()
        obj = self.perception.positions[oid]
        z_now = self.arm.endpoint()[0][2]
        self.step = "approach"
        if not (yield from self._go((obj[0] + dx, obj[1] + dy, z_now - 0.15), quat, LOOSE)):
            return False
        if not (yield from self.perception.wait_for_data(oid, self.ok)):
            self.sub_state = NO_OBJ if self.state != KILLED else self.sub_state
            return False
        z_start = self.arm.endpoint()[0][2]
        self.step = "descend"
        poll_ticks = round(0.1 / DT)  # servoing updates at the camera's 10 Hz
        failures = 0
        for tick in range(int(arm_mod.MOTION_TIMEOUT / DT)):
            if not self.ok():
                return False
            if self._contact():
                return True
            if tick % poll_ticks == 0:
                self.perception.poll(oid, fallback=False)
            obj = self.perception.positions[oid]
            target = (obj[0] + dx, obj[1] + dy, z_start - self.arm.speed * tick * DT)
            if self.arm.go_to_pose_no_check(target, quat):
                failures = 0
            else:
                failures += 1
                if failures >= 10:
                    return False
            yield
        return False

    def _get(self) -> Action:
        """``ArmCtrl::getObject``."""
        self.pick_position = None
        self.step = "home"
        if not (yield from self.arm.home_pose_strict()):
            return False
        yield from self.arm.wait(0.05)
        if len(self.object_ids) > 1 and not (yield from self._select_object_for_pickup()):
            return False
        if not (yield from self._pick_up_object()):
            return False
        self.step = "grip"
        yield from self._close()
        self.pick_position = np.asarray(self.arm.endpoint()[0])
        self.step = "lift"
        if not (yield from self.arm.move_arm("up", 0.1)):
            return False
        if self._slip:
            self.gripper.detach()
        self.step = "home with the object"
        if not (yield from self.arm.home_pose_strict()):
            return False
        self.step = "check gripping"
        return self.gripper.is_gripping()

    def _get_pass(self) -> Action:
        if not (yield from self._get()):
            return False
        self.prev_action = "get"
        return (yield from self._pass())

    def _hand_to_human(self) -> None:
        """The builder's upper-cuff press at a pass: the human takes the object from the gripper."""
        name = self.gripper.held
        if name is None or name in BOXES:
            return
        self.gripper.detach()
        spot = WORKSPACE_SPOTS.get(name)
        if spot is not None:
            self.robot.world.human_carry(name, spot)

    def _pass(self) -> Action:
        """``passObject`` with the modular overrides (left: legs carried away first; right: boxes
        put on the table)."""
        self.step = "pass: previous action"
        if self.prev_action != "get":
            return False
        self.step = "pass: to the pass pose"
        name = self._object_name()
        if self.side == "left":
            if not (yield from self._go((0.80, 0.26, 0.32), arm_mod.HORIZONTAL_ORI_L)):
                return False
            yield from self.arm.wait(0.5)
            if not (yield from self._wait_cuff_upper(CUFF_TIMEOUT_PASS, "pass")):
                return False
            self._hand_to_human()
            if name not in RELEASE_IN_PLACE:
                if not (yield from self._go(LEG_DROP, arm_mod.POOL_ORI["left"])):
                    return False
                yield from self.arm.wait(0.22)
            self.gripper.open()
            return (yield from self.arm.home_pose_strict())
        if name in BOXES:
            if not (yield from self.arm.hover_above_table(0.20)):
                self.sub_state = INV_KIN_FAILED if self.state != KILLED else self.sub_state
                return False
            y = -0.30 if name == "screws_box" else -0.10
            if not (yield from self._go((0.63, y, -0.14), arm_mod.VERTICAL_ORI_R2)):
                return False
        elif not (yield from self._go((0.85, -0.26, 0.27), arm_mod.HORIZONTAL_ORI_R)):
            return False
        yield from self.arm.wait(0.25)
        if not (yield from self._wait_cuff_upper(CUFF_TIMEOUT_PASS, "pass")):
            return False
        self._hand_to_human()
        self.gripper.open()
        yield from self.arm.wait(0.2)
        return (yield from self.arm.home_pose_strict())

    def _cleanup(self) -> Action:
        """``ArmCtrl::cleanUpObject`` (modular right only)."""
        if not (yield from self._go((0.65, -0.25, 0.25), arm_mod.VERTICAL_ORI_R)):
            return False
        yield from self.arm.wait(0.05)
        if len(self.object_ids) > 1:
            yield from self._select_object_for_pickup()  # its result is ignored, as in the original
            self.sub_state = ""
        if not (yield from self._pick_up_object()):
            return False
        yield from self._close()
        if not (yield from self.arm.move_arm("up", 0.3)):
            return False
        if self._slip:
            self.gripper.detach()
        if not (yield from self.arm.home_pose_strict()):
            return False
        drop = {
            "screwdriver": (0.20, -0.85, -0.30),
            "brackets_box": (0.00, -0.85, -0.25),
            "screws_box": (-0.15, -0.85, -0.25),
        }.get(self._object_name())
        if drop is not None and not (yield from self._go(drop, arm_mod.POOL_ORI["right"])):
            return False
        yield from self.arm.wait(0.25)
        self.gripper.open()
        return (yield from self.arm.home_pose_strict())

    def _hold(self) -> Action:
        """``holdObject`` = ``startHold`` + ``endHold`` for hold_leg / hold_top."""
        if self.gripper.kind != ELECTRIC:
            return False
        t1, t2 = HOLD_TIMEOUTS
        if len(self.object_ids) >= 2:  # G5 fix: the request's timeouts
            t1, t2 = float(self.object_ids[0]), float(self.object_ids[1])
        if self.action == "hold_top":
            pose = ((0.72, -0.31, 0.032), (0.54, 0.75, 0.29, 0.22))
        else:
            pose = ((0.80, -0.40, 0.30), arm_mod.HORIZONTAL_ORI_R)
        if not (yield from self._go(*pose)):
            return False
        yield from self.arm.wait(0.5)
        if not (yield from self._wait_cuff_upper(t1, "hold_start")):
            return False
        yield from self._close()
        if not (yield from self.arm.wait(1.0)):
            return False
        if not (yield from self._wait_cuff_upper(t2, "hold_end")):
            return False
        self.gripper.open()
        if not (yield from self.arm.wait(1.0)):
            return False
        return (yield from self.arm.home_pose_strict())

    # recovery -----------------------------------------------------------------------------------

    def _go_home(self) -> Action:
        yield from self.arm.home_pose_strict()
        self.gripper.open()
        return True

    def _recover(self, action: str) -> Action:
        """``recoverFromError``: modular left puts a gripped part back (``recoverGet``); else home."""
        if self.side == "left" and action in ("get", "get_pass") and self.gripper.is_gripping():
            yield from self.arm.hover_above_pool(LOOSE)
            if self.pick_position is None:
                return (yield from self._go_home())
            x, y, z = self.pick_position
            yield from self.arm.go_to_pose((x, y, z + 0.01), arm_mod.POOL_ORI["left"])
            self.gripper.open()
            return (yield from self.arm.home_pose_strict())
        return (yield from self._go_home())


class Robot:
    """The simulated robot side: world, arms, grippers, perception and both arm controllers."""

    def __init__(
        self,
        *,
        seed: int = 0,
        objects: dict[str, dict[str, int]] | None = None,
        faults: Faults | None = None,
        internal_recovery: Callable[[], bool] | None = None,
        sender: str = "/modular_action_provider",
        scene_seed: int | None = None,
    ) -> None:
        self.world = World(scene_seed=scene_seed)
        self.rng = random.Random(seed)
        self.faults = faults or Faults()
        self._internal_recovery = internal_recovery or (lambda: True)
        self.state_listeners: list[StateListener] = []
        self.wait_listeners: list[WaitListener] = []
        self.log_listeners: list[Callable[[str], None]] = []
        self.ik = IKSolver()
        self.arms = {side: Arm(self.world, side, self.ik) for side in ("left", "right")}
        self.grippers = {side: Gripper(self.world, side, sender) for side in ("left", "right")}
        self.perception = {side: PerceptionClient(self.world, side) for side in ("left", "right")}
        self.waits: dict[str, dict] = {"left": {}, "right": {}}
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        dbs = objects if objects is not None else DEFAULT_OBJECTS
        self.controllers = {side: ArmController(self, side, dbs.get(side, {})) for side in ("left", "right")}
        self.buttons = {(side, b): 0 for side in ("left", "right") for b in ("upper", "lower")}
        self.button_listeners: list[Callable[[str, str, int], None]] = []
        self._asleep = False  # quiescent and idle: steps only advance the clock until an input arrives
        self._still = False  # the last step moved nothing (no physics step)
        self._still_commands: tuple = ()  # ``_commands()`` when that was established

    @property
    def time(self) -> float:
        return self.world.time

    @property
    def asleep(self) -> bool:
        """True while nothing moves and no request is pending (steps only advance the clock)."""
        return self._asleep

    @property
    def still(self) -> bool:
        """True when the last step moved nothing (quiescent: only the clock advanced), busy or not."""
        return self._still

    def internal_recovery(self) -> bool:
        """The ``/action_provider/internal_recovery`` parameter, read at the start of every action."""
        try:
            return bool(self._internal_recovery())
        except Exception:
            return True

    def draw_faults(self, faults: Faults | None = None) -> Faults:
        """Which faults strike this action (one draw per fault kind with a non-zero probability)."""
        f = faults or self.faults
        return Faults(
            not_found=self.rng.random() < f.not_found if f.not_found else False,
            slip=self.rng.random() < f.slip if f.slip else False,
            ik=self.rng.random() < f.ik if f.ik else False,
            no_ir=self.rng.random() < f.no_ir if f.no_ir else False,
        )

    def log(self, text: str) -> None:
        """A line for the process log (failure reasons)."""
        for listener in self.log_listeners:
            listener(text)

    def notify_wait(self, side: str, info: dict) -> None:
        self.waits[side] = info
        for listener in self.wait_listeners:
            listener(side, info)

    # thread-safe entry points -------------------------------------------------------------------

    def request(
        self,
        side: str,
        action: str,
        objects: list[int],
        *,
        recovery: bool | None = None,
        faults: Faults | None = None,
    ) -> Reply:
        """Submit a DoAction request from any thread; the listings are answered at once."""
        controller = self.controllers[side]
        if action == LIST_ACTIONS:
            reply = Reply()
            reply.set(True, controller.list_actions())
            return reply
        if action == LIST_OBJECTS:
            reply = Reply()
            reply.set(True, controller.list_objects())
            return reply
        req = Request(action, list(objects), recovery=recovery, faults=faults)
        self._inbox.put(("request", side, req))
        return req.reply

    def press(self, side: str, button: str, state: int = 1) -> None:
        """A cuff button changes state (1 = pressed) from any thread: "upper" (OK) or "lower" (kill)."""
        if button not in ("upper", "lower") or side not in self.controllers:
            raise ValueError(f"unknown button {side}_{button}")
        self._inbox.put(("button", side, (button, int(state))))

    def human(self, op: str, name: str, target: tuple[float, float, float] | None = None) -> None:
        """The builder's hand moves an object (any thread): op "carry" to ``target`` or its spot."""
        self._inbox.put(("human", op, (name, target)))

    # simulation thread --------------------------------------------------------------------------

    def _drain(self) -> int:
        """Apply the inputs queued by other threads; returns how many there were."""
        count = 0
        while True:
            try:
                kind, a, b = self._inbox.get_nowait()
            except queue.Empty:
                return count
            count += 1
            if kind == "request":
                self.controllers[a].submit(b)
            elif kind == "button":
                button, state = b
                previous = self.buttons[(a, button)]
                self.buttons[(a, button)] = state
                for listener in self.button_listeners:
                    listener(a, button, state)
                if state == 1 and previous == 0:
                    if button == "lower":
                        self.controllers[a].kill()
                    else:
                        self.controllers[a].upper_pressed()
            elif kind == "human":
                name, target = b
                if name in self.world.objects and name not in self.world.holders:
                    spot = target if target is not None else WORKSPACE_SPOTS.get(name)
                    if spot is not None:
                        self.world.human_carry(name, spot)

    def _quiescent(self) -> bool:
        """True when nothing can move: arms at their goals and still, fingers settled, no human
        hand busy, every object at rest. Then a physics step would change nothing."""
        if self.world.hands:
            return False
        for side in ("left", "right"):
            arm, gripper = self.arms[side], self.grippers[side]
            if gripper.moving() or (gripper.sucking and gripper.held is None and gripper._attempt_left > 0):
                return False
            q = arm.joints()
            v = self.world.robot.velocities(arm.joint_names)
            if any(abs(a - b) > 2e-3 for a, b in zip(q, arm.goal, strict=True)) or any(
                abs(x) > 2e-3 for x in v
            ):
                return False
        return all(self.world.at_rest(name) for name in self.world.objects)

    def step(self) -> None:
        """One control period: inputs, the arm controllers, motors, grippers, physics.

        While nothing can move (``_quiescent``) the physics step is skipped and only the clock
        advances: waiting for the human costs almost no CPU.
        """
        inputs = self._drain()
        if inputs == 0 and self._asleep:
            self.world.advance()  # nothing happened and nothing moves: only the clock goes on
            return
        self._asleep = False
        for controller in self.controllers.values():
            controller.tick()
        if self._still and inputs == 0 and self._commands() == self._still_commands:
            # still, and no input or controller changed a command since the quiescence check: the
            # physics is in the state that check saw (no step since), so it still holds
            self.world.advance()
        else:
            for side in ("left", "right"):
                self.arms[side].tick()
                self.grippers[side].tick()
            self._still = self._quiescent()
            if not self._still:
                self.world.step()
                return
            self._still_commands = self._commands()
            self.world.advance()
        self._asleep = not any(c.busy() or c.queue or c._pending_reply for c in self.controllers.values())

    def _commands(self) -> tuple:
        """What the control ticks set and the physics reads: arm goals, finger and vacuum commands,
        grasps, the human's hands."""
        sig: list = [len(self.world.hands)]
        for side in ("left", "right"):
            g = self.grippers[side]
            sig += [tuple(self.arms[side].goal), g.finger, g.held, g.sucking, g.closing, g._attempt_left]
        return tuple(sig)

    def run_until(self, condition: Callable[[], bool], timeout: float) -> bool:
        """Step until ``condition()`` or ``timeout`` simulated seconds; returns the condition."""
        end = self.time + timeout
        while not condition():
            if self.time >= end:
                return False
            self.step()
        return True

    def close(self) -> None:
        self.world.close()
