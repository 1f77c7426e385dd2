"""Tabular Q-learning through the integer decision pipeline.

The learner sees exactly what the robot will see: the simulator's ADC counts go through the
pipeline's LUT and bins (:func:`bvq.pipeline.reference.encode`), the greedy choice uses the
same lowest-index tie rule, and wheel commands come from :func:`bvq.pipeline.reference.duty`
(so a variant's BV reflex acts during training as on the robot).

One decision lasts ``decision_ticks`` 20 ms control ticks: the state and the action are taken
at its first tick; a BV reflex, if the variant has one, recomputes the duty from the current
distances on every tick (as :mod:`bvq.sim.env` and the robot do). Its reward is::

    r = step                         once per decision (the paper's "-0.1 per timestep")
      + collision * new contacts     during the decision's ticks
      + goal                         if the goal was reached
      + g * Phi(s') - Phi(s)         potential-based shaping, Phi = -k * d_goal, Phi(terminal) = 0,
                                     k = 0 switches it off; g = gamma (shaping_kind "ng", Ng et
                                     al. 1999) or g = 1 (shaping_kind "progress": k * metres gained)
      - c * E                        energy cost: E = electrical joules drawn from the pack during
                                     the decision's ticks (bvq.sim.energy); c = 0: off

(the logged episode reward leaves the shaping and energy terms out, so variants compare on the
same scale)
and the update is ``Q[s,a] += alpha * (r + gamma * max Q[s'] - Q[s,a])`` (no bootstrap on
reaching the goal; a step-cap truncation does bootstrap). Exploration is epsilon-greedy with
epsilon falling linearly from ``eps_start`` at the first episode to ``eps_end`` at the last
(or at ``eps_decay_episodes``).

With ``average_last = N`` the returned table is the mean of the tables after each of the last N
episodes (iterate averaging); the log still shows the live table.

All randomness comes from one ``numpy.random.Generator`` seeded with the training seed: it
draws each episode's world seed, the layout (for many-layout variants) and, per episode, one
block of uniforms and random actions for the epsilon-greedy choices. Same seed, same bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from bvq.errors import BvqError
from bvq.learn import layouts
from bvq.learn.monitor import Plateau, Stability
from bvq.pipeline import reference
from bvq.pipeline.spec import Pipeline

LOG_FIELDS = (
    "episode", "reward", "collisions", "path_length_m", "steps", "success", "epsilon",
    "stability_pct", "q_mean", "q_delta", "stage", "layout_seed",
)


@dataclass(frozen=True)
class TrainConfig:
    """Learning parameters; the defaults are the paper's (section 3.2)."""

    episodes: int = 5000
    alpha: float = 0.1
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

    def epsilon(self, episode: int) -> float:
        n = self.eps_decay_episodes or self.episodes
        if n <= 1:
            return self.eps_end
        f = min(1.0, episode / (n - 1))
        return self.eps_start + (self.eps_end - self.eps_start) * f


