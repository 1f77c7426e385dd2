"""What the learner's C twin is fed, and what :mod:`bvq.pipeline.learner` says it must answer.

Each part of a run is one command of ``harness/learn_main.c``: records in (a numpy structured
array, the command byte first) and the Python learner's answers out (the record the harness
writes back), so a run is their bytes end to end and its answer is sliced back the same way.

The inputs lean on the edges: table rows at or near +-32767 and -32768 (the saturation), rows of
one repeated value (ties), rewards up to +-(2^30 - 1) (the C's stated bound) and ones that put
the update's rounding within a step of its half, ``s2 = s``, generator states whose next top 16
bits sit at ``eps_q16 - 1``, ``eps_q16`` and ``eps_q16 + 1`` (found by inverting xorshift32).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bvq.pipeline import learner as fx

R_MAX = (1 << 30) - 1  #: the C's bound on a reward the update takes (bvq_learn.h)
M32 = np.uint64(0xFFFFFFFF)

R_IN = np.dtype([("cmd", "u1"), ("contact", "u1"), ("db", "<u2"), ("da", "<u2"), ("arrived", "u1")])
R_OUT = np.dtype([("r", "<i4")])
Q_IN = np.dtype([("cmd", "u1"), ("v", "<u4")])
Q_OUT = np.dtype([("root", "<u2")])
L_IN = np.dtype([("cmd", "u1"), ("op", "u1"), ("x", "<u2"), ("y", "<u2"), ("z", "u1")])
L_OUT = np.dtype([("a", "u1"), ("rng", "<u4"), ("updates", "<u4"), ("s", "<i2"), ("d", "<u2"),
                  ("contact", "u1"), ("v", "<i2")])
C_OUT = np.dtype([("q", "<i2"), ("action", "u1"), ("rng", "<u4")])


def c_in(n_actions: int) -> np.dtype:
    return np.dtype([("cmd", "u1"), ("t", "u1"), ("s", "<u2"), ("a", "u1"), ("r", "<i4"), ("s2", "<u2"),
                     ("rng", "<u4"), ("row_s", "<i2", (n_actions,)), ("row_s2", "<i2", (n_actions,))])


def table_out(n_q: int) -> np.dtype:
    return np.dtype([("q", "<i2", (n_q,))])


@dataclass
class Part:
    """One command's records: what goes in, what the Python learner answers."""

    kind: str  #: the summary row it counts in
    sent: np.ndarray
    want: np.ndarray


