"""One client's rosbridge v2 protocol: incoming ops, outgoing frames, status messages.

The ops (ROSBRIDGE_PROTOCOL.md of rosbridge_suite): ``advertise``, ``unadvertise``, ``publish``,
``subscribe`` (``throttle_rate`` ms, ``queue_length``, ``fragment_size``, ``compression`` of
``none|png|cbor|cbor-raw``), ``unsubscribe``, ``call_service`` (answered by ``service_response``),
``advertise_service`` / ``service_response`` / ``unadvertise_service`` (the client serves a graph
service: calls reach it as ``call_service`` ops), ``set_level`` (``info|warning|error|none``; default
``error``) and ``fragment`` (parts of a larger message). Anything wrong (malformed JSON, no or an
unknown op, a missing or mistyped field, an unknown message type, a wrong field) is answered with a
``status`` op of level ``error`` naming the problem, carrying the request's ``id``; the connection
stays open.

A :class:`Client` knows nothing of websockets: it gets text/bytes through :meth:`Client.incoming`
and hands frames to ``send`` (a coroutine function) from one writer task, fed by a thread-safe
outbox that transport threads post to. The outbox holds at most ``outbox_bytes``; beyond that the
oldest frames are dropped and the client is told so in a ``warning`` status.
"""

from __future__ import annotations

import asyncio
import collections
import fnmatch
import itertools
import json
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import Message, Time
from hrc_bridge.transport.exceptions import ROSException, ServiceException
from hrc_bridge.transport.services import Service, default_timeout

from . import encoding
from .bridge import Bridge, BridgeError, Outgoing, service_class
from .conversion import ConversionError, extract_values, populate_args, populate_instance

LEVELS = {"info": 0, "warning": 1, "warn": 1, "error": 2, "none": 3}
COMPRESSIONS = ("none", "png", "cbor", "cbor-raw")
_ids = itertools.count(1)


class ProtocolError(HrcBridgeError):
    """A request that breaks the protocol: a missing or mistyped field, a bad value."""


def check_fields(msg: dict[str, Any], fields: list[tuple[bool, str, type | tuple[type, ...]]]) -> None:
    """rosbridge's ``basic_type_check``: required keys present, every given key of its type."""
    for required, name, types in fields:
        if name not in msg or msg[name] is None:
            if required:
                raise ProtocolError(f"Expected to find key {name} in message")
            continue
        value = msg[name]
        if not isinstance(value, types) or (isinstance(value, bool) and bool not in _as_tuple(types)):
            names = "/".join(t.__name__ for t in _as_tuple(types))
            raise ProtocolError(f"Expected key {name} to be type {names} but was {type(value).__name__}")


def _as_tuple(types: type | tuple[type, ...]) -> tuple[type, ...]:
    return types if isinstance(types, tuple) else (types,)


_NUM = (int, float)


@dataclass
class _SubParams:
    throttle_rate: float = 0
    queue_length: int = 0
    fragment_size: int | None = None
    compression: str = "none"


class ClientSubscription:
    """A client's subscription to one topic (one or more subscribe ``id``s, rosbridge's rules for
    combining them: the lowest throttle rate and queue length, the smallest fragment size, the
    strongest compression)."""

    def __init__(self, client: Client, topic: str) -> None:
        self.client = client
        self.topic = topic
        self.key = next(_ids)
        self.sids: dict[Any, _SubParams] = {}
        self.params = _SubParams()
        self.raw = False
        self._last = 0.0
        self._queue: collections.deque[Outgoing] = collections.deque()
        self._drain: asyncio.Task[None] | None = None
        self._wake = asyncio.Event()

    def update(self) -> None:
        subs = list(self.sids.values())
        frags = [s.fragment_size for s in subs if s.fragment_size is not None]
        compressions = {s.compression for s in subs}
        compression = "none"
        for c in ("png", "cbor", "cbor-raw"):
            if c in compressions:
                compression = c
        self.params = _SubParams(min(s.throttle_rate for s in subs), min(s.queue_length for s in subs),
                                 min(frags) if frags else None, compression)
        if self.params.queue_length > 0:
            self._queue = collections.deque(self._queue, maxlen=self.params.queue_length)
            if self._drain is None:
                self._drain = asyncio.get_running_loop().create_task(self._drain_queue())

    def deliver(self, out: Outgoing) -> None:
        """Called on a transport thread for every message of the topic."""
        params = self.params
        if params.queue_length > 0:
            self._queue.append(out)
            self.client.loop.call_soon_threadsafe(self._wake.set)
            return
        if params.throttle_rate > 0:
            now = time.monotonic()
            if (now - self._last) * 1000.0 < params.throttle_rate:
                return
            self._last = now
        self.client.post_message(out, params.compression, params.fragment_size)

    async def _drain_queue(self) -> None:
        while True:
            await self._wake.wait()
            self._wake.clear()
            while self._queue:
                out = self._queue.popleft()
                params = self.params
                self.client.post_message(out, params.compression, params.fragment_size)
                if params.throttle_rate > 0:
                    await asyncio.sleep(params.throttle_rate / 1000.0)

    def close(self) -> None:
        self.client.bridge.unsubscribe(self.topic, self.raw, self.key)
        if self._drain is not None:
            self._drain.cancel()


