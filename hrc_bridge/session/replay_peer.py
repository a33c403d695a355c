"""``hrc-bridge replay-peer BAG``: a recorded robot and human, served to a live planner.

The peer stands in for everything the planner talks to in a session bag: it serves the
``DoAction`` services ``/action_provider/service_left|right`` and ``/svox_tts/speech`` with the
recorded replies, and replays the human (upper-cuff presses, speech transcripts) at the recorded
moments. Every recorded event is anchored to the call before it (a ``DoAction`` or ``Speech``
request of the planner); when the live planner makes the matching call, the events of that anchor
are replayed at the same sim-time offsets, and the call is answered after the recorded duration. A
planner that decides as the recorded one did gets the very same session back; one that departs is
told at once: the peer logs the first unexpected call, answers it ``success=False`` and stops
(unless ``keep_going``).

The timeline comes from the planner's own I/O log in the bag (``/supportive_controller/calls``:
calls, replies, transcripts heard, presses, in order, on the planner's sim clock), which is exact;
for bags without it (other planners), from the recorded topics: the transport's service mirrors
(``<service>/request|response``), the cuff states and ``/speech_to_text/transcript``, on the bag's
receipt times.

The peer publishes ``/clock`` (``--speed`` sim seconds per wall second, default 10): run the planner
with ``/use_sim_time`` set, as ``launch_scripts/replay.launch`` does. The command line is
``hrc-bridge replay-peer`` (:mod:`hrc_bridge.session.cli`).
"""

from __future__ import annotations

import bisect
import heapq
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrc_bridge.bag import Bag
from hrc_bridge.msg import Time, get_message_class, get_service_class
from hrc_bridge.session.recording import (
    ARMS,
    CALLS_TOPIC,
    SPEECH_SERVICE,
    TRANSCRIPT_TOPIC,
    button_topic,
    doaction_service,
    resolve_bag,
)

__all__ = ["Anchor", "Recording", "ReplayPeer", "load_recording"]

DOACTION = {doaction_service(arm): arm for arm in ARMS}
SPEECH = SPEECH_SERVICE
BUTTONS = [button_topic(arm, cuff) for arm in ARMS for cuff in ("upper", "lower")]
TRANSCRIPT = TRANSCRIPT_TOPIC
CALLS = CALLS_TOPIC


@dataclass
class Anchor:
    """A recorded call of the planner, its response and the human events that followed it."""

    service: str
    key: tuple[Any, ...]  # what must match: (action, objects) or (mode, sentence)
    time: float  # sim time of the request
    response: Any = None
    response_delay: float | None = None  # sim seconds from request to response
    events: list[tuple[float, str, Any]] = field(default_factory=list)  # (offset, topic, message)


@dataclass
class Recording:
    """The replayable content of a session bag."""

    path: str
    start: float  # sim time of the first message
    prelude: list[tuple[float, str, Any]] = field(default_factory=list)  # events before any call
    anchors: dict[str, list[Anchor]] = field(default_factory=dict)  # per service, in call order


def _request_key(service: str, msg: Any) -> tuple[Any, ...]:
    if service == SPEECH:
        return (int(msg.mode), str(msg.string))
    return (str(msg.action), tuple(int(o) for o in msg.objects))


