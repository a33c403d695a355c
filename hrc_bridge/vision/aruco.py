"""ArUco fiducial detection and pose, as the original's ``aruco_ros/marker_publisher`` on Baxter.

Detection uses ``cv2.aruco`` with ``DICT_ARUCO_ORIGINAL`` (bit-identical to the aruco 1.x library
the original used), the original's minimum marker perimeter (0.04 of the image), threshold windows
that scale with the image width, sub-pixel corner refinement (``CORNER_REFINE_SUBPIX``), then
``refine_corners_lines`` (lines fitted to sub-pixel edge crossings along the four outer edges and
intersected: the sub-pixel form of aruco 1.x's LINES refinement), and
``solvePnP(SOLVEPNP_IPPE_SQUARE)`` against the marker side length, both candidates refined by
Levenberg-Marquardt (``solvePnPRefineLM``); when the two candidates reproject within
``AMBIGUITY_RATIO`` of each other, the pose is their midpoint.

Accuracy contract: on the simulation's camera model (``camera.render_sensor``), every view of the
dense sweep at 15-35 cm (tilts 0-60 deg) is within 2 deg and 5 mm (``bench/vision.py --only aruco``
prints the figures; ``docs/decisions.md`` records the options measured). On a plain point-sampled
render no estimator can meet it for near-frontal markers: poses a few degrees apart render the same
pixels (``tests/vision/test_vision_aruco.py``).

Frames and conventions (stable; other rooms rely on them):

- *OpenCV marker frame* (``MarkerDetection.T_camera_marker``): origin at the marker centre, x to
  the marker's right, y to its top (the top row of the printed marker image), z out of the face.
- *aruco_ros frame* (``MarkerDetection.pose_ros``/``ros_pose_in``, what the MarkerArray carries):
  the original rotates the OpenCV axes with ``arucoMarker2Tf(rotate_marker_axis=true)``, which is
  ``R_ros = R_cv @ ROS_AXES``: x_ros = y_cv (marker up), y_ros = z_cv (out of the face),
  z_ros = x_cv (right); same origin. Poses in ``/base`` are ``T_base_camera @ T_camera_marker_ros``.
- Corners: 4 pixel points, top-left, top-right, bottom-right, bottom-left of the printed marker;
  centre = their mean (as aruco_ros).

Simulation side (the robot room textures its table top and legs with these):

- ``marker_texture(marker_id)`` is the printed marker, with a white quiet zone, as an RGB image.
- ``create_marker_body(client, marker_id, position, orientation)`` makes a thin textured slab
  whose *body frame is the OpenCV marker frame* (origin at the centre of the marker face, which is
  the slab's top at z = 0; the slab extends to z = -thickness). ``marker_visual_shape`` and
  ``load_marker_texture`` give the pieces to build markers into one's own multibodies (textures in
  pybullet apply per link: put the marker on a link of its own).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from hrc_bridge.vision.camera import PinholeCamera, box_corners
from hrc_bridge.vision.geometry import fit_lines, intersect_consecutive

#: The original's marker family (aruco 1.x ``FiducidalMarkers``): 5x5 bits, ids 0-1023.
DICTIONARY_ID: int = cv2.aruco.DICT_ARUCO_ORIGINAL
#: Marker side of the original launch file (``marker_size``), metres: the black square's side.
DEFAULT_MARKER_SIZE: float = 0.05
#: OpenCV marker axes -> aruco_ros marker axes (``R_ros = R_cv @ ROS_AXES``); see module doc.
ROS_AXES: np.ndarray = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
#: Two IPPE/LM candidate poses whose RMS reprojection errors are within this ratio are ambiguous
#: (``ArucoDetector.estimate_pose`` returns their midpoint). 1.5: the ambiguous near-frontal views
#: measured had ratios under 1.05; thresholds 1.2-2 gave identical results on a 15-45 cm grid of
#: tilts 0-60 deg and rolls 0-90 deg, while 3 averaged a wrong mirror pose into a 45 cm view.
AMBIGUITY_RATIO: float = 1.5
#: Cells across a DICT_ARUCO_ORIGINAL marker: 5 data bits plus a one-cell black border each side.
MARKER_CELLS: int = 7
#: Index of the next corner along the outline (TL -> TR -> BR -> BL -> TL).
_NEXT_CORNER: np.ndarray = np.array([1, 2, 3, 0])
#: Most line fits per marker in ``refine_corners_lines`` (more than one only for corners far off).
_MAX_LINE_PASSES: int = 4


def dictionary() -> cv2.aruco.Dictionary:
    """The ``DICT_ARUCO_ORIGINAL`` dictionary."""
    return cv2.aruco.getPredefinedDictionary(DICTIONARY_ID)


def _check_id(marker_id: int) -> int:
    if not 0 <= int(marker_id) < 1024:
        raise ValueError(f"ArUco original marker ids are 0-1023, got {marker_id}")
    return int(marker_id)


def marker_object_points(size: float) -> np.ndarray:
    """Marker corners (4,3) in the OpenCV marker frame, in detection order TL, TR, BR, BL."""
    h = size / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def marker_texture(marker_id: int, cell_px: int = 16, quiet_zone: int = 1) -> np.ndarray:
    """The printed marker as an RGB uint8 image: 7 x 7 cells plus ``quiet_zone`` white cells around.

    A marker of side ``size`` printed with this texture covers ``size * (7 + 2 q) / 7`` including
    its quiet zone (q = ``quiet_zone``). Row 0 is the marker's top.
    """
    if cell_px < 1 or quiet_zone < 0:
        raise ValueError("cell_px must be >= 1 and quiet_zone >= 0")
    side = MARKER_CELLS * cell_px
    img = cv2.aruco.generateImageMarker(dictionary(), _check_id(marker_id), side, borderBits=1)
    pad = quiet_zone * cell_px
    img = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
    return np.ascontiguousarray(np.repeat(img[:, :, None], 3, axis=2))


# detection --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MarkerDetection:
    """One detected marker: pixel corners and its pose in the camera (optical) frame."""

    marker_id: int
    corners: np.ndarray  # (4, 2) pixels: TL, TR, BR, BL
    T_camera_marker: np.ndarray  # (4, 4) OpenCV marker frame in the camera frame
    reprojection_error: float  # RMS, pixels

    @property
    def center(self) -> np.ndarray:
        """Pixel mean of the corners (aruco_ros ``center``)."""
        return self.corners.mean(axis=0)

    @property
    def pose_ros(self) -> np.ndarray:
        """(4, 4) marker pose in the camera frame with the aruco_ros axes (see module doc)."""
        T = self.T_camera_marker.copy()
        T[:3, :3] = T[:3, :3] @ ROS_AXES
        return T

    def ros_pose_in(self, T_reference_camera: np.ndarray | None = None) -> np.ndarray:
        """(4, 4) aruco_ros marker pose in the reference frame (``/base``) given TF ref <- camera."""
        if T_reference_camera is None:
            return self.pose_ros
        return np.asarray(T_reference_camera, dtype=np.float64) @ self.pose_ros


def refine_corners_lines(gray: np.ndarray, corners: np.ndarray, cells: int = MARKER_CELLS) -> np.ndarray:
    """Corners as intersections of lines fitted to the marker's four outer edges (sub-pixel).

    This is the aruco 1.x ``LINES`` refinement the original used, made sub-pixel: along each side,
    the dark-to-bright crossing of the grey profile across the edge is located by linear
    interpolation, a line is fitted through those crossings, and adjacent lines are intersected.
    Averaging along a whole side removes most of the staircase error of an aliased edge, which is
    what limits the tilt accuracy of corner-based PnP on near-frontal markers (measured in
    tests/vision and bench/vision.py).

    A corner may come in several pixels off: ``cornerSubPix`` slid one 7.4 px along a side of a
    marker seen 60 deg obliquely at 15 cm (2.4 deg pose error). The lines still find the edges
    from the rest of the sides; when they move a corner by more than a pixel, the fit is repeated
    from the moved corners (up to ``_MAX_LINE_PASSES`` fits) until it moves no corner by more than
    half a pixel (that view: 0.02 px from the truth after two fits; with noise and blur a 6 px
    error took three). Corners that do not settle, move by more than a cell, or whose fit fails
    keep their input value.
    """
    c = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    new = _line_corners(gray, c, cells)
    if new is None:
        return c
    step = np.linalg.norm(new - c, axis=1)
    if step.max() <= 1.0:
        return new
    # a corner far off: refit from the moved corners until the fit stops moving
    for _ in range(_MAX_LINE_PASSES - 1):
        again = _line_corners(gray, new, cells)
        if again is None:
            return np.where((np.linalg.norm(new - c, axis=1) <= 1.0)[:, None], new, c)
        step = np.linalg.norm(again - new, axis=1)
        new = again
        if step.max() <= 0.5:
            break
    cell = float(np.linalg.norm(c - c[_NEXT_CORNER], axis=1).mean()) / cells
    accept = (step <= 0.5) & (np.linalg.norm(new - c, axis=1) <= max(1.0, cell))
    return np.where(accept[:, None], new, c)


def _line_corners(gray: np.ndarray, c: np.ndarray, cells: int) -> np.ndarray | None:
    """One pass of ``refine_corners_lines`` from corners ``c`` (4, 2); None when a fit fails."""
    edges = c[_NEXT_CORNER] - c
    lengths = np.sqrt((edges * edges).sum(axis=1))
    if lengths.min() < 4:
        return None
    cell = float(lengths.mean()) / cells
    half = float(np.clip(0.4 * cell, 1.0, 4.0))
    # work on the marker's bounding box only (float conversion of the whole frame costs more)
    x0 = max(int(np.floor(c[:, 0].min() - half - 2)), 0)
    y0 = max(int(np.floor(c[:, 1].min() - half - 2)), 0)
    x1 = min(int(np.ceil(c[:, 0].max() + half + 3)), gray.shape[1])
    y1 = min(int(np.ceil(c[:, 1].max() + half + 3)), gray.shape[0])
    img = gray[y0:y1, x0:x1].astype(np.float32)
    offsets = np.arange(-half, half + 1e-9, 0.25)
    # sample points along all four sides at once (one remap, one vectorised crossing search)
    dirs = edges / lengths[:, None]
    outs = np.stack([dirs[:, 1], -dirs[:, 0]], axis=1)  # TL, TR, BR, BL run clockwise (y down)
    counts = np.maximum(np.ceil(lengths - 3.0 * half), 0).astype(np.intp)
    if counts.min() < 4:
        return None
    side = np.repeat(np.arange(4), counts)
    t = 1.5 * half + (np.arange(len(side)) - np.repeat(np.cumsum(counts) - counts, counts))
    base = c[side] + t[:, None] * dirs[side] - (x0, y0)
    normal = outs[side]
    # one x map and one y map (sample, offset): contiguous along the offsets, as remap wants them
    map_x = (base[:, :1] + normal[:, :1] * offsets).astype(np.float32)
    map_y = (base[:, 1:] + normal[:, 1:] * offsets).astype(np.float32)
    prof = cv2.remap(img, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    lo, hi = prof.min(axis=1), prof.max(axis=1)
    p = prof - ((lo + hi) / 2.0)[:, None]
    # dark (inside) to bright (outside) crossings; per sample, the one nearest the guess
    cross = (p[:, :-1] < 0) & (p[:, 1:] >= 0)
    dist = np.where(cross, np.abs(offsets[:-1])[None, :], np.inf)
    j = np.argmin(dist, axis=1)
    rows = np.arange(len(base))
    ok = np.isfinite(dist[rows, j]) & (hi - lo >= 20)
    j, rows = j[ok], rows[ok]
    p0, p1 = p[rows, j], p[rows, j + 1]
    off = offsets[j] + p0 / (p0 - p1) * (offsets[j + 1] - offsets[j])
    points = base[rows] + off[:, None] * normal[rows] + (x0, y0)
    fitted = fit_lines(points, side[rows], 4)
    if fitted is None:
        return None
    return intersect_consecutive(*fitted)


def _midpoint(Ta: np.ndarray, Tb: np.ndarray) -> np.ndarray:
    """Pose halfway between two poses: rotation at half the geodesic, mean translation."""
    w = cv2.Rodrigues(Ta[:3, :3].T @ Tb[:3, :3])[0]
    T = np.eye(4)
    T[:3, :3] = Ta[:3, :3] @ cv2.Rodrigues(0.5 * w)[0]
    T[:3, 3] = 0.5 * (Ta[:3, 3] + Tb[:3, 3])
    return T


def _transform(rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = np.asarray(tvec, dtype=np.float64).reshape(3)
    return T


class ArucoDetector:
    """Detect ``DICT_ARUCO_ORIGINAL`` markers and estimate their poses with ``SOLVEPNP_IPPE_SQUARE``.

    ``detect`` takes a BGR, RGB or mono uint8 image of the camera's size (colour order does not
    matter: detection runs on grey levels) and returns the markers sorted by id.
    """

    def __init__(self, camera: PinholeCamera, marker_size: float = DEFAULT_MARKER_SIZE) -> None:
        if not marker_size > 0:
            raise ValueError(f"marker_size must be positive, got {marker_size}")
        self.camera = camera
        self.marker_size = float(marker_size)
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.cornerRefinementWinSize = 4
        params.cornerRefinementMaxIterations = 50
        params.cornerRefinementMinAccuracy = 0.01
        # the original's minimum perimeter (aruco 1.x: 0.04 of the image size); OpenCV's 0.03 let a
        # 6-pixel square inside a far marker's own pattern decode as a second, bogus marker
        params.minMarkerPerimeterRate = 0.04
        # adaptive threshold windows 5 and 15 px at 640 px wide (OpenCV: 3, 13, 23), measured over
        # 15-60 cm, tilts 0-60 deg, in-plane 0-90 deg: the 3 px window read the quiet zone of a
        # marker 60 deg oblique at 35 cm as a false id 1023 and hid the real marker; the 23 px one
        # found nothing the others missed and cost a third of detectMarkers; a small window is
        # still needed to part a marker's border from a dark object touching it (occluded quiet
        # zone). Scaled with the image: 3 and 9 px on the robot's half-resolution camera, which
        # then finds the same far markers as OpenCV's windows (5 and 15 missed 2 of 96 more).
        lo = max(3, round(5 * camera.width / 640) | 1)
        hi = max(lo, round(15 * camera.width / 640) | 1)
        params.adaptiveThreshWinSizeMin = lo
        params.adaptiveThreshWinSizeMax = hi
        params.adaptiveThreshWinSizeStep = max(hi - lo, 1)
        self._detector = cv2.aruco.ArucoDetector(dictionary(), params)
        self._object_points = marker_object_points(self.marker_size)

    def detect_corners(self, image: np.ndarray) -> tuple[list[np.ndarray], list[int]]:
        """Raw detection: refined corner arrays (4, 2) and ids, in detection order."""
        gray = to_gray(image)
        corners, ids, _ = self._detector.detectMarkers(gray)
        if ids is None:
            return [], []
        refined = [refine_corners_lines(gray, c.reshape(4, 2)) for c in corners]
        return refined, [int(i) for i in ids.reshape(-1)]

    def estimate_pose(self, corners: np.ndarray) -> tuple[np.ndarray, float]:
        """Pose of a marker with the given (4, 2) corners: (T_camera_marker, RMS reprojection px).

        ``SOLVEPNP_IPPE_SQUARE`` gives the two candidate poses of a square; each is refined with
        Levenberg-Marquardt (``solvePnPRefineLM``) and the one that reprojects best is kept. The
        refinement matters on near-frontal markers: IPPE alone left 2-9 deg of tilt error at a
        0.08 px reprojection error where the refined pose is within 0.1-0.2 deg (measured on
        pybullet renders, tests/vision).

        When the two refined candidates are distinct poses that reproject almost equally well
        (RMS ratio under ``AMBIGUITY_RATIO``), the corners cannot tell the marker's tilt from its
        mirror tilt (the planar-pose ambiguity of a small near-frontal square), and the truth
        lies between them: the pose returned is then their midpoint (rotation halfway along the
        geodesic, mean translation), whose error is at most half their separation. Measured on
        the aliased pybullet render of a frontal marker at 45 deg in plane at 35 cm: candidates
        at 4.0 and 3.4 deg (RMS ratio 1.02), midpoint 0.3 deg.
        """
        img_pts = np.asarray(corners, dtype=np.float64).reshape(4, 1, 2)
        K, dist = self.camera.K, self.camera.dist_coeffs
        n, rvecs, tvecs, _ = cv2.solvePnPGeneric(
            self._object_points, img_pts, K, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE
        )
        if not n:
            raise ValueError("solvePnP failed on the marker corners")
        candidates: list[tuple[float, np.ndarray]] = []
        for rvec0, tvec0 in zip(rvecs, tvecs, strict=True):
            rvec, tvec = cv2.solvePnPRefineLM(
                self._object_points, img_pts, K, dist, rvec0.copy(), tvec0.copy()
            )
            if float(tvec.reshape(3)[2]) > 0:
                T = _transform(rvec, tvec)
                candidates.append((self._reprojection_rms(T, img_pts), T))
        if not candidates:
            raise ValueError("solvePnP put the marker behind the camera")
        candidates.sort(key=lambda c: c[0])
        err, best = candidates[0]
        if len(candidates) > 1:
            err2, other = candidates[1]
            separation = np.linalg.norm(cv2.Rodrigues(best[:3, :3].T @ other[:3, :3])[0])
            if err2 < AMBIGUITY_RATIO * err + 1e-9 and separation > 1e-4:
                best = _midpoint(best, other)
                err = self._reprojection_rms(best, img_pts)
        return best, err

    def _reprojection_rms(self, T: np.ndarray, img_pts: np.ndarray) -> float:
        rvec = cv2.Rodrigues(T[:3, :3])[0]
        cam = self.camera
        proj, _ = cv2.projectPoints(self._object_points, rvec, T[:3, 3], cam.K, cam.dist_coeffs)
        return float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img_pts.reshape(-1, 2)) ** 2, axis=1))))

    def detect(self, image: np.ndarray) -> list[MarkerDetection]:
        """Markers found in ``image`` with their camera-frame poses, sorted by id."""
        check_image_size(image, self.camera)
        found = []
        for corners, marker_id in zip(*self.detect_corners(image), strict=True):
            T, err = self.estimate_pose(corners)
            if T[2, 3] <= 0:
                continue
            found.append(MarkerDetection(marker_id, corners, T, err))
        return sorted(found, key=lambda d: d.marker_id)

    def draw(self, image: np.ndarray, detections: Sequence[MarkerDetection]) -> np.ndarray:
        """A copy of ``image`` (3-channel) with marker outlines, ids and axes, as aruco_ros ``result``."""
        out = to_color(image)
        if detections:
            cv2.aruco.drawDetectedMarkers(
                out,
                [d.corners.reshape(1, 4, 2).astype(np.float32) for d in detections],
                np.array([[d.marker_id] for d in detections], dtype=np.int32),
            )
            for d in detections:
                rvec = cv2.Rodrigues(d.T_camera_marker[:3, :3])[0]
                cv2.drawFrameAxes(
                    out,
                    self.camera.K,
                    self.camera.dist_coeffs,
                    rvec,
                    d.T_camera_marker[:3, 3],
                    self.marker_size / 2,
                )
        return out


def to_gray(image: np.ndarray) -> np.ndarray:
    """uint8 grey image from a mono, 3- or 4-channel uint8 image."""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        raise ValueError(f"expected a uint8 image, got {img.dtype}")
    if img.ndim == 2:
        return img
    if img.ndim == 3 and img.shape[2] == 3:
        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if img.ndim == 3 and img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY)
    raise ValueError(f"expected a mono, 3- or 4-channel image, got shape {img.shape}")


def to_color(image: np.ndarray) -> np.ndarray:
    """3-channel uint8 copy of a mono, 3- or 4-channel image (channel order kept)."""
    img = np.asarray(image)
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if img.shape[2] == 4:
        return np.ascontiguousarray(img[:, :, :3])
    return img.copy()


def check_image_size(image: np.ndarray, camera: PinholeCamera) -> None:
    """Raise ValueError if the image size differs from the camera model's."""
    h, w = np.asarray(image).shape[:2]
    if (w, h) != (camera.width, camera.height):
        raise ValueError(f"image is {w}x{h} but camera_info says {camera.width}x{camera.height}")


