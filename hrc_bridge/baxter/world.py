"""The simulated scene of the modular-furniture experiment, in pybullet.

All coordinates are in Baxter's ``/base`` frame (the pybullet world frame; the robot's base link sits
at the origin). The geometry is derived from the poses hard-coded in the original's C++ robot interface
and arm controllers, so that the original motion sequence does the right thing:

- the **workspace table** in front of the robot, top at z = -0.22: the right arm puts the boxes down
  at z = -0.14 and a box cleanup stops at z < -0.17, i.e. 2-5 cm into a 7 cm box;
- the **left pool** (beside the robot on its left, top at z = -0.25) under the left pool pose
  (-0.05, 0.85): the table top (ArUco 200) and the four legs (150-153), each with a 5 cm
  ``DICT_ARUCO_ORIGINAL`` marker on its upper face;
- the **right pool** (top at z = -0.325) under the right pool pose (-0.05, -0.75): the screwdriver
  (red handle 0.099 x 0.030), the screws box (blue) and the brackets box (green), 0.111 x 0.111 open
  boxes whose walls the parallel gripper straddles (the original's +6 cm get offset is half a box);
- the **human's workspace**: spots on the workspace table where the builder puts what it uses.

Two pybullet clients: the *physics* client simulates the robot and the objects; a *render* client
holds visual-only copies of the tables and objects (no robot) and is what the hand cameras see.
Baxter's meshes cost TinyRenderer several times what the tables and objects do, and the hand
cameras point away from the robot, so it is left out of the render client: only its own gripper
fingers are missing from the images (figures: ``docs/decisions.md``, "Rendering only what the hand
cameras see"). The hand cameras are the simulation's camera model
(``camera.render_sensor``): their pixels integrate over their area (2x2 samples, box-averaged)
where the markers are, which a point-sampled render of a near-frontal marker cannot stand in for
(aruco.py); the regions come from the markers' corners, so the cost grows with the image area the
markers cover, not with the whole image's (figures: ``docs/decisions.md``, "The hand cameras' model").

Objects move only through physics: contacts, the grippers' constraints (``gripper.py``) and the
simulated human's hand, which is a world-anchored constraint moved along a path (``HumanHand``).
Nothing is ever teleported after the scene is built.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from hrc_bridge.baxter import model as baxter_model
from hrc_bridge.vision import aruco, hsv
from hrc_bridge.vision.camera import PinholeCamera, baxter_hand_camera, render_sensor

#: Physics and control step: the original's control loops run at THREAD_FREQ = 100 Hz.
DT = 0.01

WORKSPACE_Z = -0.22
LEFT_POOL_Z = -0.25
RIGHT_POOL_Z = -0.325

WOOD = (0.86, 0.72, 0.52, 1.0)


def _rgba(name: str) -> tuple[float, float, float, float]:
    r, g, b, a = hsv.object_rgba(name)
    return (r, g, b, a)


# colours that render inside the original HSV detector's ranges under the cameras' light
RED_HANDLE = _rgba("screwdriver")
BLUE_BOX = _rgba("screws_box")
GREEN_BOX = _rgba("brackets_box")
STEEL = (0.6, 0.6, 0.62, 1.0)


@dataclass(frozen=True)
class Table:
    """A static table: top centre (x, y), top height z, size (x, y)."""

    name: str
    center: tuple[float, float]
    top_z: float
    size: tuple[float, float]
    rgba: tuple[float, float, float, float]
    thickness: float = 0.03


TABLES = (
    Table("workspace", (0.85, 0.0), WORKSPACE_Z, (0.70, 1.30), (0.55, 0.42, 0.30, 1.0)),
    Table("left_pool", (-0.05, 0.90), LEFT_POOL_Z, (0.60, 0.50), (0.45, 0.45, 0.48, 1.0)),
    Table("right_pool", (-0.05, -0.85), RIGHT_POOL_Z, (0.60, 0.50), (0.45, 0.45, 0.48, 1.0)),
)


@dataclass(frozen=True)
class ObjectSpec:
    """One movable object of the task: name and id as in the original object databases."""

    name: str
    oid: int
    arm: str  # the arm whose object DB holds it
    kind: str  # "top", "leg", "tool" or "box"
    size: tuple[float, float, float]  # full extents x, y, z of the body frame
    rgba: tuple[float, float, float, float]
    start: tuple[float, float]  # x, y on its pool
    yaw: float = 0.0  # rotation about z at the start
    mass: float = 0.2
    marker: int | None = None  # ArUco id printed on the top face centre


OBJECTS: tuple[ObjectSpec, ...] = (
    ObjectSpec("table_top", 200, "left", "top", (0.24, 0.24, 0.02), WOOD, (0.12, 0.90), mass=0.4, marker=200),
    ObjectSpec("leg_1", 150, "left", "leg", (0.066, 0.20, 0.066), WOOD, (-0.30, 0.88), marker=150),
    ObjectSpec("leg_2", 151, "left", "leg", (0.066, 0.20, 0.066), WOOD, (-0.215, 0.88), marker=151),
    ObjectSpec("leg_3", 152, "left", "leg", (0.066, 0.20, 0.066), WOOD, (-0.13, 0.88), marker=152),
    ObjectSpec("leg_4", 153, "left", "leg", (0.066, 0.20, 0.066), WOOD, (-0.045, 0.88), marker=153),
    ObjectSpec("screwdriver", 1, "right", "tool", (0.030, 0.099, 0.028), RED_HANDLE, (0.01, -0.70), mass=0.1),
    ObjectSpec("screws_box", 2, "right", "box", (0.111, 0.111, 0.07), BLUE_BOX, (-0.16, -0.80), mass=0.15),
    ObjectSpec("brackets_box", 3, "right", "box", (0.111, 0.111, 0.07), GREEN_BOX, (0.02, -0.84), mass=0.15),
)


def spec(name: str) -> ObjectSpec:
    """The ObjectSpec of an object by name (KeyError names it if unknown)."""
    for obj in OBJECTS:
        if obj.name == name:
            return obj
    raise KeyError(f"unknown object {name!r}")


def _box_parts(obj: ObjectSpec) -> list[tuple[list[float], list[float], tuple]]:
    """(half extents, offset, rgba) of the boxes an object is made of, body frame at its centre."""
    sx, sy, sz = obj.size
    if obj.kind == "box":
        wall = 0.004
        parts = [([sx / 2, sy / 2, wall / 2], [0, 0, -sz / 2 + wall / 2], obj.rgba)]
        parts += [([wall / 2, sy / 2, sz / 2], [s * (sx / 2 - wall / 2), 0, 0], obj.rgba) for s in (-1, 1)]
        parts += [
            ([sx / 2 - wall, wall / 2, sz / 2], [0, s * (sy / 2 - wall / 2), 0], obj.rgba) for s in (-1, 1)
        ]
        return parts
    if obj.kind == "tool":
        # the red handle (what the HSV detector sees) plus a steel shaft along +y
        shaft = ([0.003, 0.04, 0.003], [0, sy / 2 + 0.04, -sz / 2 + 0.006], STEEL)
        return [([sx / 2, sy / 2, sz / 2], [0, 0, 0], obj.rgba), shaft]
    return [([sx / 2, sy / 2, sz / 2], [0, 0, 0], obj.rgba)]


def _multi_shape(client: int, obj: ObjectSpec, visual: bool) -> int:
    parts = _box_parts(obj)
    halves = [h for h, _, _ in parts]
    offsets = [o for _, o, _ in parts]
    if visual:
        # one visual per part keeps each part's own colour
        return p.createVisualShapeArray(
            shapeTypes=[p.GEOM_BOX] * len(parts),
            halfExtents=halves,
            visualFramePositions=offsets,
            rgbaColors=[list(c) for _, _, c in parts],
            physicsClientId=client,
        )
    return p.createCollisionShapeArray(
        shapeTypes=[p.GEOM_BOX] * len(parts),
        halfExtents=halves,
        collisionFramePositions=offsets,
        physicsClientId=client,
    )


def _quat_yaw(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def pose_matrix(pos, quat) -> np.ndarray:
    """4x4 homogeneous transform from a position and an (x, y, z, w) quaternion."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    T[:3, 3] = pos
    return T


