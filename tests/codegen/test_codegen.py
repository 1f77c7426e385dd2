"""Code generation: C helpers, identifiers, export folder rules, every pipeline variant compiles."""

import doctest
import subprocess
from dataclasses import replace

import pytest
from helpers import REFLEX_PATHS, VARIANTS, random_policy
from toolchain import require

from bvq.boards import BARE_CORE, all_boards, get_board, names
from bvq.boards.avr import ArduinoAvrBoard
from bvq.codegen import cemit, core
from bvq.codegen import export as ex
from bvq.codegen.core import state_label
from bvq.errors import BvqError
from bvq.pipeline.targets import TICK_HZ, TICK_US
from bvq.robot import DEFAULT

#: every board with a firmware loop, and every Arduino AVR board (pins, timers), from the registry
TICKING = names(lambda b: b.ticks)
ARDUINO = [b for b in all_boards() if isinstance(b, ArduinoAvrBoard)]
MEGA = get_board("arduino-mega")
#: the portable core: its header, its one translation unit and the stage headers it includes
CORE = {"bvq_policy.h", "bvq_policy.c", "bvq_flash.h", "bvq_lut.h", "bvq_encoders.h", "bvq_actions.h",
        "bvq_trig.h", "bvq_odometry.h", "bvq_tick.h"}

def on(board: str, encoders: str = "quadrature"):
    """The shipped robot on ``board`` with ``encoders``."""
    return replace(DEFAULT, board=replace(DEFAULT.board, name=board), encoders=replace(DEFAULT.encoders, kind=encoders))


def test_cemit_doctests():
    assert doctest.testmod(cemit).failed == 0


def test_core_doctests():
    assert doctest.testmod(core).failed == 0


@pytest.mark.parametrize("bad", ["", "1abc", "a-b", "int", "while", "__x", "_Foo", "é"])
def test_names_must_be_c_identifiers(bad):
    with pytest.raises(BvqError):
        ex.render_files(random_policy(), BARE_CORE, ex.ExportOptions(name=bad))


@pytest.mark.parametrize("board", ARDUINO, ids=lambda b: b.name)
def test_pins_validated(board):
    d = board.default_pins
    analog = next(p for p, why in board.reserved.items() if "Sharp" in why)
    bad = [{"pwm_left": d.in1_left}, {"in1_left": d.pwm_left}, {"stby": analog}, {"pwm_right": 99},
           {"in2_right": d.in1_right}, {"brake": 3}, {"stby": -2}]
    for pins in bad:
        with pytest.raises(BvqError, match=board.name):
            ex.render_files(random_policy(), board.name, ex.ExportOptions(robot=on(board.name), pins=pins))


@pytest.mark.parametrize("pwm,timer", [((5, 6), "5"), ((44, 45), "4"), ((46, 6), "3"), ((46, 2), "4"),
                                       ((44, 7), "3"), ((11, 12), "5")])
def test_cycle_counter_is_a_timer_no_motor_uses(pwm, timer):
    """(Without encoders: D2 and D3 are the encoders' by default.)"""
    opts = ex.ExportOptions(robot=on(MEGA.name, "none"), pins={"pwm_left": pwm[0], "pwm_right": pwm[1]})
    assert MEGA.cycle_timer(MEGA.motor_pins(opts.board_options(MEGA))) == timer
    ino = ex.render_files(random_policy(), MEGA.name, opts)[0]["bvq_robot/bvq_robot.ino"]
    assert f"TCNT{timer}\n" in ino and f"TCCR{timer}B = _BV(CS{timer}0);" in ino
    assert all(f"TCCR{t}A = " not in ino for t in "1345" if t != timer)


@pytest.mark.parametrize("board", ARDUINO, ids=lambda b: b.name)
def test_cycle_counter_never_takes_a_motor_pin(board):
    pwm = board.pwm_pins()
    ok = 0
    for left in pwm:
        for right in pwm:
            if left != right:
                pins = board.default_pins.__class__(**{**board.default_pins.all(), "pwm_left": left, "pwm_right": right,
                                                       "stby": -1})
                try:
                    t = board.cycle_timer(pins)
                except BvqError as e:  # the Uno's one 16-bit timer drives 9 and 10
                    assert {left, right} & set(board.timer_pins(board.cycle_timers[0])) and "timer" in str(e)
                    continue
                assert left not in board.timer_pins(t) and right not in board.timer_pins(t)
                ok += 1
    assert ok > 0
    assert MEGA.timer_pins("5") == [44, 45, 46]


@pytest.mark.parametrize("board", TICKING)
def test_export_layouts(board):
    files, qz = ex.render_files(random_policy(), board)
    b = get_board(board)
    core = b.core_dir("bvq_robot")
    assert {core + f for f in CORE | {"bvq_hooks.c"}} <= set(files)
    assert set(b.board_files("bvq_robot", True)) <= set(files)
    assert qz.rule in files[core + "bvq_policy.h"]  # the int8 rule is recorded
    c = files[core + "bvq_policy.c"]
    assert "float" not in c and "double" not in c
    ours = [v for k, v in files.items() if "bvq_link" not in k and "telemetry" not in k and "port_serial" not in k]
    assert max(len(line) for text in ours for line in text.splitlines()) <= 72  # readable on a phone
    if isinstance(b, ArduinoAvrBoard):
        assert f"    fqbn: {b.build.fqbn}\n" in files["bvq_robot/sketch.yaml"]  # the default profile's board
        assert b.title in files["bvq_robot/bvq_robot.ino"]
    assert set(ex.render_files(random_policy(), BARE_CORE)[0]) == CORE


