"""The board's learner in Python (bvq.pipeline.learner), in the simulator (bvq.learn.online), through
`bvq train --learner fixed` and the online study."""

from pathlib import Path

import pytest
from click.testing import CliRunner

from bvq.cli import main
from bvq.pipeline import learner as fx
from bvq.pipeline import reference
from bvq.pipeline.policy import load, loads
from bvq.pipeline.quantize import quantize

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "bvq" / "data" / "default_policy.json"


def _lp(**kw):
    return fx.params(3, 2, **kw)


def test_params_are_the_documented_integers():
    p = fx.params(80, 2)
    assert (p.alpha_shift, p.gamma_q15, p.eps_q16) == (4, 32440, 3277)  # 1/16, 0.99, 0.05
    assert (p.r_step, p.r_contact, p.r_arrive) == (-26, -5120, 2560)  # -0.1, -20, +10 in Q8.8
    assert p.prog_k / 2 ** p.prog_shift == pytest.approx(0.256, abs=1e-3)  # 1 per metre = 0.256 Q8.8 per mm
    with pytest.raises(Exception, match="alpha must be in"):
        fx.params(2, 2, alpha=0)


def test_reward_adds_the_boards_signals():
    p = _lp()
    assert fx.reward(p, False, 1000, 1000, False) == p.r_step
    assert fx.reward(p, True, 1000, 1000, False) == p.r_step + p.r_contact
    assert fx.reward(p, False, 1000, 0, True) == p.r_step + ((1000 * p.prog_k) >> p.prog_shift) + p.r_arrive
    assert fx.reward(p, False, 0, 100, False) < p.r_step  # moving away costs


def test_update_rounds_and_saturates():
    assert fx.td_value(0, 0, 16, True, 4, 0) == 1  # 16 / 16
    assert fx.td_value(0, 0, 8, True, 4, 0) == 1  # half rounds up
    assert fx.td_value(0, 0, 7, True, 4, 0) == 0
    assert fx.td_value(0, 0, -8, True, 4, 0) == 0  # -0.5 rounds up too (floor of x + 1/2)
    assert fx.td_value(32767, 32767, 1 << 20, False, 0, 32767) == 32767
    assert fx.td_value(-32768, -32768, -(1 << 20), False, 0, 32767) == -32768
    assert fx.td_value(0, 256, 0, False, 0, 16384) == 128  # gamma 0.5 of 1.0
    assert fx.td_value(0, 256, 0, True, 0, 16384) == 0  # no bootstrap at the end


def test_xorshift_is_marsaglias_and_epsilon_bounds_hold():
    assert fx.xorshift32(1) == 270369  # 1 ^ 1<<13, ^ >>17, ^ <<5
    q = [0, 5, 0, 0, 0, 0]
    never = _lp(epsilon=0.0)
    assert all(fx.choose(never, q, 0, r)[0] == 1 for r in range(1, 200))
    always = _lp(epsilon=1.0)
    acts = {fx.choose(always, q, 0, r)[0] for r in range(1, 200)}
    assert acts == {0, 1}


def test_learning_updates_the_decision_that_ends_and_pauses_cleanly():
    p = _lp(epsilon=0.0)
    L = fx.Learning([0] * 6)
    assert L.decide(p, 0, 1000, False) == 0 and L.updates == 0  # nothing to update yet
    L.see(reference.FLAG_CONTACT)
    L.decide(p, 1, 1000, False)
    assert L.updates == 1 and L.q[0] == fx.td_value(0, 0, p.r_step + p.r_contact, False, p.alpha_shift, p.gamma_q15)
    L.paused = True
    before = list(L.q)
    rng = L.rng
    L.decide(p, 2, 900, False)
    assert L.q == before and L.updates == 1 and L.rng == rng  # paused: greedy, no draw, no update
    L.paused = False
    L.decide(p, 2, 0, True)  # arrival: terminal, and no decision under way after it
    assert L.updates == 2 and L.s == -1


def test_the_boot_table_decides_as_the_frozen_int8_table():
    from bvq.learn.online import start

    pol = load(SHIPPED)
    lp, on = start(pol, {}, zeros=False)
    L = on.learning
    q8 = quantize(pol.q).q8
    assert lp.init_k >= 1 and len(L.q) == lp.n_states * lp.n_actions
    assert [fx.greedy(lp, L.q, s) for s in range(lp.n_states)] == [reference.argmax(r) for r in q8]
    _, Z = start(pol, {}, zeros=True)
    assert set(Z.learning.q) == {0} and Z.tp is None  # no robot given: no trim


