"""``rospy.impl.paramserver``: rospy's parameter cache (``get_param_cached`` reads the server here)."""

from __future__ import annotations

from typing import Any

from hrc_bridge import rospy as _rospy

__all__ = ["ParamServerCache", "get_param_server_cache"]


class ParamServerCache:
    """rospy's cache of subscribed parameters: reads go to the parameter server."""

    def get(self, key: str) -> Any:
        """The value of ``key`` (``KeyError`` when unset)."""
        return _rospy.get_param(key)

    def set(self, key: str, value: Any) -> None:
        _rospy.set_param(key, value)

    def delete(self, key: str) -> None:
        _rospy.delete_param(key)


_cache = ParamServerCache()


def get_param_server_cache() -> ParamServerCache:
    return _cache
