"""HSV colour objects: the original's objects database and algorithm, on pybullet renders.

Goal of issue 5: position error under 10 mm up to 35 cm; no false detections on an empty scene.
Also the evidence for the two changes to the original: side-line corners (vs minAreaRect corners)
and the rectangle-swap fix.
"""

from __future__ import annotations

import itertools
import math

import cv2
import numpy as np
import pytest

from hrc_bridge.vision.camera import baxter_hand_camera
from hrc_bridge.vision.hsv import (
    DEFAULT_OBJECTS_DB,
    ORIGINAL_AXES,
    HSVDetector,
    HSVRange,
    default_objects,
    parse_objects_db,
)
from hrc_bridge.vision.sim import Scene, camera_pose, degrade

OBJECTS = {
    "screwdriver": ((0.0, 0.0), 20.0),
    "screws_box": ((0.45, 0.0), 10.0),
    "brackets_box": ((-0.45, 0.0), -30.0),
}


@pytest.fixture(scope="module")
def scene():
    s = Scene(camera=baxter_hand_camera("right"))
    for name, (xy, yaw) in OBJECTS.items():
        s.add_object(name, xy, yaw_deg=yaw)
    yield s
    s.close()


@pytest.fixture(scope="module")
def view(scene):
    cache: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def get(name: str, distance: float, tilt: float, roll: float):
        key = (name, distance, tilt, roll)
        if key not in cache:
            top = scene.truth[name]
            T = camera_pose(top[:3, 3], distance, tilt, 30.0, roll)
            bgr = np.ascontiguousarray(scene.render(T)[:, :, ::-1])
            cache[key] = (bgr, np.linalg.inv(T) @ top, T)
        return cache[key]

    return get


@pytest.fixture(scope="module")
def detector(scene):
    return HSVDetector(scene.camera, area_threshold=250)


def _find(detector, bgr, name):
    found = [d for d in detector.detect(bgr) if d.name == name]
    return found[0] if found else None


def _errors(det, truth, name):
    """(position mm, plane-normal deg, long-axis deg mod 180 or None for squares)."""
    T = det.T_camera_object
    dt = float(np.linalg.norm(T[:3, 3] - truth[:3, 3])) * 1000
    normal = math.degrees(math.acos(min(1.0, abs(float(T[:3, 2] @ truth[:3, 2])))))
    axis = None
    if name == "screwdriver":
        axis = math.degrees(math.acos(min(1.0, abs(float(T[:3, 0] @ truth[:3, 0])))))
    return dt, normal, axis


def test_default_objects_db_is_the_original_launch_file():
    objs = {o.name: o for o in default_objects()}
    assert [o.name for o in default_objects()] == [
        "brackets_box",
        "screwdriver",
        "screws_box",
    ]  # alphabetical
    sd = objs["screwdriver"]
    assert (sd.object_id, sd.width, sd.height) == (1, 0.099, 0.030)
    assert sd.hsv == HSVRange((160, 10), (70, 166), (10, 66)) and sd.hsv.wraps
    assert objs["screws_box"].hsv == HSVRange((80, 130), (120, 216), (70, 146))
    assert objs["brackets_box"].hsv == HSVRange((30, 100), (80, 246), (20, 96))
    assert np.allclose(
        sd.object_points[:, :2], [[-0.0495, -0.015], [-0.0495, 0.015], [0.0495, 0.015], [0.0495, -0.015]]
    )


def test_bad_objects_db_entries_are_named_and_skipped():
    db = dict(DEFAULT_OBJECTS_DB)
    db["no_hsv"] = {"id": 4, "size": [0.1, 0.1]}
    db["bad_hue"] = {"id": 5, "size": [0.1, 0.1], "HSV": {"H": [0, 200], "S": [0, 255], "V": [0, 255]}}
    db["empty_s"] = {"id": 6, "size": [0.1, 0.1], "HSV": {"H": [0, 20], "S": [200, 100], "V": [0, 255]}}
    db["bad_size"] = {"id": 7, "size": [-0.1, 0.1], "HSV": {"H": [0, 20], "S": [0, 255], "V": [0, 255]}}
    db["bad_id"] = {"id": "x", "size": [0.1, 0.1], "HSV": {"H": [0, 20], "S": [0, 255], "V": [0, 255]}}
    db["not_dict"] = 3
    specs, warnings = parse_objects_db(db)
    assert [s.name for s in specs] == ["brackets_box", "screwdriver", "screws_box"]
    text = "\n".join(warnings)
    assert len(warnings) == 6
    for name, why in [
        ("no_hsv", "missing HSV"),
        ("bad_hue", "outside [0, 180]"),
        ("empty_s", "empty"),
        ("bad_size", "positive"),
        ("bad_id", "non-negative integer"),
        ("not_dict", "must be a dict"),
    ]:
        assert f"'{name}'" in text and why in text
    assert parse_objects_db([1, 2])[1] == ["objects_db must be a dict of objects, got list"]


