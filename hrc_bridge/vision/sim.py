"""Small pybullet scenes with known ground truth, for the vision tests and ``bench/vision.py``.

A scene is a headless pybullet client with a table plane, and markers or coloured objects on it;
``camera_pose`` places the camera by distance, tilt (angle between the optical axis and the
target's normal), azimuth of the tilt and in-plane roll, and the errors of a detection against the
ground truth come from ``pose_error``. ``Scene.render`` is the simulation's camera model
(``camera.render_sensor`` over the marker faces, as the robot's hand cameras), so the tests and
``bench/vision.py`` measure the detectors on the images the simulated robot sees;
``supersample=1`` gives the plain (aliased) renderer's image for reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from hrc_bridge.vision import aruco, hsv
from hrc_bridge.vision.camera import (
    PinholeCamera,
    baxter_hand_camera,
    look_at,
    render,
    render_sensor,
)

#: Table colour of the scenes: a light wood, outside every default HSV range.
TABLE_RGBA: tuple[float, float, float, float] = (0.78, 0.66, 0.50, 1.0)


def camera_pose(
    target: Sequence[float],
    distance: float,
    tilt_deg: float = 0.0,
    azimuth_deg: float = 0.0,
    roll_deg: float = 0.0,
    normal: Sequence[float] = (0.0, 0.0, 1.0),
    image_offset: Sequence[float] = (0.0, 0.0),
) -> np.ndarray:
    """``T_world_camera`` of a camera ``distance`` from ``target`` looking at it.

    The viewing direction is the target ``normal`` tilted by ``tilt_deg`` towards ``azimuth_deg``;
    ``roll_deg`` turns the camera about its optical axis (an in-plane rotation of the image);
    ``image_offset`` (metres, camera x/y at the target's depth) shifts the camera sideways so that
    the target is off the image centre.
    """
    n = np.asarray(normal, dtype=np.float64)
    n /= np.linalg.norm(n)
    # two axes perpendicular to the normal
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, ref)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    tilt, az = math.radians(tilt_deg), math.radians(azimuth_deg)
    direction = math.cos(tilt) * n + math.sin(tilt) * (math.cos(az) * e1 + math.sin(az) * e2)
    tgt = np.asarray(target, dtype=np.float64)
    eye = tgt + distance * direction
    up = e2 if abs(float(direction @ e2)) < 0.99 else e1
    T = look_at(eye, tgt, up=up)
    roll = math.radians(roll_deg)
    Rz = np.array(
        [[math.cos(roll), -math.sin(roll), 0.0], [math.sin(roll), math.cos(roll), 0.0], [0.0, 0.0, 1.0]]
    )
    T[:3, :3] = T[:3, :3] @ Rz
    T[:3, 3] -= T[:3, :3] @ np.array([image_offset[0], image_offset[1], 0.0])
    return T


def rotation_angle_deg(R: np.ndarray) -> float:
    """Angle of a rotation matrix, degrees."""
    return math.degrees(math.acos(float(np.clip((np.trace(R[:3, :3]) - 1.0) / 2.0, -1.0, 1.0))))


def pose_error(T_est: np.ndarray, T_true: np.ndarray) -> tuple[float, float]:
    """(position error in mm, rotation error in degrees) between two 4x4 poses."""
    dt = float(np.linalg.norm(T_est[:3, 3] - T_true[:3, 3])) * 1000.0
    return dt, rotation_angle_deg(T_est[:3, :3].T @ T_true[:3, :3])


def degrade(
    image: np.ndarray, noise_sigma: float = 0.0, blur_sigma: float = 0.0, seed: int = 0
) -> np.ndarray:
    """Gaussian blur (sigma px) then additive Gaussian noise (sigma grey levels) of a uint8 image."""
    out: np.ndarray = image.astype(np.float32)
    if blur_sigma > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur_sigma)
    if noise_sigma > 0:
        out = out + np.random.default_rng(seed).normal(0.0, noise_sigma, out.shape).astype(np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


@dataclass
class Scene:
    """A headless pybullet world with a table top at z = 0 and a hand camera model."""

    camera: PinholeCamera = field(default_factory=lambda: baxter_hand_camera("left"))
    client: int = -1
    bodies: dict[str, int] = field(default_factory=dict)
    truth: dict[str, np.ndarray] = field(default_factory=dict)  # name -> T_world_target
    hulls: dict[int, np.ndarray] = field(default_factory=dict)  # marker body -> its square's corners

    def __post_init__(self) -> None:
        import pybullet as pb

        self.client = pb.connect(pb.DIRECT)
        vs = pb.createVisualShape(
            pb.GEOM_BOX,
            halfExtents=[0.6, 0.6, 0.01],
            rgbaColor=list(TABLE_RGBA),
            specularColor=[0, 0, 0],
            physicsClientId=self.client,
        )
        pb.createMultiBody(0, -1, vs, basePosition=[0, 0, -0.01], physicsClientId=self.client)

    def close(self) -> None:
        """Disconnect the pybullet client."""
        import pybullet as pb

        if self.client >= 0:
            pb.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add_marker(self, marker_id: int, position: Sequence[float], yaw_deg: float = 0.0) -> np.ndarray:
        """A 5 cm marker slab lying on the table, face up; returns its T_world_marker (OpenCV frame).

        ``position`` is the centre of the slab's bottom; the face is 2 mm above it (a marker face
        flush with the table would z-fight with it).
        """
        import pybullet as pb

        position = [float(position[0]), float(position[1]), float(position[2]) + 0.002]
        q = pb.getQuaternionFromEuler([0.0, 0.0, math.radians(yaw_deg)])
        body = aruco.create_marker_body(self.client, marker_id, position, q)
        T = np.eye(4)
        T[:3, :3] = np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)
        T[:3, 3] = position
        self.bodies[f"marker_{marker_id}"] = body
        self.truth[f"marker_{marker_id}"] = T
        self.hulls[body] = aruco.marker_square_hull() @ T[:3, :3].T + T[:3, 3]  # camera model
        return T

    def add_object(
        self,
        name: str,
        position_xy: Sequence[float],
        yaw_deg: float = 0.0,
        open_top: bool = False,
        wall: float = 0.005,
    ) -> np.ndarray:
        """A default HSV object on the table; returns the T_world_top of its top face centre.

        ``open_top`` builds an open box instead (a floor and four ``wall``-thick walls, as the
        robot's screws and brackets boxes): from above, its outline is the walls' rims around a hole.
        """
        import pybullet as pb

        h = hsv.DEFAULT_HEIGHTS[name]
        q = pb.getQuaternionFromEuler([0.0, 0.0, math.radians(yaw_deg)])
        pos = [position_xy[0], position_xy[1], h / 2]
        if open_top:
            spec = hsv.parse_object(name, hsv.DEFAULT_OBJECTS_DB[name])
            w, d, t = spec.width / 2, spec.height / 2, wall / 2
            halves = [[w, d, t], [t, d, h / 2], [t, d, h / 2], [w, t, h / 2], [w, t, h / 2]]
            offsets = [[0, 0, -h / 2 + t], [-w + t, 0, 0], [w - t, 0, 0], [0, -d + t, 0], [0, d - t, 0]]
            vs = pb.createVisualShapeArray(
                shapeTypes=[pb.GEOM_BOX] * 5,
                halfExtents=halves,
                visualFramePositions=offsets,
                rgbaColors=[hsv.object_rgba(spec)] * 5,
                physicsClientId=self.client,
            )
            body = pb.createMultiBody(
                0, -1, vs, basePosition=pos, baseOrientation=q, physicsClientId=self.client
            )
        else:
            body = hsv.create_object_body(self.client, name, pos, q)
        T = np.eye(4)
        T[:3, :3] = np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)
        T[:3, 3] = [position_xy[0], position_xy[1], h]
        self.bodies[name] = body
        self.truth[name] = T
        return T

    def add_occluder(
        self, position: Sequence[float], half_extents: Sequence[float], rgba=(0.2, 0.2, 0.2, 1)
    ) -> int:
        """A plain box (e.g. a finger over a marker)."""
        import pybullet as pb

        vs = pb.createVisualShape(
            pb.GEOM_BOX,
            halfExtents=list(half_extents),
            rgbaColor=list(rgba),
            specularColor=[0, 0, 0],
            physicsClientId=self.client,
        )
        return pb.createMultiBody(0, -1, vs, basePosition=list(position), physicsClientId=self.client)

    def remove(self, body: int) -> None:
        """Remove a body from the world."""
        import pybullet as pb

        pb.removeBody(body, physicsClientId=self.client)
        self.hulls.pop(body, None)

    def render(self, T_world_camera: np.ndarray, supersample: int | None = None) -> np.ndarray:
        """RGB image of the camera at ``T_world_camera``: by default the simulation's camera model
        (``render_sensor`` over the scene's marker faces); ``supersample`` k renders the
        whole image with k x k samples per pixel instead (1: the plain, aliased renderer)."""
        if supersample is None:
            return render_sensor(self.client, T_world_camera, self.camera, list(self.hulls.values()))
        return render(self.client, T_world_camera, self.camera, supersample=supersample)
