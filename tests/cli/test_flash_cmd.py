"""``bvq flash``: the AVR path end to end (export, arduino-builder build, real avrdude on a real pty
against a bootloader that speaks the board's protocol and keeps what it is sent: the flash it holds
afterwards is the built hex, byte for byte), the uploader chosen per board, and the bad input (a
port that does not exist, a board that does not answer, no uploader installed: one line, exit 2).

Debian's avrdude 7.1 has no ``-c dryrun`` programmer (it came with avrdude 7.2: ``avrdude -c
dryrun`` answers "cannot find programmer id dryrun"), so the bootloader here is a small one in
Python: STK500 v1 as the Uno's and Nano's optiboot speaks it (avrdude ``-c arduino``), STK500 v2
as the Mega's stk500v2 bootloader does (``-c wiring``). Each answers only its own protocol, so a
board given the other's programmer does not flash."""

from __future__ import annotations

import dataclasses
import os
import select
import subprocess
import threading
import tty

import pytest
from click.testing import CliRunner
from helpers import one_line_error
from toolchain import require

from bvq.boards import get_board
from bvq.boards.upload import UPLOADERS, Job, choose
from bvq.errors import BvqError
from bvq.cli import main
from bvq.verify.sketch import sketch_boards

SIGNATURES = {"atmega328p": b"\x1e\x95\x0f", "atmega2560": b"\x1e\x98\x01"}


class Bootloader(threading.Thread):
    """Answers one programmer protocol on a pty master; ``flash`` is what it was written."""

    def __init__(self, master: int, part: str):
        super().__init__(daemon=True)
        self.fd, self.sig, self.flash = master, SIGNATURES[part], bytearray(b"\xff" * 262144)
        self.addr = 0  # byte address
        self.buf = bytearray()
        self.stop = False

    def read(self, n: int) -> bytes:
        while len(self.buf) < n:
            if self.stop:
                raise EOFError
            if select.select([self.fd], [], [], 0.05)[0]:
                try:
                    self.buf += os.read(self.fd, 4096)
                except OSError:  # the slave closed
                    raise EOFError from None
        out, self.buf = bytes(self.buf[:n]), self.buf[n:]
        return out

    def run(self):
        try:
            while True:
                self.serve()
        except EOFError:
            pass


class Stk500v1(Bootloader):
    """optiboot's subset of STK500 v1: every command ends in 0x20, every answer is 0x14 .. 0x10."""

    ARGS = {0x41: 1, 0x42: 20, 0x45: 5, 0x55: 2, 0x56: 4, 0x74: 3}

    def serve(self):
        cmd = self.read(1)[0]
        args = self.read(self.ARGS.get(cmd, 0))
        data = b""
        if cmd == 0x64:  # PROG_PAGE: size, memory, data
            head = self.read(3)
            data = self.read(head[0] << 8 | head[1])
            args = head
        if self.read(1) != b"\x20":
            return  # out of sync: avrdude sends GET_SYNC again
        reply = b""
        if cmd == 0x41:
            reply = bytes([{0x81: 8, 0x82: 3}.get(args[0], 3)])
        elif cmd == 0x55:
            self.addr = (args[0] | args[1] << 8) * 2  # a word address
        elif cmd == 0x56:
            reply = b"\x00"
        elif cmd == 0x64 and args[2] == ord("F"):
            self.flash[self.addr:self.addr + len(data)] = data
        elif cmd == 0x74:
            n = args[0] << 8 | args[1]
            reply = bytes(self.flash[self.addr:self.addr + n]) if args[2] == ord("F") else b"\xff" * n
        elif cmd == 0x75:
            reply = self.sig
        os.write(self.fd, b"\x14" + reply + b"\x10")


