/* Devantech SRF04 model: what the boards see on TRIG and ECHO.
 *
 * A TRIG pulse of at least 10 us starts a cycle on its falling edge (shorter pulses are
 * ignored, as are triggers while a cycle runs). After the PIC's trigger-to-burst delay (and
 * its jitter) the module sends its 8-cycle 40 kHz burst (the emitter side: a beacon's burst
 * goes into the scene's acoustics; the robot's own burst matters only when its transmitter is
 * still fitted) and raises ECHO once the burst is out; ECHO falls at the first detection or at
 * the timeout (~36 ms) when nothing is heard. One detection per trigger: whatever sound
 * crosses the threshold first while ECHO is high ends the cycle.
 *
 * Detection: every sound reaching the receiver has a peak amplitude, in units of the
 * comparator threshold. The receiver's envelope rises towards it as 1 - exp(-t / ring_up_us)
 * while the burst lasts, so a weaker sound (farther, off the beacon's axis, a reflection)
 * crosses the threshold later, and one whose envelope never reaches it is not heard at all.
 * ring_up_us = 0 and an infinite amplitude (the ideal module) detect at the arrival itself.
 */
#ifndef BN_SIM_SRF04_H
#define BN_SIM_SRF04_H

#include <stdint.h>

#include <simavr/sim_avr.h>

#include "sim_clock.h"

/* 8 cycles of 40 kHz. */
#define SRF04_BURST_US 200.0
#define SRF04_MIN_TRIGGER_US 10.0
/* simavr can end a compare-output pulse one CPU cycle early (the beacon's TRIG is 20 Timer1
 * ticks, exactly 10 us on the chip; simavr measured 9.9375 us once when the compare ISR took its
 * forced-fall path): one cycle short of 10 us still counts. */
#define SRF04_MIN_TRIGGER_TOLERANCE_CYCLES 1

typedef struct srf04 {
  const char* name;
  sim_clock_t* clock;
  avr_t* avr;
  sim_rng_t* rng;
  avr_irq_t* echo_pin; /* NULL: ECHO not wired (a beacon) */
  int powered;
  double trigger_delay_us, trigger_jitter_us, timeout_us, threshold_us_per_m;
  double ring_up_us; /* the receiver envelope's time constant; 0: threshold crossed at once */

  int trig_high;
  uint64_t trig_rise_cycle;
  int busy;
  uint64_t listen_from_cycle; /* ECHO high from here; 0 = not listening */
  int epoch;

  /* Emitter side: the burst leaves at `burst_cycle`. */
  void (*on_burst)(void* ctx, uint64_t burst_cycle);
  void* ctx;

  unsigned long triggers, short_triggers, ignored_triggers, detections, timeouts, missed, weak;
} srf04_t;

void srf04_attach(srf04_t* s, sim_clock_t* clock, avr_t* avr, sim_rng_t* rng, const char* name,
                  char trig_port, int trig_pin, char echo_port, int echo_pin);
/* A sound reaches the receiver at `arrival_cycle`, `range_m` of path away, with its peak
 * `amplitude` in units of the detection threshold (INFINITY: the ideal module). */
void srf04_hear(srf04_t* s, uint64_t arrival_cycle, double range_m, double amplitude);
/* How long after its arrival a sound of this amplitude crosses the threshold (us), or a
 * negative number when it never does. */
double srf04_threshold_delay_us(const srf04_t* s, double amplitude);
/* The module loses power (ends any cycle) or gets it back. */
void srf04_set_powered(srf04_t* s, int powered);

#endif /* BN_SIM_SRF04_H */
