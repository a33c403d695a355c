"""The ``rosapi`` services that rosbridge clients call, with rosapi's names and types.

:class:`RosApi` serves them as ordinary services of a node ``/rosapi`` (the real ``rosapi_node``'s
name), so they are on the graph for every client, not only the websocket ones: ``/rosapi/topics``,
``topic_type``, ``topics_for_type``, ``topics_and_raw_types``, ``publishers``, ``subscribers``,
``services``, ``service_type``, ``services_for_type``, ``service_node``, ``service_host``,
``service_providers``, ``service_request_details``, ``service_response_details``, ``nodes``,
``node_details``, ``message_details``, ``get_param``, ``set_param``, ``has_param``,
``delete_param``, ``search_param``, ``get_param_names``, ``get_time`` and ``get_action_servers``.

Graph answers come from the process's live token cache (no query per call). Parameter values go
in and out as JSON strings, as rosapi's do; ``get_param`` of a missing name answers its ``default``
(a JSON string, or ``""`` for null).
"""

from __future__ import annotations

import fnmatch
import inspect
import json
import socket
from collections.abc import Callable
from typing import Any

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import Message, UnknownTypeError, get_message_class, get_service_class
from hrc_bridge.transport.keys import Token
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.services import Service

from .conversion import split_array

_ATOMICS = frozenset(("bool", "byte", "char", "int8", "uint8", "int16", "uint16", "int32", "uint32",
                      "int64", "uint64", "float32", "float64", "string"))
_SPECIAL = frozenset(("time", "duration"))


class RosApiError(HrcBridgeError):
    """A rosapi request that cannot be answered (an unknown type, a value that is not JSON)."""


# --- typedefs (rosapi's objectutils) ------------------------------------------------------------
def _special_typedef(type_: str) -> dict[str, Any]:
    return {"type": type_, "fieldnames": ["secs", "nsecs"], "fieldtypes": ["int32", "int32"],
            "fieldarraylen": [-1, -1], "examples": ["0", "0"], "constnames": [], "constvalues": []}


def _constants(cls: type[Message]) -> list[tuple[str, Any]]:
    slots = set(cls.__slots__)
    return [(name, value) for name, value in inspect.getmembers(cls)
            if name not in slots and not name.startswith("_") and not inspect.isroutine(value)
            and not isinstance(value, property)]


def typedef(cls: type[Message]) -> dict[str, Any]:
    """rosapi's ``TypeDef`` of one message class (field names, types, array lengths, examples)."""
    inst = cls()
    out: dict[str, Any] = {"type": cls._type, "fieldnames": [], "fieldtypes": [], "fieldarraylen": [],
                           "examples": [], "constnames": [], "constvalues": []}
    for name, slot_type in zip(cls.__slots__, cls._slot_types, strict=True):
        base, array = split_array(slot_type)
        arraylen = -1 if array is None else array
        out["fieldnames"].append(name)
        out["fieldtypes"].append(base)
        out["fieldarraylen"].append(arraylen)
        value = getattr(inst, name)
        example: Any = [] if arraylen >= 0 else ({} if base not in _ATOMICS else value)
        out["examples"].append(str(example))
    for name, value in _constants(cls):
        out["constnames"].append(name)
        out["constvalues"].append(str(value))
    return out


def typedefs_recursive(cls: type[Message]) -> list[dict[str, Any]]:
    """The ``TypeDef`` of ``cls`` and of every type inside it, each once, depth first."""
    out: list[dict[str, Any]] = []
    seen: set[str] = set()

    def visit(c: type[Message]) -> None:
        seen.add(c._type)
        td = typedef(c)
        out.append(td)
        for name, type_ in zip(c.__slots__, td["fieldtypes"], strict=True):
            if type_ in _ATOMICS or type_ in seen:
                continue
            if type_ in _SPECIAL:
                seen.add(type_)
                out.append(_special_typedef(type_))
            else:
                visit(c._field_classes[name])

    visit(cls)
    return out


def _typedef_msgs(typedefs: list[dict[str, Any]]) -> list[Message]:
    cls = get_message_class("rosapi/TypeDef")
    return [cls(**td) for td in typedefs]


def _message_class(type_: str) -> type[Message]:
    try:
        return get_message_class(type_)
    except (UnknownTypeError, ValueError) as exc:
        raise RosApiError(f"unknown message type [{type_}]: {exc}") from exc


