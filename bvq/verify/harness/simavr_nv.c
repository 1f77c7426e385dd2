/*
 * simavr_nv.c -- power cuts in the middle of an online-learning sketch's EEPROM
 * writes (bvq/verify/powerloss.py).
 *
 * simavr_nv MCU ELF MV_L MV_R SECONDS Q_ADDR N_Q UPD_ADDR BOOT_ADDR EE_SIZE OUT [CUTS]
 *   Run: the sketch from an erased EEPROM (0xFF, EE_SIZE bytes), Sharp voltages MV_L/MV_R on
 *   ADC0/ADC1, for SECONDS of simulated time. OUT gets
 *     'T' u32 updates, i16 q[N_Q]: the live table (N_Q int16 at data address
 *         Q_ADDR, its u32 update count at UPD_ADDR) at the end of the first tick
 *         (GPIOR0 = 4) and of every tick whose update count moved;
 *     'W' u16 address, u8 value: every EEPROM byte write, in order.
 *   Then, for every k = 0 .. W (the writes made) and each of two images -- the
 *   EEPROM as it stood after k writes, and that with write k + 1 torn (its
 *   byte holds value ^ 0x5A) -- a fresh MCU boots from the image and, at the
 *   end of its first tick, OUT gets
 *     'B' u32 k, u8 torn, u8 boot (data address BOOT_ADDR), i16 q[N_Q].
 *   CUTS 0 leaves the boots out (a long run that counts the writes).
 * A write is the firmware setting EEPE while EEMPE is set (the datasheet's
 * sequence); simavr's own EEPROM model then stores it.
 * Exit 0, or 3 with a message on stderr.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>

#define GPIOR0_ADDR 0x3E
#define EECR_ADDR 0x3F
#define EEDR_ADDR 0x40
#define EEAR_ADDR 0x41
#define EEPE 0x02u
#define EEMPE 0x04u
#define MAX_WRITES 65536
#define EE_MAX 4096

static avr_t *avr;
static FILE *out;
static unsigned q_addr, n_q, upd_addr, boot_addr;
static int tick_end;
static avr_io_write_t ee_write;
static void *ee_param;
static int logging;
static uint16_t w_addr[MAX_WRITES];
static uint8_t w_val[MAX_WRITES];
static unsigned n_writes;

static void fail(const char *why)
{
  fprintf(stderr, "simavr_nv: %s\n", why);
  exit(3);
}

#include "simavr_load.h"
#include "simavr_board.h"

static void wr_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  (void)addr; (void)p;
  a->data[GPIOR0_ADDR] = v;
  if (v == 4)
    tick_end = 1;
}

/* the EEPROM control register: note a byte write, then simavr's own handler */
static void wr_eecr(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *p)
{
  if (logging && (v & EEPE) && (a->data[EECR_ADDR] & EEMPE)) {
    if (n_writes >= MAX_WRITES)
      fail("too many EEPROM writes");
    w_addr[n_writes] = (uint16_t)(a->data[EEAR_ADDR] | a->data[EEAR_ADDR + 1] << 8);
    w_val[n_writes] = a->data[EEDR_ADDR];
    fputc('W', out);
    fwrite(&w_addr[n_writes], 2, 1, out);
    fputc(w_val[n_writes], out);
    n_writes++;
  }
  ee_write(a, addr, v, p);
}

static avr_t *boot(const char *elf, const char *mcu, unsigned mv_l, unsigned mv_r, const uint8_t *image,
                   unsigned size)
{
  avr_io_addr_t io;
  avr = load_avr(elf, mcu);
  io = AVR_DATA_TO_IO(EECR_ADDR);
  ee_write = avr->io[io].w.c;
  ee_param = avr->io[io].w.param;
  if (!ee_write)
    fail("no EEPROM model on this core");
  avr->io[io].w.c = wr_eecr;
  avr->io[io].w.param = ee_param;
  avr_register_io_write(avr, GPIOR0_ADDR, wr_gpior0, NULL);
  set_adc_mv(avr, 0, mv_l);
  set_adc_mv(avr, 1, mv_r);
  set_eeprom(avr, image, size);
  return avr;
}

