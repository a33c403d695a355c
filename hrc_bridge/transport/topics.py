"""Topics: ``Publisher``, ``Subscriber`` (rospy API) and ``RawSubscriber`` (bytes, for tools).

Each is an ``endpoint.Endpoint`` of its node (``node=``, else the registry's, see
``registration``): announced on the graph when created, moved to the ``init_node`` node by
``Node.adopt`` (a latched publisher sends its last message again under its new callerid; a
subscription is kept unless the new node remaps the topic), closed by ``unregister()`` or by
the node's shutdown.

Wire (see ``keys``): a publication is a Zenoh publisher on
``<hex(type)>/<md5>/<bridge_ns>/<topic>`` whose payload is the ROS 1 body, with the publishing
node's name in the encoding schema (the callerid, see ``caller_encoding``). Reliable,
``CongestionControl.BLOCK``: no silent loss.
A latched publisher is a ``zenoh.ext`` advanced publisher with a cache of 1 and publisher
detection; every subscriber is an advanced subscriber with ``detect_late_publishers``, so a late
joiner gets the last message of each latched publisher, like ROS 1.

A subscriber subscribes to its own type and md5 only (``*`` in the ``bridge_ns`` chunk), so a
publisher with a different md5 never reaches it; it watches the graph and logs one warning naming
both md5s when such a publisher appears (what ROS 1 logs when it drops the connection). An
``AnyMsg`` subscriber (type ``*``) subscribes to ``*/*/*/<topic>`` and accepts any type.

Zenoh delivers samples on its own threads; here they land in a per-subscriber Zenoh channel with
ROS ``queue_size`` semantics (``RingChannel``: the oldest message is dropped; an unbounded rospy
queue is a large FIFO with back-pressure) which one Python thread per subscriber drains,
deserializes and hands to the callback (rospy also runs one thread per subscription).
Publisher ``queue_size`` is accepted for compatibility; Zenoh's own batching queue takes its role.

``Publisher(headers={...})``: the extra headers go into the publisher's endpoint metadata (see
``node``), and its encoding schema gains ``;headers``, which tells a subscriber to fetch that
metadata once per publisher and merge the headers into ``_connection_header`` (as rospy lets them
override the built-in fields). Without ``headers=`` the wire is unchanged.

``Publisher(subscriber_listener=L)``: a connection is a subscribing node (rospy's TCPROS
connection); the publisher watches the graph's subscription tokens of its topic and calls
``L.peer_subscribe`` / ``L.peer_unsubscribe`` on a thread of its own as nodes come and go.
``peer_publish`` puts the message on ``@hrc/peer/<node>/<data key>``, which only the subscriptions
of that node declare (each subscriber declares it besides its data subscription; ``@hrc`` is a
verbatim chunk, so no data subscription and no bridge sees it).
"""

from __future__ import annotations

import functools
import queue
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import zenoh
import zenoh.ext as zx

from hrc_bridge import msg as _msg
from hrc_bridge.transport import graph as _graph
from hrc_bridge.transport import keys
from hrc_bridge.transport.endpoint import Announcement, Endpoint, undeclare
from hrc_bridge.transport.exceptions import ROSException, ROSInterruptException, ROSSerializationException
from hrc_bridge.transport.registration import get_node
from hrc_bridge.transport.session import direct

if TYPE_CHECKING:  # typing only: node is built on this module
    from hrc_bridge.transport.node import Node

UNBOUNDED_QUEUE = 1 << 16
#: seconds a subscription waits, once per publisher, for the token of a publisher whose first
#: sample came before it (see ``_Receiver._publisher_tokens``)
TOKEN_WAIT = 0.5
_new = object.__new__
_NONE: Any = object()  # publish() without a positional argument
PEER_PREFIX = "@hrc/peer"
HEADERS_FLAG = ";headers"


def peer_key(node: str, data_key: str) -> str:
    """Key of messages for one subscribing node only: ``@hrc/peer/<node>/<data key>``."""
    return f"{PEER_PREFIX}/{keys.mangle(node)}/{data_key}"


@dataclass(frozen=True)
class ConnectionInfo:
    """Where a received message came from (what a ROS 1 connection header tells)."""

    topic: str
    type: str
    md5sum: str
    definition: str
    latched: bool
    callerid: str
    receipt_time: float = 0.0
    #: the publisher's extra headers (``Publisher(headers=...)``) as ``(key, value)`` pairs
    headers: tuple[tuple[str, str], ...] = ()

    def header(self) -> dict[str, str]:
        """As a rospy ``_connection_header`` dict (extra headers override the built-in fields)."""
        base = {"callerid": self.callerid, "latching": "1" if self.latched else "0", "md5sum": self.md5sum,
                "message_definition": self.definition, "topic": self.topic, "type": self.type}
        base.update(self.headers)
        return base


