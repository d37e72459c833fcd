// Read and clear MCUSR, and stop the watchdog, before the C runtime initialises RAM.
//
// Why so early: after a watchdog reset the watchdog stays enabled at its shortest timeout
// (16 ms) until WDRF in MCUSR is cleared, which is shorter than the C++ constructors plus
// setup() (RF24::begin alone waits 5 ms). The values live in .noinit so the .bss clearing that
// runs after .init3 does not wipe them.
//
// Bootloaders: the Pro Mini's stock ATmegaBOOT (built without WATCHDOG_MODS) leaves MCUSR as it
// found it, but it also leaves the watchdog running while it waits for an upload, so after a
// watchdog reset the chip resets inside the bootloader forever and never gets here: the beacon
// needs Optiboot (docs/firmware.md). The Mega's stk500v2 (_FIX_ISSUE_181_) and Optiboot clear
// MCUSR and stop the watchdog before the application runs, so on those boards only the watchdog
// cause survives, through the marker its interrupt leaves (bn_reset_cause.cpp).
//
// A translation unit of its own, compiled without LTO (firmware/avr.mk NO_LTO_SOURCES): a naked
// function has no stack frame gcc can measure, and the LTO link runs with -fstack-usage.
#include <avr/io.h>
#include <avr/wdt.h>

#include "bn_reset_cause.h"

namespace bn_board {
namespace early {
uint8_t g_reset_cause __attribute__((section(".noinit")));
volatile uint32_t g_watchdog_marker __attribute__((section(".noinit")));
}  // namespace early
}  // namespace bn_board

extern "C" void bn_capture_reset_cause() __attribute__((naked, used, section(".init3")));
extern "C" void bn_capture_reset_cause() {
  using bn_board::early::g_reset_cause;
  using bn_board::early::g_watchdog_marker;
  uint8_t cause = MCUSR;
  MCUSR = 0;
  wdt_disable();
  if (g_watchdog_marker == bn_board::early::kWatchdogMarker) {
    cause |= _BV(WDRF);
  }
  g_watchdog_marker = 0;
  g_reset_cause = static_cast<uint8_t>(cause & 0x0F);
}
