"""Simulator configuration: the world the robot drives in, frozen dataclasses with the paper's
values as defaults. The robot itself (body, drive, sensors' geometry, encoders, board) is the
robot profile's (:mod:`bvq.robot`); the simulator takes both.

Every field has a docstring (the string under it) that :mod:`docs/simulation.md` mirrors, and
its allowed range beside its default (:func:`bvq.settings.setting`).
Configuration is passed explicitly (``World(cfg)``); nothing here is a global that other
modules read. :func:`load_config` applies a TOML file over a named scenario, and every bad
key, type or value fails with one :class:`~bvq.errors.BvqError` line that names the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from bvq import tomlfile
from bvq.errors import BvqError
from bvq.pipeline.targets import TICK_US
from bvq.settings import apply, check_ranges, setting, to_dict

WHERE = "config"


def _fail(key: str, msg: str) -> None:
    raise BvqError(f"{WHERE}: {key} {msg}")


@dataclass(frozen=True)
class SurfaceConfig:
    """The floor and the obstacles' surfaces: what the robot meets, not what it is."""

    ground_friction: float = setting(0.8, lo=0, hi=2, positive=True)
    """Wheel-floor friction: the drive pushes with at most ground_friction * m * g (rubber on floor)."""
    slide_friction: float = setting(0.0, lo=0, hi=2)
    """Coulomb friction body-vs-obstacle with contact="slide" (pymunk's default shape friction)."""
    stick_friction: float = setting(1.0, lo=0, hi=2)
    """Coulomb friction body-vs-obstacle with contact="stick" (rubber bumper on a wall)."""


@dataclass(frozen=True)
class SensorConfig:
    """The Sharp sensors' signal: noise and timing (where they sit is the robot profile's)."""

    noise_pct: float = setting(0.0, lo=0, hi=100, unit="%")
    """Gaussian noise on each distance reading, sigma as a percent of the true distance."""
    update_period_s: float = setting(0.0383, lo=0, hi=10, unit="s", positive=True)
    """Mean time between new sensor outputs (datasheet 38.3 ms)."""
    update_jitter_s: float = setting(0.0096, lo=0, hi=10, unit="s")
    """Each period is drawn uniformly within +- this (datasheet +- 9.6 ms)."""
    max_range_m: float = setting(1.5, lo=0, hi=10, unit="m", positive=True)
    """Ray length; nothing within it reads the sensor's no-object floor voltage."""


@dataclass(frozen=True)
class MazeConfig:
    """Static layout: arena, obstacle grid and where start and goal go."""

    kind: str = setting("grid")
    """Layout generator (bvq.sim.maze.LAYOUT_KINDS); others register their own kinds."""
    arena_m: float = setting(4.0, lo=0, hi=30, unit="m", positive=True)
    """Side of the square arena inside its walls (our choice; see docs/simulation.md)."""
    cell_m: float = setting(0.6, lo=0, hi=30, unit="m", positive=True)
    """Grid cell side; an occupied cell holds one axis-aligned rectangle."""
    density: float = setting(0.4, lo=0, hi=1)
    """Fraction of grid cells holding an obstacle (paper: 40 %)."""
    clearance_m: float = setting(0.27, lo=0, hi=30, unit="m", positive=True)
    """Minimum gap between any two obstacles and between obstacles and walls; must be at
    least the robot diameter (paper: "minimum clearance equal to the BV's diameter")."""
    min_size_frac: float = setting(0.5, lo=0, hi=1, positive=True)
    """Smallest obstacle side as a fraction of the room a cell leaves (cell_m - clearance_m)."""
    grid_res_m: float = setting(0.05, lo=0, hi=1, unit="m", positive=True)
    """Resolution of the occupancy grid handed to planners and used for the solvability check."""
    max_tries: int = setting(50, lo=1, hi=1000)
    """Layouts drawn before an unsolvable configuration is reported as an error."""
    aisle_min_m: float = setting(0.9, lo=0, hi=30, unit="m", positive=True)
    """Narrowest aisle, for corridor-like kinds (paper: warehouse aisles 0.9-1.2 m)."""
    aisle_max_m: float = setting(1.2, lo=0, hi=30, unit="m", positive=True)
    """Widest aisle, for corridor-like kinds."""


