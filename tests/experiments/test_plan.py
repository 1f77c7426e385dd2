"""Experiment plans and energy runs from a fuzzing audit: every bad plan, log or policy tick is one
line before any work, and no output folder is left behind; a rerun drops the figures it no longer makes."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from helpers import InlineExecutor, one_line_error, policy_at_tick

from bvq.cli import main
from bvq.errors import BvqError
from bvq.experiments.config import load_plan
from bvq.experiments.experiment import run_experiment
from bvq.experiments.plan import build
from bvq.pipeline.defaults import DEFAULT_POLICY

SMALL = """\
trials = 2
controllers = {controllers}
scenarios = {scenarios}
{top}
[training]
policy = "{policy}"
{training}
[noise_sweep]
levels_pct = [0.0]
controllers = ["classical_bv"]
[generalization]
unseen_layouts = 1
trials_per_layout = 2
seen_trials = 2
controllers = ["classical_bv"]
[figures]
dynamic_trials = [0]
corridor_trials = [0]
"""


def _plan(tmp_path, **kw) -> str:
    """A small plan that uses a given policy (no training); ``kw`` replaces SMALL's fields."""
    fields = {"controllers": '["classical_bv", "qbv_int8"]', "scenarios": '["static"]', "top": "", "training": "",
              "policy": DEFAULT_POLICY, **kw}
    p = tmp_path / "plan.toml"
    p.write_text(SMALL.format(**fields))
    return str(p)


@pytest.mark.parametrize(
    "kw, quick, needle",
    [
        ({"top": "eval_seed = -1"}, False, "eval_seed must be >= 0, got -1"),
        ({"scenarios": "[]"}, False, "scenarios is empty"),
        ({"controllers": "[]"}, False, "controllers is empty"),
        ({"controllers": '["astar", "astar"]'}, False, "'astar' is listed twice"),
        ({"top": "quick = 3"}, True, "quick must be a [table]"),
        ({"training": "seed = -1"}, False, "training.seed must be >= 0"),
        ({"training": f'log = "{DEFAULT_POLICY}"'}, False, "training.log"),
    ],
)
def test_bad_plan_is_one_line_and_leaves_no_folder(tmp_path, kw, quick, needle):
    out = tmp_path / "out"
    args = ["experiment", "--config", _plan(tmp_path, **kw), "-o", str(out), "-j", "1", "--no-progress"]
    res = CliRunner().invoke(main, args + (["--quick"] if quick else []))
    assert needle in one_line_error(res)
    assert not out.exists()


@pytest.mark.parametrize(
    "section, setting, needle",
    [
        ("noise_sweep", "trials = -3", "noise_sweep.trials must be 0 or at least 2"),
        ("noise_sweep", "trials = 1", "noise_sweep.trials must be 0 or at least 2"),
        ("noise_sweep", "levels_pct = [nan]", "noise_sweep: config: sensor.noise_pct"),
        ("generalization", "seen_trials = -1", "generalization.seen_trials"),
        ("generalization", "seen_trials = 99001", "generalization (99001 seen trials"),
        ("quick", "bogus = 1", "quick.bogus is not a known setting"),
        ("training", "episodes = 2\nseed = -1", "training.seed"),
        ("training", 'variant = "nope"', "unknown variant 'nope'"),
        ("training", 'log = "x.csv"', "training.log needs training.policy"),
    ],
)
def test_bad_plan_values_are_refused_before_the_run(tmp_path, section, setting, needle):
    p = tmp_path / "plan.toml"
    p.write_text(f"trials = 2\n[figures]\ndynamic_trials = [0]\ncorridor_trials = [0]\n[{section}]\n{setting}\n")
    with pytest.raises(BvqError) as e:
        build(load_plan(p))  # everything run_experiment checks before it creates the folder
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_policy_at_another_tick_is_refused_by_the_experiment(tmp_path):
    out = tmp_path / "out"
    plan = _plan(tmp_path, policy=policy_at_tick(tmp_path, 0.01))
    res = CliRunner().invoke(main, ["experiment", "--config", plan, "-o", str(out), "-j", "1", "--no-progress"])
    assert "trained at a 10 ms control tick but this experiment runs at 20 ms" in one_line_error(res)
    assert not out.exists()


