"""The process's Zenoh session: loopback-only configuration and the rendezvous mesh.

Configuration, by environment (read when the session opens):

``HRC_BRIDGE_ZENOH_PORT``
    Rendezvous port on 127.0.0.1 (default 7447). Processes with the same port form one graph.
``HRC_BRIDGE_ZENOH_CONFIG``
    Path of a Zenoh JSON5 config file that replaces ours entirely (routers, other hosts, TLS...).
    Only ``timestamping`` is forced on, because latched topics need it.
``HRC_BRIDGE_NS``
    The ``bridge_ns`` chunk of data keys (default ``*``, zenoh-bridge-ros1's default).
``MALLOC_MMAP_THRESHOLD_`` / ``MALLOC_TRIM_THRESHOLD_``
    glibc's own allocator settings; when either is set, :func:`tune_allocator` leaves them alone.

The default topology needs no router and no ``core``: every process is a Zenoh
peer that listens on ``tcp/127.0.0.1:0``, with multicast scouting off and gossip on. Exactly one
process holds the rendezvous port: a process first tries to *listen* on it; if that fails (someone
holds it) it *connects* to it instead and gossip then links it directly to every other peer. The
connect endpoint is retried by Zenoh whenever its link drops, so when the holder exits the others
stay meshed, the next process to start takes the port over, and everybody reconnects to it.
``hrc-bridge core --router`` holds the port as a Zenoh router instead (for multi-host set-ups).
"""

from __future__ import annotations

import atexit
import ctypes
import json
import os
import re
import sys
import threading
import time
from typing import Any, NoReturn, Self

import zenoh

from hrc_bridge.transport.exceptions import TransportException

DEFAULT_PORT = 7447
ENV_PORT = "HRC_BRIDGE_ZENOH_PORT"
ENV_CONFIG = "HRC_BRIDGE_ZENOH_CONFIG"
ENV_NS = "HRC_BRIDGE_NS"

#: connect retries: after the rendezvous holder exits, the next process takes the port over and
#: reaches the others only when their retry fires, so the period bounds that discovery gap (a
#: 1 s period lost the first ~150 ms of a 1 kHz ``bag play`` after its 0.5 s ``--delay``); a
#: refused loopback connect every 200 ms costs nothing measurable
_RETRY = {"period_init_ms": 50, "period_max_ms": 200, "period_increase_factor": 1.5}


#: glibc ``mallopt`` parameters and our values (see :func:`tune_allocator`)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
MMAP_THRESHOLD = 16 << 20
TRIM_THRESHOLD = 32 << 20
_tuned = False


def tune_allocator() -> bool:
    """Keep large message buffers in the heap instead of fresh pages (glibc only; once per process).

    Every message is a new ``bytes`` (serialized payload, zenoh's copy, the received payload,
    an image's ``data``), and a 640x400 rgb8 image is 768 KB. With glibc's defaults a buffer that
    size is ``mmap``ed, or, after the first free, carved from the heap top, which is given back
    to the kernel (``brk``) as soon as 1.5 MB lie free there: either way every image lands on
    fresh pages, and their page faults cost more than the copy itself (measured: a publisher of
    768 KB images spent 210 us serializing and 420 us in ``put`` per image; 59 and 140 us with
    these settings). Buffers below 16 MB are therefore served from the heap, which keeps up to
    32 MB free before trimming; what a process frees stays reusable by it (its footprint is its
    peak, as with any long-running allocator). Not applied when the user set glibc's own
    ``MALLOC_MMAP_THRESHOLD_``/``MALLOC_TRIM_THRESHOLD_``; a no-op without glibc. Returns whether
    the settings were applied (now or earlier).
    """
    global _tuned
    if _tuned:
        return True
    if os.environ.get("MALLOC_MMAP_THRESHOLD_") or os.environ.get("MALLOC_TRIM_THRESHOLD_"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc
        return False
    mmap_ok = mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)
    _tuned = bool(mmap_ok) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    return _tuned


def zenoh_error(exc: BaseException) -> str:
    """A Zenoh error as one readable line (without the Rust source locations it appends)."""
    text = " ".join(str(exc).split())
    return re.sub(r" at /\S+?\.rs:\d+\.?", "", text).replace("[", "(").replace("]", ")")


