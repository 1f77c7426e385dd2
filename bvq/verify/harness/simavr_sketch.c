/*
 * simavr_sketch.c -- run a built sketch in libsimavr: Sharp voltages on ADC0/ADC1, wheel-encoder
 * edges on the encoder pins, and after every tick a snapshot of the sketch's state.
 *
 * simavr_sketch MCU ELF STEPS OUT NOW_ADDR NOW_SIZE ENC L R ADC_VEC LEAD ADDR...
 *   ENC: 0 no encoders, 1 single channel, 2 quadrature. L and R: five arguments each, the
 *   port letter and bit of channel A, the port letter and bit of channel B, and A's interrupt
 *   vector number (anything when ENC is 0). ADC_VEC: the ADC conversion-complete vector.
 *   LEAD: 0 puts a step's voltages on the ADC as soon as the step before it ends (right after
 *   its last tick); n > 0 puts them there n cycles before the next tick is due (the last tick's
 *   start + 320,000 cycles), so a test can see how old the samples a tick reads are.
 *   STEPS: u16 mv_left, u16 mv_right, u16 ticks, i16 edges_left, i16 edges_right, repeated.
 *   The voltages sit on the ADC for that many ticks; after each tick (GPIOR0 = 4) each wheel
 *   gets |edges| edges of channel A, 1500 cycles apart, in the direction of the sign (channel B
 *   set first so that the sketch's "A == B is backwards" reads it so).
 *   After every tick OUT gets: NOW_SIZE bytes of data memory at NOW_ADDR, one byte per ADDR,
 *   u32 cycles of the tick (marks 1 -> 4), u32 of decide (2 -> 3), u16 mv_left, u16 mv_right,
 *   u32 the most cycles one encoder interrupt took in the tick (from its vector to the end of
 *   its reti; the hardware's own entry, 4-5 cycles, comes before), u16 how many it served,
 *   u32 cycles between marks 5 and 6 (an online-learning sketch's learner half; 0 if none),
 *   u32 cycles spent in interrupts (any vector, its vector to the end of its reti) between
 *   marks 1 and 4, u32 the same between marks 2 and 3, u16 interrupts entered between marks 2
 *   and 3, u32 the most cycles one ADC interrupt took since the last tick, u16 how many ran,
 *   u32 their cycles together, u32 cycles since the last tick's mark 4 (the period they ran in).
 * With BVQ_PCS=FILE in the environment it also charges each cycle the sketch spends between
 * marks 1 and 4 outside interrupts to its instruction's address and writes FILE at the end, one
 * line "byte-address cycles executions" each (benchmarks/bench_tick_stages.py names them).
 * Exit 0, or 3 with a message on stderr.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/avr_adc.h>
#include <simavr/avr_ioport.h>

#define GPIOR0_ADDR 0x3E
#define EDGE_GAP 1500u
#define FIRST_EDGE 5000u
#define TICK_CYCLES 320000u
#define MAX_PC (256u * 1024u)

static avr_t *avr;
static FILE *out;
static avr_cycle_count_t mark[7];
static int ticks_done;
static unsigned now_addr, now_size, n_regs, regs[32];
static uint16_t mv[2];
static int enc_mode;

typedef struct {
  avr_irq_t *a, *b;
  unsigned vec;
  int level;      /* channel A now */
  int todo;       /* edges still to make this tick, signed */
} wheel_t;

static wheel_t wheel[2];
static int16_t edges[2];
static uint32_t isr_max;
static uint16_t isr_n;
static avr_cycle_count_t isr_at;
static int in_isr;
static unsigned isr_vec, adc_vec;
static int in_tick, in_decide;        /* between marks 1 and 4, 2 and 3 */
static uint32_t isr_tick, isr_decide; /* interrupt cycles inside them */
static uint16_t n_decide, adc_n;
static uint32_t adc_max, adc_sum;
static avr_cycle_count_t last_end;
static avr_irq_t *adc_irq[2];
static uint32_t pend[2];               /* voltages a LEAD step puts on the ADC */
static uint64_t *pc_cost, *pc_runs;    /* BVQ_PCS: the tick's cycles by address (words) */

static void fail(const char *why)
{
  fprintf(stderr, "simavr_sketch: %s\n", why);
  exit(3);
}

