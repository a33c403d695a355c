"""Process start-up: the default node of ``init_node`` and the implicit node, wired into the registry.

The role of rospy's ``rospy.impl.init`` (``rospy.client.init_node`` calls it): the one place above
the whole core (``node`` with its ``clock`` and ``rosout``, the endpoint modules, ``registration``)
that puts a process's nodes together.

- :func:`implicit_node` makes the anonymous node endpoints get before (or without) ``init_node``;
  importing this module installs it as the registry's factory (``registration.get_node``). The
  package's ``__init__`` imports this module, so importing any transport module installs it.
- :func:`init_node` makes the process's default node and hands it the implicit node's endpoints
  (``Node.adopt``). The ``hrc_bridge.rospy`` facade adds rospy's argument check, shutdown hooks
  registered before it, and signal handlers.
"""

from __future__ import annotations

from collections.abc import Sequence

from hrc_bridge.transport import registration
from hrc_bridge.transport.node import Node

#: the base name of the implicit node (made anonymous: ``hrc_bridge_<pid>_<ms>``)
IMPLICIT_NAME = "hrc_bridge"


def implicit_node() -> Node:
    """A new implicit node: anonymous, no ``/rosout`` publisher, sim time when the graph says so."""
    return Node(IMPLICIT_NAME, anonymous=True, disable_rosout=True)


def init_node(name: str, argv: Sequence[str] | None = None, *, anonymous: bool = False,
              log_level: int | None = None, disable_rostime: bool = False,
              disable_rosout: bool = False) -> Node:
    """Create the process's default node ``name`` and move the implicit node's endpoints to it.

    Args:
        name: the node's base name (``argv``'s ``__name:=`` overrides it).
        argv: command line (remappings ``from:=to``, ``__name:=``, ``__ns:=``, ``_param:=value``).
        anonymous: append rospy's anonymous suffix to the name.
        log_level: the logger's level (``rosout.DEBUG`` ... ``FATAL``; default ``INFO``).
        disable_rostime: ignore ``/use_sim_time`` (wall time).
        disable_rosout: log to the console only.

    Returns:
        The new default node.

    Raises:
        InvalidNameError: ``name`` or the namespace is not a legal graph name.
    """
    node = Node(name, argv=argv, anonymous=anonymous, log_level=log_level, disable_rosout=disable_rosout,
                disable_rostime=disable_rostime)
    registration.set_default_node(node)
    registration.adopt_implicit(node)
    return node


registration.set_node_factory(implicit_node)
