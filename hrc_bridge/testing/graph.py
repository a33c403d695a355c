"""``ros_graph``: an isolated hrc_bridge graph for one test (pytest fixture).

Enable it with ``pytest_plugins = ["hrc_bridge.testing.graph"]`` in the top-level ``conftest.py``
(or ``from hrc_bridge.testing.graph import ros_graph`` in a test module). Each test gets:

- a free rendezvous port of its own (``ros_graph.port``), so tests run in parallel (xdist);
- ``ros_graph.env``: the environment for child processes (``HRC_BRIDGE_ZENOH_PORT`` set,
  ``HRC_BRIDGE_ZENOH_CONFIG`` removed, unbuffered output). The test process itself is switched to
  that graph too (its Zenoh session is reopened), so ``rospy.init_node`` in the test joins it;
- ``ros_graph.core``: a running ``Core`` (parameter server, ``/rosout_agg``) in the test process;
  ``ros_graph_nocore`` is the same without it (and without opening a session in the test process);
- ``ros_graph.spawn(argv, name=...)`` / ``ros_graph.python(code, name=...)``: start a child in its
  own process group, output captured to ``<tmp>/<name>.out``/``.err``; at teardown every child
  and its children get SIGTERM, then SIGKILL after 3 s, and the test process's default node,
  core and session are shut down.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

from hrc_bridge.transport import node as _node
from hrc_bridge.transport.core import Core
from hrc_bridge.transport.session import ENV_CONFIG, ENV_NS, ENV_PORT, close_session


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Process:
    """A child process of the graph with captured output."""

    def __init__(self, argv: Sequence[str], name: str, env: dict[str, str], tmp: Path,
                 cwd: str | os.PathLike | None = None) -> None:
        self.name = name
        self.argv = list(argv)
        self.out_path = tmp / f"{name}.out"
        self.err_path = tmp / f"{name}.err"
        with open(self.out_path, "wb") as out, open(self.err_path, "wb") as err:
            self.popen = subprocess.Popen(self.argv, env=env, stdout=out, stderr=err, cwd=cwd,
                                          stdin=subprocess.DEVNULL, start_new_session=True)

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def stdout(self) -> str:
        return self.out_path.read_text(errors="replace")

    def stderr(self) -> str:
        return self.err_path.read_text(errors="replace")

    def wait(self, timeout: float = 30.0) -> int:
        """Wait for exit; on timeout kill it and raise ``TimeoutError`` with its output."""
        try:
            return self.popen.wait(timeout)
        except subprocess.TimeoutExpired as exc:
            self.kill()
            raise TimeoutError(f"{self.name} did not exit within {timeout} s\n--- stdout\n{self.stdout()}"
                               f"\n--- stderr\n{self.stderr()}") from exc

    def wait_output(self, text: str, timeout: float = 15.0, stream: str = "stdout") -> str:
        """Wait until ``text`` appears in the output; returns the output (``TimeoutError`` if not)."""
        deadline = time.monotonic() + timeout
        read = self.stdout if stream == "stdout" else self.stderr
        while time.monotonic() < deadline:
            out = read()
            if text in out:
                return out
            if self.returncode is not None:
                out = read()
                if text in out:
                    return out
                break
            time.sleep(0.02)
        raise TimeoutError(f"{self.name}: {text!r} not seen (rc={self.returncode})\n--- stdout\n"
                           f"{self.stdout()}\n--- stderr\n{self.stderr()}")

    def signal(self, sig: int) -> None:
        try:
            os.killpg(self.popen.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    def terminate(self, timeout: float = 3.0) -> None:
        """SIGTERM the process group, SIGKILL after ``timeout``."""
        if self.popen.poll() is None:
            self.signal(signal.SIGTERM)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill()
        self.signal(signal.SIGKILL)

    def kill(self) -> None:
        self.signal(signal.SIGKILL)
        try:
            self.popen.wait(5)
        except subprocess.TimeoutExpired:
            pass


class RosGraph:
    """An isolated graph: port, env, children and (optionally) an in-process ``Core``."""

    def __init__(self, tmp_path: Path, *, core: bool = True) -> None:
        self.tmp_path = tmp_path
        self.port = free_port()
        self._saved = {k: os.environ.get(k) for k in (ENV_PORT, ENV_CONFIG, ENV_NS)}
        self.env = dict(os.environ)
        self.env.pop(ENV_CONFIG, None)
        self.env.pop(ENV_NS, None)
        self.env[ENV_PORT] = str(self.port)
        self.env["PYTHONUNBUFFERED"] = "1"
        self.processes: list[Process] = []
        _node.reset()
        close_session()
        os.environ.pop(ENV_CONFIG, None)
        os.environ.pop(ENV_NS, None)
        os.environ[ENV_PORT] = str(self.port)
        self.core: Core | None = Core().start() if core else None

    def spawn(self, argv: Sequence[str], name: str | None = None, env: dict[str, str] | None = None,
              cwd: str | os.PathLike | None = None) -> Process:
        """Start ``argv`` with the graph's env (plus ``env``); killed at teardown."""
        name = name or f"proc{len(self.processes)}"
        if argv and argv[0] == "hrc-bridge":  # the CLI of the interpreter running the tests
            argv = [sys.executable, "-m", "hrc_bridge", *argv[1:]]
        proc = Process(argv, name, {**self.env, **(env or {})}, self.tmp_path, cwd)
        self.processes.append(proc)
        return proc

    def python(self, code: str, name: str | None = None, args: Sequence[str] = (),
               env: dict[str, str] | None = None) -> Process:
        """Run Python ``code`` (this interpreter) as a child process."""
        return self.spawn([sys.executable, "-c", code, *args], name=name, env=env)

    def wait_for(self, predicate: Callable[[], Any], timeout: float = 10.0, what: str = "condition") -> Any:
        """Poll ``predicate`` until truthy; ``TimeoutError`` naming ``what`` otherwise."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = predicate()
            if value:
                return value
            time.sleep(0.02)
        raise TimeoutError(f"{what} not reached within {timeout} s")

    def close(self) -> None:
        for proc in self.processes:
            proc.signal(signal.SIGTERM)
        for proc in self.processes:
            proc.terminate()
        _node.reset()
        if self.core is not None:
            self.core.stop()
            self.core = None
        close_session()
        for key, value in self._saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


@pytest.fixture
def ros_graph(tmp_path: Path) -> Iterator[RosGraph]:
    """An isolated graph with a running ``Core``; see the module docstring."""
    graph = RosGraph(tmp_path, core=True)
    try:
        yield graph
    finally:
        graph.close()


@pytest.fixture
def ros_graph_nocore(tmp_path: Path) -> Iterator[RosGraph]:
    """An isolated graph without a ``Core`` (nothing opened in the test process)."""
    graph = RosGraph(tmp_path, core=False)
    try:
        yield graph
    finally:
        graph.close()
