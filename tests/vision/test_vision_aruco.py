"""ArUco detection and pose on pybullet renders of textured markers (no synthetic warps).

Goals of issue 5: position error under 5 mm and angle under 2 deg up to 35 cm; detections at 15-60
cm; robustness to noise, blur and partial occlusion; no false detections on an empty scene. The
images are the simulation's camera model (``Scene.render``: supersampled over the marker faces, as
the robot's hand cameras); the plain aliased renderer appears only where a test says so.
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pytest

from hrc_bridge.vision.aruco import (
    ROS_AXES,
    ArucoDetector,
    dictionary,
    marker_object_points,
    marker_texture,
)
from hrc_bridge.vision.sim import Scene, camera_pose, degrade, pose_error


@pytest.fixture(scope="module")
def marker_scene():
    scene = Scene()
    scene.add_marker(200, [0.0, 0.0, 0.0], yaw_deg=0.0)
    yield scene
    scene.close()


@pytest.fixture(scope="module")
def renders(marker_scene):
    """Cached renders by (distance, tilt, roll, supersample, azimuth): rendering is the slow part.
    ``supersample`` None is the simulation's camera model, k a uniform k x k render."""
    cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def get(
        distance: float, tilt: float, roll: float, supersample: int | None = None, azimuth: float = 30.0
    ):
        key = (distance, tilt, roll, supersample, azimuth)
        if key not in cache:
            target = marker_scene.truth["marker_200"]
            T = camera_pose(target[:3, 3], distance, tilt, azimuth, roll)
            cache[key] = (marker_scene.render(T, supersample), np.linalg.inv(T) @ target)
        return cache[key]

    return get


@pytest.fixture(scope="module")
def detector(marker_scene):
    return ArucoDetector(marker_scene.camera, 0.05)


def test_texture_is_the_original_dictionary():
    d = cv2.aruco.ArucoDetector(dictionary(), cv2.aruco.DetectorParameters())
    for marker_id in (0, 26, 150, 153, 200, 1023):
        tex = marker_texture(marker_id)
        assert tex.shape == (9 * 16, 9 * 16, 3)
        assert (tex[:16] == 255).all()  # white quiet zone
        img = cv2.copyMakeBorder(tex, 20, 20, 20, 20, cv2.BORDER_CONSTANT, value=(255, 255, 255))
        _, ids, _ = d.detectMarkers(img)
        assert ids is not None and ids.ravel().tolist() == [marker_id]
    with pytest.raises(ValueError, match="0-1023"):
        marker_texture(1024)


#: The accuracy grid: camera tilts (deg from the marker normal, towards azimuth 30 deg) and
#: in-plane rotations (deg); 0 and 45 deg put the marker's edges on the pixel grid's axes and
#: diagonals, where an aliased render's staircase carries the least sub-pixel information.
TILTS = (0, 15, 30, 45, 60)
ROLLS = (0, 22.5, 45)


@pytest.mark.parametrize("distance", [0.15, 0.25, 0.35])
def test_accuracy_up_to_35cm(renders, detector, distance):
    """Position < 5 mm and angle < 2 deg on every view of the grid (the simulation's camera)."""
    worst = (0.0, 0.0)
    for tilt, roll in itertools.product(TILTS, ROLLS):
        img, truth = renders(distance, tilt, roll)
        found = detector.detect(img)
        assert [d.marker_id for d in found] == [200], (tilt, roll)
        dt, dr = pose_error(found[0].T_camera_marker, truth)
        assert dt < 5.0 and dr < 2.0, (distance, tilt, roll, dt, dr)
        worst = max(worst[0], dt), max(worst[1], dr)
    assert worst[0] > 0.0  # real measurements, not a copy of the truth


