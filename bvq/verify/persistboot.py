"""What a board does at boot with the table it saved before (``tests/verify/test_persist_boot.py``).

The power-cut check (:mod:`bvq.verify.powerloss`) only ever boots from stores the firmware itself
wrote, so every committed slot it sees has a right CRC: the boot's CRC and policy checks never
say no there. Here the stores are prepared instead, from docs/online.md's slot layout alone (a
slot is encoded below, never by the firmware): a good slot, one with a table byte or its CRC
flipped, another policy's, format's or table size's, a voided commit, both slots bad, two good
slots of different generations. Each :class:`Case` says what the docs say the board does with it:
the boot source LEARN_STATUS reports, the table it loads (a slot's, or the flash table), and where
its next save goes with which sequence number. The test boots the firmware from each image and
reads all of that back over its serial link.
"""

from __future__ import annotations

import random
import struct
from dataclasses import dataclass
from typing import Callable

from bvq.boards import Board
from bvq.codegen.online import SLOT_HEAD, OnlineOptions, online_twin
from bvq.pipeline import policy as pf
from bvq.pipeline import tick as tk
from bvq.pipeline.quantize import quantize
from bvq.robot import RobotProfile
from bvq.robot.profile import odo_params
from bvq.telemetry.crc import crc16
from bvq.verify.powerloss import BOOT_CORRUPT, BOOT_FLASH, BOOT_OTHER, BOOT_RESTORED, COMMIT, VERSION, expected_boot

ERASED = 0xFF  #: an erased EEPROM byte or flash half-word's byte


@dataclass(frozen=True)
class Store:
    """Where the two slots lie in a board's store: ``slot`` bytes each, slot 1 at ``stride``, the
    store ``size`` bytes (the whole EEPROM; the Blue Pill's two flash pages, from ``Board.nv.addr``)."""

    slot: int
    stride: int
    size: int

    @classmethod
    def of(cls, board: Board, n_q: int) -> "Store":
        slot = SLOT_HEAD + 2 * n_q + 2
        return cls(slot, board.nv.stride or slot, board.nv.size)

    def image(self, slots: tuple[bytes | None, bytes | None]) -> bytes:
        """The store holding ``slots`` (None: that slot erased), everything else erased."""
        img = bytearray([ERASED] * self.size)
        for k, s in enumerate(slots):
            if s is not None:
                img[k * self.stride:k * self.stride + len(s)] = s
        return bytes(img)


def slot_bytes(policy_id: int, table, seq: int, version: int = VERSION, n_q: int | None = None,
               commit: int = COMMIT) -> bytes:
    """One committed slot, little-endian, as docs/online.md lays it out: commit, version, 0,
    policy id, n_q, seq, the table, then the CRC-16/CCITT-FALSE of everything between commit and CRC."""
    body = struct.pack("<BBIHH", version, 0, policy_id, len(table) if n_q is None else n_q, seq & 0xFFFF)
    body += struct.pack(f"<{len(table)}h", *table)
    return struct.pack("<H", commit) + body + struct.pack("<H", crc16(body))


def flip(s: bytes, offset: int) -> bytes:
    """``s`` with bit 0 of byte ``offset`` flipped (negative: from the end)."""
    b = bytearray(s)
    b[offset] ^= 1
    return bytes(b)


@dataclass(frozen=True)
class Case:
    """A store a board boots from and what docs/online.md says it then does."""

    name: str
    slots: tuple[bytes | None, bytes | None]
    boot: int  #: LEARN_STATUS's boot source (``BOOT_*``)
    table: tuple[int, ...] | None  #: the table boot loads (None: the flash table)
    next_slot: int  #: the slot the next save writes
    next_seq: int  #: and its sequence number