def load_recording(path: str | Path) -> Recording:
    """Read the calls, responses and human events of a session bag (sim times via ``/clock``).

    A call starts when the planner sent it: ``/supportive_controller/calls`` (our controller logs
    each call as it sends it); without that topic, the transport's request mirrors are used, which
    are published when the call is over (so recorded calls then take no time).
    """
    services = [*DOACTION, SPEECH]
    topics = [f"{s}/request" for s in services] + [f"{s}/response" for s in services] + BUTTONS + [TRANSCRIPT]
    clock_bag: list[float] = []
    clock_sim: list[float] = []
    raw: list[tuple[float, str, Any]] = []
    with Bag(resolve_bag(path)) as bag:
        for topic, msg, t in bag.read_messages(topics=[*topics, CALLS, "/clock"]):
            if topic == "/clock":
                clock_bag.append(t.to_sec())
                clock_sim.append(msg.clock.to_sec())
            else:
                raw.append((t.to_sec(), topic, msg))

    def sim(bag_time: float) -> float:
        if not clock_bag:
            return bag_time
        i = bisect.bisect_right(clock_bag, bag_time) - 1
        if i < 0:
            return clock_sim[0]
        return clock_sim[i] + min(bag_time - clock_bag[i], 0.05)  # between ticks: little sim time passes

    io_log = sorted(
        (json.loads(msg.data) for _, topic, msg in raw if topic == CALLS), key=lambda r: r.get("seq", 0)
    )
    if io_log and "kind" in io_log[0]:
        return _from_io_log(str(path), io_log)
    logged = bool(io_log)
    request_source = CALLS if logged else None

    # Ties (one clock tick) are ordered causally: what the human did comes before the call it caused
    # (hearing "I'm done" makes the planner say "OK"), calls before the replies that end them.
    def rank(topic: str) -> int:
        if topic.endswith("/response"):
            return 2
        return 1 if topic == CALLS or topic.endswith("/request") else 0

    events = sorted(((sim(t), topic, msg) for t, topic, msg in raw), key=lambda e: (e[0], rank(e[1])))
    rec = Recording(str(path), events[0][0] if events else 0.0, anchors={s: [] for s in services})
    pending: dict[str, list[Anchor]] = {s: [] for s in services}
    last: Anchor | None = None
    last_button: dict[str, int] = {}
    for t, topic, msg in events:
        service, _, kind = topic.rpartition("/")
        if topic == CALLS or (kind == "request" and service in rec.anchors and request_source is None):
            if topic == CALLS:
                call = json.loads(msg.data)
                service = call["service"]
                if service not in rec.anchors:
                    continue
                key: tuple[Any, ...] = (
                    (int(call["mode"]), str(call["string"]))
                    if service == SPEECH
                    else (str(call["action"]), tuple(int(o) for o in call["objects"]))
                )
            else:
                key = _request_key(service, msg)
            anchor = Anchor(service, key, t)
            rec.anchors[service].append(anchor)
            pending[service].append(anchor)
            last = anchor
        elif kind == "request" and service in rec.anchors:
            continue  # the call log gives the requests
        elif kind == "response" and service in rec.anchors:
            if pending[service]:
                anchor = pending[service].pop(0)
                anchor.response, anchor.response_delay = msg, max(0.0, t - anchor.time)
        else:
            if topic in BUTTONS:
                # keep the changes of state only: the cuffs stream at robot rate
                if last_button.get(topic) == msg.state:
                    continue
                last_button[topic] = msg.state
            if last is None:
                rec.prelude.append((t - rec.start, topic, msg))
            else:
                last.events.append((t - last.time, topic, msg))
    return rec


def _from_io_log(path: str, records: list[dict[str, Any]]) -> Recording:
    """A recording from the planner's own I/O log (``/supportive_controller/calls``): every call,
    reply, transcript heard and cuff press, in the order and at the sim times the planner saw them."""
    transcript = get_message_class("ros_speech2text/transcript")
    io_state = get_message_class("baxter_core_msgs/DigitalIOState")
    rec = Recording(path, float(records[0]["t"]), anchors={s: [] for s in [*DOACTION, SPEECH]})
    pending: dict[str, list[Anchor]] = {s: [] for s in rec.anchors}
    last: Anchor | None = None

    def event(t: float, topic: str, msg: Any) -> None:
        if last is None:
            rec.prelude.append((t - rec.start, topic, msg))
        else:
            last.events.append((t - last.time, topic, msg))

    for r in records:
        t, kind, service = float(r["t"]), r["kind"], r.get("service", "")
        if kind == "call" and service in rec.anchors:
            key: tuple[Any, ...] = (
                (int(r["mode"]), str(r["string"]))
                if service == SPEECH
                else (str(r["action"]), tuple(int(o) for o in r["objects"]))
            )
            last = Anchor(service, key, t)
            rec.anchors[service].append(last)
            pending[service].append(last)
        elif kind == "reply" and pending.get(service):
            anchor = pending[service].pop(0)
            anchor.response = {"success": bool(r["success"]), "response": str(r.get("response", ""))}
            anchor.response_delay = max(0.0, t - anchor.time)
        elif kind == "heard":
            event(t, TRANSCRIPT, transcript(transcript=str(r["text"]), confidence=1.0))
        elif kind == "press":
            topic = button_topic(r["arm"])
            event(t, topic, io_state(state=io_state.PRESSED))
            event(t + 0.05, topic, io_state(state=io_state.UNPRESSED))
    return rec


