"""``bvq verify --online-learning``: the learner's C twin (:mod:`bvq.codegen.learn`) against
:mod:`bvq.pipeline.learner`, bit for bit, on host gcc, avr-gcc in simavr and arm-none-eabi-gcc
in QEMU (one run per distinct compiler and emulator among the boards).

Each of the parameter sets of :func:`bvq.verify.learncases.variants` (the policy's own, then
alpha_shift 0..15 with eps_q16 0, 65535 and others) is rendered, built with
``harness/learn_main.c`` by each platform's runner (:mod:`bvq.verify.runners`) and fed one
stream: random updates with choices (the updated entry, the action, the generator), rewards and
start tables, episodes through the learner's state
(``bvq_learn_decide`` and the rest, then the whole table), and on the first set isqrt on the
edges, every k^2 - 1, k^2, k^2 + 1 and random uint32s. Every field of every record must match.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from bvq.boards import Board, all_boards
from bvq.codegen import learn
from bvq.pipeline import learner as fx
from bvq.pipeline import policy as pf
from bvq.pipeline.quantize import quantize
from bvq.verify import learncases as lc
from bvq.verify import runners
from bvq.verify.bitexact import emulated_boards as distinct_boards
from bvq.verify.rows import Row, skipped
from bvq.verify.runners import Run, Runner

EMULATED_MAX_Q = 256  #: table entries the emulated harness holds (the ATmega328P has 2 kB of RAM)
KINDS = {"update": "update + choose", "reward": "reward + start table", "sequence": "decide sequences",
         "isqrt": "isqrt"}

Renderer = Callable[[fx.LearnParams], dict]


@dataclass(frozen=True)
class LearnSizes:
    """Records per platform, over all parameter sets (isqrt's random ones on top of its edges)."""

    updates_host: int = 1_000_000
    updates_emulated: int = 10_000
    decides_host: int = 200_000
    decides_emulated: int = 4_000
    rewards_host: int = 200_000
    rewards_emulated: int = 2_000
    isqrt_host: int = 1_000_000
    isqrt_emulated: int = 10_000
    square_stride_emulated: int = 64  #: every this many k's squares (host: every k)
    seed: int = 0


def own_params(policy: pf.Policy) -> tuple[fx.LearnParams, np.ndarray]:
    """The learner a policy's board would run (default rewards) and its int8 start table."""
    qz = quantize(policy.q)
    q8 = np.array(qz.q8, dtype=np.int64)
    return fx.params(q8.shape[0], q8.shape[1], init_k=fx.init_k_for(qz.scales)), q8


def plan(sets: Sequence[fx.LearnParams], own: np.ndarray | None, sizes: LearnSizes,
         host: bool) -> list[list[lc.Part]]:
    """Each parameter set's parts, seeded: the same sizes give the same bytes."""
    n = len(sets)
    per = lambda h, e: max(1, -(-(h if host else e) // n))  # noqa: E731  (rounded up: at least the total)
    out = []
    for i, p in enumerate(sets):
        g = np.random.default_rng([sizes.seed, i])
        tables = lc.start_tables(p, g, own if i == 0 else None)
        parts = [lc.update_part(p, per(sizes.updates_host, sizes.updates_emulated), g),
                 lc.reward_part(p, per(sizes.rewards_host, sizes.rewards_emulated), g),
                 lc.start_part(p, tables),
                 *lc.sequence_part(p, per(sizes.decides_host, sizes.decides_emulated), g, tables[-1])]
        if i == 0:
            parts.append(lc.isqrt_part(sizes.isqrt_host if host else sizes.isqrt_emulated,
                                       1 if host else sizes.square_stride_emulated, g))
        out.append(parts)
    return out


class Tally:
    """Records and mismatches by kind, and the first mismatch seen."""

    def __init__(self) -> None:
        self.cases = dict.fromkeys(KINDS, 0)
        self.bad = dict.fromkeys(KINDS, 0)
        self.first: dict[str, str] = {}
        self.stats = dict.fromkeys(("saturated", "explored", "same_state", "rewards", "tables", "decides",
                                    "updates"), 0)

    def add(self, k: int, p: fx.LearnParams, parts: Sequence[lc.Part], raw: bytes) -> None:
        """Compare one parameter set's answer ``raw`` with its parts' expected records."""
        total = sum(len(part.want) * part.want.dtype.itemsize for part in parts)
        whole, off = len(raw) == total, 0  # a short or long answer: every record is out of step
        for part in parts:
            size = len(part.want) * part.want.dtype.itemsize
            got = np.frombuffer(raw[off:off + size].ljust(size, b"\xff"), dtype=part.want.dtype)
            off += size
            bad = np.full(len(part.want), not whole)
            for f in part.want.dtype.names:
                d = part.want[f] != got[f]
                bad |= d.reshape(len(d), -1).any(axis=1)
            self.cases[part.kind] += len(part.want)
            self.bad[part.kind] += int(bad.sum())
            if bad.any() and part.kind not in self.first:
                i = int(np.argmax(bad))
                self.first[part.kind] = (f"first mismatch: parameter set {k} ({p}), record {i}: in {part.sent[i]}, "
                                         f"C {got[i]}, Python {part.want[i]}"
                                         + ("" if whole else f" (the harness answered {len(raw)} of {total} bytes)"))
            self._count(p, part)

    def _count(self, p: fx.LearnParams, part: lc.Part) -> None:
        w, sent, st = part.want, part.sent, self.stats
        if part.kind == "update":
            st["saturated"] += int(np.isin(w["q"], (fx.Q_MIN, fx.Q_MAX)).sum())
            st["explored"] += int(((w["rng"] >> 16) < p.eps_q16).sum())
            st["same_state"] += int((sent["s"] == sent["s2"]).sum())
        elif part.kind == "reward":
            st["rewards" if "contact" in sent.dtype.names else "tables"] += len(w)
        elif part.kind == "sequence" and "updates" in w.dtype.names:
            st["decides"] += int((sent["op"] == 4).sum())
            st["updates"] += int(w["updates"][-1])

    def rows(self, check: str, target: str, sets: Sequence[fx.LearnParams], seconds: float,
             extra: str = "") -> list[Row]:
        s = self.stats
        span = lambda f: _span(sorted({getattr(p, f) for p in sets}))  # noqa: E731
        notes = {
            "update": (f"{len(sets)} parameter sets (alpha_shift {span('alpha_shift')}; eps_q16 {span('eps_q16')}); "
                       f"{s['saturated']:,} results saturated, {s['explored']:,} exploring choices, "
                       f"{s['same_state']:,} with s2 = s"),
            "reward": f"{s['rewards']:,} rewards over the whole uint16 distance range, {s['tables']} int8 start tables",
            "sequence": f"{s['decides']:,} decisions, {s['updates']:,} of them updates, then each whole table",
            "isqrt": "0, 1, 2^32 - 1 and other edges, k^2 and its neighbours, random uint32s",
        }
        out = []
        for kind, label in KINDS.items():
            if not self.cases[kind]:
                continue
            note = notes[kind] + (f"; {extra}" if kind == "update" and extra else "")
            note += f"; {self.first[kind]}" if kind in self.first else ""
            bad = self.bad[kind]
            out.append(Row(f"{check}, learner {label}", target, self.cases[kind], bad,
                           "ok" if bad == 0 else "FAIL", note))
        out[0].note += f"; {seconds:.1f} s with the Python twin's answers"
        return out


def _span(v: list[int]) -> str:
    """``0..15`` for a run of integers, else the values."""
    if len(v) > 2 and v == list(range(v[0], v[-1] + 1)):
        return f"{v[0]}..{v[-1]}"
    return ", ".join(map(str, v))


def _stream(parts: Sequence[lc.Part]) -> bytes:
    return b"".join(p.sent.tobytes() for p in parts) + b"\0"


def _write(render: Renderer, p: fx.LearnParams, d: Path) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    for name, text in render(p).items():
        (d / name).write_text(text)
    return d


def platform_run(runner: Runner, board: Board | None, work: Path) -> Callable[[Path, bytes], Run]:
    """``run(source folder, stream)`` of :func:`run_platform` on ``runner`` (``board`` None: host gcc)."""
    return lambda src, stream: runner.learner(board, src, stream, work)


def run_platform(check: str, target: str, run: Callable[[Path, bytes], Run],
                 sets: Sequence[fx.LearnParams], own: np.ndarray | None, sizes: LearnSizes, host: bool,
                 work: Path, render: Renderer, mhz: float = 0.0) -> list[Row]:
    """Every parameter set through one platform's ``run(source folder, stream)``, with the host's
    sizes or the emulators'; its time includes the Python learner's answers."""
    t0, tally, cycles = time.perf_counter(), Tally(), []
    for k, (p, parts) in enumerate(zip(sets, plan(sets, own, sizes, host))):
        raw, cyc = run(_write(render, p, work / f"set{k:02d}"), _stream(parts))
        tally.add(k, p, parts, raw)
        cycles.append(cyc)
    cyc = np.concatenate(cycles)
    extra = (f"bvq_learn_update + choose {int(cyc.min())}-{int(cyc.max())} cycles "
             f"({cyc.min() / mhz:.1f}-{cyc.max() / mhz:.1f} us at {mhz:.0f} MHz)") if len(cyc) and mhz else ""
    return tally.rows(check, target, sets, time.perf_counter() - t0, extra)


def emulated_boards() -> list[Board]:
    """One board per distinct (compiler, emulator) among those that can learn online (a store
    for the table: not the ATtiny85, whose 512 B of RAM hold no learner, and in whose simavr
    core the learner's harness crashed): the Uno and the Nano share the ATmega328P."""
    return distinct_boards([b for b in all_boards() if b.nv is not None])


def verify_learner(policy: pf.Policy | None = None, sizes: LearnSizes = LearnSizes(), work: Path | None = None,
                   host: bool = True, boards: Sequence[Board] | None = None,
                   render: Renderer | None = None) -> list[Row]:
    """The rows of host gcc (unless not ``host``) and each of ``boards`` (default: every distinct
    emulated one) whose tools are installed; a skipped row names what is not. ``render`` makes the
    C under test (default :func:`bvq.codegen.learn.render_learn`; a test plants a bug through it)."""
    render = render or learn.render_learn
    base, own = own_params(policy) if policy is not None else (None, None)
    sets = lc.variants(base, sizes.seed)
    # the emulated harness holds small tables only: a policy's larger one is checked on the host
    small = [p for p in sets if p.n_states * p.n_actions <= EMULATED_MAX_Q]
    own_small = own if base is not None and small[0] is base else None
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="bvq-learn-") as tmp:
        work = Path(work or tmp)
        work.mkdir(parents=True, exist_ok=True)
        if host and (m := runners.host_runner().missing()):
            rows.append(skipped("host gcc, learner", "any", m))
        elif host:
            rows += run_platform("host gcc", "any", platform_run(runners.host_runner(), None, work), sets, own, sizes, True,
                                 work / "host", render)
        for b in emulated_boards() if boards is None else boards:
            r = runners.runner_for(b)
            if m := r.missing(b):
                rows.append(skipped(f"{b.core_cc.cc}, {b.emulator.kind}, learner", b.name, m))
                continue
            rows += run_platform(r.label(b), b.name, platform_run(r, b, work), small, own_small, sizes, False,
                                 work / b.name, render, b.target.f_cpu_hz / 1e6)
    return rows
