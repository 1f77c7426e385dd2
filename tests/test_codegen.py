"""Code generation: C helpers, identifiers, export folder rules, every pipeline variant compiles."""

import doctest

import pytest

from bvq.codegen import cemit, core, export as ex, mega
from bvq.codegen.core import state_label
from bvq.errors import BvqError
from bvq.pipeline.actions import ACTION_SETS, Reflex
from bvq.pipeline.encoders import ENCODERS
from bvq.verify.random_policy import make as make_random_policy
from toolchain import require

VARIANTS = [(e, a, r) for e in ENCODERS for a in ACTION_SETS for r in (None, Reflex(2.0, 300))]

#: one pipeline per C product of the reflex (bvq.codegen.core.reflex_mul) and proximity
#: width, with the product each target gets; Reflex(2.0, 300) (Mega u8 with a byte-wide
#: proximity, STM32 u32) is in VARIANTS above
REFLEX_PATHS = [
    (("wide-contact", "veer", Reflex(3.0, 600)), "u8", "u32"),  # Mega: 16-bit proximity
    (("paper", "veer", Reflex(0.5, 600)), "u8", "u8"),  # 16-bit proximity on both
    (("paper", "paper", Reflex(0.5, 300)), "u8", "u8"),  # byte proximity on both
    (("wide", "veer", Reflex(4.0, 250)), "u16", "u32"),  # gain > 255 but gain * range fits
    (("paper", "spin-reverse", Reflex(-1.0, 300)), "s32", "s32"),
]


def random_policy(encoder="paper", actions="paper", reflex=None, seed=0):
    """verify's seeded random table, with a float tie in state 0 (the lowest index must win in C too)."""
    p = make_random_policy(encoder, actions, reflex, seed)
    p.q[0] = [1.0] * len(p.q[0])
    return p


def test_cemit_doctests():
    assert doctest.testmod(cemit).failed == 0


def test_core_doctests():
    assert doctest.testmod(core).failed == 0


@pytest.mark.parametrize("bad", ["", "1abc", "a-b", "int", "while", "__x", "_Foo", "é"])
def test_names_must_be_c_identifiers(bad):
    with pytest.raises(BvqError):
        ex.render_files(random_policy(), "c-header", ex.ExportOptions(name=bad))


def test_pins_validated():
    for pins in (mega.MotorPins(pwm_left=22), mega.MotorPins(in1_left=5), mega.MotorPins(stby=54),
                 mega.MotorPins(pwm_right=99)):
        with pytest.raises(BvqError):
            ex.render_files(random_policy(), "arduino-mega", ex.ExportOptions(pins=pins))


@pytest.mark.parametrize("pwm,timer", [((5, 6), "5"), ((44, 45), "4"), ((46, 6), "3"), ((46, 2), "4"),
                                       ((44, 7), "3"), ((11, 12), "5")])
def test_cycle_counter_is_a_timer_no_motor_uses(pwm, timer):
    pins = mega.MotorPins(pwm_left=pwm[0], pwm_right=pwm[1])
    assert mega.cycle_timer(pins) == timer
    ino = ex.render_files(random_policy(), "arduino-mega", ex.ExportOptions(pins=pins))[0]["bvq_robot/bvq_robot.ino"]
    assert f"TCNT{timer}\n" in ino and f"TCCR{timer}B = _BV(CS{timer}0);" in ino
    assert all(f"TCCR{t}A = " not in ino for t in "1345" if t != timer)


def test_cycle_counter_never_takes_a_motor_pin():
    pwm = [p for p, v in mega.PINS.items() if v[2]]
    for left in pwm:
        for right in pwm:
            if left != right:
                t = mega.cycle_timer(mega.MotorPins(pwm_left=left, pwm_right=right))
                assert left not in mega.timer_pins(t) and right not in mega.timer_pins(t)
    assert mega.timer_pins("5") == [44, 45, 46]


def test_export_layouts():
    mega_files, qz = ex.render_files(random_policy(), "arduino-mega")
    assert {"bvq_robot/bvq_robot.ino", "bvq_robot/sketch.yaml", "bvq_robot/bvq_policy.h",
            "bvq_robot/bvq_policy.c"} <= set(mega_files)
    assert "default_fqbn: arduino:avr:mega:cpu=atmega2560" in mega_files["bvq_robot/sketch.yaml"]
    stm = ex.render_files(random_policy(), "stm32f103")[0]
    assert {"Makefile", "README.md", "stm32f103c8.ld", "src/main.c", "src/startup.c", "src/bvq_policy.c"} <= set(stm)
    assert set(ex.render_files(random_policy(), "c-header")[0]) == {"bvq_policy.h", "bvq_policy.c"}
    h = mega_files["bvq_robot/bvq_policy.h"]
    assert qz.rule in h  # the int8 rule is recorded
    c = mega_files["bvq_robot/bvq_policy.c"]
    assert "float" not in c and "double" not in c
    ours = [v for k, v in {**mega_files, **stm}.items() if "bvq_link" not in k and "telemetry" not in k and "port_serial" not in k]
    assert max(len(line) for text in ours for line in text.splitlines()) <= 72  # readable on a phone


