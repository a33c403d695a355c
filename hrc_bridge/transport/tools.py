"""``hrc-bridge topic|service|param|node``: rostopic, rosservice, rosparam and rosnode on hrc_bridge.

Same verbs, arguments and output as the ROS 1 tools (compared with Debian's ros-core 1.15):

- ``topic list [-v] [-p] [-s] [NS]``, ``echo [-n N] [-p] [--noarr] [--nostr] [--offset]
  [--filter EXPR] /topic[/field...]``, ``pub [-1] [-r HZ] [-l] [-f FILE] /topic TYPE [ARGS...]``
  (YAML arguments, ``now``/``auto`` stamps), ``hz [-w N] [--wall-time] /topic...``, ``info /topic``,
  ``type /topic``, ``find TYPE``;
- ``service list [-n] [NS]``, ``call [--wait] /srv [ARGS...]``, ``type /srv``, ``info /srv``,
  ``args /srv``;
- ``param get [-p] NAME``, ``set [-t FILE] NAME VALUE``, ``list [NS]``, ``load FILE [NS]``,
  ``dump FILE [NS]``, ``delete NAME`` (YAML like rosparam; a dict value updates key by key);
- ``node list``, ``node info NODE...``.

Every error is one line on stderr (``hrc-bridge <tool>: ...``) with exit code 1; usage errors exit 2.
Unlike rostopic, ``echo`` and ``hz`` of a topic nobody publishes fail at once (``--wait`` waits for
a publisher, as rostopic always does); ``topic pub -1`` returns as soon as a subscriber is connected
and has had the latched message (rostopic always waits 3 s). Messages of types we do not know are
decoded from the publisher's own definition (``register_definition``), as rostopic does with the
connection header.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import yaml

from hrc_bridge import msg as _msg
from hrc_bridge.transport import graph, names
from hrc_bridge.transport.exceptions import ROSException, ServiceException

#: how long a tool that just joined the graph waits for an endpoint it does not know yet
DISCOVERY_WAIT = 2.0
#: the same, for a tool run inside a process that was already on the graph (its view is current)
WARM_DISCOVERY_WAIT = 0.5

#: rostopic's field filter: the names of the fields of a message to print
FieldFilter = Callable[[Any], Iterator[str]] | None


class ToolError(Exception):
    """A user-facing failure: printed as one line, exit code 1."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (``prog: error: ...``, exit code 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


# --- shared plumbing --------------------------------------------------------------------------------


class _Tool:
    """The graph connection of one tool run: session, graph cache and (lazily) a node."""

    def __init__(self, name: str) -> None:
        from hrc_bridge.transport import session

        self.name = name
        current = session._session
        # a tool run inside a process that is already on the graph (tests, scripts) leaves it there
        self._owns_session = current is None or current.is_closed()
        self.session = session.get_session()
        self._node: Any = None

    @property
    def node(self) -> Any:
        if self._node is None:
            from hrc_bridge.transport.node import Node

            self._node = Node(self.name, anonymous=True, disable_rosout=True, session=self.session)
        return self._node

    def cache(self) -> Any:
        return graph.GraphCache.of(self.session)

    def settle(self, timeout: float = 1.0, quiet: float = 0.2) -> None:
        """Let discovery catch up: wait until the endpoint set stops changing (at most ``timeout``)."""
        cache = self.cache()
        deadline = time.monotonic() + timeout
        last, since = -1, time.monotonic()
        while time.monotonic() < deadline:
            with cache.cond:
                count = len(cache.tokens)
            if count != last:
                last, since = count, time.monotonic()
            elif time.monotonic() - since >= quiet and count:
                return
            time.sleep(0.02)

    def wait_for(self, predicate: Callable[[], Any], timeout: float | None) -> Any:
        """``predicate()`` once true (re-checked on graph changes); falsy after ``timeout``."""
        cache = self.cache()
        box: list[Any] = []

        def check() -> bool:
            value = predicate()
            if value:
                box.append(value)
            return bool(value)

        cache.wait_for(check, timeout)
        return box[0] if box else None

    @property
    def discovery_wait(self) -> float:
        return DISCOVERY_WAIT if self._owns_session else WARM_DISCOVERY_WAIT

    def find(self, kind: str, name: str) -> list[Any]:
        return self.cache().find(kind, name)

    def has_node(self, name: str) -> bool:
        cache = self.cache()
        with cache.cond:
            return any(t.kind == "node" and t.node == name for t in cache.tokens.values())

    def close(self) -> None:
        from hrc_bridge.transport.session import close_session

        if self._node is not None:
            self._node.shutdown("tool done")
        if self._owns_session:
            close_session()


