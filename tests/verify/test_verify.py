"""bvq verify: the array shortcut is reference.decide; the C matches it; a planted bug is caught."""

import pytest
from helpers import REFLEX_PATHS, VARIANTS, random_policy
from toolchain import require, require_file

from bvq.boards import BARE_CORE, DEFAULT_BOARD, target_of
from bvq.pipeline.actions import Reflex
from bvq.pipeline.quantize import quantize
from bvq.verify import bitexact, runchecks, vectors
from bvq.verify.expected import Shortcut, random_vectors, self_check
from bvq.verify.runners import host_runner, runner_for

#: sampled sizes; the full ones (every 10-bit input, 10^6 ticks) are test_full_verify_path_paper_policy's
SMALL = bitexact.Sizes(full_grid_10bit=False, random_host=20_000, random_emulated=2_000, self_check=2_000,
                       ticks_host=30_000, ticks_emulated=2_000, atan2_stride=257)
#: one board per distinct pipeline (ADC, PWM), from the registry
PIPELINES = [boards[0].name for _, boards in bitexact.pipeline_groups()]
#: one board per distinct (compiler, emulator), from the registry
EMULATED = [b.name for _, boards in bitexact.pipeline_groups() for b in bitexact.emulated_boards(boards)]
MEGA = target_of(DEFAULT_BOARD)


def test_the_registry_gives_both_adcs_and_four_emulated_mcus():
    assert {target_of(b).adc_bits for b in PIPELINES} == {10, 12}
    assert len(EMULATED) == 4  # atmega2560, atmega328p and attiny85 in simavr, the Cortex-M3 in QEMU