class _Pending:
    """A call of a client-served service waiting for the client's ``service_response``."""

    def __init__(self) -> None:
        self.done = threading.Event()
        self.result = False
        self.values: Any = None


class AdvertisedService:
    """A graph service whose calls the client answers (``advertise_service``)."""

    def __init__(self, client: Client, name: str, type_: str) -> None:
        self.client = client
        self.name = name
        self.type = type_
        self.cls = service_class(type_)
        self.pending: dict[str, _Pending] = {}
        self._lock = threading.Lock()
        self._ids = itertools.count(1)
        self.closed = False
        self.service = Service(name, self.cls, self._handle, node=client.bridge.node)

    def _handle(self, request: Message) -> Message:
        rid = f"service_request:{self.name}:{next(self._ids)}"
        waiter = _Pending()
        with self._lock:
            if self.closed:
                raise ServiceException(f"service {self.name} was unadvertised by its rosbridge client")
            self.pending[rid] = waiter
        self.client.post(json.dumps({"op": "call_service", "id": rid, "service": self.name,
                                     "args": extract_values(request)}))
        try:
            if not waiter.done.wait(default_timeout()):
                raise ServiceException(f"the rosbridge client serving {self.name} did not answer in time")
        finally:
            with self._lock:
                self.pending.pop(rid, None)
        if self.closed and not waiter.done.is_set():
            raise ServiceException(f"the rosbridge client serving {self.name} went away")
        if not waiter.result:
            raise ServiceException(f"the rosbridge client serving {self.name} failed: {waiter.values}")
        try:
            return populate_instance(waiter.values or {}, self.cls._response_class())
        except ConversionError as exc:
            raise ServiceException(f"bad response from the rosbridge client serving {self.name}: "
                                   f"{exc}") from exc

    def respond(self, rid: Any, result: bool, values: Any) -> bool:
        with self._lock:
            waiter = self.pending.get(rid)
        if waiter is None:
            return False
        waiter.result, waiter.values = result, values
        waiter.done.set()
        return True

    def close(self) -> None:
        with self._lock:
            self.closed = True
            waiters = list(self.pending.values())
        for waiter in waiters:  # fail the calls in flight now, not at their timeout
            waiter.result, waiter.values = False, "the rosbridge client went away"
            waiter.done.set()
        self.service.shutdown("unadvertised by its rosbridge client")