def _resolve(name: str) -> str:
    """A command-line graph name, resolved in the caller's namespace (``ROS_NAMESPACE``) like rostopic."""
    if not name:
        raise ToolError("empty name")
    ns = os.environ.get("ROS_NAMESPACE", "/") or "/"
    try:
        return names.resolve_name(name, names.ns_join(names.canonicalize_name("/" + ns.lstrip("/")), "tool"))
    except ValueError as exc:
        raise ToolError(str(exc)) from None


def _run(
    prog: str,
    parser: argparse.ArgumentParser,
    argv: Sequence[str],
    commands: dict[str, Callable[[_Tool, argparse.Namespace], int | None]],
    node_name: str,
) -> int:
    args = parser.parse_args(list(argv))
    if not getattr(args, "verb", None):
        parser.print_help()
        return 2
    tool: _Tool | None = None
    try:
        tool = _Tool(node_name)
        return int(commands[args.verb](tool, args) or 0)
    except (ToolError, ROSException, _msg.MessageError, ValueError, KeyError, OSError) as exc:
        text = str(exc) if not isinstance(exc, KeyError) else f"{exc.args[0]} is not set"
        print(
            f"{prog}: {text.strip().splitlines()[0] if text.strip() else type(exc).__name__}", file=sys.stderr
        )
        return 1
    except KeyboardInterrupt:
        return 0
    finally:
        if tool is not None:
            tool.close()


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _write(text: str) -> bool:
    """Write and flush stdout; False once the reader has gone (``| head``): the tool then ends quietly."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
        return True
    except (BrokenPipeError, ValueError):
        try:  # keep the interpreter's final flush from failing on the closed pipe
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return False


class _Interrupt:
    """Turn SIGINT/SIGTERM into an event (a tool's loop ends cleanly, like rostopic on Ctrl-C)."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self._prev: dict[int, Any] = {}

    def __enter__(self) -> threading.Event:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._prev[sig] = signal.signal(sig, lambda s, f: self.event.set())
        return self.event

    def __exit__(self, *exc: object) -> None:
        for sig, prev in self._prev.items():
            signal.signal(sig, prev)


def _yaml_args(values: Sequence[str]) -> list[Any]:
    """Command-line arguments as YAML values (rostopic pub / rosservice call)."""
    out = []
    for value in values:
        try:
            out.append(yaml.safe_load(value) if value != "" else "")
        except yaml.YAMLError as exc:
            raise ToolError(f"Argument error: {_one_line(exc)}") from None
    return out


def _fill(msg: Any, args: list[Any], now: Any) -> None:
    from hrc_bridge.msgs.std_msgs.msg import Header

    keys = {"now": now, "auto": Header(stamp=now)}
    try:
        _msg.fill_message_args(msg, args, keys)
    except (_msg.MessageError, ValueError, TypeError, AttributeError) as exc:
        raise ToolError(f"{_one_line(exc)} (fields of {msg._type}: {' '.join(msg.__slots__)})") from None
    problem = _msg.message.find_type_error(msg)
    if problem:
        raise ToolError(f"{problem} (in {msg._type})")


# --- message text (rostopic echo) -----------------------------------------------------------------------


def _field_filter(nostr: bool, noarr: bool) -> Callable[[Any], Iterator[str]] | None:
    if not (nostr or noarr):
        return None

    def fields(val: Any) -> Iterator[str]:
        for name, type_ in zip(val.__slots__, val._slot_types, strict=True):
            if nostr and "string" in type_:
                continue
            if noarr and "[" in type_:
                continue
            yield name

    return fields


def strify(
    val: Any,
    indent: str = "",
    time_offset: Any = None,
    field_filter: FieldFilter = None,
) -> str:
    """genpy's ``strify_message`` with rostopic's field filter (``--nostr``/``--noarr``)."""
    if field_filter is None or not isinstance(val, _msg.Message):
        return _msg.strify_message(val, indent, time_offset)
    inner = "  " + indent
    lines = []
    for name in field_filter(val):
        value = getattr(val, name)
        if isinstance(value, _msg.Message):
            text = strify(value, inner, time_offset, field_filter)
        else:
            text = _msg.strify_message(value, inner, time_offset)
        lines.append(f"{indent}{name}: {text}")
    body = "\n".join(lines)
    return "\n" + body if indent else body


def _plain(val: Any) -> Any:
    """uint8[]/char[] (``bytes``) and numpy arrays as lists, as rostopic's ``_convert_getattr``."""
    if isinstance(val, (bytes, bytearray)):
        return list(val)
    if hasattr(val, "tolist") and not isinstance(val, _msg.Message):
        return val.tolist()
    return val


def _fields_of(val: Any, field_filter: FieldFilter) -> list[str]:
    wanted = set(field_filter(val)) if field_filter is not None else None
    return [f for f in val.__slots__ if wanted is None or f in wanted]


def _plot_labels(val: Any, label: str, field_filter: FieldFilter) -> str | None:
    val = _plain(val)
    if isinstance(val, (bool, int, float, str, _msg.TVal)):
        return label
    if isinstance(val, _msg.Message):
        fields = _fields_of(val, field_filter)
        subs = [_plot_labels(getattr(val, f), f"{label}.{f}", field_filter) for f in fields]
        subs = [x for x in subs if x is not None]
        return ",".join(subs) if subs else None
    if isinstance(val, (list, tuple)) and val:
        if isinstance(val[0], _msg.Message):
            subs = [_plot_labels(v, f"{label}{i}", field_filter) for i, v in enumerate(val)]
            subs = [x for x in subs if x]
            return ",".join(subs) if subs else None
        return ",".join(f"{label}{i}" for i in range(len(val)))
    return None


def plot_header(val: Any, field_filter: FieldFilter = None) -> str:
    """rostopic echo -p's first line (without the leading ``%``): ``time,field.a,field.b0,...``."""
    return "time," + (_plot_labels(val, "field", field_filter) or "")


def _plot_values(val: Any, time_offset: Any, field_filter: FieldFilter) -> str | None:
    val = _plain(val)
    if isinstance(val, bool):
        return "1" if val else "0"
    if isinstance(val, (int, float, _msg.TVal)):
        if time_offset is not None and isinstance(val, _msg.Time):
            return str(val - time_offset)
        return str(val)
    if isinstance(val, str):
        return val
    if isinstance(val, _msg.Message):
        fields = _fields_of(val, field_filter)
        subs = [_plot_values(getattr(val, f), time_offset, field_filter) for f in fields]
        subs = [x for x in subs if x is not None]
        return ",".join(subs) if subs else None
    if isinstance(val, (list, tuple)) and val:
        if isinstance(val[0], _msg.Message):
            subs = [x for x in (_plot_values(v, time_offset, field_filter) for v in val) if x is not None]
            return ",".join(subs) if subs else None
        return ",".join(("1" if v else "0") if isinstance(v, bool) else str(v) for v in val)
    return None


def plot_row(val: Any, now: Any, time_offset: Any = None,
             field_filter: FieldFilter = None) -> str:
    """rostopic echo -p's line for one message: receipt (or header) time in ns, then the values."""
    stamp = val.header.stamp if getattr(val, "_has_header", False) else now
    offset = time_offset.to_nsec() if time_offset is not None else 0
    return f"{stamp.to_nsec() - offset},{_plot_values(val, time_offset, field_filter) or ''}"


class _Decoder:
    """Bytes of a connection -> message, with the class for its type and md5 (ours or the publisher's)."""

    def __init__(self) -> None:
        self._classes: dict[tuple[str, str], type] = {}

    def __call__(self, data: bytes, type_: str, md5: str, definition: str) -> Any:
        cls = self._classes.get((type_, md5))
        if cls is None:
            cls = self._classes[(type_, md5)] = message_class(type_, md5, definition)
        return _msg.deserialize(cls, data)


def message_class(type_: str, md5: str, definition: str = "") -> type:
    """The class of ``type_`` with md5 ``md5``: the bundled one, else one built from ``definition``."""
    try:
        cls = _msg.get_message_class(type_)
        if md5 in ("*", cls._md5sum):
            return cls
    except _msg.UnknownTypeError:
        cls = None
    if definition:
        built = _msg.register_definition(type_, definition)
        if built._md5sum == md5:
            return built
    if cls is None:
        raise ToolError(f"unknown message type [{type_}] and its publisher sent no definition")
    raise ToolError(f"message type [{type_}] on the graph has md5 {md5}, ours is {cls._md5sum}")


# --- rostopic ----------------------------------------------------------------------------


def _topic_split(tool: _Tool, spec: str, wait: bool) -> tuple[str, list[str]]:
    """``/topic/field/sub`` -> (published topic, field path); the longest published prefix wins."""
    name = _resolve(spec)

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
        return name, []
    raise ToolError(f"topic [{name}] is not published (use --wait to wait for a publisher)")


def _field(msg: Any, path: list[str], topic: str) -> Any:
    value = msg
    for part in path:
        m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[(-?\d+)\])?", part)
        if not m or not hasattr(value, "__slots__") or m.group(1) not in value.__slots__:
            raise ToolError(f"topic [{topic}] has no field [{'/'.join(path)}]")
        value = getattr(value, m.group(1))
        if m.group(2) is not None:
            try:
                value = value[int(m.group(2))]
            except (IndexError, TypeError):
                raise ToolError(f"field [{part}] of [{topic}] has no element {m.group(2)}") from None
    return value


