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

/* w + e * K / 256 rounded away from zero, e =
 * (pwm >> 2) - w: the speed estimate a tick later,
 * in quarters of the duty, at least one unit
 * nearer the duty and never past it. The gap fits
 * an int8 (pwm is -255..255, w -64..63): one
 * signed 8 x 8 multiply */
BVQ_INLINE int8_t bvq_wheel_lag(int8_t w, int16_t pwm)
{
  int8_t e = (int8_t)((int8_t)(pwm >> 2) - w);
  int16_t x = (int16_t)e * (uint8_t)BVQ_WHEEL_K;
  if (e > 0) {
    x += 255;
  }
  return (int8_t)(w + (int8_t)(x >> 8));
}

#endif /* BVQ_WHEEL_DIR_H */
