"""Helpers of the bag room's tests (importable as ``bag_helpers``; tests/bag is put on sys.path)."""

from __future__ import annotations

from pathlib import Path


def string_bytes(text: str) -> bytes:
    data = text.encode()
    return len(data).to_bytes(4, "little") + data


def write_small_bag(path: Path, compression: str = "none", n: int = 60, chunk_threshold: int = 1500) -> Path:
    """A small bag of ours (String, Int32, a latched ArmState) for robustness tests."""
    from hrc_bridge.bag import Writer
    from hrc_bridge.msg import get_message_class, serialize

    arm = get_message_class("human_robot_collaboration_msgs/ArmState")
    with Writer(path, compression=compression, chunk_threshold=chunk_threshold) as w:
        chat = w.add_connection("/chatter", "std_msgs/String", callerid="/talker")
        num = w.add_connection("/num", "std_msgs/Int32")
        state = w.add_connection(
            "/state", "human_robot_collaboration_msgs/ArmState", callerid="/action_provider", latching=True
        )
        for i in range(n):
            t = 1_000_000_000 * 50 + i * 10_000_000
            w.write(chat, t, string_bytes(f"message {i}"))
            w.write(num, t + 1, i.to_bytes(4, "little", signed=True))
            if i % 20 == 0:
                w.write(state, t + 2, serialize(arm(state="START", action="home", object="")))
    return path


class Processes:
    """Processes of one test on one private graph (a free rendezvous port); all killed at teardown."""

    def __init__(self, port: int, cwd: Path) -> None:
        import os

        self.env = dict(os.environ, HRC_BRIDGE_ZENOH_PORT=str(port), PYTHONUNBUFFERED="1")
        self.cwd = cwd
        self.procs: list = []

    def spawn(self, *argv: str):
        import subprocess

        proc = subprocess.Popen(
            list(argv),
            env=self.env,
            cwd=self.cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        self.procs.append(proc)
        return proc

    def bag(self, *args: str):
        import sys

        return self.spawn(sys.executable, "-m", "hrc_bridge", "bag", *args)

    def close(self) -> None:
        import os
        import signal

        for proc in self.procs:
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            proc.wait(timeout=10)
            for stream in (proc.stdout, proc.stderr):
                if stream:
                    stream.close()


def wait_for_line(proc, needle: str, timeout: float = 30.0) -> str:
    """Read ``proc``'s stderr until a line containing ``needle`` (fails on timeout or exit)."""
    import selectors
    import time

    sel = selectors.DefaultSelector()
    sel.register(proc.stderr, selectors.EVENT_READ)
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline:
        if sel.select(timeout=0.1):
            line = proc.stderr.readline()
            if not line:
                break
            seen.append(line)
            if needle in line:
                return line
    raise AssertionError(f"no {needle!r} from {proc.args}: {''.join(seen)[-2000:]}")