# pybullet markers ---------------------------------------------------------------------------------

_TEXTURE_DIR: str | None = None


def _texture_path(marker_id: int, cell_px: int, quiet_zone: int) -> str:
    global _TEXTURE_DIR
    if _TEXTURE_DIR is None:
        _TEXTURE_DIR = tempfile.mkdtemp(prefix="hrc_bridge_aruco_")
    path = os.path.join(_TEXTURE_DIR, f"aruco_{marker_id}_{cell_px}_{quiet_zone}.png")
    if not os.path.exists(path):
        # written under a temporary name and renamed, so concurrent users never read half a file
        tmp = f"{path}.{os.getpid()}.png"
        cv2.imwrite(tmp, marker_texture(marker_id, cell_px, quiet_zone)[:, :, ::-1])
        os.replace(tmp, path)
    return path


def load_marker_texture(client_id: int, marker_id: int, cell_px: int = 16, quiet_zone: int = 1) -> int:
    """pybullet texture id of ``marker_texture(marker_id, cell_px, quiet_zone)``."""
    import pybullet as pb

    tex = pb.loadTexture(_texture_path(_check_id(marker_id), cell_px, quiet_zone), physicsClientId=client_id)
    if tex < 0:
        raise RuntimeError(f"pybullet could not load the texture of marker {marker_id}")
    return tex


