"""Conversions between the vision library's numpy values and ROS messages.

Images (``sensor_msgs/Image`` <-> ndarray, like cv_bridge for the encodings the cameras and
detectors use), ``sensor_msgs/CameraInfo`` from a ``PinholeCamera``, poses and transforms
(``geometry_msgs``) <-> 4x4 matrices, and the detectors' ``aruco_msgs/MarkerArray`` (the ScazLab
variant with ``corners`` and ``center``). The robot room publishes its hand-camera images with
``array_to_image`` and ``camera_info_message``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from hrc_bridge.msg import get_message_class
from hrc_bridge.vision.camera import PinholeCamera

#: encoding -> (channels, order of the channels)
ENCODINGS: dict[str, tuple[int, str]] = {
    "rgb8": (3, "rgb"),
    "bgr8": (3, "bgr"),
    "rgba8": (4, "rgba"),
    "bgra8": (4, "bgra"),
    "mono8": (1, "mono"),
    "8UC1": (1, "mono"),
    "8UC3": (3, "bgr"),
}


def image_to_array(msg: Any) -> np.ndarray:
    """A ``sensor_msgs/Image`` of a supported 8-bit encoding as an ndarray (H, W[, C]) uint8.

    Raises ValueError naming the problem (unsupported encoding, size inconsistent with the data).
    """
    enc = str(msg.encoding)
    if enc not in ENCODINGS:
        raise ValueError(f"unsupported image encoding '{enc}' (supported: {', '.join(ENCODINGS)})")
    channels = ENCODINGS[enc][0]
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if h <= 0 or w <= 0:
        raise ValueError(f"image has no pixels ({w}x{h})")
    if step < w * channels:
        raise ValueError(f"image step {step} is smaller than width {w} x {channels} channels")
    data = msg.data if isinstance(msg.data, (bytes, bytearray, memoryview)) else bytes(msg.data)
    if len(data) < step * h:
        raise ValueError(f"image data has {len(data)} bytes, {step * h} expected for {w}x{h} {enc}")
    buf = np.frombuffer(data, dtype=np.uint8, count=step * h).reshape(h, step)[:, : w * channels]
    return buf.reshape(h, w) if channels == 1 else buf.reshape(h, w, channels)


def image_to_bgr(msg: Any) -> np.ndarray:
    """Image message -> BGR uint8 (H, W, 3) (what the original HSV detector converts to)."""
    arr = image_to_array(msg)
    order = ENCODINGS[str(msg.encoding)][1]
    if order == "mono":
        return np.repeat(arr[:, :, None], 3, axis=2)
    if order in ("rgb", "rgba"):
        return np.ascontiguousarray(arr[:, :, 2::-1])
    return np.ascontiguousarray(arr[:, :, :3])


def image_to_rgb(msg: Any) -> np.ndarray:
    """Image message -> RGB uint8 (H, W, 3) (what aruco_ros converts to)."""
    return np.ascontiguousarray(image_to_bgr(msg)[:, :, ::-1])


def array_to_image(array: np.ndarray, encoding: str = "rgb8", stamp: Any = None, frame_id: str = "") -> Any:
    """ndarray (H, W[, C]) uint8 -> ``sensor_msgs/Image`` with the given encoding (no conversion)."""
    Image = get_message_class("sensor_msgs/Image")
    arr = np.ascontiguousarray(array)
    if arr.dtype != np.uint8:
        raise ValueError(f"expected a uint8 array, got {arr.dtype}")
    if encoding not in ENCODINGS:
        raise ValueError(f"unsupported image encoding '{encoding}'")
    channels = ENCODINGS[encoding][0]
    got = 1 if arr.ndim == 2 else arr.shape[2]
    if got != channels:
        raise ValueError(f"encoding '{encoding}' needs {channels} channels, the array has {got}")
    msg = Image()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(arr.shape[0]), int(arr.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = msg.width * channels
    msg.data = arr.tobytes()
    return msg


def camera_info_message(camera: PinholeCamera, stamp: Any = None, frame_id: str | None = None) -> Any:
    """``sensor_msgs/CameraInfo`` of a rectified camera (K = P[:, :3], D = 0, R = I)."""
    CameraInfo = get_message_class("sensor_msgs/CameraInfo")
    msg = CameraInfo()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = camera.frame_id if frame_id is None else frame_id
    msg.width, msg.height = camera.width, camera.height
    msg.distortion_model = "plumb_bob"
    msg.D = [0.0] * 5
    msg.K = [float(v) for v in camera.K.reshape(-1)]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.P = [float(v) for v in camera.P.reshape(-1)]
    msg.binning_x = msg.binning_y = 1
    return msg


# poses ------------------------------------------------------------------------------------------


def quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix, w >= 0."""
    m = np.asarray(R, dtype=np.float64)[:3, :3]
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    qa = np.asarray(q)
    qa /= np.linalg.norm(qa)
    return -qa if qa[3] < 0 else qa


