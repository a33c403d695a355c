"""A rospy-compatible client library over Eclipse Zenoh (facade: ``hrc_bridge.rospy``).

Modules, one job each: ``names`` (graph names, remapping), ``keys`` (wire key expressions),
``session`` (Zenoh config, rendezvous mesh, env vars), ``node`` (Node), ``topics`` (Publisher,
Subscriber, RawSubscriber), ``services`` (Service, ServiceProxy), ``params`` (parameter server
protocol), ``clock`` (ROS/sim time, Rate, Timer), ``rosout`` (logging), ``graph`` (introspection),
``core`` (``hrc-bridge core``), ``exceptions`` (rospy's).
"""