ENCODING = "application/x-ros1"


def caller_encoding(callerid: str, headers: bool = False) -> zenoh.Encoding:
    """The publisher's Zenoh encoding: ``application/x-ros1;callerid=<node>`` (``;headers``
    appended when the publisher has extra connection headers in its metadata).

    Set once per publisher (unlike an attachment it costs nothing per message); zenoh-bridge-ros1
    ignores it, and samples without it (from the bridge) have an empty callerid.
    """
    return zenoh.Encoding(ENCODING).with_schema(f"callerid={callerid}{HEADERS_FLAG if headers else ''}")


def callerid_of(encoding: Any) -> str:
    text = str(encoding)
    return text.partition(";callerid=")[2].partition(";")[0] if text.startswith(ENCODING) else ""


def has_headers(encoding: Any) -> bool:
    """Whether a sample's publisher announced extra connection headers (see ``caller_encoding``)."""
    return str(encoding).endswith(HEADERS_FLAG)


def clean_headers(headers: dict | None) -> dict[str, str]:
    """``headers=`` of a publisher or service proxy as ``str -> str`` (rospy sends them as text)."""
    if not headers:
        return {}
    if not isinstance(headers, dict):
        raise ROSException(f"headers must be a dict of str to str, not {type(headers).__name__}")
    return {str(k): str(v) for k, v in headers.items()}


@dataclass(frozen=True)
class _Relayed:
    """A sample received on a peer key, as the receiving code reads samples (``payload.to_bytes()``,
    ``encoding``, ``key_expr`` of the data key, ``timestamp``)."""

    data: bytes
    encoding: Any
    key_expr: str
    timestamp: Any

    @property
    def payload(self) -> _Relayed:
        return self

    def to_bytes(self) -> bytes:
        return self.data


def _declare_peer(node: Node, type_name: str, md5sum: str, name: str,
                  handle: Callable[[Any], None]) -> Any:
    """The subscription of ``node``'s peer key for ``name``; ``handle(sample)`` runs on a new
    thread per message (a peer message is rare: one per connection at most, as the user sends)."""
    prefix = f"{PEER_PREFIX}/{keys.mangle(node.name)}/"

    def on_sample(sample: zenoh.Sample) -> None:
        relayed = _Relayed(sample.payload.to_bytes(), sample.encoding,
                           str(sample.key_expr)[len(prefix):], sample.timestamp)
        threading.Thread(target=handle, args=(relayed,), name=f"hrc-peer{name}", daemon=True).start()

    key = peer_key(node.name, keys.data_key(type_name, md5sum, name, "*"))
    return node.session.declare_subscriber(key, direct(on_sample))


def type_info(data_class: Any) -> tuple[str, str, str]:
    """``(type, md5, definition)`` of a message class (or AnyMsg-like class/instance)."""
    try:
        return data_class._type, data_class._md5sum, data_class._full_text
    except AttributeError as exc:
        raise ROSException(
            f"{data_class!r} is not a ROS message class (no _type/_md5sum/_full_text)") from exc


def _is_any(data_class: Any) -> bool:
    return getattr(data_class, "_type", None) == "*"


def build_message(data_class: type[Any], args: tuple, kwds: dict) -> Any:
    """genpy's ``args_kwds_to_message``: one message instance, or constructor arguments."""
    if len(args) == 1 and not kwds and isinstance(args[0], _msg.Message):
        return args[0]
    if args and isinstance(args[0], _msg.Message) and not isinstance(args[0], data_class):
        raise TypeError(f"expected [{data_class._type}] but got [{args[0]._type}]")
    return data_class(*args, **kwds)


