"""In-process perception for the pick-ups: the vision library run on the rendered hand-camera image.

The original's C++ arm controllers read detections from ``/markers/<arm>`` (ArUco on the left, HSV
on the right). Over the transport that round trip (render, publish a 768 kB image, detect in another
process, publish back) would cost wall time on every 10 Hz servoing update, so the action provider
calls the same detectors in-process on the same rendered image: ArUco
(``hrc_bridge.vision.aruco.ArucoDetector``) on the left, HSV (``hrc_bridge.vision.hsv.HSVDetector``,
the original's ``objects_db`` and ``area_threshold`` 250) on the right, poses composed with the
camera's pose in ``/base`` exactly as the detector nodes do. The detector *nodes* still run as
separate processes on the original topics (fed by the camera topics, which are rendered while
subscribed) for recording, display and other clients.

``PerceptionClient`` keeps the original ``PerceptionClientImpl`` semantics: a non-empty result
replaces the list of visible ids, an empty one does not clear it but marks the perception alive,
and the selected object's last seen position is kept. The wait functions poll at 10 Hz and give up
after 30 polls (about 2.9 s each).
"""

from __future__ import annotations

from collections.abc import Generator

import cv2
import numpy as np

from hrc_bridge.baxter.world import DT, World
from hrc_bridge.vision import aruco, hsv
from hrc_bridge.vision.camera import PinholeCamera

POLL_PERIOD = 0.1  # s: the wait functions' 10 Hz
OBJ_NOT_FOUND_NUM_ATTEMPTS = 30
HSV_AREA_THRESHOLD = 250


def _touches_border(corners: np.ndarray, camera: PinholeCamera, margin: float = 2.0) -> bool:
    pts = np.asarray(corners, dtype=float)
    return bool(
        (pts[:, 0] < margin).any()
        or (pts[:, 1] < margin).any()
        or (pts[:, 0] > camera.width - 1 - margin).any()
        or (pts[:, 1] > camera.height - 1 - margin).any()
    )


class PerceptionClient:
    """Detections of one arm's objects from its hand camera, with the original's wait semantics."""

    def __init__(self, world: World, arm: str) -> None:
        self.world = world
        self.arm = arm
        full = world.cameras[arm]
        # the servoing camera: the same camera at half resolution (a quarter of the rendering cost)
        half = PinholeCamera(
            full.width // 2,
            full.height // 2,
            full.fx / 2,
            full.fy / 2,
            (full.cx + 0.5) / 2 - 0.5,
            (full.cy + 0.5) / 2 - 0.5,
            full.frame_id,
        )
        self.cameras = (half, full)
        # per resolution (half, full): ArUco on the left arm, HSV on the right
        self._aruco: list[aruco.ArucoDetector] = []
        self._hsv: list[hsv.HSVDetector] = []
        if arm == "left":
            self._aruco = [aruco.ArucoDetector(c, aruco.DEFAULT_MARKER_SIZE) for c in self.cameras]
        else:
            # the area threshold is in pixels of the full image
            self._hsv = [
                hsv.HSVDetector(half, area_threshold=HSV_AREA_THRESHOLD // 4),
                hsv.HSVDetector(full, area_threshold=HSV_AREA_THRESHOLD),
            ]
        self.hidden: set[int] = set()  # fault injection: ids the camera "does not see"
        self.reset()

    def reset(self) -> None:
        """Forget everything (the start of an action)."""
        self.alive = False
        self.visible: list[int] = []
        self.positions: dict[int, np.ndarray] = {}
        self.polls = 0

    def detect(self, full: bool = False) -> dict[int, np.ndarray]:
        """Render and detect at half (default) or full resolution: object id -> position in /base."""
        camera = self.cameras[int(full)]
        T = self.world.camera_pose(self.arm)
        image = self.world.camera_image(self.arm, camera)
        found: dict[int, np.ndarray] = {}
        if self.arm == "left":
            for det in self._aruco[int(full)].detect(image):
                found[det.marker_id] = det.ros_pose_in(T)[:3, 3]
        else:
            for obj in self._hsv[int(full)].detect(cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
                # an object cut by the image border gives a biased centre: keep the last estimate
                # (close to the object, the offset hand camera sees only part of it)
                if _touches_border(obj.corners, camera):
                    continue
                found[obj.object_id] = obj.pose_in(T)[:3, 3]
        return {oid: pos for oid, pos in found.items() if oid not in self.hidden}

    def poll(self, wanted: int | None = None, fallback: bool = True) -> dict[int, np.ndarray]:
        """One perception update, applied with the original client's semantics.

        Detection runs on the half-resolution image; if that misses ``wanted`` (or finds nothing),
        the full-resolution image is tried (unless ``fallback`` is False: while servoing close to the
        object, which then often leaves the view), so small or far objects are still found.
        """
        found = self.detect()
        missed = (wanted is None and not found) or (wanted is not None and wanted not in found)
        if fallback and missed:
            found = self.detect(full=True)
        self.polls += 1
        self.alive = True
        if found:
            self.visible = sorted(found)
            self.positions.update(found)
        return found

    # waits (generators yielding per control tick; they return True/False) -------------------------

    def _wait(self, condition, ok, wanted: int | None = None) -> Generator[None, None, bool]:
        ticks = round(POLL_PERIOD / DT)
        for _ in range(OBJ_NOT_FOUND_NUM_ATTEMPTS):
            if not ok():
                return False
            self.poll(wanted)
            if condition():
                return True
            for _ in range(ticks):
                yield
        return False

    def wait_for_ok(self, ok) -> Generator[None, None, bool]:
        """``waitForOK``: any detector message."""
        return (yield from self._wait(lambda: self.alive, ok))

    def wait_for_objs_found(self, ok) -> Generator[None, None, bool]:
        """``waitForObjsFound``: a non-empty detection."""
        return (yield from self._wait(lambda: bool(self.visible), ok))

    def wait_for_obj_found(self, oid: int, ok) -> Generator[None, None, bool]:
        """``waitForObjFound``: the selected id seen."""
        return (yield from self._wait(lambda: oid in self.visible and oid in self.positions, ok, oid))

    def wait_for_data(self, oid: int, ok) -> Generator[None, None, bool]:
        """``waitForData``: the three waits in turn."""
        if not (yield from self.wait_for_ok(ok)):
            return False
        if not (yield from self.wait_for_objs_found(ok)):
            return False
        return (yield from self.wait_for_obj_found(oid, ok))
