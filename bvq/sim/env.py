"""Gymnasium-style environment around :class:`~bvq.sim.world.World`.

Observation: the decision pipeline's state index (``reference.encode`` of the held ADC codes'
millimetres, the goal bearing and the contact flag). Action: an index into the pipeline's
action set, held for ``decision_ticks`` ticks by :func:`bvq.sim.decision.decision_step`, the
trainer's own decision step (so an optional BV reflex acts on every tick, as it does on the
robot, and the reward is the one training sums). gymnasium is an
optional dependency: without it a tiny stand-in base class and ``Discrete`` space are used.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bvq.pipeline import reference
from bvq.pipeline.spec import Pipeline
from bvq.sim.config import SimConfig, load_config
from bvq.sim.decision import RewardConfig, decision_step
from bvq.sim.world import World

try:  # pragma: no cover - exercised by whichever is installed
    import gymnasium as _gym
    from gymnasium.spaces import Discrete

    _Base: Any = _gym.Env
except ImportError:  # pragma: no cover

    class Discrete:  # type: ignore[no-redef]
        """Minimal stand-in for ``gymnasium.spaces.Discrete``."""

        def __init__(self, n: int, seed: int | None = None):
            self.n = int(n)
            self._rng = np.random.default_rng(seed)

        def sample(self) -> np.int64:
            return np.int64(self._rng.integers(self.n))

        def contains(self, x: Any) -> bool:
            return isinstance(x, (int, np.integer)) and 0 <= int(x) < self.n

        def seed(self, seed: int | None = None) -> None:
            self._rng = np.random.default_rng(seed)

    class _Base:  # type: ignore[no-redef]
        """Minimal stand-in for ``gymnasium.Env``: seeding semantics of ``reset(seed=...)``."""

        metadata: dict = {}
        render_mode = None
        _np_random: np.random.Generator | None = None

        @property
        def np_random(self) -> np.random.Generator:
            if self._np_random is None:
                self._np_random = np.random.default_rng()
            return self._np_random

        def reset(self, *, seed: int | None = None, options: dict | None = None):
            if seed is not None:
                self._np_random = np.random.default_rng(seed)

        @property
        def unwrapped(self):
            return self

        def close(self) -> None:
            pass


class BvqEnv(_Base):
    """One robot, one goal; ``reset(seed=..., options={"layout_seed": k})``."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        cfg: SimConfig | None = None,
        pipeline: Pipeline | None = None,
        rewards: RewardConfig = RewardConfig(),
        decision_ticks: int = 1,
    ):
        if decision_ticks < 1:
            raise ValueError("decision_ticks must be >= 1")
        self.cfg = cfg if cfg is not None else load_config("static")
        self.world = World(self.cfg, pipeline)
        self.pipeline = self.world.pipeline
        self.rewards = rewards
        self.decision_ticks = int(decision_ticks)
        self.observation_space = Discrete(self.pipeline.n_states)
        self.action_space = Discrete(self.pipeline.n_actions)
        self._decide = decision_step(self.world, ticks=self.decision_ticks, rewards=rewards)
        self._sensing = None

    def _obs(self, s) -> np.int64:
        return np.int64(reference.encode(self.pipeline, s.mm_left, s.mm_right, s.bearing, s.flags))

    def _info(self, new: int) -> dict:
        w = self.world
        return {
            "collisions": w.collisions,
            "new_collisions": new,
            "path_length": w.path_length,
            "steps": w.steps,
            "time_s": w.time_s,
            "success": w.in_goal_zone(),
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31 - 1))
        layout_seed = (options or {}).get("layout_seed")
        self._sensing = s = self.world.reset(seed, layout_seed)
        return self._obs(s), self._info(0)

    def step(self, action):
        if self._sensing is None:
            raise RuntimeError("call reset() before step()")
        a = int(action)
        if not 0 <= a < self.pipeline.n_actions:
            raise ValueError(f"action {action!r} outside 0..{self.pipeline.n_actions - 1}")
        s, reward, new, terminated = self._decide(self._sensing, a)
        self._sensing = s
        truncated = not terminated and self.world.steps >= self.world.max_steps
        return self._obs(s), float(reward), terminated, truncated, self._info(new)
