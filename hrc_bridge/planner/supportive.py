"""The supportive POMDP generated from an HTM (the paper's restricted model).

A state is one integer. From the least significant bit upwards: one bit per object (present on the
workspace), the dead 'holding' body bit (faithful mode only), one bit per preference (bit 0 = the
human wants holds), and the DAG leaf index in the upper bits; index ``L`` is *clean* (the robot
should clear the workspace), ``L + 1`` is *final*. Actions: ``wait, hold H, hold V, ask hold``, then
``bring <o>`` (and ``clear <o>`` for objects some leaf uses) in object order. Observations:
``none, fail, not-found, yes, no``. Every constant of the original is a field of
:class:`SupportiveParams`; the presets of the original scripts are :func:`live_params`,
:func:`multitask_params` and :func:`preference_params`, and :func:`experiment_params` is the
paper's live experiment (what the supportive controller plans with by default).

Two configurations (``SupportivePOMDP(htm, params, faithful=...)``):

* ``faithful=True`` is the original exactly: the 'holding' bit that is never read or written (it
  doubles the state space: 1280 states for the live task), alternative successors drawn uniformly
  whatever their probabilities, exogenous noise applied before the action.
* ``faithful=False`` (default) fixes what the spec lists as model bugs: no dead bit (640 live
  states), alternative and parallel successors follow the HTM probabilities, and the preference
  marginal is computed per preference bit in the right order (the original's
  ``belief_preferences`` indexed numpy with a list of slices, which numpy >= 1.23 rejects, and
  reversed the order for several preferences). The dynamics are otherwise identical, so both share
  the reward table of the paper.

Simulation is table-driven: :meth:`SupportivePOMDP.tables` precomputes, for every (action, state
after noise), the outcome distribution; one simulator step then costs one or two uniform draws and
a few list look-ups (no allocation). :meth:`SupportivePOMDP.world_step` instead replays the
original's exact calls to numpy's legacy generator, so scripted baselines
reproduce the original episodes seed for seed.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from hrc_bridge.planner.htm import CONSUMES, CONSUMES_SOME, HTM, USES, HTMError, TaskDAG

A_WAIT, A_HOLD_H, A_HOLD_V, A_ASK = 0, 1, 2, 3
OBSERVATIONS = ["none", "fail", "not-found", "yes", "no"]
O_NONE, O_FAIL, O_NOT_FOUND, O_YES, O_NO = range(5)


@dataclass(frozen=True)
class SupportiveParams:
    """Every constant of the supportive model (defaults: the original class attributes)."""

    r_final: float = 100.0
    r_subtask: float = 10.0
    r_preference: float = 10.0
    cost_hold: float = 2.0
    cost_get: float = 15.0
    cost_intrinsic: float = 1.0
    p_preferences: tuple[float, ...] = (0.3,)
    p_fail: float = 0.01
    p_changed_by_human: float = 0.01
    p_change_preference: float = 0.01
    p_consume_all: float = 0.5
    p_hold_fail: float = 0.98
    p_ask_yes: float = 0.9
    p_ask_no: float = 0.95
    reward_independent_preference: bool = False
    discount: float = 1.0
    # The original live script's model may ask "should I hold?"; the paper's experiment (its
    # action list and both history tables) learns the preference from holds alone.
    ask_hold: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "p_preferences", tuple(float(p) for p in self.p_preferences))
        for name in ("p_fail", "p_changed_by_human", "p_change_preference", "p_consume_all",
                     "p_hold_fail", "p_ask_yes", "p_ask_no", "discount"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], not {v}")
        if not self.p_preferences or not all(0.0 <= p <= 1.0 for p in self.p_preferences):
            raise ValueError("p_preferences must be a non-empty list of probabilities")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["p_preferences"] = list(self.p_preferences)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SupportiveParams:
        known = {f for f in cls.__dataclass_fields__}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown model parameter(s): {', '.join(sorted(unknown))}")
        return cls(**d)

    def with_(self, **kw: Any) -> SupportiveParams:
        return replace(self, **kw)


def live_params(p_preference: float = 0.3) -> SupportiveParams:
    """The live robot script's overrides: r_subtask 0, r_preference 20, cost_hold 3, cost_get 20."""
    return SupportiveParams(r_subtask=0.0, r_preference=20.0, cost_hold=3.0, cost_get=20.0,
                            p_preferences=(p_preference,))


