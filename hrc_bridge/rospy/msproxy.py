"""``rospy.msproxy``: ``MasterProxy``, what ``rospy.get_master()`` returns.

Calls by attribute are the master API in XML-RPC shapes, the node's caller id put first (and the
name argument resolved, as rospy does) and ``[code, statusMessage, value]`` back
(``get_master().getPublishedTopics('/')``);
item access is the parameter server with rospy's name resolution (``proxy['~rate']``,
``'x' in proxy``, ``del proxy['x']``). Answered from the Zenoh graph: see
:mod:`hrc_bridge.rosgraph.masterapi`.
"""

from __future__ import annotations

from typing import Any

from hrc_bridge.rosgraph.masterapi import ERROR, MASTER_URI, SUCCESS, GraphMaster
from hrc_bridge.rospy import names as _names
from hrc_bridge.rospy.exceptions import ROSException

__all__ = ["MasterProxy"]

#: calls whose first argument (after the caller id) is a name resolved for this node, as rospy's
_RESOLVED_FIRST_ARG = frozenset({"deleteParam", "setParam", "getParam", "searchParam", "hasParam",
                                 "lookupService", "lookupNode", "getPublishedTopics"})


class MasterProxy:
    """The master as rospy's proxy to it (see the module docstring).

    Args:
        uri: accepted for compatibility (the graph is the master).
    """

    def __init__(self, uri: str = MASTER_URI) -> None:
        self.target = GraphMaster()
        self.uri = uri

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_") or not hasattr(self.target, key):
            raise AttributeError(f"the master API has no call {key!r}")
        call = getattr(self.target, key)
        resolve = key in _RESOLVED_FIRST_ARG

        def wrapped(*args: Any) -> Any:
            args_ = list(args)
            if resolve and args_:
                args_[0] = _names.resolve_name(args_[0])
            return call(self._caller(), *args_)

        return wrapped

    def _caller(self) -> str:
        try:
            return _names.get_caller_id()
        except ROSException:
            return "/unnamed"

    def _value(self, result: list, key: str) -> Any:
        code, msg, value = result
        if code == SUCCESS:
            return value
        if code == ERROR:
            raise KeyError(key)
        raise ROSException(f"cannot get parameter [{key}]: {msg}")

    def __getitem__(self, key: str) -> Any:
        resolved = _names.resolve_name(key)
        return self._value(self.target.getParam(self._caller(), resolved), key)

    def __setitem__(self, key: str, value: Any) -> None:
        self._value(self.target.setParam(self._caller(), _names.resolve_name(key), value), key)

    def __delitem__(self, key: str) -> None:
        self._value(self.target.deleteParam(self._caller(), _names.resolve_name(key)), key)

    def __contains__(self, key: str) -> bool:
        return bool(self._value(self.target.hasParam(self._caller(), _names.resolve_name(key)), key))

    def search_param(self, key: str) -> str | None:
        """The closest parameter named ``key`` above the node's namespace, or ``None``."""
        code, _, found = self.target.searchParam(self._caller(), key)
        return found if code == SUCCESS else None

    def keys(self) -> list[str]:
        return self._value(self.target.getParamNames(self._caller()), "/")
