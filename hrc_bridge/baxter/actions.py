"""The modular-furniture action provider's simulated robot, without any transport.

``Robot`` is the whole simulated robot side: the world, both arms and grippers, the in-process
perception, and one ``ArmController`` per arm (``arm_controller``: queue and state machine;
``motions``: the motion sequences; ``requests``: the DoAction vocabulary and request records) that
implements the original ``ArmCtrl`` / ``ArmPerceptionCtrl`` / modular ``LeftCtrl``/``RightCtrl``
behaviour:

- action DBs exactly as the original's ``list_actions`` (left: ``get, get_pass, home, pass,
  release``; right: ``cleanup, get, get_pass, hold_leg, hold_top, home, pass, release``), the
  object DBs of ``modular_furniture.launch``, the object-DB gate before the action check;
- the step sequences of 3.6, the response strings of ``DoAction`` and ``success`` semantics;
- the ArmState timeline of 3.3: ``{prev state, action, ""}`` at setAction, ``{WORKING, action,
  selected}``, optionally ``{KILLED, ...}``, then ``{DONE|ERROR, action, chosen}``;
- the reply comes at least 0.5 s after the request, as soon as the state is START/DONE/ERROR, so
  a failure replies while the internal recovery (``internal_recovery``) is still moving the arm.

Fixes of the original's bugs (each also named where it is implemented):

- **G14 concurrency**: a request to a busy arm no longer resets the running action's object and
  sub-state. Requests queue per arm (FIFO, at most ``QUEUE_LIMIT`` waiting) and each starts when
  the previous one, recovery included, has finished, which is what the original's thread join made
  clients wait for; a request beyond the queue limit gets ``success=false, "Action failed"`` at
  once. ``list_actions``/``list_objects`` are answered immediately and change nothing.
- **G5 hold timeouts**: ``hold_leg``/``hold_top`` honour the request's ids as the two cuff timeouts
  when two or more are given (supportive.py sends ``[60, 180]``), else 30 s / 180 s.
- **G13 stale detections**: each action starts with an empty list of visible ids, so a part that is
  no longer in the pool gives "No object detected" instead of a blind pick at its old position.
- Motion loops time out (``arm.MOTION_TIMEOUT``) instead of hanging forever.
- The electric gripper's ``close()`` is followed by a wait (at most 0.5 s) for the fingers to stop
  before the arm lifts: the real gripper closed faster than the arm started rising; in simulation
  the fingers would otherwise leave the object behind.

Adaptations to the simulated robot (not bugs of the original, but of its geometry):

- the modular left pass carries legs to (0.50, 0.90, 0.2) instead of (0.50, 0.93, 0.2), which our
  model's left arm cannot reach with the pool orientation (``LEG_DROP``);
- the screwdriver's grasp offsets are 0 (``_offsets``); the boxes' are the original's;
- at a ``pass`` the upper-cuff press is also the human taking the object: the simulated hand takes
  it from the gripper (``_hand_to_human``); boxes are put down on the table by the arm instead.

The simulated robot has no IR dropout, so ``No callback from the IR sensor`` only appears when the
IR fault is injected. Faults on demand (``Faults``): object not found, slipping grasp, IK failure,
each a probability per action, drawn from the robot's seeded RNG.

Everything runs in the simulation thread: ``Robot.step()`` drains the inbox (requests, button
presses) filled by other threads, advances each arm's action generator by one control tick and
steps the physics.
"""

from __future__ import annotations

import queue
import random
from collections.abc import Callable

from hrc_bridge.baxter.arm import Arm, IKSolver
from hrc_bridge.baxter.arm_controller import ArmController
from hrc_bridge.baxter.gripper import Gripper
from hrc_bridge.baxter.layout import WORKSPACE_SPOTS
from hrc_bridge.baxter.perception import PerceptionClient
from hrc_bridge.baxter.requests import (
    ACT_FAILED,
    ACT_KILLED,
    ACT_NOT_IN_DB,
    DEFAULT_OBJECTS,
    LIST_ACTIONS,
    LIST_OBJECTS,
    OBJ_NOT_IN_DB,
    Faults,
    Reply,
    Request,
    StateListener,
    Strikes,
    WaitListener,
)
from hrc_bridge.baxter.world import World

