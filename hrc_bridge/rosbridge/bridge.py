"""The graph side of the server, shared by all its clients: publishers, subscriptions, service proxies.

One :class:`Bridge` per server process, on the node ``/rosbridge_websocket``:

* publishers are shared per topic by every client that advertised it (rosbridge's registration
  manager); when the last client unadvertises (or goes), the publisher lives on for
  ``unregister_timeout`` seconds, so subscribers of a client that reconnects see no gap;
* subscriptions: one transport subscriber per topic (typed, or raw for ``cbor-raw``), whose
  callback hands each message to every client subscription; each encoding of a message is made
  once for all clients that want it (see :class:`Feed`);
* service calls run on the bridge's call threads (:attr:`Bridge.calls`), through persistent proxies
  cached per (service, type, serving node): a server on this host answers over its direct socket
  (:mod:`hrc_bridge.transport.direct`), any other through Zenoh.

Everything here is thread-safe: transport callbacks run on transport threads, protocol ops on the
server's event loop.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import Message, UnknownTypeError, get_message_class, get_service_class
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.services import ServiceProxy
from hrc_bridge.transport.topics import ConnectionInfo, Publisher, RawSubscriber, Subscriber

from . import encoding
from .conversion import extract_cbor_values, extract_values

CALL_THREADS = 64  # service calls in flight at once, over all clients


class BridgeError(HrcBridgeError):
    """A request the graph side refuses: unknown type, type conflict, a topic of unknown type."""


def message_class(type_: str) -> type[Message]:
    try:
        return get_message_class(type_)
    except (UnknownTypeError, ValueError) as exc:
        raise BridgeError(f"Unable to load the message class for type [{type_}]: {exc}") from exc


def service_class(type_: str) -> Any:
    try:
        return get_service_class(type_)
    except (UnknownTypeError, ValueError) as exc:
        raise BridgeError(f"Unable to load the service class for type [{type_}]: {exc}") from exc


@dataclass
class Settings:
    """The server's parameters (the real node's private parameters of the same names)."""

    port: int = 9090
    address: str = "127.0.0.1"
    unregister_timeout: float = 10.0
    fragment_timeout: float = 600.0
    delay_between_messages: float = 0.0
    max_message_size: int | None = None
    websocket_max_size: int = 128 * 1024 * 1024
    websocket_ping_interval: float = 0.0
    websocket_ping_timeout: float = 30.0
    use_compression: bool = False
    topics_glob: list[str] = field(default_factory=list)
    services_glob: list[str] = field(default_factory=list)
    params_glob: list[str] = field(default_factory=list)
    outbox_bytes: int = 256 * 1024 * 1024
    view: bool = True
    rosapi: bool = True


# --- publishers ---------------------------------------------------------------------------------
@dataclass
class _Registration:
    publisher: Publisher
    type: str
    clients: set[int] = field(default_factory=set)
    timer: asyncio.TimerHandle | None = None


class Publishers:
    """Publishers shared per topic, unregistered ``unregister_timeout`` s after their last client."""

    def __init__(self, bridge: Bridge) -> None:
        self._bridge = bridge
        self._topics: dict[str, _Registration] = {}

    def register(self, client: int, topic: str, type_: str | None, latch: bool = False,
                 queue_size: int | None = None) -> _Registration:
        reg = self._topics.get(topic)
        if reg is None:
            if not type_:
                type_ = self._bridge.topic_type(topic)
                if not type_:
                    raise BridgeError(f"Cannot infer topic type for topic {topic} as it is not yet "
                                      "advertised")
            known = self._bridge.topic_type(topic)
            if known and known != type_:
                raise BridgeError(f"Tried to register topic {topic} with type {type_} but it is already "
                                  f"established with type {known}")
            cls = message_class(type_)
            reg = _Registration(Publisher(topic, cls, latch=latch, queue_size=queue_size,
                                          node=self._bridge.node), type_)
            self._topics[topic] = reg
        elif type_ and type_ != reg.type:
            raise BridgeError(f"Tried to register topic {topic} with type {type_} but it is already "
                              f"established with type {reg.type}")
        if reg.timer is not None:
            reg.timer.cancel()
            reg.timer = None
        reg.clients.add(client)
        return reg

    def get(self, topic: str) -> _Registration | None:
        return self._topics.get(topic)

    def unregister(self, client: int, topic: str) -> None:
        reg = self._topics.get(topic)
        if reg is None or client not in reg.clients:
            return
        reg.clients.discard(client)
        if not reg.clients:
            delay = self._bridge.settings.unregister_timeout
            reg.timer = self._bridge.loop.call_later(delay, self._expire, topic, reg)

    def _expire(self, topic: str, reg: _Registration) -> None:
        if self._topics.get(topic) is reg and not reg.clients:
            del self._topics[topic]
            reg.publisher.unregister()

    def close(self) -> None:
        for reg in self._topics.values():
            if reg.timer is not None:
                reg.timer.cancel()
            reg.publisher.unregister()
        self._topics.clear()


# --- subscriptions ------------------------------------------------------------------------------
class Outgoing:
    """One message as a feed hands it to its client subscriptions: encodings made on demand, once."""

    __slots__ = ("_cache", "body", "msg", "stamp", "topic")

    def __init__(self, topic: str, msg: Message | None, body: bytes | None, stamp: float) -> None:
        self.topic = topic
        self.msg = msg
        self.body = body
        self.stamp = stamp
        self._cache: dict[str, encoding.Frame] = {}

    def frame(self, compression: str) -> encoding.Frame:
        """The frame for ``compression`` (``none``, ``png``, ``cbor``, ``cbor-raw``)."""
        frame = self._cache.get(compression)
        if frame is None:
            if compression == "cbor-raw":
                assert self.body is not None
                frame = encoding.cbor_raw_frame(self.topic, self.body, self.stamp)
            elif compression == "cbor":
                assert self.msg is not None
                frame = encoding.cbor_frame(self.topic, extract_cbor_values(self.msg))
            else:
                text = self._cache.get("none")
                if text is None:
                    assert self.msg is not None
                    text = encoding.publish_json(self.topic, json.dumps(extract_values(self.msg)))
                    self._cache["none"] = text
                frame = text if compression == "none" else encoding.png_frame(str(text))
            self._cache[compression] = frame
        return frame


Sink = Callable[[Outgoing], None]


class Feed:
    """One transport subscription (typed or raw) fanned out to the client subscriptions on a topic."""

    def __init__(self, bridge: Bridge, topic: str, type_: str | None) -> None:
        self.topic = topic
        self.type = type_
        self.sinks: dict[int, Sink] = {}
        self._lock = threading.Lock()
        self._list: tuple[Sink, ...] = ()
        #: the last message of a latched publisher: handed to every sink that joins later, as a
        #: ROS subscriber of its own would get it
        self.latched: Outgoing | None = None
        if type_ is None:
            self._sub: Any = RawSubscriber(topic, self._on_raw, node=bridge.node)
        else:
            self._sub = Subscriber(topic, message_class(type_), self._on_msg, node=bridge.node)

    def add(self, key: int, sink: Sink) -> None:
        with self._lock:
            self.sinks[key] = sink
            self._list = tuple(self.sinks.values())
            latched = self.latched
        if latched is not None:
            sink(latched)

    def remove(self, key: int) -> bool:
        """Drop one sink; True when none is left (the caller then closes the feed)."""
        with self._lock:
            self.sinks.pop(key, None)
            self._list = tuple(self.sinks.values())
            return not self.sinks

    def _on_msg(self, msg: Message) -> None:
        out = Outgoing(self.topic, msg, None, time.time())
        header = getattr(msg, "_connection_header", None)
        if header and header.get("latching") == "1":
            self.latched = out
        for sink in self._list:
            sink(out)

    def _on_raw(self, data: bytes, info: ConnectionInfo) -> None:
        out = Outgoing(self.topic, None, data, info.receipt_time)
        if info.latched:
            self.latched = out
        for sink in self._list:
            sink(out)

    def close(self) -> None:
        self._sub.unregister()


class Bridge:
    """The server's graph side (see the module docstring)."""

    def __init__(self, node: Node, settings: Settings, loop: asyncio.AbstractEventLoop) -> None:
        self.node = node
        self.settings = settings
        self.loop = loop
        self.publishers = Publishers(self)
        self._feeds: dict[tuple[str, bool], Feed] = {}
        self._feeds_lock = threading.Lock()
        self._proxies: dict[tuple[str, str], tuple[str, ServiceProxy]] = {}
        self._proxies_lock = threading.Lock()
        #: the threads service calls run on (a call may take as long as its server does)
        self.calls = concurrent.futures.ThreadPoolExecutor(CALL_THREADS, "rosbridge-call")
        #: services advertised by clients: name -> the client's AdvertisedService
        self.advertised: dict[str, Any] = {}

    # graph lookups
    def topic_type(self, topic: str) -> str:
        """The type a publisher (else a typed subscriber) announces for ``topic``, or ``""``."""
        graph = self.node.graph
        with graph.cond:
            toks = [t for t in graph.tokens.values() if t.name == topic and t.kind in ("pub", "sub")]
        for kind in ("pub", "sub"):
            for t in toks:
                if t.kind == kind and t.type and t.type != "*":
                    return t.type
        reg = self.publishers.get(topic)
        return reg.type if reg else ""

    def service_type(self, service: str, wait: float = 0.5) -> str:
        """The type of the server of ``service`` (waiting up to ``wait`` s for it to be seen), or ``""``."""
        return self.service_server(service, wait)[0]

    def service_server(self, service: str, wait: float = 0.5) -> tuple[str, str]:
        """The type and node of the server of ``service`` (waiting up to ``wait`` s), or ``("", "")``."""
        graph = self.node.graph
        found: list[tuple[str, str]] = []

        def seen() -> bool:
            found[:] = [(t.type, t.node) for t in graph.find("srv", service)]
            return bool(found)

        graph.wait_for(seen, wait)
        return found[0] if found else ("", "")

    # subscriptions
    def subscribe(self, topic: str, type_: str | None, raw: bool, key: int, sink: Sink) -> str:
        """Attach ``sink`` to the feed of ``topic``; returns the feed's type (``""`` for raw)."""
        with self._feeds_lock:
            feed = self._feeds.get((topic, raw))
            if feed is None:
                if raw:
                    feed = Feed(self, topic, None)
                else:
                    known = self.topic_type(topic)
                    if type_ and known and known != type_:
                        raise BridgeError(f"Tried to subscribe to a topic {topic} using type {type_} but the "
                                          f"topic has already been advertised with type {known}")
                    type_ = type_ or known
                    if not type_:
                        raise BridgeError(f"Cannot infer topic type for topic {topic} as it is not yet "
                                          "advertised")
                    feed = Feed(self, topic, type_)
                self._feeds[(topic, raw)] = feed
            elif type_ and not raw and feed.type != type_:
                raise BridgeError(f"Tried to subscribe to a topic {topic} using type {type_} but the topic "
                                  f"has already been subscribed with type {feed.type}")
            feed.add(key, sink)
            return feed.type or ""

    def unsubscribe(self, topic: str, raw: bool, key: int) -> None:
        with self._feeds_lock:
            feed = self._feeds.get((topic, raw))
            if feed is not None and feed.remove(key):
                del self._feeds[(topic, raw)]
                feed.close()

    # services
    def proxy(self, service: str, type_: str, server: str = "") -> ServiceProxy:
        """The cached persistent proxy of ``service`` as served by node ``server``.

        Persistent, so that a server on this host is called over its direct socket (one thread
        hop per call instead of Zenoh's several); the proxy falls back to Zenoh by itself when
        that connection is busy or gone. Another serving node gets a new proxy (the old one is
        closed), so a service taken over is never called at its former server.
        """
        key = (service, type_)
        with self._proxies_lock:
            cached = self._proxies.get(key)
            if cached is not None and cached[0] == server:
                return cached[1]
            proxy = ServiceProxy(service, service_class(type_), persistent=True, node=self.node)
            self._proxies[key] = (server, proxy)
        if cached is not None:
            cached[1].close()
        return proxy

    def close(self) -> None:
        self.publishers.close()
        with self._feeds_lock:
            for feed in self._feeds.values():
                feed.close()
            self._feeds.clear()
        self.calls.shutdown(wait=False, cancel_futures=True)
        with self._proxies_lock:
            for _, proxy in self._proxies.values():
                proxy.close()
            self._proxies.clear()