@functools.cache
def _bounding_radius(name: str) -> float:
    """Radius of a sphere about an object's body origin that contains all of its visuals (its parts,
    and the marker on its top face), plus 5 mm."""
    parts = _box_parts(spec(name))
    return max(float(np.linalg.norm(np.abs(offset) + np.abs(half))) for half, offset, _ in parts) + 0.005


@functools.cache
def _frustum_normals(camera: PinholeCamera) -> np.ndarray:
    """Outward unit normals (4, 3), in the optical frame, of the four side planes of a camera's view
    frustum (through the optical centre and the image's outer pixel edges)."""
    w, h = camera.width - 0.5, camera.height - 0.5
    corners = camera.pixel_to_ray(np.array([[-0.5, -0.5], [w, -0.5], [w, h], [-0.5, h]]))
    normals = np.cross(corners, np.roll(corners, -1, axis=0))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    # outward: the optical axis (inside the frustum) is on the negative side of every plane
    return np.where((normals[:, 2] > 0)[:, None], -normals, normals)


@dataclass
class HumanHand:
    """The simulated human's hand on one object: a world-anchored fixed constraint moved along a path.

    The hand grasps the object where it is (zero relative motion at the grasp), then follows a
    straight path with a lift to the target at ``speed`` m/s, and lets go.
    """

    obj: str
    constraint: int
    path: list[tuple[np.ndarray, tuple[float, float, float, float]]] = field(default_factory=list)