def test_ambiguous_frontal_pose_is_the_midpoint(renders, detector):
    """Frontal marker at exactly 45 deg in plane, 35 cm, plain (aliased) render: the corners fit two
    mirror tilts almost equally well, each over 3 deg off; their midpoint, which estimate_pose
    returns, is not. (The simulation's camera gives this view's corners within 0.2 deg.)"""
    img, truth = renders(0.35, 0, 45, supersample=1)
    corners = detector.detect_corners(img)[0][0]
    obj, K, dist = marker_object_points(0.05), detector.camera.K, detector.camera.dist_coeffs
    img_pts = corners.reshape(4, 1, 2).astype(np.float64)
    n, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj, img_pts, K, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    assert n == 2
    for rvec, tvec in zip(rvecs, tvecs, strict=True):
        rvec, tvec = cv2.solvePnPRefineLM(obj, img_pts, K, dist, rvec.copy(), tvec.copy())
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = cv2.Rodrigues(rvec)[0], tvec.reshape(3)
        assert pose_error(T, truth)[1] > 3.0
    T_mid, _ = detector.estimate_pose(corners)
    assert pose_error(T_mid, truth)[1] < 1.0


def test_corner_far_off_is_refitted(renders, detector):
    """60 deg oblique at 15 cm (azimuth 0), plain (aliased) render: cornerSubPix slides one corner 8
    px along a side; the repeated line fit brings it back to within 0.1 px. (On the simulation's
    camera cornerSubPix stays within 0.3 px on this view.)"""
    img, truth = renders(0.15, 60, 22.5, supersample=1, azimuth=0.0)
    cam = detector.camera
    true_px = cam.project((truth @ np.c_[marker_object_points(0.05), np.ones(4)].T).T[:, :3])
    gray = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    raw, _, _ = detector._detector.detectMarkers(gray)
    assert np.linalg.norm(raw[0].reshape(4, 2) - true_px, axis=1).max() > 5.0
    refined = detector.detect_corners(gray)[0][0]
    assert np.linalg.norm(refined - true_px, axis=1).max() < 0.1
    dt, dr = pose_error(detector.estimate_pose(refined)[0], truth)
    assert dt < 1.0 and dr < 0.5


@pytest.mark.parametrize("distance", [0.45, 0.6])
def test_far_markers_are_found(renders, detector, distance):
    for tilt, roll in ((0, 10), (40, 30)):
        img, truth = renders(distance, tilt, roll)
        found = detector.detect(img)
        assert [d.marker_id for d in found] == [200]
        dt, _ = pose_error(found[0].T_camera_marker, truth)
        assert dt < 15.0, (distance, tilt, roll, dt)


def test_corner_refinement_beats_plain_subpix(renders, detector):
    """The line-fit refinement is what brings the near-frontal tilt error under 2 deg."""
    img, truth = renders(0.35, 0, 20)
    gray = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    corners, _, _ = cv2.aruco.ArucoDetector(dictionary(), params).detectMarkers(gray)
    T_sub, _ = detector.estimate_pose(corners[0].reshape(4, 2))
    T_ref, _ = detector.estimate_pose(detector.detect_corners(gray)[0][0])
    cam = detector.camera
    true_px = cam.project((truth @ np.c_[marker_object_points(0.05), np.ones(4)].T).T[:, :3])
    err_sub = np.abs(corners[0].reshape(4, 2) - true_px).max()
    err_ref = np.abs(detector.detect_corners(gray)[0][0] - true_px).max()
    assert err_ref < 0.15 < err_sub
    assert pose_error(T_ref, truth)[1] <= pose_error(T_sub, truth)[1] + 0.1


def test_antialiased_camera_is_better_on_the_pixel_aligned_diagonal(renders, detector):
    """Frontal marker at exactly 45 deg: an aliased staircase carries no sub-pixel information, the
    simulation's camera (supersampled over the marker: anti-aliased, as a sensor) does."""
    for supersample in (None, 2):
        img, truth = renders(0.35, 0, 45, supersample=supersample)
        found = detector.detect(img)
        dt, dr = pose_error(found[0].T_camera_marker, truth)
        assert dt < 2.0 and dr < 1.0


@pytest.mark.parametrize(("noise", "blur"), [(3.0, 0.0), (0.0, 1.0), (6.0, 1.5)])
def test_noise_and_blur(renders, detector, noise, blur):
    for distance, tilt, roll in ((0.25, 30, 20), (0.35, 0, 20)):
        img, truth = renders(distance, tilt, roll)
        found = detector.detect(degrade(img, noise, blur, seed=7))
        assert [d.marker_id for d in found] == [200]
        dt, dr = pose_error(found[0].T_camera_marker, truth)
        assert dt < 5.0 and dr < 2.0, (distance, tilt, roll, noise, blur, dt, dr)