def experiment_params(p_preference: float = 0.3) -> SupportiveParams:
    """The paper's live experiment: the live script's rewards, the paper's action list (wait,
    hold, bring, clear: no ``ask hold``) and a preference that drifts 0.2 %/step, not 1 %.

    The drift reproduces the paper's Condition B history (no second hold after the builder's
    ``fail``); the figures are in ``docs/decisions.md`` (section Planner).
    """
    return live_params(p_preference).with_(ask_hold=False, p_change_preference=0.002)


def multitask_params(task: str) -> SupportiveParams:
    """The multitask job: p_H = 1, no preference change, r_final 10 (+ cost_hold 10, r_pref 18)."""
    p = SupportiveParams(p_preferences=(1.0,), p_change_preference=0.0, r_final=10.0)
    if task in ("uniform", "alternative"):
        p = p.with_(cost_hold=10.0, r_preference=18.0)
    return p


def preference_params(p_h: float) -> SupportiveParams:
    """The preference job: independent preference reward, no human-side noise."""
    return SupportiveParams(p_preferences=(p_h,), reward_independent_preference=True, r_subtask=10.0,
                            r_preference=30.0, r_final=10.0, p_change_preference=0.0,
                            p_changed_by_human=0.0)


@dataclass
class Tables:
    """Precomputed simulator tables, indexed ``a * n_states + s`` with ``s`` the state after noise.

    The most likely outcome is stored flat (``p_first``, ``s_first``, ``o_first``, ``r_first``); the
    others in ``rest`` as ``(cumulative conditional probability, s', o, r)`` tuples (empty: none).
    Noise: no flip with probability ``noise_p0``; else ``noise_masks[bisect(noise_cum, u)]`` is
    XOR-ed into the state.
    """

    p_first: list[float]
    s_first: list[int]
    o_first: list[int]
    r_first: list[float]
    rest: list[tuple[tuple[float, int, int, float], ...]]
    noise_p0: float
    noise_cum: list[float]
    noise_masks: list[int]
    noise: list[tuple[int, float]] = field(default_factory=list)


