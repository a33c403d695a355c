"""The supportive controller: the planner's ROS node (``/supportive_controller``).

* :mod:`~hrc_bridge.controller.mapping` - planner action -> robot call, outcome -> observation;
* :mod:`~hrc_bridge.controller.timer` - the original's timer log;
* :mod:`~hrc_bridge.controller.node` - the session loop over the robot, the cuffs and speech;
* :mod:`~hrc_bridge.controller.cli` - ``hrc-bridge supportive-controller``.
"""
