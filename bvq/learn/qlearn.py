"""Tabular Q-learning through the integer decision pipeline.

The learner sees exactly what the robot will see: the simulator's ADC counts go through the
pipeline's LUT and bins (:func:`bvq.pipeline.reference.encode`), the greedy choice uses the
same lowest-index tie rule, and wheel commands come from :func:`bvq.pipeline.reference.duty`
(so a variant's BV reflex acts during training as on the robot).

One decision (:func:`bvq.sim.decision.decision_step`, shared with :mod:`bvq.sim.env`) lasts
``decision_ticks`` 20 ms control ticks: the state and the action are taken at its first tick; a
BV reflex, if the variant has one, recomputes the duty from the current distances on every tick
(as the robot does). Its reward is::

    r = step                         once per decision (the paper's "-0.1 per timestep")
      + collision * new contacts     during the decision's ticks
      + goal                         on entering the goal zone (the episode ends there: see
                                     bvq.sim.decision for why not at the board's stop)
      + g * Phi(s') - Phi(s)         potential-based shaping, Phi = -k * d_goal, Phi(terminal) = 0,
                                     k = 0 switches it off; g = gamma (shaping_kind "ng", Ng et
                                     al. 1999) or g = 1 (shaping_kind "progress": k * metres gained)
      - c * E                        energy cost: E = electrical joules drawn from the pack during
                                     the decision's ticks (bvq.sim.energy); c = 0: off

(the logged episode reward leaves the shaping and energy terms out, so variants compare on the
same scale)
and the update is ``Q[s,a] += alpha * (r + gamma * max Q[s'] - Q[s,a])`` (no bootstrap on
the episode's end: the goal zone, or the board stopping short of it; a step-cap truncation does
bootstrap), made with the table's greedy choice by
a :class:`bvq.learn.learners.Learner` (default: Python floats). Exploration is epsilon-greedy with
epsilon falling linearly from ``eps_start`` at the first episode to ``eps_end`` at the last
(or at ``eps_decay_episodes``); alpha stays, or with ``alpha_end`` falls geometrically to it.

With ``average_last = N`` the returned table is the mean of the tables after each of the last N
episodes (iterate averaging); the log still shows the live table.

All randomness comes from one ``numpy.random.Generator`` seeded with the training seed: it
draws each episode's world seed, the layout (for many-layout variants) and, per episode, one
block of uniforms and random actions for the epsilon-greedy choices. Same seed, same bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple, Sequence

import numpy as np

from bvq.errors import BvqError
from bvq.learn import layouts
from bvq.learn.learners import FLOAT, Learner, zeros
from bvq.learn.monitor import Plateau, Stability
from bvq.pipeline import reference
from bvq.pipeline.spec import Pipeline
from bvq.sim.decision import RewardConfig, decision_step
from bvq.sim.energy import EnergyMeter


class EpisodeLog(NamedTuple):
    """One episode's row of the training log; read it by name (the CSV keeps this column order)."""

    episode: int
    reward: float  #: step + contact + goal rewards (no shaping or energy term)
    collisions: int
    path_length_m: float
    steps: int  #: control ticks
    success: int  #: 1 if the episode ended in the goal zone
    epsilon: float
    stability_pct: float  #: visited states whose greedy action held for a window, %
    q_mean: float  #: mean over states of max_a Q
    q_delta: float  #: mean |dQ| per update
    stage: int  #: curriculum stage
    layout_seed: int


LOG_FIELDS = EpisodeLog._fields


