"""The unit-spread study (``study = "spread"``): every arm on the nominal robot and the E units,
the odometry arms, the report's IQM figures, a resumed run from the cache, and bad plans."""

from __future__ import annotations

import json

import pytest
from helpers import InlineExecutor

from bvq.errors import BvqError
from bvq.experiments.config import load_plan
from bvq.experiments.experiment import run_experiment
from bvq.experiments.spread_report import LEARNED

SMALL = ('study = "spread"\nunits = 2\nseeds = 2\nepisodes = 4\ntrials = 2\ntune_trials = 2\nonline_episodes = 1\n'
         'odometry_units = 1\ncalibrate_each = 1\nside_mm = 600.0\ntrain_units = 2\n')


def test_the_study_runs_every_arm_and_reports_iqms(tmp_path):
    f = tmp_path / "plan.toml"
    f.write_text(SMALL)
    info = run_experiment(load_plan(f), tmp_path / "out", executor=InlineExecutor(), command="test")
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    t, summ = data["table"], data["summary"]
    assert set(LEARNED) <= set(t) and {"BV", "BV calibrated"} <= set(t)
    assert len(t["nominal"]["nominal"]["success"]) == 2 and len(t["BV"]) == 1 + 2 + 1  # nominal, 2 E, 1 odometry
    for arm in LEARNED:
        m, lo, hi = summ[arm]["success"]
        assert lo <= m <= hi
    assert "odometry calibration" in (tmp_path / "out" / "report.md").read_text().lower()
    assert info["ran"] > 0 and info["cached"] == 0
    again = run_experiment(load_plan(f), tmp_path / "out", executor=InlineExecutor(), command="test")
    assert again["jobs"] == info["jobs"] and (again["ran"], again["cached"]) == (0, info["jobs"])  # all resumed
    assert json.loads((tmp_path / "out" / "results.json").read_text())["table"] == t  # the cache gives the same


def test_a_sharps_only_spread_varies_and_trains_on_the_sharps_alone(tmp_path):
    """``factors``: the E units and the randomized gate's R units vary only the Sharps, so there
    is no odometry to calibrate and the report judges the Sharp calibration on its own."""
    from bvq.experiments.spread import jobs, load, units

    s = load({"factors": ["v80", "span"], "units": 2, "seeds": 1, "trials": 2, "train_units": 2,
              "odometry_units": 0}, quick=False)
    realities = [over["reality"] for _, over, u in units(s) if u is not None]
    assert all(r["wheel_scale_left"] == r["wheel_scale_right"] == r["track_scale"] == 0 for r in realities)
    assert all(r["motor_gain_left"] == 1 and r["mount_error_right_deg"] == 0 for r in realities)
    assert any(r["sharp_gain_left"] != 1 for r in realities)
    j = jobs(s, {"base": 0.8, "k_inh": 1.8, "k_goal": 0.2, "range_mm": 600.0})
    arms = {a for _, a in j.arms}
    assert "calibrated 0" not in arms and {"sharps 0", "BV sharps", "randomized 0"} <= arms
    # the nominal robot's typical Sharps calibrated too: the fit's own cost, the control for the units
    typical = j.arms["nominal", "sharps 0"][0]["robot"]["sensors"]
    assert "curve" in typical["left"] and typical["left"]["curve"] == typical["right"]["curve"]
    assert j.arms["nominal", "nominal 0"][0]["robot"]["sensors"]["left"].get("curve") is None
    randomized = [x for x in j.trainings.values() if x.get("randomize")]
    assert [x["randomize_factors"] for x in randomized] == [["v80", "span"]]
    assert all("randomize_factors" not in x for x in j.trainings.values() if not x.get("randomize"))


