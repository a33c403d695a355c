"""ROS graph names: validation, resolution and command-line remapping (as ``rosgraph.names``).

Names follow ROS 1 rules exactly: ``/global``, ``relative`` (to the node's namespace) and
``~private`` (to the node's own name). Command-line arguments of the form ``from:=to`` remap names,
``__name:=``/``__ns:=`` set the node's name and namespace, ``_param:=value`` sets a private parameter
(value parsed as YAML, like rospy). Everything here is pure and process-independent, so the same
code resolves names for a process-wide rospy node and for ad hoc ``Node`` objects in tools.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

from hrc_bridge.transport.exceptions import InvalidNameError

SEP = "/"
PRIV_NAME = "~"
REMAP = ":="
ANYTYPE = "*"

_LEGAL = re.compile(r"^[\~\/A-Za-z][\w\/]*$")
_LEGAL_BASE = re.compile(r"^[A-Za-z][\w]*$")

# special keys of the command line: never remappings of graph names
SPECIAL_KEYS = frozenset({"__name", "__ns", "__log", "__ip", "__hostname", "__master"})


def is_legal_name(name: str) -> bool:
    """True for a legal graph name (may be empty, relative, global or private)."""
    if name is None:
        return False
    if name == "":
        return True
    m = _LEGAL.match(name)
    return m is not None and m.group(0) == name and "//" not in name


def is_legal_base_name(name: str) -> bool:
    """True for a legal base name (one chunk, no separators), e.g. a node name."""
    m = _LEGAL_BASE.match(name)
    return m is not None and m.group(0) == name


def is_global(name: str) -> bool:
    return bool(name) and name[0] == SEP


def is_private(name: str) -> bool:
    return bool(name) and name[0] == PRIV_NAME


def canonicalize_name(name: str) -> str:
    """Remove a trailing separator and collapse doubled ones (``/a//b/`` -> ``/a/b``)."""
    if not name or name == SEP:
        return name
    if name[0] == SEP:
        return SEP + SEP.join(x for x in name.split(SEP) if x)
    return SEP.join(x for x in name.split(SEP) if x)


def namespace(name: str) -> str:
    """The namespace of ``name`` with a trailing separator (``/a/b`` -> ``/a/``)."""
    if not name:
        return SEP
    if name[-1] == SEP:
        name = name[:-1]
    return name[: name.rfind(SEP) + 1] or SEP


def ns_join(ns: str, name: str) -> str:
    """Join a namespace and a name; global and private names are returned unchanged."""
    if is_private(name) or is_global(name):
        return name
    if ns == PRIV_NAME:
        return PRIV_NAME + name
    if not ns:
        return name
    if ns[-1] == SEP:
        return ns + name
    return ns + SEP + name


def check_name(name: str, what: str = "graph name") -> str:
    """Return ``name`` or raise ``InvalidNameError`` naming it."""
    if not isinstance(name, str):
        raise InvalidNameError(f"{what} must be a string, not {type(name).__name__}: {name!r}")
    if not is_legal_name(name):
        raise InvalidNameError(f"{what} [{name}] is not a valid ROS graph name")
    return name


def resolve_name(name: str, caller_id: str, remappings: Mapping[str, str] | None = None) -> str:
    """Resolve ``name`` for the node ``caller_id`` (its full name), then apply ``remappings``.

    ``~x`` -> ``<caller_id>/x``; ``x`` -> ``<namespace of caller_id>x``; ``/x`` stays.
    """
    check_name(name)
    if not name:
        return namespace(caller_id)
    name = canonicalize_name(name)
    if name[0] == SEP:
        resolved = name
    elif is_private(name):
        resolved = canonicalize_name(caller_id + SEP + name[1:])
    else:
        resolved = namespace(caller_id) + name
    if remappings:
        return remappings.get(resolved, resolved)
    return resolved


def load_mappings(argv: Iterable[str]) -> dict[str, str]:
    """``from:=to`` arguments of ``argv`` (special ``__x`` keys included, private params excluded)."""
    mappings: dict[str, str] = {}
    for arg in argv:
        if REMAP not in arg:
            continue
        src, _, dst = arg.partition(REMAP)
        src, dst = src.strip(), dst.strip()
        if not src or not dst:
            continue
        if len(src) > 1 and src[0] == "_" and src[1] != "_":
            continue
        mappings[src] = dst
    return mappings


def load_private_params(argv: Iterable[str]) -> dict[str, object]:
    """``_param:=value`` arguments of ``argv`` as ``{"param": yaml-parsed value}``."""
    params: dict[str, object] = {}
    for arg in argv:
        if REMAP not in arg:
            continue
        src, _, dst = arg.partition(REMAP)
        src = src.strip()
        if len(src) > 1 and src[0] == "_" and src[1] != "_":
            import yaml  # only when there is one: importing yaml slows every node's start-up

            try:
                params[src[1:]] = yaml.safe_load(dst)
            except yaml.YAMLError:
                params[src[1:]] = dst
    return params


def myargv(argv: Iterable[str]) -> list[str]:
    """``argv`` without remapping arguments (``rospy.myargv``)."""
    return [a for a in argv if REMAP not in a]


def resolve_mappings(mappings: Mapping[str, str], caller_id: str) -> dict[str, str]:
    """Resolve both sides of the graph-name remappings against the node (rospy semantics)."""
    resolved: dict[str, str] = {}
    for src, dst in mappings.items():
        if src in SPECIAL_KEYS or src.startswith("__"):
            continue
        if not is_legal_name(src) or not is_legal_name(dst):
            raise InvalidNameError(f"remapping [{src}{REMAP}{dst}] is not made of valid ROS graph names")
        resolved[resolve_name(src, caller_id)] = resolve_name(dst, caller_id)
    return resolved