def _topic_list(tool: _Tool, args: argparse.Namespace) -> int:
    tool.settle()
    prefix = _resolve(args.namespace) if args.namespace else "/"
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


def _topic_info(tool: _Tool, args: argparse.Namespace) -> int:
    name = _resolve(args.topic)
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


def _topic_type(tool: _Tool, args: argparse.Namespace) -> int:
    topic, path = _topic_split(tool, args.topic, False)
    type_ = tool.find("pub", topic)[0].type
    if not path:
        print(type_)
        return 0
    cls = _msg.get_message_class(type_)
    value = _field(cls(), path, topic)
    field_type = getattr(value, "_type", type(value).__name__)
    print(f"{type_} {'/'.join(path)} {field_type}")
    return 0


def _topic_find(tool: _Tool, args: argparse.Namespace) -> int:
    tool.settle()
    wanted = _msg.normalize(args.type)
    for name in sorted(
        {t.name for t in graph.topics(session=tool.session, definitions=False) if t.type == wanted}
    ):
        print(name)
    return 0


def _topic_echo(tool: _Tool, args: argparse.Namespace) -> int:
    from hrc_bridge.transport.topics import RawSubscriber

    if args.count is not None and args.count < 1:
        raise ToolError("-n must be at least 1")
    topic, path = _topic_split(tool, args.topic, args.wait)
    decode = _Decoder()
    filt = _field_filter(args.nostr, args.noarr)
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
            value = _field(m, path, topic) if path else m
            if condition is not None and not eval(condition, {"m": m, "topic": topic}):
                return
        except Exception as exc:  # reported once, then the tool ends
            errors.append(_one_line(exc))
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
            if not _write(text):
                done.set()
                return
            printed += 1
            if args.count is not None and printed >= args.count:
                done.set()

    with _Interrupt() as interrupted:
        sub = RawSubscriber(topic, on_data, node=tool.node)
        try:
            while not done.is_set() and not interrupted.is_set():
                done.wait(0.1)
        finally:
            sub.unregister()
    if errors:
        raise ToolError(errors[0])
    return 0


