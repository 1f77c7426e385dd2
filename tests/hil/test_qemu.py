"""The generated STM32 firmware, built with its own Makefile (`make emu`, -DBVQ_EMULATOR), in
`qemu-system-arm -M stm32vldiscovery -serial pty`: `bvq monitor` reads its USART1 telemetry,
a HIL episode through the pty matches the pure-Python run tick for tick, and the HIL timeout
path turns the motors off.

QEMU models no ADC, RCC or timers on this machine, so the emulator image replaces the ADC
reads by a fixed sweep and skips the PLL start (docs/telemetry.md, "STM32 (Blue Pill)").
Its SysTick follows the host's clock, not a cycle count: the test checks the firmware's own
20 ms time stamps, not the wall-clock rate. The 100 ms motor stop is timed in simavr
(tests/hil/test_simavr.py); QEMU's log has no time stamps, so here only the stop itself is
checked."""

from __future__ import annotations

import re
import time

import pytest
from click.testing import CliRunner
from toolchain import hil_policy, require

from bvq.boards import all_boards
from bvq.cli import main
from bvq.codegen.export import export
from bvq.pipeline import policy as pf
from bvq.pipeline import reference
from bvq.pipeline.quantize import quantize

pytestmark = pytest.mark.toolchain


#: the boards whose firmware runs in QEMU, from the registry
QEMU_BOARDS = [b for b in all_boards() if b.emulator and b.emulator.kind == "qemu"]


@pytest.fixture(scope="module", params=QEMU_BOARDS, ids=lambda b: b.name)
def board(request, tmp_path_factory):
    require("arm-none-eabi-gcc", "make", "qemu-system-arm")
    from bvq.verify.runners import runner_for

    b = request.param
    d = tmp_path_factory.mktemp(f"hilqemu-{b.name}")
    pol = hil_policy()
    pf.save(pol, d / "policy.json")
    export(pol, b.name, d / "fw")
    return {"dir": d, "policy": pol, "elf": runner_for(b).image(b, d / "fw", "bvq_robot"), "board": b,
            "machine": b.emulator.machine}


def test_monitor_reads_500_frames_from_qemu(board, tmp_path):
    from bvq.verify.runners.qemu import QemuBoard
    from bvq.telemetry.csvlog import read_log as read_csv

    with QemuBoard(board["machine"], board["elf"], tmp_path / "qemu.out") as b:
        r = CliRunner().invoke(main, ["monitor", "--port", b.port, "--frames", "500", "--duration", "40",
                                      "--csv", str(tmp_path / "t.csv"), "--no-live"])
    assert r.exit_code == 0, r.output
    print("\n" + r.output)
    line = next(ln for ln in r.output.splitlines() if "frames (" in ln)
    assert "(500 telemetry)" in line and " 0 CRC errors" in line and " 0 dropped" in line, line
    rows = read_csv(tmp_path / "t.csv")
    pipe = board["policy"].pipeline(board["board"].target)
    q8 = quantize(board["policy"].q).q8
    for i in range(len(rows["seq"])):  # the board's decisions are the reference's (12-bit ADC, duty 0..1000)
        d = reference.decide(pipe, q8, int(rows["adc_l"][i]), int(rows["adc_r"][i]), int(rows["bearing"][i]),
                             int(rows["flags"][i]) & 1)
        assert (d.mm_left, d.mm_right, d.state, d.action, d.duty_left, d.duty_right) == (
            rows["mm_l"][i], rows["mm_r"][i], rows["state"][i], rows["action"][i], rows["pwm_l"][i], rows["pwm_r"][i])
    assert len(set(rows["state"])) >= 5  # the emulator's ADC sweep walks through the distance bins
    # the firmware's 50 Hz loop on its own 1 kHz clock: no tick lost (40 ms) or doubled (0), no
    # drift. A frame may read the clock a millisecond or two late when QEMU delivers a SysTick
    # late (host scheduling), so a 21 ms gap is followed by a 19 ms one; the span stays 20 ms a frame.
    t = [int(v) for v in rows["time_ms"]]
    assert all(17 <= b - a <= 23 for a, b in zip(t, t[1:])), sorted({b - a for a, b in zip(t, t[1:])})
    assert abs((t[-1] - t[0]) - 20 * (len(t) - 1)) <= 3
    m = re.search(r"\(([\d.]+)/s\)", line)
    print(f"QEMU: {m.group(1) if m else '?'} frames per wall second (SysTick follows the host clock)")


