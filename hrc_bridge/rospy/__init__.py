"""The rospy API on hrc_bridge: ``from hrc_bridge import rospy`` (or ``import rospy`` under
``hrc-bridge exec``, which maps the name here).

Same names, arguments and behaviour as ROS 1's rospy for what real scripts use: ``init_node``
(``anonymous``, ``disable_signals``, command-line remapping ``name:=new``, ``__name:=``,
``__ns:=``, ``_param:=value``), names, ``Publisher``/``Subscriber``/``wait_for_message``,
``Service``/``ServiceProxy``/``wait_for_service``, parameters, ``Time``/``Duration``/``Rate``/
``sleep``/``Timer`` with sim time, logging to ``/rosout``, shutdown handling and
``get_published_topics``, ``get_master`` (the master API answered from the Zenoh graph); rospy's
submodules (``rospy.client``, ``core``, ``exceptions``, ``msg``, ``msproxy``, ``names``,
``numpy_msg``, ``rosconsole``, ``rostime``, ``service``, ``timer``, ``topics``, ``impl.*``), which
under ``hrc-bridge exec`` are the very same modules (see docs/rospy.md). Endpoints created
before ``init_node`` belong to the node it creates, as in rospy (``Node.adopt``).
Differences, all deliberate: no ROS master (peers meet over Zenoh, see
``hrc_bridge.transport.session``); service calls always have a timeout
(``hrc_bridge.transport.services``); ``get_param(name, default)`` returns the default when no
parameter server runs (without a default it raises ``ROSException``); ``get_name()`` raises
``ROSInitException`` before ``init_node`` (rospy answers ``/unnamed``).
"""

from __future__ import annotations

import atexit
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from hrc_bridge.msg import AnyMsg, Message, get_message_class
from hrc_bridge.transport import init as _init
from hrc_bridge.transport import names as _names
from hrc_bridge.transport import node as _node
from hrc_bridge.transport.clock import Duration, Rate, Time, Timer, TimerEvent, get_rostime, get_time, sleep
from hrc_bridge.transport.exceptions import (
    ROSException,
    ROSInitException,
    ROSInternalException,
    ROSInterruptException,
    ROSSerializationException,
    ROSTimeMovedBackwardsException,
    ServiceException,
    TransportException,
)
from hrc_bridge.transport.graph import system_state as _system_state
from hrc_bridge.transport.graph import topics as _graph_topics
from hrc_bridge.transport.rosout import (
    DEBUG,
    ERROR,
    FATAL,
    INFO,
    WARN,
    logdebug,
    logdebug_once,
    logdebug_throttle,
    logdebug_throttle_identical,
    logerr,
    logerr_once,
    logerr_throttle,
    logerr_throttle_identical,
    logerror,
    logfatal,
    logfatal_once,
    logfatal_throttle,
    logfatal_throttle_identical,
    loginfo,
    loginfo_once,
    loginfo_throttle,
    loginfo_throttle_identical,
    logout,
    logwarn,
    logwarn_once,
    logwarn_throttle,
    logwarn_throttle_identical,
)
from hrc_bridge.transport.services import Service, ServiceProxy
from hrc_bridge.transport.services import wait_for_service as _wait_for_service
from hrc_bridge.transport.topics import Publisher, Subscriber
from hrc_bridge.transport.topics import wait_for_message as _wait_for_message