@dataclass(frozen=True)
class TrainConfig:
    """Learning parameters; the defaults are the paper's (section 3.2)."""

    episodes: int = 5000
    alpha: float = 0.1
    alpha_end: float = 0.0  #: >0: alpha falls geometrically from ``alpha`` to this at the last episode
    gamma: float = 0.9
    eps_start: float = 1.0
    eps_end: float = 0.1
    eps_decay_episodes: int = 0  #: 0: decay over all episodes (the paper)
    goal_reward: float = 10.0
    collision_reward: float = -5.0
    step_reward: float = -0.1
    window: int = 200  #: sliding window for plateau and stability
    stop_at_plateau: bool = False
    decision_ticks: int = 1  #: control ticks (20 ms) per decision
    shaping: float = 0.0  #: k in Phi = -k * distance to goal [reward per metre]
    shaping_kind: str = "ng"  #: "ng": gamma*Phi(s') - Phi(s); "progress": Phi(s') - Phi(s)
    energy_cost: float = 0.0  #: c: reward per joule of electrical energy (docs/energy.md)
    layouts: str = "single"  #: "single": the paper's one training maze; "many": a new one each episode
    average_last: int = 0  #: >0: the result is the mean of the tables after each of the last N episodes

    def __post_init__(self):
        if self.episodes < 1:
            raise BvqError("episodes must be at least 1")
        if not 0 < self.alpha <= 1 or not 0 <= self.gamma < 1:
            raise BvqError("alpha must be in (0, 1] and gamma in [0, 1)")
        if not 0 <= self.alpha_end <= self.alpha:
            raise BvqError("alpha_end must be in [0, alpha] (0: alpha stays)")
        if not 0 <= self.eps_end <= 1 or not 0 <= self.eps_start <= 1:
            raise BvqError("epsilon must stay within [0, 1]")
        if self.decision_ticks < 1:
            raise BvqError("decision_ticks must be at least 1")
        if self.layouts not in ("single", "many"):
            raise BvqError(f"layouts must be 'single' or 'many', not {self.layouts!r}")
        if self.shaping_kind not in ("ng", "progress"):
            raise BvqError(f"shaping_kind must be 'ng' or 'progress', not {self.shaping_kind!r}")
        if self.window < 2:
            raise BvqError("window must be at least 2 episodes")

    def alpha_at(self, episode: int) -> float:
        """The step size of an episode: ``alpha``, or falling geometrically to ``alpha_end``."""
        if not self.alpha_end or self.episodes <= 1:
            return self.alpha
        return self.alpha * (self.alpha_end / self.alpha) ** (episode / (self.episodes - 1))

    def epsilon(self, episode: int) -> float:
        n = self.eps_decay_episodes or self.episodes
        if n <= 1:
            return self.eps_end
        f = min(1.0, episode / (n - 1))
        return self.eps_start + (self.eps_end - self.eps_start) * f


@dataclass
class TrainResult:
    q: list[list[float]]
    log: list[EpisodeLog] = field(default_factory=list)  #: one row per episode
    plateau_episode: int | None = None
    episodes_run: int = 0
    stopped_at_plateau: bool = False

    def summary(self, last: int = 200) -> dict:
        """Means over the last ``last`` episodes (exploring at the final epsilon)."""
        tail = self.log[-last:]
        n = max(1, len(tail))
        return {
            "episodes_run": self.episodes_run,
            "plateau_episode": self.plateau_episode,
            "stopped_at_plateau": self.stopped_at_plateau,
            "last_window": len(tail),
            "reward_mean": round(sum(r.reward for r in tail) / n, 4),
            "success_rate": round(sum(r.success for r in tail) / n, 4),
            "collisions_mean": round(sum(r.collisions for r in tail) / n, 4),
            "stability_pct": tail[-1].stability_pct if tail else 0.0,
        }


def goal_distance(world) -> float:
    x, y = world.pose[0], world.pose[1]
    gx, gy = world.goal[0], world.goal[1]
    return math.hypot(gx - x, gy - y)


