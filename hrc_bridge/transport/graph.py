"""Graph introspection for tools, the recorder and the bridge (what a ROS master would answer).

Every endpoint of an hrc_bridge node is a liveliness token (see ``keys``), so the graph is known
without any central process: ``topics()`` lists publications with their type, md5, latching and full
definition (fetched from the owning node's ``@hrc/meta`` queryable), ``subscriptions()``,
``services()`` and ``nodes()`` the rest, and ``watch(callback)`` reports endpoints appearing and
disappearing (the recorder uses it to subscribe to new topics). ``GraphCache`` is the process-wide
live view the transport itself uses (md5 mismatch warnings, ``get_num_connections``,
``wait_for_service``).
"""

from __future__ import annotations

import json
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import zenoh

from hrc_bridge.transport import keys
from hrc_bridge.transport.session import PerSession, get_session

DEFAULT_TIMEOUT = 1.0


@dataclass(frozen=True)
class TopicInfo:
    """One publication (or subscription) of one node."""

    name: str
    type: str
    md5sum: str
    definition: str
    latched: bool
    node: str


@dataclass(frozen=True)
class ServiceInfo:
    """One service server: ``definition`` is the request's and response's text joined by ``---``."""

    name: str
    type: str
    md5sum: str
    node: str
    definition: str = ""


@dataclass
class NodeInfo:
    """A node and its endpoints (``rosnode info``)."""

    name: str
    pid: int = 0
    publications: list[TopicInfo] = field(default_factory=list)
    subscriptions: list[TopicInfo] = field(default_factory=list)
    services: list[ServiceInfo] = field(default_factory=list)


def tokens(kind: str = "*", name: str | None = None, *, session: zenoh.Session | None = None,
           timeout: float = DEFAULT_TIMEOUT) -> list[keys.Token]:
    """Snapshot of the live endpoint tokens of ``kind`` (``pub``/``sub``/``srv``/``*``)."""
    sess = session or get_session()
    sel = keys.endpoint_query(kind, name) if kind != "node" else f"{keys.LV_PREFIX}/node/**"
    out = []
    for reply in sess.liveliness().get(sel, timeout=timeout):
        if reply.ok is not None:
            tok = keys.parse_token(str(reply.ok.key_expr))
            if tok is not None:
                out.append(tok)
    return out


def metadata(node: str, *, session: zenoh.Session | None = None,
             timeout: float = DEFAULT_TIMEOUT) -> dict[str, Any]:
    """The JSON metadata document of one node (``{}`` if it does not answer)."""
    sess = session or get_session()
    for reply in sess.get(keys.meta_key(node), timeout=timeout):
        if reply.ok is not None:
            try:
                return json.loads(reply.ok.payload.to_bytes())
            except ValueError:
                return {}
    return {}


def _definitions(nodes: set[str], session: zenoh.Session | None, timeout: float) -> dict[tuple, str]:
    defs: dict[tuple, str] = {}
    for node in nodes:
        for ep in metadata(node, session=session, timeout=timeout).get("endpoints", []):
            defs[(ep["kind"], ep["name"], node, ep["md5sum"])] = ep.get("definition", "")
    return defs


def _topic_infos(kind: str, session: zenoh.Session | None, timeout: float,
                 definitions: bool) -> list[TopicInfo]:
    toks = tokens(kind, session=session, timeout=timeout)
    defs = _definitions({t.node for t in toks}, session, timeout) if definitions else {}
    seen = set()
    out = []
    for t in toks:
        info = TopicInfo(t.name, t.type, t.md5sum, defs.get((kind, t.name, t.node, t.md5sum), ""),
                         t.latched, t.node)
        if info not in seen:
            seen.add(info)
            out.append(info)
    return sorted(out, key=lambda i: (i.name, i.node))


def topics(*, session: zenoh.Session | None = None, timeout: float = DEFAULT_TIMEOUT,
           definitions: bool = True) -> list[TopicInfo]:
    """Every publication on the graph, one entry per (topic, node), sorted by topic."""
    return _topic_infos("pub", session, timeout, definitions)


