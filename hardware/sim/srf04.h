/* Devantech SRF04 model: what the boards see on TRIG and ECHO.
 *
 * A TRIG pulse of at least 10 us starts a cycle on its falling edge (shorter pulses are
 * ignored, as are triggers while a cycle runs). After the PIC's trigger-to-burst delay the
 * module sends its 8-cycle 40 kHz burst (the emitter side: a beacon's burst goes into the
 * scene's acoustics) and raises ECHO once the burst is out; ECHO falls at the first detection
 * (the receiver side: a burst arriving at the robot, after a threshold delay that grows with
 * range) or at the timeout (~36 ms) when nothing is heard. One detection per trigger.
 */
#ifndef BN_SIM_SRF04_H
#define BN_SIM_SRF04_H

#include <stdint.h>

#include <simavr/sim_avr.h>

#include "sim_clock.h"

/* 8 cycles of 40 kHz. */
#define SRF04_BURST_US 200.0
#define SRF04_MIN_TRIGGER_US 10.0

typedef struct srf04 {
  const char* name;
  sim_clock_t* clock;
  avr_t* avr;
  sim_rng_t* rng;
  avr_irq_t* echo_pin; /* NULL: ECHO not wired (a beacon) */
  int powered;
  double trigger_delay_us, trigger_jitter_us, timeout_us, threshold_us_per_m;

  int trig_high;
  uint64_t trig_rise_cycle;
  int busy;
  uint64_t listen_from_cycle; /* ECHO high from here; 0 = not listening */
  int epoch;

  /* Emitter side: the burst leaves at `burst_cycle`. */
  void (*on_burst)(void* ctx, uint64_t burst_cycle);
  void* ctx;

  unsigned long triggers, short_triggers, ignored_triggers, detections, timeouts, missed;
} srf04_t;

void srf04_attach(srf04_t* s, sim_clock_t* clock, avr_t* avr, sim_rng_t* rng, const char* name,
                  char trig_port, int trig_pin, char echo_port, int echo_pin);
/* A burst reaches the receiver at `arrival_cycle` from `range_m` away. */
void srf04_hear(srf04_t* s, uint64_t arrival_cycle, double range_m);
/* The module loses power (ends any cycle) or gets it back. */
void srf04_set_powered(srf04_t* s, int powered);

#endif /* BN_SIM_SRF04_H */
