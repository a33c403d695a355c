"""The parameter server: a ROS master's parameter tree, served over a Zenoh queryable.

Protocol: a query on ``@hrc/param/<op>`` (``get``, ``set``, ``has``, ``delete``, ``search``,
``names``) whose payload is a JSON object ``{"key": "/global/name", "value": ..., "caller": node}``;
the reply is ``{"value": ...}`` or ``{"error": "...", "missing": true}``. Keys arrive resolved
(global); values are JSON (ints, floats, strings, bools, lists and dicts, like rosparam's YAML).
``ParamTree`` is the storage with the master's semantics (setting a dict replaces that subtree,
getting a namespace returns its dict), ``ParamServer`` serves one over a session and
``ParamClient`` is what nodes use; with no server on the graph a request fails at once with a
``ROSException``, and a server that does not answer within the timeout gives one too.
"""

from __future__ import annotations

import copy
import json
import threading
import time
from typing import Any

import zenoh

from hrc_bridge.transport import keys, names
from hrc_bridge.transport.exceptions import ROSException
from hrc_bridge.transport.session import direct, joined_at

OPS = ("get", "set", "has", "delete", "search", "names")
DEFAULT_TIMEOUT = 5.0
#: A process that joined less than this long ago may not see the server's queryable yet (routes
#: through routers take longer than a direct peer link): an unanswered request is retried until then.
DISCOVERY_WINDOW = 1.0


def _split(key: str) -> list[str]:
    return [c for c in key.split("/") if c]


class ParamTree:
    """A ROS parameter tree (thread-safe); keys are global names."""

    def __init__(self) -> None:
        self._root: dict[str, Any] = {}
        self._lock = threading.Lock()

    def set(self, key: str, value: Any) -> None:
        parts = _split(key)
        with self._lock:
            if not parts:
                if not isinstance(value, dict):
                    raise ROSException("cannot set root parameter to a non-dict value")
                self._root = copy.deepcopy(value)
                return
            node = self._root
            for p in parts[:-1]:
                nxt = node.get(p)
                if not isinstance(nxt, dict):
                    nxt = node[p] = {}
                node = nxt
            node[parts[-1]] = copy.deepcopy(value)

    def get(self, key: str) -> Any:
        """The value (a dict for a namespace); ``KeyError`` when missing."""
        with self._lock:
            node: Any = self._root
            for p in _split(key):
                if not isinstance(node, dict) or p not in node:
                    raise KeyError(key)
                node = node[p]
            return copy.deepcopy(node)

    def has(self, key: str) -> bool:
        with self._lock:
            node: Any = self._root
            for p in _split(key):
                if not isinstance(node, dict) or p not in node:
                    return False
                node = node[p]
            return True

    def delete(self, key: str) -> None:
        parts = _split(key)
        with self._lock:
            if not parts:
                self._root = {}
                return
            node: Any = self._root
            for p in parts[:-1]:
                if not isinstance(node, dict) or p not in node:
                    raise KeyError(key)
                node = node[p]
            if not isinstance(node, dict) or parts[-1] not in node:
                raise KeyError(key)
            del node[parts[-1]]

    def search(self, ns: str, key: str) -> str | None:
        """ROS ``searchParam``: look for the first chunk of ``key`` from ``ns`` upwards."""
        if names.is_global(key):
            return key if self.has(key) else None
        key = key.lstrip("~")
        first, _, rest = key.partition("/")
        chunks = _split(ns)
        for i in range(len(chunks), -1, -1):
            base = "/" + "/".join([*chunks[:i], first])
            if self.has(base):
                return base + ("/" + rest if rest else "")
        return None

    def names(self) -> list[str]:
        """Every leaf parameter name (``get_param_names``)."""
        out: list[str] = []

        def walk(prefix: str, node: Any) -> None:
            if isinstance(node, dict) and node:
                for k, v in node.items():
                    walk(f"{prefix}/{k}", v)
            elif prefix:
                out.append(prefix)

        with self._lock:
            walk("", self._root)
        return out

    def handle(self, op: str, request: dict[str, Any]) -> dict[str, Any]:
        """Execute one protocol request; returns the reply document."""
        key = request.get("key", "/")
        try:
            if op == "get":
                return {"value": self.get(key)}
            if op == "set":
                self.set(key, request.get("value"))
                return {"value": True}
            if op == "has":
                return {"value": self.has(key)}
            if op == "delete":
                self.delete(key)
                return {"value": True}
            if op == "search":
                return {"value": self.search(request.get("ns", "/"), key)}
            if op == "names":
                return {"value": self.names()}
        except KeyError:
            return {"error": f"parameter [{key}] is not set", "missing": True}
        except ROSException as exc:
            return {"error": str(exc)}
        return {"error": f"unknown parameter operation {op!r}"}


class ParamServer:
    """Serve a ``ParamTree`` on ``@hrc/param/*`` of a session until ``close()``."""

    def __init__(self, session: zenoh.Session, tree: ParamTree | None = None) -> None:
        self.tree = tree or ParamTree()
        self._queryable = session.declare_queryable(keys.param_key("*"), direct(self._on_query),
                                                     complete=True)

    def _on_query(self, query: zenoh.Query) -> None:
        op = str(query.key_expr).rsplit("/", 1)[-1]
        try:
            request = json.loads(query.payload.to_bytes()) if query.payload is not None else {}
            reply = self.tree.handle(op, request if isinstance(request, dict) else {})
        except ValueError as exc:
            reply = {"error": f"malformed parameter request: {exc}"}
        try:
            body = json.dumps(reply)
        except (TypeError, ValueError) as exc:
            body = json.dumps({"error": f"parameter value not serializable: {exc}"})
        query.reply(query.key_expr, body.encode())

    def close(self) -> None:
        try:
            self._queryable.undeclare()
        except Exception:  # session already closed
            pass


class ParamClient:
    """Requests to whichever parameter server is on the graph (``hrc-bridge core``, launcher)."""

    def __init__(self, session: zenoh.Session, timeout: float = DEFAULT_TIMEOUT) -> None:
        self._session = session
        self.timeout = timeout

    def request(self, op: str, key: str = "/", *, wait: bool = True, **fields: Any) -> Any:
        """Send one request; ``KeyError`` for a missing key, ``ROSException`` for no server/errors.

        With ``wait``, a request nobody answers within ``DISCOVERY_WINDOW`` s of the session opening
        is retried until then.
        """
        try:
            payload = json.dumps({"key": key, **fields})
        except (TypeError, ValueError) as exc:
            raise ROSException(f"parameter [{key}]: value cannot be stored: {exc}") from exc
        while True:
            replies = list(
                self._session.get(keys.param_key(op), payload=payload.encode(), timeout=self.timeout)
            )
            joined = joined_at(self._session)
            if replies or not wait or joined is None or time.monotonic() - joined > DISCOVERY_WINDOW:
                break
            time.sleep(0.05)
        for reply in replies:
            if reply.ok is None:
                err = reply.err.payload.to_bytes().decode(errors="replace") if reply.err else "error"
                raise ROSException(
                    f"parameter server did not answer [{op} {key}] within {self.timeout:g} s ({err})"
                )
            doc = json.loads(reply.ok.payload.to_bytes())
            if "error" in doc:
                if doc.get("missing"):
                    raise KeyError(key)
                raise ROSException(doc["error"])
            return doc.get("value")
        raise ROSException(
            "no parameter server on the graph (start 'hrc-bridge core' or a launcher): "
            f"cannot {op} parameter [{key}]"
        )

    def available(self) -> bool:
        try:
            self.request("has", "/", wait=False)
        except ROSException:
            return False
        return True
