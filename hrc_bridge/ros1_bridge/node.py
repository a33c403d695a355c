"""The bridge's own ROS 1 node: slave XML-RPC API, one TCPROS server, raw topics and services.

The bridge does not run rospy: it is a ROS 1 node by protocol, so message bodies cross as the
bytes they are, with no per-message Python objects of rospy in between.

- Slave API (XML-RPC, the ROS master and other nodes call it): ``requestTopic`` (TCPROS only),
  ``publisherUpdate``, ``paramUpdate``, ``getPid``, ``getBusInfo``, ``getBusStats``,
  ``getPublications``, ``getSubscriptions``, ``getMasterUri``, ``shutdown``.
- TCPROS server (one port): a subscriber's header names ``topic`` -> a publisher connection (the
  reply header carries type, md5sum, full definition and latching; a latched publication sends
  its last message at once); a header naming ``service`` -> a service connection (``probe=1`` is
  answered with the header only; otherwise length-prefixed requests until the client closes).
- Subscriptions: for each publisher URI the master lists, ``requestTopic`` then a TCPROS
  connection that reads frames in large chunks and hands each body over as ``bytes``.

Publishing is synchronous by default: ``RawPublication.publish`` writes the frame to every
connection from the caller's thread (a subscriber that stops reading blocks it; a broken one is
dropped); with a ``queue_size`` a writer thread does, as in rospy's queued mode.
Every server listens on ``ROS_IP`` / ``ROS_HOSTNAME`` (default 127.0.0.1).
"""

from __future__ import annotations

import os
import socket
import socketserver
import struct
import sys
import threading
import time
import xmlrpc.client
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any
from xmlrpc.server import SimpleXMLRPCRequestHandler, SimpleXMLRPCServer

from hrc_bridge.ros1_bridge.master import Master, MasterError
from hrc_bridge.ros1_bridge.tcpros import TcprosError, read_header, recv_exact, write_header

_LEN = struct.Struct("<I")
_OK_LEN = struct.Struct("<BI")
# largest frame accepted from a ROS publisher (rospy/roscpp have no limit; this only stops garbage)
MAX_FRAME = 1 << 30


def ros_host() -> str:
    """The address this node's servers listen on and advertise (``ROS_IP``, ``ROS_HOSTNAME``, loopback)."""
    return os.environ.get("ROS_IP") or os.environ.get("ROS_HOSTNAME") or "127.0.0.1"