def _topic_hz(tool: _Tool, args: argparse.Namespace) -> int:
    from hrc_bridge.transport.topics import RawSubscriber

    topics = [_topic_split(tool, t, args.wait)[0] for t in args.topics]
    window = args.window if args.window and args.window > 0 else 50000
    stats = {t: {"last": None, "times": [], "new": False} for t in topics}
    lock = threading.Lock()
    clock = tool.node.clock

    def now() -> float:
        return time.monotonic() if args.wall_time else clock.now().to_sec()

    def on_data(data: bytes, info: Any, topic: str) -> None:
        t = now()
        with lock:
            s = stats[topic]
            if s["last"] is not None and t < s["last"]:  # time went backwards (bag loop): restart
                s["times"].clear()
            elif s["last"] is not None:
                s["times"].append(t - s["last"])
                del s["times"][:-window]
            s["last"] = t
            s["new"] = True

    subs = []
    with _Interrupt() as interrupted:
        for topic in topics:
            subs.append(RawSubscriber(topic, lambda d, i, topic=topic: on_data(d, i, topic), node=tool.node))
            print(f"subscribed to [{topic}]")
        try:
            while not interrupted.wait(1.0):
                with lock:
                    lines = [_hz_report(stats[topic], topic if len(topics) > 1 else None) for topic in topics]
                    for topic in topics:
                        stats[topic]["new"] = False
                if not _write("".join(line + "\n" for line in lines)):
                    break
        finally:
            for sub in subs:
                sub.unregister()
    return 0