def zenoh_port() -> int:
    """The rendezvous port from ``HRC_BRIDGE_ZENOH_PORT`` (default 7447)."""
    raw = os.environ.get(ENV_PORT, "").strip()
    if not raw:
        return DEFAULT_PORT
    try:
        port = int(raw)
    except ValueError as exc:
        raise TransportException(f"{ENV_PORT}={raw!r} is not a port number") from exc
    if not 0 < port < 65536:
        raise TransportException(f"{ENV_PORT}={port} is not a port number")
    return port


def bridge_ns() -> str:
    """The ``bridge_ns`` key chunk from ``HRC_BRIDGE_NS`` (default ``*``)."""
    ns = os.environ.get(ENV_NS, "").strip() or "*"
    if "/" in ns or any(c in ns for c in "#?$"):
        raise TransportException(f"{ENV_NS}={ns!r} must be a single key chunk")
    return ns


def peer_config(
    listen: list[str], connect: list[str], *, mode: str = "peer", connect_timeout_ms: int = -1
) -> dict[str, Any]:
    """Our Zenoh config as a dict: explicit endpoints, multicast off, gossip and timestamps on."""
    return {
        "mode": mode,
        "listen": {"endpoints": listen},
        "connect": {
            "endpoints": connect,
            "timeout_ms": connect_timeout_ms,
            "exit_on_failure": connect_timeout_ms >= 0,
            "retry": _RETRY,
        },
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": True}},
        "timestamping": {"enabled": True},
    }


def _open(cfg: dict[str, Any]) -> zenoh.Session:
    return zenoh.open(zenoh.Config.from_json5(json.dumps(cfg)))


def open_session() -> zenoh.Session:
    """Open a new session with the environment's configuration (see the module docstring)."""
    tune_allocator()
    path = os.environ.get(ENV_CONFIG, "").strip()
    if path:
        try:
            cfg = zenoh.Config.from_file(path)
            cfg.insert_json5("timestamping", json.dumps({"enabled": True}))
            return zenoh.open(cfg)
        except Exception as exc:
            raise TransportException(
                f"{ENV_CONFIG}={path}: cannot open zenoh session: {zenoh_error(exc)}") from exc
    port = zenoh_port()
    rendezvous = f"tcp/127.0.0.1:{port}"
    last: Exception | None = None
    for _ in range(5):
        try:
            return _open(peer_config([rendezvous], []))
        except Exception as exc:  # the port is held: join its holder
            last = exc
        try:
            return _open(peer_config(["tcp/127.0.0.1:0"], [rendezvous], connect_timeout_ms=1000))
        except Exception as exc:  # the holder vanished in between: try to take the port over
            last = exc
        time.sleep(0.05)
    try:  # keep retrying in the background rather than failing the node
        return _open(peer_config(["tcp/127.0.0.1:0"], [rendezvous]))
    except Exception as exc:
        raise TransportException(
            f"cannot open zenoh session on {rendezvous}: {zenoh_error(last or exc)}") from exc


def direct(callback: Any) -> zenoh.handlers.Callback:
    """A Zenoh callback run on the Zenoh thread itself.

    zenoh-python's default (``indirect``) runs Python callbacks on a *non-daemon* thread per
    declaration, which keeps the interpreter from exiting; ours are short and never block.
    """
    return zenoh.handlers.Callback(callback, indirect=False)


_lock = threading.Lock()
_session: zenoh.Session | None = None


_joined: tuple[zenoh.Session, float] | None = None


def get_session() -> zenoh.Session:
    """The process-wide session (opened on first use, closed at exit), shared by every Node."""
    global _session, _joined
    with _lock:
        if _session is None or _session.is_closed():
            _session = open_session()
            _joined = (_session, time.monotonic())
        return _session


def joined_at(session: zenoh.Session) -> float | None:
    """``time.monotonic()`` when the process-wide ``session`` was opened (``None`` for others)."""
    joined = _joined
    return joined[1] if joined is not None and joined[0] is session else None


#: seconds :func:`close_session` gives the transport's reader threads to leave Zenoh's receive calls
DRAIN_TIMEOUT = 1.0