class Publisher(Endpoint):
    """``rospy.Publisher(name, data_class, subscriber_listener=None, latch=False, headers=None,
    queue_size=None)``.

    ``subscriber_listener``: a ``SubscribeListener``-like object told when subscribing nodes
    connect and leave (see the module docstring); ``headers``: extra connection headers the
    subscribers see in ``_connection_header``.

    ``data_class`` may be an ``AnyMsg`` subclass with a concrete ``_type``/``_md5sum``/``_full_text``
    (``hrc_bridge.msg.any_msg_class``): then ``publish`` takes ``AnyMsg`` instances (or ``bytes``)
    and sends their bytes unchanged (bag play, bridges).
    """

    def __init__(self, name: str, data_class: type[Any], subscriber_listener: Any = None,
                 tcp_nodelay: bool = False, latch: bool = False, headers: dict | None = None,
                 queue_size: int | None = None, *,
                 node: Node | None = None) -> None:
        self._attach(node, name)
        self.data_class = data_class
        self.type, self.md5sum, self.definition = type_info(data_class)
        if self.type == "*":
            raise ROSException(
                f"Publisher [{self.name}]: AnyMsg needs a concrete type (use hrc_bridge.msg.any_msg_class)")
        self.latch = bool(latch)
        self.queue_size = queue_size
        self._raw = issubclass(data_class, _msg.AnyMsg) if isinstance(data_class, type) else False
        self._has_header = bool(getattr(data_class, "_has_header", False)) and not self._raw
        self._seq = 0
        self._matching: list[bool] | None = None
        self._last: bytes | None = None  # a latched publisher's last message (re-sent by _rebind)
        self._serialize = _msg.serialize
        # fast paths of publish(): an instance of exactly this class, with no header or with a
        # header whose seq publish() sets (as rospy does)
        self._fast = None if (self._raw or self._has_header) else data_class
        self._stamped = data_class if self._has_header else None
        self.headers = clean_headers(headers)
        self._peers: _PeerWatch | None = None
        self._declare()
        self._announce()
        if subscriber_listener is not None:
            self._peers = _PeerWatch(self, subscriber_listener)

    def _declare(self) -> None:
        """Declare the Zenoh publisher of ``self.name`` with ``self._node``'s callerid."""
        sess = self._node.session
        self.key = keys.data_key(self.type, self.md5sum, self.name, self._node.bridge_ns)
        encoding = self._encoding = caller_encoding(self._node.name, bool(self.headers))
        self._pub: zenoh.Publisher | zx.AdvancedPublisher
        self._put: Callable[[bytes], Any]
        if self.latch:
            self._pub = zx.declare_advanced_publisher(
                sess, self.key, encoding=encoding, cache=zx.CacheConfig(1), publisher_detection=True,
                congestion_control=zenoh.CongestionControl.BLOCK)
            self._put = self._put_latched
        else:
            self._pub = sess.declare_publisher(
                self.key, encoding=encoding, congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE)
            self._put = self._pub.put

    def _announcement(self) -> Announcement:
        return Announcement("pub", self.type, self.md5sum, self.definition, self.latch, beacon="pub",
                            extra={"headers": self.headers} if self.headers else None)

    def _announce(self) -> None:
        super()._announce()
        if self._last is not None:  # moved by Node.adopt: a latched message is sent again
            self._put(self._last)

    def _move(self, old: Node, renamed: bool) -> Callable[[], None]:
        """A new Zenoh publisher: the key may have changed, the callerid in the encoding did."""
        old_pub = self._pub
        self._matching = None
        self._declare()

        def release() -> None:
            undeclare(old_pub)
            if self._peers is not None:
                self._peers.refresh()

        return release

    def _put_latched(self, data: bytes) -> None:
        self._last = data
        self._pub.put(data)

    def publish(self, message: Any = _NONE, /, *args: Any, **kwds: Any) -> None:
        """Publish a message instance, or build one from constructor ``args``/``kwds``.

        (rospy's ``publish(*args, **kwds)``: the first argument is positional-only, so every
        keyword still names a field.)
        """
        if not args and not kwds:
            cls = message.__class__
            if cls is self._fast or cls is self._stamped:
                if cls is self._stamped:
                    self._seq += 1
                    message.header.seq = self._seq
                try:
                    data = message._serialize()
                except Exception as exc:  # a field of the wrong type, named
                    raise ROSSerializationException(f"publish() to [{self.name}]: {exc}") from exc
                self._put(data)
                return
        self._publish(args if message is _NONE else (message, *args), kwds)

    def _publish(self, args: tuple, kwds: dict) -> None:
        self._put(self._message_bytes(args, kwds))

    def _message_bytes(self, args: tuple, kwds: dict) -> bytes:
        """The body ``publish(*args, **kwds)`` sends (the slow path: any argument form, checked)."""
        if self._closed:
            raise ROSException(f"publish() to an unregistered() handle of [{self.name}]")
        if self._raw or (len(args) == 1 and isinstance(args[0], _msg.AnyMsg)):
            return self._raw_bytes(args, kwds)
        else:
            message: Any
            if len(args) == 1 and not kwds and args[0].__class__ is self.data_class:
                message = args[0]
            else:
                try:
                    message = build_message(self.data_class, args, kwds)
                except (TypeError, ValueError) as exc:
                    raise ROSSerializationException(f"publish() to [{self.name}]: {exc}") from exc
                if message._type != self.type or message._md5sum != self.md5sum:
                    raise ROSSerializationException(
                        f"publish() to [{self.name}]: expected [{self.type}] but got [{message._type}]")
            if self._has_header:
                self._seq += 1
                message.header.seq = self._seq
            try:
                return self._serialize(message)
            except (TypeError, ValueError, AttributeError, _msg.SerializationError) as exc:
                raise ROSSerializationException(f"publish() to [{self.name}]: {exc}") from exc

    def _peer_publish(self, node: str, message: Any) -> None:
        """Send ``message`` to the subscriptions of ``node`` only (``peer_publish`` of a listener)."""
        data = self._message_bytes((message,), {})
        self._node.session.put(peer_key(node, self.key), data, encoding=self._encoding,
                               congestion_control=zenoh.CongestionControl.BLOCK)

    def _raw_bytes(self, args: tuple, kwds: dict) -> bytes:
        if len(args) != 1 or kwds:
            raise ROSSerializationException(f"publish() to raw topic [{self.name}] takes one message")
        message = args[0]
        if isinstance(message, (bytes, bytearray, memoryview)):
            return bytes(message)
        md5 = getattr(message, "_md5sum", None)
        if md5 not in (self.md5sum, "*"):
            raise ROSSerializationException(
                f"publish() to [{self.name}]: expected [{self.type}/{self.md5sum}] "
                f"but got [{getattr(message, '_type', type(message).__name__)}/{md5}]")
        try:
            return self._serialize(message)
        except Exception as exc:  # anything unserializable is the caller's error, named
            raise ROSSerializationException(f"publish() to [{self.name}]: {exc}") from exc

    def publish_bytes(self, data: bytes) -> None:
        """Send an already-serialized body as is (fast path for bag play)."""
        self._put(data)

    def get_num_connections(self) -> int:
        """Subscribers (of this md5, or AnyMsg) on the graph."""
        return sum(1 for t in self._node.graph.find("sub", self.name) if t.md5sum in (self.md5sum, "any"))

    def has_subscribers(self) -> bool:
        """Cheap check for any matching Zenoh subscriber (service mirroring calls it per call).

        Kept up to date by a Zenoh matching listener, so the check is an attribute read.
        """
        if self._matching is None:
            pub = self._pub
            if not isinstance(pub, zenoh.Publisher):  # a latched one has no matching status
                return self.get_num_connections() > 0
            state = [False]

            def update(status: Any) -> None:
                state[0] = bool(status.matching)

            try:
                self._matching_listener = pub.declare_matching_listener(direct(update))
                status: Any = pub.matching_status  # a MatchingStatus (the stub says bool)
                state[0] = bool(status.matching)
            except Exception:  # undeclared, or session closed: ask the graph instead
                return self.get_num_connections() > 0
            self._matching = state
        return self._matching[0]

    def close(self) -> None:
        """``unregister()``: leave the graph; ``publish`` raises ``ROSException`` afterwards."""
        if not self._closed:
            self._fast = self._stamped = None  # publish() takes the checked path, which raises
        super().close()

    def _release(self) -> None:
        if self._peers is not None:
            self._peers.close()
        undeclare(self._pub)

    unregister = close

    def __repr__(self) -> str:
        return f"<Publisher {self.name} [{self.type}]>"


