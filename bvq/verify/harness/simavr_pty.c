/*
 * simavr_pty.c -- run an AVR sketch ELF in libsimavr with UART0 on a pseudo-terminal
 * (simavr's uart_pty), for `bvq monitor` and `bvq hil` to talk to as if it were a board.
 *
 * simavr_pty MCU ELF SECONDS LOG MV_LEFT MV_RIGHT REALTIME [ADDR...]
 *   MCU is the simavr core name (atmega2560, atmega328p).
 *   Prints "pty /dev/pts/N" on stdout once the UART is connected, then runs SECONDS of
 *   simulated time (0: until SIGTERM/SIGINT). Sharp voltages MV_LEFT/MV_RIGHT sit on
 *   ADC0/ADC1. REALTIME 1 paces simulated time to the wall clock (HIL timeouts then mean
 *   what they say); 0 runs as fast as simavr can.
 *   LOG gets one text line per GPIOR0 write ("m VALUE CYCLE": the sketch marks 1/4 tick
 *   start/end, 2/3 decide) and per change of a watched data byte ("w ADDR VALUE CYCLE").
 * If the environment names BVQ_MV_FILE, the harness reads two integers (mV left, mV right) from
 * that file every 10 ms of simulated time and puts them on ADC0/ADC1 when they change: how
 * `bvq emulate --unit-curve` plays a Sharp unit for the distance a calibration presents.
 * If it names BVQ_EEPROM_IN, that file's bytes (at most the EEPROM's size) are the EEPROM at
 * power-up (a board that saved before: tests/verify/test_persist_boot.py); BVQ_EEPROM_OUT gets
 * the whole EEPROM as it stands when the run ends.
 * uart_pty_stop() is never called: it hangs on exit in simavr 1.6; the process just ends.
 */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <simavr/sim_avr.h>
#include <simavr/avr_adc.h>
#include <simavr/avr_eeprom.h>
#include <simavr/parts/uart_pty.h>

#define GPIOR0_ADDR 0x3E

static avr_t *avr;
static FILE *logf;
static uart_pty_t pty;
static volatile sig_atomic_t stop;
static unsigned watch[16], n_watch;
static uint8_t last[16];

static void on_signal(int s)
{
  (void)s;
  stop = 1;
}

static void fail(const char *why)
{
  fprintf(stderr, "simavr_pty: %s\n", why);
  exit(3);
}

#include "simavr_load.h"

static void wr_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  (void)addr; (void)p;
  a->data[GPIOR0_ADDR] = v;
  fprintf(logf, "m %u %llu\n", v, (unsigned long long)a->cycle);
}

/* The Sharp voltages in `path`, if it holds two integers that differ from mv[] */
static void poll_mv(const char *path, int mv[2])
{
  int l, r;
  FILE *f = fopen(path, "r");
  if (!f)
    return;
  if (fscanf(f, "%d %d", &l, &r) == 2 && (l != mv[0] || r != mv[1])) {
    mv[0] = l;
    mv[1] = r;
    avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0), (uint32_t)l);
    avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC1), (uint32_t)r);
  }
  fclose(f);
}

/* The EEPROM from the file `path` names (at most `size` bytes), else left erased */
static void load_eeprom(const char *path, unsigned size)
{
  static uint8_t image[4096];
  avr_eeprom_desc_t d;
  size_t n;
  FILE *f = fopen(path, "rb");
  if (!f)
    fail("cannot open BVQ_EEPROM_IN");
  n = fread(image, 1, sizeof image, f);
  fclose(f);
  if (n > size)
    fail("BVQ_EEPROM_IN is larger than the EEPROM");
  d.ee = image;
  d.offset = 0;
  d.size = (uint16_t)n;
  avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d); /* simavr 1.6 answers -1 even when it copied */
  d.ee = NULL;
  avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
  if (!d.ee || memcmp(d.ee, image, n))
    fail("cannot load the EEPROM image");
}

/* The whole EEPROM into the file `path` names */
static void dump_eeprom(const char *path, unsigned size)
{
  avr_eeprom_desc_t d;
  FILE *f = fopen(path, "wb");
  d.ee = NULL;
  d.offset = 0;
  d.size = (uint16_t)size;
  avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
  if (!f || !d.ee || fwrite(d.ee, 1, size, f) != size)
    fail("cannot write BVQ_EEPROM_OUT");
  fclose(f);
}

static double wall(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
  double seconds, t0;
  int realtime, i, s;
  avr_cycle_count_t end, next_pace = 0, next_mv = 0;
  const char *mv_file = getenv("BVQ_MV_FILE");
  const char *ee_in = getenv("BVQ_EEPROM_IN"), *ee_out = getenv("BVQ_EEPROM_OUT");
  int mv[2];

  if (argc < 8)
    fail("usage: MCU ELF SECONDS LOG MV_LEFT MV_RIGHT REALTIME [ADDR...]");
  seconds = atof(argv[3]);
  realtime = atoi(argv[7]);
  for (i = 8; i < argc && n_watch < 16; i++)
    watch[n_watch++] = (unsigned)strtoul(argv[i], NULL, 0);
  logf = fopen(argv[4], "w");
  if (!logf)
    fail("cannot open LOG");
  avr = load_avr(argv[2], argv[1]);
  if (ee_in)
    load_eeprom(ee_in, (unsigned)avr->e2end + 1u);
  avr_register_io_write(avr, GPIOR0_ADDR, wr_gpior0, NULL);
  mv[0] = atoi(argv[5]);
  mv[1] = atoi(argv[6]);
  avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0), (uint32_t)mv[0]);
  avr_raise_irq(avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC1), (uint32_t)mv[1]);

  uart_pty_init(avr, &pty);
  uart_pty_connect(&pty, '0');
  printf("pty %s\n", pty.port[0].slavename);
  fflush(stdout);

  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  end = seconds > 0 ? (avr_cycle_count_t)(seconds * (double)AVR_HZ) : 0;
  t0 = wall();
  for (i = 0; i < (int)n_watch; i++)
    last[i] = avr->data[watch[i]];
  while (!stop) {
    s = avr_run(avr);
    if (s == cpu_Done || s == cpu_Crashed)
      break;
    for (i = 0; i < (int)n_watch; i++) {
      uint8_t v = avr->data[watch[i]];
      if (v != last[i]) {
        last[i] = v;
        fprintf(logf, "w %u %u %llu\n", watch[i], v, (unsigned long long)avr->cycle);
      }
    }
    if (end && avr->cycle >= end)
      break;
    if (mv_file && avr->cycle >= next_mv) {
      next_mv = avr->cycle + AVR_HZ / 100; /* every 10 ms of sim time */
      poll_mv(mv_file, mv);
    }
    if (realtime && avr->cycle >= next_pace) {
      double ahead = (double)avr->cycle / (double)AVR_HZ - (wall() - t0);
      next_pace = avr->cycle + AVR_HZ / 2000; /* every 0.5 ms of sim time */
      if (ahead > 0.0005) {
        struct timespec d = {0, (long)(ahead * 1e9)};
        nanosleep(&d, NULL);
      }
    }
  }
  if (ee_out)
    dump_eeprom(ee_out, (unsigned)avr->e2end + 1u);
  fprintf(logf, "e %d %llu\n", avr->state, (unsigned long long)avr->cycle);
  fclose(logf);
  fflush(stdout);
  _exit(avr->state == cpu_Crashed ? 4 : 0);
}
