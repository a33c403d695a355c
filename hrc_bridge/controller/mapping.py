"""The supportive controller's mapping: planner action -> robot call, robot outcome -> observation.

As the original ``hrc/scripts/supportive.py``: ``bring <o>`` -> ``get_pass``, ``clear <o>`` ->
``cleanup`` on the left arm if the renamed object (``top`` -> ``table_top``, ``screws`` ->
``screws_box``, ``joints`` -> ``brackets_box``) is in ``/action_provider/objects_left`` (``_N``
suffixes collapsed: ``leg_1..4`` -> ``leg``), else on the right; ``hold H``/``hold V`` -> right
``hold_leg``/``hold_top`` with objects ``[60, 180]``; ``wait`` and ``ask hold`` are speech only.
Observations: the upper-cuff press of the serving arm (the human took the object) or success ->
``none``, ``No object detected`` -> ``not-found``, any other failure -> ``fail``. Pure functions
and data: no transport.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from hrc_bridge.errors import HrcBridgeError

__all__ = [
    "BUTTON",
    "HOLD_ACTIONS",
    "HOLD_OBJECTS",
    "NO_OBJECT",
    "RENAMES",
    "ControllerError",
    "ObjectDB",
    "RobotCall",
    "observation_of",
]

#: Planner object -> robot object name (``OBJECTS_RENAME`` of supportive.py).
RENAMES = {"top": "table_top", "screws": "screws_box", "joints": "brackets_box"}
#: The objects sent with hold requests, meant as the two cuff timeouts (spec G5).
HOLD_OBJECTS = (60, 180)
HOLD_ACTIONS = {"hold H": "hold_leg", "hold V": "hold_top", "hold": "hold_leg"}
NO_OBJECT = "No object detected"  # DoActionResponse.NO_OBJ
BUTTON = "button"  # response recorded when the cuff press came before the service reply


class ControllerError(HrcBridgeError, RuntimeError):
    """A session cannot go on (unknown action or object, no robot); one line naming the problem."""


@dataclass(frozen=True)
class RobotCall:
    """One ``DoAction`` request: which arm, which action, which object ids."""

    arm: str
    action: str
    objects: tuple[int, ...]

    def __str__(self) -> str:
        return f"{self.arm} {self.action} {list(self.objects)}"


class ObjectDB:
    """The arms' object databases as the planner sees them (``_N`` ids collapsed, left first)."""

    _SUFFIX = re.compile(r"(.*)_[0-9]+$")

    def __init__(self, objects_left: Mapping[str, int], objects_right: Mapping[str, int]):
        self.left = self.collapse(objects_left)
        self.right = self.collapse(objects_right)

    @classmethod
    def collapse(cls, db: Mapping[str, int]) -> dict[str, list[int]]:
        """``{'leg_1': 150, 'leg_2': 151}`` -> ``{'leg': [150, 151]}`` (dict order kept)."""
        out: dict[str, list[int]] = {}
        for name, oid in db.items():
            match = cls._SUFFIX.match(str(name))
            out.setdefault(match.group(1) if match else str(name), []).append(int(oid))
        return out

    def locate(self, planner_object: str) -> tuple[str, list[int]]:
        """The arm and ids of a planner object; :class:`ControllerError` if neither arm has it."""
        name = RENAMES.get(planner_object, planner_object)
        if name in self.left:
            return "left", self.left[name]
        if name in self.right:
            return "right", self.right[name]
        raise ControllerError(f"object {planner_object!r} ({name}) is in neither arm's object database")

    def call_for(self, action: str) -> RobotCall | None:
        """The ``DoAction`` call of a planner action, or None for the speech-only ones."""
        if action in ("wait", "ask hold"):
            return None
        if action in HOLD_ACTIONS:
            return RobotCall("right", HOLD_ACTIONS[action], HOLD_OBJECTS)
        verb, _, obj = action.partition(" ")
        if verb in ("bring", "clear") and obj:
            arm, ids = self.locate(obj)
            return RobotCall(arm, "get_pass" if verb == "bring" else "cleanup", tuple(ids))
        raise ControllerError(f"unknown planner action {action!r}")


def observation_of(success: bool | None, response: str) -> str:
    """The observation of a bring/clear outcome (spec 5.3); ``success=None``: the cuff came first."""
    if success is None or success:
        return "none"
    if response == NO_OBJECT:
        return "not-found"
    return "fail"

