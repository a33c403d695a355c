"""``hrc-bridge topic``: rostopic on hrc_bridge (same verbs, arguments and output as ROS 1's).

``list [-v] [-p] [-s] [NS]``, ``echo [-n N] [-p] [--noarr] [--nostr] [--offset] [--filter EXPR]
/topic[/field...]``, ``pub [-1] [-r HZ] [-l] [-f FILE] /topic TYPE [ARGS...]`` (YAML arguments,
``now``/``auto`` stamps; with no field values, YAML documents separated by ``---`` are read from
stdin and published at 10 Hz, as rostopic), ``hz [-w N] [--wall-time] /topic...``, ``bw [-w N]
/topic``, ``delay [-w N] /topic``, ``info /topic``, ``type /topic``, ``find TYPE``.

As rostopic, ``echo``, ``hz``, ``bw`` and ``delay`` of a topic nobody publishes yet warn and wait
for a publisher. ``topic pub -1`` returns as soon as a subscriber is connected and has had the
latched message (rostopic always waits 3 s). Messages of types we do not know are decoded from the
publisher's own definition, as rostopic does with the connection header. Left out on purpose:
rostopic's ``-b BAG`` (use ``hrc-bridge bag echo``) and ``--tcpnodelay`` (no TCP links here).
"""

from __future__ import annotations

import argparse
import functools
import math
import select
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import yaml

from hrc_bridge import msg as _msg
from hrc_bridge.tools.base import Interrupt, Parser, Tool, ToolError, one_line, resolve, run, write_out
from hrc_bridge.tools.message_text import (
    Decoder,
    field_value,
    fill,
    make_field_filter,
    plot_header,
    plot_row,
    strify,
    yaml_args,
)
from hrc_bridge.transport import graph
from hrc_bridge.transport.topics import Publisher, RawSubscriber


def _topic_split(tool: Tool, spec: str, wait: bool) -> tuple[str, list[str]]:
    """``/topic/field/sub`` -> (published topic, field path); the longest published prefix wins."""
    name = resolve(spec)

    def lookup() -> tuple[str, list[str]] | None:
        parts = name.strip("/").split("/")
        for i in range(len(parts), 0, -1):
            topic = "/" + "/".join(parts[:i])
            if tool.find("pub", topic):
                return topic, parts[i:]
        return None

    found = tool.wait_for(lookup, tool.discovery_wait)
    if found:
        return found
    if wait:  # subscribe now to the whole name, like rostopic, and wait for a publisher
        print(f"WARNING: topic [{name}] does not appear to be published yet", file=sys.stderr, flush=True)
        return name, []
    raise ToolError(f"topic [{name}] is not published")


def _topic_list(tool: Tool, args: argparse.Namespace) -> int:
    tool.settle()
    prefix = resolve(args.namespace) if args.namespace else "/"
    prefix = prefix if prefix.endswith("/") else prefix + "/"
    pubs = [t for t in graph.topics(session=tool.session, definitions=False) if t.name.startswith(prefix)]
    subs = [t for t in graph.subscriptions(session=tool.session) if t.name.startswith(prefix)]
    own = tool.node.name if tool._node is not None else None
    subs = [t for t in subs if t.node != own]
    if args.verbose:
        out = [""]
        if not args.subscribers:
            out += ["Published topics:", *_verbose_rows(pubs, "publisher", {}), ""]
        if not args.publishers:
            known = {t.name: t.type for t in pubs}
            out += ["Subscribed topics:", *_verbose_rows(subs, "subscriber", known), ""]
        print("\n".join(out))
        return 0
    if args.publishers:
        chosen = {t.name for t in pubs}
    elif args.subscribers:
        chosen = {t.name for t in subs}
    else:
        chosen = {t.name for t in pubs} | {t.name for t in subs}
    for name in sorted(chosen):
        print(name)
    return 0


def _verbose_rows(infos: list[graph.TopicInfo], what: str, known: dict[str, str]) -> list[str]:
    """rostopic's `` * /topic [type] N publishers`` rows; an AnyMsg subscriber shows the topic's type."""
    groups: dict[tuple[str, str], set[str]] = {}
    for t in infos:
        type_ = known.get(t.name, "*") if t.type == "*" else t.type
        groups.setdefault((t.name, type_), set()).add(t.node)
    rows = []
    for (name, type_), nodes in sorted(groups.items()):
        n = len(nodes)
        rows.append(f" * {name} [{type_}] {n} {what}{'s' if n != 1 else ''}")
    return rows


