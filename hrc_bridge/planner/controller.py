"""The supportive controller (``hrc-bridge supportive-controller``, node ``/supportive_controller``).

hrc_bridge's version of the original ``hrc/scripts/supportive.py`` + ``BaseController``
(``original_system.md`` section 5): it homes both arms, then loops: ask the planner for an action,
map it onto a ``DoAction`` call of the arm whose object database holds the object (or onto speech),
turn the outcome into an observation, and feed it back, until the belief that the task is finished
exceeds 0.8. Every decision is published on ``/supportive_controller/decision``
(``hrc_bridge_msgs/SupportiveDecision``), the planner's full configuration and seed on the latched
``/supportive_controller/config`` (``std_msgs/String``, JSON), so that a session bag can be
re-planned (``hrc-bridge regress``), and its I/O as it saw it (calls, replies, transcripts heard,
cuff presses, on its sim clock) on ``/supportive_controller/calls``, so that a session can be
replayed to a live planner (``hrc-bridge replay-peer``); the original's timer JSON log is written
to ``<path>/timer-<user>.json``.

Mapping (section 5.2): ``bring <o>`` -> ``get_pass``, ``clear <o>`` -> ``cleanup`` on the left arm if
the renamed object (``top`` -> ``table_top``, ``screws`` -> ``screws_box``, ``joints`` ->
``brackets_box``) is in ``/action_provider/objects_left`` (``_N`` suffixes collapsed: ``leg_1..4`` ->
``leg``), else on the right; ``hold H``/``hold V`` -> right ``hold_leg``/``hold_top`` with objects
``[60, 180]``; ``wait`` and ``ask hold`` are speech only. Observations (5.3): the upper-cuff press of
the serving arm (the human took the object) or success -> ``none``, ``No object detected`` ->
``not-found``, any other failure -> ``fail``; a hold waits for the grasp and the release presses.

Fixes of the original's bugs (spec G9 and 5.3), on by default and not switchable:

* the answers to "Tell me when you are done." and "Do you want me to hold?" are used (the original
  threw the reply of ``ask()`` away and only listened again afterwards);
* the listening windows are 10 s of sim time (the original passed a bound method as the timeout, a
  ``TypeError`` at HEAD; 10 s is the experiment-era value);
* the timer log's ``belief preference`` is the hold-preference probability p_H (the original logged
  the HTM quotient a second time);
* the timer log is written after every step and on abort, exception or Ctrl-C (the original saved it
  only on a clean stop, losing the log of an aborted session);
* the controller waits (bounded) for the services instead of assuming them (``/rpi_integration/
  testing`` defaulted to True), every service call has a timeout, and a call that raises (e.g. the
  robot process died) yields ``fail`` instead of a request that never finishes and a controller that
  waits forever for a button; the next call waits for the (respawned) service again;
* ``/ros_speech2text/speech_context`` is set (the original called ``get_param``).

Planner: :mod:`hrc_bridge.planner` in its default (improved) mode on the paper's experiment model
(:func:`~hrc_bridge.planner.supportive.experiment_params`: no ``ask hold``, preference drift
0.2 %/step); ``--faithful`` selects the original's model, semantics and settings (12 actions,
20 iterations, exploration 50, 200 particles, 3-subtask horizon).
Decisions are computed synchronously with a fixed number of iterations, so a session is a pure
function of the seed, the parameters and the observations, which is what ``regress`` relies on.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "HOLD_OBJECTS",
    "RENAMES",
    "ControllerOptions",
    "ObjectDB",
    "RobotCall",
    "SupportiveController",
    "Timer",
    "main",
    "observation_of",
]

NODE_NAME = "supportive_controller"
DECISION_TOPIC = "/supportive_controller/decision"
CONFIG_TOPIC = "/supportive_controller/config"
DECISION_TYPE = "hrc_bridge_msgs/SupportiveDecision"
#: The planner's inputs and outputs as it saw them, one std_msgs/String JSON record each, stamped
#: with its own (sim) clock and a sequence number: ``call`` (a service request sent), ``reply`` (its
#: answer received), ``heard`` (a transcript), ``press`` (an upper-cuff press). replay-peer replays a
#: session from this log: the recorder's receipt stamps lag under load, and the transport's service
#: mirrors only appear once a call is over.
CALLS_TOPIC = "/supportive_controller/calls"

#: Planner object -> robot object name (``OBJECTS_RENAME`` of supportive.py).
RENAMES = {"top": "table_top", "screws": "screws_box", "joints": "brackets_box"}
#: The objects sent with hold requests, meant as the two cuff timeouts (spec G5).
HOLD_OBJECTS = (60, 180)
HOLD_ACTIONS = {"hold H": "hold_leg", "hold V": "hold_top", "hold": "hold_leg"}
FINISHED_THRESHOLD = 0.8

SAY_DONE_QUESTION = "Tell me when you are done."
SAY_OK = "OK"
SAY_HOLD_QUESTION = "Do you want me to hold?"
SAY_NOT_UNDERSTOOD = "I didn't get what you meant."
SAY_FINISHED = "I believe we are done here."
DONE_CONTEXT = ["done", "I'm done", "finished"]
HOLD_CONTEXT = ["Yes", "No", "don't"]

NO_OBJECT = "No object detected"  # DoActionResponse.NO_OBJ
BUTTON = "button"  # response recorded when the cuff press came before the service reply


class ControllerError(RuntimeError):
    """A session cannot go on (unknown action or object, no robot); one line naming the problem."""


# -------------------------------------------------------------------------------------------------
# Planner action -> robot call, response -> observation (no transport needed)


@dataclass(frozen=True)
class RobotCall:
    """One ``DoAction`` request: which arm, which action, which object ids."""

    arm: str
    action: str
    objects: tuple[int, ...]

    def __str__(self) -> str:
        return f"{self.arm} {self.action} {list(self.objects)}"


class ObjectDB:
    """The arms' object databases as the planner sees them (``_N`` ids collapsed, left first)."""

    _SUFFIX = re.compile(r"(.*)_[0-9]+$")

    def __init__(self, objects_left: Mapping[str, int], objects_right: Mapping[str, int]):
        self.left = self.collapse(objects_left)
        self.right = self.collapse(objects_right)

    @classmethod
    def collapse(cls, db: Mapping[str, int]) -> dict[str, list[int]]:
        """``{'leg_1': 150, 'leg_2': 151}`` -> ``{'leg': [150, 151]}`` (dict order kept)."""
        out: dict[str, list[int]] = {}
        for name, oid in db.items():
            match = cls._SUFFIX.match(str(name))
            out.setdefault(match.group(1) if match else str(name), []).append(int(oid))
        return out

    def locate(self, planner_object: str) -> tuple[str, list[int]]:
        """The arm and ids of a planner object; :class:`ControllerError` if neither arm has it."""
        name = RENAMES.get(planner_object, planner_object)
        if name in self.left:
            return "left", self.left[name]
        if name in self.right:
            return "right", self.right[name]
        raise ControllerError(f"object {planner_object!r} ({name}) is in neither arm's object database")

    def call_for(self, action: str) -> RobotCall | None:
        """The ``DoAction`` call of a planner action, or None for the speech-only ones."""
        if action in ("wait", "ask hold"):
            return None
        if action in HOLD_ACTIONS:
            return RobotCall("right", HOLD_ACTIONS[action], HOLD_OBJECTS)
        verb, _, obj = action.partition(" ")
        if verb in ("bring", "clear") and obj:
            arm, ids = self.locate(obj)
            return RobotCall(arm, "get_pass" if verb == "bring" else "cleanup", tuple(ids))
        raise ControllerError(f"unknown planner action {action!r}")


