"""Power cuts in the middle of a table save, in simavr (``harness/simavr_nv.c``).

An online-learning sketch runs from an erased EEPROM, learning on fixed Sharp voltages and
saving every few updates; the harness logs its live table after every update and every EEPROM
byte it writes. Then, for every number k of writes (a power cut after k of them) and for that
image with write k + 1 torn (its byte garbage), a fresh MCU boots from the EEPROM and reports
where its table came from and what the table is. Each boot is judged against the slot format as
docs/online.md writes it down, decoded here on its own: the board must come up with the newest
valid slot's table -- one the learner really held, never a mixture -- or, with none valid, with
the flash table.
"""

from __future__ import annotations

import struct
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

from bvq.boards import DEFAULT_BOARD, Board, get_board
from bvq.codegen.export import ExportOptions, export, policy_sha
from bvq.codegen.online import SLOT_HEAD, OnlineOptions, learn_params, trim_for
from bvq.errors import BvqError
from bvq.pipeline import learner as fx
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline.quantize import quantize
from bvq.robot import trained_for
from bvq.telemetry.crc import crc16
from bvq.verify import firmware, tools

COMMIT, VERSION = 0xA5A5, 1
BOOT_FLASH, BOOT_RESTORED, BOOT_OTHER, BOOT_CORRUPT = 0, 1, 2, 3
#: bvq_nv_t on an AVR (packed): six u16, then slot, phase, boot, asked
NV_BOOT = 14


@dataclass
class Cuts:
    history: list[tuple[int, tuple[int, ...]]]  #: (updates, the live table) after every update
    writes: list[tuple[int, int]]  #: (EEPROM address, value) of every byte written, in order
    boots: list[tuple[int, bool, int, tuple[int, ...]]]  #: (k, torn, boot source, table) per boot
    commits: int = 0  #: saves whose commit was written
    bad: list[str] | None = None  #: what went wrong, one line each


#: bvq_learn_t's bytes after its update count: r, s, d, a, contact, paused, due
LEARN_TAIL = 4 + 2 + 2 + 4


def state_offsets(policy: pf.Policy, board: Board, trim: bool = True, open_loop: bool = False) -> tuple[int, int]:
    """(offset of the learner's table, of its update count) in ``bvq_st`` on an AVR, where
    structs are packed: bvq_odo_t (24 B), last_l and last_r (``open_loop`` only: the duties the
    odometry reads), guard, arrived, the memory's two counters, held, hold, the wheel trim (18 B,
    if ``trim``), then bvq_learn_t (q[n_q], rng, updates, ...), then the Sharp floor (4 B)."""
    p = policy.pipeline(board.target)
    head = 24 + (4 if open_loop else 0) + 1 + 1 + (2 if p.memory else 0) + 2 + (18 if trim else 0)
    return head, head + 2 * p.n_states * p.n_actions + 4


def slot_verdict(img: bytes, base: int, slot: int, policy_id: int, n_q: int) -> tuple[int, int, tuple[int, ...]]:
    """(BOOT_* verdict, seq, table) of the slot at ``base`` by the documented format."""
    s = img[base:base + slot]
    if int.from_bytes(s[0:2], "little") != COMMIT:
        return BOOT_FLASH, 0, ()
    if s[2] != VERSION or int.from_bytes(s[4:8], "little") != policy_id or int.from_bytes(s[8:10], "little") != n_q:
        return BOOT_OTHER, 0, ()
    if crc16(s[2:slot - 2]) != int.from_bytes(s[slot - 2:slot], "little"):
        return BOOT_CORRUPT, 0, ()
    table = struct.unpack(f"<{n_q}h", s[SLOT_HEAD:SLOT_HEAD + 2 * n_q])
    return BOOT_RESTORED, int.from_bytes(s[10:12], "little"), table