#include "simavr_load.h"

static void put(const void *p, size_t n)
{
  fwrite(p, 1, n, out);
}

static avr_cycle_count_t edge(struct avr_t *a, avr_cycle_count_t when, void *param)
{
  wheel_t *w = (wheel_t *)param;
  int fwd = w->todo > 0;
  (void)a;
  w->level = !w->level;
  if (enc_mode == 2)
    avr_raise_irq(w->b, fwd ? !w->level : w->level);
  avr_raise_irq(w->a, w->level);
  w->todo += fwd ? -1 : 1;
  return w->todo ? when + EDGE_GAP : 0;
}

static void snapshot(void)
{
  unsigned i;
  uint32_t t = (uint32_t)(mark[4] - mark[1]), d = (uint32_t)(mark[3] - mark[2]);
  uint32_t l = (uint32_t)(mark[6] - mark[5]), per = (uint32_t)(mark[4] - last_end);
  put(avr->data + now_addr, now_size);
  for (i = 0; i < n_regs; i++)
    fputc(avr->data[regs[i]], out);
  put(&t, 4);
  put(&d, 4);
  put(&mv[0], 2);
  put(&mv[1], 2);
  put(&isr_max, 4);
  put(&isr_n, 2);
  put(&l, 4);
  put(&isr_tick, 4);
  put(&isr_decide, 4);
  put(&n_decide, 2);
  put(&adc_max, 4);
  put(&adc_n, 2);
  put(&adc_sum, 4);
  put(&per, 4);
  isr_max = 0;
  isr_n = 0;
  isr_tick = isr_decide = adc_max = adc_sum = 0;
  n_decide = adc_n = 0;
  last_end = mark[4];
  mark[5] = mark[6] = 0;
}

static void wr_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  int k;
  (void)addr; (void)p;
  a->data[GPIOR0_ADDR] = v;
  if (v < 1 || v > 6)
    return;
  mark[v] = a->cycle;
  in_tick = v == 1 ? 1 : v == 4 ? 0 : in_tick;
  in_decide = v == 2 ? 1 : v == 3 ? 0 : in_decide;
  if (v != 4)
    return;
  snapshot();
  ticks_done++;
  for (k = 0; k < 2 && enc_mode; k++) {
    wheel[k].todo = edges[k];
    if (edges[k])
      avr_cycle_timer_register(a, FIRST_EDGE + (avr_cycle_count_t)k * (EDGE_GAP / 2), edge, &wheel[k]);
  }
}

/* an interrupt ended: its cycles, by vector and by the marks' window it ran in */
static void isr_done(uint32_t c)
{
  if (isr_vec == wheel[0].vec || isr_vec == wheel[1].vec) {
    isr_n++;
    if (c > isr_max)
      isr_max = c;
  }
  if (isr_vec == adc_vec) {
    adc_n++;
    adc_sum += c;
    if (c > adc_max)
      adc_max = c;
  }
  if (in_tick)
    isr_tick += c;
  if (in_decide) {
    isr_decide += c;
    n_decide++;
  }
}

/* one instruction; an interrupt is timed from its vector to its reti (interrupts do not nest
 * in these sketches: no ISR sets I) */
static int step(void)
{
  int was = avr->sreg[S_I];
  uint32_t pc = avr->pc;
  avr_cycle_count_t before = avr->cycle;
  int charge = pc_cost && in_tick && !in_isr && pc / 2 < MAX_PC / 2;
  int s = avr_run(avr);
  if (charge && !(was && !avr->sreg[S_I] && avr->interrupts.running_ptr)) {
    pc_cost[pc / 2] += avr->cycle - before; /* an instruction that entered an interrupt: not */
    pc_runs[pc / 2]++;
  }
  if (!in_isr && was && !avr->sreg[S_I] && avr->interrupts.running_ptr) {
    in_isr = 1;
    isr_at = avr->cycle;
    isr_vec = avr->interrupts.running[avr->interrupts.running_ptr - 1]->vector;
  } else if (in_isr && avr->sreg[S_I]) {
    in_isr = 0;
    isr_done((uint32_t)(avr->cycle - isr_at));
  }
  return s == cpu_Done || s == cpu_Crashed;
}