def matrix_from_quaternion(q: Sequence[float]) -> np.ndarray:
    """3x3 rotation of a quaternion (x, y, z, w); normalised first (ROS quaternions may not be)."""
    x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_from_pose(position: Sequence[float], quaternion: Sequence[float]) -> np.ndarray:
    """4x4 transform from a position and an (x, y, z, w) quaternion."""
    T = np.eye(4)
    T[:3, :3] = matrix_from_quaternion(quaternion)
    T[:3, 3] = np.asarray(position, dtype=np.float64)
    return T


def matrix_from_transform_msg(tf: Any) -> np.ndarray:
    """4x4 from a ``geometry_msgs/Transform``."""
    t, r = tf.translation, tf.rotation
    return matrix_from_pose((t.x, t.y, t.z), (r.x, r.y, r.z, r.w))


def pose_message(T: np.ndarray) -> Any:
    """``geometry_msgs/Pose`` of a 4x4 transform."""
    Pose = get_message_class("geometry_msgs/Pose")
    pose = Pose()
    _fill_pose(pose, T)
    return pose


def _fill_pose(pose: Any, T: np.ndarray) -> None:
    M = np.asarray(T, dtype=np.float64)
    q = quaternion_from_matrix(M[:3, :3])
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in M[:3, 3])
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (float(v) for v in q)


def transform_stamped(T: np.ndarray, parent: str, child: str, stamp: Any = None) -> Any:
    """``geometry_msgs/TransformStamped`` parent <- child."""
    TS = get_message_class("geometry_msgs/TransformStamped")
    msg = TS()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    M = np.asarray(T, dtype=np.float64)
    q = quaternion_from_matrix(M[:3, :3])
    tr = msg.transform.translation
    tr.x, tr.y, tr.z = (float(v) for v in M[:3, 3])
    rot = msg.transform.rotation
    rot.x, rot.y, rot.z, rot.w = (float(v) for v in q)
    return msg


def tf_message(transforms: Iterable[Any]) -> Any:
    """``tf2_msgs/TFMessage`` of TransformStamped messages."""
    return get_message_class("tf2_msgs/TFMessage")(transforms=list(transforms))


# markers ----------------------------------------------------------------------------------------


def _point(x: float, y: float, z: float = 0.0) -> Any:
    p = get_message_class("geometry_msgs/Point")()
    p.x, p.y, p.z = float(x), float(y), float(z)
    return p


def marker_message(
    marker_id: int,
    T_reference_marker: np.ndarray,
    corners: np.ndarray,
    center: Sequence[float] | np.ndarray,
    stamp: Any = None,
    frame_id: str = "",
    confidence: float = 0.0,
) -> Any:
    """One ``aruco_msgs/Marker`` (ScazLab variant): id, pose, pixel corners and centre."""
    m = get_message_class("aruco_msgs/Marker")()
    if stamp is not None:
        m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.id = int(marker_id)
    m.corners = [_point(u, v) for u, v in np.asarray(corners, dtype=np.float64).reshape(-1, 2)]
    m.center = _point(center[0], center[1])
    _fill_pose(m.pose.pose, T_reference_marker)
    m.confidence = float(confidence)
    return m


def marker_array(markers: Iterable[Any], stamp: Any = None, frame_id: str = "") -> Any:
    """``aruco_msgs/MarkerArray`` with the given header."""
    arr = get_message_class("aruco_msgs/MarkerArray")()
    if stamp is not None:
        arr.header.stamp = stamp
    arr.header.frame_id = frame_id
    arr.markers = list(markers)
    return arr