class Stk500v2(Bootloader):
    """The Mega bootloader's STK500 v2: 0x1B seq size(2) 0x0E body xor-checksum, both ways."""

    def serve(self):
        if self.read(1) != b"\x1b":
            return
        seq, hi, lo, tok = self.read(4)
        body = self.read(hi << 8 | lo)
        self.read(1)  # checksum
        if tok != 0x0E:
            return
        ans = self.answer(body)
        msg = bytes([0x1B, seq, len(ans) >> 8, len(ans) & 0xFF, 0x0E]) + ans
        x = 0
        for b in msg:
            x ^= b
        os.write(self.fd, msg + bytes([x]))

    def answer(self, body: bytes) -> bytes:
        cmd = body[0]
        if cmd == 0x01:  # SIGN_ON
            return b"\x01\x00\x08AVRISP_2"
        if cmd == 0x03:  # GET_PARAMETER
            return bytes([0x03, 0x00, {0x90: 2, 0x91: 2, 0x92: 10, 0x94: 50}.get(body[1], 0)])
        if cmd == 0x06:  # LOAD_ADDRESS (words; bit 31: extended)
            self.addr = (int.from_bytes(body[1:5], "big") & 0x7FFFFFFF) * 2
        elif cmd == 0x13:  # PROGRAM_FLASH_ISP
            n = body[1] << 8 | body[2]
            self.flash[self.addr:self.addr + n] = body[10:10 + n]
            self.addr += n
        elif cmd == 0x14:  # READ_FLASH_ISP
            n = body[1] << 8 | body[2]
            data = bytes(self.flash[self.addr:self.addr + n])
            self.addr += n
            return bytes([0x14, 0x00]) + data + b"\x00"
        elif cmd == 0x1B:  # READ_SIGNATURE_ISP: the byte's index in the ISP command's third byte
            return bytes([0x1B, 0x00, self.sig[body[4] % 3], 0x00])
        elif cmd in (0x18, 0x1A, 0x1C):  # fuse, lock, oscillator
            return bytes([cmd, 0x00, 0xFF, 0x00])
        elif cmd == 0x1D:  # SPI_MULTI
            return bytes([0x1D, 0x00]) + b"\x00" * body[2] + b"\x00"
        return bytes([cmd, 0x00])


PROTOCOL = {"arduino": Stk500v1, "wiring": Stk500v2}


def _pty():
    master, slave = os.openpty()
    tty.setraw(slave)
    return master, slave


def _hex_bytes(hex_path, tmp_path) -> bytes:
    out = tmp_path / "image.bin"
    subprocess.run(["avr-objcopy", "-I", "ihex", "-O", "binary", str(hex_path), str(out)], check=True)
    return out.read_bytes()


@pytest.mark.toolchain
@pytest.mark.parametrize("board", sketch_boards(), ids=lambda b: b.name)
def test_flash_writes_the_built_hex_through_avrdude(board, tmp_path):
    require("avrdude", "arduino-builder", "avr-gcc", "avr-objcopy")
    master, slave = _pty()
    boot = PROTOCOL[board.upload.programmer](master, board.upload.avrdude_part)
    boot.start()
    try:
        r = CliRunner().invoke(main, ["flash", "--port", os.ttyname(slave), "--target", board.name, "--with", "avrdude",
                                      "--keep", str(tmp_path / "work"), "--timeout", "60"])
    finally:
        boot.stop = True
        boot.join(5)
        os.close(master)
        os.close(slave)
    assert r.exit_code == 0, r.output
    assert f"flashed with avrdude (bvq's arduino build)" in r.output
    image = _hex_bytes(tmp_path / "work" / "build" / "bvq_robot.ino.hex", tmp_path)
    assert len(image) > 4000 and boot.flash[:len(image)] == image


@pytest.mark.toolchain
def test_a_board_given_the_wrong_protocol_is_not_flashed(tmp_path):
    """The Uno's optiboot does not speak the Mega's STK500 v2: avrdude fails, one line, exit 2."""
    require("avrdude", "arduino-builder", "avr-gcc")
    master, slave = _pty()
    boot = Stk500v1(master, "atmega328p")
    boot.start()
    try:
        r = CliRunner().invoke(main, ["flash", "--port", os.ttyname(slave), "--target", "arduino-mega",
                                      "--with", "avrdude", "--timeout", "8"])
    finally:
        boot.stop = True
        boot.join(5)
        os.close(master)
        os.close(slave)
    assert r.exit_code == 2
    assert one_line_error(r).startswith("bvq: error: avrdude")
    assert boot.flash == b"\xff" * len(boot.flash)


