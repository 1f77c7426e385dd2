/*
 * simavr_load.h -- the AVR start-up both simavr harnesses share:
 * read the ELF, make the core named on the command line (atmega2560,
 * atmega328p, ...), 5 V supplies, simavr's own log off.
 * Include after the harness's fail(const char *).
 */
#ifndef SIMAVR_LOAD_H
#define SIMAVR_LOAD_H

#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

#define AVR_HZ 16000000u

static avr_t *load_avr(const char *elf, const char *mcu)
{
  elf_firmware_t f;
  avr_t *a;
  memset(&f, 0, sizeof f);
  if (elf_read_firmware(elf, &f))
    fail("cannot read ELF");
  a = avr_make_mcu_by_name(mcu);
  if (!a)
    fail("no such AVR core in libsimavr");
  avr_init(a);
  avr_load_firmware(a, &f);
  a->frequency = AVR_HZ;
  a->vcc = a->avcc = a->aref = 5000;
  a->log = 0;
  return a;
}

#endif
