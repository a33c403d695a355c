"""The ROS master's parameter server, served to the hrc_bridge side: one parameter server per graph.

The bridge answers hrc_bridge's parameter protocol (``@hrc/param/<op>``, JSON requests and replies,
see ``hrc_bridge/transport/params.py``) by calling the master's XML-RPC parameter API, so nodes on
both sides read and write one tree: what the robot's launch file set is what an hrc_bridge node
gets, and what it sets a ROS node reads back.

=========  =====================================================
protocol   ROS master
=========  =====================================================
get        ``getParam`` (code -1: missing)
set        ``setParam``
has        ``hasParam``
delete     ``deleteParam`` (code -1: missing)
search     ``searchParam`` from the request's namespace
names      ``getParamNames``
=========  =====================================================

Each request is answered on a thread of its own (an XML-RPC call is a round trip to the master)
with the requesting node as the caller id. XML-RPC cannot carry ``None`` or integers beyond 32
bits: such a value is refused with an error reply, as rospy refuses it.
"""

from __future__ import annotations

import base64
import json
import threading
import xmlrpc.client
from typing import Any

import zenoh

from hrc_bridge.ros1_bridge.master import Master, MasterError
from hrc_bridge.transport import keys
from hrc_bridge.transport.session import direct

# the master's "not set" answer of getParam / deleteParam / searchParam
_MISSING = -1


def to_json(value: Any) -> Any:
    """An XML-RPC value as JSON (``Binary`` as base64 text, ``DateTime`` as its ISO text)."""
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, xmlrpc.client.Binary):
        return base64.b64encode(value.data).decode()
    if isinstance(value, xmlrpc.client.DateTime):
        return str(value)
    return value


class MasterParams:
    """A queryable on ``@hrc/param/*`` forwarding every request to the ROS master (``close()`` ends it)."""

    def __init__(self, session: zenoh.Session, master: Master, caller_id: str) -> None:
        self.master = Master(master.uri, caller_id, timeout=max(master.timeout, 4.0))
        self.caller_id = caller_id
        self.requests = 0
        self._closed = False
        self._queryable = session.declare_queryable(keys.param_key("*"), direct(self._on_query),
                                                    complete=True)

    def _on_query(self, query: zenoh.Query) -> None:
        threading.Thread(target=self._serve, args=(query,), name="ros1-bridge-param", daemon=True).start()

    def _serve(self, query: zenoh.Query) -> None:
        op = str(query.key_expr).rsplit("/", 1)[-1]
        try:
            try:
                request = json.loads(query.payload.to_bytes()) if query.payload is not None else {}
                reply = self.handle(op, request if isinstance(request, dict) else {})
            except ValueError as exc:
                reply = {"error": f"malformed parameter request: {exc}"}
            self.requests += 1
            query.reply(query.key_expr, json.dumps(reply).encode())
        except Exception as exc:  # the query expired or the session is closing
            if not self._closed:
                print(f"[ros1-bridge] parameter request {op}: {exc}")
        finally:
            query.drop()

    def _call(self, caller: str, method: str, *args: Any) -> tuple[int, str, Any]:
        proxy = xmlrpc.client.ServerProxy(self.master.uri, transport=self.master.transport())
        try:
            code, msg, value = getattr(proxy, method)(caller, *args)
        except (OverflowError, TypeError) as exc:  # not marshallable: None, ints beyond 32 bits
            raise ValueError(f"the ROS master cannot store this value: {exc}") from exc
        except (OSError, xmlrpc.client.Error) as exc:
            raise MasterError(f"ROS master {self.master.uri} unreachable: {exc}") from exc
        return int(code), str(msg), value

    def handle(self, op: str, request: dict[str, Any]) -> dict[str, Any]:
        """One protocol request answered by the master; the reply document."""
        key = str(request.get("key", "/")) or "/"
        caller = str(request.get("caller") or self.caller_id)
        try:
            if op == "get":
                code, msg, value = self._call(caller, "getParam", key)
                if code == _MISSING:
                    return {"error": f"parameter [{key}] is not set", "missing": True}
                return {"value": to_json(value)} if code == 1 else {"error": msg}
            if op == "set":
                code, msg, _ = self._call(caller, "setParam", key, request.get("value"))
                return {"value": True} if code == 1 else {"error": msg}
            if op == "has":
                code, msg, value = self._call(caller, "hasParam", key)
                return {"value": bool(value)} if code == 1 else {"error": msg}
            if op == "delete":
                code, msg, _ = self._call(caller, "deleteParam", key)
                if code == _MISSING:
                    return {"error": f"parameter [{key}] is not set", "missing": True}
                return {"value": True} if code == 1 else {"error": msg}
            if op == "search":
                # the master searches from the caller's namespace: a caller id in the request's one
                ns = "/" + str(request.get("ns", "/")).strip("/")
                searcher = ns.rstrip("/") + "/_param_search"
                code, msg, value = self._call(searcher, "searchParam", key.lstrip("~"))
                return {"value": value if code == 1 else None}
            if op == "names":
                code, msg, value = self._call(caller, "getParamNames")
                return {"value": list(value)} if code == 1 else {"error": msg}
        except ValueError as exc:
            return {"error": f"parameter [{key}]: {exc}"}
        except MasterError as exc:
            return {"error": str(exc)}
        return {"error": f"unknown parameter operation {op!r}"}

    def close(self) -> None:
        self._closed = True
        try:
            self._queryable.undeclare()
        except Exception:  # session already closed
            pass
