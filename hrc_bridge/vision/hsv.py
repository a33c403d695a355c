"""HSV colour-object detection with a single-view pose from the object's known size.

The original's ``CartesianEstimatorHSV`` (its C++ HSV detector), per object in alphabetical
order of name:

1. BGR -> HSV (OpenCV, H in [0, 180]); ``inRange`` with inclusive bounds; if H.min > H.max the hue
   wraps through red: [0, H.max] U [H.min, 180].
2. 3x3 morphology, one iteration per call: erode x2, dilate x4, erode x2.
3. ``findContours`` (RETR_TREE; CHAIN_APPROX_NONE here, SIMPLE in the original: same contours);
   keep contours with int(area) > area_threshold.
4. None left: the object is not there. Otherwise merge the points of all kept contours.
5. Pose: ``solvePnP`` (ITERATIVE, Levenberg-Marquardt) of 4 image corners against the object
   points (-W/2,-H/2,0), (-W/2,+H/2,0), (+W/2,+H/2,0), (+W/2,-H/2,0), W = long side, H = short side.
6. Published orientation ``R = Rodrigues(rvec) @ M``, M = [[0,-1,0],[-1,0,0],[0,0,-1]]; position =
   the centre of the detected face; composed with TF reference <- camera.

Differences from the original, by measurement (tests/vision, bench/vision.py):

- **Corners** (``corner_method="polygon"``, the default): the original takes ``minAreaRect``
  corners, which forces an image-plane rectangle and loses the perspective (a larger plane-normal
  error than polygon corners). We start from the ``minAreaRect`` box
  (always the right topology, even for thin objects, where ``approxPolyDP`` picked wrong corners
  3-6 px off) and replace each side by a line fitted to the blob's outer boundary pixels near it
  (``refine_quad``; shifted half a pixel outwards: mask contours run through the centres of the
  boundary pixels). Measured on pybullet renders up to 35 cm and 40 deg of tilt: position error
  max 2.6 mm against 19 mm with minAreaRect corners, plane normal max 5 deg against 77 deg.
  ``corner_method="rect"`` keeps the original's corners.
- **PnP start**: the original's ITERATIVE solution plus IPPE's two planar candidates; the best
  reprojection is refined by Levenberg-Marquardt (``HSVDetector._solve_pnp``).
- **Rectangle swap** (a bug, fixed): the original swaps width and height when height > width
  without changing the angle, which rotates the fitted rectangle 90 deg off the blob, so the yaw of a
  non-square object was 90 deg wrong for half of the orientations. We order the corners so the
  object's long side lies along the blob's long side (clockwise on screen, first side a short one,
  object x towards the image right), as the original intended; the position is unaffected.
- ``corners``/``center`` of the published Marker: the 4 corners used for the pose (in object-point
  order) and the ``minAreaRect`` centre.

Objects database (``~objects_db``, the original launch file's format)::

    screwdriver:  {id: 1, size: [0.099, 0.030], HSV: {H: [160, 10], S: [70, 166], V: [10, 66]}}

Simulation side (the robot room colours its objects with these): ``RENDER_HSV`` is the colour we
render each default object's top face with; ``object_rgba`` turns it into the pybullet
``rgbaColor`` that renders as exactly that HSV under ``camera.DEFAULT_LIGHT`` (TinyRenderer shades
``albedo * (ambient + diffuse * max(0, n.l))``, no specular). All three of the original's ranges
can be met, with the top face inside the range and the vertical sides (15 % as bright under the
ceiling light) below its V minimum, so that only the top face segments, as the size-based pose
assumes: red handle H 175 S 118 V 55 (sides V 8 < 10), blue box H 115 S 168 V 120 (sides 18 < 70),
green box H 60 S 163 V 58 (sides 9 < 20). The blue and green ranges overlap (H 80-100, V 70-96),
so the render colours sit outside the overlap. Measured: with the sides inside the range the
position error at a 20-40 deg view tilt was 10-80 mm; without, under 10 mm (bench/vision.py).
``create_object_body`` makes the box bodies.

Open boxes: give them walls of 10 mm or more, or render them closed. The rims of 4-5 mm walls are
2-6 px wide at 25-50 cm, and the original's erode x2 wipes them; the lit floor inside, 5-7 cm lower
and partly hidden by the walls, is then taken for the top face. Measured (bench/vision.py, "screws_box
open"): 5 mm walls, max error 6-8 mm at 15-25 cm but 80-110 mm at 35-60 cm; 10 mm walls, under
1.5 mm up to 45 cm. The robot's 4 mm-walled boxes seen from the right pool pose (51 cm) came out
115 mm too deep. A lid of the box colour in the render scene (the camera's view only) works too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from hrc_bridge.vision.camera import DEFAULT_LIGHT, PinholeCamera
from hrc_bridge.vision.geometry import fit_lines, intersect_consecutive

#: The original's post-rotation of the PnP orientation (``object2Tf``); its own transpose.
ORIGINAL_AXES: np.ndarray = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

#: ``hsv_detector/objects_db`` of the original ``modular_furniture.launch``.
DEFAULT_OBJECTS_DB: dict[str, dict[str, Any]] = {
    "screwdriver": {"id": 1, "size": [0.099, 0.030], "HSV": {"H": [160, 10], "S": [70, 166], "V": [10, 66]}},
    "screws_box": {"id": 2, "size": [0.111, 0.111], "HSV": {"H": [80, 130], "S": [120, 216], "V": [70, 146]}},
    "brackets_box": {"id": 3, "size": [0.111, 0.111], "HSV": {"H": [30, 100], "S": [80, 246], "V": [20, 96]}},
}

#: OpenCV HSV of the top face of each default object as we render it (see module doc).
RENDER_HSV: dict[str, tuple[int, int, int]] = {
    "screwdriver": (175, 118, 55),
    "screws_box": (115, 168, 120),
    "brackets_box": (60, 163, 58),
}

#: Default heights of the simulated objects (m): a 3 cm handle, 5 cm boxes.
DEFAULT_HEIGHTS: dict[str, float] = {"screwdriver": 0.03, "screws_box": 0.05, "brackets_box": 0.05}

_KERNEL = np.ones((3, 3), np.uint8)
#: Pixels beyond which the filter's result cannot differ from 0 around an in-range blob, with
#: a margin: dilate x4 reaches 4 px, the erosions after it look 2 px further.
_FILTER_REACH = 8


def _filter(mask: np.ndarray) -> np.ndarray:
    """The original's 3x3 morphology, one iteration per call: erode x2, dilate x4, erode x2."""
    mask = cv2.erode(mask, _KERNEL, iterations=2)
    mask = cv2.dilate(mask, _KERNEL, iterations=4)
    return cv2.erode(mask, _KERNEL, iterations=2)


