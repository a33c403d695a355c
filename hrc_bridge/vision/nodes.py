"""The detector nodes: ``hrc-bridge aruco-detector`` and ``hrc-bridge hsv-detector``.

Same interfaces as the original's detector nodes:

- ``aruco_main``: ``aruco_ros/marker_publisher`` as ``baxter_aruco_<arm>``. Subscribes ``image`` and
  ``camera_info`` (remappable), publishes ``~markers`` (``aruco_msgs/MarkerArray``, the ScazLab
  variant, **also when empty**; header frame = ``reference_frame``, stamp = the image's),
  ``~result`` (rgb8, outlines and axes), ``~debug`` (mono8 adaptive threshold), ``~markers_list``
  (``std_msgs/UInt32MultiArray`` of ids) and TF ``reference_frame -> marker_<id>``. Parameters
  ``~marker_size`` (0.05), ``~reference_frame`` (``""`` = the camera frame), ``~camera_frame``,
  ``~image_is_rectified`` (True).
- ``hsv_main``: ``hsv_detector``. Subscribes ``~image`` and ``~camera_info`` (remappable), runs a
  50 Hz loop on the latest frame, and publishes ``~objects`` (MarkerArray), ``~image_result``
  (bgr8) and ``~image_result_thres`` (mono8) only while subscribed, plus TF
  ``reference_frame -> <object name>``. Parameters ``~reference_frame`` (``""`` = camera frame),
  ``~camera_frame``, ``~area_threshold`` (50), ``~objects_db`` (the original launch file's
  database when unset), ``~corner_method`` (``polygon``; ``rect`` = the original's corners).

Camera pose: both nodes subscribe ``/tf`` and ``/tf_static`` (``tf2_msgs/TFMessage``) and keep the
recent transforms of each edge (``vision.tf.TransformBuffer``); poses are composed with
``reference_frame <- camera_frame`` at the image's stamp (the nearest stored transform; the latest
for unstamped images), as the original does with TF.

Differences from the original, on purpose: the nodes never block at start-up waiting for
``camera_info`` (images are dropped with a warning until one arrives, and a later CameraInfo
replaces the model; a latched image that came before camera_info or its transform is used when
they arrive); bad input (an unsupported encoding, an image whose size is not the
camera_info's, an uncalibrated camera_info, a bad ``objects_db`` entry, a missing transform) gets a
one-line warning naming the problem (throttled) and the node keeps running; the ArUco node
publishes ``~markers`` for every image, with or without subscribers (free on Zenoh), so a late
subscriber sees the next frame's result. ``--arm`` fills in the launch files' remappings and
parameters for a standalone run.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np

from hrc_bridge import rospy
from hrc_bridge.msgs.aruco_msgs.msg import MarkerArray
from hrc_bridge.msgs.sensor_msgs.msg import CameraInfo, Image
from hrc_bridge.msgs.std_msgs.msg import UInt32MultiArray
from hrc_bridge.msgs.tf2_msgs.msg import TFMessage
from hrc_bridge.vision import messages
from hrc_bridge.vision.aruco import DEFAULT_MARKER_SIZE, ArucoDetector, to_gray
from hrc_bridge.vision.camera import PinholeCamera
from hrc_bridge.vision.hsv import DEFAULT_OBJECTS_DB, HSVDetector, parse_objects_db
from hrc_bridge.vision.tf import TransformBuffer, strip_frame

WARN_PERIOD = 5.0  # seconds between repeats of the same warning


class CameraInput:
    """Latest image, camera model from CameraInfo, and TF, for one detector node."""

    def __init__(self, rospy: Any, image_topic: str, info_topic: str, rectified: bool) -> None:
        self.rospy = rospy
        self.rectified = rectified
        self.tf = TransformBuffer()
        self.camera: PinholeCamera | None = None
        self.camera_frame_from_info = ""
        self._cond = threading.Condition()
        self._latest: Any = None
        self._fresh = False
        #: the latest image is latched and was dropped for want of camera_info or TF: offer it again
        #: when they come (a latched image can arrive before the latched camera_info and /tf_static)
        self._retry = False
        self.image_topic = rospy.resolve_name(image_topic)
        self.info_topic = rospy.resolve_name(info_topic)
        self._subs = [
            rospy.Subscriber(image_topic, Image, self._on_image, queue_size=1),
            rospy.Subscriber(info_topic, CameraInfo, self._on_info, queue_size=1),
            rospy.Subscriber("/tf", TFMessage, self._on_tf, queue_size=50),
            rospy.Subscriber("/tf_static", TFMessage, self._on_tf, queue_size=50),
        ]

    def _on_tf(self, msg: Any) -> None:
        self.tf.update(msg)
        self._offer_again()

    def _offer_again(self) -> None:
        """Mark the latest image new again if it was dropped for a missing input."""
        with self._cond:
            if self._retry and self._latest is not None:
                self._retry, self._fresh = False, True
                self._cond.notify_all()

    def _on_info(self, msg: Any) -> None:
        try:
            cam = PinholeCamera.from_camera_info(msg, self.rectified)
        except ValueError as exc:
            self.rospy.logwarn_throttle(WARN_PERIOD, f"{self.info_topic}: {exc}; camera_info ignored")
            return
        if cam != self.camera:
            self.rospy.loginfo(
                f"camera model from {self.info_topic}: {cam.width}x{cam.height} "
                f"fx={cam.fx:.1f} fy={cam.fy:.1f}"
            )
        self.camera = cam
        self.camera_frame_from_info = msg.header.frame_id
        self._offer_again()

    def _on_image(self, msg: Any) -> None:
        with self._cond:
            self._latest = msg
            self._fresh = True
            self._retry = False
            self._cond.notify_all()

    def next_image(self, timeout: float) -> Any:
        """The newest image not yet taken, waiting up to ``timeout`` s; None if none came."""
        with self._cond:
            if not self._fresh:
                self._cond.wait(timeout)
            if not self._fresh:
                return None
            self._fresh = False
            return self._latest

    def latest_image(self) -> tuple[Any, bool]:
        """(latest image or None, whether it is new since the last call)."""
        with self._cond:
            fresh, self._fresh = self._fresh, False
            return self._latest, fresh

    def to_array(self, msg: Any, convert: Any) -> np.ndarray | None:
        """Image as an array via ``convert``, or None after a warning naming the problem."""
        if self.camera is None:
            with self._cond:
                self._retry = msg is self._latest and _latched(msg)
            self.rospy.logwarn_throttle(
                WARN_PERIOD, f"no camera_info received on {self.info_topic} yet: dropping images"
            )
            return None
        try:
            img = convert(msg)
        except ValueError as exc:
            self.rospy.logwarn_throttle(WARN_PERIOD, f"{self.image_topic}: {exc}; image dropped")
            return None
        h, w = img.shape[:2]
        if (w, h) != (self.camera.width, self.camera.height):
            self.rospy.logwarn_throttle(
                WARN_PERIOD,
                f"{self.image_topic}: image is {w}x{h} but {self.info_topic} says "
                f"{self.camera.width}x{self.camera.height}; image dropped",
            )
            return None
        return img

    def reference_pose(self, reference_frame: str, camera_frame: str, msg: Any = None) -> np.ndarray | None:
        """T_reference_camera from TF at the image's stamp (nearest stored), or None after a warning."""
        if strip_frame(reference_frame) == strip_frame(camera_frame):
            return np.eye(4)
        stamp = None
        if msg is not None and (msg.header.stamp.secs or msg.header.stamp.nsecs):
            stamp = msg.header.stamp.secs + msg.header.stamp.nsecs * 1e-9
        T = self.tf.lookup(reference_frame, camera_frame, stamp)
        if T is None:
            with self._cond:
                self._retry = msg is not None and msg is self._latest and _latched(msg)
            self.rospy.logwarn_throttle(
                WARN_PERIOD,
                f"no transform {reference_frame} <- {camera_frame} on /tf yet: detections not published",
            )
        return T

    def stamp(self, msg: Any) -> Any:
        """The image's stamp, or now when it has none."""
        st = msg.header.stamp
        return st if (st.secs or st.nsecs) else self.rospy.Time.now()


