"""The node: a name in the graph plus its endpoints, parameters, clock and ``/rosout`` logger.

``Node`` is an ordinary object, so tools and tests may create several in one process (they share
the process's Zenoh session). It is the top of the transport core: it composes its logger
(``rosout``) and clock (``clock``), which are built on the endpoint modules (``topics``), and
those know nodes only as objects (they find the process's nodes in ``registration``), so no
module below imports this one.

``hrc_bridge.rospy.init_node`` (through ``hrc_bridge.transport.init``) creates the process's
*default* node, the one ``rospy.Publisher(...)`` and friends use when not given ``node=``; code
that creates endpoints before (or without) ``init_node`` gets an implicit anonymous node instead
(see ``registration``), so raw tools work without ceremony. ``init_node`` then adopts the implicit
node's endpoints (rospy: endpoints created before ``init_node`` belong to the node it creates),
see :meth:`Node.adopt`.

Each node declares a liveliness token ``@hrc/lv/node/<name>/<pid>``, one token per endpoint, and a
metadata queryable ``@hrc/meta/<name>`` answering the JSON list of its endpoints with their full
message definitions (see ``keys`` and ``graph``). Its endpoints (``endpoint.Endpoint``) attach
to it: the owned ones are closed by :meth:`Node.shutdown`, the followers are only moved by
:meth:`Node.adopt`.

The registry's functions (``default_node``, ``get_node``, ...) are re-exported here for the
callers that import them from this module.
"""

from __future__ import annotations

import itertools
import json
import os
import sys
import threading
import time
import weakref
from collections.abc import Callable, Sequence
from typing import Any

import zenoh

from hrc_bridge.transport import keys, names
from hrc_bridge.transport.clock import Clock
from hrc_bridge.transport.endpoint import Endpoint, undeclare
from hrc_bridge.transport.exceptions import InvalidNameError, ROSException
from hrc_bridge.transport.graph import GraphCache
from hrc_bridge.transport.params import ParamClient
from hrc_bridge.transport.registration import (
    adopt_implicit,
    default_node,
    get_node,
    require_default_node,
    reset,
    set_default_node,
)
from hrc_bridge.transport.rosout import Rosout
from hrc_bridge.transport.session import Beacons, bridge_ns, direct, get_session, joined_at

__all__ = ["JOIN_SETTLE", "Node", "adopt_implicit", "anonymous_name", "default_node", "get_node",
           "require_default_node", "reset", "set_default_node"]

_UNSET = object()
_uids = itertools.count(1)
#: seconds after joining the graph within which a missing parameter server is looked for again
JOIN_SETTLE = 0.15


def anonymous_name(name: str) -> str:
    """rospy's anonymous suffix: ``<name>_<pid>_<milliseconds>``."""
    return f"{name}_{os.getpid()}_{int(time.time() * 1000)}"