#: Lift of a marker's face above its object's top face (the 1 mm marker slab is half sunk into it).
_MARKER_LIFT = 0.0005
_MARKER_THICKNESS = 0.001


class Renderer:
    """Visual-only copy of the scene (tables, objects, markers) for the hand cameras.

    It needs no physics: ``set_poses`` places the objects (``World`` copies them from its physics
    client; the render worker process gets them with each request). ``image`` is the simulation's
    camera model, supersampled over the markers at the poses last set.

    Bodies are created front to back as the cameras see them (markers, then objects, then the
    tables): TinyRenderer draws in creation order and tests depth before shading a pixel, so the
    table under an object and the object's face under its marker cost no shading (17 % of the
    plain frames' time over the session's views).
    """

    def __init__(self, names: list[str] | tuple[str, ...]) -> None:
        self.client = p.connect(p.DIRECT)
        self._bodies: dict[str, int] = {}
        self._markers: dict[str, tuple[int, float]] = {}  # name -> (marker body, z offset of the face)
        # name -> world corners of its marker's black square at the pose last set
        self._hulls: dict[str, np.ndarray] = {}
        self._square = aruco.marker_square_hull(_MARKER_THICKNESS)
        for name in names:
            obj = spec(name)
            if obj.marker is not None:
                marker = aruco.create_marker_body(self.client, obj.marker, thickness=_MARKER_THICKNESS)
                self._markers[name] = (marker, obj.size[2] / 2 + _MARKER_LIFT)
        for name in names:
            vis = _multi_shape(self.client, spec(name), visual=True)
            self._bodies[name] = p.createMultiBody(0, -1, vis, physicsClientId=self.client)
        # no floor: a large polygon across the image costs TinyRenderer ~50 ms a frame; beyond the
        # tables the cameras see the (white) background, which no detector mistakes for an object
        for table in TABLES:
            vis = p.createVisualShape(
                p.GEOM_BOX,
                halfExtents=[table.size[0] / 2, table.size[1] / 2, table.thickness / 2],
                rgbaColor=list(table.rgba),
                specularColor=[0, 0, 0],
                physicsClientId=self.client,
            )
            p.createMultiBody(
                0,
                -1,
                vis,
                basePosition=[*table.center, table.top_z - table.thickness / 2],
                physicsClientId=self.client,
            )

    def set_poses(self, poses: dict[str, tuple]) -> None:
        """Place the objects: name -> (position, xyzw quaternion)."""
        for name, (pos, quat) in poses.items():
            p.resetBasePositionAndOrientation(self._bodies[name], pos, quat, physicsClientId=self.client)
            if name in self._markers:
                marker, dz = self._markers[name]
                mpos, mquat = p.multiplyTransforms(pos, quat, [0, 0, dz], [0, 0, 0, 1])
                p.resetBasePositionAndOrientation(marker, mpos, mquat, physicsClientId=self.client)
                R = np.asarray(p.getMatrixFromQuaternion(mquat)).reshape(3, 3)
                self._hulls[name] = self._square @ R.T + np.asarray(mpos, dtype=np.float64)

    @property
    def hulls(self) -> list[np.ndarray]:
        """World corners of the markers' black squares at the poses last set: what ``image``
        supersamples."""
        return list(self._hulls.values())

    def image(self, camera: PinholeCamera, T_world_camera: np.ndarray) -> np.ndarray:
        """RGB image (H, W, 3) of the scene as last placed, seen from ``T_world_camera`` (the
        simulation's camera model: ``render_sensor`` over the markers placed so far)."""
        return render_sensor(self.client, T_world_camera, camera, self.hulls)

    def close(self) -> None:
        p.disconnect(self.client)