def subscriptions(*, session: zenoh.Session | None = None, timeout: float = DEFAULT_TIMEOUT,
                  definitions: bool = False) -> list[TopicInfo]:
    """Every subscription on the graph (type ``*`` for AnyMsg subscribers)."""
    return _topic_infos("sub", session, timeout, definitions)


def services(*, session: zenoh.Session | None = None, timeout: float = DEFAULT_TIMEOUT,
             definitions: bool = False) -> list[ServiceInfo]:
    """Every service server on the graph, sorted by name."""
    toks = tokens("srv", session=session, timeout=timeout)
    defs = _definitions({t.node for t in toks}, session, timeout) if definitions else {}
    out = {ServiceInfo(t.name, t.type, t.md5sum, t.node, defs.get(("srv", t.name, t.node, t.md5sum), ""))
           for t in toks}
    return sorted(out, key=lambda i: (i.name, i.node))


def nodes(*, session: zenoh.Session | None = None, timeout: float = DEFAULT_TIMEOUT) -> list[str]:
    """Names of the live nodes, sorted."""
    return sorted({t.node for t in tokens("node", session=session, timeout=timeout)})


def node_info(name: str, *, session: zenoh.Session | None = None,
              timeout: float = DEFAULT_TIMEOUT) -> NodeInfo | None:
    """A node's endpoints with definitions, or ``None`` if no such node answers."""
    doc = metadata(name, session=session, timeout=timeout)
    if not doc:
        return None
    info = NodeInfo(name, int(doc.get("pid", 0)))
    for ep in doc.get("endpoints", []):
        if ep["kind"] == "srv":
            info.services.append(ServiceInfo(ep["name"], ep["type"], ep["md5sum"], name, ep["definition"]))
        else:
            ti = TopicInfo(ep["name"], ep["type"], ep["md5sum"], ep["definition"], ep["latched"], name)
            (info.publications if ep["kind"] == "pub" else info.subscriptions).append(ti)
    for group in (info.publications, info.subscriptions, info.services):
        group.sort(key=lambda e: e.name)
    return info


def system_state(*, session: zenoh.Session | None = None, timeout: float = DEFAULT_TIMEOUT,
                 ) -> tuple[list[list], list[list], list[list]]:
    """The master's ``getSystemState``: ``[[name, [nodes...]], ...]`` for pubs, subs and services."""
    groups: dict[str, dict[str, set[str]]] = {"pub": {}, "sub": {}, "srv": {}}
    for t in tokens("*", session=session, timeout=timeout):
        if t.kind in groups:
            groups[t.kind].setdefault(t.name, set()).add(t.node)
    pubs, subs, srvs = ([[n, sorted(v)] for n, v in sorted(groups[k].items())] for k in ("pub", "sub", "srv"))
    return pubs, subs, srvs


WatchCallback = Callable[[str, Any], None]


