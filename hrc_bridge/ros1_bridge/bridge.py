"""The bridge: one process, a ROS 1 node of its own (``node``, TCPROS) on one side, hrc_bridge's
transport on the other.

``Bridge.step()`` polls the ROS master (``getSystemState``, ``getTopicTypes``, ``getPid``) and the
hrc_bridge graph (liveliness watchers, so changes there wake the loop at once) and reconciles the
mirrors (``topics``, ``services``) with what it sees:

- a topic with a ROS publisher other than the bridge -> ``RosToZenoh``;
- a topic with an hrc_bridge publisher other than the bridge -> ``ZenohToRos``; also a topic only
  announced by zenoh-bridge-ros1 discovery beacons (a real zenoh-bridge-ros1 elsewhere), while
  its beacons keep coming;
- a ROS service not served by the bridge -> ``RosToZenohService`` (type and md5 by a TCPROS probe);
- an hrc_bridge (or beaconed) service not served by the bridge, and not served on ROS already (a
  ROS master allows one provider per name) -> ``ZenohToRosService``.

Both sides ignore the bridge's own endpoints (its ROS caller id and its hrc_bridge node name,
which are the same name), so nothing bridged one way comes back.

Failures it survives: the master going away (the mirrors stay, nothing is created or removed
until it is back) and restarting (a new pid, or back after being unreachable: the bridge
re-registers every publisher, subscriber and service of its node, which rospy itself never
does); a ROS node dying (the master still lists it, but its connection closes and the zenoh side
of that publisher is withdrawn; a replacement is mirrored anew); an hrc_bridge node dying (its
liveliness tokens vanish and its mirrors are closed); a ROS service dying or hanging mid-call
(the hrc_bridge client gets an error at once, or after ``--service-timeout``).
Parameters: the bridge serves the ROS master's parameter server to the hrc_bridge side
(``params``), so the joined graph has one parameter server, unless one already answers there
(``hrc-bridge core``): then the bridge says so and leaves parameters alone (``--no-params`` too).
The ROS nodes the master knows appear in hrc_bridge's node list (a liveliness token each).
Not bridged: parameter subscriptions (``subscribeParam``) and sim time settings.
"""

from __future__ import annotations

import os
import re
import sys
import threading
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any

import zenoh

from hrc_bridge.ros1_bridge.master import Master, MasterError, SystemState
from hrc_bridge.ros1_bridge.node import RosNode
from hrc_bridge.ros1_bridge.params import MasterParams
from hrc_bridge.ros1_bridge.services import RosToZenohService, ZenohToRosService
from hrc_bridge.ros1_bridge.tcpros import ServiceCallError, TcprosClient
from hrc_bridge.ros1_bridge.topics import RosToZenoh, ZenohToRos
from hrc_bridge.transport import graph, keys
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.params import ParamClient
from hrc_bridge.transport.session import ENV_NS, get_session

# rospy/roscpp give every node these; they make no sense on the other side
DEFAULT_SERVICE_DENY = r".*/(get_loggers|set_logger_level)"
# zenoh-bridge-ros1 declares a resource lost 3 beacons (3 s) after the last one
BEACON_LEASE = 3.0
BEACON_GRACE = 1.5


@dataclass
class BridgeConfig:
    """Options of ``hrc-bridge ros1-bridge`` (regexes match whole names, ``re.fullmatch``)."""

    name: str = "hrc_ros1_bridge"
    master_uri: str | None = None  # default: ROS_MASTER_URI
    bridge_ns: str | None = None  # default: HRC_BRIDGE_NS or '*'
    interval: float = 0.25
    allow: str = ".*"
    deny: str = ""
    allow_services: str = ".*"
    deny_services: str = DEFAULT_SERVICE_DENY
    to_zenoh: bool = True
    to_ros: bool = True
    service_timeout: float = 300.0
    master_timeout: float | None = None  # None: wait for the master as long as it takes
    queue_size: int | None = None  # ROS-side publisher queue; None publishes synchronously
    params: bool = True  # serve the master's parameters to the hrc_bridge side
    quiet: bool = False


def _matcher(allow: str, deny: str) -> Any:
    try:
        allow_re = re.compile(allow or ".*")
        deny_re = re.compile(deny) if deny else None
    except re.error as exc:
        raise ValueError(f"bad regular expression: {exc}") from exc
    return lambda name: bool(allow_re.fullmatch(name)) and not (deny_re and deny_re.fullmatch(name))


