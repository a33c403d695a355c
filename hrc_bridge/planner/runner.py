"""The planner as a running agent: :class:`PolicyRunner` (thread-safe, the paper's action and
observation names, background planning) and the constructors of searches and runners.

Background planning: while the robot executes an action the runner's thread searches below that
action (the original's async runner). It has a fixed budget per step (``background_iterations``)
and runs in batches without sleeping; :meth:`PolicyRunner.update` waits for the batch so that
decisions stay deterministic. ``deterministic=False`` instead searches until the observation
arrives (more planning, not reproducible).
"""

from __future__ import annotations

import copy
import threading
import time
from typing import Any

import numpy as np

from hrc_bridge.planner import record
from hrc_bridge.planner.config import PlannerConfig, SearchMode
from hrc_bridge.planner.faithful import FaithfulSearch
from hrc_bridge.planner.htm import HTM, load_task
from hrc_bridge.planner.improved import ImprovedSearch
from hrc_bridge.planner.search import Search
from hrc_bridge.planner.supportive import SupportiveParams, SupportivePOMDP, live_params

__all__ = ["SEARCHES", "PolicyRunner", "clone", "make_runner", "make_search"]

#: The search of each mode.
SEARCHES: dict[SearchMode, type[Search]] = {
    SearchMode.FAITHFUL: FaithfulSearch,
    SearchMode.IMPROVED: ImprovedSearch,
}


def make_search(model: SupportivePOMDP, config: PlannerConfig | None = None) -> Search:
    """The search of ``config``'s mode (:attr:`PlannerConfig.mode`) on ``model``."""
    config = config or PlannerConfig()
    return SEARCHES[config.mode](model, config)


class PolicyRunner:
    """Thread-safe planner with the paper's action/observation names and background planning."""

    def __init__(self, model: SupportivePOMDP, config: PlannerConfig | None = None):
        self.model = model
        self.config = config or PlannerConfig()
        self.planner = make_search(model, self.config)
        self._lock = threading.RLock()
        self._job = threading.Condition(self._lock)
        self._pending = 0  # background simulations still to run for this step
        self._forced: int | None = None
        self._open_ended = False
        self._thread: threading.Thread | None = None
        self._stop = False
        self.last_action: int | None = None
        self.step_index = 0
        self.history: list[tuple[str, str]] = []
        self.last_decision_cpu = 0.0
        self.last_decision_wall = 0.0
        self.background_done = 0

    # ------------------------------------------------------------------------------- lifecycle
    def warm_up(self, simulations: int | None = None) -> None:
        """Search at the start belief (the original's warm-up); ``config.warmup`` by default."""
        with self._lock:
            self.planner.search(self.config.warmup if simulations is None else simulations)

    def start(self) -> PolicyRunner:
        """Start the background planning thread (idempotent)."""
        with self._lock:
            if self._thread is None:
                self._stop = False
                self._thread = threading.Thread(target=self._loop, name="pomcp-background", daemon=True)
                self._thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the background thread (finishing its current batch)."""
        with self._lock:
            self._stop = True
            self._job.notify_all()
            t, self._thread = self._thread, None
        if t is not None:
            t.join(timeout)

    def __enter__(self) -> PolicyRunner:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _loop(self) -> None:
        batch = 8
        while True:
            with self._lock:
                while not self._stop and self._pending <= 0 and not self._open_ended:
                    self._job.wait(1.0)
                if self._stop:
                    return
                n = batch if self._open_ended else min(batch, self._pending)
                self.planner.search(n, self._forced)
                self.background_done += n
                if not self._open_ended:
                    self._pending -= n
                    if self._pending <= 0:
                        self._job.notify_all()
            # the lock is released between batches so that readers and update() get in

    def _drain(self) -> None:
        """Finish this step's background budget (in this thread if no background thread runs)."""
        with self._lock:
            self._open_ended = False
            if self._thread is None or not self._thread.is_alive():
                if self._pending > 0:
                    self.planner.search(self._pending, self._forced)
                    self.background_done += self._pending
                self._pending = 0
                return
            while self._pending > 0:
                self._job.wait(1.0)

    # ---------------------------------------------------------------------------- deciding
    def get_action(self) -> str:
        """Plan and return the next action name; background search then explores below it."""
        with self._lock:
            self._drain()
            t0, w0 = time.process_time(), time.perf_counter()
            a = self.planner.get_action()
            self.last_decision_cpu = time.process_time() - t0
            self.last_decision_wall = time.perf_counter() - w0
            self.last_action = a
            if self.config.background_iterations > 0:
                self._forced = a
                if self.config.deterministic:
                    self._pending = self.config.background_iterations
                else:
                    self._open_ended = True
                self._job.notify_all()
            return self.model.actions[a]

    def update(self, observation: str, action: str | None = None) -> None:
        """Tell the planner what the last action (or ``action``) observed."""
        o = self.model.observation_index(observation)
        with self._lock:
            if action is not None:
                a = self.model.action_index(action)
            elif self.last_action is None:
                raise ValueError("update() before get_action(): no action to attach the observation to")
            else:
                a = self.last_action
            self._drain()
            self._forced = None
            self.planner.step(a, o)
            self.history.append((self.model.actions[a], observation))
            self.step_index += 1
            self.last_action = None

    def reset(self) -> None:
        with self._lock:
            self._drain()
            self._forced = None
            self.planner.reset()
            self.history = []
            self.step_index = 0
            self.last_action = None

    # ------------------------------------------------------------------------------ reading
    @property
    def p_preference(self) -> float:
        with self._lock:
            return self.planner.p_preference

    @property
    def htm_belief(self) -> dict[str, float]:
        with self._lock:
            return self.planner.htm_belief()

    @property
    def p_finished(self) -> float:
        with self._lock:
            return self.planner.p_finished

    @property
    def belief(self) -> np.ndarray:
        with self._lock:
            return self.planner.real_belief().copy()

    def decision_info(self) -> dict[str, Any]:
        """What the controller logs/publishes per decision."""
        with self._lock:
            return {"step": self.step_index, "history": [list(h) for h in self.history],
                    "p_preference": self.planner.p_preference, "p_finished": self.planner.p_finished,
                    "htm_belief": self.planner.htm_belief(),
                    "planning_cpu_s": self.last_decision_cpu, "planning_wall_s": self.last_decision_wall,
                    "simulations": self.planner.n_simulations}

    # ---------------------------------------------------------------------- serialisation
    def to_dict(self) -> dict[str, Any]:
        """The planner record (:mod:`hrc_bridge.planner.record`): task, model, search, history."""
        with self._lock:
            return record.encode(self.model, self.config, self.history)

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> PolicyRunner:
        """A fresh runner (same seed, no history) from a planner record; ``RecordError`` if bad."""
        return cls(*record.decode(doc))


def make_runner(task: str | HTM = "live", faithful: bool = False, seed: int = 0,
                params: SupportiveParams | None = None, **overrides: Any) -> PolicyRunner:
    """A runner for a shipped task name, an HTM JSON path or an :class:`HTM`; live settings."""
    htm = task if isinstance(task, HTM) else load_task(task)
    if params is None:
        params = live_params() if htm.name == "live" else SupportiveParams()
    model = SupportivePOMDP(htm, params, faithful=faithful)
    return PolicyRunner(model, PlannerConfig.live(faithful=faithful, seed=seed, **overrides))


def clone(planner: Search) -> Search:
    """An independent copy (tree, beliefs, generators)."""
    return copy.deepcopy(planner)
