"""The sensing-geometry study: its choice rules, its robots, a tiny run end to end, its bad input."""

from pathlib import Path

import pytest
from helpers import InlineExecutor

from bvq.errors import BvqError
from bvq.experiments import geometry as geo
from bvq.experiments.config import load_plan

ROOT = Path(__file__).resolve().parents[2]

TINY = """
study = "geometry"
angles_deg = [15.0, 45.0]
beams = ["ray"]
seeds = [0, 1]
episodes = 12
validation_trials = 2
trials = 3
screen_trials = 2
[gains]
base = [0.8]
k_inh = [1.8, 3.6]
k_goal = [0.1]
range_mm = [600]
"""


def test_choose_keeps_the_fewest_contacts_within_the_tolerance_of_the_best_success():
    rows = [(98, 0.9, 100), (97, 0.4, 100), (95, 0.1, 100), (98, 0.5, 100)]
    assert geo.choose(rows, 1.0).index == 1  # 97 is within 1 point of 98; 95 is not
    assert geo.choose(rows, 0.0).index == 3  # only the two at 98
    assert geo.choose(rows, 5.0).index == 2
    c = geo.choose([(50, 1.0, 100), (50, 1.0, 100)], 1.0)
    assert (c.index, c.success, c.contacts) == (0, 0.5, 1.0)  # ties: the first


def _choice(success, contacts):
    return geo.Choice(0, success, contacts)


def test_recommend_needs_95_percent_and_the_bvs_success_on_validation():
    s = geo.Study(angles_deg=(15.0, 45.0), beams=("ray",))
    geos = [geo.Geometry("ray-15", "ray", 15.0, {}), geo.Geometry("ray-45", "ray", 45.0, {})]
    v = s.variants[0]
    ch = geo.Chosen({"ray-15": _choice(0.97, 0.5), "ray-45": _choice(0.99, 0.6)},
                    {("ray-15", v): _choice(0.955, 0.2), ("ray-45", v): _choice(0.98, 0.3)}, {}, {})
    assert geo.recommend(s, geos, ch) == ("ray-45", v)  # ray-15's table is 1.5 points below its BV's
    ch.tables["ray-45", v] = _choice(0.90, 0.1)  # no table qualifies: the BV's best geometry
    assert geo.recommend(s, geos, ch) == ("ray-15", v)


def test_each_geometry_is_a_checked_robot_looking_where_it_says():
    s = geo.Study(angles_deg=(30.0,), beams=("ray", "cone"), cone_rays=3)
    ray, cone = geo.geometries(s)
    assert (ray.gid, cone.gid) == ("ray-30", "cone-30")
    left, right = cone.robot["sensors"]["left"], cone.robot["sensors"]["right"]
    assert (left["mount_deg"], left["look_deg"], right["mount_deg"], right["look_deg"]) == (30, 30, -30, -30)
    assert cone.robot["sensors"]["beam"] == "cone" and cone.robot["sensors"]["cone_rays"] == 3
    assert ray.robot["sensors"]["beam"] == "ray"


