"""The envelope study (``study = "envelope"``): every robot of its folder fitted and measured,
the report's tables and figure, and its bad inputs."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

import pytest

from bvq.errors import BvqError
from bvq.experiments import envelope as envelope_study
from bvq.experiments.config import load_plan
from bvq.experiments.experiment import run_experiment
from bvq.robot import envelope, toml_text
from helpers import InlineExecutor

SMALL = "seeds = 2\nepisodes = 4\ntune_trials = 2\nselect_trials = 2\ntrials = 3\n"


def _plan(tmp_path, robots: str = "robots", extra: str = SMALL):
    f = tmp_path / "plan.toml"
    f.write_text(f'study = "envelope"\nrobots = "{robots}"\n{extra}')
    return f


def test_the_study_fits_every_robot_and_reports_them(tmp_path):
    (tmp_path / "robots").mkdir()
    for p in envelope.design()[:2]:
        (tmp_path / "robots" / f"{p.name}.toml").write_text(toml_text(p))
    plan = load_plan(_plan(tmp_path))
    info = run_experiment(plan, tmp_path / "out", executor=InlineExecutor(), command="test")
    assert info["ran"] > 0
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out" / "summary.csv").read_text())))
    names = sorted(p.name for p in envelope.design()[:2])
    assert sorted({r["robot"] for r in rows}) == names
    assert {r["controller"] for r in rows} == {"exported", "tuned BV", "shipped BV"}
    seeds = list(csv.DictReader(io.StringIO((tmp_path / "out" / "seeds.csv").read_text())))
    assert [r["seeds"] for r in seeds] == ["2", "2"]
    assert float(seeds[0]["iqm_lo"]) <= float(seeds[0]["iqm"]) <= float(seeds[0]["iqm_hi"])
    report = (tmp_path / "out" / "report.md").read_text()
    assert all(n in report for n in names) and "fig_envelope.png" in report
    assert (tmp_path / "out" / "fig_envelope.png").read_bytes()[:4] == b"\x89PNG"
    assert sorted(f.stem for f in (tmp_path / "out" / "policies").iterdir()) == names
    again = run_experiment(plan, tmp_path / "out", executor=InlineExecutor(), command="test")
    assert again["ran"] == 0  # resumed: every job from the cache


@pytest.mark.parametrize("setup,needle", [
    ("missing", "is not a folder"),
    ("empty", "holds no *.toml profile"),
    ("wide", "must be at least the robot diameter"),
])
def test_bad_robot_folders_fail_before_any_output(tmp_path, setup, needle):
    if setup != "missing":
        (tmp_path / "robots").mkdir()
    if setup == "wide":
        (tmp_path / "robots" / "big.toml").write_text("[body]\nradius_mm = 200.0\n[drive]\nwheelbase_mm = 300.0\n")
    plan = load_plan(_plan(tmp_path))
    with pytest.raises(BvqError, match=needle.replace("*", r"\*")):
        run_experiment(plan, tmp_path / "out", executor=InlineExecutor(), command="test")
    assert not (tmp_path / "out").exists()


def test_a_randomized_plan_trains_each_gate_over_drawn_units_of_the_parts_it_names(tmp_path):
    (tmp_path / "robots").mkdir()
    p = envelope.design()[0]
    (tmp_path / "robots" / f"{p.name}.toml").write_text(toml_text(p))
    plan = load_plan(_plan(tmp_path, extra=SMALL + 'randomize = 3\nrandomize_parts = ["v80", "span"]\n'))
    assert (plan.fit_plan().randomize, plan.fit_plan().parts) == (3, ("v80", "span"))
    run_experiment(plan, tmp_path / "out", executor=InlineExecutor(), command="test")
    cache = tmp_path / "out" / "cache"
    records = [json.loads(f.read_text()) for f in cache.rglob("*.json")]
    trained = [r["spec"] for r in records if r["spec"]["kind"] == "training"]
    assert trained and all((t.get("randomize"), t.get("randomize_factors")) == (3, ["v80", "span"]) for t in trained)
    assert "3 drawn units of its robot varying v80, span" in (tmp_path / "out" / "report.md").read_text()


def test_a_randomized_plan_refuses_an_unknown_part(tmp_path):
    with pytest.raises(BvqError, match="randomize_parts"):
        load_plan(_plan(tmp_path, extra=SMALL + 'randomize = 3\nrandomize_parts = ["v80", "tyres"]\n'))


def test_the_committed_sharps_plan_differs_from_the_envelope_plan_only_in_its_training():
    root = Path(__file__).resolve().parents[2] / "experiments"
    plain, sharps = load_plan(root / "envelope.toml"), load_plan(root / "envelope_sharps.toml")
    assert dataclasses.replace(sharps, randomize=0, randomize_parts=plain.randomize_parts, only=()) == plain
    assert len(envelope_study.profiles(sharps)) == len(sharps.only) == 7
    assert sharps.fit_plan().randomize == 25 and sharps.fit_plan().parts == ("v80", "span")


def test_only_runs_the_profiles_it_names_and_refuses_a_name_the_folder_lacks(tmp_path):
    (tmp_path / "robots").mkdir()
    for p in envelope.design()[:3]:
        (tmp_path / "robots" / f"{p.name}.toml").write_text(toml_text(p))
    keep = envelope.design()[1].name
    plan = load_plan(_plan(tmp_path, extra=SMALL + f'only = ["{keep}"]\n'))
    assert [p.name for p in envelope_study.profiles(plan)] == [keep]
    bad = load_plan(_plan(tmp_path, extra=SMALL + 'only = ["nosuch"]\n'))
    with pytest.raises(BvqError, match="only names 'nosuch', not a profile of"):
        run_experiment(bad, tmp_path / "out", executor=InlineExecutor(), command="test")
    assert not (tmp_path / "out").exists()
