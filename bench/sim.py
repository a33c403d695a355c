"""Robot simulation benchmark: real-time factor, per-action durations, and pick-up success rates.

Three parts (``--part`` selects; default: all):

``rtf``
    The robot process (``hrc-bridge action-provider --real-time-factor 0``: as fast as it can while
    anything moves, at most ``--still-factor`` 100x while nothing does, so idle phases measure that
    cap; its worker process renders the hand-camera frames; ``--robot-args`` adds options) on a
    private graph with both detector nodes subscribed to the hand cameras (so both cameras are
    streamed: rendered at 2 sim Hz while their view changes), first idle, then while both arms run
    ``get_pass`` actions concurrently. Prints sim seconds per wall second for each phase, and the
    same phases with no camera subscriber as the baseline measured in the same run.
``durations``
    In-process (no transport): the simulated duration of every action of both arms, beside the
    original's fixed delays that bound it (0.5 s reply delay, 0.25-0.5 s pass sleeps, 1 s hold
    sleeps) and the paper's budget of 649 s / 21 actions for a whole session.
``trials``
    In-process: ``get_pass`` of every object over ``--trials`` seeded scenes (object poses
    perturbed by up to 1.5 cm / 8 deg per seed), no injected faults; prints the success rate per
    object. The pick is closed-loop (rendered camera, detector, servoing, contact, constraint).

Run: ``python bench/sim.py`` (all, ~15 min on 2 idle cores), ``python bench/sim.py --part trials
--trials 20``.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

OBJECTS = {
    "left": [("table_top", 200), ("leg_1", 150), ("leg_2", 151), ("leg_3", 152), ("leg_4", 153)],
    "right": [("screwdriver", 1), ("screws_box", 2), ("brackets_box", 3)],
}


# -- in-process helpers ------------------------------------------------------------------------------


def run_action(
    robot, side: str, action: str, objects: list[int], press: str | None = "upper", timeout: float = 200.0
):
    """Run one request to completion (reply and the arm idle), pressing ``press`` at cuff waits."""
    reply = robot.request(side, action, objects)
    t0 = robot.time
    pressed_at = None
    while not reply.event.is_set() or robot.controllers[side].busy():
        if robot.waits[side] and press and pressed_at is None:
            pressed_at = robot.time + 1.0
        if pressed_at is not None and robot.time >= pressed_at:
            robot.press(side, press, 1)
            robot.press(side, press, 0)
            pressed_at = None
        if reply.event.is_set() and not robot.controllers[side].busy():
            break
        robot.step()
        if robot.time - t0 > timeout:
            break
    return reply, robot.time - t0


def part_durations() -> None:
    from hrc_bridge.baxter.actions import Robot

    robot = Robot(seed=0)
    sequence = [
        ("left", "home", []),
        ("left", "get_pass", [200]),
        ("left", "get_pass", [150, 151, 152, 153]),
        ("left", "get", [151]),
        ("left", "pass", [151]),
        ("left", "release", []),
        ("right", "get_pass", [1]),
        ("right", "get_pass", [2]),
        ("right", "get", [3]),
        ("right", "pass", [3]),
        ("right", "hold_leg", [60, 180]),
        ("right", "hold_top", [60, 180]),
        ("right", "cleanup", [1]),
        ("right", "cleanup", [2]),
        ("right", "cleanup", [3]),
        ("right", "release", []),
        ("right", "home", []),
    ]
    print("\n== per-action durations (simulated seconds; cuff pressed 1.0 s into each wait) ==")
    print(f"{'arm':6} {'action':10} {'objects':18} {'ok':5} {'sim s':>7} {'wall s':>7}  response")
    total = 0.0
    for side, action, objects in sequence:
        wall = time.monotonic()
        reply, sim = run_action(robot, side, action, objects)
        wall = time.monotonic() - wall
        total += sim
        row = f"{side:6} {action:10} {objects!s:18} {reply.success!s:5} {sim:7.1f} {wall:7.2f}"
        print(f"{row}  {reply.response!r}")
    robot.close()
    print(f"total {total:.1f} sim s for {len(sequence)} actions ({total / len(sequence):.1f} s each)")
    print(
        "original: every reply >= 0.5 s (fixed sleep); perception waits <= 2.9 s per stage; the paper's "
        "session: 649 s / 21 actions in A (30.9 s per action, human time included), 747 s / 14 in B."
    )


def part_trials(trials: int, only: list[str] | None = None) -> dict[str, float]:
    from hrc_bridge.baxter.actions import Robot

    print(f"\n== get_pass success over {trials} seeded scenes per object (no injected faults) ==")
    rates = {}
    for side, objs in OBJECTS.items():
        for name, oid in objs:
            if only and name not in only:
                continue
            ok = 0
            failures: dict[str, int] = {}
            wall = time.monotonic()
            for seed in range(trials):
                robot = Robot(seed=seed, scene_seed=1000 + seed)
                reply, _ = run_action(robot, side, "get_pass", [oid])
                done = reply.success and robot.world.region(name) in ("workspace", "human")
                ok += done
                print(
                    f"  {name} seed {seed}: {'ok' if done else reply.response or 'not in the workspace'}",
                    flush=True,
                )
                if not done:
                    failures[reply.response or "not in the workspace"] = failures.get(reply.response, 0) + 1
                robot.close()
            rates[name] = ok / trials
            print(
                f"{name:13} {ok:3d}/{trials} = {100 * ok / trials:5.1f} %  "
                f"({(time.monotonic() - wall) / trials:.1f} wall s per trial) {failures or ''}",
                flush=True,
            )
    total = sum(rates.values()) / max(1, len(rates))
    print(f"overall {100 * total:.1f} %  (goal: >= 95 % per object)")
    return rates


# -- process helpers ------------------------------------------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process and its live children (the render worker; Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    total = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    try:
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        children = []
    for child in children:
        try:
            total += _cpu_seconds(int(child))
        except (OSError, IndexError, ValueError):
            pass
    return total


def part_rtf(window: float, robot_args: list[str] | None = None) -> None:
    port = _free_port()
    env = dict(os.environ, HRC_BRIDGE_ZENOH_PORT=str(port), PYTHONUNBUFFERED="1")
    env.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
    os.environ.update(HRC_BRIDGE_ZENOH_PORT=str(port))
    tmp = Path(tempfile.mkdtemp(prefix="bench_sim_"))
    procs: list[subprocess.Popen] = []

    def spawn(name: str, argv: list[str]) -> subprocess.Popen:
        out = open(tmp / f"{name}.log", "wb")
        proc = subprocess.Popen(
            ["hrc-bridge", *argv], env=env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True
        )
        procs.append(proc)
        return proc

    from hrc_bridge.transport.core import Core

    core = Core().start()
    try:
        robot_proc = spawn("robot", ["action-provider", "--real-time-factor", "0", *(robot_args or [])])
        from hrc_bridge import rospy
        from hrc_bridge.msg import get_message_class, get_service_class

        rospy.init_node("bench_sim", argv=[], disable_signals=True)
        DoAction = get_service_class("human_robot_collaboration_msgs/DoAction")
        rospy.wait_for_service("/action_provider/service_right", timeout=60)
        clock = [0.0]
        rospy.Subscriber(
            "/clock",
            get_message_class("rosgraph_msgs/Clock"),
            lambda m: clock.__setitem__(0, m.clock.to_sec()),
        )
        DIO = get_message_class("baxter_core_msgs/DigitalIOState")
        press = {
            a: rospy.Publisher(f"/sim/digital_io/{a}_upper_button/state", DIO, queue_size=10)
            for a in ("left", "right")
        }

        def on_wait(arm, m):
            if json.loads(m.data):
                press[arm].publish(DIO(state=1))
                press[arm].publish(DIO(state=0))

        for arm in ("left", "right"):
            rospy.Subscriber(
                f"/sim/{arm}/waiting", get_message_class("std_msgs/String"), lambda m, a=arm: on_wait(a, m)
            )
        srv = {a: rospy.ServiceProxy(f"/action_provider/service_{a}", DoAction) for a in ("left", "right")}
        counts = {"aruco": 0, "hsv": 0}

        def measure(label: str, busy: bool, right_object: int = 2) -> float:
            s0, w0, c0 = clock[0], time.monotonic(), _cpu_seconds(robot_proc.pid)
            if busy:
                jobs = [("left", [150, 151, 152, 153]), ("right", [right_object])]
                threads = [threading.Thread(target=lambda a=a, o=o: srv[a]("get_pass", o)) for a, o in jobs]
                for t in threads:
                    t.start()
                for t in threads:
                    t.join()
                for a in ("left", "right"):
                    srv[a]("home", [])
            else:
                time.sleep(window)
            ratio = (clock[0] - s0) / (time.monotonic() - w0)
            cpu = _cpu_seconds(robot_proc.pid) - c0
            print(
                f"{label:52} {ratio:8.1f} x real time, {(clock[0] - s0) / max(cpu, 1e-6):8.1f} sim s per "
                f"robot CPU s ({clock[0] - s0:.1f} sim s)",
                flush=True,
            )
            return ratio

        print("\n== real-time factor of the robot process (as fast as it can) ==")
        print("(wall ratios depend on the machine's load; sim s per CPU s of the robot process and its")
        print(" render worker do not)")
        base_idle = measure("idle, no camera subscriber (baseline)", False)
        base_busy = measure("both arms get_pass, no camera subscriber (baseline)", True)
        spawn("aruco", ["aruco-detector", "--arm", "left"])
        spawn("hsv", ["hsv-detector", "--arm", "right"])
        rospy.Subscriber(
            "/baxter_aruco_left/markers",
            get_message_class("aruco_msgs/MarkerArray"),
            lambda m: counts.__setitem__("aruco", counts["aruco"] + 1),
        )
        rospy.Subscriber(
            "/hsv_detector/objects",
            get_message_class("aruco_msgs/MarkerArray"),
            lambda m: counts.__setitem__("hsv", counts["hsv"] + 1),
        )
        deadline = time.monotonic() + 60
        while (counts["aruco"] == 0 or counts["hsv"] == 0) and time.monotonic() < deadline:
            time.sleep(0.1)
        idle = measure("idle, both cameras streaming to the detectors", False)
        # the screws box was passed in the baseline phase: the right arm now brings the brackets box
        busy = measure("both arms get_pass, both cameras streaming", True, right_object=3)
        print(f"detector outputs received: aruco {counts['aruco']}, hsv {counts['hsv']}")
        print(
            f"ratios to the no-camera baseline: idle {idle / base_idle:.2f}, busy {busy / base_busy:.2f}; "
            f"goal >= 5x real time with both cameras: {'met' if min(idle, busy) >= 5 else 'NOT met'}"
        )
    finally:
        for proc in procs:
            try:
                os.killpg(proc.pid, 15)
            except ProcessLookupError:
                pass
        for proc in procs:
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, 9)
        core.stop()


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--part", choices=("rtf", "durations", "trials", "all"), default="all")
    parser.add_argument("--trials", type=int, default=20, help="seeded scenes per object (default 20)")
    parser.add_argument("--window", type=float, default=10.0, help="wall seconds of each idle measurement")
    parser.add_argument("--objects", nargs="*", help="trials: only these objects (default: all eight)")
    parser.add_argument(
        "--robot-args", default="", help="rtf: extra action-provider options, e.g. '--no-render-worker'"
    )
    args = parser.parse_args()
    if args.part in ("rtf", "all"):
        part_rtf(args.window, args.robot_args.split())
    if args.part in ("durations", "all"):
        part_durations()
    if args.part in ("trials", "all"):
        part_trials(args.trials, args.objects)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
