"""Tabular learners: how a Q-table is made, read greedily and updated, each defined once.

The trainer (:func:`bvq.learn.qlearn.train`) makes every choice and every update through a
:class:`Learner`, and ``tests/learn/test_learners.py`` drives every learner in :data:`LEARNERS` on a
small MDP with a known Q* (and mutants of the update, which must fail there). A new learner
(the fixed-point one planned for the firmware) is covered by registering it here.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Sequence

from bvq.pipeline import learner as fx
from bvq.pipeline.learner import Q_ONE

Table = list  #: one row per state, one entry per action, in the learner's own number type


class Learner(NamedTuple):
    """What the trainer needs of a table: plain functions, so its hot loop binds each once."""

    name: str
    zeros: Callable[[int, int], Table]
    """The zero-initialised table (the paper's start), ``n_states`` x ``n_actions``."""
    greedy: Callable[[Sequence], int]
    """A row's greedy action: lowest index on ties, the firmware's rule (``reference.argmax``)."""
    td_update: Callable[..., float]
    """``(q, s, a, r, s2, terminal, alpha, gamma) -> the change of Q[s][a]`` in reward units."""
    values: Callable[[Table], list[list[float]]]
    """The table in reward units (what the log, the averaging and the policy file see)."""
    tolerance: float
    """How close to Q* (reward units) it must get on the test's deterministic corridor MDP."""


def zeros(n_states: int, n_actions: int) -> list[list[float]]:
    return [[0.0] * n_actions for _ in range(n_states)]


def greedy(row: Sequence) -> int:
    """The best action, lowest index on ties: :func:`bvq.pipeline.reference.argmax`'s rule in two
    builtins (``max`` keeps the first maximum), because the trainer asks on every greedy decision."""
    return row.index(max(row))


def td_update(q: list[list[float]], s: int, a: int, r: float, s2: int, terminal: bool,
              alpha: float, gamma: float) -> float:
    """``Q[s][a] += alpha * (r + gamma * max Q[s2] - Q[s][a])``; no bootstrap from a terminal ``s2``."""
    row = q[s]
    target = r if terminal else r + gamma * max(q[s2])
    delta = alpha * (target - row[a])
    row[a] += delta
    return delta


def _as_is(q: list[list[float]]) -> list[list[float]]:
    """A float table already is in reward units (the live table, not a copy)."""
    return q


#: Python floats: what ``bvq train`` runs and the policy file stores.
FLOAT = Learner("float", zeros, greedy, td_update, _as_is, 1e-6)


def _fixed_zeros(n_states: int, n_actions: int) -> list[list[int]]:
    return [[0] * n_actions for _ in range(n_states)]


def _fixed_update(q: list[list[int]], s: int, a: int, r: float, s2: int, terminal: bool,
                  alpha: float, gamma: float) -> float:
    """The board's update (:func:`bvq.pipeline.learner.td_value`) with the reward, alpha and gamma
    turned into its integers as :func:`bvq.pipeline.learner.params` turns them."""
    p = fx.params(1, 1, alpha=alpha, gamma=gamma)
    old = q[s][a]
    q[s][a] = fx.td_value(old, max(q[s2]), fx.to_q(r), terminal, p.alpha_shift, p.gamma_q15)
    return (q[s][a] - old) / fx.Q_ONE


def _fixed_values(q: list[list[int]]) -> list[list[float]]:
    return [[v / Q_ONE for v in row] for row in q]


#: The board's int16 Q8.8 learner (docs/online.md): rounding the reward to 1/256, gamma to
#: 1/32768 and each step to 1/256 leaves it within 0.05 reward units of Q* on the test corridor.
FIXED = Learner("fixed", _fixed_zeros, greedy, _fixed_update, _fixed_values, 0.05)

LEARNERS: dict[str, Learner] = {x.name: x for x in (FLOAT, FIXED)}