@dataclass(frozen=True)
class HSVRange:
    """Inclusive OpenCV HSV bounds; ``h[0] > h[1]`` wraps the hue through 180 (red)."""

    h: tuple[int, int]
    s: tuple[int, int]
    v: tuple[int, int]

    def __post_init__(self) -> None:
        for name, (lo, hi), top in (("H", self.h, 180), ("S", self.s, 255), ("V", self.v, 255)):
            if not (0 <= lo <= top and 0 <= hi <= top):
                raise ValueError(f"{name} range [{lo}, {hi}] is outside [0, {top}]")
            if name != "H" and lo > hi:
                raise ValueError(f"{name} range [{lo}, {hi}] is empty (min > max)")

    @property
    def wraps(self) -> bool:
        """True when the hue range goes through 180/0."""
        return self.h[0] > self.h[1]

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        """uint8 0/255 mask of the pixels of an HSV image inside the range."""
        if not self.wraps:
            return cv2.inRange(hsv, (self.h[0], self.s[0], self.v[0]), (self.h[1], self.s[1], self.v[1]))
        low = cv2.inRange(hsv, (0, self.s[0], self.v[0]), (self.h[1], self.s[1], self.v[1]))
        high = cv2.inRange(hsv, (self.h[0], self.s[0], self.v[0]), (180, self.s[1], self.v[1]))
        return cv2.bitwise_or(low, high)

    def contains(self, h: float, s: float, v: float) -> bool:
        """Whether one HSV value is inside the range."""
        in_h = (self.h[0] <= h or h <= self.h[1]) if self.wraps else self.h[0] <= h <= self.h[1]
        return bool(in_h and self.s[0] <= s <= self.s[1] and self.v[0] <= v <= self.v[1])


