"""Several boards in the loop (``bvq hil --port P1 --port P2 ...``): one board per robot of one
simulated arena (:class:`bvq.sim.arena.Arena`), each fed its own robot's ADC codes, encoder
counts and contact flag every tick, each robot driven by its board's duties.

Boards may be of different targets (each robot's profile names its board, and each board runs
firmware exported for it). With ``compare``, the same arena is run again with the pure-Python
int8 controller for every robot (:class:`~bvq.hil.controller.RecordingQBV`), and for every board
the decisions, odometry (pose, bearing, arrival), memory and trajectory must be the Python run's,
tick for tick: one differing board fails the run, naming its port.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from bvq.boards import target_of
from bvq.controllers.arena_episode import Observer, RobotResult, run_arena_episode
from bvq.errors import BvqError
from bvq.hil.controller import HilController, RecordingQBV, compare_runs
from bvq.pipeline.policy import Policy
from bvq.robot.curve import unit_pipeline
from bvq.sim.arena import Arena
from bvq.sim.config import SimConfig


@dataclass
class BoardRun:
    port: str
    result: RobotResult
    ticks: int
    round_trip_s: list[float]  #: sorted
    cycles: list[int]  #: sorted board decide cycles
    resends: int
    python_ticks: int | None = None


@dataclass
class ArenaHilRun:
    boards: list[BoardRun] = field(default_factory=list)
    robot_contacts: int = 0


def check_ports(ports: Sequence[str]) -> None:
    """Each board needs its own port: a port given twice is an error."""
    dup = next((p for i, p in enumerate(ports) if p in ports[:i]), None)
    if dup is not None:
        raise BvqError(f"--port {dup} is given twice: each board needs its own port")


def run_arena_hil(links: dict[str, object], policy: Policy, cfg: SimConfig, spec, profiles, seed: int,
                  compare: bool = True, observe: Observer | None = None, hils=None) -> ArenaHilRun:
    """One seeded arena episode, robot ``k`` driven by the board on the ``k``-th port of
    ``links`` (port -> link); see the module docstring for ``compare``. ``hils``, if given, are
    the boards' controllers (a recorder reads their decisions)."""
    ports = list(links)
    pipes = [unit_pipeline(policy.pipeline(target_of(p.board.name)), p) for p in profiles]  # each board's own Sharps
    hils = hils or boards(links, pipes)
    arena = Arena(cfg, spec, profiles, pipes, record=True)
    try:
        res = run_arena_episode(arena, hils, seed, record=True, observe=observe)
    finally:
        for h in hils:
            h.close()
    run = ArenaHilRun([BoardRun(port, r, len(h.steps), sorted(h.round_trip_s), sorted(h.cycles), h.resends)
                       for port, r, h in zip(ports, res, hils)], sum(arena.robot_contacts))
    if compare:
        pys = [RecordingQBV(pipe, policy.q, quantized=True) for pipe in pipes]
        twin = Arena(cfg, spec, profiles, pipes, record=True)
        run_arena_episode(twin, pys, seed, record=True)
        for k, (py, h) in enumerate(zip(pys, hils)):
            first, detail, traj_eq = compare_runs(py.steps, h.steps, twin.worlds[k].trajectory,
                                                  arena.worlds[k].trajectory)
            if first is not None:
                raise BvqError(f"board {k} on {ports[k]}: HIL and Python runs differ at {detail}")
            if not traj_eq:
                raise BvqError(f"board {k} on {ports[k]}: the same decisions but the trajectories differ")
            run.boards[k].python_ticks = len(py.steps)
    return run


def boards(links: dict[str, object], pipes) -> list[HilController]:
    """One HIL controller per board, each at its own target's PWM scale."""
    return [HilController(link, pipe.target.pwm_max, name=f"Q-BV (HIL {port})")
            for (port, link), pipe in zip(links.items(), pipes)]
