"""Test support shipped with the package (so every room's tests and downstream users can use it).

``hrc_bridge.testing.graph``: the ``ros_graph`` pytest fixture, an isolated live graph per test.
"""
