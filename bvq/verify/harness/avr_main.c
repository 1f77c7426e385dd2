/*
 * avr_main.c -- the portable core on an AVR, fed by the simavr runner.
 *
 * The runner answers reads of GPIOR2 with the next input byte and collects
 * writes to GPIOR1; GPIOR0 writes are timestamped in cycles (2: start,
 * 3: done). A 0 command byte ends the run with cli+sleep.
 * 1: a decision: u16 left, u16 right, u16 bearing, u8 flags -> the 11
 *    bytes of vectors_main.c; cycles of bvq_decide().
 * 2: a tick-sequence record (vectors_main.c's 'S' mode: u8 op, u16 a, b,
 *    c, d, u8 flags) -> for a tick, its 22 output bytes; cycles of the
 *    whole bvq_sense + bvq_decide + bvq_settle.
 */
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>

#include "bvq_policy.h"

static uint16_t in16(void)
{
  uint8_t lo = GPIOR2;
  return (uint16_t)(lo | ((uint16_t)GPIOR2 << 8));
}

static void out16(uint16_t v)
{
  GPIOR1 = (uint8_t)v;
  GPIOR1 = (uint8_t)(v >> 8);
}

#define OUT16(v) out16(v)
#define OUT8(v) (GPIOR1 = (uint8_t)(v))
#define SEQ_MARK(x) (GPIOR0 = (x))
#include "seq_tick.h"

static void decision(void)
{
  bvq_decision_t d;
  uint16_t l = in16(), r = in16(), b = in16();
  uint8_t f = GPIOR2;
  GPIOR0 = 2;
  bvq_decide(l, r, b, f, &d);
  GPIOR0 = 3;
  out16(d.mm_left);
  out16(d.mm_right);
  out16(d.state);
  GPIOR1 = d.action;
  out16((uint16_t)d.duty_left);
  out16((uint16_t)d.duty_right);
}

static void tick(void)
{
  uint8_t op = GPIOR2;
  uint16_t a = in16(), b = in16(), c = in16(), d = in16();
  uint8_t f = GPIOR2;
  seq_tick(op, a, b, c, d, f);
}

int main(void)
{
  uint8_t cmd;
  seq_start();
  while ((cmd = GPIOR2) != 0) {
    if (cmd == 1) {
      decision();
    } else {
      tick();
    }
  }
  cli();
  sleep_enable();
  sleep_cpu();
  return 0;
}
