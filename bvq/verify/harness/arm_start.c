/*
 * arm_start.c -- reset for the qemu vector harness: copy .data, zero .bss,
 * open semihosting, run main with fixed host file names, exit with its
 * status (qemu passes it through).
 */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(int argc, char **argv);
extern void initialise_monitor_handles(void);

void Reset_Handler(void);

static void fault(void)
{
  exit(4);
}

__attribute__((section(".vectors"), used))
static void (*const vectors[16])(void) = {
  (void (*)(void))(&_estack), Reset_Handler, fault, fault,
  fault, fault, fault, 0, 0, 0, 0, fault, fault, 0, fault, fault,
};

void Reset_Handler(void)
{
  static char a0[] = "vectors", a1[] = "vin.bin", a2[] = "vout.bin";
  static char *argv[] = {a0, a1, a2, 0};
  uint32_t *s = &_sidata, *d = &_sdata;
  while (d < &_edata)
    *d++ = *s++;
  for (d = &_sbss; d < &_ebss;)
    *d++ = 0;
  initialise_monitor_handles();
  exit(main(3, argv));
}

/* newlib's exit() runs destructors through _fini; there are none. */
void _fini(void);
void _fini(void)
{
}
