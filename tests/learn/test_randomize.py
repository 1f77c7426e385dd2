"""``bvq train --randomize N``: training over N units drawn from the spread's training range,
one world each, the episodes taking them in turn; without it training is as before."""

from __future__ import annotations

from bvq.experiments import trials as tr
from bvq.learn.train import prepare, train_policy
from bvq.sim.config import RealityConfig
from bvq.sim.units import draw


def test_each_episode_runs_in_the_next_units_world():
    prepared = prepare("static", 6, 7, "memory-gate", None, randomize=3)
    worlds = prepared[4]
    units = draw(3, 7, "R")
    assert [w.cfg.reality for w in worlds] == [RealityConfig(**u.reality()) for u in units]
    policy, result, _ = train_policy("static", 6, 7, "memory-gate", None, prepared=prepared, randomize=3)
    assert all(w.steps > 0 for w in worlds) and len(result.log) == 6
    assert policy.training["randomize"] == {"units": 3, "kind": "R", "seed": 7}


def test_without_randomize_training_and_its_cache_key_are_unchanged():
    assert "randomize" not in tr.training_spec("memory-gate", "static", 5, 0, {})
    assert tr.training_spec("memory-gate", "static", 5, 0, {}, randomize=4)["randomize"] == 4
    worlds = prepare("static", 5, 0, "memory-gate", None)[4]
    assert len(worlds) == 1 and worlds[0].cfg.reality == RealityConfig()


def test_randomize_parts_trains_on_those_parts_alone(tmp_path):
    """``--randomize-parts``: the drawn units vary only the named parts, and the policy says which."""
    import json

    from click.testing import CliRunner

    from bvq.cli import main
    from bvq.cli.train_cmd import PARTS
    from bvq.sim.units import FACTORS

    assert PARTS == FACTORS  # the CLI's copy of the names, kept so --help loads no pymunk
    out = tmp_path / "p.json"
    res = CliRunner().invoke(main, ["train", "--variant", "memory-gate", "--episodes", "3", "--randomize", "2",
                                    "--randomize-parts", "v80,span", "--no-plot", "-o", str(out)])
    assert res.exit_code == 0, res.output
    rec = json.loads(out.read_text())["training"]["randomize"]
    assert rec == {"units": 2, "kind": "R", "seed": 0, "factors": ["v80", "span"]}
    worlds = prepare("static", 3, 0, "memory-gate", None, randomize=2, factors=("v80", "span"))[4]
    assert {w.cfg.reality.wheel_scale_left for w in worlds} == {0.0} and len({w.cfg.reality.sharp_gain_right
                                                                              for w in worlds}) == 2


def test_a_bad_part_or_parts_without_randomize_is_one_line(tmp_path):
    from click.testing import CliRunner

    from bvq.cli import main

    for args, msg in ((["--randomize", "2", "--randomize-parts", "tyre"], "'tyre' is not a part"),
                      (["--randomize-parts", "v80"], "give --randomize too")):
        res = CliRunner().invoke(main, ["train", "-o", str(tmp_path / "p.json"), *args])
        assert res.exit_code == 2 and msg in res.output, res.output
        assert not (tmp_path / "p.json").exists()
