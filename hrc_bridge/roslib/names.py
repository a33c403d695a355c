"""``roslib.names``: graph names (as ``rosgraph.names``) plus package resource names (``pkg/Type``)."""

from __future__ import annotations

import re

from hrc_bridge.rosgraph.names import (
    ANYTYPE,
    GLOBALNS,
    PRIV_NAME,
    REMAP,
    SEP,
    anonymous_name,
    canonicalize_name,
    get_ros_namespace,
    is_global,
    is_legal_base_name,
    is_legal_name,
    is_private,
    isstring,
    load_mappings,
    make_caller_id,
    make_global_ns,
    namespace,
    ns_join,
    resolve_name,
)

__all__ = ["ANYTYPE", "GLOBALNS", "PRIV_NAME", "PRN_SEPARATOR", "REMAP", "SEP", "TYPE_SEPARATOR",
           "anonymous_name", "canonicalize_name", "get_ros_namespace", "is_global", "is_legal_base_name",
           "is_legal_name", "is_legal_resource_base_name", "is_legal_resource_name", "is_private",
           "isstring", "load_mappings", "make_caller_id", "make_global_ns", "namespace", "ns_join",
           "package_resource_name", "resolve_name", "resource_name", "resource_name_base",
           "resource_name_package"]

PRN_SEPARATOR = "/"
TYPE_SEPARATOR = PRN_SEPARATOR
_LEGAL_RESOURCE = re.compile(r"^[A-Za-z][\w_\/]*$")
_LEGAL_RESOURCE_BASE = re.compile(r"^[A-Za-z][\w_]*$")


def package_resource_name(name: str) -> tuple[str, str]:
    """``pkg/Type`` -> ``('pkg', 'Type')``, ``Type`` -> ``('', 'Type')``; more parts raise ``ValueError``."""
    if PRN_SEPARATOR in name:
        parts = name.split(PRN_SEPARATOR)
        if len(parts) != 2:
            raise ValueError(f"invalid name [{name}]")
        return parts[0], parts[1]
    return "", name


def resource_name_package(name: str) -> str | None:
    return name[: name.find(PRN_SEPARATOR)] if PRN_SEPARATOR in name else None


def resource_name_base(name: str) -> str:
    return name[name.rfind(PRN_SEPARATOR) + 1 :]


def resource_name(res_pkg_name: str, name: str, my_pkg: str | None = None) -> str:
    """``pkg/name`` (just ``name`` when ``res_pkg_name`` is ``my_pkg``)."""
    if res_pkg_name != my_pkg:
        return res_pkg_name + PRN_SEPARATOR + name
    return name


def is_legal_resource_name(name: str) -> bool:
    if not name:
        return False
    m = _LEGAL_RESOURCE.match(name)
    return m is not None and m.group(0) == name and "//" not in name


def is_legal_resource_base_name(name: str) -> bool:
    if not name:
        return False
    m = _LEGAL_RESOURCE_BASE.match(name)
    return m is not None and m.group(0) == name