class _PeerWatch:
    """A publisher's ``subscriber_listener``: the subscribing nodes of its topic (of its md5, or
    AnyMsg), diffed against the graph on every change of its subscription tokens; the listener's
    calls run in order on this watch's own thread (never the graph's: they may block)."""

    def __init__(self, pub: Publisher, listener: Any) -> None:
        self.pub = pub
        self.listener = listener
        self.connected: set[str] = set()
        self._lock = threading.Lock()
        self._events: queue.Queue = queue.Queue()
        self._graph = pub._node.graph
        self._graph.listeners.append(self._on_graph)
        self._thread = threading.Thread(target=self._run, name=f"hrc-peers{pub.name}", daemon=True)
        self._thread.start()
        self.refresh()

    def _on_graph(self, added: bool, tok: Any) -> None:
        if tok.kind == "sub" and tok.name == self.pub.name:
            self.refresh()

    def refresh(self) -> None:
        pub = self.pub
        with self._lock:
            now = {t.node for t in self._graph.find("sub", pub.name) if t.md5sum in (pub.md5sum, "any")}
            new, gone = sorted(now - self.connected), sorted(self.connected - now)
            self.connected = now
            for _node in gone:
                self._events.put(("unsubscribe", len(now)))
            for node in new:
                self._events.put(("subscribe", node))

    def _run(self) -> None:
        while True:
            event = self._events.get()
            if event is None:
                return
            kind, arg = event
            pub = self.pub
            try:
                if kind == "subscribe":
                    peer_publish = functools.partial(pub._peer_publish, arg)
                    self.listener.peer_subscribe(pub.name, pub.publish, peer_publish)
                else:
                    self.listener.peer_unsubscribe(pub.name, arg)
            except Exception:  # a listener that raised: logged, like a rospy callback
                try:
                    pub._node.log.err(f"subscriber_listener of [{pub.name}] failed:\n"
                                      f"{traceback.format_exc()}", stacklevel=0)
                except Exception:  # logging itself failed (node shutting down)
                    traceback.print_exc()

    def close(self) -> None:
        if self._on_graph in self._graph.listeners:
            self._graph.listeners.remove(self._on_graph)
        self._events.put(None)