class SupportivePOMDP:
    """The generative supportive model of an HTM; see the module docstring."""

    def __init__(self, htm: HTM, params: SupportiveParams | None = None, faithful: bool = False):
        self.htm = htm
        self.params = params or SupportiveParams()
        self.faithful = faithful
        self.dag: TaskDAG = htm.flatten()
        dag = self.dag
        self.objects: list[str] = list(htm.objects or [])
        used_by = {o: False for o in self.objects}
        for leaf in dag.leaves:
            for c in leaf.conditions:
                if c.obj not in used_by:
                    raise HTMError(f"leaf '{leaf.name}': unknown object '{c.obj}'")
                if c.kind in (USES, CONSUMES_SOME):
                    used_by[c.obj] = True
        self.clearable = [used_by[o] for o in self.objects]
        self.n_objects = len(self.objects)
        self.n_pref = len(self.params.p_preferences)
        self.has_body_bit = faithful
        self.shift_body = self.n_objects
        self.shift_pref = self.n_objects + (1 if faithful else 0)
        self.shift_htm = self.shift_pref + self.n_pref
        self.n_leaves = len(dag.leaves)
        self.htm_clean = self.n_leaves
        self.htm_final = self.n_leaves + 1
        self.n_htm_states = self.n_leaves + 2
        self.n_states = self.n_htm_states << self.shift_htm
        self.htm_names = [leaf.name for leaf in dag.leaves] + ["clean", "final"]
        # actions (the original's fixed order)
        self.actions = ["wait", "hold H", "hold V", "ask hold"]
        self.action_object: list[int] = [-1, -1, -1, -1]
        self.action_is_bring: list[bool] = [False] * 4
        self.bring_action: list[int] = []
        self.clear_action: list[int] = []
        for i, o in enumerate(self.objects):
            self.bring_action.append(len(self.actions))
            self.actions.append(f"bring {o}")
            self.action_object.append(i)
            self.action_is_bring.append(True)
            if self.clearable[i]:
                self.clear_action.append(len(self.actions))
                self.actions.append(f"clear {o}")
                self.action_object.append(i)
                self.action_is_bring.append(False)
            else:
                self.clear_action.append(-1)
        self.n_actions = len(self.actions)
        # what a planner may choose (the indices stay fixed: ``ask hold`` is 3 either way)
        self.available_actions: list[int] = [
            a for a in range(self.n_actions) if a != A_ASK or self.params.ask_hold]
        self.observations = list(OBSERVATIONS)
        self.n_observations = len(OBSERVATIONS)
        self.obj_index = {o: i for i, o in enumerate(self.objects)}
        # per-leaf data used by the dynamics
        self.leaf_hold = [leaf.hold for leaf in dag.leaves]
        self.leaf_conditions = [[(c.kind, self.obj_index[c.obj]) for c in leaf.conditions]
                                for leaf in dag.leaves]
        self.leaf_successors: list[list[int]] = []
        self.leaf_successor_probs: list[list[float]] = []
        for succ, probs in zip(dag.successors, dag.successor_probs, strict=True):
            if not succ:
                succ, probs = [self.htm_clean], [1.0]
            if faithful:
                probs = [1.0 / len(succ)] * len(succ)
            self.leaf_successors.append(list(succ))
            self.leaf_successor_probs.append(list(probs))
        self.htm_init = list(dag.init)
        self.htm_init_probs = ([1.0 / len(dag.init)] * len(dag.init) if faithful else list(dag.init_probs))
        self._tables: Tables | None = None
        self._outcome_cache: dict[int, dict[int, tuple[list[int], list[float], float]]] = {}

    # ------------------------------------------------------------------------------ state layout
    def htm_of(self, s: int) -> int:
        return s >> self.shift_htm

    def pref_of(self, s: int, i: int = 0) -> int:
        return (s >> (self.shift_pref + i)) & 1

    def obj_of(self, s: int, i: int) -> int:
        return (s >> i) & 1

    def is_final(self, s: int) -> bool:
        return (s >> self.shift_htm) == self.htm_final

    def encode(self, htm: int, prefs: tuple[int, ...] = (0,), objects: tuple[int, ...] = (),
               holding: int = 0) -> int:
        s = htm << self.shift_htm
        for i, p in enumerate(prefs):
            s |= (p & 1) << (self.shift_pref + i)
        for i, b in enumerate(objects):
            s |= (b & 1) << i
        if self.has_body_bit:
            s |= (holding & 1) << self.shift_body
        return s

    def state_str(self, s: int) -> str:
        """``<s: htm prefbits bodybits objectbits>`` as the original, object 0 printed first."""
        prefs = "".join(str(self.pref_of(s, i)) for i in range(self.n_pref))
        objs = "".join(str(self.obj_of(s, i)) for i in range(self.n_objects))
        body = f" {(s >> self.shift_body) & 1}" if self.has_body_bit else ""
        return f"<{s:4d}: {self.htm_of(s)} {prefs}{body} {objs}>"

    def action_index(self, name: str) -> int:
        try:
            return self.actions.index(name)
        except ValueError as exc:
            raise ValueError(f"unknown action '{name}' (actions: {', '.join(self.actions)})") from exc

    def observation_index(self, name: str) -> int:
        try:
            return OBSERVATIONS.index(name)
        except ValueError as exc:
            raise ValueError(f"unknown observation '{name}' "
                             f"(observations: {', '.join(OBSERVATIONS)})") from exc

    # ----------------------------------------------------------------------------- the dynamics
    def effects(self, a: int, st: int) -> list[tuple[float, int, int, float]]:
        """Outcomes ``(probability, s', o, r)`` of action ``a`` in state ``st`` (after the noise).

        This is the original's transition, steps 2-4, written out; the tables and the legacy world step
        are derived from or checked against it.
        """
        p = self.params
        q = st >> self.shift_htm
        if a <= A_HOLD_V:
            r0 = 0.0 if a == A_WAIT else -p.cost_hold
            if q == self.htm_final:
                return [(1.0, st, O_NONE, r0)]
            if q == self.htm_clean:
                if a != A_WAIT:
                    return [(1.0, st, O_FAIL, r0)]
                present = sum((st >> i) & 1 for i in range(self.n_objects))
                s2 = (st & ((1 << self.shift_htm) - 1)) | (self.htm_final << self.shift_htm)
                return [(1.0, s2, O_NONE, r0 - p.cost_get * present + p.r_final)]
            out: list[tuple[float, int, int, float]] = []
            pref = (st >> self.shift_pref) & 1
            h = self.leaf_hold[q]
            r = r0
            p_go = 1.0
            if pref and ((h == "h" and a == A_HOLD_H) or (h == "v" and a == A_HOLD_V)):
                r += p.r_preference
            elif a != A_WAIT:
                out.append((p.p_hold_fail, st, O_FAIL, r))
                p_go = 1.0 - p.p_hold_fail
            if p_go > 0.0:
                low = st & ((1 << self.shift_htm) - 1)
                for nxt, pn in zip(self.leaf_successors[q], self.leaf_successor_probs[q], strict=True):
                    # conditions in order; CONSUMES_SOME branches
                    branches = [(p_go * pn, low, r)]
                    for kind, i in self.leaf_conditions[q]:
                        new = []
                        for pb, sb, rb in branches:
                            if not (sb >> i) & 1:
                                rb -= p.cost_get
                            if kind == CONSUMES:
                                new.append((pb, sb & ~(1 << i), rb))
                            elif kind == USES:
                                new.append((pb, sb | (1 << i), rb))
                            else:
                                if p.p_consume_all > 0:
                                    new.append((pb * p.p_consume_all, sb & ~(1 << i), rb))
                                if p.p_consume_all < 1:
                                    new.append((pb * (1 - p.p_consume_all), sb | (1 << i), rb))
                        branches = new
                    for pb, sb, rb in branches:
                        rb += p.r_subtask
                        if p.reward_independent_preference and not pref:
                            rb += p.r_preference - p.cost_hold
                        out.append((pb, sb | (nxt << self.shift_htm), O_NONE, rb))
            return [x for x in out if x[0] > 0.0]
        if a == A_ASK:
            r = -p.cost_intrinsic
            if (st >> self.shift_pref) & 1:
                out = [(p.p_ask_yes, st, O_YES, r), (1.0 - p.p_ask_yes, st, O_NONE, r)]
            else:
                out = [(p.p_ask_no, st, O_NO, r), (1.0 - p.p_ask_no, st, O_NONE, r)]
            return [x for x in out if x[0] > 0.0]
        i = self.action_object[a]
        r = -p.cost_intrinsic
        present = (st >> i) & 1
        if self.action_is_bring[a]:
            if present:
                return [(1.0, st, O_NOT_FOUND, r)]
            target = st | (1 << i)
        else:
            if not present:
                return [(1.0, st, O_NOT_FOUND, r)]
            target = st & ~(1 << i)
        out = [(1.0 - p.p_fail, target, O_NONE, r), (p.p_fail, st, O_FAIL, r)]
        return [x for x in out if x[0] > 0.0]

    def noise(self) -> list[tuple[int, float]]:
        """The exogenous flips as ``(xor mask, probability)`` pairs (object and preference bits)."""
        bits = [(1 << i, self.params.p_changed_by_human) for i in range(self.n_objects)]
        bits += [(1 << (self.shift_pref + i), self.params.p_change_preference) for i in range(self.n_pref)]
        dist = {0: 1.0}
        for mask, pb in bits:
            if pb <= 0.0:
                continue
            new: dict[int, float] = {}
            for m, pm in dist.items():
                new[m] = new.get(m, 0.0) + pm * (1.0 - pb)
                new[m | mask] = new.get(m | mask, 0.0) + pm * pb
            dist = {m: v for m, v in new.items() if v > 0.0}
        return sorted(dist.items(), key=lambda kv: (kv[0] != 0, -kv[1]))

    def tables(self) -> Tables:
        """The simulator tables (built once per model)."""
        if self._tables is None:
            n = self.n_states
            size = self.n_actions * n
            p_first = [1.0] * size
            s_first = [0] * size
            o_first = [0] * size
            r_first = [0.0] * size
            rest: list[tuple[tuple[float, int, int, float], ...]] = [()] * size
            for a in range(self.n_actions):
                for st in range(n):
                    outs = sorted(self.effects(a, st), key=lambda x: -x[0])
                    i = a * n + st
                    pf, s_first[i], o_first[i], r_first[i] = outs[0]
                    p_first[i] = 1.0 if len(outs) == 1 else pf
                    if len(outs) > 1:
                        tot = sum(x[0] for x in outs[1:])
                        acc = 0.0
                        lst = []
                        for px, sx, ox, rx in outs[1:]:
                            acc += px / tot
                            lst.append((acc, sx, ox, rx))
                        lst[-1] = (2.0, *lst[-1][1:])
                        rest[i] = tuple(lst)
            noise = self.noise()
            p0 = noise[0][1] if noise and noise[0][0] == 0 else 0.0
            cum, masks, acc = [], [], p0
            for m, pm in noise:
                if m == 0:
                    continue
                acc += pm
                cum.append(acc)
                masks.append(m)
            if cum:
                cum[-1] = 2.0
            self._tables = Tables(p_first, s_first, o_first, r_first, rest, p0, cum, masks, noise)
        return self._tables

    def make_step(self, rnd: Callable[[], float]) -> Callable[[int, int], tuple[int, int, float]]:
        """A fast simulator ``step(s, a) -> (s', o, r)`` drawing uniforms from ``rnd``."""
        t = self.tables()
        n = self.n_states
        p0, ncum, nmasks = t.noise_p0, t.noise_cum, t.noise_masks
        pf, sf, of, rf, rest = t.p_first, t.s_first, t.o_first, t.r_first, t.rest
        bis = bisect.bisect_right

        def step(s: int, a: int) -> tuple[int, int, float]:
            u = rnd()
            if u >= p0:
                s ^= nmasks[bis(ncum, u)]
            i = a * n + s
            p = pf[i]
            if p < 1.0:
                u = rnd()
                if u >= p:
                    u = (u - p) / (1.0 - p)
                    for c, s2, o, r in rest[i]:
                        if u < c:
                            return s2, o, r
            return sf[i], of[i], rf[i]

        return step

    def outcome_distribution(self, s: int, a: int) -> dict[int, tuple[list[int], list[float], float]]:
        """Exact ``P(s', o | s, a)`` (noise included) as ``o -> (states, cumulative probs, P(o))``."""
        key = a * self.n_states + s
        got = self._outcome_cache.get(key)
        if got is not None:
            return got
        t = self.tables()
        n = self.n_states
        pfl, sfl, ofl, rst = t.p_first, t.s_first, t.o_first, t.rest
        acc: dict[int, float] = {}
        for mask, pm in t.noise:
            i = key - s + (s ^ mask)
            pf = pfl[i]
            k = ofl[i] * n + sfl[i]
            acc[k] = acc.get(k, 0.0) + pm * pf
            r = rst[i]
            if r:
                prev = 0.0
                for c, s2, o, _ in r:
                    c = 1.0 if c > 1.0 else c
                    k = o * n + s2
                    acc[k] = acc.get(k, 0.0) + pm * (c - prev) * (1.0 - pf)
                    prev = c
        res: dict[int, tuple[list[int], list[float], float]] = {}
        for k in sorted(acc):
            w = acc[k]
            if w <= 0.0:
                continue
            o, s2 = divmod(k, n)
            entry = res.get(o)
            if entry is None:
                res[o] = ([s2], [w], w)
            else:
                states, cum, tot = entry
                states.append(s2)
                cum.append(tot + w)
                res[o] = (states, cum, tot + w)
        self._outcome_cache[key] = res
        return res

    # ------------------------------------------------------------------------------- start state
    def start_distribution(self) -> np.ndarray:
        """The exact distribution of :meth:`sample_start` as a dense vector."""
        b = np.zeros(self.n_states)
        pc = self.params.p_changed_by_human
        for q, pq in zip(self.htm_init, self.htm_init_probs, strict=True):
            for s_low in range(1 << self.shift_htm):
                if self.has_body_bit and (s_low >> self.shift_body) & 1:
                    continue
                pr = pq
                for i in range(self.n_pref):
                    pp = self.params.p_preferences[i]
                    pr *= pp if (s_low >> (self.shift_pref + i)) & 1 else 1.0 - pp
                for i in range(self.n_objects):
                    pr *= pc if (s_low >> i) & 1 else 1.0 - pc
                if pr > 0:
                    b[(q << self.shift_htm) | s_low] += pr
        return b

    def sample_start(self, rnd: Callable[[], float]) -> int:
        """A start state: leaf from the initial ones, preferences, each object present w.p. noise."""
        u = rnd()
        q = self.htm_init[-1]
        acc = 0.0
        for qi, pq in zip(self.htm_init, self.htm_init_probs, strict=True):
            acc += pq
            if u < acc:
                q = qi
                break
        s = q << self.shift_htm
        for i, pp in enumerate(self.params.p_preferences):
            if rnd() < pp:
                s |= 1 << (self.shift_pref + i)
        pc = self.params.p_changed_by_human
        for i in range(self.n_objects):
            if rnd() < pc:
                s |= 1 << i
        return s

    # ------------------------------------------------------- the original's RNG calls (world side)
    def world_start(self, rs: np.random.RandomState) -> int:
        """``sample_start`` with the original's legacy-numpy calls: choice, prefs, object vector."""
        probs = self.htm_init_probs
        if self.faithful or max(probs) - min(probs) < 1e-12:
            q = int(rs.choice(self.htm_init))  # the original's call (uniform)
        else:
            q = int(rs.choice(self.htm_init, p=probs))
        s = q << self.shift_htm
        for i, pp in enumerate(self.params.p_preferences):
            if rs.random_sample() < pp:
                s |= 1 << (self.shift_pref + i)
        flips = rs.random_sample(self.n_objects) < self.params.p_changed_by_human
        for i in range(self.n_objects):
            if flips[i]:
                s |= 1 << i
        return s

    def world_step(self, s: int, a: int, rs: np.random.RandomState) -> tuple[int, int, float]:
        """``sample_transition(a, s)`` with the original's legacy-numpy call order.

        Used as the "real world" of the evaluation; with the same seed and actions it reproduces the
        original's episodes. Its outcome distribution equals :meth:`effects` after :meth:`noise`.
        """
        p = self.params
        flips = rs.random_sample(self.n_objects) < p.p_changed_by_human
        for i in range(self.n_objects):
            if flips[i]:
                s ^= 1 << i
        pflips = rs.random_sample(self.n_pref) < p.p_change_preference
        for i in range(self.n_pref):
            if pflips[i]:
                s ^= 1 << (self.shift_pref + i)
        q = s >> self.shift_htm
        if a <= A_HOLD_V:
            r = 0.0 if a == A_WAIT else -p.cost_hold
            if q == self.htm_final:
                return s, O_NONE, r
            if q == self.htm_clean:
                if a != A_WAIT:
                    return s, O_FAIL, r
                present = sum((s >> i) & 1 for i in range(self.n_objects))
                low = s & ((1 << self.shift_htm) - 1)
                return low | (self.htm_final << self.shift_htm), O_NONE, r - p.cost_get * present + p.r_final
            pref = (s >> self.shift_pref) & 1
            h = self.leaf_hold[q]
            if pref and ((h == "h" and a == A_HOLD_H) or (h == "v" and a == A_HOLD_V)):
                r += p.r_preference
            elif a != A_WAIT and rs.random_sample() < p.p_hold_fail:
                return s, O_FAIL, r
            succ = self.leaf_successors[q]
            probs = self.leaf_successor_probs[q]
            if self.faithful or max(probs) - min(probs) < 1e-12:
                nxt = int(rs.choice(succ))  # the original's call (uniform)
            else:
                nxt = int(rs.choice(succ, p=probs))
            s2 = s & ((1 << self.shift_htm) - 1)
            for kind, i in self.leaf_conditions[q]:
                if not (s2 >> i) & 1:
                    r -= p.cost_get
                if kind == CONSUMES:
                    s2 &= ~(1 << i)
                elif kind == USES:
                    s2 |= 1 << i
                elif rs.random_sample() < p.p_consume_all:
                    s2 &= ~(1 << i)
                else:
                    s2 |= 1 << i
            r += p.r_subtask
            if p.reward_independent_preference and not pref:
                r += p.r_preference - p.cost_hold
            return s2 | (nxt << self.shift_htm), O_NONE, r
        if a == A_ASK:
            u = rs.random_sample()
            if (s >> self.shift_pref) & 1:
                return s, (O_YES if u < p.p_ask_yes else O_NONE), -p.cost_intrinsic
            return s, (O_NO if u < p.p_ask_no else O_NONE), -p.cost_intrinsic
        i = self.action_object[a]
        present = (s >> i) & 1
        if present == (1 if self.action_is_bring[a] else 0):
            return s, O_NOT_FOUND, -p.cost_intrinsic
        if rs.random_sample() < p.p_fail:
            return s, O_FAIL, -p.cost_intrinsic
        return s ^ (1 << i), O_NONE, -p.cost_intrinsic

    # -------------------------------------------------------------------------- belief summaries
    def htm_marginal(self, belief: np.ndarray) -> np.ndarray:
        """P(DAG leaf), clean and final included (the original's ``belief_quotient``)."""
        return np.asarray(belief).reshape(self.n_htm_states, 1 << self.shift_htm).sum(axis=1)

    def preference_marginals(self, belief: np.ndarray) -> list[float]:
        """P(preference i = 1) for each preference, in preference order."""
        b = np.asarray(belief).reshape(self.n_htm_states, 1 << self.shift_htm).sum(axis=0)
        low = np.arange(b.size)
        return [float(b[((low >> (self.shift_pref + i)) & 1) == 1].sum()) for i in range(self.n_pref)]

    def htm_leaf_marginal(self, belief: np.ndarray) -> dict[str, float]:
        """P(current subtask) per HTM leaf name (duplicated DAG leaves summed), plus clean/final."""
        m = self.htm_marginal(belief)
        out: dict[str, float] = {}
        for i, src in enumerate(self.dag.source):
            name = self.dag.htm_leaf_names[src]
            out[name] = out.get(name, 0.0) + float(m[i])
        out["clean"] = float(m[self.htm_clean])
        out["final"] = float(m[self.htm_final])
        return out

    def reachable_states(self) -> set[int]:
        """Every state reachable from a start state under any actions (breadth first)."""
        start = np.nonzero(self.start_distribution())[0]
        seen = set(int(s) for s in start)
        frontier = list(seen)
        noise = [m for m, _ in self.tables().noise]
        while frontier:
            nxt = []
            for s in frontier:
                for mask in noise:
                    st = s ^ mask
                    for a in range(self.n_actions):
                        for _, s2, _, _ in self.effects(a, st):
                            if s2 not in seen:
                                seen.add(s2)
                                nxt.append(s2)
            frontier = nxt
        return seen

    def describe(self) -> dict[str, Any]:
        return {"task": self.htm.name, "faithful": self.faithful, "states": self.n_states,
                "actions": list(self.actions), "objects": list(self.objects),
                "htm_states": self.n_htm_states, "params": self.params.to_dict()}


def expected_best_case(model: SupportivePOMDP) -> float:
    """Noise-free return of a perfect-information policy on a single-path task (analytic check)."""
    p = model.params
    total = 0.0
    s = model.htm_init[0]
    present = [False] * model.n_objects
    pref = p.p_preferences[0] >= 0.5
    while s < model.n_leaves:
        for _, i in model.leaf_conditions[s]:
            if not present[i]:
                total -= p.cost_intrinsic
                present[i] = True
        h = model.leaf_hold[s]
        if pref and h is not None:
            total += p.r_preference - p.cost_hold
        elif p.reward_independent_preference:
            total += p.r_preference - p.cost_hold
        total += p.r_subtask
        for kind, i in model.leaf_conditions[s]:
            if kind == CONSUMES:
                present[i] = False
        s = model.leaf_successors[s][0]
    total -= p.cost_intrinsic * sum(present)
    return total + p.r_final if not math.isnan(total) else total
