/*
 * simavr_runner.c -- host program that runs the core harness (avr_main.c) in libsimavr.
 * MCU is the simavr core name (atmega2560, atmega328p).
 *
 * core MCU ELF IN OUT CYC [GPIOR0 GPIOR1 GPIOR2]
 *   Feeds IN byte by byte to the firmware's reads of GPIOR2 (0 after the
 *   end), appends its GPIOR1 writes to OUT, and writes the cycle count of
 *   every GPIOR0 2 -> 3 region (one bvq_decide) to CYC as u32. The GPIOR
 *   data addresses default to the ATmegas' (an ATtiny's: 0x31 0x32 0x33).
 * (Sketches run in simavr_sketch.c.)
 * Exit 0, or 3 with a message on stderr.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/avr_adc.h>

static unsigned gpior[3] = {0x3E, 0x4A, 0x4B};

static avr_t *avr;
static FILE *in, *out, *cyc;
static avr_cycle_count_t mark[5];

static void fail(const char *why)
{
  fprintf(stderr, "simavr_runner: %s\n", why);
  exit(3);
}

#include "simavr_load.h"
#include "simavr_pipe.h"

static void put32(FILE *f, uint32_t v)
{
  unsigned char b[4] = {v & 0xFF, (v >> 8) & 0xFF, (v >> 16) & 0xFF, v >> 24};
  fwrite(b, 1, 4, f);
}

static void wr_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  (void)addr; (void)p;
  a->data[gpior[0]] = v;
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
    int i;
    for (i = 0; i < 3 && 7 + i < argc; i++)
      gpior[i] = (unsigned)strtoul(argv[7 + i], NULL, 0);
    avr = load_avr(argv[3], argv[2]);
    in = fopen(argv[4], "rb");
    out = fopen(argv[5], "wb");
    cyc = fopen(argv[6], "wb");
    if (!in || !out || !cyc)
      fail("cannot open files");
    pipe_connect(avr, gpior[2], gpior[1], in, out);
    avr_register_io_write(avr, (avr_io_addr_t)gpior[0], wr_gpior0, NULL);
    while (!step()) {
    }
    if (avr->state == cpu_Crashed)
      fail("firmware crashed");
  } else {
    fail("usage: core MCU ELF IN OUT CYC [GPIOR0 GPIOR1 GPIOR2]");
  }
  fclose(out);
  return 0;
}