__all__ = [
    "DEBUG",
    "ERROR",
    "FATAL",
    "INFO",
    "WARN",
    "AnyMsg",
    "Duration",
    "Header",
    "MasterProxy",
    "Message",
    "Publisher",
    "ROSException",
    "ROSInitException",
    "ROSInternalException",
    "ROSInterruptException",
    "ROSSerializationException",
    "ROSTimeMovedBackwardsException",
    "Rate",
    "Service",
    "ServiceException",
    "ServiceProxy",
    "SubscribeListener",
    "Subscriber",
    "Time",
    "Timer",
    "TimerEvent",
    "TransportException",
    "TransportInitError",
    "TransportTerminated",
    "delete_param",
    "get_caller_id",
    "get_master",
    "get_name",
    "get_namespace",
    "get_node_uri",
    "get_param",
    "get_param_cached",
    "get_param_names",
    "get_published_topics",
    "get_ros_root",
    "get_rostime",
    "get_time",
    "has_param",
    "init_node",
    "is_shutdown",
    "is_shutdown_requested",
    "logdebug",
    "logdebug_once",
    "logdebug_throttle",
    "logdebug_throttle_identical",
    "logerr",
    "logerr_once",
    "logerr_throttle",
    "logerr_throttle_identical",
    "logerror",
    "logfatal",
    "logfatal_once",
    "logfatal_throttle",
    "logfatal_throttle_identical",
    "loginfo",
    "loginfo_once",
    "loginfo_throttle",
    "loginfo_throttle_identical",
    "logout",
    "logwarn",
    "logwarn_once",
    "logwarn_throttle",
    "logwarn_throttle_identical",
    "myargv",
    "on_shutdown",
    "parse_rosrpc_uri",
    "remap_name",
    "resolve_name",
    "search_param",
    "set_param",
    "signal_shutdown",
    "sleep",
    "spin",
    "wait_for_message",
    "wait_for_service",
]

#: ``rospy.Header`` is ``std_msgs.msg.Header`` (the same class; bundled, so no type store is loaded)
Header = get_message_class("std_msgs/Header")
_UNSET = object()
_init_args: tuple | None = None
_pending_hooks: list[Any] = []
_signal_chain: dict[int, Any] = {}


class SubscribeListener:
    """rospy's publisher callback interface (accepted for compatibility; not called)."""

    def peer_subscribe(self, topic_name: str, topic_publish: Any, peer_publish: Any) -> None:
        """Called when a subscriber connects in rospy."""

    def peer_unsubscribe(self, topic_name: str, num_peers: int) -> None:
        """Called when a subscriber disconnects in rospy."""


def _ros_signal(sig: int, frame: Any) -> None:
    signal_shutdown(f"signal-{sig}")
    prev = _signal_chain.get(sig)
    if callable(prev) and prev not in (signal.SIG_DFL, signal.SIG_IGN):
        prev(sig, frame)


def init_node(name: str, argv: Sequence[str] | None = None, anonymous: bool = False,
              log_level: int | None = None, disable_rostime: bool = False, disable_rosout: bool = False,
              disable_signals: bool = False, xmlrpc_port: int = 0, tcpros_port: int = 0) -> None:
    """Register this process as node ``name`` (``ROSException`` if already initialised differently)."""
    global _init_args
    args = (name, anonymous, log_level, disable_rostime, disable_rosout, disable_signals)
    current = _node.default_node()
    if current is not None and not current.is_shutdown():
        if _init_args != args:
            raise ROSException(
                f"rospy.init_node() has already been called with different arguments: {_init_args}")
        return
    node = _init.init_node(name, list(sys.argv if argv is None else argv), anonymous=anonymous,
                           log_level=log_level, disable_rosout=disable_rosout,
                           disable_rostime=disable_rostime)
    _init_args = args
    for hook in _pending_hooks:
        node.on_shutdown(hook)
    _pending_hooks.clear()
    if not disable_signals and threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            prev = signal.getsignal(sig)
            if prev is not _ros_signal:
                _signal_chain[sig] = prev
                signal.signal(sig, _ros_signal)


def _require() -> _node.Node:
    return _node.require_default_node()


def get_name() -> str:
    """The node's fully resolved name (``/ns/name``)."""
    return _require().name


get_caller_id = get_name


def get_namespace() -> str:
    """The node's namespace, with a trailing ``/``."""
    return _require().namespace


def get_node_uri() -> str:
    node = _require()
    return f"zenoh://{node.session.zid()}{node.name}"


def resolve_name(name: str, caller_id: str | None = None) -> str:
    """Resolve ``name`` for this node (or for ``caller_id``), applying remappings."""
    node = _node.default_node()
    if caller_id is not None:
        return _names.resolve_name(name, caller_id, node.remappings if node else None)
    if node is None:
        return _names.resolve_name(name, "/" + "unnamed")
    return node.resolve_name(name)


def remap_name(name: str, caller_id: str | None = None) -> str:
    node = _node.default_node()
    return node.remappings.get(name, name) if node else name


