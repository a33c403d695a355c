"""The detectors' TF buffer: chains of edges, frame names with or without '/', stamps."""

from __future__ import annotations

import numpy as np

from hrc_bridge.msg import Time
from hrc_bridge.vision.messages import (
    matrix_from_pose,
    quaternion_from_matrix,
    tf_message,
    transform_stamped,
)
from hrc_bridge.vision.tf import TransformBuffer

A = matrix_from_pose([1.0, 0.0, 0.2], [0.0, 0.0, 0.3826834, 0.9238795])
B = matrix_from_pose([0.0, 0.2, 0.1], [0.5, 0.5, 0.5, 0.5])
C = matrix_from_pose([0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0])


def test_chains_and_slashes():
    buf = TransformBuffer()
    buf.set_transform("/base", "torso", A)
    buf.set_transform("torso", "left_hand_camera", B)
    buf.set_transform("base", "table", C)
    assert np.allclose(buf.lookup("/base", "/left_hand_camera"), A @ B)
    assert np.allclose(buf.lookup("left_hand_camera", "base"), np.linalg.inv(A @ B))
    assert np.allclose(buf.lookup("table", "left_hand_camera"), np.linalg.inv(C) @ A @ B)
    assert np.allclose(buf.lookup("base", "base"), np.eye(4))
    assert buf.lookup("base", "right_hand_camera") is None
    assert buf.frames() == ["base", "left_hand_camera", "table", "torso"]


def test_messages_and_stamps():
    buf = TransformBuffer()
    for k in range(5):
        T = matrix_from_pose([0.1 * k, 0, 0], [0, 0, 0, 1])
        buf.update(tf_message([transform_stamped(T, "base", "cam", Time(10 + k, 0))]))
    assert np.isclose(buf.lookup("base", "cam")[0, 3], 0.4)  # latest
    assert np.isclose(buf.lookup("base", "cam", stamp=11.4)[0, 3], 0.1)  # nearest to the image
    assert np.isclose(buf.lookup("base", "cam", stamp=11.6)[0, 3], 0.2)
    assert np.isclose(buf.lookup("base", "cam", stamp=0.0)[0, 3], 0.0)
    # a restarted simulation (time going backwards) starts the history over
    buf.update(tf_message([transform_stamped(np.eye(4), "base", "cam", Time(1, 0))]))
    assert np.allclose(buf.lookup("base", "cam", stamp=12.0), np.eye(4))


def test_bad_transforms_are_skipped():
    buf = TransformBuffer()
    bad = transform_stamped(A, "base", "cam")
    bad.transform.translation.x = float("nan")
    assert buf.update(tf_message([bad, transform_stamped(B, "base", "cam2")])) == 1
    assert buf.lookup("base", "cam") is None and buf.lookup("base", "cam2") is not None


def test_quaternion_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q = q if q[3] >= 0 else -q
        assert np.allclose(quaternion_from_matrix(matrix_from_pose([0, 0, 0], q)[:3, :3]), q)
