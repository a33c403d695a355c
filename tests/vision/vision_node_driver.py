"""Drive a running detector node over the transport, as the robot process would, and report.

Run as a separate process by test_vision_nodes.py (one process per graph: the transport's Zenoh
session belongs to its process): publishes ``/tf`` (base -> hand camera), CameraInfo and rendered
images of a pybullet scene, collects what the node publishes, and prints one JSON object on stdout.

    python vision_node_driver.py aruco|aruco_bad|hsv|hsv_subscribers
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np
from hrc_bridge.msgs.aruco_msgs.msg import MarkerArray
from hrc_bridge.msgs.sensor_msgs.msg import CameraInfo, Image
from hrc_bridge.msgs.tf2_msgs.msg import TFMessage

from hrc_bridge import rospy
from hrc_bridge.vision import messages
from hrc_bridge.vision.camera import baxter_hand_camera
from hrc_bridge.vision.sim import Scene, camera_pose

TIMEOUT = 20.0


class Rig:
    """Publishers of one hand camera, and the robot's TF."""

    def __init__(self, arm: str) -> None:
        self.arm = arm
        self.camera = baxter_hand_camera(arm)
        self.info = rospy.Publisher(f"/cameras/{arm}_hand_camera/camera_info", CameraInfo, queue_size=1)
        self.image = rospy.Publisher(f"/cameras/{arm}_hand_camera/image", Image, queue_size=1)
        self.tf = rospy.Publisher("/tf", TFMessage, queue_size=1)

    def send(self, T_base_camera, image, encoding="rgb8", info=True) -> None:
        if info:
            self.info.publish(messages.camera_info_message(self.camera))
        tf = messages.transform_stamped(T_base_camera, "base", f"{self.arm}_hand_camera", rospy.Time.now())
        self.tf.publish(messages.tf_message([tf]))
        self.image.publish(
            messages.array_to_image(image, encoding, rospy.Time.now(), f"/{self.arm}_hand_camera")
        )


def _markers(arr) -> list[dict]:
    return [
        {
            "id": m.id,
            "position": [m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z],
            "orientation": [
                m.pose.pose.orientation.x,
                m.pose.pose.orientation.y,
                m.pose.pose.orientation.z,
                m.pose.pose.orientation.w,
            ],
            "corners": [[p.x, p.y] for p in m.corners],
            "center": [m.center.x, m.center.y],
            "frame": m.header.frame_id,
            "confidence": m.confidence,
        }
        for m in arr.markers
    ]


def _until(pred, send, timeout: float = TIMEOUT, period: float = 0.15) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        send()
        time.sleep(period)
        if pred():
            return True
    return False


def aruco(bad: bool) -> dict:
    got: list = []
    rospy.Subscriber("/baxter_aruco_left/markers", MarkerArray, got.append)
    results: list = []
    rospy.Subscriber("/baxter_aruco_left/result", Image, results.append)
    rig = Rig("left")
    with Scene() as scene:
        truth = scene.add_marker(200, [0.7, 0.15, -0.05], yaw_deg=30)
        T = camera_pose(truth[:3, 3], 0.3, 15, 40, 10)
        img = scene.render(T)
    out: dict = {"truth": truth[:3, 3].tolist(), "truth_R": truth[:3, :3].tolist()}
    if bad:
        # images before any camera_info, of a wrong size, of an unsupported encoding; first wait
        # for the node's image subscription, or a slow start would swallow the bad images unseen
        _until(lambda: rig.image.get_num_connections() > 0, lambda: None)
        for _ in range(5):
            rig.send(T, img, info=False)
            time.sleep(0.1)
        for _ in range(3):
            rig.send(T, np.ascontiguousarray(img[::2, ::2]))
            time.sleep(0.1)
        mono16 = messages.array_to_image(img[:, :, 0], "mono8")
        mono16.encoding = "mono16"
        for _ in range(3):
            rig.image.publish(mono16)
            time.sleep(0.1)
        out["before_good"] = len([m for m in got if m.markers])
    ok = _until(lambda: any(m.markers for m in got), lambda: rig.send(T, img))
    out["found"] = ok
    full = [m for m in got if m.markers]
    if full:
        out["header_frame"] = full[-1].header.frame_id
        out["markers"] = _markers(full[-1])
    # an empty view: the array still comes, empty
    n = len(got)
    with Scene() as empty:
        blank = empty.render(T)
    _until(lambda: len(got) > n and not got[-1].markers, lambda: rig.send(T, blank))
    out["empty_array"] = bool(len(got) > n and not got[-1].markers)
    out["results"] = len(results)
    if results:
        out["result_encoding"] = results[-1].encoding
    return out


def hsv(subscribe_images: bool) -> dict:
    got: list = []
    rospy.Subscriber("/hsv_detector/objects", MarkerArray, got.append)
    thres: list = []
    result: list = []
    if subscribe_images:
        rospy.Subscriber("/hsv_detector/image_result_thres", Image, thres.append)
        rospy.Subscriber("/hsv_detector/image_result", Image, result.append)
    rig = Rig("right")
    with Scene(camera=rig.camera) as scene:
        truth = {
            name: scene.add_object(name, xy, yaw_deg=yaw)
            for name, xy, yaw in (
                ("screwdriver", (0.65, -0.3), 20),
                ("screws_box", (0.78, -0.3), 5),
                ("brackets_box", (0.65, -0.45), -10),
            )
        }
        T = camera_pose([0.7, -0.37, 0.0], 0.42, 5, 0, 0)
        img = scene.render(T)
    bgr = np.ascontiguousarray(img[:, :, ::-1])
    ok = _until(lambda: any(len(m.markers) >= 1 for m in got), lambda: rig.send(T, bgr, "bgr8"))
    # then a few more loop ticks (and the result images, when subscribed)
    n = len(got)
    _until(
        lambda: len(got) >= n + 10 and (not subscribe_images or (thres and result)),
        lambda: None,
        timeout=10.0,
        period=0.05,
    )
    out: dict = {"found": ok, "truth": {n: t[:3, 3].tolist() for n, t in truth.items()}}
    if got:
        out["header_frame"] = got[-1].header.frame_id
        out["markers"] = _markers(got[-1])
        out["rate_hz"] = _rate(got)
    out["thres"] = len(thres)
    out["result"] = len(result)
    if thres:
        out["thres_encoding"] = thres[-1].encoding
        out["result_encoding"] = result[-1].encoding if result else ""
    return out


def _rate(msgs: list) -> float:
    if len(msgs) < 3:
        return 0.0
    stamps = [m.header.stamp.to_sec() for m in msgs[-10:]]
    return (len(stamps) - 1) / max(stamps[-1] - stamps[0], 1e-9)


def main() -> int:
    scenario = sys.argv[1]
    rospy.init_node("vision_driver", disable_signals=True)
    time.sleep(0.3)
    if scenario in ("aruco", "aruco_bad"):
        out = aruco(scenario == "aruco_bad")
    else:
        out = hsv(scenario == "hsv_subscribers")
    print(json.dumps(out), flush=True)
    rospy.signal_shutdown("done")
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # the node is shut down and the report printed: skip interpreter teardown, where one run under
    # heavy load ended in SIGABRT (native threads racing finalisation), failing a passing check
    os._exit(code)
