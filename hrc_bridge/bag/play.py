"""``bag play``: publish the messages of bags onto the graph with their original timing.

As ``rosbag play``: ``--rate``, ``--start``/``-s``, ``--duration``/``-u``, ``--loop``/``-l``,
``--clock`` with ``--hz``, ``--topics``, remapping ``old:=new``, ``--pause`` and keyboard control
on a terminal (space pauses and resumes, ``s`` steps one message while paused), ``--immediate``,
``--delay``/``-d`` (wait after advertising, so subscribers connect), ``--wait-for-subscribers``,
``--skip-empty SEC`` (a gap of more than SEC seconds between messages is skipped),
``--prefix``/``-p`` (prefixes every output topic), ``--quiet``, ``--keep-alive``. On a terminal the
status line is rosbag's (`` [RUNNING]  Bag Time: ...   Duration: <played> / <length>``).
Several bags are merged in time order (the C++ player's full sort). Messages are published as the
bag's raw bytes with the connection's own type, md5 and definition, so types we do not know still
replay; latched connections are re-latched.

Timing: each message is due at ``wall start + (stamp - bag start) / rate`` on the monotonic
``perf_counter`` clock. A read-ahead thread reads, copies and looks up the next messages (up to
:data:`AHEAD` messages or :data:`AHEAD_BYTES`) while the player waits, so a slow chunk (bz2, a disk
miss) never delays a publication; the player sleeps until :data:`SPIN` before the due time, then
spins, and between waking up and publishing does nothing but compare the clock. During timed play
the objects that exist are frozen out of the garbage collector (a full collection of them takes
tens of ms) and the interpreter's thread switch interval is shortened, so neither the collector nor
the read-ahead thread holding the GIL can make a message late.
"""

from __future__ import annotations

import contextlib
import gc
import heapq
import os
import select
import struct
import sys
import termios
import threading
import time
import tty
from array import array
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from hrc_bridge import rospy
from hrc_bridge.msg import any_msg_class, full_text, md5sum
from hrc_bridge.subcommands import Parser
from hrc_bridge.transport import graph, keys
from hrc_bridge.transport.session import close_session, get_session

from .reader import Connection, Reader
from .records import BagError

SPIN = 0.0005  # the last stretch before a message is due is spun, not slept
AHEAD = 1000  # messages read ahead of the schedule at most ...
AHEAD_BYTES = 64 << 20  # ... and bytes
_SWITCH_INTERVAL = 0.0002  # GIL hand-over during timed play (the default 5 ms would be lateness)
Publish = Callable[[bytes], None]
Item = tuple[float, Publish, bytes]  # (due offset from the schedule's start in s, publisher, data)


@dataclass
class PlayOptions:
    """What ``bag play`` takes (times in seconds)."""

    rate: float = 1.0
    start: float = 0.0
    duration: float | None = None
    loop: bool = False
    immediate: bool = False
    delay: float = 0.2
    clock: bool = False
    hz: float = 100.0
    topics: list[str] | None = None
    remap: dict[str, str] = field(default_factory=dict)
    pause: bool = False
    quiet: bool = False
    keep_alive: bool = False
    wait_for_subscribers: bool = False
    skip_empty: float | None = None  # seconds of bag time
    prefix: str = ""


class Sink(Protocol):
    """Where played messages go: the graph (``GraphSink``) or anything with these methods."""

    def advertise(self, topic: str, conn: Connection, latch: bool) -> Publish: ...

    def clock(self, stamp_ns: int) -> None: ...

    def wait_for_subscribers(self) -> None:
        """Block until every advertised topic has at least one subscriber."""

    def close(self) -> None: ...


