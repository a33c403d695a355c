"""The recording format of a supportive session: its topic names, the planner's config and
decisions, and reading them back from a bag.

A session bag (``launch_scripts/supportive.launch``, ``hrc-bridge demo``) holds, besides what the
robot and the builder publish:

* ``/supportive_controller/config`` (latched ``std_msgs/String``, JSON): the session config of
  :func:`session_config`: the planner record (:mod:`hrc_bridge.planner.record`), the planner
  code digest, the arms' object databases and the finished threshold;
* ``/supportive_controller/decision`` (``hrc_bridge_msgs/SupportiveDecision``): every decision;
* ``/supportive_controller/calls`` (``std_msgs/String``, JSON): the planner's I/O as it saw it.

Every topic and service name of a session is defined here, once; the controller node, ``regress``
and ``replay-peer`` take them from this module.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrc_bridge.bag import Bag, BagError
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.planner import record
from hrc_bridge.resources import bags_dir

__all__ = [
    "ARMS",
    "CALLS_TOPIC",
    "CONFIG_TOPIC",
    "DECISION_TOPIC",
    "DECISION_TYPE",
    "NODE_NAME",
    "SESSION_TOPICS",
    "SPEECH_SERVICE",
    "TRANSCRIPT_TOPIC",
    "RecordedDecision",
    "RecordedSession",
    "SessionError",
    "button_topic",
    "doaction_service",
    "load_session",
    "resolve_bag",
    "session_config",
    "slim_session",
]

NODE_NAME = "supportive_controller"
ARMS = ("left", "right")
CONFIG_TOPIC = f"/{NODE_NAME}/config"
DECISION_TOPIC = f"/{NODE_NAME}/decision"
DECISION_TYPE = "hrc_bridge_msgs/SupportiveDecision"
#: The planner's inputs and outputs as it saw them, one std_msgs/String JSON record each, stamped
#: with its own (sim) clock and a sequence number: ``call`` (a service request sent), ``reply`` (its
#: answer received), ``heard`` (a transcript), ``press`` (an upper-cuff press). replay-peer replays a
#: session from this log: the recorder's receipt stamps lag under load, and the transport's service
#: mirrors only appear once a call is over.
CALLS_TOPIC = f"/{NODE_NAME}/calls"
SPEECH_SERVICE = "/svox_tts/speech"
TRANSCRIPT_TOPIC = "/speech_to_text/transcript"
SPEECH_CONTEXT_PARAM = "/ros_speech2text/speech_context"
OBJECTS_PARAM = "/action_provider/objects_{arm}"
INTERNAL_RECOVERY_PARAM = "/action_provider/internal_recovery"


def doaction_service(arm: str) -> str:
    """The ``DoAction`` service of an arm (``/action_provider/service_left``)."""
    return f"/action_provider/service_{arm}"


def button_topic(arm: str, cuff: str = "upper") -> str:
    """The ``DigitalIOState`` topic of a cuff button (``upper`` or ``lower``)."""
    return f"/robot/digital_io/{arm}_{cuff}_button/state"


#: What a session bag must keep for ``regress`` and ``replay-peer`` (``regress --slim``).
SESSION_TOPICS = (
    CONFIG_TOPIC,
    DECISION_TOPIC,
    CALLS_TOPIC,
    *(f"{doaction_service(arm)}/{kind}" for arm in ARMS for kind in ("request", "response")),
    f"{SPEECH_SERVICE}/request",
    f"{SPEECH_SERVICE}/response",
    "/svox_tts/speech_output",
    TRANSCRIPT_TOPIC,
    "/action_provider/left/state",
    "/action_provider/right/state",
    "/builder/state",
    *(button_topic(arm, cuff) for arm in ARMS for cuff in ("upper", "lower")),
)


class SessionError(HrcBridgeError, ValueError):
    """A bag that is not a session recording (no planner configuration or decisions), or none."""


def session_config(
    planner_record: Mapping[str, Any],
    code_digest: str,
    objects_left: Mapping[str, Any],
    objects_right: Mapping[str, Any],
    finished_threshold: float,
) -> dict[str, Any]:
    """The document the controller latches on :data:`CONFIG_TOPIC` (JSON-able)."""
    return {
        "planner": dict(planner_record),
        "planner_code": code_digest,
        "seed": record.seed_of(planner_record),
        "faithful": record.faithful_of(planner_record),
        "objects_left": dict(objects_left),
        "objects_right": dict(objects_right),
        "finished_threshold": finished_threshold,
    }


@dataclass(frozen=True)
class RecordedDecision:
    """One ``hrc_bridge_msgs/SupportiveDecision`` of a session, as plain values."""

    step: int
    action: str
    observation: str
    p_h: float
    p_h_before: float
    p_finished: float
    arm: str = ""
    robot_action: str = ""
    response: str = ""
    start: float = 0.0
    end: float = 0.0
    planning_time: float = 0.0

    @classmethod
    def from_msg(cls, msg: Any) -> RecordedDecision:
        return cls(
            int(msg.step),
            str(msg.action),
            str(msg.observation),
            float(msg.p_h),
            float(msg.p_h_before),
            float(msg.p_finished),
            str(msg.arm),
            str(msg.robot_action),
            str(msg.response),
            msg.start.to_sec(),
            msg.end.to_sec(),
            float(msg.planning_time),
        )


@dataclass
class RecordedSession:
    """The planner's side of a session bag: its config (:func:`session_config`) and decisions."""

    path: str
    config: dict[str, Any]
    decisions: list[RecordedDecision] = field(default_factory=list)

    @property
    def planner_record(self) -> dict[str, Any]:
        """The planner record the session was planned with."""
        return self.config["planner"]

    @property
    def planner_code(self) -> str | None:
        return self.config.get("planner_code")

    @property
    def seed(self) -> int:
        return record.seed_of(self.planner_record)


