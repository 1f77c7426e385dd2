"""The Q-learning trainer: schedule, monitors, variants' footprint, determinism, learning."""

from __future__ import annotations

import random

import pytest
from click.testing import CliRunner

from bvq.cli import main
from bvq.controllers.qbv import QBV
from bvq.errors import BvqError
from bvq.learn import layouts, trainlog
from bvq.learn.monitor import Plateau, Stability
from bvq.learn.qlearn import LOG_FIELDS, TrainConfig
from bvq.learn.variants import DEFAULT_VARIANT, MAX_TABLE_BYTES, VARIANTS, get_variant


def test_epsilon_is_linear_from_one_to_point_one():
    c = TrainConfig(episodes=5000)
    assert c.epsilon(0) == 1.0
    assert c.epsilon(4999) == pytest.approx(0.1)
    assert c.epsilon(2499) == pytest.approx(1.0 - 0.9 * 2499 / 4999)
    assert TrainConfig(episodes=1).epsilon(0) == 0.1


def test_bad_train_config():
    for kw in ({"episodes": 0}, {"alpha": 0.0}, {"gamma": 1.0}, {"layouts": "few"}, {"decision_ticks": 0}):
        with pytest.raises(BvqError):
            TrainConfig(**kw)


def test_plateau_found_after_the_rise_and_not_during_it():
    rng = random.Random(1)
    p = Plateau(200)
    rewards = [min(e, 1000) * 0.05 + rng.gauss(0, 1) for e in range(2000)]  # rises to episode 1000
    hit = [e for e, r in enumerate(rewards) if p.add(r)]
    assert len(hit) == 1 and 1000 <= hit[0] <= 1400 and p.episode == hit[0]


def test_plateau_on_pure_noise_is_at_the_first_full_comparison():
    rng = random.Random(2)
    p = Plateau(50)
    for _ in range(100):
        p.add(rng.gauss(0, 1))
    assert p.episode == 99


def test_stability_counts_visited_states_unchanged_over_the_window():
    st = Stability(3, window=2)
    q = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    assert st.update(0, q, [True, True, False]) == 0.0  # before a full window
    q[1][1] = 1.0  # state 1 changes its greedy action at episode 1
    assert st.update(1, q, [False, True, False]) == 0.0
    assert st.update(2, q, [False, False, False]) == pytest.approx(50.0)  # state 0 stable, 1 changed at 1
    assert st.update(3, q, [False, False, False]) == pytest.approx(100.0)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_every_variant_fits_int8_under_1kb(name):
    v = get_variant(name)
    assert v.table_bytes() <= MAX_TABLE_BYTES
    p = v.pipeline()
    ctl = QBV(p, [[0.0] * p.n_actions for _ in range(p.n_states)], quantized=True)
    assert ctl.memory_bytes() < 1024
    assert v.doc


def test_default_variant_exists():
    assert DEFAULT_VARIANT in VARIANTS


def test_layout_ranges_are_disjoint():
    assert layouts.train_layout(12345) < layouts.EVAL_BASE
    assert layouts.eval_layout(0, 0) >= layouts.EVAL_BASE
    assert layouts.eval_layout(3, 99) == layouts.EVAL_BASE + 3 * layouts.EVAL_STRIDE + 99
    with pytest.raises(BvqError):
        layouts.eval_layout(0, layouts.EVAL_STRIDE)


def test_csv_has_every_field():
    text = trainlog.to_csv([(0, -1.5, 2, 3.25, 100, 0, 1.0, 0.0, -0.5, 0.01, 0, 7)])
    head, row = text.splitlines()
    assert head.split(",") == list(LOG_FIELDS)
    assert row == "0,-1.5,2,3.25,100,0,1.0,0.0,-0.5,0.01,0,7"


@pytest.mark.parametrize("variant", ["paper", "many-layouts"])
def test_same_command_twice_writes_identical_bytes(tmp_path, variant):
    runner = CliRunner()
    outs = []
    for k in range(2):
        d = tmp_path / str(k)
        d.mkdir()
        res = runner.invoke(main, ["train", "--episodes", "6", "--seed", "3", "--variant", variant,
                                   "-o", str(d / "p.json"), "--log", str(d / "t.csv"), "--no-plot"])
        assert res.exit_code == 0, res.output + res.stderr
        outs.append(((d / "p.json").read_bytes(), (d / "t.csv").read_bytes()))
    assert outs[0] == outs[1]
    assert b"wall" not in outs[0][0] and b"time_s" not in outs[0][0].split(b'"training"')[1]


def test_train_writes_policy_log_and_default_png(tmp_path):
    res = CliRunner().invoke(main, ["train", "--episodes", "3", "--seed", "1", "-o", str(tmp_path / "pol.json"),
                                    "--variant", DEFAULT_VARIANT, "--log", str(tmp_path / "t.csv")])
    assert res.exit_code == 0, res.output + res.stderr
    png = tmp_path / "pol.curves.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from bvq.pipeline import policy as pf

    p = pf.load(tmp_path / "pol.json")
    assert p.variant == DEFAULT_VARIANT and p.training["seed"] == 1 and p.training["episodes"] == 3
    assert len((tmp_path / "t.csv").read_text().splitlines()) == 4


def test_training_log_csv_round_trips():
    from bvq.learn import trainlog

    rows = [(0, -230.0, 6, 6.648944, 2000, 0, 1.0, 0.0, -0.081473, 1e-05, 0, 7), (1, 10.5, 0, 2.0, 99, 1, 0.5, 2.5, 0.1, 0.0, 1, 8)]
    text = trainlog.to_csv(rows)
    assert trainlog.from_csv(text) == rows
    with pytest.raises(ValueError):
        trainlog.from_csv("episode,reward\n1,2\n")


def test_log_rows_are_named_records():
    from bvq.learn.qlearn import EpisodeLog

    text = trainlog.to_csv([(0, -230.0, 6, 6.648944, 2000, 0, 1.0, 0.0, -0.081473, 1e-05, 0, 7)])
    (row,) = trainlog.from_csv(text)
    assert isinstance(row, EpisodeLog) and EpisodeLog._fields == LOG_FIELDS
    assert (row.collisions, row.steps, row.layout_seed, row.q_delta) == (6, 2000, 7, 1e-05)
    with pytest.raises(ValueError, match="line 2 has 11 fields"):
        trainlog.from_csv(text.rsplit(",", 1)[0] + "\n")
    with pytest.raises(ValueError):
        trainlog.from_csv(text.replace(",2000,", ",2000.5,"))  # a tick count is a whole number
