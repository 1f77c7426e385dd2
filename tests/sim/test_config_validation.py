"""Simulator configs from a fuzzing audit: non-UTF-8 files, nan/inf in any number, and values that
would exhaust memory or time are one-line errors naming the key, before any output is written."""

from __future__ import annotations

import dataclasses
import typing

import pytest
from click.testing import CliRunner
from helpers import one_line_error

from bvq.cli import main
from bvq.errors import BvqError
from bvq.pipeline.defaults import DEFAULT_POLICY
from bvq.sim.config import SimConfig, load_config


def _float_keys(cls=SimConfig, prefix=""):
    """Every float field of the simulator config, as a dotted TOML key."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints[f.name]):
            yield from _float_keys(hints[f.name], f"{prefix}{f.name}.")
        elif hints[f.name] is float:
            yield prefix + f.name


def _toml_for(key: str, value: str) -> str:
    section, _, name = key.rpartition(".")
    return f"[{section}]\n{name} = {value}\n" if section else f"{name} = {value}\n"


def _write(tmp_path, text: str | bytes, name="c.toml") -> str:
    p = tmp_path / name
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return str(p)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
@pytest.mark.parametrize("key", sorted(_float_keys()))
def test_every_float_must_be_finite(tmp_path, key, value):
    with pytest.raises(BvqError) as e:
        load_config("static", _write(tmp_path, _toml_for(key, value)))
    assert str(e.value).startswith(f"config: {key} ") and "\n" not in str(e.value)


#: ``key = value | what the one-line error must say`` (the audit's blow-ups and overflows)
BLOW_UPS = """
maze.grid_res_m = 1e-6 | at most 2000 grid cells per side
max_steps = 9223372036854775807 | must be within [1, 100000]
max_steps = 99999999999999999999 | must be within [1, 100000]
maze.arena_m = 1e6 | must be within [1e-06, 30] m
dynamic.count = 100000 | must be within [0, 50]
physics_iterations = 100000000 | must be within [1, 100]
surface.ground_friction = 1e300 | must be within [1e-06, 2]
dynamic.speed_mps = 1e300 | must be within [0, 5] m/s
dt_s = 5e-324 | must be within [1e-06, 0.1] s
sensor.max_range_m = 5e-324 | must be within [1e-06, 10] m
maze.cell_m = 5e-324 | must be within [1e-06, 30] m
maze.cell_m = 0.01 | more than 200 maze cells per side
""".strip().splitlines()


@pytest.mark.parametrize("case", BLOW_UPS)
def test_resource_blow_ups_are_refused_with_the_range(tmp_path, case):
    setting, needle = (part.strip() for part in case.split("|"))
    key, value = (part.strip() for part in setting.split("="))
    with pytest.raises(BvqError) as e:
        load_config("static", _write(tmp_path, _toml_for(key, value)))
    msg = str(e.value)
    assert msg.startswith(f"config: {key} ") and needle in msg and "\n" not in msg


def test_the_bounds_themselves_are_valid(tmp_path):
    text = ("max_steps = 100000\nphysics_iterations = 100\n"
            "[maze]\narena_m = 30.0\ngrid_res_m = 0.015\n[dynamic]\ncount = 50\n")
    cfg = load_config("dynamic", _write(tmp_path, text))
    assert (cfg.max_steps, cfg.physics_iterations, cfg.maze.arena_m, cfg.dynamic.count) == (100000, 100, 30.0, 50)


@pytest.mark.parametrize("data", [b"\xff\xfe", b'[maze]\nkind = "\xff"\n'])
@pytest.mark.parametrize("cmd", ["train", "evaluate", "experiment"])
def test_non_utf8_toml_is_one_line_and_leaves_nothing(tmp_path, cmd, data):
    cfg = _write(tmp_path, data, "u.toml")
    args = {
        "train": ["train", "--episodes", "2", "-o", str(tmp_path / "p.json"), "--no-plot"],
        "evaluate": ["evaluate", "--policy", str(DEFAULT_POLICY), "--trials", "2", "--json", str(tmp_path / "e.json")],
        "experiment": ["experiment", "-o", str(tmp_path / "out"), "-j", "1", "--no-progress"],
    }[cmd]
    res = CliRunner().invoke(main, [*args, "--config", cfg])
    assert "not UTF-8" in one_line_error(res)
    assert [p.name for p in tmp_path.iterdir()] == ["u.toml"]


def test_nan_in_the_config_fails_evaluate_and_train_before_any_output(tmp_path):
    cfg = _write(tmp_path, "[maze]\naisle_max_m = nan\n")
    r = CliRunner()
    res = r.invoke(main, ["train", "--episodes", "2", "-o", str(tmp_path / "p.json"), "--no-plot", "--config", cfg])
    assert "maze.aisle_max_m" in one_line_error(res)
    res = r.invoke(main, ["evaluate", "--policy", str(DEFAULT_POLICY), "--trials", "2", "--config", cfg,
                          "--json", str(tmp_path / "e.json")])
    assert "maze.aisle_max_m" in one_line_error(res)
    assert [p.name for p in tmp_path.iterdir()] == ["c.toml"]