# --- the services -------------------------------------------------------------------------------
class RosApi:
    """The rosapi services on ``node`` (normally ``/rosapi``), until :meth:`close`.

    Args:
        node: the node that serves them; its namespace gives the services' names (``/rosapi/...``).
        params_glob: rosapi's ``~params_glob``: only parameters matching one of these fnmatch
            patterns are visible (empty: all).
    """

    def __init__(self, node: Node, params_glob: list[str] | None = None) -> None:
        self.node = node
        self.params_glob = list(params_glob or [])
        table: dict[str, Callable[[Any], dict[str, Any]]] = {
            "topics": self._topics, "topic_type": self._topic_type,
            "topics_for_type": self._topics_for_type, "topics_and_raw_types": self._topics_and_raw_types,
            "publishers": self._publishers, "subscribers": self._subscribers,
            "services": self._services, "service_type": self._service_type,
            "services_for_type": self._services_for_type, "service_node": self._service_node,
            "service_host": self._service_host, "service_providers": self._service_providers,
            "service_request_details": self._service_request_details,
            "service_response_details": self._service_response_details,
            "nodes": self._nodes, "node_details": self._node_details,
            "message_details": self._message_details, "get_param": self._get_param,
            "set_param": self._set_param, "has_param": self._has_param, "delete_param": self._delete_param,
            "search_param": self._search_param, "get_param_names": self._get_param_names,
            "get_time": self._get_time, "get_action_servers": self._get_action_servers,
        }
        srv_types = {
            "topics": "Topics", "topic_type": "TopicType", "topics_for_type": "TopicsForType",
            "topics_and_raw_types": "TopicsAndRawTypes", "publishers": "Publishers",
            "subscribers": "Subscribers", "services": "Services", "service_type": "ServiceType",
            "services_for_type": "ServicesForType", "service_node": "ServiceNode",
            "service_host": "ServiceHost", "service_providers": "ServiceProviders",
            "service_request_details": "ServiceRequestDetails",
            "service_response_details": "ServiceResponseDetails", "nodes": "Nodes",
            "node_details": "NodeDetails", "message_details": "MessageDetails", "get_param": "GetParam",
            "set_param": "SetParam", "has_param": "HasParam", "delete_param": "DeleteParam",
            "search_param": "SearchParam", "get_param_names": "GetParamNames", "get_time": "GetTime",
            "get_action_servers": "GetActionServers",
        }
        self.services = [Service(f"{node.name}/{name}", get_service_class(f"rosapi/{srv_types[name]}"),
                                 handler, node=node) for name, handler in table.items()]

    def close(self) -> None:
        for service in self.services:
            service.shutdown("rosapi closed")

    # graph ------------------------------------------------------------------------------------
    def _tokens(self, kind: str) -> list[Token]:
        graph = self.node.graph
        with graph.cond:
            return [t for t in graph.tokens.values() if t.kind == kind]

    def topic_types(self) -> dict[str, str]:
        """Every topic with a publisher or a typed subscriber, and its type (publishers' first)."""
        types: dict[str, str] = {}
        for kind in ("sub", "pub"):
            for t in self._tokens(kind):
                if t.type and t.type != "*":
                    types[t.name] = t.type
        return dict(sorted(types.items()))

    def _topics(self, req: Any) -> dict[str, Any]:
        types = self.topic_types()
        return {"topics": list(types), "types": list(types.values())}

    def _topic_type(self, req: Any) -> dict[str, Any]:
        return {"type": self.topic_types().get(req.topic, "")}

    def _topics_for_type(self, req: Any) -> dict[str, Any]:
        return {"topics": [n for n, t in self.topic_types().items() if t == req.type]}

    def _topics_and_raw_types(self, req: Any) -> dict[str, Any]:
        types = self.topic_types()
        texts = []
        for type_ in types.values():
            try:
                texts.append(get_message_class(type_)._full_text)
            except (UnknownTypeError, ValueError):
                texts.append("")
        return {"topics": list(types), "types": list(types.values()), "typedefs_full_text": texts}

    def _publishers(self, req: Any) -> dict[str, Any]:
        return {"publishers": sorted({t.node for t in self._tokens("pub") if t.name == req.topic})}

    def _subscribers(self, req: Any) -> dict[str, Any]:
        return {"subscribers": sorted({t.node for t in self._tokens("sub") if t.name == req.topic})}

    def _service_tokens(self) -> dict[str, Token]:
        return {t.name: t for t in sorted(self._tokens("srv"), key=lambda t: t.name)}

    def _services(self, req: Any) -> dict[str, Any]:
        return {"services": list(self._service_tokens())}

    def _service_type(self, req: Any) -> dict[str, Any]:
        tok = self._service_tokens().get(req.service)
        return {"type": tok.type if tok else ""}

    def _services_for_type(self, req: Any) -> dict[str, Any]:
        return {"services": [n for n, t in self._service_tokens().items() if t.type == req.type]}

    def _service_node(self, req: Any) -> dict[str, Any]:
        tok = self._service_tokens().get(req.service)
        return {"node": tok.node if tok else ""}

    def _service_host(self, req: Any) -> dict[str, Any]:
        return {"host": socket.gethostname() if req.service in self._service_tokens() else ""}

    def _service_providers(self, req: Any) -> dict[str, Any]:
        return {"providers": sorted({t.node for t in self._tokens("srv") if t.type == req.service})}

    def _service_request_details(self, req: Any) -> dict[str, Any]:
        cls = self._service_class(req.type)._request_class
        return {"typedefs": _typedef_msgs(typedefs_recursive(cls))}

    def _service_response_details(self, req: Any) -> dict[str, Any]:
        cls = self._service_class(req.type)._response_class
        return {"typedefs": _typedef_msgs(typedefs_recursive(cls))}

    @staticmethod
    def _service_class(type_: str) -> Any:
        try:
            return get_service_class(type_)
        except (UnknownTypeError, ValueError) as exc:
            raise RosApiError(f"unknown service type [{type_}]: {exc}") from exc

    def _nodes(self, req: Any) -> dict[str, Any]:
        return {"nodes": sorted({t.node for t in self._tokens("node")})}

    def _node_details(self, req: Any) -> dict[str, Any]:
        def of(kind: str) -> list[str]:
            return sorted({t.name for t in self._tokens(kind) if t.node == req.node})

        return {"subscribing": of("sub"), "publishing": of("pub"), "services": of("srv")}

    def _message_details(self, req: Any) -> dict[str, Any]:
        if req.type in _SPECIAL:
            return {"typedefs": _typedef_msgs([_special_typedef(req.type)])}
        return {"typedefs": _typedef_msgs(typedefs_recursive(_message_class(req.type)))}

    # parameters ---------------------------------------------------------------------------------
    def _visible(self, name: str) -> bool:
        return not self.params_glob or any(fnmatch.fnmatch(name, g) for g in self.params_glob)

    def _get_param(self, req: Any) -> dict[str, Any]:
        try:
            default = None if req.default == "" else json.loads(req.default)
        except ValueError:
            default = req.default
        if not self._visible(req.name):
            return {"value": json.dumps(default)}
        return {"value": json.dumps(self.node.get_param(req.name, default))}

    def _set_param(self, req: Any) -> dict[str, Any]:
        try:
            value = json.loads(req.value)
        except ValueError as exc:
            raise RosApiError("the value argument to set_param must be a JSON-formatted string "
                              f"(got {req.value!r})") from exc
        if self._visible(req.name):
            self.node.set_param(req.name, value)
        return {}

    def _has_param(self, req: Any) -> dict[str, Any]:
        return {"exists": self._visible(req.name) and self.node.has_param(req.name)}

    def _delete_param(self, req: Any) -> dict[str, Any]:
        if self._visible(req.name) and self.node.has_param(req.name):
            self.node.delete_param(req.name)
        return {}

    def _search_param(self, req: Any) -> dict[str, Any]:
        return {"global_name": self.node.search_param(req.name) or ""}

    def _get_param_names(self, req: Any) -> dict[str, Any]:
        return {"names": [n for n in self.node.get_param_names() if self._visible(n)]}

    def _get_time(self, req: Any) -> dict[str, Any]:
        return {"time": self.node.clock.now()}

    def _get_action_servers(self, req: Any) -> dict[str, Any]:
        pubs = {t.name for t in self._tokens("pub")}
        subs = {t.name for t in self._tokens("sub")}
        found = []
        for name in sorted(pubs):
            if name.endswith("/status"):
                ns = name[: -len("/status")]
                if {ns + "/feedback", ns + "/result"} <= pubs and {ns + "/goal", ns + "/cancel"} <= subs:
                    found.append(ns)
        return {"action_servers": found}
