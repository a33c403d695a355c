"""``tf2_geometry_msgs``: apply a ``TransformStamped`` to stamped geometry messages.

As ROS 1's module: ``do_transform_point(PointStamped, t)``, ``do_transform_vector3``
(rotation only), ``do_transform_pose(PoseStamped, t)`` and ``do_transform_wrench`` return a new
stamped message whose header is the transform's (its ``frame_id`` the target frame). Pure numpy,
no PyKDL.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hrc_bridge.msg import get_message_class

__all__ = ["TRANSFORMS", "do_transform_point", "do_transform_pose", "do_transform_vector3",
           "do_transform_wrench"]

PointStamped = get_message_class("geometry_msgs/PointStamped")
Vector3Stamped = get_message_class("geometry_msgs/Vector3Stamped")
PoseStamped = get_message_class("geometry_msgs/PoseStamped")
WrenchStamped = get_message_class("geometry_msgs/WrenchStamped")


def _quat(q: Any) -> np.ndarray:
    return np.array([q.x, q.y, q.z, q.w], dtype=float)


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def _rotate(q: np.ndarray, v: Any) -> np.ndarray:
    conj = np.array([-q[0], -q[1], -q[2], q[3]])
    return _mul(_mul(q, np.array([v.x, v.y, v.z, 0.0])), conj)[:3]


def _apply(transform: Any, v: Any) -> np.ndarray:
    t = transform.transform.translation
    return _rotate(_quat(transform.transform.rotation), v) + np.array([t.x, t.y, t.z])


def do_transform_point(point: Any, transform: Any) -> Any:
    """``point`` (``PointStamped``) in the transform's target frame."""
    res = PointStamped()
    res.point.x, res.point.y, res.point.z = map(float, _apply(transform, point.point))
    res.header = transform.header
    return res


def do_transform_vector3(vector3: Any, transform: Any) -> Any:
    """``vector3`` (``Vector3Stamped``) rotated into the target frame (no translation)."""
    res = Vector3Stamped()
    res.vector.x, res.vector.y, res.vector.z = map(float, _rotate(_quat(transform.transform.rotation),
                                                                  vector3.vector))
    res.header = transform.header
    return res


def do_transform_pose(pose: Any, transform: Any) -> Any:
    """``pose`` (``PoseStamped``) in the target frame: position moved, orientation rotated."""
    res = PoseStamped()
    p = res.pose.position
    p.x, p.y, p.z = map(float, _apply(transform, pose.pose.position))
    q = _mul(_quat(transform.transform.rotation), _quat(pose.pose.orientation))
    q = q / np.linalg.norm(q)
    o = res.pose.orientation
    o.x, o.y, o.z, o.w = map(float, q)
    res.header = transform.header
    return res


def do_transform_wrench(wrench: Any, transform: Any) -> Any:
    """``wrench`` (``WrenchStamped``): force and torque rotated into the target frame."""
    res = WrenchStamped()
    q = _quat(transform.transform.rotation)
    res.wrench.force.x, res.wrench.force.y, res.wrench.force.z = map(float, _rotate(q, wrench.wrench.force))
    torque = _rotate(q, wrench.wrench.torque)
    res.wrench.torque.x, res.wrench.torque.y, res.wrench.torque.z = map(float, torque)
    res.header = transform.header
    return res


#: message type -> its transform function (``tf2_ros.Buffer.transform`` dispatches on it)
TRANSFORMS = {"geometry_msgs/PointStamped": do_transform_point,
              "geometry_msgs/Vector3Stamped": do_transform_vector3,
              "geometry_msgs/PoseStamped": do_transform_pose,
              "geometry_msgs/WrenchStamped": do_transform_wrench}