class _Receiver:
    """A Zenoh advanced subscription drained by one daemon thread (shared by the subscriber kinds)."""

    def __init__(self, node: Node, name: str, type_name: str, md5sum: str, queue_size: int | None,
                 handle: Callable[[zenoh.Sample], None],
                 allowed_origin: zenoh.Locality | None = None,
                 serve: Callable[[_Receiver], None] | None = None) -> None:
        self._node = node
        self.handle = handle
        #: the thread's loop: ``serve(self)`` (a typed Subscriber's own loop), else one
        #: ``handle(sample)`` per sample
        self.serve = serve
        self.name = name
        self.type_name, self.md5sum, self.queue_size = type_name, md5sum, queue_size
        self.allowed_origin = allowed_origin
        self._any = type_name == "*"
        handler = (zenoh.handlers.RingChannel(int(queue_size)) if queue_size and queue_size > 0
                   else zenoh.handlers.FifoChannel(UNBOUNDED_QUEUE))
        self.key = keys.data_key("*" if self._any else type_name, md5sum, name, "*")
        origin: dict[str, Any] = {} if allowed_origin is None else {"allowed_origin": allowed_origin}
        self._sub = zx.declare_advanced_subscriber(
            node.session, self.key, handler, history=zx.HistoryConfig(detect_late_publishers=True),
            **origin)
        self._conns: dict = {}
        self._waited: set[str] = set()  # publishers whose token was awaited once
        self._last_enc: Any = None
        self._last_conn: Any = None
        #: set by a typed Subscriber while the graph has at most one publisher of its md5: then
        #: every sample is that publisher's and reading its encoding per message is skipped
        self.single = False
        #: the rospy header dict of the single publisher once known (``single`` and a sample
        #: seen), else None: the per-message read of a typed subscriber
        self.header: dict | None = None
        self._closed = False

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name=f"hrc-sub{self.name}", daemon=True)
        self._thread.start()

    def connection(self, sample: Any, definition: str | None,
                   remember: bool = True) -> tuple[ConnectionInfo, dict]:
        """Connection info of a sample and its rospy header dict, cached per publisher.

        A typed subscription only ever sees its own type and md5, so the callerid alone identifies
        the connection (and consecutive samples of one publisher share it; with a single publisher
        on the graph the sample is not even looked at); an AnyMsg one also needs the key (type and
        md5 of that publisher). ``remember=False`` (a peer message, on a thread of its own) leaves
        the receiving thread's last-connection shortcut alone.
        """
        if remember and self.single and self._last_conn is not None:
            return self._last_conn
        enc = sample.encoding
        if remember and self._last_conn is not None and not self._any and enc == self._last_enc:
            return self._last_conn
        caller = callerid_of(enc)
        key = str(sample.key_expr) if self._any else ""
        ck = (key, caller) if self._any else caller
        found = self._conns.get(ck)
        if found is None:
            dk = keys.parse_data_key(key or str(sample.key_expr))
            type_name, md5 = (dk.type, dk.md5sum) if dk else ("*", "*")
            tokens = self._publisher_tokens(caller)
            latched = any(t.latched for t in tokens)
            extra: tuple = ()
            if definition is None or has_headers(enc):
                endpoint = self._publisher_endpoint(caller, md5)
                if definition is None:
                    definition = endpoint.get("definition", "")
                extra = tuple(clean_headers(endpoint.get("headers")).items())
            info = ConnectionInfo(self.name, type_name, md5, definition, latched, caller, headers=extra)
            found = (info, info.header())
            if tokens or not caller:  # else the graph has not caught up yet: ask again next time
                self._conns[ck] = found
            else:
                return found
        if not remember:
            return found
        self._last_enc, self._last_conn = enc, found
        if self.single:
            self.header = found[1]
        return found

    def _publisher_tokens(self, caller: str) -> list:
        """The graph's tokens of ``caller``'s publisher of this topic.

        A publisher's first sample (a latched one above all, sent from its cache the moment we
        subscribe) can arrive before its liveliness token: wait for the token once per publisher,
        so that the first message's connection header already says whether it is latched.
        """
        graph = self._node.graph

        def find() -> list:
            return [t for t in graph.find("pub", self.name) if t.node == caller]

        tokens = find()
        if not tokens and caller and caller not in self._waited:
            self._waited.add(caller)
            graph.wait_for(lambda: bool(find()), TOKEN_WAIT)
            tokens = find()
        return tokens

    def _publisher_endpoint(self, caller: str, md5: str) -> dict:
        """``caller``'s metadata entry of its publisher of this topic and md5 (``{}``: none)."""
        if caller:
            for ep in _graph.metadata(caller, session=self._node.session).get("endpoints", []):
                if ep["kind"] == "pub" and ep["name"] == self.name and ep["md5sum"] == md5:
                    return ep
        return {}

    def _run(self) -> None:
        if self.serve is not None:
            self.serve(self)
            return
        handle = self.handle
        try:
            samples = iter(self._sub)
        except Exception:  # undeclared or session closed already
            return
        for sample in samples:  # ends when the subscription is undeclared or the session closes
            if self._closed:
                return
            try:
                handle(sample)
            except Exception:  # the subscriber's own error reporting failed: keep receiving
                traceback.print_exc()

    def moved(self, node: Node, name: str) -> _Receiver:
        """This receiver moved to ``node``: the same subscription (its key names no node), or a new
        one on ``name`` when the new node resolves the topic differently (remapping)."""
        if name == self.name:
            self._node = node
            self._conns.clear()
            return self
        new = _Receiver(node, name, self.type_name, self.md5sum, self.queue_size, self.handle,
                        self.allowed_origin, self.serve)
        new.start()
        self.close()
        return new

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        undeclare(self._sub)


