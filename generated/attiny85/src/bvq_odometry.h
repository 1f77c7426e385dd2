/*
 * bvq_odometry.h -- one tick of the pose estimate
 * from the wheels, the twin of
 * bvq/pipeline/odometry.py. Hand-written; it
 * reads the BVQ_ODO_* constants and bvq_odo_t of
 * bvq_policy.h and the sine of bvq_trig.h.
 */
#ifndef BVQ_ODOMETRY_H
#define BVQ_ODOMETRY_H

#include "bvq_policy.h"
#include "bvq_trig.h"

/* v >> n (floor) for 1 <= n <= 16, as the high half
 * times 2^(16-n) plus the low half's top bits: an
 * AVR moves the bytes instead of looping n shifts */
static int32_t bvq_shr(int32_t v, uint8_t n)
{
  int32_t hi = (int16_t)(uint16_t)((uint32_t)v >> 16);
  return hi * (int32_t)(1L << (16 - n))
      + (int32_t)((uint16_t)v >> n);
}

static int16_t bvq_clamp_d(int16_t v)
{
  return v > BVQ_ODO_DMAX ? BVQ_ODO_DMAX
      : v < -BVQ_ODO_DMAX ? -BVQ_ODO_DMAX : v;
}

/* One tick of wheel motion (pipeline/odometry.py);
 * >> of a negative int32 floors on gcc, as in
 * Python. */
static void bvq_odo_advance(bvq_odo_t *o, int16_t dl,
                            int16_t dr)
{
  int16_t d;
  int32_t dth;
  uint16_t mid;
  dl = bvq_clamp_d(dl);
  dr = bvq_clamp_d(dr);
  /* 16 x 16 -> 32 bit products only (one AVR
   * multiply each); d fits 16 bits (export check) */
  d = (int16_t)bvq_shr((int32_t)(int16_t)(dl + dr)
      * BVQ_ODO_KD + (1L << (BVQ_ODO_SD - 1)), BVQ_ODO_SD);
  dth = (int32_t)(int16_t)(dr - dl) * BVQ_ODO_KT
      * (1L << BVQ_ODO_ST);
  mid = (uint16_t)((o->th + (uint32_t)(dth >> 1))
      >> 16);
  o->x += bvq_shr((int32_t)d
      * bvq_sin_q14((uint16_t)(mid + 16384u)) + 8192L, 14);
  o->y += bvq_shr((int32_t)d * bvq_sin_q14(mid) + 8192L, 14);
  o->th += (uint32_t)dth;
}

/* the goal from the estimate, whole mm */
static int16_t bvq_mm16(int32_t q8)
{
  q8 >>= 8;
  return (int16_t)(q8 > 32767L ? 32767L
      : q8 < -32767L ? -32767L : q8);
}

#endif /* BVQ_ODOMETRY_H */
