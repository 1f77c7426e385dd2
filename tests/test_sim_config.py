"""Simulator config: scenarios, TOML overrides and their one-line errors."""

from __future__ import annotations

import json

import pytest

from bvq.errors import BvqError
from bvq.sim import SCENARIOS, config_from_dict, config_to_dict, load_config


def test_scenarios_carry_the_paper_values():
    s, d, n = load_config("static"), load_config("dynamic"), load_config("noisy")
    assert (s.robot.mass_kg, s.robot.wheel_radius_m, s.robot.max_speed_mps) == (0.5, 0.06, 0.3)
    assert s.dt_s == 0.02 and s.maze.density == 0.4 and s.maze.clearance_m >= s.robot.diameter_m
    assert (s.sensor.update_period_s, s.sensor.update_jitter_s) == (0.0383, 0.0096)
    assert s.dynamic.count == 0 and (d.dynamic.count, d.dynamic.diameter_m, d.dynamic.speed_mps) == (3, 0.15, 0.2)
    assert n.sensor.noise_pct == 5.0 and s.sensor.noise_pct == 0.0
    assert {"static", "dynamic", "noisy"} <= set(SCENARIOS)


def test_toml_overrides_apply(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('max_steps = 500\ncontact = "stick"\n[robot]\nbody_radius_m = 0.08\n[sensor]\nnoise_pct = 8\n[maze]\ndensity = 0.3\n')
    c = load_config("dynamic", p)
    assert (c.max_steps, c.contact, c.robot.body_radius_m, c.sensor.noise_pct, c.maze.density) == (500, "stick", 0.08, 8.0, 0.3)
    assert c.dynamic.count == 3  # the rest comes from the scenario
    assert isinstance(c.sensor.noise_pct, float)


@pytest.mark.parametrize(
    "text, key",
    [
        ("[robot]\nmass = 1\n", "robot.mass"),
        ("bogus = 1\n", "bogus"),
        ("[warp]\nx = 1\n", "warp"),
        ('[robot]\nmass_kg = "heavy"\n', "robot.mass_kg"),
        ("max_steps = 2.5\n", "max_steps"),
        ("[dynamic]\ncount = true\n", "dynamic.count"),
        ("robot = 3\n", "robot"),
        ("[robot.mass_kg]\nx = 1\n", "robot.mass_kg"),
        ("[robot]\nmass_kg = -1\n", "robot.mass_kg"),
        ("[maze]\ndensity = 1.5\n", "maze.density"),
        ("[maze]\nclearance_m = 0.1\n", "maze.clearance_m"),
        ('contact = "glue"\n', "contact"),
        ('[sensor]\ntarget = "pdp11"\n', "sensor.target"),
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

    from bvq.sim.config import DynamicConfig, MazeConfig, RobotConfig, SensorConfig, SimConfig

    doc = (Path(__file__).parent.parent / "docs" / "simulation.md").read_text()
    for cls in (RobotConfig, SensorConfig, MazeConfig, DynamicConfig, SimConfig):
        for f in dataclasses.fields(cls):
            if f.name in ("robot", "sensor", "maze", "dynamic"):
                assert f"[{f.name}]" in doc
                continue
            assert f"`{f.name}`" in doc, f"{cls.__name__}.{f.name} missing from docs/simulation.md"