@pytest.mark.parametrize("board", TICKING)
def test_export_is_deterministic(board):
    a = ex.render_files(random_policy(seed=3), board)[0]
    b = ex.render_files(random_policy(seed=3), board)[0]
    assert a == b


def test_export_refuses_foreign_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("precious")
    with pytest.raises(BvqError, match="--force"):
        ex.export(random_policy(), BARE_CORE, out)
    assert (out / "mine.txt").read_text() == "precious"
    ex.export(random_policy(), BARE_CORE, out, force=True)
    assert not (out / "mine.txt").exists() and (out / ex.MARKER).is_file()
    ex.export(random_policy(seed=1), BARE_CORE, out)  # our own folder: no --force needed
    assert sorted(p.name for p in out.iterdir()) == sorted([ex.MARKER, *CORE])


def test_export_atomic_on_failure(tmp_path, monkeypatch):
    out = tmp_path / "out"
    ex.export(random_policy(), BARE_CORE, out)
    before = (out / "bvq_policy.c").read_text()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(ex.os, "replace", boom)
    with pytest.raises(OSError):
        ex.export(random_policy(seed=5), BARE_CORE, out)
    assert (out / "bvq_policy.c").read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temp folder left behind


def test_state_labels():
    p = random_policy("side-contact").pipeline(MEGA.target)
    assert state_label(p, 0) == "c0 s0 d0 b0" and state_label(p, 159) == "c1 s1 d4 b7"


#: one board per distinct ADC/PWM (the Uno and Nano decide as the Mega does)
PIPELINE_BOARDS = sorted({(b.target.adc_bits, b.target.vref_mv, b.target.pwm_max): b.name
                          for b in all_boards() if b.target}.values())
#: the host and every distinct cross compiler the registry's boards use
COMPILERS = [("gcc", ())] + sorted({(b.core_cc.cc, b.core_cc.flags) for b in all_boards() if b.core_cc})


@pytest.mark.toolchain
@pytest.mark.parametrize("cc,flags", COMPILERS, ids=lambda x: x if isinstance(x, str) else " ".join(x))
def test_core_compiles_warning_free_every_variant(tmp_path, cc, flags):
    require(cc)
    for i, (e, a, r) in enumerate(VARIANTS + [v for v, _, _ in REFLEX_PATHS]):
        for target in PIPELINE_BOARDS:
            d = tmp_path / f"{i}-{target}"
            files, _ = ex.render_files(random_policy(e, a, r, seed=i), BARE_CORE, ex.ExportOptions(header_target=target))
            d.mkdir()
            for k, v in files.items():
                (d / k).write_text(v)
            cmd = [cc, *flags, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c", str(d / "bvq_policy.c"),
                   "-o", str(d / "x.o")]
            r_ = subprocess.run(cmd, capture_output=True, text=True)
            assert r_.returncode == 0, (e, a, r, target, r_.stderr)


def test_a_policy_that_decides_every_few_ticks_exports_its_hold(tmp_path):
    """The board holds a decision for decision_ticks ticks (pipeline/tick.py): the period is
    printed and the hold state exists only when the period is above 1."""
    p = random_policy()
    p.training = {"decision_ticks": 5}
    for target in TICKING:
        text = "".join(ex.render_files(p, target, ex.ExportOptions())[0].values())
        assert "#define BVQ_DECIDE_TICKS 5" in text and "uint8_t hold;" in text, target
    p.training = {"decision_ticks": 1}
    text = "".join(ex.render_files(p, TICKING[0], ex.ExportOptions())[0].values())
    assert "BVQ_DECIDE_TICKS" not in text and "s->hold" not in text and "uint8_t hold;" not in text


def test_board_export_refuses_a_policy_trained_at_another_tick(tmp_path):
    """The firmware ticks at TICK_US (rendered from that one constant); a table learned at
    another tick is refused, and the refusal leaves no folder behind."""
    p = random_policy()
    p.config = {"sim": {"dt_s": 0.01}}
    for target in TICKING:
        with pytest.raises(BvqError, match="trained at a 10 ms control tick but the .* firmware runs at 20 ms"):
            ex.export(p, target, tmp_path / target)
        assert not (tmp_path / target).exists()
    p.config = {"sim": {"dt_s": TICK_US / 1e6}}
    for target in TICKING:  # each board's loop is rendered from the one constant
        text = "".join(ex.render_files(p, target, ex.ExportOptions())[0].values())
        assert f"#define TICK_US {TICK_US}UL" in text or f"#define TICK_HZ {TICK_HZ}u" in text, target
