"""Simulator config: scenarios, TOML overrides and their one-line errors."""

from __future__ import annotations

import json

import pytest

from bvq.errors import BvqError
from bvq.sim import SCENARIOS, config_from_dict, config_to_dict, load_config


def test_scenarios_carry_the_paper_values():
    from bvq.robot import DEFAULT as r

    s, d, n = load_config("static"), load_config("dynamic"), load_config("noisy")
    assert (r.body.mass_kg, r.drive.wheel_radius_mm, r.drive.max_speed_mps) == (0.5, 60.0, 0.3)
    assert s.dt_s == 0.02 and s.maze.density == 0.4 and s.maze.clearance_m >= r.diameter_m
    assert s.bearing == "odometry"  # the simulator measures what the board computes
    assert (s.sensor.update_period_s, s.sensor.update_jitter_s) == (0.0383, 0.0096)
    assert s.dynamic.count == 0 and (d.dynamic.count, d.dynamic.diameter_m, d.dynamic.speed_mps) == (3, 0.15, 0.2)
    assert n.sensor.noise_pct == 5.0 and s.sensor.noise_pct == 0.0
    assert {"static", "dynamic", "noisy"} <= set(SCENARIOS)


def test_toml_overrides_apply(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('max_steps = 500\ncontact = "stick"\nbearing = "true"\n[surface]\nground_friction = 0.5\n[sensor]\n'
                 'noise_pct = 8\n[maze]\ndensity = 0.3\n')
    c = load_config("dynamic", p)
    assert (c.max_steps, c.contact, c.bearing, c.surface.ground_friction, c.sensor.noise_pct, c.maze.density) == (
        500, "stick", "true", 0.5, 8.0, 0.3)
    assert c.dynamic.count == 3  # the rest comes from the scenario
    assert isinstance(c.sensor.noise_pct, float)


@pytest.mark.parametrize(
    "text, key",
    [
        ("[surface]\nfriction = 1\n", "surface.friction"),
        ("bogus = 1\n", "bogus"),
        ("[warp]\nx = 1\n", "warp"),
        ("[robot]\nmass_kg = 1\n", "robot"),  # the robot is the profile's (--robot), not the world's
        ('[surface]\nground_friction = "grippy"\n', "surface.ground_friction"),
        ("max_steps = 2.5\n", "max_steps"),
        ("[dynamic]\ncount = true\n", "dynamic.count"),
        ("surface = 3\n", "surface"),
        ("[surface.ground_friction]\nx = 1\n", "surface.ground_friction"),
        ("[surface]\nground_friction = -1\n", "surface.ground_friction"),
        ("[maze]\ndensity = 1.5\n", "maze.density"),
        ('contact = "glue"\n', "contact"),
        ('bearing = "compass"\n', "bearing"),
        ("[reality]\nwheel_scale_left = 0.9\n", "reality.wheel_scale_left"),
        ("[sensor]\nupdate_jitter_s = 0.05\n", "sensor.update_jitter_s"),
        ("dt_s = nan\n", "dt_s"),
    ],
)
def test_bad_toml_fails_with_one_line_naming_the_key(tmp_path, text, key):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(BvqError) as e:
        load_config("static", p)
    msg = str(e.value)
    assert f"config: {key} " in msg and "\n" not in msg


def test_unreadable_or_broken_toml(tmp_path):
    with pytest.raises(BvqError, match="cannot read"):
        load_config("static", tmp_path / "missing.toml")
    p = tmp_path / "broken.toml"
    p.write_text("[robot\n")
    with pytest.raises(BvqError, match="not valid TOML"):
        load_config("static", p)


def test_a_maze_too_tight_for_the_robot_fails_when_the_world_is_made(tmp_path):
    from bvq.sim import World

    p = tmp_path / "c.toml"
    p.write_text("[maze]\nclearance_m = 0.1\n")
    with pytest.raises(BvqError, match=r"config: maze.clearance_m \(0.1 m\) must be at least the robot diameter"):
        World(load_config("static", p))


def test_unknown_scenario():
    with pytest.raises(BvqError, match="unknown scenario 'moon'"):
        load_config("moon")


def test_config_dict_round_trips_through_json():
    for name in ("static", "dynamic", "noisy"):
        c = load_config(name)
        d = json.loads(json.dumps(config_to_dict(c)))
        assert config_from_dict(d) == c


def test_every_config_field_is_documented():
    import dataclasses
    from pathlib import Path

    from bvq.sim.config import (
        DynamicConfig,
        MazeConfig,
        RealityConfig,
        SensorConfig,
        SimConfig,
        SurfaceConfig,
    )

    doc = (Path(__file__).resolve().parents[2] / "docs" / "simulation.md").read_text()
    for cls in (SurfaceConfig, SensorConfig, MazeConfig, DynamicConfig, RealityConfig, SimConfig):
        for f in dataclasses.fields(cls):
            if dataclasses.is_dataclass(f.type) or f.name in ("surface", "sensor", "maze", "dynamic", "reality"):
                assert f"[{f.name}]" in doc
                continue
            assert f"`{f.name}`" in doc, f"{cls.__name__}.{f.name} missing from docs/simulation.md"
