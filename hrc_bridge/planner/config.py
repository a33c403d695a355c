"""The parameters of one POMCP search (:class:`PlannerConfig`): one frozen dataclass, JSON-able.

Every field has the improved mode's paper-quality default; :meth:`PlannerConfig.original` and
:meth:`PlannerConfig.live` are the presets of the original evaluation and of the live robot.
Invalid values raise :class:`ValueError` at construction, with a message naming the field.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any


@dataclass(frozen=True)
class PlannerConfig:
    """Every parameter of the search. Defaults: the improved mode at paper-quality settings."""

    faithful: bool = False
    iterations: int = 1000
    exploration: float = 10.0
    relative_exploration: bool = False
    n_particles: int = 150
    horizon: int = 100
    horizon_type: str = "transitions"  # 'transitions' (stops at final) or 'htm' (subtask count)
    max_steps: int = 100  # default mode: cap on the steps of one simulation (tree + rollout)
    rollout: str = "task"  # 'task' or 'uniform'
    rollout_iterations: int = 1
    alpha: float = 0.001  # faithful value averages: recency weight
    successor: str = "exact-law"  # faithful node beliefs: 'exact-law' or the literal 'rejection'
    belief: str = "exact"  # default mode's real belief: 'exact' or 'particles'
    backup: str = "mean"  # default mode: 'mean' (POMCP) or 'max'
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
        if self.horizon_type not in ("transitions", "htm"):
            raise ValueError(f"horizon_type must be 'transitions' or 'htm', not {self.horizon_type!r}")
        if self.rollout not in ("task", "uniform"):
            raise ValueError(f"rollout must be 'task' or 'uniform', not {self.rollout!r}")
        if self.successor not in ("exact-law", "rejection"):
            raise ValueError(f"successor must be 'exact-law' or 'rejection', not {self.successor!r}")
        if self.belief not in ("exact", "particles"):
            raise ValueError(f"belief must be 'exact' or 'particles', not {self.belief!r}")
        for name in ("iterations", "n_particles", "horizon", "max_steps", "rollout_iterations"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1")
        if self.exploration < 0 or self.warmup < 0 or self.background_iterations < 0:
            raise ValueError("exploration, warmup and background_iterations must be >= 0")

    @classmethod
    def original(cls, **kw: Any) -> PlannerConfig:
        """The original evaluation defaults (``planner.md`` 3.8): 1000 it, c 50, 150 particles, 20 steps."""
        base = dict(faithful=True, iterations=1000, exploration=50.0, n_particles=150, horizon=20,
                    horizon_type="transitions", rollout="uniform", warmup=2000)
        base.update(kw)
        return cls(**base)

    @classmethod
    def live(cls, faithful: bool = False, **kw: Any) -> PlannerConfig:
        """The live robot - faithful: = the original script (20 it, c 50, 200 particles, HTM 3)."""
        if faithful:
            base = dict(faithful=True, iterations=20, exploration=50.0, n_particles=200, horizon=3,
                        horizon_type="htm", rollout="uniform", warmup=2000, background_iterations=200)
        else:
            base = dict(faithful=False, iterations=500, warmup=1000, background_iterations=500)
        base.update(kw)
        return cls(**base)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PlannerConfig:
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown planner parameter(s): {', '.join(sorted(unknown))}")
        return cls(**d)

    def with_(self, **kw: Any) -> PlannerConfig:
        return replace(self, **kw)