class ReplayPeer:
    """Serve a :class:`Recording` on the graph (see the module docstring)."""

    def __init__(
        self,
        recording: Recording,
        rospy: Any,
        speed: float = 10.0,
        log: Callable[[str], None] = print,
        keep_going: bool = False,
    ):
        self.rec, self.rospy, self.speed, self.log = recording, rospy, speed, log
        self.keep_going = keep_going
        self.next_call = {service: 0 for service in recording.anchors}
        self.mismatches: list[str] = []
        self.calls = 0
        self._lock = threading.Condition()
        self._queue: list[tuple[float, int, str, Any]] = []  # (sim time, seq, topic, msg)
        self._seq = 0
        self._stop = threading.Event()
        self._t0_wall = time.monotonic()
        self._t0_sim = recording.start
        clock_type = get_message_class("rosgraph_msgs/Clock")
        self._clock_msg = clock_type
        self.clock_pub = rospy.Publisher("/clock", clock_type, queue_size=10)
        self.pubs: dict[str, Any] = {}
        for topic, type_name in [
            *((b, "baxter_core_msgs/DigitalIOState") for b in BUTTONS),
            (TRANSCRIPT, "ros_speech2text/transcript"),
        ]:
            self.pubs[topic] = rospy.Publisher(topic, get_message_class(type_name), queue_size=10)
        self.srv_types = {
            name: get_service_class("human_robot_collaboration_msgs/DoAction") for name in DOACTION
        }
        self.srv_types[SPEECH] = get_service_class("svox_tts/Speech")
        self.services = [
            rospy.Service(name, srv, self._handler(name)) for name, srv in self.srv_types.items()
        ]

    # --- time ----------------------------------------------------------------------------------

    def now(self) -> float:
        return self._t0_sim + (time.monotonic() - self._t0_wall) * self.speed

    def _publish_clock(self) -> None:
        self.clock_pub.publish(self._clock_msg(clock=Time.from_sec(self.now())))

    def schedule(self, at: float, topic: str, msg: Any) -> None:
        with self._lock:
            heapq.heappush(self._queue, (at, self._seq, topic, msg))
            self._seq += 1
            self._lock.notify_all()

    def run(self, duration: float | None = None, idle_exit: float | None = None) -> int:
        """Publish the clock and the scheduled events until stopped, ``duration`` wall seconds, or
        ``idle_exit`` wall seconds after the last recorded call was served."""
        for offset, topic, msg in self.rec.prelude:
            self.schedule(self._t0_sim + offset, topic, msg)
        deadline = None if duration is None else time.monotonic() + duration
        last_call_wall = None
        while not self._stop.is_set() and not self.rospy.is_shutdown():
            self._publish_clock()
            now = self.now()
            with self._lock:
                due = []
                while self._queue and self._queue[0][0] <= now:
                    due.append(heapq.heappop(self._queue))
            for _, _, topic, msg in due:
                if topic in self.pubs:
                    self.pubs[topic].publish(msg)
            if self.finished() and not self._queue:
                last_call_wall = last_call_wall or time.monotonic()
                if idle_exit is not None and time.monotonic() - last_call_wall >= idle_exit:
                    break
            if deadline is not None and time.monotonic() >= deadline:
                break
            if self.mismatches and not self.keep_going:
                time.sleep(0.2)  # let the failure reply reach the planner
                break
            time.sleep(0.01)
        return 0 if not self.mismatches and self.finished() else 1

    def stop(self) -> None:
        self._stop.set()

    def finished(self) -> bool:
        return all(self.next_call[s] >= len(a) for s, a in self.rec.anchors.items())

    # --- calls ---------------------------------------------------------------------------------

    def _handler(self, service: str) -> Callable[[Any], Any]:
        def handle(request: Any) -> Any:
            return self._serve(service, request)

        return handle

    def _serve(self, service: str, request: Any) -> Any:
        key = _request_key(service, request)
        with self._lock:
            index = self.next_call[service]
            anchors = self.rec.anchors[service]
            anchor = anchors[index] if index < len(anchors) else None
            if anchor is None or anchor.key != key:
                recorded = "nothing" if anchor is None else repr(anchor.key)
                problem = f"{service} call {index}: got {key!r}, the recording has {recorded}"
                self.mismatches.append(problem)
                self.log(f"replay-peer: diverged: {problem}")
                return self._failure(service)
            self.next_call[service] += 1
            self.calls += 1
            start = self.now()
        for offset, topic, msg in anchor.events:
            self.schedule(start + offset, topic, msg)
        if anchor.response is None:
            self.log(f"replay-peer: {service} call {index} has no recorded response; failing it")
            return self._failure(service)
        until = start + (anchor.response_delay or 0.0)
        while self.now() < until and not self._stop.is_set():
            time.sleep(0.005)
        # a fresh instance of the service's own response class, with the recorded values
        cls = self.srv_types[service]._response_class
        recorded = anchor.response
        if isinstance(recorded, dict):
            return cls(**{k: v for k, v in recorded.items() if k in cls.__slots__})
        return cls(**{slot: getattr(recorded, slot) for slot in cls.__slots__})

    def _failure(self, service: str) -> Any:
        cls = self.srv_types[service]._response_class
        if service == SPEECH:
            return cls(success=False)
        return cls(success=False, response="replay: the planner departed from the recording")
