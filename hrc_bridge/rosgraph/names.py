"""``rosgraph.names``: ROS 1 graph-name rules (validation, joining, resolution, remapping)."""

from __future__ import annotations

import os
import re
import socket
import sys
import time
from collections.abc import Mapping
from typing import Any

from hrc_bridge.transport.names import (
    ANYTYPE,
    PRIV_NAME,
    REMAP,
    SEP,
    canonicalize_name,
    is_global,
    is_legal_base_name,
    is_legal_name,
    is_private,
    load_mappings,
    namespace,
    ns_join,
)

__all__ = ["ANYTYPE", "GLOBALNS", "MSG_EXT", "PRIV_NAME", "REMAP", "ROS_NAMESPACE", "SEP", "SRV_EXT",
           "anonymous_name", "canonicalize_name", "get_ros_namespace", "is_global", "is_legal_base_name",
           "is_legal_name", "is_legal_remap", "is_private", "isstring", "load_mappings", "make_caller_id",
           "make_global_ns", "namespace", "ns_join", "resolve_name", "script_resolve_name"]

GLOBALNS = "/"
MSG_EXT = ".msg"
SRV_EXT = ".srv"
ROS_NAMESPACE = "ROS_NAMESPACE"
_REMAP_LEGAL = re.compile(r"^[\~\/A-Za-z]*[\w\/]*$")


def isstring(s: Any) -> bool:
    return isinstance(s, str)


def get_ros_namespace(env: Mapping[str, str] | None = None, argv: list[str] | None = None) -> str:
    """The namespace from ``__ns:=`` on ``argv`` or ``$ROS_NAMESPACE``, global with a trailing ``/``."""
    environ = os.environ if env is None else env
    argv = sys.argv if argv is None else argv
    for arg in argv:
        if arg.startswith("__ns:="):
            return make_global_ns(arg[len("__ns:="):])
    return make_global_ns(environ.get(ROS_NAMESPACE, GLOBALNS))


def make_global_ns(name: str) -> str:
    """``name`` as a global namespace (``foo`` -> ``/foo/``); private names raise ``ValueError``."""
    if is_private(name):
        raise ValueError(f"cannot turn [{name}] into a global name")
    if not is_global(name):
        name = SEP + name
    if name[-1] != SEP:
        name = name + SEP
    return name


def make_caller_id(name: str) -> str:
    """The caller id of node ``name`` in this process's namespace."""
    return make_global_ns(ns_join(get_ros_namespace(), name))[:-1]


def is_legal_remap(name: str) -> bool:
    """True for a legal left-hand side of a remapping (``~`` names too)."""
    if not name:
        return False
    m = _REMAP_LEGAL.match(name)
    return m is not None and m.group(0) == name and "//" not in name


def resolve_name(name: str, namespace_: str, remappings: dict[str, str] | None = None) -> str:
    """``name`` resolved in ``namespace_`` (a node's name for ``~private``), then remapped.

    As rosgraph: an empty name is the namespace itself, ``~x`` is ``<namespace_>/x``.
    """
    if not name:
        return namespace(namespace_)
    name = canonicalize_name(name)
    if name[0] == SEP:
        resolved = name
    elif is_private(name):
        resolved = canonicalize_name(namespace_ + SEP + name[1:])
    else:
        resolved = namespace(namespace_) + name
    if remappings and resolved in remappings:
        return remappings[resolved]
    return resolved


def script_resolve_name(script_name: str, name: str) -> str:
    """Resolve ``name`` for a command-line tool named ``script_name`` (``ROS_NAMESPACE`` applies)."""
    if not name:
        return get_ros_namespace()
    name = canonicalize_name(name)
    if name[0] == SEP:
        return name
    if is_private(name):
        return ns_join(make_caller_id(script_name), name[1:])
    return get_ros_namespace() + name


def anonymous_name(id: str) -> str:
    """``id`` made unique with host, pid and time (rosgraph's recipe, legal as a base name)."""
    name = f"{id}_{socket.gethostname()}_{os.getpid()}_{int(time.time() * 1000)}"
    return name.replace(".", "_").replace("-", "_").replace(":", "_")
