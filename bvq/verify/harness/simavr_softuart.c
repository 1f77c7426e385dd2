/*
 * simavr_softuart.c -- run a firmware ELF that has no UART (the ATtiny85's) in libsimavr and
 * decode its bit-banged TX pin onto a pseudo-terminal, for `bvq monitor` and `bvq emulate`.
 *
 * simavr_softuart MCU ELF SECONDS LOG MV_LEFT MV_RIGHT REALTIME BIT_CYCLES TX_BIT ADC_LEFT
 *                 ADC_RIGHT GPIOR0 PAINT_FROM OUT
 *   Prints "pty /dev/pts/N" on stdout, then runs SECONDS of simulated time (0: until
 *   SIGTERM/SIGINT). The Sharp voltages MV_LEFT/MV_RIGHT sit on ADC channels ADC_LEFT and
 *   ADC_RIGHT; MV_LEFT -1 sweeps both instead (a new pair every 50 ms, now and then a rail).
 *   REALTIME 1 paces simulated time to the wall clock. If the environment names BVQ_MV_FILE,
 *   its two integers (mV left, right) are read every 10 ms of simulated time, as simavr_pty.c
 *   reads them (`bvq emulate --unit-curve`).
 *   The receiver is a UART's: a falling edge of port B bit TX_BIT while idle starts a byte,
 *   each bit is sampled in its middle (BIT_CYCLES cycles a bit, 8N1, LSB first), and a byte
 *   whose stop bit is high goes to the pty (and OUT, unless "-"); one whose stop bit is low is
 *   a framing error. What the host writes is read and thrown away: the firmware hears nothing.
 *   LOG gets "m VALUE CYCLE" per write of the GPIOR0 byte (data address GPIOR0), "f CYCLE"
 *   per framing error and, at the end, "b BYTES" (decoded), "s ADDR RAMEND" (ADDR the lowest
 *   RAM byte from PAINT_FROM up that no longer holds the firmware's 0xA5 paint: the stack's
 *   high-water mark; RAMEND + 1 if none) and "e STATE CYCLE".
 */
#include <fcntl.h>
#include <pty.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include <simavr/avr_ioport.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_cycle_timers.h>

static avr_t *avr;
static FILE *logf, *outf;
static int master = -1;
static unsigned gpior0, adc_ch[2];
static avr_cycle_count_t bit_cycles;
static uint8_t level = 0, busy = 0, shift = 0;
static int bitno;
static unsigned long decoded;
static uint32_t sweep = 12345u;

static void fail(const char *why)
{
  fprintf(stderr, "simavr_softuart: %s\n", why);
  exit(3);
}

#include "simavr_load.h"
#include "simavr_board.h"

static void put_byte(uint8_t b)
{
  decoded++;
  if (outf)
    fputc(b, outf);
  if (write(master, &b, 1) < 0) {
    /* nobody reading and the pty full: the byte is lost, as on a wire */
  }
}

/* One sample in the middle of a bit: 0 the start bit, 1..8 data, 9 the stop bit. */
static avr_cycle_count_t sample(struct avr_t *a, avr_cycle_count_t when, void *p)
{
  (void)a; (void)p;
  if (bitno == 0 && level) {
    busy = 0; /* a glitch, not a start bit */
    return 0;
  }
  if (bitno >= 1 && bitno <= 8)
    shift = (uint8_t)((shift >> 1) | (level ? 0x80u : 0u));
  if (bitno == 9) {
    if (level)
      put_byte(shift);
    else
      fprintf(logf, "f %llu\n", (unsigned long long)when);
    busy = 0;
    return 0;
  }
  bitno++;
  return when + bit_cycles;
}

static void tx_changed(struct avr_irq_t *irq, uint32_t value, void *p)
{
  (void)irq; (void)p;
  if (level && !value && !busy) {
    busy = 1;
    bitno = 0;
    shift = 0;
    avr_cycle_timer_register(avr, bit_cycles / 2, sample, NULL);
  }
  level = value ? 1 : 0;
}

static void set_mv(unsigned left, unsigned right)
{
  set_adc_mv(avr, adc_ch[0], left);
  set_adc_mv(avr, adc_ch[1], right);
}

/* The Sharp voltages in `path`, if it holds two integers */
static void poll_mv(const char *path)
{
  int mv[2];
  if (read_mv_file(path, mv) && mv[0] >= 0 && mv[1] >= 0)
    set_mv((unsigned)mv[0], (unsigned)mv[1]);
}

