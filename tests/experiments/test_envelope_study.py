"""The envelope study (``study = "envelope"``): every robot of its folder fitted and measured,
the report's tables and figure, and its bad inputs."""

from __future__ import annotations

import csv
import io

import pytest

from bvq.errors import BvqError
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
