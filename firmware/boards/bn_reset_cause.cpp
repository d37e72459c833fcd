// The watchdog's interrupt-then-reset mode and the reset cause captured in .init3 (see
// bn_early_init.cpp, which reads MCUSR before the C runtime starts).
#include "bn_reset_cause.h"

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>

using bn_board::early::g_reset_cause;
using bn_board::early::g_watchdog_marker;
using bn_board::early::kWatchdogMarker;

// First watchdog timeout: the main loop has not kicked for 500 ms. Leave the marker; the
// hardware cleared WDIE on entry, so the next timeout resets.
ISR(WDT_vect) {
  g_watchdog_marker = kWatchdogMarker;
}

namespace bn_board {

uint8_t reset_cause() {
  return g_reset_cause;
}

void watchdog_begin_500ms() {
  wdt_enable(WDTO_500MS);
  // WDIE needs no timed sequence. With WDE also set: interrupt first, reset on the next timeout.
  WDTCSR = static_cast<uint8_t>(WDTCSR | _BV(WDIE));
}

void watchdog_kick() {
  wdt_reset();
  if ((WDTCSR & _BV(WDIE)) == 0) {
    // The interrupt fired but the loop recovered before the reset: take the marker back and
    // re-arm the interrupt stage.
    g_watchdog_marker = 0;
    WDTCSR = static_cast<uint8_t>(WDTCSR | _BV(WDIE));
  }
}

}  // namespace bn_board
