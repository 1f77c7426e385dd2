"""Reference outputs over millions of inputs, computed by ``reference.py`` itself, cleverly.

``reference.decide`` costs microseconds per call: 17 million calls would take minutes. But
each stage of the pipeline depends on few inputs, so we call the reference functions once per
distinct input of that stage and combine the results with array indexing:

- ``adc_to_mm`` once per ADC code and sensor (each may read its own unit's LUT);
- each feature's digit once per value of its input (:data:`bvq.pipeline.features.KINDS`: once
  per distance for a distance bin, per bearing angle for a bearing, per flags byte for a flag);
- ``argmax`` once per state row of the int8 table;
- ``duty`` once per (action, mm): its left output depends only on the right distance and its
  right output only on the left one (the crossed reflex), so ``duty(a, m, m)`` gives both;
- with a goal bias, ``goal_turn`` once per (action, w, g) of its inputs and ``cut`` once per mm
  instead, joined by the duty's sum and clamp.

Only glue is repeated here in numpy: the mixed-radix sum of ``encode`` (each kind's own input,
with numpy's min and ``<``, and ``s * size + digit``) and, with a goal bias, how its inputs come
from the distances and the bearing and the duty's ``clamp(base - turn - cut)``.
:func:`self_check` compares this shortcut with ``reference.decide`` call by call on random and
boundary inputs; ``bvq verify`` runs it every time.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from bvq.pipeline import reference as ref
from bvq.pipeline.features import KINDS, Ops
from bvq.pipeline.spec import GOAL_G_MAX, GOAL_G_SHIFT, GOAL_W_SHIFT, Pipeline

FIELDS = ("mm_left", "mm_right", "state", "action", "duty_left", "duty_right")
#: the harnesses' output record: u16 mm_l, u16 mm_r, u16 state, u8 action, i16 duty_l, i16 duty_r
#: the registry's inputs over arrays
VECTOR = Ops(np.minimum, lambda a, b: (a < b).astype(np.int64))
RECORD = np.dtype([("mm_left", "<u2"), ("mm_right", "<u2"), ("state", "<u2"), ("action", "u1"),
                   ("duty_left", "<i2"), ("duty_right", "<i2")])


@dataclass
class Shortcut:
    p: Pipeline
    q8: Sequence[Sequence[int]]

    def __post_init__(self) -> None:
        p = self.p
        self.mm = np.array([ref.adc_to_mm(p, c) for c in range(p.target.adc_max + 1)], dtype=np.int64)
        self.mm_r = np.array([ref.adc_to_mm(p, c, True) for c in range(p.target.adc_max + 1)], dtype=np.int64)
        top = int(max(self.mm.max(), self.mm_r.max())) + 1
        self.digits = [np.array([KINDS[f.kind].digit(f, x) for x in range(KINDS[f.kind].domain(f, top))],
                                dtype=np.int64) for f in p.encoder.features]
        self.best = np.array([ref.argmax(row) for row in self.q8], dtype=np.int64)
        if p.goal_q:
            self._goal_tables(top)
            return
        dl = np.zeros((p.n_actions, top), dtype=np.int64)
        dr = np.zeros((p.n_actions, top), dtype=np.int64)
        for a in range(p.n_actions):
            for m in range(top):
                dl[a, m], dr[a, m] = ref.duty(p, a, m, m)
        self.duty_l_by_mm_r, self.duty_r_by_mm_l = dl, dr

    def _goal_tables(self, top: int) -> None:
        p = self.p
        wmax, gmax = p.reflex_range_mm >> GOAL_W_SHIFT, GOAL_G_MAX >> GOAL_G_SHIFT
        self.turn = np.array([[[ref.goal_turn(p, a, w << GOAL_W_SHIFT, w << GOAL_W_SHIFT, g << GOAL_G_SHIFT)
                                for g in range(gmax + 1)] for w in range(wmax + 1)] for a in range(p.n_actions)],
                             dtype=np.int64)
        self.cut = np.array([ref.cut(p, m) for m in range(top)], dtype=np.int64)
        self.base = np.array(p.duties, dtype=np.int64)

    def _goal_duties(self, action, mm_l, mm_r, bearing) -> tuple[np.ndarray, np.ndarray]:
        p = self.p
        w = np.minimum(np.minimum(mm_l, mm_r), p.reflex_range_mm) >> GOAL_W_SHIFT
        neg = bearing >= 32768
        g = np.minimum(np.where(neg, 65536 - bearing, bearing), GOAL_G_MAX) >> GOAL_G_SHIFT
        turn = np.where(neg, -1, 1) * self.turn[action, w, g]
        top = p.target.pwm_max
        left = np.clip(self.base[action, 0] - turn - self.cut[mm_r], -top, top)
        right = np.clip(self.base[action, 1] + turn - self.cut[mm_l], -top, top)
        return left, right

    @property
    def sides(self) -> np.ndarray:
        """(2, codes): each sensor's distance at every ADC code."""
        return np.stack([self.mm, self.mm_r])

    def decide(self, adc_l, adc_r, bearing, flags) -> dict[str, np.ndarray]:
        """Vectorised :func:`reference.decide` over equal-length integer arrays."""
        adc_l, adc_r, bearing, flags = (np.asarray(x, dtype=np.int64) for x in (adc_l, adc_r, bearing, flags))
        mm_l, mm_r = self.mm[adc_l], self.mm_r[adc_r]
        state = np.zeros(np.broadcast(mm_l, mm_r, bearing, flags).shape, dtype=np.int64)
        for f, digits in zip(self.p.encoder.features, self.digits):
            digit = digits[KINDS[f.kind].source(VECTOR, mm_l, mm_r, bearing, flags)]
            state = state * f.size + digit
        action = self.best[state]
        if self.p.goal_q:
            duty_l, duty_r = self._goal_duties(action, mm_l, mm_r, np.broadcast_to(bearing, state.shape))
        else:
            duty_l, duty_r = self.duty_l_by_mm_r[action, mm_r], self.duty_r_by_mm_l[action, mm_l]
        return {
            "mm_left": mm_l,
            "mm_right": mm_r,
            "state": state,
            "action": action,
            "duty_left": duty_l,
            "duty_right": duty_r,
        }


def self_check(sc: Shortcut, vectors: Sequence[tuple[int, int, int, int]]) -> int:
    """Mismatches between the shortcut and ``reference.decide`` called once per vector."""
    v = np.array(vectors, dtype=np.int64).reshape(-1, 4)
    got = sc.decide(v[:, 0], v[:, 1], v[:, 2], v[:, 3])
    bad = 0
    for i, (l, r, b, f) in enumerate(v.tolist()):
        want = ref.decide(sc.p, sc.q8, l, r, b, f)
        if tuple(int(got[k][i]) for k in FIELDS) != tuple(want):
            bad += 1
    return bad


def random_vectors(p: Pipeline, n: int, seed: int) -> list[tuple[int, int, int, int]]:
    rng = random.Random(seed)
    hi = p.target.adc_max
    return [(rng.randint(0, hi), rng.randint(0, hi), rng.randint(0, 65535), rng.randint(0, 3)) for _ in range(n)]


def compare(want: dict[str, np.ndarray], got: np.ndarray) -> np.ndarray:
    """Boolean mask of records where any field differs."""
    bad = np.zeros(len(got), dtype=bool)
    for k in FIELDS:
        bad |= np.asarray(want[k]).reshape(-1) != got[k].astype(np.int64)
    return bad