def resolve_bag(path: str | Path) -> Path:
    """``path`` if it names a file, else a shipped bag of that name (:func:`bags_dir`), so that
    ``session_A.bag`` works after a plain ``pip install``; ``path`` itself if neither exists."""
    p = Path(path)
    if p.is_file() or p.parent != Path("."):
        return p
    shipped = bags_dir() / p.name
    return shipped if shipped.is_file() else p


def load_session(path: str | Path) -> RecordedSession:
    """Read the configuration and the decisions of a session bag (a bare name: a shipped bag).

    Raises:
        SessionError: the bag cannot be read, or is not a complete session recording.
    """
    path = resolve_bag(path)
    try:
        with Bag(path) as bag:
            config = None
            decisions = []
            for topic, msg, _t in bag.read_messages(topics=[CONFIG_TOPIC, DECISION_TOPIC]):
                if topic == CONFIG_TOPIC and config is None:
                    config = json.loads(msg.data)
                elif topic == DECISION_TOPIC:
                    decisions.append(RecordedDecision.from_msg(msg))
    except BagError as exc:
        raise SessionError(str(exc)) from exc
    except OSError as exc:
        raise SessionError(f"{path}: {exc.strerror or exc}") from exc
    if config is None:
        raise SessionError(f"{path}: no planner configuration on {CONFIG_TOPIC} (not a session bag?)")
    if not decisions:
        raise SessionError(f"{path}: no decisions on {DECISION_TOPIC}")
    decisions.sort(key=lambda d: d.step)
    steps = [d.step for d in decisions]
    if steps != list(range(len(steps))):
        missing = sorted(set(range(max(steps) + 1)) - set(steps))
        raise SessionError(f"{path}: decisions are incomplete (missing steps {missing[:5]})")
    return RecordedSession(str(path), config, decisions)


def slim_session(src: str | Path, dst: str | Path) -> int:
    """Copy the planner-relevant part of a session bag (:data:`SESSION_TOPICS`; cuff states only
    where they change) to ``dst``, LZ4-compressed; returns the number of messages written."""
    last_state: dict[str, int] = {}
    count = 0
    with Bag(resolve_bag(src)) as inbag, Bag(dst, "w", compression="lz4") as outbag:
        for topic, msg, t in inbag.read_messages(topics=list(SESSION_TOPICS)):
            if topic.endswith("_button/state"):
                if last_state.get(topic) == msg.state:
                    continue
                last_state[topic] = msg.state
            outbag.write(topic, msg, t)
            count += 1
    return count
