"""Beliefs over the supportive model's states: the exact Bayes filter and particle successors.

* :class:`ExactFilter` is the exact Bayes filter ``b'(s') ∝ Σ_s b(s) P(s', o | s, a)``. The state
  space is small (96-4224 states) and factored: the exogenous noise is an independent flip of each
  object and preference bit, applied as one vectorised pass per bit; the action's effect is a
  sparse (state, state') table per (action, observation). One update costs well under a
  millisecond; it gives the true p_H estimate and the belief over HTM nodes that the original
  approximated with a 200-particle histogram.
* :func:`particle_successor` is the faithful mode's per-node particle belief:
  the original rebuilt it by rejection sampling (draw a parent particle, simulate the action, keep
  the successor if the observation matches; give up after 100 x n_particles draws; fill a short set
  by resampling; no match raises). Here the same distribution is drawn without the trial
  simulations: the exact per-parent outcome probabilities give the acceptance probability, the
  number of accepted draws within the 100 x n cap is drawn from its binomial law, and the accepted
  successors are drawn from the exact conditional. The result has the original's law, cap and
  degeneracy included, at a small fraction of the original's ~880 simulator calls per node.
* :func:`rejection_successor` is the literal rejection sampler, kept to check the above.
"""

from __future__ import annotations

import random
from collections import Counter
from collections.abc import Callable, Sequence

import numpy as np

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.planner.supportive import SupportivePOMDP


class MaxSamplesReached(HrcBridgeError, RuntimeError):
    """No particle is consistent with the observation (the original's ``MaxSamplesReached``)."""


class ExactFilter:
    """Exact Bayes filter over the model's states (dense numpy vectors)."""

    def __init__(self, model: SupportivePOMDP):
        self.model = model
        n = model.n_states
        idx = np.arange(n)
        p = model.params
        self._flips: list[tuple[np.ndarray, float]] = []
        for i in range(model.n_objects):
            if p.p_changed_by_human > 0:
                self._flips.append((idx ^ (1 << i), p.p_changed_by_human))
        for i in range(model.n_pref):
            if p.p_change_preference > 0:
                self._flips.append((idx ^ (1 << (model.shift_pref + i)), p.p_change_preference))
        self._effect: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._reward: dict[tuple[int, int], np.ndarray] = {}
        for a in range(model.n_actions):
            rows: dict[int, tuple[list[int], list[int], list[float], list[float]]] = {}
            for st in range(n):
                for pr, s2, o, r in model.effects(a, st):
                    src, dst, prob, rew = rows.setdefault(o, ([], [], [], []))
                    src.append(st)
                    dst.append(s2)
                    prob.append(pr)
                    rew.append(r)
            for o, (src, dst, prob, rew) in rows.items():
                self._effect[(a, o)] = (np.array(src), np.array(dst), np.array(prob))
                self._reward[(a, o)] = np.array(rew)

    def initial(self) -> np.ndarray:
        return self.model.start_distribution()

    def noise(self, b: np.ndarray) -> np.ndarray:
        for perm, pb in self._flips:
            b = (1.0 - pb) * b + pb * b[perm]
        return b

    def joint(self, b: np.ndarray, a: int, o: int) -> np.ndarray:
        """Unnormalised ``P(s', o | b, a)`` as a vector over s'."""
        eff = self._effect.get((a, o))
        if eff is None:
            return np.zeros(self.model.n_states)
        src, dst, prob = eff
        bn = self.noise(b)
        return np.bincount(dst, weights=bn[src] * prob, minlength=self.model.n_states)

    def outcomes(self, b: np.ndarray, a: int) -> dict[int, tuple[float, float]]:
        """Per observation of ``a`` in belief ``b``: ``(P(o | b, a), E[reward | b, a, o])``."""
        bn = self.noise(b)
        out = {}
        for o in range(self.model.n_observations):
            eff = self._effect.get((a, o))
            if eff is None:
                continue
            src, _, prob = eff
            w = bn[src] * prob
            z = float(w.sum())
            if z > 1e-12:
                out[o] = (z, float(w @ self._reward[(a, o)]) / z)
        return out

    def observation_probability(self, b: np.ndarray, a: int, o: int) -> float:
        return float(self.joint(b, a, o).sum())

    def update(self, b: np.ndarray, a: int, o: int) -> tuple[np.ndarray, float]:
        """The posterior after doing ``a`` and observing ``o``, and ``P(o | b, a)``.

        An observation the model gives probability 0 (e.g. ``yes`` to a bring) leaves the
        prediction without the observation: the belief is never emptied.
        """
        post = self.joint(b, a, o)
        z = float(post.sum())
        if z <= 1e-300:
            return self.predict(b, a), 0.0
        return post / z, z

    def predict(self, b: np.ndarray, a: int) -> np.ndarray:
        out = np.zeros(self.model.n_states)
        for o in range(self.model.n_observations):
            out += self.joint(b, a, o)
        return out / out.sum()