def _hz_report(s: dict[str, Any], topic: str | None) -> str:
    times = s["times"]
    if not s["new"] or not times:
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


def _topic_pub(tool: _Tool, args: argparse.Namespace) -> int:
    from hrc_bridge.transport.topics import Publisher

    topic = _resolve(args.topic)
    try:
        cls = _msg.get_message_class(args.type)
    except _msg.UnknownTypeError:
        raise ToolError(f"invalid message type: {args.type}") from None
    node = tool.node
    if args.file:
        try:
            with open(args.file) as f:
                docs = [d for d in yaml.safe_load_all(f) if d is not None]
        except yaml.YAMLError as exc:
            raise ToolError(f"{args.file}: {_one_line(exc)}") from None
        arg_lists = [[d] for d in docs]
        if not arg_lists:
            raise ToolError(f"{args.file}: no messages in file")
    else:
        arg_lists = [_yaml_args(args.args)]
    messages = []
    for arg_list in arg_lists:
        m = cls()
        _fill(m, arg_list, node.clock.now())
        messages.append(m)
    rate = args.rate if args.rate is not None else (10.0 if args.file else None)
    if rate is not None and rate <= 0:
        raise ToolError(f"rate must be positive, not {rate:g}")
    pub = Publisher(topic, cls, latch=args.latch or rate is None or args.once, queue_size=100, node=node)
    with _Interrupt() as interrupted:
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
                    _fill(m, arg_lists[0], node.clock.now())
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


def topic_main(argv: Sequence[str]) -> int:
    """``hrc-bridge topic ...`` (rostopic)."""
    parser = _Parser(prog="hrc-bridge topic", description="rostopic: print information about topics.")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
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
    p.add_argument("--wait", action="store_true", help="wait for a publisher instead of failing")
    p = verbs.add_parser("pub", help="publish data to topic")
    p.add_argument("topic")
    p.add_argument("type", help="message type, e.g. std_msgs/String")
    p.add_argument("args", nargs="*", help="field values as YAML (a dict, or values in field order)")
    p.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    p.add_argument("-r", "--rate", type=float, help="publishing rate (hz); 10 for -f")
    p.add_argument("-l", "--latch", action="store_true", help="latch the messages")
    p.add_argument("-f", "--file", help="read messages from a YAML file (one document each)")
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
    p.add_argument("--wait", action="store_true", help="wait for a publisher instead of failing")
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
        "info": _topic_info,
        "type": _topic_type,
        "find": _topic_find,
    }
    return _run("hrc-bridge topic", parser, argv, commands, "rostopic")