def test_several_markers_partial_occlusion_and_ros_axes():
    with Scene() as scene:
        ids = {
            150: (-0.09, -0.06, 10),
            151: (0.09, -0.06, -20),
            152: (-0.09, 0.06, 35),
            153: (0.09, 0.06, 90),
        }
        for marker_id, (x, y, yaw) in ids.items():
            scene.add_marker(marker_id, [x, y, 0.0], yaw_deg=yaw)
        T = camera_pose([0, 0, 0], 0.32, 15, 60, 5)
        detector = ArucoDetector(scene.camera)
        found = detector.detect(scene.render(T))
        assert [d.marker_id for d in found] == [150, 151, 152, 153]
        for d in found:
            truth = np.linalg.inv(T) @ scene.truth[f"marker_{d.marker_id}"]
            dt, dr = pose_error(d.T_camera_marker, truth)
            assert dt < 5.0 and dr < 2.0
            # aruco_ros axes: x = marker up (cv y), y = out of the face (cv z), z = right (cv x)
            R = d.pose_ros[:3, :3]
            assert np.allclose(R, d.T_camera_marker[:3, :3] @ ROS_AXES)
            assert np.allclose(R[:, 1], truth[:3, 2], atol=0.05)
            assert np.allclose(R[:, 0], truth[:3, 1], atol=0.05)
            assert np.allclose(d.center, d.corners.mean(axis=0))
        # a box resting on a corner of 151 (covering the black corner in the view): it is lost,
        # never misreported; the others keep their poses
        corner = scene.truth["marker_151"] @ np.array([0.025, -0.025, 0.0, 1.0])
        scene.add_occluder([corner[0], corner[1], 0.005], [0.012, 0.012, 0.002])
        found = detector.detect(scene.render(T))
        assert [d.marker_id for d in found] == [150, 152, 153]
        # in the reference frame: T_base_camera @ pose_ros puts the marker at its world position
        for d in found:
            world = d.ros_pose_in(T)
            assert np.linalg.norm(world[:3, 3] - scene.truth[f"marker_{d.marker_id}"][:3, 3]) < 0.005


def test_no_false_detections_on_an_empty_scene():
    with Scene() as scene:
        for name, xy in (
            ("screwdriver", (0.0, 0.0)),
            ("screws_box", (0.15, 0.05)),
            ("brackets_box", (-0.15, 0.0)),
        ):
            scene.add_object(name, xy, yaw_deg=25)
        detector = ArucoDetector(scene.camera)
        for distance, tilt, roll in ((0.2, 0, 0), (0.4, 30, 40), (0.6, 50, 10)):
            img = scene.render(camera_pose([0, 0, 0], distance, tilt, 30, roll))
            assert detector.detect(img) == []
            assert detector.detect(degrade(img, 8.0, 0.0, seed=1)) == []