@dataclass(eq=False)
class Client:
    """One connected client (see the module docstring)."""

    bridge: Bridge
    send: Callable[[encoding.Frame], Awaitable[None]]
    name: str = ""
    id: int = field(default_factory=lambda: next(_ids))
    level: int = LEVELS["error"]

    def __post_init__(self) -> None:
        self.loop = self.bridge.loop
        self.settings = self.bridge.settings
        self.subscriptions: dict[str, ClientSubscription] = {}
        self.topics: set[str] = set()
        self.services: dict[str, AdvertisedService] = {}
        self.defrag = encoding.Defragmenter(self.settings.fragment_timeout)
        self.closed = False
        self._outbox: collections.deque[encoding.Frame] = collections.deque()
        self._outbox_bytes = 0
        self._dropped = 0
        self._lock = threading.Lock()
        self._wake = asyncio.Event()
        self._waking = False
        self.ops: dict[str, Callable[[dict[str, Any]], Any]] = {
            "advertise": self.op_advertise, "unadvertise": self.op_unadvertise, "publish": self.op_publish,
            "subscribe": self.op_subscribe, "unsubscribe": self.op_unsubscribe,
            "call_service": self.op_call_service, "advertise_service": self.op_advertise_service,
            "service_response": self.op_service_response,
            "unadvertise_service": self.op_unadvertise_service, "set_level": self.op_set_level,
            "fragment": self.op_fragment,
        }

    # --- outgoing --------------------------------------------------------------------------------
    def post(self, frame: encoding.Frame) -> None:
        """Queue one frame (any thread)."""
        if self.closed:
            return
        with self._lock:
            self._outbox.append(frame)
            self._outbox_bytes += len(frame)
            while self._outbox_bytes > self.settings.outbox_bytes and len(self._outbox) > 1:
                self._outbox_bytes -= len(self._outbox.popleft())
                self._dropped += 1
            if self._waking:
                return
            self._waking = True
        try:
            self.loop.call_soon_threadsafe(self._wake.set)
        except RuntimeError:  # the loop is closed: the server is going down
            pass

    def post_message(self, out: Outgoing, compression: str, fragment_size: int | None) -> None:
        try:
            frame = out.frame(compression)
        except Exception as exc:  # an unencodable message is reported, never a dead feed
            self.status("error", f"Unable to encode a message of {out.topic}: {exc}")
            return
        if fragment_size is None:
            fragment_size = self.settings.max_message_size
        if fragment_size is not None and isinstance(frame, str) and len(frame) > fragment_size:
            for part in encoding.fragments(frame, fragment_size, None):
                self.post(part)
        else:
            self.post(frame)

    def status(self, level: str, text: str, mid: Any = None) -> None:
        """A ``status`` op to the client, if ``level`` passes its ``set_level``."""
        if LEVELS.get(level, 2) < self.level or self.level >= LEVELS["none"]:
            return
        msg: dict[str, Any] = {"op": "status", "level": level, "msg": text}
        if mid is not None:
            msg["id"] = mid
        self.post(json.dumps(msg))

    async def writer(self) -> None:
        """Send queued frames in order until the client closes (run as one task per client)."""
        delay = self.settings.delay_between_messages
        while not self.closed:
            await self._wake.wait()
            self._wake.clear()
            while True:
                with self._lock:
                    if not self._outbox:
                        self._waking = False
                        dropped, self._dropped = self._dropped, 0
                        break
                    frame = self._outbox.popleft()
                    self._outbox_bytes -= len(frame)
                await self.send(frame)
                if delay:
                    await asyncio.sleep(delay)
            if dropped:
                self.status("warning", f"dropped {dropped} outgoing messages: the client reads slower than "
                                       "its subscriptions publish")

    # --- incoming --------------------------------------------------------------------------------
    def incoming(self, data: str | bytes) -> None:
        """Handle one frame from the client (never raises: problems become status errors)."""
        if isinstance(data, bytes):
            try:
                data = data.decode("utf-8")
            except UnicodeDecodeError:
                self.status("error", "Unable to deserialize a binary frame: only JSON text is accepted")
                return
        try:
            msg = json.loads(data)
        except ValueError as exc:
            head = data[:80] + ("..." if len(data) > 80 else "")
            self.status("error", f"Unable to deserialize message from client: {head!r}: {exc}")
            return
        self.dispatch(msg)

    def dispatch(self, msg: Any) -> None:
        if not isinstance(msg, dict):
            self.status("error", f"Received a message that is not a JSON object: {type(msg).__name__}")
            return
        mid = msg.get("id")
        op = msg.get("op")
        if op is None:
            if "receiver" in msg:
                self.status("error",
                            "Received a rosbridge v1.0 message. Please refer to ROSBRIDGE_PROTOCOL.md "
                                     "for the correct format of rosbridge v2.0 messages.", mid)
            else:
                self.status("error", "Received a message without an op. All messages require 'op' field with "
                                     f"value one of: {sorted(self.ops)}.", mid)
            return
        handler = self.ops.get(op) if isinstance(op, str) else None
        if handler is None:
            self.status("error", f"Unknown operation: {op}. Allowed operations: {sorted(self.ops)}", mid)
            return
        try:
            handler(msg)
        except (ProtocolError, BridgeError, ConversionError, encoding.EncodingError, ROSException,
                ServiceException) as exc:
            self.status("error", f"{op}: {exc}", mid)
        except Exception as exc:  # a bug must not take the connection down: say what failed
            self.status("error", f"{op}: {type(exc).__name__}: {exc}", mid)

    def _allowed(self, name: str, globs: list[str]) -> bool:
        return not globs or any(fnmatch.fnmatch(name, g) for g in globs)

    def _now(self) -> Time:
        now = self.bridge.node.clock.now()
        return Time(now.secs, now.nsecs)

    # topics
    def op_advertise(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "topic", str), (True, "type", str), (False, "latch", bool),
                           (False, "queue_size", int)])
        topic = msg["topic"]
        if not self._allowed(topic, self.settings.topics_glob):
            raise ProtocolError(f"topic {topic} is not allowed by topics_glob")
        self.bridge.publishers.register(self.id, topic, msg["type"], bool(msg.get("latch", False)),
                                        msg.get("queue_size"))
        self.topics.add(topic)
        self.status("info", f"Advertised {topic}", msg.get("id"))

    def op_unadvertise(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "topic", str)])
        topic = msg["topic"]
        if topic in self.topics:
            self.topics.discard(topic)
            self.bridge.publishers.unregister(self.id, topic)
            self.status("info", f"Unadvertised {topic}", msg.get("id"))

    def op_publish(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "topic", str), (False, "msg", dict), (False, "latch", bool),
                           (False, "queue_size", int)])
        topic = msg["topic"]
        if not self._allowed(topic, self.settings.topics_glob):
            raise ProtocolError(f"topic {topic} is not allowed by topics_glob")
        reg = self.bridge.publishers.get(topic)
        if reg is None or self.id not in reg.clients:
            reg = self.bridge.publishers.register(self.id, topic, None, bool(msg.get("latch", False)),
                                                  msg.get("queue_size"))
            self.topics.add(topic)
        message = populate_instance(msg.get("msg", {}), reg.publisher.data_class(), self._now)
        reg.publisher.publish(message)

    def op_subscribe(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "topic", str), (False, "type", str), (False, "throttle_rate", _NUM),
                           (False, "queue_length", int), (False, "fragment_size", int),
                           (False, "compression", str)])
        topic = msg["topic"]
        if not self._allowed(topic, self.settings.topics_glob):
            raise ProtocolError(f"topic {topic} is not allowed by topics_glob")
        compression = msg.get("compression") or "none"
        if compression not in COMPRESSIONS:
            raise ProtocolError(f"unknown compression {compression!r} (use one of {', '.join(COMPRESSIONS)})")
        params = _SubParams(msg.get("throttle_rate") or 0, msg.get("queue_length") or 0,
                            msg.get("fragment_size"), compression)
        if params.throttle_rate < 0 or params.queue_length < 0:
            raise ProtocolError("throttle_rate and queue_length must not be negative")
        sub = self.subscriptions.get(topic)
        fresh = sub is None
        if sub is None:
            sub = ClientSubscription(self, topic)
        raw = (compression == "cbor-raw") if fresh else sub.raw
        if not fresh and (compression == "cbor-raw") != sub.raw:
            raise ProtocolError(f"{topic} is already subscribed {'with' if sub.raw else 'without'} cbor-raw "
                                "by this client: unsubscribe first")
        sub.sids[msg.get("id")] = params
        sub.update()
        if fresh:
            sub.raw = raw
            try:
                self.bridge.subscribe(topic, msg.get("type"), raw, sub.key, sub.deliver)
            except Exception:
                sub.close()
                raise
            self.subscriptions[topic] = sub
        elif msg.get("type"):
            self.bridge.subscribe(topic, msg.get("type"), raw, sub.key, sub.deliver)
        self.status("info", f"Subscribed to {topic}", msg.get("id"))

    def op_unsubscribe(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "topic", str)])
        topic = msg["topic"]
        sub = self.subscriptions.get(topic)
        if sub is None:
            return
        sid = msg.get("id")
        if sid is None:
            sub.sids.clear()
        else:
            sub.sids.pop(sid, None)
        if sub.sids:
            sub.update()
            return
        del self.subscriptions[topic]
        sub.close()
        self.status("info", f"Unsubscribed from {topic}", sid)

    # services
    def op_call_service(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "service", str), (False, "args", (dict, list)), (False, "fragment_size",
                                                                                   int),
                           (False, "compression", str), (False, "timeout", _NUM)])
        service = msg["service"]
        mid = msg.get("id")
        if not self._allowed(service, self.settings.services_glob):
            raise ProtocolError(f"service {service} is not allowed by services_glob")
        try:
            self.bridge.calls.submit(self._serve_call, service, mid, msg.get("args"), msg.get("timeout"),
                                     msg.get("fragment_size"))
        except RuntimeError as exc:  # the server is going down
            raise ProtocolError("the server is shutting down") from exc

    def _serve_call(self, service: str, mid: Any, args: Any, timeout: float | None, size: Any) -> None:
        """One ``call_service`` on a call thread, its ``service_response`` posted from there."""
        reply: dict[str, Any] = {"op": "service_response", "service": service}
        if mid is not None:
            reply["id"] = mid
        try:
            reply.update(values=self._call(service, args, timeout), result=True)
        except Exception as exc:  # every failure is the client's answer, never a dead call thread
            if self.closed:
                return
            self.status("error", f"call_service {type(exc).__name__}: {exc}", mid)
            reply.update(values=str(exc), result=False)
        if self.closed:
            return
        text = json.dumps(reply)
        if isinstance(size, int) and len(text) > size:
            for part in encoding.fragments(text, size, mid):
                self.post(part)
        else:
            self.post(text)

    def _call(self, service: str, args: Any, timeout: float | None) -> dict[str, Any]:
        """One service call (on a call thread): the response's JSON values."""
        type_, server = self.bridge.service_server(service)
        if not type_:
            raise BridgeError(f"Service {service} does not exist")
        proxy = self.bridge.proxy(service, type_, server)
        request = populate_args({} if args is None else args, proxy.request_class(), self._now)
        if timeout is not None:
            call_proxy = type(proxy)(service, proxy.service_class, timeout=float(timeout),
                                     node=self.bridge.node)
            try:
                response = call_proxy.call(request)
            finally:
                call_proxy.close()
        else:
            response = proxy.call(request)
        return extract_values(response)

    def op_advertise_service(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "service", str), (True, "type", str)])
        name = msg["service"]
        if not self._allowed(name, self.settings.services_glob):
            raise ProtocolError(f"service {name} is not allowed by services_glob")
        old = self.bridge.advertised.get(name)
        if old is not None:  # rosbridge: the newest advertiser takes the service over
            old.client.services.pop(name, None)
            old.close()
            if old.client is not self:
                old.client.status("warning", f"service {name} was advertised by another client")
        elif self.bridge.service_type(name, wait=0.0):
            raise ProtocolError(f"service {name} is already served on the graph")
        adv = AdvertisedService(self, name, msg["type"])
        self.services[name] = adv
        self.bridge.advertised[name] = adv
        self.status("info", f"Advertised service {name}", msg.get("id"))

    def op_service_response(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "service", str), (False, "result", bool)])
        adv = self.services.get(msg["service"])
        if adv is None:
            raise ProtocolError(f"service {msg['service']} is not advertised by this client")
        if not adv.respond(msg.get("id"), bool(msg.get("result", True)), msg.get("values")):
            raise ProtocolError(f"service {msg['service']} has no call in progress with id {msg.get('id')!r}")

    def op_unadvertise_service(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "service", str)])
        name = msg["service"]
        adv = self.services.pop(name, None)
        if adv is None:
            raise ProtocolError(f"service {name} is not advertised by this client")
        if name in self.bridge.advertised and self.bridge.advertised[name] is adv:
            del self.bridge.advertised[name]
        adv.close()
        self.status("info", f"Unadvertised service {name}", msg.get("id"))

    # misc
    def op_set_level(self, msg: dict[str, Any]) -> None:
        check_fields(msg, [(True, "level", str)])
        level = msg["level"]
        if level not in LEVELS:
            raise ProtocolError(f"unknown status level {level!r} (use info, warning, error or none)")
        self.level = LEVELS[level]

    def op_fragment(self, msg: dict[str, Any]) -> None:
        text = self.defrag.add(msg)
        if text is not None:
            self.incoming(text)

    # --- end -------------------------------------------------------------------------------------
    def close(self) -> None:
        """The client went away: drop its subscriptions, publishers (after the timeout) and services."""
        if self.closed:
            return
        self.closed = True
        self._wake.set()
        for sub in self.subscriptions.values():
            sub.close()
        self.subscriptions.clear()
        for topic in self.topics:
            self.bridge.publishers.unregister(self.id, topic)
        self.topics.clear()
        for name, adv in self.services.items():
            if self.bridge.advertised.get(name) is adv:
                del self.bridge.advertised[name]
            adv.close()
        self.services.clear()
        self.defrag.clear()
