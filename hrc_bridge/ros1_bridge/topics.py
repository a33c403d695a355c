"""Topic mirrors: a ROS 1 publication on zenoh, and an hrc_bridge publication on ROS 1.

Bytes cross unchanged in both directions (the bridge's own TCPROS node on the ROS side, raw
publishers and ``RawSubscriber`` on the hrc_bridge side): nothing is deserialized, so types the
bridge does not know cross too. The type, md5, full definition and latching travel with them:

- ROS -> zenoh: the ROS publisher's connection header (``type``, ``md5sum``,
  ``message_definition``, ``latching``) becomes the hrc_bridge publisher's class and latch flag,
  so ``hrc-bridge bag record`` writes the definition the ROS node sent. One hrc_bridge publisher
  per (md5, latching) connected, declared as soon as a connection is up (before its first
  message) and withdrawn when the last such connection closes (a dead ROS node stays listed on
  the master, but its connection closes; its latched message goes with it).
- zenoh -> ROS: the hrc_bridge publication's type, md5, definition and latching (from its
  liveliness token and metadata) become the TCPROS header the bridge's node answers ROS
  subscribers with, so ``rosbag record`` on the ROS side writes them as from a ROS node.

No loop: every message carries its sender (the ROS ``callerid``, the zenoh attachment); a mirror
drops what the bridge itself sent.
"""

from __future__ import annotations

import sys
import threading
from collections import Counter
from typing import Any

import zenoh
import zenoh.ext as zx

from hrc_bridge import msg as _msg
from hrc_bridge.transport import keys
from hrc_bridge.transport.topics import Publisher, callerid_of


def known_definition(type_name: str, md5sum: str) -> str:
    """Our bundled definition of ``type_name`` if its md5 is ``md5sum``, else ``''``."""
    try:
        if _msg.md5sum(type_name) == md5sum:
            return _msg.full_text(type_name)
    except Exception:  # an unknown type: the definition stays whatever the publisher sent
        pass
    return ""


class RosToZenoh:
    """ROS publishers of ``name`` -> hrc_bridge subscribers (a raw TCPROS subscription)."""

    def __init__(self, ctx: Any, name: str, ros_type: str) -> None:
        self.ctx = ctx
        self.name = name
        self.ros_type = ros_type
        self._pubs: dict[tuple[str, bool], Publisher] = {}
        self._links: Counter[tuple[str, bool]] = Counter()
        self._lock = threading.Lock()
        self._closed = False
        self._sub = ctx.ros.subscribe(name, ros_type, self._on_connect, self._on_disconnect)

    @staticmethod
    def _key(header: dict[str, str]) -> tuple[str, bool]:
        return header.get("md5sum", "*"), header.get("latching", "0") == "1"

    def _on_connect(self, header: dict[str, str]) -> Any:
        """A ROS publisher's connection is up: its hrc_bridge publisher's ``publish_bytes``."""
        if header.get("callerid") == self.ctx.ros_name:
            return None
        key = self._key(header)
        with self._lock:
            if self._closed:
                return None
            pub = self._pubs.get(key)
            if pub is None:
                type_name = header.get("type") or self.ros_type
                definition = header.get("message_definition") or known_definition(type_name, key[0])
                data_class = _msg.any_msg_class(type_name, key[0], definition)
                pub = Publisher(self.name, data_class, latch=key[1], node=self.ctx.node)
                self._pubs[key] = pub
                self.ctx.log(f"ROS -> zenoh: {self.name} [{type_name}]{' latched' if key[1] else ''}")
            self._links[key] += 1
        return pub.publish_bytes

    def _on_disconnect(self, header: dict[str, str]) -> None:
        if header.get("callerid") == self.ctx.ros_name:
            return
        key = self._key(header)
        with self._lock:
            self._links[key] -= 1
            if self._links[key] > 0 or self._closed:
                return
            del self._links[key]
            pub = self._pubs.pop(key, None)
        if pub is not None:
            self.ctx.log(f"ROS -> zenoh: {self.name} [{pub.type}]: no ROS publisher connected")
            pub.unregister()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            pubs, self._pubs = list(self._pubs.values()), {}
        self.ctx.ros.unsubscribe(self._sub)
        for pub in pubs:
            pub.unregister()


class ZenohToRos:
    """hrc_bridge publishers of ``name`` -> ROS subscribers (a raw publication of the bridge's node).

    The zenoh side is a subscription of its own on the publication's exact key (type and md5),
    with history for late joining (a latched publisher's cache answers at once) and a thread that
    moves each sample's bytes to the TCPROS connections: no per-message connection info is built.
    Samples the bridge itself published (its ``callerid`` in the encoding) are skipped.
    """

    def __init__(self, ctx: Any, name: str, type_name: str, md5sum: str, definition: str,
                 latched: bool) -> None:
        self.ctx = ctx
        self.name = name
        self.type = type_name
        self.md5sum = md5sum
        self.latched = latched
        self.definition = definition or known_definition(type_name, md5sum)
        self._closed = False
        self._pub = ctx.ros.advertise(name, type_name, md5sum, self.definition, latched,
                                      queue_size=ctx.queue_size)
        node = ctx.node
        self._sub = zx.declare_advanced_subscriber(
            node.session, keys.data_key(type_name, md5sum, name, "*"), zenoh.handlers.FifoChannel(1 << 16),
            history=zx.HistoryConfig(detect_late_publishers=True))
        self._uid = node.register("sub", name, type_name, md5sum, "")
        threading.Thread(target=self._run, name=f"ros1-bridge-z2r{name}", daemon=True).start()
        ctx.log(f"zenoh -> ROS: {name} [{type_name}]{' latched' if latched else ''}")

    def _run(self) -> None:
        publish = self._pub.publish
        own = self.ctx.ros_name
        last_enc: Any = None
        skip = False
        try:
            for sample in self._sub:
                enc = sample.encoding
                if enc != last_enc:  # a publisher's samples share one encoding (its callerid)
                    last_enc, skip = enc, callerid_of(enc) == own
                if not skip:
                    publish(sample.payload.to_bytes())
        except Exception as exc:  # the session closing under the loop
            if not self._closed:
                print(f"[ros1-bridge] {self.name}: zenoh -> ROS ended: {exc}", file=sys.stderr)

    def close(self) -> None:
        self._closed = True
        self.ctx.node.unregister(self._uid)
        try:
            self._sub.undeclare()
        except Exception:  # session already closed
            pass
        self.ctx.ros.unadvertise(self._pub)
