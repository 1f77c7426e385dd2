/*
 * seq_tick.h -- one record of a tick sequence (bvq/verify/sequences.py), shared
 * by the harnesses: op 0 runs a tick on (adc_l, adc_r, enc_l, enc_r, flags),
 * op 1 resets the board state with the counters (c, d), op 2 sets the goal
 * (a, b). A tick's 22 output bytes go out through the harness's OUT16 and
 * OUT8, in sequences.RECORD_OUT's order; SEQ_MARK brackets the timed part.
 * With online learning (BVQ_ONLINE) a tick adds the learner's generator and
 * update count (u32 each) and the state of its decision (i16); op 3 gives
 * the learner command a, op 4 writes its whole table (i16 each). With the
 * wheel trim (BVQ_TRIM) a tick then adds the trim's state (bvq_trim_t's nine
 * 16-bit members, in order). With the Sharp floor (BVQ_FLOOR) it then adds
 * the codes the LUT read (u16 each: the tick's, which bvq_sense replaced) and
 * the floors' f and c (u8 each, left then right).
 */
#ifndef SEQ_TICK_H
#define SEQ_TICK_H

#include "bvq_policy.h"

#ifndef SEQ_MARK
#define SEQ_MARK(x) ((void)0)
#endif

static bvq_state_t st;

/* the board at power-up: its learner, the start
 * pose, the export's goal */
static void seq_start(void)
{
#ifdef BVQ_ONLINE
  bvq_online_init(&st);
#endif
  bvq_reset(&st, 0, 0);
  bvq_set_goal(&st, BVQ_GOAL_X_MM, BVQ_GOAL_Y_MM);
}

#ifdef BVQ_ONLINE
static void seq_learner(uint8_t op, uint16_t a)
{
  uint16_t i;
  if (op == 3) {
    bvq_online_command(&st, (uint8_t)a);
    return;
  }
  for (i = 0; i < BVQ_LEARN_N_Q; i++) {
    OUT16((uint16_t)st.learn.q[i]);
  }
}
#endif

static void seq_tick(uint8_t op, uint16_t a, uint16_t b, uint16_t c,
                     uint16_t d, uint8_t f)
{
  bvq_tick_t t;
  if (op == 1) {
    bvq_reset(&st, c, d);
    return;
  }
  if (op == 2) {
    bvq_set_goal(&st, (int16_t)a, (int16_t)b);
    return;
  }
#ifdef BVQ_ONLINE
  if (op >= 3) {
    seq_learner(op, a);
    return;
  }
#endif
  t.adc_left = a;
  t.adc_right = b;
  t.enc_left = c;
  t.enc_right = d;
  t.flags = f;
  SEQ_MARK(2);
  bvq_sense(&st, &t);
  bvq_decide(t.adc_left, t.adc_right, t.bearing, t.flags, &t.d);
  bvq_settle(&st, &t);
  SEQ_MARK(3);
  OUT16(t.bearing);
  OUT16((uint16_t)t.x_mm);
  OUT16((uint16_t)t.y_mm);
  OUT16(t.heading);
  OUT16(t.d.mm_left);
  OUT16(t.d.mm_right);
  OUT16(t.d.state);
  OUT8(t.d.action);
  OUT16((uint16_t)t.pwm_left);
  OUT16((uint16_t)t.pwm_right);
  OUT8(t.fault);
  OUT8(t.arrived);
  OUT8(t.mem_left);
  OUT8(t.mem_right);
#ifdef BVQ_ONLINE
  OUT16((uint16_t)st.learn.rng);
  OUT16((uint16_t)(st.learn.rng >> 16));
  OUT16((uint16_t)st.learn.updates);
  OUT16((uint16_t)(st.learn.updates >> 16));
  OUT16((uint16_t)st.learn.s);
#endif
#ifdef BVQ_TRIM
  OUT16((uint16_t)st.trim.t);
  OUT16(st.trim.cl);
  OUT16(st.trim.cr);
  OUT16(st.trim.ul);
  OUT16(st.trim.ur);
  OUT16(st.trim.at_l);
  OUT16(st.trim.at_r);
  OUT16((uint16_t)st.trim.sum_l);
  OUT16((uint16_t)st.trim.sum_r);
#endif
#ifdef BVQ_FLOOR
  OUT16(t.adc_left);
  OUT16(t.adc_right);
  OUT8(st.floor.f[0]);
  OUT8(st.floor.f[1]);
  OUT8(st.floor.c[0]);
  OUT8(st.floor.c[1]);
#endif
}

#endif /* SEQ_TICK_H */
