"""roslibjs (npm ``roslib``) in headless Debian Chromium against ``hrc-bridge rosbridge``.

The page (``web/roslibjs_test.html``) subscribes (JSON and CBOR), publishes, calls the robot
process's ``/action_provider/service_left`` (``list_actions``) and reads a parameter; the test
reads its results over the DevTools protocol. Needs ``make web-deps`` (Chromium and the npm
packages in ``.cache/web``); skipped without them.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import cdp
import pytest
from hrc_bridge.msgs.sensor_msgs.msg import Image
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge import rospy

ROOT = Path(__file__).resolve().parents[2]
ROSLIB = ROOT / ".cache" / "web" / "node_modules" / "roslib" / "build" / "roslib.min.js"
ROBOT_ARGS = ["--real-time-factor", "10", "--seed", "1"]

pytestmark = pytest.mark.skipif(not (cdp.available() and ROSLIB.exists()),
                                reason="needs chromium and .cache/web/node_modules/roslib (make web-deps)")


def test_roslibjs_in_chromium(rosbridge, ros_graph, tmp_path):
    robot = ros_graph.spawn(["hrc-bridge", "action-provider", *ROBOT_ARGS], name="robot")
    rospy.init_node("roslibjs_peer", anonymous=True, disable_signals=True)
    rospy.set_param("/web_test/greeting", "hello param")
    got: list[str] = []
    rospy.Subscriber("/web_out", String, lambda m: got.append(m.data))
    pub_in = rospy.Publisher("/web_in", String, queue_size=10)
    pub_img = rospy.Publisher("/web_img", Image, queue_size=10)
    image = Image(height=1, width=3, encoding="rgb8", step=9, data=bytes(range(10, 19)))
    image.header.stamp = rospy.Time(5, 6)
    rospy.wait_for_service("/action_provider/service_left", timeout=120)

    page = tmp_path / "web"
    page.mkdir()
    shutil.copy(Path(__file__).parent / "web" / "roslibjs_test.html", page / "index.html")
    shutil.copy(ROSLIB, page / "roslib.min.js")
    browser = cdp.Chromium(f"file://{page}/index.html?port={rosbridge.port}", tmp_path)
    try:
        browser.wait("window.results && window.results.connected", what="roslibjs connected")
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            pub_in.publish(String("hello from rospy"))
            pub_img.publish(image)
            r = browser.evaluate("JSON.stringify(window.results)")
            if got and '"received"' in r and '"cbor"' in r and '"service"' in r and '"param"' in r \
                    and '"topics"' in r:
                break
            time.sleep(0.2)
        results = browser.evaluate("window.results")
        assert results["errors"] == []
        assert got and got[0] == "hello from chromium"
        assert results["received"] == "hello from rospy"
        assert results["cbor"] == {"width": 3, "encoding": "rgb8", "isBytes": True,
                                   "data": list(range(10, 19)), "stamp": {"secs": 5, "nsecs": 6}}
        assert results["service"] == {"success": True, "response": "get, get_pass, home, pass, release"}
        assert results["param"] == "hello param"
        assert "/web_out" in results["topics"]["topics"]
        assert results["topics"]["types"][results["topics"]["topics"].index("/web_out")] == "std_msgs/String"
    finally:
        browser.close()
        robot.terminate()
