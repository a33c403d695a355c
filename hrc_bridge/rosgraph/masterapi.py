"""The ROS master API answered from the Zenoh graph and the parameter server.

There is no master process: every endpoint of an hrc_bridge node is a liveliness token
(:mod:`hrc_bridge.transport.graph`) and parameters live on the graph's one parameter server
(:mod:`hrc_bridge.transport.params`). :class:`GraphMaster` answers the XML-RPC master API's
calls in its shapes, ``[code, statusMessage, value]`` (code 1 success, -1 error, 0 failure), as
an ``xmlrpc.client.ServerProxy`` to ``roscore`` would; ``rospy.get_master()`` hands it out.
:class:`Master` is ``rosgraph.Master``: the same calls without the caller id, returning the
value and raising :class:`MasterError` / :class:`MasterFailure`.

URIs: nodes and services have no XML-RPC or TCPROS address here, so ``lookupNode`` and
``lookupService`` answer ``zenoh://localhost/<name>`` and ``getUri`` ``zenoh://localhost/``;
what tools do with them (ask whether a name is registered) holds. Registration calls
(``registerPublisher``...) are not offered: endpoints register by existing.
"""

from __future__ import annotations

import os
from typing import Any

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.rosgraph.names import resolve_name
from hrc_bridge.transport import graph
from hrc_bridge.transport.exceptions import ROSException
from hrc_bridge.transport.node import default_node
from hrc_bridge.transport.params import ParamClient
from hrc_bridge.transport.session import get_session

__all__ = ["Error", "Failure", "GraphMaster", "Master", "MasterError", "MasterException", "MasterFailure",
           "ROSMasterException", "is_online"]

MASTER_URI = "zenoh://localhost/"
SUCCESS, ERROR, FAILURE = 1, -1, 0


class MasterException(HrcBridgeError):
    """Base of the master API's errors (``rosgraph.MasterException``)."""


class MasterFailure(MasterException):
    """The call could not be carried out (code 0: e.g. no parameter server on the graph)."""


class MasterError(MasterException):
    """The master refused the call (code -1: an unknown node, service or parameter)."""


ROSMasterException = MasterException
Error = MasterError
Failure = MasterFailure


def _uri(name: str) -> str:
    return "zenoh://localhost" + name


