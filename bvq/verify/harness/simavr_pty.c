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
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <simavr/sim_avr.h>
#include <simavr/parts/uart_pty.h>

#define GPIOR0_ADDR 0x3E

static avr_t *avr;
static FILE *logf;
static uart_pty_t pty;
static unsigned watch[16], n_watch;
static uint8_t last[16];

static void fail(const char *why)
{
  fprintf(stderr, "simavr_pty: %s\n", why);
  exit(3);
}

#include "simavr_load.h"
#include "simavr_board.h"

/* The Sharp voltages on ADC0/ADC1 */
static void set_mv(const int mv[2])
{
  set_adc_mv(avr, 0, (uint32_t)mv[0]);
  set_adc_mv(avr, 1, (uint32_t)mv[1]);
}

/* The Sharp voltages in `path`, if it holds two integers that differ from mv[] */
static void poll_mv(const char *path, int mv[2])
{
  int got[2];
  if (read_mv_file(path, got) && (got[0] != mv[0] || got[1] != mv[1])) {
    mv[0] = got[0];
    mv[1] = got[1];
    set_mv(mv);
  }
}

/* The EEPROM from the file `path` names (at most `size` bytes), else left erased */
static void load_eeprom(const char *path, unsigned size)
{
  static uint8_t image[4096];
  size_t n;
  FILE *f = fopen(path, "rb");
  if (!f)
    fail("cannot open BVQ_EEPROM_IN");
  n = fread(image, 1, sizeof image, f);
  fclose(f);
  if (n > size)
    fail("BVQ_EEPROM_IN is larger than the EEPROM");
  set_eeprom(avr, image, (unsigned)n);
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
  avr_register_io_write(avr, GPIOR0_ADDR, log_mark, logf);
  mv[0] = atoi(argv[5]);
  mv[1] = atoi(argv[6]);
  set_mv(mv);

  uart_pty_init(avr, &pty);
  uart_pty_connect(&pty, '0');
  printf("pty %s\n", pty.port[0].slavename);
  fflush(stdout);

  watch_signals();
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
      next_mv = avr->cycle + MV_POLL_CYCLES;
      poll_mv(mv_file, mv);
    }
    if (realtime && avr->cycle >= next_pace) {
      next_pace = avr->cycle + PACE_CYCLES;
      pace(avr, t0);
    }
  }
  if (ee_out)
    dump_eeprom(ee_out, (unsigned)avr->e2end + 1u);
  fprintf(logf, "e %d %llu\n", avr->state, (unsigned long long)avr->cycle);
  fclose(logf);
  fflush(stdout);
  _exit(avr->state == cpu_Crashed ? 4 : 0);
}
