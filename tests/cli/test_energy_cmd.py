"""``bvq energy`` params/report/compare on a couple of layouts, and the energy-aware trainer."""

from __future__ import annotations

import json

from click.testing import CliRunner

from bvq.boards import target_of
from bvq.cli import main
from bvq.pipeline import policy as pf


def _policy(tmp_path, name, variant, forward_bias):
    # always "forward" (action 0) or always "sharp left" (action 3)
    a = 0 if forward_bias else 3
    q = [[1.0 if j == a else 0.0 for j in range(4)] for _ in range(40)]
    path = tmp_path / name
    pf.save(pf.Policy(q=q, variant=variant), path)
    return str(path)


def test_params_prints_the_model_and_the_paper_comparison():
    res = CliRunner().invoke(main, ["energy", "params"])
    assert res.exit_code == 0, res.output
    assert "Pololu" in res.output and "stalled at 0.8" in res.output
    assert "paper's ~6 h needs a mean of 1.97 W" in res.output


def test_report_writes_json_and_png(tmp_path):
    pol = _policy(tmp_path, "fwd.json", "paper", True)
    js, png = tmp_path / "r.json", tmp_path / "r.png"
    res = CliRunner().invoke(main, ["energy", "report", "--controllers", "classical_bv,qbv_int8", "--policy", pol,
                                    "--scenarios", "static", "--trials", "2", "--json", str(js), "--plot", str(png)])
    assert res.exit_code == 0, res.output
    cells = json.loads(js.read_text())["cells"]
    assert [c["controller"] for c in cells] == ["Classical BV", "Q-BV (int8), paper variant"]
    for c in cells:
        assert c["energy_j"][0] > 0 and 0 < c["battery_life_h"] < 13 and c["motor_energy_j"] >= 0
    assert png.stat().st_size > 10_000


def test_compare_runs_welch_on_energy(tmp_path):
    a = _policy(tmp_path, "a.json", "energy", True)
    b = _policy(tmp_path, "b.json", "paper", False)
    js = tmp_path / "c.json"
    res = CliRunner().invoke(main, ["energy", "compare", "--a", a, "--b", b, "--trials", "2", "--json", str(js)])
    assert res.exit_code == 0, res.output
    tests = json.loads(js.read_text())["tests"]["static"]
    assert {"collisions", "success", "path_length_m", "energy_j", "peak_current_a"} <= set(tests)


def test_jobs_do_not_change_the_numbers(tmp_path):
    pol = _policy(tmp_path, "fwd.json", "paper", True)
    outs = []
    for jobs in ("1", "2"):
        js = tmp_path / f"r{jobs}.json"
        res = CliRunner().invoke(main, ["energy", "report", "--controllers", "classical_bv,qbv_int8", "--policy", pol,
                                        "--scenarios", "static,dynamic", "--trials", "2", "--jobs", jobs,
                                        "--json", str(js)])
        assert res.exit_code == 0, res.output
        outs.append(js.read_bytes())
    assert outs[0] == outs[1]


def test_bad_input_is_one_line_before_any_episode(tmp_path):
    pol = _policy(tmp_path, "fwd.json", "paper", True)
    same = _policy(tmp_path, "fwd2.json", "paper", True)
    for args, says in (
        (["report", "--scenarios", " , ", "--trials", "2"], "no scenarios given"),
        (["report", "--controllers", "classical_bv", "--trials", "2", "--plot", str(tmp_path / "no" / "r.png")],
         "its folder does not exist"),
        (["report", "--controllers", "qbv_int8", "--policy", pol, "--policy", same, "--trials", "2"],
         "could not tell them apart"),
        (["report", "--controllers", "classical_bv,classical_bv", "--scenarios", "static", "--trials", "2"],
         "controller 'classical_bv' is listed twice"),
        (["compare", "--a", pol, "--b", same, "--trials", "2", "--json", str(tmp_path / "no" / "c.json")],
         "its folder does not exist"),
    ):
        res = CliRunner().invoke(main, ["energy", *args])
        assert res.exit_code == 2, res.output
        assert res.output.count("\n") == 1 and says in res.output, res.output
    assert not (tmp_path / "no").exists()


def test_energy_cost_changes_the_update_but_not_the_logged_reward():
    from bvq.learn import qlearn
    from bvq.pipeline.spec import build_pipeline
    from bvq.sim.config import SimConfig, apply_overrides
    from bvq.sim.world import World

    cfg = apply_overrides(SimConfig(), {"max_steps": 60})
    pipe = build_pipeline(target=target_of("arduino-mega"))
    plain = qlearn.train([World(cfg, pipe)], pipe, qlearn.TrainConfig(episodes=3, eps_end=1.0), seed=1)
    costly = qlearn.train([World(cfg, pipe)], pipe, qlearn.TrainConfig(episodes=3, eps_end=1.0, energy_cost=4.0),
                            seed=1)
    col = qlearn.LOG_FIELDS.index("reward")
    assert [r[col] for r in plain.log] == [r[col] for r in costly.log]  # all-random actions: same trajectory and logged reward
    assert sum(map(sum, costly.q)) < sum(map(sum, plain.q))  # but every update paid for the joules
