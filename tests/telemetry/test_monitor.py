"""``bvq monitor`` against a real pseudo-terminal: a writer thread plays a robot that sends
frames and garbage and then vanishes and comes back; the monitor must read them all cleanly."""

from __future__ import annotations

import csv
import io
import os
import random
import struct
import threading
import time
import tty

from click.testing import CliRunner
from helpers import frame_values
from rich.console import Console

from bvq.cli import main
from bvq.telemetry import codec
from bvq.telemetry.codec import StreamDecoder
from bvq.telemetry.fields import TELEMETRY
from bvq.telemetry.view import MonitorState, render


class FakeRobot(threading.Thread):
    """Writes telemetry into pty masters; the monitor reads the slave through a stable symlink
    (as /dev/serial/by-id/... stays put while a USB robot re-enumerates)."""

    def __init__(self, link: str, phases: list[int], garbage_every: int = 25, seed: int = 0):
        super().__init__(daemon=True)
        self.link, self.phases, self.garbage_every = link, phases, garbage_every
        self.rng = random.Random(seed)
        self.sent = 0
        self.garbage_chunks = 0
        self._new_pty()

    def _new_pty(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        tmp = self.link + ".new"
        os.symlink(os.ttyname(self.slave), tmp)
        os.replace(tmp, self.link)

    def run(self):
        seq = 60000  # cross the 16-bit wrap on the way
        for k, n in enumerate(self.phases):
            if k:
                os.close(self.master)  # the robot goes away: the monitor's read fails (EIO)
                os.close(self.slave)
                time.sleep(0.3)
                self._new_pty()
            time.sleep(0.6)  # let the monitor (re)open the port
            for i in range(n):
                w = codec.encode(TELEMETRY, frame_values(seq, self.rng))
                seq += 1
                if i % self.garbage_every == 3:
                    w = b"reset: bvq v1\r\n" + bytes(self.rng.randrange(1, 256) for _ in range(20)) + w
                    self.garbage_chunks += 1
                if i % 17 == 5:  # split a frame across two writes: a partial frame in the buffer
                    os.write(self.master, w[:9])
                    time.sleep(0.002)
                    w = w[9:]
                os.write(self.master, w)
                self.sent += 1
                time.sleep(0.002)
        time.sleep(5)
        os.close(self.master)
        os.close(self.slave)


def test_monitor_reads_500_frames_from_a_pty_with_garbage_and_a_reconnect(tmp_path):
    link = str(tmp_path / "ttyBVQ")
    robot = FakeRobot(link, [320, 320])
    robot.start()
    log = tmp_path / "log.csv"
    r = CliRunner().invoke(
        main, ["monitor", "--port", link, "--frames", "500", "--duration", "30", "--csv", str(log), "--no-live"]
    )
    assert r.exit_code == 0, r.output
    line = next(ln for ln in r.output.splitlines() if ln.startswith("monitor: ") and "frames (" in ln)
    assert "0 CRC errors" in line and "0 dropped" in line, line
    assert "1 reconnects" in line, line
    assert "(500 telemetry)" in line, line
    rows = list(csv.DictReader(open(log)))
    assert len(rows) == 500
    assert [int(r["seq"]) for r in rows[:5]] == [60000, 60001, 60002, 60003, 60004]
    assert not (tmp_path / ".log.csv.part").exists()


def _packet_mode(master: int, on: bool) -> None:
    import fcntl
    import termios

    fcntl.ioctl(master, termios.TIOCPKT, struct.pack("i", int(on)))


def _wait_for_open(master: int, timeout: float = 10.0) -> None:
    """Block until the slave side is opened: pyserial's open flushes the slave's input, which a
    master in packet mode (TIOCPKT, switched on before the monitor starts, or a fast open is
    missed) reads as a status byte with TIOCPKT_FLUSHREAD."""
    import select
    import termios

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if select.select([master], [], [], 0.05)[0]:
            pkt = os.read(master, 64)
            if pkt and pkt[0] & termios.TIOCPKT_FLUSHREAD:
                _packet_mode(master, False)
                return
    raise AssertionError("the monitor never opened the port")


def _monitor_against(board, *args: str):
    """``bvq monitor --port PTY --no-live ARGS`` against ``board(master)``, run in a thread once the
    monitor has opened the pty, writing the robot's side of it; the run's result (exit 0)."""
    master, slave = os.openpty()
    tty.setraw(slave)

    def robot():
        _wait_for_open(master)
        board(master)

    _packet_mode(master, True)
    t = threading.Thread(target=robot, daemon=True)
    t.start()
    try:
        r = CliRunner().invoke(main, ["monitor", "--port", os.ttyname(slave), "--no-live", *args])
    finally:
        t.join()
        os.close(master)
        os.close(slave)
    assert r.exit_code == 0, r.output
    return r


def _summary(r) -> str:
    """The monitor's closing line that counts the frames."""
    return next(ln for ln in r.output.splitlines() if "frames (" in ln)


def test_a_backlog_delivered_after_the_open_is_not_counted_as_dropped(tmp_path):
    """A board that ran 25 s before the monitor attached: right after the open its USB bridge
    (or emulator) hands over an old stretch of frames it held, then the live stream follows,
    625 sequence numbers later. Only gaps after the first live frame count: before the fix
    this reported 625 dropped on a clean link."""
    rng = random.Random(3)
    # encoded before the open, as a bridge's buffer is: encoding 40 frames after it took a slow
    # machine longer than the 10 ms of quiet that end the monitor's discarding
    backlog = b"".join(codec.encode(TELEMETRY, frame_values(s, rng)) for s in range(40))
    live = [codec.encode(TELEMETRY, frame_values(seq, rng)) for seq in range(665, 665 + 200)]

    def board(master):
        os.write(master, backlog)
        time.sleep(0.2)
        for frame in live:
            os.write(master, frame)
            time.sleep(0.002)

    line = _summary(_monitor_against(board, "--frames", "150", "--duration", "10", "--csv", str(tmp_path / "l.csv")))
    assert "(150 telemetry)" in line and " 0 dropped" in line, line
    assert int(next(csv.DictReader(open(tmp_path / "l.csv")))["seq"]) >= 665  # nothing from the backlog


def test_monitor_port_error_is_one_line(tmp_path):
    r = CliRunner().invoke(main, ["monitor", "--port", str(tmp_path / "nope")])
    assert r.exit_code == 2
    assert r.output.strip().count("\n") == 0
    assert "cannot open serial port" in r.output and "No such file" in r.output


def test_monitor_duration_stops_a_quiet_port(tmp_path):
    master, slave = os.openpty()
    try:
        t = time.monotonic()
        r = CliRunner().invoke(main, ["monitor", "--port", os.ttyname(slave), "--duration", "0.5", "--no-live"])
        assert r.exit_code == 0, r.output
        assert 0.4 < time.monotonic() - t < 3
        assert "monitor: 0 frames" in r.output
    finally:
        os.close(master)
        os.close(slave)


def test_view_renders_histograms_and_counters():
    rng = random.Random(1)
    d = StreamDecoder()
    clock = iter(i * 0.02 for i in range(10_000))
    ms = MonitorState(["forward", "slight_left", "slight_right", "sharp_turn"], clock=lambda: next(clock))
    for s in range(200):
        for p in d.feed(codec.encode(TELEMETRY, frame_values(s, rng))):
            ms.add(p)
    con = Console(file=io.StringIO(), width=110)
    con.print(render(ms, d.stats, "/dev/ttyACM0", 115200, 60))
    text = con.file.getvalue()
    for word in ("forward", "sharp_turn", "CRC errors 0", "dropped 0", "states (top 10)", "frames/s", "/dev/ttyACM0"):
        assert word in text, word
    assert 45 < ms.rate() < 55


def test_replay_plots_a_log(tmp_path):
    from bvq.telemetry.csvlog import CsvLog

    rng = random.Random(2)
    log = CsvLog(tmp_path / "run.csv")
    for s in range(300):
        log.write(s * 0.02, frame_values(s, rng))
    log.close()
    out = tmp_path / "timeline.png"
    r = CliRunner().invoke(main, ["monitor", "--replay", str(tmp_path / "run.csv"), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    r = CliRunner().invoke(main, ["monitor", "--replay", str(bad), "-o", str(out)])
    assert r.exit_code == 2 and "not a bvq telemetry log" in r.output


def test_sigterm_stops_the_monitor_like_ctrl_c(tmp_path):
    """kill / timeout / systemd send SIGTERM: the CSV must still be complete, not a .part file."""
    import signal
    import subprocess
    import sys

    robot = FakeRobot(str(tmp_path / "ttyBVQ"), [2000], garbage_every=10**9)
    robot.start()
    csv_path = tmp_path / "t.csv"
    proc = subprocess.Popen([sys.executable, "-c", "from bvq.cli import main; main()", "monitor", "-p", str(tmp_path / "ttyBVQ"),
                             "--no-live", "--csv", str(csv_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    # wait for the monitor's own log, not the robot's sends: a pty buffers frames while a slow
    # machine is still importing bvq, and a SIGTERM before the handler is set kills it (-15)
    part = tmp_path / ".t.csv.part"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not part.exists() or part.read_text().count("\n") <= 200):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert "frames logged to" in out and "Traceback" not in err
    from bvq.telemetry.csvlog import read_log

    rows = read_log(csv_path)["seq"]
    assert len(rows) >= 200 and not list(tmp_path.glob(".t.csv*"))
    assert f"{len(rows)} frames logged" in out


def test_frames_of_another_protocol_are_counted_and_shown():
    from bvq.telemetry.codec import Stats
    from bvq.telemetry.view import summary_line

    ticks = iter(range(100))
    ms = MonitorState(["forward"], clock=lambda: float(next(ticks)))
    line = summary_line(ms, Stats(bad_version=2, unknown_type=3), 0)
    assert "2 of another protocol version" in line and "3 of an unknown type" in line
    con = Console(file=io.StringIO(), width=110)
    con.print(render(ms, Stats(bad_version=2, unknown_type=3), "/dev/ttyACM0", 115200, None))
    assert "other protocol 5" in con.file.getvalue()


def _monitor_with_hello(tmp_path, policy_id: int, *args: str) -> str:
    """The final screen and output of a monitor whose board announces ``policy_id`` and then
    sends frames whose action is 1."""
    from bvq.telemetry.fields import HELLO

    rng = random.Random(4)

    def board(master):
        time.sleep(0.2)  # past the burst the link drops as a backlog
        os.write(master, codec.encode(HELLO, {"policy": policy_id, "robot": 0, "n_states": 80, "n_actions": 2}))
        for seq in range(60):
            os.write(master, codec.encode(TELEMETRY, {**frame_values(seq, rng), "action": 1}))
            time.sleep(0.002)

    shot = tmp_path / f"screen{policy_id}.txt"
    r = _monitor_against(board, "--frames", "50", "--duration", "10", "--screenshot", str(shot), *args)
    return shot.read_text() + r.output


def test_the_monitor_names_actions_by_the_policy_the_board_announces(tmp_path):
    """The shipped policy is the gate (actions bv, bv_no_goal): a board announcing it gets
    those names; one announcing another policy gets numbers and a note, never wrong names."""
    import json

    from bvq.pipeline.defaults import DEFAULT_POLICY

    shipped = int(json.loads(DEFAULT_POLICY.read_text())["sha256"][:8], 16)
    mine = _monitor_with_hello(tmp_path, shipped)
    assert "bv_no_goal" in mine and "#1" not in mine
    other = _monitor_with_hello(tmp_path, shipped ^ 1)
    assert "bv_no_goal" not in other and "#1" in other
    assert f"the board runs policy {shipped ^ 1:08x}, not the one given" in other
    fixed = _monitor_with_hello(tmp_path, shipped ^ 1, "--actions", "paper")
    assert "slight_left" in fixed and "#1" not in fixed


def test_the_monitor_names_the_actions_of_a_policy_fitted_to_a_robot(tmp_path):
    """``bvq train --robot`` writes a gate over that robot's BV (actions ``gate-b<base>-g<goal>``,
    not a fixed set's key): ``--policy`` with it names its actions."""
    from bvq.codegen.export import policy_sha
    from bvq.pipeline.policy import save
    from bvq.verify.random_policy import make

    fitted = make("wide-memory", "gate-b0.8-g0.2", seed=3)
    save(fitted, tmp_path / "fitted.json")
    shown = _monitor_with_hello(tmp_path, int(policy_sha(fitted)[:8], 16), "--policy", str(tmp_path / "fitted.json"))
    assert "bv_no_goal" in shown and "#1" not in shown


def test_decoder_counts_every_frame_not_received():
    rng = random.Random(5)
    frames = [{**frame_values(s, rng), "flags": 0} for s in range(10)]
    frames += [{**frame_values(13, rng), "flags": 0}]  # 10..12 lost on the line
    frames += [{**frame_values(15, rng), "flags": 0x10}]  # 14 skipped by the robot, numbered
    frames += [{**frame_values(16, rng), "flags": 0x10}]  # an older firmware's skip: flagged, no gap
    d = StreamDecoder()
    for f in frames:
        d.feed(codec.encode(TELEMETRY, f))
    assert (d.stats.dropped, d.stats.robot_skips) == (3 + 1 + 1, 2)


def test_monitor_counts_planted_drops(tmp_path):
    """A board on a pty that loses frames three ways; the monitor's summary counts each."""
    rng = random.Random(6)
    seqs = [s for s in range(60) if s not in (10, 11, 12, 20)]  # 4 numbered losses
    # 21 follows a numbered skip; 40 is flagged behind no gap (older firmware): 1 more
    frames = [{**frame_values(s, rng), "flags": 0x10 if s in (21, 40) else 0} for s in seqs]

    def board(master):
        time.sleep(0.2)  # past the burst the link drops as a backlog
        for f in frames:
            os.write(master, codec.encode(TELEMETRY, f))
            time.sleep(0.002)

    line = _summary(_monitor_against(board, "--frames", str(len(frames)), "--duration", "10"))
    assert f"({len(frames)} telemetry)" in line, line
    assert " 5 dropped (2 flagged tx_overflow" in line, line
