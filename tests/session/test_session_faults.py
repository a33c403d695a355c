"""Faults on a real session (robot process, detectors, builder, planner over Zenoh on loopback):
the robot process dies mid-session and launch respawns it; the planner dies and the robot stays up."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time

from hrc_bridge.launch import free_port

LAUNCH = textwrap.dedent("""
    <launch>
      <arg name="log_path"/>
      <include file="$(find hrc_bridge)/launch_scripts/modular_furniture.launch">
        <arg name="realtime" value="0"/>
      </include>
      <node pkg="hrc_bridge" type="builder" name="builder" output="screen" args="--condition A --seed 1"/>
      <node pkg="hrc_bridge" type="supportive-controller" name="supportive_controller" output="screen"
            args="$(arg log_path) faults --seed 1 --call-timeout 60 --service-timeout 60"/>
    </launch>
""")

STEP = re.compile(
    r"\[supportive_controller\] step (\d+): (.+?) -> (\S+) .*?(?:\[(\w+) (\w+) \[.*?\]: (.*)\])?$"
)
PID = re.compile(r"\[launch\] started /(\w+) \[pid (\d+)\]")


class Output:
    """The launcher's output, read in a thread, with waits on patterns."""

    def __init__(self, proc: subprocess.Popen):
        self.lines: list[str] = []
        self.cond = threading.Condition()
        self.thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self.thread.start()

    def _read(self, proc: subprocess.Popen) -> None:
        for raw in iter(proc.stdout.readline, b""):
            with self.cond:
                self.lines.append(raw.decode(errors="replace").rstrip("\n"))
                self.cond.notify_all()

    def wait_for(self, predicate, timeout: float, start: int = 0):
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                for i in range(start, len(self.lines)):
                    found = predicate(self.lines[i])
                    if found:
                        return i, found
                start = len(self.lines)
                left = deadline - time.monotonic()
                if left <= 0:
                    tail = "\n".join(self.lines[-30:])
                    raise AssertionError(f"timed out; last output:\n{tail}")
                self.cond.wait(left)


def _call_list_actions(env: dict[str, str]) -> subprocess.CompletedProcess:
    code = (
        "from hrc_bridge import rospy\n"
        "from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction\n"
        "rospy.init_node('probe', anonymous=True, disable_signals=True)\n"
        "rospy.wait_for_service('/action_provider/service_left', timeout=20)\n"
        "proxy = rospy.ServiceProxy('/action_provider/service_left', DoAction, timeout=20)\n"
        "print(proxy('list_actions', []).response)\n"
        "rospy.signal_shutdown('done')\n"
    )
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)


def test_robot_dies_and_respawns_then_planner_dies(tmp_path):
    launch_file = tmp_path / "faults.launch"
    launch_file.write_text(LAUNCH)
    env = {**os.environ, "HRC_BRIDGE_ZENOH_PORT": str(free_port())}
    env.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "hrc_bridge",
            "launch",
            "--sigint-timeout",
            "5",
            str(launch_file),
            f"log_path:={tmp_path}",
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    out = Output(proc)
    try:
        out.wait_for(lambda s: "started /supportive_controller" in s, 60)
        # the robot process dies while the planner's next call is in flight. A kill can also land
        # while the arm is still returning from an action the human already ended with the upper
        # cuff: that tail's failure belongs to a finished step, and the next call goes to the
        # respawned robot. So kill again at the next robot step until a call in flight fails.
        i, failed = 0, None
        for _attempt in range(4):
            i, m = out.wait_for(
                lambda s: (m := STEP.search(s)) and m.group(4) and m.group(3) != "fail" and m, 240, i
            )
            time.sleep(0.5)
            pids = {m.group(1): int(m.group(2)) for m in map(PID.search, list(out.lines)) if m}
            with out.cond:
                killed_at = len(out.lines)
            os.killpg(pids["modular_action_provider"], signal.SIGKILL)
            out.wait_for(lambda s: "respawning /modular_action_provider" in s, 30, killed_at)
            j, step = out.wait_for(
                lambda s: (m := STEP.search(s)) and (m.group(4) or m.group(3) == "fail") and m, 120, killed_at
            )
            if step.group(3) == "fail":
                failed = step
                break
            i = j
        assert failed is not None, "no robot call was in flight at any of the kills"
        # ... and after the respawn the session goes on: a later robot action succeeds
        _, m = out.wait_for(
            lambda s: (m := STEP.search(s)) and m.group(4) and m.group(3) != "fail" and m, 240, j + 1
        )
        assert int(m.group(1)) > int(failed.group(1))
        # the planner dies: the robot finishes or aborts its action and stays responsive
        os.killpg(pids["supportive_controller"], signal.SIGKILL)
        probe = _call_list_actions(env)
        assert probe.returncode == 0, probe.stderr
        assert "get_pass" in probe.stdout
        # the timer log survived the kill (written after every step)
        assert (tmp_path / "timer-faults.json").stat().st_size > 100
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode is not None
