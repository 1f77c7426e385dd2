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

/* a test that is almost always false, for gcc to
 * lay its branch out of the way */
#if defined(__GNUC__)
#define BVQ_RARE(x) __builtin_expect(!!(x), 0)
#else
#define BVQ_RARE(x) (x)
#endif

/* a b, signed 16 x 16 -> 32: on an AVR with mul the
 * four byte products inline (Atmel's AVR201
 * muls16x16_32, 20 cycles), where gcc calls
 * __mulhisi3 (about 40 with the call) */
#if defined(__AVR__) && defined(__GNUC__) \
    && defined(__AVR_HAVE_MUL__)
BVQ_INLINE int32_t bvq_muls16(int16_t a, int16_t b)
{
  int32_t p;
  uint8_t z;
  __asm__("clr %1\n\t"
          "muls %B2, %B3\n\t"
          "movw %C0, r0\n\t"
          "mul %A2, %A3\n\t"
          "movw %A0, r0\n\t"
          "mulsu %B2, %A3\n\t"
          "sbc %D0, %1\n\t"
          "add %B0, r0\n\t"
          "adc %C0, r1\n\t"
          "adc %D0, %1\n\t"
          "mulsu %B3, %A2\n\t"
          "sbc %D0, %1\n\t"
          "add %B0, r0\n\t"
          "adc %C0, r1\n\t"
          "adc %D0, %1\n\t"
          "clr r1"
          : "=&r"(p), "=&r"(z) : "a"(a), "a"(b));
  return p;
}
#else
#define bvq_muls16(a, b) ((int32_t)(a) * (b))
#endif

/* floor(v / 2^n) for 1 <= n <= 16 where that fits
 * int16 (n a constant): a byte move for 8 of the
 * bits and single shifts for the rest, where gcc
 * loops n shifts of all four bytes */
BVQ_INLINE int16_t bvq_shr16(int32_t v, uint8_t n)
{
  if (n >= 8) {
    v >>= 8;
    n = (uint8_t)(n - 8);
  }
  if (n & 8u) {
    v >>= 8;
  }
  if (n & 4u) {
    v >>= 2;
    v >>= 2;
  }
  if (n & 2u) {
    v >>= 2;
  }
  if (n & 1u) {
    v >>= 1;
  }
  return (int16_t)v;
}

/* (d c + 2^13) >> 14 for |d| <= 32767 and |c| <=
 * 16384: the sum lies within +-2^29, so times 4 it
 * fits int32 and the result is its high half (d
 * stays there: params() keeps dmax (k_d + k_dr)
 * + 2^(s_d-1) under 2^(15+s_d), so -32767 <= d) */
BVQ_INLINE int16_t bvq_rot14(int16_t d, int16_t c)
{
  uint32_t v = (uint32_t)(bvq_muls16(d, c) + 8192L);
  v <<= 2;
  return (int16_t)(uint16_t)(v >> 16);
}

static int16_t bvq_clamp_d(int16_t v)
{
  return v > BVQ_ODO_DMAX ? BVQ_ODO_DMAX
      : v < -BVQ_ODO_DMAX ? -BVQ_ODO_DMAX : v;
}

/* One tick of wheel motion (pipeline/odometry.py);
 * >> of a negative int32 floors on gcc, as in
 * Python. Standing still moves nothing (d = 0 and
 * dth = 0 for any constants): the products are
 * skipped. Out of line: each half keeps few
 * registers. */
BVQ_HOT static void bvq_odo_advance(bvq_odo_t *o,
                                    int16_t dl, int16_t dr)
{
  int16_t d;
  int32_t dth;
  uint16_t mid;
  dl = bvq_clamp_d(dl);
  dr = bvq_clamp_d(dr);
  if (!(dl | dr)) {
    return;
  }
  /* 16 x 16 -> 32 bit products only (one AVR
   * multiply each); d fits 16 bits (export check) */
  d = bvq_shr16(bvq_muls16((int16_t)(dl + dr), BVQ_ODO_KD)
      + (1L << (BVQ_ODO_SD - 1)), BVQ_ODO_SD);
#if ((2 * BVQ_ODO_DMAX) << BVQ_ODO_ST) <= 32767
  /* the turn's 2^s_t on the counts: still 16 bits */
  dth = bvq_muls16((int16_t)((dr - dl) * (1 << BVQ_ODO_ST)),
                   BVQ_ODO_KT);
#else
  dth = (int32_t)((uint32_t)bvq_muls16((int16_t)(dr - dl),
      BVQ_ODO_KT) << BVQ_ODO_ST);
#endif
  /* d as the int16 it is, not the int32 it came
   * from, so the products below are 16 x 16 */
  BVQ_BYTE(d);
  mid = (uint16_t)((o->th + (uint32_t)(dth >> 1))
      >> 16);
  o->th += (uint32_t)dth;
  o->x += bvq_rot14(d, bvq_sin_in((uint16_t)(mid + 16384u)));
  o->y += bvq_rot14(d, bvq_sin_in(mid));
}

/* the goal from the estimate, whole mm: q8 >> 8
 * clamped to +-32767, on its bytes (in range when
 * the top byte is the sign of the 16 below it) */
static int16_t bvq_mm16(int32_t q8)
{
  int16_t v = (int16_t)(uint16_t)((uint32_t)q8 >> 8);
  int8_t top = (int8_t)(uint8_t)((uint32_t)q8 >> 24);
  if (BVQ_RARE(top != (int8_t)(v >> 15))) {
    return top < 0 ? -32767 : 32767;
  }
  return BVQ_RARE(v == -32768) ? -32767 : v;
}

#endif /* BVQ_ODOMETRY_H */