def myargv(argv: Sequence[str] | None = None) -> list[str]:
    """``argv`` (default ``sys.argv``) without the remapping arguments."""
    return _names.myargv(sys.argv if argv is None else argv)


# --- parameters -------------------------------------------------------------------------------------

def get_param(param_name: str, default: Any = _UNSET) -> Any:
    """``KeyError`` when unset and no default was given."""
    node = _node.get_node()
    if default is not _UNSET:
        return node.get_param(param_name, default)
    try:
        return node.get_param(param_name)
    except KeyError:
        raise KeyError(param_name) from None  # rospy names the parameter as it was asked for


get_param_cached = get_param


def set_param(param_name: str, param_value: Any) -> None:
    _node.get_node().set_param(param_name, param_value)


def has_param(param_name: str) -> bool:
    return _node.get_node().has_param(param_name)


def delete_param(param_name: str) -> None:
    """``KeyError`` when the parameter is not set."""
    _node.get_node().delete_param(param_name)


def search_param(param_name: str) -> str | None:
    return _node.get_node().search_param(param_name)


def get_param_names() -> list[str]:
    return _node.get_node().get_param_names()


# --- graph --------------------------------------------------------------------------------------------

def wait_for_message(topic: str, topic_type: type, timeout: float | None = None) -> Any:
    return _wait_for_message(topic, topic_type, timeout)


def wait_for_service(service: str, timeout: float | None = None) -> None:  # noqa: F811 (rospy's name)
    _wait_for_service(service, timeout)


def get_published_topics(namespace: str = "/") -> list[list[str]]:
    """``[[topic, type], ...]`` of the publications under ``namespace``."""
    node = _node.get_node()
    prefix = namespace if namespace.endswith("/") else namespace + "/"
    seen: dict[str, str] = {}
    for t in _graph_topics(session=node.session, definitions=False):
        if t.name.startswith(prefix) or t.name == namespace:
            seen.setdefault(t.name, t.type)
    return [[n, ty] for n, ty in sorted(seen.items())]


def get_system_state() -> tuple[list[list], list[list], list[list]]:
    return _system_state(session=_node.get_node().session)


def get_master(env: Any = None) -> Any:
    """The master API as rospy's ``MasterProxy`` (answered from the Zenoh graph: ``rospy.msproxy``)."""
    return msproxy.MasterProxy()


# --- life cycle ---------------------------------------------------------------------------------------

def is_shutdown() -> bool:
    node = _node.default_node()
    return node is not None and node.is_shutdown()


is_shutdown_requested = is_shutdown


def on_shutdown(h: Any) -> None:
    """Call ``h()`` at shutdown (``h(reason)`` if it takes an argument)."""
    node = _node.default_node()
    if node is None:
        _pending_hooks.append(h)
    else:
        node.on_shutdown(h)


def signal_shutdown(reason: str) -> None:
    """Shut the node down: hooks run, endpoints close, ``is_shutdown()`` becomes true."""
    node = _node.default_node()
    if node is not None:
        node.shutdown(reason)


def spin() -> None:
    """Block until the node is shut down (Ctrl-C, ``signal_shutdown``, SIGTERM)."""
    node = _require()
    try:
        while not node.is_shutdown():
            node.wait_shutdown(0.5)
    except KeyboardInterrupt:
        signal_shutdown("keyboard interrupt")


def _atexit() -> None:
    node = _node.default_node()
    if node is not None:
        node.shutdown("atexit")


atexit.register(_atexit)


# rospy's submodules, importable as ``rospy.<name>`` and reachable as attributes after ``import rospy``
# (they re-export the names defined above, so they come last)
from hrc_bridge.rospy import (  # noqa: E402, F401
    client,
    core,
    exceptions,
    impl,
    msg,
    msproxy,
    names,
    rosconsole,
    rostime,
    service,
    timer,
    topics,
)
from hrc_bridge.rospy.core import get_ros_root, parse_rosrpc_uri  # noqa: E402
from hrc_bridge.rospy.exceptions import TransportInitError, TransportTerminated  # noqa: E402
from hrc_bridge.rospy.impl import registration, simtime, tcpros, transport, validators  # noqa: E402, F401
from hrc_bridge.rospy.msproxy import MasterProxy  # noqa: E402
