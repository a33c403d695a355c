"""``hrc-bridge builder``: the simulated human partner (node ``/builder``).

The participant of the supportive experiment, built from the task the planner models
(``hrc_bridge.planner.htm.live_task``): the live HTM is ``for leg i in 0..3: AssembleLeg(leg i),
AssembleLegToTop(leg i, bring_top = (i == 0))``. Each subtask needs its parts and tools in the workspace:

=======================  ==============================================  =====  ==========
subtask                  needs (original object names)                   hold   duration
=======================  ==============================================  =====  ==========
Assemble leg i           brackets_box (joints), a leg (consumed),        H      ``--leg-time``
                         screwdriver, screws_box
Assemble leg i to top    [table_top on the first], screwdriver,          V      ``--top-time``
                         screws_box
=======================  ==============================================  =====  ==========

Behaviour, all in simulated time (``/clock``) and seeded (``--seed``):

- **Parts and tools.** At the start of a subtask the builder checks ``/sim/objects``. What is missing
  it fetches itself, once the robot is not helping: while an arm is WORKING on a ``get``,
  ``get_pass`` or ``pass`` (bringing something: the missing object or another one, which may be
  followed by the missing one), and for ``--grace`` seconds after the last such action, it waits,
  at most ``--patience`` seconds since the last of its needs arrived. This is the paper's model,
  where the human fetches what is missing at the subtask transition, when the robot stops
  bringing. (A builder that fetched at once emptied the pools under the planner, whose next
  ``bring`` then found nothing: "No object detected" for the brackets box at step 3 of every demo
  run.) A fetch takes ``--fetch-time`` seconds, after which its hand carries the object from the
  pool to the workspace (``/sim/human``), never while the robot arm of that pool is picking there,
  and not at all if the robot has brought it (or is bringing it) meanwhile.
- **Taking what the robot passes.** When an arm waits at a ``pass`` (``/sim/<arm>/waiting``), the
  builder presses that arm's upper cuff after ``--reaction`` seconds: the robot's hand-over, "the
  human took it" (the robot's simulation moves the object to the workspace).
- **Holds.** Condition ``A`` wants holds: when the right arm waits at ``hold_start`` the builder
  presses the upper cuff (it puts the part in the gripper), and presses again when the robot waits
  at ``hold_end`` once the current subtask is finished. Condition ``B`` does not want holds: it
  presses the **lower** cuff (kill), the paper's error signal, which makes the robot's hold fail.
- **Speech.** It hears the robot on ``/svox_tts/speech_output`` and answers on
  ``/speech_to_text/transcript`` (``ros_speech2text/transcript``) after ``--answer-delay``:
  "Tell me when you are done." -> "I'm done" when its current subtask is finished (at once if it has
  none in progress); "Do you want me to hold?" -> "Yes" (A) or "No" (B). With ``--repeat-answers``
  it says each answer twice, ``--repeat-gap`` apart (for a planner that discards the first answer,
  as the original supportive.py does, bug G9).
- Presses go to ``/sim/digital_io/<arm>_<upper|lower>_button/state`` (the robot merges them into
  ``/robot/digital_io/...``); its progress is published on ``/builder/state`` (std_msgs/String
  JSON, latched: subtask index and name, phase, objects fetched, holds accepted/refused).

It exits 0 after the last subtask when ``--exit-when-done`` is given, else keeps answering.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import threading
import time
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Any

from hrc_bridge import rospy
from hrc_bridge.baxter.layout import ASSEMBLY_SPOTS
from hrc_bridge.msg import Time, get_message_class

LEGS = ("leg_1", "leg_2", "leg_3", "leg_4")
PARTS = (*LEGS, "table_top")
ASK_DONE = "Tell me when you are done."
ASK_HOLD = "Do you want me to hold?"
#: actions by which the robot brings the builder something
BRINGING = ("get", "get_pass", "pass")


@dataclass(frozen=True)
class Subtask:
    """One leaf of the live HTM."""

    name: str
    needs: tuple[str, ...]  # object names; "leg" = any leg not yet assembled
    hold: str  # "h" (hold_leg) or "v" (hold_top)
    leg: int


def live_htm() -> list[Subtask]:
    """The 8 subtasks of the supportive experiment, in order."""
    tasks = []
    for i in range(4):
        tasks.append(
            Subtask(f"Assemble leg-{i}", ("brackets_box", "leg", "screwdriver", "screws_box"), "h", i)
        )
        top = ("table_top",) if i == 0 else ()
        tasks.append(Subtask(f"Assemble leg-{i} to top", (*top, "screwdriver", "screws_box"), "v", i))
    return tasks


#: the subtask after which each tool is no longer needed (index into ``live_htm()``)
TOOL_LAST_USE = {"brackets_box": 6, "screwdriver": 7, "screws_box": 7}
#: the hold that helps each kind of subtask (``Subtask.hold``)
HOLD_ACTIONS = {"h": "hold_leg", "v": "hold_top"}


@dataclass
class Settings:
    """The human model's parameters (all times in sim seconds; every one a command-line flag).

    Attributes:
        condition: "A" wants holds, "B" does not.
        seed: seeds the duration jitter.
        leg_time: work of "Assemble leg i" without help.
        top_time: work of "Assemble leg i to top" without help.
        fetch_time: the walk to a pool and back for a part or tool the robot did not bring (a
            brought one costs nothing).
        hold_saving: the fraction of a subtask's work she saves while a wanted hold of that
            subtask's kind (hold_leg for a leg, hold_top for leg-to-top) is in place: she screws
            hands-free instead of steadying the part, so work goes ``1 / (1 - hold_saving)`` times
            faster for as long as the part is in the gripper. Sized in docs/decisions.md.
        refuse_time: an unwanted hold (Condition B) stops her work: she turns to the arm, presses
            the lower cuff (the error signal) and turns back; on top of that she waits, not
            working, until the arm has left (its hold action is over).
        clutter_time: per subtask, per tool lying on the table after its last use
            (``TOOL_LAST_USE``): the time she loses working around it, until someone clears it.
        reaction: before pressing a cuff button.
        answer_delay: before answering a question.
        patience: how long she waits for an object the robot is bringing before fetching it.
        grace: after the robot's last bring (get, get_pass, pass) before she fetches.
        jitter: relative random variation of every duration (uniform, +-).
        repeat_answers: say every answer twice, ``repeat_gap`` apart.
        repeat_gap: see ``repeat_answers``.
    """

    condition: str = "A"
    seed: int = 0
    leg_time: float = 45.0
    top_time: float = 30.0
    fetch_time: float = 20.0
    hold_saving: float = 0.3
    refuse_time: float = 5.0
    clutter_time: float = 8.0
    reaction: float = 1.0
    answer_delay: float = 1.5
    patience: float = 60.0
    grace: float = 10.0
    jitter: float = 0.15
    repeat_answers: bool = False
    repeat_gap: float = 11.0


@dataclass
class BuilderState:
    """What the builder knows and has done (published on /builder/state)."""

    subtask: int = 0
    phase: str = "starting"
    assembled: list[str] = field(default_factory=list)
    fetched: list[str] = field(default_factory=list)
    holds_accepted: int = 0
    holds_refused: int = 0
    taken: list[str] = field(default_factory=list)
    done: bool = False
    started_at: float = 0.0  # sim time she began the first subtask
    finished_at: float = 0.0  # sim time she finished the last one
    work_time: float = 0.0  # sim s spent working on subtasks (assembling)
    fetch_time: float = 0.0  # sim s spent fetching what the robot did not bring
    hold_lost: float = 0.0  # sim s her work stood still because of unwanted holds
    hold_saved: float = 0.0  # sim s of unaided work that wanted holds saved her
    clutter_time: float = 0.0  # sim s lost working around tools left on the table


class Builder:
    """The simulated human: a cooperative loop over simulated time (10 Hz)."""

    def __init__(self, rospy: Any, settings: Settings) -> None:
        self.rospy = rospy
        self.s = settings
        self.rng = random.Random(settings.seed)
        self.state = BuilderState()
        self.tasks = live_htm()
        self._lock = threading.Lock()
        self._now = 0.0
        self._clock_seen = threading.Event()
        self.objects: dict[str, str] = {}
        self.waiting: dict[str, dict] = {"left": {}, "right": {}}
        self.arm_state: dict[str, tuple[str, str, str]] = {"left": ("", "", ""), "right": ("", "", "")}
        self._heard: list[str] = []
        self._answers: list[tuple[float, str]] = []  # (due time, text)
        self._reflex_due: dict[str, tuple[float, str]] = {}  # arm -> (due, "upper"|"lower") for a wait
        self._handled_waits: set[tuple[str, str, float]] = set()
        self.task_done_flag = False  # the current subtask's work is finished
        self._pending_done = False  # "Tell me when you are done." heard, not answered yet
        self._received_since_wait: dict[str, float] = {}  # arm -> sim time its last wait arrived
        self._refuse_until = 0.0  # sim time until which she is busy signalling an unwanted hold
        # every piece of state the callbacks use exists above: a latched topic may call back at once
        M = get_message_class
        String = M("std_msgs/String")
        rospy.Subscriber("/clock", M("rosgraph_msgs/Clock"), self._on_clock, queue_size=1)
        rospy.Subscriber("/sim/objects", String, self._on_objects, queue_size=1)
        for arm in ("left", "right"):
            rospy.Subscriber(
                f"/sim/{arm}/waiting", String, lambda m, a=arm: self._on_wait(a, m), queue_size=5
            )
            rospy.Subscriber(
                f"/action_provider/{arm}/state",
                M("human_robot_collaboration_msgs/ArmState"),
                lambda m, a=arm: self._on_arm(a, m),
                queue_size=5,
            )
        rospy.Subscriber("/svox_tts/speech_output", String, self._on_speech, queue_size=10)
        DIO = M("baxter_core_msgs/DigitalIOState")
        self.pub_button = {
            (a, b): rospy.Publisher(f"/sim/digital_io/{a}_{b}_button/state", DIO, queue_size=10)
            for a in ("left", "right")
            for b in ("upper", "lower")
        }
        self.pub_human = rospy.Publisher("/sim/human", String, queue_size=10)
        self.pub_transcript = rospy.Publisher(
            "/speech_to_text/transcript", M("ros_speech2text/transcript"), queue_size=10
        )
        self.pub_state = rospy.Publisher("/builder/state", String, latch=True, queue_size=1)

    # inputs -------------------------------------------------------------------------------------

    def _on_clock(self, m: Any) -> None:
        self._now = m.clock.to_sec()
        self._clock_seen.set()

    def _on_objects(self, m: Any) -> None:
        try:
            data = json.loads(m.data)
        except ValueError:
            return
        with self._lock:
            self.objects = {str(k): str(v) for k, v in data.items()}

    def _on_wait(self, arm: str, m: Any) -> None:
        try:
            info = json.loads(m.data)
        except ValueError:
            return
        with self._lock:
            self.waiting[arm] = info if isinstance(info, dict) else {}
            self._received_since_wait[arm] = self._now

    def _on_arm(self, arm: str, m: Any) -> None:
        with self._lock:
            self.arm_state[arm] = (m.state, m.action, m.object)

    def _on_speech(self, m: Any) -> None:
        with self._lock:
            self._heard.append(m.data)

    # outputs ------------------------------------------------------------------------------------

    def now(self) -> float:
        return self._now

    def press(self, arm: str, button: str) -> None:
        DIO = get_message_class("baxter_core_msgs/DigitalIOState")
        pub = self.pub_button[(arm, button)]
        pub.publish(DIO(state=1, isInputOnly=True))
        pub.publish(DIO(state=0, isInputOnly=True))

    def say(self, text: str) -> None:
        T = get_message_class("ros_speech2text/transcript")
        now = Time.from_sec(self.now())
        duration = 0.3 + 0.08 * len(text)
        msg = T(
            start_time=Time.from_sec(max(0.0, self.now() - duration)),
            end_time=now,
            received_time=now,
            transcript=text,
            confidence=0.95,
        )
        msg.speech_duration = msg.end_time - msg.start_time
        self.pub_transcript.publish(msg)

    def carry(self, name: str, to: tuple[float, float, float] | None = None) -> None:
        cmd: dict[str, Any] = {"op": "carry", "object": name}
        if to is not None:
            cmd["to"] = list(to)
        self.pub_human.publish(get_message_class("std_msgs/String")(data=json.dumps(cmd)))

    def publish_state(self) -> None:
        st = self.state
        task = self.tasks[st.subtask].name if st.subtask < len(self.tasks) else ""
        data = {
            "subtask": st.subtask,
            "name": task,
            "phase": st.phase,
            "assembled": st.assembled,
            "fetched": st.fetched,
            "taken": st.taken,
            "holds_accepted": st.holds_accepted,
            "holds_refused": st.holds_refused,
            "done": st.done,
            "condition": self.s.condition,
            "time": round(self.now(), 3),
            "started_at": round(st.started_at, 3),
            "finished_at": round(st.finished_at, 3),
            "work_time": round(st.work_time, 3),
            "fetch_time": round(st.fetch_time, 3),
            "hold_lost": round(st.hold_lost, 3),
            "hold_saved": round(st.hold_saved, 3),
            "clutter_time": round(st.clutter_time, 3),
        }
        self.pub_state.publish(get_message_class("std_msgs/String")(data=json.dumps(data, sort_keys=True)))

    # reflexes: passes, holds, questions ----------------------------------------------------------

    def _jitter(self, t: float) -> float:
        return max(0.0, t * (1.0 + self.rng.uniform(-self.s.jitter, self.s.jitter)))

    def _reflexes(self) -> None:
        now = self.now()
        with self._lock:
            waits = {a: dict(w) for a, w in self.waiting.items()}
            heard, self._heard = self._heard, []
        for arm, info in waits.items():
            what = info.get("wait")
            if not what:
                self._reflex_due.pop(arm, None)
                continue
            key = (arm, what, self._received_since_wait.get(arm, 0.0))
            if key in self._handled_waits:
                continue
            if arm not in self._reflex_due:
                if what == "pass":
                    self._reflex_due[arm] = (now + self._jitter(self.s.reaction), "upper")
                elif what == "hold_start":
                    button = "upper" if self.s.condition == "A" else "lower"
                    self._reflex_due[arm] = (now + self._jitter(self.s.reaction), button)
                elif what == "hold_end":
                    if not self.task_done_flag:
                        continue  # release the hold when the current subtask is finished
                    self._reflex_due[arm] = (now + self._jitter(self.s.reaction), "upper")
            due, button = self._reflex_due[arm]
            if now >= due:
                self.press(arm, button)
                self._handled_waits.add(key)
                del self._reflex_due[arm]
                if what == "pass":
                    self.state.taken.append(info.get("object", ""))
                elif what == "hold_start":
                    if button == "upper":
                        self.state.holds_accepted += 1
                    else:
                        self.state.holds_refused += 1
                        self._refuse_until = now + self._jitter(self.s.refuse_time)
                self.publish_state()
        for text in heard:
            if text.strip() == ASK_HOLD:
                answer = "Yes" if self.s.condition == "A" else "No"
                self._queue_answer(now + self._jitter(self.s.answer_delay), answer)
            elif text.strip() == ASK_DONE:
                self._pending_done = True
        if self._pending_done and (
            self.task_done_flag or self.state.done or self.state.phase in ("starting",)
        ):
            self._pending_done = False
            self._queue_answer(now + self._jitter(self.s.answer_delay), "I'm done")
        ready = [a for a in self._answers if a[0] <= now]
        for item in ready:
            self._answers.remove(item)
            self.say(item[1])

    def _queue_answer(self, due: float, text: str) -> None:
        self._answers.append((due, text))
        if self.s.repeat_answers:
            self._answers.append((due + self.s.repeat_gap, text))

    # the task -----------------------------------------------------------------------------------

    def _present(self, name: str) -> bool:
        """On the workspace, or her part in the right gripper for a hold (legs and the top are
        left-arm objects: only a hold puts them in the right gripper)."""
        where = self.objects.get(name)
        return where == "workspace" or (where == "right_gripper" and name in PARTS)

    def _free_legs(self) -> list[str]:
        return [leg for leg in LEGS if self._present(leg) and leg not in self.state.assembled]

    def _robot_bringing(self, need: str | None = None) -> bool:
        """An arm is bringing ``need`` (a get_pass of it), or anything at all (``need`` None)."""
        for state, action, obj in self.arm_state.values():
            if state != "WORKING":
                continue
            if need is None and action in BRINGING:
                return True
            if action == "get_pass" and (obj == need or (need == "leg" and obj.startswith("leg_"))):
                return True
        return False

    def _missing(self, task: Subtask) -> list[str]:
        with self._lock:
            return [n for n in task.needs if not (self._free_legs() if n == "leg" else self._present(n))]

    def _sleep(self, seconds: float) -> Generator[None, None, None]:
        end = self.now() + seconds
        while self.now() < end:
            yield

    def _fetch(self, need: str) -> Generator[None, None, bool]:
        """The human gets ``need`` itself: ``fetch_time``, then its hand brings it to the workspace."""
        if need == "leg":
            with self._lock:
                candidates = [
                    leg
                    for leg in LEGS
                    if leg not in self.state.assembled and self.objects.get(leg) == "left_pool"
                ]
            if not candidates:
                return False
            name = candidates[0]
        else:
            name = need
            with self._lock:
                where = self.objects.get(name, "")
            if where in ("left_gripper", "right_gripper", "human"):
                return False
        self.state.phase = f"fetching {name}"
        self.publish_state()
        started = self.now()
        try:
            result = yield from self._fetch_walk(name, need)
        finally:
            self.state.fetch_time += self.now() - started
        return result

    def _fetch_walk(self, name: str, need: str) -> Generator[None, None, bool]:
        yield from self._sleep(self._jitter(self.s.fetch_time))
        # never reach into a pool while the robot arm of that pool picks there
        pool_arm = {"left_pool": "left", "right_pool": "right"}
        while True:
            with self._lock:
                where = self.objects.get(name, "")
                arm = pool_arm.get(where)
                state, action, _ = self.arm_state[arm] if arm else ("", "", "")
                busy = state == "WORKING" and action in ("get", "get_pass", "cleanup")
                bringing = self._robot_bringing(need)
            if where == "workspace":
                return True  # the robot brought it meanwhile
            if bringing or where in ("left_gripper", "right_gripper", "human"):
                return False  # on its way, or in a hand: look again
            if not busy:
                break
            yield
        self.carry(name)
        self.state.fetched.append(name)
        end = self.now() + 15.0
        while self.now() < end and not self._present(name):
            yield
        return self._present(name)

    def _gather(self, task: Subtask) -> Generator[None, None, None]:
        waited_since: dict[str, float] = {}
        start = last_help = self.now()
        left = len(task.needs)
        while True:
            missing = self._missing(task)
            if not missing:
                return
            need = missing[0]
            now = self.now()
            if len(missing) < left:  # something arrived: her patience starts again
                left, start = len(missing), now
            with self._lock:
                bringing_need, helping = self._robot_bringing(need), self._robot_bringing()
            if helping:
                last_help = now
            if bringing_need:
                since = waited_since.setdefault(need, now)
                if now - since < self.s.patience:
                    self.state.phase = f"waiting for {need}"
                    yield
                    continue
            elif now - last_help < self.s.grace and now - start < self.s.patience:
                self.state.phase = "waiting for the robot"
                yield
                continue
            ok = yield from self._fetch(need)
            if not ok:
                yield  # somebody else has it right now: look again

    def _run_task(self) -> Generator[None, None, None]:
        self.state.started_at = self.now()
        for index, task in enumerate(self.tasks):
            self.state.subtask = index
            self.task_done_flag = False
            self.state.phase = "gathering"
            self.publish_state()
            yield from self._gather(task)
            self.state.phase = "working"
            self.publish_state()
            with self._lock:
                leg = self._free_legs()[0] if "leg" in task.needs and self._free_legs() else None
            base = self.s.leg_time if task.hold == "h" else self.s.top_time
            yield from self._work(task, self._jitter(base))
            clutter = self._clutter(index)
            if clutter:
                self.state.phase = "working around tools left on the table"
                started = self.now()
                yield from self._sleep(self._jitter(self.s.clutter_time) * clutter)
                self.state.clutter_time += self.now() - started
            self.task_done_flag = True
            self.state.phase = "finished subtask"
            self.publish_state()
            if leg is not None:
                # a held leg leaves the gripper when she presses at hold_end (task_done_flag)
                end = self.now() + 10.0
                while self.now() < end and self.objects.get(leg) == "right_gripper":
                    yield
                self.state.assembled.append(leg)
                self.carry(leg, ASSEMBLY_SPOTS[leg])
            yield from self._sleep(0.5)
        self.state.done = True
        self.state.finished_at = self.now()
        self.state.subtask = len(self.tasks)
        self.state.phase = "done"
        self.task_done_flag = True
        self.publish_state()

    def _held_for(self, task: Subtask) -> bool:
        """A wanted hold of this subtask's kind is in place: the part is in the right gripper."""
        if self.s.condition != "A":
            return False
        with self._lock:
            info = self.waiting["right"]
        return info.get("wait") == "hold_end" and info.get("action") == HOLD_ACTIONS[task.hold]

    def _interrupted(self) -> bool:
        """An unwanted hold stops her work: from the arm's hold until it has left, and while she
        signals it (``refuse_time``)."""
        if self.s.condition == "A":
            return False
        if self.now() < self._refuse_until:
            return True
        with self._lock:
            state, action, _ = self.arm_state["right"]
        return state == "WORKING" and action.startswith("hold")

    def _work(self, task: Subtask, duration: float) -> Generator[None, None, None]:
        """``duration`` of unaided work, faster while held, standing still while interrupted."""
        left = duration
        last = self.now()
        while left > 1e-9:
            yield
            now = self.now()
            dt, last = now - last, now
            if self._interrupted():
                self.state.hold_lost += dt
                continue
            rate = 1.0 / (1.0 - self.s.hold_saving) if self._held_for(task) else 1.0
            done = min(left, dt * rate)
            self.state.work_time += done / rate
            self.state.hold_saved += done - done / rate
            left -= done

    def _clutter(self, index: int) -> int:
        """How many tools lie on the table though their last subtask is before ``index``."""
        with self._lock:
            return sum(1 for tool, last in TOOL_LAST_USE.items() if last < index and self._present(tool))

    def run(self, exit_when_done: bool, timeout: float) -> int:
        """Run until done (with ``exit_when_done``) or shutdown; 1 if /clock never arrives."""
        if not self._clock_seen.wait(timeout):
            print(
                f"hrc-bridge builder: no /clock within {timeout:g} s (is the robot running?)", file=sys.stderr
            )
            return 1
        self.publish_state()
        task = self._run_task()
        last = -1.0
        finished = False
        while not self.rospy.is_shutdown():
            now = self.now()
            if now != last:
                last = now
                self._reflexes()
                if not finished:
                    try:
                        next(task)
                    except StopIteration:
                        finished = True
                if finished and exit_when_done and not self._answers:
                    return 0
            time.sleep(0.002)
        return 0


