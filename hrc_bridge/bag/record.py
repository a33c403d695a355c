"""``bag record``: record topics of the graph (service calls included) into bags.

As ``rosbag record``: topics by name, ``-a`` (every topic, new ones as they appear), ``-e REGEX``,
``-x EXCLUDE``, ``--node NODE`` (the topics that node subscribes to), ``-O NAME``/``-o PREFIX``
(date-stamped names otherwise), ``--duration`` and ``--size`` (stop there; with ``--split``, start
the next file there, keeping at most ``--max-splits`` closed files), ``--bz2``/``--lz4``,
``--chunksize``, ``-l`` limit per topic, ``-b`` buffer, ``-p`` (publish each new file's name on
``begin_write``, a latched ``std_msgs/String``, as rosbag's ``--publish``). The bag is written as
``NAME.bag.active`` and renamed on close; SIGINT and SIGTERM close it cleanly. Each connection's
header is the publisher's as the C++ recorder stores it (``callerid, latching, md5sum,
message_definition, topic, type``), with the definition the publisher sent, so the bag is complete
even for types we do not ship.

Service calls are recorded too: an hrc_bridge service server mirrors each call on
``<service>/request`` and ``<service>/response`` (types ``<srv>Request``/``<srv>Response``) while
someone subscribes, so ``-a`` (or naming those topics) records them as messages.

Crash safety: the writer closes a chunk at least every ``flush_interval`` seconds (1 s) while
messages flow, and 0.2 s after they stop, and hands it to the OS, so a recorder killed with SIGKILL
leaves a ``.active`` from which ``bag reindex`` recovers everything but the last second at most.
Messages arrive on transport threads and are written by one writer thread through a queue
bounded in bytes (``-b``, 256 MB); when it overflows, messages are dropped, counted and reported,
never silently. A backlog (the disk or the CPU fell behind for a while) is written out in order;
once it is, the freed memory goes back to the OS (``malloc_trim`` where the C library has it), so
the recorder's memory follows what is queued instead of keeping its highest backlog for good.
"""

from __future__ import annotations

import argparse
import ctypes
import re
import signal
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.subcommands import Parser
from hrc_bridge.transport import clock, graph
from hrc_bridge.transport.session import close_session
from hrc_bridge.transport.topics import RawSubscriber

from .records import BagError
from .writer import Writer

#: a backlog of at least this many bytes is followed by a trim once it is written
TRIM_BACKLOG = 2 << 20


def _malloc_trim() -> Any:
    """glibc's ``malloc_trim`` (hand freed heap pages back to the OS), or ``None`` without it."""
    try:
        return ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):  # not glibc (musl, macOS): memory is returned as it is
        return None


_TRIM = _malloc_trim()


@dataclass
class RecordOptions:
    """What ``bag record`` takes (sizes in bytes, times in seconds)."""

    topics: list[str] = field(default_factory=list)
    all: bool = False
    regex: bool = False
    exclude: str | None = None
    name: str | None = None  # -O
    prefix: str | None = None  # -o
    duration: float | None = None
    split: bool = False
    max_size: int | None = None  # --size: the next split there, or the end of recording
    split_duration: float | None = None
    max_splits: int | None = None
    node: str | None = None
    publish: bool = False
    compression: str = "none"
    chunk_size: int = 768 * 1024
    limit: int | None = None
    buffer: int = 256 << 20
    quiet: bool = False
    flush_interval: float = 1.0


def output_base(options: RecordOptions, now: float | None = None) -> str:
    """The bag name without ``.bag``, as rosbag names it."""
    if options.name:
        return options.name.removesuffix(".bag")
    stamp = time.strftime("%Y-%m-%d-%H-%M-%S", time.localtime(now))
    if options.prefix:
        prefix = options.prefix.removesuffix(".bag")
        return prefix + stamp if prefix.endswith("/") else f"{prefix}_{stamp}"
    return stamp


