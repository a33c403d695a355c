"""actionlib on hrc_bridge, laid out as ROS actionlib's modules.

Wire-compatible with ROS 1 actionlib (``python3-actionlib`` 1.14): an action ``/x`` of type
``pkg/Foo`` is the five topics ``/x/goal`` (``pkg/FooActionGoal``, client -> server), ``/x/cancel``
(``actionlib_msgs/GoalID``, client -> server), ``/x/status`` (``actionlib_msgs/GoalStatusArray``,
server, latched, published at ``actionlib_status_frequency`` (5 Hz) and on every transition),
``/x/feedback`` and ``/x/result`` (server). The goal state machines (server goal status, client
``CommState``, ``SimpleGoalState``) and their transition tables are actionlib's, so a script written
for rospy's actionlib runs unchanged under ``hrc-bridge exec`` (where ``import actionlib`` resolves
here and ``actionlib.msg`` to the ``actionlib`` message package).

Modules, as in ROS actionlib: ``goal_id_generator``, ``status_tracker``, ``server_goal_handle``,
``action_server``, ``simple_action_server``, ``action_client`` (``ClientGoalHandle``, the
``CommState`` machine, ``GoalManager``), ``simple_action_client``, ``exceptions``; plus
``action_types`` (the messages of an ``.action`` file, what genaction generates in ROS) and
``common`` (what both sides share). Each module's docstring names its deliberate differences from
rospy's actionlib. Missing parameter server: defaults are used.
"""

from __future__ import annotations

from hrc_bridge.actionlib.action_client import (
    INVALID_TRANSITION,
    NO_TRANSITION,
    ActionClient,
    ClientGoalHandle,
    CommState,
    CommStateMachine,
    GoalManager,
    TerminalState,
)
from hrc_bridge.actionlib.action_server import ActionServer, nop_cb
from hrc_bridge.actionlib.action_types import (
    ACTION_SUFFIXES,
    AUTOGEN,
    PACKAGE_PATH_ENV,
    action_definitions,
    action_full_texts,
    load_action_file,
    load_package_path,
    register_action,
)
from hrc_bridge.actionlib.common import get_name_of_constant
from hrc_bridge.actionlib.exceptions import ActionException
from hrc_bridge.actionlib.goal_id_generator import GoalIDGenerator
from hrc_bridge.actionlib.server_goal_handle import ServerGoalHandle
from hrc_bridge.actionlib.simple_action_client import SimpleActionClient, SimpleGoalState
from hrc_bridge.actionlib.simple_action_server import SimpleActionServer
from hrc_bridge.actionlib.status_tracker import StatusTracker
from hrc_bridge.msgs.actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from hrc_bridge.msgs.std_msgs.msg import Header

__all__ = [
    "ACTION_SUFFIXES",
    "AUTOGEN",
    "INVALID_TRANSITION",
    "NO_TRANSITION",
    "PACKAGE_PATH_ENV",
    "ActionClient",
    "ActionException",
    "ActionServer",
    "ClientGoalHandle",
    "CommState",
    "CommStateMachine",
    "GoalID",
    "GoalIDGenerator",
    "GoalManager",
    "GoalStatus",
    "GoalStatusArray",
    "Header",
    "ServerGoalHandle",
    "SimpleActionClient",
    "SimpleActionServer",
    "SimpleGoalState",
    "StatusTracker",
    "TerminalState",
    "action_definitions",
    "action_full_texts",
    "get_name_of_constant",
    "load_action_file",
    "load_package_path",
    "nop_cb",
    "register_action",
]
