"""A rospy-compatible client library over Eclipse Zenoh (facade: ``hrc_bridge.rospy``).

Modules, one job each, from the bottom up (each imports only modules listed before it; the test
``tests/transport/test_transport_layers.py`` keeps it so):

- ``exceptions`` (rospy's), ``names`` (graph names, remapping), ``keys`` (wire key expressions),
  ``session`` (Zenoh config, rendezvous mesh, env vars), ``direct`` (same-host service sockets),
  ``params`` (parameter server protocol), ``graph`` (introspection);
- ``registration`` (the process's default and implicit nodes, the lookup endpoints use);
- ``endpoint`` (the lifecycle every endpoint shares), ``topics`` (Publisher, Subscriber,
  RawSubscriber), ``services`` (Service, ServiceProxy);
- ``clock`` (ROS/sim time, Rate, Timer), ``rosout`` (logging);
- ``node`` (Node: endpoints, parameters, clock and logger), ``init`` (the default node of
  ``init_node``; installs the implicit node's factory in ``registration``), ``core``
  (``hrc-bridge core``).

Importing the package imports ``init``, so the registry can always make the implicit node.
"""

from hrc_bridge.transport import init as init
