/*
 * bvq_sensor_floor.h -- the Sharp floor, the twin
 * of bvq/pipeline/sensor_floor.py. Hand-written;
 * it reads the BVQ_FLOOR_* constants and
 * bvq_floor_t of bvq_policy.h; its caller passes
 * the guard's rail test (bvq_at_rail, bvq_tick.h).
 */
#ifndef BVQ_SENSOR_FLOOR_H
#define BVQ_SENSOR_FLOOR_H

#include "bvq_policy.h"
#include "bvq_flash.h"

/* The Sharp floor (pipeline/sensor_floor.py,
 * Floor.see and .fix; Online.read): one sensor's
 * raw code in *adc, not at a rail (rail: the
 * guard's test), moves its floor unless paused;
 * then *adc becomes the code the LUT and the
 * memory read. The left sensor's runs in the ADC
 * wait (bvq_sense_learn), the right's after the
 * guard: each side reads only its own floor.
 * Inlined: a constant side folds its indexing
 * (the right's runs in the tick's critical path) */
BVQ_INLINE void bvq_floor_read(bvq_state_t *s, uint8_t side,
                               uint16_t *adc, uint8_t rail)
{
  uint8_t f = s->floor.f[side];
  int16_t v;
  if (!rail && !s->learn.paused) {
    uint16_t a = *adc >> BVQ_FLOOR_UNIT_SHIFT;
    if (a <= f) {
      /* at or under the floor: the floor */
      f = a < BVQ_FLOOR_LOW ? BVQ_FLOOR_LOW : (uint8_t)a;
      s->floor.c[side] = 0;
    } else if (s->learn.due == 1u
               && ++s->floor.c[side] == 0) {
      /* 256 decision windows above it: up one */
      f = f < BVQ_FLOOR_START ? (uint8_t)(f + 1u)
          : BVQ_FLOOR_START;
    }
    s->floor.f[side] = f;
  }
  /* a multiply, not a shift: f - NOMINAL may be < 0 */
  v = (int16_t)*adc - ((int16_t)f - BVQ_FLOOR_NOMINAL)
      * (1 << BVQ_FLOOR_UNIT_SHIFT);
  *adc = v < 0 ? 0u : v > (int16_t)BVQ_ADC_MAX
      ? BVQ_ADC_MAX : (uint16_t)v;
}

#endif /* BVQ_SENSOR_FLOOR_H */
