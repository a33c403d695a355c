"""The parameters of one POMCP search (:class:`PlannerConfig`): one frozen dataclass, JSON-able.

Every field has the improved mode's paper-quality default; :meth:`PlannerConfig.original` and
:meth:`PlannerConfig.live` are the presets of the original evaluation and of the live robot.
Invalid values raise :class:`ValueError` at construction, with a message naming the field.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from enum import Enum
from typing import Any

__all__ = ["Backup", "BeliefKind", "HorizonType", "PlannerConfig", "Rollout", "SearchMode", "Successor"]


class _Choice(str, Enum):
    """A mode string of :class:`PlannerConfig`: compares equal to, prints and serialises as its
    value (the string the command lines and planner records use)."""

    def __str__(self) -> str:
        return str(self.value)

    @classmethod
    def parse(cls, field_name: str, value: Any) -> _Choice:
        """The member named by ``value``; ``ValueError`` naming the field and the choices."""
        try:
            return cls(value)
        except ValueError as exc:
            choices = " or ".join(repr(m.value) for m in cls)
            raise ValueError(f"{field_name} must be {choices}, not {value!r}") from exc


class SearchMode(_Choice):
    """Which search runs: the original's semantics or the improved default (``faithful``)."""

    FAITHFUL = "faithful"
    IMPROVED = "default"


class HorizonType(_Choice):
    """What the search horizon counts: transitions (stopping at final) or HTM subtasks."""

    TRANSITIONS = "transitions"
    HTM = "htm"


class Rollout(_Choice):
    """The rollout policy: the belief-free task script or uniformly random actions."""

    TASK = "task"
    UNIFORM = "uniform"


class Successor(_Choice):
    """Faithful node beliefs: drawn from the rejection sampler's exact law, or the literal sampler."""

    EXACT_LAW = "exact-law"
    REJECTION = "rejection"


class BeliefKind(_Choice):
    """The improved mode's real belief: the exact Bayes filter or re-invigorated root particles."""

    EXACT = "exact"
    PARTICLES = "particles"


class Backup(_Choice):
    """The improved mode's value backup: running means (POMCP) or the best child's value."""

    MEAN = "mean"
    MAX = "max"


#: The mode fields of :class:`PlannerConfig` and their enums.
_CHOICES: dict[str, type[_Choice]] = {
    "horizon_type": HorizonType,
    "rollout": Rollout,
    "successor": Successor,
    "belief": BeliefKind,
    "backup": Backup,
}


@dataclass(frozen=True)
class PlannerConfig:
    """Every parameter of the search. Defaults: the improved mode at paper-quality settings."""

    faithful: bool = False
    iterations: int = 1000
    exploration: float = 10.0
    relative_exploration: bool = False
    n_particles: int = 150
    horizon: int = 100
    horizon_type: HorizonType = HorizonType.TRANSITIONS
    max_steps: int = 100  # default mode: cap on the steps of one simulation (tree + rollout)
    rollout: Rollout = Rollout.TASK
    rollout_iterations: int = 1
    alpha: float = 0.001  # faithful value averages: recency weight
    successor: Successor = Successor.EXACT_LAW  # faithful node beliefs
    belief: BeliefKind = BeliefKind.EXACT  # default mode's real belief
    backup: Backup = Backup.MEAN  # default mode
    prune: float = 0.03  # default mode: drop actions that are pointless with this probability
    reuse_tree: bool = True  # default mode: keep the subtree of the real (action, observation)
    tie_margin: float = 1.0  # default mode: value difference below which the task script decides
    step_cost: float = 2.0  # default mode: search cost per step standing in for the removed flips
    lookahead_visits: int = 300  # default mode: simulations per posterior of a preference decision
    stale_p: float = 0.25  # default mode: a real step moving p_H by more than this drops the subtree
    search_noise: bool = False  # default mode: simulate the exogenous flips inside the search too
    warmup: int = 0
    background_iterations: int = 0
    deterministic: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        # the mode fields accept their strings (command lines, records) and hold the enums
        for name, choice in _CHOICES.items():
            object.__setattr__(self, name, choice.parse(name, getattr(self, name)))
        for name in ("iterations", "n_particles", "horizon", "max_steps", "rollout_iterations"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1")
        if self.exploration < 0 or self.warmup < 0 or self.background_iterations < 0:
            raise ValueError("exploration, warmup and background_iterations must be >= 0")

    @classmethod
    def original(cls, **kw: Any) -> PlannerConfig:
        """The original evaluation defaults: 1000 it, c 50, 150 particles, 20 steps."""
        base: dict[str, Any] = dict(faithful=True, iterations=1000, exploration=50.0, n_particles=150,
                                    horizon=20, horizon_type="transitions", rollout="uniform", warmup=2000)
        base.update(kw)
        return cls(**base)

    @classmethod
    def live(cls, faithful: bool = False, **kw: Any) -> PlannerConfig:
        """The live robot - faithful: = the original script (20 it, c 50, 200 particles, HTM 3)."""
        base: dict[str, Any]
        if faithful:
            base = dict(faithful=True, iterations=20, exploration=50.0, n_particles=200, horizon=3,
                        horizon_type="htm", rollout="uniform", warmup=2000, background_iterations=200)
        else:
            base = dict(faithful=False, iterations=500, warmup=1000, background_iterations=500)
        base.update(kw)
        return cls(**base)

    @property
    def mode(self) -> SearchMode:
        """The search this configuration runs."""
        return SearchMode.FAITHFUL if self.faithful else SearchMode.IMPROVED

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON values (mode fields as their strings)."""
        return {k: (v.value if isinstance(v, Enum) else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PlannerConfig:
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown planner parameter(s): {', '.join(sorted(unknown))}")
        return cls(**d)

    def with_(self, **kw: Any) -> PlannerConfig:
        return replace(self, **kw)
