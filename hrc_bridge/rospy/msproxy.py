"""``rospy.msproxy``: ``MasterProxy``, what ``rospy.get_master()`` returns.

Calls by attribute are the master API in XML-RPC shapes, caller id first and
``[code, statusMessage, value]`` back (``get_master().getPublishedTopics(rospy.get_name(), '/')``);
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


class MasterProxy:
    """The master as rospy's proxy to it (see the module docstring).

    Args:
        uri: accepted for compatibility (the graph is the master).
    """

    def __init__(self, uri: str = MASTER_URI) -> None:
        self.target = GraphMaster()
        self.uri = uri

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_"):
            raise AttributeError(key)
        return getattr(self.target, key)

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