# --- rosservice ----------------------------------------------------------------------------


def _service_token(tool: _Tool, spec: str, wait: bool = False) -> Any:
    name = _resolve(spec)
    toks = tool.wait_for(lambda: tool.find("srv", name), None if wait else tool.discovery_wait)
    if not toks:
        raise ToolError(f"Service [{name}] is not available.")
    return toks[0]


def _service_list(tool: _Tool, args: argparse.Namespace) -> int:
    tool.settle()
    prefix = _resolve(args.namespace) if args.namespace else "/"
    prefix = prefix if prefix.endswith("/") else prefix + "/"
    rows = sorted(
        {(s.name, s.node) for s in graph.services(session=tool.session) if s.name.startswith(prefix)}
    )
    for name, node in rows:
        print(f"{name} {node}" if args.nodes else name)
    return 0


def _service_type(tool: _Tool, args: argparse.Namespace) -> int:
    print(_service_token(tool, args.service).type)
    return 0


def _service_class(type_: str) -> Any:
    try:
        return _msg.get_service_class(type_)
    except _msg.UnknownTypeError:
        raise ToolError(f"Unknown service type [{type_}]") from None


def _service_info(tool: _Tool, args: argparse.Namespace) -> int:
    tok = _service_token(tool, args.service)
    lines = [f"Node: {tok.node}", f"Type: {tok.type}"]
    try:
        lines.append("Args: " + " ".join(_service_class(tok.type)._request_class.__slots__))
    except ToolError:
        lines.append("Args: ?")
    print("\n".join(lines))
    return 0


def _service_args(tool: _Tool, args: argparse.Namespace) -> int:
    tok = _service_token(tool, args.service)
    print(" ".join(_service_class(tok.type)._request_class.__slots__))
    return 0


def _service_call(tool: _Tool, args: argparse.Namespace) -> int:
    from hrc_bridge.transport.services import ServiceProxy

    tok = _service_token(tool, args.service, args.wait)
    srv = _service_class(tok.type)
    if srv._md5sum != tok.md5sum:
        raise ToolError(f"service [{tok.name}] has md5 {tok.md5sum} for {tok.type}, ours is {srv._md5sum}")
    request = srv._request_class()
    try:
        _fill(request, _yaml_args(args.args), tool.node.clock.now())
    except ToolError as exc:
        raise ToolError(f"Incompatible arguments to call service: {exc}") from None
    proxy = ServiceProxy(tok.name, srv, timeout=args.timeout, node=tool.node)
    try:
        response = proxy.call(request)
    except ServiceException as exc:
        raise ToolError(f"service call failed: {_one_line(exc)}") from None
    finally:
        proxy.close()
    if args.verbose:
        print(strify(request))
        print("---")
    print(strify(response))
    return 0


def service_main(argv: Sequence[str]) -> int:
    """``hrc-bridge service ...`` (rosservice)."""
    parser = _Parser(prog="hrc-bridge service", description="rosservice: list, call and inspect services.")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
    p = verbs.add_parser("list", help="list active services")
    p.add_argument("namespace", nargs="?")
    p.add_argument("-n", "--nodes", action="store_true", help="print nodes that provide service(s)")
    p = verbs.add_parser("call", help="call the service with the provided args")
    p.add_argument("service")
    p.add_argument("args", nargs="*", help="request fields as YAML (a dict, or values in field order)")
    p.add_argument("--wait", action="store_true", help="wait for service to be advertised")
    p.add_argument("-v", dest="verbose", action="store_true", help="print the request too")
    p.add_argument("--timeout", type=float, default=None, help="seconds the call may take")
    for verb, text in (
        ("type", "print service type"),
        ("info", "print information about service"),
        ("args", "print service arguments"),
    ):
        verbs.add_parser(verb, help=text).add_argument("service")
    commands = {
        "list": _service_list,
        "call": _service_call,
        "type": _service_type,
        "info": _service_info,
        "args": _service_args,
    }
    return _run("hrc-bridge service", parser, argv, commands, "rosservice")


