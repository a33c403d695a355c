"""Library-level tests of the simulated robot (no transport): the arm controllers of actions.py.

Every pick here is closed-loop: the hand camera is rendered, the vision library detects the object,
the arm descends while re-estimating it, and the object moves only through contacts and the gripper
constraint (checked: no object ever jumps between two physics steps).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from hrc_bridge.baxter import actions as act
from hrc_bridge.baxter.layout import WORKSPACE_SPOTS


class Harness:
    """A Robot plus recorders: ArmState messages, cuff waits, and per-step object motion."""

    def __init__(self, **kwargs) -> None:
        self.robot = act.Robot(**kwargs)
        self.states: list[tuple[str, str, str, str]] = []
        self.robot.state_listeners.append(lambda *s: self.states.append(s))
        self.max_jump = 0.0
        self.track = False  # record the largest per-step object displacement (teleport check)
        self.auto_press: dict[str, str | None] = {"left": "upper", "right": "upper"}
        self._last = self._poses()

    def _poses(self) -> dict[str, np.ndarray]:
        w = self.robot.world
        return {n: np.asarray(w.object_pose(n)[0]) for n in w.objects}

    def step(self) -> None:
        r = self.robot
        for side in ("left", "right"):
            button = self.auto_press[side]
            if r.waits[side] and button and r.time - r.waits[side].setdefault("since", r.time) > 0.5:
                r.press(side, button, 1)
                r.press(side, button, 0)
                r.waits[side]["since"] = r.time + 1e9
        r.step()
        if not self.track:
            return
        poses = self._poses()
        for name, pos in poses.items():
            self.max_jump = max(self.max_jump, float(np.linalg.norm(pos - self._last[name])))
        self._last = poses

    def do(self, side: str, action: str, objects: list[int], timeout: float = 120.0, **kw) -> act.Reply:
        reply = self.robot.request(side, action, objects, **kw)
        end = self.robot.time + timeout
        while not reply.event.is_set():
            assert self.robot.time < end, f"{side} {action} {objects} did not reply"
            self.step()
        end = self.robot.time + 60
        while self.robot.controllers[side].busy() and self.robot.time < end:
            self.step()
        return reply

    def region(self, name: str) -> str:
        return self.robot.world.region(name)


@pytest.fixture(scope="module")
def harness():
    h = Harness(seed=3)
    yield h
    h.robot.close()


def test_listings_are_the_originals(harness):
    r = harness.robot
    assert r.request("left", "list_actions", []).response == "get, get_pass, home, pass, release"
    assert (
        r.request("right", "list_actions", []).response
        == "cleanup, get, get_pass, hold_leg, hold_top, home, pass, release"
    )
    assert (
        r.request("left", "list_objects", []).response
        == "[150] leg_1, [151] leg_2, [152] leg_3, [153] leg_4, [200] table_top"
    )
    assert (
        r.request("right", "list_objects", []).response == "[1] screwdriver, [2] screws_box, [3] brackets_box"
    )
    empty = act.Robot(objects={"left": {}, "right": {}})
    try:
        assert empty.request("left", "list_objects", []).response == ""
        reply = empty.request("left", "get", [150])
        empty.run_until(reply.event.is_set, 5)
        assert (reply.success, reply.response) == (False, act.OBJ_NOT_IN_DB)
    finally:
        empty.close()


def test_object_gate_and_unknown_action(harness):
    for objects in ([999], []):
        reply = harness.do("left", "get", objects)
        assert (reply.success, reply.response) == (False, act.OBJ_NOT_IN_DB)
    harness.states.clear()
    reply = harness.do("right", "fly", [1])
    assert (reply.success, reply.response) == (False, act.ACT_NOT_IN_DB)
    assert [s[1:] for s in harness.states] == [
        (harness.states[0][1], "fly", ""),
        ("WORKING", "fly", "screwdriver"),
        ("ERROR", "fly", "screwdriver"),
    ]
    # hold actions skip the gate, but the left arm has none
    reply = harness.do("left", "hold_leg", [60, 180])
    assert (reply.success, reply.response) == (False, act.ACT_NOT_IN_DB)


def test_get_pass_left_state_timeline_and_no_teleport(harness):
    harness.states.clear()
    harness.max_jump = 0.0
    harness.track = True
    harness._last = harness._poses()
    reply = harness.do("left", "get_pass", [200])
    harness.track = False
    assert (reply.success, reply.response) == (True, "")
    left = [s for s in harness.states if s[0] == "left"]
    assert left[0][2:] == ("get_pass", "")
    assert left[1:] == [
        ("left", "WORKING", "get_pass", "table_top"),
        ("left", "DONE", "get_pass", "table_top"),
    ]
    assert harness.region("table_top") == "workspace"
    # 10 ms steps: a jump of more than 3 cm between two steps (3 m/s) would be a teleport
    assert 0.0 < harness.max_jump < 0.03


def test_slipping_grasp_drops_the_screwdriver(harness):
    """The other injected faults are tested over the transport (test_baxter_process)."""
    reply = harness.do("right", "get", [1], faults=act.Faults(slip=1.0))
    assert (reply.success, reply.response) == (False, act.ACT_FAILED)
    assert harness.robot.controllers["right"].state == "ERROR"
    assert harness.region("screwdriver") == "right_pool"


def test_get_pass_screwdriver_no_teleport(harness):
    harness.max_jump = 0.0
    harness.track = True
    harness._last = harness._poses()
    reply = harness.do("right", "get_pass", [1])
    harness.track = False
    assert (reply.success, reply.response) == (True, "")
    assert harness.region("screwdriver") == "workspace"
    assert 0.0 < harness.max_jump < 0.03


def test_kill_by_lower_cuff(harness):
    harness.states.clear()
    r = harness.robot
    reply = r.request("right", "get_pass", [1])
    while r.controllers["right"].state != "WORKING":
        harness.step()
    for _ in range(300):  # 3 s into the action
        harness.step()
    r.press("right", "lower", 1)
    r.press("right", "lower", 0)
    r.run_until(reply.event.is_set, 30)
    assert (reply.success, reply.response) == (False, act.ACT_KILLED)
    right = [s[1] for s in harness.states if s[0] == "right"]
    assert right[-3:] == ["WORKING", "KILLED", "ERROR"]
    harness.do("right", "home", [])


def test_hold_with_request_timeouts(harness):
    """G5 fixed: the request's [first, second] ids are the cuff timeouts; no presses -> failure."""
    harness.auto_press["right"] = None
    r = harness.robot
    reply = r.request("right", "hold_leg", [2, 180])
    start = r.time
    r.run_until(reply.event.is_set, 30)
    assert (reply.success, reply.response) == (False, act.ACT_FAILED)
    assert r.time - start < 8.0  # 2 s timeout plus the motion, not 30 s
    harness.auto_press["right"] = "upper"
    reply = harness.do("right", "hold_top", [60, 180])
    assert (reply.success, reply.response) == (True, "")