class World:
    """Physics of the robot, tables and objects, with the simulated time.

    ``step()`` advances the physics by ``DT``; ``time`` is the simulated time in seconds since
    construction. The hand cameras are rendered on demand with ``camera_image(arm)``.
    """

    def __init__(self, *, visuals: bool = False, scene_seed: int | None = None) -> None:
        """``scene_seed`` (when given) perturbs every object's start pose by up to 1.5 cm and 8
        degrees, so seeded trials differ; without it the scene is the nominal one."""
        self.client = p.connect(p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.setPhysicsEngineParameter(fixedTimeStep=DT, numSolverIterations=60, physicsClientId=self.client)
        self.robot = baxter_model.load(self.client, visuals=visuals)
        self.time = 0.0
        self.steps = 0
        self.tables: dict[str, int] = {}
        for table in TABLES:
            col = p.createCollisionShape(
                p.GEOM_BOX,
                halfExtents=[table.size[0] / 2, table.size[1] / 2, table.thickness / 2],
                physicsClientId=self.client,
            )
            self.tables[table.name] = p.createMultiBody(
                0,
                col,
                -1,
                basePosition=[*table.center, table.top_z - table.thickness / 2],
                physicsClientId=self.client,
            )
        self.objects: dict[str, int] = {}
        self.body_names: dict[int, str] = {}
        rng = np.random.default_rng(scene_seed) if scene_seed is not None else None
        for obj in OBJECTS:
            top = LEFT_POOL_Z if obj.arm == "left" else RIGHT_POOL_Z
            col = _multi_shape(self.client, obj, visual=False)
            x, y, yaw = obj.start[0], obj.start[1], obj.yaw
            if rng is not None:
                x, y = x + rng.uniform(-0.015, 0.015), y + rng.uniform(-0.015, 0.015)
                yaw += rng.uniform(-0.14, 0.14)
            body = p.createMultiBody(
                obj.mass,
                col,
                -1,
                basePosition=[x, y, top + obj.size[2] / 2 + 0.0005],
                baseOrientation=_quat_yaw(yaw),
                physicsClientId=self.client,
            )
            p.changeDynamics(
                body, -1, lateralFriction=0.8, spinningFriction=0.001, physicsClientId=self.client
            )
            self.objects[obj.name] = body
            self.body_names[body] = obj.name
        self.hands: dict[str, HumanHand] = {}
        self.holders: dict[str, str] = {}  # object -> "left_gripper" | "right_gripper" | "human"
        self._held_parts: dict[str, tuple] = {}  # part in a gripper for a hold -> its pose before
        self.cameras = {arm: baxter_hand_camera(arm) for arm in baxter_model.ARMS}
        self.renderer = Renderer(list(self.objects))
        self.renders = 0
        self._frames: dict[tuple, tuple[bytes, np.ndarray]] = {}
        # let everything settle on the tables
        for _ in range(20):
            p.stepSimulation(physicsClientId=self.client)

    # time ---------------------------------------------------------------------------------------

    def step(self) -> None:
        """Advance the physics and the human hands by one control period."""
        for hand in list(self.hands.values()):
            self._move_hand(hand)
        p.stepSimulation(physicsClientId=self.client)
        self.steps += 1
        self.time = self.steps * DT

    def advance(self) -> None:
        """Advance the clock by one period without a physics step (nothing moves)."""
        self.steps += 1
        self.time = self.steps * DT

    # objects ------------------------------------------------------------------------------------

    def at_rest(self, name: str, tol: float = 2e-3) -> bool:
        """True when an object's linear and angular speeds are below ``tol``."""
        lin, ang = p.getBaseVelocity(self.objects[name], physicsClientId=self.client)
        return max(map(abs, (*lin, *ang))) < tol

    def object_pose(self, name: str) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """World position and orientation of an object's centre."""
        return p.getBasePositionAndOrientation(self.objects[name], physicsClientId=self.client)

    def region(self, name: str) -> str:
        """Where an object is: its holder, or the table it rests over ("workspace", "left_pool", ...)."""
        if name in self.holders:
            return self.holders[name]
        (x, y, _z), _ = self.object_pose(name)
        for table in TABLES:
            if (
                abs(x - table.center[0]) <= table.size[0] / 2
                and abs(y - table.center[1]) <= table.size[1] / 2
            ):
                return table.name
        return "floor"

    # human --------------------------------------------------------------------------------------

    def human_carry(self, name: str, target: tuple[float, float, float], speed: float = 0.5) -> None:
        """The human takes object ``name`` and carries it to ``target`` (x, y, yaw) on the workspace.

        The path lifts the object 10 cm, moves it over the target and sets it down 2 mm above the
        table; the hand lets go at the end. Replaces any carry of the same object in progress.
        """
        if name in self.hands:
            self.human_release(name)
        body = self.objects[name]
        pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        constraint = p.createConstraint(
            body,
            -1,
            -1,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            list(pos),
            childFrameOrientation=quat,
            physicsClientId=self.client,
        )
        p.changeConstraint(constraint, maxForce=200, physicsClientId=self.client)
        obj = spec(name)
        start = np.asarray(pos, dtype=float)
        end = np.array([target[0], target[1], WORKSPACE_Z + obj.size[2] / 2 + 0.002])
        lift = max(start[2], end[2]) + 0.10
        waypoints = [start, np.array([start[0], start[1], lift]), np.array([end[0], end[1], lift]), end]
        end_quat = _quat_yaw(target[2])
        path: list[tuple[np.ndarray, None]] = []
        step = speed * DT
        for a, b in itertools.pairwise(waypoints):
            n = max(1, int(np.linalg.norm(b - a) / step))
            path.extend((a + (b - a) * (i + 1) / n, None) for i in range(n))
        # the orientation turns to the target's over the path
        quats = [p.getQuaternionSlerp(quat, end_quat, (i + 1) / len(path)) for i in range(len(path))]
        hand = HumanHand(name, constraint, [(pt, q) for (pt, _), q in zip(path, quats, strict=True)])
        hand.path.extend([(end, end_quat)] * 20)  # hold still while it settles
        self.hands[name] = hand
        self.holders[name] = "human"

    def human_release(self, name: str) -> None:
        """The human's hand lets go of ``name`` (nothing if it does not hold it)."""
        hand = self.hands.pop(name, None)
        if hand is not None:
            p.removeConstraint(hand.constraint, physicsClientId=self.client)
            if self.holders.get(name) == "human":
                del self.holders[name]

    def human_busy(self, name: str) -> bool:
        """True while the human's hand carries ``name``."""
        return name in self.hands

    def _move_hand(self, hand: HumanHand) -> None:
        if not hand.path:
            self.human_release(hand.obj)
            return
        pos, quat = hand.path.pop(0)
        p.changeConstraint(
            hand.constraint,
            jointChildPivot=list(pos),
            jointChildFrameOrientation=list(quat),
            maxForce=200,
            physicsClientId=self.client,
        )

    # holds --------------------------------------------------------------------------------------

    def place_in_hand(self, name: str, arm: str) -> None:
        """Put the human's part ``name`` into ``arm``'s gripper for a hold (the gripper then
        ``attach``es it): its pose is kept for :meth:`take_from_hand`, and it collides with nothing
        while held (she steadies it against the arm; the fingers never had to grasp it)."""
        body = self.objects[name]
        self._held_parts[name] = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        p.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=self.client)
        ee_pos, ee_quat = self.robot.link_pose(f"{arm}_gripper")
        p.resetBasePositionAndOrientation(body, ee_pos, ee_quat, physicsClientId=self.client)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def take_from_hand(self, name: str) -> None:
        """The human takes a held part back (after the gripper let go): where it was before the hold."""
        pose = self._held_parts.pop(name, None)
        if pose is None:
            return
        body = self.objects[name]
        p.resetBasePositionAndOrientation(body, pose[0], pose[1], physicsClientId=self.client)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        p.setCollisionFilterGroupMask(body, -1, 1, -1, physicsClientId=self.client)

    # cameras ------------------------------------------------------------------------------------

    def camera_pose(self, arm: str) -> np.ndarray:
        """``T_world_camera`` of an arm's hand camera (TF ``/<arm>_hand_camera``)."""
        return pose_matrix(*self.robot.link_pose(f"{arm}_hand_camera_link"))

    def camera_image(self, arm: str, camera: PinholeCamera | None = None) -> np.ndarray:
        """RGB image of an arm's hand camera (by default its 640x400 model), rendered now.

        When neither the camera nor any object in its view moved (to 0.1 mm / 1e-4) since this
        camera's last frame, that frame is returned again: a still view costs no rendering. Objects
        outside the view (``visible_objects``: their bounding spheres lie beyond the frustum, so no
        pixel of theirs can be drawn) do not count, so the human assembling a leg on the table does
        not make the camera over the pool render the same picture again.
        """
        camera = camera or self.cameras[arm]
        key = self.frame_key(arm, camera)
        cache_id = (arm, camera.width, camera.height)
        cached = self._frames.get(cache_id)
        if cached is not None and cached[0] == key:
            return cached[1]
        self.renders += 1
        self.renderer.set_poses(self.object_poses())
        image = self.renderer.image(camera, self.camera_pose(arm))
        self._frames[cache_id] = (key, image)
        return image

    def object_poses(self) -> dict[str, tuple]:
        """Every object's (position, xyzw quaternion) in /base."""
        return {
            name: p.getBasePositionAndOrientation(body, physicsClientId=self.client)
            for name, body in self.objects.items()
        }

    def frame_key(self, arm: str, camera: PinholeCamera | None = None) -> bytes:
        """What a hand-camera frame depends on: the camera pose and the poses of the objects in view
        (rounded to 0.1 mm / 1e-4). Equal keys mean pixel-identical renders."""
        camera = camera or self.cameras[arm]
        T = self.camera_pose(arm)
        parts = [np.round(T[:3, :], 4).tobytes()]
        for name in self.visible_objects(camera, T):
            pos, quat = p.getBasePositionAndOrientation(self.objects[name], physicsClientId=self.client)
            parts.append(name.encode())
            parts.append(np.round(np.asarray((*pos, *quat)), 4).tobytes())
        return b"".join(parts)

    def visible_objects(self, camera: PinholeCamera, T_world_camera: np.ndarray) -> list[str]:
        """Objects whose bounding sphere reaches into the camera's view frustum (a conservative test:
        an object left out cannot appear in the image; one kept may still be hidden)."""
        planes = _frustum_normals(camera)
        R, t = T_world_camera[:3, :3], T_world_camera[:3, 3]
        names = []
        for name, body in self.objects.items():
            pos, _ = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
            c = R.T @ (np.asarray(pos) - t)
            r = _bounding_radius(name)
            if c[2] < -r or (planes @ c > r).any():
                continue
            names.append(name)
        return names

    def close(self) -> None:
        """Disconnect both pybullet clients."""
        self.renderer.close()
        p.disconnect(self.client)
