"""The board's learner in C (bvq_learn.c, rendered by bvq.codegen.learn) against
bvq/pipeline/learner.py: bit-exact on host gcc, in simavr and in QEMU; a planted bug is caught;
`bvq verify --online-learning` exits by what it found."""

import numpy as np
import pytest
from click.testing import CliRunner
from toolchain import require, require_file

from bvq.boards import all_boards, get_board
from bvq.cli import main
from bvq.codegen import learn
from bvq.errors import BvqError
from bvq.pipeline import learner as fx
from bvq.verify import bitexact, learncases, learncheck, tools
from bvq.verify.rows import Row
from bvq.verify.runners import host_runner

#: ~10^5 updates on the host, ~10^3 in each emulator (the CLI runs 10^6 and 10^4)
HOST = learncheck.LearnSizes(updates_host=100_000, decides_host=20_000, rewards_host=20_000, isqrt_host=100_000)
EMU = learncheck.LearnSizes(updates_emulated=1_000, decides_emulated=500, rewards_emulated=500, isqrt_emulated=1_000,
                            square_stride_emulated=256)


def test_renders_every_parameter_and_refuses_what_c_cannot_hold():
    files = learn.render_learn(fx.params(80, 2, init_k=3))
    h, c = files["bvq_learn.h"], files["bvq_learn.c"]
    for name, v in [("N_STATES", "80u"), ("ALPHA_SHIFT", "4"), ("GAMMA_Q15", "32440"), ("EPS_Q16", "3277u"),
                    ("R_STEP", "(-26)"), ("R_CONTACT", "(-5120)"), ("PROG_K", "131"), ("INIT_K", "3")]:
        assert f"#define BVQ_LEARN_{name} {v}" in h
    assert "/* td_value()" in c and "/* Learning.decide() */" in c
    assert max(len(line) for text in files.values() for line in text.splitlines()) <= 60  # phone-width
    assert "(x >> 16) <" not in learn.render_learn(fx.params(4, 2, epsilon=0))["bvq_learn.c"]
    for bad, what in [(dict(n_actions=0), "n_actions"), (dict(alpha_shift=16), "alpha_shift"),
                      (dict(n_states=300, n_actions=200), "table entries")]:
        with pytest.raises(BvqError, match=what) as e:
            learn.render_learn(fx.LearnParams(**{**vars(fx.params(4, 2)), **bad}))
        assert "\n" not in str(e.value)


def test_the_inputs_reach_the_edges():
    y = np.array([0, 1, 0xFFFFFFFF, 0x2545F491, 12345], dtype=np.uint64)
    assert [fx.xorshift32(int(x)) for x in learncases.unxorshift(y)] == y.tolist()
    sets = learncases.variants()
    assert sorted(p.alpha_shift for p in sets) == list(range(16))
    assert {0, 65535} <= {p.eps_q16 for p in sets} and {0, 32767} <= {p.gamma_q15 for p in sets}
    p = sets[5]
    part = learncases.update_part(p, 4000, np.random.default_rng(0))
    assert np.isin(part.want["q"], (fx.Q_MIN, fx.Q_MAX)).sum() > 400  # saturation
    assert np.abs(part.sent["r"]).max() == learncases.R_MAX
    v = learncases.isqrt_part(0, 1, np.random.default_rng(0)).sent["v"]
    assert {0, 1, 2**32 - 1, 65535**2, 65535**2 - 1, 65535**2 + 1} <= set(v.tolist())


@pytest.mark.toolchain
def test_host_gcc_is_bit_exact(tmp_path):
    require("gcc")
    rows = learncheck.verify_learner(None, HOST, tmp_path, boards=[])
    assert [r.mismatches for r in rows] == [0, 0, 0, 0] and all(r.status == "ok" for r in rows), rows
    by = {r.check.split("learner ")[1]: r for r in rows}
    assert by["update + choose"].vectors >= 100_000 and by["isqrt"].vectors >= 196_608 + 100_000
    assert by["decide sequences"].vectors >= 20_000


@pytest.mark.toolchain
@pytest.mark.parametrize("mutant", [("+ BVQ_LEARN_HALF)", "- BVQ_LEARN_HALF)"),  # rounding flipped
                                    ("if (row[i] > best)", "if (row[i] >= best)")],  # ties to the highest
                         ids=["rounding", "ties"])
def test_a_planted_bug_is_caught(tmp_path, mutant):
    require("gcc")
    old, new = mutant

    def planted(p):
        files = learn.render_learn(p)
        assert old in files["bvq_learn.c"]
        return {**files, "bvq_learn.c": files["bvq_learn.c"].replace(old, new)}

    sets = learncases.variants()[2:5]  # alpha_shift 2..4: the rounding has a half
    sizes = learncheck.LearnSizes(updates_host=3_000, decides_host=600, rewards_host=100, isqrt_host=100)
    rows = learncheck.run_platform("host gcc", "any", learncheck.platform_run(host_runner(), None, tmp_path), sets, None, sizes, True, tmp_path, planted)
    upd = rows[0]
    assert upd.status == "FAIL" and upd.mismatches > 0 and "first mismatch" in upd.note, upd