@pytest.mark.parametrize("target", PIPELINES)
@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: f"{v[0]}-{v[1]}-{'reflex' if v[2] else 'plain'}")
def test_shortcut_is_reference_decide(variant, target):
    pol = random_policy(*variant, seed=11)
    sc = Shortcut(pol.pipeline(target_of(target)), quantize(pol.q).q8)
    v = random_vectors(sc.p, 1500, seed=2)
    b = vectors.boundary_vectors(sc.p, sc.mm)
    v += [tuple(x) for x in b[:: max(1, len(b) // 1500)].tolist()]
    assert self_check(sc, v) == 0


def test_boundaries_cover_every_edge():
    p = random_policy(reflex=Reflex(2.0, 300)).pipeline(MEGA)
    sc = Shortcut(p, quantize(random_policy().q).q8)
    codes = set(vectors.boundary_codes(p, sc.mm))
    for c in range(p.target.adc_max):
        for e in (100, 200, 300, 400):
            if (sc.mm[c] >= e) != (sc.mm[c + 1] >= e):
                assert {c, c + 1} <= codes
    assert len(vectors.bearing_edges(p)) == 17


def _need_host():
    require("gcc")


@pytest.mark.toolchain
def test_host_c_matches_on_sampled_domain_all_variants(tmp_path):
    _need_host()
    for i, v in enumerate(VARIANTS):
        pol = random_policy(*v, seed=i)
        for target in PIPELINES:
            sc = Shortcut(pol.pipeline(target_of(target)), quantize(pol.q).q8)
            w = tmp_path / f"{i}-{target}"
            exe = host_runner().program(None, bitexact.render_core(pol, target, w), w)
            row = bitexact.check_host_sampled(sc, exe, w, 5_000, i, cross=False)
            assert row.status == "ok" and row.mismatches == 0 and row.vectors > 5_000, (v, target, row)


@pytest.mark.toolchain
def test_planted_bug_is_caught(tmp_path):
    """Ties to the highest index instead of the lowest: verify must see it."""
    _need_host()
    pol = random_policy(seed=4)
    sc = Shortcut(pol.pipeline(MEGA), quantize(pol.q).q8)
    core = bitexact.render_core(pol, DEFAULT_BOARD, tmp_path)
    c = (core / "bvq_policy.c").read_text()
    assert "if (v > top) {" in c
    (core / "bvq_policy.c").write_text(c.replace("if (v > top) {", "if (v >= top) {"))
    row = bitexact.check_host_sampled(sc, host_runner().program(None, core, tmp_path), tmp_path, 2_000, 0, cross=False)
    assert row.status == "FAIL" and row.mismatches > 0 and "first mismatch" in row.note


@pytest.mark.toolchain
def test_full_verify_path_paper_policy(tmp_path):
    """The real `bvq verify` path: whole 10-bit domain on host gcc, >= 10^6 12-bit vectors and
    10^6 tick sequences, simavr and qemu with >= 10,000 vectors each."""
    require("gcc", "avr-gcc", "arm-none-eabi-gcc", "qemu-system-arm")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    # atan2 on every 64th dx column and all within 300 of the axis, x every dy: the whole int16 x
    # int16 range takes 193 s here (`bvq verify` runs it; docs/firmware.md has the run)
    rows = bitexact.verify(random_policy(seed=9), bitexact.Sizes(atan2_stride=64), tmp_path)
    by = {r.check: r for r in rows}
    assert all(r.status == "ok" and r.mismatches == 0 for r in rows), bitexact.table(rows)
    assert by["host gcc, whole domain"].vectors >= 1024 * 1024 * 8
    assert by["host gcc, boundaries + random"].vectors >= 1_000_000
    seqs = [r for r in rows if r.check == "host gcc, tick sequences"]
    assert len(seqs) == 2 and all(r.vectors >= 1_000_000 for r in seqs)  # both pipelines, 10^6 ticks each
    for mcu in ("atmega2560", "atmega328p"):  # required: decide <= 20 us at 16 MHz
        avr = by[f"avr-gcc -Os, simavr {mcu}"]
        assert avr.vectors >= 10_000 and avr.extra["bvq_decide_cycles_max"] <= 20 * 16
    arm = by["arm-none-eabi-gcc -Os, qemu stm32vldiscovery"]
    assert arm.vectors >= 10_000 and 20 < arm.extra["decide_instructions_mean"] < 400


@pytest.mark.toolchain
def test_variants_on_avr_and_arm(tmp_path):
    require("gcc", "avr-gcc", "arm-none-eabi-gcc", "qemu-system-arm")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    for i, v in enumerate([VARIANTS[-1], VARIANTS[7]]):
        rows = bitexact.verify(random_policy(*v, seed=20 + i), SMALL, tmp_path / str(i))
        assert all(r.status == "ok" for r in rows), bitexact.table(rows)


@pytest.mark.toolchain
def test_open_loop_odometry_is_bit_exact_and_arrives(tmp_path):
    """A robot without encoders: the board integrates its own duties (the labelled fallback)."""
    from dataclasses import replace

    from bvq.robot import DEFAULT

    require("gcc", "avr-gcc", "arm-none-eabi-gcc", "qemu-system-arm")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    robot = replace(DEFAULT, encoders=replace(DEFAULT.encoders, kind="none"))
    rows = bitexact.verify(random_policy("wide-memory", "gate", Reflex(1.8, 600), seed=4), SMALL, tmp_path, robot)
    assert all(r.status == "ok" and r.mismatches == 0 for r in rows), bitexact.table(rows)
    seq = [r for r in rows if "tick sequences" in r.check]
    assert len(seq) >= 4 and all("open-loop odometry" in r.note and " 0 arrived" not in r.note for r in seq), \
        [r.note for r in seq]


def _host_and_avr(pol, tmp_path):
    """Sampled host gcc (every pipeline) and simavr rows (every AVR): the AVR is where int has 16 bits."""
    rows = []
    for target, boards in bitexact.pipeline_groups():
        sc = Shortcut(pol.pipeline(target), quantize(pol.q).q8)
        w = tmp_path / target.name
        core = bitexact.render_core(pol, boards[0].name, w)
        rows.append(bitexact.check_host_sampled(sc, host_runner().program(None, core, w), w, 5_000, 1, cross=False))
        for b in bitexact.emulated_boards(boards):
            if b.core_cc.harness == "avr":  # the AVRs (the ATtiny85 has no hardware multiply)
                r = runner_for(b)
                v = vectors.mixed_vectors(sc.p, sc, 2_000, 1, cross=False)
                rows.append(runchecks.check_decisions(sc, v, r, b, r.program(b, core, w), w, "boundary + 2000 random"))
    return rows


@pytest.mark.toolchain
@pytest.mark.parametrize("variant,mega_mul,stm32_mul", REFLEX_PATHS,
                         ids=[f"{v[0]}-{v[2].gain}-{v[2].range_mm}" for v, _, _ in REFLEX_PATHS])
def test_every_reflex_product_is_bit_exact(tmp_path, variant, mega_mul, stm32_mul):
    require("gcc", "avr-gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    from bvq.codegen.core import reflex_mul

    pol = random_policy(*variant, seed=30)
    assert (reflex_mul(pol.pipeline(MEGA)), reflex_mul(pol.pipeline(target_of("stm32f103")))) == (mega_mul, stm32_mul)
    rows = _host_and_avr(pol, tmp_path)
    assert all(r.status == "ok" and r.mismatches == 0 for r in rows), bitexact.table(rows)
    if variant[1] == "veer" and variant[2] == Reflex(3.0, 600):
        # the reflex pipeline likely to ship: issue 3 requires decide <= 20 us at 16 MHz
        for r in rows:
            if "simavr atmega" in r.check:  # the ATtiny85 has no hardware multiply (docs/firmware.md)
                assert r.extra["bvq_decide_cycles_max"] <= 20 * 16, r.note


@pytest.mark.toolchain
def test_steep_lut_falls_back_to_16_bit_interpolation(tmp_path, monkeypatch):
    """A LUT step over 255 mm cannot use bvq_mm's 8 x 8 product: the export takes the 16-bit
    one, still bit-exact; a LUT too steep even for that, or one that rises, is refused."""
    require("gcc", "avr-gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    from bvq.codegen.export import ExportOptions, render_files
    from bvq.errors import BvqError
    from bvq.pipeline import spec

    real = spec.build_lut
    monkeypatch.setattr(spec, "build_lut", lambda t: tuple(3 * v for v in real(t)))
    pol = random_policy("paper", "veer", Reflex(3.0, 600), seed=31)
    assert max(a - b for a, b in zip(pol.pipeline(MEGA).lut, pol.pipeline(MEGA).lut[1:])) > 255
    files, _ = render_files(pol, BARE_CORE)
    assert "#define BVQ_LUT_STEP8 0" in files["bvq_policy.c"]
    rows = _host_and_avr(pol, tmp_path)
    assert all(r.status == "ok" and r.mismatches == 0 for r in rows), bitexact.table(rows)
    for lut in (lambda t: tuple(300 * v for v in real(t)), lambda t: tuple(reversed(real(t)))):
        monkeypatch.setattr(spec, "build_lut", lut)
        with pytest.raises(BvqError, match="LUT"):
            render_files(pol, BARE_CORE, ExportOptions())


@pytest.mark.toolchain
@pytest.mark.parametrize("reflex", [None, Reflex(3.0, 600)], ids=["no-reflex", "reflex"])
def test_a_decision_period_is_bit_exact_and_a_broken_hold_is_caught(tmp_path, reflex):
    """decision_ticks 5: the C holds the action as pipeline/tick.py does, on host gcc over random
    tick sequences and in simavr; a hold that never counts down is seen."""
    require("gcc", "avr-gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    from bvq.robot import DEFAULT as ROBOT
    from bvq.robot.profile import odo_params
    from bvq.verify import sequences

    pol = random_policy("wide", "veer", reflex, seed=41)
    pol.training = {"decision_ticks": 5}
    rows = [r for r in bitexact.verify(pol, SMALL, tmp_path / "ok") if "sequences" in r.check]
    assert rows and all(r.status == "ok" and r.mismatches == 0 for r in rows), bitexact.table(rows)
    core = bitexact.render_core(pol, DEFAULT_BOARD, tmp_path / "bug", ROBOT)
    c = (core / "bvq_tick.h").read_text()
    assert "s->hold--;" in c
    (core / "bvq_tick.h").write_text(c.replace("s->hold--;", ""))
    sc = Shortcut(pol.pipeline(MEGA), quantize(pol.q).q8)
    ctx = sequences.SeqContext(sc.p, sc.q8, odo_params(ROBOT, 255), (3000, 0), ROBOT.name)
    row = runchecks.check_sequences(ctx, host_runner(), None, host_runner().program(None, core, tmp_path), tmp_path / "bug", 20_000, 0)
    assert row.status == "FAIL" and row.mismatches > 0


@pytest.mark.toolchain
@pytest.mark.parametrize("plant", [None, "0"], ids=["as-exported", "flag-not-passed"])
def test_a_bumper_holds_the_whole_ticks_odometry_bit_exact(tmp_path, plant):
    """The tick hands the bumper's flag (bit 0, read before the odometry steps) to the odometry:
    host gcc's whole tick against pipeline/tick.py, and a tick that passes 0 instead is caught."""
    from dataclasses import replace

    from bvq.robot import DEFAULT
    from bvq.robot.profile import Bumper

    _need_host()
    robot = replace(DEFAULT, bumper=Bumper(fitted=True))
    pol = random_policy("wide-memory", "gate", Reflex(1.8, 600), seed=4)
    ctx = bitexact.seq_context(pol, quantize(pol.q).q8, robot, MEGA)
    assert ctx.odo.held_q8 == 128
    core = bitexact.render_core(pol, DEFAULT_BOARD, tmp_path, robot)
    if plant:
        tick = (core / "bvq_tick.h").read_text()
        assert tick.count("t->flags & BVQ_FLAG_CONTACT") == 2  # open loop and encoders
        (core / "bvq_tick.h").write_text(tick.replace("t->flags & BVQ_FLAG_CONTACT", plant))
    row = runchecks.check_sequences(ctx, host_runner(), None, host_runner().program(None, core, tmp_path), tmp_path,
                                    20_000, 3)
    assert (row.mismatches == 0) == (plant is None), row