@pytest.mark.toolchain
def test_a_board_that_does_not_answer_is_one_line(tmp_path):
    require("avrdude", "arduino-builder", "avr-gcc")
    master, slave = _pty()
    port = os.ttyname(slave)
    try:
        r = CliRunner().invoke(main, ["flash", "--port", port, "--target", "arduino-uno", "--with", "avrdude",
                                      "--timeout", "3"])
    finally:
        os.close(master)
        os.close(slave)
    assert one_line_error(r) == f"bvq: error: avrdude: the board on {port} did not answer within 3 s"


def test_a_port_that_does_not_exist_is_one_line(runner, tmp_path):
    r = runner.invoke(main, ["flash", "--port", str(tmp_path / "ttyACM9"), "--target", "arduino-uno",
                             "--with", "avrdude"])
    if "needs" in r.output:
        pytest.skip("avrdude is not installed")
    assert r.exit_code == 2
    assert one_line_error(r) == f"bvq: error: --port {tmp_path / 'ttyACM9'}: no such serial port (is the board plugged in?)"


def test_no_uploader_installed_names_what_to_install(runner, monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    r = runner.invoke(main, ["flash", "--port", "/dev/null", "--target", "arduino-mega"])
    assert r.exit_code == 2
    line = one_line_error(r)
    assert line.startswith("bvq: error: no uploader for the Arduino Mega 2560 is installed: install one of")
    assert "apt-get install avrdude" in line and "pip install platformio" in line and "arduino-cli" in line
    r = runner.invoke(main, ["flash", "--target", "stm32f103"])
    assert "apt-get install stlink-tools" in one_line_error(r) and "openocd" in one_line_error(r)


def test_each_board_uploads_by_its_own_facts(tmp_path):
    """The command lines come from the board's upload facts, none from its name."""
    job = Job(tmp_path, tmp_path / "bvq_robot", tmp_path / "x.hex", "/dev/ttyACM0")
    want = {"arduino-mega": ("atmega2560", "wiring"), "arduino-uno": ("atmega328p", "arduino"),
            "arduino-nano": ("atmega328p", "arduino")}
    for name, (part, prog) in want.items():
        cmd = UPLOADERS["avrdude"].commands(get_board(name), job)[0]
        assert cmd[:5] == ["avrdude", "-p", part, "-c", prog] and f"flash:w:{job.image}:i" in cmd
    assert UPLOADERS["st-flash"].commands(get_board("stm32f103"), job)[0] == [
        "st-flash", "--reset", "write", str(job.image), "0x8000000"]
    with pytest.raises(BvqError, match="--with st-flash: the Arduino Uno uploads with arduino-cli, platformio, avrdude"):
        choose(get_board("arduino-uno"), "st-flash")


def test_a_bootloader_keeps_itself_an_isp_programmer_erases_and_writes_the_fuses(tmp_path):
    """avrdude's -D (no chip erase) is for a bootloader, which must survive; an ISP programmer
    writing a bare chip erases it and writes the fuses before the image. Decided by the Upload
    record's ``isp``, not the board's name: the Uno given an ISP's facts erases too."""
    job = Job(tmp_path, tmp_path, tmp_path / "x.hex", "/dev/ttyACM0")
    avrdude = UPLOADERS["avrdude"]
    for name in ("arduino-mega", "arduino-uno", "arduino-nano"):
        cmd = avrdude.commands(get_board(name), job)[0]
        assert "-D" in cmd and "-e" not in cmd and not any("fuse:" in a for a in cmd), cmd
    tiny = get_board("attiny85")
    assert avrdude.commands(tiny, job)[0] == [
        "avrdude", "-p", "t85", "-c", "usbasp", "-e", "-U", "lfuse:w:0xE1:m", "-U", "hfuse:w:0xDC:m",
        "-U", "efuse:w:0xFF:m", "-U", f"flash:w:{job.image}:i"]
    uno = get_board("arduino-uno")
    isp = dataclasses.replace(uno, upload=dataclasses.replace(uno.upload, isp=True, programmer="stk500v1",
                                                              fuses=(("lfuse", 0xFF),)))
    assert avrdude.commands(isp, job)[0] == [
        "avrdude", "-p", "atmega328p", "-c", "stk500v1", "-P", "/dev/ttyACM0", "-b", "115200", "-e",
        "-U", "lfuse:w:0xFF:m", "-U", f"flash:w:{job.image}:i"]
    assert avrdude.fuses(tiny) == tiny.upload.fuses and avrdude.fuses(uno) == ()


def test_the_attiny85_fuses_keep_it_programmable_over_isp():
    """Why an ISP flash may write the fuses every time (docs/firmware.md): high fuse bit 5 (SPIEN)
    stays programmed (0) and bit 7 (RSTDISBL) and bit 6 (DWEN) unprogrammed (1), so the chip
    stays writable by the same programmer; the clock is the PLL's 16 MHz the firmware counts on."""
    fuses = dict(get_board("attiny85").upload.fuses)
    assert fuses["hfuse"] & 0x20 == 0 and fuses["hfuse"] & 0xC0 == 0xC0
    assert fuses["lfuse"] & 0x0F == 0x01 and fuses["lfuse"] & 0x80  # CKSEL 0001 (PLL), CKDIV8 off


@pytest.mark.toolchain
def test_avrdude_takes_the_isp_command_line_up_to_the_missing_usbasp(tmp_path):
    """No USBasp or chip here, and no stand-in for one (avrdude 7.1 has no dryrun programmer), so the
    ISP path is checked by its command line: Debian's avrdude 7.1 accepts the part, the programmer
    and every -U of it and stops only where it looks for the USBasp; a malformed -U is refused before
    that (so this check can fail). Through bvq flash, the failure is one line, exit 2."""
    require("avrdude", "avr-gcc", "avr-objcopy", "make")
    job = Job(tmp_path, tmp_path, tmp_path / "x.hex", "")
    cmd = UPLOADERS["avrdude"].commands(get_board("attiny85"), job)[0]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "cannot find USB device" in r.stderr and "unable to parse" not in r.stderr, r.stderr
    bad = [a.replace(":m", ":q") if a.startswith("hfuse") else a for a in cmd]
    r = subprocess.run(bad, capture_output=True, text=True, timeout=60)
    assert "unable to parse update operation 'hfuse:w:0xDC:q'" in r.stderr and "USB device" not in r.stderr
    r = CliRunner().invoke(main, ["flash", "--target", "attiny85", "--with", "avrdude", "--timeout", "60"])
    assert one_line_error(r) == ("bvq: error: avrdude could not write the board (exit 1): avrdude error: unable to "
                                 "open programmer usbasp on port usb")


@pytest.mark.toolchain
def test_flash_reports_the_fuses_it_wrote(tmp_path, monkeypatch):
    """The report names the fuses; the avrdude here is a recorder on PATH (no USBasp to write), handed
    the hex that bvq's make build left."""
    require("avr-gcc", "avr-objcopy", "make")
    bin_dir, log = tmp_path / "bin", tmp_path / "argv"
    bin_dir.mkdir()
    (bin_dir / "avrdude").write_text(f'#!/bin/sh\nprintf "%s\\n" "$@" > {log}\n')
    (bin_dir / "avrdude").chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    r = CliRunner().invoke(main, ["flash", "--target", "attiny85", "--keep", str(tmp_path / "work")])
    assert r.exit_code == 0, r.output
    hex_path = tmp_path / "work" / "firmware" / "bvq_robot.hex"
    assert log.read_text().split() == ["-p", "t85", "-c", "usbasp", "-e", "-U", "lfuse:w:0xE1:m", "-U",
                                       "hfuse:w:0xDC:m", "-U", "efuse:w:0xFF:m", "-U", f"flash:w:{hex_path}:i"]
    assert hex_path.stat().st_size > 10_000
    assert r.output.splitlines()[-1].endswith("; fuses lfuse 0xE1, hfuse 0xDC, efuse 0xFF written")
    assert "flash: ATtiny85 flashed with avrdude (bvq's make build)" in r.output
