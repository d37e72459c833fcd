/* The timer modes simavr 1.6 leaves out, for the ATmega328P and ATmega2560/1280.
 *
 * simavr 1.6's timer tables have no entry for phase-correct PWM with a fixed TOP (WGM 1 on the
 * 8-bit timers; WGM 1, 2, 3 on the 16-bit ones), the mode Arduino's init() puts every timer it
 * does not use for millis() in, ready for analogWrite(). A timer in a mode without an entry is
 * configured with TOP 0: it "overflows" every prescaled clock, a simavr cycle timer every 64 CPU
 * cycles at Arduino's prescaler 64, for as long as the board runs (four such timers on the
 * robot, one on each beacon; a sleeping beacon then wakes the simulator every 4 us). The images
 * never use these timers, but each one cost more simulator time than the beacon's whole
 * firmware.
 *
 * timer_modes_install() fills those entries with simavr's own model of the PWM modes of that
 * TOP (avr_timer_wgm_fc_pwm, 8/9/10 bit). simavr counts single-slope: TOV comes every TOP + 1
 * prescaled clocks where the chip's dual-slope counter takes 2 x TOP, and TCNT reads as an
 * up-counter. Nothing in the images reads these timers. Modes simavr already has are left
 * alone.
 */
#ifndef BN_SIM_TIMER_MODES_H
#define BN_SIM_TIMER_MODES_H

#include <simavr/sim_avr.h>

/* Call after avr_init(), before the firmware runs. Returns how many table entries it filled. */
int timer_modes_install(avr_t* avr);

#endif /* BN_SIM_TIMER_MODES_H */
