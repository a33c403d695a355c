"""Camera model: intrinsics from CameraInfo, conversions, and the pybullet projection/view matrices.

The rendering tests check the contract the detectors' ground truth rests on: a 3-D point projected
with ``PinholeCamera`` lands on the pixel pybullet renders it at.
"""

from __future__ import annotations

import cv2
import numpy as np
import pybullet as pb
import pytest

from hrc_bridge.vision.camera import (
    PinholeCamera,
    baxter_hand_camera,
    box_corners,
    gl_view_matrix,
    image_regions,
    look_at,
    render,
    render_sensor,
)
from hrc_bridge.vision.messages import camera_info_message


@pytest.fixture(scope="module")
def square_world():
    """A pybullet client with one red 2.46 cm square plate at the origin."""
    client = pb.connect(pb.DIRECT)
    half = 0.0123
    vs = pb.createVisualShape(
        pb.GEOM_BOX, halfExtents=[half, half, 0.0005], rgbaColor=[1, 0, 0, 1], physicsClientId=client
    )
    body = pb.createMultiBody(0, -1, vs, basePosition=[0, 0, 0], physicsClientId=client)
    yield client, body, half
    pb.disconnect(physicsClientId=client)


def _rendered_vs_predicted(camera, client, T, corners_world):
    rgb = render(client, T, camera)
    lit = (rgb[:, :, 0] > 128) & (rgb[:, :, 1] < 100)
    uv = camera.project_world(corners_world, T).astype(np.float32)
    vv, uu = np.mgrid[0 : camera.height, 0 : camera.width]
    inside = np.array(
        [
            cv2.pointPolygonTest(uv, (float(u), float(v)), False) >= 0
            for u, v in zip(uu.ravel(), vv.ravel(), strict=True)
        ]
    ).reshape(lit.shape)
    return lit, inside


@pytest.mark.parametrize("seed", [1, 2])
def test_projected_square_covers_the_rendered_pixels(square_world, seed):
    """Lit pixels == pixels whose centres fall inside the projected square (off-centre Baxter camera)."""
    client, body, half = square_world
    camera = PinholeCamera(96, 60, 150.0, 152.0, 49.3, 27.8)  # small image: the test is per pixel
    rng = np.random.default_rng(seed)
    x0, y0 = rng.uniform(-0.01, 0.01, 2)
    pb.resetBasePositionAndOrientation(body, [x0, y0, 0], [0, 0, 0, 1], physicsClientId=client)
    T = look_at(
        [rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), 0.16], [0, 0, 0], up=(rng.uniform(-1, 1), 1, 0)
    )
    z = 0.0005
    corners = np.array(
        [
            [x0 - half, y0 - half, z],
            [x0 + half, y0 - half, z],
            [x0 + half, y0 + half, z],
            [x0 - half, y0 + half, z],
        ]
    )
    lit, inside = _rendered_vs_predicted(camera, client, T, corners)
    assert lit.sum() > 300
    # only pixels whose centre is within a hair of an edge may differ
    assert (lit != inside).sum() <= 0.03 * lit.sum(), (lit != inside).sum()
    # and a half-pixel shift of the model would be clearly worse: the test can tell
    shifted = PinholeCamera(96, 60, 150.0, 152.0, 49.3 + 0.5, 27.8 - 0.5)
    uv = shifted.project_world(corners, T).astype(np.float32)
    wrong = sum(
        (cv2.pointPolygonTest(uv, (float(u), float(v)), False) >= 0) != bool(lit[v, u])
        for v in range(camera.height)
        for u in range(camera.width)
    )
    assert wrong > 2 * (lit != inside).sum()


def test_depth_render_is_metric(square_world):
    client, body, _ = square_world
    pb.resetBasePositionAndOrientation(body, [0, 0, 0], [0, 0, 0, 1], physicsClientId=client)
    camera = baxter_hand_camera("right")
    T = look_at([0, 0, 0.3], [0, 0, 0], up=(0, 1, 0))
    rgb, depth = render(client, T, camera, with_depth=True)
    v, u = round(camera.cy), round(camera.cx)
    assert rgb.shape == (400, 640, 3) and rgb.dtype == np.uint8
    assert depth[v, u] == pytest.approx(0.3 - 0.0005, abs=1e-3)