class _Handler(SimpleXMLRPCRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:
        pass


class _XmlRpcServer(socketserver.ThreadingMixIn, SimpleXMLRPCServer):
    daemon_threads = True
    allow_reuse_address = True


@dataclass
class PublisherConnection:
    """One ROS subscriber connected to a publication (its connection header, its socket)."""

    sock: socket.socket
    callerid: str
    id: int
    lock: threading.Lock = field(default_factory=threading.Lock)


class RawPublication:
    """A topic this node publishes: bodies written as they are to every connected subscriber."""

    def __init__(self, node: RosNode, topic: str, type_name: str, md5sum: str, definition: str,
                 latched: bool, queue_size: int | None = None) -> None:
        self.node = node
        self.topic = topic
        self.type = type_name
        self.md5sum = md5sum
        self.definition = definition
        self.latched = latched
        self.connections: list[PublisherConnection] = []
        self._last: bytes | None = None
        self._lock = threading.Lock()
        self.closed = False
        self._queue: deque[bytes] | None = None
        if queue_size:  # rospy's queued mode: a writer thread, the oldest message dropped when full
            self._queue = deque(maxlen=queue_size)
            self._ready = threading.Condition()
            threading.Thread(target=self._writer, name=f"tcpros-pub{topic}", daemon=True).start()

    def _writer(self) -> None:
        queue = self._queue
        assert queue is not None  # started only in queued mode
        while True:
            with self._ready:
                while not queue and not self.closed:
                    self._ready.wait()
                if self.closed:
                    return
                data = queue.popleft()
            self._write(data)

    def header(self) -> dict[str, str]:
        return {"callerid": self.node.name, "topic": self.topic, "type": self.type, "md5sum": self.md5sum,
                "message_definition": self.definition, "latching": "1" if self.latched else "0"}

    def publish(self, data: bytes) -> None:
        """Write one body to every subscriber, or queue it for the writer thread (queued mode)."""
        queue = self._queue
        if queue is None:
            self._write(data)
            return
        with self._ready:
            queue.append(data)
            self._ready.notify()

    def _write(self, data: bytes) -> None:
        """Write one body to every subscriber (a broken connection is closed and dropped)."""
        frame = _LEN.pack(len(data)) + data if len(data) < 65536 else None
        with self._lock:
            if self.latched:
                self._last = data
            conns = self.connections
        for conn in conns:
            try:
                if frame is not None:
                    conn.sock.sendall(frame)
                else:  # an image: no copy into a joined frame
                    conn.sock.sendall(_LEN.pack(len(data)))
                    conn.sock.sendall(data)
            except OSError:
                self.drop(conn)

    def has_connections(self) -> bool:
        return bool(self.connections)

    def add(self, conn: PublisherConnection) -> None:
        with self._lock:
            last = self._last
            self.connections = [*self.connections, conn]
            if last is not None:  # a latched message reaches the new subscriber before any newer one
                conn.sock.sendall(_LEN.pack(len(last)) + last)

    def drop(self, conn: PublisherConnection) -> None:
        with self._lock:
            self.connections = [c for c in self.connections if c is not conn]
        _close(conn.sock)

    def close(self) -> None:
        self.closed = True
        if self._queue is not None:
            with self._ready:
                self._ready.notify()
        with self._lock:
            conns, self.connections = self.connections, []
        for conn in conns:
            _close(conn.sock)


class RawSubscription:
    """A topic this node subscribes to: one TCPROS connection per ROS publisher, bodies as bytes.

    ``on_connect(header)`` runs when a connection is up (before its first message) and returns
    the ``deliver(data)`` callable of that connection; ``on_disconnect(header)`` when it closed.
    """

    def __init__(self, node: RosNode, topic: str, type_name: str,
                 on_connect: Callable[[dict[str, str]], Callable[[bytes | bytearray], Any] | None],
                 on_disconnect: Callable[[dict[str, str]], Any]) -> None:
        self.node = node
        self.topic = topic
        self.type = type_name
        self.on_connect = on_connect
        self.on_disconnect = on_disconnect
        self._links: dict[str, socket.socket | None] = {}  # publisher URI -> its socket once connected
        self.headers: dict[str, dict[str, str]] = {}
        self._lock = threading.Lock()
        self.closed = False

    def update(self, uris: list[str]) -> None:
        """The master's list of publishers: connect to new ones, close those no longer listed."""
        wanted = {u for u in uris if u != self.node.uri}
        with self._lock:
            if self.closed:
                return
            gone = [u for u in self._links if u not in wanted]
            socks = [self._links.pop(u) for u in gone]
            new = [u for u in sorted(wanted) if u not in self._links]
            for uri in new:
                self._links[uri] = None
        for sock in socks:
            if sock is not None:
                _close(sock)
        for uri in new:
            threading.Thread(target=self._run, args=(uri,), name=f"tcpros-sub{self.topic}",
                             daemon=True).start()

    def _connect(self, uri: str) -> tuple[socket.socket, dict[str, str]]:
        proxy = xmlrpc.client.ServerProxy(uri, transport=self.node.master.transport())
        reply: Any = proxy.requestTopic(self.node.name, self.topic, [["TCPROS"]])  # [code, text, protocol]
        code, msg, proto = reply
        if code != 1 or not proto or proto[0] != "TCPROS":
            raise TcprosError(f"publisher {uri} refused {self.topic}: {msg}")
        sock = socket.create_connection((proto[1], int(proto[2])), timeout=5.0)
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            write_header(sock, {"topic": self.topic, "md5sum": "*", "callerid": self.node.name,
                                "type": self.type, "tcp_nodelay": "1"})
            header = read_header(sock)
            if "error" in header:
                raise TcprosError(f"publisher {uri} on {self.topic}: {header['error']}")
            sock.settimeout(None)
        except BaseException:
            _close(sock)
            raise
        return sock, header

    def _run(self, uri: str) -> None:
        sock = None
        for attempt in range(5):  # a node just starting may not answer yet
            with self._lock:
                if self.closed or uri not in self._links:
                    return
            try:
                sock, header = self._connect(uri)
                break
            except (OSError, TcprosError, xmlrpc.client.Error) as exc:
                err = exc
                time.sleep(0.2 * (attempt + 1))
        else:
            self.node.log(f"{self.topic}: cannot connect to publisher {uri}: {err}")
            return
        with self._lock:
            if self.closed or uri not in self._links:
                _close(sock)
                return
            self._links[uri] = sock
            self.headers[uri] = header
        deliver = self.on_connect(header)
        try:
            if deliver is not None:
                read_frames(sock, deliver)
        except Exception as exc:  # the zenoh side refused (session closing) or a garbage frame
            if not self.closed:
                self.node.log(f"{self.topic}: connection to {uri} ended: {type(exc).__name__}: {exc}")
        finally:
            with self._lock:
                if self._links.get(uri) is sock:  # forgotten: a new publisherUpdate reconnects
                    del self._links[uri]
                self.headers.pop(uri, None)
            _close(sock)
            self.on_disconnect(header)

    def close(self) -> None:
        with self._lock:
            self.closed = True
            socks = [s for s in self._links.values() if s is not None]
            self._links.clear()
        for sock in socks:
            _close(sock)


def read_frames(sock: socket.socket, deliver: Callable[[bytes | bytearray], Any]) -> None:
    """Read length-prefixed frames until the peer closes; ``deliver(body)`` each, in order.

    A body is ``bytes``, or the ``bytearray`` it was read into when the frame outgrew the buffer
    (not copied again).
    """
    buf = bytearray(1 << 18)
    view = memoryview(buf)
    start = end = 0
    unpack_from = _LEN.unpack_from
    recv_into = sock.recv_into
    while True:
        while end - start >= 4:
            (n,) = unpack_from(buf, start)
            if end - start - 4 < n:
                break
            deliver(bytes(view[start + 4:start + 4 + n]))
            start += 4 + n
        if start == end:
            start = end = 0
        need = 4 if end - start < 4 else 4 + unpack_from(buf, start)[0]
        if need > MAX_FRAME:
            raise TcprosError(f"frame of {need} bytes")
        if need >= (1 << 16) and end - start >= 4:  # a large body: read it straight into its own buffer
            body = bytearray(need - 4)
            have = end - start - 4
            body[:have] = view[start + 4:end]
            bview = memoryview(body)
            while have < len(body):
                got = recv_into(bview[have:])
                if not got:
                    return
                have += got
            start = end = 0
            deliver(body)
            continue
        if start + need > len(buf):
            view[0:end - start] = view[start:end]
            end -= start
            start = 0
        try:
            got = recv_into(view[end:])
        except OSError:
            return
        if not got:
            return
        end += got


class RawService:
    """A service this node serves: ``handler(request) -> (ok, body)`` per call, on the connection's thread."""

    def __init__(self, node: RosNode, name: str, type_name: str, md5sum: str,
                 handler: Callable[[bytes], tuple[bool, bytes]]) -> None:
        self.node = node
        self.name = name
        self.type = type_name
        self.md5sum = md5sum
        self.handler = handler

    def header(self) -> dict[str, str]:
        return {"callerid": self.node.name, "service": self.name, "type": self.type, "md5sum": self.md5sum,
                "request_type": self.type + "Request", "response_type": self.type + "Response"}

    def serve(self, sock: socket.socket, header: dict[str, str]) -> None:
        if header.get("md5sum", "*") not in ("*", self.md5sum):
            write_header(sock, {"error": f"request from [{header.get('callerid', '')}]: md5sums do not "
                                f"match: [{header.get('md5sum')}] vs. [{self.md5sum}]"})
            return
        write_header(sock, self.header())
        if header.get("probe") == "1":
            return
        sock.settimeout(None)
        while True:
            try:
                (n,) = _LEN.unpack(recv_exact(sock, 4))
                request = recv_exact(sock, n)
            except (OSError, TcprosError):
                return
            try:
                ok, body = self.handler(request)
            except Exception as exc:  # the handler's own failure is the caller's error text
                ok, body = False, f"error processing request: {exc}".encode()
            sock.sendall(_OK_LEN.pack(1 if ok else 0, len(body)) + body)


class RosNode:
    """A ROS 1 node by protocol (see the module doc): ``advertise``, ``subscribe``, ``serve``, ``close``."""

    def __init__(self, name: str, master: Master, log: Callable[[str], None] | None = None,
                 on_shutdown: Callable[[str], None] | None = None,
                 on_param_update: Callable[[str, Any], None] | None = None) -> None:
        self.name = name
        self.master = master
        self.log = log or (lambda text: None)
        self.on_shutdown = on_shutdown
        self.on_param_update = on_param_update
        self.host = ros_host()
        self.publications: dict[str, RawPublication] = {}
        self.subscriptions: dict[str, RawSubscription] = {}
        self.services: dict[str, RawService] = {}
        self._conn_ids = 0
        self._lock = threading.Lock()
        self._tcp = socket.create_server((self.host, 0), backlog=128)
        self.tcp_port = self._tcp.getsockname()[1]
        self._xmlrpc = _XmlRpcServer((self.host, 0), requestHandler=_Handler, logRequests=False,
                                     allow_none=True)
        self._xmlrpc.register_instance(_SlaveApi(self))
        self.uri = f"http://{self.host}:{self._xmlrpc.server_address[1]}/"
        self.service_uri = f"rosrpc://{self.host}:{self.tcp_port}"
        self._threads = [threading.Thread(target=self._xmlrpc.serve_forever, name="ros1-slave", daemon=True),
                         threading.Thread(target=self._accept, name="ros1-tcpros", daemon=True)]
        for thread in self._threads:
            thread.start()

    # --- endpoints -----------------------------------------------------------------------------
    def advertise(self, topic: str, type_name: str, md5sum: str, definition: str, latched: bool,
                  queue_size: int | None = None) -> RawPublication:
        """Publish ``topic`` (registered with the master; ``MasterError`` if it refuses).

        ``queue_size`` None or 0 writes from the publishing thread; N queues up to N messages for
        a writer thread (the oldest dropped when full), as a queued rospy publisher does.
        """
        pub = RawPublication(self, topic, type_name, md5sum, definition, latched, queue_size)
        with self._lock:
            self.publications[topic] = pub
        self.master.call("registerPublisher", topic, type_name, self.uri)
        return pub

    def unadvertise(self, pub: RawPublication) -> None:
        with self._lock:
            if self.publications.get(pub.topic) is pub:
                del self.publications[pub.topic]
        pub.close()
        try:
            self.master.call("unregisterPublisher", pub.topic, self.uri)
        except MasterError:
            pass

    def subscribe(self, topic: str, type_name: str,
                  on_connect: Callable[[dict[str, str]], Callable[[bytes | bytearray], Any] | None],
                  on_disconnect: Callable[[dict[str, str]], Any]) -> RawSubscription:
        """Subscribe to ``topic``: registered with the master, connected to each publisher it lists."""
        sub = RawSubscription(self, topic, type_name, on_connect, on_disconnect)
        with self._lock:
            self.subscriptions[topic] = sub
        uris = self.master.call("registerSubscriber", topic, type_name, self.uri)
        sub.update(list(uris))
        return sub

    def unsubscribe(self, sub: RawSubscription) -> None:
        with self._lock:
            if self.subscriptions.get(sub.topic) is sub:
                del self.subscriptions[sub.topic]
        sub.close()
        try:
            self.master.call("unregisterSubscriber", sub.topic, self.uri)
        except MasterError:
            pass

    def serve(self, name: str, type_name: str, md5sum: str,
              handler: Callable[[bytes], tuple[bool, bytes]]) -> RawService:
        """Offer service ``name`` (registered with the master; ``MasterError`` if it refuses)."""
        srv = RawService(self, name, type_name, md5sum, handler)
        with self._lock:
            self.services[name] = srv
        self.master.call("registerService", name, self.service_uri, self.uri)
        return srv

    def unserve(self, srv: RawService) -> None:
        with self._lock:
            if self.services.get(srv.name) is srv:
                del self.services[srv.name]
        try:
            self.master.call("unregisterService", srv.name, self.service_uri)
        except MasterError:
            pass

    def reregister(self) -> None:
        """Register every endpoint again (a restarted master knows none); ``MasterError`` if it fails."""
        with self._lock:
            pubs, subs, srvs = (list(self.publications.values()), list(self.subscriptions.values()),
                                list(self.services.values()))
        for pub in pubs:
            self.master.call("registerPublisher", pub.topic, pub.type, self.uri)
        for sub in subs:
            sub.update(list(self.master.call("registerSubscriber", sub.topic, sub.type, self.uri)))
        for srv in srvs:
            self.master.call("registerService", srv.name, self.service_uri, self.uri)

    def close(self) -> None:
        """Unregister everything (bounded: the master may be gone) and stop the servers."""
        for sub in list(self.subscriptions.values()):
            self.unsubscribe(sub)
        for pub in list(self.publications.values()):
            self.unadvertise(pub)
        for srv in list(self.services.values()):
            self.unserve(srv)
        self._xmlrpc.shutdown()
        self._xmlrpc.server_close()
        _close(self._tcp)

    # --- TCPROS server -------------------------------------------------------------------------
    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self._tcp.accept()
            except OSError:
                return
            threading.Thread(target=self._inbound, args=(sock,), name="tcpros-in", daemon=True).start()

    def _inbound(self, sock: socket.socket) -> None:
        try:
            sock.settimeout(10.0)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            header = read_header(sock)
            if "service" in header:
                srv = self.services.get(header["service"])
                if srv is None:
                    write_header(sock, {"error": f"no service [{header['service']}] here"})
                else:
                    srv.serve(sock, header)
                _close(sock)
                return
            pub = self.publications.get(header.get("topic", ""))
            if pub is None:
                write_header(sock, {"error": f"no topic [{header.get('topic', '')}] published here"})
                _close(sock)
                return
            if header.get("md5sum", "*") not in ("*", pub.md5sum):
                write_header(sock, {"error": f"md5sums do not match for [{pub.topic}]: "
                                    f"[{header.get('md5sum')}] vs. [{pub.md5sum}]"})
                _close(sock)
                return
            write_header(sock, pub.header())
            sock.settimeout(None)
            with self._lock:
                self._conn_ids += 1
                conn = PublisherConnection(sock, header.get("callerid", ""), self._conn_ids)
            pub.add(conn)
        except (OSError, TcprosError) as exc:
            print(f"[ros1-bridge] inbound TCPROS connection: {exc}", file=sys.stderr)
            _close(sock)
            return
        # a subscriber sends nothing after its header: a read returning means it has gone
        try:
            while sock.recv(65536):
                pass
        except OSError:
            pass
        pub.drop(conn)

    def bus_info(self) -> list[list[Any]]:
        info: list[list[Any]] = []
        for pub in list(self.publications.values()):
            for conn in pub.connections:
                info.append([conn.id, conn.callerid, "o", "TCPROS", pub.topic, True])
        for sub in list(self.subscriptions.values()):
            for uri in list(sub.headers):
                info.append([0, uri, "i", "TCPROS", sub.topic, True])
        return info


class _SlaveApi:
    """The XML-RPC slave API of ``RosNode`` (each method returns ``[code, status, value]``)."""

    def __init__(self, node: RosNode) -> None:
        self._node = node

    def getBusStats(self, caller_id: str) -> list:
        return [1, "", [[], [], []]]

    def getBusInfo(self, caller_id: str) -> list:
        return [1, "", self._node.bus_info()]

    def getMasterUri(self, caller_id: str) -> list:
        return [1, "", self._node.master.uri]

    def shutdown(self, caller_id: str, msg: str = "") -> list:
        if self._node.on_shutdown is not None:
            self._node.on_shutdown(f"shutdown request from {caller_id}: {msg}")
        return [1, "shutdown", 0]

    def getPid(self, caller_id: str) -> list:
        return [1, "", os.getpid()]

    def getSubscriptions(self, caller_id: str) -> list:
        return [1, "", [[s.topic, s.type] for s in list(self._node.subscriptions.values())]]

    def getPublications(self, caller_id: str) -> list:
        return [1, "", [[p.topic, p.type] for p in list(self._node.publications.values())]]

    def paramUpdate(self, caller_id: str, key: str, value: Any) -> list:
        if self._node.on_param_update is not None:
            self._node.on_param_update(key, value)
        return [1, "", 0]

    def publisherUpdate(self, caller_id: str, topic: str, publishers: list) -> list:
        sub = self._node.subscriptions.get(topic)
        if sub is not None:
            sub.update(list(publishers))
        return [1, "", 0]

    def requestTopic(self, caller_id: str, topic: str, protocols: list) -> list:
        if topic not in self._node.publications:
            return [-1, f"not a publisher of [{topic}]", []]
        if not any(p and p[0] == "TCPROS" for p in protocols):
            return [0, "no supported protocol (TCPROS only)", []]
        return [1, "ready on TCPROS", ["TCPROS", self._node.host, self._node.tcp_port]]


def _close(sock: socket.socket) -> None:
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    try:
        sock.close()
    except OSError:
        pass
