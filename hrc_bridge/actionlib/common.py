"""What the server and client sides share: state names, parameters, node and time helpers.

Everything goes to the transport layer directly (the node of ``init_node``, its clock and
parameters), not through the ``rospy`` facade.
"""

from __future__ import annotations

from typing import Any

from hrc_bridge.msgs.actionlib_msgs.msg import GoalStatus
from hrc_bridge.transport.exceptions import ROSException
from hrc_bridge.transport.node import default_node, get_node, require_default_node


def get_name_of_constant(c: type, n: int) -> str:
    """The name of the integer constant ``n`` of class ``c`` (``'SUCCEEDED'``)."""
    for k, v in vars(c).items():
        if isinstance(v, int) and not isinstance(v, bool) and v == n and not k.startswith("_"):
            return k
    return f"NO_SUCH_STATE_{n}"


# actionlib adds ``to_string`` to GoalStatus; scripts print states with it
GoalStatus.to_string = classmethod(get_name_of_constant)

TERMINAL_STATUSES = frozenset(
    {
        GoalStatus.PREEMPTED,
        GoalStatus.SUCCEEDED,
        GoalStatus.ABORTED,
        GoalStatus.REJECTED,
        GoalStatus.RECALLED,
        GoalStatus.LOST,
    }
)


def param(name: str, default: Any) -> Any:
    """A parameter, or ``default`` when unset or when no parameter server runs."""
    try:
        return get_node().get_param(name, default)
    except (ROSException, KeyError):
        return default


def has_param(name: str) -> bool:
    try:
        return get_node().has_param(name)
    except ROSException:
        return False


def search_param(name: str) -> str | None:
    try:
        return get_node().search_param(name)
    except ROSException:
        return None


def caller_id() -> str:
    """The ``init_node`` node's name (``ROSInitException`` before ``init_node``)."""
    return require_default_node().name


def is_shutdown() -> bool:
    """Whether the ``init_node`` node has shut down (``rospy.is_shutdown``)."""
    node = default_node()
    return node is not None and node.is_shutdown()


def remap_name(name: str) -> str:
    """``name`` through the ``init_node`` node's command-line remappings (``rospy.remap_name``)."""
    node = default_node()
    return node.remappings.get(name, name) if node else name


def timeout_secs(timeout: Any) -> float:
    """Seconds of a ``Duration``, a number or ``None`` (0: no limit)."""
    return timeout.to_sec() if hasattr(timeout, "to_sec") else float(timeout or 0.0)
