"""Helpers of the ROS 1 bridge tests (``import r1b_helpers``): a restartable rosmaster, the bridge."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import oracle

from hrc_bridge.testing.graph import Process, RosGraph

ROS_PY = "/usr/bin/python3"
# the bridge is a ROS node by protocol: it runs with ROS's Python packages made unimportable
NO_ROSPY = ("import runpy, sys\n"
            "for m in ('rospy', 'rosgraph', 'genpy', 'genmsg', 'roslib', 'rosbag'): sys.modules[m] = None\n"
            "sys.argv[0] = 'hrc-bridge'\n"
            "runpy.run_module('hrc_bridge', run_name='__main__', alter_sys=True)\n")


class RosMaster:
    """``rosmaster --core`` on a fixed free port; ``restart()`` keeps the port (same ROS_MASTER_URI)."""

    def __init__(self, tmp_path: Path) -> None:
        self.tmp_path = tmp_path
        self.port = oracle.free_port()
        self.env = oracle.ros_env(tmp_path, self.port)
        self.proc: subprocess.Popen | None = None
        self.starts = 0

    def start(self, timeout: float = 40.0) -> None:
        self.starts += 1
        log = open(self.tmp_path / f"rosmaster_{self.starts}.log", "wb")
        self.proc = subprocess.Popen(["/usr/bin/rosmaster", "--core", "-p", str(self.port)], env=self.env,
                                     stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        log.close()
        deadline = time.monotonic() + timeout
        while True:
            with socket.socket() as sock:
                if sock.connect_ex(("127.0.0.1", self.port)) == 0:
                    return
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"rosmaster did not start on port {self.port}")
            time.sleep(0.05)

    def stop(self) -> None:
        if self.proc is None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(5)
        self.proc = None

    def restart(self) -> None:
        self.stop()
        self.start()


class Ros1:
    """The two graphs of a test and the bridge between them."""

    def __init__(self, graph: RosGraph, master: RosMaster) -> None:
        self.graph = graph
        self.master = master
        self.bridge: Process | None = None

    @property
    def ros_env(self) -> dict[str, str]:
        return self.master.env

    def start_bridge(self, *args: str, wait: bool = True) -> Process:
        ros = {k: v for k, v in self.master.env.items() if k.startswith("ROS_")}
        argv = [sys.executable, "-c", NO_ROSPY, "ros1-bridge", "--interval", "0.1", *args]
        self.bridge = self.graph.spawn(argv, name="bridge", env=ros)
        if wait:
            self.bridge.wait_output("bridging ROS master", timeout=60)
        return self.bridge

    def ros_python(self, code: str, name: str, *args: str) -> Process:
        """Run ``code`` under Debian's Python with rospy and genpy classes of our packages."""
        env = oracle.base_env(self.master.env)
        return self.graph.spawn([ROS_PY, "-u", "-c", code, *args], name=name, env=env)

    def ros_tool(self, argv: list[str], timeout: float = 30) -> subprocess.CompletedProcess:
        return subprocess.run(argv, env=oracle.base_env(self.master.env), capture_output=True, text=True,
                              timeout=timeout)

    def wait_bridge(self, text: str, timeout: float = 15) -> str:
        assert self.bridge is not None
        return self.bridge.wait_output(text, timeout=timeout)


def wait_for(predicate, timeout: float = 10.0, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"{what} not reached within {timeout} s")


def wait_line(proc: Process, prefix: str, timeout: float = 15.0) -> str:
    """The first complete output line of ``proc`` starting with ``prefix``."""
    def find() -> str | None:
        out = proc.stdout()
        for line in out.splitlines(keepends=True):
            if line.startswith(prefix) and line.endswith("\n"):
                return line.rstrip("\n")
        return None

    try:
        return wait_for(find, timeout, f"{proc.name}: line {prefix!r}")
    except AssertionError:
        raise AssertionError(f"{proc.name}: no line {prefix!r}\n--- stdout\n{proc.stdout()}\n"
                             f"--- stderr\n{proc.stderr()[-3000:]}") from None
