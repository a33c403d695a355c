"""roslaunch for hrc_bridge: the launch XML, its substitutions, configuration and process supervisor.

Laid out as roslaunch's modules: :mod:`~hrc_bridge.launch.xmlloader` (XML into a configuration),
:mod:`~hrc_bridge.launch.substitution_args` (``$(find)``, ``$(arg)``, ...),
:mod:`~hrc_bridge.launch.config` (parameters, nodes, the node-type table),
:mod:`~hrc_bridge.launch.nodeprocess` (the supervisor) and :mod:`~hrc_bridge.launch.cli`
(``hrc-bridge launch`` and ``hrc-bridge rosrun``). The stand-in packages the original system's
launch files include ship under ``packages/``.
"""

from __future__ import annotations

from hrc_bridge.launch.config import NODE_TYPES, LaunchConfig, LaunchError, NodeSpec, NodeType
from hrc_bridge.launch.nodeprocess import Launcher, free_port
from hrc_bridge.launch.xmlloader import find_launch_file, load_launch, parse_cli_args

__all__ = [
    "NODE_TYPES",
    "LaunchConfig",
    "LaunchError",
    "Launcher",
    "NodeSpec",
    "NodeType",
    "find_launch_file",
    "free_port",
    "load_launch",
    "parse_cli_args",
]
