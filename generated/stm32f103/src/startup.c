/*
 * startup.c -- vector table and reset for the
 * STM32F103: copy .data from flash, zero .bss,
 * run main(). Only SysTick and USART1 (IRQ 37,
 * the telemetry port's RX) are used.
 */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata;
extern uint32_t _sbss, _ebss, _estack;
extern int main(void);
void SysTick_Handler(void);
void Reset_Handler(void);

void Default_Handler(void)
{
  for (;;) {
  }
}

/* bvq_port_usart1.c defines it when telemetry is
 * exported; otherwise the IRQ is never enabled. */
void USART1_IRQHandler(void)
    __attribute__((weak, alias("Default_Handler")));

#define IRQ_USART1 37

__attribute__((section(".isr_vector"), used))
static void (*const vectors[16 + IRQ_USART1 + 1])(void) = {
  (void (*)(void))(&_estack),
  Reset_Handler,
  Default_Handler, /* NMI */
  Default_Handler, /* HardFault */
  Default_Handler, /* MemManage */
  Default_Handler, /* BusFault */
  Default_Handler, /* UsageFault */
  0, 0, 0, 0,
  Default_Handler, /* SVCall */
  Default_Handler, /* DebugMon */
  0,
  Default_Handler, /* PendSV */
  SysTick_Handler,
  /* IRQ 0..36 unused: 0 entries never fetched */
  [16 + IRQ_USART1] = USART1_IRQHandler,
};

void Reset_Handler(void)
{
  uint32_t *s = &_sidata, *d = &_sdata;
  while (d < &_edata) {
    *d++ = *s++;
  }
  for (d = &_sbss; d < &_ebss;) {
    *d++ = 0;
  }
  main();
  for (;;) {
  }
}