def test_bad_images_are_rejected_with_a_message(detector):
    with pytest.raises(ValueError, match="640x400"):
        detector.detect(np.zeros((200, 320, 3), np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        detector.detect(np.zeros((400, 640, 3), np.float32))


def test_occluded_quiet_zone_keeps_the_pose():
    """A dark bar over half of one side's white margin: the side-line fit rejects those samples."""
    with Scene() as scene:
        truth_w = scene.add_marker(200, [0.0, 0.0, 0.0], yaw_deg=10)
        scene.add_occluder([0.0285, 0.012, 0.004], [0.003, 0.012, 0.001])
        detector = ArucoDetector(scene.camera)
        for distance, tilt, roll in ((0.25, 0, 20), (0.35, 20, 30)):
            T = camera_pose(truth_w[:3, 3], distance, tilt, 30, roll)
            found = detector.detect(scene.render(T))
            assert [d.marker_id for d in found] == [200]
            dt, dr = pose_error(found[0].T_camera_marker, np.linalg.inv(T) @ truth_w)
            assert dt < 5.0 and dr < 2.0


#: A move of marker 200 in its own (OpenCV) frame, 5.0 deg about its y axis and 0.4 mm: (rotation
#: vector, translation m), found by fitting poses to the black/white pixel classes of the aliased
#: render of the view below (bench sweep view t10/r0/a0 at 35 cm, which the detector gets 4.2 deg
#: wrong) at growing angles from the truth, each re-rendered.
_TWIN_ROTVEC = (0.01053, 0.08660, -0.00477)
_TWIN_SHIFT = (0.000091, 0.000190, 0.000294)


def test_aliased_render_cannot_tell_near_frontal_poses_5_deg_apart(marker_scene):
    """The limit behind the dense sweep's views over 2 deg (``bench/vision.py --only aruco``).

    35 cm, tilt 10 deg: the marker moved by 5.0 deg (0.4 mm) renders the same black pixels
    (thousands of them, none different; only a few dozen pixels of the quiet zone's outline against
    the table change), so an estimator working on the marker is at least 2.5 deg off for one of
    the two poses; a 2x supersampled (anti-aliased, camera-like) render of the same two poses
    differs on hundreds of pixels. If this test fails, the renderer has changed (e.g. anti-aliases).
    This documents the plain renderer (``supersample=1``); the simulation's camera model
    supersamples the marker and meets the goal on this view (the next test).
    """
    target = marker_scene.truth["marker_200"]
    T = camera_pose(target[:3, 3], 0.35, 10, 0, 0)
    D = np.eye(4)
    D[:3, :3] = cv2.Rodrigues(np.array(_TWIN_ROTVEC))[0]
    D[:3, 3] = _TWIN_SHIFT
    # the camera that sees the marker at truth @ D (the marker's pose in the camera moved by D)
    T_twin = target @ np.linalg.inv(D) @ np.linalg.inv(target) @ T
    truth, twin = np.linalg.inv(T) @ target, np.linalg.inv(T_twin) @ target
    assert np.allclose(twin, truth @ D)
    assert pose_error(twin, truth)[1] > 4.9
    a = cv2.cvtColor(marker_scene.render(T, supersample=1), cv2.COLOR_RGB2GRAY)
    b = cv2.cvtColor(marker_scene.render(T_twin, supersample=1), cv2.COLOR_RGB2GRAY)
    assert (a == 0).sum() > 2000
    assert ((a == 0) != (b == 0)).sum() == 0
    assert (a != b).sum() < 80
    a2 = marker_scene.render(T, supersample=2)
    b2 = marker_scene.render(T_twin, supersample=2)
    assert (np.abs(a2.astype(int) - b2).max(axis=2) > 8).sum() > 150


def test_simulation_camera_meets_the_goal_where_the_aliased_render_cannot(marker_scene, renders, detector):
    """Views of the dense sweep (``bench/vision.py --only aruco``) over 2 deg on the plain render,
    among them the one of the test above (35 cm, tilt 10 deg towards azimuth 0, in plane 0: 4.2 deg
    off): within 2 deg and 5 mm with the simulation's camera, whose marker pixels equal a full 2x
    supersampled render's and whose other pixels are the plain render's."""
    from hrc_bridge.vision.camera import image_regions

    for distance, tilt, azimuth, roll in ((0.35, 10, 0, 0), (0.35, 10, 90, 0), (0.25, 10, 30, 0)):
        for supersample in (1, None):
            img, truth = renders(distance, tilt, roll, supersample=supersample, azimuth=azimuth)
            found = detector.detect(img)
            assert [d.marker_id for d in found] == [200]
            dt, dr = pose_error(found[0].T_camera_marker, truth)
            if supersample == 1:
                assert dr > 2.0, (distance, tilt, azimuth, roll, dr)  # the aliased render's failure
            else:
                assert dt < 5.0 and dr < 2.0, (distance, tilt, azimuth, roll, dt, dr)
    T = camera_pose(marker_scene.truth["marker_200"][:3, 3], 0.35, 10, 0, 0)
    ((u0, v0, u1, v1),) = image_regions(marker_scene.camera, T, list(marker_scene.hulls.values()))
    assert 2000 < (u1 - u0) * (v1 - v0) < 0.05 * 640 * 400  # the marker's square, not the image
    img, aliased = renders(0.35, 10, 0, azimuth=0)[0], renders(0.35, 10, 0, supersample=1, azimuth=0)[0]
    full2 = renders(0.35, 10, 0, supersample=2, azimuth=0)[0]
    assert (img[v0:v1, u0:u1] != full2[v0:v1, u0:u1]).any(axis=2).sum() <= 3
    outside = np.ones(img.shape[:2], bool)
    outside[v0:v1, u0:u1] = False
    assert np.array_equal(img[outside], aliased[outside])
