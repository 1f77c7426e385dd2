"""The board's whole tick against its twin: random tick sequences through ``bvq_sense``,
``bvq_decide`` and ``bvq_settle`` in C and through :mod:`bvq.pipeline.tick` in Python.

A sequence is a run of episodes. Each starts with ``bvq_reset`` at random counter baselines and
``bvq_set_goal`` somewhere near (so the closest-approach arrival fires) or far, with int16
extremes now and then; then ticks whose encoder counters move at a per-segment random speed
(beyond the clamp too, and across the uint16 wrap), whose ADC codes are random with stretches at
the rails (so the guard trips and clears), stretches all near or all far (so the memory's
counters run down to 0 and restart: every value of both), and whose flags are any byte. Every
output field of every tick must match: bearing, pose, mm, state, action, driven duties, fault,
arrival, memory counters.

With online learning (``SeqContext(..., learn=LearnParams)``) the board's learner runs in the tick
(:class:`bvq.pipeline.tick.Online`): each tick also compares its generator, update count and the
state of its decision; the learner is paused, resumed and now and then reset between segments, and
its whole table is compared at the end of every episode. With the wheel trim (``trim=TrimParams``)
each tick also compares the trim and its window (t, the four leaky sums, the window's start
counts and duty sums; the driven duties are the tick's own): then half the segments drive forward
with the motors' ratio (0.6 to 1.4, drawn again for 15 % of the episodes; and a jitter), so that
windows count and the trim walks both ways and into its limits. With the Sharp floor
(``floor=FloorParams``) each tick also compares the codes the LUT read and both floors' ``f`` and
``c``; then a segment now and then dwells on floor values (below the estimate, at it, under
``low``), and the sequence takes turns: 1,000-2,000 ticks as any, then 6,000-12,000 whose every
reading lies above ``start``, their goals mostly far and no RESET (so the window counts wrap and
``f`` rises back); such a stretch begins with a RESET and a dip just under ``start``. The far
codes stay far to the memory after the correction, whatever ``f``.
"""

from __future__ import annotations

import numpy as np

from bvq.codegen.core import near_code
from bvq.pipeline import learner as fx
from bvq.pipeline import tick as tk
from bvq.pipeline.sensor_floor import FloorParams
from bvq.pipeline.trim import TrimParams
from bvq.pipeline.odometry import OdoParams
from bvq.pipeline.spec import Pipeline
from bvq.verify.rows import Row

RECORD_IN = np.dtype([("op", "u1"), ("a", "<u2"), ("b", "<u2"), ("c", "<u2"), ("d", "<u2"), ("f", "u1")])
RECORD_OUT = np.dtype([("bearing", "<u2"), ("x", "<i2"), ("y", "<i2"), ("heading", "<u2"), ("mm_l", "<u2"),
                       ("mm_r", "<u2"), ("state", "<u2"), ("action", "u1"), ("pwm_l", "<i2"), ("pwm_r", "<i2"),
                       ("fault", "u1"), ("arrived", "u1"), ("mem_l", "u1"), ("mem_r", "u1")])
#: an online-learning tick: the learner's generator, update count and the state of its decision
RECORD_LEARN = np.dtype(RECORD_OUT.descr + [("rng", "<u4"), ("updates", "<u4"), ("learn_s", "<i2")])
#: with the wheel trim: its state after the tick (bvq_trim_t's members, in order)
TRIM_FIELDS = ("t", "cl", "cr", "ul", "ur", "at_l", "at_r", "sum_l", "sum_r")
RECORD_TRIM = np.dtype(RECORD_LEARN.descr + [(f"trim_{n}", "<i2" if n in ("t", "sum_l", "sum_r") else "<u2")
                                             for n in TRIM_FIELDS])
#: with the Sharp floor: the codes the LUT read, then both floors' estimates and window counts
RECORD_FLOOR = [("code_l", "<u2"), ("code_r", "<u2"), ("floor_fl", "u1"), ("floor_fr", "u1"), ("floor_cl", "u1"),
                ("floor_cr", "u1")]
