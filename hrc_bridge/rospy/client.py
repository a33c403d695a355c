"""``rospy.client``: ``init_node``, ``spin``, parameters, ``get_master`` and friends."""

from __future__ import annotations

from hrc_bridge.rospy import (
    DEBUG,
    ERROR,
    FATAL,
    INFO,
    WARN,
    delete_param,
    get_master,
    get_param,
    get_param_cached,
    get_param_names,
    get_published_topics,
    has_param,
    init_node,
    myargv,
    on_shutdown,
    search_param,
    set_param,
    spin,
    wait_for_message,
)

__all__ = ["DEBUG", "ERROR", "FATAL", "INFO", "WARN", "delete_param", "get_master", "get_param",
           "get_param_cached", "get_param_names", "get_published_topics", "has_param", "init_node",
           "myargv", "on_shutdown", "search_param", "set_param", "spin", "wait_for_message"]
