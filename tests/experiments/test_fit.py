"""``bvq train`` without ``--variant`` (bvq.experiments.fit, bvq.cli.train_fit): the BV tuned for
the robot, the gate trained over it, the better one exported, a table on unseen layouts."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from bvq.cli import main
from bvq.experiments.fit import TEST_SEED, VALIDATION_SEED, FitPlan, fit
from bvq.experiments.geometry import choose
from bvq.experiments.runner import Cache
from bvq.learn import layouts
from bvq.pipeline import policy as pf
from bvq.robot import DEFAULT
from helpers import InlineExecutor, one_line_error

SMALL = ["--episodes", "4", "--seeds", "2", "--tune-trials", "3", "--select-trials", "3", "--test-trials", "3",
         "-j", "1"]


def test_the_three_blocks_of_layouts_never_overlap():
    plan = FitPlan(tune_trials=60, select_trials=100, test_trials=200)
    tune = {layouts.eval_layout(VALIDATION_SEED, i) for i in range(plan.tune_trials)}
    pick = {layouts.eval_layout(VALIDATION_SEED, plan.tune_trials + i) for i in range(plan.select_trials)}
    test = {layouts.eval_layout(TEST_SEED, i) for i in range(plan.test_trials)}
    assert not (tune & pick) and not (tune & test) and not (pick & test)
    assert min(tune | pick | test) >= layouts.EVAL_BASE  # never a training layout


def test_a_fit_exports_a_candidate_it_measured_and_resumes_from_its_cache(tmp_path):
    plan = FitPlan(episodes=4, seeds=2, tune_trials=3, select_trials=3, test_trials=3)
    ex = InlineExecutor()
    first = fit(DEFAULT, plan, 0, Cache(tmp_path), ex)
    assert [r.name for r in first.validation] == ["tuned BV", "seed 0", "seed 1"]
    assert [r.name for r in first.test] == ["exported", "tuned BV", "shipped BV"]
    rows = [(r.successes, sum(r.contacts) / r.trials, r.trials) for r in first.validation]
    assert first.learned == (choose(rows, 1.0).index != 0)
    # the exported policy drives the tuned BV's gains: its action set and reflex carry them
    g = first.gains
    assert first.policy.reflex.range_mm == g.range_mm
    assert first.policy.reflex.gain == pytest.approx(g.k_inh * 1000 / g.range_mm)
    ran = ex.submitted
    again = InlineExecutor()
    second = fit(DEFAULT, plan, 0, Cache(tmp_path), again)
    assert again.submitted == 0 and ran > 0  # every job came from the cache
    assert pf.dumps(second.policy) == pf.dumps(first.policy)


@pytest.mark.parametrize("chosen,rounds", [(1, 1), (0, 2)])
def test_a_fit_trains_in_rounds_until_a_table_is_chosen(tmp_path, monkeypatch, chosen, rounds):
    """``round_seeds``: a round whose choice is a trained table ends the training (``choose`` is
    fixed here, so the test does not hang on which of four 2-episode tables wins)."""
    from bvq.experiments import fit as fit_mod
    from bvq.experiments.geometry import Choice

    seen = []
    real = fit_mod.run_all

    def spy(trainings, *a, **k):
        if trainings:
            seen.append(sorted(s["seed"] for s in trainings.values()))
        return real(trainings, *a, **k)

    monkeypatch.setattr(fit_mod, "run_all", spy)
    monkeypatch.setattr(fit_mod, "choose", lambda rows, tol: Choice(chosen, rows[chosen][0] / rows[chosen][2], 0.0))
    plan = FitPlan(episodes=2, seeds=4, round_seeds=2, tune_trials=2, select_trials=2, test_trials=2)
    got = fit(DEFAULT, plan, 3, Cache(tmp_path), InlineExecutor())
    assert seen == [[3000, 3001], [3002, 3003]][:rounds]
    assert [r.name for r in got.validation] == ["tuned BV"] + [f"seed {s}" for r in seen for s in r]
    assert got.learned == bool(chosen)


def test_a_fit_trains_its_gates_in_the_train_scenario_and_chooses_in_its_own(tmp_path, monkeypatch):
    """``train_scenario``: the trainings run in it, the choosing trials in ``scenario`` (no noise)."""
    from bvq.experiments import fit as fit_mod

    seen = {"trainings": [], "noise": set()}
    real = fit_mod.run_all

    def spy(trainings, trials, *a, **k):
        trials = list(trials)
        seen["trainings"] += [s["scenario"] for s in trainings.values()]
        seen["noise"] |= {s["sim"]["sensor"]["noise_pct"] for s in trials}
        return real(trainings, trials, *a, **k)

    monkeypatch.setattr(fit_mod, "run_all", spy)
    plan = FitPlan(episodes=2, seeds=2, round_seeds=0, tune_trials=2, select_trials=2, test_trials=2,
                   train_scenario="noisy")
    fit(DEFAULT, plan, 0, Cache(tmp_path), InlineExecutor())
    assert seen == {"trainings": ["noisy", "noisy"], "noise": {0.0}}


def test_bvq_train_fits_writes_one_policy_with_its_record_and_the_same_bytes_twice(tmp_path):
    outs = []
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        res = CliRunner().invoke(main, ["train", "-o", str(tmp_path / d / "p.json"), *SMALL])
        assert res.exit_code == 0, res.output + res.stderr
        outs.append((tmp_path / d / "p.json").read_bytes())
    assert outs[0] == outs[1]
    assert "tuned BV" in res.output and "shipped BV" in res.output and "exported" in res.output
    rec = json.loads(outs[0])["training"]["fit"]
    assert rec["plan"]["seeds"] == 2 and [r["name"] for r in rec["test"]] == ["exported", "tuned BV", "shipped BV"]
    assert (tmp_path / "a" / "p.curves.png").read_bytes()[:4] == b"\x89PNG"
    exp = CliRunner().invoke(main, ["export", "--target", "arduino-uno", "--policy", str(tmp_path / "a" / "p.json"),
                                    "-o", str(tmp_path / "fw")])
    assert exp.exit_code == 0, exp.output + exp.stderr


def test_the_record_keeps_the_train_scenario_only_when_given(tmp_path):
    """A fit with ``--train-scenario`` says so in its report and its record; one without records
    the plan as fits did before the option (the packaged policy's record, checked below)."""
    res = CliRunner().invoke(main, ["train", "-o", str(tmp_path / "p.json"), "--no-plot", "--train-scenario", "noisy",
                                    *SMALL])
    assert res.exit_code == 0, res.output + res.stderr
    assert "the gates trained in the noisy scenario, the gains tuned and the export chosen and tested in static" in res.output
    assert json.loads((tmp_path / "p.json").read_text())["training"]["fit"]["plan"]["train_scenario"] == "noisy"


def test_a_robot_outside_the_envelope_trains_with_a_warning(tmp_path):
    robot = tmp_path / "r.toml"
    robot.write_text("[sensors.left]\nmount_deg = 5.0\nlook_deg = 5.0\n[sensors.right]\nmount_deg = -5.0\n"
                     "look_deg = -5.0\n")
    res = CliRunner().invoke(main, ["train", "--robot", str(robot), "-o", str(tmp_path / "p.json"), *SMALL])
    assert res.exit_code == 0, res.output + res.stderr
    assert "bvq: warning: sensors.left.mount_deg = 5 deg is outside the envelope" in res.stderr


@pytest.mark.parametrize("extra,needle", [
    (["--config", "CFG"], "train one --variant"),
    (["--scheduler", "tcp://127.0.0.1:1"], "leave out --jobs"),
    (["--robot", "BIG"], "must be at least the robot diameter"),
    (["--train-scenario", "mars"], "unknown scenario 'mars'"),
    (["--train-scenario", "noisy", "--variant", "memory-gate"], "--train-scenario is the fit's"),
])
def test_bad_fit_input_is_one_line_and_writes_nothing(tmp_path, extra, needle):
    (tmp_path / "c.toml").write_text("[maze]\ndensity = 0.3\n")
    (tmp_path / "big.toml").write_text("[body]\nradius_mm = 200.0\n[drive]\nwheelbase_mm = 300.0\n")
    extra = [{"CFG": str(tmp_path / "c.toml"), "BIG": str(tmp_path / "big.toml")}.get(a, a) for a in extra]
    res = CliRunner().invoke(main, ["train", "-o", str(tmp_path / "p.json"), *SMALL, *extra])
    assert needle in one_line_error(res)
    assert not (tmp_path / "p.json").exists() and not (tmp_path / "p.json.cache").exists()


def test_a_failure_before_the_cap_is_a_stop_outside_the_zone():
    from bvq.experiments import trials as tr
    from bvq.experiments.fit import row_of

    specs = [{"kind": "trial", "n": i} for i in range(4)]
    metrics = [(True, 700), (False, 900), (False, 2000), (False, 1999)]
    results = {tr.key_of(s): {"metrics": {"success": ok, "steps": n, "collisions": 1}} for s, (ok, n) in
               zip(specs, metrics)}
    row = row_of("x", specs, results, cap=2000)
    assert (row.successes, row.stopped_out) == (1, 2) and row.summary()["stopped_out"] == 0.5


def test_a_randomized_fit_trains_over_the_parts_it_is_given(tmp_path, monkeypatch):
    """``bvq train --randomize N --randomize-parts ...`` without --variant: every seed's training
    spec carries the units and their parts, so the cache tells a Sharp-only spread from the full one."""
    from bvq.experiments import fit as fit_mod

    seen = []
    real = fit_mod.run_all

    def spy(trainings, *a, **k):
        seen.extend(trainings.values())
        return real(trainings, *a, **k)

    monkeypatch.setattr(fit_mod, "run_all", spy)
    plan = FitPlan(episodes=2, seeds=2, tune_trials=2, select_trials=2, test_trials=2, randomize=2,
                   parts=("v80", "span"))
    fit(DEFAULT, plan, 0, Cache(tmp_path), InlineExecutor())
    assert len(seen) == 2 and all(s["randomize"] == 2 and s["randomize_factors"] == ["v80", "span"] for s in seen)


def test_the_packaged_policy_is_the_fit_bvq_train_makes_by_default():
    """docs/training.md: ``bvq train --scenario static --seed 0`` (the README's main job) writes
    ``bvq/data/default_policy.json`` byte for byte, checked when it is regenerated (training it here
    takes minutes); this holds the claim's parts: its record is a fit at outer seed 0 on the shipped
    robot, every size at the command's default, so a changed default fails until it is re-exported."""
    from dataclasses import asdict

    from bvq.cli.train_fit import plan_record
    from bvq.pipeline.defaults import DEFAULT_POLICY
    from bvq.settings import to_dict

    rec = json.loads(DEFAULT_POLICY.read_text())
    fit_rec = rec["training"]["fit"]
    options = {p.name: p.default for p in main.commands["train"].params}
    plan = asdict(FitPlan())
    assert fit_rec["seed"] == 0 and fit_rec["plan"] == {**plan_record(FitPlan()), "parts": None}
    assert all(options[k] == plan[k] for k in ("scenario", "episodes", "seeds", "tune_trials", "select_trials",
                                               "test_trials", "randomize", "train_scenario"))
    assert options["variant"] is None and rec["robot"] == to_dict(DEFAULT)
