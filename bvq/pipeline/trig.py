"""Integer sine, cosine and atan2 on uint16 binary angles (65536 = 360 deg, counter-clockwise).

The board's odometry and its bearing to the goal need them with no float and no libm. Both are
a 65-entry table with linear interpolation, defined here once; ``bvq_sin``/``bvq_atan2`` in the
generated C are their line-for-line twins (``bvq verify`` checks atan2 over every int16 pair).

* ``sin_q14(a)``: Q14 (16384 = 1.0). Quadrant from the top two bits, the quarter mirrored in odd
  quadrants, then ``T[i] + ((T[i+1] - T[i]) * f >> 8)`` on the quarter's 14 bits (i = r >> 8,
  f = r & 255); ``T[k] = round(16384 sin(k pi / 128))``. cos(a) is ``sin_q14(a + 16384)``.
* ``atan2_bam(dy, dx)``: inputs clamped to -32767..32767; 0 for (0, 0). With a = |dx|,
  b = |dy|, the octant's ratio ``r = (min << 12) // max`` (0..4096, Q12) indexes
  ``A[k] = round(atan(k / 64) * 32768 / pi)`` as ``A[r >> 6] + ((A[(r >> 6) + 1] - A[r >> 6]) *
  (r & 63) >> 6)`` (no step past ``A[64]``: r = 4096 reads it exactly); b > a gives
  16384 - that; dx < 0 gives 32768 - that; dy < 0 its negation; all modulo 65536.
"""

from __future__ import annotations

import math

SIN_Q14 = tuple(int(math.floor(16384 * math.sin(k * math.pi / 128) + 0.5)) for k in range(65))
ATAN_BAM = tuple(int(math.floor(math.atan(k / 64) * 32768 / math.pi + 0.5)) for k in range(65))
#: |input| clamp of atan2: -32768 has no positive twin in int16
COORD_MAX = 32767


def sin_interp(a: int) -> int:
    """sin of a binary angle, Q14: the quarter-wave table, linear in between (the C's rule)."""
    a &= 0xFFFF
    q, r = a >> 14, a & 0x3FFF
    if q & 1:
        r = 16384 - r
    i, f = r >> 8, r & 0xFF
    v = SIN_Q14[i] if f == 0 else SIN_Q14[i] + (((SIN_Q14[i + 1] - SIN_Q14[i]) * f) >> 8)
    return -v if q & 2 else v


#: :func:`sin_interp` of every binary angle: the simulator runs the board's odometry every tick
SIN_ALL = tuple(sin_interp(a) for a in range(65536))


def sin_q14(a: int) -> int:
    """sin of a binary angle, Q14 (:func:`sin_interp`, looked up)."""
    return SIN_ALL[a & 0xFFFF]


def _octant(r: int) -> int:
    i, f = r >> 6, r & 63
    return ATAN_BAM[i] if f == 0 else ATAN_BAM[i] + (((ATAN_BAM[i + 1] - ATAN_BAM[i]) * f) >> 6)


#: :func:`_octant` of every ratio 0..4096 (the simulator runs the board's atan2 every tick)
OCTANT = tuple(_octant(r) for r in range(4097))


def atan2_bam(dy: int, dx: int) -> int:
    """Direction of (dx, dy) as a uint16 binary angle."""
    dx = -COORD_MAX if dx < -COORD_MAX else COORD_MAX if dx > COORD_MAX else dx
    dy = -COORD_MAX if dy < -COORD_MAX else COORD_MAX if dy > COORD_MAX else dy
    a = -dx if dx < 0 else dx
    b = -dy if dy < 0 else dy
    if a == 0 and b == 0:
        return 0
    if b <= a:
        ang = OCTANT[(b << 12) // a]
    else:
        ang = 16384 - OCTANT[(a << 12) // b]
    if dx < 0:
        ang = 32768 - ang
    if dy < 0:
        ang = -ang
    return ang & 0xFFFF