def _latched(msg: Any) -> bool:
    """Whether ``msg`` came from a latched publisher (its rospy connection header says so)."""
    return getattr(msg, "_connection_header", {}).get("latching") == "1"


def _param(rospy: Any, name: str, default: Any) -> Any:
    return rospy.get_param(name, default)


def _as_bool(value: Any) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "yes", "on")
    return bool(value)


def _init(rospy: Any, name: str, argv: Sequence[str], remaps: dict[str, str]) -> None:
    """init_node with the command line plus default remappings (an explicit remap wins)."""
    explicit = {a.split(":=", 1)[0] for a in argv if ":=" in a}
    extra = [f"{src}:={dst}" for src, dst in remaps.items() if src not in explicit]
    rospy.init_node(name, argv=["hrc-bridge", *extra, *argv])


# ArUco ----------------------------------------------------------------------------------------------


def _aruco_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hrc-bridge aruco-detector",
        description=(
            "ArUco marker detector node (aruco_ros marker_publisher): DICT_ARUCO_ORIGINAL markers on "
            "'image' + 'camera_info' -> ~markers (aruco_msgs/MarkerArray, poses in ~reference_frame via "
            "/tf), ~result, ~debug, ~markers_list. ROS remappings (image:=/x) and _param:=value work."
        ),
    )
    p.add_argument(
        "--arm",
        choices=["left", "right"],
        help="defaults of the original launch file for this hand camera: node baxter_aruco_<arm>, "
        "image/camera_info from /cameras/<arm>_hand_camera, camera_frame /<arm>_hand_camera, "
        "reference_frame /base",
    )
    return p