class Bridge:
    """A running bridge; ``start()``, then ``run(stop)`` or ``step()`` repeatedly, then ``close()``."""

    def __init__(self, config: BridgeConfig) -> None:
        self.config = config
        self.topic_ok = _matcher(config.allow, config.deny)
        self.service_ok = _matcher(config.allow_services, config.deny_services)
        self.master_uri = config.master_uri or os.environ.get("ROS_MASTER_URI", "")
        if not self.master_uri:
            raise ValueError("no ROS master: set ROS_MASTER_URI or pass --master")
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", config.name.strip("/")):
            raise ValueError(f"--name {config.name!r} is not a ROS base name (letters, digits, '_')")
        ns = config.bridge_ns
        if ns is not None and (not ns or any(c in ns for c in "/#?$")):
            raise ValueError(f"--bridge-ns {ns!r} must be one zenoh key chunk (no '/', '#', '?', '$')")
        self.service_timeout = config.service_timeout
        self.queue_size = config.queue_size
        self.ros: RosNode | None = None
        self.node: Any = None
        self.ros_name = "/" + config.name.strip("/")
        self.master = Master(self.master_uri, self.ros_name, timeout=2.0)
        self.tcpros: TcprosClient | None = None
        self.topics_r2z: dict[str, RosToZenoh] = {}
        self.topics_z2r: dict[str, ZenohToRos] = {}
        self.services_r2z: dict[str, RosToZenohService] = {}
        self.services_z2r: dict[str, ZenohToRosService] = {}
        self._hrc: dict[str, Counter] = {"pub": Counter(), "srv": Counter()}
        self._definitions: dict[tuple, str] = {}
        self._heard: dict[tuple[str, str, str, str], tuple[float, float]] = {}
        self._hrc_lock = threading.Lock()
        self._wake = threading.Event()
        self._watchers: list[Any] = []
        self._master_pid = 0
        self._master_down = False
        self._probe_retry: dict[tuple[str, str], float] = {}
        self.restarts = 0
        self.shutdown_requested = threading.Event()
        self.params: MasterParams | None = None
        self._md5_warned: set[tuple[str, str]] = set()
        self._ros_nodes: dict[str, Any] = {}  # ROS node name -> its hrc_bridge liveliness token

    # --- life cycle ----------------------------------------------------------------------------
    def log(self, text: str) -> None:
        if not self.config.quiet:
            print(f"[ros1-bridge] {text}", flush=True)

    def wait_for_master(self, stop: threading.Event | None = None) -> None:
        """Block until the master answers (``MasterError`` after ``master_timeout``)."""
        limit = self.config.master_timeout
        deadline = None if limit is None else time.monotonic() + limit
        said = False
        while True:
            try:
                self._master_pid = self.master.pid()
                return
            except MasterError as exc:
                if deadline is not None and time.monotonic() > deadline:
                    raise MasterError(f"no ROS master at {self.master_uri} "
                                      f"after {self.config.master_timeout:g} s") from exc
                if not said:
                    self.log(f"waiting for the ROS master at {self.master_uri}")
                    said = True
            if stop is not None and stop.wait(0.5):
                raise MasterError("stopped while waiting for the ROS master")
            if stop is None:
                time.sleep(0.5)

    def start(self, stop: threading.Event | None = None) -> None:
        """Join the ROS master (as a node of its own) and the hrc_bridge graph, start watching both."""
        os.environ["ROS_MASTER_URI"] = self.master_uri
        if self.config.bridge_ns is not None:
            os.environ[ENV_NS] = self.config.bridge_ns
        ns = os.environ.get("ROS_NAMESPACE", "").strip("/")
        self.ros_name = f"/{ns}/{self.config.name.strip('/')}" if ns else "/" + self.config.name.strip("/")
        self.master.caller_id = self.ros_name
        # the name is how both sides recognise the bridge's own traffic: it must be unique
        if self.ros_name in self._hrc_nodes(graph):
            raise ValueError(f"an hrc_bridge node named {self.ros_name} already runs "
                             "(another bridge? give each one its own --name)")
        self.wait_for_master(stop)
        if self.master.node_alive(self.ros_name):  # the master would shut the other one down
            raise ValueError(f"a ROS node named {self.ros_name} already runs "
                             "(another bridge? give each one its own --name)")
        self.tcpros = TcprosClient(self.ros_name)
        self.ros = RosNode(self.ros_name, self.master, log=self.log, on_shutdown=self._on_shutdown)
        base = self.ros_name.rsplit("/", 1)[-1]
        self.node = Node(base, namespace=self.ros_name[: -len(base)] or "/", disable_rosout=True,
                         disable_rostime=True)
        if self.node.name != self.ros_name:  # both sides must know the bridge by one name
            raise ValueError(f"node names differ: ROS {self.ros_name}, hrc_bridge {self.node.name}")
        if self.config.params:
            self._serve_params()
        if self.config.to_ros:
            self._watchers = [graph.watch(self._on_hrc, "pub", session=self.node.session),
                              graph.watch(self._on_hrc, "srv", session=self.node.session),
                              self.node.session.declare_subscriber(
                                  keys.DISCOVERY_ALL, self._on_beacon, allowed_origin=zenoh.Locality.REMOTE)]
        self.log(f"bridging ROS master {self.master_uri} <-> hrc_bridge as {self.ros_name} "
                 f"(bridge namespace {self.node.bridge_ns})")

    def _serve_params(self) -> None:
        """Serve the master's parameters unless the hrc_bridge side has a parameter server already."""
        if ParamClient(self.node.session, timeout=2.0).available():
            self.log("a parameter server already answers on the hrc_bridge side (hrc-bridge core?): "
                     "the ROS master's parameters are not served; stop it for one parameter server")
            return
        self.params = MasterParams(self.node.session, self.master, self.ros_name)
        self.log(f"serving the ROS master's parameters to hrc_bridge ({self.master_uri})")

    def _reconcile_ros_nodes(self, state: SystemState) -> None:
        """One hrc_bridge node token per ROS node the master lists (``hrc-bridge node list``)."""
        seen = {n for table in (state.publishers, state.subscribers, state.services)
                for nodes in table.values() for n in nodes if n != self.ros_name}
        for name in sorted(set(self._ros_nodes) - seen):
            try:
                self._ros_nodes.pop(name).undeclare()
            except Exception:  # session closing
                pass
        for name in sorted(seen - set(self._ros_nodes)):
            self._ros_nodes[name] = self.node.session.liveliness().declare_token(keys.node_token(name, 0))

    def _on_shutdown(self, reason: str) -> None:
        """The master (or ``rosnode kill``) asked the bridge's ROS node to stop."""
        self.log(reason)
        self.shutdown_requested.set()
        self._wake.set()

    @staticmethod
    def _hrc_nodes(graph: Any) -> list[str]:
        """The hrc_bridge nodes, once this process's session has met its peers (bounded: 2 s)."""
        info = get_session().info
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline and not (list(info.peers_zid()) or list(info.routers_zid())):
            time.sleep(0.05)
        return graph.nodes(timeout=3.0)

    def close(self) -> None:
        """Close every mirror, leave both graphs (unregistering from the master if it answers)."""
        for watcher in self._watchers:
            try:
                watcher.close() if hasattr(watcher, "close") else watcher.undeclare()
            except Exception:  # session already closed
                pass
        for table in (self.topics_z2r, self.topics_r2z, self.services_z2r, self.services_r2z):
            for mirror in table.values():
                mirror.close()
            table.clear()
        if self.params is not None:
            self.params.close()
        for token in self._ros_nodes.values():
            try:
                token.undeclare()
            except Exception:  # session already closed
                pass
        self._ros_nodes.clear()
        if self.ros is not None:
            self.ros.close()
        if self.node is not None:
            self.node.shutdown("ros1-bridge exit")

    def run(self, stop: threading.Event) -> None:
        """Poll and reconcile every ``interval`` seconds (sooner on hrc_bridge graph changes)."""
        while not stop.is_set() and not self.shutdown_requested.is_set():
            try:
                self.step()
            except Exception as exc:  # one bad topic or a transient failure must not end the bridge
                print(f"[ros1-bridge] error (continuing): {type(exc).__name__}: {exc}", file=sys.stderr)
            self._wake.wait(self.config.interval)
            self._wake.clear()

    # --- hrc_bridge graph ----------------------------------------------------------------------
    def _on_hrc(self, event: str, info: Any) -> None:
        kind = "srv" if not hasattr(info, "latched") else "pub"
        if info.node == self.node.name:
            return
        key = (info.name, info.node, info.type, info.md5sum, getattr(info, "latched", False))
        with self._hrc_lock:
            counter = self._hrc[kind]
            if event == "added":
                counter[key] += 1
                if kind == "pub" and info.definition:
                    self._definitions[(info.name, info.md5sum)] = info.definition
            elif counter[key] > 1:
                counter[key] -= 1
            else:
                counter.pop(key, None)
                # its last beacons must not make it look like a foreign resource for 3 s
                for heard in [k for k in self._heard if k[0] == kind and (k[1], k[3]) == (key[0], key[3])]:
                    del self._heard[heard]
        self._wake.set()

    def _on_beacon(self, sample: Any) -> None:
        """A zenoh-bridge-ros1 ALOHA beacon (zenoh thread): remember when each resource was heard."""
        parsed = keys.parse_discovery_key(str(sample.key_expr))
        if parsed is None or parsed[0] not in ("pub", "srv"):
            return
        kind, dk = parsed
        key = (kind, dk.name, dk.type, dk.md5sum)
        now = time.monotonic()
        with self._hrc_lock:
            first = self._heard.get(key, (now, now))[0]
            self._heard[key] = (first, now)

    def _hrc_snapshot(self, kind: str) -> list[tuple]:
        """``(name, node, type, md5, latched)`` of the other side's endpoints of ``kind``.

        hrc_bridge endpoints come from liveliness; resources known only from beacons (a real
        zenoh-bridge-ros1 announces its ROS graph that way, with no liveliness and no definition)
        are added with node ``''`` while heard in the last ``BEACON_LEASE`` seconds, once heard for
        ``BEACON_GRACE`` seconds (an hrc_bridge node beacons too, and its liveliness token may be
        reported a little later, after the watcher fetched its definition).
        """
        now = time.monotonic()
        with self._hrc_lock:
            entries = sorted(self._hrc[kind])
            known = {(e[0], e[3]) for e in entries}
            for key, (first, last) in list(self._heard.items()):
                if now - last > BEACON_LEASE:
                    del self._heard[key]
                elif key[0] == kind and now - first >= BEACON_GRACE and (key[1], key[3]) not in known:
                    entries.append((key[1], "", key[2], key[3], False))
        return entries

    # --- reconciliation ------------------------------------------------------------------------
    def step(self) -> SystemState | None:
        """One poll and reconciliation; ``None`` while the master is unreachable."""
        try:
            state = self.master.poll()
        except MasterError as exc:
            if not self._master_down:
                self._master_down = True
                self.log(f"ROS master lost ({exc}); mirrors kept, waiting for it")
            return None
        if self._master_down or (self._master_pid and state.pid != self._master_pid):
            self.log(f"ROS master is back (pid {state.pid}): re-registering the bridge")
            if not self._reregister():
                self._master_down = True
                return None
            self.restarts += 1
            try:
                state = self.master.poll()
            except MasterError:
                self._master_down = True
                return None
        self._master_down = False
        self._master_pid = state.pid
        self._reconcile_ros_nodes(state)
        if self.config.to_zenoh:
            self._reconcile_ros_topics(state)
            self._reconcile_ros_services(state)
        if self.config.to_ros:
            self._reconcile_hrc_topics(state)
            self._reconcile_hrc_services(state)
        return state

    def _reregister(self) -> bool:
        """Register every endpoint of the bridge's node with a (new) master; False if it fails."""
        assert self.ros is not None
        try:
            self.ros.reregister()
        except MasterError as exc:
            self.log(f"re-registration failed ({exc}); retrying")
            return False
        return True

    def _others(self, nodes: list[str]) -> list[str]:
        return [n for n in nodes if n != self.ros_name]

    def _reconcile_ros_topics(self, state: SystemState) -> None:
        want = {name for name, nodes in state.publishers.items()
                if self._others(nodes) and name in state.types and self.topic_ok(name)}
        for name in sorted(set(self.topics_r2z) - want):
            self.log(f"ROS -> zenoh: {name} gone")
            self.topics_r2z.pop(name).close()
        for name in sorted(want):
            mirror = self.topics_r2z.get(name)
            if mirror is not None and mirror.ros_type != state.types[name]:
                mirror.close()
                mirror = None
            if mirror is None:
                self.topics_r2z[name] = RosToZenoh(self, name, state.types[name])

    def _reconcile_ros_services(self, state: SystemState) -> None:
        tcpros = self.tcpros
        if tcpros is None:  # not started: no client to probe the services with
            return
        want = {name for name, nodes in state.services.items()
                if self._others(nodes) and self.service_ok(name)}
        for name in sorted(set(self.services_r2z) - want):
            self.log(f"ROS -> zenoh: service {name} gone")
            self.services_r2z.pop(name).close()
        for name in sorted(want):
            providers = tuple(state.services[name])
            mirror = self.services_r2z.get(name)
            if mirror is not None and mirror.providers == providers:
                continue  # same provider: a new port of a restarted node is found at call time
            try:
                uri = self.master.lookup_service(name)
            except MasterError:
                continue
            if mirror is not None and mirror.uri == uri:
                mirror.providers = providers
                continue
            if time.monotonic() < self._probe_retry.get((name, uri), 0.0):
                continue
            try:
                header = tcpros.probe(uri, name)
            except ServiceCallError:
                self._probe_retry[(name, uri)] = time.monotonic() + 2.0
                continue
            if mirror is not None:
                mirror.close()
                del self.services_r2z[name]
            type_name, md5 = header.get("type", ""), header.get("md5sum", "")
            if type_name and md5:
                self.services_r2z[name] = RosToZenohService(self, name, uri, type_name, md5, providers)

    def _reconcile_hrc_topics(self, state: SystemState) -> None:
        desired: dict[str, tuple[str, str, bool]] = {}
        for name, _node, type_name, md5, latched in self._hrc_snapshot("pub"):
            if not self.topic_ok(name) or type_name == "*":
                continue
            prev = desired.get(name)
            if prev is None:
                desired[name] = (type_name, md5, latched)
            elif prev[1] == md5 and latched:
                desired[name] = (type_name, md5, True)
            elif prev[1] != md5 and (name, md5) not in self._md5_warned:
                self._md5_warned.add((name, md5))  # what ROS does: refuse the second type, say so once
                print(f"[ros1-bridge] {name}: not bridging [{type_name}/{md5}] from [{_node}]: the ROS "
                      f"side carries [{prev[0]}/{prev[1]}]", file=sys.stderr)
        for name in sorted(self.topics_z2r):
            mirror = self.topics_z2r[name]
            want = desired.get(name)
            if want is None or want != (mirror.type, mirror.md5sum, mirror.latched):
                self.log(f"zenoh -> ROS: {name} gone")
                self.topics_z2r.pop(name).close()
        for name, (type_name, md5, latched) in sorted(desired.items()):
            if name in self.topics_z2r:
                continue
            with self._hrc_lock:
                definition = self._definitions.get((name, md5), "")
            try:
                self.topics_z2r[name] = ZenohToRos(self, name, type_name, md5, definition, latched)
            except Exception as exc:  # the master refuses (e.g. a name the bridge's node uses itself)
                self.log(f"zenoh -> ROS: cannot mirror {name}: {exc}")

    def _reconcile_hrc_services(self, state: SystemState) -> None:
        desired: dict[str, tuple[str, str]] = {}
        for name, _node, type_name, md5, _ in self._hrc_snapshot("srv"):
            if not self.service_ok(name) or self._others(state.services.get(name, [])):
                continue
            desired.setdefault(name, (type_name, md5))
        for name in sorted(self.services_z2r):
            mirror = self.services_z2r[name]
            if desired.get(name) != (mirror.type, mirror.md5sum):
                self.log(f"zenoh -> ROS: service {name} gone")
                self.services_z2r.pop(name).close()
        for name, (type_name, md5) in sorted(desired.items()):
            if name not in self.services_z2r:
                try:
                    self.services_z2r[name] = ZenohToRosService(self, name, type_name, md5)
                except Exception as exc:  # the master refuses the name
                    print(f"[ros1-bridge] zenoh -> ROS: cannot serve {name}: {exc}", file=sys.stderr)
