"""A PettingZoo ``ParallelEnv`` around :class:`~bvq.sim.arena.Arena`: every robot an agent.

Agents ``robot_0`` ... ``robot_{N-1}``. Each one's observation is its pipeline's state index
(``reference.encode`` of its held readings, bearing and flags, as :class:`bvq.sim.env.BvqEnv`),
its action an index into its pipeline's action set, held for ``decision_ticks`` ticks by
:func:`bvq.sim.arena_decision.arena_decision` (rewards there; ``shared_reward`` pays the team's
mean). An agent is *terminated* in its goal zone or when its board stops short of it, and
*truncated* at its world's ``max_steps``; it then leaves ``agents`` and its robot stands where
it stopped. ``reset(seed=None, options={"layout_seed": k})`` draws the seed from the env's own
generator when none is given (Gymnasium's semantics). Passes ``pettingzoo.test.parallel_api_test``.
pettingzoo (``pip install 'bvq[multi]'``) is needed only to build the env.
"""

from __future__ import annotations

import numpy as np

from bvq.errors import BvqError
from bvq.pipeline import reference
from bvq.sim.arena import Arena, arena_scenario
from bvq.sim.arena_decision import arena_decision
from bvq.sim.decision import RewardConfig

try:  # pragma: no cover - exercised by whichever is installed
    from gymnasium.spaces import Discrete
    from pettingzoo import ParallelEnv as _Base
except ImportError:  # pragma: no cover
    _Base, Discrete = object, None


class BvqParallelEnv(_Base):
    """Several robots, each its own goal; ``BvqParallelEnv("swap", robots=4)``."""

    metadata = {"name": "bvq_arena_v0", "render_modes": []}

    def __init__(self, scenario: str = "swap", robots: int = 2, profiles=(), pipelines=None,
                 rewards: RewardConfig = RewardConfig(), decision_ticks: int = 1, shared_reward: bool = False,
                 arena: Arena | None = None):
        if Discrete is None:
            raise BvqError("the multi-agent env needs pettingzoo: pip install 'bvq[multi]'")
        if decision_ticks < 1:
            raise ValueError("decision_ticks must be >= 1")
        if arena is None:
            cfg, spec = arena_scenario(scenario, robots)
            arena = Arena(cfg, spec, profiles, pipelines)
        self.arena = arena
        self.possible_agents = [f"robot_{k}" for k in range(len(arena.worlds))]
        self.agents: list[str] = []
        self._index = {a: k for k, a in enumerate(self.possible_agents)}
        self._obs_spaces = {a: Discrete(w.pipeline.n_states) for a, w in zip(self.possible_agents, arena.worlds)}
        self._act_spaces = {a: Discrete(w.pipeline.n_actions) for a, w in zip(self.possible_agents, arena.worlds)}
        self._decide = arena_decision(arena, ticks=int(decision_ticks), rewards=rewards, shared=shared_reward)
        self._rng = np.random.default_rng()
        self._sensing = None

    def observation_space(self, agent: str):
        """The same space object every call (the API's rule)."""
        return self._obs_spaces[agent]

    def action_space(self, agent: str):
        return self._act_spaces[agent]

    def _obs(self, k: int) -> np.int64:
        s, p = self._sensing[k], self.arena.worlds[k].pipeline
        return np.int64(reference.encode(p, s.mm_left, s.mm_right, s.bearing, s.flags))

    def _info(self, k: int, new: int) -> dict:
        w = self.arena.worlds[k]
        return {"collisions": w.collisions, "robot_contacts": self.arena.robot_contacts[k], "new_collisions": new,
                "path_length": w.path_length, "steps": w.steps, "time_s": w.time_s, "success": w.in_goal_zone()}

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        else:
            seed = int(self._rng.integers(2**31 - 1))
        self._sensing = self.arena.reset(seed, (options or {}).get("layout_seed"))
        self.agents = list(self.possible_agents)
        return ({a: self._obs(k) for k, a in enumerate(self.agents)},
                {a: self._info(k, 0) for k, a in enumerate(self.agents)})

    def step(self, actions: dict):
        if self._sensing is None:
            raise RuntimeError("call reset() before step()")
        acts: list[int | None] = [None] * len(self.possible_agents)
        for agent in self.agents:
            if agent not in actions:
                raise ValueError(f"no action for live agent {agent}")
            a, k = int(actions[agent]), self._index[agent]
            if not 0 <= a < self._act_spaces[agent].n:
                raise ValueError(f"{agent}: action {actions[agent]!r} outside 0..{self._act_spaces[agent].n - 1}")
            acts[k] = a
        self._sensing, rewards, new, over = self._decide(self._sensing, acts)
        out: tuple[dict, dict, dict, dict, dict] = ({}, {}, {}, {}, {})
        for agent in self.agents:
            k = self._index[agent]
            w = self.arena.worlds[k]
            out[0][agent], out[1][agent] = self._obs(k), float(rewards[k])
            out[2][agent] = over[k]
            out[3][agent] = not over[k] and w.steps >= w.max_steps
            out[4][agent] = self._info(k, new[k])
        self.agents = [a for a in self.agents if not (out[2][a] or out[3][a])]
        return out

    def render(self) -> None:
        """No live view: ``bvq render --robots N`` draws an arena episode to a file."""

    def close(self) -> None:
        pass
