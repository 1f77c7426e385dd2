"""``bvq pull`` and the learner's serial commands: against the online-learning Mega sketch in
simavr on a real pty (the table read out equals the tick twin's after as many updates; pause,
resume and reset; a frame with a bad CRC refused and counted), against frozen firmware, and
against a fake board on a pty that cuts or corrupts its TABLE frames (one line, exit 2, no file)."""

from __future__ import annotations

import dataclasses
import os
import threading
import time
import tty

import pytest
from click.testing import CliRunner
from toolchain import require, require_file

from bvq.boards import get_board
from bvq.cli import main
from bvq.codegen.export import ExportOptions, export, policy_sha
from bvq.codegen.online import OnlineOptions, online_twin
from bvq.pipeline import policy as pf
from bvq.pipeline import tick as tk
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline.quantize import quantize
from bvq.robot import trained_for
from bvq.robot.profile import odo_params
from bvq.telemetry import codec
from bvq.telemetry.fields import LEARN, LEARN_STATUS, TABLE, TABLE_REQ, TELEMETRY
from bvq.verify.sketch import SIMAVR_AVCC_MV

MEGA = get_board("arduino-mega")


def _board(tmp_path_factory, online: bool):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.verify.firmware import build
    from bvq.verify.tools import build_simavr_pty

    d = tmp_path_factory.mktemp("online" if online else "frozen")
    pol = pf.load(resolve_policy(None))
    export(pol, MEGA.name, d / "fw", ExportOptions(online=OnlineOptions() if online else None))
    return {"dir": d, "policy": pol, "elf": build(MEGA, d / "fw", "bvq_robot", d / "build"),
            "harness": build_simavr_pty(d / "simavr_pty")}


@pytest.fixture(scope="module")
def online(tmp_path_factory):
    return _board(tmp_path_factory, True)


def _twin(pol, adc: tuple[int, int], updates: int) -> tk.Online:
    """The tick twin of the board's learner on its own loop (fixed Sharp codes, no encoder edges,
    no contact) after ``updates`` updates: its table, its wheel trim and its Sharp floors."""
    pipe = pol.pipeline(MEGA.target)
    robot = trained_for(pol)
    q8 = quantize(pol.q).q8
    s = tk.BoardState.start(odo_params(robot, pipe.target.pwm_max), (round(robot.goal.x_mm), round(robot.goal.y_mm)),
                            online_twin(pol, OnlineOptions(), q8, robot, pipe.target))
    s.reset(0, 0)
    while s.online.learning.updates < updates:
        tk.tick(pipe, q8, s, adc[0], adc[1], 0, 0, 0)
    return s.online


def _twin_table(pol, adc: tuple[int, int], updates: int) -> list[int]:
    return _twin(pol, adc, updates).learning.q


def _packets(link, want, seconds: float = 2.0):
    dec, end, out = codec.StreamDecoder(), time.monotonic() + seconds, []
    while time.monotonic() < end:
        out += [p for p in dec.feed(link.read()) if p.message is want]
        if out:
            return out
    raise AssertionError(f"no {want.name} frame")