def test_hue_wraps_through_red():
    hsv = np.zeros((1, 181, 3), np.uint8)
    hsv[0, :, 0] = np.arange(181)
    hsv[0, :, 1:] = 100
    red = HSVRange((160, 10), (70, 166), (10, 166)).mask(hsv)[0] > 0
    assert red.tolist() == [h <= 10 or h >= 160 for h in range(181)]
    green = HSVRange((30, 100), (80, 246), (20, 96)).mask(hsv)[0] > 0
    assert not green.any()  # V 100 is above the green range


def test_rendered_colours_fall_in_the_original_ranges(scene):
    """Top faces inside their range (and only theirs); the vertical sides below it."""
    objs = {o.name: o for o in default_objects()}
    cam = scene.camera
    for name, spec in objs.items():
        top = scene.truth[name]
        for tilt, distance in ((0.0, 0.3), (90.0, 0.3)):  # from above, and a side view
            T = camera_pose(top[:3, 3] - [0, 0, 0.01 if tilt else 0], distance, tilt, 0.0, 0.0)
            hsv = cv2.cvtColor(np.ascontiguousarray(scene.render(T)[:, :, ::-1]), cv2.COLOR_BGR2HSV)
            h, s, v = (int(x) for x in hsv[round(cam.cy), round(cam.cx)])
            if tilt == 0.0:
                assert spec.hsv.contains(h, s, v), (name, h, s, v)
                others = [o for o in objs.values() if o.name != name]
                assert not any(o.hsv.contains(h, s, v) for o in others), (name, h, s, v)
            else:
                assert not spec.hsv.contains(h, s, v) and v < spec.hsv.v[0], (name, h, s, v)


@pytest.mark.parametrize("name", list(OBJECTS))
def test_accuracy_up_to_35cm(view, detector, name):
    worst = 0.0
    for distance, tilt, roll in itertools.product((0.15, 0.25, 0.35), (0, 20, 40), (0, 30)):
        if name != "screwdriver" and distance == 0.15 and tilt == 40:
            continue  # the 11 cm box at 15 cm, 40 deg: cut by the image border
        bgr, truth, _ = view(name, distance, tilt, roll)
        det = _find(detector, bgr, name)
        assert det is not None and det.method == "polygon", (distance, tilt, roll)
        dt, normal, axis = _errors(det, truth, name)
        assert dt < 10.0, (distance, tilt, roll, dt)
        assert normal < 5.0, (distance, tilt, roll, normal)
        if axis is not None:
            assert axis < 5.0, (distance, tilt, roll, axis)
        worst = max(worst, dt)
    assert worst > 0.0


@pytest.mark.parametrize("name", ["screwdriver", "screws_box"])
def test_far_objects(view, detector, name):
    for distance, tilt in ((0.45, 20), (0.6, 0)):
        bgr, truth, _ = view(name, distance, tilt, 30)
        det = _find(detector, bgr, name)
        assert det is not None
        assert _errors(det, truth, name)[0] < 20.0


def test_side_line_corners_beat_min_area_rect(view, scene):
    """The original's minAreaRect corners lose the perspective: the plane normal is far off."""
    rect = HSVDetector(scene.camera, area_threshold=250, corner_method="rect")
    poly = HSVDetector(scene.camera, area_threshold=250)
    for name in ("screws_box", "brackets_box"):
        bgr, truth, _ = view(name, 0.25, 40, 0)
        e_rect = _errors(_find(rect, bgr, name), truth, name)
        e_poly = _errors(_find(poly, bgr, name), truth, name)
        assert e_rect[1] > 15.0 and e_poly[1] < 3.0, (name, e_rect, e_poly)
        assert e_poly[0] < e_rect[0]