def tables(n_q: int, seed: int = 23) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Two seeded int16 tables, far from any flash table (-127..127 times init_k) and each other."""
    rng = random.Random(seed)
    return tuple(rng.randint(-32768, 32767) for _ in range(n_q)), tuple(rng.randint(-32768, 32767) for _ in range(n_q))


def cases(policy_id: int, n_q: int) -> list[Case]:
    """Every verdict the boot makes, alone and in pairs (docs/online.md, "Boot")."""
    a, b = tables(n_q)

    def good(t, seq):
        return slot_bytes(policy_id, t, seq)

    byte = SLOT_HEAD + 2 * 5 + 1  # entry 5's high byte
    corrupt, other = flip(good(a, 7), byte), slot_bytes(policy_id ^ 1, a, 7)
    void = good(b, 8)[:1] + b"\0" + good(b, 8)[2:]  # as a save's first write leaves it
    fresh = (BOOT_FLASH, None, 0, 1)  # nothing loaded: the next save is slot 0's, seq 1
    newer = VERSION + 1
    return [Case(n, s, *want) for n, s, want in (
        ("erased (nothing saved)", (None, None), fresh),
        ("a good slot 0", (good(a, 7), None), (BOOT_RESTORED, a, 1, 8)),
        ("a good slot 1 alone", (None, good(a, 7)), (BOOT_RESTORED, a, 0, 8)),
        ("a table byte flipped", (corrupt, None), (BOOT_CORRUPT, None, 0, 1)),
        ("the CRC flipped", (flip(good(a, 7), -2), None), (BOOT_CORRUPT, None, 0, 1)),
        ("another policy's id", (other, None), (BOOT_OTHER, None, 0, 1)),
        ("another format's version", (slot_bytes(policy_id, a, 7, version=newer), None), (BOOT_OTHER, None, 0, 1)),
        ("another table size", (slot_bytes(policy_id, a, 7, n_q=n_q - 1), None), (BOOT_OTHER, None, 0, 1)),
        ("a voided commit", (void, None), fresh),
        ("both bad: corrupt and another's", (flip(good(a, 7), -1), other), (BOOT_CORRUPT, None, 0, 1)),
        ("both bad: another's and void", (other, void), (BOOT_OTHER, None, 0, 1)),
        ("both bad: void and corrupt", (None, corrupt), (BOOT_CORRUPT, None, 0, 1)),
        ("good, and a newer corrupt", (good(a, 7), flip(good(b, 8), byte)), (BOOT_RESTORED, a, 1, 8)),
        ("good, and a newer another's", (good(a, 7), slot_bytes(policy_id ^ 1, b, 8)), (BOOT_RESTORED, a, 1, 8)),
        ("two generations, slot 1 newer", (good(a, 7), good(b, 8)), (BOOT_RESTORED, b, 0, 9)),
        ("two generations, slot 0 newer", (good(a, 9), good(b, 8)), (BOOT_RESTORED, a, 1, 10)),
        ("two generations across seq's wrap", (good(a, 0xFFFF), good(b, 0)), (BOOT_RESTORED, b, 0, 1)),
        ("two good slots with one seq", (good(a, 8), good(b, 8)), (BOOT_RESTORED, a, 1, 9)),
    )]


def format_says(case: Case, store: Store, policy_id: int, n_q: int):
    """(boot source, table or None) the format's own decoder (:func:`bvq.verify.powerloss.expected_boot`)
    gives for the case's image: the cases' hand-written outcomes must agree with it."""
    return expected_boot(store.image(case.slots), store.stride, store.slot, policy_id, n_q)


def after_save(case: Case, store: Store, policy_id: int, table) -> bytes:
    """The store once the first save after boot has committed ``table``: the image with the
    case's next slot rewritten whole (header with the next seq, the table, the CRC, the commit),
    every other byte as it was."""
    img = bytearray(store.image(case.slots))
    at = case.next_slot * store.stride
    img[at:at + store.slot] = slot_bytes(policy_id, table, case.next_seq)
    return bytes(img)


def twin_table(policy: pf.Policy, board: Board, robot: RobotProfile, start, updates: int,
               codes: Callable[[int], tuple[int, int]], max_ticks: int = 200_000) -> list[int]:
    """The live table of a board that booted with ``start`` (None: the flash table) and has made
    ``updates`` updates since, by the tick twin (:mod:`bvq.pipeline.tick`): tick n reads ADC codes
    ``codes(n)``, no encoder edges, no contact (how the emulated boards run)."""
    pipe = policy.pipeline(board.target)
    q8 = quantize(policy.q).q8
    online = online_twin(policy, OnlineOptions(), q8, robot, pipe.target)
    online.learning.q = list(online.boot_q if start is None else start)
    s = tk.BoardState.start(odo_params(robot, pipe.target.pwm_max),
                            (round(robot.goal.x_mm), round(robot.goal.y_mm)), online)
    s.reset(0, 0)
    for n in range(max_ticks):
        if online.learning.updates >= updates:
            break
        left, right = codes(n)
        tk.tick(pipe, q8, s, left, right, 0, 0, 0)
    return online.learning.q