class GraphSink:
    """Publishes on the hrc_bridge graph as node ``/play_<pid>`` (raw bytes, the bag's own types)."""

    def __init__(self, clock: bool = False, ros_args: list[str] | None = None) -> None:
        self._rospy = rospy
        rospy.init_node(f"play_{os.getpid()}", argv=[sys.argv[0], *(ros_args or [])], disable_signals=True)
        self._pubs: list[Any] = []
        self._clock = None
        if clock:
            cls = any_msg_class(
                "rosgraph_msgs/Clock", md5sum("rosgraph_msgs/Clock"), full_text("rosgraph_msgs/Clock")
            )
            self._clock = rospy.Publisher("/clock", cls, queue_size=1)

    def advertise(self, topic: str, conn: Connection, latch: bool) -> Publish:
        cls = any_msg_class(conn.type, conn.md5sum, conn.definition)
        pub = self._rospy.Publisher(topic, cls, latch=latch, queue_size=100)
        self._pubs.append(pub)
        return pub.publish_bytes

    def clock(self, stamp_ns: int) -> None:
        if self._clock is not None:
            self._clock.publish_bytes(struct.pack("<II", *divmod(stamp_ns, 1_000_000_000)))

    def wait_for_subscribers(self) -> None:
        """rosbag's ``--wait-for-subscribers``: each publisher has a subscriber (checked every 10 ms)."""
        waiting = list(self._pubs)
        while waiting:
            waiting = [pub for pub in waiting if pub.get_num_connections() == 0]
            if waiting:
                time.sleep(0.01)

    def drain(self, timeout: float = 30.0) -> None:
        """Return once every subscriber process has had what was published (at most ``timeout``).

        Closing the session drops what still waits in Zenoh's send queue (up to about a megabyte),
        so the end of a fast play would be lost. A query to each subscribing node goes down the
        same ordered link behind the messages: its reply means they have arrived.
        """
        session = get_session()
        cache = graph.GraphCache.of(session)
        nodes = {tok.node for pub in self._pubs for tok in cache.find("sub", pub.name)}
        deadline = time.monotonic() + timeout
        for node in sorted(nodes):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            for _ in session.get(keys.meta_key(node), timeout=left):
                pass

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.drain()
        for pub in self._pubs:
            pub.unregister()
        if self._clock is not None:
            self._clock.unregister()
        with contextlib.suppress(Exception):
            self._rospy.signal_shutdown("bag play done")
        close_session()  # sends what is still queued, then closes the links


class Keyboard:
    """Single key presses from a terminal stdin (cbreak mode), restored on exit; inert otherwise."""

    def __init__(self, fd: int | None = None) -> None:
        self.fd: int | None = fd  # given: read keys from it as is (a pipe, an already raw tty)
        self._given = fd is not None
        self._saved: Any = None

    def __enter__(self) -> Keyboard:
        if self._given:
            return self
        try:
            if sys.stdin.isatty():
                self.fd = sys.stdin.fileno()
                self._saved = termios.tcgetattr(self.fd)
                tty.setcbreak(self.fd)
        except (OSError, ValueError, ImportError):
            self.fd = None
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None and not self._given:
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)

    def keys(self) -> str:
        if self.fd is None:
            return ""
        out = ""
        while select.select([self.fd], [], [], 0)[0]:
            ch = os.read(self.fd, 1)
            if not ch:
                break
            out += ch.decode(errors="ignore")
        return out


class ReadAhead:
    """Iterates ``items`` in a thread, :data:`AHEAD` messages (or :data:`AHEAD_BYTES`) in advance.

    The queue is a deque (appends and pops are atomic); each counter is written by one thread
    only, so no lock is taken per message. The reader refills in bursts once the queue is half
    empty; an error in reading is raised by ``__next__`` in the player's thread.
    """

    def __init__(self, items: Iterator[Item]) -> None:
        self._items = items
        self._queue: deque[Item] = deque()
        self._ready = threading.Event()
        self._space = threading.Event()
        self._put = self._put_bytes = 0  # reader thread only
        self._got = self._got_bytes = 0  # player thread only
        self._done = False
        self._stop = False
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="bag-play-read-ahead", daemon=True)
        self._thread.start()

    def _full(self) -> bool:
        return self._put - self._got >= AHEAD or self._put_bytes - self._got_bytes >= AHEAD_BYTES

    def _run(self) -> None:
        queue, ready, space = self._queue, self._ready, self._space
        try:
            for item in self._items:
                queue.append(item)
                self._put += 1
                self._put_bytes += len(item[2])
                ready.set()
                while self._full() and not self._stop:
                    space.clear()
                    if not self._full():  # the player made room between the test and the clear
                        break
                    space.wait(0.5)
                if self._stop:
                    return
        except BaseException as exc:  # handed to the player thread
            self._error = exc
        finally:
            self._done = True
            ready.set()

    def __iter__(self) -> ReadAhead:
        return self

    def __next__(self) -> Item:
        queue = self._queue
        while True:
            try:
                item = queue.popleft()
                break
            except IndexError as exc:
                if self._done:
                    if queue:
                        continue
                    if self._error is not None:
                        raise self._error from exc
                    raise StopIteration from None
                self._ready.clear()
                if not queue and not self._done:
                    self._ready.wait(0.5)
        self._got += 1
        self._got_bytes += len(item[2])
        if self._put - self._got < AHEAD // 2 and self._put_bytes - self._got_bytes < AHEAD_BYTES // 2:
            self._space.set()
        return item

    def prime(self, timeout: float = 5.0) -> None:
        """Wait until the read-ahead is full (or the stream ended), so the schedule starts ahead."""
        deadline = time.monotonic() + timeout
        while not self._done and not self._full() and time.monotonic() < deadline:
            self._ready.clear()
            if not self._done and not self._full():
                self._ready.wait(0.01)

    def close(self) -> None:
        self._stop = True
        self._space.set()
        self._thread.join(5.0)


