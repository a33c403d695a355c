"""The detector nodes as real processes on the transport (Zenoh on loopback, a free port each).

Each test starts the node (``hrc-bridge aruco-detector`` / ``hsv-detector``) and a driver process
(tests/vision/vision_node_driver.py) that plays the robot: TF, CameraInfo and pybullet images.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hrc_bridge.vision.messages import matrix_from_quaternion

DRIVER = Path(__file__).with_name("vision_node_driver.py")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Graph:
    """Processes sharing one private Zenoh rendezvous port; all killed at the end."""

    def __init__(self, tmp_path: Path) -> None:
        self.env = dict(os.environ, HRC_BRIDGE_ZENOH_PORT=str(_free_port()), PYTHONUNBUFFERED="1")
        self.tmp = tmp_path
        self.procs: list[tuple[subprocess.Popen, Path]] = []

    def spawn(self, argv: list[str], name: str) -> subprocess.Popen:
        log = self.tmp / f"{name}.log"
        proc = subprocess.Popen(
            argv, env=self.env, stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True
        )
        self.procs.append((proc, log))
        return proc

    def drive(self, scenario: str, timeout: float = 60.0) -> dict:
        res = subprocess.run(
            [sys.executable, str(DRIVER), scenario],
            env=self.env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        lines = [ln for ln in res.stdout.splitlines() if ln.startswith("{")]
        assert res.returncode == 0 and lines, res.stdout[-2000:] + res.stderr[-2000:]
        return json.loads(lines[-1])

    def log(self, proc: subprocess.Popen) -> str:
        return next(log for p, log in self.procs if p is proc).read_text()

    def close(self) -> None:
        for proc, _ in self.procs:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(timeout=10)


@pytest.fixture
def graph(tmp_path):
    g = Graph(tmp_path)
    yield g
    g.close()


def test_aruco_node_answers_an_image_with_poses_in_base(graph):
    node = graph.spawn(["hrc-bridge", "aruco-detector", "--arm", "left"], "aruco")
    out = graph.drive("aruco")
    assert out["found"] and out["header_frame"] == "/base"
    (m,) = out["markers"]
    assert m["id"] == 200 and m["frame"] == "/base" and m["confidence"] == 1.0
    assert np.linalg.norm(np.subtract(m["position"], out["truth"])) < 0.005
    # aruco_ros axes in /base: y out of the marker face (up), x along the marker's top
    R = matrix_from_quaternion(m["orientation"])
    truth_R = np.array(out["truth_R"])
    assert R[:, 1] @ truth_R[:, 2] > 0.999 and R[:, 0] @ truth_R[:, 1] > 0.999
    assert len(m["corners"]) == 4 and np.allclose(np.mean(m["corners"], axis=0), m["center"])
    assert out["empty_array"]  # an image without markers still gets a (empty) MarkerArray
    assert out["results"] > 0 and out["result_encoding"] == "rgb8"
    assert node.poll() is None


def test_aruco_node_survives_bad_input(graph):
    # started the way the launch file does: name, remappings and private parameters on the command line
    argv = [
        "hrc-bridge",
        "aruco-detector",
        "__name:=baxter_aruco_left",
        "image:=/cameras/left_hand_camera/image",
        "camera_info:=/cameras/left_hand_camera/camera_info",
        "_marker_size:=0.05",
        "_reference_frame:=/base",
        "_camera_frame:=/left_hand_camera",
        "_image_is_rectified:=True",
    ]
    node = graph.spawn(argv, "aruco")
    out = graph.drive("aruco_bad")
    assert out["before_good"] == 0 and out["found"]
    assert node.poll() is None
    log = graph.log(node)
    assert "no camera_info received on /cameras/left_hand_camera/camera_info yet" in log
    assert "image is 320x200 but /cameras/left_hand_camera/camera_info says 640x400" in log
    assert "unsupported image encoding 'mono16'" in log
    assert "Traceback" not in log


def test_hsv_node_publishes_objects_in_base(graph):
    node = graph.spawn(["hrc-bridge", "hsv-detector", "--arm", "right"], "hsv")
    out = graph.drive("hsv_subscribers")
    assert out["found"] and out["header_frame"] == "/base"
    by_id = {m["id"]: m for m in out["markers"]}
    assert sorted(by_id) == [1, 2, 3]
    for object_id, name in ((1, "screwdriver"), (2, "screws_box"), (3, "brackets_box")):
        err = np.linalg.norm(np.subtract(by_id[object_id]["position"], out["truth"][name]))
        assert err < 0.010, (name, err)
        # the original's axes: z points down into the table (R @ M, M flips z)
        R = matrix_from_quaternion(by_id[object_id]["orientation"])
        assert R[2, 2] < -0.99
        assert by_id[object_id]["frame"] == "" and by_id[object_id]["confidence"] == 0.0
    assert out["rate_hz"] > 5  # the 50 Hz loop republishes the latest frame's result (loaded CI: > 5)
    assert out["thres"] > 0 and out["thres_encoding"] == "mono8"
    assert out["result"] > 0 and out["result_encoding"] == "bgr8"
    assert node.poll() is None


def test_hsv_node_skips_a_bad_objects_db_entry(graph):
    db = (
        "{screws_box: {id: 2, size: [0.111, 0.111], HSV: {H: [80, 130], S: [120, 216], V: [70, 146]}},"
        " broken: {id: 7, size: [0.1, 0.1], HSV: {H: [0, 300], S: [0, 255], V: [0, 255]}}}"
    )
    node = graph.spawn(["hrc-bridge", "hsv-detector", "--arm", "right", f"_objects_db:={db}"], "hsv")
    out = graph.drive("hsv")
    assert out["found"]
    assert [m["id"] for m in out["markers"]] == [2]
    assert out["thres"] == 0 and out["result"] == 0  # not subscribed: not published
    log = graph.log(node)
    assert "objects_db entry 'broken': H range [0, 300] is outside [0, 180]; object skipped" in log
    assert node.poll() is None


def test_cli_errors_are_one_line(graph):
    res = subprocess.run(
        ["hrc-bridge", "hsv-detector", "--rate", "0"],
        env=graph.env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert res.returncode == 2 and res.stderr.strip() == "hrc-bridge hsv-detector: --rate must be positive"
    res = subprocess.run(
        ["hrc-bridge", "aruco-detector", "--arm", "middle"],
        env=graph.env,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert res.returncode == 2 and "invalid choice: 'middle'" in res.stderr
