/*
 * bvq_trim.h -- the wheel trim, the twin of
 * bvq/pipeline/trim.py. Hand-written; it reads the
 * BVQ_TRIM_* constants and bvq_trim_t of
 * bvq_policy.h (an export with --online-learning
 * on a robot with encoders).
 */
#ifndef BVQ_TRIM_H
#define BVQ_TRIM_H

#include "bvq_policy.h"
#include "bvq_flash.h"

/* The wheel trim (pipeline/trim.py, Trim and
 * Online.drive): the window closes on a decision
 * tick (in bvq_sense_learn: in the ADC wait, and
 * before this tick's duties are scaled); every
 * tick's duties are scaled and summed. */
#define BVQ_TRIM_ONE 1024
#define BVQ_TRIM_VMAX 4095u

/* Trim.start(): a window begins at these counts */
static void bvq_trim_start(bvq_trim_t *w,
                           uint16_t enc_l,
                           uint16_t enc_r)
{
  w->at_l = enc_l;
  w->at_r = enc_r;
  w->sum_l = w->sum_r = 0;
}

/* a leaky sum: S += min(VMAX, v) - (S >> LEAK),
 * mod 2^16 (v > 0) */
static uint16_t bvq_trim_leak(uint16_t s, uint16_t v)
{
  if (v > BVQ_TRIM_VMAX) {
    v = BVQ_TRIM_VMAX;
  }
  return (uint16_t)(s + v - (s >> BVQ_TRIM_LEAK));
}

/* trim.step(): one step toward equal speeds per
 * duty. e = lr (1024 - max(t, 0)) - rl (1024 -
 * max(-t, 0)) is (lr - rl) 1024 - (t > 0 ? lr :
 * rl) t, one multiply; lr, rl < 2^20, so each
 * term is < 2^30 */
static int16_t bvq_trim_step(const bvq_trim_t *w)
{
  int16_t t = w->t;
  int32_t lr = (int32_t)(((uint32_t)w->cl * w->ur)
                         >> 12);
  int32_t rl = (int32_t)(((uint32_t)w->cr * w->ul)
                         >> 12);
  int32_t e = (lr - rl) * BVQ_TRIM_ONE
      - (t > 0 ? lr : rl) * t;
  if (e > 0) {
    t += BVQ_TRIM_STEP;
  } else if (e < 0) {
    t -= BVQ_TRIM_STEP;
  }
  return t > BVQ_TRIM_LIMIT ? BVQ_TRIM_LIMIT
      : t < -BVQ_TRIM_LIMIT ? -BVQ_TRIM_LIMIT : t;
}

/* Trim.close(): a window counts when both wheels
 * and both duty sums went forward, and is learned
 * from unless paused; the next begins here */
BVQ_HOT static void bvq_trim_close(bvq_state_t *s,
    const bvq_tick_t *t)
{
  bvq_trim_t *w = &s->trim;
  int16_t c_l = (int16_t)(uint16_t)(t->enc_left
                                    - w->at_l);
  int16_t c_r = (int16_t)(uint16_t)(t->enc_right
                                    - w->at_r);
  if (!s->learn.paused && c_l > 0 && c_r > 0
      && w->sum_l > 0 && w->sum_r > 0) {
    w->cl = bvq_trim_leak(w->cl, (uint16_t)c_l
                          >> BVQ_TRIM_COUNT_SHIFT);
    w->cr = bvq_trim_leak(w->cr, (uint16_t)c_r
                          >> BVQ_TRIM_COUNT_SHIFT);
    w->ul = bvq_trim_leak(w->ul, (uint16_t)w->sum_l
                          >> BVQ_TRIM_DUTY_SHIFT);
    w->ur = bvq_trim_leak(w->ur, (uint16_t)w->sum_r
                          >> BVQ_TRIM_DUTY_SHIFT);
    w->t = bvq_trim_step(w);
  }
  bvq_trim_start(w, t->enc_left, t->enc_right);
}

/* (d (1024 - k) + 512) >> 10 as d + ((512 - d k)
 * >> 10), the same floor: one multiply, on the
 * side the trim slows; >> 10 as >> 8 (byte moves)
 * then an int16 >> 2, where an AVR would loop ten
 * 32-bit shifts (|d k| < 2^23: trim_for checks) */
#define BVQ_TRIM_SCALE(d, k) ((int16_t)((d) \
    + ((int16_t)((512L - (int32_t)(d) * (k)) >> 8) \
       >> 2)))

/* Trim.apply() and .drove(): the duties driven
 * (0 stays 0 on a fault or once arrived) enter
 * the window */
static void bvq_trim_drive(bvq_trim_t *w,
                           bvq_tick_t *t)
{
  int16_t k = w->t;
  if (k > 0) {
    t->pwm_left = BVQ_TRIM_SCALE(t->pwm_left, k);
  } else if (k < 0) {
    t->pwm_right = BVQ_TRIM_SCALE(t->pwm_right, -k);
  }
  w->sum_l = (int16_t)(uint16_t)((uint16_t)w->sum_l
      + (uint16_t)t->pwm_left);
  w->sum_r = (int16_t)(uint16_t)((uint16_t)w->sum_r
      + (uint16_t)t->pwm_right);
}

#endif /* BVQ_TRIM_H */
