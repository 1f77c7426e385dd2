/*
 * simavr_mega.h -- the ATmega2560 start-up both simavr harnesses share:
 * read the ELF, make the core, 5 V supplies, simavr's own log off.
 * Include after the harness's fail(const char *).
 */
#ifndef SIMAVR_MEGA_H
#define SIMAVR_MEGA_H

#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

#define MEGA_HZ 16000000u

static avr_t *load_mega(const char *elf)
{
  elf_firmware_t f;
  avr_t *a;
  memset(&f, 0, sizeof f);
  if (elf_read_firmware(elf, &f))
    fail("cannot read ELF");
  a = avr_make_mcu_by_name("atmega2560");
  if (!a)
    fail("no atmega2560 core in libsimavr");
  avr_init(a);
  avr_load_firmware(a, &f);
  a->frequency = MEGA_HZ;
  a->vcc = a->avcc = a->aref = 5000;
  a->log = 0;
  return a;
}

#endif