def test_long_axis_follows_the_object_in_every_orientation(scene, detector):
    """The rectangle-swap fix: the original's yaw was 90 deg off whenever height > width."""
    top = scene.truth["screwdriver"]
    for roll in (0, 50, 100, 150):
        T = camera_pose(top[:3, 3], 0.3, 0, 0, roll)
        det = _find(detector, np.ascontiguousarray(scene.render(T)[:, :, ::-1]), "screwdriver")
        truth = np.linalg.inv(T) @ top
        assert _errors(det, truth, "screwdriver")[2] < 3.0, roll
        # published axes: R @ M, so z points away from the camera (into the table) and x = -y_object
        R = det.pose_original[:3, :3]
        assert np.allclose(R, det.T_camera_object[:3, :3] @ ORIGINAL_AXES)
        assert R[:, 2] @ truth[:3, 2] < -0.99


@pytest.mark.parametrize(("noise", "blur"), [(3.0, 0.0), (0.0, 1.0), (3.0, 1.0)])
def test_noise_and_blur(view, detector, noise, blur):
    for name in OBJECTS:
        bgr, truth, _ = view(name, 0.3, 20, 30)
        det = _find(detector, degrade(bgr, noise, blur, seed=5), name)
        assert det is not None, name
        assert _errors(det, truth, name)[0] < 10.0, name


def test_partial_occlusion(scene, detector):
    for name, half in (("screws_box", [0.012, 0.08, 0.002]), ("screwdriver", [0.008, 0.03, 0.002])):
        top = scene.truth[name][:3, 3]
        bar = scene.add_occluder([top[0] + 0.02, top[1], top[2] + 0.02], half, rgba=(0.5, 0.5, 0.5, 1))
        try:
            for distance in (0.25, 0.35):
                T = camera_pose(top, distance, 10, 30, 10)
                det = _find(detector, np.ascontiguousarray(scene.render(T)[:, :, ::-1]), name)
                assert det is not None
                assert _errors(det, np.linalg.inv(T) @ scene.truth[name], name)[0] < 10.0
        finally:
            scene.remove(bar)


def test_no_false_detections_on_an_empty_scene():
    with Scene(camera=baxter_hand_camera("right")) as empty:
        for marker_id, x in ((200, 0.0), (150, 0.1)):
            empty.add_marker(marker_id, [x, 0.0, 0.0])
        detector = HSVDetector(empty.camera, area_threshold=250)
        for distance, tilt, roll in ((0.2, 0, 0), (0.4, 30, 40), (0.6, 60, 10)):
            bgr = np.ascontiguousarray(
                empty.render(camera_pose([0, 0, 0], distance, tilt, 30, roll))[:, :, ::-1]
            )
            assert detector.detect(bgr) == []
            assert detector.detect(degrade(bgr, 6.0, 0.0, seed=2)) == []
            assert int(detector.last_mask.max()) == 0


def test_area_threshold_and_bad_images(view, scene):
    bgr, _, _ = view("screwdriver", 0.6, 0, 30)
    assert _find(HSVDetector(scene.camera, area_threshold=250), bgr, "screwdriver") is not None
    assert _find(HSVDetector(scene.camera, area_threshold=5000), bgr, "screwdriver") is None
    det = HSVDetector(scene.camera)
    with pytest.raises(ValueError, match="640x400"):
        det.detect(np.zeros((100, 100, 3), np.uint8))
    with pytest.raises(ValueError, match="BGR uint8"):
        det.detect(np.zeros((400, 640), np.uint8))


def test_open_boxes_with_10mm_walls():
    """An open box segments by its rims; with 10 mm walls they survive the original's erode x2."""
    with Scene(camera=baxter_hand_camera("right")) as s:
        top = s.add_object("screws_box", (0.0, 0.0), yaw_deg=10, open_top=True, wall=0.01)
        det = HSVDetector(s.camera, area_threshold=250)
        for distance, tilt, roll in ((0.25, 20, 30), (0.35, 40, 10)):
            T = camera_pose(top[:3, 3], distance, tilt, 30, roll)
            found = _find(det, np.ascontiguousarray(s.render(T)[:, :, ::-1]), "screws_box")
            assert found is not None and found.method == "polygon"
            assert _errors(found, np.linalg.inv(T) @ top, "screws_box")[0] < 5.0
