// Reset cause, read from MCUSR before anything else runs, and the watchdog that helps recover it
// (see bn_reset_cause.cpp).
#ifndef BN_RESET_CAUSE_H
#define BN_RESET_CAUSE_H

#include <stdint.h>

namespace bn_board {

// The STATUS.reset_cause encoding (MCUSR's bits): bit0 power-on, bit1 external, bit2 brown-out,
// bit3 watchdog. 0 means unknown: a bootloader cleared MCUSR and no watchdog marker was left.
uint8_t reset_cause();

// Watchdog in "interrupt, then reset" mode: the first timeout runs an interrupt that leaves a
// marker in .noinit RAM, the second one resets. reset_cause() then reports a watchdog reset
// even when the bootloader cleared MCUSR (the Mega's stk500v2 does).
void watchdog_begin_500ms();
void watchdog_kick();

// Shared with bn_early_init.cpp's .init3 routine; not for the cores.
namespace early {
// Written by the watchdog interrupt just before the watchdog resets the chip. A random power-on
// RAM pattern matches this 32-bit value with probability 2^-32.
const uint32_t kWatchdogMarker = 0x57444F47UL;  // "WDOG"
extern uint8_t g_reset_cause;                   // MCUSR's cause bits (.noinit)
extern volatile uint32_t g_watchdog_marker;     // kWatchdogMarker after a WDT interrupt (.noinit)
}  // namespace early

}  // namespace bn_board

#endif  // BN_RESET_CAUSE_H
