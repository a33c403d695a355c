"""The one front end of the supportive planner: what the controller node, ``regress`` and
``evaluate`` drive.

:class:`Planner` wraps a :class:`~hrc_bridge.planner.pomcp.PolicyRunner` with the calls a session
makes (choose, update, p_H, P(finished), the HTM belief) and builds it either for the live task
(:meth:`Planner.create`, optionally on the user's own HTM JSON) or from a planner record
(:meth:`Planner.from_record`, :mod:`hrc_bridge.planner.record`). :func:`replay` is the one loop
that re-plans a recorded sequence of decisions and reports the first one that departs.

Decisions are computed synchronously with a fixed number of iterations, so a session is a pure
function of the record (task, parameters, seed) and the observations: what ``regress`` relies on.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from hrc_bridge.planner import pomcp, record
from hrc_bridge.planner.htm import HTM
from hrc_bridge.planner.supportive import experiment_params

__all__ = [
    "Difference",
    "HistoryStep",
    "Planner",
    "RecordedStep",
    "ReplayResult",
    "history_steps",
    "planner_code_digest",
    "replay",
]

#: The modules whose code decides what the planner does (the digest of a record's code).
_DECIDING_MODULES = ("htm.py", "supportive.py", "belief.py", "config.py", "rollout.py", "search.py",
                     "faithful.py", "improved.py", "runner.py", "record.py")


def planner_code_digest() -> str:
    """SHA-256 (16 hex digits) of the planner library's deciding source.

    A recorded session replays identically only on the same planner code, so a session names the
    code it was made with; ``regress`` mentions a change of it next to a difference.
    """
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for name in _DECIDING_MODULES:
        path = root / name
        digest.update(name.encode() + b"\0" + (path.read_bytes() if path.is_file() else b""))
    return digest.hexdigest()[:16]


class Planner:
    """The supportive planner as a session drives it: choose, update, report, record.

    Args:
        runner: the planner underneath (its background thread is started by :meth:`start`).
    """

    def __init__(self, runner: pomcp.PolicyRunner):
        self.runner = runner
        self.history: list[str] = []  # flat, alternating action and observation (the timer log's)

    @classmethod
    def create(
        cls,
        faithful: bool = False,
        seed: int = 0,
        overrides: Mapping[str, Any] | None = None,
        task: HTM | None = None,
    ) -> Planner:
        """The live robot's planner with parameter overrides.

        Default mode plans the paper's experiment
        (:func:`~hrc_bridge.planner.supportive.experiment_params`), faithful mode the original
        script's model and settings. ``task`` replaces the live task by the user's own HTM (its
        model parameters stay those of the live task).

        Raises:
            RecordError: an unknown parameter or a value of the wrong type in ``overrides``.
            ValueError: a value out of its range (e.g. ``iterations=0``).
        """
        params = None if faithful else experiment_params()
        doc = pomcp.make_runner(task or "live", faithful=faithful, seed=seed, params=params).to_dict()
        return cls.from_record(doc, overrides)

    @classmethod
    def from_record(cls, doc: Mapping[str, Any], overrides: Mapping[str, Any] | None = None) -> Planner:
        """A fresh planner from a planner record (same seed: same decisions), with overrides.

        Raises:
            RecordError: not a planner record, or a bad override.
            ValueError: an override out of its range.
        """
        return cls(pomcp.PolicyRunner.from_dict(record.apply_overrides(doc, overrides or {})))

    def record(self) -> dict[str, Any]:
        """The planner record (task, model parameters, search parameters, seed), no history."""
        return record.encode(self.runner.model, self.runner.config)

    @property
    def faithful(self) -> bool:
        return bool(self.runner.config.faithful)

    @property
    def seed(self) -> int:
        return int(self.runner.config.seed)

    def warm_up(self) -> None:
        """Search at the start belief (``config.warmup`` simulations)."""
        self.runner.warm_up()

    def start(self) -> None:
        """Plan in the background while the robot acts (a fixed budget: decisions stay reproducible)."""
        self.runner.start()

    def stop(self) -> None:
        self.runner.stop()

    def choose(self) -> tuple[str, float]:
        """The next action and the wall seconds it took to decide."""
        start = time.perf_counter()
        action = self.runner.get_action()
        return action, time.perf_counter() - start

    def update(self, action: str, observation: str) -> None:
        """Tell the planner what ``action`` observed (``none``, ``fail``, ``not-found``, ...)."""
        self.runner.update(observation, action)
        self.history += [action, observation]

    @property
    def p_h(self) -> float:
        """P(the human wants holds), the paper's p_H."""
        return float(self.runner.p_preference)

    @property
    def p_finished(self) -> float:
        return float(self.runner.p_finished)

    def htm_belief(self) -> tuple[list[str], list[float]]:
        """The HTM node names and their probabilities."""
        belief = self.runner.htm_belief
        return list(belief), [float(v) for v in belief.values()]

    def belief(self) -> list[float]:
        return [float(v) for v in self.runner.belief]


class RecordedStep(Protocol):
    """One recorded decision, as :func:`replay` reads it (p_H values None: not compared)."""

    @property
    def step(self) -> int: ...

    @property
    def action(self) -> str: ...

    @property
    def observation(self) -> str: ...

    @property
    def p_h_before(self) -> float | None: ...

    @property
    def p_h(self) -> float | None: ...


@dataclass(frozen=True)
class HistoryStep:
    """A decision known by its action and observation only (a planner record's history)."""

    step: int
    action: str
    observation: str
    p_h_before: float | None = None
    p_h: float | None = None


def history_steps(history: Iterable[Sequence[str]]) -> list[HistoryStep]:
    """The ``[action, observation]`` pairs of a planner record as steps for :func:`replay`."""
    return [HistoryStep(i, str(a), str(o)) for i, (a, o) in enumerate(history)]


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
class ReplayResult:
    """What :func:`replay` found: how many decisions matched, and the first that did not."""

    compared: int = 0
    difference: Difference | None = None
    replanned: list[tuple[str, float]] = field(default_factory=list)  # (action, p_H) per step


def replay(planner: Planner, steps: Iterable[RecordedStep], tolerance: float = 1e-6) -> ReplayResult:
    """Re-plan recorded decisions: warm up, then per step compare p_H before, the action and p_H
    after the recorded observation; stop at the first that differs (by more than ``tolerance``).

    The one replay loop of the project: ``regress`` runs it on a session bag's decisions, and a
    planner record's history replays with :func:`history_steps`.
    """
    planner.warm_up()
    result = ReplayResult()
    for rec in steps:
        if rec.p_h_before is not None and abs(planner.p_h - rec.p_h_before) > tolerance:
            result.difference = Difference(rec.step, "p_H before the action", rec.p_h_before, planner.p_h)
            return result
        action, _ = planner.choose()
        result.replanned.append((action, planner.p_h))
        if action != rec.action:
            result.difference = Difference(rec.step, "action", rec.action, action)
            return result
        planner.update(rec.action, rec.observation)
        if rec.p_h is not None and abs(planner.p_h - rec.p_h) > tolerance:
            result.difference = Difference(rec.step, "p_H after the observation", rec.p_h, planner.p_h)
            return result
        result.compared += 1
    return result
