"""``rospy.names``: name resolution, remapping and the validators of rospy's API.

Resolution is :mod:`hrc_bridge.transport.names` (ROS 1's rules). ``get_mappings()`` are the
command line's ``from:=to`` arguments (``_param:=`` excluded), ``get_resolved_mappings()`` those
resolved for the node named by ``initialize_mappings`` (the running node's, once ``init_node``
ran). ``get_name()`` raises ``ROSInitException`` before ``init_node`` (rospy answers
``/unnamed``); ``resolve_name`` without a node resolves against ``/unnamed`` as rospy does.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from hrc_bridge import rospy as _rospy
from hrc_bridge.rosgraph import names as _graph_names
from hrc_bridge.rospy.exceptions import ROSException
from hrc_bridge.rospy.impl.validators import ParameterInvalid
from hrc_bridge.transport import names as _names
from hrc_bridge.transport.names import ANYTYPE, REMAP, SEP, canonicalize_name, load_mappings
from hrc_bridge.transport.node import default_node

__all__ = ["ANYTYPE", "GLOBALNS", "REMAP", "SEP", "SERVICE_ANYTYPE", "TOPIC_ANYTYPE", "ParameterInvalid",
           "canonicalize_name", "get_caller_id", "get_mappings", "get_name", "get_namespace",
           "get_resolved_mappings", "global_name", "initialize_mappings", "isstring", "reload_mappings",
           "remap_name", "resolve_name", "resolve_name_without_node_name", "scoped_name", "valid_name",
           "valid_name_validator_resolved", "valid_name_validator_unresolved"]

GLOBALNS = "/"
TOPIC_ANYTYPE = ANYTYPE
SERVICE_ANYTYPE = ANYTYPE
_UNNAMED = "/unnamed"

#: the raw remappings of the command line (rospy's module state, replaceable by tests)
_mappings: dict[str, str] = load_mappings(sys.argv)
_resolved_mappings: dict[str, str] = {}


def isstring(s: Any) -> bool:
    return isinstance(s, str)


def get_mappings() -> dict[str, str]:
    """The command line's remappings, unresolved (special ``__x`` keys included)."""
    return _mappings


def get_resolved_mappings() -> dict[str, str]:
    """The remappings resolved by :func:`initialize_mappings` (special keys kept as given)."""
    return _resolved_mappings


def initialize_mappings(node_name: str) -> None:
    """Resolve :func:`get_mappings` for node ``node_name`` (both sides, as rospy does)."""
    global _resolved_mappings
    resolved: dict[str, str] = {}
    for src, dst in _mappings.items():
        if src.startswith("__"):
            resolved[src] = dst
        else:
            resolved[_names.resolve_name(src, node_name)] = _names.resolve_name(dst, node_name)
    _resolved_mappings = resolved


def reload_mappings(argv: list[str]) -> None:
    """Re-read the remappings from ``argv`` (and resolve them for the running node, if any)."""
    global _mappings
    _mappings = load_mappings(argv)
    initialize_mappings(_caller_id())


def _caller_id() -> str:
    node = default_node()
    return node.name if node is not None else _UNNAMED


def resolve_name(name: str, caller_id: str | None = None) -> str:
    """``name`` resolved for ``caller_id`` (default: this node, ``/unnamed`` before ``init_node``).

    As rospy's: the name is canonicalized, not validated (``foo//bar`` is ``foo/bar``), and the
    node's remappings apply to the result.
    """
    node = default_node()
    remappings = node.remappings if node is not None else _resolved_mappings
    return _graph_names.resolve_name(name, _caller_id() if caller_id is None else caller_id, remappings)


def remap_name(name: str, caller_id: str | None = None, resolved: bool = True) -> str:
    """``name`` after the node's remappings (``name`` itself when none applies)."""
    return _rospy.remap_name(name, caller_id)


def resolve_name_without_node_name(name: str) -> str:
    """Resolve ``name`` against the node's namespace; private names are refused (``ValueError``)."""
    if _names.is_private(name):
        raise ValueError(f"private name [{name}] cannot be resolved without a node name")
    return _names.resolve_name(name, _names.ns_join(get_namespace_or_root(), "x"), _resolved_mappings)


def get_namespace_or_root() -> str:
    return _names.namespace(_caller_id())


def scoped_name(caller_id: str, name: str) -> str:
    """``name`` relative to ``caller_id``'s namespace (``/ns/node``, ``/ns/name`` -> ``name``)."""
    if not _names.is_global(caller_id):
        raise ROSException("caller_id must be global")
    return canonicalize_name(name)[len(_names.namespace(caller_id)):]


def get_name() -> str:
    return _rospy.get_name()


get_caller_id = get_name


def get_namespace() -> str:
    return _rospy.get_namespace()


def _check_name(param_name: str, param_value: Any) -> None:
    if not param_value or not isstring(param_value):
        raise ParameterInvalid(f"ERROR: parameter [{param_name}] must be a non-empty string")
    if not _names.is_legal_name(param_value):
        raise ParameterInvalid(f"ERROR: parameter [{param_name}] must be a valid ROS graph name")


def valid_name_validator_resolved(param_name: str, param_value: Any, caller_id: str) -> str:
    """``param_value`` resolved for ``caller_id``; ``ParameterInvalid`` for a non-name."""
    _check_name(param_name, param_value)
    return _names.resolve_name(param_value, caller_id)


def valid_name_validator_unresolved(param_name: str, param_value: Any, caller_id: str) -> str:
    """``param_value`` as given; ``ParameterInvalid`` for a non-name."""
    _check_name(param_name, param_value)
    return param_value


def valid_name(param_name: str, resolve: bool = True) -> Callable[[Any, str], str]:
    """A validator ``(value, caller_id) -> name`` for ``param_name`` (resolving it or not)."""
    check = valid_name_validator_resolved if resolve else valid_name_validator_unresolved
    return lambda param_value, caller_id: check(param_name, param_value, caller_id)


def global_name(param_name: str) -> Callable[[Any, str], str]:
    """A validator accepting only global names (``/x``)."""

    def validator(param_value: Any, caller_id: str) -> str:
        if not param_value or not isstring(param_value) or not _names.is_global(param_value):
            raise ParameterInvalid(f"ERROR: parameter [{param_name}] must be a global graph name")
        return param_value

    return validator