static int step(void)
{
  int s = avr_run(avr);
  return s == cpu_Done || s == cpu_Crashed;
}

static uint32_t rd32(unsigned a)
{
  return avr->data[a] | (uint32_t)avr->data[a + 1] << 8 | (uint32_t)avr->data[a + 2] << 16
      | (uint32_t)avr->data[a + 3] << 24;
}

/* run SECONDS from an erased EEPROM, logging the tables and the writes */
static void run(const char *elf, const char *mcu, unsigned mv_l, unsigned mv_r, double seconds, unsigned size)
{
  static uint8_t erased[EE_MAX];
  avr_cycle_count_t end;
  uint32_t last = 0xFFFFFFFFu;
  memset(erased, 0xFF, sizeof erased);
  boot(elf, mcu, mv_l, mv_r, erased, size);
  end = (avr_cycle_count_t)(seconds * AVR_HZ);
  logging = 1;
  while (avr->cycle < end) {
    if (step())
      fail("firmware stopped");
    if (tick_end) {
      tick_end = 0;
      if (rd32(upd_addr) != last) {
        last = rd32(upd_addr);
        fputc('T', out);
        fwrite(&last, 4, 1, out);
        fwrite(avr->data + q_addr, 2, n_q, out);
      }
    }
  }
  logging = 0;
}

/* boot from image, to the end of the first tick */
static void cut(const char *elf, const char *mcu, unsigned mv_l, unsigned mv_r, const uint8_t *image,
                unsigned size, uint32_t k, int torn)
{
  avr_cycle_count_t limit;
  boot(elf, mcu, mv_l, mv_r, image, size);
  limit = avr->cycle + AVR_HZ / 10;
  tick_end = 0;
  while (!tick_end) {
    if (step() || avr->cycle > limit)
      fail("no first tick after a boot");
  }
  fputc('B', out);
  fwrite(&k, 4, 1, out);
  fputc(torn, out);
  fputc(avr->data[boot_addr], out);
  fwrite(avr->data + q_addr, 2, n_q, out);
  avr_terminate(avr);
}

int main(int argc, char **argv)
{
  static uint8_t image[EE_MAX], torn[EE_MAX];
  unsigned mv_l, mv_r, size, k;
  if (argc < 12)
    fail("usage: MCU ELF MV_L MV_R SECONDS Q_ADDR N_Q UPD_ADDR BOOT_ADDR EE_SIZE OUT");
  mv_l = (unsigned)atoi(argv[3]);
  mv_r = (unsigned)atoi(argv[4]);
  q_addr = (unsigned)strtoul(argv[6], NULL, 0);
  n_q = (unsigned)strtoul(argv[7], NULL, 0);
  upd_addr = (unsigned)strtoul(argv[8], NULL, 0);
  boot_addr = (unsigned)strtoul(argv[9], NULL, 0);
  size = (unsigned)strtoul(argv[10], NULL, 0);
  out = fopen(argv[11], "wb");
  if (!out || size > EE_MAX)
    fail("cannot open OUT, or EE_SIZE over 4096");
  run(argv[2], argv[1], mv_l, mv_r, atof(argv[5]), size);
  memset(image, 0xFF, sizeof image);
  for (k = 0; k <= n_writes && (argc < 13 || atoi(argv[12])); k++) {
    cut(argv[2], argv[1], mv_l, mv_r, image, size, k, 0);
    if (k < n_writes) {
      memcpy(torn, image, size);
      torn[w_addr[k]] = (uint8_t)(w_val[k] ^ 0x5A);
      cut(argv[2], argv[1], mv_l, mv_r, torn, size, k, 1);
      image[w_addr[k]] = w_val[k];
    }
  }
  fclose(out);
  return 0;
}