#: the request vocabulary users of ``Robot`` need, re-exported from ``requests``
__all__ = [
    "ACT_FAILED",
    "ACT_KILLED",
    "ACT_NOT_IN_DB",
    "DEFAULT_OBJECTS",
    "LIST_ACTIONS",
    "LIST_OBJECTS",
    "OBJ_NOT_IN_DB",
    "ArmController",
    "Faults",
    "Reply",
    "Robot",
]

class Robot:
    """The simulated robot side: world, arms, grippers, perception and both arm controllers."""

    def __init__(
        self,
        *,
        seed: int = 0,
        objects: dict[str, dict[str, int]] | None = None,
        faults: Faults | None = None,
        internal_recovery: Callable[[], bool] | None = None,
        sender: str = "/modular_action_provider",
        scene_seed: int | None = None,
    ) -> None:
        self.world = World(scene_seed=scene_seed)
        self.rng = random.Random(seed)
        self.faults = faults or Faults()
        self._internal_recovery = internal_recovery or (lambda: True)
        self.state_listeners: list[StateListener] = []
        self.wait_listeners: list[WaitListener] = []
        self.log_listeners: list[Callable[[str], None]] = []
        self.ik = IKSolver()
        self.arms = {side: Arm(self.world, side, self.ik) for side in ("left", "right")}
        self.grippers = {side: Gripper(self.world, side, sender) for side in ("left", "right")}
        self.perception = {side: PerceptionClient(self.world, side) for side in ("left", "right")}
        self.waits: dict[str, dict] = {"left": {}, "right": {}}
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        dbs = objects if objects is not None else DEFAULT_OBJECTS
        self.controllers = {side: ArmController(self, side, dbs.get(side, {})) for side in ("left", "right")}
        self.buttons = {(side, b): 0 for side in ("left", "right") for b in ("upper", "lower")}
        self.button_listeners: list[Callable[[str, str, int], None]] = []
        self._asleep = False  # quiescent and idle: steps only advance the clock until an input arrives
        self._still = False  # the last step moved nothing (no physics step)
        self._still_commands: tuple = ()  # ``_commands()`` when that was established

    @property
    def time(self) -> float:
        return self.world.time

    @property
    def asleep(self) -> bool:
        """True while nothing moves and no request is pending (steps only advance the clock)."""
        return self._asleep

    @property
    def still(self) -> bool:
        """True when the last step moved nothing (quiescent: only the clock advanced), busy or not."""
        return self._still

    def internal_recovery(self) -> bool:
        """The ``/action_provider/internal_recovery`` parameter, read at the start of every action."""
        try:
            return bool(self._internal_recovery())
        except Exception:
            return True

    def draw_faults(self, faults: Faults | None = None) -> Strikes:
        """Which faults strike this action (one draw per fault kind with a non-zero probability)."""
        f = faults or self.faults
        return Strikes(
            not_found=self.rng.random() < f.not_found if f.not_found else False,
            slip=self.rng.random() < f.slip if f.slip else False,
            ik=self.rng.random() < f.ik if f.ik else False,
            no_ir=self.rng.random() < f.no_ir if f.no_ir else False,
        )

    def log(self, text: str) -> None:
        """A line for the process log (failure reasons)."""
        for listener in self.log_listeners:
            listener(text)

    def notify_wait(self, side: str, info: dict) -> None:
        self.waits[side] = info
        for listener in self.wait_listeners:
            listener(side, info)

    # thread-safe entry points -------------------------------------------------------------------

    def request(
        self,
        side: str,
        action: str,
        objects: list[int],
        *,
        recovery: bool | None = None,
        faults: Faults | None = None,
    ) -> Reply:
        """Submit a DoAction request from any thread; the listings are answered at once."""
        controller = self.controllers[side]
        if action == LIST_ACTIONS:
            reply = Reply()
            reply.set(True, controller.list_actions())
            return reply
        if action == LIST_OBJECTS:
            reply = Reply()
            reply.set(True, controller.list_objects())
            return reply
        req = Request(action, list(objects), recovery=recovery, faults=faults)
        self._inbox.put(("request", side, req))
        return req.reply

    def press(self, side: str, button: str, state: int = 1) -> None:
        """A cuff button changes state (1 = pressed) from any thread: "upper" (OK) or "lower" (kill)."""
        if button not in ("upper", "lower") or side not in self.controllers:
            raise ValueError(f"unknown button {side}_{button}")
        self._inbox.put(("button", side, (button, int(state))))

    def human(self, op: str, name: str, target: tuple[float, float, float] | None = None) -> None:
        """The builder's hand moves an object (any thread): op "carry" to ``target`` or its spot."""
        self._inbox.put(("human", op, (name, target)))

    # simulation thread --------------------------------------------------------------------------

    def _drain(self) -> int:
        """Apply the inputs queued by other threads; returns how many there were."""
        count = 0
        while True:
            try:
                kind, a, b = self._inbox.get_nowait()
            except queue.Empty:
                return count
            count += 1
            if kind == "request":
                self.controllers[a].submit(b)
            elif kind == "button":
                button, state = b
                previous = self.buttons[(a, button)]
                self.buttons[(a, button)] = state
                for listener in self.button_listeners:
                    listener(a, button, state)
                if state == 1 and previous == 0:
                    if button == "lower":
                        self.controllers[a].kill()
                    else:
                        self.controllers[a].upper_pressed()
            elif kind == "human":
                name, target = b
                if name in self.world.objects and name not in self.world.holders:
                    spot = target if target is not None else WORKSPACE_SPOTS.get(name)
                    if spot is not None:
                        self.world.human_carry(name, spot)

    def _quiescent(self) -> bool:
        """True when nothing can move: arms at their goals and still, fingers settled, no human
        hand busy, every object at rest. Then a physics step would change nothing."""
        if self.world.hands:
            return False
        for side in ("left", "right"):
            arm, gripper = self.arms[side], self.grippers[side]
            if gripper.moving() or (gripper.sucking and gripper.held is None and gripper._attempt_left > 0):
                return False
            q = arm.joints()
            v = self.world.robot.velocities(arm.joint_names)
            if any(abs(a - b) > 2e-3 for a, b in zip(q, arm.goal, strict=True)) or any(
                abs(x) > 2e-3 for x in v
            ):
                return False
        return all(self.world.at_rest(name) for name in self.world.objects)

    def step(self) -> None:
        """One control period: inputs, the arm controllers, motors, grippers, physics.

        While nothing can move (``_quiescent``) the physics step is skipped and only the clock
        advances: waiting for the human costs almost no CPU.
        """
        inputs = self._drain()
        if inputs == 0 and self._asleep:
            self.world.advance()  # nothing happened and nothing moves: only the clock goes on
            return
        self._asleep = False
        for controller in self.controllers.values():
            controller.tick()
        if self._still and inputs == 0 and self._commands() == self._still_commands:
            # still, and no input or controller changed a command since the quiescence check: the
            # physics is in the state that check saw (no step since), so it still holds
            self.world.advance()
        else:
            for side in ("left", "right"):
                self.arms[side].tick()
                self.grippers[side].tick()
            self._still = self._quiescent()
            if not self._still:
                self.world.step()
                return
            self._still_commands = self._commands()
            self.world.advance()
        self._asleep = not any(c.busy() or c.queue or c._pending_reply for c in self.controllers.values())

    def _commands(self) -> tuple:
        """What the control ticks set and the physics reads: arm goals, finger and vacuum commands,
        grasps, the human's hands."""
        sig: list = [len(self.world.hands)]
        for side in ("left", "right"):
            g = self.grippers[side]
            sig += [tuple(self.arms[side].goal), g.finger, g.held, g.sucking, g.closing, g._attempt_left]
        return tuple(sig)

    def run_until(self, condition: Callable[[], bool], timeout: float) -> bool:
        """Step until ``condition()`` or ``timeout`` simulated seconds; returns the condition."""
        end = self.time + timeout
        while not condition():
            if self.time >= end:
                return False
            self.step()
        return True

    def close(self) -> None:
        self.world.close()
