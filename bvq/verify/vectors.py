"""The inputs of the decision checks and the row of their answers: boundary and random vectors
(see :mod:`bvq.verify.bitexact`), the harness's vector and sequence files, and the comparison
with the array shortcut. Every runner and every check reads them from here.
"""

from __future__ import annotations

import struct

import numpy as np

from bvq.pipeline.spec import Pipeline
from bvq.verify.expected import Shortcut, compare
from bvq.verify.rows import Row


def flag_values(p: Pipeline) -> list[int]:
    return [0, 1] if p.encoder.reads_contact else [0]


def bearing_edges(p: Pipeline) -> list[int]:
    """First and last angle of every sector of every bearing feature (just 0 without one)."""
    out = {0}
    for f in p.encoder.features:
        if f.is_bearing:
            w = 65536 // f.sectors
            for k in range(f.sectors):
                lo = (k * w - w // 2) & 0xFFFF
                out.update((lo, (lo + w - 1) & 0xFFFF))
    return sorted(out)


def boundary_codes(p: Pipeline, mm: np.ndarray) -> list[int]:
    """ADC codes where a stage's output changes, each with its neighbours, plus the rails; ``mm``
    is one distance per code, or one row per sensor (:attr:`Shortcut.sides`: their union)."""
    top = p.target.adc_max
    codes = {0, 1, top - 1, top}
    for k in range(65):
        c = k << p.lut_shift
        codes.update(x for x in (c - 1, c, c + 1) if 0 <= x <= top)
    edges = {e for f in p.encoder.features for e in f.edges}
    if p.reflex_gain_q8:
        edges.add(p.reflex_range_mm)
    for side in np.atleast_2d(mm):
        for c in range(top):
            a, b = int(side[c]), int(side[c + 1])
            if any(min(a, b) < e <= max(a, b) for e in edges):
                codes.update((c, c + 1))
    return sorted(codes)


def boundary_vectors(p: Pipeline, mm: np.ndarray) -> np.ndarray:
    codes = boundary_codes(p, mm)
    bears, flags = bearing_edges(p), flag_values(p)
    grid = np.array(np.meshgrid(codes, codes, bears, flags, indexing="ij")).reshape(4, -1).T
    return grid.astype(np.int64)


def edge_vectors(p: Pipeline, mm: np.ndarray) -> np.ndarray:
    """Each boundary code on each side, against a rotating partner boundary code, at every
    sector edge and flag value: every edge is met, in ~1/100 of the full cross product."""
    codes = boundary_codes(p, mm)
    out = []
    for i, c in enumerate(codes):
        for j, b in enumerate(bearing_edges(p)):
            partner = codes[(i * 7 + j * 13 + 1) % len(codes)]
            for f in flag_values(p):
                out += [(c, partner, b, f), (partner, c, b, f)]
    return np.array(out, dtype=np.int64)


def mixed_vectors(p: Pipeline, sc: Shortcut, n_random: int, seed: int, cross: bool = True) -> np.ndarray:
    """Boundary vectors (full cross product, or :func:`edge_vectors`) then seeded random ones."""
    rng = np.random.default_rng(seed)
    b = boundary_vectors(p, sc.sides) if cross else edge_vectors(p, sc.sides)
    r = np.stack([rng.integers(0, p.target.adc_max + 1, n_random), rng.integers(0, p.target.adc_max + 1, n_random),
                  rng.integers(0, 65536, n_random), rng.integers(0, 256, n_random)], axis=1)
    return np.concatenate([b, r]).astype(np.int64)


def vector_file(v: np.ndarray) -> bytes:
    rec = np.zeros(len(v), dtype=[("l", "<u2"), ("r", "<u2"), ("b", "<u2"), ("f", "u1")])
    rec["l"], rec["r"], rec["b"], rec["f"] = v[:, 0], v[:, 1], v[:, 2], v[:, 3]
    return b"V" + struct.pack("<I", len(v)) + rec.tobytes()


def expect(sc: Shortcut, v: np.ndarray) -> dict[str, np.ndarray]:
    return sc.decide(v[:, 0], v[:, 1], v[:, 2], v[:, 3])


def row_from(sc: Shortcut, v: np.ndarray, got: np.ndarray, check: str, note: str, target: str = "") -> Row:
    """The row of a vector check: ``got`` against the shortcut's answers for ``v``."""
    where = f"{target or sc.p.target.name} ({sc.p.target.adc_bits}-bit)"
    if len(got) != len(v):
        return Row(check, where, len(v), len(v), "FAIL", f"harness returned {len(got)} of {len(v)} records")
    mask = compare(expect(sc, v), got)
    bad = int(mask.sum())
    if bad:
        note += f"; first mismatch at {tuple(int(x) for x in v[int(np.argmax(mask))])}"
    return Row(check, where, len(v), bad, "ok" if bad == 0 else "FAIL", note)


def sequence_file(seq: np.ndarray) -> bytes:
    """Tick records (:data:`bvq.verify.sequences.RECORD_IN`) as the vector harness reads them."""
    return b"S" + np.uint32(len(seq)).tobytes() + seq.tobytes()
