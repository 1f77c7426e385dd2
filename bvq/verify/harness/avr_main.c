/*
 * avr_main.c -- bvq_decide() on the ATmega2560, fed by the simavr runner.
 *
 * The runner answers reads of GPIOR2 with the next input byte and collects
 * writes to GPIOR1; GPIOR0 writes are timestamped in cycles (2: decide
 * starts, 3: decide done). A 0 command byte ends the run with cli+sleep.
 * Input per vector: 1, u16 left, u16 right, u16 bearing, u8 flags.
 * Output per vector: the 11 bytes of vectors_main.c.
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

int main(void)
{
  bvq_decision_t d;
  while (GPIOR2 == 1) {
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
  cli();
  sleep_enable();
  sleep_cpu();
  return 0;
}