def test_supersampled_render_keeps_the_geometry(square_world):
    client, body, _ = square_world
    pb.resetBasePositionAndOrientation(body, [0, 0, 0], [0, 0, 0, 1], physicsClientId=client)
    camera = PinholeCamera(160, 100, 100.0, 100.0, 83.2, 47.6)
    T = look_at([0.01, 0.0, 0.2], [0, 0, 0], up=(0.3, 1, 0))
    rgb1 = render(client, T, camera)
    rgb3 = render(client, T, camera, supersample=3)
    m1 = (rgb1[:, :, 1] < 128).astype(float)
    m3 = (255 - rgb3[:, :, 1].astype(float)) / 255  # coverage
    c1 = np.array(np.nonzero(m1)).mean(axis=1)
    ys, xs = np.mgrid[0:100, 0:160]
    c3 = np.array([(ys * m3).sum(), (xs * m3).sum()]) / m3.sum()
    uv = camera.project_world(np.array([[0, 0, 0.0005]]), T)[0]
    assert np.allclose(c3[::-1], uv, atol=0.15)
    assert np.allclose(c1[::-1], uv, atol=0.5)
    assert np.any((m3 > 0.05) & (m3 < 0.95))  # anti-aliased edges exist


def test_window_camera_renders_the_window_of_the_image(square_world):
    """A window of a pinhole camera is the camera with its principal point shifted: its render is
    the crop of the full image (aliased, pixel for pixel but for edge rounding), at 1x and 2x."""
    client, body, _ = square_world
    pb.resetBasePositionAndOrientation(body, [0.002, -0.001, 0], [0, 0, 0, 1], physicsClientId=client)
    camera = PinholeCamera(160, 100, 100.0, 101.0, 83.2, 47.6)
    T = look_at([0.01, 0.0, 0.2], [0, 0, 0], up=(0.3, 1, 0))
    for k in (1, 2):
        full = render(client, T, camera, supersample=k)
        crop = render(client, T, camera.window(60, 30, 50, 40), supersample=k)
        assert crop.shape == (40, 50, 3)
        assert (full[30:70, 60:110] != crop).any(axis=2).sum() <= 3
        assert (full[30:70, 60:110] != full[0, 0]).any(axis=2).sum() > 100  # the square is in it


def test_image_regions_project_clip_and_merge():
    camera = PinholeCamera(160, 100, 100.0, 100.0, 79.5, 49.5)
    T = np.eye(4)  # optical frame = world

    def box(x: float, y: float = 0.0, z: float = 0.2) -> np.ndarray:
        return box_corners([0.01, 0.01, 0.001], [x, y, z])  # 1 cm half side at 20 cm: 5 px

    # u = 79.5 +- 5.03: the pixels touched are 74-85, one more each side
    assert image_regions(camera, T, [box(0.0)]) == [(73, 43, 87, 57)]
    # a second box overlapping the first merges into one window; a disjoint one stays apart
    assert image_regions(camera, T, [box(0.0), box(0.012), box(-0.1)]) == [(23, 43, 37, 57), (73, 43, 93, 57)]
    # out of view (beside the frustum, behind the camera): no window
    assert image_regions(camera, T, [box(0.5), box(0.0, z=-0.2)]) == []
    # a rod from behind the camera to 30 cm in front: clipped at the near plane, its wedge of a
    # projection cut by the image's right edge at rows 22.8-76.2 (projected through the camera
    # centre instead, its far end would reach back to column 74)
    rod = box_corners([0.005, 0.005, 0.3], [0.02, 0.0, 0.0])
    assert image_regions(camera, T, [rod]) == [(84, 22, 160, 78)]
    # clipped to the image
    assert image_regions(camera, T, [box(0.155)]) == [(151, 43, 160, 57)]


def test_region_supersampling_equals_the_full_supersampled_render(square_world):
    """Inside the regions: the full 2x render's pixels; outside: the plain render's."""
    client, body, half = square_world
    pb.resetBasePositionAndOrientation(body, [0.003, 0.002, 0], [0, 0, 0, 0.97], physicsClientId=client)
    camera = PinholeCamera(160, 100, 100.0, 101.0, 83.2, 47.6)
    T = look_at([0.01, 0.0, 0.2], [0, 0, 0], up=(0.3, 1, 0))
    pos, quat = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    R = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
    hull = box_corners([half, half, 0.0005]) @ R.T + pos
    ((u0, v0, u1, v1),) = image_regions(camera, T, [hull])
    plain, full2 = render(client, T, camera), render(client, T, camera, supersample=2)
    ours = render_sensor(client, T, camera, [hull])
    inside = np.zeros(plain.shape[:2], bool)
    inside[v0:v1, u0:u1] = True
    assert (ours != full2).any(axis=2)[inside].sum() <= 3
    assert np.array_equal(ours[~inside], plain[~inside])
    grey = (ours[:, :, 1] > 5) & (ours[:, :, 1] < 250)
    assert grey.sum() > 20 and grey[~inside].sum() == 0  # anti-aliased edges, all in the region
    assert np.array_equal(render_sensor(client, T, camera, []), plain)  # nothing to supersample
    with pytest.raises(ValueError, match="not a window"):
        render(client, T, camera, supersample=2, regions=[(150, 0, 170, 10)])