def histogram(model: SupportivePOMDP, particles: Sequence[int]) -> np.ndarray:
    """Normalised particle histogram over the states (the original's ``ParticleBelief.array``)."""
    h = np.bincount(np.asarray(particles, dtype=np.int64), minlength=model.n_states).astype(float)
    return h / max(h.sum(), 1.0)


def particle_successor(model: SupportivePOMDP, particles: Sequence[int], a: int, o: int,
                       n_particles: int, rnd: Callable[[], float], gen: np.random.Generator,
                       max_factor: int = 100) -> list[int]:
    """The original's rejection-sampled successor belief, drawn from its exact law (see module doc)."""
    counts = Counter(particles)
    k = len(particles)
    cache = model.__dict__.setdefault("_successor_cache", {})
    parts_s: list[np.ndarray] = []
    parts_w: list[np.ndarray] = []
    p_acc = 0.0
    for s, c in counts.items():
        key = (s, a, o)
        got = cache.get(key)
        if got is None:
            d = model.outcome_distribution(s, a).get(o)
            got = None if d is None else (np.asarray(d[0], dtype=np.int64), np.diff([0.0, *d[1]]), d[2])
            cache[key] = got if got is not None else ()
        if got:
            parts_s.append(got[0])
            parts_w.append(got[1] * (c / k))
            p_acc += got[2] * c / k
    if p_acc <= 0.0:
        raise MaxSamplesReached(f"no particle explains '{model.observations[o]}' after "
                                f"'{model.actions[a]}'")
    budget = max_factor * n_particles
    n_acc = n_particles
    if p_acc < 0.2:  # otherwise P(fewer than n accepted in the budget) is negligible (< 1e-30)
        n_acc = int(min(n_particles, gen.binomial(budget, min(p_acc, 1.0))))
        if n_acc == 0:
            raise MaxSamplesReached(f"no particle explains '{model.observations[o]}' after "
                                    f"'{model.actions[a]}'")
    states = np.concatenate(parts_s) if len(parts_s) > 1 else parts_s[0]
    cum = np.cumsum(np.concatenate(parts_w) if len(parts_w) > 1 else parts_w[0])
    idx = np.searchsorted(cum, gen.random(n_acc) * cum[-1], side="right")
    out = states[np.minimum(idx, len(states) - 1)]
    if n_acc < n_particles:  # the original's filler: resample the accepted ones
        out = np.concatenate([out, out[gen.integers(0, n_acc, n_particles - n_acc)]])
    return out.tolist()


def rejection_successor(step: Callable[[int, int], tuple[int, int, float]], particles: Sequence[int],
                        a: int, o: int, n_particles: int, rng: random.Random,
                        max_factor: int = 100) -> list[int]:
    """The literal rejection sampler of the original (for checks; slow)."""
    out: list[int] = []
    for _ in range(max_factor * n_particles):
        s2, o2, _ = step(particles[int(rng.random() * len(particles))], a)
        if o2 == o:
            out.append(s2)
            if len(out) == n_particles:
                return out
    if not out:
        raise MaxSamplesReached("no particle matched")
    k = len(out)
    while len(out) < n_particles:
        out.append(out[int(rng.random() * k)])
    return out
