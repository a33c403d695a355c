"""The registry of ``hrc-bridge`` subcommands: name -> ``("module:function", one-line help)``.

A plain table, importing nothing, so that the dispatcher (:mod:`hrc_bridge.cli`) and anything that
asks whether a subcommand exists (the launch node table) read the same names without importing a
command-line module. The targets are imported only when they run (:func:`hrc_bridge.subcommands.load`).
"""

from __future__ import annotations

__all__ = ["COMMANDS"]

#: subcommand -> ("module:function", one-line help), see hrc_bridge.subcommands
COMMANDS: dict[str, tuple[str, str]] = {
    "demo": ("hrc_bridge.demo:main", "run a complete simulated supportive session (conditions A and B)"),
    "core": ("hrc_bridge.transport.core:main", "parameter server and /rosout aggregation (roscore)"),
    "exec": ("hrc_bridge.launch.execute:main", "run an unmodified rospy program on hrc_bridge"),
    "topic": ("hrc_bridge.tools.rostopic:main", "rostopic: list, echo, pub, hz, bw, delay, info, type, find"),
    "service": ("hrc_bridge.tools.rosservice:main", "rosservice: list, call, type, info, args, find"),
    "param": ("hrc_bridge.tools.rosparam:main", "rosparam: get, set, list, load, dump, delete"),
    "node": ("hrc_bridge.tools.rosnode:main", "rosnode: list, info, ping, kill"),
    "msg": ("hrc_bridge.tools.rosmsg:msg_main", "rosmsg: show, info, md5, list, package, packages"),
    "srv": ("hrc_bridge.tools.rosmsg:srv_main", "rossrv: show, info, md5, list, package, packages"),
    "bag": ("hrc_bridge.bag.cli:main", "rosbag: info, play, record, filter, check, reindex, ..."),
    "evaluate": ("hrc_bridge.evaluate.cli:main", "offline evaluation of the supportive planner"),
    "supportive-controller": ("hrc_bridge.controller.cli:main", "the planner process"),
    "policy-controller": ("hrc_bridge.evaluate.policies:main", "a baseline robot"),
    "action-provider": ("hrc_bridge.baxter.action_provider:main", "the robot process (pybullet Baxter)"),
    "builder": ("hrc_bridge.baxter.builder:main", "the simulated human builder"),
    "aruco-detector": ("hrc_bridge.vision.nodes:aruco_main", "ArUco marker detector node"),
    "hsv-detector": ("hrc_bridge.vision.nodes:hsv_main", "HSV colour object detector node"),
    "launch": ("hrc_bridge.launch.cli:main", "roslaunch: start the processes of a launch file"),
    "rosrun": ("hrc_bridge.launch.cli:rosrun_main", "rosrun: run an executable of a ROS package"),
    "regress": ("hrc_bridge.session.cli:regress_main", "re-run the planner on a recorded session bag"),
    "replay-peer": ("hrc_bridge.session.cli:peer_main", "serve a recorded robot and human to a live planner"),
    "ros1-bridge": ("hrc_bridge.ros1_bridge.cli:main", "bridge a live ROS 1 graph to hrc_bridge"),
    "rosbridge": ("hrc_bridge.rosbridge.server:main", "rosbridge v2 websocket server (rosapi, live view)"),
    "view": ("hrc_bridge.rosbridge.view.command:main", "live view of a session in the browser (or of a bag)"),
}
