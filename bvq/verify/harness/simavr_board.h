/*
 * simavr_board.h -- what the harnesses that run a whole firmware as a board share
 * (simavr_pty.c, simavr_softuart.c, simavr_nv.c): the firmware's GPIOR0 marks logged, Sharp
 * voltages on ADC channels and from BVQ_MV_FILE, an EEPROM image loaded, a stop on
 * SIGTERM/SIGINT and simulated time paced to the wall clock.
 * Include after simavr_load.h (its fail() and AVR_HZ).
 */
#ifndef SIMAVR_BOARD_H
#define SIMAVR_BOARD_H

#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include <simavr/avr_adc.h>
#include <simavr/avr_eeprom.h>
#include <simavr/sim_avr.h>

#define PACE_CYCLES (AVR_HZ / 2000)  /* pace every 0.5 ms of simulated time */
#define MV_POLL_CYCLES (AVR_HZ / 100) /* read BVQ_MV_FILE every 10 ms of simulated time */

/* set by SIGTERM or SIGINT once watch_signals() ran: the run loop ends */
static volatile sig_atomic_t stop;

static void on_signal(int s)
{
  (void)s;
  stop = 1;
}

static inline void watch_signals(void)
{
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
}

/* A write of the firmware's mark register, logged as "m VALUE CYCLE" to the FILE * `log`
 * (avr_register_io_write(avr, GPIOR0, log_mark, logfile)) */
static inline void log_mark(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *log)
{
  a->data[addr] = v;
  fprintf((FILE *)log, "m %u %llu\n", v, (unsigned long long)a->cycle);
}

/* mV on ADC channel `ch` (simavr converts against AVCC = 5000 mV: simavr_load.h) */
static inline void set_adc_mv(avr_t *a, unsigned ch, uint32_t mv)
{
  avr_raise_irq(avr_io_getirq(a, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ch), mv);
}

/* The two integers (mV left, mV right) of the file `path` names into mv[]: 1 if it holds them */
static inline int read_mv_file(const char *path, int mv[2])
{
  int ok;
  FILE *f = fopen(path, "r");
  if (!f)
    return 0;
  ok = fscanf(f, "%d %d", &mv[0], &mv[1]) == 2;
  fclose(f);
  return ok;
}

/* The EEPROM's first n bytes from image, the rest left as it is (erased) */
static inline void set_eeprom(avr_t *a, const uint8_t *image, unsigned n)
{
  avr_eeprom_desc_t d;
  d.ee = (uint8_t *)image;
  d.offset = 0;
  d.size = (uint16_t)n;
  avr_ioctl(a, AVR_IOCTL_EEPROM_SET, &d); /* simavr 1.6 answers -1 even when it copied: read it back */
  d.ee = NULL;
  avr_ioctl(a, AVR_IOCTL_EEPROM_GET, &d);
  if (!d.ee || memcmp(d.ee, image, n))
    fail("cannot load the EEPROM image");
}

static inline double wall(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* Sleep while simulated time is more than 0.5 ms ahead of the wall clock's since t0 */
static inline void pace(const avr_t *a, double t0)
{
  double ahead = (double)a->cycle / (double)AVR_HZ - (wall() - t0);
  if (ahead > 0.0005) {
    struct timespec d = {0, (long)(ahead * 1e9)};
    nanosleep(&d, NULL);
  }
}

#endif
