"""The live view in headless Chromium: of a recorded session (``hrc-bridge view --bag``, play
controls) and of a live one (``hrc-bridge launch supportive.launch``): the history table fills as
decisions arrive and the page's lower-cuff (error) button kills a hold. The live test saves a
screenshot in its tmp folder; ``HRC_BRIDGE_SCREENSHOT=PATH`` saves it there instead (the README's
docs/images/view.png is refreshed that way, on purpose)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import cdp
import pytest
from rb_helpers import hrc_bridge_exe, start_server

from hrc_bridge.bag import Bag
from hrc_bridge.testing.graph import free_port

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "bags" / "session_B.bag"

pytestmark = pytest.mark.skipif(not cdp.available(), reason="needs chromium (make web-deps)")


def test_view_of_a_recorded_session(ros_graph, tmp_path):
    with Bag(str(BAG)) as bag:
        decisions = [m for _, m, _ in bag.read_messages(topics=["/supportive_controller/decision"])]
    port = free_port()
    view = ros_graph.spawn([hrc_bridge_exe(), "view", "--port", str(port), "--bag", str(BAG), "--rate", "50",
                            "--paused"], name="view")
    view.wait_output("Live view at", timeout=60)
    browser = cdp.Chromium(f"http://127.0.0.1:{port}/", tmp_path)
    try:
        browser.wait("window.hrcView && hrcView.connected && hrcView.player",
                     what="page connected, player seen")
        assert browser.evaluate("hrcView.player.state") == "paused"
        browser.evaluate("document.getElementById('play').click()")
        browser.wait(f"hrcView.decisions.length >= {len(decisions)}", timeout=120,
                     what="every decision shown")
        rows = browser.evaluate("Array.from(document.querySelectorAll('#history tbody tr'))"
                                ".map(r => Array.from(r.cells).map(c => c.textContent))")
        assert rows == [[str(d.step), d.action, d.observation, f"{d.p_h:.2f}"] for d in decisions]
        browser.wait("hrcView.arms.right && hrcView.builder", what="ArmState and builder state shown")
        browser.evaluate("document.getElementById('restart').click()")
        browser.wait("hrcView.player.position < 5 || hrcView.player.state === 'playing'", what="restarted")
    finally:
        browser.close()
        view.terminate()


@pytest.mark.timeout(1200)  # a whole session's start on a loaded machine
def test_view_of_a_live_session(ros_graph, tmp_path):
    """The server on a free port of the session's graph serves the page."""
    screenshot = Path(os.environ.get("HRC_BRIDGE_SCREENSHOT", tmp_path / "view.png"))
    server = start_server(ros_graph)
    port = server.port
    env = {"HRC_BRIDGE_SESSIONS": str(tmp_path / "sessions")}
    launch = ros_graph.spawn([hrc_bridge_exe(), "launch", "supportive.launch", "condition:=A", "seed:=0",
                              "record:=false"], name="launch", env=env)
    browser = cdp.Chromium(f"http://127.0.0.1:{port}/", tmp_path)
    try:
        browser.wait("window.hrcView && hrcView.connected", what="page connected")
        browser.wait("hrcView.decisions.length >= 1", timeout=500, what="the first decision in the table")
        # the robot holds (Condition A): press the lower cuff (the error signal) on the page while it
        # holds; the builder may press the upper cuff (OK) first, then try the next hold
        holding = ("hrcView.arms.right && hrcView.arms.right.state === 'WORKING' && "
                   "hrcView.arms.right.action.startsWith('hold')")
        failed = None
        deadline = time.monotonic() + 600
        while failed is None and time.monotonic() < deadline:
            browser.wait(holding, timeout=max(1.0, deadline - time.monotonic()), what="the robot holding")
            browser.evaluate("document.getElementById('btn-right-lower').click()")
            browser.wait(f"!({holding})", timeout=120, what="the hold ended")
            failed = browser.wait("hrcView.decisions.find(d => d.action.startsWith('hold') "
                                  "&& d.observation === 'fail') || hrcView.arms.right.state === 'WORKING' "
                                  "|| hrcView.decisions.length > 12", timeout=120, what="the hold's decision")
            if not isinstance(failed, dict):
                failed = None
        assert failed is not None, "no hold was killed by the error button"
        assert failed["observation"] == "fail" and failed["p_h"] < failed["p_h_before"]
        rows = browser.evaluate("document.querySelectorAll('#history tbody tr').length")
        assert rows == browser.evaluate("hrcView.decisions.length") >= 2
        browser.wait("hrcView.images.left > 0 && hrcView.images.right > 0", timeout=120,
                     what="both hand-camera images drawn")
        browser.wait("hrcView.builder && hrcView.arms.left", what="builder and left arm shown")
        screenshot.parent.mkdir(parents=True, exist_ok=True)
        browser.screenshot(screenshot)
        assert screenshot.stat().st_size > 10_000
    finally:
        browser.close()
        launch.signal(2)
        launch.terminate(10)
        server.process.terminate()
    assert os.path.exists(screenshot) and time.time() - screenshot.stat().st_mtime < 600