@dataclass(frozen=True)
class DynamicConfig:
    """Moving obstacles: discs on a random-waypoint model, elastic against walls and obstacles."""

    count: int = setting(0, lo=0, hi=50)
    """Number of moving discs (paper's dynamic scenario: 3)."""
    diameter_m: float = setting(0.15, lo=0, hi=2, unit="m", positive=True)
    """Disc diameter (paper: 15 cm)."""
    speed_mps: float = setting(0.2, lo=0, hi=5, unit="m/s")
    """Constant speed along each leg (paper: 0.2 m/s)."""
    spawn_clear_m: float = setting(0.6, lo=0, hi=30, unit="m")
    """Discs start at least this far from the robot's start and from the goal."""


@dataclass(frozen=True)
class RealityConfig:
    """Where the simulated robot differs from its profile (the profile is what the board believes)."""

    wheel_scale_left: float = setting(0.0, lo=-0.5, hi=0.5)
    """The left wheel's true circumference over the profile's, minus 1 (0.02: 2 % larger): its
    encoder counts 2 % too few per metre."""
    wheel_scale_right: float = setting(0.0, lo=-0.5, hi=0.5)
    """The same for the right wheel."""
    sharp_shift_left_v: float = setting(0.0, lo=-0.5, hi=0.5, unit="V")
    """Volts added to the left Sharp's output before the ADC (datasheet unit-to-unit spread about
    +-0.15 V at 80 cm): +0.15 V reads nearer than the typical curve the board's LUT inverts."""
    sharp_shift_right_v: float = setting(0.0, lo=-0.5, hi=0.5, unit="V")
    """The same for the right Sharp."""
    sharp_gain_left: float = setting(1.0, lo=0.5, hi=1.5)
    """Multiplies the left Sharp's typical output before the shift is added: the unit's slope
    (the datasheet's 80-to-10 cm span is 1.65-2.15 V, 1.9 typical; bvq.sim.units)."""
    sharp_gain_right: float = setting(1.0, lo=0.5, hi=1.5)
    """The same for the right Sharp."""
    motor_gain_left: float = setting(1.0, lo=0.5, hi=1.5)
    """The left wheel's true rim speed at a duty over the profile's (0.85: 15 % slower motor); the
    encoder counts the true rim travel."""
    motor_gain_right: float = setting(1.0, lo=0.5, hi=1.5)
    """The same for the right motor."""
    mount_error_left_deg: float = setting(0.0, lo=-20, hi=20, unit="deg")
    """Degrees (counter-clockwise) the left sensor truly sits and looks beyond the profile's
    mount_deg and look_deg: the sensor turned about the body's centre."""
    mount_error_right_deg: float = setting(0.0, lo=-20, hi=20, unit="deg")
    """The same for the right sensor."""
    track_scale: float = setting(0.0, lo=-0.3, hi=0.3)
    """The true track (the wheels' contact points' distance) over the profile's drive.wheelbase_mm,
    minus 1: the simulated body turns (v_r - v_l) / true track."""
    floor_friction_scale: float = setting(1.0, lo=0.05, hi=1.5)
    """Scales surface.ground_friction for this robot's tyres (0.5: a floor half as grippy): the
    drive's traction limit, so the chassis slips behind the wheels sooner."""


@dataclass(frozen=True)
class SimConfig:
    """One simulated world: floor, sensors' signal, maze, movers, clock and episode length."""

    surface: SurfaceConfig = field(default_factory=SurfaceConfig)
    """The floor and the obstacles' surfaces."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    """The IR sensors' noise and timing."""
    maze: MazeConfig = field(default_factory=MazeConfig)
    """The static layout."""
    dynamic: DynamicConfig = field(default_factory=DynamicConfig)
    """The moving obstacles."""
    reality: RealityConfig = field(default_factory=RealityConfig)
    """How the simulated robot differs from its profile."""
    dt_s: float = setting(TICK_US / 1e6, lo=0, hi=0.1, unit="s", positive=True)
    """Control and physics tick (paper: 50 Hz)."""
    max_steps: int = setting(2000, lo=1, hi=100_000)
    """Ticks before an episode is truncated: 40 s, about 9.6 m at the forward action's speed."""
    cap_speed_mps: float = setting(0.3, lo=0, hi=10, unit="m/s")
    """max_steps holds for a robot this fast or faster; a slower one gets as much travel (its cap
    is max_steps x cap_speed_mps / its top speed: 80 s at 0.15 m/s), so a slow robot is not failed
    for being slow. 0: every robot gets max_steps."""
    contact: str = setting("slide", choices=("slide", "stick"))
    """"slide": frictionless contact (pymunk default friction 0), the body glides along walls;
    "stick": friction surface.stick_friction, the body stops against what it hits head-on."""
    bearing: str = setting("odometry", choices=("odometry", "true"))
    """The controller's bearing to the goal and its arrival: "odometry" is what the board computes
    (its fixed-point odometry from the simulated encoders, or from its duties without them);
    "true" is the ideal (for analysis)."""
    start_pos_noise_m: float = setting(0.05, lo=0, hi=1, unit="m")
    """Start position jitter (uniform, per axis) drawn from the episode seed."""
    start_heading_noise_rad: float = setting(0.5, lo=0, hi=math.pi, unit="rad")
    """Start heading jitter (uniform, +-) around the direction of the goal."""
    contact_debounce_s: float = setting(0.1, lo=0, hi=10, unit="s")
    """A contact with the same shape that begins within this time of its end is the same event."""
    physics_iterations: int = setting(10, lo=1, hi=100)
    """pymunk solver iterations per step."""