REMOTE = zenoh.Locality.REMOTE
SESSION_LOCAL = zenoh.Locality.SESSION_LOCAL
ANY = zenoh.Locality.ANY


def locality(origin: str | zenoh.Locality | None) -> zenoh.Locality | None:
    """``allowed_origin`` as a ``zenoh.Locality`` (``None`` stays ``None``: Zenoh's default, any)."""
    if origin is None or isinstance(origin, zenoh.Locality):
        return origin
    value = {"any": ANY, "remote": REMOTE, "session_local": SESSION_LOCAL}.get(str(origin).lower())
    if value is None:
        raise ValueError(f"allowed_origin must be 'any', 'remote' or 'session_local', not {origin!r}")
    return value


class Subscriber(Endpoint):
    """``rospy.Subscriber(name, data_class, callback=None, callback_args=None, queue_size=None)``.

    The callback runs on this subscriber's thread as ``callback(msg)`` or
    ``callback(msg, callback_args)``; ``msg._connection_header`` is set as in rospy. With
    ``AnyMsg`` the callback gets ``AnyMsg`` instances carrying the publisher's type, md5 and
    definition.
    """

    def __init__(self, name: str, data_class: type[Any], callback: Callable[..., Any] | None = None,
                 callback_args: Any = None, queue_size: int | None = None, buff_size: int = 65536,
                 tcp_nodelay: bool = False, *, node: Node | None = None) -> None:
        self._attach(node, name)
        self.data_class = data_class
        self.type, self.md5sum, self.definition = type_info(data_class)
        self._any = _is_any(data_class)
        self.callback = callback
        self.callback_args = callback_args
        self.queue_size = queue_size
        self._warned = False
        self._deserialize = _msg.deserialize
        self._bad: set[str] = set()
        #: the class whose generated reader the fast path runs (None: AnyMsg kinds, slow path only)
        self._generated: type[Any] | None = (None if self._any or not isinstance(data_class, type)
                           or issubclass(data_class, _msg.AnyMsg) else data_class)
        self._receiver = _Receiver(self._node, self.name, self.type, self.md5sum, queue_size,
                                   self._handle_untyped,
                                   serve=self._serve if self._generated is not None else None)
        self._announce()
        self._receiver.start()

    def _announcement(self) -> Announcement:
        return Announcement("sub", self.type, "any" if self._any else self.md5sum, self.definition,
                            beacon=None if self._any else "sub")

    def _announce(self) -> None:
        # the peer subscription first: a publisher's listener may send to it once it sees the token
        self._peer_sub = _declare_peer(self._node, "*" if self._any else self.type, self.md5sum, self.name,
                                       self._handle_peer)
        super()._announce()
        if not self._any:
            self._node.graph.listeners.append(self._on_graph)
            for tok in self._node.graph.find("pub", self.name):
                self._on_graph(True, tok)

    def _move(self, old: Node, renamed: bool) -> None:
        """The same subscription (unless ``renamed``) and a new peer subscription, under the new node."""
        undeclare(self._peer_sub)
        self._forget_graph(old)
        self._receiver = self._receiver.moved(self._node, self.name)

    def _forget_graph(self, node: Node) -> None:
        if self._on_graph in node.graph.listeners:
            node.graph.listeners.remove(self._on_graph)

    def _on_graph(self, added: bool, tok: Any) -> None:
        if tok.kind != "pub" or tok.name != self.name:
            return
        if tok.md5sum == self.md5sum:
            rx = self._receiver
            rx.single = False
            rx.header = rx._last_conn = None
            same = [t for t in self._node.graph.find("pub", self.name) if t.md5sum == self.md5sum]
            rx.single = len(same) <= 1
        elif added and not self._warned:
            self._warned = True
            self._node.log.warn(
                f"Could not process inbound connection from [{tok.node}] on topic [{self.name}]: "
                f"md5sums do not match: [{tok.md5sum}] ({tok.type}) vs. [{self.md5sum}] ({self.type}); "
                "dropping connection", stacklevel=0)

    def _serve(self, rx: _Receiver) -> None:
        """The receiving thread of a typed subscriber: per sample, deserialize, attach the
        connection header, run the callback.

        The common case (a message that reads cleanly, from the only publisher) is straight-line
        code on locals: the payload's bytes, the generated reader on a new instance, the cached
        connection, the callback. Everything else takes ``_handle_slow``, which names the problem.
        """
        cls = self._generated
        if cls is None:  # (only typed subscribers serve their receiver themselves)
            return
        read = cls._deserialize_into
        new = _new
        definition = self.definition
        connection = rx.connection
        slow = self._handle_slow
        cb, args = self.callback, self.callback_args
        try:
            samples = iter(rx._sub)  # (iterating costs less per sample than calling recv())
        except Exception:  # undeclared or session closed already
            return
        for sample in samples:  # ends when the subscription is undeclared or the session closes
            if rx._closed:
                return
            data = sample.payload.to_bytes()
            message: Any = new(cls)
            try:
                ok = read(message, data) == len(data)
            except Exception:  # a message that does not read cleanly: named by the slow path
                ok = False
            if not ok:
                try:
                    slow(sample, data)
                except Exception:  # the subscriber's own error reporting failed: keep receiving
                    traceback.print_exc()
                continue
            header = rx.header
            message._connection_header = header or connection(sample, definition)[1]
            if cb is not None:
                try:
                    if args is None:
                        cb(message)
                    else:
                        cb(message, args)
                except Exception:  # rospy logs a bad callback and keeps the subscription
                    self._callback_failed(cb)

    def _handle_untyped(self, sample: zenoh.Sample) -> None:
        self._handle_slow(sample, sample.payload.to_bytes())

    def _handle_peer(self, sample: _Relayed) -> None:
        if not self._closed:
            self._handle_slow(sample, sample.data, remember=False)

    def _handle_slow(self, sample: Any, data: bytes, remember: bool = True) -> None:
        if self._any:
            info, header = self._receiver.connection(sample, None, remember)
            message: Any = _msg.AnyMsg(data, info.type, info.md5sum, info.definition)
        else:
            try:
                message = self._deserialize(self.data_class, data)
            except Exception as exc:  # garbage on the wire: report once per publisher, keep going
                info, header = self._receiver.connection(sample, self.definition, remember)
                if info.callerid not in self._bad:
                    self._bad.add(info.callerid)
                    self._node.log.err(f"cannot deserialize [{self.type}] from [{info.callerid}] on "
                                       f"[{self.name}]: {exc}", stacklevel=0)
                return
            info, header = self._receiver.connection(sample, self.definition, remember)
        try:
            message._connection_header = header
        except AttributeError:
            pass
        self._dispatch(message)

    def _dispatch(self, message: Any) -> None:
        cb = self.callback
        if cb is None:
            return
        try:
            if self.callback_args is None:
                cb(message)
            else:
                cb(message, self.callback_args)
        except Exception:  # rospy logs a bad callback and keeps the subscription
            self._callback_failed(cb)

    def _callback_failed(self, cb: Callable[..., Any]) -> None:
        """Log the exception being handled, as rospy logs a callback that raised."""
        try:
            self._node.log.err(f"bad callback: {cb!r}\n{traceback.format_exc()}", stacklevel=0)
        except Exception:  # logging itself failed (node shutting down): keep receiving
            traceback.print_exc()

    def get_num_connections(self) -> int:
        """Publishers on the graph this subscriber can receive from."""
        return sum(1 for t in self._node.graph.find("pub", self.name) if self._any or t.md5sum == self.md5sum)

    def _release(self) -> None:
        self._receiver.close()
        undeclare(self._peer_sub)
        self._forget_graph(self._node)

    unregister = Endpoint.close

    def __repr__(self) -> str:
        return f"<Subscriber {self.name} [{self.type}]>"