class Node:
    """One ROS node on the graph.

    ``argv`` is parsed like rospy's command line: remappings ``from:=to``, ``__name:=``, ``__ns:=``
    and private parameters ``_param:=value`` (set on the parameter server when one is running,
    otherwise kept locally so ``get_param('~param')`` still sees them).
    """

    def __init__(
        self,
        name: str,
        *,
        argv: Sequence[str] | None = None,
        anonymous: bool = False,
        namespace: str | None = None,
        log_level: int | None = None,
        disable_rosout: bool = False,
        disable_rostime: bool = False,
        session: zenoh.Session | None = None,
    ) -> None:
        argv = list(argv or [])
        mappings = names.load_mappings(argv)
        if "__name" in mappings:
            name, anonymous = mappings["__name"], False
        if not isinstance(name, str) or not name:
            raise InvalidNameError("node name must not be empty")
        if names.SEP in name.strip("/") or not names.is_legal_base_name(name.strip("/")):
            raise InvalidNameError(f"node name [{name}] is not a valid ROS base name (no namespaces)")
        name = name.strip("/")
        if anonymous:
            name = anonymous_name(name)
        ns = mappings.get("__ns") or namespace or os.environ.get("ROS_NAMESPACE") or "/"
        if not names.is_legal_name(ns) or names.is_private(ns):
            raise InvalidNameError(f"namespace [{ns}] is not a valid ROS graph name")
        ns = names.canonicalize_name("/" + ns.lstrip("/"))
        self.name: str = names.ns_join(ns if ns.endswith("/") else ns + "/", name)
        self.namespace: str = names.namespace(self.name)
        self.remappings: dict[str, str] = names.resolve_mappings(mappings, self.name)
        self.session: zenoh.Session = session or get_session()
        self.bridge_ns: str = bridge_ns()
        self.graph = GraphCache.of(self.session)
        self.params = ParamClient(self.session)
        self._local_params: dict[str, Any] = {}
        self._lock = threading.RLock()
        self._endpoints: dict[int, dict[str, Any]] = {}
        self._tokens: dict[int, Any] = {}
        self._beacons: dict[int, str] = {}
        self._closables: list[Endpoint] = []
        self._followers: weakref.WeakSet[Endpoint] = weakref.WeakSet()
        self._shutdown = threading.Event()
        self.shutdown_reason = ""
        self._hooks: list[Callable[..., Any]] = []
        self._meta = self.session.declare_queryable(keys.meta_key(self.name), direct(self._on_meta))
        self._node_token = self.session.liveliness().declare_token(keys.node_token(self.name, os.getpid()))

        # the logger needs no parameter server: set it up first, which also gives a process that
        # has just joined time to discover the server
        self.log = Rosout(self, level=log_level, publish=not disable_rosout)
        server = self.params.available()
        if not server:
            # A process that has just joined may not see the parameter server's queryable for a
            # few milliseconds: look once more, JOIN_SETTLE s after the session opened.
            settle = (joined_at(self.session) or time.monotonic()) + JOIN_SETTLE - time.monotonic()
            if settle > 0:
                time.sleep(settle)
                server = self.params.available()
        for key, value in names.load_private_params(argv).items():
            full = names.resolve_name("~" + key, self.name)
            self._local_params[full] = value
            if server:
                try:
                    self.params.request("set", full, value=value)
                except ROSException:  # the server went away: the local copy serves get_param
                    pass

        use_sim = False
        if not disable_rostime and server:
            use_sim = bool(self.get_param("/use_sim_time", False))
        self.clock = Clock(self, use_sim_time=use_sim)

    # --- names ----------------------------------------------------------------------------------
    def resolve_name(self, name: str) -> str:
        """Resolve a graph name for this node (``~private``, relative, global), with remappings."""
        return names.resolve_name(name, self.name, self.remappings)

    # --- endpoints ------------------------------------------------------------------------------
    def register(self, kind: str, name: str, type_name: str, md5sum: str, definition: str,
                 latched: bool = False, beacon: str | None = None,
                 extra: dict[str, Any] | None = None) -> int:
        """Announce an endpoint (liveliness token, metadata, bridge beacon); returns its id.

        ``extra`` adds fields to the endpoint's metadata (a service's direct ``socket``).
        """
        uid = next(_uids)
        token_key = keys.endpoint_token(kind, name, self.name, type_name, md5sum, latched, str(uid))
        with self._lock:
            self._endpoints[uid] = {"kind": kind, "name": name, "type": type_name, "md5sum": md5sum,
                                    "definition": definition, "latched": bool(latched), **(extra or {})}
            self._tokens[uid] = self.session.liveliness().declare_token(token_key)
            if beacon:
                self._beacons[uid] = keys.discovery_key(beacon, type_name, md5sum, name, self.bridge_ns)
        if beacon:
            Beacons.of(self.session).add(self._beacons[uid])
        return uid

    def unregister(self, uid: int) -> None:
        """Withdraw the endpoint ``uid`` from the graph (token, metadata, beacon); once is enough."""
        with self._lock:
            self._endpoints.pop(uid, None)
            token = self._tokens.pop(uid, None)
            beacon = self._beacons.pop(uid, None)
        undeclare(token)
        if beacon:
            Beacons.of(self.session).remove(beacon)

    def endpoints(self, kind: str | None = None) -> list[dict[str, Any]]:
        """The metadata of this node's announced endpoints (of ``kind`` if given)."""
        with self._lock:
            return [dict(e) for e in self._endpoints.values() if kind is None or e["kind"] == kind]

    def attach(self, endpoint: Endpoint) -> None:
        """Hold ``endpoint``: an owned one is closed at :meth:`shutdown`; a follower (proxies,
        timers) is weakly referenced, only so that :meth:`adopt` can hand it over."""
        if endpoint.owned:
            with self._lock:
                self._closables.append(endpoint)
        else:
            self._followers.add(endpoint)

    def detach(self, endpoint: Endpoint) -> None:
        """Stop holding ``endpoint`` (it closed, or moved to another node)."""
        with self._lock:
            if endpoint in self._closables:
                self._closables.remove(endpoint)
        self._followers.discard(endpoint)

    def adopt(self, other: Node) -> None:
        """Take over every endpoint of ``other``, then shut ``other`` down.

        rospy semantics for endpoints created before ``init_node``: they belong to the node
        ``init_node`` creates (the tutorial talker makes its ``Publisher`` first). Each endpoint
        re-registers under this node's name (its callerid, tokens and metadata), with its name
        resolved again by this node (so command-line remappings apply to it, as in rospy); a
        latched publisher re-sends its last message. ``other``'s shutdown hooks move too.
        """
        if other is self:
            return
        # ``other``'s own clock subscription and /rosout publisher stay with it and close with it
        own = {id(other.clock._sub), id(other.log._pub)}
        with other._lock:
            closables = [c for c in other._closables if id(c) not in own]
            other._closables = [c for c in other._closables if id(c) in own]
            hooks = [h for h in other._hooks if getattr(h, "__self__", None) is not other.clock]
            other._hooks = [h for h in other._hooks if h not in hooks]
            followers = list(other._followers)
        for endpoint in [*closables, *followers]:
            if endpoint._node is other:
                endpoint._rebind(self)
        with self._lock:
            self._hooks.extend(hooks)
        other.shutdown(f"endpoints adopted by {self.name}")

    def _on_meta(self, query: zenoh.Query) -> None:
        doc = {"node": self.name, "pid": os.getpid(), "endpoints": self.endpoints()}
        query.reply(query.key_expr, json.dumps(doc).encode())
        if str(query.parameters) == "shutdown":  # rosnode kill (the ROS slave API's shutdown)
            threading.Thread(target=self.shutdown, args=("user request",), daemon=True).start()

    # --- parameters -----------------------------------------------------------------------------
    def get_param(self, name: str, default: Any = _UNSET) -> Any:
        """``rospy.get_param``: ``KeyError`` when unset and no default; ``ROSException`` with no server
        and no default (with a default and no server, the local ``_param:=`` copy or the default)."""
        key = self.resolve_name(name)
        try:
            return self.params.request("get", key)
        except KeyError:
            if default is _UNSET:
                raise
            return default
        except ROSException:
            if key in self._local_params:
                return self._local_params[key]
            if default is _UNSET:
                raise
            return default

    def set_param(self, name: str, value: Any) -> None:
        key = self.resolve_name(name)
        self.params.request("set", key, value=value)
        self._local_params.pop(key, None)

    def has_param(self, name: str) -> bool:
        key = self.resolve_name(name)
        try:
            return bool(self.params.request("has", key))
        except ROSException:
            if key in self._local_params:
                return True
            raise

    def delete_param(self, name: str) -> None:
        self.params.request("delete", self.resolve_name(name))

    def search_param(self, name: str) -> str | None:
        names.check_name(name, "parameter name")
        if names.is_global(name):
            return name if self.has_param(name) else None
        return self.params.request("search", name.lstrip("~") if names.is_private(name) else name,
                                   ns=self.name if names.is_private(name) else self.namespace)

    def get_param_names(self) -> list[str]:
        return list(self.params.request("names", "/"))

    # --- life cycle -----------------------------------------------------------------------------
    def is_shutdown(self) -> bool:
        return self._shutdown.is_set()

    def on_shutdown(self, hook: Callable[..., Any]) -> None:
        """Call ``hook()`` (or ``hook(reason)`` if it takes one) when the node shuts down."""
        with self._lock:
            if self._shutdown.is_set():
                run_now = True
            else:
                self._hooks.append(hook)
                run_now = False
        if run_now:
            _call_hook(hook, self.shutdown_reason)

    def wait_shutdown(self, timeout: float | None) -> bool:
        return self._shutdown.wait(timeout)

    def shutdown(self, reason: str = "") -> None:
        """Shut down: run the hooks, close every endpoint, withdraw the node from the graph."""
        with self._lock:
            if self._shutdown.is_set():
                return
            self.shutdown_reason = reason
            self._shutdown.set()
            hooks, self._hooks = self._hooks, []
        for hook in hooks:
            _call_hook(hook, reason)
        with self._lock:
            closables, self._closables = list(self._closables), []
        for endpoint in reversed(closables):
            try:
                endpoint.close()
            except Exception:  # best effort at shutdown
                pass
        for uid in list(self._tokens):
            self.unregister(uid)
        undeclare(self._meta)
        undeclare(self._node_token)

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown("context exit")

    def __repr__(self) -> str:
        return f"<Node {self.name}>"


def _call_hook(hook: Callable[..., Any], reason: str) -> None:
    try:
        try:
            hook(reason)
        except TypeError:
            hook()
    except Exception as exc:  # a failing hook must not stop the others
        print(f"[ERROR] on_shutdown hook {hook!r} failed: {exc}", file=sys.stderr)
