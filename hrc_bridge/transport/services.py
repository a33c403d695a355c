"""Services: ``Service``, ``ServiceProxy``, ``wait_for_service`` (rospy API) over Zenoh queryables.

Both are endpoints (``endpoint.Endpoint``): a ``Service`` is announced on the graph and closed by its node's
shutdown (or ``shutdown()``); a ``ServiceProxy`` is a follower, not announced (as in ROS 1) and
closed by its user, which ``Node.adopt`` moves like the rest. Either keeps its Zenoh queryable or
querier across an adoption unless the new node resolves the name differently.

Wire (zenoh-bridge-ros1 C.4): the server is a queryable on ``<hex(srv type)>/<srv md5>/<ns>/<name>``;
a call is a ``get`` with the raw request body as payload, answered with the raw response body.
A handler exception is answered with ``reply_err`` carrying rospy's error text, which the client
raises as ``ServiceException`` (the bridge sends ROS 1 errors as a plain reply, which fails to
deserialize and is reported the same way).

Failure modes are bounded: a call to a service nobody serves returns no reply at once ->
``ServiceException("service [/x] unavailable")``; a server that dies during the call closes its
link and the call ends with ``ServiceException`` immediately; a server that hangs is cut off by the
call's timeout. Unlike rospy, **every call has a timeout**: ``ServiceProxy(..., timeout=s)``,
default ``HRC_BRIDGE_SERVICE_TIMEOUT`` seconds from the environment, else 300 s (long robot actions
fit; nothing blocks forever).

Calls are handled by a few worker threads per service (rospy: one thread per connection), so a
slow call does not block a concurrent one. A **persistent** proxy (``persistent=True``) to a server
on the same host calls over a direct Unix-socket connection instead (:mod:`.direct`, like rospy's
persistent TCPROS connection, and faster than a Zenoh round trip: see ``bench/transport.py``), answered
by that connection's own server thread, with the same answers, errors and failure modes; it falls
back to Zenoh whenever there is no such connection. Each call's request and response are also
published on ``<name>/request`` and ``<name>/response`` (types ``<srv>Request``/``<srv>Response``)
while someone subscribes to them, so ``bag record -a`` records the service traffic.

``ServiceProxy(..., headers={...})``: each call's query carries rospy's client connection header
(``service``, ``md5sum``, ``callerid``, ``persistent`` if so, then the extra headers, which may
override those) as a JSON attachment, and the handler sees it as ``request._connection_header``.
Without ``headers=`` nothing is attached (the bridge's wire) and the handler sees ``service`` and
``md5sum`` with an empty ``callerid``. A proxy with headers calls through Zenoh only (the direct
connection carries no header).
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import zenoh

from hrc_bridge import msg as _msg
from hrc_bridge.transport import direct as _direct
from hrc_bridge.transport import graph, keys
from hrc_bridge.transport.endpoint import Announcement, Endpoint, undeclare
from hrc_bridge.transport.exceptions import ROSException, ROSInterruptException, ServiceException
from hrc_bridge.transport.registration import get_node
from hrc_bridge.transport.session import direct
from hrc_bridge.transport.topics import Publisher, build_message, clean_headers

if TYPE_CHECKING:  # typing only: node is built on this module
    from hrc_bridge.transport.node import Node

ENV_TIMEOUT = "HRC_BRIDGE_SERVICE_TIMEOUT"
WORKERS = 4
DIRECT_RETRY = 1.0  # seconds between attempts of a persistent proxy to connect directly


def default_timeout() -> float:
    """Seconds a service call may take: ``HRC_BRIDGE_SERVICE_TIMEOUT`` or 300."""
    raw = os.environ.get(ENV_TIMEOUT, "").strip()
    try:
        return float(raw) if raw else 300.0
    except ValueError:
        return 300.0


def convert_return_to_response(response: Any, response_class: type[Any]) -> Any:
    """rospy's handler-return conventions: instance, ``None`` (error), tuple/list, dict, single value."""
    if isinstance(response, response_class):
        return response
    if response is None:
        raise ServiceException("service handler returned None")
    if isinstance(response, dict):
        return response_class(**response)
    if isinstance(response, (list, tuple)):
        return response_class(*response)
    if len(response_class.__slots__) == 1:
        return response_class(response)
    raise ServiceException(f"handler returned wrong type: expected [{response_class._type}], "
                           f"got [{type(response).__name__}]")


def _service_types(service_class: Any) -> tuple[str, str, type[Any], type[Any]]:
    try:
        return (service_class._type, service_class._md5sum, service_class._request_class,
                service_class._response_class)
    except AttributeError as exc:
        raise ServiceException(f"{service_class!r} is not a ROS service class") from exc