def _topic_info(tool: Tool, args: argparse.Namespace) -> int:
    name = resolve(args.topic)
    found = tool.wait_for(lambda: tool.find("pub", name) or tool.find("sub", name), tool.discovery_wait)
    if not found:
        raise ToolError(f"Unknown topic {name}")
    tool.settle(0.5, 0.1)
    pubs = sorted({(t.node, t.type) for t in tool.find("pub", name)})
    subs = sorted({t.node for t in tool.find("sub", name)})
    types = sorted({ty for _, ty in pubs} | {t.type for t in tool.find("sub", name) if t.type != "*"})
    lines = [f"Type: {', '.join(types) if types else '*'}", ""]
    lines += ["Publishers: ", *(f" * {n}" for n, _ in pubs)] if pubs else ["Publishers: None"]
    lines.append("")
    lines += ["Subscribers: ", *(f" * {n}" for n in subs)] if subs else ["Subscribers: None"]
    print("\n".join(lines) + "\n")
    return 0


def _topic_type(tool: Tool, args: argparse.Namespace) -> int:
    topic, path = _topic_split(tool, args.topic, False)
    type_ = tool.find("pub", topic)[0].type
    if not path:
        print(type_)
        return 0
    cls = _msg.get_message_class(type_)
    value = field_value(cls(), path, topic)
    field_type = getattr(value, "_type", type(value).__name__)
    print(f"{type_} {'/'.join(path)} {field_type}")
    return 0


def _topic_find(tool: Tool, args: argparse.Namespace) -> int:
    tool.settle()
    wanted = _msg.normalize(args.type)
    for name in sorted(
        {t.name for t in graph.topics(session=tool.session, definitions=False) if t.type == wanted}
    ):
        print(name)
    return 0


def _topic_echo(tool: Tool, args: argparse.Namespace) -> int:
    if args.count is not None and args.count < 1:
        raise ToolError("-n must be at least 1")
    topic, path = _topic_split(tool, args.topic, True)
    decode = Decoder()
    filt = make_field_filter(args.nostr, args.noarr)
    condition = compile(args.filter, "<filter>", "eval") if args.filter else None
    printed = 0
    done = threading.Event()
    lock = threading.Lock()
    errors: list[str] = []

    def on_data(data: bytes, info: Any) -> None:
        nonlocal printed
        if done.is_set():
            return
        try:
            m = decode(data, info.type, info.md5sum, info.definition)
            value = field_value(m, path, topic) if path else m
            if condition is not None and not eval(condition, {"m": m, "topic": topic}):
                return
        except Exception as exc:  # reported once, then the tool ends
            errors.append(one_line(exc))
            done.set()
            return
        now = tool.node.clock.now()
        offset = now if args.offset else None
        with lock:
            if done.is_set():
                return
            if args.plot:
                text = ("%" + plot_header(value, filt) + "\n" if printed == 0 else "")
                text += plot_row(value, now, offset, filt) + "\n"
            else:
                text = strify(value, "", offset, filt) + "\n---\n"
            if not write_out(text):
                done.set()
                return
            printed += 1
            if args.count is not None and printed >= args.count:
                done.set()

    with Interrupt() as interrupted:
        sub = RawSubscriber(topic, on_data, node=tool.node)
        try:
            while not done.is_set() and not interrupted.is_set():
                done.wait(0.1)
        finally:
            sub.unregister()
    if errors:
        raise ToolError(errors[0])
    return 0


def _topic_hz(tool: Tool, args: argparse.Namespace) -> int:
    topics = [_topic_split(tool, t, True)[0] for t in args.topics]
    window = args.window if args.window and args.window > 0 else 50000
    stats = {t: _HzStats() for t in topics}
    lock = threading.Lock()
    clock = tool.node.clock

    def now() -> float:
        return time.monotonic() if args.wall_time else clock.now().to_sec()

    def on_data(data: bytes, info: Any, topic: str) -> None:
        t = now()
        with lock:
            s = stats[topic]
            if s.last is not None and t < s.last:  # time went backwards (bag loop): restart
                s.times.clear()
            elif s.last is not None:
                s.times.append(t - s.last)
                del s.times[:-window]
            s.last = t
            s.new = True

    subs = []
    with Interrupt() as interrupted:
        for topic in topics:
            subs.append(RawSubscriber(topic, functools.partial(on_data, topic=topic), node=tool.node))
            print(f"subscribed to [{topic}]")
        try:
            while not interrupted.wait(1.0):
                with lock:
                    lines = [_hz_report(stats[topic], topic if len(topics) > 1 else None) for topic in topics]
                    for topic in topics:
                        stats[topic].new = False
                if not write_out("".join(line + "\n" for line in lines)):
                    break
        finally:
            for sub in subs:
                sub.unregister()
    return 0


