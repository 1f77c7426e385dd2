"""The boot's verdict on the saved table (issue 23 item 7): the online-learning firmware boots from
stores prepared from docs/online.md's slot layout (bvq.verify.persistboot) -- a good slot, a table
byte or the CRC flipped, another policy's, format's or size's slot, a voided commit, both slots
bad, two generations -- on the Mega and the Uno in simavr (the EEPROM image loaded by the pty
harness) and on the Blue Pill in QEMU (the two flash pages preloaded at 0x0800F800). Everything is
read back over the serial link: LEARN_STATUS's boot source as the board reports it unasked after
boot, the live table by TABLE_REQ (equal to the tick twin's from the table the docs say was loaded,
after as many updates), and, on the AVRs, the EEPROM after a LEARN save: the save went to the slot
with the sequence number the docs say, and nothing else changed. Bugs planted in the boot (no CRC
check, the policy id ignored, the older slot preferred) are caught."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from toolchain import require, require_file

from bvq.boards import get_board
from bvq.codegen import render
from bvq.codegen.export import ExportOptions, export, policy_sha
from bvq.codegen.online import OnlineOptions
from bvq.hil.pull import Puller
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.telemetry.fields import LEARN_PAUSE, LEARN_SAVE, LEARN_STATUS, LEARN_STATUS_OP
from bvq.telemetry.link import Link
from bvq.verify import firmware, persistboot, tools
from bvq.verify.runners import runner_for
from bvq.verify.runners.qemu import QemuBoard
from bvq.verify.runners.simavr import SimavrBoard
from bvq.verify.sketch import SIMAVR_AVCC_MV

POLICY = pf.load(resolve_policy(None))
PID = int(policy_sha(POLICY)[:8], 16)
N_Q = len(POLICY.q) * len(POLICY.q[0])
ROBOT = ExportOptions().robot
CASES = persistboot.cases(PID, N_Q)
IDS = [c.name for c in CASES]
BY_NAME = {c.name: c for c in CASES}
MV = (920, 450)  #: the Sharp voltages on the AVRs' ADC0/ADC1
AVR_CODES = tuple(min(1023, v * 1023 // SIMAVR_AVCC_MV) for v in MV)


def qemu_sweep(n: int) -> tuple[int, int]:
    """The Blue Pill emulator image's ADC codes on tick n (stm32/main_adc.c.j2: QEMU has no ADC)."""
    return (n * 29 + 300) & 0xFFF, (n * 53 + 1000) & 0xFFF


def build(board, work: Path) -> Path:
    """The board's online-learning firmware (the shipped policy), for its emulator."""
    export(POLICY, board.name, work / "fw", ExportOptions(online=OnlineOptions()), force=True)
    return (runner_for(board).image(board, work / "fw", "bvq_robot")
            or firmware.build(board, work / "fw", "bvq_robot", work / "build"))


def need_avr():
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")


@pytest.fixture(scope="module")
def avr(tmp_path_factory):
    """name -> (board, ELF), built once; and the pty harness."""
    need_avr()
    d = tmp_path_factory.mktemp("persist_avr")
    out = {"harness": tools.build_simavr_pty(d / "simavr_pty")}
    for name in ("arduino-mega", "arduino-uno"):
        board = get_board(name)
        out[name] = (board, build(board, d / name))
    return out


@pytest.fixture(scope="module")
def bluepill(tmp_path_factory):
    require("arm-none-eabi-gcc", "make", "qemu-system-arm")
    board = get_board("stm32f103")
    return board, build(board, tmp_path_factory.mktemp("persist_bp"))


def boot_report(pl: Puller, seconds: float = 4.0) -> dict:
    """The LEARN_STATUS the board sends unasked (of_op 0xFF) half a second after its HELLO."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for p in pl.decoder.feed(pl.link.read()):
            if p.message is LEARN_STATUS and p.values["of_op"] == 0xFF:
                return p.values
    raise AssertionError("no unasked LEARN_STATUS after boot")


def read_back(pl: Puller, save: bool) -> dict:
    """What the board says after boot: its unasked status, then (paused) its table; with ``save``,
    a LEARN save of that table, waited for."""
    seen = {"report": boot_report(pl)}
    pl.command(LEARN_PAUSE)
    seen["table"], seen["updates"] = pl.table(N_Q)
    if save:
        pl.command(LEARN_SAVE)
        end = time.monotonic() + 15
        while (st := pl.command(LEARN_STATUS_OP))["saves"] < 1 or st["flags"] & 2:
            assert time.monotonic() < end, "the LEARN save did not complete"
            time.sleep(0.2)
    return seen


def run_avr(avr, name: str, case, work: Path) -> dict:
    """Boot ``name`` in simavr from the case's EEPROM image: what it says, and the EEPROM after its save."""
    board, elf = avr[name]
    store = persistboot.Store.of(board, N_Q)
    img, dump = work / "eeprom.bin", work / "eeprom_after.bin"
    img.write_bytes(store.image(case.slots))
    with SimavrBoard(avr["harness"], board.emulator.mcu, elf, work / "marks.txt", mv=MV, realtime=True,
                     eeprom_in=img, eeprom_out=dump) as b:
        link = Link(b.port, 115200)
        try:
            seen = read_back(Puller(link), save=True)
        finally:
            link.close()
    seen["after"] = dump.read_bytes()
    seen["want_after"] = persistboot.after_save(case, store, PID, seen["table"])
    return seen


