"""Requests to the simulated action provider: the DoAction vocabulary, the states, the object and
action databases of ``modular_furniture.launch``, and the request/reply records that cross from the
service threads into the simulation thread.

Everything here is plain data (no pybullet): the transport side (``robot_node``) and the arm
controllers (``arm_controller``) share it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Generator
from dataclasses import dataclass, field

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
class Strikes:
    """The injected failures drawn for one action from ``Faults`` (True = this one strikes)."""

    not_found: bool = False
    slip: bool = False
    ik: bool = False
    no_ir: bool = False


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
