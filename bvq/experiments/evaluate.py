"""Q-BV against the classical BV on the same seeded, unseen layouts, with honest statistics.

Trial ``i`` of evaluation seed ``S`` uses layout and world seed ``layouts.eval_layout(S, i)``
(never a training layout). Both controllers drive the identical world (same maze, start,
goal, noise draws). Collisions per episode are compared with a two-tailed Welch t-test; path
length over all trials; completion time over the successful trials only (a failed trial has
no completion time, only the step cap).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from bvq.controllers.classical_bv import ClassicalBV
from bvq.controllers.episode import EpisodeResult, run_episode
from bvq.controllers.qbv import QBV
from bvq.learn import layouts
from bvq.pipeline import policy as pf
from bvq.robot import RobotProfile, trained_for
from bvq.sim.config import SimConfig, load_config
from bvq.sim.power import DEFAULT_MODEL
from bvq.sim.world import World
from bvq.stats import Welch, mean_ci95, welch, wilson_ci95


@dataclass
class Summary:
    name: str
    trials: int
    successes: int
    success_ci: tuple[float, float]
    collisions: tuple[float, float, float]  #: mean, CI low, CI high
    path_m: tuple[float, float, float]
    time_s: tuple[float, float, float] | None  #: successful trials only
    memory_bytes: int
    energy_j: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: per episode, mean and CI (docs/energy.md)
    mean_power_w: float = 0.0  #: total energy / total time over all trials
    peak_power_w: float = 0.0  #: highest 20 ms power in any trial
    peak_current_a: float = 0.0  #: highest motor current in any trial
    motor_energy_j: float = 0.0  #: per episode, mean: the part the wheels cost beyond the electronics
    high_load_s: float = 0.0  #: per episode, mean time a motor drew over half its stall current
    j_per_m: float = math.nan  #: total energy / total path length (nan if the robot never moved)
    odometry_error_mm: tuple[float, float] = (0.0, 0.0)  #: at episode end: mean, 95th percentile
    stopped_out: int = 0  #: episodes the board ended sure it had arrived, outside the goal zone (docs/robot.md)

    @property
    def battery_life_h(self) -> float:
        """Hours on the model's 2000 mAh pack at this mean power (the paper says ~6 h)."""
        return DEFAULT_MODEL.battery_life_h(self.mean_power_w)

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0


def run_trials(world, controllers: Sequence, eval_seed: int, trials: int,
               on_trial: Callable[[int], None] | None = None) -> dict[str, list[EpisodeResult]]:
    out: dict[str, list[EpisodeResult]] = {c.name: [] for c in controllers}
    for i in range(trials):
        seed = layouts.eval_layout(eval_seed, i)
        for c in controllers:
            out[c.name].append(run_episode(world, c, seed=seed, layout_seed=seed))
        if on_trial is not None:
            on_trial(i)
    return out


def summarize(name: str, results: list[EpisodeResult], memory_bytes: int) -> Summary:
    n = len(results)
    k = sum(r.success for r in results)
    times = [r.time_s for r in results if r.success]
    dist = sum(r.path_length_m for r in results)
    return Summary(
        name=name, trials=n, successes=k, success_ci=wilson_ci95(k, n),
        collisions=mean_ci95([r.collisions for r in results]),
        path_m=mean_ci95([r.path_length_m for r in results]),
        time_s=mean_ci95(times) if times else None,
        memory_bytes=memory_bytes,
        energy_j=mean_ci95([r.energy_j for r in results]),
        mean_power_w=sum(r.energy_j for r in results) / max(1e-12, sum(r.time_s for r in results)),
        peak_power_w=max((r.peak_power_w for r in results), default=0.0),
        peak_current_a=max((r.peak_current_a for r in results), default=0.0),
        motor_energy_j=sum(r.motor_energy_j for r in results) / n,
        high_load_s=sum(r.high_load_s for r in results) / n,
        j_per_m=sum(r.energy_j for r in results) / dist if dist > 0 else math.nan,
        odometry_error_mm=odometry_error(results),
        stopped_out=sum(r.arrived and not r.success for r in results),
    )


def odometry_error(results: list[EpisodeResult]) -> tuple[float, float]:
    """(mean, 95th percentile) of the board's position error at the end of each episode, mm."""
    e = np.array([1000.0 * r.odometry_error_m for r in results]) if results else np.zeros(1)
    return float(e.mean()), float(np.percentile(e, 95))


def welch_fields(a: list[EpisodeResult], b: list[EpisodeResult], fields: Sequence[str]) -> dict[str, Welch]:
    """Welch test of a against b on each named :class:`EpisodeResult` field, over all trials."""
    return {f: welch([getattr(r, f) for r in a], [getattr(r, f) for r in b]) for f in fields}


def compare(a: list[EpisodeResult], b: list[EpisodeResult]) -> dict[str, Welch | None]:
    """Welch tests of a against b: collisions, path length, energy, completion time (successes only)."""
    w = welch_fields(a, b, ("collisions", "path_length_m", "energy_j"))
    out: dict[str, Welch | None] = {"collisions": w["collisions"], "path_m": w["path_length_m"],
                                    "energy_j": w["energy_j"]}
    ta = [r.time_s for r in a if r.success]
    tb = [r.time_s for r in b if r.success]
    out["time_s"] = welch(ta, tb) if len(ta) >= 2 and len(tb) >= 2 else None
    return out


def load_inputs(policy_path, scenario: str, toml) -> tuple[pf.Policy, SimConfig]:
    """The policy and the world to evaluate it in, refused if the table was trained at
    another control tick than the world runs at."""
    policy = pf.load(policy_path)
    cfg = load_config(scenario, toml)
    policy.require_tick(cfg.dt_s, "this world", "evaluate with the --config it was trained with")
    return policy, cfg


def evaluate_policy(policy: pf.Policy, cfg: SimConfig, trials, quantized, seed, on_trial=None,
                    robot: RobotProfile | None = None):
    """Run both controllers (``bvq evaluate`` and the sweep) on ``robot`` (default: the one the
    policy was trained for); returns ``(summaries, tests)``."""
    robot = robot or trained_for(policy)
    qbv = QBV.from_policy(policy, quantized=quantized, target=robot.board.name, robot=robot)
    bv = ClassicalBV()
    world = World(cfg, pipeline=qbv.pipeline, robot=robot)
    runs = run_trials(world, [qbv, bv], seed, trials, on_trial)
    sums = [summarize(c.name, runs[c.name], c.memory_bytes()) for c in (qbv, bv)]
    return sums, compare(runs[qbv.name], runs[bv.name])