def test_view_matrix_matches_pybullet_look_at():
    eye, target = [0.3, -0.2, 0.5], [0.05, 0.1, 0.0]
    T = look_at(eye, target, up=(0, 0, 1))
    ours = np.array(gl_view_matrix(T)).reshape(4, 4)
    theirs = np.array(pb.computeViewMatrix(eye, target, [0, 0, 1])).reshape(4, 4)
    assert np.allclose(ours, theirs, atol=1e-6)


def test_projection_round_trip_and_rays():
    cam = baxter_hand_camera("left")
    pts = np.array([[0.01, -0.02, 0.3], [-0.1, 0.05, 0.6], [0.0, 0.0, 0.2]])
    uv = cam.project(pts)
    rays = cam.pixel_to_ray(uv)
    assert np.allclose(rays * np.linalg.norm(pts, axis=1, keepdims=True), pts)
    T = look_at([0.2, 0.1, 0.4], [0.0, 0.0, 0.0], up=(1, 0, 0))
    world = np.array([[0.03, -0.04, 0.0], [-0.05, 0.02, 0.0]])
    back = cam.pixel_to_plane(cam.project_world(world, T), T)
    assert np.allclose(back, world, atol=1e-9)
    assert np.isnan(cam.project(np.array([[0, 0, -1.0]]))).all()


def test_baxter_defaults():
    cam = baxter_hand_camera("right")
    assert (cam.width, cam.height, cam.frame_id) == (640, 400, "/right_hand_camera")
    assert 70 < cam.hfov_deg < 80
    with pytest.raises(ValueError, match="left' or 'right"):
        baxter_hand_camera("head")


def test_camera_info_round_trip_uses_p_when_rectified():
    cam = baxter_hand_camera("left")
    msg = camera_info_message(cam)
    assert msg.header.frame_id == "/left_hand_camera" and (msg.width, msg.height) == (640, 400)
    assert PinholeCamera.from_camera_info(msg) == cam
    # rectified images: K comes from P, as the original
    msg.K = [500.0, 0, 300, 0, 500.0, 200, 0, 0, 1]
    assert PinholeCamera.from_camera_info(msg, rectified=True).fx == pytest.approx(cam.fx)
    assert PinholeCamera.from_camera_info(msg, rectified=False).fx == 500.0
    msg.P = [0.0] * 12
    with pytest.raises(ValueError, match="P is zero"):
        PinholeCamera.from_camera_info(msg)
    msg.width = 0
    with pytest.raises(ValueError, match="no image size"):
        PinholeCamera.from_camera_info(msg)


def test_scaled_camera_matches_a_downsampled_render(square_world):
    """``scaled(0.5)`` renders what a full-size render averaged down 2x2 shows."""
    client, body, _ = square_world
    pb.resetBasePositionAndOrientation(body, [0.004, -0.003, 0], [0, 0, 0, 1], physicsClientId=client)
    full = PinholeCamera(192, 120, 150.0, 152.0, 97.3, 57.8)
    half = full.scaled(0.5)
    assert (half.width, half.height) == (96, 60)
    T = look_at([0.01, 0.0, 0.2], [0, 0, 0], up=(0.3, 1, 0))
    cover = (255 - render(client, T, full)[:, :, 1].astype(float)) / 255
    ys, xs = np.mgrid[0:120, 0:192]
    centroid_full = np.array([(xs * cover).sum(), (ys * cover).sum()]) / cover.sum()
    small = (255 - render(client, T, half)[:, :, 1].astype(float)) / 255
    ys, xs = np.mgrid[0:60, 0:96]
    centroid_half = np.array([(xs * small).sum(), (ys * small).sum()]) / small.sum()
    assert np.allclose((centroid_full + 0.5) * 0.5 - 0.5, centroid_half, atol=0.3)
