"""One Baxter arm: IK, joint position control and the original's motion primitives.

Every primitive is a *generator* that yields once per control period (``world.DT`` = 10 ms, the
original's 100 Hz loops) and returns True/False (``ok = yield from arm.go_to_pose(...)``). The
simulation loop (``actions.ArmController``) advances each arm's running generator by one tick and
then steps the physics, so actions, physics and the simulated clock stay in lock step and a
primitive never needs a lock or a thread.

Faithful to the original's C++ ``RobotInterface``/``ArmCtrl`` classes, with these documented fixes:

- motion loops have a timeout (the original's ``goToPose``/``homePoseStrict`` could hang forever):
  ``MOTION_TIMEOUT`` seconds of simulated time, after which the primitive returns False;
- IK is pybullet's damped least squares, iterated from the current joints on a kinematic copy of
  the robot (``IKSolver``) until the endpoint is within 0.5 mm / 0.3 deg, as TRAC-IK would be; the
  original's "raise z by 1 mm and retry up to +1 cm" fallback is kept.

Joint motion follows Baxter's joint position mode at its default speed ratio 0.3 of the URDF
velocity limits, so simulated durations are of the real robot's order.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence

import numpy as np
import pybullet as p

from hrc_bridge.baxter import model as baxter_model
from hrc_bridge.baxter.world import DT, World

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Motion = Generator[None, None, bool]

# constants of the original's C++ sources (lib/include/robot_utils/utils.h and arm_ctrl.cpp)
HOME_CONF = {
    ("pool", "left"): (0.7060, -1.2717, 0.3846, 1.5405, -0.1273, 1.3135, 0.3206),
    ("pool", "right"): (-1.6801, -1.0500, 1.1693, 1.9762, -0.5722, 1.0205, 0.5430),
    ("table", "left"): (0.1967, -0.8702, -1.0531, 1.5578, 0.6516, 1.2464, -0.1787),
    ("table", "right"): (0.0717, -1.0009, 1.1083, 1.5520, -0.5235, 1.3468, 0.4464),
}
HORIZONTAL_ORI_L: Quat = (0.0, 0.70, 0.10, 0.70)
VERTICAL_ORI_L: Quat = (0.0, 1.0, 0.0, 0.0)
HORIZONTAL_ORI_R: Quat = (-0.590, 0.240, -0.298, 0.711)
HANDOVER_ORI_R: Quat = (0.0, 0.7, 0.7, 0.0)
VERTICAL_ORI_R: Quat = (0.0, 1.0, 0.0, 0.0)
VERTICAL_ORI_R2: Quat = (0.1, 1.0, 0.0, 0.0)
POOL_POS = {"left": (-0.05, 0.85, 0.30), "right": (-0.05, -0.75, 0.01)}
POOL_ORI = {"left": (-0.7, 0.7, 0.0, 0.0), "right": (0.7, 0.7, 0.0, 0.0)}
VERTICAL_ORI = {"left": VERTICAL_ORI_L, "right": VERTICAL_ORI_R}
HOME_POS = {"left": (0.65, 0.45), "right": (0.65, -0.25)}
Z_LOW = 0.20
ARM_SPEED = 0.12  # m/s
ARM_SPEED_RIGHT = ARM_SPEED / 1.3  # the modular right arm is slower
STRICT, LOOSE = "strict", "loose"
POS_TOL = {STRICT: 0.003, LOOSE: 0.010}
ORI_TOL = {STRICT: 0.98, LOOSE: 0.95}
HOME_TOL = 0.02  # rad
MOTION_TIMEOUT = 20.0  # s (fix: the original had none)
SPEED_RATIO = 0.3  # Baxter's default joint position speed ratio
#: IR contact thresholds of the original (hasCollidedIR), metres past the gripper tip plane; our
#: model's range sensor sits ``ir_offset`` above the tip, so thresholds are offset by it.
IR_THRESHOLD = {
    ("left", STRICT): 0.004,
    ("left", LOOSE): 0.021,
    ("right", STRICT): -0.015,
    ("right", LOOSE): 0.006,
}
IR_MIN, IR_MAX = 0.004, 0.4
IR_NO_READING = 65.535  # what Baxter reports when nothing is in range


def normalized(q: Sequence[float]) -> Quat:
    """Unit quaternion (the original passes unnormalised ones, e.g. (0.7, 0.7, 0, 0))."""
    arr = np.asarray(q, dtype=float)
    return tuple(arr / np.linalg.norm(arr))


class IKSolver:
    """Position+orientation IK for the ``<arm>_gripper`` frame on a kinematic copy of Baxter."""

    def __init__(self) -> None:
        self.client = p.connect(p.DIRECT)
        self.robot = baxter_model.load(self.client)
        movable = self.robot.movable
        self._lower = [self.robot.lower[j] for j in movable]
        self._upper = [self.robot.upper[j] for j in movable]
        self._ranges = [u - lo for lo, u in zip(self._lower, self._upper, strict=True)]
        self.calls = 0

    def _set(self, names: Sequence[str], values: Sequence[float]) -> None:
        # one call for the whole chain: the same joint states as a resetJointState per joint, at a
        # seventh of the cost (the descent sets the chain once per iteration)
        if len(names) != len(values):
            raise ValueError(f"{len(names)} joints but {len(values)} values")
        p.resetJointStatesMultiDof(
            self.robot.body,
            [self.robot.joints[n] for n in names],
            [[float(v)] for v in values],
            physicsClientId=self.client,
        )

    def solve(
        self,
        arm: str,
        pos: Sequence[float],
        quat: Sequence[float],
        seed: Sequence[float],
        restarts: bool = True,
    ) -> list[float] | None:
        """7 joint angles reaching ``pos``/``quat``, or None if unreachable within the joint limits.

        Starts from ``seed`` (the current joints); like TRAC-IK's restarts, it retries from the
        arm's table and pool home configurations when the first descent stalls.
        """
        self.calls += 1
        seeds = [seed, HOME_CONF[("table", arm)], HOME_CONF[("pool", arm)]] if restarts else [seed]
        for k, start in enumerate(seeds):
            solution = self._descend(arm, pos, quat, start, iterations=15 if k == 0 else 30)
            if solution is not None:
                return solution
        return None

    def _descend(
        self,
        arm: str,
        pos: Sequence[float],
        quat: Sequence[float],
        seed: Sequence[float],
        iterations: int,
        pos_tol: float = 0.0005,
        ori_tol: float = 0.005,
    ) -> list[float] | None:
        # pybullet's limit-aware (null-space) IK stalls a few mm short of the target; its plain DLS
        # converges exactly. So: plain DLS from the seed; if that leaves the limits, a limit-aware
        # pass first and plain DLS from there. Accept only solutions inside the joint limits.
        names = self.robot.arm_joints(arm)
        idx = [self.robot.movable.index(n) for n in names]
        ee = self.robot.links[f"{arm}_gripper"]
        target_q = normalized(quat)
        for limited in (False, True):
            self._set(names, seed)
            for it in range(iterations):
                kwargs = {}
                if limited and it < iterations // 2:
                    rest = [0.0] * len(self.robot.movable)
                    for i, v in zip(idx, seed, strict=True):
                        rest[i] = v
                    kwargs = dict(
                        lowerLimits=self._lower,
                        upperLimits=self._upper,
                        jointRanges=self._ranges,
                        restPoses=rest,
                    )
                full = p.calculateInverseKinematics(
                    self.robot.body,
                    ee,
                    list(pos),
                    list(target_q),
                    maxNumIterations=20,
                    residualThreshold=1e-6,
                    physicsClientId=self.client,
                    **kwargs,
                )
                solution = [float(full[i]) for i in idx]
                self._set(names, solution)
                cur_pos, cur_q = self.robot.link_pose(f"{arm}_gripper")
                perr = float(np.linalg.norm(np.asarray(cur_pos) - np.asarray(pos)))
                oerr = 2.0 * math.acos(min(1.0, abs(float(np.dot(cur_q, target_q)))))
                if perr < pos_tol and oerr < ori_tol:
                    break
            inside = all(
                self._lower[i] - 1e-6 <= v <= self._upper[i] + 1e-6
                for i, v in zip(idx, solution, strict=True)
            )
            if inside and perr < pos_tol and oerr < ori_tol:
                return solution
        return None

    def forward(self, arm: str, joints: Sequence[float]) -> tuple[Vec3, Quat]:
        """Endpoint pose for the given joints."""
        self._set(self.robot.arm_joints(arm), joints)
        return self.robot.link_pose(f"{arm}_gripper")


class Arm:
    """Joint position control and motion primitives of one arm of ``world``."""

    def __init__(self, world: World, side: str, ik: IKSolver) -> None:
        self.world = world
        self.side = side
        self.ik = ik
        robot = world.robot
        self.joint_names = robot.arm_joints(side)
        self._joints = [robot.joints[n] for n in self.joint_names]
        self._max_vel = [SPEED_RATIO * v for v in (1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0)]
        self._forces = [150.0, 150.0, 80.0, 80.0, 40.0, 40.0, 40.0]
        self._sent_goal: tuple[float, ...] | None = None  # the motor command last sent (tick)
        self.speed = ARM_SPEED if side == "left" else ARM_SPEED_RIGHT
        self.home_conf = HOME_CONF[("pool", side)]
        self.goal: list[float] = list(self.home_conf)
        self.killed = False  # set by the controller while the arm is KILLED: every loop returns False
        self.ik_fault = False  # fault injection: the next IK calls fail
        self._range_link = robot.links[f"{side}_hand_range_link"]
        self.ir_offset = self._tip_offset()
        for name, value in zip(self.joint_names, self.home_conf, strict=True):
            p.resetJointState(robot.body, robot.joints[name], value, physicsClientId=world.client)

    # state --------------------------------------------------------------------------------------

    def ok(self) -> bool:
        """``RobotInterface::ok()``: False while the arm is killed."""
        return not self.killed

    def joints(self) -> list[float]:
        """Current joint positions (s0..w2)."""
        return self.world.robot.positions(self.joint_names)

    def endpoint(self) -> tuple[Vec3, Quat]:
        """Current ``<arm>_gripper`` pose in /base."""
        return self.world.robot.link_pose(f"{self.side}_gripper")

    def tick(self) -> None:
        """Apply the joint position command; called once per control period by the simulation.

        pybullet keeps a motor's command until it is replaced, so an unchanged goal is not sent
        again (the physics steps exactly as with the command re-sent every tick).
        """
        goal = tuple(self.goal)
        if goal == self._sent_goal:
            return
        self._sent_goal = goal
        for joint, target, vmax, force in zip(
            self._joints, goal, self._max_vel, self._forces, strict=True
        ):
            p.setJointMotorControl2(
                self.world.robot.body,
                joint,
                p.POSITION_CONTROL,
                targetPosition=target,
                force=force,
                maxVelocity=vmax,
                physicsClientId=self.world.client,
            )

    # sensors ------------------------------------------------------------------------------------

    def _range_ray(self) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = self.world.robot.link_pose(f"{self.side}_hand_range_link")
        axis = np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3)[:, 0]
        return np.asarray(pos), axis

    def _tip_offset(self) -> float:
        origin, axis = self._range_ray()
        tip, _ = self.endpoint()
        return float(np.dot(np.asarray(tip) - origin, axis))

    def range(self) -> float:
        """IR range [m] along the hand axis; ``IR_NO_READING`` when nothing is within 0.4 m."""
        origin, axis = self._range_ray()
        start = origin + IR_MIN * axis
        hit = p.rayTest(start.tolist(), (origin + IR_MAX * axis).tolist(), physicsClientId=self.world.client)[
            0
        ]
        if hit[0] < 0 or hit[0] == self.world.robot.body:
            return IR_NO_READING
        return IR_MIN + hit[2] * (IR_MAX - IR_MIN)

    def has_collided_ir(self, mode: str = STRICT) -> bool:
        """``hasCollidedIR``: a valid range at most the arm's threshold past the tip."""
        r = self.range()
        return IR_MIN <= r <= IR_MAX and r <= self.ir_offset + IR_THRESHOLD[(self.side, mode)]

    # IK -----------------------------------------------------------------------------------------

    def compute_ik(self, pos: Sequence[float], quat: Sequence[float]) -> list[float] | None:
        """IK from the current joints, with the original's z-raising retries (+1 mm, up to +1 cm)."""
        if self.ik_fault:
            return None
        seed = self.joints()
        x, y, z = pos
        for k in range(11):
            # restarts only for the target itself; the +z retries stay near the current joints
            solution = self.ik.solve(self.side, (x, y, z + 0.001 * k), quat, seed, restarts=k == 0)
            if solution is not None:
                return solution
        return None

    def reached(self, pos: Sequence[float], quat: Sequence[float], mode: str) -> bool:
        """``isPoseReached``: per-axis position error and |q_des . q_cur| (q_des as given)."""
        cur_pos, cur_q = self.endpoint()
        if any(abs(a - b) > POS_TOL[mode] for a, b in zip(cur_pos, pos, strict=True)):
            return False
        return abs(float(np.dot(cur_q, quat))) >= ORI_TOL[mode]

    # primitives ---------------------------------------------------------------------------------

    def wait(self, seconds: float) -> Motion:
        """Sleep in simulated time; False if killed meanwhile."""
        for _ in range(max(1, round(seconds / DT))):
            if not self.ok():
                return False
            yield
        return self.ok()

    def go_to_pose(self, pos: Sequence[float], quat: Sequence[float], mode: str = LOOSE) -> Motion:
        """``goToPose``: IK once, then hold that command until the pose is reached."""
        solution = self.compute_ik(pos, quat)
        if solution is None:
            return False
        self.goal = solution
        for _ in range(int(MOTION_TIMEOUT / DT)):
            if not self.ok():
                return False
            if self.reached(pos, quat, mode):
                return True
            yield
        return False

    def go_to_pose_no_check(self, pos: Sequence[float], quat: Sequence[float]) -> bool:
        """``goToPoseNoCheck``: one IK and one command, no waiting."""
        solution = self.compute_ik(pos, quat)
        if solution is None:
            return False
        self.goal = solution
        return True

    def go_to_joints(self, conf: Sequence[float], tol: float = HOME_TOL) -> Motion:
        """Joint-space move until every joint is within ``tol``."""
        self.goal = list(conf)
        for _ in range(int(MOTION_TIMEOUT / DT)):
            if not self.ok():
                return False
            if all(abs(a - b) <= tol for a, b in zip(self.joints(), conf, strict=True)):
                return True
            yield
        return False

    def home_pose_strict(self) -> Motion:
        """``homePoseStrict``: joint-space move to the home configuration (0.02 rad, the loose check)."""
        return (yield from self.go_to_joints(self.home_conf))

    def move_arm(self, direction: str, dist: float, mode: str = LOOSE) -> Motion:
        """``moveArm``: straight Cartesian move along +-x/y/z at the arm speed, orientation held."""
        axes = {
            "forward": (0, 1),
            "backward": (0, -1),
            "left": (1, 1),
            "right": (1, -1),
            "up": (2, 1),
            "down": (2, -1),
        }
        if direction not in axes:
            return False
        axis, sign = axes[direction]
        start, quat = self.endpoint()
        target = list(start)
        target[axis] += sign * dist
        steps = max(1, int(dist / (self.speed * DT)))
        for i in range(1, int(MOTION_TIMEOUT / DT)):
            if not self.ok():
                return False
            frac = min(1.0, i / steps)
            waypoint = list(start)
            waypoint[axis] += sign * dist * frac
            if not self.go_to_pose_no_check(waypoint, quat):
                return False
            if frac >= 1.0 and self.reached(target, quat, mode):
                return True
            yield
        return False

    def hover_above_table(self, height: float, mode: str = LOOSE) -> Motion:
        """``hoverAboveTable(h)``: over HOME_POS at height h, vertical orientation."""
        x, y = HOME_POS[self.side]
        return (yield from self.go_to_pose((x, y, height), VERTICAL_ORI[self.side], mode))

    def hover_above_pool(self, mode: str = LOOSE) -> Motion:
        """``hoverAbovePool()``: the pool pose."""
        return (yield from self.go_to_pose(POOL_POS[self.side], POOL_ORI[self.side], mode))
