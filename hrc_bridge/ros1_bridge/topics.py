"""Topic mirrors: a ROS 1 publication on zenoh, and an hrc_bridge publication on ROS 1.

Bytes cross unchanged in both directions (rospy ``AnyMsg`` on the ROS side, raw publishers and
``RawSubscriber`` on the hrc_bridge side): nothing is deserialized, so types the bridge does not
know cross too. The type, md5, full definition and latching travel with them:

- ROS -> zenoh: the ROS publisher's connection header (``type``, ``md5sum``,
  ``message_definition``, ``latching``) becomes the hrc_bridge publisher's class and latch flag,
  so ``hrc-bridge bag record`` writes the definition the ROS node sent. One hrc_bridge publisher
  per (md5, latching) seen, so a latched and a plain ROS publisher on one topic both keep theirs.
- zenoh -> ROS: the hrc_bridge publication's type, md5, definition and latching (from its
  liveliness token and metadata) become a raw class of a ``rospy.Publisher``, so ``rosbag record``
  on the ROS side writes them as a ROS node would.

No loop: every message carries its sender (the ROS ``callerid``, the zenoh attachment); a mirror
drops what the bridge itself sent.
"""

from __future__ import annotations

import sys
import threading
import warnings
from typing import Any

from hrc_bridge import msg as _msg
from hrc_bridge.transport.topics import ConnectionInfo, Publisher, RawSubscriber


def raw_message_class(rospy: Any, type_name: str, md5sum: str, definition: str) -> type:
    """A rospy ``AnyMsg`` subclass fixed to one type: rospy publishes its ``_buff`` as is."""
    name = "Raw_" + "".join(c if c.isalnum() else "_" for c in type_name)
    return type(name, (rospy.AnyMsg,), {"__slots__": (), "_type": type_name, "_md5sum": md5sum,
                                        "_full_text": definition})


def known_definition(type_name: str, md5sum: str) -> str:
    """Our bundled definition of ``type_name`` if its md5 is ``md5sum``, else ``''``."""
    try:
        if _msg.md5sum(type_name) == md5sum:
            return _msg.full_text(type_name)
    except Exception:  # an unknown type: the definition stays whatever the publisher sent
        pass
    return ""


class RosToZenoh:
    """ROS publishers of ``name`` -> hrc_bridge subscribers (an ``AnyMsg`` rospy subscription)."""

    def __init__(self, ctx: Any, name: str, ros_type: str) -> None:
        self.ctx = ctx
        self.name = name
        self.ros_type = ros_type
        self._pubs: dict[tuple[str, bool], Publisher] = {}
        self._absent: set[tuple[str, bool]] = set()
        self._lock = threading.Lock()
        self._closed = False
        self.forwarded = 0
        self._sub = ctx.rospy.Subscriber(name, ctx.rospy.AnyMsg, self._on_message)

    def _publisher(self, header: dict[str, str]) -> Publisher | None:
        if header.get("callerid") == self.ctx.ros_name:
            return None
        key = (header.get("md5sum", "*"), header.get("latching", "0") == "1")
        pub = self._pubs.get(key)
        if pub is None:
            with self._lock:
                pub = self._pubs.get(key)
                if pub is None and not self._closed:
                    type_name = header.get("type") or self.ros_type
                    definition = header.get("message_definition") or known_definition(type_name, key[0])
                    data_class = _msg.any_msg_class(type_name, key[0], definition)
                    pub = Publisher(self.name, data_class, latch=key[1], node=self.ctx.node)
                    self._pubs[key] = pub
                    self.ctx.log(f"ROS -> zenoh: {self.name} [{type_name}]{' latched' if key[1] else ''}")
        return pub

    def _on_message(self, message: Any) -> None:
        pub = self._publisher(message._connection_header)
        if pub is not None:
            try:
                pub.publish_bytes(message._buff)
                self.forwarded += 1
            except Exception as exc:  # a closing session at shutdown: report, keep the bridge
                if not self._closed:
                    print(f"[ros1-bridge] {self.name}: cannot forward to zenoh: {exc}", file=sys.stderr)

    def poll(self) -> None:
        """Follow the ROS connections: declare the zenoh side as soon as one is up (before its first
        message), withdraw it when the last ROS publisher of that kind is gone.

        A dead ROS node stays listed on the master (nothing tells it), but its connection closes;
        withdrawing the hrc_bridge publisher also drops its latched message, which a dead ROS
        publisher could no longer serve either.
        """
        live = set()
        for conn in list(getattr(self._sub.impl, "connections", ()) or ()):
            header = getattr(conn, "header", None)
            if header and "md5sum" in header and header.get("callerid") != self.ctx.ros_name:
                live.add((header["md5sum"], header.get("latching", "0") == "1"))
                self._publisher(header)
        with self._lock:
            absent = {key for key in self._pubs if key not in live}
            # two polls in a row, so a connection that is just being set up is not mistaken
            gone, self._absent = absent & self._absent, absent - self._absent
            pubs = [self._pubs.pop(key) for key in gone]
        for pub in pubs:
            self.ctx.log(f"ROS -> zenoh: {self.name} [{pub.type}]: no ROS publisher connected")
            pub.unregister()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            pubs, self._pubs = list(self._pubs.values()), {}
        try:
            self._sub.unregister()
        except Exception:  # rospy already shut down
            pass
        for pub in pubs:
            pub.unregister()


class ZenohToRos:
    """hrc_bridge publishers of ``name`` -> ROS subscribers (a raw ``rospy.Publisher``)."""

    def __init__(self, ctx: Any, name: str, type_name: str, md5sum: str, definition: str,
                 latched: bool) -> None:
        self.ctx = ctx
        self.name = name
        self.type = type_name
        self.md5sum = md5sum
        self.latched = latched
        self.definition = definition or known_definition(type_name, md5sum)
        self.forwarded = 0
        self._closed = False
        self._warned = False
        self._other_md5s: set[str] = set()
        self._cls = raw_message_class(ctx.rospy, type_name, md5sum, self.definition)
        with warnings.catch_warnings():  # rospy warns without queue_size: we publish synchronously
            warnings.simplefilter("ignore")
            self._pub = ctx.rospy.Publisher(name, self._cls, latch=latched, queue_size=ctx.queue_size)
        self._sub = RawSubscriber(name, self._on_data, node=ctx.node)
        ctx.log(f"zenoh -> ROS: {name} [{type_name}]{' latched' if latched else ''}")

    def _on_data(self, data: bytes, info: ConnectionInfo) -> None:
        if info.callerid == self.ctx.node.name or self._closed:
            return
        if info.md5sum != self.md5sum:
            if info.md5sum not in self._other_md5s:  # what ROS does: refuse it, say so once
                self._other_md5s.add(info.md5sum)
                print(f"[ros1-bridge] {self.name}: not bridging [{info.type}/{info.md5sum}] from "
                      f"[{info.callerid or 'zenoh'}]: the ROS side carries [{self.type}/{self.md5sum}]",
                      file=sys.stderr)
            return
        message = self._cls()
        message._buff = data
        try:
            self._pub.publish(message)
            self.forwarded += 1
        except Exception as exc:  # rospy shutting down or the topic closing: report once
            if not self._closed and not self._warned:
                self._warned = True
                print(f"[ros1-bridge] {self.name}: cannot forward to ROS: {exc}", file=sys.stderr)

    def close(self) -> None:
        self._closed = True
        self._sub.unregister()
        try:
            self._pub.unregister()
        except Exception:  # rospy already shut down
            pass