def observation_of(success: bool | None, response: str) -> str:
    """The observation of a bring/clear outcome (spec 5.3); ``success=None``: the cuff came first."""
    if success is None or success:
        return "none"
    if response == NO_OBJECT:
        return "not-found"
    return "fail"


# -------------------------------------------------------------------------------------------------
# The original's timer log


class Timer:
    """``timer.py``: a list of ``{timestamp, elapsed, value}`` records, saved as JSON.

    ``clock`` returns the time in integer nanoseconds (``rospy.Time.now()``). Unlike the original,
    :meth:`save` is atomic and is called after every step and on abort, so a log is never lost.
    """

    def __init__(self, path: str | os.PathLike[str] | None, clock: Callable[[], int]):
        self.path = Path(path) if path else None
        self.clock = clock
        self.records: list[dict[str, Any]] = []
        self.t0 = 0

    def start(self) -> None:
        self.t0 = self.clock()
        self.log("started")

    def log(self, value: Any) -> None:
        now = self.clock()
        self.records.append({"timestamp": str(now), "elapsed": (now - self.t0) / 1e9, "value": value})

    def save(self) -> None:
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(json.dumps(self.records))
        os.replace(tmp, self.path)


# -------------------------------------------------------------------------------------------------
# The planner, as the controller drives it