@pytest.mark.toolchain
def test_pull_reads_the_boards_table_and_the_learner_obeys_its_commands(online, tmp_path):
    from bvq.hil.pull import Puller
    from bvq.verify.runners.simavr import SimavrBoard
    from bvq.telemetry.link import Link

    pol, out = online["policy"], tmp_path / "learned.json"
    mv = (920, 450)  # the right one under the floor's start: its f falls to it
    with SimavrBoard(online["harness"], MEGA.emulator.mcu, online["elf"], tmp_path / "m.txt", mv=mv) as b:
        time.sleep(0.5)
        r = CliRunner().invoke(main, ["pull", "--port", b.port, "-o", str(out), "--pause"])
        assert r.exit_code == 0, r.output
        print("\n" + r.output.strip())
        learned = pf.load(out)
        link = Link(b.port, 115200)
        try:
            frame = _packets(link, TELEMETRY)[0].values
            pl = Puller(link)
            assert pl.command(1)["flags"] & 1  # paused
            bad = bytearray(codec.encode(LEARN, {"op": 2}))
            bad[-3] ^= 0x40  # a bit of the CRC: refused, counted, not obeyed
            link.write(bytes(bad))
            st = pl.command(0)
            assert st["flags"] & 1 and st["rx_errors"] >= 1
            assert pl.command(3)["updates"] == 0  # reset, still paused
            q, updates = pl.table(st["n_q"])
            assert updates == 0 and q == _twin_table(pol, (0, 0), 0)  # the flash table x init_k
            assert not pl.command(2)["flags"] & 1  # resumed
        finally:
            link.close()
    info = learned.training["online"]
    assert info["updates"] > 0 and info["boot"] == "the flash table (nothing saved)"
    raw = tuple(min(1023, v * 1023 // SIMAVR_AVCC_MV) for v in mv)  # the frame's codes are the floor's
    twin = _twin(pol, raw, info["updates"])
    assert (frame["adc_l"], frame["adc_r"]) == tuple(twin.floor.fix(twin.fp, k, raw[k]) for k in (0, 1))
    assert [round(v * 256) for row in learned.q for v in row] == twin.learning.q
    assert info["trim"] == {"t": twin.trim.t, "params": dataclasses.asdict(twin.tp)}, info  # no encoder edges: t stays 0
    assert info["floor"] == {"f": twin.floor.f, "params": dataclasses.asdict(twin.fp)}, info
    assert twin.floor.f == [twin.fp.start, raw[1]]  # the left never read under the start, the right is its floor
    assert learned.q != pol.q and learned.encoder == pol.encoder and learned.actions == pol.actions
    r = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "--policy", str(out), "-o", str(tmp_path / "fw")])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(main, ["evaluate", "--policy", str(out), "--trials", "2"])
    assert r.exit_code == 0, r.output


@pytest.mark.toolchain
def test_pulling_from_frozen_firmware_is_one_line(tmp_path_factory, tmp_path):
    from bvq.verify.runners.simavr import SimavrBoard

    frozen = _board(tmp_path_factory, False)
    out = tmp_path / "x.json"
    with SimavrBoard(frozen["harness"], MEGA.emulator.mcu, frozen["elf"], tmp_path / "m.txt") as b:
        time.sleep(0.3)
        r = CliRunner().invoke(main, ["pull", "--port", b.port, "-o", str(out)])
    assert r.exit_code == 2 and not out.exists()
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and "without --online-learning" in lines[0], r.output


class FakeBoard(threading.Thread):
    """An online-learning board on a pty that answers LEARN properly and TABLE_REQ with
    ``damage(first, frame)``'s bytes (None: no answer)."""

    def __init__(self, policy, damage):
        super().__init__(daemon=True)
        self.policy, self.damage = policy, damage
        self.master, slave = os.openpty()
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        self.n_q = len(policy.q) * len(policy.q[0])
        self.stop = False

    def answer(self, p) -> bytes | None:
        if p.message is LEARN:
            return codec.encode(LEARN_STATUS, {"policy": int(policy_sha(self.policy)[:8], 16), "n_q": self.n_q,
                                               "updates": 7, "saves": 0, "boot": 1,
                                               "of_op": p.values["op"], "rx_errors": 0, "trim": -37,
                                               "trim_limit": 256, "trim_step": 1, "trim_leak": 4,
                                               "trim_count_shift": 0, "trim_duty_shift": 2, "flags": 8 | 16,
                                               "floor_l": 70, "floor_r": 55, "floor_nominal": 61,
                                               "floor_start": 122, "floor_low": 8, "floor_unit_shift": 0,
                                               "floor_adc_max": 1023, "floor_rail": 7})
        first = p.values["first"]
        vals = {"first": first, "n_q": self.n_q, "updates": 7, **{f"q{i}": first + i for i in range(16)}}
        return self.damage(first, codec.encode(TABLE, vals))

    def run(self):
        dec = codec.StreamDecoder()
        while not self.stop:
            try:
                data = os.read(self.master, 256)
            except OSError:
                return
            for p in dec.feed(data):
                if p.message in (LEARN, TABLE_REQ) and (w := self.answer(p)):
                    os.write(self.master, w)


