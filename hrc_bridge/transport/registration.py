"""The process's nodes: the default node, the implicit node, and the lookup every endpoint uses.

The role of rospy's ``rospy.impl.registration``, at the bottom of the transport core: endpoint
modules (``endpoint``, ``topics``, ``services``, ``clock``, ``rosout``) find their node here and
never import the modules that build nodes (``node``, ``init``).

- The *default* node is the one ``init_node`` creates (:func:`set_default_node`); ``None`` before.
- The *implicit* node is an anonymous node made on first use by :func:`get_node` when code creates
  endpoints before (or without) ``init_node``, so raw tools work without ceremony; ``init_node``
  then adopts its endpoints (:func:`adopt_implicit`, see ``Node.adopt``).
- Making a node needs its clock and logger, which are built on the endpoint modules: the factory
  is therefore installed from above, by ``hrc_bridge.transport.init`` (:func:`set_node_factory`),
  which the package's ``__init__`` imports, so every user of the transport finds it installed.

All functions are thread-safe.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

from hrc_bridge.transport.exceptions import ROSInitException

if TYPE_CHECKING:  # typing only: node is built on the modules that import this one
    from hrc_bridge.transport.node import Node

_default: Node | None = None
_implicit: Node | None = None
_factory: Callable[[], Node] | None = None
_lock = threading.Lock()


def set_node_factory(factory: Callable[[], Node]) -> None:
    """Install how :func:`get_node` makes the implicit node (``hrc_bridge.transport.init`` does)."""
    global _factory
    _factory = factory


def set_default_node(node: Node | None) -> None:
    """Make ``node`` the process's default node (``init_node``); ``None`` forgets it."""
    global _default
    with _lock:
        _default = node


def default_node() -> Node | None:
    """The node of ``init_node`` (``None`` before it)."""
    return _default


def require_default_node() -> Node:
    """The default node.

    Raises:
        ROSInitException: ``init_node`` has not run.
    """
    if _default is None:
        raise ROSInitException("client code must call rospy.init_node() first")
    return _default


def get_node(node: Node | None = None) -> Node:
    """``node``, else the running default node, else the process's implicit anonymous node.

    Raises:
        ROSInitException: no node factory is installed (only when ``hrc_bridge.transport.init``
            was never imported, which importing any transport module does).
    """
    global _implicit
    if node is not None:
        return node
    default = _default
    if default is not None and not default.is_shutdown():
        return default
    with _lock:
        if _implicit is None or _implicit.is_shutdown() or _implicit.session.is_closed():
            if _factory is None:
                raise ROSInitException("no node factory: import hrc_bridge.transport.init first")
            _implicit = _factory()
        return _implicit


def adopt_implicit(node: Node) -> None:
    """Move the implicit node's endpoints to ``node`` (``init_node``; see ``Node.adopt``)."""
    global _implicit
    with _lock:
        implicit, _implicit = _implicit, None
    if implicit is not None and implicit is not node and not implicit.is_shutdown():
        node.adopt(implicit)


def reset() -> None:
    """Shut down the default and implicit nodes and forget them (tests, re-initialisation)."""
    global _default, _implicit
    with _lock:
        nodes, _default, _implicit = [_default, _implicit], None, None
    for n in nodes:
        if n is not None:
            n.shutdown("reset")
