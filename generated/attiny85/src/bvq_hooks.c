/*
 * bvq_hooks.c -- weak defaults for bvq_hooks.h.
 * Override any of them in your own file.
 */
#include "bvq_hooks.h"

__attribute__((weak)) uint16_t
bvq_hook_bearing(uint16_t odometric)
{
  return odometric;
}

__attribute__((weak)) uint8_t bvq_hook_flags(void)
{
  return 0;
}

__attribute__((weak)) void
bvq_on_tick(const bvq_tick_t *t)
{
  (void)t;
}