@dataclass
class _HzStats:
    """One topic's rostopic hz window: the last receipt time and the intervals between receipts."""

    last: float | None = None
    times: list[float] = field(default_factory=list)
    new: bool = False  # a message came since the last report


def _hz_report(s: _HzStats, topic: str | None) -> str:
    times = s.times
    if not s.new or not times:
        return "no new messages"
    n = len(times)
    mean = sum(times) / n
    rate = 1.0 / mean if mean > 0 else 0.0
    std = math.sqrt(sum((x - mean) ** 2 for x in times) / n)
    head = f"topic [{topic}] " if topic else ""
    return (
        f"{head}average rate: {rate:.3f}\n\tmin: {min(times):.3f}s max: {max(times):.3f}s "
        f"std dev: {std:.5f}s window: {n + 1}"
    )


def _bytes_text(value: float) -> str:
    """rostopic bw's units: B below 1000, KB below 10^6, MB above (decimal, two places)."""
    if value < 1000:
        return f"{value:.2f}B"
    if value < 1000000:
        return f"{value / 1000:.2f}KB"
    return f"{value / 1000000:.2f}MB"


def _topic_bw(tool: Tool, args: argparse.Namespace) -> int:
    """rostopic bw: the bandwidth of the last ``-w`` messages (100), printed every second."""
    topic = _topic_split(tool, args.topic, True)[0]
    window = args.window if args.window and args.window > 0 else 100
    times: list[float] = []
    sizes: list[int] = []
    lock = threading.Lock()

    def on_data(data: bytes, info: Any) -> None:
        with lock:
            times.append(time.time())
            sizes.append(len(data))
            if len(times) > window:
                del times[0], sizes[0]

    with Interrupt() as interrupted:
        sub = RawSubscriber(topic, on_data, node=tool.node)
        print(f"subscribed to [{topic}]", flush=True)
        try:
            while not interrupted.wait(1.0):
                with lock:
                    if len(times) < 2:
                        continue
                    n, total = len(times), sum(sizes)
                    rate = total / (time.time() - times[0])
                    low, high = min(sizes), max(sizes)
                line = (f"average: {_bytes_text(rate)}/s\n\tmean: {_bytes_text(total / n)} "
                        f"min: {_bytes_text(low)} max: {_bytes_text(high)} window: {n}\n")
                if not write_out(line):
                    break
        finally:
            sub.unregister()
    return 0


@dataclass
class _DelayState:
    """rostopic delay's shared state between the subscriber thread and the printing loop."""

    t0: float = -1.0  # ROS time of the first message (-1: none yet)
    new: bool = False  # a message came since the last report
    error: str = ""  # set by the subscriber: the loop raises it


def _topic_delay(tool: Tool, args: argparse.Namespace) -> int:
    """rostopic delay: ROS time of receipt minus ``header.stamp``, printed every second."""
    topic = _topic_split(tool, args.topic, True)[0]
    window = args.window if args.window and args.window > 0 else 50000
    decode = Decoder()
    clock = tool.node.clock
    delays: list[float] = []
    state = _DelayState()
    lock = threading.Lock()

    def on_data(data: bytes, info: Any) -> None:
        now = clock.now()
        try:
            m = decode(data, info.type, info.md5sum, info.definition)
        except ToolError as exc:
            state.error = str(exc)
            return
        if not getattr(m, "_has_header", False):
            state.error = f"msg does not have header: [{topic}] is {info.type}"
            return
        with lock:
            if now.is_zero():  # simulated time restarted
                if delays:
                    print("time has reset, resetting counters", flush=True)
                    delays.clear()
                return
            current = now.to_sec()
            if state.t0 < 0 or state.t0 > current:  # the first message, or time went back
                state.t0 = current
                delays.clear()
            else:
                delays.append(current - m.header.stamp.to_sec())
                del delays[:-window]
                state.new = True

    with Interrupt() as interrupted:
        sub = RawSubscriber(topic, on_data, node=tool.node)
        print(f"subscribed to [{topic}]", flush=True)
        try:
            while not interrupted.wait(1.0):
                if state.error:
                    raise ToolError(state.error)
                with lock:
                    if not delays:
                        continue
                    if not state.new:
                        line = "no new messages\n"
                    else:
                        n = len(delays)
                        mean = sum(delays) / n
                        std = math.sqrt(sum((x - mean) ** 2 for x in delays) / n)
                        line = (f"average delay: {mean:.3f}\n\tmin: {min(delays):.3f}s "
                                f"max: {max(delays):.3f}s std dev: {std:.5f}s window: {n + 1}\n")
                    state.new = False
                if not write_out(line):
                    break
        finally:
            sub.unregister()
    return 0