/* a LEAD step's voltages, on the ADC now */
static avr_cycle_count_t put_mv(struct avr_t *a, avr_cycle_count_t when, void *param)
{
  (void)a; (void)when; (void)param;
  avr_raise_irq(adc_irq[0], pend[0]);
  avr_raise_irq(adc_irq[1], pend[1]);
  return 0;
}

static void wheels(char **arg)
{
  int k;
  for (k = 0; k < 2; k++, arg += 5) {
    wheel[k].a = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(arg[0][0]), atoi(arg[1]));
    wheel[k].b = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(arg[2][0]), atoi(arg[3]));
    wheel[k].vec = (unsigned)atoi(arg[4]);
    if (enc_mode && !wheel[k].a)
      fail("no such encoder pin");
    if (enc_mode) {
      avr_raise_irq(wheel[k].a, 0);
      if (enc_mode == 2)
        avr_raise_irq(wheel[k].b, 0);
    }
  }
}

/* BVQ_PCS: every address the tick ran, its cycles and executions */
static void dump_pcs(const char *path)
{
  FILE *f = fopen(path, "w");
  uint32_t i;
  if (!f)
    fail("cannot write BVQ_PCS");
  for (i = 0; i < MAX_PC / 2; i++)
    if (pc_runs[i])
      fprintf(f, "%u %llu %llu\n", (unsigned)(2 * i), (unsigned long long)pc_cost[i],
              (unsigned long long)pc_runs[i]);
  fclose(f);
}

int main(int argc, char **argv)
{
  unsigned char st[10];
  int i;
  uint32_t lead;
  FILE *in;
  if (argc < 20)
    fail("usage: MCU ELF STEPS OUT NOW_ADDR NOW_SIZE ENC L(5) R(5) ADC_VEC LEAD ADDR...");
  avr = load_avr(argv[2], argv[1]);
  in = fopen(argv[3], "rb");
  out = fopen(argv[4], "wb");
  if (!in || !out)
    fail("cannot open files");
  now_addr = (unsigned)strtoul(argv[5], NULL, 0);
  now_size = (unsigned)strtoul(argv[6], NULL, 0);
  enc_mode = atoi(argv[7]);
  wheels(argv + 8);
  adc_vec = (unsigned)atoi(argv[18]);
  lead = (uint32_t)strtoul(argv[19], NULL, 0);
  if (lead >= TICK_CYCLES)
    fail("LEAD must be under a tick");
  for (i = 20; i < argc && n_regs < 32; i++)
    regs[n_regs++] = (unsigned)strtoul(argv[i], NULL, 0);
  if (getenv("BVQ_PCS")) {
    pc_cost = calloc(MAX_PC / 2, sizeof *pc_cost);
    pc_runs = calloc(MAX_PC / 2, sizeof *pc_runs);
    if (!pc_cost || !pc_runs)
      fail("out of memory");
  }
  avr_register_io_write(avr, GPIOR0_ADDR, wr_gpior0, NULL);
  adc_irq[0] = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0);
  adc_irq[1] = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC1);
  while (fread(st, 1, 10, in) == 10) {
    int want = ticks_done + (st[4] | st[5] << 8);
    avr_cycle_count_t limit, due = mark[1] + TICK_CYCLES - lead;
    mv[0] = (uint16_t)(st[0] | st[1] << 8);
    mv[1] = (uint16_t)(st[2] | st[3] << 8);
    edges[0] = (int16_t)(st[6] | st[7] << 8);
    edges[1] = (int16_t)(st[8] | st[9] << 8);
    pend[0] = mv[0];
    pend[1] = mv[1];
    if (lead && ticks_done && due > avr->cycle)
      avr_cycle_timer_register(avr, due - avr->cycle, put_mv, NULL);
    else
      put_mv(avr, 0, NULL);
    /* 50 Hz: a tick is 320,000 cycles; allow three */
    limit = avr->cycle + (avr_cycle_count_t)(want - ticks_done + 2) * 3u * TICK_CYCLES;
    while (ticks_done < want) {
      if (step())
        fail("firmware stopped");
      if (avr->cycle > limit)
        fail("no tick within three periods");
    }
  }
  fclose(out);
  if (pc_cost)
    dump_pcs(getenv("BVQ_PCS"));
  return 0;
}