class Player:
    """Plays bags into a sink; ``lateness`` holds how late each message was published (seconds)."""

    def __init__(
        self,
        bags: list[str | os.PathLike[str]],
        options: PlayOptions,
        sink: Sink,
        keyboard: Keyboard | None = None,
    ) -> None:
        if options.rate <= 0:
            raise BagError(f"rate must be positive, not {options.rate}")
        self.paths = [Path(b) for b in bags]
        self.options = options
        self.sink = sink
        self.lateness = array("d")  # publish returned minus due time, per timed publication
        self.started = 0.0  # perf_counter at the start of the last timed pass's schedule
        self.published = 0
        self.paused = options.pause
        self._step = False
        self._status_at = 0.0
        self._length = 0  # ns of bag time the pass plays (the status line's "/ <length>")
        self._clock_at = 0.0
        self._tty = sys.stdout.isatty() and not options.quiet
        self._keyboard = keyboard or Keyboard()

    def run(self) -> int:
        """Play (looping if asked); returns the number of messages published."""
        readers = [Reader(p) for p in self.paths]
        try:
            for reader in readers:
                reader.open()
            with self._keyboard:
                self._play(readers)
        finally:
            for reader in readers:
                reader.close()
        return self.published

    def _select(self, readers: list[Reader]) -> list[dict[int, Publish]]:
        opts = self.options
        wanted = set(opts.topics) if opts.topics else None
        pubs: dict[tuple[str, str, str, bool], Publish] = {}
        per_bag: list[dict[int, Publish]] = []
        for reader in readers:
            table: dict[int, Publish] = {}
            for conn in reader.connections:
                if wanted is not None and conn.topic not in wanted:
                    continue
                topic = opts.prefix + opts.remap.get(conn.topic, conn.topic)
                key = (topic, conn.type, conn.md5sum, conn.latching)
                if key not in pubs:
                    pubs[key] = self.sink.advertise(topic, conn, conn.latching)
                table[conn.id] = pubs[key]
            per_bag.append(table)
        return per_bag

    def _stream(
        self, readers: list[Reader], tables: list[dict[int, Publish]], start: int, stop: int | None
    ) -> Iterator[Item]:
        """(due offset in s, publisher, bytes) of every message to play, merged in time order."""
        scale = 1e-9 / self.options.rate

        def one(i: int) -> Iterator[tuple[int, Publish, bytes | memoryview]]:
            table = tables[i]
            conns = [readers[i].connection(cid) for cid in table]
            if not conns:
                return
            for conn, t, data in readers[i].messages(conns, start, stop):
                yield t, table[conn.id], data

        streams = [one(i) for i in range(len(readers))]
        merged = streams[0] if len(streams) == 1 else heapq.merge(*streams, key=lambda item: item[0])
        for t, publish, data in merged:
            # publishers take bytes: views of big messages are copied here, off the schedule
            yield (t - start) * scale, publish, data if data.__class__ is bytes else bytes(data)

    def _play(self, readers: list[Reader]) -> None:
        opts = self.options
        tables = self._select(readers)
        nonempty = [r for r in readers if r.chunks]
        if not nonempty:
            return
        bag_start = min(r.start_time for r in nonempty)
        start = bag_start + round(opts.start * 1e9)
        stop = None if opts.duration is None else start + round(opts.duration * 1e9)
        bag_end = max(r.end_time for r in nonempty)
        self._length = max(0, min(bag_end, stop if stop is not None else bag_end) - start)
        if opts.wait_for_subscribers:
            self.sink.wait_for_subscribers()
        if opts.delay > 0:
            time.sleep(opts.delay)  # let subscribers connect to the new publishers
        while True:
            if opts.immediate and len(readers) == 1 and not opts.clock:
                self._play_immediate_one(readers[0], tables[0], start, stop)
            elif opts.immediate:
                self._play_immediate(self._stream(readers, tables, start, stop), start)
            else:
                feed = ReadAhead(self._stream(readers, tables, start, stop))
                try:
                    self._play_timed(feed, start)
                finally:
                    feed.close()
            if not opts.loop:
                break
        if self._tty:
            sys.stdout.write("\n")
            sys.stdout.flush()

    def _play_immediate_one(
        self, reader: Reader, table: dict[int, Publish], start: int, stop: int | None
    ) -> None:
        """``--immediate`` of one bag without /clock: straight from the reader to the publishers."""
        conns = [reader.connection(cid) for cid in table]
        if not conns:
            return
        n = 0
        try:
            for conn, _, data in reader.messages(conns, start, stop):
                table[conn.id](data if data.__class__ is bytes else bytes(data))
                n += 1
        finally:
            self.published += n

    def _play_immediate(self, items: Iterator[Item], start: int) -> None:
        clock, rate = self.options.clock, self.options.rate
        for offset, publish, data in items:
            publish(data)
            if clock:
                self._tick_clock(start + round(offset * 1e9 * rate))
            self.published += 1

    def _play_timed(self, feed: ReadAhead, start: int) -> None:
        """Publish each message at its time; the slow path (``_wait``) only when there is time."""
        opts = self.options
        lateness = self.lateness
        clock = time.perf_counter
        # keys, /clock and the status line need the slow path at every message
        always_wait = self._keyboard.fd is not None or opts.clock or self._tty or self.paused
        # --skip-empty: a gap longer than this (in schedule seconds) is not waited for
        skip = None if opts.skip_empty is None else opts.skip_empty / opts.rate
        previous = 0.0
        saved_interval = sys.getswitchinterval()
        sys.setswitchinterval(_SWITCH_INTERVAL)
        gc.freeze()
        try:
            feed.prime()
            wall0 = self.started = clock()
            for offset, publish, data in feed:
                if skip is not None:
                    if offset - previous > skip:  # rosbag: publish now, shift the schedule
                        wall0 = clock() - offset
                    previous = offset
                due = wall0 + offset
                if always_wait or self.paused or clock() < due - SPIN:
                    wall0 = self._wait(due, start, offset, wall0)
                    due = wall0 + offset
                while clock() < due:
                    pass
                publish(data)
                lateness.append(clock() - due)
                self.published += 1
        finally:
            gc.unfreeze()
            sys.setswitchinterval(saved_interval)

    def _tick_clock(self, stamp: int) -> None:
        now = time.perf_counter()
        if now >= self._clock_at:
            self.sink.clock(stamp)
            self._clock_at = now + 1.0 / self.options.hz

    def _status(self, bag_time: int, start: int, now: float) -> None:
        if not self._tty or now < self._status_at:
            return
        self._status_at = now + 0.1
        state = "PAUSED " if self.paused else "RUNNING"
        sys.stdout.write(
            f"\r [{state}]  Bag Time: {bag_time / 1e9:13.6f}   Duration: {(bag_time - start) / 1e9:.6f}"
            f" / {self._length / 1e9:.6f}               \r"
        )
        sys.stdout.flush()

    def _wait(self, due: float, start: int, offset: float, wall0: float) -> float:
        """Wait until ``SPIN`` before ``due``, handling keys, /clock and the status line.

        Returns the schedule's start (``wall0``): a pause shifts it by its length; a step
        publishes at once and continues the schedule from there. After the last sleep it returns
        at once, so nothing is done between waking up and publishing.
        """
        opts = self.options
        rate = opts.rate
        paused_at: float | None = None
        keys_at = 0.0
        while True:
            now = time.perf_counter()
            if self._keyboard.fd is not None and now >= keys_at:
                keys_at = now + 0.01
                for key in self._keyboard.keys():
                    if key == " ":
                        self.paused = not self.paused
                    elif key == "s" and self.paused:
                        self._step = True
            if self.paused:
                if paused_at is None:
                    paused_at = now
                bag_now = start + round((paused_at - wall0) * rate * 1e9)
                if opts.clock:
                    self._tick_clock(bag_now)
                self._status(bag_now, start, now)
                if self._step:
                    self._step = False
                    return now - offset
                time.sleep(0.01)
                continue
            if paused_at is not None:
                wall0 += now - paused_at
                due += now - paused_at
                paused_at = None
            left = due - now
            if left <= SPIN:
                return wall0
            bag_now = start + round((now - wall0) * rate * 1e9)
            if opts.clock:
                self._tick_clock(bag_now)
            if self._tty:
                self._status(bag_now, start, now)
            now = time.perf_counter()  # after the duties: the nap is measured from here
            last = due - SPIN - now
            nap = min(last, 0.05)
            if opts.clock:
                nap = min(nap, self._clock_at - now)
            if self._tty:
                nap = min(nap, self._status_at - now)
            if self._keyboard.fd is not None:
                nap = min(nap, 0.01)
            if nap <= 0 and last <= 0:
                return wall0
            time.sleep(max(0.0, nap))
            if nap >= last:  # the last sleep: straight back to publish
                return wall0


