"""The multi-robot study (``study = "multi"``): every arm trained and measured against N classical
BVs, resumable, the same bytes twice; a shared table is one table; its verdict rule; bad plans."""

from __future__ import annotations

import csv
import io
import json

import pytest
from helpers import InlineExecutor
from toolchain import require_module

from bvq.errors import BvqError
from bvq.experiments import arena_trials, multi_report
from bvq.experiments.config import load_plan
from bvq.experiments.experiment import run_experiment
from bvq.robot import DEFAULT
from bvq.settings import to_dict

SMALL = ('study = "multi"\nrobots = 2\nseeds = 2\nepisodes = 3\ntrials = 2\nscenarios = ["static", "swap"]\n'
         'arms = ["independent", "shared-team"]\n')


def _plan(tmp_path, text: str = SMALL):
    f = tmp_path / "plan.toml"
    f.write_text(text)
    return f


def test_the_study_trains_every_arm_and_reports_it_against_the_bvs(tmp_path):
    plan = load_plan(_plan(tmp_path))
    info = run_experiment(plan, tmp_path / "out", executor=InlineExecutor(), command="test")
    assert info["jobs"] == info["ran"] == 2 * 2 + 2 * (1 + 2 * 2) * 2  # trainings + trials
    rows = list(csv.DictReader(io.StringIO((tmp_path / "out" / "summary.csv").read_text())))
    assert [(r["scenario"], r["controller"]) for r in rows] == [
        (sc, c) for sc in ("static", "swap") for c in ("2 classical BVs", "independent", "shared-team")]
    for r in rows:
        for m in multi_report.METRICS:
            assert float(r[f"{m}_lo"]) <= float(r[m]) + 1e-9 and float(r[m]) <= float(r[f"{m}_hi"]) + 1e-9
    report = (tmp_path / "out" / "report.md").read_text()
    assert "**Does learning pay?**" in report and "| swap | shared-team |" in report
    first = {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir() if p.is_file()}
    again = run_experiment(plan, tmp_path / "out", executor=InlineExecutor(), command="test")
    assert again["ran"] == 0  # resumed: every job from the cache
    assert {p.name: p.read_bytes() for p in (tmp_path / "out").iterdir() if p.is_file()} == first


def test_a_shared_table_is_one_table_and_independent_ones_are_one_per_robot():
    robot = to_dict(DEFAULT)
    shared = arena_trials.run_training(arena_trials.training_spec("shared", "swap", 3, 2, 0, robot))
    own = arena_trials.run_training(arena_trials.training_spec("independent", "swap", 3, 2, 0, robot))
    assert len(json.loads(shared["policy"])["tables"]) == 1 and len(json.loads(own["policy"])["tables"]) == 3
    assert own == arena_trials.run_training(arena_trials.training_spec("independent", "swap", 3, 2, 0, robot))
    assert shared["log"].count("\n") == 3  # a header and one row per episode


def _row(success, lo, hi, robot=0.5, robot_lo=0.4, wall=1.0, wall_lo=0.9):
    return ["s", "c", 5, success, lo, hi, robot, robot_lo, robot + 0.1, wall, wall_lo, wall + 0.1]


@pytest.mark.parametrize("arm, expected", [
    (_row(0.9, 0.85, 0.95), "pays"),
    (_row(0.9, 0.85, 0.95, robot=0.9, robot_lo=0.7), "not resolved"),  # more goals, but more contacts
    (_row(0.7, 0.65, 0.75), "loses"),
    (_row(0.8, 0.7, 0.9), "not resolved"),
])
def test_the_verdict_rule(arm, expected):
    assert multi_report.verdict(_row(0.8, 0.75, 0.85), arm) == expected


@pytest.mark.parametrize("extra, needle", [
    ('arms = ["solo"]\n', "multi study: arms: unknown arm 'solo'"),
    ('scenarios = ["swap", "swap"]\n', "multi study: scenarios: 'swap' is listed twice"),
    ('scenarios = ["ring"]\n', "multi study: unknown scenario 'ring'"),
    ("robots = 9\n", "multi study: robots must be within [2, 8]"),
    ('train_scenario = "dynamic"\n', "multi study: dynamic: arena: moving discs run with one robot only"),
])
def test_bad_plans_fail_in_one_line_before_any_work(tmp_path, extra, needle):
    text = "\n".join(ln for ln in SMALL.splitlines() if not ln.startswith(extra.split(" ")[0])) + "\n" + extra
    with pytest.raises(BvqError) as e:
        plan = load_plan(_plan(tmp_path, text))
        run_experiment(plan, tmp_path / "out", executor=InlineExecutor(), command="test")
    assert needle in str(e.value) and "\n" not in str(e.value)
    assert not (tmp_path / "out").exists()


def test_the_shipped_plan_and_its_quick_table_load():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "experiments" / "multi.toml"
    full, quick = load_plan(path), load_plan(path, quick=True)
    assert (full.robots, full.seeds, quick.robots, quick.episodes) == (4, 5, 2, 4)


def test_a_dask_cluster_run_writes_the_local_bytes(tmp_path):
    require_module("distributed", "cluster")
    import distributed

    plan = load_plan(_plan(tmp_path))
    run_experiment(plan, tmp_path / "local", executor=InlineExecutor(), command="test")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                  dashboard_address=None) as c:
        info = run_experiment(plan, tmp_path / "dask", scheduler=c.scheduler_address, command="test")
    assert info["ran"] == info["jobs"] > 0
    for name in ("summary.csv", "seeds.csv", "training_log.csv", "report.md"):
        assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name
