"""Service mirrors: a ROS 1 service as a zenoh queryable, an hrc_bridge service as a rospy service.

Raw bodies cross unchanged (zenoh-bridge-ros1 C.4: the queryable's payload is the request body,
the reply the response body). Errors keep their meaning on each side:

- ROS -> zenoh: the ROS server's error text is sent as ``reply_err``, which hrc_bridge clients
  raise as ``ServiceException`` (zenoh-bridge-ros1 sends it as a plain reply, which our clients also
  understand). Each query is served on its own thread, so long robot actions (``DoAction`` takes
  seconds) never block one another; each call is bounded by the bridge's service timeout. Like an
  hrc_bridge server, the mirror publishes each call on ``<service>/request`` and
  ``<service>/response`` while someone subscribes, so ``hrc-bridge bag record -a`` records the
  calls to ROS services too (for services whose types we bundle).
- zenoh -> ROS: a service of the bridge's TCPROS node forwards the request with a zenoh ``get``;
  a ``reply_err`` becomes the TCPROS error reply (``ok = 0``) with rospy's wording, so
  ``rosservice call`` prints it as from a rospy server.
"""

from __future__ import annotations

import threading
from typing import Any

import zenoh

from hrc_bridge import msg as _msg
from hrc_bridge.ros1_bridge.tcpros import ServiceCallError
from hrc_bridge.transport import keys
from hrc_bridge.transport.topics import Publisher

# rospy prefixes handler errors with this; hrc_bridge servers already did
_ROSPY_PREFIX = "service cannot process request: "


def service_definition(type_name: str, md5sum: str) -> str:
    """Request and response definitions joined by ``---`` when we know this service (by md5)."""
    try:
        if _msg.md5sum(type_name) != md5sum:
            return ""
        return f"{_msg.full_text(type_name + 'Request')}\n---\n{_msg.full_text(type_name + 'Response')}"
    except Exception:  # not a bundled service: tools show no definition
        return ""


class RosToZenohService:
    """A ROS service (``uri``) served on zenoh as a queryable with liveliness and a bridge beacon."""

    def __init__(self, ctx: Any, name: str, uri: str, type_name: str, md5sum: str,
                 providers: tuple[str, ...] = ()) -> None:
        self.ctx = ctx
        self.name = name
        self.uri = uri
        self.providers = providers
        self.type = type_name
        self.md5sum = md5sum
        self.calls = 0
        self._closed = False
        node = ctx.node
        self.key = keys.data_key(type_name, md5sum, name, node.bridge_ns)
        self._queryable = node.session.declare_queryable(self.key, self._on_query)
        definition = service_definition(type_name, md5sum)
        self._uid = node.register("srv", name, type_name, md5sum, definition, beacon="srv")
        # service traffic on <name>/request and <name>/response, as hrc_bridge servers publish it
        # (only for services we know: the halves' md5s and definitions come from our definitions)
        self._mirrors: list[Publisher] = []
        if definition:
            for suffix in ("Request", "Response"):
                half = type_name + suffix
                cls = _msg.any_msg_class(half, _msg.md5sum(half), _msg.full_text(half))
                self._mirrors.append(Publisher(f"{name}/{suffix.lower()}", cls, node=node))
        ctx.log(f"ROS -> zenoh: service {name} [{type_name}]")

    def _on_query(self, query: zenoh.Query) -> None:
        threading.Thread(target=self._serve, args=(query,), name=f"ros1-bridge-call{self.name}",
                         daemon=True).start()

    def _serve(self, query: zenoh.Query) -> None:
        try:
            payload = query.payload
            request = payload.to_bytes() if payload is not None else b""
            try:
                body = self._call(request)
            except ServiceCallError as exc:
                query.reply_err(str(exc))
                return
            query.reply(query.key_expr, body)
            self.calls += 1
            for pub, data in zip(self._mirrors, (request, body), strict=False):
                if pub.has_subscribers():
                    pub.publish_bytes(data)
        except Exception as exc:  # zenoh refused the reply (query expired, session closing)
            if not self._closed:
                print(f"[ros1-bridge] service {self.name}: {exc}")
        finally:
            query.drop()

    def _call(self, request: bytes) -> bytes:
        try:
            return self.ctx.tcpros.call(self.uri, self.name, self.md5sum, request, self.ctx.service_timeout)
        except ServiceCallError as exc:
            if not exc.unreachable:
                raise
        # the provider restarted under the same name (new port): ask the master where it is now
        try:
            self.uri = self.ctx.master.lookup_service(self.name)
        except Exception as exc:  # the master is gone too: the call fails, named
            raise ServiceCallError(f"service [{self.name}] unavailable: {exc}") from exc
        return self.ctx.tcpros.call(self.uri, self.name, self.md5sum, request, self.ctx.service_timeout)

    def close(self) -> None:
        self._closed = True
        for pub in self._mirrors:
            pub.unregister()
        self.ctx.node.unregister(self._uid)
        try:
            self._queryable.undeclare()
        except Exception:  # session already closed
            pass


class ZenohToRosService:
    """An hrc_bridge service offered on ROS by the bridge's node, forwarding raw requests to zenoh."""

    def __init__(self, ctx: Any, name: str, type_name: str, md5sum: str) -> None:
        self.ctx = ctx
        self.name = name
        self.type = type_name
        self.md5sum = md5sum
        self.calls = 0
        self._querier = ctx.node.session.declare_querier(
            keys.data_key(type_name, md5sum, name, "*"), timeout=ctx.service_timeout)
        self._srv = ctx.ros.serve(name, type_name, md5sum, self._handle)
        ctx.log(f"zenoh -> ROS: service {name} [{type_name}]")

    def _handle(self, request: bytes) -> tuple[bool, bytes]:
        for reply in self._querier.get(payload=request):
            if reply.ok is not None:
                self.calls += 1
                return True, reply.ok.payload.to_bytes()
            text = reply.err.payload.to_bytes().decode(errors="replace") if reply.err else ""
            if text == "Timeout":
                text = f"no response from hrc_bridge within {self.ctx.service_timeout:g} s"
            return False, (_ROSPY_PREFIX + text.removeprefix(_ROSPY_PREFIX)).encode()
        return False, f"{_ROSPY_PREFIX}service [{self.name}] unavailable on hrc_bridge".encode()

    def close(self) -> None:
        self.ctx.ros.unserve(self._srv)
        try:
            self._querier.undeclare()
        except Exception:  # session already closed
            pass