def train(
    worlds: Sequence,
    pipeline: Pipeline,
    cfg: TrainConfig,
    seed: int,
    on_episode: Callable[[int, EpisodeLog], None] | None = None,
    learner: Learner = FLOAT,
    per_stage: int = 1,
) -> TrainResult:
    """Train a Q-table in ``worlds``: ``per_stage`` worlds per curriculum stage (stage-major; the
    stages used in equal shares of the episodes), an episode in world ``ep % per_stage`` of its
    stage (``bvq train --randomize``: one world per drawn unit)."""
    if not worlds or len(worlds) % per_stage:
        raise BvqError("no training world")
    n_s, n_a = pipeline.n_states, pipeline.n_actions
    runner = _Episodes(worlds, pipeline, cfg, learner)
    rng = np.random.default_rng(seed)
    plateau = Plateau(cfg.window)
    stability = Stability(n_s, cfg.window)
    tail = _TailMean(n_s, n_a) if cfg.average_last > 0 else None
    result = TrainResult(q=learner.values(runner.q))
    single_layout = layouts.train_layout(seed)
    for ep in range(cfg.episodes):
        n_stages = len(worlds) // per_stage
        stage = min(n_stages - 1, ep * n_stages // cfg.episodes)
        world = worlds[stage * per_stage + ep % per_stage]
        n_dec = -(-world.max_steps // cfg.decision_ticks)
        eps = cfg.epsilon(ep)
        world_seed = int(rng.integers(0, layouts.EVAL_BASE))
        layout = single_layout if cfg.layouts == "single" else int(rng.integers(0, layouts.EVAL_BASE))
        explore = (rng.random(n_dec) < eps).tolist()
        random_a = rng.integers(0, n_a, n_dec).tolist()
        total, dq_mean, visited = runner.run(stage * per_stage + ep % per_stage, world_seed, layout, explore,
                                             random_a, cfg.alpha_at(ep))
        q = learner.values(runner.q)
        if tail is not None and ep >= cfg.episodes - cfg.average_last:
            tail.add(q)
        entry = EpisodeLog(
            ep, round(total, 6), int(world.collisions), round(float(world.path_length), 6),
            int(world.steps), int(world.in_goal_zone()), round(eps, 6),
            round(stability.update(ep, q, visited), 3),
            round(sum(max(row) for row in q) / n_s, 6), round(dq_mean, 8), stage, layout,
        )
        result.log.append(entry)
        result.episodes_run = ep + 1
        if plateau.add(total) and cfg.stop_at_plateau:
            result.stopped_at_plateau = True
        if on_episode is not None:
            on_episode(ep, entry)
        if result.stopped_at_plateau:
            break
    result.plateau_episode = plateau.episode
    result.q = tail.mean() if tail is not None and tail.n else learner.values(runner.q)
    return result


class _Episodes:
    """A run's table, and per training world its decision step and energy meter, made once."""

    def __init__(self, worlds: Sequence, pipeline: Pipeline, cfg: TrainConfig, learner: Learner):
        self.worlds, self.pipeline, self.cfg, self.learner = worlds, pipeline, cfg, learner
        self.q = learner.zeros(pipeline.n_states, pipeline.n_actions)
        rewards = RewardConfig(goal=cfg.goal_reward, collision=cfg.collision_reward, step=cfg.step_reward)
        self.meters = [EnergyMeter.for_world(w) if cfg.energy_cost else None for w in worlds]
        self.decide = [decision_step(w, pipeline, cfg.decision_ticks, rewards, m)
                       for w, m in zip(worlds, self.meters)]

    def run(self, stage: int, world_seed: int, layout: int, explore: list, random_a: list, alpha: float):
        """One episode, the table updated after every decision (``explore[i]``: take ``random_a[i]``).

        Returns the logged reward, the mean |dQ| per update and which states were visited.
        """
        cfg, pipeline, q = self.cfg, self.pipeline, self.q
        world, decide, meter = self.worlds[stage], self.decide[stage], self.meters[stage]
        greedy, update, encode = self.learner.greedy, self.learner.td_update, reference.encode
        gamma, k_shape, e_cost = cfg.gamma, cfg.shaping, cfg.energy_cost
        g_shape = gamma if cfg.shaping_kind == "ng" else 1.0
        max_steps = world.max_steps
        sens = world.reset(world_seed, layout)
        s = encode(pipeline, sens.mm_left, sens.mm_right, sens.bearing, sens.flags)
        phi = -k_shape * goal_distance(world) if k_shape else 0.0
        if meter is not None:
            meter.start(world)
        visited = [False] * len(q)
        total = dq_sum = 0.0
        n_upd = 0
        done = False
        for i in range(len(explore)):
            visited[s] = True
            a = random_a[i] if explore[i] else greedy(q[s])
            e0 = meter.energy_j if meter is not None else 0.0
            sens, r, _, done = decide(sens, a)
            s2 = encode(pipeline, sens.mm_left, sens.mm_right, sens.bearing, sens.flags)
            total += r
            if meter is not None:
                r -= e_cost * (meter.energy_j - e0)
            if k_shape and done:
                r -= phi  # gamma * Phi(terminal) - Phi(s), Phi(terminal) = 0
            elif k_shape:
                phi2 = -k_shape * goal_distance(world)
                r += g_shape * phi2 - phi
                phi = phi2
            delta = update(q, s, a, r, s2, done, alpha, gamma)
            dq_sum += delta if delta >= 0 else -delta
            n_upd += 1
            s = s2
            if done or world.steps >= max_steps:
                break
        visited[s] = True
        return total, dq_sum / max(1, n_upd), visited


class _TailMean:
    """Tail (Polyak) averaging: the snapshot at the last episode is one noisy draw of a table
    still moving with alpha = 0.1 and epsilon = 0.1; the mean over the tail is steadier."""

    def __init__(self, n_states: int, n_actions: int):
        self.acc = zeros(n_states, n_actions)
        self.n = 0

    def add(self, q: list[list[float]]) -> None:
        for ra, rq in zip(self.acc, q):
            for j in range(len(ra)):
                ra[j] += rq[j]
        self.n += 1

    def mean(self) -> list[list[float]]:
        return [[v / self.n for v in row] for row in self.acc]