#: cells per side of the occupancy grid (arena_m / grid_res_m): 4 M cells at most
MAX_GRID_CELLS = 2000
#: maze cells per side ((arena_m - clearance_m) / cell_m; the default is 5): 40,000 at most
MAX_MAZE_CELLS = 200


def validate(cfg: SimConfig) -> SimConfig:
    """Reject impossible values with one line naming the key; return ``cfg`` unchanged."""
    check_ranges(cfg, WHERE)
    s, m = cfg.sensor, cfg.maze
    if (m.arena_m - m.clearance_m) / m.cell_m > MAX_MAZE_CELLS:
        _fail("maze.cell_m", f"({m.cell_m:g} m) gives more than {MAX_MAZE_CELLS} maze cells per side "
                             f"in a {m.arena_m:g} m arena")
    if m.arena_m / m.grid_res_m > MAX_GRID_CELLS:
        _fail("maze.grid_res_m", f"({m.grid_res_m:g} m) must be at least maze.arena_m / {MAX_GRID_CELLS} "
                                 f"= {m.arena_m / MAX_GRID_CELLS:g} m (at most {MAX_GRID_CELLS} grid cells per side)")
    if s.update_jitter_s >= s.update_period_s:
        _fail("sensor.update_jitter_s", "must be smaller than sensor.update_period_s")
    if m.aisle_max_m < m.aisle_min_m:
        _fail("maze.aisle_max_m", "must be at least maze.aisle_min_m")
    return cfg


def check_robot_fits(cfg: SimConfig, robot) -> None:
    """The world's rules that depend on the robot: the maze's gaps must let its body through."""
    if cfg.maze.clearance_m < robot.diameter_m:
        _fail("maze.clearance_m", f"({cfg.maze.clearance_m} m) must be at least the robot diameter ({robot.diameter_m} m)")


SCENARIOS: dict[str, SimConfig] = {
    "static": SimConfig(),
    "dynamic": SimConfig(dynamic=DynamicConfig(count=3)),
    "noisy": SimConfig(sensor=SensorConfig(noise_pct=5.0)),
}


def register_scenario(name: str, cfg: SimConfig) -> None:
    """Add a named scenario (e.g. an experiments module's "corridor")."""
    SCENARIOS[name] = validate(cfg)


def apply_overrides(cfg: SimConfig, overrides: dict) -> SimConfig:
    """``cfg`` with a nested dict of overrides (TOML-shaped) applied, then validated."""
    return validate(apply(cfg, overrides, WHERE))


def load_config(scenario: str = "static", toml_path: str | Path | None = None) -> SimConfig:
    """The named scenario, with a TOML file's ``[surface]``/``[sensor]``/``[maze]``/``[dynamic]``/
    ``[reality]`` tables and top-level keys applied over it."""
    if scenario not in SCENARIOS:
        raise BvqError(f"unknown scenario {scenario!r} (choose from {', '.join(SCENARIOS)})")
    cfg = SCENARIOS[scenario]
    if toml_path is None:
        return validate(cfg)
    return apply_overrides(cfg, tomlfile.read(toml_path, "config"))


def config_to_dict(cfg: SimConfig) -> dict:
    """JSON-able nested dict (the same shape a TOML override file has)."""
    return to_dict(cfg)


def config_from_dict(data: dict) -> SimConfig:
    """Inverse of :func:`config_to_dict` (e.g. for a policy file's config), validated."""
    return apply_overrides(SimConfig(), data)
