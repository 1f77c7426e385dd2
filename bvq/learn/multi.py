"""Tabular Q-learning with several robots in one arena (:class:`bvq.sim.arena.Arena`).

Every robot decides through its pipeline (:func:`bvq.sim.arena_decision.arena_decision`: each
robot's action held for ``decision_ticks``, rewards per robot or, with ``shared_reward``, the
team's mean) and learns by :mod:`bvq.learn.qlearn`'s rule, ``Q[s,a] += alpha (r + gamma max
Q[s'] - Q[s,a])`` (no bootstrap where its episode ends), epsilon-greedy with the same schedule.

* ``independent``: one table per robot, each learning from its own robot only;
* ``shared``: one table for all (parameter sharing), updated by every robot's decision in robot
  order, so it learns N times as fast from the same ticks.

An episode ends when every robot is in (its goal zone, its board's stop short of it, or its step
cap). All randomness comes from one generator seeded with the training seed: each episode's
world seed, its layout (from the training range, a new one every episode) and the exploration.
Same seed, same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bvq.learn import layouts
from bvq.learn.learners import FLOAT
from bvq.learn.qlearn import TrainConfig
from bvq.pipeline import reference
from bvq.sim.arena_decision import arena_decision
from bvq.sim.decision import RewardConfig

SHARING = ("independent", "shared")


@dataclass
class MultiResult:
    tables: list[list[list[float]]]  #: one per robot (``independent``) or one for all (``shared``)
    log: list[tuple]  #: per episode: (episode, reward, goals, robot contacts, other contacts, ticks)


def train_arena(arena, cfg: TrainConfig, seed: int, sharing: str = "independent",
                shared_reward: bool = False) -> MultiResult:
    """Learn ``cfg.episodes`` episodes in ``arena`` (every robot on the first robot's pipeline)."""
    if sharing not in SHARING:
        raise ValueError(f"sharing must be one of {SHARING}, not {sharing!r}")
    worlds = arena.worlds
    n = len(worlds)
    pipe = worlds[0].pipeline
    tables = [FLOAT.zeros(pipe.n_states, pipe.n_actions) for _ in range(1 if sharing == "shared" else n)]
    rewards = RewardConfig(goal=cfg.goal_reward, collision=cfg.collision_reward, step=cfg.step_reward)
    decide = arena_decision(arena, cfg.decision_ticks, rewards, shared_reward)
    rng = np.random.default_rng(seed)
    log = []
    for ep in range(cfg.episodes):
        world_seed = int(rng.integers(0, layouts.EVAL_BASE))
        layout = int(rng.integers(0, layouts.EVAL_BASE))
        n_dec = -(-arena.max_steps // cfg.decision_ticks)
        explore = rng.random((n_dec, n)) < cfg.epsilon(ep)
        random_a = rng.integers(0, pipe.n_actions, (n_dec, n)).tolist()
        total = _episode(arena, decide, tables, world_seed, layout, explore.tolist(), random_a, cfg.alpha_at(ep),
                         cfg.gamma)
        goals = sum(w.in_goal_zone() for w in worlds)
        robot = sum(arena.robot_contacts)
        log.append((ep, round(total, 6), goals, robot, sum(w.collisions for w in worlds) - robot, arena.steps))
    return MultiResult([FLOAT.values(t) for t in tables], log)


def _episode(arena, decide, tables, world_seed, layout, explore, random_a, alpha, gamma) -> float:
    """One episode, every robot's table updated after each joint decision; returns the summed reward."""
    worlds = arena.worlds
    n = len(worlds)
    pipe = worlds[0].pipeline
    encode, greedy, update = reference.encode, FLOAT.greedy, FLOAT.td_update
    table = [tables[k % len(tables)] for k in range(n)]
    sens = arena.reset(world_seed, layout)
    out = [not w.reached for w in worlds]
    total = 0.0
    for i in range(len(explore)):
        if not any(out):
            break
        states = [encode(pipe, s.mm_left, s.mm_right, s.bearing, s.flags) for s in sens]
        acts = [(random_a[i][k] if explore[i][k] else greedy(table[k][states[k]])) if out[k] else None
                for k in range(n)]
        sens, r, _, over = decide(sens, acts)
        for k in range(n):
            if acts[k] is None:
                continue
            s2 = encode(pipe, sens[k].mm_left, sens[k].mm_right, sens[k].bearing, sens[k].flags)
            update(table[k], states[k], acts[k], r[k], s2, over[k], alpha, gamma)
            total += r[k]
            out[k] = not over[k] and worlds[k].steps < worlds[k].max_steps
    return total
