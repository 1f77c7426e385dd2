/*
 * decide_profile.c -- the core harness (bvq/verify/harness/avr_main.c) in
 * libsimavr, one instruction at a time, with every cycle spent between the
 * GPIOR0 marks 2 and 3 (one bvq_decide(), as simavr_runner.c counts it)
 * charged to the program counter of the instruction that spent it.
 *
 * decide_profile MCU ELF IN OUT CYC PCS
 *   IN, OUT, CYC as simavr_runner.c's `core` mode; PCS gets one line
 *   "byte-address cycles executions" per instruction that ran in a window.
 * bench_decide.py maps each address to its (inlined) stage with
 * avr-addr2line. Exit 0, or 3 with a message on stderr.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>

#define GPIOR0_ADDR 0x3E
#define GPIOR1_ADDR 0x4A
#define GPIOR2_ADDR 0x4B
#define MAX_PC (256u * 1024u)

static FILE *in, *out, *cyc;
static avr_cycle_count_t start;
static int inside;
static uint64_t cost[MAX_PC / 2], runs[MAX_PC / 2];

static void fail(const char *why)
{
  fprintf(stderr, "decide_profile: %s\n", why);
  exit(3);
}

#include "../bvq/verify/harness/simavr_load.h"
#include "../bvq/verify/harness/simavr_pipe.h"

static void wr_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  uint32_t n;
  (void)addr; (void)p;
  a->data[GPIOR0_ADDR] = v;
  if (v == 2) {
    start = a->cycle;
    inside = 1;
  } else if (v == 3 && inside) {
    n = (uint32_t)(a->cycle - start);
    fwrite(&n, 4, 1, cyc); /* the host is little endian, as the .cyc files are */
    inside = 0;
  }
}

int main(int argc, char **argv)
{
  avr_t *avr;
  FILE *pcs;
  uint32_t pc, i;
  avr_cycle_count_t before;
  int s;
  if (argc < 7)
    fail("usage: decide_profile MCU ELF IN OUT CYC PCS");
  avr = load_avr(argv[2], argv[1]);
  in = fopen(argv[3], "rb");
  out = fopen(argv[4], "wb");
  cyc = fopen(argv[5], "wb");
  pcs = fopen(argv[6], "w");
  if (!in || !out || !cyc || !pcs)
    fail("cannot open files");
  pipe_connect(avr, GPIOR2_ADDR, GPIOR1_ADDR, in, out);
  avr_register_io_write(avr, GPIOR0_ADDR, wr_gpior0, NULL);
  for (;;) {
    pc = avr->pc;
    before = avr->cycle;
    s = avr_run(avr);
    if (s == cpu_Done || s == cpu_Crashed)
      break;
    /* the window runs from the start of the instruction that writes mark
     * 2 (simavr stamps a write with the cycle its instruction began) to
     * the start of the one that writes 3: charge what is inside after
     * the step */
    if (inside && pc / 2 < MAX_PC / 2) {
      cost[pc / 2] += avr->cycle - before;
      runs[pc / 2]++;
    }
  }
  if (avr->state == cpu_Crashed)
    fail("firmware crashed");
  for (i = 0; i < MAX_PC / 2; i++) {
    if (runs[i])
      fprintf(pcs, "%u %llu %llu\n", (unsigned)(2 * i), (unsigned long long)cost[i],
              (unsigned long long)runs[i]);
  }
  fclose(pcs);
  fclose(out);
  fclose(cyc);
  return 0;
}