def _split_args(argv: list[str]) -> tuple[list[str], dict[str, str]]:
    remap = {}
    rest = []
    for arg in argv:
        if ":=" in arg and not arg.startswith("-"):
            old, new = arg.split(":=", 1)
            remap[old] = new
        else:
            rest.append(arg)
    return rest, remap


def main(argv: list[str]) -> int:
    parser = Parser(
        prog="hrc-bridge bag play",
        description="Play back the contents of one or more bags onto the graph, in time order. "
        "Arguments old:=new remap topics. On a terminal, space pauses/resumes and s steps. "
        "Not implemented: --queue, --rate-control-topic, --pause-topics, --try-future-version.",
    )
    parser.add_argument("bags", nargs="+", metavar="BAGFILE")
    parser.add_argument(
        "-r", "--rate", type=float, default=1.0, metavar="FACTOR", help="multiply the publish rate by FACTOR"
    )
    parser.add_argument(
        "-s", "--start", type=float, default=0.0, metavar="SEC", help="start SEC seconds into the bag"
    )
    parser.add_argument(
        "-u", "--duration", type=float, metavar="SEC", help="play only SEC seconds from the start"
    )
    parser.add_argument("-l", "--loop", action="store_true", help="loop playback")
    parser.add_argument(
        "-i", "--immediate", action="store_true", help="play back all messages without waiting"
    )
    parser.add_argument(
        "-d",
        "--delay",
        type=float,
        default=0.2,
        metavar="SEC",
        help="wait SEC seconds after advertising, before publishing (default 0.2)",
    )
    parser.add_argument("--clock", action="store_true", help="publish the clock time on /clock")
    parser.add_argument("--hz", type=float, default=100.0, help="/clock publish frequency (default 100)")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to play (default: all)")
    parser.add_argument("--pause", action="store_true", help="start in paused mode")
    parser.add_argument("-q", "--quiet", action="store_true", help="suppress the status line")
    parser.add_argument(
        "--wait-for-subscribers",
        action="store_true",
        help="wait for at least one subscriber on each topic before publishing",
    )
    parser.add_argument(
        "--skip-empty",
        type=float,
        metavar="SEC",
        help="skip regions in the bag with no messages for more than SEC seconds",
    )
    parser.add_argument("-p", "--prefix", default="", help="prefix all output topics with PREFIX")
    parser.add_argument("-k", "--keep-alive", action="store_true", help="keep alive past the end of the bag")
    rest, remap = _split_args(list(argv))
    ros_args = [f"{k}:={v}" for k, v in remap.items() if k.startswith("__")]  # __name:=, __ns:=
    remap = {k: v for k, v in remap.items() if not k.startswith("__")}
    args = parser.parse_args(rest)
    # like rosbag, --topics may come last and swallow bag names: give those back
    if args.topics:
        bags = [t for t in args.topics if t.endswith(".bag") or Path(t).is_file()]
        args.topics = [t for t in args.topics if t not in bags] or None
        args.bags += bags
    if args.hz <= 0:
        parser.error("--hz must be positive")
    if args.skip_empty is not None and args.skip_empty <= 0:
        parser.error("--skip-empty must be positive")
    options = PlayOptions(
        rate=args.rate,
        start=args.start,
        duration=args.duration,
        loop=args.loop,
        immediate=args.immediate,
        delay=args.delay,
        clock=args.clock,
        hz=args.hz,
        topics=args.topics,
        remap=remap,
        pause=args.pause,
        quiet=args.quiet,
        keep_alive=args.keep_alive,
        wait_for_subscribers=args.wait_for_subscribers,
        skip_empty=args.skip_empty,
        prefix=args.prefix,
    )
    for path in args.bags:  # fail early, with the file named, before touching the graph
        with Reader(path):
            pass
    sink = GraphSink(clock=args.clock, ros_args=ros_args)
    try:
        n = Player(args.bags, options, sink).run()
        if not args.quiet:
            print(f"Done: {n} messages published.", file=sys.stderr, flush=True)
        if args.keep_alive:  # latched messages stay available to late subscribers until Ctrl-C
            print("Keeping the publishers alive (Ctrl-C to quit).", file=sys.stderr, flush=True)
            while True:
                time.sleep(3600)
    finally:
        sink.close()
    return 0