def _corrupt(first, frame):
    """Entry 32's frame with one data bit flipped and stuffed again: a CRC error, not garbage."""
    from bvq.telemetry import cobs

    if first != 32:
        return frame
    raw = bytearray(cobs.decode(frame.strip(b"\x00")))
    raw[12] ^= 0x01
    return b"\x00" + cobs.encode(bytes(raw)) + b"\x00"


@pytest.mark.parametrize("damage, message", [
    (_corrupt, "entries 32..47 after 3 tries (3 frames refused for their CRC"),
    (lambda first, frame: None if first >= 144 else frame, "no TABLE for entries 144..159"),
    (lambda first, frame: frame[: len(frame) // 2] if first == 16 else frame, "entries 16..31"),
])
def test_a_cut_or_corrupt_table_is_one_line_and_no_file(tmp_path, damage, message, monkeypatch):
    import bvq.hil.pull as pull

    monkeypatch.setattr(pull, "REPLY_S", 0.3)
    pol = pf.load(resolve_policy(None))
    fake = FakeBoard(pol, damage)
    fake.start()
    out = tmp_path / "x.json"
    try:
        r = CliRunner().invoke(main, ["pull", "--port", fake.port, "-o", str(out)])
    finally:
        fake.stop = True
    assert r.exit_code == 2 and not out.exists(), r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "the table was not read" in lines[0], r.output


def test_a_fake_board_whose_table_reads_clean_gives_the_table(tmp_path, monkeypatch):
    import bvq.hil.pull as pull

    monkeypatch.setattr(pull, "REPLY_S", 0.3)
    pol = pf.load(resolve_policy(None))
    fake = FakeBoard(pol, lambda first, frame: frame)
    fake.start()
    try:
        r = CliRunner().invoke(main, ["pull", "--port", fake.port, "-o", str(tmp_path / "q.json")])
    finally:
        fake.stop = True
    assert r.exit_code == 0, r.output
    pulled = pf.load(tmp_path / "q.json")
    assert [round(v * 256) for row in pulled.q for v in row] == list(range(160))
    trim = pulled.training["online"]["trim"]  # the board's trim, in adapt's shape
    assert trim == {"t": -37, "params": {"count_shift": 0, "duty_shift": 2, "leak": 4, "step": 1, "limit": 256}}
    floor = pulled.training["online"]["floor"]  # and its Sharp floors, in adapt's shape
    assert floor == {"f": [70, 55], "params": {"nominal": 61, "start": 122, "low": 8, "unit_shift": 0,
                                               "adc_max": 1023, "rail": 7}}
    assert "; Sharp floors 70 and 55)" in r.output, r.output


@pytest.mark.toolchain
def test_pull_reads_the_blue_pills_table_in_qemu(tmp_path):
    """The Blue Pill's online firmware (its `make emu` image: QEMU keeps no flash, so nothing is
    saved) answers LEARN and TABLE_REQ on USART1 as the Mega does."""
    from bvq.verify.runners.qemu import QemuBoard
    from bvq.verify.runners import runner_for

    require("arm-none-eabi-gcc", "make", "qemu-system-arm")
    pol, board = pf.load(resolve_policy(None)), get_board("stm32f103")
    export(pol, board.name, tmp_path / "fw", ExportOptions(online=OnlineOptions()))
    elf = runner_for(board).image(board, tmp_path / "fw", "bvq_robot")
    out = tmp_path / "learned.json"
    with QemuBoard(board.emulator.machine, elf, tmp_path / "qemu.out") as q:
        time.sleep(0.5)
        r = CliRunner().invoke(main, ["pull", "--port", q.port, "-o", str(out), "--pause"])
    assert r.exit_code == 0, r.output
    assert "160 entries" in r.output and "the flash table (nothing saved)" in r.output
    assert "wheel trim t = 0/1024" in r.output  # no encoder edges in QEMU: the trim stays 0
    online = pf.load(out).training["online"]
    assert online["updates"] >= 0 and online["trim"]["params"]["duty_shift"] == 2  # pwm_max 1000
    assert online["floor"]["params"] == dataclasses.asdict(tk.floor_params(board.target))  # its 12-bit ADC's units
    assert "Sharp floors" in r.output
