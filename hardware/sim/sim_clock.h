/* The one simulated clock every board runs on, its queue of events between boards, and the
 * seeded random numbers of the scene.
 *
 * Time is counted in CPU cycles at 16 MHz from the start of the run; every board's
 * avr_t.cycle is kept on this time base (a board powered later starts its counter at its
 * power-on time). An event (a packet's end on air, a burst reaching the receiver) is queued at
 * the cycle it happens and fired once every board has run up to that cycle, so no board can
 * have run past an event that concerns it (sim.c: the main loop and its quantum).
 */
#ifndef BN_SIM_CLOCK_H
#define BN_SIM_CLOCK_H

#include <stddef.h>
#include <stdint.h>

#define SIM_CYCLES_PER_US 16ULL
#define SIM_CYCLES_PER_S 16000000ULL
#define SIM_EVENT_DATA_BYTES 48

struct sim_event;
typedef void (*sim_event_fn)(struct sim_event* event);

typedef struct sim_event {
  uint64_t when; /* cycle */
  uint64_t order;
  sim_event_fn fire;
  void* target;
  int arg;
  uint8_t data[SIM_EVENT_DATA_BYTES];
} sim_event_t;

typedef struct {
  uint64_t now; /* every board has run to at least this cycle */
  sim_event_t* heap;
  size_t count, capacity;
  uint64_t next_order;
  unsigned long late_events; /* queued for a cycle already passed (should stay 0) */
} sim_clock_t;

void sim_clock_init(sim_clock_t* clock);
void sim_clock_free(sim_clock_t* clock);
/* Queue fire(event) at cycle `when`; `data` (len <= SIM_EVENT_DATA_BYTES) is copied. */
void sim_schedule(sim_clock_t* clock, uint64_t when, sim_event_fn fire, void* target, int arg,
                  const void* data, size_t len);
/* Remove every queued event for `target` with this `fire` (a board switched off). */
void sim_cancel(sim_clock_t* clock, sim_event_fn fire, void* target);
/* The earliest queued cycle, or UINT64_MAX. */
uint64_t sim_next_event(const sim_clock_t* clock);
/* Pop and fire every event due at or before `cycle`, in time order. */
void sim_fire_due(sim_clock_t* clock, uint64_t cycle);

static inline double sim_cycles_to_s(uint64_t cycles) {
  return (double)cycles / (double)SIM_CYCLES_PER_S;
}
static inline uint64_t sim_s_to_cycles(double s) {
  return s <= 0.0 ? 0 : (uint64_t)(s * (double)SIM_CYCLES_PER_S + 0.5);
}

/* xoshiro256** seeded through splitmix64: the same seed gives the same run on every machine. */
typedef struct {
  uint64_t s[4];
} sim_rng_t;

void sim_rng_seed(sim_rng_t* rng, uint64_t seed);
double sim_rng_uniform(sim_rng_t* rng);  /* [0, 1) */
double sim_rng_gaussian(sim_rng_t* rng); /* N(0, 1) */

#endif /* BN_SIM_CLOCK_H */
