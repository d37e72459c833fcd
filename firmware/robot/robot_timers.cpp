#include "robot_timers.h"

#include <Arduino.h>
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>
#include <util/delay.h>

#include "../boards/bn_tick_clock.h"
#include "bn_protocol.h"
#include "irq_latch/bn_irq_latch.h"
#include "robot/pins.h"

// The timer hardware fixes these pins; pins.h must say the same.
static_assert(BN_PIN_NRF24_IRQ == 49, "radio IRQ must be on ICP4 (PL0, Arduino pin 49)");
static_assert(BN_PIN_SRF04_ECHO == 48, "SRF04 ECHO must be on ICP5 (PL1, Arduino pin 48)");
static_assert(BN_PIN_SRF04_TRIG == 47, "TRIG is driven through PORTL bit 2 (Arduino pin 47)");
static_assert(F_CPU == 16000000UL, "prescaler 8 gives 0.5 us ticks only at 16 MHz");

namespace {

volatile uint32_t g_overflows;  // Timer 5 overflows (Timer 4 overflows in the same cycle)
bn::IrqLatch g_irq;             // the radio IRQ's captured falling edge

volatile uint32_t g_arrival_us[bn_robot::Timers::kArrivalQueue];
volatile uint8_t g_arrival_frac_q4[bn_robot::Timers::kArrivalQueue];
volatile uint8_t g_arrival_head;  // next to take
volatile uint8_t g_arrival_count;

// bn_tick_clock.h has the arithmetic: us = (overflows * 65536 + ticks) / 2 mod 2^32.
// Both counters are equal, so Timer 5's overflow flag stands for Timer 4's as well.
uint32_t ticks_to_us_locked(uint16_t ticks, uint8_t* frac_q4) {
  return bn_board::ticks_to_us(g_overflows, ticks, (TIFR5 & _BV(TOV5)) != 0, frac_q4);
}

}  // namespace

ISR(TIMER5_OVF_vect) {
  g_overflows = g_overflows + 1;
}

ISR(TIMER4_CAPT_vect) {
  const uint16_t ticks = ICR4;
  if (g_irq.pending_locked()) {
    return;  // the older edge is still unclaimed; Rf24Radio counts the missing stamp
  }
  uint8_t frac_q4 = 0;
  const uint32_t us = ticks_to_us_locked(ticks, &frac_q4);
  g_irq.offer_locked(us, frac_q4);
}

ISR(TIMER5_CAPT_vect) {
  const uint16_t ticks = ICR5;
  if (g_arrival_count >= bn_robot::Timers::kArrivalQueue) {
    return;  // keep the oldest: the direct path arrives first
  }
  const uint8_t slot =
      static_cast<uint8_t>((g_arrival_head + g_arrival_count) % bn_robot::Timers::kArrivalQueue);
  uint8_t frac_q4 = 0;
  g_arrival_us[slot] = ticks_to_us_locked(ticks, &frac_q4);
  g_arrival_frac_q4[slot] = frac_q4;
  g_arrival_count = static_cast<uint8_t>(g_arrival_count + 1);
}

namespace bn_robot {

void Timers::begin() {
  pinMode(BN_PIN_NRF24_IRQ, INPUT);
  pinMode(BN_PIN_SRF04_ECHO, INPUT);
  pinMode(BN_PIN_SRF04_TRIG, OUTPUT);
  digitalWrite(BN_PIN_SRF04_TRIG, LOW);
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    // Halt the shared prescaler (TSM + PSRSYNC) so both timers start on the same clock edge.
    GTCCR = static_cast<uint8_t>(_BV(TSM) | _BV(PSRSYNC));
    TIMSK4 = 0;
    TIMSK5 = 0;
    TCCR4A = 0;  // normal mode, compare outputs disconnected
    TCCR5A = 0;
    // Prescaler 8, capture on the falling edge (nRF24 IRQ is active low; the SRF04 ECHO falls
    // when it hears the burst), noise canceller on both: the same fixed 4-clock delay.
    TCCR4B = static_cast<uint8_t>(_BV(ICNC4) | _BV(CS41));
    TCCR5B = static_cast<uint8_t>(_BV(ICNC5) | _BV(CS51));
    TCNT4 = 0;
    TCNT5 = 0;
    g_overflows = 0;
    g_irq.discard_locked();
    g_arrival_head = 0;
    g_arrival_count = 0;
    TIFR4 = static_cast<uint8_t>(_BV(ICF4) | _BV(TOV4));
    TIFR5 = static_cast<uint8_t>(_BV(ICF5) | _BV(TOV5));
    TIMSK4 = _BV(ICIE4);
    TIMSK5 = _BV(TOIE5);
    GTCCR = 0;  // release: Timer 0's prescaler restarts too, which costs millis() < 4 us once
  }
}

uint32_t Timers::now_us() {
  uint32_t us = 0;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    uint8_t frac_q4 = 0;
    us = ticks_to_us_locked(TCNT5, &frac_q4);
  }
  return us;
}

void Timers::arm() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_arrival_head = 0;
    g_arrival_count = 0;
  }
  // ECHO still high: the SRF04 is in an earlier cycle that heard nothing and will only drop
  // ECHO at its ~36 ms timeout. That falling edge would land in this window and look like a
  // burst, so this window captures nothing (the scheduler reports RANGE_TIMEOUT) and the SRF04
  // ignores this trigger anyway.
  if ((PINL & _BV(PINL1)) != 0) {
    if (busy_arms_ < 0xFFFFu) ++busy_arms_;
    return;
  }
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    TIFR5 = _BV(ICF5);
    TIMSK5 = static_cast<uint8_t>(TIMSK5 | _BV(ICIE5));
  }
  // A 10 us TRIG pulse starts the receiver SRF04's cycle: ECHO rises, and falls when the
  // beacon's burst arrives. Blocking for 10 us is fine here: nothing is being timed yet.
  // _delay_us with a constant is cycle-exact; Arduino's delayMicroseconds(10) gives ~9.1 us at
  // 16 MHz (measured in simavr), under the SRF04's 10 us minimum.
  PORTL = static_cast<uint8_t>(PORTL | _BV(PL2));
  _delay_us(BN_TIMING_TRIGGER_PULSE_US);
  PORTL = static_cast<uint8_t>(PORTL & ~_BV(PL2));
}

void Timers::disarm() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    TIMSK5 = static_cast<uint8_t>(TIMSK5 & ~_BV(ICIE5));
  }
}

bool Timers::take_arrival(uint32_t* arrival_us, uint8_t* frac_q4) {
  bool taken = false;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    if (g_arrival_count > 0) {
      *arrival_us = g_arrival_us[g_arrival_head];
      *frac_q4 = g_arrival_frac_q4[g_arrival_head];
      g_arrival_head = static_cast<uint8_t>((g_arrival_head + 1) % kArrivalQueue);
      g_arrival_count = static_cast<uint8_t>(g_arrival_count - 1);
      taken = true;
    }
  }
  return taken;
}

bool Timers::take(uint32_t* irq_us, uint8_t* frac_q4) {
  bool taken = false;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    taken = g_irq.take_locked(irq_us, frac_q4);
  }
  return taken;
}

void Timers::discard() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_irq.discard_locked();
  }
}

bool Timers::irq_pending_locked() {
  return g_irq.pending_locked();
}

}  // namespace bn_robot
