/*
 * bvq_flash.h -- how the core's stages read their
 * tables, and the compiler hints they share.
 * Hand-written, the same for every export.
 */
#ifndef BVQ_FLASH_H
#define BVQ_FLASH_H

#include <stdint.h>

/* Tables live in flash. On AVR, const data is
 * copied to RAM unless PROGMEM, and must then
 * be read with pgm_read_*; elsewhere const is
 * enough. BVQ_FLASH is that one switch. */
#if defined(__AVR__)
#include <avr/pgmspace.h>
#define BVQ_FLASH PROGMEM
#define BVQ_RD8(p) pgm_read_byte(p)
#define BVQ_RD16(p) pgm_read_word(p)
/* four bytes in one go: lpm Z+ walks the
 * pointer, no address sums in between */
#define BVQ_RD32(p) pgm_read_dword(p)
#else
#define BVQ_FLASH
#define BVQ_RD8(p) (*(p))
#define BVQ_RD16(p) (*(p))
#endif

/* The low byte of a 16-bit entry: AVR is
 * little endian, elsewhere take it by value. */
#if defined(__AVR__)
#define BVQ_RD_LO8(p) BVQ_RD8((const uint8_t *)(p))
#else
#define BVQ_RD_LO8(p) ((uint8_t)*(p))
#endif

/* A 16-bit knot (hi) and the low byte of the
 * next one (lo1): on AVR one walk of Z, three
 * lpm Z+ with no address sums between them. */
#if defined(__AVR__) && defined(__GNUC__)
#define BVQ_RD_KNOT(p, hi, lo1) \
  __asm__("lpm %A0, Z+\n\tlpm %B0, Z+\n\tlpm %1, Z" \
          : "=&r"(hi), "=&r"(lo1), "+z"(p))
#else
#define BVQ_RD_KNOT(p, hi, lo1) \
  ((hi) = BVQ_RD16(p), (lo1) = BVQ_RD_LO8((p) + 1))
#endif

/* x -= (a * b) >> 8 for bytes a, b (x 16 bits,
 * no borrow out of it: checked by the caller's
 * rule): on an AVR with mul one mul and its
 * high byte taken off x, 5 cycles where gcc
 * spends 9 moving the product about (the
 * ATtiny85 has no mul: the C). */
#if defined(__AVR__) && defined(__GNUC__) \
    && defined(__AVR_HAVE_MUL__)
#define BVQ_SUB_HI8(x, a, b) \
  __asm__("mul %1, %2\n\tsub %A0, r1\n\tsbci %B0, 0\n\tclr r1" \
          : "+d"(x) : "r"(a), "r"(b))
#else
#define BVQ_SUB_HI8(x, a, b) ((x) = (uint16_t)((x) \
    - (uint8_t)((uint16_t)((uint16_t)(a) * (b)) >> 8)))
#endif

/* y = (g * p) >> 8 for a byte g and a 16-bit p,
 * exactly g * hi + ((g * lo) >> 8) (at most
 * 65279): on AVR two muls and three adds. */
#if defined(__AVR__) && defined(__GNUC__) \
    && defined(__AVR_HAVE_MUL__)
#define BVQ_MUL_HI8(y, g, p) \
  __asm__("mul %A1, %2\n\tmov %A0, r1\n\tclr %B0\n\t" \
          "mul %B1, %2\n\tadd %A0, r0\n\tadc %B0, r1\n\tclr r1" \
          : "=&r"(y) : "r"(p), "r"(g))
#else
#define BVQ_MUL_HI8(y, g, p) ((y) = (uint16_t)( \
    (uint16_t)(g) * (uint8_t)((p) >> 8) \
    + (uint8_t)((uint16_t)((uint16_t)(g) \
    * (uint8_t)(p)) >> 8)))
#endif

/* y = (((a * b) >> 8) * c) >> 8 for bytes a, b, c:
 * two muls, each product's high byte (the goal
 * bias's w, g and k). */
#if defined(__AVR__) && defined(__GNUC__) \
    && defined(__AVR_HAVE_MUL__)
#define BVQ_HI8_HI8(y, a, b, c) \
  __asm__("mul %1, %2\n\tmov %0, r1\n\tmul %0, %3\n\t" \
          "mov %0, r1\n\tclr r1" \
          : "=&r"(y) : "r"(a), "r"(b), "r"(c))
#else
#define BVQ_HI8_HI8(y, a, b, c) ((y) = (uint8_t)( \
    (uint16_t)((uint8_t)((uint16_t)((uint16_t)(a) \
    * (b)) >> 8) * (uint16_t)(c)) >> 8))
#endif

/* Two adjacent 16-bit entries as one 32-bit
 * word, p[0] in the low half; elsewhere the
 * halves are joined by value (any byte
 * order). */
#if defined(__AVR__)
#define BVQ_RD_PAIR(p) BVQ_RD32(p)
#else
#define BVQ_RD_PAIR(p) ((uint32_t)(uint16_t)(p)[0] \
    | (uint32_t)(uint16_t)(p)[1] << 16)
#endif

/* 4 (or 2) adjacent int8 Q-values, p[0] in the
 * lowest byte. */
#if defined(__AVR__)
#define BVQ_RD_Q4(p) BVQ_RD32(p)
#define BVQ_RD_Q2(p) BVQ_RD16(p)
#else
#define BVQ_RD_Q4(p) (BVQ_RD_Q2(p) \
    | (uint32_t)BVQ_RD_Q2((p) + 2) << 16)
#define BVQ_RD_Q2(p) ((uint16_t)((uint8_t)(p)[0] \
    | (uint16_t)(uint8_t)(p)[1] << 8))
#endif
#define BVQ_RD_Q1(p) ((uint8_t)BVQ_RD8(p))

/* gcc forgets that the top byte of a 16-bit
 * value is a byte and multiplies it 16 x 16;
 * an empty asm hides where it came from, so
 * one 8 x 8 AVR mul does. */
#if defined(__AVR__) && defined(__GNUC__)
#define BVQ_BYTE(x) __asm__("" : "+r"(x))
#else
#define BVQ_BYTE(x) ((void)0)
#endif

/* The Arduino build uses -Os (and LTO), which
 * turns each constant 16-bit shift into a loop;
 * this small hot path is worth compiling for
 * speed, and kept out of line so LTO cannot fold
 * it back into -Os code. */
#if defined(__AVR__) && defined(__GNUC__)
#pragma GCC optimize("O2")
#define BVQ_HOT __attribute__((noinline, optimize("O2")))
#else
#define BVQ_HOT
#endif
/* the reflex's cut is inlined: called twice a
 * decision, its call and the registers it
 * saves cost an AVR about 40 cycles */
#if defined(__GNUC__)
#define BVQ_INLINE static inline __attribute__((always_inline))
#else
#define BVQ_INLINE static inline
#endif

#endif /* BVQ_FLASH_H */
