/*
 * bvq_encoders.h -- distances, bearing and flags to
 * one state index, the twin of
 * bvq/pipeline/encoders.py and reference.encode.
 * Rendered per encoder (bvq export): one bin per
 * feature, unrolled, each digit its kind's C in
 * bvq/pipeline/features.py.
 */
#ifndef BVQ_ENCODERS_H
#define BVQ_ENCODERS_H

#include "bvq_policy.h"

/* feature 0 (dmin): edges at or
 * below mm; bin k is edges[k-1] <= mm < edges[k] */
static uint8_t bvq_dbin0(uint16_t mm)
{
  uint8_t b = 0;
  if (mm >= 150u) {
    b++;
  }
  if (mm >= 300u) {
    b++;
  }
  if (mm >= 450u) {
    b++;
  }
  if (mm >= 600u) {
    b++;
  }
  return b;
}

/* feature 1: 8 sectors centred on 0;
 * add half a sector, keep the top 3 bits
 * (high byte first: a byte shift is cheap on AVR) */
static uint8_t bvq_bbin1(uint16_t bearing)
{
  uint16_t x = (uint16_t)(bearing + 4096u);
  return (uint8_t)((uint8_t)(x >> 8) >> 5);
}

/* Mixed radix, first feature most significant;
 * 80 states fit a byte, and 8-bit sums are half
 * the work on AVR. */
static uint16_t bvq_encode(uint16_t mm_l,
                           uint16_t mm_r,
                           uint16_t bearing,
                           uint8_t flags)
{
  uint8_t s = 0;
  s = (uint8_t)(s * 5u + bvq_dbin0(mm_l < mm_r ? mm_l : mm_r));
  s = (uint8_t)(s * 8u + bvq_bbin1(bearing));
  s = (uint8_t)(s * 2u + ((flags & BVQ_FLAG_BLOCKED) >> 1));
  return s;
}

#endif /* BVQ_ENCODERS_H */
