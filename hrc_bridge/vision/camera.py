"""Pinhole camera model shared by the detectors and the simulator's camera renderer.

One model, two users: the detectors turn pixels into poses with it, and the robot simulation renders
the hand-camera images with it (``gl_projection_matrix``/``gl_view_matrix``/``render``), so what the
detectors assume is exactly what the renderer drew.

Conventions (stable; other rooms rely on them):

- Camera frame = the ROS/OpenCV *optical* frame: x right, y down, z forward along the optical axis.
  Baxter's ``/left_hand_camera`` and ``/right_hand_camera`` URDF frames are optical frames in this
  sense (the original aruco_ros composes its OpenCV pose directly with TF ``/base <- /<arm>_hand_camera``).
- ``T_world_camera`` is a 4x4 homogeneous matrix mapping camera coordinates to world coordinates
  (the pose of the camera in the world, i.e. TF ``world <- camera``).
- Pixels: OpenCV convention, the centre of pixel (column u, row v) is at (u, v); the image spans
  [-0.5, width - 0.5] x [-0.5, height - 0.5]; row 0 is the top of the image.
- OpenGL (pybullet) camera frame is x right, y up, z backward; ``gl_view_matrix`` converts, and
  ``gl_projection_matrix`` maps the OpenCV intrinsics (including an off-centre principal point) to
  clip space so that a projected 3-D point lands on the rendered pixel (tests/vision checks this).
- Intrinsics come from CameraInfo **P** for rectified images (as the original aruco_ros and
  hsv_detector do, with zero distortion) and from **K** + **D** otherwise.

Baxter hand camera defaults (``baxter_hand_camera``): 640x400, fx=403.15, fy=403.94, cx=331.31,
cy=205.82: the rectified P of a real Baxter left hand camera's CameraInfo at 640x400 (a 1280x800
sensor cropped around its centre: ``roi`` offset 320/200). That is a 76.9 deg horizontal and 52.7 deg
vertical field of view.

The simulation's camera model (``render_sensor``, used by the robot's hand cameras and the render
worker through ``baxter.world.Renderer``, and by ``vision.sim``): pybullet's TinyRenderer samples
one point per pixel, where a camera sensor integrates the light over each pixel's area. In the image
regions of given hulls the model renders ``SENSOR_SUPERSAMPLE`` times finer and box-averages;
elsewhere it keeps the plain render. A window of a pinhole camera is itself a pinhole camera (same
focal lengths, principal point shifted by the window's origin: ``PinholeCamera.window``), so each
region is one render of its own small camera pasted into the plain frame, equal to a full
supersampled render inside the region (tests/vision compares them). The regions are the hulls'
projections (``image_regions``: clipped at the near plane and to the image, padded by a pixel,
overlapping ones merged); with no hull in view it is one plain render. The simulation's hulls are
its markers, the only surfaces with detail finer than a pixel that a detector measures in grey
levels (the choice and its costs: ``docs/decisions.md``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike

#: Baxter hand camera intrinsics at 640x400 (rectified P of a real left hand camera; see module doc).
BAXTER_HAND_CAMERA_INTRINSICS: dict[str, float] = {
    "width": 640,
    "height": 400,
    "fx": 403.1498765559809,
    "fy": 403.9409358133219,
    "cx": 331.3100088479307,
    "cy": 205.82095914289783,
}

#: TF frame of each hand camera, as in baxter_description and the original launch files.
HAND_CAMERA_FRAMES: dict[str, str] = {"left": "/left_hand_camera", "right": "/right_hand_camera"}

#: Default lighting of ``render``: ceiling light straight from above (world +z), no specular, no
#: shadows. A face renders at ``albedo * (0.15 + 0.85 * max(0, n.z))``: upward faces at full albedo,
#: vertical faces at 15 % of it, which keeps the sides of the coloured boxes out of the HSV ranges
#: (``hsv.py`` calibrates its object colours against exactly this lighting).
DEFAULT_LIGHT: dict[str, Any] = {
    "lightDirection": [0.0, 0.0, 1.0],
    "lightColor": [1.0, 1.0, 1.0],
    "lightDistance": 2.0,
    "lightAmbientCoeff": 0.15,
    "lightDiffuseCoeff": 0.85,
    "lightSpecularCoeff": 0.0,
    "shadow": 0,
}


#: Samples per pixel side of the simulation's camera model in its regions (``render_sensor``):
#: 2 brings every view of the dense ArUco sweep at 15-35 cm under 2 deg (1.5x, i.e. a 3x3 grid
#: over two pixels, still left views over 4 deg at 35 cm; aruco.py).
SENSOR_SUPERSAMPLE: int = 2

#: A pixel window (u0, v0, u1, v1): columns u0 <= u < u1 and rows v0 <= v < v1 of an image.
Window = tuple[int, int, int, int]


def _as_transform(T: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    mat = np.asarray(T, dtype=np.float64)
    if mat.shape != (4, 4):
        raise ValueError(f"expected a 4x4 homogeneous transform, got shape {mat.shape}")
    return mat


@dataclass(frozen=True)
class PinholeCamera:
    """An undistorted (or rectified) pinhole camera with OpenCV intrinsics.

    ``distortion`` holds the plumb-bob coefficients used for raw (unrectified) images; it is all zeros
    for rectified images, which is what Baxter publishes and what the simulation renders.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    frame_id: str = ""
    distortion: tuple[float, ...] = field(default=(0.0, 0.0, 0.0, 0.0, 0.0))

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if not (self.fx > 0 and self.fy > 0 and math.isfinite(self.fx) and math.isfinite(self.fy)):
            raise ValueError(f"camera focal lengths must be positive, got fx={self.fx} fy={self.fy}")

    # construction ---------------------------------------------------------------------------------

    @classmethod
    def from_camera_info(cls, msg: Any, rectified: bool = True) -> PinholeCamera:
        """Build from a ``sensor_msgs/CameraInfo`` (any object with its fields).

        With ``rectified`` (the original's ``image_is_rectified=True``), K is taken from P and the
        distortion is zero; otherwise K and D are used. Raises ValueError naming the problem when the
        message is uncalibrated (zero P/K) or has no size.
        """
        width, height = int(msg.width), int(msg.height)
        if width <= 0 or height <= 0:
            raise ValueError(f"camera_info has no image size ({width}x{height})")
        P = [float(v) for v in msg.P]
        K = [float(v) for v in msg.K]
        if rectified:
            if len(P) != 12 or P[0] == 0.0 or P[5] == 0.0:
                raise ValueError("camera_info P is zero (uncalibrated camera) but the image is rectified")
            return cls(width, height, abs(P[0]), abs(P[5]), P[2], P[6], msg.header.frame_id)
        if len(K) != 9 or K[0] == 0.0 or K[4] == 0.0:
            raise ValueError("camera_info K is zero (uncalibrated camera)")
        dist = tuple(float(v) for v in msg.D) or (0.0,) * 5
        return cls(width, height, K[0], K[4], K[2], K[5], msg.header.frame_id, dist)

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float, frame_id: str = "") -> PinholeCamera:
        """Square pixels, centred principal point, the given horizontal field of view."""
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0, frame_id)

    @classmethod
    def from_matrix(cls, K: np.ndarray, width: int, height: int, frame_id: str = "") -> PinholeCamera:
        """From a 3x3 camera matrix."""
        K = np.asarray(K, dtype=np.float64)
        return cls(width, height, float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]), frame_id)

    # matrices -------------------------------------------------------------------------------------

    @property
    def K(self) -> np.ndarray:
        """3x3 camera matrix (float64)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def P(self) -> np.ndarray:
        """3x4 projection matrix of a monocular camera ([K | 0])."""
        return np.hstack([self.K, np.zeros((3, 1))])

    @property
    def dist_coeffs(self) -> np.ndarray:
        """Distortion coefficients as OpenCV wants them."""
        return np.asarray(self.distortion, dtype=np.float64)

    @property
    def hfov_deg(self) -> float:
        """Horizontal field of view in degrees."""
        return math.degrees(2.0 * math.atan2(self.width / 2.0, self.fx))

    @property
    def vfov_deg(self) -> float:
        """Vertical field of view in degrees."""
        return math.degrees(2.0 * math.atan2(self.height / 2.0, self.fy))

    # conversions ----------------------------------------------------------------------------------

    def project(self, points_camera: np.ndarray) -> np.ndarray:
        """Camera-frame points (N,3) -> pixels (N,2). Points behind the camera give NaN."""
        pts = np.atleast_2d(np.asarray(points_camera, dtype=np.float64))
        z = pts[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx * pts[:, 0] / z + self.cx
            v = self.fy * pts[:, 1] / z + self.cy
        uv = np.stack([u, v], axis=1)
        uv[z <= 0] = np.nan
        return uv

    def project_world(self, points_world: np.ndarray, T_world_camera: np.ndarray) -> np.ndarray:
        """World points (N,3) -> pixels (N,2) for a camera at ``T_world_camera``."""
        T_cw = np.linalg.inv(_as_transform(T_world_camera))
        pts = np.atleast_2d(np.asarray(points_world, dtype=np.float64))
        return self.project(pts @ T_cw[:3, :3].T + T_cw[:3, 3])

    def pixel_to_ray(self, uv: np.ndarray) -> np.ndarray:
        """Pixels (N,2) -> unit direction vectors (N,3) in the camera frame."""
        pix = np.atleast_2d(np.asarray(uv, dtype=np.float64))
        rays = np.stack(
            [(pix[:, 0] - self.cx) / self.fx, (pix[:, 1] - self.cy) / self.fy, np.ones(len(pix))], axis=1
        )
        return rays / np.linalg.norm(rays, axis=1, keepdims=True)

    def pixel_to_world_ray(self, uv: np.ndarray, T_world_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N,2) -> (origin (3,), unit directions (N,3)) in the world frame."""
        T = _as_transform(T_world_camera)
        return T[:3, 3].copy(), self.pixel_to_ray(uv) @ T[:3, :3].T

    def pixel_to_plane(
        self,
        uv: np.ndarray,
        T_world_camera: np.ndarray,
        plane_point: Sequence[float] = (0.0, 0.0, 0.0),
        plane_normal: Sequence[float] = (0.0, 0.0, 1.0),
    ) -> np.ndarray:
        """Intersect the pixel rays with a world plane; (N,3) points, NaN where the ray misses."""
        origin, dirs = self.pixel_to_world_ray(uv, T_world_camera)
        n = np.asarray(plane_normal, dtype=np.float64)
        denom = dirs @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            s = ((np.asarray(plane_point, dtype=np.float64) - origin) @ n) / denom
        pts = origin + dirs * s[:, None]
        pts[~(s > 0)] = np.nan
        return pts

    def in_image(self, uv: np.ndarray) -> np.ndarray:
        """Boolean mask of pixels (N,2) that fall inside the image."""
        pix = np.atleast_2d(np.asarray(uv, dtype=np.float64))
        return (
            (pix[:, 0] >= -0.5)
            & (pix[:, 0] <= self.width - 0.5)
            & (pix[:, 1] >= -0.5)
            & (pix[:, 1] <= self.height - 0.5)
        )

    # OpenGL / pybullet ----------------------------------------------------------------------------

    def gl_projection_matrix(self, near: float = 0.01, far: float = 5.0) -> list[float]:
        """pybullet ``projectionMatrix`` (16 floats, column-major) equivalent to these intrinsics.

        pybullet's TinyRenderer samples output pixel (column i, row j) at normalised device
        coordinates x = 2 i / W - 1, y = 1 - 2 (j + 1) / H (measured: tests/vision checks that the lit
        pixels of a rendered square are exactly those whose centres fall inside its projection), so
        the matrix maps OpenCV pixel (u, v) to x = 2 u / W - 1, y = 1 - 2 (v + 1) / H: rendered pixel
        centres are then exactly OpenCV's, with no half-pixel bias in the detectors' ground truth.
        """
        if not 0 < near < far:
            raise ValueError(f"need 0 < near < far, got near={near} far={far}")
        W, H = float(self.width), float(self.height)
        proj = np.zeros((4, 4))
        proj[0, 0] = 2.0 * self.fx / W
        proj[0, 2] = 1.0 - 2.0 * self.cx / W
        proj[1, 1] = 2.0 * self.fy / H
        proj[1, 2] = 2.0 * (self.cy + 1.0) / H - 1.0
        proj[2, 2] = -(far + near) / (far - near)
        proj[2, 3] = -2.0 * far * near / (far - near)
        proj[3, 2] = -1.0
        return [float(v) for v in proj.T.reshape(-1)]

    # rendering ------------------------------------------------------------------------------------

    def render(self, client_id: int, T_world_camera: np.ndarray, **kwargs: Any) -> np.ndarray:
        """Render an RGB image (H, W, 3) uint8 of the pybullet world; see module-level ``render``."""
        return render(client_id, T_world_camera, self, **kwargs)

    def scaled(self, factor: float) -> PinholeCamera:
        """The same camera at another resolution (e.g. 0.5: half width and height).

        Pixel centres map as u' = (u + 0.5) * factor - 0.5, which is what area-averaging a render
        down (or rendering directly at the smaller size) gives.
        """
        if not factor > 0:
            raise ValueError(f"scale factor must be positive, got {factor}")
        return PinholeCamera(
            max(1, round(self.width * factor)),
            max(1, round(self.height * factor)),
            self.fx * factor,
            self.fy * factor,
            (self.cx + 0.5) * factor - 0.5,
            (self.cy + 0.5) * factor - 0.5,
            self.frame_id,
            self.distortion,
        )

    def window(self, u0: int, v0: int, width: int, height: int) -> PinholeCamera:
        """The camera that sees only the pixel window of ``width`` x ``height`` pixels at column
        ``u0``, row ``v0``: same focal lengths, principal point shifted by the window's origin, so
        its pixel (u, v) is this camera's (u0 + u, v0 + v)."""
        return PinholeCamera(
            int(width), int(height), self.fx, self.fy, self.cx - u0, self.cy - v0, self.frame_id,
            self.distortion,
        )

    def supersampled(self, k: int) -> PinholeCamera:
        """The camera with ``k`` x ``k`` pixels per pixel of this one: its k x k block at (k u, k v)
        samples this camera's pixel (u, v) at the centres of a k x k grid over the pixel's area
        (a block average of its render is a box-filtered, i.e. area-integrating, image)."""
        k = int(k)
        if k < 1:
            raise ValueError(f"supersampling factor must be >= 1, got {k}")
        return PinholeCamera(
            self.width * k,
            self.height * k,
            self.fx * k,
            self.fy * k,
            self.cx * k + (k - 1) / 2.0,
            self.cy * k + (k - 1) / 2.0,
            self.frame_id,
            self.distortion,
        )

    def with_frame(self, frame_id: str) -> PinholeCamera:
        """The same camera with another TF frame name."""
        return PinholeCamera(
            self.width, self.height, self.fx, self.fy, self.cx, self.cy, frame_id, self.distortion
        )


