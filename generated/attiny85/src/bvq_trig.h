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

int16_t bvq_sin_q14(uint16_t a)
{
  uint8_t q = (uint8_t)(a >> 14);
  uint16_t r = a & 0x3FFFu;
  uint8_t i, f;
  int16_t lo, v;
  if (q & 1u) {
    r = (uint16_t)(16384u - r); /* mirror */
  }
  i = (uint8_t)(r >> 8);
  f = (uint8_t)r;
  lo = (int16_t)BVQ_RD16(&bvq_sin_t[i]);
  v = lo;
  if (f) {
    int16_t hi = (int16_t)BVQ_RD16(&bvq_sin_t[i + 1]);
    v = (int16_t)(lo + (int16_t)(
        ((uint32_t)(uint16_t)(hi - lo) * f) >> 8));
  }
  return (q & 2u) ? (int16_t)-v : v;
}

/* atan of r / 4096 for r = 0..4096: A[i] from
 * its anchor and the steps after it, then the
 * step's share of f / 64, an 8 x 8 product */
static uint16_t bvq_octant(uint16_t r)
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

/* floor(lo * 4096 / hi) for lo <= hi < 2^15: twelve
 * steps of restoring division, all in 16 bits (the
 * remainder stays below 2 hi < 2^16), where a
 * 32-bit division costs an AVR ~800 cycles */
static uint16_t bvq_ratio12(uint16_t lo, uint16_t hi)
{
  uint16_t r = 0, rem = lo;
  uint8_t k;
  if (lo == hi) {
    return 4096u;
  }
  for (k = 0; k < 12; k++) {
    rem <<= 1;
    r <<= 1;
    if (rem >= hi) {
      rem -= hi;
      r |= 1u;
    }
  }
  return r;
}

uint16_t bvq_atan2(int16_t dy, int16_t dx)
{
  uint16_t a, b, ang;
  if (dx < -32767) {
    dx = -32767;
  }
  if (dy < -32767) {
    dy = -32767;
  }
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

#endif /* BVQ_TRIG_H */
