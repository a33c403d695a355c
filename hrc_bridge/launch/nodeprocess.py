"""The process supervisor: run a :class:`LaunchConfig` (as roslaunch's ``nodeprocess``/``launch``).

:class:`Launcher` provides the launch's parameters (loaded into the parameter server running on the
graph, or an embedded :class:`hrc_bridge.transport.core.Core` when none runs: one server per
graph), starts one process group per node with its output prefixed by the node name, respawns,
stops the launch when a ``required`` node ends, and shuts down in order (SIGINT, then SIGTERM, then
SIGKILL, as roslaunch).
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from hrc_bridge.launch.config import LaunchConfig, LaunchError, NodeSpec
from hrc_bridge.transport.core import Core, param_server_up
from hrc_bridge.transport.exceptions import ROSException
from hrc_bridge.transport.params import ParamClient
from hrc_bridge.transport.session import get_session

__all__ = ["PARAM_SERVER_MODES", "Launcher", "free_port"]

#: ``auto``: load into the running server, embed one when none runs; ``running``: load into the
#: running one, fail when none runs; ``off``: leave parameters alone (no graph needed).
PARAM_SERVER_MODES = ("auto", "running", "off")
_GRAPH_ENV = ("HRC_BRIDGE_ZENOH_PORT", "HRC_BRIDGE_ZENOH_CONFIG", "HRC_BRIDGE_NS")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@dataclass
class _Proc:
    spec: NodeSpec
    popen: subprocess.Popen[bytes] | None = None
    restarts: int = 0
    respawn_at: float | None = None
    threads: list[threading.Thread] = field(default_factory=list)
    log: IO[str] | None = None


class Launcher:
    """Run a :class:`LaunchConfig`: parameters, processes, supervision and shutdown.

    Args:
        config: what to run.
        env: the environment of every process (default: ``os.environ``).
        isolated: pick a free loopback port for the Zenoh rendezvous (``HRC_BRIDGE_ZENOH_PORT``), so
            the launch forms a graph of its own.
        param_server: one of :data:`PARAM_SERVER_MODES` (default ``auto``).
        log_dir: also write each node's output to ``DIR/<node>.log``.
        out: where the launcher's lines and the nodes' screen output go (default: stdout).
        screen: show every node's stdout, whatever its ``output=`` says (``roslaunch --screen``).
        sigint_timeout, sigterm_timeout: how long shutdown waits after each signal.
        quiet: print nothing.
    """

    def __init__(
        self,
        config: LaunchConfig,
        *,
        env: Mapping[str, str] | None = None,
        isolated: bool = False,
        param_server: str = "auto",
        log_dir: str | os.PathLike[str] | None = None,
        out: IO[str] | None = None,
        screen: bool = False,
        sigint_timeout: float = 15.0,
        sigterm_timeout: float = 2.0,
        quiet: bool = False,
    ):
        if param_server not in PARAM_SERVER_MODES:
            raise ValueError(f"param_server must be one of {PARAM_SERVER_MODES}, not {param_server!r}")
        self.config = config
        self.env = dict(os.environ if env is None else env)
        if isolated:
            self.env["HRC_BRIDGE_ZENOH_PORT"] = str(free_port())
            self.env.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
        self.param_server = param_server
        self.log_dir = Path(log_dir) if log_dir else None
        self.out = out or sys.stdout
        self.screen = screen
        self.sigint_timeout, self.sigterm_timeout = sigint_timeout, sigterm_timeout
        self.quiet = quiet
        self.procs = [_Proc(spec) for spec in config.nodes]
        self.core: Core | None = None
        self.exit_reason = ""
        self.exit_code = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._saved_env: dict[str, str | None] = {}

    # --- output --------------------------------------------------------------------------------

    def say(self, text: str) -> None:
        if self.quiet:
            return
        with self._lock:
            try:
                self.out.write(text + "\n")
                self.out.flush()
            except (ValueError, OSError):
                pass

    def _pump(self, proc: _Proc, stream: IO[bytes], to_screen: bool) -> None:
        prefix = f"[{proc.spec.name.lstrip('/')}] "
        for raw in iter(stream.readline, b""):
            line = raw.decode(errors="replace").rstrip("\n")
            if proc.log is not None:
                try:
                    proc.log.write(line + "\n")
                    proc.log.flush()
                except (ValueError, OSError):
                    pass
            if to_screen:
                self.say(prefix + line)
        stream.close()

    # --- lifecycle -----------------------------------------------------------------------------

    def __enter__(self) -> Launcher:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def start(self) -> None:
        """Provide the parameters, then start every node.

        Raises:
            LaunchError: ``param_server="running"`` and no server runs, or loading failed.
        """
        if "HRC_BRIDGE_ZENOH_CONFIG" in self.env:
            self.say(f"[launch] graph: zenoh config {self.env['HRC_BRIDGE_ZENOH_CONFIG']}")
        else:
            port = self.env.get("HRC_BRIDGE_ZENOH_PORT", "7447")
            self.say(f"[launch] graph: HRC_BRIDGE_ZENOH_PORT={port} (tools join it with that variable)")
        for package in self.config.packages.values():
            self.say(f"[launch] package {package.describe()}")
        if self.param_server != "off":
            self._provide_params()
        for note in self.config.notes:
            self.say(f"[launch] {note}")
        for spec, why in self.config.skipped:
            self.say(f"[launch] skipping {spec.name} ({spec.pkg}/{spec.type}): {why}")
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
        for proc in self.procs:
            self._spawn(proc)

    def _join_graph(self) -> None:
        # This process's Zenoh session reads the graph configuration from the environment when it
        # first opens: set it before. (A session this process has already opened keeps its graph;
        # run the CLI in a subprocess to isolate.)
        for key in _GRAPH_ENV:
            self._saved_env.setdefault(key, os.environ.get(key))
            if key in self.env:
                os.environ[key] = self.env[key]
            else:
                os.environ.pop(key, None)

    def _provide_params(self) -> None:
        """Load the parameters into the graph's server, or embed one when none runs."""
        self._join_graph()
        session = get_session()
        if not param_server_up(session):
            if self.param_server == "running":
                raise LaunchError(
                    "no parameter server on the graph (start 'hrc-bridge core', or drop --no-core)"
                )
            self.core = Core(params=dict(self.config.params)).start()
            self.say(f"[launch] parameter server: none on the graph, serving {len(self.config.params)} "
                     "parameters from this launcher")
            return
        client = ParamClient(session)
        params = {k: v for k, v in self.config.params.items() if k != "/run_id"}
        try:
            for key in self.config.deleted:
                try:
                    client.request("delete", key)
                except KeyError:
                    pass
            for key, value in params.items():
                client.request("set", key, value=value)
        except ROSException as exc:
            raise LaunchError(f"cannot load the parameters into the running server: {exc}") from exc
        self.say(f"[launch] parameter server: the one running on the graph, {len(params)} parameters loaded")

    def _spawn(self, proc: _Proc) -> None:
        spec = proc.spec
        env = {**self.env, **spec.env, "PYTHONUNBUFFERED": "1"}
        if self.log_dir and proc.log is None:
            proc.log = open(self.log_dir / f"{spec.name.strip('/').replace('/', '-')}.log", "a")
        try:
            proc.popen = subprocess.Popen(
                spec.argv,
                env=env,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                start_new_session=True,
            )
        except OSError as exc:
            raise LaunchError(f"cannot start node {spec.name}: {exc}", spec.file, spec.line) from exc
        proc.respawn_at = None
        proc.threads = [
            threading.Thread(
                target=self._pump,
                args=(proc, proc.popen.stdout, self.screen or spec.output == "screen"),
                daemon=True,
            ),
            threading.Thread(target=self._pump, args=(proc, proc.popen.stderr, True), daemon=True),
        ]
        for thread in proc.threads:
            thread.start()
        self.say(f"[launch] started {spec.name} [pid {proc.popen.pid}]")

    def poll(self) -> bool:
        """Supervise once: reap, respawn, stop on required deaths. False once the launch is over."""
        now = time.monotonic()
        alive = False
        for proc in self.procs:
            popen = proc.popen
            if popen is None:
                if proc.respawn_at is not None and not self._stop.is_set():
                    if now >= proc.respawn_at:
                        proc.restarts += 1
                        self._spawn(proc)
                    alive = True
                continue
            code = popen.poll()
            if code is None:
                alive = True
                continue
            for thread in proc.threads:
                thread.join(timeout=1.0)
            proc.popen = None
            spec = proc.spec
            how = "finished cleanly" if code == 0 else f"died [pid {popen.pid}, exit code {code}]"
            self.say(f"[launch] process {spec.name} has {how}")
            if spec.required and not self._stop.is_set():
                self.exit_reason = f"required node {spec.name} exited with code {code}"
                self.exit_code = code if code > 0 else (0 if code == 0 else 1)
                self.say(f"[launch] {self.exit_reason}: stopping the launch")
                self._stop.set()
                return False
            if spec.respawn and not self._stop.is_set():
                proc.respawn_at = now + spec.respawn_delay
                self.say(f"[launch] respawning {spec.name} in {spec.respawn_delay:g} s")
                alive = True
        return alive and not self._stop.is_set()

    def spin(self, timeout: float | None = None, interval: float = 0.05) -> int:
        """Supervise until a required node ends, nothing is left running, stop(), or ``timeout``."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll():
            if deadline is not None and time.monotonic() >= deadline:
                self.exit_reason = f"timed out after {timeout:g} s"
                self.exit_code = 124
                break
            self._stop.wait(interval)
        if not self.exit_reason:
            self.exit_reason = "stopped" if self._stop.is_set() else "all processes have exited"
        return self.exit_code

    def stop(self) -> None:
        """Ask :meth:`spin` to return (thread- and signal-safe)."""
        self._stop.set()

    def shutdown(self) -> None:
        """Stop every process (SIGINT, SIGTERM, SIGKILL to each process group) and the Core."""
        self._stop.set()
        running = [(p, p.popen) for p in reversed(self.procs) if p.popen is not None]
        for step, sig, wait in (
            (0, signal.SIGINT, self.sigint_timeout),
            (1, signal.SIGTERM, self.sigterm_timeout),
            (2, signal.SIGKILL, 5.0),
        ):
            running = [(p, popen) for p, popen in running if popen.poll() is None]
            if not running:
                break
            if step:
                self.say(
                    f"[launch] {', '.join(p.spec.name for p, _ in running)} still running: sending {sig.name}"
                )
            for _, popen in running:
                _signal_group(popen, sig)
            deadline = time.monotonic() + wait
            while time.monotonic() < deadline and any(popen.poll() is None for _, popen in running):
                time.sleep(0.02)
        for proc in self.procs:
            if proc.popen is not None:
                proc.popen.poll()
                # the group may hold grandchildren that outlived their parent
                _signal_group(proc.popen, signal.SIGKILL)
            for thread in proc.threads:
                thread.join(timeout=1.0)
            if proc.log is not None:
                proc.log.close()
                proc.log = None
        if self.core is not None:
            try:
                self.core.stop()
            finally:
                self.core = None
        for key, value in self._saved_env.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        self._saved_env.clear()

    def process(self, name: str) -> subprocess.Popen[bytes] | None:
        """The running process of node ``name`` (None while it is dead or respawning)."""
        for proc in self.procs:
            if proc.spec.name == name or proc.spec.name == "/" + name.lstrip("/"):
                return proc.popen
        raise KeyError(name)

    def restarts(self, name: str) -> int:
        for proc in self.procs:
            if proc.spec.name == "/" + name.lstrip("/"):
                return proc.restarts
        raise KeyError(name)


def _signal_group(popen: subprocess.Popen[bytes], sig: signal.Signals) -> None:
    try:
        os.killpg(popen.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass

