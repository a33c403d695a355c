"""Hand-camera frames: the simulation's camera model (supersampled over the markers), re-rendered
only when the view changes, and rendered by the worker process exactly as in the robot process
(real pybullet renders, a real child process)."""

from __future__ import annotations

import cv2
import numpy as np
import pybullet as p
import pytest

from hrc_bridge.baxter.actions import Robot
from hrc_bridge.baxter.render_worker import RenderWorker, RenderWorkerError
from hrc_bridge.baxter.world import LEFT_POOL_Z
from hrc_bridge.vision.aruco import ArucoDetector
from hrc_bridge.vision.camera import image_regions, look_at, render


@pytest.fixture(scope="module")
def robot():
    r = Robot(seed=0)
    yield r
    r.close()


def _move(world, name: str, dx: float) -> None:
    body = world.objects[name]
    pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=world.client)
    p.resetBasePositionAndOrientation(body, (pos[0] + dx, pos[1], pos[2]), quat, physicsClientId=world.client)


def test_hand_cameras_supersample_the_markers(robot):
    """Over the left pool (38 cm above the legs' markers): the frame equals a full 2x supersampled render
    (to a grey level) in the markers' windows (anti-aliased edges) and the plain render
    everywhere else; the windows are a small part of the image, and every marker is found."""
    w = robot.world
    camera = w.cameras["left"]
    T = look_at([-0.09, 0.89, LEFT_POOL_Z + 0.45], [-0.09, 0.89, LEFT_POOL_Z], up=(0, 1, 0))
    w.renderer.set_poses(w.object_poses())
    image = w.renderer.image(camera, T)
    windows = image_regions(camera, T, w.renderer.hulls)
    assert len(windows) == 5  # the table top's and the four legs' markers
    inside = np.zeros(image.shape[:2], bool)
    for u0, v0, u1, v1 in windows:
        inside[v0:v1, u0:u1] = True
    assert inside.sum() < 0.15 * inside.size
    plain = render(w.renderer.client, T, camera)
    full2 = render(w.renderer.client, T, camera, supersample=2)
    # equal but for shading rounding (one grey level) and a few rasterised edge pixels
    off = np.abs(image.astype(int) - full2).max(axis=2)[inside]
    assert (off > 1).sum() <= 0.002 * inside.sum()
    assert np.array_equal(image[~inside], plain[~inside])
    # the markers' edges are anti-aliased: hundreds of their pixels differ from the point samples
    assert (np.abs(image.astype(int) - plain).max(axis=2)[inside] > 20).sum() > 1000
    found = ArucoDetector(camera).detect(image)
    assert sorted(d.marker_id for d in found) == [150, 151, 152, 153, 200]


def test_objects_out_of_view_do_not_change_the_frame(robot):
    w = robot.world
    camera, T = w.cameras["right"], w.camera_pose("right")
    visible = w.visible_objects(camera, T)
    assert "screws_box" in visible and "leg_1" not in visible  # the right camera sees its own pool
    before = w.camera_image("right").copy()
    renders, key = w.renders, w.frame_key("right")
    _move(w, "leg_1", 0.05)  # the left pool: out of the right camera's view
    assert w.frame_key("right") == key
    assert w.camera_image("right") is not None and w.renders == renders  # the cached frame
    w.renderer.set_poses(w.object_poses())
    assert np.array_equal(w.renderer.image(camera, T), before)  # and a fresh render is the same
    _move(w, "screws_box", 0.01)
    assert w.frame_key("right") != key
    after = w.camera_image("right")
    assert w.renders == renders + 1 and not np.array_equal(after, before)
    _move(w, "screws_box", -0.01)
    _move(w, "leg_1", -0.05)


def test_visibility_test_is_conservative(robot):
    """Over random views, an object left out of ``visible_objects`` never shows in the image."""
    w = robot.world
    camera = w.cameras["left"].scaled(0.25)
    rng = np.random.default_rng(7)
    from hrc_bridge.vision.camera import look_at

    poses = w.object_poses()
    checked = 0
    for _ in range(40):
        eye = rng.uniform([-0.3, -1.1, -0.1], [1.1, 1.1, 0.5])
        T = look_at(eye, eye + rng.normal(size=3) * 0.4 + [0.0, 0.0, -0.5])
        hidden = [n for n in w.objects if n not in w.visible_objects(camera, T)]
        if not hidden:
            continue
        w.renderer.set_poses(poses)
        full = w.renderer.image(camera, T)
        away = {n: ((50.0, 50.0, 50.0 + i), poses[n][1]) for i, n in enumerate(hidden)}
        w.renderer.set_poses(away)
        assert np.array_equal(w.renderer.image(camera, T), full), hidden
        checked += 1
    w.renderer.set_poses(poses)
    assert checked >= 20


def test_render_worker_frames_equal_the_in_process_render(robot):
    w = robot.world
    worker = RenderWorker(list(w.objects))
    try:
        for arm in ("left", "right"):
            worker.submit(arm, w.cameras[arm], w.camera_pose(arm), w.object_poses())
        for arm in ("left", "right"):
            bgr = worker.wait(arm, 60)
            assert bgr.shape == (400, 640, 3)
            assert np.array_equal(bgr, cv2.cvtColor(w.camera_image(arm), cv2.COLOR_RGB2BGR))
        assert worker.result("left") is None  # each frame is collected once
    finally:
        worker.close()
    assert worker._proc.returncode == 0
    with pytest.raises(RenderWorkerError):
        worker.submit("left", w.cameras["left"], w.camera_pose("left"), w.object_poses())


def test_still_robot_skips_the_control_ticks_until_something_changes(robot):
    """While an arm waits for the cuff nothing moves: the clock runs without physics steps; a
    request then moves the arm again."""
    reply = robot.request("right", "hold_leg", [60, 180])
    assert robot.run_until(lambda: bool(robot.waits["right"]), 60)
    assert robot.run_until(lambda: robot.still, 10)
    t0 = robot.time
    for _ in range(200):
        robot.step()
    assert robot.still and robot.time == pytest.approx(t0 + 2.0)
    robot.press("right", "upper", 1)
    robot.press("right", "upper", 0)  # the grasp press: the fingers close, things move
    assert robot.run_until(lambda: not robot.still, 5)
    robot.press("right", "lower", 1)  # kill the hold: the arm goes home
    robot.press("right", "lower", 0)
    assert robot.run_until(lambda: reply.event.is_set() and not robot.controllers["right"].busy(), 60)
    assert (reply.success, reply.response) == (False, "Action killed by user")
