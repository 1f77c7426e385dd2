"""The experiment runner: cache keys, a fake executor, resumability, and a quick full report."""

from pathlib import Path

import pytest
from helpers import TINY, InlineExecutor

from bvq.errors import BvqError
from bvq.experiments import runner
from bvq.experiments import trials as tr
from bvq.experiments.config import Training, load_plan


def test_key_depends_on_the_resolved_world_not_the_name():
    a = tr.trial_spec("astar", tr.sim_dict("static"), 1, 1, None, {})
    b = tr.trial_spec("astar", tr.sim_dict("static", {"sensor": {"noise_pct": 0.0}}), 1, 1, None, {})
    c = tr.trial_spec("astar", tr.sim_dict("noisy"), 1, 1, None, {})
    assert tr.key_of(a) == tr.key_of(b) != tr.key_of(c)


def test_runner_waits_for_training_and_caches(tmp_path, monkeypatch):
    calls = []

    def fake_run(spec, text=None):
        calls.append(spec["kind"])
        if spec["kind"] == "training":
            return {"policy": "P", "log": "L"}
        assert spec.get("policy") is None or text == "P"
        return {"metrics": {"seed": spec["seed"]}, "timing": {"decide_us": 1.0}}

    monkeypatch.setattr(tr, "run", fake_run)
    tspec = tr.training_spec("paper", "static", 3, 0, {})
    pid = runner.policy_id(tr.key_of(tspec))
    specs = [{"kind": "trial", "seed": i, "policy": pid if i % 2 else None} for i in range(6)]
    specs.append(dict(specs[0]))  # a duplicate runs once
    cache = runner.Cache(tmp_path)
    ex = InlineExecutor()
    res, trained, stats = runner.run_all({pid: tspec}, specs, cache, ex)
    assert stats.ran == 7 and stats.cached == 0 and ex.submitted == 7
    assert sorted(calls) == ["training"] + ["trial"] * 6
    assert trained[pid]["policy"] == "P" and len(res) == 6
    ex2 = InlineExecutor()
    res2, _, stats2 = runner.run_all({pid: tspec}, specs, cache, ex2)
    assert ex2.submitted == 0 and stats2.cached == 7 and res2 == res


def test_damaged_cache_entry_is_rerun(tmp_path, monkeypatch):
    monkeypatch.setattr(tr, "run", lambda spec, text=None: {"metrics": {}, "timing": {}})
    spec = {"kind": "trial", "seed": 1}
    cache = runner.Cache(tmp_path)
    runner.run_all({}, [spec], cache, InlineExecutor())
    p = cache.path(tr.key_of(spec), "trial")
    p.write_text("{trunc")
    ex = InlineExecutor()
    runner.run_all({}, [spec], cache, ex)
    assert ex.submitted == 1


@pytest.mark.parametrize("text, message", [
    ('controllers = ["astar", "magic"]\n', "unknown controller 'magic'"),
    ("trails = 3\n", "trails is not a known setting"),
    ("[training]\nreplicates = 0\n", "training.replicates must be 1..64, got 0"),
    ('[training]\nreplicates = 2\npolicy = "p.json"\n', "replicates needs training here"),
])
def test_plan_errors_are_one_line(tmp_path, text, message):
    bad = tmp_path / "p.toml"
    bad.write_text(text)
    with pytest.raises(BvqError, match=message):
        load_plan(bad)


def test_paper_toml_is_the_paper_plan():
    plan = load_plan(Path(__file__).resolve().parents[2] / "experiments" / "paper.toml")
    assert plan.trials == 100 and plan.training.episodes == 5000 and plan.training.replicates >= 5
    from bvq.learn.variants import DEFAULT_VARIANT

    assert plan.training.variant == Training().variant == DEFAULT_VARIANT  # the shipped policy's variant
    assert set(plan.scenarios) == {"static", "dynamic", "noisy", "corridor"}
    assert plan.noise_sweep.levels_pct[0] == 0 and plan.noise_sweep.levels_pct[-1] == 10
    assert plan.generalization.unseen_layouts == 5




def test_quick_experiment_writes_every_table_and_figure_and_resumes(tmp_path):
    from bvq.experiments.experiment import OUTPUTS, run_experiment

    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY)
    plan = load_plan(cfg)
    out = tmp_path / "results"
    info = run_experiment(plan, out, executor=InlineExecutor())
    assert info["cached"] == 0 and info["ran"] > 0
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0, name
    for png in ("fig1_training.png", "fig2_dynamic.png", "fig3_noise.png", "fig4_corridor.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    t1 = (out / "table1.csv").read_text().splitlines()
    assert t1[0].startswith("episodes,") and len(t1) == 1 + 7
    t2 = (out / "table2.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in t2[1:]] == list(plan.controllers)
    summary = (out / "summary.csv").read_text().splitlines()
    assert len(summary) == 1 + 4 * 7
    energy = [r.split(",") for r in (out / "energy.csv").read_text().splitlines()]
    assert energy[0][-1] == "battery_life_h" and len(energy) == 1 + 4 * 7
    for r in energy[1:]:  # every controller draws at least the electronics' 0.97 W, and a motor peak
        assert float(r[6]) > 0.95 and float(r[8]) > 0.0 and 0 < float(r[9]) < 13
    claims = (out / "claims.csv").read_text()
    assert "dynamic,collisions,qbv_int8,dwa" in claims and "corridor,curvature_var,qbv_int8,potential_fields" in claims
    sweep = (out / "noise_sweep.csv").read_text().splitlines()
    assert len(sweep) == 1 + 2 * 2
    gen = (out / "generalization.csv").read_text()
    assert "seen,qbv_int8" in gen and "unseen,qbv_int8" in gen
    reps = [r.split(",") for r in (out / "replicates.csv").read_text().splitlines()]
    assert reps[0][:3] == ["scenario", "controller", "seeds"] and len(reps) == 1 + 4 * 2
    for r in reps[1:]:  # three seeds' rates, the IQM between the worst and the best
        assert r[2] == "3" and len(r[-1].split(";")) == 3 and float(r[6]) <= float(r[3]) <= float(r[7])
    report = (out / "report.md").read_text()
    for head in ("Training seeds as replicates", "Table 1", "Table 2", "claims", "Energy", "Generalization", "Success versus sensor noise", "fig4_corridor.png"):
        assert head in report
    before = {n: (out / n).read_bytes() for n in OUTPUTS}
    # resume: every trial comes from the cache; deterministic outputs are byte-identical
    ex = InlineExecutor()
    info2 = run_experiment(plan, out, executor=ex)
    assert ex.submitted == 0 and info2["ran"] == 0 and info2["cached"] == info["ran"]
    for n in OUTPUTS:
        if n not in ("report.md",):
            assert (out / n).read_bytes() == before[n], n


def test_cli_names_the_report_without_a_double_slash(monkeypatch, tmp_path):
    from click.testing import CliRunner

    from bvq.cli import main
    from bvq.experiments import experiment

    monkeypatch.setattr(experiment, "run_experiment",
                        lambda plan, out, **kw: {"jobs": 1, "ran": 1, "cached": 0, "elapsed_s": 0.0})
    r = CliRunner().invoke(main, ["experiment", "--quick", "--no-progress", "-o", f"{tmp_path}/"])
    assert r.exit_code == 0, r.output
    assert r.output.rstrip().endswith(f"report: {tmp_path}/report.md"), r.output
