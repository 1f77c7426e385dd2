/*
 * simavr_pipe.h -- the core harness's byte pipe (avr_main.c), for simavr_runner.c and
 * benchmarks/decide_profile.c: each read of the input register (GPIOR2) takes the next byte of
 * one file (0 past its end), each write of the output register (GPIOR1) appends a byte to another.
 */
#ifndef SIMAVR_PIPE_H
#define SIMAVR_PIPE_H

#include <stdio.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_io.h>

static uint8_t pipe_read(struct avr_t *a, avr_io_addr_t addr, void *in)
{
  int c = fgetc((FILE *)in);
  (void)a; (void)addr;
  return c == EOF ? 0 : (uint8_t)c;
}

static void pipe_write(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *out)
{
  (void)a; (void)addr;
  fputc(v, (FILE *)out);
}

/* Reads of data address `rd` come from `in`, writes of `wr` go to `out` */
static void pipe_connect(avr_t *a, unsigned rd, unsigned wr, FILE *in, FILE *out)
{
  avr_register_io_read(a, (avr_io_addr_t)rd, pipe_read, in);
  avr_register_io_write(a, (avr_io_addr_t)wr, pipe_write, out);
}

#endif
