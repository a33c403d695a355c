"""Vision benchmark: milliseconds per 640x400 frame for each detector, and accuracy by distance.

    python bench/vision.py                # full tables (a few minutes)
    python bench/vision.py --quick        # fewer views
    python bench/vision.py --only cost    # the camera model's cost in the session's views

Timing: each detector on pybullet-rendered 640x400 frames of the Baxter hand camera, OpenCV on one
thread (``cv2.setNumThreads(1)``: both hand cameras at 30 Hz on one core), as wall time
(``time.perf_counter``; minimum and median over the passes, the machine may be shared) beside CPU
time, against a baseline measured in the same run on the same frames (ArUco: plain ``cv2.aruco``
detection, no refinement, no pose; HSV: the original's minAreaRect corners). Goal of issue 5: under
5 ms wall per frame each.

Accuracy: pose errors against the pybullet ground truth over tilts 0-60 deg and in-plane rotations,
for each distance; ArUco over tilts 0-60 deg towards four azimuths and in-plane rotations 0-90 deg
in 22.5 deg steps, on the simulation's camera model (``camera.render_sensor``: supersampled over
the marker faces, what the simulated robot sees) and, for reference, on the plain aliased
renderer (``--full-ssaa`` adds full 2x supersampled renders), listing the views over the goal
(tilt/roll/azimuth:angle error); HSV with our side-line corners and with the original's
minAreaRect corners.

Cost: milliseconds per hand-camera frame in the session's scene (``baxter.world.Renderer``: the
tables and the task's objects), over the views of both hand cameras sampled at 10 Hz (sim) while
the simulated robot picks the table top and a leg with the left arm and the screwdriver with the
right: the plain render (the baseline), the simulation's camera model, and a full 2x render.
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import sys
import time
from dataclasses import dataclass

import cv2
import numpy as np

from hrc_bridge.vision.aruco import ArucoDetector, dictionary
from hrc_bridge.vision.camera import baxter_hand_camera
from hrc_bridge.vision.hsv import HSVDetector
from hrc_bridge.vision.sim import Scene, camera_pose, pose_error


@dataclass(frozen=True)
class Timing:
    """Milliseconds per frame over ``repeat`` passes over the frames: wall (min, median), CPU (min)."""

    wall_min: float
    wall_median: float
    cpu_min: float

    def row(self) -> str:
        return f"wall min {self.wall_min:5.2f}  median {self.wall_median:5.2f} | CPU min {self.cpu_min:5.2f}"


def _time_ms(fn, frames: list[np.ndarray], repeat: int) -> Timing:
    """Per-frame times of ``fn`` over ``repeat`` passes: wall time (``time.perf_counter``, what a
    30 Hz camera needs) and this process's CPU time. OpenCV runs on one thread (``bench_timing``),
    as one core serves both hand cameras. The machine may be shared: the minimum is the idle-core
    figure, the median shows the spread."""
    for f in frames[:2]:
        fn(f)
    walls, cpus = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        for f in frames:
            fn(f)
        walls.append((time.perf_counter() - w0) / len(frames) * 1000.0)
        cpus.append((time.process_time() - c0) / len(frames) * 1000.0)
    return Timing(min(walls), statistics.median(walls), min(cpus))


def bench_timing(repeat: int) -> None:
    cv2.setNumThreads(1)
    print(f"== ms per 640x400 frame, one OpenCV thread ({repeat} passes; goal < 5 ms wall each) ==")
    with Scene() as scene:
        places = ((-0.1, -0.06), (0.1, -0.06), (-0.1, 0.06), (0.1, 0.06), (0, 0))
        for marker_id, (x, y) in zip((150, 151, 152, 153, 200), places, strict=True):
            scene.add_marker(marker_id, [x, y, 0.0], yaw_deg=15 * marker_id % 90)
        views = [
            camera_pose([0, 0, 0], d, t, 30, r) for d, t, r in ((0.3, 0, 10), (0.35, 20, 40), (0.4, 30, 70))
        ]
        marker_frames = [scene.render(T) for T in views]
    with Scene() as scene:
        scene.add_marker(200, [0.0, 0.0, 0.0], yaw_deg=20)
        one_marker_frames = [scene.render(T) for T in views]
    with Scene(camera=baxter_hand_camera("right")) as scene:
        for name, xy in (
            ("screwdriver", (0.0, 0.0)),
            ("screws_box", (0.14, 0.02)),
            ("brackets_box", (-0.14, 0.03)),
        ):
            scene.add_object(name, xy, yaw_deg=20)
        object_frames = [np.ascontiguousarray(scene.render(T)[:, :, ::-1]) for T in views]
        empty_scene_frames = [np.full_like(object_frames[0], (128, 168, 199))]

    cam = baxter_hand_camera("left")
    ours = ArucoDetector(cam)
    plain = cv2.aruco.ArucoDetector(dictionary(), cv2.aruco.DetectorParameters())
    base = _time_ms(lambda f: plain.detectMarkers(cv2.cvtColor(f, cv2.COLOR_RGB2GRAY)), marker_frames, repeat)
    t_aruco = _time_ms(ours.detect, marker_frames, repeat)
    t_one = _time_ms(ours.detect, one_marker_frames, repeat)
    t_none = _time_ms(ours.detect, empty_scene_frames * 3, repeat)
    counts = [len(ours.detect(f)) for f in marker_frames]
    n = f"{min(counts)}-{max(counts)}"
    print(f"aruco  ours, 1 marker:                           {t_one.row()}")
    print(f"aruco  ours, {n} markers:                        {t_aruco.row()}")
    print(f"aruco  ours, no marker:                          {t_none.row()}")
    print(
        f"aruco  baseline plain detectMarkers, {n} markers: {base.row()}"
        f"  ratio {t_aruco.wall_min / base.wall_min:.2f}"
    )
    hsv_ours = HSVDetector(baxter_hand_camera("right"), area_threshold=250)
    hsv_rect = HSVDetector(baxter_hand_camera("right"), area_threshold=250, corner_method="rect")
    t_hsv = _time_ms(hsv_ours.detect, object_frames, repeat)
    t_rect = _time_ms(hsv_rect.detect, object_frames, repeat)
    t_empty = _time_ms(hsv_ours.detect, empty_scene_frames * 3, repeat)
    print(f"hsv    ours (side-line corners), 3 objects:      {t_hsv.row()}")
    print(
        f"hsv    baseline minAreaRect corners, 3 objects:   {t_rect.row()}"
        f"  ratio {t_hsv.wall_min / t_rect.wall_min:.2f}"
    )
    print(f"hsv    ours, no object:                          {t_empty.row()}")
    worst = max(t_one.wall_min, t_aruco.wall_min, t_hsv.wall_min)
    goal = "met" if worst < 5.0 else "NOT met"
    print(f"goal < 5 ms wall per frame per detector (idle-core minimum, worst {worst:.2f} ms): {goal}\n")


def _summary(values: list[float]) -> str:
    return f"{statistics.mean(values):6.2f} {max(values):6.2f}" if values else "     -      -"


#: The renders of the ArUco accuracy table: label -> ``Scene.render``'s ``supersample``.
RENDERS = {"sim cam": None, "aliased": 1}


def bench_aruco_accuracy(distances, tilts, rolls, azimuths, renders=RENDERS) -> None:
    print(
        f"== ArUco pose error vs ground truth (5 cm marker; tilts {list(tilts)} towards azimuths "
        f"{list(azimuths)}, in-plane {list(rolls)}) =="
    )
    print(
        "distance | render  |   found | false |  pos mm mean  max | angle deg mean  max |"
        " over goal (5 mm, 2 deg)"
    )
    with Scene() as scene:
        truth_w = scene.add_marker(200, [0, 0, 0])
        det = ArucoDetector(scene.camera)
        for d in distances:
            for label, ss in renders.items():
                pos, ang, over, found, total, false = [], [], [], 0, 0, 0
                for tilt, roll, az in itertools.product(tilts, rolls, azimuths):
                    T = camera_pose(truth_w[:3, 3], d, tilt, az, roll)
                    total += 1
                    detections = det.detect(scene.render(T, ss))
                    false += any(m.marker_id != 200 for m in detections)
                    res = [m for m in detections if m.marker_id == 200]
                    if res:
                        found += 1
                        e = pose_error(res[0].T_camera_marker, np.linalg.inv(T) @ truth_w)
                        pos.append(e[0])
                        ang.append(e[1])
                        if e[0] >= 5.0 or e[1] >= 2.0:
                            over.append(f"t{tilt:g}/r{roll:g}/a{az:g}:{e[1]:.1f}")
                shown = " ".join(over[:4]) + (" ..." if len(over) > 4 else "")
                print(
                    f"  {d:4.2f} m | {label} | {found:3d}/{total:3d} | {false:5d} |      {_summary(pos)} |"
                    f"         {_summary(ang)} | {len(over):2d} {shown}"
                )
    print("(sim cam: the simulation's camera model; aliased: the plain renderer, for reference)\n")


def bench_hsv_accuracy(distances, tilts, rolls) -> None:
    print(f"== HSV pose error vs ground truth (top face centre; tilts {list(tilts)}, rolls {list(rolls)}) ==")
    print("object                 distance | corners | found |  pos mm mean  max | normal deg mean  max")
    with Scene(camera=baxter_hand_camera("right")) as scene:
        objects = {
            n: scene.add_object(n, xy, yaw)
            for n, xy, yaw in (
                ("screwdriver", (0, 0), 20),
                ("screws_box", (0.45, 0), 10),
                ("brackets_box", (-0.45, 0), -30),
            )
        }
        _hsv_rows(scene, objects, distances, tilts, rolls)
    # open boxes (rims of 5 and 10 mm walls): erode x2 wipes thin rims at oblique views (hsv.py)
    for wall in (0.005, 0.010):
        with Scene(camera=baxter_hand_camera("right")) as scene:
            top = scene.add_object("screws_box", (0.0, 0.0), 10, open_top=True, wall=wall)
            _hsv_rows(scene, {f"screws_box open {wall * 1000:.0f}mm": top}, distances, tilts, rolls)
    print()


def _hsv_rows(scene, objects, distances, tilts, rolls) -> None:
    dets = {m: HSVDetector(scene.camera, area_threshold=250, corner_method=m) for m in ("polygon", "rect")}
    for name, top in objects.items():
        for d in distances:
            frames = []
            for tilt, roll in itertools.product(tilts, rolls):
                T = camera_pose(top[:3, 3], d, tilt, 30, roll)
                frames.append((np.ascontiguousarray(scene.render(T)[:, :, ::-1]), np.linalg.inv(T) @ top))
            for method, det in dets.items():
                pos, normal, found = [], [], 0
                for bgr, truth in frames:
                    res = [o for o in det.detect(bgr) if o.name == name.split(" ")[0]]
                    if res:
                        found += 1
                        Tc = res[0].T_camera_object
                        pos.append(float(np.linalg.norm(Tc[:3, 3] - truth[:3, 3])) * 1000)
                        normal.append(math.degrees(math.acos(min(1.0, abs(float(Tc[:3, 2] @ truth[:3, 2]))))))
                label = "lines" if method == "polygon" else "minrect"
                print(
                    f"{name:22s}  {d:4.2f} m | {label:7s} | {found:2d}/{len(frames):2d} |"
                    f"      {_summary(pos)} |          {_summary(normal)}"
                )


#: The robot's actions whose views ``bench_cost`` renders: (arm, action, object ids).
PICKS = (("left", "get_pass", [200]), ("right", "get", [1]), ("left", "get_pass", [150]))


def _session_views() -> list[tuple]:
    """(camera, T_world_camera, object poses) of every distinct hand-camera view, sampled at 10 Hz
    (sim) while the simulated robot picks the table top, the screwdriver and a leg (the human
    presses the cuff whenever an arm waits for it). A view counts once while it stays the same
    (``World.frame_key``): the simulation renders a still view once."""
    from hrc_bridge.baxter.actions import Robot

    robot = Robot(seed=0)
    views, keys = [], {}
    try:
        for side, action, objects in PICKS:
            reply = robot.request(side, action, objects)
            end = robot.time + 120.0
            while (not reply.event.is_set() or robot.controllers[side].busy()) and robot.time < end:
                wait = robot.waits[side]
                if wait and robot.time - wait.setdefault("since", robot.time) > 0.5:
                    robot.press(side, "upper", 1)
                    robot.press(side, "upper", 0)
                    wait["since"] = robot.time + 1e9
                robot.step()
                if robot.world.steps % 10:
                    continue
                for arm in ("left", "right"):
                    key = robot.world.frame_key(arm)
                    if keys.get(arm) != key:
                        keys[arm] = key
                        world = robot.world
                        views.append((world.cameras[arm], world.camera_pose(arm), world.object_poses()))
    finally:
        robot.close()
    return views


def bench_cost(repeat: int) -> None:
    """ms per frame of the plain render, the simulation's camera model and a full 2x render."""
    from hrc_bridge.baxter.world import OBJECTS, Renderer
    from hrc_bridge.vision.camera import image_regions, render

    views = _session_views()
    renderer = Renderer([o.name for o in OBJECTS])
    print(
        f"== hand-camera frame cost in the session's scene ({len(views)} distinct views of both "
        f"cameras; min of {repeat} renders each) =="
    )
    print("   frame | views with markers | marker area | plain 1x (baseline) | sim camera       | full 2x")
    try:
        for scale in (1.0, 0.5):
            times: dict[str, list[float]] = {"1x": [], "sim": [], "2x": []}
            area, with_markers = [], 0
            for camera, T, poses in views:
                cam = camera.scaled(scale) if scale != 1.0 else camera
                renderer.set_poses(poses)
                windows = image_regions(cam, T, renderer.hulls)
                with_markers += bool(windows)
                covered = sum((u1 - u0) * (v1 - v0) for u0, v0, u1, v1 in windows)
                area.append(covered / (cam.width * cam.height))
                for label, fn in (
                    ("1x", lambda c=cam, T=T: render(renderer.client, T, c)),
                    ("sim", lambda c=cam, T=T: renderer.image(c, T)),
                    ("2x", lambda c=cam, T=T: render(renderer.client, T, c, supersample=2)),
                ):
                    best = math.inf
                    for _ in range(repeat):
                        t0 = time.perf_counter()
                        fn()
                        best = min(best, time.perf_counter() - t0)
                    times[label].append(best * 1000.0)
            base = statistics.mean(times["1x"])
            sim, full = (statistics.mean(times[k]) for k in ("sim", "2x"))
            print(
                f" {cam.width}x{cam.height} | {with_markers:8d}/{len(views):3d}      |"
                f"  {100 * statistics.mean(area):5.1f} %    | {base:6.2f} ms (1.00x)    |"
                f" {sim:6.2f} ms ({sim / base:4.2f}x) | {full:6.2f} ms ({full / base:4.2f}x)"
            )
    finally:
        renderer.close()
    print("(mean ms per frame over the views; marker area: the supersampled windows' share of the image)\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer views and timing runs")
    parser.add_argument("--only", choices=["timing", "aruco", "hsv", "cost"], help="run one part only")
    parser.add_argument(
        "--full-ssaa", action="store_true", help="ArUco table: add full 2x supersampled renders (slow)"
    )
    args = parser.parse_args(argv)
    distances = (0.15, 0.25, 0.35, 0.45, 0.6)
    tilts = (0, 30) if args.quick else (0, 20, 40, 60)
    rolls = (0, 30) if args.quick else (0, 15, 30, 45, 70)
    if args.only in (None, "timing"):
        bench_timing(3 if args.quick else 10)
    if args.only in (None, "aruco"):
        renders = {**RENDERS, "2x SSAA": 2} if args.full_ssaa else RENDERS
        if args.quick:
            bench_aruco_accuracy(distances, (0, 30), (0, 45), (30,), renders)
        else:
            sweep = ((0, 10, 15, 30, 45, 60), (0, 22.5, 45, 67.5, 90), (0, 30, 60, 90))
            bench_aruco_accuracy(distances, *sweep, renders)
    if args.only in (None, "hsv"):
        bench_hsv_accuracy(distances, tilts[:3], rolls[:3])
    if args.only in (None, "cost"):
        bench_cost(2 if args.quick else 3)
    return 0


if __name__ == "__main__":
    sys.exit(main())