def marker_face_size(size: float = DEFAULT_MARKER_SIZE, quiet_zone: int = 1) -> float:
    """Side of the textured face (marker plus quiet zone) for a marker of side ``size``."""
    return size * (MARKER_CELLS + 2 * quiet_zone) / MARKER_CELLS


def marker_visual_shape(
    client_id: int,
    size: float = DEFAULT_MARKER_SIZE,
    quiet_zone: int = 1,
    thickness: float = 0.002,
    visual_frame_position: Sequence[float] = (0.0, 0.0, 0.0),
    visual_frame_orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
) -> int:
    """A pybullet visual shape: a slab whose top face (z = 0, normal +z) carries the whole texture.

    Texture u runs along +x and the texture's top row lies at +y, so the printed marker reads
    correctly seen from above with x right and y up. The sides and bottom sample the white quiet
    zone (``quiet_zone`` must be >= 1 for that) or the black border otherwise.
    """
    import pybullet as pb

    s = marker_face_size(size, quiet_zone) / 2.0
    t = float(thickness)
    # uv of a texel inside the quiet zone (or the black border): used for the sides and bottom
    edge_uv = [0.5 / (MARKER_CELLS + 2 * quiet_zone)] * 2
    verts: list[list[float]] = []
    uvs: list[list[float]] = []
    normals: list[list[float]] = []
    indices: list[int] = []

    def quad(corners: list[list[float]], normal: list[float], quad_uvs: list[list[float]]) -> None:
        base = len(verts)
        verts.extend(corners)
        uvs.extend(quad_uvs)
        normals.extend([normal] * 4)
        indices.extend([base, base + 1, base + 2, base, base + 2, base + 3])

    # top face, counter-clockwise seen from +z; pybullet's v = 0 is the texture's last row (GL
    # convention), so v = 1 at +y puts the marker's top row there
    top_uvs: list[list[float]] = [[0, 0], [1, 0], [1, 1], [0, 1]]
    quad([[-s, -s, 0.0], [s, -s, 0.0], [s, s, 0.0], [-s, s, 0.0]], [0, 0, 1], top_uvs)
    flat = [edge_uv] * 4
    quad([[-s, s, -t], [s, s, -t], [s, -s, -t], [-s, -s, -t]], [0, 0, -1], flat)
    quad([[s, -s, -t], [s, s, -t], [s, s, 0.0], [s, -s, 0.0]], [1, 0, 0], flat)
    quad([[-s, s, -t], [-s, -s, -t], [-s, -s, 0.0], [-s, s, 0.0]], [-1, 0, 0], flat)
    quad([[s, s, -t], [-s, s, -t], [-s, s, 0.0], [s, s, 0.0]], [0, 1, 0], flat)
    quad([[-s, -s, -t], [s, -s, -t], [s, -s, 0.0], [-s, -s, 0.0]], [0, -1, 0], flat)
    vs = pb.createVisualShape(
        pb.GEOM_MESH,
        vertices=verts,
        indices=indices,
        uvs=uvs,
        normals=normals,
        rgbaColor=[1, 1, 1, 1],
        specularColor=[0, 0, 0],
        visualFramePosition=list(visual_frame_position),
        visualFrameOrientation=list(visual_frame_orientation),
        physicsClientId=client_id,
    )
    if vs < 0:
        raise RuntimeError("pybullet could not create the marker visual shape")
    return vs


