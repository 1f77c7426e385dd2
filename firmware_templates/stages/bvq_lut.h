/*
 * bvq_lut.h -- ADC code to mm, the twin of
 * bvq/pipeline/lut.py and reference.adc_to_mm.
 * Hand-written; the export prints the data it
 * reads before including it:
 *   BVQ_ADC_MAX    the ADC's full scale
 *   BVQ_LUT_SHIFT  ADC >> SHIFT is the knot
 *   BVQ_LUT_STEP8  1: no step exceeds 255 mm and
 *                  SHIFT <= 8 (checked at export)
 *   bvq_lut[]      65 knots, mm, never rising; the
 *                  last past full scale, so i + 1
 *                  never runs off the end
{% if lut_right %}
 *   bvq_lut_r[]    the right sensor's own unit's
 *                  knots, read by bvq_mm_r (the
 *                  same code on its table)
{% endif %}
 */
#ifndef BVQ_LUT_H
#define BVQ_LUT_H

#include "bvq_flash.h"

{% for fn, table in lut_sides %}
{% if not loop.first %}

{% endif %}
static uint16_t {{ fn }}(uint16_t adc)
{
  const uint16_t *k;
  uint16_t hi;
#if BVQ_LUT_STEP8
  uint8_t step, frac8;
#else
  uint16_t lo, frac;
#endif
  /* guard only: no real ADC reads above max */
  if (adc > BVQ_ADC_MAX) {
    adc = BVQ_ADC_MAX;
  }
  k = &{{ table }}[adc >> BVQ_LUT_SHIFT];
  hi = BVQ_RD16(k);
#if BVQ_LUT_STEP8
  /* the LUT never rises and no step exceeds a
   * byte: the low bytes' difference is the step.
   * (Reading all four bytes at once is no
   * faster: the AVR then needs four free
   * registers in a row, and gets them by
   * pushing.) */
  step = (uint8_t)((uint8_t)hi - BVQ_RD_LO8(k + 1));
  /* frac << (8 - shift) makes the reference's
   * (step * frac) >> shift the high byte of an
   * 8 x 8 -> 16 bit product: one AVR mul, and
   * the same floor, bit for bit */
  frac8 = (uint8_t)(adc << (8 - BVQ_LUT_SHIFT));
  return (uint16_t)(hi - (uint8_t)(
      (uint16_t)((uint16_t)step * frac8) >> 8));
#else
  lo = BVQ_RD16(k + 1);
  frac = adc & ((1u << BVQ_LUT_SHIFT) - 1u);
  /* the LUT never rises, so hi - lo >= 0, and
   * (hi - lo) * frac fits 16 bits (checked at
   * export) */
  return (uint16_t)(hi - (uint16_t)(
      (uint16_t)((uint16_t)(hi - lo) * frac)
      >> BVQ_LUT_SHIFT));
#endif
}
{% endfor %}

uint16_t bvq_adc_to_mm(uint16_t adc)
{
  return bvq_mm(adc);
}

#endif /* BVQ_LUT_H */