OP_TICK, OP_RESET, OP_GOAL, OP_LEARN, OP_TABLE = 0, 1, 2, 3, 4


def _learner_ops(rng: np.random.Generator, reset: bool = True) -> list[tuple]:
    """Between two segments: pause or resume the learner now and then, rarely reset it (unless
    not ``reset``: a stretch that lets the Sharp floor's windows count up)."""
    r = rng.random()
    op = tk.PAUSE if r < 0.08 else tk.RESUME if r < 0.3 else tk.RESET if r < 0.31 and reset else 0
    return [(OP_LEARN, op, 0, 0, 0, 0)] if op else []


def _speeds(odo: OdoParams, rng: np.random.Generator, ratio: float | None) -> tuple[np.ndarray, bool]:
    """A segment's counts per tick, per side: any (beyond the clamp too, now and then far beyond),
    or with a motor ``ratio`` half the time: both wheels forward, the left ``ratio`` times the right
    (then True: the robot drives on)."""
    if ratio is not None and rng.random() < 0.5:
        right = int(rng.integers(1, odo.dmax + 1))
        return np.array([max(1, round(right * ratio)), right]), True
    wild = rng.random() >= 0.9
    return (rng.integers(-30000, 30000, 2) if wild else rng.integers(-odo.dmax - 8, odo.dmax + 9, 2)), False


#: a high stretch begins with its floors reset and dipped to at least this many units under start,
#: so that they can rise and its far codes are still far after the correction
HIGH_DIP = 3


def _floor_codes(fp: FloorParams, rng: np.random.Generator, adc: np.ndarray, high: bool, dip: bool) -> np.ndarray:
    """A tick's codes for the floor: in a ``high`` stretch none at or under ``start`` (rails
    stay rails), its dip at ``start - HIGH_DIP`` .. ``start``; else in a ``dip`` segment floor
    values (``low`` - 4 .. ``start`` + 4 units)."""
    us, rail = fp.unit_shift, fp.rail
    if dip:
        lo, hi = (fp.start - HIGH_DIP, fp.start + 1) if high else (max(0, fp.low - 4), fp.start + 5)
        return rng.integers(lo << us, hi << us, 2)
    if high:
        real = (adc > rail) & (adc < fp.adc_max - rail)
        return np.where(real, np.maximum(adc, (fp.start + 1) << us), adc)
    return adc


def _far(fp: FloorParams | None, near: int, high: bool) -> tuple[int, int]:
    """The far regime's codes [lo, hi), far to the memory after the floor's correction too (in a
    high stretch ``f`` stays within ``HIGH_DIP`` of ``start``; else it may be anywhere down to
    ``low``, which moves a code up by at most ``nominal - low`` units)."""
    if fp is None:
        return near, near
    us = fp.unit_shift
    lo = (fp.start + 1) << us if high else fp.rail + 1
    hi = near + ((fp.start - HIGH_DIP - fp.nominal) << us) if high else near - ((fp.nominal - fp.low) << us)
    return lo, max(lo + 1, hi)