def expected_boot(img: bytes, stride: int, slot: int, policy_id: int, n_q: int):
    """(boot source, table or None for the flash table) the format says a board booting ``img`` has."""
    v = [slot_verdict(img, k * stride, slot, policy_id, n_q) for k in (0, 1)]
    ok = [x for x in v if x[0] == BOOT_RESTORED]
    if not ok:
        return max(x[0] for x in v), None  # the most telling: corrupt, another's, nothing
    if len(ok) == 1:
        return BOOT_RESTORED, ok[0][2]
    d = (ok[1][1] - ok[0][1]) & 0xFFFF  # both valid: slot 1 if its seq is ahead (as int16)
    return BOOT_RESTORED, (ok[1] if 0 < d < 0x8000 else ok[0])[2]


def parse(raw: bytes, n_q: int) -> Cuts:
    hist, writes, boots, i = [], [], [], 0
    while i < len(raw):
        tag = raw[i:i + 1]
        if tag == b"T":
            u = int.from_bytes(raw[i + 1:i + 5], "little")
            hist.append((u, struct.unpack(f"<{n_q}h", raw[i + 5:i + 5 + 2 * n_q])))
            i += 5 + 2 * n_q
        elif tag == b"W":
            writes.append((int.from_bytes(raw[i + 1:i + 3], "little"), raw[i + 3]))
            i += 4
        elif tag == b"B":
            k = int.from_bytes(raw[i + 1:i + 5], "little")
            boots.append((k, bool(raw[i + 5]), raw[i + 6], struct.unpack(f"<{n_q}h", raw[i + 7:i + 7 + 2 * n_q])))
            i += 7 + 2 * n_q
        else:
            raise BvqError(f"simavr EEPROM harness: record {tag!r} at byte {i}")
    return Cuts(hist, writes, boots)


def judge(c: Cuts, start: tuple[int, ...], stride: int, slot: int, policy_id: int, size: int) -> Cuts:
    """Every boot against the format; every committed table against the learner's history; the
    format's newest slot against the last save committed (a write to a commit byte that leaves
    its slot valid) whose slot is still valid."""
    n_q, bad = len(start), []
    tables = {t for _, t in c.history}
    if not c.history or c.history[0][1] != start:
        bad.append("the first tick's table is not the flash table: the harness reads the wrong address")
    verdict = lambda im, k: slot_verdict(im, k * stride, slot, policy_id, n_q)  # noqa: E731
    img, last = bytearray(b"\xff" * size), [None, None]  #: per slot: (write index, table) of its last commit
    images, lasts = [bytes(img)], [(None, None)]
    for i, (a, v) in enumerate(c.writes):
        img[a] = v
        for k in (0, 1):
            if a in (k * stride, k * stride + 1):
                ok, _, table = verdict(bytes(img), k)
                last[k] = (i, table) if ok == BOOT_RESTORED else None
                if ok == BOOT_RESTORED:
                    c.commits += 1
                    if table not in tables:
                        bad.append(f"write {i + 1} commits a table the learner never held")
        images.append(bytes(img))
        lasts.append(tuple(last))
    for k, torn, got_boot, got in c.boots:
        im = bytearray(images[k])
        if torn:
            a, v = c.writes[k]
            im[a] = v ^ 0x5A
        boot, table = expected_boot(bytes(im), stride, slot, policy_id, n_q)
        whole = [x for j, x in enumerate(lasts[k]) if x and verdict(images[k], j)[0] == BOOT_RESTORED]
        if not torn and boot == BOOT_RESTORED and table != max(whole)[1]:
            bad.append(f"after write {k} the format's newest slot is not the last save")
        want = table if table is not None else start
        if got_boot != boot or got != want:
            bad.append(f"power cut after write {k}{' (torn)' if torn else ''}: the board came up with boot {got_boot} "
                       f"and {'the flash table' if got == start else 'another table'}, the format says boot {boot}")
    c.bad = bad
    return c