class Service(Endpoint):
    """``rospy.Service(name, service_class, handler)``: serve until ``shutdown()`` or node shutdown."""

    def __init__(self, name: str, service_class: Any, handler: Callable[[Any], Any], buff_size: int = 65536,
                 error_handler: Callable[..., Any] | None = None, *, node: Node | None = None) -> None:
        self._attach(node, name)
        self.service_class = service_class
        self.type, self.md5sum, self.request_class, self.response_class = _service_types(service_class)
        self.handler = handler
        self.error_handler = error_handler or self._default_error_handler
        self._mirror_req = Publisher(self.name + "/request", self.request_class, node=self._node)
        self._mirror_resp = Publisher(self.name + "/response", self.response_class, node=self._node)
        self._serve_queries()
        self._announce()

    def _serve_queries(self) -> None:
        """Declare the queryable on ``self.name``, start its worker threads and the direct socket."""
        self.key = keys.data_key(self.type, self.md5sum, self.name, self._node.bridge_ns)
        self._queryable = self._node.session.declare_queryable(self.key, zenoh.handlers.FifoChannel(256))
        self._threads = [threading.Thread(target=self._run, args=(self._queryable,),
                                          name=f"hrc-srv{self.name}", daemon=True) for _ in range(WORKERS)]
        for t in self._threads:
            t.start()
        self._direct: _direct.DirectServer | None = None
        if _direct.supported():
            try:
                self._direct = _direct.DirectServer(self.name, self.md5sum, str(self._node.session.zid()),
                                                    self._answer)
            except OSError:  # no abstract sockets here: persistent proxies use the queryable
                self._direct = None

    def _announcement(self) -> Announcement:
        definition = f"{self.request_class._full_text}\n---\n{self.response_class._full_text}"
        extra = {"socket": self._direct.public_address} if self._direct is not None else None
        return Announcement("srv", self.type, self.md5sum, definition, beacon="srv", extra=extra)

    def _move(self, old: Node, renamed: bool) -> Callable[[], None] | None:
        """The mirrors follow; a new queryable and direct socket only if ``renamed``."""
        self._mirror_req._rebind(self._node, self.name + "/request")
        self._mirror_resp._rebind(self._node, self.name + "/response")
        if not renamed:
            return None
        old_queryable, old_direct = self._queryable, self._direct
        self._serve_queries()

        def release() -> None:
            undeclare(old_queryable)
            if old_direct is not None:
                old_direct.close()

        return release

    def _default_error_handler(self, exc: BaseException, exc_type: Any, exc_value: Any, tb: Any) -> None:
        self._node.log.err(f"Error processing request: {exc}\n"
                           f"{''.join(traceback.format_exception(exc_type, exc_value, tb))}", stacklevel=0)

    def _run(self, queryable: Any) -> None:
        recv = queryable.recv
        while True:
            try:
                query = recv()
            except Exception:  # undeclared / session closed
                return
            try:
                self._serve(query)
            finally:
                query.drop()

    def _serve(self, query: zenoh.Query) -> None:
        payload = query.payload
        attachment = query.attachment
        header = None if attachment is None else self._client_header(attachment.to_bytes())
        ok, body = self._answer(payload.to_bytes() if payload is not None else b"", header)
        if ok:
            query.reply(query.key_expr, body)
        else:
            query.reply_err(body)

    def _client_header(self, raw: bytes) -> dict[str, str] | None:
        """A call's attached client header (see the module docstring); ``None`` if unreadable."""
        try:
            header = json.loads(raw)
        except ValueError:
            return None
        return clean_headers(header) if isinstance(header, dict) else None

    def _answer(self, data: bytes, header: dict[str, str] | None = None) -> tuple[bool, bytes]:
        """One call, for the queryable and the direct socket: ``(True, response body)`` or
        ``(False, error text)``. The call is mirrored on ``<name>/request|response`` first.

        ``header``: the client's connection header, else what the server knows of the call."""
        try:
            request = _msg.deserialize(self.request_class, data)
        except Exception as exc:  # a malformed request is the caller's error, answered as such
            return False, (f"error processing request: cannot deserialize "
                           f"[{self.request_class._type}]: {exc}").encode()
        try:
            request._connection_header = header if header is not None else {
                "callerid": "", "md5sum": self.md5sum, "service": self.name}
        except AttributeError:  # a request class without the attribute slot
            pass
        try:
            response = convert_return_to_response(self.handler(request), self.response_class)
            body = _msg.serialize(response)
        except ServiceException as exc:
            return False, f"service cannot process request: {exc}".encode()
        except Exception as exc:  # rospy: report through error_handler, answer with the error
            self.error_handler(exc, *sys.exc_info())
            return False, f"error processing request: {exc}".encode()
        self._mirror(request, response)
        return True, body

    def _mirror(self, request: Any, response: Any) -> None:
        try:
            if self._mirror_req.has_subscribers():
                self._mirror_req.publish(request)
            if self._mirror_resp.has_subscribers():
                self._mirror_resp.publish(response)
        except ROSException:  # mirroring is best effort: never fail the call for it
            pass

    def spin(self) -> None:
        """Block until shutdown (rospy's ``Service.spin``)."""
        while not self._closed and not self._node.is_shutdown():
            self._node.wait_shutdown(0.5)

    def shutdown(self, reason: str = "") -> None:
        """Stop serving (rospy's name; ``close()`` too)."""
        self.close()

    def _release(self) -> None:
        undeclare(self._queryable)
        if self._direct is not None:
            self._direct.close()
        self._mirror_req.unregister()
        self._mirror_resp.unregister()

    def __repr__(self) -> str:
        return f"<Service {self.name} [{self.type}]>"


