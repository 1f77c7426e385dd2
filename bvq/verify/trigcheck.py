"""``bvq_atan2`` over its whole input range and ``bvq_sin_q14`` over every angle, against
:mod:`bvq.pipeline.trig`.

All 2^32 (dy, dx) pairs are too many for the scalar reference, so a numpy twin of
``atan2_bam`` computes them 256 dx columns at a time; that twin is first checked against the
scalar reference, call by call, on a million random pairs and on every pair with |dx|, |dy| <= 300
(the octant edges, the zero, the -32768 clamp). The C harness streams its 8 GB of results
through a pipe, column by column.
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np

from bvq.errors import BvqError
from bvq.pipeline import trig

DY = np.arange(-32768, 32768, dtype=np.int32)


_OCT = np.array(trig.OCTANT, dtype=np.int32)  #: the octant interpolation, by the reference's own function


def atan2_np(dy: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """``trig.atan2_bam`` on arrays (any int arrays in, uint16 values out)."""
    dx = np.clip(dx, -trig.COORD_MAX, trig.COORD_MAX).astype(np.int32)
    dy = np.clip(dy, -trig.COORD_MAX, trig.COORD_MAX).astype(np.int32)
    a, b = np.abs(dx), np.abs(dy)
    low = b <= a
    lo, hi = np.minimum(a, b), np.maximum(np.maximum(a, b), 1)
    ang = _OCT[(lo << 12) // hi]
    ang = np.where(low, ang, 16384 - ang)
    ang = np.where(dx < 0, 32768 - ang, ang)
    ang = np.where(dy < 0, -ang, ang)
    ang[(a == 0) & (b == 0)] = 0
    return (ang & 0xFFFF).astype(np.uint16)


def self_check(n_random: int = 1_000_000, seed: int = 0) -> int:
    """Mismatches between the numpy twin and the scalar reference (0 expected)."""
    rng = np.random.default_rng(seed)
    dy, dx = rng.integers(-32768, 32768, n_random), rng.integers(-32768, 32768, n_random)
    sy, sx = (a.reshape(-1) for a in np.meshgrid(np.arange(-300, 301), np.arange(-300, 301)))
    dy, dx = np.concatenate([dy, sy, [-32768, 32767, -32768, 0]]), np.concatenate([dx, sx, [-32768, -32768, 0, 32767]])
    want = np.array([trig.atan2_bam(int(y), int(x)) for y, x in zip(dy.tolist(), dx.tolist())])
    return int((atan2_np(dy, dx) != want).sum())


def worst_error(columns: np.ndarray) -> float:
    """Largest |error| in binary-angle units against the exact angle, over the given dx columns."""
    worst = 0.0
    for dx in columns.tolist():
        got = atan2_np(DY, np.full_like(DY, dx)).astype(np.float64)
        exact = np.arctan2(DY.astype(np.float64), float(dx)) * 32768.0 / math.pi
        err = (got - exact + 32768.0) % 65536.0 - 32768.0
        if dx == 0:
            err[DY == 0] = 0.0
        worst = max(worst, float(np.abs(err).max()))
    return worst


def check_atan2(exe: Path, work: Path, columns: np.ndarray) -> tuple[int, int]:
    """(pairs checked, mismatches) of the C over every dy for each dx in ``columns``."""
    f = work / "atan.in"
    f.write_bytes(b"A" + np.uint32(len(columns)).tobytes() + columns.astype("<i2").tobytes())
    proc = subprocess.Popen([str(exe), str(f), "/dev/stdout"], stdout=subprocess.PIPE)
    bad = total = 0
    try:
        for start in range(0, len(columns), 256):
            block = columns[start:start + 256]
            raw = proc.stdout.read(len(block) * 65536 * 2)
            if len(raw) != len(block) * 65536 * 2:
                raise BvqError("atan2 harness ended early")
            got = np.frombuffer(raw, dtype="<u2").reshape(len(block), 65536)
            want = atan2_np(DY[None, :], block.astype(np.int32)[:, None])
            bad += int((got != want).sum())
            total += got.size
    finally:
        proc.stdout.close()
        if proc.wait() != 0:
            raise BvqError("atan2 harness failed")
    return total, bad


def check_sin(exe: Path, work: Path) -> int:
    f, out = work / "sin.in", work / "sin.out"
    f.write_bytes(b"N")
    subprocess.run([str(exe), str(f), str(out)], check=True)
    got = np.fromfile(out, dtype="<i2")
    want = np.array([trig.sin_q14(a) for a in range(65536)])
    return int((got != want).sum()) if len(got) == 65536 else 65536