class Watcher:
    """Calls ``callback(event, info)`` with ``event`` in ``"added"``/``"removed"`` for endpoints of ``kind``.

    ``kind``: ``pub``/``sub`` (``info`` is a ``TopicInfo``), ``srv`` (``ServiceInfo``), ``*`` (all three)
    or ``node`` (``NodeInfo`` with name and pid only). Already-present ones are reported as
    ``"added"`` first. For ``"added"`` publications the definition is resolved before the call (on
    the watcher's own thread, never a zenoh thread).
    """

    def __init__(self, callback: WatchCallback, kind: str = "pub", *,
                 session: zenoh.Session | None = None, timeout: float = DEFAULT_TIMEOUT) -> None:
        self._callback = callback
        self._kind = kind
        self._session = session or get_session()
        self._timeout = timeout
        self._closed = False
        self._defs: dict[str, dict[tuple, str]] = {}
        selector = f"{keys.LV_PREFIX}/node/**" if kind == "node" else keys.endpoint_query(kind)
        self._sub = self._session.liveliness().declare_subscriber(
            selector, zenoh.handlers.FifoChannel(4096), history=True)
        self._thread = threading.Thread(target=self._run, name="hrc-graph-watch", daemon=True)
        self._thread.start()

    def _definition(self, tok: keys.Token) -> str:
        key = (tok.kind, tok.name, tok.node, tok.md5sum)
        for attempt in range(2):
            defs = self._defs.get(tok.node)
            if defs is None or (attempt and key not in defs):
                defs = _definitions({tok.node}, self._session, self._timeout)
                self._defs[tok.node] = defs
            if key in defs:
                return defs[key]
        return ""

    def _run(self) -> None:
        while not self._closed:
            try:
                sample = self._sub.recv()
            except Exception:  # undeclared / session closed
                return
            tok = keys.parse_token(str(sample.key_expr))
            if tok is None or self._closed:
                continue
            added = sample.kind == zenoh.SampleKind.PUT
            if (tok.kind == "node") != (self._kind == "node"):
                continue
            if tok.kind == "node":
                info: TopicInfo | ServiceInfo | NodeInfo = NodeInfo(tok.node, tok.pid)
            elif tok.kind == "srv":
                info = ServiceInfo(tok.name, tok.type, tok.md5sum, tok.node)
            else:
                definition = self._definition(tok) if added and tok.kind == "pub" else ""
                info = TopicInfo(tok.name, tok.type, tok.md5sum, definition, tok.latched, tok.node)
            if not added:
                self._defs.pop(tok.node, None)
            try:
                self._callback("added" if added else "removed", info)
            except Exception as exc:  # a watcher callback must not kill the watcher
                print(f"[ERROR] graph watch callback failed: {exc}", file=sys.stderr)

    def close(self) -> None:
        self._closed = True
        try:
            self._sub.undeclare()
        except Exception:  # session already closed
            pass

    def __enter__(self) -> Watcher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def watch(callback: WatchCallback, kind: str = "pub", **kwargs: Any) -> Watcher:
    """Start a ``Watcher`` (``kind``: ``pub``, ``sub``, ``srv`` or ``*``); ``close()`` it when done."""
    return Watcher(callback, kind, **kwargs)


class GraphCache(PerSession):
    """The process's live view of endpoint tokens, kept by one liveliness subscriber and thread.

    ``listeners`` are called as ``listener(added, token)`` on the cache's thread.
    """

    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self.tokens: dict[str, keys.Token] = {}
        self.cond = threading.Condition()
        self.listeners: list[Callable[[bool, keys.Token], None]] = []
        self._sub = session.liveliness().declare_subscriber(
            f"{keys.LV_PREFIX}/**", zenoh.handlers.FifoChannel(4096), history=True)
        self._thread = threading.Thread(target=self._run, name="hrc-graph", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            try:
                sample = self._sub.recv()
            except Exception:  # session closed
                return
            key = str(sample.key_expr)
            tok = keys.parse_token(key)
            if tok is None:
                continue
            added = sample.kind == zenoh.SampleKind.PUT
            with self.cond:
                if added:
                    self.tokens[key] = tok
                else:
                    self.tokens.pop(key, None)
                self.cond.notify_all()
            for listener in list(self.listeners):
                try:
                    listener(added, tok)
                except Exception:  # listeners are internal and must not stop the cache
                    pass

    def find(self, kind: str, name: str) -> list[keys.Token]:
        with self.cond:
            return [t for t in self.tokens.values() if t.kind == kind and t.name == name]

    def wait_for(self, predicate: Callable[[], bool], timeout: float | None,
                 interrupted: Callable[[], bool] = lambda: False) -> bool:
        """Wait until ``predicate()`` holds (checked on every graph change); False on timeout."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self.cond:
            while not predicate():
                if interrupted():
                    return False
                left = 0.1 if deadline is None else min(0.1, deadline - time.monotonic())
                if left <= 0:
                    return False
                self.cond.wait(left)
        return True
