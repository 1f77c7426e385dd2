/*
 * simavr_runner.c -- host program that runs the core harness (avr_main.c) in libsimavr.
 * MCU is the simavr core name (atmega2560, atmega328p).
 *
 * core MCU ELF IN OUT CYC
 *   Feeds IN byte by byte to the firmware's reads of GPIOR2 (0 after the
 *   end), appends its GPIOR1 writes to OUT, and writes the cycle count of
 *   every GPIOR0 2 -> 3 region (one bvq_decide) to CYC as u32.
 * (Sketches run in simavr_sketch.c.)
 * Exit 0, or 3 with a message on stderr.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/avr_adc.h>

#define GPIOR0_ADDR 0x3E
#define GPIOR1_ADDR 0x4A
#define GPIOR2_ADDR 0x4B

static avr_t *avr;
static FILE *in, *out, *cyc;
static avr_cycle_count_t mark[5];

static void fail(const char *why)
{
  fprintf(stderr, "simavr_runner: %s\n", why);
  exit(3);
}

#include "simavr_load.h"

static void put32(FILE *f, uint32_t v)
{
  unsigned char b[4] = {v & 0xFF, (v >> 8) & 0xFF, (v >> 16) & 0xFF, v >> 24};
  fwrite(b, 1, 4, f);
}

static uint8_t rd_gpior2(struct avr_t *a, avr_io_addr_t addr, void *p)
{
  int c = fgetc(in);
  (void)a; (void)addr; (void)p;
  return c == EOF ? 0 : (uint8_t)c;
}

static void wr_gpior1(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  (void)a; (void)addr; (void)p;
  fputc(v, out);
}

static void wr_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  (void)addr; (void)p;
  a->data[GPIOR0_ADDR] = v;
  if (v < 1 || v > 4)
    return;
  mark[v] = a->cycle;
  if (v == 3)
    put32(cyc, (uint32_t)(mark[3] - mark[2]));
}

static int step(void)
{
  int s = avr_run(avr);
  return s == cpu_Done || s == cpu_Crashed;
}

int main(int argc, char **argv)
{
  if (argc >= 7 && !strcmp(argv[1], "core")) {
    avr = load_avr(argv[3], argv[2]);
    in = fopen(argv[4], "rb");
    out = fopen(argv[5], "wb");
    cyc = fopen(argv[6], "wb");
    if (!in || !out || !cyc)
      fail("cannot open files");
    avr_register_io_read(avr, GPIOR2_ADDR, rd_gpior2, NULL);
    avr_register_io_write(avr, GPIOR1_ADDR, wr_gpior1, NULL);
    avr_register_io_write(avr, GPIOR0_ADDR, wr_gpior0, NULL);
    while (!step()) {
    }
    if (avr->state == cpu_Crashed)
      fail("firmware crashed");
  } else {
    fail("usage: core MCU ELF IN OUT CYC");
  }
  fclose(out);
  return 0;
}
