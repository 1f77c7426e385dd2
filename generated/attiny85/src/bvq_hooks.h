/*
 * bvq_hooks.h -- the places where a robot plugs its
 * own parts into the generated firmware.
 *
 * Each hook has a weak default in bvq_hooks.c. To
 * replace one, define a function with the same
 * name and signature in any .c/.cpp file of the
 * project: the linker then takes yours.
 */
#ifndef BVQ_HOOKS_H
#define BVQ_HOOKS_H

#include "bvq_policy.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bearing to the goal (65536 = 360 deg, CCW +).
 * Gets the odometry's value; return it, or a
 * compass / beacon estimate instead. */
uint16_t bvq_hook_bearing(uint16_t odometric);

/* Extra state bits: bit 0 (BVQ_FLAG_CONTACT) is a
 * bumper or stall switch. Default: none. */
uint8_t bvq_hook_flags(void);

/* Called once per tick, after the motors are set,
 * outside the timed region: telemetry goes here. */
void bvq_on_tick(const bvq_tick_t *t);

#ifdef __cplusplus
}
#endif

#endif /* BVQ_HOOKS_H */
