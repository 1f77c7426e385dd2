/*
 * bvq_tick.h -- one control tick around the
 * decision: bvq_sense (odometry, bearing, arrival,
 * the rail guard, the memory) before it, bvq_settle
 * (the decision period, the duties driven) after it;
 * the twin of bvq/pipeline/tick.py. Rendered per
 * export: the stages a policy lacks are left out.
 */
#ifndef BVQ_TICK_H
#define BVQ_TICK_H

#include "bvq_policy.h"
#include "bvq_actions.h"
#include "bvq_odometry.h"
#include "bvq_trig.h"

void bvq_reset(bvq_state_t *s, uint16_t enc_l,
               uint16_t enc_r)
{
  bvq_odo_t *o = &s->odo;
  o->x = o->y = 0;
  o->th = 0;
  o->prev_l = enc_l;
  o->prev_r = enc_r;
  s->arrived = 0;
  o->last_d2 = 0xFFFFFFFFUL;
  s->last_l = s->last_r = 0;
  s->guard = 0;
  s->held = s->hold = 0;
  s->mem_l = s->mem_r = 0;
}

void bvq_set_goal(bvq_state_t *s, int16_t x_mm,
                  int16_t y_mm)
{
  s->odo.gx = x_mm < -32767 ? -32767 : x_mm;
  s->odo.gy = y_mm < -32767 ? -32767 : y_mm;
  s->arrived = 0;
  s->odo.last_d2 = 0xFFFFFFFFUL;
}

static uint8_t bvq_at_rail(uint16_t adc)
{
  return adc <= BVQ_RAIL || adc >= BVQ_ADC_MAX - BVQ_RAIL;
}

void bvq_sense(bvq_state_t *s, bvq_tick_t *t)
{
  bvq_sense_motion(s, t);
  bvq_sense_guard(s, t);
}

/* the pose and the goal's offset in whole mm, its
 * distance squared, the arrival and the bearing
 * (inlined: bvq_sense_motion calls it once) */
BVQ_INLINE void bvq_odo_look(bvq_state_t *s,
                             bvq_tick_t *t)
{
  bvq_odo_t *o = &s->odo;
  int32_t x = o->x, y = o->y;
  int16_t ex, ey;
  uint32_t d2;
  t->x_mm = bvq_mm16(x);
  t->y_mm = bvq_mm16(y);
  ex = bvq_mm16((int32_t)o->gx * 256L - x);
  ey = bvq_mm16((int32_t)o->gy * 256L - y);
  d2 = (uint32_t)bvq_muls16(ex, ex)
      + (uint32_t)bvq_muls16(ey, ey);
  if (d2 <= BVQ_STOP2
      || (d2 <= BVQ_ZONE2 && d2 >= o->last_d2)) {
    s->arrived = 1;
  }
  o->last_d2 = d2;
  t->arrived = s->arrived;
  t->heading = (uint16_t)(o->th >> 16);
  t->bearing = (uint16_t)(bvq_atan2_in(ey, ex) - t->heading);
}

void bvq_sense_motion(bvq_state_t *s, bvq_tick_t *t)
{
  bvq_odo_t *o = &s->odo;
#if BVQ_ODO_OPEN_LOOP
  bvq_odo_advance(o, s->last_l, s->last_r);
#else
  uint16_t el = t->enc_left, er = t->enc_right;
  bvq_odo_advance(o, (int16_t)(uint16_t)(el - o->prev_l),
                  (int16_t)(uint16_t)(er - o->prev_r));
  o->prev_l = el;
  o->prev_r = er;
#endif
  bvq_odo_look(s, t);
}

void bvq_sense_guard(bvq_state_t *s, bvq_tick_t *t)
{
  /* rail guard: either sensor at a rail counts */
  if (bvq_at_rail(t->adc_left)
      || bvq_at_rail(t->adc_right)) {
    if (s->guard < BVQ_FAULT_TICKS) {
      s->guard++;
    }
  } else {
    s->guard = 0;
  }
  t->fault = s->guard >= BVQ_FAULT_TICKS;
  /* memory: a near reading sets a side's counter,
   * else it counts down; the flag when the goal
   * lies on a side whose counter runs */
  s->mem_l = t->adc_left >= BVQ_MEM_NEAR_ADC
      ? BVQ_MEM_HOLD : s->mem_l ? s->mem_l - 1u : 0u;
  s->mem_r = t->adc_right >= BVQ_MEM_NEAR_ADC
      ? BVQ_MEM_HOLD : s->mem_r ? s->mem_r - 1u : 0u;
  t->flags &= (uint8_t)~BVQ_FLAG_BLOCKED;
  if ((t->bearing != 0u && t->bearing < 32768u
       && s->mem_l)
      || (t->bearing > 32768u && s->mem_r)) {
    t->flags |= BVQ_FLAG_BLOCKED;
  }
  t->mem_left = s->mem_l;
  t->mem_right = s->mem_r;
}

void bvq_settle(bvq_state_t *s, bvq_tick_t *t)
{
  bvq_decision_t *d = &t->d;
  int16_t l, r; /* the duties: the held path's stay
                 * in registers for the pins */
  if (s->hold) {
    /* the held action, on this tick's distances:
     * bvq_decide's duties already when the table
     * chose it again (the same duty, the same
     * distances and bearing) */
    s->hold--;
    if (d->action != s->held) {
      d->action = s->held;
      bvq_duty(s->held, bvq_cut(d->mm_right),
               bvq_cut(d->mm_left),
               bvq_turn(s->held, d->goal_w, t->bearing),
               &l, &r);
      d->duty_left = l;
      d->duty_right = r;
      goto drive;
    }
  } else {
    s->held = d->action;
    s->hold = BVQ_DECIDE_TICKS - 1;
  }
  l = d->duty_left;
  r = d->duty_right;
drive:
  if (t->fault || t->arrived) {
    t->pwm_left = t->pwm_right = 0;
  } else {
    t->pwm_left = l;
    t->pwm_right = r;
  }
  s->last_l = t->pwm_left;
  s->last_r = t->pwm_right;
}

#endif /* BVQ_TICK_H */
