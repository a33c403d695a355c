"""``hrc-bridge evaluate``: the command line of the offline evaluation (:mod:`hrc_bridge.evaluate.cli`).

The experiments themselves are library code in :mod:`hrc_bridge.planner.evaluation`; this room only
parses arguments and writes the results.
"""
