"""Simulator configuration: frozen dataclasses with the paper's values as defaults.

Every field has a docstring (the string under it) that :mod:`docs/simulation.md` mirrors.
Configuration is passed explicitly (``World(cfg)``); nothing here is a global that other
modules read. :func:`load_config` applies a TOML file over a named scenario, and every bad
key, type or value fails with one :class:`~bvq.errors.BvqError` line that names the key.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from bvq import tomlfile
from bvq.boards import DEFAULT_BOARD, target_of
from bvq.errors import BvqError
from bvq.pipeline.targets import TICK_US


def _fail(key: str, msg: str) -> None:
    raise BvqError(f"config: {key} {msg}")


@dataclass(frozen=True)
class RobotConfig:
    """The differential-drive vehicle: body, drive train and where the two IR sensors sit."""

    mass_kg: float = 0.5
    """Mass (paper). Matters in contacts with moving obstacles; the drive is velocity-controlled."""
    wheel_radius_m: float = 0.06
    """Wheel radius (paper). Full PWM = max_speed_mps / wheel_radius_m = 5 rad/s at the wheel."""
    max_speed_mps: float = 0.3
    """Wheel rim speed at PWM fraction 1.0 (paper's maximum linear speed)."""
    body_radius_m: float = 0.09
    """Round body, 18 cm across (our choice: 12 cm wheels need a chassis about this wide)."""
    wheelbase_m: float = 0.15
    """Distance between the wheel contact points (our choice, inside the 18 cm body)."""
    motor_tau_s: float = 0.1
    """First-order time constant of each wheel's speed response to a PWM step (small gearmotor)."""
    sensor_angle_deg: float = 15.0
    """Each beam points this far left/right of the heading: 30 deg between the two (paper's
    "30 deg angular resolution")."""
    sensor_mount_deg: float = 15.0
    """Where on the body rim each sensor sits, degrees left/right of the nose."""
    sensor_inset_m: float = 0.0
    """How far the sensor face sits inside the rim; 0 = flush, so touching reads 0 cm (fold-back)."""
    slide_friction: float = 0.0
    """Coulomb friction body-vs-obstacle with contact="slide" (pymunk's default shape friction)."""
    stick_friction: float = 1.0
    """Coulomb friction body-vs-obstacle with contact="stick" (rubber bumper on a wall)."""
    ground_friction: float = 0.8
    """Wheel-floor friction: the drive pushes with at most ground_friction * m * g (rubber on floor)."""

    @property
    def diameter_m(self) -> float:
        return 2.0 * self.body_radius_m


@dataclass(frozen=True)
class SensorConfig:
    """Two Sharp GP2Y0A21YK0F sensors, read by the target's ADC."""

    noise_pct: float = 0.0
    """Gaussian noise on each distance reading, sigma as a percent of the true distance."""
    target: str = DEFAULT_BOARD
    """Board whose ADC quantizes the sensor voltage (a name from bvq.boards)."""
    update_period_s: float = 0.0383
    """Mean time between new sensor outputs (datasheet 38.3 ms)."""
    update_jitter_s: float = 0.0096
    """Each period is drawn uniformly within +- this (datasheet +- 9.6 ms)."""
    max_range_m: float = 1.5
    """Ray length; nothing within it reads the sensor's no-object floor voltage."""


@dataclass(frozen=True)
class MazeConfig:
    """Static layout: arena, obstacle grid and where start and goal go."""

    kind: str = "grid"
    """Layout generator (bvq.sim.maze.LAYOUT_KINDS); others register their own kinds."""
    arena_m: float = 4.0
    """Side of the square arena inside its walls (our choice; see docs/simulation.md)."""
    cell_m: float = 0.6
    """Grid cell side; an occupied cell holds one axis-aligned rectangle."""
    density: float = 0.4
    """Fraction of grid cells holding an obstacle (paper: 40 %)."""
    clearance_m: float = 0.27
    """Minimum gap between any two obstacles and between obstacles and walls; must be at
    least the robot diameter (paper: "minimum clearance equal to the BV's diameter")."""
    min_size_frac: float = 0.5
    """Smallest obstacle side as a fraction of the room a cell leaves (cell_m - clearance_m)."""
    goal_radius_m: float = 0.2
    """The goal counts as reached when the robot centre is this close."""
    grid_res_m: float = 0.05
    """Resolution of the occupancy grid handed to planners and used for the solvability check."""
    max_tries: int = 50
    """Layouts drawn before an unsolvable configuration is reported as an error."""
    aisle_min_m: float = 0.9
    """Narrowest aisle, for corridor-like kinds (paper: warehouse aisles 0.9-1.2 m)."""
    aisle_max_m: float = 1.2
    """Widest aisle, for corridor-like kinds."""


@dataclass(frozen=True)
class DynamicConfig:
    """Moving obstacles: discs on a random-waypoint model, elastic against walls and obstacles."""

    count: int = 0
    """Number of moving discs (paper's dynamic scenario: 3)."""
    diameter_m: float = 0.15
    """Disc diameter (paper: 15 cm)."""
    speed_mps: float = 0.2
    """Constant speed along each leg (paper: 0.2 m/s)."""
    spawn_clear_m: float = 0.6
    """Discs start at least this far from the robot's start and from the goal."""


@dataclass(frozen=True)
class SimConfig:
    """One simulated world: robot, sensors, maze, movers, clock and episode length."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    """The vehicle."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    """The IR sensors and the ADC."""
    maze: MazeConfig = field(default_factory=MazeConfig)
    """The static layout."""
    dynamic: DynamicConfig = field(default_factory=DynamicConfig)
    """The moving obstacles."""
    dt_s: float = TICK_US / 1e6
    """Control and physics tick (paper: 50 Hz)."""
    max_steps: int = 2000
    """Ticks before an episode is truncated: 40 s, about 9.6 m at the forward action's speed."""
    contact: str = "slide"
    """"slide": frictionless contact (pymunk default friction 0), the body glides along walls;
    "stick": friction RobotConfig.stick_friction, the body stops against what it hits head-on."""
    start_pos_noise_m: float = 0.05
    """Start position jitter (uniform, per axis) drawn from the episode seed."""
    start_heading_noise_rad: float = 0.5
    """Start heading jitter (uniform, +-) around the direction of the goal."""
    contact_debounce_s: float = 0.1
    """A contact with the same shape that begins within this time of its end is the same event."""
    physics_iterations: int = 10
    """pymunk solver iterations per step."""


_SECTIONS = {"robot": RobotConfig, "sensor": SensorConfig, "maze": MazeConfig, "dynamic": DynamicConfig}


#: The allowed range of every number, ``key: (low, high, unit)``: a tabletop robot's scale. Low is
#: excluded for the keys in :data:`_POSITIVE`. No number is unbounded, so nan and inf never pass,
#: and the bounds on the arena, grid, episode length, movers and solver keep a run within a
#: laptop's memory and minutes.
_RANGES: dict[str, tuple[float, float, str]] = {
    "robot.mass_kg": (0, 50, "kg"), "robot.wheel_radius_m": (0, 0.5, "m"),
    "robot.max_speed_mps": (0, 5, "m/s"), "robot.body_radius_m": (0, 1, "m"), "robot.wheelbase_m": (0, 2, "m"),
    "robot.motor_tau_s": (0, 10, "s"), "robot.sensor_angle_deg": (0, 90, "deg"),
    "robot.sensor_mount_deg": (0, 90, "deg"), "robot.sensor_inset_m": (0, 1, "m"),
    "robot.slide_friction": (0, 2, ""), "robot.stick_friction": (0, 2, ""), "robot.ground_friction": (0, 2, ""),

    "sensor.noise_pct": (0, 100, "%"), "sensor.update_period_s": (0, 10, "s"),
    "sensor.update_jitter_s": (0, 10, "s"), "sensor.max_range_m": (0, 10, "m"),

    "maze.arena_m": (0, 30, "m"), "maze.cell_m": (0, 30, "m"), "maze.density": (0, 1, ""),
    "maze.clearance_m": (0, 30, "m"), "maze.min_size_frac": (0, 1, ""), "maze.goal_radius_m": (0, 30, "m"),
    "maze.grid_res_m": (0, 1, "m"), "maze.max_tries": (1, 1000, ""), "maze.aisle_min_m": (0, 30, "m"),
    "maze.aisle_max_m": (0, 30, "m"),

    "dynamic.count": (0, 50, ""), "dynamic.diameter_m": (0, 2, "m"), "dynamic.speed_mps": (0, 5, "m/s"),
    "dynamic.spawn_clear_m": (0, 30, "m"),

    "dt_s": (0, 0.1, "s"), "max_steps": (1, 100_000, ""), "start_pos_noise_m": (0, 1, "m"),
    "start_heading_noise_rad": (0, math.pi, "rad"), "contact_debounce_s": (0, 10, "s"),
    "physics_iterations": (1, 100, ""),
}
_POSITIVE = {"robot.mass_kg", "robot.wheel_radius_m", "robot.max_speed_mps", "robot.body_radius_m",
             "robot.wheelbase_m", "robot.motor_tau_s", "robot.ground_friction", "sensor.update_period_s",
             "sensor.max_range_m", "maze.arena_m", "maze.cell_m", "maze.clearance_m", "maze.min_size_frac",
             "maze.goal_radius_m", "maze.grid_res_m", "maze.aisle_min_m", "maze.aisle_max_m",
             "dynamic.diameter_m", "dt_s"}
#: cells per side of the occupancy grid (arena_m / grid_res_m): 4 M cells at most
MAX_GRID_CELLS = 2000
#: maze cells per side ((arena_m - clearance_m) / cell_m; the default is 5): 40,000 at most
MAX_MAZE_CELLS = 200
#: the smallest value a must-be-positive key takes (1 um, 1 us, 1 mg: far below any robot's)
MIN_POSITIVE = 1e-6


def _numbers(obj: Any, prefix: str = "") -> dict[str, int | float]:
    """Every number in a config by its dotted TOML key."""
    out: dict[str, int | float] = {}
    for f in fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            out.update(_numbers(v, f"{prefix}{f.name}."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[prefix + f.name] = v
    return out


def validate(cfg: SimConfig) -> SimConfig:
    """Reject impossible values with one line naming the key; return ``cfg`` unchanged."""
    r, s, m = cfg.robot, cfg.sensor, cfg.maze
    for key, val in _numbers(cfg).items():
        lo, hi, unit = _RANGES[key]  # a KeyError here: a new field needs its range
        if key in _POSITIVE:  # a subnormal "positive" divides into infinity
            lo = max(lo, MIN_POSITIVE)
        if not lo <= val <= hi:
            _fail(key, f"must be within [{lo:g}, {hi:g}]{' ' + unit if unit else ''}, got {val!r}")
    if (m.arena_m - m.clearance_m) / m.cell_m > MAX_MAZE_CELLS:
        _fail("maze.cell_m", f"({m.cell_m:g} m) gives more than {MAX_MAZE_CELLS} maze cells per side "
                             f"in a {m.arena_m:g} m arena")
    if m.arena_m / m.grid_res_m > MAX_GRID_CELLS:
        _fail("maze.grid_res_m", f"({m.grid_res_m:g} m) must be at least maze.arena_m / {MAX_GRID_CELLS} "
                                 f"= {m.arena_m / MAX_GRID_CELLS:g} m (at most {MAX_GRID_CELLS} grid cells per side)")
    if r.wheelbase_m > r.diameter_m:
        _fail("robot.wheelbase_m", f"({r.wheelbase_m}) must fit inside the body diameter ({r.diameter_m})")
    if r.sensor_inset_m >= r.body_radius_m:
        _fail("robot.sensor_inset_m", "must be smaller than robot.body_radius_m")
    if s.update_jitter_s >= s.update_period_s:
        _fail("sensor.update_jitter_s", "must be smaller than sensor.update_period_s")
    try:
        target_of(s.target)
    except BvqError as e:
        _fail("sensor.target", str(e))
    if m.clearance_m < r.diameter_m:
        _fail("maze.clearance_m", f"({m.clearance_m} m) must be at least the robot diameter ({r.diameter_m} m)")
    if m.aisle_max_m < m.aisle_min_m:
        _fail("maze.aisle_max_m", "must be at least maze.aisle_min_m")
    if cfg.contact not in ("slide", "stick"):
        _fail("contact", f"must be 'slide' or 'stick', got {cfg.contact!r}")
    return cfg


SCENARIOS: dict[str, SimConfig] = {
    "static": SimConfig(),
    "dynamic": SimConfig(dynamic=DynamicConfig(count=3)),
    "noisy": SimConfig(sensor=SensorConfig(noise_pct=5.0)),
}


def register_scenario(name: str, cfg: SimConfig) -> None:
    """Add a named scenario (e.g. an experiments module's "corridor")."""
    SCENARIOS[name] = validate(cfg)


def _coerce(key: str, typ: Any, val: Any) -> Any:
    """Check a TOML value against a dataclass field type; ints are accepted for floats."""
    if typ is float:
        if isinstance(val, bool) or not isinstance(val, (int, float)):
            _fail(key, f"must be a number, got {type(val).__name__} {val!r}")
        return float(val)
    if typ is int:
        if isinstance(val, bool) or not isinstance(val, int):
            _fail(key, f"must be an integer, got {type(val).__name__} {val!r}")
        return val
    if typ is bool:
        if not isinstance(val, bool):
            _fail(key, f"must be true or false, got {val!r}")
        return val
    if typ is str:
        if not isinstance(val, str):
            _fail(key, f"must be a string, got {type(val).__name__} {val!r}")
        return val
    raise AssertionError(f"unhandled config type {typ!r} for {key}")  # pragma: no cover


def _apply(obj: Any, overrides: dict, prefix: str) -> Any:
    hints = typing.get_type_hints(type(obj))
    names = {f.name for f in fields(obj)}
    changes = {}
    for k, v in overrides.items():
        key = f"{prefix}{k}"
        if k not in names:
            _fail(key, f"is not a known setting (known: {', '.join(sorted(names))})")
        typ = hints[k]
        if dataclasses.is_dataclass(typ):
            if not isinstance(v, dict):
                _fail(key, "must be a [table]")
            changes[k] = _apply(getattr(obj, k), v, f"{key}.")
        else:
            if isinstance(v, dict):
                _fail(key, "is a value, not a [table]")
            changes[k] = _coerce(key, typ, v)
    return replace(obj, **changes)


def apply_overrides(cfg: SimConfig, overrides: dict) -> SimConfig:
    """``cfg`` with a nested dict of overrides (TOML-shaped) applied, then validated."""
    return validate(_apply(cfg, overrides, ""))


def load_config(scenario: str = "static", toml_path: str | Path | None = None) -> SimConfig:
    """The named scenario, with a TOML file's ``[robot]``/``[sensor]``/``[maze]``/``[dynamic]``
    tables and top-level keys applied over it."""
    if scenario not in SCENARIOS:
        raise BvqError(f"unknown scenario {scenario!r} (choose from {', '.join(SCENARIOS)})")
    cfg = SCENARIOS[scenario]
    if toml_path is None:
        return validate(cfg)
    return apply_overrides(cfg, tomlfile.read(toml_path, "config"))


def config_to_dict(cfg: SimConfig) -> dict:
    """JSON-able nested dict (the same shape a TOML override file has)."""
    return dataclasses.asdict(cfg)


def config_from_dict(data: dict) -> SimConfig:
    """Inverse of :func:`config_to_dict` (e.g. for a policy file's config), validated."""
    return apply_overrides(SimConfig(), data)