def _declare_querier(session: zenoh.Session, key: str, timeout: float) -> zenoh.Querier:
    """The proxy's Zenoh querier: declared once, reused by every call (a persistent connection).

    No consolidation: a call takes the first reply as soon as it arrives, instead of Zenoh's
    default for ``get`` holding replies back until the server's final message.
    """
    return session.declare_querier(key, timeout=timeout, consolidation=zenoh.ConsolidationMode.NONE)


class ServiceProxy(Endpoint):
    """``rospy.ServiceProxy(name, service_class, persistent=False, headers=None)``; call with a request
    or its fields (``headers``: extra connection headers the handler sees, see the module docstring).

    ``timeout`` (seconds) bounds every call; see the module docstring. A persistent proxy keeps one
    direct connection to a server on the same host (``transport``, as in rospy; see
    :mod:`hrc_bridge.transport.direct`) and falls back to Zenoh when there is none, when the server
    closed it between calls, or while another thread's call is using it.
    """

    owned = False  # a follower of its node: moved by Node.adopt, closed by its user

    def __init__(self, name: str, service_class: Any, persistent: bool = False, headers: dict | None = None,
                 *, timeout: float | None = None, node: Node | None = None) -> None:
        self._attach(node, name)
        self.service_class = service_class
        self.type, self.md5sum, self.request_class, self.response_class = _service_types(service_class)
        self.persistent = persistent
        self.headers = clean_headers(headers)
        self._attachment = self._header_bytes()
        self.timeout = float(timeout) if timeout is not None else default_timeout()
        self.key = keys.data_key(self.type, self.md5sum, self.name, "*")
        self._querier = _declare_querier(self._node.session, self.key, self.timeout)
        #: a persistent proxy's direct connection (``None``: calls go through Zenoh)
        self.transport: _direct.DirectClient | None = None
        self._direct_lock = threading.Lock()
        self._direct_retry = 0.0  # time.monotonic() before which no new direct connection is tried
        self._announce()

    def _header_bytes(self) -> bytes | None:
        """The attachment of every call: rospy's client header, only when ``headers`` were given."""
        if not self.headers:
            return None
        header = {"service": self.name, "md5sum": self.md5sum, "callerid": self._node.name}
        if self.persistent:
            header["persistent"] = "1"
        header.update(self.headers)
        return json.dumps(header).encode()

    def _move(self, old: Node, renamed: bool) -> Callable[[], None] | None:
        """The header names the new node; a new querier only if ``renamed``."""
        self._attachment = self._header_bytes()
        if not renamed:
            return None
        old_querier = self._querier
        self.key = keys.data_key(self.type, self.md5sum, self.name, "*")
        self._querier = _declare_querier(self._node.session, self.key, self.timeout)
        self._drop_direct()
        self._direct_retry = 0.0
        return lambda: undeclare(old_querier)

    def __call__(self, *args: Any, **kwds: Any) -> Any:
        return self.call(*args, **kwds)

    def call(self, *args: Any, **kwds: Any) -> Any:
        """Call the service; ``ServiceException`` when it is missing, fails, dies or times out."""
        if self._closed:
            raise ServiceException(f"service [{self.name}] proxy is closed")
        try:
            request = build_message(self.request_class, args, kwds)
            data = _msg.serialize(request)
        except (TypeError, ValueError, AttributeError) as exc:
            raise ServiceException(f"service [{self.name}]: bad request: {exc}") from exc
        attachment = self._attachment
        if self.persistent and attachment is None:
            answer = self._call_direct(data)
            if answer is not None:
                return self._response(*answer)
        replies = (self._querier.get(payload=data) if attachment is None
                   else self._querier.get(payload=data, attachment=attachment))
        for reply in replies:
            ok = reply.ok
            if ok is None:
                err = reply.err.payload.to_bytes() if reply.err else b""
                if err == b"Timeout":
                    raise self._timed_out()
                return self._response(False, err)
            return self._response(True, ok.payload.to_bytes())
        servers = self._node.graph.find("srv", self.name)
        other = [t for t in servers if t.md5sum != self.md5sum]
        if other:
            raise ServiceException(
                f"service [{self.name}] is served as [{other[0].type}/{other[0].md5sum}] "
                f"by [{other[0].node}] "
                f"but this proxy expects [{self.type}/{self.md5sum}]: md5sums do not match")
        if servers:
            raise self._no_response()
        raise ServiceException(f"service [{self.name}] unavailable")

    def _timed_out(self) -> ServiceException:
        return ServiceException(f"service [{self.name}] did not respond within {self.timeout:g} s")

    def _no_response(self) -> ServiceException:
        return ServiceException(
            f"service [{self.name}] returned no response (server died or dropped the call)")

    def _response(self, ok: bool, body: bytes) -> Any:
        """The response message of an answer, or the server's error as ``ServiceException``."""
        if ok:
            try:
                return _msg.deserialize(self.response_class, body)
            except Exception:  # a bridged ROS 1 error arrives as a plain text reply
                pass
        text = body.decode(errors="replace")
        raise ServiceException(f"service [{self.name}] responded with an error: {text}") from None

    def _call_direct(self, data: bytes) -> tuple[bool, bytes] | None:
        """The answer over the direct connection; ``None``: this call goes through Zenoh instead."""
        conn = self.transport
        if conn is None:
            conn = self._connect_direct()
            if conn is None:
                return None
        if not conn.lock.acquire(blocking=False):  # another thread's call is on it
            return None
        try:
            answer = conn.call(data)
        except _direct.NotSent:  # the server closed the connection just now: nothing was asked
            self._drop_direct(conn)
            return None
        except TimeoutError as exc:
            self._drop_direct(conn)
            raise self._timed_out() from exc
        except OSError:
            answer = None
        finally:
            conn.lock.release()
        if answer is None:
            self._drop_direct(conn)
            raise self._no_response()
        return answer

    def _connect_direct(self) -> _direct.DirectClient | None:
        """Connect to the only server of this md5 if it has a direct socket this host can reach."""
        if time.monotonic() < self._direct_retry or not self._direct_lock.acquire(blocking=False):
            return None
        try:
            self._drop_direct()
            servers = [t for t in self._node.graph.find("srv", self.name) if t.md5sum == self.md5sum]
            if len(servers) != 1:
                return None
            (server,) = servers
            meta = graph.metadata(server.node, session=self._node.session, timeout=min(self.timeout, 1.0))
            address = next((ep.get("socket") for ep in meta.get("endpoints", [])
                            if ep.get("kind") == "srv" and ep.get("name") == self.name
                            and ep.get("md5sum") == self.md5sum and ep.get("socket")), None)
            try:
                if address is None:
                    raise OSError("no direct socket")
                self.transport = _direct.DirectClient(address, self.name, self.md5sum, self.timeout)
            except OSError:  # another host, a bridge, a socket gone: Zenoh, and look again later
                self._direct_retry = time.monotonic() + DIRECT_RETRY
                return None
            return self.transport
        finally:
            self._direct_lock.release()

    def _drop_direct(self, conn: _direct.DirectClient | None = None) -> None:
        current = self.transport
        if current is not None and (conn is None or conn is current):
            self.transport = None
            current.close()

    def wait_for_service(self, timeout: float | None = None) -> None:
        wait_for_service(self.name, timeout, node=self._node)

    def _release(self) -> None:
        self._drop_direct()
        undeclare(self._querier)

    def __repr__(self) -> str:
        return f"<ServiceProxy {self.name} [{self.type}]>"


def wait_for_service(service: str, timeout: float | None = None, *, node: Node | None = None) -> None:
    """``rospy.wait_for_service``: block until ``service`` is served (``ROSException`` on timeout)."""
    node = get_node(node)
    name = node.resolve_name(service)
    if graph.tokens("srv", name, session=node.session, timeout=0.5):
        return
    # a ROS 1 service behind zenoh-bridge-ros1 has no token, only the bridge's ALOHA beacons
    beacon = threading.Event()
    sel = f"{keys.DISCOVERY_PREFIX}/*/srv/*/*/*/{keys.strip_name(name)}"
    watch = node.session.declare_subscriber(sel, direct(lambda _sample: beacon.set()))
    try:
        ok = node.graph.wait_for(lambda: beacon.is_set() or bool(node.graph.find("srv", name)), timeout,
                                 node.is_shutdown)
    finally:
        watch.undeclare()
    if ok:
        return
    if node.is_shutdown():
        raise ROSInterruptException("rospy shutdown")
    raise ROSException(f"timeout exceeded while waiting for service {name}")
