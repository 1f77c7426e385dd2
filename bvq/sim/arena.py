"""Several robots in one world: N :class:`~bvq.sim.world.World` robots (1 to 8, each its own
profile, pipeline and goal) in one pymunk space, ticking together.

Each robot is a ``World`` that :meth:`~bvq.sim.world.World.join` put into the arena's space, so
its motors, sensors, board, contacts and arrival are the one-robot world's code. The bodies
collide with each other, and each robot's rays see every other robot's body (robot ``k`` is in
pymunk shape-filter group ``k + 1``: its rays skip only its own body). A tick drives every
robot, steps the physics once, then settles every robot (pose, encoders, sensors, arrival) in
index order.

Seeds: robot 0 draws from ``default_rng(seed)`` exactly as a one-robot world does, robot ``k``
from ``default_rng((seed, k))``; the layout comes from ``layout_seed`` and the placement
(:mod:`bvq.sim.arena_layout`) from ``default_rng((layout_seed, 1))``. A one-robot arena on a
maze scenario is therefore the one-robot world, byte for byte (tested). Moving discs run only
in a one-robot arena (they keep clear of one start and one goal; with several robots
``dynamic.count > 0`` is refused).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import replace

import numpy as np

from bvq.errors import BvqError
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import RobotProfile
from bvq.sim.arena_layout import ArenaSpec, check_spec, place
from bvq.sim.config import SCENARIOS, SimConfig, check_robot_fits, load_config, validate
from bvq.sim.maze import generate_layout
from bvq.sim.movers import CT_MOVER, CT_STATIC
from bvq.sim.space import CT_ROBOT, arena
from bvq.sim.world import Sensing, Tick, World

#: scenarios of their own placement, in an empty arena; every world scenario is a "maze" one
OPEN_SCENARIOS = ("swap", "crossing")
_CACHE = 64


def arena_scenario(name: str, robots: int) -> tuple[SimConfig, ArenaSpec]:
    """The world and the placement of scenario ``name`` for ``robots`` robots: ``swap`` and
    ``crossing`` in the static scenario's arena without obstacles, any world scenario (``static``,
    ``noisy``, ``corridor``, ...) its own layouts with the ``maze`` placement."""
    if name in OPEN_SCENARIOS:
        cfg = load_config("static")
        return replace(cfg, maze=replace(cfg.maze, density=0.0)), ArenaSpec(name, robots)
    if name not in SCENARIOS:
        raise BvqError(f"unknown scenario {name!r} (choose from {', '.join((*OPEN_SCENARIOS, *SCENARIOS))})")
    return load_config(name), ArenaSpec("maze", robots)


def profiles_for(n: int, profiles) -> list[RobotProfile]:
    """One profile per robot: those given, the last one repeated for the rest (the shipped robot
    when none is given); more profiles than robots is an error."""
    profiles = list(profiles)
    if len(profiles) > n:
        raise BvqError(f"arena: {len(profiles)} robot profiles for {n} robot{'s' if n != 1 else ''}: "
                       "give at most one per robot")
    if not profiles:
        profiles = [DEFAULT_ROBOT]
    return profiles + [profiles[-1]] * (n - len(profiles))


class Arena:
    """A seeded, deterministic simulation of several robots in one layout."""

    def __init__(self, cfg: SimConfig, spec: ArenaSpec, profiles=(), pipelines=None, record: bool = False,
                 fast: bool = True):
        self.cfg = validate(cfg)
        self.spec = check_spec(spec)
        n = spec.robots
        self.profiles = profiles_for(n, profiles)
        if cfg.dynamic.count and n > 1:
            raise BvqError(f"arena: moving discs run with one robot only; set dynamic.count = 0 for {n} robots")
        pipes = list(pipelines) if pipelines is not None else [None] * n
        if len(pipes) != n:
            raise BvqError(f"arena: {len(pipes)} pipelines for {n} robots")
        for p in self.profiles:
            check_robot_fits(cfg, p)
        self.worlds = [World(cfg, pipes[k], record, fast, self.profiles[k]) for k in range(n)]
        self.max_steps = max(w.max_steps for w in self.worlds)
        self._placed: OrderedDict = OrderedDict()
        self._gen = 0
        self.robot_contacts = [0] * n

    def placed(self, layout_seed: int):
        """(layout, starts, goals) of ``layout_seed`` (kept for the last few seeds)."""
        hit = self._placed.get(layout_seed)
        if hit is None:
            radii = [p.radius_m for p in self.profiles]
            m = self.cfg.maze
            lay = generate_layout(m, max(radii), np.random.default_rng(layout_seed))
            hit = (lay, *place(self.spec, lay, radii, m.clearance_m, m.cell_m, m.max_tries,
                               np.random.default_rng((layout_seed, 1))))
            self._placed[layout_seed] = hit
            if len(self._placed) > _CACHE:
                self._placed.popitem(last=False)
        return hit

    def reset(self, seed: int, layout_seed: int | None = None) -> list[Sensing]:
        """Start an episode for every robot; returns what each senses at power-up."""
        self.seed = int(seed)
        self.layout_seed = int(seed if layout_seed is None else layout_seed)
        lay, starts, goals = self.placed(self.layout_seed)
        self.layout = lay
        space = self.space = arena(self.cfg, lay)
        for k, w in enumerate(self.worlds):
            w.join(space, lay, seed, starts[k], goals[k], stream=k, group=k + 1)
        if self.cfg.dynamic.count:
            self.worlds[0].start_movers()
        self._gen += 1
        self.robot_contacts = [0] * len(self.worlds)
        self._handlers(space, self._gen)
        return [w.power_up() for w in self.worlds]

    def _handlers(self, space, gen: int) -> None:
        """One pair of pymunk callbacks for every robot's contacts, handed to the robots they
        touch; a contact between two robots is a new event for each and a robot-robot one."""
        index = {w.shape: k for k, w in enumerate(self.worlds)}
        worlds, counts = self.worlds, self.robot_contacts

        def begin(arb, _space, _data):
            if gen != self._gen:
                return
            mine = [index[s] for s in arb.shapes if s in index]
            for k in mine:
                if worlds[k].contact_begin(arb) and len(mine) == 2:
                    counts[k] += 1

        def separate(arb, _space, _data):
            if gen != self._gen:
                return
            for s in arb.shapes:
                if s in index:
                    worlds[index[s]].contact_end(arb)

        for other in (CT_STATIC, CT_MOVER, CT_ROBOT):
            space.on_collision(CT_ROBOT, other, begin=begin, separate=separate)

    def sense(self) -> list[Sensing]:
        return [w.sense() for w in self.worlds]

    def step(self, duties) -> list[Tick]:
        """One tick: robot ``k`` driven with ``duties[k]`` = (left, right) PWM fractions."""
        worlds = self.worlds
        for w, (left, right) in zip(worlds, duties):
            w.drive(left, right)
        worlds[0].step_space()
        return [w.settle() for w in worlds]

    @property
    def steps(self) -> int:
        return self.worlds[0].steps

    @property
    def goals(self) -> list[tuple[float, float]]:
        return [w.goal for w in self.worlds]