@dataclass
class TrainResult:
    q: list[list[float]]
    log: list[tuple] = field(default_factory=list)  #: one row per episode, LOG_FIELDS
    plateau_episode: int | None = None
    episodes_run: int = 0
    stopped_at_plateau: bool = False

    def summary(self, last: int = 200) -> dict:
        """Means over the last ``last`` episodes (exploring at the final epsilon)."""
        tail = self.log[-last:]
        n = max(1, len(tail))
        col = LOG_FIELDS.index
        return {
            "episodes_run": self.episodes_run,
            "plateau_episode": self.plateau_episode,
            "stopped_at_plateau": self.stopped_at_plateau,
            "last_window": len(tail),
            "reward_mean": round(sum(r[col("reward")] for r in tail) / n, 4),
            "success_rate": round(sum(r[col("success")] for r in tail) / n, 4),
            "collisions_mean": round(sum(r[col("collisions")] for r in tail) / n, 4),
            "stability_pct": tail[-1][col("stability_pct")] if tail else 0.0,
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
    on_episode: Callable[[int, tuple], None] | None = None,
) -> TrainResult:
    """Train a Q-table in ``worlds`` (one per curriculum stage, used in equal shares of the episodes)."""
    if not worlds:
        raise BvqError("no training world")
    n_s, n_a = pipeline.n_states, pipeline.n_actions
    q = [[0.0] * n_a for _ in range(n_s)]
    rng = np.random.default_rng(seed)
    plateau = Plateau(cfg.window)
    stability = Stability(n_s, cfg.window)
    result = TrainResult(q=q)

    alpha, gamma = cfg.alpha, cfg.gamma
    r_goal, r_coll, r_step = cfg.goal_reward, cfg.collision_reward, cfg.step_reward
    k_shape = cfg.shaping
    g_shape = gamma if cfg.shaping_kind == "ng" else 1.0
    e_cost = cfg.energy_cost
    meters = None
    if e_cost:
        from bvq.sim.energy import EnergyMeter

        meters = [EnergyMeter.for_world(w) for w in worlds]
    ticks = cfg.decision_ticks
    pwm = float(pipeline.target.pwm_max)
    encode, duty = reference.encode, reference.duty
    # Wheel commands per action without a reflex do not depend on the distances: precompute.
    fixed = None if pipeline.reflex_gain_q8 else [(l / pwm, r / pwm) for l, r in pipeline.duties]
    single_layout = layouts.train_layout(seed)
    n_stages = len(worlds)

    avg_from = cfg.episodes - cfg.average_last if cfg.average_last > 0 else cfg.episodes
    acc = [[0.0] * n_a for _ in range(n_s)] if cfg.average_last > 0 else None
    n_acc = 0

    for ep in range(cfg.episodes):
        stage = min(n_stages - 1, ep * n_stages // cfg.episodes)
        world = worlds[stage]
        max_steps = world.cfg.max_steps
        n_dec = -(-max_steps // ticks)
        eps = cfg.epsilon(ep)
        world_seed = int(rng.integers(0, layouts.EVAL_BASE))
        layout = single_layout if cfg.layouts == "single" else int(rng.integers(0, layouts.EVAL_BASE))
        explore = (rng.random(n_dec) < eps).tolist()
        random_a = rng.integers(0, n_a, n_dec).tolist()

        sens = world.reset(world_seed, layout)
        mm_l, mm_r = sens.mm_left, sens.mm_right
        s = encode(pipeline, mm_l, mm_r, sens.bearing, sens.flags)
        phi = -k_shape * goal_distance(world) if k_shape else 0.0
        meter = meters[stage] if meters else None
        if meter is not None:
            meter.start(world)
        visited = [False] * n_s
        total = 0.0
        dq_sum = 0.0
        n_upd = 0
        reached = False
        step = world.step
        for i in range(n_dec):
            visited[s] = True
            row = q[s]
            if explore[i]:
                a = random_a[i]
            else:
                a = 0
                best = row[0]
                for j in range(1, n_a):
                    if row[j] > best:
                        best = row[j]
                        a = j
            if fixed is not None:
                left, right = fixed[a]
            r = r_step
            e0 = meter.energy_j if meter is not None else 0.0
            for t in range(ticks):
                if fixed is None:  # the reflex acts on every tick's distances, as on the robot
                    if t:
                        sens = world.sense()
                    dl, dr = duty(pipeline, a, sens.mm_left, sens.mm_right)
                    left, right = dl / pwm, dr / pwm
                tick = step(left, right)
                if meter is not None:
                    meter.update(world)
                if tick.new_collisions:
                    r += r_coll * tick.new_collisions
                if tick.reached:
                    reached = True
                    break
                if world.steps >= max_steps:
                    break
            sens = world.sense()
            mm_l, mm_r = sens.mm_left, sens.mm_right
            s2 = encode(pipeline, mm_l, mm_r, sens.bearing, sens.flags)
            if reached:
                r += r_goal
                total += r
                if meter is not None:
                    r -= e_cost * (meter.energy_j - e0)
                if k_shape:
                    r -= phi  # gamma * Phi(terminal) - Phi(s), Phi(terminal) = 0
                target = r
            else:
                total += r
                if meter is not None:
                    r -= e_cost * (meter.energy_j - e0)
                if k_shape:
                    phi2 = -k_shape * goal_distance(world)
                    r += g_shape * phi2 - phi
                    phi = phi2
                row2 = q[s2]
                best2 = row2[0]
                for j in range(1, n_a):
                    if row2[j] > best2:
                        best2 = row2[j]
                target = r + gamma * best2
            delta = alpha * (target - row[a])
            row[a] += delta
            dq_sum += delta if delta >= 0 else -delta
            n_upd += 1
            s = s2
            if reached or world.steps >= max_steps:
                break
        visited[s] = True

        if ep >= avg_from:
            for ra, rq in zip(acc, q):
                for j in range(n_a):
                    ra[j] += rq[j]
            n_acc += 1
        stab = stability.update(ep, q, visited)
        q_mean = sum(max(rw) for rw in q) / n_s
        entry = (
            ep, round(total, 6), int(world.collisions), round(float(world.path_length), 6),
            int(world.steps), int(bool(reached)), round(eps, 6), round(stab, 3), round(q_mean, 6),
            round(dq_sum / max(1, n_upd), 8), stage, layout,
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
    if n_acc:
        # Tail (Polyak) averaging: the snapshot at the last episode is one noisy draw of a table
        # still moving with alpha = 0.1 and epsilon = 0.1; the mean over the tail is steadier.
        result.q = [[v / n_acc for v in row] for row in acc]
    return result
