"""The supportive controller node ``/supportive_controller`` (``hrc-bridge supportive-controller``).

hrc_bridge's version of the original ``hrc/scripts/supportive.py`` + ``BaseController``
(the original's ``scripts/supportive.py``): it homes both arms, then loops: ask the planner for an action,
map it onto a ``DoAction`` call of the arm whose object database holds the object (or onto speech),
turn the outcome into an observation, and feed it back, until the belief that the task is finished
exceeds 0.8. Every decision is published on ``/supportive_controller/decision``
(``hrc_bridge_msgs/SupportiveDecision``), the planner's full configuration and seed on the latched
``/supportive_controller/config`` (``std_msgs/String``, JSON), so that a session bag can be
re-planned (``hrc-bridge regress``), and its I/O as it saw it (calls, replies, transcripts heard,
cuff presses, on its sim clock) on ``/supportive_controller/calls``, so that a session can be
replayed to a live planner (``hrc-bridge replay-peer``); the original's timer JSON log is written
to ``<path>/timer-<user>.json``.

The action <-> observation mapping is :mod:`hrc_bridge.controller.mapping`; the planner front end
:mod:`hrc_bridge.planner.driver`; the topic names :mod:`hrc_bridge.session.recording`; the command
line :mod:`hrc_bridge.controller.cli`.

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

A node sets up every piece of state its callbacks use before it subscribes: a latched or
streaming topic (the cuff states, a transcript) may be delivered the moment the subscriber exists.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from hrc_bridge.controller.mapping import BUTTON, ControllerError, ObjectDB, RobotCall, observation_of
from hrc_bridge.controller.timer import Timer
from hrc_bridge.msg import get_message_class
from hrc_bridge.msgs.baxter_core_msgs.msg import DigitalIOState
from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction
from hrc_bridge.msgs.ros_speech2text.msg import transcript
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.msgs.svox_tts.srv import Speech
from hrc_bridge.planner.driver import Planner, planner_code_digest
from hrc_bridge.session.recording import (
    ARMS,
    CALLS_TOPIC,
    CONFIG_TOPIC,
    DECISION_TOPIC,
    DECISION_TYPE,
    INTERNAL_RECOVERY_PARAM,
    SPEECH_CONTEXT_PARAM,
    SPEECH_SERVICE,
    TRANSCRIPT_TOPIC,
    button_topic,
    doaction_service,
    session_config,
)

__all__ = [
    "FINISHED_THRESHOLD",
    "ControllerOptions",
    "Outcome",
    "RobotLink",
    "SupportiveController",
]

FINISHED_THRESHOLD = 0.8

SAY_DONE_QUESTION = "Tell me when you are done."
SAY_OK = "OK"
SAY_HOLD_QUESTION = "Do you want me to hold?"
SAY_NOT_UNDERSTOOD = "I didn't get what you meant."
SAY_FINISHED = "I believe we are done here."
DONE_CONTEXT = ["done", "I'm done", "finished"]
HOLD_CONTEXT = ["Yes", "No", "don't"]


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
        self.rospy, self.options, self.log = rospy, options, log
        self.doaction = DoAction
        self.speech_type = Speech
        self.wake = threading.Condition()
        self.pending: dict[str, Any] = {arm: _Finished() for arm in ARMS}
        self.proxies: dict[str, Any] = {}
        self.presses = {arm: 0 for arm in ARMS}
        self.transcripts: list[tuple[float, str]] = []  # (sim time heard, text)
        self.pressed_state = DigitalIOState.PRESSED
        self._last_state = {arm: 0 for arm in ARMS}
        self._io_lock = threading.Lock()
        self._io_seq = 0
        # everything the callbacks touch exists before the first subscriber: a late joiner gets
        # the cuff states and a transcript the moment it subscribes
        self.calls = rospy.Publisher(CALLS_TOPIC, String, queue_size=100)
        self._subs = [
            rospy.Subscriber(
                button_topic(arm), DigitalIOState, self._on_button, callback_args=arm, queue_size=10
            )
            for arm in ARMS
        ]
        self._subs.append(rospy.Subscriber(TRANSCRIPT_TOPIC, transcript, self._on_transcript, queue_size=10))

    def log_io(self, kind: str, **fields: Any) -> None:
        """One record of the planner's I/O log (see :data:`CALLS_TOPIC`)."""
        with self._io_lock:
            record = {"kind": kind, "seq": self._io_seq, "t": self.rospy.get_time(), **fields}
            self._io_seq += 1
            self.calls.publish(String(data=json.dumps(record, sort_keys=True)))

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
        wall_guard = float("inf") if sim_timeout is None else 3.0 * sim_timeout + 5.0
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
                doaction_service(arm), self.doaction, timeout=self.options.call_timeout
            )
        return self.proxies[arm]

    def wait_for_services(self, arms: Sequence[str] = ARMS) -> None:
        for arm in arms:
            name = doaction_service(arm)
            try:
                self.rospy.wait_for_service(name, timeout=self.options.service_timeout)
            except Exception as exc:
                raise ControllerError(
                    f"{name} did not appear within {self.options.service_timeout:g} s ({type(exc).__name__})"
                ) from exc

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
                self.rospy.wait_for_service(doaction_service(call.arm), timeout=service_wait)
            except Exception as exc:
                if busy_timeout is None:
                    raise ControllerError(
                        f"{doaction_service(call.arm)} did not come back within "
                        f"{service_wait:g} s after a failed call"
                    ) from exc
        service = doaction_service(call.arm)
        self.log_call(service, action=call.action, objects=list(call.objects))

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
        requests = [self.start(RobotCall(arm, "home", ()), wait) for arm in ARMS]
        for request in requests:
            request.done.wait(wait)
            if not request.success:
                self.log(f"home on the {request.call.arm} arm: {request.response or 'failed'}")

    # --- speech --------------------------------------------------------------------------------

    def say(self, sentence: str, wait: bool = True) -> None:
        def speak() -> None:
            try:
                self.log_call(SPEECH_SERVICE, mode=5, string=sentence)
                proxy = self.rospy.ServiceProxy(
                    SPEECH_SERVICE, self.speech_type, timeout=self.options.speech_timeout
                )
                result: list[Any] = []
                worker = threading.Thread(target=lambda: result.append(_speak(proxy, sentence)), daemon=True)
                worker.start()
                worker.join(self.options.speech_timeout)
                failed = worker.is_alive() or (result and isinstance(result[0], BaseException))
                self.log_io(
                    "reply",
                    service=SPEECH_SERVICE,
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
            self.rospy.set_param(SPEECH_CONTEXT_PARAM, context)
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
        self.rospy, self.planner, self.link, self.db, self.timer = rospy, planner, link, db, timer
        self.options, self.log = options, log
        self.decision_type = get_message_class(DECISION_TYPE)
        self.decisions = rospy.Publisher(DECISION_TOPIC, self.decision_type, queue_size=100)
        self.config_pub = rospy.Publisher(CONFIG_TOPIC, String, queue_size=1, latch=True)
        self.config_pub.publish(String(data=json.dumps(self.record_config(), sort_keys=True)))
        self.step = 0
        self.robot_actions = 0

    def record_config(self) -> dict[str, Any]:
        """The session config latched on the config topic (``recording.session_config``)."""
        return session_config(self.planner.record(), planner_code_digest(), self.db.left, self.db.right,
                              FINISHED_THRESHOLD)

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
            self.rospy.set_param(INTERNAL_RECOVERY_PARAM, True)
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
