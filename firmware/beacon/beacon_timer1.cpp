#include "beacon_timer1.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "beacon/pins.h"
#include "../boards/bn_tick_clock.h"
#include "bn_protocol.h"
#include "irq_latch/bn_irq_latch.h"

// The timer hardware fixes these pins; pins.h must say the same.
static_assert(BN_PIN_NRF24_IRQ == 8, "radio IRQ must be on ICP1 (PB0, Arduino pin 8)");
static_assert(BN_PIN_SRF04_TRIG == 9, "SRF04 TRIG must be on OC1A (PB1, Arduino pin 9)");
static_assert(F_CPU == 16000000UL, "Timer 1 prescaler 8 gives 0.5 us ticks only at 16 MHz");

namespace {

const uint16_t kTicksPerUs = 2;
const uint16_t kPulseTicks = static_cast<uint16_t>(BN_TIMING_TRIGGER_PULSE_US * kTicksPerUs);

volatile uint32_t g_overflows;  // Timer 1 overflows: one per 65536 ticks (32.768 ms)
bn::IrqLatch g_irq;             // the radio IRQ's captured falling edge
volatile bool g_burst_pending;  // from schedule_burst() until TRIG has fallen
volatile bool g_trig_high;

// Microseconds for a 16-bit tick value read while interrupts are off: the overflow count
// plus one if an overflow is flagged but not yet counted and the ticks are from after it.
uint32_t ticks_to_us_locked(uint16_t ticks, uint8_t* frac_q4) {
  return bn_board::ticks_to_us(g_overflows, ticks, (TIFR1 & _BV(TOV1)) != 0, frac_q4);
}

}  // namespace

ISR(TIMER1_OVF_vect) {
  g_overflows = g_overflows + 1;
}

ISR(TIMER1_CAPT_vect) {
  const uint16_t ticks = ICR1;
  if (g_irq.pending_locked()) {
    return;  // the older edge is still unclaimed; Rf24Radio counts the missing stamp
  }
  uint8_t frac_q4 = 0;
  const uint32_t us = ticks_to_us_locked(ticks, &frac_q4);
  g_irq.offer_locked(us, frac_q4);
}

ISR(TIMER1_COMPA_vect) {
  if (!g_trig_high) {
    // TRIG just went high on the compare match: fall kPulseTicks later, in hardware too.
    g_trig_high = true;
    TCCR1A = _BV(COM1A1);  // clear OC1A on the next match
    OCR1A = static_cast<uint16_t>(OCR1A + kPulseTicks);
    // If this ISR ran late (another ISR held it up past the fall time), force the fall now
    // rather than waiting a whole counter period.
    if (static_cast<int16_t>(TCNT1 - OCR1A) >= 0) {
      TCCR1C = _BV(FOC1A);
    } else {
      return;
    }
  }
  // TRIG is low again: disconnect the compare unit (PORTB1 is 0, so the pin stays low).
  TCCR1A = 0;
  TIMSK1 = static_cast<uint8_t>(TIMSK1 & ~_BV(OCIE1A));
  g_trig_high = false;
  g_burst_pending = false;
}

namespace bn_beacon {

void Timer1::begin() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    TIMSK1 = 0;
    // Compare output disconnected, TRIG an output driven low. The OC1A latch is 0 after any
    // reset and every burst leaves it at 0 again (set on the rising match, cleared on the fall).
    TCCR1A = 0;
    PORTB = static_cast<uint8_t>(PORTB & ~_BV(PB1));
    DDRB = static_cast<uint8_t>(DDRB | _BV(DDB1));
    DDRB = static_cast<uint8_t>(DDRB & ~_BV(DDB0));
    // Normal mode, prescaler 8, input capture on the falling edge (nRF24 IRQ is active low)
    // with the noise canceller (a fixed 4-clock delay, the same for every edge).
    TCCR1B = static_cast<uint8_t>(_BV(ICNC1) | _BV(CS11));
    TCNT1 = 0;
    g_overflows = 0;
    g_irq.discard_locked();
    g_burst_pending = false;
    g_trig_high = false;
    TIFR1 = static_cast<uint8_t>(_BV(ICF1) | _BV(TOV1) | _BV(OCF1A));
    TIMSK1 = static_cast<uint8_t>(_BV(ICIE1) | _BV(TOIE1));
  }
}

uint32_t Timer1::now_us() {
  uint32_t us = 0;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    uint8_t frac_q4 = 0;
    us = ticks_to_us_locked(TCNT1, &frac_q4);
  }
  return us;
}

bool Timer1::schedule_burst(uint32_t trigger_at_us) {
  bool armed = false;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    uint8_t frac_q4 = 0;
    const uint32_t lead_us = trigger_at_us - ticks_to_us_locked(TCNT1, &frac_q4);
    if (!g_burst_pending && lead_us >= kMinLeadUs && lead_us <= kMaxLeadUs) {
      // ticks = 2 * us modulo 2^16 on this time base (see ticks_to_us_locked).
      OCR1A = static_cast<uint16_t>(trigger_at_us << 1);
      TIFR1 = _BV(OCF1A);
      TCCR1A = static_cast<uint8_t>(_BV(COM1A1) | _BV(COM1A0));  // set OC1A on the match
      TIMSK1 = static_cast<uint8_t>(TIMSK1 | _BV(OCIE1A));
      g_burst_pending = true;
      armed = true;
    }
  }
  return armed;
}

bool Timer1::take(uint32_t* irq_us, uint8_t* frac_q4) {
  bool taken = false;
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    taken = g_irq.take_locked(irq_us, frac_q4);
  }
  return taken;
}

void Timer1::discard() {
  ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
    g_irq.discard_locked();
  }
}

bool Timer1::irq_pending_locked() {
  return g_irq.pending_locked();
}

}  // namespace bn_beacon
