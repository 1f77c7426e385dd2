/*
 * learn_main.c -- the generated learner (bvq_learn.c) against its Python
 * twin: commands in, results out (bvq/verify/learncheck.py).
 * Host and QEMU: usage learn IN OUT (stdio; newlib's semihosting on QEMU).
 * AVR: bytes in by reads of GPIOR2, out by writes of GPIOR1 (the simavr
 * runner's "core" mode); GPIOR0 2 and 3 time each update + choose.
 * Commands, one byte each; 0 (or the input's end) stops:
 *  'C' u8 terminal, u16 s, u8 a, i32 r, u16 s2, u32 rng, i16 row s[NA],
 *      i16 row s2[NA] (written into the table in that order)
 *      -> i16 bvq_learn_update(), u8 action and u32 rng of
 *         bvq_learn_choose() on s2
 *  'R' u8 contact, u16 d_before, u16 d_after, u8 arrived -> i32 reward
 *  'Q' u32 v -> u16 bvq_learn_isqrt(v)
 *  'X' i8 q8[N_Q] (kept) -> i16 q[N_Q] of bvq_learn_start()
 *  'L' u8 op, u16 x, u16 y, u8 z: op 0 bvq_learn_init(the kept q8),
 *      1 begin, 2 see(z), 3 paused = z, 4 decide(x, y, z), 5 q[x] = y
 *      -> u8 a, u32 rng, u32 updates, i16 s, u16 d, u8 contact, i16 v
 *      (v: the entry op 4 updated or op 5 wrote, else 0)
 *  'Y' -> i16 the learner's table, N_Q entries
 * All little-endian.
 */
#include "bvq_learn.h"

#if defined(__AVR__)
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#define MARK(x) (GPIOR0 = (x))
static uint8_t in8(void)
{
  return GPIOR2;
}
static void out8(uint8_t v)
{
  GPIOR1 = v;
}
#else
#include <stdio.h>
#include <stdlib.h>
#define MARK(x) ((void)0)
static FILE *in, *out;
static uint8_t in8(void)
{
  int c = fgetc(in);
  return c == EOF ? 0 : (uint8_t)c;
}
static void out8(uint8_t v)
{
  fputc(v, out);
}
#endif

static bvq_learn_t lrn;
static int8_t q8[BVQ_LEARN_N_Q];

static uint16_t in16(void)
{
  uint8_t lo = in8();
  return (uint16_t)(lo | (uint16_t)in8() << 8);
}

static uint32_t in32(void)
{
  uint16_t lo = in16();
  return lo | (uint32_t)in16() << 16;
}

static void out16(uint16_t v)
{
  out8((uint8_t)v);
  out8((uint8_t)(v >> 8));
}

static void out32(uint32_t v)
{
  out16((uint16_t)v);
  out16((uint16_t)(v >> 16));
}

static void in_row(uint16_t s)
{
  uint8_t i;
  for (i = 0; i < BVQ_LEARN_N_ACTIONS; i++) {
    lrn.q[s * BVQ_LEARN_N_ACTIONS + i] = (int16_t)in16();
  }
}

static void one_case(void)
{
  uint8_t t = in8(), a, act;
  uint16_t s = in16();
  int32_t r;
  uint16_t s2;
  uint32_t rng;
  int16_t v;
  a = in8();
  r = (int32_t)in32();
  s2 = in16();
  rng = in32();
  in_row(s);
  in_row(s2);
  MARK(2);
  v = bvq_learn_update(lrn.q, s, a, r, s2, t);
  act = bvq_learn_choose(lrn.q, s2, &rng);
  MARK(3);
  out16((uint16_t)v);
  out8(act);
  out32(rng);
}

static void learn_op(void)
{
  uint8_t op = in8();
  uint16_t x = in16(), y = in16();
  uint8_t z = in8();
  int16_t ps = lrn.s, v = 0;
  uint8_t pa = lrn.a, paused = lrn.paused;
  if (op == 0) {
    bvq_learn_init(&lrn, q8);
  } else if (op == 1) {
    bvq_learn_begin(&lrn);
  } else if (op == 2) {
    bvq_learn_see(&lrn, z);
  } else if (op == 3) {
    lrn.paused = z;
  } else if (op == 4) {
    bvq_learn_decide(&lrn, x, y, z);
    if (ps >= 0 && !paused) {
      v = lrn.q[ps * BVQ_LEARN_N_ACTIONS + pa];
    }
  } else {
    lrn.q[x] = (int16_t)y;
    v = lrn.q[x];
  }
  out8(lrn.a);
  out32(lrn.rng);
  out32(lrn.updates);
  out16((uint16_t)lrn.s);
  out16(lrn.d);
  out8(lrn.contact);
  out16((uint16_t)v);
}

static void command(uint8_t cmd)
{
  uint16_t i;
  if (cmd == 'C') {
    one_case();
  } else if (cmd == 'R') {
    uint8_t c = in8();
    uint16_t b = in16(), e = in16();
    out32((uint32_t)bvq_learn_reward(c, b, e, in8()));
  } else if (cmd == 'Q') {
    out16(bvq_learn_isqrt(in32()));
  } else if (cmd == 'X') {
    for (i = 0; i < BVQ_LEARN_N_Q; i++) {
      q8[i] = (int8_t)in8();
    }
    bvq_learn_start(lrn.q, q8);
    for (i = 0; i < BVQ_LEARN_N_Q; i++) {
      out16((uint16_t)lrn.q[i]);
    }
  } else if (cmd == 'L') {
    learn_op();
  } else {
    for (i = 0; i < BVQ_LEARN_N_Q; i++) {
      out16((uint16_t)lrn.q[i]);
    }
  }
}

#if defined(__AVR__)
int main(void)
{
  uint8_t cmd;
  while ((cmd = in8()) != 0) {
    command(cmd);
  }
  cli();
  sleep_enable();
  sleep_cpu();
  return 0;
}
#else
int main(int argc, char **argv)
{
  uint8_t cmd;
  if (argc < 3) {
    fprintf(stderr, "usage: learn IN OUT\n");
    return 3;
  }
  in = fopen(argv[1], "rb");
  out = fopen(argv[2], "wb");
  if (!in || !out) {
    fprintf(stderr, "learn: cannot open files\n");
    return 3;
  }
  while ((cmd = in8()) != 0) {
    command(cmd);
  }
  fclose(out);
  fclose(in);
  return 0;
}
#endif
