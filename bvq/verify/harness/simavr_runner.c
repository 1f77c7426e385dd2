/*
 * simavr_runner.c -- host program that runs an AVR ELF in libsimavr.
 * MCU is the simavr core name (atmega2560, atmega328p).
 *
 * core MCU ELF IN OUT CYC
 *   Feeds IN byte by byte to the firmware's reads of GPIOR2 (0 after the
 *   end), appends its GPIOR1 writes to OUT, and writes the cycle count of
 *   every GPIOR0 2 -> 3 region (one bvq_decide) to CYC as u32.
 * sketch MCU ELF STEPS OUT NOW_ADDR NOW_SIZE ADDR...
 *   STEPS: u16 mv_left, u16 mv_right, u16 ticks, repeated. For each step
 *   the Sharp voltages go on ADC0/ADC1 and the sketch runs that many ticks
 *   (GPIOR0 = 4 ends one). After every tick OUT gets: NOW_SIZE bytes of
 *   data memory at NOW_ADDR, one byte per ADDR, u32 cycles of the tick
 *   (1 -> 4), u32 cycles of decide (2 -> 3), u16 mv_left, u16 mv_right.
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
static int ticks_done;
static int sketch_mode;
static unsigned now_addr, now_size, n_regs;
static unsigned regs[32];
static uint16_t mv[2];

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

static void snapshot(void)
{
  unsigned i;
  fwrite(avr->data + now_addr, 1, now_size, out);
  for (i = 0; i < n_regs; i++)
    fputc(avr->data[regs[i]], out);
  put32(out, (uint32_t)(mark[4] - mark[1]));
  put32(out, (uint32_t)(mark[3] - mark[2]));
  fputc(mv[0] & 0xFF, out); fputc(mv[0] >> 8, out);
  fputc(mv[1] & 0xFF, out); fputc(mv[1] >> 8, out);
}

static void wr_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  (void)addr; (void)p;
  a->data[GPIOR0_ADDR] = v;
  if (v < 1 || v > 4)
    return;
  mark[v] = a->cycle;
  if (!sketch_mode && v == 3)
    put32(cyc, (uint32_t)(mark[3] - mark[2]));
  if (sketch_mode && v == 4) {
    snapshot();
    ticks_done++;
  }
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
  } else if (argc >= 8 && !strcmp(argv[1], "sketch")) {
    unsigned char st[6];
    int i;
    avr_irq_t *adc0, *adc1;
    sketch_mode = 1;
    avr = load_avr(argv[3], argv[2]);
    in = fopen(argv[4], "rb");
    out = fopen(argv[5], "wb");
    if (!in || !out)
      fail("cannot open files");
    now_addr = (unsigned)strtoul(argv[6], NULL, 0);
    now_size = (unsigned)strtoul(argv[7], NULL, 0);
    for (i = 8; i < argc && n_regs < 32; i++)
      regs[n_regs++] = (unsigned)strtoul(argv[i], NULL, 0);
    avr_register_io_write(avr, GPIOR0_ADDR, wr_gpior0, NULL);
    adc0 = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0);
    adc1 = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC1);
    while (fread(st, 1, 6, in) == 6) {
      int want = ticks_done + (st[4] | st[5] << 8);
      avr_cycle_count_t limit;
      mv[0] = (uint16_t)(st[0] | st[1] << 8);
      mv[1] = (uint16_t)(st[2] | st[3] << 8);
      avr_raise_irq(adc0, mv[0]);
      avr_raise_irq(adc1, mv[1]);
      /* 50 Hz: a tick is 320,000 cycles; allow three */
      limit = avr->cycle + (avr_cycle_count_t)(want - ticks_done + 2) * 960000u;
      while (ticks_done < want) {
        if (step())
          fail("firmware stopped");
        if (avr->cycle > limit)
          fail("no tick within three periods");
      }
    }
  } else {
    fail("usage: core MCU ELF IN OUT CYC | sketch MCU ELF STEPS OUT NOW_ADDR NOW_SIZE ADDR...");
  }
  fclose(out);
  return 0;
}