def test_hil_episode_through_qemu_matches_python(board, tmp_path):
    from bvq.verify.runners.qemu import QemuBoard

    with QemuBoard(board["machine"], board["elf"], tmp_path / "qemu.out") as b:
        r = CliRunner().invoke(main, ["hil", "--port", b.port, "--policy", str(board["dir"] / "policy.json"),
                                      "--target", board["board"].name, "--scenario", "static", "--seed", "3",
                                      "--max-steps", "300"])
    assert r.exit_code == 0, r.output
    print("\n" + r.output)
    assert "identical to the pure-Python run: 300/300 ticks" in r.output


def test_hil_timeout_stops_the_motors_in_qemu(board, tmp_path):
    """QEMU logs every write to the registers it does not model: TIM3's CCR1/CCR2 (PWM) and
    GPIOB's BSRR (direction pins, STBY). After the last HIL decision drove the wheels, the
    host goes quiet; the firmware's timeout must zero both PWMs and pull STBY (PB1) low."""
    from bvq.hil.controller import HilController
    from bvq.verify.runners.qemu import QemuBoard
    from bvq.sim.world import Sensing
    from bvq.telemetry.link import Link

    log = tmp_path / "unimp.log"
    with QemuBoard(board["machine"], board["elf"], tmp_path / "qemu.out", unimp_log=log) as b:
        link = Link(b.port, 115200)
        hil = HilController(link, 1000)
        hil.reset(None)
        s = Sensing(1300, 1300, 0, 0, 0, 0, 0.0, 0.0, False)
        for _ in range(5):
            hil.act(None, s)
        time.sleep(0.5)  # the host goes quiet
        link.close()
    assert hil.steps[-1].decision.duty_left > 0 and hil.steps[-1].decision.duty_right > 0
    writes = re.findall(r"(GPIOB|timer\[3\]): unimplemented device write \(size 4, offset (0x[0-9a-f]+), "
                        r"value (0x[0-9a-f]+)\)", log.read_text(errors="replace"))
    writes = [(dev, int(off, 16), int(v, 16)) for dev, off, v in writes]
    last_drive = max(i for i, (dev, off, v) in enumerate(writes) if dev == "timer[3]" and off in (0x34, 0x38) and v)
    after = writes[last_drive + 1:]  # what came after the last decision's PWM
    assert ("timer[3]", 0x34, 0) in after and ("timer[3]", 0x38, 0) in after, after  # CCR1, CCR2 = 0
    assert ("GPIOB", 0x10, 1 << (1 + 16)) in after, after  # BSRR: reset PB1 (STBY)
    assert not any(dev == "timer[3]" and off in (0x34, 0x38) and v for dev, off, v in after), after


def test_the_adc_scan_and_its_dma_are_set_up_as_documented(board, tmp_path):
    """QEMU 7.2's stm32vldiscovery models neither ADC1 nor DMA1 (both are "unimplemented
    devices": reads 0, writes logged and dropped), so nothing converts there and the emulator
    image reads a fixed sweep. What it can show is the set-up the flashed firmware runs too:
    DMA1 channel 1 from ADC1_DR into bvq_adc, 2 half-words, circular, memory-incrementing, on
    before ADC1 scans IN0 then IN1 (SQR1 L = 1, SQR3, SCAN), 239.5-cycle sampling, then the
    calibration, CONT | DMA and SWSTART in that order (RM0008 11.3, 13.4.3)."""
    from bvq.verify.firmware import symbol
    from bvq.verify.runners.qemu import QemuBoard

    log = tmp_path / "unimp.log"
    with QemuBoard(board["machine"], board["elf"], tmp_path / "qemu.out", unimp_log=log):
        time.sleep(1.0)
    writes = [(dev, int(off, 16), int(v, 16)) for dev, off, v in re.findall(
        r"(ADC1|DMA): unimplemented device write \(size 4, offset (0x[0-9a-f]+), value (0x[0-9a-f]+)\)",
        log.read_text(errors="replace"))]
    buf, size = symbol(board["elf"], "bvq_adc")
    assert size == 4 and buf % 4 == 0
    dma = [w for w in writes if w[0] == "DMA"]
    assert dma == [("DMA", 0x10, 0x4001244C), ("DMA", 0x14, buf), ("DMA", 0x0C, 2),
                   ("DMA", 0x08, (1 << 10) | (1 << 8) | (1 << 7) | (1 << 5) | 1)], dma
    adc = [(off, v) for dev, off, v in writes if dev == "ADC1"]
    assert adc[:5] == [(0x10, 0o77), (0x2C, 1 << 20), (0x34, 1 << 5), (0x04, 1 << 8), (0x08, 0x1E0001)], adc
    # QEMU reads the unmodelled CR2 as 0, so each |= shows only its own bits
    assert [v for off, v in adc[5:] if off == 0x08] == [1 << 2, (1 << 1) | (1 << 8), 1 << 22], adc
    assert writes.index(dma[-1]) < writes.index(("ADC1", 0x08, 1 << 22))  # the DMA is on before the scan starts
