"""The arm controller of the simulated action provider: one arm's request queue and state machine.

``ArmController`` is the original ``ArmCtrl``'s service side: the action and object databases, the
ArmState timeline (``{prev state, action, ""}`` at setAction, ``{WORKING, action, selected}``,
optionally ``{KILLED, ...}``, then ``{DONE|ERROR, action, chosen}``), the ``DoAction`` reply at least
``REPLY_DELAY`` after the request, and the G14 fix: requests queue per arm (FIFO, at most
``QUEUE_LIMIT``) and each starts when the previous one, recovery included, has finished. The
motions themselves are :class:`hrc_bridge.baxter.motions.MotionSequences`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Generator
from typing import TYPE_CHECKING

import numpy as np

from hrc_bridge.baxter.arm import Arm
from hrc_bridge.baxter.gripper import Gripper
from hrc_bridge.baxter.motions import MotionSequences
from hrc_bridge.baxter.perception import PerceptionClient
from hrc_bridge.baxter.requests import (
    ACT_FAILED,
    ACT_KILLED,
    ACT_NOT_IN_DB,
    ACTION_HOME,
    ACTION_RELEASE,
    DONE,
    ERROR,
    KILLED,
    NO_OBJECT_ACTIONS,
    OBJ_NOT_IN_DB,
    QUEUE_LIMIT,
    REPLY_DELAY,
    START,
    WORKING,
    Action,
    Request,
)

if TYPE_CHECKING:
    from hrc_bridge.baxter.actions import Robot


class ArmController(MotionSequences):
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