def variants(base: fx.LearnParams | None = None, seed: int = 0) -> list[fx.LearnParams]:
    """``base`` (a policy's own) and 16 more: alpha_shift 0..15, eps_q16 0, 65535, 3277 and 32768
    four times each, gamma 0 and 32767 among others, 1 to 16 actions (tables of <= 256 entries),
    rewards at the int16 extremes, progress from 0 to 255 / 2^0 per mm."""
    rng = np.random.default_rng(seed)
    acts = [1, 2, 3, 4, 5, 7, 16, 2, 3, 4, 6, 8, 2, 3, 4, 5]
    out = [base] if base is not None else []
    for k in range(16):
        na = acts[k]
        pick = lambda xs: int(xs[k % len(xs)])  # noqa: E731
        out.append(fx.LearnParams(
            n_states=int(rng.integers(1, 256 // na + 1)), n_actions=na, alpha_shift=k,
            gamma_q15=pick([32440, 0, 32767, 16384, int(rng.integers(0, 32768))]),
            eps_q16=pick([0, 65535, 3277, 32768]), r_step=int(rng.integers(-512, 257)),
            r_contact=pick([-32768, -5120, 0, int(rng.integers(-32768, 0))]),
            r_arrive=pick([32767, 2560, 0, int(rng.integers(0, 32768))]),
            prog_k=pick([131, 255, 0, 1, int(rng.integers(0, 256))]), prog_shift=15 - k,
            init_k=pick([0, 1, fx.Q_MAX // 127, int(rng.integers(2, 258))])))
    return out


def unxorshift(y: np.ndarray) -> np.ndarray:
    """The state whose xorshift32 is ``y`` (xorshift32 is a bijection of the uint32s)."""
    def undo(v, k, left):
        x = v.copy()
        for _ in range(32 // k + 1):
            x = v ^ (((x << np.uint64(k)) & M32) if left else (x >> np.uint64(k)))
        return x

    x = undo(y.astype(np.uint64), 5, True)
    return undo(undo(x, 17, False), 13, True).astype(np.uint32)


def _rows(g: np.random.Generator, n: int, k: int) -> np.ndarray:
    """Table rows: uniform int16, at the extremes, small, or one value repeated (ties)."""
    kind = g.random(n)[:, None]
    inset = g.integers(0, 400, (n, k))
    edge = np.where(g.random((n, k)) < 0.5, 32767 - inset, -32768 + inset)
    small = g.integers(-1024, 1025, (n, k))
    one = np.where(g.random(n) < 0.3, g.choice([-32768, 32767, 0], n), g.integers(-32768, 32768, n))
    tie = np.repeat(one[:, None], k, 1)
    full = g.integers(-32768, 32768, (n, k))
    return np.where(kind < 0.35, full, np.where(kind < 0.55, edge, np.where(kind < 0.85, small, tie)))


def _generators(g: np.random.Generator, n: int, eps: int) -> np.ndarray:
    """Generator states: uniform, 0 now and then, and ones whose next top half meets eps_q16."""
    top = np.clip(eps + g.integers(-1, 2, n), 0, 65535).astype(np.uint64)
    edge = unxorshift((top << np.uint64(16)) | g.integers(0, 65536, n).astype(np.uint64))
    kind = g.random(n)
    return np.where(kind < 0.75, g.integers(1, 1 << 32, n, dtype=np.uint64).astype(np.uint32),
                    np.where(kind < 0.76, np.uint32(0), edge))


def update_part(p: fx.LearnParams, n: int, g: np.random.Generator) -> Part:
    """``n`` random TD updates and choices ('C')."""
    k = p.n_actions
    c = np.zeros(n, c_in(k))
    c["cmd"], c["s"], c["a"] = ord("C"), g.integers(0, p.n_states, n), g.integers(0, k, n)
    c["s2"] = np.where(g.random(n) < 0.15, c["s"], g.integers(0, p.n_states, n))
    c["t"] = (g.random(n) < 0.25) * np.where(g.random(n) < 0.9, 1, g.integers(2, 256, n))
    c["row_s"], c["row_s2"] = _rows(g, n, k), _rows(g, n, k)
    c["rng"] = _generators(g, n, p.eps_q16)
    qsa = np.where(c["s"] == c["s2"], c["row_s2"][np.arange(n), c["a"]], c["row_s"][np.arange(n), c["a"]])
    boot = (p.gamma_q15 * c["row_s2"].max(axis=1).astype(np.int64)) >> 15
    step = 1 << p.alpha_shift
    near = qsa - np.where(c["t"] > 0, 0, boot) + g.integers(-step - 2, step + 3, n)  # around the rounding
    kind = g.random(n)
    r = np.where(kind < 0.35, g.integers(-4096, 4097, n),
                 np.where(kind < 0.55, g.integers(-(1 << 25), (1 << 25) + 1, n),
                          np.where(kind < 0.65, g.integers(-R_MAX, R_MAX + 1, n),
                                   np.where(kind < 0.7, g.choice([-R_MAX, R_MAX], n), near))))
    c["r"] = np.clip(r, -R_MAX, R_MAX)
    return Part("update", c, expect_updates(p, c))


def expect_updates(p: fx.LearnParams, c: np.ndarray) -> np.ndarray:
    """The Python learner on each 'C' record: write both rows, update, choose on s2."""
    k, q, out = p.n_actions, [0] * (p.n_states * p.n_actions), []
    for t, s, a, r, s2, rng, rs, rs2 in zip(*(c[f].tolist() for f in c.dtype.names[1:])):
        q[s * k:(s + 1) * k] = rs
        q[s2 * k:(s2 + 1) * k] = rs2
        v = fx.update(p, q, s, a, r, s2, t)
        out.append((v, *fx.choose(p, q, s2, rng)))
    return np.array(out, dtype=C_OUT)


def reward_part(p: fx.LearnParams, n: int, g: np.random.Generator) -> Part:
    """``n`` rewards ('R'): distances uniform, at 0 and 65535, or a few mm apart."""
    c = np.zeros(n, R_IN)
    c["cmd"] = ord("R")
    c["contact"] = (g.random(n) < 0.5) * g.integers(1, 256, n)
    c["arrived"] = (g.random(n) < 0.2) * g.integers(1, 256, n)
    db = g.integers(0, 65536, n)
    kind = g.random(n)
    c["db"] = np.where(kind < 0.2, g.choice([0, 65535], n), db)
    near = np.clip(db + g.integers(-9, 10, n), 0, 65535)
    c["da"] = np.where(kind < 0.4, g.choice([0, 65535], n), np.where(kind < 0.7, near, g.integers(0, 65536, n)))
    want = [fx.reward(p, bool(x), b, a, bool(y)) for x, b, a, y in
            zip(c["contact"].tolist(), c["db"].tolist(), c["da"].tolist(), c["arrived"].tolist())]
    return Part("reward", c, np.array(want, dtype=R_OUT))


def start_part(p: fx.LearnParams, tables: list[np.ndarray]) -> Part:
    """Each int8 table ('X') through start_table; the harness keeps the last for 'L' op 0."""
    n_q = p.n_states * p.n_actions
    c = np.zeros(len(tables), np.dtype([("cmd", "u1"), ("q8", "i1", (n_q,))]))
    c["cmd"] = ord("X")
    c["q8"] = np.array(tables).reshape(len(tables), n_q)
    want = [fx.start_table(p, t.reshape(p.n_states, p.n_actions).tolist()) for t in c["q8"]]
    return Part("reward", c, np.array([(w,) for w in want], dtype=table_out(n_q)))


def start_tables(p: fx.LearnParams, g: np.random.Generator, own: np.ndarray | None = None) -> list[np.ndarray]:
    """int8 tables: the export's range (-127..0), the whole -127..127, all -127, all 127, and last
    ``own`` (a policy's) or a random one, which the sequences then start from."""
    n_q = p.n_states * p.n_actions
    out = [g.integers(-127, 1, n_q), g.integers(-127, 128, n_q), np.full(n_q, -127), np.full(n_q, 127)]
    return out + [np.asarray(own).reshape(-1) if own is not None else g.integers(-127, 1, n_q)]


def isqrt_part(n_random: int, stride: int, g: np.random.Generator) -> Part:
    """isqrt ('Q') on the edges, every ``stride``-th k's k^2 - 1, k^2, k^2 + 1, and random uint32s."""
    ks = np.arange(0, 65536, stride, dtype=np.int64)
    sq = np.concatenate([ks * ks - 1, ks * ks, ks * ks + 1, [65535 * 65535 + d for d in (-1, 0, 1)]])
    edges = [0, 1, 2, 3, 4, (1 << 32) - 1, (1 << 32) - 2, 1 << 31, (1 << 31) - 1, 1 << 30, (1 << 30) - 1]
    v = np.concatenate([edges, sq[(sq >= 0) & (sq < 1 << 32)], g.integers(0, 1 << 32, n_random, dtype=np.uint64)])
    c = np.zeros(len(v), Q_IN)
    c["cmd"], c["v"] = ord("Q"), v
    return Part("isqrt", c, np.array([fx.isqrt32(x) for x in c["v"].tolist()], dtype=Q_OUT))


def _episode_ops(p: fx.LearnParams, g: np.random.Generator, d: int) -> tuple[list[tuple], int]:
    """One episode's ops: a begin, then decisions with contacts, pauses, pokes at the table's
    extremes and the goal's distance walking, jumping to 0 or 65535 (large progress rewards)."""
    ops = [(1, 0, 0, 0)]
    for _ in range(int(g.integers(5, 60))):
        for _ in range(int(g.integers(0, 4))):
            ops.append((2, 0, 0, int(g.integers(0, 256)) if g.random() < 0.3 else 0))
        if g.random() < 0.1:  # paused about one decision in ten
            ops.append((3, 0, 0, int(g.choice([1, 255])) if g.random() < 0.1 else 0))
        if g.random() < 0.05:
            v = int(g.choice([32767, -32768, 32767 - int(g.integers(0, 64)), -32768 + int(g.integers(0, 64))]))
            ops.append((5, int(g.integers(0, p.n_states * p.n_actions)), v & 0xFFFF, 0))
        jump = g.random()
        d = int(g.choice([0, 65535])) if jump < 0.05 else int(g.integers(0, 65536)) if jump < 0.1 else \
            min(65535, max(0, d + int(g.integers(-300, 301))))
        arrived = g.random() < 0.04
        ops.append((4, int(g.integers(0, p.n_states)), d, int(g.choice([1, 1, 1, 7])) if arrived else 0))
        if arrived:
            break
    return ops, d


def sequence_part(p: fx.LearnParams, n_decides: int, g: np.random.Generator, start: np.ndarray) -> list[Part]:
    """Episodes through the learner's state ('L'), from ``start`` (the last 'X' table), then the
    whole table ('Y') once: ``Learning.begin/see/decide`` and the paused flag, against C."""
    ops, d = [(0, 0, 0, 0)], 0
    while sum(op == 4 for op, *_ in ops) < n_decides:
        more, d = _episode_ops(p, g, d)
        ops += more
    rows = start.reshape(p.n_states, p.n_actions).tolist()
    lrn, out = fx.Learning(q=fx.start_table(p, rows)), []
    for op, x, y, z in ops:
        ps, pa, paused, v = lrn.s, lrn.a, lrn.paused, 0
        if op == 0:
            lrn = fx.Learning(q=fx.start_table(p, rows))
        elif op == 1:
            lrn.begin()
        elif op == 2:
            lrn.see(z)
        elif op == 3:
            lrn.paused = bool(z)
        elif op == 4:
            lrn.decide(p, x, y, bool(z))
            v = lrn.q[ps * p.n_actions + pa] if ps >= 0 and not paused else 0
        else:
            lrn.q[x] = v = y - 0x10000 if y & 0x8000 else y
        out.append((lrn.a, lrn.rng, lrn.updates, lrn.s, lrn.d, int(lrn.contact), v))
    c = np.zeros(len(ops), L_IN)
    c["cmd"] = ord("L")
    c["op"], c["x"], c["y"], c["z"] = np.array(ops, dtype=np.int64).T
    dump = np.zeros(1, np.dtype([("cmd", "u1")]))
    dump["cmd"] = ord("Y")
    return [Part("sequence", c, np.array(out, dtype=L_OUT)),
            Part("sequence", dump, np.array([(lrn.q,)], dtype=table_out(len(lrn.q))))]