class RawSubscriber(Endpoint):
    """Bytes of every message on ``topic``, of any type: ``callback(data: bytes, info: ConnectionInfo)``.

    For the recorder and bridges: ``info`` carries the publisher's type, md5, full definition,
    latching and callerid, and ``receipt_time`` (wall clock, seconds).

    ``allowed_origin`` filters by where the publisher lives: ``None`` / ``"any"`` (default: every
    publisher), ``"remote"`` (only other processes' sessions: a bridge that also publishes on the
    topic does not hear itself back), ``"session_local"`` (only this process); a
    ``zenoh.Locality`` works too.
    """

    def __init__(self, topic: str, callback: Callable[[bytes, ConnectionInfo], Any],
                 queue_size: int | None = None, *, node: Node | None = None,
                 allowed_origin: str | zenoh.Locality | None = None) -> None:
        origin = locality(allowed_origin)
        self._attach(node, topic)
        self.callback = callback
        # Zenoh applies allowed_origin to live samples only, not to the history a latched
        # publisher's cache answers with: samples are also checked here by the session id in
        # their timestamp (every hrc_bridge session stamps its samples)
        self._keep_local = None if origin in (None, ANY) else origin == SESSION_LOCAL
        self._own_id = str(self._node.session.zid())
        self._receiver = _Receiver(self._node, self.name, "*", "*", queue_size, self._handle, origin)
        self._announce()
        self._receiver.start()

    def _announcement(self) -> Announcement:
        return Announcement("sub", "*", "any", "")

    def _announce(self) -> None:
        self._peer_sub = _declare_peer(self._node, "*", "*", self.name, self._handle_peer)
        super()._announce()

    def _move(self, old: Node, renamed: bool) -> None:
        """The same subscription (unless ``renamed``) and a new peer subscription, under the new node."""
        undeclare(self._peer_sub)
        self._receiver = self._receiver.moved(self._node, self.name)

    def _handle_peer(self, sample: _Relayed) -> None:
        if not self._closed:
            self._handle(sample, remember=False)

    def _handle(self, sample: Any, remember: bool = True) -> None:
        now = time.time()
        if self._keep_local is not None:
            stamp = sample.timestamp
            local = stamp is not None and str(stamp.get_id()) == self._own_id
            if local != self._keep_local:
                return
        data = sample.payload.to_bytes()
        info, _ = self._receiver.connection(sample, None, remember)
        try:
            self.callback(data, ConnectionInfo(info.topic, info.type, info.md5sum, info.definition,
                                               info.latched, info.callerid, now, info.headers))
        except Exception:  # report and keep the subscription, like a rospy callback
            print(f"[ERROR] raw subscriber callback on [{self.name}] failed:\n{traceback.format_exc()}",
                  file=sys.stderr)

    def _release(self) -> None:
        self._receiver.close()
        undeclare(self._peer_sub)

    unregister = Endpoint.close


def wait_for_message(topic: str, topic_type: type[Any], timeout: float | None = None, *,
                     node: Node | None = None) -> Any:
    """``rospy.wait_for_message``: the next message on ``topic`` (a latched one counts).

    ``ROSException`` on timeout, ``ROSInterruptException`` when the node shuts down.
    """
    node = get_node(node)
    box: list[Any] = []
    got = threading.Event()

    def cb(m: Any) -> None:
        if not box:
            box.append(m)
            got.set()

    sub = Subscriber(topic, topic_type, cb, queue_size=1, node=node)
    try:
        deadline = None if timeout is None else time.monotonic() + float(timeout)
        while not got.is_set():
            if node.is_shutdown():
                raise ROSInterruptException("rospy shutdown")
            left = 0.1 if deadline is None else min(0.1, deadline - time.monotonic())
            if left <= 0:
                raise ROSException(f"timeout exceeded while waiting for message on topic {sub.name}")
            got.wait(left)
        return box[0]
    finally:
        sub.unregister()
