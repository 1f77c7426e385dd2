"""An online-learning board's live table, read over its serial link into a policy file
(``bvq pull``).

The host asks for the learner's status (LEARN op 0): the board answers LEARN_STATUS with its
policy's id, the table's size and its update count, or, if it runs frozen firmware, nothing. Then
TABLE_REQ for every 16 entries; each TABLE carries the update count when it was sent, so a read
whose chunks disagree (the board learned meanwhile) is read again. A chunk that does not come (a
frame cut or refused by its CRC) is asked for again, a few times, then the pull fails.
"""

from __future__ import annotations

import time
from dataclasses import replace

from bvq.codegen.export import policy_sha
from bvq.errors import BvqError
from bvq.pipeline import learner as fx
from bvq.pipeline.policy import Policy
from bvq.telemetry import codec
from bvq.telemetry.fields import (BOOT_NAMES, HELLO, LEARN, LEARN_PAUSE, LEARN_RESUME, LEARN_STATUS,
                                  LEARN_STATUS_OP, TABLE, TABLE_ENTRIES, TABLE_REQ)

REPLY_S = 1.5  #: how long a frame's answer may take (a board that resets on open needs its boot)
TRIES = 3


class Puller:
    """Requests and answers on one link (:class:`bvq.telemetry.link.Link` or anything with
    ``read()`` and ``write()``)."""

    def __init__(self, link, reply_s: float = REPLY_S, tries: int = TRIES):
        self.link, self.reply_s, self.tries = link, reply_s, tries
        self.decoder = codec.StreamDecoder()
        self.hello: dict | None = None

    def _ask(self, frame: bytes, want, match) -> dict | None:
        """Send ``frame`` up to ``tries`` times; the values of the first ``want`` packet that ``match``."""
        for _ in range(self.tries):
            self.link.write(frame)
            deadline = time.monotonic() + self.reply_s
            while time.monotonic() < deadline:
                for p in self.decoder.feed(self.link.read()):
                    if p.message is HELLO:
                        self.hello = p.values
                    elif p.message is want and match(p.values):
                        return p.values
        return None

    def command(self, op: int) -> dict:
        v = self._ask(codec.encode(LEARN, {"op": op}), LEARN_STATUS, lambda v: v["of_op"] == op)
        if v is None:
            raise BvqError(self._silent())
        return v

    def _silent(self) -> str:
        why = (f"it sends HELLO (policy {self.hello['policy']:08x}) but no LEARN_STATUS: firmware exported "
               "without --online-learning" if self.hello else "is it running online-learning firmware "
               "(bvq export --online-learning) at this baud?")
        return f"the board did not answer a LEARN frame ({self.tries} tries, {self.reply_s:.1f} s each): {why}"

    def chunk(self, first: int) -> dict:
        v = self._ask(codec.encode(TABLE_REQ, {"first": first}), TABLE, lambda v: v["first"] == first)
        if v is None:
            s = self.decoder.stats
            raise BvqError(f"no TABLE for entries {first}..{first + TABLE_ENTRIES - 1} after {self.tries} tries "
                           f"({s.crc_errors} frames refused for their CRC, {s.malformed} cut or malformed): "
                           "the table was not read")
        return v

    def table(self, n_q: int) -> tuple[list[int], int]:
        """(the whole table, the update count all its chunks share); read again while they differ."""
        for _ in range(self.tries):
            chunks = [self.chunk(first) for first in range(0, n_q, TABLE_ENTRIES)]
            if any(c["n_q"] != n_q for c in chunks):
                raise BvqError(f"the board's TABLE frames say {chunks[0]['n_q']} entries, its status {n_q}")
            if len({c["updates"] for c in chunks}) == 1:
                q = [c[f"q{i}"] for c in chunks for i in range(TABLE_ENTRIES)][:n_q]
                return q, chunks[0]["updates"]
        raise BvqError(f"the table changed during each of {self.tries} reads (the board is learning): "
                       "pull with --pause")


def pull(link, policy: Policy, pause: bool = False, source: str = "") -> tuple[Policy, dict]:
    """``(the board's live table as a policy, its status)``: ``policy`` (the one the firmware was
    exported from: its id must be the board's) with ``q`` = table / 256; ``pause`` holds the
    learner still while the table is read (and lets it go on after, if it was running)."""
    pl = Puller(link)
    st = pl.command(LEARN_STATUS_OP)
    want, n_q = int(policy_sha(policy)[:8], 16), len(policy.q) * len(policy.q[0])
    if st["policy"] != want:
        raise BvqError(f"the board runs policy {st['policy']:08x}, not {want:08x} of --policy: give the policy "
                       "its firmware was exported from")
    if st["n_q"] != n_q:
        raise BvqError(f"the board's table has {st['n_q']} entries, the policy's {n_q}")
    was_paused = bool(st["flags"] & 1)
    if pause and not was_paused:
        pl.command(LEARN_PAUSE)
    try:
        q, updates = pl.table(n_q)
        end = pl.command(LEARN_STATUS_OP)  # the trim and floors as the table was read (held with --pause)
    finally:
        if pause and not was_paused:
            pl.command(LEARN_RESUME)
    info = {"learner": "fixed", "pulled_from": source, "updates": updates, "boot": BOOT_NAMES.get(st["boot"], "?"),
            "saves": st["saves"]}
    if st["flags"] & 4:
        info["table"] = "frozen"
    if end["flags"] & 8:
        info["trim"] = trim_info(end)
    if end["flags"] & 16:
        info["floor"] = floor_info(end)
    rows = fx.table_rows(len(policy.q[0]), q)
    return replace(policy, q=rows, training={**policy.training, "online": info}), st


def trim_info(st: dict) -> dict:
    """A LEARN_STATUS's wheel trim as ``training.online.trim`` (the shape bvq.learn.online.adapt
    writes: the trim and its constants)."""
    params = {"count_shift": st["trim_count_shift"], "duty_shift": st["trim_duty_shift"], "leak": st["trim_leak"],
              "step": st["trim_step"], "limit": st["trim_limit"]}
    return {"t": st["trim"], "params": params}


def floor_info(st: dict) -> dict:
    """A LEARN_STATUS's Sharp floor as ``training.online.floor`` (the shape bvq.learn.online.adapt
    writes: both estimates and ``asdict(FloorParams)``)."""
    params = {"nominal": st["floor_nominal"], "start": st["floor_start"], "low": st["floor_low"],
              "unit_shift": st["floor_unit_shift"], "adc_max": st["floor_adc_max"], "rail": st["floor_rail"]}
    return {"f": [st["floor_l"], st["floor_r"]], "params": params}