def baxter_hand_camera(side: str = "left") -> PinholeCamera:
    """Baxter hand camera model (640x400, see module doc) with frame ``/<side>_hand_camera``."""
    if side not in HAND_CAMERA_FRAMES:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    c = BAXTER_HAND_CAMERA_INTRINSICS
    return PinholeCamera(
        int(c["width"]), int(c["height"]), c["fx"], c["fy"], c["cx"], c["cy"], HAND_CAMERA_FRAMES[side]
    )


def gl_view_matrix(T_world_camera: np.ndarray) -> list[float]:
    """pybullet ``viewMatrix`` (16 floats, column-major) of an optical camera at ``T_world_camera``.

    The GL camera looks along its -z with y up, i.e. the optical frame rotated by pi about x.
    """
    T_world_gl = _as_transform(T_world_camera) @ np.diag([1.0, -1.0, -1.0, 1.0])
    view = np.linalg.inv(T_world_gl)
    return [float(v) for v in view.T.reshape(-1)]


def look_at(
    eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)
) -> np.ndarray:
    """``T_world_camera`` of an optical camera at ``eye`` looking at ``target`` (image top towards ``up``)."""
    eye_v, target_v = np.asarray(eye, dtype=np.float64), np.asarray(target, dtype=np.float64)
    z = target_v - eye_v
    if np.linalg.norm(z) == 0:
        raise ValueError("look_at: eye and target coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(x) < 1e-9:
        # looking along 'up': pick any perpendicular
        x = np.cross(z, [0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye_v
    return T


def box_corners(half_extents: Sequence[float], offset: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """The 8 corners (8, 3) of a box of ``half_extents`` centred at ``offset`` (in its body frame)."""
    signs = np.array(list(np.ndindex(2, 2, 2)), dtype=np.float64) * 2.0 - 1.0
    return np.asarray(offset, dtype=np.float64) + signs * np.asarray(half_extents, dtype=np.float64)


def image_regions(
    camera: PinholeCamera,
    T_world_camera: np.ndarray,
    hulls: Iterable[np.ndarray],
    near: float = 0.01,
    margin: int = 1,
) -> list[Window]:
    """The pixel windows where objects are drawn: each hull's projection, merged where they overlap.

    ``hulls`` are world points (N, 3) whose convex hull contains an object (its box corners). A
    hull is clipped at the ``near`` plane (the clipped hull's vertices are the points in front and
    the crossings of the segments between points in front and behind), projected, intersected with
    the image (a hull whose projection misses the image gives no window, so objects out of view
    never change a frame), and its bounding box grown by ``margin`` pixels. Windows that overlap
    are replaced by their bounding box until none do; the result is sorted (deterministic).
    """
    T_cw = np.linalg.inv(_as_transform(T_world_camera))
    W, H = camera.width, camera.height
    image = np.array([[-0.5, -0.5], [W - 0.5, -0.5], [W - 0.5, H - 0.5], [-0.5, H - 0.5]], np.float32)
    windows: list[Window] = []
    for hull in hulls:
        pts = np.atleast_2d(np.asarray(hull, dtype=np.float64)) @ T_cw[:3, :3].T + T_cw[:3, 3]
        front = pts[:, 2] > near
        if not front.any():
            continue
        if not front.all():
            a, b = pts[front][:, None, :], pts[~front][None, :, :]
            s = (near - a[..., 2]) / (b[..., 2] - a[..., 2])
            crossings = (a + s[..., None] * (b - a)).reshape(-1, 3)
            crossings[:, 2] = near  # exactly on the plane, not a rounding error behind it
            pts = np.vstack([pts[front], crossings])
        outline = cv2.convexHull(camera.project(pts).astype(np.float32))
        if len(outline) < 3:
            continue
        area, inside = cv2.intersectConvexConvex(outline, image)
        if not area > 0 or inside is None:
            continue
        lo = np.floor(inside.reshape(-1, 2).min(axis=0) + 0.5).astype(int) - margin
        hi = np.floor(inside.reshape(-1, 2).max(axis=0) + 0.5).astype(int) + 1 + margin
        windows.append((max(0, int(lo[0])), max(0, int(lo[1])), min(W, int(hi[0])), min(H, int(hi[1]))))
    return _merge_windows(windows)


def _merge_windows(windows: list[Window]) -> list[Window]:
    """Replace overlapping windows by their bounding box until none overlap."""
    merged = list(windows)
    pair = _overlapping_pair(merged)
    while pair is not None:
        i, j = pair
        a, b = merged[i], merged.pop(j)
        merged[i] = (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))
        pair = _overlapping_pair(merged)
    return sorted(merged)


def _overlapping_pair(windows: list[Window]) -> tuple[int, int] | None:
    for i, a in enumerate(windows):
        for j in range(i + 1, len(windows)):
            b = windows[j]
            if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]:
                return i, j
    return None


def render_sensor(
    client_id: int,
    T_world_camera: np.ndarray,
    camera: PinholeCamera,
    hulls: Iterable[np.ndarray],
    **kwargs: Any,
) -> Any:
    """The simulation's camera model (module doc): ``render`` with ``SENSOR_SUPERSAMPLE``-fold
    supersampling in the ``image_regions`` of the objects' ``hulls`` (world points, one array per
    object), the plain render elsewhere. ``kwargs`` are ``render``'s (``near`` also clips the hulls)."""
    regions = image_regions(camera, T_world_camera, hulls, near=kwargs.get("near", 0.01))
    return render(
        client_id, T_world_camera, camera, supersample=SENSOR_SUPERSAMPLE, regions=regions, **kwargs
    )


def render(
    client_id: int,
    T_world_camera: np.ndarray,
    camera: PinholeCamera | None = None,
    near: float = 0.01,
    far: float = 5.0,
    renderer: int | None = None,
    light: dict[str, Any] | None = None,
    with_depth: bool = False,
    supersample: int = 1,
    regions: Sequence[Window] | None = None,
) -> Any:
    """Render the camera view of a pybullet client: RGB uint8 (H, W, 3), or (rgb, depth_m) with_depth.

    ``camera`` defaults to the Baxter left hand camera; ``renderer`` to ``ER_TINY_RENDERER`` (the
    CPU renderer: pybullet's EGL renderer does not show custom textures). ``light``
    overrides entries of ``DEFAULT_LIGHT``. The depth is metric distance along the optical axis.

    ``supersample`` k > 1 renders k x k samples per pixel and averages them (as a sensor integrates
    over its pixel area): over the whole image, or with ``regions`` only in those pixel windows
    (each rendered with its own window camera and pasted into the plain render; no window, no
    supersampling). ``render_sensor`` is the simulation's camera model built on this.
    """
    cam = camera if camera is not None else baxter_hand_camera("left")
    k = int(supersample)
    if k < 1:
        raise ValueError(f"supersample must be >= 1, got {supersample}")
    if k > 1 and regions is not None:
        out = render(client_id, T_world_camera, cam, near, far, renderer, light, with_depth, 1)
        rgb, depth = out if with_depth else (out, None)
        for u0, v0, u1, v1 in regions:
            if not (0 <= u0 < u1 <= cam.width and 0 <= v0 < v1 <= cam.height):
                raise ValueError(
                    f"region {(u0, v0, u1, v1)} is not a window of the {cam.width}x{cam.height} image"
                )
            sub = cam.window(u0, v0, u1 - u0, v1 - v0)
            patch = render(client_id, T_world_camera, sub, near, far, renderer, light, with_depth, k)
            if with_depth:
                assert depth is not None  # with_depth: render returned (rgb, depth)
                rgb[v0:v1, u0:u1], depth[v0:v1, u0:u1] = patch
            else:
                rgb[v0:v1, u0:u1] = patch
        return (rgb, depth) if with_depth else rgb
    if k > 1:
        # render k times larger and average k x k blocks, as a sensor integrates over its pixel area
        big = cam.supersampled(k)
        out = render(client_id, T_world_camera, big, near, far, renderer, light, with_depth, 1)
        if with_depth:
            rgb_big, depth_big = out
            return _downsample(rgb_big, k), depth_big.reshape(cam.height, k, cam.width, k).mean(axis=(1, 3))
        return _downsample(out, k)
    import pybullet as pb

    settings = dict(DEFAULT_LIGHT)
    if light:
        settings.update(light)
    _, _, rgba, depth, _ = pb.getCameraImage(
        cam.width,
        cam.height,
        viewMatrix=gl_view_matrix(T_world_camera),
        projectionMatrix=cam.gl_projection_matrix(near, far),
        renderer=pb.ER_TINY_RENDERER if renderer is None else renderer,
        flags=pb.ER_NO_SEGMENTATION_MASK,
        physicsClientId=client_id,
        **settings,
    )
    rgb = np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4)[:, :, :3])
    if not with_depth:
        return rgb
    zbuf = np.asarray(depth, dtype=np.float64).reshape(cam.height, cam.width)
    metric = far * near / (far - (far - near) * zbuf)
    return rgb, metric


def _downsample(rgb: np.ndarray, k: int) -> np.ndarray:
    """Mean of each k x k block, rounded to the nearest grey level (halves up)."""
    h, w = rgb.shape[0] // k, rgb.shape[1] // k
    sums = rgb.reshape(h, k, w, k, 3).sum(axis=(1, 3), dtype=np.uint32)
    return ((sums + (k * k) // 2) // (k * k)).astype(np.uint8)