def test_fit_seeds_judge_the_controllers_bvq_train_exports(tmp_path):
    """``fit_seeds``: each seed's gates are ``bvq train --seed S``'s exports (and with
    ``--randomize``), so the arms run those policies, and the study trains nothing else."""
    from bvq.experiments.fit import FitPlan, fit
    from bvq.experiments.runner import Cache
    from bvq.experiments.spread import fits, jobs, load
    from bvq.pipeline import policy as pf
    from bvq.robot import DEFAULT

    s = load({"factors": ["v80", "span"], "units": 1, "seeds": 1, "episodes": 2, "trials": 2, "tune_trials": 2,
              "train_units": 2, "odometry_units": 0, "fit_seeds": 2}, quick=False)
    ids, texts, _ = fits(s, Cache(tmp_path / "a"), InlineExecutor(), None)
    again = InlineExecutor()  # the same fit as bvq train runs it: every job already in the cache
    alone = fit(DEFAULT, FitPlan(seeds=2, episodes=2, tune_trials=2, test_trials=2, randomize=2, parts=("v80", "span")),
                0, Cache(tmp_path / "a"), again)
    assert again.submitted == 0 and texts[ids["randomized"][0]] == pf.dumps(alone.policy)
    j = jobs(s, alone.gains.__dict__, ids)
    assert j.trainings == {} and j.arms["nominal", "nominal 0"][0]["policy"] == ids["nominal"][0]
    assert j.arms["nominal", "randomized 0"][0]["policy"] == ids["randomized"][0]
    plan = SMALL.replace("seeds = 2", "seeds = 1").replace("units = 2", "units = 1")
    (tmp_path / "plan.toml").write_text(plan.replace("odometry_units = 1", "odometry_units = 0")
                                        + 'fit_seeds = 2\nfactors = ["v80", "span"]\n')
    info = run_experiment(load_plan(tmp_path / "plan.toml"), tmp_path / "out", executor=InlineExecutor(),
                          command="test")
    t = json.loads((tmp_path / "out" / "results.json").read_text())["table"]
    assert info["ran"] > 0 and len(t["trim+floor"]["nominal"]["success"]) == 1  # the online arm ran from the fit
    assert "1 outer seeds of `bvq train`" in (tmp_path / "out" / "report.md").read_text()


def test_the_randomized_training_draws_only_its_factors():
    from bvq.learn.train import prepare

    *_, worlds = prepare("static", 2, 0, "memory-gate", None, randomize=2, factors=("v80", "span"))
    realities = [w.cfg.reality for w in worlds]
    assert all(r.wheel_scale_left == 0 and r.motor_gain_right == 1 for r in realities)
    assert len({r.sharp_gain_left for r in realities}) == 2


def test_the_gates_train_in_the_train_scenario_and_everything_else_in_the_scenario():
    """``train_scenario``: both gates' trainings run in it (their specs, so their cache keys), the
    trials in the study's own scenario."""
    from bvq.experiments.spread import jobs, load

    s = load({"factors": ["v80", "span"], "units": 1, "seeds": 1, "trials": 2, "train_units": 2,
              "odometry_units": 0, "train_scenario": "noisy"}, quick=False)
    j = jobs(s, {"base": 0.8, "k_inh": 1.8, "k_goal": 0.2, "range_mm": 600.0})
    assert sorted(x["scenario"] for x in j.trainings.values()) == ["noisy", "noisy"]
    assert {x["sim"]["sensor"]["noise_pct"] for v in j.arms.values() for x in v} == {0.0}


def test_the_committed_noisy_plan_differs_from_the_fit_plan_only_in_its_training():
    import dataclasses
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "experiments"
    fit, noisy = load_plan(root / "spread_sharps_fit.toml"), load_plan(root / "spread_sharps_noisy.toml")
    assert noisy.train_scenario == "noisy" and dataclasses.replace(noisy, train_scenario="") == fit


@pytest.mark.parametrize("extra, key", [("units = 0\n", "units"), ('scenario = "moon"\n', "moon"),
                                        ('train_scenario = "mars"\n', "mars"),
                                        ("bogus = 1\n", "bogus"), ('factors = ["tyre"]\n', "tyre")])
def test_a_bad_plan_is_one_line(tmp_path, extra, key):
    f = tmp_path / "plan.toml"
    f.write_text('study = "spread"\n' + extra)
    with pytest.raises(BvqError, match=key):
        load_plan(f)


def test_the_targets_are_judged_on_each_gates_own_loss():
    """Item 5's targets: the randomized gate's loss from its own nominal success, at most half the
    nominal gate's; its cost on the nominal robot at most a point; the Sharp calibration wins back
    at least 90 % (a paired bootstrap gives each share its CI)."""
    from bvq.experiments.spread_report import _target, share_ci95, targets

    loss = [[0.10, 0.12], [0.08, 0.10]]
    m, lo, hi = share_ci95([[0.05, 0.06], [0.04, 0.05]], loss)
    assert m == pytest.approx(0.5) and lo <= m <= hi
    assert share_ci95(loss, [[0.0, 0.0], [0.0, 0.0]]) is None
    summ = {"nominal": {"nominal_robot": 0.80}, "randomized": {"nominal_robot": 0.795, "own_loss_share": (0.4, 0.3, 0.5)},
            "sharps": {"share": (0.85, 0.7, 0.95)}}
    lines = [_target(k, v) for k, v in targets(summ).items()]  # a planted flip of a bound's side fails here
    assert lines == ["* randomized loss / nominal loss: 40 % [30, 50] (at most 50 %): met",
                     "* randomized cost on the nominal robot (points): 0.5 (at most 1.0): met",
                     "* sharps recovered / nominal loss: 85 % [70, 95] (at least 90 %): missed"]
