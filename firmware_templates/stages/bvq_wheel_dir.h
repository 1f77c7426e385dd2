/*
 * bvq_wheel_dir.h -- which way a wheel turns, for
 * a single-channel encoder: the twin of
 * bvq/pipeline/wheel_dir.py. Hand-written; it
 * reads BVQ_WHEEL_K of bvq_policy.h (a robot with
 * encoders.kind = "single").
 */
#ifndef BVQ_WHEEL_DIR_H
#define BVQ_WHEEL_DIR_H

#include "bvq_policy.h"
#include "bvq_flash.h"

/* w + floor((pwm - w) * K / 256), the speed
 * estimate a tick later. e = 256 h + l (h = e >> 8,
 * -2..1; l its low byte), so the floor is exactly
 * h * K + (l * K >> 8): two 8 x 8 products, no
 * 32-bit one (|e| <= 2 * PWM_MAX) */
BVQ_INLINE int16_t bvq_wheel_lag(int16_t w,
                                 int16_t pwm)
{
  int16_t e = (int16_t)(pwm - w);
  int8_t h = (int8_t)(e >> 8);
  uint8_t l = (uint8_t)e;
  return (int16_t)(w + h * (int16_t)BVQ_WHEEL_K
      + (uint8_t)(((uint16_t)l * BVQ_WHEEL_K) >> 8));
}

#endif /* BVQ_WHEEL_DIR_H */