def test_export_is_deterministic():
    a = ex.render_files(random_policy(seed=3), "stm32f103")[0]
    b = ex.render_files(random_policy(seed=3), "stm32f103")[0]
    assert a == b


def test_export_refuses_foreign_folder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("precious")
    with pytest.raises(BvqError, match="--force"):
        ex.export(random_policy(), "c-header", out)
    assert (out / "mine.txt").read_text() == "precious"
    ex.export(random_policy(), "c-header", out, force=True)
    assert not (out / "mine.txt").exists() and (out / ex.MARKER).is_file()
    ex.export(random_policy(seed=1), "c-header", out)  # our own folder: no --force needed
    assert sorted(p.name for p in out.iterdir()) == sorted([ex.MARKER, "bvq_policy.c", "bvq_policy.h"])


def test_export_atomic_on_failure(tmp_path, monkeypatch):
    out = tmp_path / "out"
    ex.export(random_policy(), "c-header", out)
    before = (out / "bvq_policy.c").read_text()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(ex.os, "replace", boom)
    with pytest.raises(OSError):
        ex.export(random_policy(seed=5), "c-header", out)
    assert (out / "bvq_policy.c").read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temp folder left behind


def test_state_labels():
    p = random_policy("side-contact").pipeline()
    assert state_label(p, 0) == "c0 s0 d0 b0" and state_label(p, 159) == "c1 s1 d4 b7"


@pytest.mark.toolchain
@pytest.mark.parametrize("cc,flags", [
    ("gcc", []),
    ("avr-gcc", ["-mmcu=atmega2560", "-Os"]),
    ("arm-none-eabi-gcc", ["-mcpu=cortex-m3", "-mthumb", "-Os"]),
])
def test_core_compiles_warning_free_every_variant(tmp_path, cc, flags):
    require(cc)
    import subprocess

    for i, (e, a, r) in enumerate(VARIANTS + [v for v, _, _ in REFLEX_PATHS]):
        for target in ("arduino-mega", "stm32f103"):
            d = tmp_path / f"{i}-{target}"
            files, _ = ex.render_files(random_policy(e, a, r, seed=i), "c-header", ex.ExportOptions(header_target=target))
            d.mkdir()
            for k, v in files.items():
                (d / k).write_text(v)
            cmd = [cc, *flags, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c", str(d / "bvq_policy.c"),
                   "-o", str(d / "x.o")]
            r_ = subprocess.run(cmd, capture_output=True, text=True)
            assert r_.returncode == 0, (e, a, r, target, r_.stderr)


def test_board_export_refuses_a_policy_that_decides_every_few_ticks(tmp_path):
    """The board firmware decides every tick, so a period policy would drive differently there."""
    from click.testing import CliRunner

    from bvq.cli import main
    from bvq.pipeline.policy import save

    p = random_policy()
    p.training = {"decision_ticks": 5}
    save(p, tmp_path / "p.json")
    for target in ("arduino-mega", "stm32f103"):
        r = CliRunner().invoke(main, ["export", "--target", target, "--policy", str(tmp_path / "p.json"),
                                      "-o", str(tmp_path / target)])
        assert r.exit_code == 2 and "decides every 5 ticks" in r.output and len(r.output.strip().splitlines()) == 1
        assert not (tmp_path / target).exists()
    ex.export(p, "c-header", tmp_path / "core")  # the core alone decides per call
    assert (tmp_path / "core" / "bvq_policy.h").is_file()


def test_board_export_refuses_a_policy_trained_at_another_tick(tmp_path):
    """The firmware ticks at TICK_US (rendered from that one constant); a table learned at
    another tick is refused, and the refusal leaves no folder behind."""
    from bvq.pipeline.targets import TICK_HZ, TICK_US

    p = random_policy()
    p.config = {"sim": {"dt_s": 0.01}}
    for target in ("arduino-mega", "stm32f103"):
        with pytest.raises(BvqError, match="trained at a 10 ms control tick but the .* firmware runs at 20 ms"):
            ex.export(p, target, tmp_path / target)
        assert not (tmp_path / target).exists()
    p.config = {"sim": {"dt_s": TICK_US / 1e6}}
    files, _ = ex.render_files(p, "arduino-mega", ex.ExportOptions())
    assert f"#define TICK_US {TICK_US}UL" in files["bvq_robot/bvq_robot.ino"]
    files, _ = ex.render_files(p, "stm32f103", ex.ExportOptions())
    assert f"#define TICK_HZ {TICK_HZ}u" in files["src/board.h"]
