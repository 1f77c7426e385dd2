"""Tabular learners: how a Q-table is made, read greedily and updated, each defined once.

The trainer (:func:`bvq.learn.qlearn.train`) makes every choice and every update through a
:class:`Learner`, and ``tests/test_learners.py`` drives every learner in :data:`LEARNERS` on a
small MDP with a known Q* (and mutants of the update, which must fail there). A new learner
(the fixed-point one planned for the firmware) is covered by registering it here.
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Sequence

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

LEARNERS: dict[str, Learner] = {x.name: x for x in (FLOAT,)}
