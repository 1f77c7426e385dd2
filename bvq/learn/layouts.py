"""Which maze layouts training may see and which are kept for evaluation.

Layout seeds are split in two disjoint ranges so no evaluation layout is ever trained on:

* training: ``[0, EVAL_BASE)``; a single-layout variant trains on ``seed`` itself, a
  many-layout variant draws from this range with the training generator;
* evaluation: ``EVAL_BASE + eval_seed * EVAL_STRIDE + trial`` for trial ``0..trials-1``
  (``trials <= EVAL_STRIDE``), which is always ``>= EVAL_BASE``.
"""

from __future__ import annotations

from bvq.errors import BvqError

EVAL_BASE = 1 << 30  #: first evaluation layout seed; training seeds stay below it
EVAL_STRIDE = 100_000  #: evaluation layouts per evaluation seed


def train_layout(seed: int) -> int:
    """The one layout a single-layout variant trains on."""
    return seed % EVAL_BASE


def eval_layout(eval_seed: int, trial: int) -> int:
    if not 0 <= trial < EVAL_STRIDE:
        raise BvqError(f"at most {EVAL_STRIDE} evaluation trials per seed")
    if eval_seed < 0 or EVAL_BASE + eval_seed * EVAL_STRIDE + trial >= 1 << 62:
        raise BvqError("evaluation seed out of range")
    return EVAL_BASE + eval_seed * EVAL_STRIDE + trial
