"""The ROS master as the bridge polls it: ``getSystemState``, ``getTopicTypes``, ``getPid``.

The bridge talks to the master with its own XML-RPC proxy rather than ``rosgraph.Master`` because
every call here needs a timeout (``rosgraph``'s proxy has none: a hung master would hang the
bridge). A change of the master's pid, or the master coming back after being unreachable, is a
*restart*: the new master knows nothing of the bridge's registrations, so the bridge re-registers.
"""

from __future__ import annotations

import http.client
import xmlrpc.client
from dataclasses import dataclass, field
from typing import Any

from hrc_bridge.errors import HrcBridgeError


class MasterError(HrcBridgeError, RuntimeError):
    """The master answered with an error code, or could not be reached."""


class _TimeoutTransport(xmlrpc.client.Transport):
    def __init__(self, timeout: float) -> None:
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host: Any) -> http.client.HTTPConnection:
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


@dataclass
class SystemState:
    """One poll of the master: endpoints by name (node lists) plus topic types and the master's pid."""

    publishers: dict[str, list[str]] = field(default_factory=dict)
    subscribers: dict[str, list[str]] = field(default_factory=dict)
    services: dict[str, list[str]] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)
    pid: int = 0


class Master:
    """A timeout-bounded client of the ROS master's XML-RPC API."""

    def __init__(self, uri: str, caller_id: str, timeout: float = 2.0) -> None:
        self.uri = uri
        self.caller_id = caller_id
        self.timeout = timeout

    def transport(self) -> xmlrpc.client.Transport:
        """An XML-RPC transport with this client's timeout (for calls to other nodes)."""
        return _TimeoutTransport(self.timeout)

    def call(self, method: str, *args: Any) -> Any:
        """``method(caller_id, *args)`` on the master; its value (``MasterError`` on failure)."""
        return self._call(method, *args)

    def _call(self, method: str, *args: Any) -> Any:
        proxy = xmlrpc.client.ServerProxy(self.uri, transport=_TimeoutTransport(self.timeout))
        try:
            code, msg, val = getattr(proxy, method)(self.caller_id, *args)
        except (TimeoutError, OSError, xmlrpc.client.Error, http.client.HTTPException) as exc:
            raise MasterError(f"ROS master {self.uri} unreachable: {exc}") from exc
        if code != 1:
            raise MasterError(f"ROS master {method}: {msg}")
        return val

    def pid(self) -> int:
        return int(self._call("getPid"))

    def lookup_service(self, name: str) -> str:
        return str(self._call("lookupService", name))

    def lookup_node(self, name: str) -> str:
        return str(self._call("lookupNode", name))

    def node_alive(self, name: str) -> bool:
        """True if the master knows a node ``name`` and that node answers (a dead one does not)."""
        try:
            uri = self.lookup_node(name)
        except MasterError:
            return False
        node = Master(uri, self.caller_id, self.timeout)
        try:
            node.pid()
        except MasterError:
            return False
        return True

    def poll(self) -> SystemState:
        """The graph as the master sees it now (``MasterError`` when it cannot be read)."""
        pubs, subs, srvs = self._call("getSystemState")
        types = dict(self._call("getTopicTypes"))
        return SystemState({n: list(v) for n, v in pubs}, {n: list(v) for n, v in subs},
                           {n: list(v) for n, v in srvs}, types, self.pid())