def _episode(p: Pipeline, odo: OdoParams, rng: np.random.Generator, n: int, near: int,
             learn: bool = False, ratio: float | None = None, floor: FloorParams | None = None,
             high: int = 0) -> list[tuple]:
    """One episode; ``near``: the least ADC code the memory reads as near; ``learn``: with the
    learner's commands between segments and its table at the end; ``ratio``: the motors';
    ``floor``: the Sharp floor's, ``high`` a stretch above its start (2: its first episode, which
    resets the learner and dips; :func:`_floor_codes`)."""
    top = p.target.adc_max
    rail = top >> tk.RAIL_SHIFT
    lo, hi = _far(floor, near, bool(high))
    base = rng.integers(0, 65536, 2)
    out = [(OP_RESET, 0, 0, int(base[0]), int(base[1]), 0)]
    g = rng.integers(-2 * odo.zone_mm - 50, 2 * odo.zone_mm + 50, 2) if rng.random() < 0.8 else \
        rng.choice([-32768, -32767, -20000, 0, 20000, 32767], 2)
    if high and rng.random() < 0.7:  # mostly far, so that the board decides on and the floor's windows count
        g = rng.choice([-20000, 20000], 2)
    out.append((OP_GOAL, int(g[0]) & 0xFFFF, int(g[1]) & 0xFFFF, 0, 0, 0))
    cl, cr = int(base[0]), int(base[1])
    if high == 2:
        out.append((OP_LEARN, tk.RESET, 0, 0, 0, 0))
    i = 0
    while i < n:
        seg = int(rng.integers(5, 60))
        speed, driving = _speeds(odo, rng, ratio)
        regime = rng.random()
        if driving and rng.random() < 0.7:  # nothing near: the duties drive forward
            regime = 0.2
        if learn:
            out += _learner_ops(rng, not high)
        dip = floor is not None and (rng.random() < 0.08 and not high or high == 2 and i == 0)
        for _ in range(min(seg, n - i)):
            jit = rng.integers(-2, 3, 2)
            cl, cr = (cl + int(speed[0] + jit[0])) & 0xFFFF, (cr + int(speed[1] + jit[1])) & 0xFFFF
            if regime < 0.1:  # at a rail
                adc = rng.choice([0, rail, rail + 1, top - rail - 1, top - rail, top, top // 2], 2)
            elif regime < 0.35:  # far on both sides: the memory runs down
                adc = rng.integers(rail + 1, max(rail + 2, near), 2) if floor is None else rng.integers(lo, hi, 2)
            elif regime < 0.45:  # near on one side, or both, around the threshold
                adc = rng.integers(max(0, near - 3), min(top, near + 3) + 1, 2)
            else:
                adc = rng.integers(0, top + 1, 2)
            if floor is not None:
                adc = _floor_codes(floor, rng, adc, high, dip)
            out.append((OP_TICK, int(adc[0]), int(adc[1]), cl, cr, int(rng.integers(0, 256))))
            i += 1
    return out + ([(OP_TABLE, 0, 0, 0, 0, 0)] if learn else [])


def random_sequence(p: Pipeline, odo: OdoParams, n_ticks: int, seed: int, near: int | None = None,
                    learn: bool = False, trim: bool = False, floor: FloorParams | None = None) -> np.ndarray:
    """About ``n_ticks`` ticks in episodes of 20-400 ticks (with ``floor``, 1,000-2,000 ticks as
    any, then 6,000-12,000 above its start with goals mostly far, and again)."""
    rng = np.random.default_rng(seed)
    recs: list[tuple] = []
    ticks, ratio, high, turn = 0, None, False, 0
    while ticks < n_ticks:
        n = int(rng.integers(20, 401))
        if trim and (ratio is None or rng.random() < 0.15):  # the robot's motors, now and then another's
            ratio = float(rng.uniform(0.6, 1.4))
        entered = False
        if floor is not None and ticks >= turn:  # 1,000-2,000 ticks as any, then 6,000-12,000 above start
            high = not high if ticks else False
            entered = high
            turn = ticks + int(rng.integers(6000, 12001) if high else rng.integers(1000, 2001))
        recs += _episode(p, odo, rng, n, p.target.adc_max // 2 if near is None else near, learn, ratio, floor,
                         (2 if entered else 1) if high else 0)
        ticks += n
    return np.array(recs, dtype=RECORD_IN)


def reference(p: Pipeline, q8, odo: OdoParams, goal: tuple[int, int], seq: np.ndarray,
              learn: fx.LearnParams | None = None, trim: TrimParams | None = None,
              floor: FloorParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """What :mod:`bvq.pipeline.tick` gives for ``seq``: (every tick's record, every table dumped)
    (the harness starts from ``bvq_reset(0, 0)`` and the export's goal, as the board does at
    power-up; with ``learn``, from its learner at boot, ``trim``, its wheel trim, and ``floor``, its
    Sharp floor: the codes the LUT read are ``fix`` of the raw ones with the floors the tick left,
    which ``Online.read`` returned)."""
    on = tk.Online.start(learn, q8, trim, floor) if learn is not None else None
    w = on.trim if on is not None else None
    s = tk.BoardState.start(odo, goal, on)
    rows, tables = [], []
    for op, a, b, c, d, f in seq.tolist():
        if op == OP_RESET:
            s.reset(c, d)
        elif op == OP_GOAL:
            s.odo.set_goal(a - 0x10000 if a >= 0x8000 else a, b - 0x10000 if b >= 0x8000 else b)
        elif op == OP_LEARN:
            on.command(a)
        elif op == OP_TABLE:
            tables.append(list(on.learning.q))
        else:
            o = tk.tick(p, q8, s, a, b, c, d, f)
            x, y, h = o.pose
            dd = o.decision
            rows.append((o.bearing, x, y, h, dd.mm_left, dd.mm_right, dd.state, dd.action, o.driven[0], o.driven[1],
                         int(o.fault), int(o.arrived), *o.memory)
                        + ((on.learning.rng, on.learning.updates, on.learning.s) if on else ())
                        + (tuple(getattr(w, n) for n in TRIM_FIELDS) if trim else ())
                        + (_floor_row(on, a, b) if floor else ()))
    return np.array(rows, dtype=record(learn, trim, floor)), _tables(tables, learn)


def _floor_row(on: tk.Online, adc_l: int, adc_r: int) -> tuple:
    fp, fl = on.fp, on.floor
    return (fl.fix(fp, 0, adc_l), fl.fix(fp, 1, adc_r), *fl.f, *fl.c)


def record(learn, trim, floor=None) -> np.dtype:
    """A tick's record: the core's, the learner's, the wheel trim's, the Sharp floor's."""
    rec = RECORD_TRIM if learn is not None and trim is not None else RECORD_LEARN if learn is not None else RECORD_OUT
    return np.dtype(rec.descr + RECORD_FLOOR) if learn is not None and floor is not None else rec


def split(seq: np.ndarray, raw: bytes, learn: fx.LearnParams | None,
          trim: TrimParams | None = None, floor: FloorParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A harness's answer to ``seq`` as (tick records, tables), in the order of its ops; a
    short answer gives what it holds."""
    rec = record(learn, trim, floor)
    n_q = learn.n_states * learn.n_actions if learn is not None else 0
    parts: dict[int, list[bytes]] = {OP_TICK: [], OP_TABLE: []}
    off = 0
    for op in seq["op"].tolist():
        size = rec.itemsize if op == OP_TICK else 2 * n_q if op == OP_TABLE else 0
        if off + size > len(raw):
            break
        if size:
            parts[op].append(raw[off:off + size])
        off += size
    ticks, tables = parts[OP_TICK], parts[OP_TABLE]
    return np.frombuffer(b"".join(ticks), dtype=rec), _tables(np.frombuffer(b"".join(tables), dtype="<i2"), learn)


def _tables(values, learn: fx.LearnParams | None) -> np.ndarray:
    """Tables as rows of ``n_q`` int16 entries (none without a learner)."""
    n_q = learn.n_states * learn.n_actions if learn is not None else 0
    return np.asarray(values, dtype="<i2").reshape(-1, n_q) if n_q else np.zeros((0, 0), "<i2")


def mismatches(want: np.ndarray, got: np.ndarray) -> tuple[int, int | None]:
    """(records that differ in any field, index of the first), or everything if the lengths differ."""
    if len(want) != len(got):
        return len(want), 0
    bad = np.zeros(len(want), dtype=bool)
    for name in want.dtype.names or ():
        bad |= want[name] != got[name]
    if want.dtype.names is None and want.size:  # tables: one row each
        bad = (want != got).any(axis=1)
    n = int(bad.sum())
    return n, (int(np.argmax(bad)) if n else None)


class SeqContext:
    """One pipeline, table and odometry (and learner): the reference's answers for any sequence."""

    def __init__(self, p: Pipeline, q8, odo: OdoParams, goal: tuple[int, int], robot_name: str,
                 learn: fx.LearnParams | None = None, trim: TrimParams | None = None,
                 floor: FloorParams | None = None):
        self.p, self.q8, self.odo, self.goal, self.robot_name, self.learn = p, q8, odo, goal, robot_name, learn
        self.trim = trim if learn is not None else None
        self.floor = floor if learn is not None else None
        #: the least ADC code the memory reads as near (the sequences dwell on either side of it)
        self.near = near_code(p, p.memory.near_mm) if p.memory else p.target.adc_max // 2

    def sequence(self, n_ticks: int, seed: int) -> np.ndarray:
        return random_sequence(self.p, self.odo, n_ticks, seed, self.near, self.learn is not None,
                               self.trim is not None, self.floor)

    def expected(self, seq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return reference(self.p, self.q8, self.odo, self.goal, seq, self.learn, self.trim, self.floor)

    def answer(self, seq: np.ndarray, raw: bytes) -> tuple[np.ndarray, np.ndarray]:
        return split(seq, raw, self.learn, self.trim, self.floor)


def row(ctx: SeqContext, want: tuple[np.ndarray, np.ndarray], got: tuple[np.ndarray, np.ndarray], check: str,
        target: str) -> Row:
    (wt, wq), (gt, gq) = want, got
    bad, first = mismatches(wt, gt)
    bad_q, first_q = mismatches(wq, gq)
    note = (f"{len(wt):,} ticks ({int(wt['arrived'].sum()):,} arrived, {int(wt['fault'].sum()):,} in fault), "
            f"{'open-loop' if ctx.odo.open_loop else 'encoder'} odometry")
    if ctx.p.memory:
        n = ctx.p.memory.hold + 1
        note += (f"; memory counters: {len(np.unique(wt['mem_l']))} and {len(np.unique(wt['mem_r']))} "
                 f"of {n} values")
    if ctx.learn is not None:
        steps = np.diff(wt["updates"].astype(np.int64)) if len(wt) else np.zeros(0)
        arrivals = int((np.diff(wt["arrived"].astype(np.int64)) > 0).sum()) if len(wt) else 0
        note += (f"; learner: {int((steps > 0).sum()):,} updates, {arrivals:,} arrivals (terminal), generator and "
                 f"decision state every tick, {len(wq)} whole tables ({bad_q} differ)")
    if ctx.trim is not None:
        note += "; " + trim_note(wt)
    if ctx.floor is not None:
        note += "; " + floor_note(wt, ctx.floor.start)
    if bad:
        note += f"; first mismatch at tick {first}"
    if bad_q:
        note += f"; first table mismatch at episode {first_q}"
    total = bad + bad_q
    return Row(check, f"{target} ({ctx.p.target.adc_bits}-bit)", len(wt), total, "ok" if total == 0 else "FAIL",
               note)


def trim_note(ticks: np.ndarray) -> str:
    """What the wheel trim's records covered: its steps each way, its range, its limits."""
    t = ticks["trim_t"].astype(np.int64)
    d = np.diff(t) if len(t) else np.zeros(0, np.int64)
    top = int(np.abs(t).max()) if len(t) else 0
    return (f"wheel trim every tick: {int((d > 0).sum()):,} steps up, {int((d < 0).sum()):,} down, "
            f"t {int(t.min()) if len(t) else 0}..{int(t.max()) if len(t) else 0} "
            f"({int((np.abs(t) == top).sum()):,} ticks at |t| = {top})")


def floor_note(ticks: np.ndarray, start: int) -> str:
    """What the Sharp floor's records covered: its falls and rises (from ``start``, where the
    board boots), its range, the window counts that wrapped."""
    parts = []
    for side in "lr":
        f = ticks[f"floor_f{side}"].astype(np.int64)
        d = np.diff(f, prepend=start)
        lo, hi = (int(f.min()), int(f.max())) if len(f) else (0, 0)
        parts.append(f"{side} {int((d < 0).sum()):,} falls, {int((d == 1).sum()):,} rises, f {lo}..{hi}")
    wraps = sum(int((np.diff(ticks[f"floor_c{side}"].astype(np.int64)) == -255).sum()) for side in "lr")
    return f"Sharp floor every tick ({'; '.join(parts)}; {wraps:,} window counts wrapped)"
