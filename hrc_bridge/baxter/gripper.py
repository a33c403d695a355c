"""Baxter's end effectors in simulation: the left vacuum gripper and the right electric gripper.

The left arm of the modular experiment carries a suction cup; the model's left hand has the electric
gripper's fingers, so the cup is the ``left_gripper`` frame between the finger tips (the original's
IK endpoint). A *suction* ``go`` turns the pump on for up to ``grip_attempt_seconds`` (5 s): as soon
as an object's surface lies within 1.5 cm of the cup along the gripper axis, a fixed constraint ties
it to the hand at its current relative pose (the vacuum analog of the electric gripper's grasp
constraint below). The right *electric* gripper closes its two prismatic fingers; when both fingers
touch the same object, a fixed constraint ties the object to the hand (the fingers alone do not hold
reliably in pybullet). Either way the object moves only through contacts and that constraint.

Semantics kept from the original's C++ ``Gripper`` class (the robot interface's end-effector wrapper):

- ``close()``/``open()`` never block; ``is_gripping()`` is ``gripping == 1``;
- suction ``open()`` returns False without doing anything when not sucking (position >= 80), which
  makes ``release`` on an empty vacuum gripper fail with "Action failed";
- commands are recorded as ``EndEffectorCommand``-like tuples: JSON args with 6 decimals,
  ``sender`` the node name, ``sequence`` from 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from hrc_bridge.baxter.world import DT, World

SUCTION, ELECTRIC = "suction", "electric"
UI_TYPE = {SUCTION: 1, ELECTRIC: 2}
#: EndEffectorState.id values of Baxter's grippers (hardware ids; any constant does for clients).
GRIPPER_IDS = {SUCTION: 65537, ELECTRIC: 131073}
FINGER_OPEN = 0.020833  # prismatic travel of each finger (URDF limit)
FINGER_SPEED = 0.10  # m/s per finger
SUCTION_REACH = 0.015  # m along the gripper axis
CONSTRAINT_FORCE = 150.0


@dataclass
class Command:
    """An EndEffectorCommand as the original Gripper class sends it."""

    command: str
    args: str
    sender: str
    sequence: int


class Gripper:
    """One simulated gripper on ``arm`` ("left" = suction, "right" = electric)."""

    def __init__(self, world: World, arm: str, sender: str = "/modular_action_provider") -> None:
        self.world = world
        self.arm = arm
        self.kind = SUCTION if arm == "left" else ELECTRIC
        self.sender = sender
        self.sequence = 0
        self.commands: list[Command] = []
        robot = world.robot
        self._body = robot.body
        self._ee = robot.links[f"{arm}_gripper"]
        self._fingers = [robot.joints[j] for j in robot.finger_joints(arm)]
        prefix = arm[0]
        self._finger_links = {
            "l": [robot.links[f"{prefix}_gripper_l_finger"], robot.links[f"{prefix}_gripper_l_finger_tip"]],
            "r": [robot.links[f"{prefix}_gripper_r_finger"], robot.links[f"{prefix}_gripper_r_finger_tip"]],
        }
        self.links = [
            robot.links[f"{arm}_gripper_base_link"],
            *self._finger_links["l"],
            *self._finger_links["r"],
        ]
        self.held: str | None = None
        self._constraint: int | None = None
        self.gripping = 0
        self.sucking = False
        self.closing = False
        self.opening = False
        self._attempt_left = 0.0
        self.finger = FINGER_OPEN  # commanded finger opening (each finger)
        self.calibrated = 1
        self.configure()

    # the original's command API ---------------------------------------------------------------

    def _send(self, command: str, args: str = "") -> None:
        self.sequence += 1
        self.commands.append(Command(command, args, self.sender, self.sequence))

    def configure(self) -> None:
        """The start-up ``configure`` with the original default args for the gripper type."""
        if self.kind == ELECTRIC:
            args = '{"velocity" : 50.0, "moving_force" : 40.0, "holding_force" : 30.0, "dead_zone" : 5.0}'
        else:
            args = '{"vacuum_sensor_threshold" : 18.0, "blow_off_seconds" : 0.4}'
        self._send("configure", args)

    def close(self) -> bool:
        """Grip: electric fingers close to position 0; suction turns the vacuum on for 5 s."""
        if self.kind == ELECTRIC:
            self._send("go", '{"position": 0.000000}')
            self.closing, self.opening = True, False
            self.finger = 0.0
        else:
            self._send("go", '{"grip_attempt_seconds": 5.000000}')
            self.sucking = True
            self._attempt_left = 5.0
        return True

    def open(self) -> bool:
        """Release: electric fingers open to 100; suction releases, or returns False if not sucking."""
        if self.kind == ELECTRIC:
            self._send("go", '{"position": 100.000000}')
            self.closing, self.opening = False, True
            self.finger = FINGER_OPEN
            self.detach()
            return True
        if self.position() >= 80:
            return False
        self._send("release")
        self.sucking = False
        self._attempt_left = 0.0
        self.detach()
        return True

    def is_gripping(self) -> bool:
        """The original's ``is_gripping()``: EndEffectorState.gripping == 1."""
        return self.gripping == 1

    def position(self) -> float:
        """EndEffectorState.position: 0 = closed/sucking, 100 = open/no vacuum."""
        if self.kind == SUCTION:
            return 0.0 if self.sucking else 100.0
        q = self.world.robot.positions([self.world.robot.finger_joints(self.arm)[0]])[0]
        return float(np.clip(100.0 * abs(q) / FINGER_OPEN, 0.0, 100.0))

    def moving(self) -> bool:
        """True while the fingers travel."""
        if self.kind == SUCTION:
            return False
        q = abs(self.world.robot.positions([self.world.robot.finger_joints(self.arm)[0]])[0])
        return abs(q - self.finger) > 0.001 and self.held is None

    # physics ----------------------------------------------------------------------------------

    def tick(self) -> None:
        """Drive the fingers and try to grip; call once per control period before the physics step."""
        if self.kind == ELECTRIC:
            target = self.finger
            if self.held is not None:
                target = abs(self.world.robot.positions([self.world.robot.finger_joints(self.arm)[0]])[0])
            for joint, sign in zip(self._fingers, (1.0, -1.0), strict=True):
                p.setJointMotorControl2(
                    self._body,
                    joint,
                    p.POSITION_CONTROL,
                    targetPosition=sign * target,
                    force=40.0,
                    maxVelocity=FINGER_SPEED,
                    physicsClientId=self.world.client,
                )
            if self.closing and self.held is None:
                obj = self._pinched_object()
                if obj is not None:
                    self.attach(obj)
        elif self.sucking and self.held is None and self._attempt_left > 0:
            self._attempt_left -= DT
            obj = self._object_at_cup()
            if obj is not None:
                self.attach(obj)
        self.gripping = 1 if self.held is not None else 0

    def _object_at_cup(self) -> str | None:
        pos, quat = self.world.robot.link_pose(f"{self.arm}_gripper")
        axis = np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3)[:, 2]
        start = np.asarray(pos) - 0.02 * axis
        end = np.asarray(pos) + SUCTION_REACH * axis
        hit = p.rayTest(start.tolist(), end.tolist(), physicsClientId=self.world.client)[0]
        return self.world.body_names.get(hit[0])

    def _pinched_object(self) -> str | None:
        touching: dict[str, set[str]] = {}
        for side, links in self._finger_links.items():
            for link in links:
                for contact in p.getContactPoints(
                    bodyA=self._body, linkIndexA=link, physicsClientId=self.world.client
                ):
                    name = self.world.body_names.get(contact[2])
                    if name is not None and contact[8] < 0.001:
                        touching.setdefault(name, set()).add(side)
        for name, sides in touching.items():
            if sides == {"l", "r"}:
                return name
        if touching:
            # one finger touches and the object lies between the finger tips (the other finger is
            # about to squeeze it): a pushed light box would otherwise slide ahead of the fingers
            prefix = self.arm[0]
            a = self.world.robot.link_pose(f"{prefix}_gripper_l_finger_tip")[0]
            b = self.world.robot.link_pose(f"{prefix}_gripper_r_finger_tip")[0]
            hit = p.rayTest(list(a), list(b), physicsClientId=self.world.client)[0]
            name = self.world.body_names.get(hit[0])
            if name in touching:
                return name
        return None

    def attach(self, name: str) -> None:
        """Tie object ``name`` to the hand at its current relative pose."""
        client = self.world.client
        body = self.world.objects[name]
        ee_pos, ee_quat = self.world.robot.link_pose(f"{self.arm}_gripper")
        obj_pos, obj_quat = p.getBasePositionAndOrientation(body, physicsClientId=client)
        inv_pos, inv_quat = p.invertTransform(ee_pos, ee_quat)
        rel_pos, rel_quat = p.multiplyTransforms(inv_pos, inv_quat, obj_pos, obj_quat)
        self._constraint = p.createConstraint(
            self._body,
            self._ee,
            body,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            rel_pos,
            [0, 0, 0],
            parentFrameOrientation=rel_quat,
            physicsClientId=client,
        )
        p.changeConstraint(self._constraint, maxForce=CONSTRAINT_FORCE, physicsClientId=client)
        self.held = name
        self.world.holders[name] = f"{self.arm}_gripper"
        self.gripping = 1

    def detach(self) -> str | None:
        """Remove the gripper's constraint (the object falls or stays where it is); returns its name."""
        name = self.held
        if self._constraint is not None:
            p.removeConstraint(self._constraint, physicsClientId=self.world.client)
            self._constraint = None
        if name is not None and self.world.holders.get(name) == f"{self.arm}_gripper":
            del self.world.holders[name]
        self.held = None
        self.gripping = 0
        self._attempt_left = 0.0  # the vacuum stays on (sucking) but no longer seals a new object
        self.closing = False  # closed fingers that lost their object do not grip it again
        return name

    def in_contact(self) -> bool:
        """Collision detection analog: any gripper link touches something that is not the held object."""
        held = self.world.objects.get(self.held) if self.held else None
        for link in self.links:
            for contact in p.getContactPoints(
                bodyA=self._body, linkIndexA=link, physicsClientId=self.world.client
            ):
                # bullet reports contacts within its collision margin: count only touching ones
                if contact[2] != self._body and contact[2] != held and contact[8] < 0.0005:
                    return True
        return False