# --- rosparam ----------------------------------------------------------------------------


def _params(tool: _Tool) -> Any:
    from hrc_bridge.transport.params import ParamClient

    return ParamClient(tool.session)


def _param_yaml(value: Any) -> str:
    dump = yaml.safe_dump(value, default_flow_style=False)
    if dump.endswith("\n...\n"):
        dump = dump[:-5]
    return dump


def _set_tree(client: Any, key: str, value: Any) -> None:
    """rosparam's ``set_param_raw``: a dict updates its keys one by one, anything else is set."""
    if isinstance(value, dict) and value:
        for k, v in value.items():
            _set_tree(client, names.ns_join(key if key.endswith("/") else key + "/", str(k)), v)
    else:
        client.request("set", key, value=value)


def _param_get(tool: _Tool, args: argparse.Namespace) -> int:
    key = _resolve(args.name)
    try:
        value = _params(tool).request("get", key)
    except KeyError:
        raise ToolError(f"Parameter [{key}] is not set") from None
    if args.pretty and isinstance(value, dict):
        _pretty_print(value)
    elif args.pretty and isinstance(value, str):
        print(value)
    else:
        sys.stdout.write(_param_yaml(value) + "\n")
    return 0


def _pretty_print(value: dict, indent: str = "") -> None:
    for k in sorted(value):
        v = value[k]
        if isinstance(v, dict):
            print(f"{indent}{k}:")
            _pretty_print(v, indent + "  ")
        elif isinstance(v, str) and "\n" in v:
            print(f"{indent}{k}: |")
            for line in v.split("\n"):
                print(f"{indent}  {line}")
        elif isinstance(v, str):
            print(f"{indent}{k}: {v}")
        else:
            sys.stdout.write(f"{indent}{k}: {_param_yaml(v).rstrip()}\n")


def _param_set(tool: _Tool, args: argparse.Namespace) -> int:
    key = _resolve(args.name)
    if args.textfile:
        if args.value is not None:
            raise ToolError("give either a value or -t FILE, not both")
        with open(args.textfile) as f:
            value: Any = f.read()
    elif args.value is None:
        raise ToolError("a value is required")
    else:
        try:
            value = yaml.safe_load(args.value) if args.value != "" else ""
        except yaml.YAMLError as exc:
            raise ToolError(f"invalid value: {_one_line(exc)}") from None
    if key == "/" and not isinstance(value, dict):
        raise ToolError("global / can only be set to a dictionary")
    _set_tree(_params(tool), key, value)
    return 0


def _param_list(tool: _Tool, args: argparse.Namespace) -> int:
    prefix = _resolve(args.namespace) if args.namespace else "/"
    names_ = _params(tool).request("names", "/")
    base = prefix.rstrip("/")
    for name in sorted(names_):
        if not base or name == base or name.startswith(base + "/"):
            print(name)
    return 0


def _param_dump(tool: _Tool, args: argparse.Namespace) -> int:
    key = _resolve(args.namespace) if args.namespace else "/"
    try:
        tree = _params(tool).request("get", key)
    except KeyError:
        raise ToolError(f"Parameter [{key}] is not set") from None
    text = yaml.safe_dump(tree, default_flow_style=False)
    if args.file == "-":
        sys.stdout.write(text)
    else:
        with open(args.file, "w") as f:
            f.write(text)
    return 0


def _param_load(tool: _Tool, args: argparse.Namespace) -> int:
    ns = _resolve(args.namespace) if args.namespace else "/"
    if args.file == "-":
        text = sys.stdin.read()
    else:
        if not os.path.isfile(args.file):
            raise ToolError(f"file [{args.file}] does not exist")
        with open(args.file) as f:
            text = f.read()
    try:
        docs = [d for d in yaml.safe_load_all(text) if d is not None]
    except yaml.YAMLError as exc:
        raise ToolError(f"{args.file}: invalid YAML: {_one_line(exc)}") from None
    client = _params(tool)
    for doc in docs:
        if ns == "/" and not isinstance(doc, dict):
            raise ToolError(f"{args.file}: global / can only be set to a dictionary")
        _set_tree(client, ns, doc)
    return 0


