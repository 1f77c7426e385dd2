/*
 * aux_main.c -- the non-decision parts of the core against their twins.
 * usage: aux IN OUT
 *   'H' u32 n, n x (u16 heading, i16 duty_l, i16 duty_r) -> n x u16
 *       bvq_heading_step()
 *   'G' u32 n, n x (u16 adc_l, u16 adc_r) -> n x u8 bvq_guard_update()
 *       (one guard, fed in order)
 */
#include <stdio.h>
#include <stdlib.h>

#include "bvq_policy.h"

static unsigned rd16(FILE *f)
{
  int lo = fgetc(f), hi = fgetc(f);
  if (lo == EOF || hi == EOF) {
    fprintf(stderr, "aux: short input\n");
    exit(3);
  }
  return (unsigned)lo | ((unsigned)hi << 8);
}

int main(int argc, char **argv)
{
  FILE *in, *out;
  unsigned long n, i;
  int mode;
  bvq_guard_t g = {0};
  if (argc < 3 || !(in = fopen(argv[1], "rb")) || !(out = fopen(argv[2], "wb"))) {
    fprintf(stderr, "usage: aux IN OUT\n");
    return 3;
  }
  mode = fgetc(in);
  n = rd16(in);
  n |= (unsigned long)rd16(in) << 16;
  for (i = 0; i < n; i++) {
    if (mode == 'H') {
      uint16_t h = (uint16_t)rd16(in);
      int16_t l = (int16_t)(uint16_t)rd16(in);
      int16_t r = (int16_t)(uint16_t)rd16(in);
      uint16_t v = bvq_heading_step(h, l, r);
      fputc(v & 0xFF, out);
      fputc(v >> 8, out);
    } else {
      uint16_t l = (uint16_t)rd16(in), r = (uint16_t)rd16(in);
      fputc(bvq_guard_update(&g, l, r), out);
    }
  }
  fclose(out);
  return 0;
}
