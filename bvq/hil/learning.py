"""Online learning in the loop (``bvq hil --online-learning``): an online-learning board drives
episode after episode of the simulator, learning as it goes, and its table is read back at the
end (:mod:`bvq.hil.pull`).

Before the first episode the board enters HIL mode (its own loop stops) and its learner is reset
to its boot state, so that it starts where the Python learner starts. Each episode is an ordinary
HIL episode (:func:`bvq.controllers.episode.run_episode`): HIL_ENTER is the board's
``bvq_reset``, a new episode for its learner. An episode that ends with the board's arrival sends
its last sensing (after the last step) too: the simulator's loop makes its terminal update on
it, and the board needs that tick, its arrival tick, to make its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from bvq.boards import target_of
from bvq.controllers.episode import EpisodeResult, run_episode
from bvq.hil.controller import HilController
from bvq.hil.pull import Puller
from bvq.pipeline.policy import Policy
from bvq.robot import RobotProfile
from bvq.sim.config import SimConfig
from bvq.sim.world import World
from bvq.telemetry import codec
from bvq.telemetry.fields import HIL_ENTER, LEARN_RESET, LEARN_STATUS_OP

TRIM_FLAG = 8  #: LEARN_STATUS flags: the board learns a wheel trim
FLOOR_FLAG = 16  #: LEARN_STATUS flags: the board learns its Sharp floor


@dataclass
class LearningRun:
    results: list[EpisodeResult] = field(default_factory=list)
    trajectories: list[list] = field(default_factory=list)
    ticks: int = 0
    table: list[int] = field(default_factory=list)  #: the board's table after the last episode
    updates: int = 0
    trim: int | None = None  #: the board's wheel trim t after the last episode (None: it has none)
    floor: list[int] | None = None  #: the board's Sharp floors f after the last episode (None: it has none)


def run_learning(link, policy: Policy, cfg: SimConfig, robot: RobotProfile, seeds: Sequence[int]) -> LearningRun:
    """The board learning on one episode per seed (layout = seed), from its learner's boot
    state; its table read back at the end."""
    pipe = policy.pipeline(target_of(robot.board.name))
    hil, pl = HilController(link, pipe.target.pwm_max), Puller(link)
    link.write(codec.encode(HIL_ENTER, {"timeout_ms": 0}))  # its own loop stops ...
    st = pl.command(LEARN_RESET)  # ... and its learner starts over
    run = LearningRun()
    for seed in seeds:
        world = World(cfg, pipe, record=True, robot=robot)
        run.results.append(run_episode(world, hil, seed))
        if world.reached:  # the arrival tick: the terminal update
            hil.act(world, world.sense())
        run.trajectories.append(list(world.trajectory))
        run.ticks += len(hil.steps)
    run.table, run.updates = pl.table(st["n_q"])  # still in HIL mode: its own loop would learn on
    end = pl.command(LEARN_STATUS_OP)
    run.trim = end["trim"] if end["flags"] & TRIM_FLAG else None
    run.floor = [end["floor_l"], end["floor_r"]] if end["flags"] & FLOOR_FLAG else None
    hil.close()
    return run