def test_a_tiny_study_writes_every_output_and_resumes_byte_identically(tmp_path):
    from bvq.experiments.experiment import run_experiment

    cfg = tmp_path / "geo.toml"
    cfg.write_text(TINY)
    study = load_plan(cfg)
    assert isinstance(study, geo.Study)
    out = tmp_path / "out"
    info = run_experiment(study, out, executor=InlineExecutor(), command="test")
    assert info["ran"] > 0 and info["cached"] == 0
    names = ["report.md", "summary.csv", "gains.csv", "tables.csv", "trials.csv", "fig_geometry.png"]
    before = {n: (out / n).read_bytes() for n in names}
    assert before["fig_geometry.png"][:8] == b"\x89PNG\r\n\x1a\n"
    summary = [r.split(",") for r in before["summary.csv"].decode().splitlines()]
    assert len(summary) == 1 + 2 * 3  # two geometries x (re-tuned BV, shipped-gain BV, memory gate)
    assert {r[3] for r in summary[1:]} == {geo.BV_TUNED, geo.BV_SHIPPED, "memory-gate"}
    gains = [r.split(",") for r in before["gains.csv"].decode().splitlines()[1:]]
    for gid in ("ray-15", "ray-45"):  # exactly one chosen gain set and one chosen table per geometry
        assert sum(r[-1] == "1" for r in gains if r[0] == gid) == 1
    tables = [r.split(",") for r in before["tables.csv"].decode().splitlines()[1:]]
    assert len(tables) == 4 and sum(r[-1] == "1" for r in tables) == 2
    trials = [r.split(",") for r in before["trials.csv"].decode().splitlines()[1:]]
    rec = next(g for g in ("ray-15", "ray-45") if f"Recommended (on validation numbers): {g} " in before["report.md"].decode())
    assert len(trials) == 3 * 3 + 3 * 2  # the recommended geometry on all 3 test layouts, the other on 2
    assert sum(r[0] == rec for r in trials) == 3 * 3
    assert sorted(p.name for p in (out / "policies").iterdir()) == ["ray-15-memory-gate.json", "ray-45-memory-gate.json"]
    assert "Recommended" in before["report.md"].decode()
    ex = InlineExecutor()
    info2 = run_experiment(study, out, executor=ex, command="test")
    assert ex.submitted == 0 and info2["ran"] == 0
    for n in names:
        assert (out / n).read_bytes() == before[n], n


def test_the_shipped_study_is_the_issues_plan():
    s = load_plan(ROOT / "experiments" / "geometry.toml")
    assert s.angles_deg == (15.0, 30.0, 45.0, 60.0) and s.beams == ("ray", "cone") and s.cone_deg == 30.0
    assert len(s.seeds) >= 4 and s.trials == 500 and s.validation_seed != s.eval_seed
    assert {"base": 0.8, "k_inh": 1.8, "k_goal": 0.1, "range_mm": 600} in s.gains.points()  # the shipped gains
    quick = load_plan(ROOT / "experiments" / "geometry.toml", quick=True)
    assert quick.trials < 10 and quick.episodes < 100


@pytest.mark.parametrize("text, message", [
    ('study = "nope"', "study must be 'paper', 'geometry', 'online', 'envelope', 'multi' or 'spread'"),
    ('study = "geometry"\nvalidation_seed = 3\neval_seed = 3', "validation_seed and eval_seed are both 3"),
    ('study = "geometry"\nangles_deg = [-15.0]', "angles_deg[0] must be within [0, 90]"),
    ('study = "geometry"\nbeams = ["laser"]', "beams[0] must be one of"),
    ('study = "geometry"\nvariants = ["nope"]', "unknown variant 'nope'"),
    ('study = "geometry"\nseeds = []', "seeds is empty"),
    ('study = "geometry"\ncone_rays = 0', "cone_rays must be within [1, 15]"),
    ('study = "geometry"\nangles_deg = [90.0]\n[quick]\ntrials = 2', None),
])
def test_bad_studies_fail_in_one_line(tmp_path, text, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    if message is None:  # 90 deg is sideways, still forward enough: accepted
        assert load_plan(cfg).angles_deg == (90.0,)
        return
    with pytest.raises(BvqError) as e:
        load_plan(cfg)
    assert message in str(e.value) and "\n" not in str(e.value)


def test_the_cli_refuses_a_bad_study_without_creating_its_folder(tmp_path):
    from click.testing import CliRunner

    from bvq.cli import main

    cfg = tmp_path / "bad.toml"
    cfg.write_text('study = "geometry"\nvalidation_seed = 4\neval_seed = 4\n')
    out = tmp_path / "never"
    r = CliRunner().invoke(main, ["experiment", "--config", str(cfg), "-o", str(out), "--no-progress"])
    assert r.exit_code != 0 and "validation_seed and eval_seed" in r.output and not out.exists()