def test_recovery_puts_the_part_back_and_busy_requests_queue(harness):
    """A pass nobody takes fails after 60 s; with recovery the left arm returns the part to the pool.
    A request sent meanwhile waits for the running one (and its recovery) without disturbing it."""
    harness.auto_press["left"] = None
    r = harness.robot
    harness.states.clear()
    first = r.request("left", "get_pass", [151], recovery=True)
    second = r.request("left", "home", [])
    r.run_until(first.event.is_set, 150)
    assert (first.success, first.response) == (False, act.ACT_FAILED)
    assert not second.event.is_set()
    r.run_until(second.event.is_set, 60)
    assert (second.success, second.response) == (True, "")
    left = [s[1:] for s in harness.states if s[0] == "left"]
    assert ("ERROR", "get_pass", "leg_2") in left
    assert left.index(("ERROR", "get_pass", "leg_2")) < left.index(("WORKING", "home", ""))
    assert harness.region("leg_2") == "left_pool"
    # without recovery the part stays in the gripper at the pass pose
    first = r.request("left", "get_pass", [151], recovery=False)
    r.run_until(first.event.is_set, 150)
    assert (first.success, first.response) == (False, act.ACT_FAILED)
    for _ in range(100):
        harness.step()
    assert harness.region("leg_2") == "left_gripper"
    harness.auto_press["left"] = "upper"
    harness.do("left", "release", [])
    harness.do("left", "home", [])


def test_a_hold_has_her_part_in_the_gripper_and_on_camera():
    """hold_leg with a leg on the workspace: after the grasp press the leg is in the right gripper
    (region, pose at the hand, rendered in the right hand camera's view) for the whole hold; after
    the release press it lies where it was. With no leg on the workspace the hold grasps nothing."""
    h = Harness(seed=5)
    try:
        r, w = h.robot, h.robot.world
        w.human_carry("leg_3", WORKSPACE_SPOTS["leg_3"])
        r.run_until(lambda: not w.human_busy("leg_3"), 30)
        for _ in range(50):
            r.step()
        before = np.asarray(w.object_pose("leg_3")[0])
        assert w.region("leg_3") == "workspace"
        h.auto_press["right"] = None
        reply = r.request("right", "hold_leg", [60, 180])
        assert r.run_until(lambda: r.waits["right"].get("wait") == "hold_start", 60)
        r.press("right", "upper", 1)
        r.press("right", "upper", 0)
        assert r.run_until(lambda: r.waits["right"].get("wait") == "hold_end", 30)
        assert w.region("leg_3") == "right_gripper"
        hand = np.asarray(w.robot.link_pose("right_gripper")[0])
        assert np.linalg.norm(np.asarray(w.object_pose("leg_3")[0]) - hand) < 0.03
        for _ in range(200):  # it stays there while she works
            r.step()
        assert w.region("leg_3") == "right_gripper"
        # the right hand camera sees it: its rendered view changes when the leg is taken away
        body = w.objects["leg_3"]
        pose = pb.getBasePositionAndOrientation(body, physicsClientId=w.client)
        assert "leg_3" in w.visible_objects(w.cameras["right"], w.camera_pose("right"))
        held_view = w.camera_image("right").astype(int)
        pb.resetBasePositionAndOrientation(body, [5, 5, 5], pose[1], physicsClientId=w.client)
        w._frames.clear()
        without = w.camera_image("right").astype(int)
        pb.resetBasePositionAndOrientation(body, pose[0], pose[1], physicsClientId=w.client)
        w._frames.clear()
        assert (np.abs(held_view - without).sum(axis=2) > 30).mean() > 0.1
        r.press("right", "upper", 1)
        r.press("right", "upper", 0)
        assert r.run_until(reply.event.is_set, 60) and reply.success
        assert w.region("leg_3") == "workspace"
        assert np.linalg.norm(np.asarray(w.object_pose("leg_3")[0]) - before) < 0.005
    finally:
        h.robot.close()
