"""A recorded session played into the graph for the live view, with play controls.

:class:`BagPlayer` publishes every message of a bag (raw bytes, each connection's type, md5,
definition and latching) at ``rate`` times its recorded pace, from its own thread. It listens on
``/view/player/command`` (``std_msgs/String``: ``play``, ``pause``, ``restart``, ``rate X``) and
reports ``{"state", "position", "duration", "rate", "messages"}`` as JSON on the latched
``/view/player/status`` twice a second and on every change (``position``/``duration`` in bag
seconds).
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

from hrc_bridge.bag import Reader
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import any_msg_class
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.transport.node import Node
from hrc_bridge.transport.topics import Publisher, Subscriber

COMMAND_TOPIC = "/view/player/command"
STATUS_TOPIC = "/view/player/status"


class PlayerError(HrcBridgeError):
    """A bag that cannot be played (missing, damaged, empty)."""


class BagPlayer:
    """Plays ``bag`` on ``node``'s graph; ``paused`` starts it paused (see the module docstring)."""

    def __init__(self, node: Node, bag: str, rate: float = 1.0, paused: bool = False) -> None:
        self.node = node
        self.bag = bag
        self.rate = rate
        try:
            self._reader = Reader(bag)
            self._reader.open()
        except (OSError, HrcBridgeError) as exc:
            raise PlayerError(f"{bag}: cannot play: {exc}") from exc
        if self._reader.message_count == 0:
            raise PlayerError(f"{bag}: no messages to play")
        self.start_ns = self._reader.start_time
        self.duration = (self._reader.end_time - self.start_ns) / 1e9
        self.position = 0.0
        self.sent = 0
        self.state = "paused" if paused else "playing"
        self._pubs: dict[int, Publisher] = {}
        for conn in self._reader.connections:
            cls = any_msg_class(conn.type, conn.md5sum, conn.definition)
            self._pubs[conn.id] = Publisher(conn.topic, cls, latch=conn.latching, queue_size=100, node=node)
        self._status = Publisher(STATUS_TOPIC, String, latch=True, queue_size=1, node=node)
        self._cond = threading.Condition()
        self._restart = False
        self._stop = False
        self._commands = Subscriber(COMMAND_TOPIC, String, self._on_command, node=node)
        self._thread = threading.Thread(target=self._run, name="view-player", daemon=True)
        self._thread.start()

    def _on_command(self, msg: Any) -> None:
        words = str(msg.data).split()
        if not words:
            return
        with self._cond:
            if words[0] == "play":
                self.state = "playing"
            elif words[0] == "pause":
                self.state = "paused"
            elif words[0] == "restart":
                self._restart = True
                self.state = "playing"
            elif words[0] == "rate" and len(words) == 2:
                try:
                    self.rate = max(0.01, float(words[1]))
                except ValueError:
                    return
            self._cond.notify_all()
        self.publish_status()

    def publish_status(self) -> None:
        self._status.publish(String(json.dumps({"state": self.state, "position": self.position,
                                                "duration": self.duration, "rate": self.rate,
                                                "messages": self.sent, "bag": self.bag})))

    def _run(self) -> None:
        last_status = 0.0
        while not self._stop:
            self._restart = False
            self.position, self.sent = 0.0, 0
            wall0, bag0 = time.monotonic(), 0.0
            for conn, stamp, data in self._reader.messages():
                target = (stamp - self.start_ns) / 1e9
                while True:
                    with self._cond:
                        if self._stop or self._restart:
                            break
                        if self.state == "paused":
                            self._cond.wait(0.5)
                            wall0, bag0 = time.monotonic(), self.position
                            continue
                        rate = self.rate
                    due = wall0 + (target - bag0) / rate
                    left = due - time.monotonic()
                    if left <= 0:
                        break
                    with self._cond:
                        self._cond.wait(min(left, 0.25))
                    if rate != self.rate:
                        wall0, bag0 = time.monotonic(), self.position
                if self._stop or self._restart:
                    break
                self._pubs[conn.id].publish_bytes(bytes(data))
                self.position, self.sent = target, self.sent + 1
                if time.monotonic() - last_status > 0.5:
                    last_status = time.monotonic()
                    self.publish_status()
            else:
                self.state = "finished"
                self.publish_status()
                with self._cond:
                    while not (self._stop or self._restart):
                        self._cond.wait(0.5)

    def close(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        self._thread.join(5)
        self._commands.unregister()
        for pub in self._pubs.values():
            pub.unregister()
        self._status.unregister()
        self._reader.close()
