"""The classical BV's gains tuned for one robot, on validation layouts.

A learned controller is judged against the best classical BV its robot can have, not against
gains tuned for ours: the shipped gains (0.8 / 1.8 / 0.1 / 600 mm) were found on the shipped
±15° pair, and a ±30° pair or a small fast chassis stalls with them in the crossed inhibition's
equilibrium (issue 21). The grid reaches down to 0.8 for the inhibition and 300 mm for the
range, and holds the shipped gains as one of its points, so a tuned BV is never worse on
validation than the shipped one. Ranking: most goals, then fewest contacts per episode.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass
from typing import Callable

from bvq.controllers.classical_bv import BVGains, ClassicalBV
from bvq.controllers.episode import run_episode
from bvq.learn import layouts
from bvq.robot import RobotProfile
from bvq.sim.config import SimConfig
from bvq.sim.world import World

#: the search (54 sets): base duty, crossed inhibition, goal bias, the range inhibition starts at
GRID = {"base": (0.6, 0.8), "k_inh": (0.8, 1.2, 1.8), "k_goal": (0.1, 0.2, 0.35), "range_mm": (300, 450, 600)}
#: validation layouts: eval_layout(VALIDATION_SEED, i), disjoint from training and from test seeds
VALIDATION_SEED = 20


@dataclass(frozen=True)
class Score:
    gains: BVGains
    trials: int
    successes: int
    contacts: float  #: per episode

    @property
    def success(self) -> float:
        return self.successes / self.trials

    def key(self) -> tuple[float, float]:
        """Sort key: most goals first, then fewest contacts."""
        return (-self.success, self.contacts)


def points(grid: dict = GRID) -> list[BVGains]:
    keys = ("base", "k_inh", "k_goal", "range_mm")
    return [BVGains(**dict(zip(keys, v))) for v in itertools.product(*(grid[k] for k in keys))]


def score(world: World, gains: BVGains, eval_seed: int, trials: int) -> Score:
    """The BV with ``gains`` on ``trials`` layouts of ``eval_seed``."""
    ctrl = ClassicalBV(gains)
    wins = hits = 0
    for i in range(trials):
        seed = layouts.eval_layout(eval_seed, i)
        r = run_episode(world, ctrl, seed=seed, layout_seed=seed)
        wins += r.success
        hits += r.collisions
    return Score(gains, trials, wins, hits / trials)


def tune(robot: RobotProfile, cfg: SimConfig, trials: int = 30, eval_seed: int = VALIDATION_SEED,
         grid: dict = GRID, on_point: Callable[[Score], None] | None = None) -> list[Score]:
    """Every grid point on the robot, best first (:meth:`Score.key`)."""
    world = World(cfg, robot=robot)
    out = []
    for g in points(grid):
        s = score(world, g, eval_seed, trials)
        out.append(s)
        if on_point is not None:
            on_point(s)
    return sorted(out, key=Score.key)


def gains_dict(g: BVGains) -> dict:
    return asdict(g)