def build_parser() -> argparse.ArgumentParser:
    d = Settings()
    parser = argparse.ArgumentParser(
        prog="hrc-bridge builder",
        description="The simulated human builder of the supportive experiment (node /builder).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--condition",
        choices=("A", "B"),
        default=d.condition,
        help="A: wants the robot to hold; B: does not (presses the lower cuff on a hold)",
    )
    parser.add_argument("--seed", type=int, default=d.seed, help="seed of the duration jitter")
    parser.add_argument("--leg-time", type=float, default=d.leg_time, help="sim s to assemble a leg")
    parser.add_argument(
        "--top-time", type=float, default=d.top_time, help="sim s to assemble a leg to the top"
    )
    parser.add_argument(
        "--fetch-time", type=float, default=d.fetch_time, help="sim s to fetch a missing object"
    )
    parser.add_argument(
        "--hold-saving",
        type=float,
        default=d.hold_saving,
        help="fraction of a subtask's work saved while a wanted hold of its kind is in place (A)",
    )
    parser.add_argument(
        "--refuse-time",
        type=float,
        default=d.refuse_time,
        help="sim s an unwanted hold (B) costs her to signal it, besides waiting for the arm to leave",
    )
    parser.add_argument(
        "--clutter-time",
        type=float,
        default=d.clutter_time,
        help="sim s per subtask per tool left on the table after its last use",
    )
    parser.add_argument(
        "--reaction", type=float, default=d.reaction, help="sim s before pressing a cuff button"
    )
    parser.add_argument("--answer-delay", type=float, default=d.answer_delay, help="sim s before answering")
    parser.add_argument(
        "--patience",
        type=float,
        default=d.patience,
        help="sim s to wait for an object the robot is bringing before fetching it",
    )
    parser.add_argument(
        "--grace",
        type=float,
        default=d.grace,
        help="sim s after the robot's last bring (get, get_pass, pass) before fetching a missing object",
    )
    parser.add_argument(
        "--jitter", type=float, default=d.jitter, help="relative random variation of durations"
    )
    parser.add_argument("--repeat-answers", action="store_true", help="say every answer twice")
    parser.add_argument(
        "--repeat-gap", type=float, default=d.repeat_gap, help="sim s between the two answers"
    )
    parser.add_argument("--exit-when-done", action="store_true", help="exit after the last subtask")
    parser.add_argument("--clock-timeout", type=float, default=60.0, help="wall s to wait for /clock")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the builder node."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_argv = [a for a in argv if ":=" in a]
    args = build_parser().parse_args([a for a in argv if ":=" not in a])
    for name in (
        "leg_time",
        "top_time",
        "fetch_time",
        "refuse_time",
        "clutter_time",
        "reaction",
        "answer_delay",
        "patience",
        "grace",
        "repeat_gap",
    ):
        if getattr(args, name) < 0:
            print(f"hrc-bridge builder: --{name.replace('_', '-')} must be >= 0", file=sys.stderr)
            return 2
    if not 0 <= args.hold_saving < 1:
        print("hrc-bridge builder: --hold-saving must be in [0, 1)", file=sys.stderr)
        return 2
    if not 0 <= args.jitter < 1:
        print("hrc-bridge builder: --jitter must be in [0, 1)", file=sys.stderr)
        return 2
    settings = Settings(**{k: v for k, v in vars(args).items() if k in Settings.__dataclass_fields__})
    rospy.init_node("builder", argv=ros_argv, disable_signals=True)
    builder = Builder(rospy, settings)
    try:
        return builder.run(args.exit_when_done, args.clock_timeout)
    except KeyboardInterrupt:
        return 0
    finally:
        rospy.signal_shutdown("builder stopped")
