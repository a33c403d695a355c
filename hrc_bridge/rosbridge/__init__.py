"""A rosbridge v2 server on hrc_bridge: roslibjs, roslibpy, Foxglove and web pages reach the graph.

Modules, one job each: ``conversion`` (messages to and from rosbridge's JSON values), ``encoding``
(outgoing frames: JSON, png, cbor, cbor-raw, fragments), ``bridge`` (the graph side shared by the
clients: publishers, subscriptions, service proxies), ``protocol`` (one client's ops and status
messages), ``rosapi`` (the rosapi services), ``server`` (websockets, HTTP, ``hrc-bridge rosbridge``),
``view`` (the live session view served on the same port).
"""
