/*
 * vectors_main.c -- run bvq_decide() over a vector file and write every output.
 * Built twice by `bvq verify`: with gcc for the host, and with arm-none-eabi-gcc
 * (rdimon semihosting, so fopen reaches host files) for qemu-system-arm.
 *
 * usage: vectors IN OUT
 *   IN  'G' grid:    u32 n, u16 codes[n]; u32 m, u16 bearings[m]; u32 k, u8 flags[k]
 *                    -> every (left, right, bearing, flags), left outermost
 *       'V' vectors: u32 n, then n x (u16 left, u16 right, u16 bearing, u8 flags)
 *       'S' a tick sequence: u32 n, then n x (u8 op, u16 a, u16 b, u16 c, u16 d,
 *           u8 flags): op 0 a tick (ADC a, b; encoders c, d), op 1 bvq_reset
 *           (encoder baseline c, d), op 2 bvq_set_goal (a, b as int16 mm)
 *       'A' every int16 dy for each dx in the file: u32 n, n x i16 dx
 *           -> 65536 x u16 bvq_atan2(dy, dx) per dx (dy from -32768 up)
 *       'N' -> 65536 x i16 bvq_sin_q14(a), a = 0 .. 65535
 *   OUT per vector:  u16 mm_l, u16 mm_r, u16 state, u8 action, i16 duty_l, i16 duty_r
 *   OUT per tick:    u16 bearing, i16 x_mm, i16 y_mm, u16 heading, u16 mm_l,
 *                    u16 mm_r, u16 state, u8 action, i16 pwm_l, i16 pwm_r,
 *                    u8 fault, u8 arrived, u8 mem_l, u8 mem_r (ops 1 and 2 write nothing)
 * All little-endian. Exit 0 on success.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bvq_policy.h"

static FILE *in, *out;
#ifdef BVQ_NO_GRID
/* 8 KB of RAM on the qemu board: small buffers, vectors only */
static unsigned char obuf[11 * 16];
#else
static unsigned char obuf[11 * 256];
#endif
static size_t olen;

static void fail(const char *why)
{
  fprintf(stderr, "vectors: %s\n", why);
  exit(3);
}

static unsigned long rd(int n)
{
  unsigned char b[4];
  unsigned long v = 0;
  int i;
  if (fread(b, 1, (size_t)n, in) != (size_t)n) {
    fail("short input");
  }
  for (i = n - 1; i >= 0; i--) {
    v = (v << 8) | b[i];
  }
  return v;
}

static void put16(unsigned char *p, unsigned v)
{
  p[0] = (unsigned char)(v & 0xFFu);
  p[1] = (unsigned char)((v >> 8) & 0xFFu);
}

static void flush_out(void)
{
  if (olen && fwrite(obuf, 1, olen, out) != olen) {
    fail("write failed");
  }
  olen = 0;
}

static void one(uint16_t l, uint16_t r, uint16_t b, uint8_t f)
{
  bvq_decision_t d;
  unsigned char *p;
  bvq_decide(l, r, b, f, &d);
  if (olen + 11 > sizeof obuf) {
    flush_out();
  }
  p = obuf + olen;
  put16(p, d.mm_left);
  put16(p + 2, d.mm_right);
  put16(p + 4, d.state);
  p[6] = d.action;
  put16(p + 7, (unsigned)(uint16_t)d.duty_left);
  put16(p + 9, (unsigned)(uint16_t)d.duty_right);
  olen += 11;
}

static void put(unsigned v, int n)
{
  unsigned char b[2];
  b[0] = (unsigned char)(v & 0xFFu);
  b[1] = (unsigned char)((v >> 8) & 0xFFu);
  if (olen + (size_t)n > sizeof obuf) {
    flush_out();
  }
  memcpy(obuf + olen, b, (size_t)n);
  olen += (size_t)n;
}

/* one record of a tick sequence, as the board's tick runs it */
#define OUT16(v) put((unsigned)(v), 2)
#define OUT8(v) put((unsigned)(v), 1)
#include "seq_tick.h"

static void seq_one(void)
{
  uint8_t op = (uint8_t)rd(1);
  uint16_t a = (uint16_t)rd(2), b = (uint16_t)rd(2);
  uint16_t c = (uint16_t)rd(2), d = (uint16_t)rd(2);
  seq_tick(op, a, b, c, d, (uint8_t)rd(1));
}

#ifndef BVQ_NO_GRID
static uint16_t *rd_list16(unsigned long *n)
{
  unsigned long i;
  uint16_t *v;
  *n = rd(4);
  v = (uint16_t *)malloc((*n ? *n : 1) * sizeof *v);
  if (!v) {
    fail("out of memory");
  }
  for (i = 0; i < *n; i++) {
    v[i] = (uint16_t)rd(2);
  }
  return v;
}
#endif

int main(int argc, char **argv)
{
  int mode;
  if (argc < 3) {
    fail("usage: vectors IN OUT");
  }
  in = fopen(argv[1], "rb");
  out = fopen(argv[2], "wb");
  if (!in || !out) {
    fail("cannot open files");
  }
  mode = (int)rd(1);
  if (0) {
#ifndef BVQ_NO_GRID
  } else if (mode == 'G') {
    unsigned long n, m, k, i, j, bi, fi;
    uint16_t *codes = rd_list16(&n);
    uint16_t *bears = rd_list16(&m);
    uint8_t flags[256];
    k = rd(4);
    if (k > 256) {
      fail("too many flags");
    }
    for (i = 0; i < k; i++) {
      flags[i] = (uint8_t)rd(1);
    }
    for (i = 0; i < n; i++)
      for (j = 0; j < n; j++)
        for (bi = 0; bi < m; bi++)
          for (fi = 0; fi < k; fi++)
            one(codes[i], codes[j], bears[bi], flags[fi]);
  } else if (mode == 'A') {
    unsigned long n = rd(4), i;
    long dy;
    for (i = 0; i < n; i++) {
      int16_t dx = (int16_t)(uint16_t)rd(2);
      for (dy = -32768; dy <= 32767; dy++) {
        put(bvq_atan2((int16_t)dy, dx), 2);
      }
    }
#endif
  } else if (mode == 'N') {
    long a;
    for (a = 0; a < 65536L; a++) {
      put((unsigned)(uint16_t)bvq_sin_q14((uint16_t)a), 2);
    }
  } else if (mode == 'S') {
    unsigned long n = rd(4), i;
    seq_start();
    for (i = 0; i < n; i++) {
      seq_one();
    }
  } else if (mode == 'V') {
    unsigned long n = rd(4), i;
    for (i = 0; i < n; i++) {
      uint16_t l = (uint16_t)rd(2), r = (uint16_t)rd(2);
      uint16_t b = (uint16_t)rd(2);
      one(l, r, b, (uint8_t)rd(1));
    }
  } else {
    fail("unknown mode");
  }
  flush_out();
  fclose(out);
  fclose(in);
  return 0;
}
