"""A tiny TF buffer: the latest transform of every parent -> child edge, chained on lookup.

The detectors need only "where is the camera in ``/base`` now"; the robot process publishes
``/tf`` (``tf2_msgs/TFMessage``) with ``base -> <arm>_hand_camera`` at its control rate. Keeping
the latest edge (no time interpolation) is what a detector on a 30-50 Hz camera needs; frame names
are compared without their leading slash, as tf2 does (``/base`` == ``base``).
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from hrc_bridge.vision.messages import matrix_from_transform_msg


def strip_frame(frame: str) -> str:
    """tf2 frame id: no leading slash."""
    return frame.lstrip("/")


class TransformBuffer:
    """Latest transforms by edge; ``lookup(target, source)`` gives T_target_source (4x4) or None."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        # child -> (parent, T_parent_child): a tree, as TF's
        self._edges: dict[str, tuple[str, np.ndarray]] = {}

    def set_transform(self, parent: str, child: str, T_parent_child: np.ndarray) -> None:
        """Record (or replace) the edge parent <- child."""
        T = np.asarray(T_parent_child, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"transform {parent} <- {child} is not a finite 4x4 matrix")
        with self._lock:
            self._edges[strip_frame(child)] = (strip_frame(parent), T.copy())

    def update(self, msg: Any) -> int:
        """Add every transform of a ``tf2_msgs/TFMessage``; returns how many were usable."""
        count = 0
        for ts in getattr(msg, "transforms", []):
            try:
                self.set_transform(
                    ts.header.frame_id, ts.child_frame_id, matrix_from_transform_msg(ts.transform)
                )
                count += 1
            except (ValueError, ZeroDivisionError, FloatingPointError):
                continue
        return count

    def frames(self) -> list[str]:
        """Every frame known to the buffer."""
        with self._lock:
            known = set(self._edges) | {p for p, _ in self._edges.values()}
        return sorted(known)

    def _ancestors(self, frame: str) -> dict[str, np.ndarray]:
        """{ancestor: T_ancestor_frame}, nearest first, the frame itself included."""
        out = {frame: np.eye(4)}
        T, cur = np.eye(4), frame
        while cur in self._edges:
            parent, T_pc = self._edges[cur]
            if parent in out:  # a loop in a malformed tree: stop there
                break
            T = T_pc @ T
            out[parent] = T
            cur = parent
        return out

    def lookup(self, target: str, source: str) -> np.ndarray | None:
        """T_target_source (maps source coordinates to target coordinates), None if not connected."""
        t, s = strip_frame(target), strip_frame(source)
        with self._lock:
            up_t, up_s = self._ancestors(t), self._ancestors(s)
        common = next((f for f in up_s if f in up_t), None)
        if common is None:
            return None
        return np.linalg.inv(up_t[common]) @ up_s[common]
