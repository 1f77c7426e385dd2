/*
 * board.h -- the STM32F103 ("Blue Pill") registers
 * this firmware touches, by address (RM0008), so the
 * project needs no vendor library.
 */
#ifndef BOARD_H
#define BOARD_H

#include <stdint.h>

#define REG(a) (*(volatile uint32_t *)(a))

#define RCC_CR       REG(0x40021000u)
#define RCC_CFGR     REG(0x40021004u)
#define RCC_AHBENR   REG(0x40021014u)
#define RCC_APB2ENR  REG(0x40021018u)
#define RCC_APB1ENR  REG(0x4002101Cu)
#define FLASH_ACR    REG(0x40022000u)

#define GPIOA_CRL    REG(0x40010800u)
#define GPIOA_CRH    REG(0x40010804u)
#define GPIOB_CRL    REG(0x40010C00u)
#define GPIOB_CRH    REG(0x40010C04u)
#define GPIOB_BSRR   REG(0x40010C10u)

#define ADC1_SR      REG(0x40012400u)
#define ADC1_CR1     REG(0x40012404u)
#define ADC1_CR2     REG(0x40012408u)
#define ADC1_SMPR2   REG(0x40012410u)
#define ADC1_SQR1    REG(0x4001242Cu)
#define ADC1_SQR3    REG(0x40012434u)
#define ADC1_DR      REG(0x4001244Cu)

/* DMA1 channel 1 (ADC1's request): the scan's
 * results into RAM, circular (RM0008 13.4.3) */
#define DMA1_CCR1    REG(0x40020008u)
#define DMA1_CNDTR1  REG(0x4002000Cu)
#define DMA1_CPAR1   REG(0x40020010u)
#define DMA1_CMAR1   REG(0x40020014u)

#define TIM3_CR1     REG(0x40000400u)
#define TIM3_EGR     REG(0x40000414u)
#define TIM3_CCMR1   REG(0x40000418u)
#define TIM3_CCER    REG(0x40000420u)
#define TIM3_PSC     REG(0x40000428u)
#define TIM3_ARR     REG(0x4000042Cu)
#define TIM3_CCR1    REG(0x40000434u)
#define TIM3_CCR2    REG(0x40000438u)

#define USART1_SR    REG(0x40013800u)
#define USART1_DR    REG(0x40013804u)
#define USART1_BRR   REG(0x40013808u)
#define USART1_CR1   REG(0x4001380Cu)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE  (1u << 7)
#define USART_SR_ORE  (1u << 3)
#define USART_CR1_UE  (1u << 13)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TE  (1u << 3)
#define USART_CR1_RE  (1u << 2)
#define USART1_IRQN  37u
#define NVIC_ISER1   REG(0xE000E104u)

/* Encoder mode 2 counts channel A's (TI1) edges up
 * or down by channel B's level (TI2): TIM4 on PB6/
 * PB7 (left), TIM2 remapped to PA15/PB3 (right). */
#define AFIO_MAPR    REG(0x40010004u)
#define TIM2_CR1     REG(0x40000000u)
#define TIM2_SMCR    REG(0x40000008u)
#define TIM2_CCMR1   REG(0x40000018u)
#define TIM2_CNT     REG(0x40000024u)
#define TIM2_ARR     REG(0x4000002Cu)
#define TIM4_CR1     REG(0x40000800u)
#define TIM4_SMCR    REG(0x40000808u)
#define TIM4_CCMR1   REG(0x40000818u)
#define TIM4_CNT     REG(0x40000824u)
#define TIM4_ARR     REG(0x4000082Cu)

#define SYST_CSR     REG(0xE000E010u)
#define SYST_RVR     REG(0xE000E014u)
#define SYST_CVR     REG(0xE000E018u)
#define DEMCR        REG(0xE000EDFCu)
#define DWT_CTRL     REG(0xE0001000u)
#define DWT_CYCCNT   REG(0xE0001004u)

#ifdef BVQ_EMULATOR
/* `make emu`: QEMU's stm32vldiscovery (an STM32F100,
 * 8 KB SRAM) runs the core at a fixed 24 MHz and
 * models no RCC, ADC, DMA or timers: main.c skips
 * the PLL start and reads a fixed ADC sweep. Not
 * for a real chip. */
#define F_CPU_HZ 24000000u
#else
#define F_CPU_HZ 72000000u
#endif
#define TICK_HZ 50u
/* SysTick runs at 1 kHz (the ms clock); every
 * TICK_MS-th interrupt starts a control tick. */
#define TICK_MS (1000u / TICK_HZ)

/* Pins (Blue Pill):
 *   PA0 ADC1_IN0  left Sharp Vo
 *   PA1 ADC1_IN1  right Sharp Vo
 *   PA6 TIM3_CH1  left PWM   (TB6612 PWMA)
 *   PA7 TIM3_CH2  right PWM  (PWMB)
 *   PB12/PB13     AIN1/AIN2  (left direction)
 *   PB14/PB15     BIN1/BIN2  (right direction)
 *   PB1           STBY
 *   PB6/PB7       TIM4 CH1/CH2: left encoder A/B
 *   PA15/PB3      TIM2 CH1/CH2: right encoder A/B
 *   PA9/PA10      USART1 TX/RX, 115200 8N1 */
#define PIN_IN1_L 12
#define PIN_IN2_L 13
#define PIN_IN1_R 14
#define PIN_IN2_R 15
#define PIN_STBY 1

#endif /* BOARD_H */