/* The sweep: a new seeded pair every 50 ms, one in 16 at a rail (0 V or 5 V). */
static avr_cycle_count_t next_pair(struct avr_t *a, avr_cycle_count_t when, void *p)
{
  unsigned mv[2], i;
  (void)a; (void)p;
  for (i = 0; i < 2; i++) {
    sweep = sweep * 1103515245u + 12345u;
    mv[i] = 300u + (sweep >> 16) % 2800u;
    if (((sweep >> 8) & 15u) == 0u)
      mv[i] = ((sweep >> 4) & 1u) ? 5000u : 0u;
  }
  set_mv(mv[0], mv[1]);
  return when + AVR_HZ / 20;
}

static void open_pty(void)
{
  struct termios raw;
  int slave;
  memset(&raw, 0, sizeof raw);
  cfmakeraw(&raw);
  if (openpty(&master, &slave, NULL, &raw, NULL) < 0)
    fail("cannot open a pty");
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  printf("pty %s\n", ttyname(slave)); /* the slave stays open: no EIO when a reader leaves */
  fflush(stdout);
}

static unsigned lowest_touched(unsigned from)
{
  unsigned a;
  for (a = from; a <= avr->ramend; a++)
    if (avr->data[a] != 0xA5u)
      return a;
  return avr->ramend + 1;
}

int main(int argc, char **argv)
{
  double seconds, t0;
  int realtime, s;
  uint8_t junk[64];
  avr_cycle_count_t end, next_pace = 0, next_mv = 0;
  const char *mv_file = getenv("BVQ_MV_FILE");

  if (argc < 15)
    fail("usage: MCU ELF SECONDS LOG MV_LEFT MV_RIGHT REALTIME BIT_CYCLES TX_BIT ADC_LEFT ADC_RIGHT "
         "GPIOR0 PAINT_FROM OUT");
  seconds = atof(argv[3]);
  realtime = atoi(argv[7]);
  bit_cycles = (avr_cycle_count_t)strtoul(argv[8], NULL, 0);
  adc_ch[0] = (unsigned)atoi(argv[10]);
  adc_ch[1] = (unsigned)atoi(argv[11]);
  gpior0 = (unsigned)strtoul(argv[12], NULL, 0);
  if (bit_cycles < 4 || adc_ch[0] > 7 || adc_ch[1] > 7)
    fail("bad BIT_CYCLES or ADC channel");
  logf = fopen(argv[4], "w");
  outf = strcmp(argv[14], "-") ? fopen(argv[14], "wb") : NULL;
  if (!logf || (strcmp(argv[14], "-") && !outf))
    fail("cannot open LOG or OUT");
  avr = load_avr(argv[2], argv[1]);
  avr_register_io_write(avr, (avr_io_addr_t)gpior0, log_mark, logf);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), atoi(argv[9])), tx_changed, NULL);
  if (atoi(argv[5]) < 0)
    avr_cycle_timer_register(avr, 1, next_pair, NULL);
  else
    set_mv((unsigned)atoi(argv[5]), (unsigned)atoi(argv[6]));
  open_pty();

  watch_signals();
  end = seconds > 0 ? (avr_cycle_count_t)(seconds * (double)AVR_HZ) : 0;
  t0 = wall();
  while (!stop) {
    s = avr_run(avr);
    if (s == cpu_Done || s == cpu_Crashed)
      break;
    if (end && avr->cycle >= end)
      break;
    if (mv_file && avr->cycle >= next_mv) {
      next_mv = avr->cycle + MV_POLL_CYCLES;
      poll_mv(mv_file);
    }
    if (avr->cycle >= next_pace) {
      next_pace = avr->cycle + PACE_CYCLES;
      while (read(master, junk, sizeof junk) > 0) {
      }
      if (realtime)
        pace(avr, t0);
    }
  }
  fprintf(logf, "b %lu\ns %u %u\ne %d %llu\n", decoded, lowest_touched((unsigned)strtoul(argv[13], NULL, 0)),
          (unsigned)avr->ramend, avr->state, (unsigned long long)avr->cycle);
  fclose(logf);
  if (outf)
    fclose(outf);
  fflush(stdout);
  _exit(avr->state == cpu_Crashed ? 4 : 0);
}
