"""One firmware-in-the-loop episode (``bvq hil``) and its tick-for-tick check against Python."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

from bvq.boards import target_of
from bvq.controllers.base import Controller
from bvq.controllers.episode import EpisodeResult, run_episode
from bvq.errors import BvqError
from bvq.hil.controller import HilController, RecordingQBV, compare_runs
from bvq.pipeline.policy import Policy
from bvq.robot import RobotProfile
from bvq.robot.curve import unit_pipeline
from bvq.sim.config import SimConfig, load_config, validate
from bvq.sim.world import World


@dataclass
class HilRun:
    result: EpisodeResult  #: the episode the board drove
    ticks: int
    round_trip_s: list[float]  #: sorted
    cycles: list[int]  #: sorted board decide cycles
    resends: int
    python_ticks: int | None = None  #: ticks of the identical pure-Python run (None: not compared)


def hil_config(policy: Policy, scenario: str, max_steps: int | None = None, base: SimConfig | None = None) -> SimConfig:
    """The scenario's world (or ``base``, an arena scenario's), measured by the board's own
    odometry, with the episode cap if given; the board decides every firmware tick, so the
    policy must have been trained at it."""
    cfg = replace(load_config(scenario) if base is None else base, bearing="odometry")
    policy.require_tick(cfg.dt_s, "the board's firmware", f"train with dt_s = {cfg.dt_s:g}")
    if max_steps is not None:
        try:
            cfg = validate(replace(cfg, max_steps=max_steps))
        except BvqError as e:
            raise BvqError(f"--max-steps {max_steps}: {e}") from None
    return cfg


def run_hil(link, policy: Policy, cfg: SimConfig, robot: RobotProfile, seed: int, compare: bool = True,
            wrap: Callable[[Controller], Controller] | None = None) -> HilRun:
    """Drive one seeded episode with the board's decisions; with ``compare``, demand that the
    pure-Python int8 controller and the world's odometry twin make the same decisions, poses,
    bearings and arrival, and the same trajectory. ``wrap`` (e.g. a frame recorder) drives the
    episode around the board's controller."""
    pipe = unit_pipeline(policy.pipeline(target_of(robot.board.name)), robot)  # each Sharp as the board reads it
    hil = HilController(link, pipe.target.pwm_max)
    res_h = run_episode(World(cfg, pipe, record=True, robot=robot), hil if wrap is None else wrap(hil), seed,
                        record=True)
    hil.close()
    run = HilRun(res_h, len(hil.steps), sorted(hil.round_trip_s), sorted(hil.cycles), hil.resends)
    if compare:
        py = RecordingQBV(pipe, policy.q, quantized=True)
        res_p = run_episode(World(cfg, pipe, record=True, robot=robot), py, seed, record=True)
        first, detail, traj_eq = compare_runs(py.steps, hil.steps, res_p.trajectory, res_h.trajectory)
        if first is not None:
            raise BvqError(f"HIL and Python runs differ at {detail}")
        if not traj_eq:
            raise BvqError("HIL and Python runs made the same decisions but the trajectories differ")
        run.python_ticks = len(py.steps)
    return run