class Recorder:
    """Subscribes, queues and writes; ``run()`` blocks until stopped (``stop()``, a signal, limits)."""

    def __init__(self, options: RecordOptions, ros_args: list[str] | None = None) -> None:
        if not (options.topics or options.all or options.node):
            raise BagError("no topics given (name topics, or use -a for all or --node NODE)")
        if options.split and not (options.max_size or options.split_duration):
            raise BagError("--split needs --size or --duration")
        self.options = options
        self._ros_args = list(ros_args or [])  # name:=value words for the node (__name:=, remaps)
        self._patterns = [re.compile(t) for t in options.topics] if options.regex else []
        self._exclude = re.compile(options.exclude) if options.exclude else None
        self._queue: deque[tuple[int, Any, bytes]] = deque()
        self._queued_bytes = 0
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._subs: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._done_topics: set[str] = set()
        self.dropped = 0
        self.written = 0
        self.files: list[Path] = []
        self._writer: Writer | None = None
        self._conns: dict[tuple, Any] = {}
        self._split_index = 0
        self._file_started = 0.0
        self._base = output_base(options)
        self._rospy: Any = None
        self._watcher: Any = None
        self._sim_clock: Any = None
        self._named = any(a.startswith("__name:=") for a in self._ros_args)
        self._names: list[str] = []
        self._node_name: str | None = None  # --node, resolved
        self._node_topics: set[str] = set()
        self._node_watcher: Any = None
        self._begin_write: Any = None  # -p
        self._closed_files: deque[Path] = deque()  # --max-splits
        self.size_reached = False
        self.error: str | None = None

    # which topics ---------------------------------------------------------------------------
    def wants(self, topic: str) -> bool:
        if self._exclude is not None and self._exclude.search(topic):
            return False
        if self.options.all or topic in self._node_topics:
            return True
        if self._patterns:
            return any(p.fullmatch(topic) for p in self._patterns)
        return topic in self._names

    def _subscribe(self, topic: str) -> None:
        with self._lock:
            if topic in self._subs or topic in self._done_topics:
                return
            self._subs[topic] = RawSubscriber(topic, self._on_message, queue_size=None)

    def _on_graph(self, event: str, info: Any) -> None:
        if event == "added" and self.wants(info.name):
            self._subscribe(info.name)

    def _on_node_graph(self, event: str, info: Any) -> None:
        """--node: a topic the node subscribes to is recorded from the moment it appears."""
        if event == "added" and info.node == self._node_name:
            self._node_topics.add(info.name)
            if self.wants(info.name):
                self._subscribe(info.name)

    # receiving (transport threads) ----------------------------------------------------------
    def _on_message(self, data: bytes, info: Any) -> None:
        stamp = self._stamp(info)
        with self._lock:
            if self._queued_bytes + len(data) > self.options.buffer:
                self.dropped += 1
                if self.dropped == 1 or self.dropped % 1000 == 0:
                    print(
                        f"hrc-bridge bag record: buffer full ({self.options.buffer >> 20} MB): "
                        f"dropped {self.dropped} messages so far",
                        file=sys.stderr,
                    )
                return
            self._queue.append((stamp, info, data))
            self._queued_bytes += len(data)
        self._wake.set()

    def _stamp(self, info: Any) -> int:
        clock = self._sim_clock
        if clock is not None:
            return clock().to_nsec()
        return round(info.receipt_time * 1e9) if info.receipt_time else time.time_ns()

    # writing (writer thread) ------------------------------------------------------------------
    def _open(self) -> None:
        opts = self.options
        base = f"{self._base}_{self._split_index}" if opts.split else self._base
        final = Path(base + ".bag")
        active = Path(str(final) + ".active")
        if final.parent and not final.parent.exists():
            raise BagError(f"{final.parent}: no such directory")
        self._writer = Writer(
            active, compression=opts.compression, chunk_threshold=opts.chunk_size, overwrite=True
        )
        self._writer.open()
        self._conns = {}
        self._file_started = time.monotonic()
        self.files.append(final)
        if not opts.quiet:
            print(f"Recording to '{final}'.", file=sys.stderr, flush=True)
        if self._begin_write is not None:
            self._begin_write.publish(String(data=str(final)))

    def _close(self) -> None:
        writer, self._writer = self._writer, None
        if writer is None:
            return
        writer.close()
        writer.path.rename(self.files[-1])

    def _check_num_splits(self) -> None:
        """rosbag's checkNumSplits, at each split: past ``--max-splits`` closed files, the oldest goes."""
        max_splits = self.options.max_splits
        if not max_splits:
            return
        self._closed_files.append(self.files[-1])
        while len(self._closed_files) > max_splits:
            oldest = self._closed_files.popleft()
            try:
                oldest.unlink()
            except OSError as exc:
                print(f"hrc-bridge bag record: cannot remove {oldest}: {exc}", file=sys.stderr)

    def _write(self, stamp: int, info: Any, data: bytes) -> None:
        opts = self.options
        topic = info.topic
        if topic in self._done_topics or self.size_reached:
            return
        if (
            opts.max_size
            and not opts.split
            and self._writer is not None
            and self._writer.bytes_written > opts.max_size
        ):  # rosbag's checkSize without --split: the bag is full, recording ends
            self.size_reached = True
            self._stop.set()
            return
        if (
            opts.split
            and self._writer is not None
            and self._writer.message_count
            and (
                (opts.max_size and self._writer.bytes_written > opts.max_size)
                or (opts.split_duration and time.monotonic() - self._file_started >= opts.split_duration)
            )
        ):
            self._close()
            self._check_num_splits()
            self._split_index += 1
        if self._writer is None:
            self._open()
        assert self._writer is not None
        key = (topic, info.type, info.md5sum, info.callerid, info.latched, info.definition)
        conn = self._conns.get(key)
        if conn is None:
            conn = self._conns[key] = self._writer.add_connection(
                topic,
                info.type,
                md5sum=info.md5sum,
                definition=info.definition,
                callerid=info.callerid,
                latching=info.latched,
            )
        if not self._writer.message_count:
            self._file_started = time.monotonic()  # a split file's duration counts from its first message
        self._writer.write(conn, stamp, data)
        self.written += 1
        if opts.limit is not None:
            n = self._counts[topic] = self._counts.get(topic, 0) + 1
            if n >= opts.limit:
                self._done_topics.add(topic)
                with self._lock:
                    sub = self._subs.pop(topic, None)
                if sub is not None:
                    sub.unregister()
                if not opts.all and not opts.regex and self._done_topics >= set(self._names):
                    self._stop.set()

    def _drain(self) -> int:
        """Write everything queued; returns the most bytes that were queued meanwhile."""
        most = 0
        while True:
            with self._lock:
                if not self._queue:
                    return most
                most = max(most, self._queued_bytes)
                stamp, info, data = self._queue.popleft()
                self._queued_bytes -= len(data)
            self._write(stamp, info, data)

    def _writer_loop(self) -> None:
        last_flush = last_data = time.monotonic()
        try:
            while not self._stop.is_set():
                woken = self._wake.wait(0.05)
                self._wake.clear()
                if self._drain() >= TRIM_BACKLOG and _TRIM is not None:
                    _TRIM(0)
                now = time.monotonic()
                if woken:
                    last_data = now
                # close the chunk every flush_interval while busy, and once things go quiet (0.2 s)
                due = now - last_flush >= self.options.flush_interval or now - last_data >= 0.2
                if self._writer is not None and due:
                    self._writer.flush()
                    last_flush = now
        except Exception as exc:  # a full disk or similar: stop, keep what was written
            self.error = f"{type(exc).__name__}: {exc}"
            self._stop.set()

    # lifecycle ---------------------------------------------------------------------------------
    def start(self) -> None:
        """Join the graph, open the bag, start the writer, then subscribe.

        Everything the callbacks use exists before the first subscription, so a latched message
        arriving at once (a late joiner) is recorded like any other.
        """
        opts = self.options
        self._rospy = rospy
        rospy.init_node(
            "record", argv=[sys.argv[0], *self._ros_args], anonymous=not self._named, disable_signals=True
        )
        sim = clock._clock()
        self._sim_clock = clock.get_rostime if sim is not None else None
        self._names = [rospy.resolve_name(t) for t in opts.topics] if not opts.regex else []
        self._node_name = rospy.resolve_name(opts.node) if opts.node else None
        if opts.publish:
            self._begin_write = rospy.Publisher("begin_write", String, latch=True, queue_size=1)
        self._open()  # the .active file exists from the start, as with rosbag record
        self._thread = threading.Thread(target=self._writer_loop, name="bag-record-writer", daemon=True)
        self._thread.start()
        if not opts.all and not opts.regex:
            for topic in self._names:
                if self.wants(topic):
                    self._subscribe(topic)
        if opts.all or opts.regex:
            self._watcher = graph.watch(self._on_graph, "pub")
        if self._node_name is not None:
            self._node_watcher = graph.watch(self._on_node_graph, "sub")

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()

    def run(self) -> int:
        """Record until stopped; returns the number of messages written."""
        self.start()
        deadline = None if self.options.duration is None else time.monotonic() + self.options.duration
        try:
            while not self._stop.is_set():
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    break
                self._stop.wait(0.1 if left is None else min(0.1, left))
        finally:
            self.finish()
        return self.written

    def finish(self) -> None:
        """Unsubscribe, write what is queued, close (and rename) the bag."""
        self._stop.set()
        for watcher in (self._watcher, self._node_watcher):
            if watcher is not None:
                watcher.close()
        with self._lock:
            subs, self._subs = list(self._subs.values()), {}
        for sub in subs:
            sub.unregister()
        thread = getattr(self, "_thread", None)
        if thread is not None:
            thread.join(timeout=30)
        try:
            if self.error is None:
                self._drain()
        finally:
            self._close()
            if self._begin_write is not None:
                self._begin_write.unregister()
            if self._rospy is not None:
                self._rospy.signal_shutdown("bag record done")
                close_session()