def _stdin_documents(stop: threading.Event) -> Iterator[Any]:
    """rostopic's ``stdin_yaml_arg``: YAML documents on stdin, each ended by a ``---`` line or EOF,
    yielded as they arrive (so ``producer | hrc-bridge topic pub /t T`` streams)."""
    lines: list[str] = []
    while not stop.is_set():
        if not select.select([sys.stdin], [], [], 0.2)[0]:
            continue
        line = sys.stdin.readline()
        if line and line.strip() != "---":
            lines.append(line)
            continue
        text, lines = "".join(lines).rstrip(), []
        if text:
            try:
                doc = yaml.safe_load(text)
            except yaml.YAMLError as exc:
                raise ToolError(f"stdin: invalid YAML: {one_line(exc)}") from exc
            if doc is not None:
                yield doc
        if not line:  # EOF
            return


def _pub_stdin(
    tool: Tool, pub: Any, cls: type, rate: float | None, once: bool, stop: threading.Event
) -> None:
    """Publish each YAML document of stdin (at ``rate``, one per period), as rostopic's stdin_publish."""
    node = tool.node
    _wait_subscribers(pub, stop, 1.0)
    period = None if rate is None else 1.0 / rate
    next_t = time.monotonic()
    sent = 0
    for doc in _stdin_documents(stop):
        m = cls()
        fill(m, doc if isinstance(doc, list) else [doc], node.clock.now())
        if period is not None:
            stop.wait(max(0.0, next_t - time.monotonic()))
            next_t = max(next_t, time.monotonic()) + period
        if stop.is_set():
            break
        pub.publish(m)
        sent += 1
        if once:
            break
    if not sent and not stop.is_set():
        raise ToolError("stdin: no messages (give field values, -f FILE, or YAML documents on stdin)")
    _linger(pub, stop, 0.5)


def _topic_pub(tool: Tool, args: argparse.Namespace) -> int:
    topic = resolve(args.topic)
    try:
        cls = _msg.get_message_class(args.type)
    except _msg.UnknownTypeError as exc:
        raise ToolError(f"invalid message type: {args.type}") from exc
    node = tool.node
    if args.file == "-" or (not args.file and not args.args and cls.__slots__):
        # rostopic: no field values -> YAML documents from stdin (10 Hz unless latched or -1)
        if args.file is None and sys.stdin.isatty():
            raise ToolError("Please specify message values (or pipe YAML documents into stdin)")
        rate = args.rate if args.rate is not None else (None if args.latch or args.once else 10.0)
        if rate is not None and rate <= 0:
            raise ToolError(f"rate must be positive, not {rate:g}")
        pub = Publisher(topic, cls, latch=args.latch or rate is None, queue_size=100, node=node)
        try:
            with Interrupt() as interrupted:
                _pub_stdin(tool, pub, cls, rate, args.once, interrupted)
        finally:
            pub.unregister()
        return 0
    if args.file:
        try:
            with open(args.file) as f:
                docs = [d for d in yaml.safe_load_all(f) if d is not None]
        except yaml.YAMLError as exc:
            raise ToolError(f"{args.file}: {one_line(exc)}") from exc
        arg_lists = [[d] for d in docs]
        if not arg_lists:
            raise ToolError(f"{args.file}: no messages in file")
    else:
        arg_lists = [yaml_args(args.args)]
    messages = []
    for arg_list in arg_lists:
        m = cls()
        fill(m, arg_list, node.clock.now())
        messages.append(m)
    rate = args.rate if args.rate is not None else (10.0 if args.file else None)
    if rate is not None and rate <= 0:
        raise ToolError(f"rate must be positive, not {rate:g}")
    pub = Publisher(topic, cls, latch=args.latch or rate is None or args.once, queue_size=100, node=node)
    with Interrupt() as interrupted:
        if rate is None:
            pub.publish(messages[0])
            if args.once:
                print("publishing and latching message for 3.0 seconds")
                _linger(pub, interrupted, 3.0)
            else:
                print("publishing and latching message. Press ctrl-C to terminate")
                interrupted.wait()
        else:
            # a stream: every message of the file (or the one message) once per period
            _wait_subscribers(pub, interrupted, 1.0)
            period, index, next_t = 1.0 / rate, 0, time.monotonic()
            while not interrupted.is_set():
                if args.substitute and not args.file:
                    m = cls()
                    fill(m, arg_lists[0], node.clock.now())
                else:
                    m = messages[index % len(messages)]
                pub.publish(m)
                index += 1
                finished = args.once or (args.file and not args.loop and index >= len(messages))
                if finished:
                    _linger(pub, interrupted, 0.5)
                    break
                next_t += period
                interrupted.wait(max(0.0, next_t - time.monotonic()))
    pub.unregister()
    return 0


