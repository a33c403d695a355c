"""A tiny TF buffer: the recent transforms of every parent -> child edge, chained on lookup.

The detectors need only "where was the camera in ``/base`` when this image was taken"; the robot
process publishes ``/tf`` (``tf2_msgs/TFMessage``) with ``base -> <arm>_hand_camera`` at its
control rate. Each edge keeps its last ``history`` stamped transforms; ``lookup(target, source,
stamp)`` takes, per edge, the one nearest the image's stamp (no interpolation), and with no stamp
the latest (what aruco_ros does with ``ros::Time(0)``). Picking by stamp keeps a moving arm's
detections consistent with the image. Frame names are compared without their leading slash, as
tf2 does (``/base`` == ``base``).
"""

from __future__ import annotations

import bisect
import threading
from collections import deque
from typing import Any

import numpy as np

from hrc_bridge.vision.messages import matrix_from_transform_msg


def strip_frame(frame: str) -> str:
    """tf2 frame id: no leading slash."""
    return frame.lstrip("/")


class TransformBuffer:
    """Recent transforms by edge; ``lookup(target, source[, stamp])`` gives T_target_source or None."""

    def __init__(self, history: int = 100) -> None:
        self._lock = threading.Lock()
        self._history = max(1, int(history))
        # child -> (parent, deque of (stamp s, T_parent_child)): a tree, as TF's
        self._edges: dict[str, tuple[str, deque[tuple[float, np.ndarray]]]] = {}

    def set_transform(self, parent: str, child: str, T_parent_child: np.ndarray, stamp: float = 0.0) -> None:
        """Record the edge parent <- child at ``stamp`` (seconds; a new parent replaces the edge)."""
        T = np.asarray(T_parent_child, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"transform {parent} <- {child} is not a finite 4x4 matrix")
        p, c = strip_frame(parent), strip_frame(child)
        with self._lock:
            entry = self._edges.get(c)
            if entry is None or entry[0] != p:
                entry = (p, deque(maxlen=self._history))
                self._edges[c] = entry
            hist = entry[1]
            if hist and stamp < hist[-1][0]:
                hist.clear()  # time went backwards (a restarted simulation): start over
            hist.append((float(stamp), T.copy()))

    def update(self, msg: Any) -> int:
        """Add every transform of a ``tf2_msgs/TFMessage``; returns how many were usable."""
        count = 0
        for ts in getattr(msg, "transforms", []):
            try:
                stamp = ts.header.stamp.secs + ts.header.stamp.nsecs * 1e-9
                self.set_transform(
                    ts.header.frame_id, ts.child_frame_id, matrix_from_transform_msg(ts.transform), stamp
                )
                count += 1
            except (ValueError, ZeroDivisionError, FloatingPointError, AttributeError):
                continue
        return count

    def frames(self) -> list[str]:
        """Every frame known to the buffer."""
        with self._lock:
            known = set(self._edges) | {p for p, _ in self._edges.values()}
        return sorted(known)

    @staticmethod
    def _pick(hist: deque[tuple[float, np.ndarray]], stamp: float | None) -> np.ndarray:
        if stamp is None or len(hist) == 1:
            return hist[-1][1]
        stamps = [s for s, _ in hist]
        i = bisect.bisect_left(stamps, stamp)
        if i == 0:
            return hist[0][1]
        if i == len(stamps):
            return hist[-1][1]
        return hist[i][1] if stamps[i] - stamp < stamp - stamps[i - 1] else hist[i - 1][1]

    def _ancestors(self, frame: str, stamp: float | None) -> dict[str, np.ndarray]:
        """{ancestor: T_ancestor_frame}, nearest first, the frame itself included."""
        out = {frame: np.eye(4)}
        T, cur = np.eye(4), frame
        while cur in self._edges:
            parent, hist = self._edges[cur]
            if parent in out:  # a loop in a malformed tree: stop there
                break
            T = self._pick(hist, stamp) @ T
            out[parent] = T
            cur = parent
        return out

    def lookup(self, target: str, source: str, stamp: float | None = None) -> np.ndarray | None:
        """T_target_source (maps source coordinates to target coordinates), None if not connected.

        ``stamp`` (seconds) selects, per edge, the stored transform nearest that time; None takes
        the latest.
        """
        t, s = strip_frame(target), strip_frame(source)
        with self._lock:
            up_t, up_s = self._ancestors(t, stamp), self._ancestors(s, stamp)
        common = next((f for f in up_s if f in up_t), None)
        if common is None:
            return None
        return np.linalg.inv(up_t[common]) @ up_s[common]