def aruco_main(argv: list[str]) -> int:
    """``hrc-bridge aruco-detector``: run the ArUco node until shutdown."""
    args = _aruco_parser().parse_args(rospy.myargv(argv))
    arm = args.arm
    remaps = {}
    if arm:
        remaps = {
            "image": f"/cameras/{arm}_hand_camera/image",
            "camera_info": f"/cameras/{arm}_hand_camera/camera_info",
        }
    _init(rospy, f"baxter_aruco_{arm or 'left'}", argv, remaps)
    marker_size = float(_param(rospy, "~marker_size", DEFAULT_MARKER_SIZE))
    camera_frame = str(_param(rospy, "~camera_frame", f"/{arm}_hand_camera" if arm else ""))
    reference_frame = str(_param(rospy, "~reference_frame", "/base" if arm else ""))
    rectified = _as_bool(_param(rospy, "~image_is_rectified", True))
    if not marker_size > 0:
        rospy.logwarn(f"~marker_size must be positive, got {marker_size}; using {DEFAULT_MARKER_SIZE}")
        marker_size = DEFAULT_MARKER_SIZE

    cam_in = CameraInput(rospy, "image", "camera_info", rectified)
    pub_markers = rospy.Publisher("~markers", MarkerArray, queue_size=1)
    pub_result = rospy.Publisher("~result", Image, queue_size=1)
    pub_debug = rospy.Publisher("~debug", Image, queue_size=1)
    pub_list = rospy.Publisher("~markers_list", UInt32MultiArray, queue_size=1)
    pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=10)
    rospy.loginfo(
        f"ArUco detector: {cam_in.image_topic}, marker_size {marker_size} m, "
        f"reference_frame '{reference_frame or camera_frame}', camera_frame '{camera_frame}'"
    )
    detector: ArucoDetector | None = None
    while not rospy.is_shutdown():
        msg = cam_in.next_image(0.1)
        if msg is None:
            continue
        # detection runs on grey levels: the image's own channel order will do (no conversion)
        img = cam_in.to_array(msg, messages.image_to_array)
        if img is None:
            continue
        camera = cam_in.camera
        if camera is None:  # to_array has warned; set once, by the first CameraInfo
            continue
        if detector is None or detector.camera != camera:
            detector = ArucoDetector(camera, marker_size)
        cam_frame = camera_frame or cam_in.camera_frame_from_info
        ref_frame = reference_frame or cam_frame
        found = detector.detect(img)
        stamp = cam_in.stamp(msg)
        T_ref_cam = cam_in.reference_pose(ref_frame, cam_frame, msg)
        if T_ref_cam is not None:
            markers = []
            tfs = []
            for d in found:
                T = d.ros_pose_in(T_ref_cam)
                markers.append(
                    messages.marker_message(d.marker_id, T, d.corners, d.center, stamp, ref_frame, 1.0)
                )
                tfs.append(messages.transform_stamped(T, ref_frame, f"marker_{d.marker_id}", stamp))
            pub_markers.publish(messages.marker_array(markers, stamp, ref_frame))
            if tfs:
                pub_tf.publish(messages.tf_message(tfs))
        if pub_list.get_num_connections():
            pub_list.publish(UInt32MultiArray(data=[d.marker_id for d in found]))
        if pub_result.get_num_connections():
            rgb = messages.image_to_rgb(msg)
            pub_result.publish(messages.array_to_image(detector.draw(rgb, found), "rgb8", stamp, cam_frame))
        if pub_debug.get_num_connections():
            gray = to_gray(img)
            thres = cv2.adaptiveThreshold(gray, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, 7, 7)
            pub_debug.publish(messages.array_to_image(thres, "mono8", stamp, cam_frame))
    return 0


