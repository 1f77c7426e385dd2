/*
 * bvq_trig.h -- sin and atan2 on binary angles
 * (65536 = 360 deg), the twin of
 * bvq/pipeline/trig.py. Hand-written; the export
 * prints the two tables it reads before it:
 *   bvq_sin_t[65]   round(16384 sin(k pi / 128)),
 *                   a quarter wave, Q14
 *   bvq_atan_a[17]  A[4m], m = 0..16, where
 *                   A[k] = atan(k / 64) as a
 *                   binary angle
 *   bvq_atan_d[64]  A[k + 1] - A[k], bytes
 */
#ifndef BVQ_TRIG_H
#define BVQ_TRIG_H

#include "bvq_flash.h"

/* sin of a binary angle, Q14: T[i] + ((T[i+1] - T[i])
 * f >> 8), the step (0..402) split in bytes,
 * (hi 256 + lo) f >> 8 = hi f + (lo f >> 8), two
 * 8 x 8 products on an AVR, both knots in one
 * read; inlined where the odometry takes sin and
 * cos */
BVQ_INLINE int16_t bvq_sin_in(uint16_t a)
{
  uint8_t q = (uint8_t)(a >> 8);
  uint16_t r = a & 0x3FFFu;
  uint8_t f, sl, sh;
  int16_t v;
  if (q & 0x40u) {
    r = (uint16_t)(16384u - r); /* mirror */
  }
  f = (uint8_t)r;
  if (f) {
    uint32_t w = BVQ_RD_PAIR(&bvq_sin_t[r >> 8]);
    uint16_t st = (uint16_t)((uint16_t)(w >> 16)
        - (uint16_t)w);
    v = (int16_t)(uint16_t)w;
    sl = (uint8_t)st;
    sh = (uint8_t)(st >> 8);
    BVQ_BYTE(sl);
    BVQ_BYTE(sh);
    BVQ_BYTE(f);
    v = (int16_t)(v + (uint8_t)((uint16_t)(sl * f) >> 8)
        + (uint16_t)(sh * f));
  } else {
    v = (int16_t)BVQ_RD16(&bvq_sin_t[r >> 8]);
  }
  return (q & 0x80u) ? (int16_t)-v : v;
}

int16_t bvq_sin_q14(uint16_t a)
{
  return bvq_sin_in(a);
}

/* atan of r / 4096 for r = 0..4096: A[i] from
 * its anchor and the steps after it, then the
 * step's share of f / 64, an 8 x 8 product */
BVQ_INLINE uint16_t bvq_octant(uint16_t r)
{
  uint8_t i = (uint8_t)(r >> 6), f = r & 63u, j;
  uint16_t lo = BVQ_RD16(&bvq_atan_a[i >> 2]);
  for (j = (uint8_t)(i & ~3u); j < i; j++) {
    lo = (uint16_t)(lo + BVQ_RD8(&bvq_atan_d[j]));
  }
  if (!f) {
    return lo; /* i = 64 (r = 4096) ends here */
  }
  return (uint16_t)(lo + (uint16_t)((uint16_t)(
      (uint16_t)BVQ_RD8(&bvq_atan_d[i]) * f) >> 6));
}

/* one step of the restoring division below */
#define BVQ_DIV_STEP(q) do { \
    rem = (uint16_t)(rem << 1); \
    q = (uint8_t)(q << 1); \
    if (rem >= hi) { \
      rem = (uint16_t)(rem - hi); \
      q |= 1u; \
    } \
  } while (0)

/* floor(lo * 4096 / hi) for lo <= hi < 2^15: twelve
 * steps of restoring division, all in 16 bits (the
 * remainder stays below 2 hi < 2^16), where a
 * 32-bit division costs an AVR ~800 cycles;
 * unrolled, the quotient's 4 + 8 bits in two
 * bytes */
BVQ_INLINE uint16_t bvq_ratio12(uint16_t lo, uint16_t hi)
{
  uint16_t rem = lo;
  uint8_t qh = 0, ql = 0;
  if (lo == hi) {
    return 4096u;
  }
  BVQ_DIV_STEP(qh);
  BVQ_DIV_STEP(qh);
  BVQ_DIV_STEP(qh);
  BVQ_DIV_STEP(qh);
  BVQ_DIV_STEP(ql);
  BVQ_DIV_STEP(ql);
  BVQ_DIV_STEP(ql);
  BVQ_DIV_STEP(ql);
  BVQ_DIV_STEP(ql);
  BVQ_DIV_STEP(ql);
  BVQ_DIV_STEP(ql);
  BVQ_DIV_STEP(ql);
  return (uint16_t)((uint16_t)qh << 8 | ql);
}
#undef BVQ_DIV_STEP

/* atan2 for |dx|, |dy| <= 32767 (the odometry's
 * goal offsets are clamped so: no clamp again) */
BVQ_INLINE uint16_t bvq_atan2_in(int16_t dy, int16_t dx)
{
  uint16_t a, b, ang;
  a = (uint16_t)(dx < 0 ? -dx : dx);
  b = (uint16_t)(dy < 0 ? -dy : dy);
  if (!a && !b) {
    return 0u;
  }
  if (b <= a) {
    ang = bvq_octant(bvq_ratio12(b, a));
  } else {
    ang = (uint16_t)(16384u - bvq_octant(bvq_ratio12(a, b)));
  }
  if (dx < 0) {
    ang = (uint16_t)(32768u - ang);
  }
  if (dy < 0) {
    ang = (uint16_t)-ang;
  }
  return ang;
}

uint16_t bvq_atan2(int16_t dy, int16_t dx)
{
  if (dx < -32767) {
    dx = -32767;
  }
  if (dy < -32767) {
    dy = -32767;
  }
  return bvq_atan2_in(dy, dx);
}

#endif /* BVQ_TRIG_H */