class GraphMaster:
    """The master API in XML-RPC shapes: every call takes ``caller_id`` first, returns ``[code, msg, value]``.

    Args:
        session: the Zenoh session to look at (default: the running node's, else the process's).
        timeout: seconds each graph query waits for answers.
    """

    def __init__(self, session: Any = None, timeout: float = graph.DEFAULT_TIMEOUT) -> None:
        self._session = session
        self.timeout = timeout

    def _sess(self) -> Any:
        if self._session is not None:
            return self._session
        node = default_node()
        return node.session if node is not None and not node.is_shutdown() else get_session()

    def _params(self) -> ParamClient:
        return ParamClient(self._sess(), timeout=self.timeout)

    # --- graph ----------------------------------------------------------------------------------------
    def getSystemState(self, caller_id: str) -> list:
        pubs, subs, srvs = graph.system_state(session=self._sess(), timeout=self.timeout)
        return [SUCCESS, "current system state", [pubs, subs, srvs]]

    def getPublishedTopics(self, caller_id: str, subgraph: str) -> list:
        prefix = subgraph if subgraph.endswith("/") else subgraph + "/"
        seen: dict[str, str] = {}
        for t in graph.topics(session=self._sess(), timeout=self.timeout, definitions=False):
            if not subgraph or t.name.startswith(prefix) or t.name == subgraph:
                seen.setdefault(t.name, t.type)
        return [SUCCESS, "current topics", [[n, ty] for n, ty in sorted(seen.items())]]

    def getTopicTypes(self, caller_id: str) -> list:
        seen: dict[str, str] = {}
        sess = self._sess()
        for t in graph.topics(session=sess, timeout=self.timeout, definitions=False):
            seen.setdefault(t.name, t.type)
        for t in graph.subscriptions(session=sess, timeout=self.timeout):
            if t.type != "*":
                seen.setdefault(t.name, t.type)
        return [SUCCESS, "current system state", [[n, ty] for n, ty in sorted(seen.items())]]

    def lookupNode(self, caller_id: str, node_name: str) -> list:
        name = resolve_name(node_name, caller_id)
        if name in graph.nodes(session=self._sess(), timeout=self.timeout):
            return [SUCCESS, "node api", _uri(name)]
        return [ERROR, f"unknown node [{name}]", ""]

    def lookupService(self, caller_id: str, service: str) -> list:
        name = resolve_name(service, caller_id)
        if any(s.name == name for s in graph.services(session=self._sess(), timeout=self.timeout)):
            return [SUCCESS, f"rosrpc URI: [{_uri(name)}]", _uri(name)]
        return [ERROR, f"no provider for service [{name}]", ""]

    def getUri(self, caller_id: str) -> list:
        return [SUCCESS, "", MASTER_URI]

    # --- parameters ----------------------------------------------------------------------------------
    def _param_call(self, op: str, key: str, ok: str, **fields: Any) -> list:
        try:
            return [SUCCESS, ok, self._params().request(op, key, **fields)]
        except KeyError:
            return [ERROR, f"Parameter [{key}] is not set", 0]
        except ROSException as exc:
            return [FAILURE, str(exc), 0]

    def getParam(self, caller_id: str, key: str) -> list:
        key = resolve_name(key, caller_id)
        return self._param_call("get", key, f"Parameter [{key}]")

    def setParam(self, caller_id: str, key: str, value: Any) -> list:
        key = resolve_name(key, caller_id)
        code, msg, _ = self._param_call("set", key, f"parameter {key} set", value=value)
        return [code, msg, 0]

    def deleteParam(self, caller_id: str, key: str) -> list:
        key = resolve_name(key, caller_id)
        code, msg, _ = self._param_call("delete", key, f"parameter {key} deleted")
        return [code, msg, 0]

    def hasParam(self, caller_id: str, key: str) -> list:
        key = resolve_name(key, caller_id)
        code, msg, value = self._param_call("has", key, key)
        return [code, msg, bool(value) if code == SUCCESS else False]

    def searchParam(self, caller_id: str, key: str) -> list:
        code, msg, found = self._param_call("search", key.lstrip("~"), "Found",
                                            ns=caller_id if key.startswith("~") else _namespace(caller_id))
        if code == SUCCESS and found is None:
            return [ERROR, f"Cannot find parameter [{key}] in an upwards search", ""]
        return [code, msg, found if code == SUCCESS else ""]

    def getParamNames(self, caller_id: str) -> list:
        return self._param_call("names", "/", "Parameter names")

    def subscribeParam(self, caller_id: str, caller_api: str, key: str) -> list:
        """The parameter's value (``{}`` when unset); updates are not pushed (no slave API here)."""
        code, msg, value = self.getParam(caller_id, key)
        return [SUCCESS, "Are you subscribed?", value] if code == SUCCESS else [SUCCESS, msg, {}]

    def unsubscribeParam(self, caller_id: str, caller_api: str, key: str) -> list:
        return [SUCCESS, "Unsubscribed", 1]


def _namespace(caller_id: str) -> str:
    return caller_id[: caller_id.rfind("/") + 1] or "/"


class Master:
    """``rosgraph.Master(caller_id)``: the master API returning values and raising master errors.

    Args:
        caller_id: the name the calls are made for (relative names resolve against its namespace).
        master_uri: accepted for compatibility (the graph is the master).
    """

    def __init__(self, caller_id: str, master_uri: str | None = None) -> None:
        if not caller_id:
            raise ValueError("caller_id must be a non-empty string")
        self.caller_id = resolve_name(caller_id, "/") if caller_id[0] != "/" else caller_id
        self.master_uri = master_uri or os.environ.get("ROS_MASTER_URI") or MASTER_URI
        self.handle = GraphMaster()

    def is_online(self) -> bool:
        """True when a parameter server answers on the graph (what ``roscore`` running means here)."""
        try:
            self.getUri()
            return self._succeed(self.handle.hasParam(self.caller_id, "/")) is not None
        except MasterException:
            return False

    def _succeed(self, result: list) -> Any:
        code, msg, value = result
        if code == SUCCESS:
            return value
        if code == ERROR:
            raise MasterError(msg)
        raise MasterFailure(msg)

    def __getattr__(self, key: str) -> Any:
        call = getattr(GraphMaster, key, None)
        if key.startswith("_") or call is None:
            raise AttributeError(f"the master API has no call {key!r}")
        return lambda *args: self._succeed(getattr(self.handle, key)(self.caller_id, *args))


def is_online(master_uri: str | None = None) -> bool:
    """True when the graph has a parameter server (``rosgraph.is_master_online``)."""
    return Master("/rosgraph", master_uri=master_uri).is_online()
