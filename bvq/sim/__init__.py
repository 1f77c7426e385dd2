"""The pymunk simulator: config, maze generation, the world and a Gymnasium-style env.

    from bvq.sim import load_config, World, BvqEnv
    world = World(load_config("dynamic"))
    sensing = world.reset(seed=0)
    tick = world.step(0.8, 0.8)
"""

from bvq.sim.config import (
    SCENARIOS,
    DynamicConfig,
    MazeConfig,
    RealityConfig,
    SensorConfig,
    SimConfig,
    SurfaceConfig,
    config_from_dict,
    config_to_dict,
    load_config,
    register_scenario,
)
from bvq.sim.env import BvqEnv, RewardConfig
from bvq.sim.maze import Layout, generate_layout, register_layout_kind
from bvq.sim.world import Sensing, Tick, World

from bvq.sim import corridor  # noqa: E402,F401  (registers the "corridor" layout and scenario)

__all__ = [
    "SCENARIOS",
    "BvqEnv",
    "DynamicConfig",
    "Layout",
    "MazeConfig",
    "RewardConfig",
    "RealityConfig",
    "SensorConfig",
    "Sensing",
    "SimConfig",
    "SurfaceConfig",
    "Tick",
    "World",
    "config_from_dict",
    "config_to_dict",
    "generate_layout",
    "load_config",
    "register_layout_kind",
    "register_scenario",
]