def options_from_args(argv: list[str]) -> tuple[RecordOptions, list[str]]:
    """``bag record``'s command line as options, plus the ROS ``name:=value`` arguments."""
    parser = Parser(
        prog="hrc-bridge bag record",
        description="Record topics of the graph (and service calls, mirrored on <service>/request and "
        "/response) into a bag. Stop with Ctrl-C (SIGINT) or SIGTERM: the bag is closed cleanly. "
        "ROS arguments (__name:=NODE, remaps) go to the recorder's node. Exits 1 if any message was dropped. "
        "Left out on purpose: --tcpnodelay and --udp (no TCP/UDP links here); not implemented: "
        "--repeat-latched, --snapshot/--trigger.",
    )
    parser.add_argument("topics", nargs="*", metavar="TOPIC")
    parser.add_argument("-a", "--all", action="store_true", help="record all topics")
    parser.add_argument("-e", "--regex", action="store_true", help="match topics using regular expressions")
    parser.add_argument("-x", "--exclude", metavar="EXCLUDE_REGEX", help="exclude topics matching the regex")
    parser.add_argument("-q", "--quiet", action="store_true", help="suppress console output")
    name = parser.add_mutually_exclusive_group()
    name.add_argument(
        "-o", "--output-prefix", metavar="PREFIX", help="prepend PREFIX to the date-stamped name"
    )
    name.add_argument("-O", "--output-name", metavar="NAME", help="record to NAME.bag")
    parser.add_argument(
        "--split", action="store_true", help="split the bag when maximum size or duration is reached"
    )
    parser.add_argument(
        "--max-splits",
        type=int,
        metavar="N",
        help="with --split: keep at most N closed bag files, erasing the oldest",
    )
    parser.add_argument(
        "--size",
        type=int,
        metavar="MB",
        help="record a bag of maximum size MB (with --split: split there)",
    )
    parser.add_argument(
        "--duration",
        metavar="SEC",
        help="record for SEC seconds (suffix m/h for minutes/hours); with --split: split every SEC",
    )
    parser.add_argument("--node", metavar="NODE", help="record all topics subscribed to by NODE")
    parser.add_argument(
        "-p",
        "--publish",
        action="store_true",
        help="publish the name of each new bag file on begin_write (std_msgs/String, latched)",
    )
    comp = parser.add_mutually_exclusive_group()
    comp.add_argument("-j", "--bz2", action="store_true", help="use bz2 compression")
    comp.add_argument("--lz4", action="store_true", help="use LZ4 compression")
    parser.add_argument(
        "--chunksize", type=int, default=768, metavar="KB", help="chunk size (default 768 KB)"
    )
    parser.add_argument(
        "-l", "--limit", type=int, metavar="NUM", help="only record NUM messages on each topic"
    )
    parser.add_argument(
        "-b",
        "--buffsize",
        type=int,
        default=256,
        metavar="MB",
        help="input queue size (default 256 MB); messages beyond it are dropped and counted",
    )
    ros_args = [a for a in argv if ":=" in a and not a.startswith("-")]
    args = parser.parse_args([a for a in argv if a not in ros_args])
    duration = _parse_duration(parser, args.duration) if args.duration else None
    opts = RecordOptions(
        topics=args.topics,
        all=args.all,
        regex=args.regex,
        exclude=args.exclude,
        name=args.output_name,
        prefix=args.output_prefix,
        split=args.split,
        max_size=(args.size << 20) if args.size else None,
        max_splits=args.max_splits if args.split else None,
        node=args.node,
        publish=args.publish,
        compression="bz2" if args.bz2 else "lz4" if args.lz4 else "none",
        chunk_size=args.chunksize << 10,
        limit=args.limit,
        buffer=args.buffsize << 20,
        quiet=args.quiet,
    )
    if args.split:
        opts.split_duration = duration
    else:
        opts.duration = duration
    if args.limit is not None and args.limit <= 0:
        parser.error("--limit must be positive")
    if args.size is not None and args.size <= 0:
        parser.error("--size must be positive")
    if args.max_splits is not None and args.max_splits <= 0:
        parser.error("--max-splits must be positive")
    if args.max_splits is not None and not args.split:
        print("hrc-bridge bag record: --max-splits is ignored without --split", file=sys.stderr)
    return opts, ros_args


def main(argv: list[str]) -> int:
    # take over SIGINT/SIGTERM at once (a shell's background job even inherits SIGINT ignored)
    stop_requested: list[int] = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop_requested.append(signum))
    opts, ros_args = options_from_args(argv)
    recorder = Recorder(opts, ros_args)
    for sig in (signal.SIGINT, signal.SIGTERM):
        if stop_requested:  # a signal came while we were parsing arguments
            recorder.stop()
        signal.signal(sig, lambda signum, frame: recorder.stop())
    n = recorder.run()
    if recorder.error:
        raise BagError(f"recording stopped: {recorder.error}")
    if not opts.quiet:
        files = ", ".join(str(f) for f in recorder.files) or "no bag (nothing received)"
        print(f"Recorded {n} messages to {files}; dropped {recorder.dropped}.", file=sys.stderr)
    return 1 if recorder.dropped else 0


def _parse_duration(parser: argparse.ArgumentParser, text: str) -> float:
    scale = {"s": 1.0, "m": 60.0, "h": 3600.0}
    try:
        if text[-1] in scale:
            return float(text[:-1]) * scale[text[-1]]
        return float(text)
    except (ValueError, IndexError):
        parser.error(f"--duration: not a duration: {text!r}")
        raise