def wrong(board, case, seen: dict, codes) -> list[str]:
    """How the board's answers differ from what docs/online.md says for ``case``."""
    bad, rep = [], seen["report"]
    if (rep["boot"], rep["saves"], rep["policy"], rep["n_q"]) != (case.boot, 0, PID, N_Q):
        bad.append(f"boot {rep['boot']} (saves {rep['saves']}), the docs say {case.boot}")
    want = persistboot.twin_table(POLICY, board, ROBOT, case.table, seen["updates"], codes)
    if seen["table"] != want:
        n = sum(x != y for x, y in zip(seen["table"], want))
        bad.append(f"the live table differs from the twin's of the {'flash' if case.table is None else 'slot'} "
                   f"table in {n} entries after {seen['updates']} updates")
    if "after" in seen and seen["after"] != seen["want_after"]:
        at = [i for i, (x, y) in enumerate(zip(seen["after"], seen["want_after"])) if x != y]
        bad.append(f"after the save the EEPROM differs from slot {case.next_slot} seq {case.next_seq} "
                   f"rewritten at {len(at)} bytes, first {at[0]}")
    return bad


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_each_cases_outcome_is_the_formats(case):
    """The hand-written outcomes agree with the format's own decoder (powerloss.expected_boot) on
    both store layouts, and the images are what they claim (a slot's CRC right unless flipped)."""
    for board in (get_board("arduino-uno"), get_board("stm32f103")):
        store = persistboot.Store.of(board, N_Q)
        assert persistboot.format_says(case, store, PID, N_Q) == (case.boot, case.table)
        img = store.image(case.slots)
        assert len(img) == board.nv.size and img[2 * store.stride:] == b"\xff" * (board.nv.size - 2 * store.stride)


@pytest.mark.toolchain
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_the_mega_boots_each_eeprom_as_documented(avr, case, tmp_path):
    seen = run_avr(avr, "arduino-mega", case, tmp_path)
    assert not wrong(avr["arduino-mega"][0], case, seen, lambda n: AVR_CODES)


UNO_CASES = ("a good slot 1 alone", "a table byte flipped", "the CRC flipped", "another policy's id",
             "both bad: corrupt and another's", "two generations across seq's wrap")


@pytest.mark.toolchain
@pytest.mark.parametrize("name", UNO_CASES)
def test_the_uno_boots_each_eeprom_as_documented(avr, name, tmp_path):
    """The same C on the ATmega328P's 1 KB EEPROM: slot 1 at 334 there too, and the six the issue names."""
    case = BY_NAME[name]
    seen = run_avr(avr, "arduino-uno", case, tmp_path)
    assert not wrong(avr["arduino-uno"][0], case, seen, lambda n: AVR_CODES)


@pytest.mark.toolchain
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_the_blue_pill_boots_each_flash_image_as_documented(bluepill, case, tmp_path):
    """QEMU models no flash controller, so its emulator image writes nothing and a save cannot be
    seen; its pages read as QEMU loaded them, so the boot's verdict and the table it loads can."""
    board, elf = bluepill
    img = tmp_path / "pages.bin"
    img.write_bytes(persistboot.Store.of(board, N_Q).image(case.slots))
    with QemuBoard(board.emulator.machine, elf, tmp_path / "qemu.out", preload=(img, board.nv.addr)) as q:
        link = Link(q.port, 115200)
        try:
            seen = read_back(Puller(link), save=False)
        finally:
            link.close()
    assert not wrong(board, case, seen, qemu_sweep)


PLANTS = {  # the boot's check, removed: the case that must then fail, and how
    "no CRC check": ("return BVQ_BOOT_CORRUPT;", ";", "a table byte flipped", "boot 1 (saves 0), the docs say 3"),
    "the policy id ignored": ("!= BVQ_POLICY_ID", "!= bvq_nv_rd32((uint16_t)(a + 4))", "another policy's id",
                              "boot 1 (saves 0), the docs say 2"),
    "the older slot preferred": ("(int16_t)(seq[1] - seq[0]) > 0", "(int16_t)(seq[1] - seq[0]) < 0",
                                 "two generations, slot 1 newer", "the live table differs"),
}


@pytest.mark.toolchain
@pytest.mark.parametrize("plant", PLANTS)
def test_a_planted_boot_bug_is_caught(plant, tmp_path, monkeypatch):
    need_avr()
    old, new, name, how = PLANTS[plant]
    real = render.render

    def planted(template, ctx):
        text = real(template, ctx)
        if template == "bvq_persist.c.j2":
            assert old in text
            text = text.replace(old, new)
        return text

    monkeypatch.setattr(render, "render", planted)
    board = get_board("arduino-mega")
    avr = {"harness": tools.build_simavr_pty(tmp_path / "simavr_pty"), board.name: (board, build(board, tmp_path))}
    seen = run_avr(avr, board.name, BY_NAME[name], tmp_path)
    bad = wrong(board, BY_NAME[name], seen, lambda n: AVR_CODES)
    assert any(b.startswith(how) for b in bad), bad