def run_cuts(policy: pf.Policy, board: Board, work: Path, seconds: float = 2.5, save_every: int = 3,
             mv: tuple[int, int] = (920, 600), cuts: bool = True) -> Cuts:
    """Export and build ``board``'s online-learning sketch, run the cuts, judge every boot
    (``cuts`` False: only the run, to count its writes)."""
    online = OnlineOptions(save_every=save_every)
    robot = trained_for(policy)
    robot = replace(robot, board=replace(robot.board, name=board.name, pins={}))
    export(policy, board.name, work / "fw", ExportOptions(robot=robot, online=online), force=True)
    elf = firmware.build(board, work / "fw", "bvq_robot", work / "build")
    exe = tools.build_simavr_nv(work / "simavr_nv")
    base = board.mcu.ram_base
    st, st_size = firmware.symbol(elf, "bvq_st")
    nv, _ = firmware.symbol(elf, "bvq_nv")
    trim = trim_for(policy, online, robot, board.target.pwm_max) is not None
    q_off, upd_off = state_offsets(policy, board, trim, robot.encoders.kind == "none")
    lp = learn_params(policy, online)
    n_q = lp.n_states * lp.n_actions
    known = upd_off + 4 + LEARN_TAIL + (4 if online.floor else 0)
    if st_size != known:
        raise BvqError(f"bvq_st is {st_size} bytes, the layout powerloss.state_offsets knows {known}")
    tools.run([exe, board.emulator.mcu, elf, mv[0], mv[1], seconds, hex(st - base + q_off), n_q,
               hex(st - base + upd_off), hex(nv - base + NV_BOOT), board.nv.size, work / "cuts.bin", int(cuts)],
              what="simavr EEPROM harness", timeout=600)
    start = tuple(fx.start_table(lp, quantize(policy.q).q8))
    slot = SLOT_HEAD + 2 * n_q + 2
    c = parse((work / "cuts.bin").read_bytes(), n_q)
    return judge(c, start, board.nv.stride or slot, slot, int(policy_sha(policy)[:8], 16), board.nv.size)


def summary(c: Cuts) -> str:
    torn = sum(1 for b in c.boots if b[1])
    restored = sum(1 for b in c.boots if b[2] == BOOT_RESTORED)
    return (f"{len(c.writes)} EEPROM writes, {c.commits} saves committed, {len(c.history) - 1} updates; "
            f"{len(c.boots)} boots ({torn} with the next byte torn), {restored} from a saved table, "
            f"{len(c.boots) - restored} from the flash table; {len(c.bad or [])} wrong")


def wear(c: Cuts, stride: int) -> dict[str, float]:
    """What the saves cost the EEPROM: the saves (a commit byte set to 0xA5), the writes, those
    of the saves after the first two (which fill both slots from erased), and the most writes any
    one byte took per save."""
    img, commits = bytearray(b"\xff" * (2 * stride)), []
    for i, (a, v) in enumerate(c.writes):
        if a < len(img):
            img[a] = v
        if v == 0xA5 and a in (0, 1, stride, stride + 1) and img[a & ~1] == img[a | 1] == 0xA5:
            commits.append(i)  # the write that made a slot's commit 0xA5A5
    per_addr: dict[int, int] = {}
    for a, _ in c.writes:
        per_addr[a] = per_addr.get(a, 0) + 1
    later = len(c.writes) - commits[1] - 1 if len(commits) > 2 else 0
    return {"saves": len(commits), "writes": len(c.writes),
            "writes_per_later_save": later / max(1, len(commits) - 2),
            "most_per_byte_per_save": max(per_addr.values(), default=0) / max(1, len(commits))}


def main() -> None:
    """``python -m bvq.verify.powerloss``: the cuts on the shipped robot's board (the Mega), and a
    long run's EEPROM wear."""
    policy, board = pf.load(resolve_policy(None)), get_board(DEFAULT_BOARD)
    with tempfile.TemporaryDirectory() as tmp:
        c = run_cuts(policy, board, Path(tmp) / "cuts")
        print(summary(c), *(c.bad or [])[:5], sep="\n")
        n_q = len(policy.q) * len(policy.q[0])
        long = run_cuts(policy, board, Path(tmp) / "wear", seconds=120.0, save_every=25, cuts=False)
        w = wear(long, board.nv.stride or SLOT_HEAD + 2 * n_q + 2)
        print(f"120 s learning on fixed readings, a save every 25 updates: {w['saves']} saves, {w['writes']} EEPROM "
              f"writes, {w['writes_per_later_save']:.1f} a save once both slots are filled; the most-written byte "
              f"{w['most_per_byte_per_save']:.2f} writes a save")


if __name__ == "__main__":
    main()