# HSV ------------------------------------------------------------------------------------------------


def _hsv_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hrc-bridge hsv-detector",
        description=(
            "HSV colour object detector node (the original hsv_detector): objects of ~objects_db on "
            "~image + ~camera_info -> ~objects (aruco_msgs/MarkerArray, poses in ~reference_frame via "
            "/tf), ~image_result, ~image_result_thres, at up to --rate Hz while subscribed. ROS "
            "remappings (hsv_detector/image:=/x) and _param:=value work."
        ),
    )
    p.add_argument(
        "--arm",
        choices=["left", "right"],
        help="defaults of the original launch file for this hand camera: image/camera_info from "
        "/cameras/<arm>_hand_camera, camera_frame /<arm>_hand_camera, reference_frame /base, "
        "area_threshold 250",
    )
    p.add_argument(
        "--rate", type=float, default=50.0, help="processing loop rate, Hz (default 50, as the original)"
    )
    return p


def _objects(rospy: Any) -> list:
    db = _param(rospy, "~objects_db", None)
    if db is None:
        db = DEFAULT_OBJECTS_DB
        rospy.loginfo("~objects_db not set: using the original launch file's objects")
    specs, warnings = parse_objects_db(db)
    for w in warnings:
        rospy.logwarn(f"{w}; object skipped")
    if not specs:
        rospy.logwarn("~objects_db has no valid object: nothing to detect")
    return specs


def hsv_main(argv: list[str]) -> int:
    """``hrc-bridge hsv-detector``: run the HSV node until shutdown."""
    args = _hsv_parser().parse_args(rospy.myargv(argv))
    if not args.rate > 0:
        print("hrc-bridge hsv-detector: --rate must be positive", file=sys.stderr)
        return 2
    arm = args.arm
    remaps = {}
    if arm:
        remaps = {
            "hsv_detector/image": f"/cameras/{arm}_hand_camera/image",
            "hsv_detector/camera_info": f"/cameras/{arm}_hand_camera/camera_info",
        }
    _init(rospy, "hsv_detector", argv, remaps)
    camera_frame = str(_param(rospy, "~camera_frame", f"/{arm}_hand_camera" if arm else ""))
    reference_frame = str(_param(rospy, "~reference_frame", "/base" if arm else ""))
    try:
        area_threshold = int(_param(rospy, "~area_threshold", 250 if arm else 50))
    except (TypeError, ValueError):
        rospy.logwarn("~area_threshold must be an integer; using 50")
        area_threshold = 50
    corner_method = str(_param(rospy, "~corner_method", "polygon"))
    if corner_method not in ("polygon", "rect"):
        rospy.logwarn(f"~corner_method must be 'polygon' or 'rect', got '{corner_method}'; using 'polygon'")
        corner_method = "polygon"
    if not camera_frame:
        rospy.logwarn("~camera_frame is not set: using the frame_id of camera_info")
    specs = _objects(rospy)

    node = HsvNode(rospy, specs, area_threshold, corner_method, camera_frame, reference_frame)
    rate = rospy.Rate(args.rate)
    while not rospy.is_shutdown():
        node.step()
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break
    return 0