@dataclass(frozen=True)
class ObjectSpec:
    """One ``objects_db`` entry: name, id, size (long x short side, m) and colour range."""

    name: str
    object_id: int
    width: float  # long side
    height: float  # short side
    hsv: HSVRange

    @property
    def object_points(self) -> np.ndarray:
        """(4, 3) corners in the object frame, in the original's order."""
        w, h = self.width / 2.0, self.height / 2.0
        return np.array([[-w, -h, 0.0], [-w, h, 0.0], [w, h, 0.0], [w, -h, 0.0]])


def _pair(value: Any, what: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ValueError(f"{what} must be a list of 2 numbers, got {value!r}")
    try:
        return float(value[0]), float(value[1])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{what} must be a list of 2 numbers, got {value!r}") from exc


def _int_pair(value: Any, what: str) -> tuple[int, int]:
    lo, hi = _pair(value, what)
    if lo != int(lo) or hi != int(hi):
        raise ValueError(f"{what} must be integers, got {value!r}")
    return int(lo), int(hi)


def parse_object(name: str, entry: Any) -> ObjectSpec:
    """One ``objects_db`` entry -> ObjectSpec; ValueError naming the object and the problem."""
    try:
        if not isinstance(entry, Mapping):
            raise ValueError(f"entry must be a dict, got {type(entry).__name__}")
        missing = [k for k in ("id", "size", "HSV") if k not in entry]
        if missing:
            raise ValueError(f"missing {', '.join(missing)}")
        object_id = entry["id"]
        if isinstance(object_id, bool) or not isinstance(object_id, int) or not 0 <= object_id <= 2**32 - 1:
            raise ValueError(f"id must be a non-negative integer, got {object_id!r}")
        a, b = _pair(entry["size"], "size")
        if not (a > 0 and b > 0 and math.isfinite(a) and math.isfinite(b)):
            raise ValueError(f"size must be positive, got {entry['size']!r}")
        hsv = entry["HSV"]
        if not isinstance(hsv, Mapping) or any(k not in hsv for k in "HSV"):
            raise ValueError(f"HSV must be a dict with H, S and V ranges, got {hsv!r}")
        rng = HSVRange(_int_pair(hsv["H"], "H"), _int_pair(hsv["S"], "S"), _int_pair(hsv["V"], "V"))
    except ValueError as exc:
        raise ValueError(f"objects_db entry '{name}': {exc}") from exc
    return ObjectSpec(str(name), int(object_id), max(a, b), min(a, b), rng)


def parse_objects_db(db: Any) -> tuple[list[ObjectSpec], list[str]]:
    """Parse an ``objects_db`` dict: (valid objects sorted by name, one warning per bad entry)."""
    if not isinstance(db, Mapping):
        return [], [f"objects_db must be a dict of objects, got {type(db).__name__}"]
    specs, warnings = [], []
    for name in sorted(db, key=str):
        try:
            specs.append(parse_object(name, db[name]))
        except ValueError as exc:
            warnings.append(str(exc))
    return specs, warnings


def default_objects() -> list[ObjectSpec]:
    """The original launch file's three objects."""
    return parse_objects_db(DEFAULT_OBJECTS_DB)[0]


# detection ----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectDetection:
    """One object found: the image corners used for its pose, and that pose."""

    name: str
    object_id: int
    center: np.ndarray  # (2,) minAreaRect centre, px
    corners: np.ndarray  # (4, 2) px, in ObjectSpec.object_points order
    T_camera_object: np.ndarray  # (4, 4) PnP object frame (x long side, z towards the camera)
    area: float  # px, of the kept contours
    method: str  # "polygon" or "rect"
    rect: tuple[tuple[float, float], tuple[float, float], float] = field(repr=False)

    @property
    def pose_original(self) -> np.ndarray:
        """(4, 4) pose in the camera frame with the original's axes (R @ ORIGINAL_AXES)."""
        T = self.T_camera_object.copy()
        T[:3, :3] = T[:3, :3] @ ORIGINAL_AXES
        return T

    def pose_in(self, T_reference_camera: np.ndarray | None = None) -> np.ndarray:
        """(4, 4) published pose (original axes) in the reference frame given TF ref <- camera."""
        if T_reference_camera is None:
            return self.pose_original
        return np.asarray(T_reference_camera, dtype=np.float64) @ self.pose_original


def _clockwise(quad: np.ndarray) -> np.ndarray:
    x, y = quad[:, 0], quad[:, 1]
    signed = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return quad if signed > 0 else quad[::-1].copy()


def order_corners(quad: np.ndarray) -> np.ndarray:
    """Order 4 image corners like the object points: clockwise on screen, a short side first.

    Of the two orders left (180 deg apart), the one whose object x axis (corner 1 -> corner 2)
    points most towards the image right is taken, as ``boxPoints`` does for an upright rectangle.
    """
    q = _clockwise(np.asarray(quad, dtype=np.float64).reshape(4, 2))
    sides = np.linalg.norm(np.roll(q, -1, axis=0) - q, axis=1)
    start = 0 if sides[0] + sides[2] <= sides[1] + sides[3] else 1
    if abs((sides[0] + sides[2]) - (sides[1] + sides[3])) < 0.02 * sides.sum():
        # a square: any side may come first; pick the start whose x axis points most to the right
        starts = [0, 1, 2, 3]
    else:
        starts = [start, start + 2]
    best = max(starts, key=lambda k: (q[(k + 2) % 4] - q[(k + 1) % 4])[0])
    return np.roll(q, -best, axis=0)


def refine_quad(boundary: np.ndarray, quad: np.ndarray) -> np.ndarray | None:
    """Corners of the blob from lines fitted to its boundary pixels near each side of ``quad``.

    ``quad`` (4, 2) is a first guess (the ``minAreaRect`` box: always the right topology, even for
    thin objects). Each boundary point is assigned to its nearest side; the points in the middle
    70 % of a side, within a band of a fifth of the short side, get a total-least-squares line,
    pushed half a pixel outwards (contours run through the centres of the boundary pixels); adjacent
    lines are intersected. None when a side has too few points or the result is not a convex quad
    near the guess.
    """
    q = _clockwise(np.asarray(quad, dtype=np.float64).reshape(4, 2))
    pts = np.asarray(boundary, dtype=np.float64).reshape(-1, 2)
    edges = np.roll(q, -1, axis=0) - q
    sides = np.linalg.norm(edges, axis=1)
    short = float(sides.min())
    if short < 4:
        return None
    band = max(2.0, 0.2 * short)
    dirs = edges / sides[:, None]
    outs = np.stack([dirs[:, 1], -dirs[:, 0]], axis=1)  # clockwise on screen (y down)
    dists = pts @ outs.T - np.sum(q * outs, axis=1)  # (N, 4) signed distance to each side line
    alongs = pts @ dirs.T - np.sum(q * dirs, axis=1)
    nearest = np.argmin(np.abs(dists), axis=1)
    idx = np.arange(len(pts))
    d_near, a_near = dists[idx, nearest], alongs[idx, nearest]
    sel = (np.abs(d_near) < band) & (a_near > 0.15 * sides[nearest]) & (a_near < 0.85 * sides[nearest])
    fitted = fit_lines(pts[sel], nearest[sel], 4, min_points=5, outlier_px=1.0, passes=3)
    if fitted is None:
        return None
    means, directions = fitted
    # orient each line like its side, then push it half a pixel outwards
    directions = directions * np.sign(np.sum(directions * dirs, axis=1))[:, None]
    outward = np.stack([directions[:, 1], -directions[:, 0]], axis=1)
    out = intersect_consecutive(means + 0.5 * outward, directions)
    if out is None:
        return None
    if np.max(np.linalg.norm(out - q, axis=1)) > 0.35 * short + 2.0:
        return None
    if not cv2.isContourConvex(out.astype(np.float32).reshape(-1, 1, 2)):
        return None
    return out


class HSVDetector:
    """The original's HSV object detector with an improved corner estimate (see module doc).

    ``detect`` takes a BGR uint8 image of the camera's size. ``last_mask`` holds the union of the
    filtered masks of the last call (the original's ``image_result_thres``).
    """

    def __init__(
        self,
        camera: PinholeCamera,
        objects: Sequence[ObjectSpec] | None = None,
        area_threshold: int = 50,
        corner_method: str = "polygon",
    ) -> None:
        if corner_method not in ("polygon", "rect"):
            raise ValueError(f"corner_method must be 'polygon' or 'rect', got {corner_method!r}")
        self.camera = camera
        self.objects = sorted(default_objects() if objects is None else objects, key=lambda o: o.name)
        self.area_threshold = int(area_threshold)
        self.corner_method = corner_method
        self.last_mask: np.ndarray | None = None

    def segment(self, hsv: np.ndarray, spec: ObjectSpec) -> np.ndarray:
        """Filtered mask of one object: threshold, then erode x2, dilate x4, erode x2."""
        return _filter(spec.hsv.mask(hsv))

    def detect(self, bgr: np.ndarray) -> list[ObjectDetection]:
        """Objects found in a BGR image, in alphabetical order of name."""
        img = np.asarray(bgr)
        if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
            raise ValueError(f"expected a BGR uint8 image (H, W, 3), got {img.dtype} {img.shape}")
        h, w = img.shape[:2]
        if (w, h) != (self.camera.width, self.camera.height):
            raise ValueError(
                f"image is {w}x{h} but camera_info says {self.camera.width}x{self.camera.height}"
            )
        hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
        union = np.zeros((h, w), np.uint8)
        found = []
        for spec in self.objects:
            raw = spec.hsv.mask(hsv)
            # filter and trace only the box around the in-range pixels: the filter cannot reach
            # beyond _FILTER_REACH of them, so the result is the full-frame one (0.1-0.3 ms less
            # per object on a 640x400 frame, bench/vision.py)
            bx, by, bw, bh = cv2.boundingRect(raw)
            if bw == 0:
                continue
            x0, y0 = max(bx - _FILTER_REACH, 0), max(by - _FILTER_REACH, 0)
            x1, y1 = min(bx + bw + _FILTER_REACH, w), min(by + bh + _FILTER_REACH, h)
            mask = _filter(raw[y0:y1, x0:x1])
            # CHAIN_APPROX_NONE instead of the original's SIMPLE: the same contours, areas and
            # rectangle, plus every boundary pixel for the side-line fits
            contours, hierarchy = cv2.findContours(
                mask, cv2.RETR_TREE, cv2.CHAIN_APPROX_NONE, offset=(x0, y0)
            )
            keep = [i for i, c in enumerate(contours) if int(cv2.contourArea(c)) > self.area_threshold]
            kept = [contours[i] for i in keep]
            # outer boundaries (no parent) only for the side-line fits: the rim of a hole (an open
            # box's dark inner wall) would pull the lines inwards
            outer = [contours[i] for i in keep if hierarchy[0][i][3] < 0] or kept
            if not kept:
                continue
            cv2.drawContours(union, kept, -1, 255, cv2.FILLED)
            det = self._estimate(spec, kept, outer)
            if det is not None:
                found.append(det)
        self.last_mask = union
        return found

    def _estimate(
        self, spec: ObjectSpec, contours: list[np.ndarray], outer: list[np.ndarray]
    ) -> ObjectDetection | None:
        points = np.vstack([c.reshape(-1, 2) for c in contours])
        rect = cv2.minAreaRect(points.astype(np.float32))
        corners = None
        method = "rect"
        if self.corner_method == "polygon":
            corners = refine_quad(np.vstack([c.reshape(-1, 2) for c in outer]), cv2.boxPoints(rect))
            if corners is not None:
                method = "polygon"
        if corners is None:
            corners = cv2.boxPoints(rect).astype(np.float64)
        corners = order_corners(corners)
        T = self._solve_pnp(spec, corners)
        if T is None:
            return None
        area = float(sum(cv2.contourArea(c) for c in contours))
        rect_t = (
            (float(rect[0][0]), float(rect[0][1])),
            (float(rect[1][0]), float(rect[1][1])),
            float(rect[2]),
        )
        return ObjectDetection(
            spec.name, spec.object_id, np.array(rect_t[0]), corners, T, area, method, rect_t
        )

    def _solve_pnp(self, spec: ObjectSpec, corners: np.ndarray) -> np.ndarray | None:
        """Levenberg-Marquardt PnP: the original's ITERATIVE solution and IPPE's two planar
        candidates; the one that reprojects best is refined with ``solvePnPRefineLM`` (ITERATIVE
        is LM-refined already). ITERATIVE alone fell into a wrong local minimum on thin objects
        seen obliquely (79 deg off at 0.6 m, 40 deg tilt, where the IPPE start gives 2 deg).
        Refining only the best start instead of all three gave the same poses on the bench views
        (line corners; within 0.05 mm and 0.05 deg with minAreaRect corners) with two LM runs
        less per object."""
        obj, img = spec.object_points, corners.reshape(4, 1, 2)
        K, dist = self.camera.K, self.camera.dist_coeffs
        starts = []
        ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
        if ok:
            starts.append((rvec, tvec))
        n, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj, img, K, dist, flags=cv2.SOLVEPNP_IPPE)
        starts.extend(zip(rvecs[:n], tvecs[:n], strict=True))

        def error(rvec: np.ndarray, tvec: np.ndarray) -> float:
            if not (np.all(np.isfinite(tvec)) and float(tvec.reshape(3)[2]) > 0):
                return math.inf
            proj, _ = cv2.projectPoints(obj, rvec, tvec, K, dist)
            return float(np.sum((proj.reshape(4, 2) - corners) ** 2))

        scored = [(error(r, t), r, t) for r, t in starts]
        scored = [s for s in scored if math.isfinite(s[0])]
        if not scored:
            return None
        err0, rvec0, tvec0 = min(scored, key=lambda s: s[0])
        rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec0.copy(), tvec0.copy())
        if not error(rvec, tvec) <= err0:
            rvec, tvec = rvec0, tvec0
        T = np.eye(4)
        T[:3, :3] = cv2.Rodrigues(rvec)[0]
        T[:3, 3] = np.asarray(tvec).reshape(3)
        return T

    def draw(self, bgr: np.ndarray, detections: Sequence[ObjectDetection]) -> np.ndarray:
        """Copy of the image with each object's box, name and 3-D axes (``image_result``)."""
        out = np.asarray(bgr).copy()
        for det in detections:
            cv2.polylines(out, [np.round(det.corners).astype(np.int32)], True, (0, 255, 255), 1, cv2.LINE_AA)
            org = (int(det.center[0]) + 5, int(det.center[1]) - 5)
            cv2.putText(out, det.name, org, cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
            spec = next((o for o in self.objects if o.name == det.name), None)
            length = spec.height / 2 if spec else 0.02
            rvec = cv2.Rodrigues(det.T_camera_object[:3, :3])[0]
            cv2.drawFrameAxes(
                out, self.camera.K, self.camera.dist_coeffs, rvec, det.T_camera_object[:3, 3], length
            )
        return out


# simulation colours ---------------------------------------------------------------------------------


def shading_factor(
    normal: Sequence[float] = (0.0, 0.0, 1.0), light: Mapping[str, Any] | None = None
) -> float:
    """TinyRenderer's brightness factor of a face with this world normal (no specular)."""
    settings = dict(DEFAULT_LIGHT)
    if light:
        settings.update(light)
    ldir = np.asarray(settings["lightDirection"], dtype=np.float64)
    n = np.asarray(normal, dtype=np.float64)
    cos = max(0.0, float(ldir @ n) / (np.linalg.norm(ldir) * np.linalg.norm(n)))
    return float(settings["lightAmbientCoeff"]) + float(settings["lightDiffuseCoeff"]) * cos


def hsv_to_rgb(hsv: Sequence[int]) -> tuple[int, int, int]:
    """One OpenCV HSV value -> RGB 0-255."""
    px = np.array([[hsv]], dtype=np.uint8)
    r, g, b = cv2.cvtColor(px, cv2.COLOR_HSV2RGB)[0, 0]
    return int(r), int(g), int(b)


def target_hsv(spec: ObjectSpec) -> tuple[int, int, int]:
    """The HSV we render an object with: ``RENDER_HSV`` for the defaults, else the range's middle."""
    if spec.name in RENDER_HSV and spec.hsv == parse_object(spec.name, DEFAULT_OBJECTS_DB[spec.name]).hsv:
        return RENDER_HSV[spec.name]
    lo, hi = spec.hsv.h
    h = ((lo + hi + 180) / 2) % 180 if spec.hsv.wraps else (lo + hi) / 2
    return round(h), round(sum(spec.hsv.s) / 2), round(sum(spec.hsv.v) / 2)


def object_rgba(
    spec: ObjectSpec | str,
    normal: Sequence[float] = (0.0, 0.0, 1.0),
    light: Mapping[str, Any] | None = None,
) -> list[float]:
    """pybullet ``rgbaColor`` that renders a face with this normal at ``target_hsv(spec)``."""
    obj = _spec(spec)
    rgb = np.array(hsv_to_rgb(target_hsv(obj)), dtype=np.float64)
    albedo = np.clip(rgb / (255.0 * shading_factor(normal, light)), 0.0, 1.0)
    return [float(albedo[0]), float(albedo[1]), float(albedo[2]), 1.0]


def _spec(spec: ObjectSpec | str) -> ObjectSpec:
    if isinstance(spec, ObjectSpec):
        return spec
    if spec not in DEFAULT_OBJECTS_DB:
        raise ValueError(f"unknown object {spec!r}; known: {', '.join(sorted(DEFAULT_OBJECTS_DB))}")
    return parse_object(spec, DEFAULT_OBJECTS_DB[spec])


def apply_object_color(client_id: int, body_id: int, spec: ObjectSpec | str, link_index: int = -1) -> None:
    """Colour a pybullet link so that its upward faces segment as ``spec`` (specular off)."""
    import pybullet as pb

    pb.changeVisualShape(
        body_id, link_index, rgbaColor=object_rgba(spec), specularColor=[0, 0, 0], physicsClientId=client_id
    )


def create_object_body(
    client_id: int,
    spec: ObjectSpec | str,
    position: Sequence[float] = (0.0, 0.0, 0.0),
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    height: float | None = None,
    mass: float = 0.0,
    collision: bool = True,
) -> int:
    """A coloured box W x H x height (x along the long side), base frame at the box centre.

    The detector's pose is that of the top face: ``position + R @ (0, 0, height / 2)``.
    """
    import pybullet as pb

    obj = _spec(spec)
    h = DEFAULT_HEIGHTS.get(obj.name, 0.03) if height is None else float(height)
    half = [obj.width / 2.0, obj.height / 2.0, h / 2.0]
    vs = pb.createVisualShape(
        pb.GEOM_BOX,
        halfExtents=half,
        rgbaColor=object_rgba(obj),
        specularColor=[0, 0, 0],
        physicsClientId=client_id,
    )
    cs = (
        pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=client_id) if collision else -1
    )
    return pb.createMultiBody(
        baseMass=mass,
        baseCollisionShapeIndex=cs,
        baseVisualShapeIndex=vs,
        basePosition=list(position),
        baseOrientation=list(orientation),
        physicsClientId=client_id,
    )
