"""The supportive planner: HTM -> supportive POMDP -> POMCP, baselines and offline evaluation.

The core (every module here except ``controller``) is a pure library: it imports nothing from
``hrc_bridge.transport``. The public API for the planner process is documented in
:mod:`hrc_bridge.planner.pomcp`.
"""