@pytest.mark.parametrize("cmd", ["report", "compare"])
def test_policy_at_another_tick_is_refused_by_energy(tmp_path, cmd):
    bad = str(policy_at_tick(tmp_path, 0.01))
    js = tmp_path / "e.json"
    args = {"report": ["--controllers", "qbv_int8", "--policy", bad],
            "compare": ["--a", str(DEFAULT_POLICY), "--b", bad]}[cmd]
    res = CliRunner().invoke(main, ["energy", cmd, *args, "--scenarios", "static", "--trials", "2", "--json", str(js)])
    assert "trained at a 10 ms control tick but scenario static runs at 20 ms" in one_line_error(res)
    assert not js.exists()


def test_rerun_into_the_same_folder_drops_the_figures_it_no_longer_makes(tmp_path):
    out = tmp_path / "out"
    run_experiment(load_plan(_plan(tmp_path, scenarios='["static", "dynamic"]', controllers='["classical_bv"]')),
                   out, executor=InlineExecutor())
    assert (out / "fig2_dynamic.png").is_file() and (out / "fig3_noise.png").is_file()
    (out / "notes.txt").write_text("mine")
    run_experiment(load_plan(_plan(tmp_path, controllers='["classical_bv"]')), out, executor=InlineExecutor())
    assert not (out / "fig2_dynamic.png").exists() and (out / "fig3_noise.png").is_file()
    assert (out / "notes.txt").read_text() == "mine"  # not the run's file: left alone


def test_set_overrides_a_plan_setting_over_the_files(tmp_path):
    """`bvq experiment --set KEY=VALUE` sets one plan value (TOML) over the file's, a dotted key
    reaching into a table; the plan's checks judge it as if the file had said it."""
    from bvq.cli.experiment_cmd import parse_setting

    p = tmp_path / "plan.toml"
    p.write_text("trials = 2\n[training]\nepisodes = 30\n[figures]\ndynamic_trials = [0]\ncorridor_trials = [0]\n"
                 "[quick]\ntrials = 3\n")
    settings = dict(map(parse_setting, ["trials=7", "training.episodes = 40", 'scenarios=["static"]']))
    plan = load_plan(p, settings=settings)
    assert (plan.trials, plan.training.episodes, tuple(plan.scenarios)) == (7, 40, ("static",))
    assert load_plan(p).trials == 2  # the file itself is untouched
    assert load_plan(p, quick=True, settings={"quick.trials": 5}).trials == 5
    assert parse_setting("scenario=static") == ("scenario", "static")  # a bare word is a string
    with pytest.raises(BvqError, match="--set trials.x: trials is not a \\[table\\]"):
        load_plan(p, settings={"trials.x": 1})


@pytest.mark.parametrize("setting, needle", [
    ("trials", "--set 'trials': expected KEY=VALUE"),
    ("=3", "expected KEY=VALUE"),
    ("trials=[1,", "--set trials: '[1,' is not a TOML value"),
    ("trials=-3", "trials"),
    ("nosuch=1", "nosuch is not a known setting"),
    ("trials.x=1", "trials is a value, not a [table]"),
])
def test_bad_set_is_one_line_and_leaves_no_folder(tmp_path, setting, needle):
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["experiment", "--set", setting, "-o", str(out), "--no-progress"])
    assert needle in one_line_error(res)
    assert not out.exists()


@pytest.mark.parametrize("quick", [False, True])
def test_every_plan_in_experiments_loads(quick):
    """The plans docs/ gives commands for: a key a study no longer knows fails here, not in a user's run."""
    from scripts import EXPERIMENTS

    plans = sorted(EXPERIMENTS.glob("*.toml"))
    assert len(plans) >= 9
    for f in plans:
        load_plan(f, quick=quick)
