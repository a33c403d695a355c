"""Image and CameraInfo conversions, with one-line errors for bad images."""

from __future__ import annotations

import numpy as np
import pytest

from hrc_bridge.msg import deserialize, get_message_class, serialize
from hrc_bridge.vision.messages import (
    array_to_image,
    image_to_array,
    image_to_bgr,
    image_to_rgb,
    marker_array,
    marker_message,
)

RNG = np.random.default_rng(3)
RGB = RNG.integers(0, 256, (4, 6, 3), dtype=np.uint8)


@pytest.mark.parametrize("encoding", ["rgb8", "bgr8", "rgba8", "bgra8", "mono8"])
def test_round_trips_through_the_wire(encoding):
    arr = {
        "rgb8": RGB,
        "bgr8": RGB[:, :, ::-1],
        "rgba8": np.dstack([RGB, np.full((4, 6), 255, np.uint8)]),
        "bgra8": np.dstack([RGB[:, :, ::-1], np.full((4, 6), 7, np.uint8)]),
        "mono8": RGB[:, :, 0],
    }[encoding]
    msg = array_to_image(arr, encoding, frame_id="/cam")
    back = deserialize(get_message_class("sensor_msgs/Image"), serialize(msg))
    assert back.step == 6 * (arr.shape[2] if arr.ndim == 3 else 1)
    assert np.array_equal(image_to_array(back), arr)
    if encoding != "mono8":
        assert np.array_equal(image_to_rgb(back), RGB)
        assert np.array_equal(image_to_bgr(back), RGB[:, :, ::-1])


def test_padded_rows_are_handled():
    msg = array_to_image(RGB, "rgb8")
    msg.step = 6 * 3 + 2
    msg.data = b"".join(RGB[r].tobytes() + b"\0\0" for r in range(4))
    assert np.array_equal(image_to_array(msg), RGB)


def test_bad_images_name_the_problem():
    msg = array_to_image(RGB, "rgb8")
    msg.encoding = "32FC1"
    with pytest.raises(ValueError, match="unsupported image encoding '32FC1'"):
        image_to_array(msg)
    msg = array_to_image(RGB, "rgb8")
    msg.data = msg.data[:-5]
    with pytest.raises(ValueError, match="67 bytes, 72 expected for 6x4 rgb8"):
        image_to_array(msg)
    msg = array_to_image(RGB, "rgb8")
    msg.step = 10
    with pytest.raises(ValueError, match="step 10 is smaller"):
        image_to_array(msg)
    with pytest.raises(ValueError, match="needs 3 channels"):
        array_to_image(RGB[:, :, 0], "bgr8")


def test_marker_array_is_the_scazlab_variant():
    T = np.eye(4)
    T[:3, 3] = [0.5, -0.2, 0.1]
    arr = marker_array(
        [marker_message(7, T, np.arange(8.0).reshape(4, 2), [3.0, 4.0], frame_id="/base")], frame_id="/base"
    )
    back = deserialize(get_message_class("aruco_msgs/MarkerArray"), serialize(arr))
    (m,) = back.markers
    assert m.id == 7 and [(p.x, p.y) for p in m.corners] == [(0, 1), (2, 3), (4, 5), (6, 7)]
    assert (m.center.x, m.center.y) == (3.0, 4.0) and m.pose.pose.orientation.w == 1.0
    assert back.header.frame_id == "/base"
