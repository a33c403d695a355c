"""The supportive planner: HTM -> supportive POMDP -> POMCP, baselines and offline evaluation.

A pure library: nothing here imports the transport, bags, sessions, the robot or vision. The front
end a session drives (the controller node, ``regress``) is :mod:`hrc_bridge.planner.driver`; the
planner record (what rebuilds a planner) is :mod:`hrc_bridge.planner.record`.
"""