def _emulated(tmp_path, board):
    rows = learncheck.verify_learner(None, EMU, tmp_path, host=False, boards=[get_board(board)])
    assert all(r.status == "ok" and r.mismatches == 0 for r in rows), rows
    assert len(rows) == 4 and rows[0].vectors >= 1_000
    return rows


@pytest.mark.toolchain
def test_simavr_atmega2560_is_bit_exact(tmp_path):
    require("gcc", "avr-gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    rows = _emulated(tmp_path, "arduino-mega")
    assert "cycles" in rows[0].note


def test_the_learner_is_emulated_on_each_board_that_learns_and_no_other():
    """The ATtiny85 cannot learn online (no store, 512 B of RAM): `bvq verify --online-learning`
    ran the learner's harness on it and crashed there, until the boards were those with a store."""
    boards = learncheck.emulated_boards()
    assert boards and all(b.nv is not None for b in boards), [b.name for b in boards]
    learners = {(b.core_cc.cc, b.mcu.name) for b in all_boards() if b.nv is not None and b.emulator is not None}
    assert {(b.core_cc.cc, b.mcu.name) for b in boards} == learners


@pytest.mark.toolchain
def test_qemu_cortex_m3_is_bit_exact(tmp_path):
    require("arm-none-eabi-gcc", "qemu-system-arm")
    _emulated(tmp_path, "stm32f103")


def _cli(monkeypatch, rows, ci, *args):
    monkeypatch.setattr(learncheck, "verify_learner", lambda *a, **k: rows)
    monkeypatch.setattr(bitexact, "verify_online_ticks", lambda *a, **k: [])  # tests/codegen/test_online_firmware.py
    if ci:
        monkeypatch.setenv("CI", "true")
    else:
        monkeypatch.delenv("CI", raising=False)
    return CliRunner().invoke(main, ["verify", "--online-learning", *args])


@pytest.mark.parametrize("status,ci,args,code", [("ok", False, [], 0), ("FAIL", False, [], 1),
                                                 ("skipped", False, [], 0), ("skipped", True, [], 1),
                                                 ("skipped", False, ["--strict"], 1)])
def test_cli_exit_code(monkeypatch, status, ci, args, code):
    row = Row("host gcc, learner update + choose", "any", 10, 3 if status == "FAIL" else 0, status, "not installed: gcc")
    r = _cli(monkeypatch, [row], ci, *args)
    assert r.exit_code == code, r.output
    assert "host gcc, learner update + choose" in r.output and "not installed: gcc" in r.output


def test_cli_missing_tools_skip_with_the_reason(monkeypatch):
    """The real path with no toolchain at all: every platform skipped, by name, no build tried."""
    monkeypatch.setattr(tools, "missing", lambda *t: [x for x in t if x != "libsimavr"] or ["libsimavr-dev"])
    monkeypatch.delenv("CI", raising=False)
    r = CliRunner().invoke(main, ["verify", "--online-learning", "--quick"])
    assert r.exit_code == 0, r.output
    assert "not installed: gcc" in r.output and "not installed: arm-none-eabi-gcc, qemu-system-arm" in r.output
    monkeypatch.setenv("CI", "true")
    assert CliRunner().invoke(main, ["verify", "--online-learning", "--quick"]).exit_code == 1


@pytest.mark.toolchain
def test_cli_runs_the_checks_and_exits_1_on_a_planted_bug(monkeypatch, tmp_path):
    """`bvq verify --online-learning --quick` for real on the host (10^5 updates): 0, then 1 with
    the update's rounding flipped."""
    require("gcc")
    monkeypatch.setattr(learncheck, "emulated_boards", lambda: [])
    monkeypatch.setattr(bitexact, "verify_online_ticks", lambda *a, **k: [])  # tests/codegen/test_online_firmware.py
    monkeypatch.delenv("CI", raising=False)

    def counts(out):
        line = next(ln for ln in out.splitlines() if ln.startswith("host gcc, learner update + choose"))
        return [int(x.replace(",", "")) for x in line.split()[-3:-1]]

    ok = CliRunner().invoke(main, ["verify", "--online-learning", "--quick", "--keep", str(tmp_path / "ok")])
    assert ok.exit_code == 0 and counts(ok.output)[0] >= 100_000 and counts(ok.output)[1] == 0, ok.output
    real = learn.render_learn

    def planted(p):
        files = real(p)
        return {**files, "bvq_learn.c": files["bvq_learn.c"].replace("+ BVQ_LEARN_HALF)", "- BVQ_LEARN_HALF)")}

    monkeypatch.setattr(learn, "render_learn", planted)
    bad = CliRunner().invoke(main, ["verify", "--online-learning", "--quick"])
    assert bad.exit_code == 1 and counts(bad.output)[1] > 0 and "FAIL" in bad.output, bad.output