class HsvNode:
    """The HSV node's state: its input, outputs and the latest frame's detections."""

    def __init__(
        self,
        rospy: Any,
        specs: list,
        area_threshold: int,
        corner_method: str,
        camera_frame: str,
        reference_frame: str,
    ) -> None:
        self.rospy = rospy
        self.specs, self.area_threshold, self.corner_method = specs, area_threshold, corner_method
        self.camera_frame, self.reference_frame = camera_frame, reference_frame
        self.input = CameraInput(rospy, "~image", "~camera_info", True)
        self.pub_objects = rospy.Publisher("~objects", MarkerArray, queue_size=1)
        self.pub_result = rospy.Publisher("~image_result", Image, queue_size=1)
        self.pub_thres = rospy.Publisher("~image_result_thres", Image, queue_size=1)
        self.pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=10)
        self.detector: HSVDetector | None = None
        self.found: list = []
        self.frame: tuple[np.ndarray, Any] | None = None  # (bgr, message) of the latest good image
        rospy.loginfo(
            f"HSV detector: {self.input.image_topic}, objects {[o.name for o in specs]}, "
            f"area_threshold {area_threshold}, corners '{corner_method}'"
        )

    def step(self) -> None:
        """One loop tick: detect on a new frame, publish the latest result, only while subscribed."""
        wanted = (
            self.pub_objects.get_num_connections()
            or self.pub_result.get_num_connections()
            or self.pub_thres.get_num_connections()
        )
        if not wanted:
            return
        msg, fresh = self.input.latest_image()
        if msg is not None and fresh:
            bgr = self.input.to_array(msg, messages.image_to_bgr)
            camera = self.input.camera
            if bgr is not None and camera is not None:  # to_array has warned when no camera yet
                if self.detector is None or self.detector.camera != camera:
                    self.detector = HSVDetector(camera, self.specs, self.area_threshold, self.corner_method)
                self.found = self.detector.detect(bgr)
                self.frame = (bgr, msg)
        if self.frame is not None:
            self.publish(*self.frame)

    def publish(self, bgr: np.ndarray, msg: Any) -> None:
        """Publish the latest detections (every tick, as the original's 50 Hz loop)."""
        cam_frame = self.camera_frame or self.input.camera_frame_from_info
        ref_frame = self.reference_frame or cam_frame
        now = self.rospy.Time.now()
        if self.pub_objects.get_num_connections():
            T_ref_cam = self.input.reference_pose(ref_frame, cam_frame, msg)
            if T_ref_cam is not None:
                # as the original: the array header carries frame and stamp, the markers' own
                # headers and confidence stay empty
                poses = [d.pose_in(T_ref_cam) for d in self.found]
                markers = [
                    messages.marker_message(d.object_id, T, d.corners, d.center)
                    for d, T in zip(self.found, poses, strict=True)
                ]
                self.pub_objects.publish(messages.marker_array(markers, now, ref_frame))
                if self.found:
                    tfs = [
                        messages.transform_stamped(T, ref_frame, d.name, now)
                        for d, T in zip(self.found, poses, strict=True)
                    ]
                    self.pub_tf.publish(messages.tf_message(tfs))
        stamp = self.input.stamp(msg)
        if self.pub_result.get_num_connections() and self.detector is not None:
            out = self.detector.draw(bgr, self.found)
            self.pub_result.publish(messages.array_to_image(out, "bgr8", stamp, cam_frame))
        if self.pub_thres.get_num_connections() and self.detector is not None:
            if self.detector.last_mask is not None:
                self.pub_thres.publish(
                    messages.array_to_image(self.detector.last_mask, "mono8", stamp, cam_frame)
                )
