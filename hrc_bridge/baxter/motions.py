"""The motion sequences of the modular arm controllers (``ArmCtrl`` / ``LeftCtrl`` / ``RightCtrl``).

``MotionSequences`` holds the original's action implementations as generators (one control tick
per ``yield``), each returning success: get, pass, get_pass, cleanup, hold (with the builder's part
in the gripper while she works), home, release, and the error recovery. It is a mixin of
:class:`hrc_bridge.baxter.arm_controller.ArmController`, whose state (``arm``, ``gripper``,
``perception``, ``objects``, ``selected``, ``sub_state``, ...) it reads and writes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hrc_bridge.baxter import arm as arm_mod
from hrc_bridge.baxter.arm import LOOSE
from hrc_bridge.baxter.gripper import ELECTRIC
from hrc_bridge.baxter.layout import ASSEMBLY_SPOTS, WORKSPACE_SPOTS
from hrc_bridge.baxter.requests import (
    BOXES,
    CUFF_TIMEOUT_PASS,
    HOLD_TIMEOUTS,
    INV_KIN_FAILED,
    KILLED,
    LEG_DROP,
    NO_IR_SENSOR,
    NO_OBJ,
    RELEASE_IN_PLACE,
    Action,
)
from hrc_bridge.baxter.world import DT

if TYPE_CHECKING:
    from hrc_bridge.baxter.actions import Robot
    from hrc_bridge.baxter.arm import Arm
    from hrc_bridge.baxter.gripper import Gripper
    from hrc_bridge.baxter.perception import PerceptionClient


class MotionSequences:
    """The action generators of one arm; mixed into ``ArmController``."""

    arm: Arm
    gripper: Gripper
    perception: PerceptionClient
    objects: dict[int, str]
    object_ids: list[int]
    selected: int
    sub_state: str
    state: str
    action: str
    prev_action: str
    side: str
    step: str
    robot: Robot
    pick_position: np.ndarray | None
    _upper_presses: int
    _slip: bool
    _no_ir: bool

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
        part = self._part_to_hold()
        if part is not None:  # she puts the part in the gripper
            self.robot.world.place_in_hand(part, self.side)
            self.gripper.attach(part)
        try:
            yield from self._close()
            if not (yield from self.arm.wait(1.0)):
                return False
            if not (yield from self._wait_cuff_upper(t2, "hold_end")):
                return False
        finally:
            if part is not None:  # she takes it back (released, killed or timed out)
                self.gripper.detach()
                self.robot.world.take_from_hand(part)
        self.gripper.open()
        if not (yield from self.arm.wait(1.0)):
            return False
        return (yield from self.arm.home_pose_strict())

    def _part_to_hold(self) -> str | None:
        """The part the human works on: for hold_leg the first leg on the workspace that is not yet
        on the table top (``ASSEMBLY_SPOTS``), for hold_top the table top; None if there is none."""
        world = self.robot.world
        if self.action == "hold_top":
            candidates = ["table_top"]
        else:
            candidates = [n for n in sorted(world.objects) if n.startswith("leg_")]
        for name in candidates:
            if name not in world.objects or world.region(name) != "workspace":
                continue
            (x, y, _), _ = world.object_pose(name)
            spot = ASSEMBLY_SPOTS.get(name)
            if spot is not None and abs(x - spot[0]) < 0.04 and abs(y - spot[1]) < 0.04:
                continue  # already assembled
            return name
        return None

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