def _param_delete(tool: _Tool, args: argparse.Namespace) -> int:
    key = _resolve(args.name)
    try:
        _params(tool).request("delete", key)
    except KeyError:
        raise ToolError(f"Parameter [{key}] is not set") from None
    return 0


def param_main(argv: Sequence[str]) -> int:
    """``hrc-bridge param ...`` (rosparam)."""
    parser = _Parser(
        prog="hrc-bridge param",
        description="rosparam: get, set and delete parameters on the parameter server.",
    )
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
    p = verbs.add_parser("get", help="get parameter")
    p.add_argument("name")
    p.add_argument("-p", dest="pretty", action="store_true", help="pretty print (not YAML-safe)")
    p = verbs.add_parser("set", help="set parameter")
    p.add_argument("name")
    p.add_argument("value", nargs="?", help="YAML value")
    p.add_argument("-t", "--textfile", help="set the parameter to the contents of a text file")
    p = verbs.add_parser("list", help="list parameter names")
    p.add_argument("namespace", nargs="?")
    p = verbs.add_parser("load", help="load parameters from a YAML file ('-' for stdin)")
    p.add_argument("file")
    p.add_argument("namespace", nargs="?")
    p = verbs.add_parser("dump", help="dump parameters to a YAML file ('-' for stdout)")
    p.add_argument("file")
    p.add_argument("namespace", nargs="?")
    p = verbs.add_parser("delete", help="delete parameter")
    p.add_argument("name")
    commands = {
        "get": _param_get,
        "set": _param_set,
        "list": _param_list,
        "load": _param_load,
        "dump": _param_dump,
        "delete": _param_delete,
    }
    return _run("hrc-bridge param", parser, argv, commands, "rosparam")


# --- rosnode ----------------------------------------------------------------------------


def _node_list(tool: _Tool, args: argparse.Namespace) -> int:
    tool.settle()
    for name in graph.nodes(session=tool.session):
        print(name)
    return 0


def _node_info(tool: _Tool, args: argparse.Namespace) -> int:
    for spec in args.nodes:
        name = _resolve(spec)
        if not tool.wait_for(lambda name=name: tool.has_node(name), tool.discovery_wait):
            raise ToolError(f"Unknown node [{name}]")
        tool.settle(0.5, 0.1)
        info = graph.node_info(name, session=tool.session)
        if info is None:
            raise ToolError(f"node [{name}] does not answer")
        pubs = sorted({(t.name, t.type) for t in info.publications})
        subs = sorted({(t.name, t.type) for t in info.subscriptions})
        srvs = sorted({s.name for s in info.services})
        lines = ["-" * 80, f"Node [{name}]"]
        lines += ["Publications: ", *(f" * {n} [{t}]" for n, t in pubs)] if pubs else ["Publications: None"]
        lines.append("")
        lines += ["Subscriptions: ", *(f" * {n} [{t}]" for n, t in subs)] if subs else ["Subscriptions: None"]
        lines.append("")
        lines += ["Services: ", *(f" * {n}" for n in srvs)] if srvs else ["Services: None"]
        lines += ["", "", f"Pid: {info.pid}", ""]
        print("\n".join(lines))
    return 0


def node_main(argv: Sequence[str]) -> int:
    """``hrc-bridge node ...`` (rosnode)."""
    parser = _Parser(prog="hrc-bridge node", description="rosnode: information about nodes.")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
    verbs.add_parser("list", help="list active nodes")
    p = verbs.add_parser("info", help="print information about node")
    p.add_argument("nodes", nargs="+", metavar="node")
    return _run("hrc-bridge node", parser, argv, {"list": _node_list, "info": _node_info}, "rosnode")
