/*
 * bvq_lut.h -- ADC code to mm, the twin of
 * bvq/pipeline/lut.py and reference.adc_to_mm.
 * Hand-written; the export prints the data it
 * reads before including it:
 *   BVQ_ADC_MAX    the ADC's full scale
 *   BVQ_LUT_SHIFT  ADC >> SHIFT is the knot
 *   BVQ_LUT_STEP8  1: no step exceeds 255 mm and
 *                  SHIFT <= 8 (checked at export)
 *   bvq_lut[]      the knots, mm, never rising,
 *                  from the last of the leading
 *                  equal ones to one past the
 *                  first of the trailing ones
 *                  (core.lut_span): a code
 *                  clamped to them reads what it
 *                  would between two equal knots
{% if lut_compact %}
 *                  -- here every {{ lut_every }}th of
 *                  them (the anchors), and
 *   bvq_lut_d[]    every knot's step to the
 *                  next, bytes: a knot is its
 *                  anchor less the steps between
{% endif %}
{% if lut_right %}
 *   bvq_lut_r[]    the right sensor's own unit's
 *                  knots, read by bvq_mm_r (the
 *                  same code on its table)
{% endif %}
 */
#ifndef BVQ_LUT_H
#define BVQ_LUT_H

#include "bvq_flash.h"

{% for fn, table, span in lut_sides %}
{% if not loop.first %}

{% endif %}
BVQ_INLINE uint16_t {{ fn }}(uint16_t adc)
{
{% if lut_compact %}
  const uint8_t *d;
  uint16_t hi;
  uint8_t i, j, step, frac8;
{% else %}
  const uint16_t *k;
  uint16_t hi;
#if BVQ_LUT_STEP8
  uint8_t step, frac8, lo1;
#else
  uint16_t lo, frac;
#endif
{% endif %}
  /* the knots past {{ span.tail }} equal it, and no
   * real ADC reads above full scale */
  if (adc > {{ span.hi }}u) {
    adc = {{ span.hi }}u;
  }
{% if span.lo %}
  /* the knots before {{ span.head }} equal it */
  if (adc < {{ span.lo }}u) {
    adc = {{ span.lo }}u;
  }
{% endif %}
  /* hidden from gcc's jump threading, which would
   * copy the rest of bvq_decide per clamp */
  BVQ_BYTE(adc);
{% if lut_compact %}
  /* the knot, from the span's first: its anchor
   * less the steps since (under 65: a byte) */
  i = (uint8_t)((uint8_t)(adc >> BVQ_LUT_SHIFT)
      - {{ span.head }}u);
  hi = BVQ_RD16(&{{ table }}[i / {{ lut_every }}u]);
  d = {{ table }}_d + (i & (uint8_t)~{{ lut_every - 1 }}u);
  for (j = i % {{ lut_every }}u; j; j--) {
    hi = (uint16_t)(hi - BVQ_RD8(d));
    d++;
  }
  step = BVQ_RD8(d);
  frac8 = (uint8_t)(adc << (8 - BVQ_LUT_SHIFT));
  BVQ_SUB_HI8(hi, step, frac8);
  return hi;
{% else %}
#if BVQ_LUT_STEP8
  /* the knot's byte offset, 2 * (adc >> SHIFT):
   * under 256 (65 knots), so a byte sum */
  k = (const uint16_t *)((const uint8_t *){{ table }}
      + (uint8_t)(((uint8_t)(adc >> (BVQ_LUT_SHIFT - 1))
      & 0xFEu) - {{ 2 * span.head }}u));
  /* the LUT never rises and no step exceeds a
   * byte: the low bytes' difference is the step.
   * (Reading all four bytes at once is no
   * faster: the AVR then needs four free
   * registers in a row, and gets them by
   * pushing.) */
  BVQ_RD_KNOT(k, hi, lo1);
  step = (uint8_t)((uint8_t)hi - lo1);
  /* frac << (8 - shift) makes the reference's
   * (step * frac) >> shift the high byte of an
   * 8 x 8 -> 16 bit product: one AVR mul, and
   * the same floor, bit for bit */
  frac8 = (uint8_t)(adc << (8 - BVQ_LUT_SHIFT));
  BVQ_SUB_HI8(hi, step, frac8);
  return hi;
#else
  k = {{ table }}
      + ((adc >> BVQ_LUT_SHIFT) - {{ span.head }}u);
  hi = BVQ_RD16(k);
  lo = BVQ_RD16(k + 1);
  frac = adc & ((1u << BVQ_LUT_SHIFT) - 1u);
  /* the LUT never rises, so hi - lo >= 0, and
   * (hi - lo) * frac fits 16 bits (checked at
   * export) */
  return (uint16_t)(hi - (uint16_t)(
      (uint16_t)((uint16_t)(hi - lo) * frac)
      >> BVQ_LUT_SHIFT));
#endif
{% endif %}
}
{% endfor %}

uint16_t bvq_adc_to_mm(uint16_t adc)
{
  return bvq_mm(adc);
}

#endif /* BVQ_LUT_H */