def _wait_subscribers(pub: Any, stop: threading.Event, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while pub.get_num_connections() == 0:
        if stop.is_set() or time.monotonic() >= deadline:
            return False
        stop.wait(0.02)
    return True


def _linger(pub: Any, stop: threading.Event, limit: float) -> None:
    """Keep a latched publisher alive until a subscriber has had time to get it, at most ``limit``."""
    if _wait_subscribers(pub, stop, limit):
        stop.wait(0.3)


def main(argv: Sequence[str]) -> int:
    """``hrc-bridge topic ...`` (rostopic)."""
    parser = Parser(
        prog="hrc-bridge topic",
        description="rostopic: print information about topics. Left out on purpose: -b BAG "
        "(use 'hrc-bridge bag echo') and --tcpnodelay (no TCP links).",
    )
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=Parser)
    p = verbs.add_parser("list", help="list active topics")
    p.add_argument("namespace", nargs="?", help="only topics under this namespace")
    p.add_argument("-v", "--verbose", action="store_true", help="list full details about each topic")
    p.add_argument("-p", dest="publishers", action="store_true", help="list only publishers")
    p.add_argument("-s", dest="subscribers", action="store_true", help="list only subscribers")
    p = verbs.add_parser("echo", help="print messages to screen")
    p.add_argument("topic", help="topic, optionally followed by a field path (/pose/header/stamp)")
    p.add_argument("-n", dest="count", type=int, help="number of messages to echo")
    p.add_argument("--noarr", action="store_true", help="exclude arrays")
    p.add_argument("--nostr", action="store_true", help="exclude string fields")
    p.add_argument("--offset", action="store_true", help="display time as offsets from current time")
    p.add_argument("--filter", metavar="EXPR", help="Python expression over m (message) and topic")
    p.add_argument("-p", dest="plot", action="store_true", help="echo in a plotting friendly format (CSV)")
    p.add_argument("--wait", action="store_true", help="wait for a publisher (the default; kept for scripts)")
    p = verbs.add_parser("pub", help="publish data to topic")
    p.add_argument("topic")
    p.add_argument("type", help="message type, e.g. std_msgs/String")
    p.add_argument(
        "args",
        nargs="*",
        help="field values as YAML (a dict, or values in field order); none: YAML documents from stdin",
    )
    p.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    p.add_argument("-r", "--rate", type=float, help="publishing rate (hz); 10 for -f")
    p.add_argument("-l", "--latch", action="store_true", help="latch the messages")
    p.add_argument("-f", "--file", help="read messages from a YAML file (one document each; '-' for stdin)")
    p.add_argument("--loop", action="store_true", help="with -f: repeat the file's messages")
    p.add_argument(
        "-s",
        "--substitute-keywords",
        dest="substitute",
        action="store_true",
        help="with -r: re-evaluate 'now'/'auto' for every message",
    )
    p = verbs.add_parser("hz", help="display publishing rate of topic")
    p.add_argument("topics", nargs="+", metavar="topic")
    p.add_argument("-w", "--window", type=int, help="window size, in messages, for the rate")
    p.add_argument("--wall-time", action="store_true", help="use wall time instead of ROS time")
    p.add_argument("--wait", action="store_true", help="wait for a publisher (the default; kept for scripts)")
    p = verbs.add_parser("bw", help="display bandwidth used by topic")
    p.add_argument("topic")
    p.add_argument("-w", "--window", type=int, help="window size, in messages, for the bandwidth (100)")
    p = verbs.add_parser("delay", help="display delay of topic from timestamp in header")
    p.add_argument("topic")
    p.add_argument("-w", "--window", type=int, help="window size, in messages, for the delay")
    p = verbs.add_parser("info", help="print information about active topic")
    p.add_argument("topic")
    p = verbs.add_parser("type", help="print topic or field type")
    p.add_argument("topic")
    p = verbs.add_parser("find", help="find topics by type")
    p.add_argument("type")
    commands = {
        "list": _topic_list,
        "echo": _topic_echo,
        "pub": _topic_pub,
        "hz": _topic_hz,
        "bw": _topic_bw,
        "delay": _topic_delay,
        "info": _topic_info,
        "type": _topic_type,
        "find": _topic_find,
    }
    return run("hrc-bridge topic", parser, argv, commands, "rostopic")