def close_session() -> None:
    """Close the process-wide session (the next ``get_session`` opens a new one).

    Then wait (at most ``DRAIN_TIMEOUT`` in all) for the transport's reader threads (named
    ``hrc-*``) that the close released from Zenoh's receive calls. A thread still inside such a call
    when the interpreter finalises is ended by the runtime in a way that aborts the whole process
    ("FATAL: exception not rethrown", exit -6), so a rospy program that ends normally while
    messages still arrive would report a crash. Threads that wait in plain sockets or sleeps
    (``hrc-direct``, ``hrc-beacons``) are not waited for: nothing native stands in their way.
    """
    global _session
    with _lock:
        sess, _session = _session, None
    if sess is None:
        return
    try:
        sess.close()
    except Exception:  # closing twice or during interpreter shutdown
        return
    deadline = time.monotonic() + DRAIN_TIMEOUT
    current = threading.current_thread()
    for thread in threading.enumerate():
        if (thread is not current and thread.name.startswith("hrc-")
                and not thread.name.startswith(("hrc-direct", "hrc-beacons"))):
            thread.join(max(0.0, deadline - time.monotonic()))


atexit.register(close_session)


def exit_process(code: int) -> NoReturn:
    """End a process that used the transport, without interpreter finalisation.

    Finalising the interpreter while Zenoh's native threads are parked in receive calls sometimes
    aborts the process ("FATAL: exception not rethrown", exit -6) after all its work is done, so a
    clean run (a recording safely closed, say) would report a crash. The atexit handlers (node
    shutdown hooks, :func:`close_session`, which sends what is queued) run as usual and the output
    streams are flushed; only the finalisation is skipped.
    """
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


class PerSession:
    """One instance per Zenoh session, ``Cls.of(session)``; instances of closed sessions are dropped.

    Subclasses take the session as their only constructor argument and keep it as ``session``.
    """

    _instances: dict[int, Any]
    _class_lock: threading.Lock
    session: zenoh.Session

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._instances = {}
        cls._class_lock = threading.Lock()

    @classmethod
    def of(cls, session: zenoh.Session) -> Self:
        with cls._class_lock:
            found = cls._instances.get(id(session))
            if found is None or found.session is not session:  # ids of closed sessions are reused
                cls._instances = {k: v for k, v in cls._instances.items() if not v.session.is_closed()}
                found = cls._instances[id(session)] = cls(session)
            return found


class Beacons(PerSession):
    """zenoh-bridge-ros1 discovery: an empty put on every announced key once a second.

    One daemon thread per session (``Beacons.of(session)``); the bridge's QoS (BestEffort, Drop,
    Background). The thread ends when its session closes.
    """

    PERIOD = 1.0

    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self._keys: dict[str, int] = {}
        self._pubs: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None

    def add(self, key: str) -> None:
        with self._lock:
            self._keys[key] = self._keys.get(key, 0) + 1
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="hrc-beacons", daemon=True)
                self._thread.start()
        self._beacon(key)

    def remove(self, key: str) -> None:
        with self._lock:
            n = self._keys.get(key, 0) - 1
            if n > 0:
                self._keys[key] = n
                return
            self._keys.pop(key, None)
            pub = self._pubs.pop(key, None)
        if pub is not None:
            try:
                pub.undeclare()
            except Exception:  # session already closed
                pass

    def _beacon(self, key: str) -> None:
        try:
            pub = self._pubs.get(key)
            if pub is None:
                pub = self.session.declare_publisher(
                    key,
                    congestion_control=zenoh.CongestionControl.DROP,
                    priority=zenoh.Priority.BACKGROUND,
                    reliability=zenoh.Reliability.BEST_EFFORT,
                )
                with self._lock:
                    if key not in self._keys:
                        pub.undeclare()
                        return
                    self._pubs[key] = pub
            pub.put(b"")
        except Exception:  # session closing: beacons are best effort by nature
            pass

    def _run(self) -> None:
        while not self.session.is_closed():
            time.sleep(self.PERIOD)
            with self._lock:
                keys = list(self._keys)
            for key in keys:
                if self.session.is_closed():
                    return
                self._beacon(key)