def apply_overrides(doc: dict[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of a planner record (``PolicyRunner.to_dict()``) with parameters changed.

    A name is looked up among the search parameters (``PlannerConfig``: ``iterations``,
    ``exploration``, ``seed``, ...) first, then among the model's (``SupportiveParams``:
    ``cost_hold``, ``p_preferences``, ...); an unknown name raises :class:`ValueError`.
    """
    doc = json.loads(json.dumps(doc))
    for name, value in overrides.items():
        if name in doc["planner"]:
            doc["planner"][name] = value
        elif name in doc["model"]["params"]:
            doc["model"]["params"][name] = value
        else:
            raise ValueError(f"unknown planner parameter {name!r}")
    return doc


def planner_code_digest() -> str:
    """SHA-256 of the planner library's source: a recorded session replays identically only on the
    same planner code, so the record names the code it was made with."""
    import hashlib

    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for name in ("htm.py", "supportive.py", "belief.py", "pomcp.py"):
        path = root / name
        digest.update(name.encode() + b"\0" + (path.read_bytes() if path.is_file() else b""))
    return digest.hexdigest()[:16]


class Planner:
    """The supportive planner (:class:`hrc_bridge.planner.pomcp.PolicyRunner`) as the controller
    drives it: choose, update, report the belief, and record its configuration."""

    def __init__(self, runner: Any):
        self.runner = runner
        self.history: list[str] = []  # flat, alternating action and observation (the timer log's)

    @classmethod
    def create(
        cls, faithful: bool = False, seed: int = 0, overrides: Mapping[str, Any] | None = None
    ) -> Planner:
        """The live task's planner, with parameter overrides: default mode plans the paper's
        experiment (:func:`~hrc_bridge.planner.supportive.experiment_params`), faithful mode the
        original script's model and settings."""
        from hrc_bridge.planner import pomcp
        from hrc_bridge.planner.supportive import experiment_params

        params = None if faithful else experiment_params()
        doc = pomcp.make_runner("live", faithful=faithful, seed=seed, params=params).to_dict()
        return cls.from_record(apply_overrides(doc, overrides or {}))

    @classmethod
    def from_record(cls, doc: dict[str, Any], overrides: Mapping[str, Any] | None = None) -> Planner:
        """A fresh planner from a recorded configuration (same seed: same decisions)."""
        from hrc_bridge.planner import pomcp

        if overrides:
            doc = apply_overrides(doc, overrides)
        doc = {**doc, "history": []}
        return cls(pomcp.PolicyRunner.from_dict(doc))

    def record(self) -> dict[str, Any]:
        """Task, model parameters, planner parameters and seed (JSON-able)."""
        doc = self.runner.to_dict()
        doc["history"] = []
        return doc

    @property
    def faithful(self) -> bool:
        return bool(self.runner.config.faithful)

    @property
    def seed(self) -> int:
        return int(self.runner.config.seed)

    def warm_up(self) -> None:
        self.runner.warm_up()

    def start(self) -> None:
        """Plan in the background while the robot acts (a fixed budget: decisions stay reproducible)."""
        self.runner.start()

    def stop(self) -> None:
        self.runner.stop()

    def choose(self) -> tuple[str, float]:
        start = time.perf_counter()
        action = self.runner.get_action()
        return action, time.perf_counter() - start

    def update(self, action: str, observation: str) -> None:
        self.runner.update(observation, action)
        self.history += [action, observation]

    @property
    def p_h(self) -> float:
        return float(self.runner.p_preference)

    @property
    def p_finished(self) -> float:
        return float(self.runner.p_finished)

    def htm_belief(self) -> tuple[list[str], list[float]]:
        belief = self.runner.htm_belief
        return list(belief), [float(v) for v in belief.values()]

    def belief(self) -> list[float]:
        return [float(v) for v in self.runner.belief]


# -------------------------------------------------------------------------------------------------
# The robot and the human, over the graph


@dataclass
class ControllerOptions:
    """Timeouts and limits of a session (seconds; ``sim`` ones are in sim time)."""

    call_timeout: float = 900.0  # wall seconds for one DoAction call (a hold may wait 210 s sim)
    service_timeout: float = 60.0  # wall seconds to wait for a service to (re)appear
    speech_timeout: float = 30.0  # wall seconds for one TTS call
    ask_window: float = 15.0  # sim seconds to wait for the reply to a question
    listen_window: float = 10.0  # sim seconds of each further listening window (G9 fix)
    listen_windows: int = 8
    max_steps: int = 200
    hold_release_pause: float = 0.5  # sim seconds between the hold's two presses


class _Request:
    """A ``DoAction`` call running in its own thread (the original's ``ServiceRequest``).

    Unlike the original, a call that raises *finishes* (with ``error`` set): the caller sees a
    failure instead of waiting forever.
    """

    def __init__(self, call: RobotCall, proxy: Any, timeout: float, on_done: Callable[[_Request], None]):
        self.call = call
        self.done = threading.Event()
        self.success: bool | None = None
        self.response = ""
        self.error = ""
        self._thread = threading.Thread(
            target=self._run, args=(proxy, timeout, on_done), daemon=True, name=f"doaction-{call.arm}"
        )
        self._thread.start()

    def _run(self, proxy: Any, timeout: float, on_done: Callable[[_Request], None]) -> None:
        result: list[Any] = []
        worker = threading.Thread(target=lambda: result.append(_call(proxy, self.call)), daemon=True)
        worker.start()
        worker.join(timeout)
        if worker.is_alive():
            self.success, self.error = False, f"no reply within {timeout:g} s"
        elif isinstance(result[0], BaseException):
            self.success, self.error = False, f"{type(result[0]).__name__}: {result[0]}"
        else:
            self.success, self.response = bool(result[0].success), str(result[0].response)
        if self.error:
            self.response = self.error
        self.done.set()
        on_done(self)


def _call(proxy: Any, call: RobotCall) -> Any:
    try:
        return proxy(call.action, list(call.objects))
    except BaseException as exc:  # ServiceException, a dead peer, a shutdown: all mean 'fail'
        return exc


class _Finished:
    """The "nothing pending" sentinel of an arm (the original's ``FakeServiceRequest``)."""

    done = threading.Event()
    done.set()
    success, response, error = True, "", ""


class RobotLink:
    """The planner's view of the robot and the human: arms, cuffs, speech out and speech in."""

    def __init__(self, rospy: Any, options: ControllerOptions, log: Callable[[str], None]):
        from hrc_bridge.msgs.baxter_core_msgs.msg import DigitalIOState
        from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction
        from hrc_bridge.msgs.ros_speech2text.msg import transcript
        from hrc_bridge.msgs.svox_tts.srv import Speech

        self.rospy, self.options, self.log = rospy, options, log
        self.doaction = DoAction
        self.speech_type = Speech
        self.wake = threading.Condition()
        self.pending: dict[str, Any] = {"left": _Finished(), "right": _Finished()}
        self.proxies: dict[str, Any] = {}
        self.presses = {"left": 0, "right": 0}
        self.transcripts: list[tuple[float, str]] = []  # (sim time heard, text)
        self.pressed_state = DigitalIOState.PRESSED
        self._subs = [
            rospy.Subscriber(
                f"/robot/digital_io/{arm}_upper_button/state",
                DigitalIOState,
                self._on_button,
                callback_args=arm,
                queue_size=10,
            )
            for arm in ("left", "right")
        ]
        self._subs.append(
            rospy.Subscriber("/speech_to_text/transcript", transcript, self._on_transcript, queue_size=10)
        )
        self._last_state = {"left": 0, "right": 0}
        from hrc_bridge.msgs.std_msgs.msg import String

        self._string = String
        self.calls = rospy.Publisher(CALLS_TOPIC, String, queue_size=100)
        self._io_lock = threading.Lock()
        self._io_seq = 0

    def log_io(self, kind: str, **fields: Any) -> None:
        """One record of the planner's I/O log (see :data:`CALLS_TOPIC`)."""
        with self._io_lock:
            record = {"kind": kind, "seq": self._io_seq, "t": self.rospy.get_time(), **fields}
            self._io_seq += 1
            self.calls.publish(self._string(data=json.dumps(record, sort_keys=True)))

    def log_call(self, service: str, **fields: Any) -> None:
        self.log_io("call", service=service, **fields)

    # --- inputs --------------------------------------------------------------------------------

    def _on_button(self, msg: Any, arm: str) -> None:
        with self.wake:
            # a press is an edge to PRESSED (the cuff state streams at robot rate)
            if msg.state == self.pressed_state and self._last_state[arm] != self.pressed_state:
                self.presses[arm] += 1
                self.log_io("press", arm=arm)
                self.wake.notify_all()
            self._last_state[arm] = msg.state

    def _on_transcript(self, msg: Any) -> None:
        with self.wake:
            self.transcripts.append((self.rospy.get_time(), str(msg.transcript)))
            self.log_io("heard", text=str(msg.transcript))
            self.wake.notify_all()

    def _notify(self) -> None:
        with self.wake:
            self.wake.notify_all()

    def pause(self, sim_seconds: float) -> None:
        """Sleep in sim time; a clock that jumps back (a respawned robot restarts it) or stops
        ends the pause instead of raising or hanging."""
        self.wait_until(lambda: False, sim_seconds)

    def wait_until(self, predicate: Callable[[], Any], sim_timeout: float | None) -> Any:
        """Wait for ``predicate()`` to be truthy; bounded in sim time and, as a guard, in wall time
        (a dead clock must not hang the controller)."""
        rospy = self.rospy
        start_sim, start_wall = rospy.get_time(), time.monotonic()
        wall_guard = None if sim_timeout is None else 3.0 * sim_timeout + 5.0
        with self.wake:
            while True:
                value = predicate()
                if value:
                    return value
                if rospy.is_shutdown():
                    raise ControllerError("shutdown requested")
                now = rospy.get_time()
                if now < start_sim:  # the clock went back (a respawned robot restarts it): re-base
                    start_sim = now
                if sim_timeout is not None and (
                    now - start_sim >= sim_timeout or time.monotonic() - start_wall >= wall_guard
                ):
                    return value
                self.wake.wait(0.02)

    # --- arms ----------------------------------------------------------------------------------

    def proxy(self, arm: str) -> Any:
        if arm not in self.proxies:
            self.proxies[arm] = self.rospy.ServiceProxy(
                f"/action_provider/service_{arm}", self.doaction, timeout=self.options.call_timeout
            )
        return self.proxies[arm]

    def wait_for_services(self, arms: Sequence[str] = ("left", "right")) -> None:
        for arm in arms:
            name = f"/action_provider/service_{arm}"
            try:
                self.rospy.wait_for_service(name, timeout=self.options.service_timeout)
            except Exception as exc:
                raise ControllerError(
                    f"{name} did not appear within {self.options.service_timeout:g} s ({type(exc).__name__})"
                ) from None

    def start(self, call: RobotCall, busy_timeout: float | None = None) -> Any:
        """Start ``call`` once the arm's previous request has finished (per-arm serialisation),
        waiting at most ``busy_timeout`` (default: the call timeout) for it."""
        previous = self.pending[call.arm]
        wait = self.options.call_timeout if busy_timeout is None else busy_timeout
        if not previous.done.wait(wait):
            self.log(f"{call.arm} arm still busy after {wait:g} s")
        if previous.error:
            # the last call failed at the transport level: the robot may be restarting
            service_wait = self.options.service_timeout if busy_timeout is None else busy_timeout
            try:
                self.rospy.wait_for_service(f"/action_provider/service_{call.arm}", timeout=service_wait)
            except Exception:
                if busy_timeout is None:
                    raise ControllerError(
                        f"/action_provider/service_{call.arm} did not come back within "
                        f"{service_wait:g} s after a failed call"
                    ) from None
        self.log_call(f"/action_provider/service_{call.arm}", action=call.action, objects=list(call.objects))
        service = f"/action_provider/service_{call.arm}"

        def done(request: _Request) -> None:
            self.log_io("reply", service=service, success=bool(request.success), response=request.response)
            self._notify()

        request = _Request(call, self.proxy(call.arm), self.options.call_timeout, done)
        self.pending[call.arm] = request
        return request

    def wait_request_or_press(self, request: Any, arm: str) -> bool:
        """Wait until ``request`` finishes or the arm's upper cuff is pressed; True if pressed first."""
        with self.wake:
            presses = self.presses[arm]
        outcome = self.wait_until(
            lambda: "done" if request.done.is_set() else ("press" if self.presses[arm] > presses else None),
            None,
        )
        return outcome == "press" and not request.done.is_set()

    def home_both(self, timeout: float | None = None) -> None:
        """Send both arms home and wait (at most ``timeout`` per stage, default the call timeout)."""
        wait = self.options.call_timeout if timeout is None else timeout
        requests = [self.start(RobotCall(arm, "home", ()), wait) for arm in ("left", "right")]
        for request in requests:
            request.done.wait(wait)
            if not request.success:
                self.log(f"home on the {request.call.arm} arm: {request.response or 'failed'}")

    # --- speech --------------------------------------------------------------------------------

    def say(self, sentence: str, wait: bool = True) -> None:
        def speak() -> None:
            try:
                self.log_call("/svox_tts/speech", mode=5, string=sentence)
                proxy = self.rospy.ServiceProxy(
                    "/svox_tts/speech", self.speech_type, timeout=self.options.speech_timeout
                )
                result: list[Any] = []
                worker = threading.Thread(target=lambda: result.append(_speak(proxy, sentence)), daemon=True)
                worker.start()
                worker.join(self.options.speech_timeout)
                failed = worker.is_alive() or (result and isinstance(result[0], BaseException))
                self.log_io(
                    "reply",
                    service="/svox_tts/speech",
                    success=not failed,
                    response="" if not failed else str(result[0] if result else "timeout"),
                )
                if failed:
                    self.log(f"speech {sentence!r} failed: {result[0] if result else 'timeout'}")
            except Exception as exc:
                self.log(f"speech {sentence!r} failed: {exc}")

        if wait:
            speak()
        else:
            threading.Thread(target=speak, daemon=True).start()

    def listen_mark(self) -> int:
        with self.wake:
            return len(self.transcripts)

    def next_transcript(self, mark: int, deadline: float) -> tuple[str | None, int]:
        """The first transcript after ``mark`` heard by sim time ``deadline``, and the new mark.

        Whether a reply counts is decided by its arrival (sim) time against the deadline, not by
        when this thread notices: a jumpy clock then changes nothing, and a replayed session
        (replay-peer) hears exactly what the recorded one heard.
        """
        # no window is longer than the question's; a clock that went back must not stretch one
        left = min(max(0.0, deadline - self.rospy.get_time()), self.options.ask_window)
        self.wait_until(lambda: len(self.transcripts) > mark, left)
        with self.wake:
            if len(self.transcripts) > mark and self.transcripts[mark][0] <= deadline:
                return self.transcripts[mark][1], mark + 1
        return None, mark

    def ask(self, question: str, context: list[str]) -> tuple[str | None, int, float]:
        """Say ``question`` without waiting and listen for one reply (the reply is *used*);
        returns the reply (or None), the listening mark and the end of the window (sim time)."""
        try:
            self.rospy.set_param("/ros_speech2text/speech_context", context)
        except Exception as exc:
            self.log(f"cannot set the speech context: {exc}")
        mark = self.listen_mark()  # listen from before the question, so a quick reply counts
        deadline = self.rospy.get_time() + self.options.ask_window
        self.say(question, wait=False)
        reply, mark = self.next_transcript(mark, deadline)
        return reply, mark, deadline


def _speak(proxy: Any, sentence: str) -> Any:
    try:
        return proxy(5, sentence, 0)  # mode SAY
    except BaseException as exc:
        return exc


# -------------------------------------------------------------------------------------------------
# The session loop


@dataclass
class Outcome:
    """What one planner action turned into on the robot."""

    observation: str
    call: RobotCall | None = None
    response: str = ""


class SupportiveController:
    """``POMCPController``: the planner loop over a :class:`RobotLink`."""

    def __init__(
        self,
        rospy: Any,
        planner: Planner,
        link: RobotLink,
        db: ObjectDB,
        timer: Timer,
        options: ControllerOptions,
        log: Callable[[str], None] = print,
    ):
        from hrc_bridge.msg import get_message_class
        from hrc_bridge.msgs.std_msgs.msg import String

        self.rospy, self.planner, self.link, self.db, self.timer = rospy, planner, link, db, timer
        self.options, self.log = options, log
        self.decision_type = get_message_class(DECISION_TYPE)
        self.decisions = rospy.Publisher(DECISION_TOPIC, self.decision_type, queue_size=100)
        self.config_pub = rospy.Publisher(CONFIG_TOPIC, String, queue_size=1, latch=True)
        self.config_pub.publish(String(data=json.dumps(self.record_config(), sort_keys=True)))
        self.step = 0
        self.robot_actions = 0

    def record_config(self) -> dict[str, Any]:
        return {
            "planner": self.planner.record(),
            "planner_code": planner_code_digest(),
            "seed": self.planner.seed,
            "faithful": self.planner.faithful,
            "objects_left": self.db.left,
            "objects_right": self.db.right,
            "finished_threshold": FINISHED_THRESHOLD,
        }

    # --- one action ----------------------------------------------------------------------------

    def execute(self, action: str) -> Outcome:
        call = self.db.call_for(action)
        if action == "wait":
            return self.action_wait()
        if action == "ask hold":
            return self.action_ask_hold()
        assert call is not None
        self.robot_actions += 1
        request = self.link.start(call)
        pressed = self.link.wait_request_or_press(request, call.arm)
        if call.action.startswith("hold"):
            if pressed:  # the grasp press; then wait for the release press (or the reply)
                self.link.pause(self.options.hold_release_pause)
                pressed = self.link.wait_request_or_press(request, call.arm)
            if pressed:
                return Outcome("none", call, BUTTON)
            return Outcome("none" if request.success else "fail", call, request.response)
        if pressed:
            return Outcome("none", call, BUTTON)
        return Outcome(observation_of(request.success, request.response), call, request.response)

    def action_wait(self) -> Outcome:
        reply, mark, deadline = self.link.ask(SAY_DONE_QUESTION, DONE_CONTEXT)
        for window in range(self.options.listen_windows + 1):
            if reply is not None and ("done" in reply.lower() or "finish" in reply.lower()):
                self.link.say(SAY_OK)
                return Outcome("none", None, reply)
            if window == self.options.listen_windows:
                break
            # the windows follow each other in sim time: 15 s, then 8 x 10 s
            deadline += self.options.listen_window
            reply, mark = self.link.next_transcript(mark, deadline)
        return Outcome("none", None, "")

    def action_ask_hold(self) -> Outcome:
        reply, _, _ = self.link.ask(SAY_HOLD_QUESTION, HOLD_CONTEXT)
        text = (reply or "").lower()
        if "yes" in text:
            return Outcome("yes", None, reply or "")
        if "no" in text or "don't" in text:
            return Outcome("no", None, reply or "")
        self.link.say(SAY_NOT_UNDERSTOOD, wait=False)
        return Outcome("none", None, reply or "")

    # --- the loop ------------------------------------------------------------------------------

    def run(self) -> int:
        """Run the session; 0 once the task is believed finished, 1 if it had to stop early."""
        self.timer.start()
        self.timer.save()
        aborted = True
        try:
            self.link.wait_for_services()
            self.rospy.set_param("/action_provider/internal_recovery", True)
            self.link.home_both()
            self.planner.warm_up()
            self.planner.start()
            while self.planner.p_finished <= FINISHED_THRESHOLD:
                if self.step >= self.options.max_steps:
                    raise ControllerError(f"no end after {self.step} decisions (--max-steps)")
                self.one_step()
            self.link.say(SAY_FINISHED)
            self.timer.log("Stop")
            self.log(
                f"task finished after {self.step} decisions and {self.robot_actions} robot actions "
                f"(P(finished) = {self.planner.p_finished:.3f}, p_H = {self.planner.p_h:.3f})"
            )
            aborted = False
            return 0
        except (ControllerError, KeyboardInterrupt) as exc:
            reason = "interrupted" if isinstance(exc, KeyboardInterrupt) else str(exc)
            self.timer.log(f"Abort: {reason}")
            self.log(f"aborting: {reason}")
            return 1
        finally:
            self.planner.stop()
            self.timer.save()
            try:
                # after an abort the robot may be gone too: do not wait long for it
                self.link.home_both(2.0 if aborted else None)
            except Exception as exc:
                self.log(f"homing at the end failed: {exc}")

    def one_step(self) -> None:
        p_h_before = self.planner.p_h
        nodes, quotient = self.planner.htm_belief()
        start = self.rospy.get_rostime()
        action, planning_time = self.planner.choose()
        self.timer.log(
            {
                "step": self.step,
                "action": action,
                "history": list(self.planner.history),
                "belief": self.planner.belief(),
                "belief quotient": quotient,
                "belief preference": p_h_before,
            }
        )
        outcome = self.execute(action)
        self.planner.update(action, outcome.observation)
        nodes, quotient = self.planner.htm_belief()
        call = outcome.call
        msg = self.decision_type(
            step=self.step,
            action=action,
            observation=outcome.observation,
            arm=call.arm if call else "",
            robot_action=call.action if call else "",
            objects=list(call.objects) if call else [],
            response=outcome.response,
            p_h=self.planner.p_h,
            p_h_before=p_h_before,
            p_finished=self.planner.p_finished,
            htm_nodes=nodes,
            htm_belief=quotient,
            planning_time=planning_time,
            start=start,
            end=self.rospy.get_rostime(),
        )
        msg.header.stamp = msg.end
        msg.header.seq = self.step
        self.decisions.publish(msg)
        self.log(
            f"step {self.step}: {action} -> {outcome.observation}  p_H={self.planner.p_h:.2f}  "
            f"P(done)={self.planner.p_finished:.2f}  t={msg.end.to_sec():.1f}s  "
            f"plan={planning_time * 1000:.0f}ms" + (f"  [{call}: {outcome.response or 'ok'}]" if call else "")
        )
        self.timer.save()
        self.step += 1


# -------------------------------------------------------------------------------------------------
# CLI


def parse_override(text: str) -> tuple[str, Any]:
    """``--set NAME=VALUE`` of the planner CLIs: VALUE as JSON when it parses, else as a string."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name, json.loads(value)
    except json.JSONDecodeError:
        return name, value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge supportive-controller",
        description="The supportive planner process (node /supportive_controller, the original "
        "scripts/supportive.py): plans with POMCP on the paper's experiment model (no 'ask hold'; "
        "--set ask_hold=true gives it back) and drives the robot until the task is done.",
    )
    parser.add_argument(
        "path", nargs="?", default=None, help="directory for timer-<user>.json (none: no log)"
    )
    parser.add_argument("user", nargs="?", default="user", help="user name in the log file names")
    parser.add_argument(
        "--faithful", action="store_true",
        help="the original script's model (12 actions, 1 %%/step preference drift), semantics and settings",
    )
    parser.add_argument("--seed", type=int, default=0, help="planner random seed (default 0)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        type=parse_override,
        default=[],
        metavar="NAME=VALUE",
        help="override a planner parameter (JSON value); repeatable",
    )
    parser.add_argument(
        "--from-bag",
        metavar="BAG",
        help="use the planner configuration and seed recorded in a session bag "
        "(with replay-peer: re-run a recorded session live)",
    )
    parser.add_argument("--max-steps", type=int, default=200, help="abort after this many decisions")
    parser.add_argument("--call-timeout", type=float, default=900.0, help="wall seconds per DoAction call")
    parser.add_argument(
        "--service-timeout", type=float, default=60.0, help="wall seconds to wait for the robot's services"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge supportive-controller [path] [user] [options] [name:=remap ...]``."""
    from hrc_bridge import rospy

    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = [a for a in argv if ":=" in a]
    opts = build_parser().parse_args([a for a in argv if ":=" not in a])
    options = ControllerOptions(
        call_timeout=opts.call_timeout, service_timeout=opts.service_timeout, max_steps=opts.max_steps
    )

    def log(text: str) -> None:
        print(text, flush=True)

    try:
        if opts.from_bag:
            from hrc_bridge.bag.regress import SessionError, load_session

            try:
                record = load_session(opts.from_bag).config["planner"]
            except SessionError as exc:
                print(f"hrc-bridge supportive-controller: {exc}", file=sys.stderr)
                return 2
            planner = Planner.from_record(record, dict(opts.overrides))
        else:
            planner = Planner.create(opts.faithful, opts.seed, dict(opts.overrides))
    except (ValueError, TypeError, KeyError) as exc:
        print(f"hrc-bridge supportive-controller: bad planner configuration: {exc}", file=sys.stderr)
        return 2
    rospy.init_node(NODE_NAME, argv=["supportive_controller", *ros_args], disable_signals=True)
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        stop.set()
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        try:
            objects_left = rospy.get_param("/action_provider/objects_left")
            objects_right = rospy.get_param("/action_provider/objects_right")
        except KeyError as exc:
            print(
                f"hrc-bridge supportive-controller: parameter {exc} is not set (is the robot side "
                "launched? see launch_scripts/modular_furniture.launch)",
                file=sys.stderr,
            )
            return 2
        db = ObjectDB(objects_left, objects_right)
        timer_path = Path(opts.path) / f"timer-{opts.user}.json" if opts.path else None
        timer = Timer(timer_path, lambda: rospy.get_rostime().to_nsec())
        link = RobotLink(rospy, options, log)
        controller = SupportiveController(rospy, planner, link, db, timer, options, log)
        log(
            f"supportive controller: {'faithful' if opts.faithful else 'default'} planner, seed {opts.seed}; "
            f"objects left {db.left}, right {db.right}"
        )
        code = controller.run()
        time.sleep(0.3)  # let the last decision reach the recorder
        return code
    except KeyboardInterrupt:
        return 130
    except ControllerError as exc:
        print(f"hrc-bridge supportive-controller: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a transport or parameter error: one line, the timer log is saved
        print(f"hrc-bridge supportive-controller: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        rospy.signal_shutdown("supportive controller exiting")
