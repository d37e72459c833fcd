#include "srf04.h"

#include <math.h>

#include <simavr/avr_ioport.h>

static uint64_t us_to_cycles(double us) {
  return us <= 0 ? 0 : (uint64_t)(us * (double)SIM_CYCLES_PER_US + 0.5);
}

static void set_echo(srf04_t* s, int level) {
  if (s->echo_pin != NULL) avr_raise_irq(s->echo_pin, (uint32_t)level);
}

static void end_cycle(srf04_t* s) {
  s->busy = 0;
  s->listen_from_cycle = 0;
  set_echo(s, 0);
}

static void ev_echo_rise(sim_event_t* event) {
  srf04_t* s = event->target;
  if (event->arg != s->epoch || !s->busy) return;
  s->listen_from_cycle = event->when;
  set_echo(s, 1);
}

static void ev_timeout(sim_event_t* event) {
  srf04_t* s = event->target;
  if (event->arg != s->epoch || !s->busy) return;
  ++s->timeouts;
  end_cycle(s);
}

/* Sound in the air is not tied to a cycle: an echo still arriving from an earlier cycle's
 * burst is heard by the next cycle if ECHO is high by then. */
static void ev_detect(sim_event_t* event) {
  srf04_t* s = event->target;
  if (!s->powered || !s->busy || s->listen_from_cycle == 0) {
    ++s->missed;
    return;
  }
  ++s->detections;
  ++s->epoch; /* the timeout of this cycle no longer applies */
  end_cycle(s);
}

static void on_trig(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  srf04_t* s = param;
  const int high = (value & 1) != 0;
  const uint64_t now = s->avr->cycle;
  if (high && !s->trig_high) s->trig_rise_cycle = now;
  if (!high && s->trig_high && s->powered) {
    if ((double)(now - s->trig_rise_cycle + SRF04_MIN_TRIGGER_TOLERANCE_CYCLES) <
        SRF04_MIN_TRIGGER_US * SIM_CYCLES_PER_US) {
      ++s->short_triggers;
    } else if (s->busy) {
      ++s->ignored_triggers;
    } else {
      ++s->triggers;
      s->busy = 1;
      ++s->epoch;
      double delay_us = s->trigger_delay_us;
      if (s->trigger_jitter_us > 0) delay_us += s->trigger_jitter_us * sim_rng_gaussian(s->rng);
      if (delay_us < 0) delay_us = 0;
      const uint64_t burst = now + us_to_cycles(delay_us);
      if (s->on_burst != NULL) s->on_burst(s->ctx, burst);
      const uint64_t rise = burst + us_to_cycles(SRF04_BURST_US);
      sim_schedule(s->clock, rise, ev_echo_rise, s, s->epoch, NULL, 0);
      sim_schedule(s->clock, rise + us_to_cycles(s->timeout_us), ev_timeout, s, s->epoch, NULL, 0);
    }
  }
  s->trig_high = high;
}

double srf04_threshold_delay_us(const srf04_t* s, double amplitude) {
  if (isinf(amplitude)) return 0.0;
  if (!(amplitude >= 1.0)) return -1.0;
  if (s->ring_up_us <= 0) return 0.0;
  /* The envelope A (1 - exp(-t / tau)) rises only while the burst lasts. */
  if (amplitude * (1.0 - exp(-SRF04_BURST_US / s->ring_up_us)) < 1.0) return -1.0;
  return -s->ring_up_us * log(1.0 - 1.0 / amplitude);
}

void srf04_hear(srf04_t* s, uint64_t arrival_cycle, double range_m, double amplitude) {
  const double crossing_us = srf04_threshold_delay_us(s, amplitude);
  if (crossing_us < 0) {
    ++s->weak;
    return;
  }
  const uint64_t detect =
      arrival_cycle + us_to_cycles(crossing_us + s->threshold_us_per_m * range_m);
  sim_schedule(s->clock, detect, ev_detect, s, 0, NULL, 0);
}

void srf04_set_powered(srf04_t* s, int powered) {
  s->powered = powered;
  ++s->epoch;
  end_cycle(s);
}

void srf04_attach(srf04_t* s, sim_clock_t* clock, avr_t* avr, sim_rng_t* rng, const char* name,
                  char trig_port, int trig_pin, char echo_port, int echo_pin) {
  s->name = name;
  s->clock = clock;
  s->avr = avr;
  s->rng = rng;
  s->powered = 1;
  if (s->timeout_us <= 0) s->timeout_us = 36000.0;
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(trig_port), trig_pin), on_trig,
                          s);
  s->echo_pin = echo_port ? avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(echo_port), echo_pin) : NULL;
  set_echo(s, 0);
}
