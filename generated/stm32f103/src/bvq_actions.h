/*
 * bvq_actions.h -- an action's duties, less the
 * crossed BV reflex's cuts and turned by the goal
 * bias: the twin of bvq/pipeline/actions.py and
 * reference.cut, goal_turn and duty. Rendered per
 * policy (bvq export): the reflex's product is
 * the cheapest exact one for its gain and range
 * (bvq/codegen/core.py reflex_mul).
 */
#ifndef BVQ_ACTIONS_H
#define BVQ_ACTIONS_H

#include "bvq_policy.h"
#include "bvq_flash.h"

/* Every action drives the same duties (left,
 * right): constants, no table. */
#define BVQ_DUTY_L 800
#define BVQ_DUTY_R 800

/* Crossed inhibitory BV reflex: an obstacle on
 * one side slows the opposite wheel by
 * cut = gain * prox >> 8, where
 * prox = max(0, range - mm). */
#define BVQ_REFLEX_GAIN_Q8 768 /* duty/mm, Q8 */
#define BVQ_REFLEX_RANGE_MM 600u

static int16_t bvq_clamp(int32_t x)
{
  if (x < -BVQ_PWM_MAX) {
    return -BVQ_PWM_MAX;
  }
  if (x > BVQ_PWM_MAX) {
    return BVQ_PWM_MAX;
  }
  return (int16_t)x;
}

/* gain >= 0 fits 16 bits: 16 x 16 -> 32 bit
 * unsigned product (one fast helper on AVR) */
BVQ_INLINE uint32_t bvq_cut(uint16_t mm)
{
  uint16_t prox = mm < BVQ_REFLEX_RANGE_MM
      ? (uint16_t)(BVQ_REFLEX_RANGE_MM - mm) : 0u;
  return ((uint32_t)(uint16_t)BVQ_REFLEX_GAIN_Q8
      * prox) >> 8;
}

static int16_t bvq_less(int16_t duty, uint32_t cut)
{
  return bvq_clamp((int32_t)duty - (int32_t)cut);
}


/* Goal bias, the classical BV's: turn towards
 * the goal by (((w * g) >> 8) * k) >> SHIFT
 * duty counts, w = nearest mm (up to the reflex
 * range) / 4, g = |bearing| (up to 90 deg) / 128;
 * + is left, 180 deg or more turns right. Two
 * 8 x 8 products: w, g, (w * g) >> 8 and k are
 * bytes (checked at export). */
#define BVQ_GOAL_SHIFT 6
static const uint8_t bvq_goal_k[2] BVQ_FLASH = {
  171, 0
};

static uint8_t bvq_goal_w(uint16_t mm_l, uint16_t mm_r)
{
  uint16_t near = mm_l < mm_r ? mm_l : mm_r;
  if (near > BVQ_REFLEX_RANGE_MM) {
    near = BVQ_REFLEX_RANGE_MM;
  }
  return (uint8_t)(near >> 2);
}

static int16_t bvq_turn(uint8_t action, uint8_t w,
                        uint16_t bearing)
{
  uint8_t k = BVQ_RD8(&bvq_goal_k[action]);
  uint16_t b, turn;
  uint8_t g, wg;
  if (!k) {
    return 0; /* no goal gain: no products */
  }
  b = bearing < 32768u ? bearing
      : (uint16_t)(0u - bearing);
  /* g = min(b, 16384) >> 7: b's bits 7..14 */
  g = b >= 16384u ? 128u : (uint8_t)(b >> 7);
  /* bytes, so both products are one AVR mul */
  BVQ_BYTE(w);
  BVQ_BYTE(g);
  wg = (uint8_t)(((uint16_t)w * g) >> 8);
  BVQ_BYTE(wg);
  turn = (uint16_t)((uint16_t)wg * k)
      >> BVQ_GOAL_SHIFT;
  return bearing >= 32768u ? (int16_t)-turn
      : (int16_t)turn;
}

/* Duty (left, right) of an action, less the
 * reflex cuts and turned by the goal
 * bias. */
static void bvq_duty(uint8_t action,
                     uint32_t cut_l,
                     uint32_t cut_r,
                     int16_t turn,
                     int16_t *left,
                     int16_t *right)
{
  const uint32_t lr = (uint16_t)BVQ_DUTY_L
      | (uint32_t)(uint16_t)BVQ_DUTY_R << 16;
  (void)action;
  *left = bvq_less((int16_t)((int16_t)(uint16_t)lr
      - turn), cut_l);
  *right = bvq_less((int16_t)((int16_t)(uint16_t)
      (lr >> 16) + turn), cut_r);
}

#endif /* BVQ_ACTIONS_H */
