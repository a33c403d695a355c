"""``hrc-bridge regress BAG``: re-run the planner on a recorded session and compare its decisions.

A session bag (``launch_scripts/supportive.launch``) holds the planner's configuration and seed on
``/supportive_controller/config`` and every decision (action, observation, p_H, ...) on
``/supportive_controller/decision``. Regression replays the session offline: a planner built from
the recorded configuration chooses an action, which is compared with the recorded one, then gets
the recorded observation, and so on. Because the controller plans synchronously with a fixed
budget, an unchanged planner reproduces the recording exactly; the first decision that differs
(action, or p_H beyond ``--tolerance``) is reported with exit code 1, "identical" with 0.
``--set NAME=VALUE`` changes a planner parameter, to see where a change would alter a session.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "Difference",
    "RecordedDecision",
    "RecordedSession",
    "RegressionResult",
    "SessionError",
    "load_session",
    "main",
    "regress",
]

CONFIG_TOPIC = "/supportive_controller/config"
DECISION_TOPIC = "/supportive_controller/decision"


class SessionError(ValueError):
    """A bag that is not a session recording (no planner configuration or decisions)."""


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
    """The planner's side of a session bag."""

    path: str
    config: dict[str, Any]
    decisions: list[RecordedDecision] = field(default_factory=list)

    @property
    def seed(self) -> int:
        return int(self.config["planner"]["planner"]["seed"])


def load_session(path: str | Path) -> RecordedSession:
    """Read the configuration and the decisions of a session bag."""
    from hrc_bridge.bag import Bag, BagError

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
        raise SessionError(str(exc)) from None
    except OSError as exc:
        raise SessionError(f"{path}: {exc.strerror or exc}") from None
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


@dataclass(frozen=True)
class Difference:
    """The first decision where the re-planned session departs from the recording."""

    step: int
    field: str
    recorded: Any
    replanned: Any

    def __str__(self) -> str:
        return f"step {self.step}: {self.field} recorded {self.recorded!r}, re-planned {self.replanned!r}"


@dataclass
class RegressionResult:
    """The outcome of :func:`regress`."""

    session: RecordedSession
    compared: int
    difference: Difference | None = None
    replanned: list[tuple[str, float]] = field(default_factory=list)  # (action, p_H) per step

    @property
    def identical(self) -> bool:
        return self.difference is None

    def summary(self) -> str:
        if self.difference is None:
            return f"identical ({self.compared} decisions)"
        return f"first difference at {self.difference}" + self.code_note()

    def code_note(self) -> str:
        """Why a session may differ: the planner code is not the code it was recorded with."""
        from hrc_bridge.planner.controller import planner_code_digest

        recorded = self.session.config.get("planner_code")
        if recorded and recorded != planner_code_digest():
            return f" (the planner code changed since the recording: {recorded} -> {planner_code_digest()})"
        return ""


def regress(
    path: str | Path | RecordedSession, overrides: dict[str, Any] | None = None, tolerance: float = 1e-6
) -> RegressionResult:
    """Re-plan a recorded session; ``overrides`` change planner parameters first."""
    from hrc_bridge.planner.controller import Planner

    session = path if isinstance(path, RecordedSession) else load_session(path)
    planner = Planner.from_record(session.config["planner"], overrides)
    planner.warm_up()
    result = RegressionResult(session, 0)
    for rec in session.decisions:
        if abs(planner.p_h - rec.p_h_before) > tolerance:
            result.difference = Difference(rec.step, "p_H before the action", rec.p_h_before, planner.p_h)
            return result
        action, _ = planner.choose()
        result.replanned.append((action, planner.p_h))
        if action != rec.action:
            result.difference = Difference(rec.step, "action", rec.action, action)
            return result
        planner.update(rec.action, rec.observation)
        if abs(planner.p_h - rec.p_h) > tolerance:
            result.difference = Difference(rec.step, "p_H after the observation", rec.p_h, planner.p_h)
            return result
        result.compared += 1
    return result


#: What a session bag must keep for ``regress`` and ``replay-peer`` (``--slim``).
SESSION_TOPICS = (
    CONFIG_TOPIC,
    DECISION_TOPIC,
    "/supportive_controller/calls",
    *(
        f"/action_provider/service_{arm}/{kind}"
        for arm in ("left", "right")
        for kind in ("request", "response")
    ),
    "/svox_tts/speech/request",
    "/svox_tts/speech/response",
    "/svox_tts/speech_output",
    "/speech_to_text/transcript",
    "/action_provider/left/state",
    "/action_provider/right/state",
    "/builder/state",
    *(
        f"/robot/digital_io/{arm}_{cuff}_button/state"
        for arm in ("left", "right")
        for cuff in ("upper", "lower")
    ),
)


def slim_session(src: str | Path, dst: str | Path) -> int:
    """Copy the planner-relevant part of a session bag (:data:`SESSION_TOPICS`; cuff states only
    where they change) to ``dst``, LZ4-compressed; returns the number of messages written."""
    from hrc_bridge.bag import Bag

    last_state: dict[str, int] = {}
    count = 0
    with Bag(src) as inbag, Bag(dst, "w", compression="lz4") as outbag:
        for topic, msg, t in inbag.read_messages(topics=list(SESSION_TOPICS)):
            if topic.endswith("_button/state"):
                if last_state.get(topic) == msg.state:
                    continue
                last_state[topic] = msg.state
            outbag.write(topic, msg, t)
            count += 1
    return count


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge regress BAG [--set NAME=VALUE ...] [--tolerance T] [--json]``."""
    from hrc_bridge.planner.controller import parse_override

    parser = argparse.ArgumentParser(
        prog="hrc-bridge regress",
        description="Re-run the planner on a recorded session bag (recorded seed, parameters and "
        "observations) and report the first differing decision (exit 1) or 'identical' (exit 0).",
    )
    parser.add_argument("bag", help="a session bag (from supportive.launch / hrc-bridge demo)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        type=parse_override,
        default=[],
        metavar="NAME=VALUE",
        help="change a planner parameter (JSON value); repeatable",
    )
    parser.add_argument("--tolerance", type=float, default=1e-6, help="allowed p_H difference (default 1e-6)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument(
        "--slim",
        metavar="OUT",
        help="also write the planner-relevant topics of BAG to OUT "
        "(what regress and replay-peer need; for regression bags kept in a repository)",
    )
    opts = parser.parse_args(argv)
    try:
        result = regress(opts.bag, dict(opts.overrides), opts.tolerance)
    except SessionError as exc:
        print(f"hrc-bridge regress: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, KeyError) as exc:
        print(f"hrc-bridge regress: cannot rebuild the planner: {exc}", file=sys.stderr)
        return 2
    if opts.slim:
        count = slim_session(opts.bag, opts.slim)
        print(f"{opts.slim}: {count} messages of {len(SESSION_TOPICS)} session topics", file=sys.stderr)
    if opts.json:
        diff = result.difference
        print(
            json.dumps(
                {
                    "bag": opts.bag,
                    "identical": result.identical,
                    "compared": result.compared,
                    "decisions": len(result.session.decisions),
                    "difference": None
                    if diff is None
                    else {
                        "step": diff.step,
                        "field": diff.field,
                        "recorded": diff.recorded,
                        "replanned": diff.replanned,
                    },
                }
            )
        )
    else:
        print(f"{opts.bag}: {result.summary()}")
    return 0 if result.identical else 1