def _world(policy, reality=None):
    from bvq.boards import target_of
    from bvq.robot import DEFAULT
    from bvq.sim.config import apply_overrides, load_config
    from bvq.sim.world import World

    cfg = load_config("static")
    if reality:
        cfg = apply_overrides(cfg, reality)
    return World(cfg, pipeline=policy.pipeline(target_of(DEFAULT.board.name)), robot=DEFAULT)


def test_learning_in_the_simulator_is_seeded_and_moves_the_table():
    from bvq.learn.online import adapt
    from bvq.pipeline.policy import dumps

    pol = load(SHIPPED)
    a, stats = adapt(pol, _world(pol), 6, seed=3)
    b, _ = adapt(pol, _world(pol), 6, seed=3)
    assert dumps(a) == dumps(b)
    steps = sum(s.steps for s in stats)
    updates = a.training["online"]["updates"]
    assert 0 < updates <= steps // pol.decision_ticks + len(stats)  # one per decision at most
    assert a.q != pol.q and all(v * fx.Q_ONE == int(v * fx.Q_ONE) for row in a.q for v in row)  # exact Q8.8
    c, _ = adapt(pol, _world(pol), 6, seed=4)
    assert dumps(c) != dumps(a)


def test_train_fixed_writes_a_policy_evaluate_and_export_accept(tmp_path):
    out, log = tmp_path / "learned.json", tmp_path / "learned.csv"
    r = CliRunner().invoke(main, ["train", "--learner", "fixed", "--episodes", "3", "--seed", "1", "-o", str(out),
                                  "--log", str(log)])
    assert r.exit_code == 0, r.output
    pol = loads(out.read_text())
    assert pol.training["online"]["episodes"] == 3 and log.read_text().startswith("episode,success")
    assert len(log.read_text().splitlines()) == 1 + 3
    r = CliRunner().invoke(main, ["evaluate", "--policy", str(out), "--trials", "2"])
    assert r.exit_code == 0 and "success" in r.output, r.output
    r = CliRunner().invoke(main, ["export", "--target", "c-header", "--policy", str(out), "-o", str(tmp_path / "fw")])
    assert r.exit_code == 0, r.output


@pytest.mark.parametrize("args, message", [
    (["--learner", "fixed", "--variant", "paper"], "leave out --variant"),
    (["--start", str(SHIPPED)], "are for --learner fixed"),
    (["--frozen-table"], "are for --learner fixed"),
    (["--learner", "fixed", "--frozen-table", "--no-trim", "--no-floor"], "nothing to learn"),
    (["--no-floor"], "are for --learner fixed"),
    (["--learner", "fixed", "--start", ""], "--start is empty"),
])
def test_train_fixed_bad_input_is_one_line(tmp_path, args, message):
    out = tmp_path / "x.json"
    r = CliRunner().invoke(main, ["train", "--episodes", "2", "-o", str(out), *args])
    assert r.exit_code != 0 and message in r.output and not out.exists()


def test_the_online_study_runs_and_resumes_byte_identically(tmp_path):
    from helpers import InlineExecutor

    from bvq.experiments.config import load_plan
    from bvq.experiments.experiment import run_experiment

    cfg = tmp_path / "on.toml"
    cfg.write_text('study = "online"\nrobots = 1\nepisodes = [2, 4]\ntrials = 2\n')
    study = load_plan(cfg)
    out = tmp_path / "out"
    run_experiment(study, out, executor=InlineExecutor(), command="test")
    names = ["report.md", "summary.csv", "target.csv", "trials.csv", "fig_online.png"]
    before = {n: (out / n).read_bytes() for n in names}
    rows = before["summary.csv"].decode().splitlines()
    assert len(rows) == 1 + 2 * 4  # nominal + 1 robot, x (BV, frozen, table+trim K=2, K=4)
    assert len(list((out / "policies").iterdir())) == 2
    ex = InlineExecutor()
    run_experiment(study, out, executor=ex, command="test")
    assert ex.submitted == 0
    assert all((out / n).read_bytes() == before[n] for n in names)


def test_the_shipped_online_plan_is_the_issues(tmp_path):
    from bvq.errors import BvqError
    from bvq.experiments.config import load_plan

    s = load_plan(ROOT / "experiments" / "online.toml")
    assert s.robots >= 10 and s.episodes == (25, 100, 400) and s.trials >= 100
    assert s.learners[0] == "trim+floor" and {"trim", "table"} <= set(s.learners)
    bad = tmp_path / "bad.toml"
    bad.write_text('study = "online"\nepisodes = [100, 25]\n')
    with pytest.raises(BvqError, match="increasing list"):
        load_plan(bad)
    bad.write_text('study = "online"\nlearners = ["trim", "gains"]\n')
    with pytest.raises(BvqError, match="must be one of"):
        load_plan(bad)