def apply_marker_texture(
    client_id: int, body_id: int, link_index: int, marker_id: int, quiet_zone: int = 1
) -> int:
    """Put marker ``marker_id``'s texture on a link made with ``marker_visual_shape``; texture id."""
    import pybullet as pb

    tex = load_marker_texture(client_id, marker_id, quiet_zone=quiet_zone)
    pb.changeVisualShape(
        body_id,
        link_index,
        textureUniqueId=tex,
        rgbaColor=[1, 1, 1, 1],
        specularColor=[0, 0, 0],
        physicsClientId=client_id,
    )
    return tex


def marker_square_hull(thickness: float = 0.002, size: float = DEFAULT_MARKER_SIZE) -> np.ndarray:
    """Corners (8, 3) of the black square of a ``create_marker_body`` slab, in the body's frame
    (face at z = 0, slab below): where an integrating camera model samples finer
    (``camera.render_sensor``); the white quiet zone around it is uniform."""
    return box_corners([size / 2, size / 2, thickness / 2], [0.0, 0.0, -thickness / 2])


def create_marker_body(
    client_id: int,
    marker_id: int,
    position: Sequence[float] = (0.0, 0.0, 0.0),
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    size: float = DEFAULT_MARKER_SIZE,
    quiet_zone: int = 1,
    thickness: float = 0.002,
    mass: float = 0.0,
    collision: bool = False,
) -> int:
    """A textured marker body whose base frame is the OpenCV marker frame; returns the body id.

    ``position``/``orientation`` (xyzw) place the marker centre and axes in the world. With
    ``collision`` the slab also gets a matching box collision shape.
    """
    import pybullet as pb

    vs = marker_visual_shape(client_id, size, quiet_zone, thickness)
    cs = -1
    if collision:
        s = marker_face_size(size, quiet_zone) / 2.0
        cs = pb.createCollisionShape(
            pb.GEOM_BOX,
            halfExtents=[s, s, thickness / 2.0],
            collisionFramePosition=[0, 0, -thickness / 2.0],
            physicsClientId=client_id,
        )
    body = pb.createMultiBody(
        baseMass=mass,
        baseCollisionShapeIndex=cs,
        baseVisualShapeIndex=vs,
        basePosition=list(position),
        baseOrientation=list(orientation),
        physicsClientId=client_id,
    )
    apply_marker_texture(client_id, body, -1, marker_id, quiet_zone)
    return body
