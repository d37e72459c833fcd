// The 32-bit microsecond clock both boards build from a 16-bit timer at 2 MHz (0.5 us ticks)
// plus a count of its overflows. Plain C++ (no AVR headers) so tests/boards/test_tick_clock.py
// can check it on the host against an exact model, across the 2^32 us wrap.
#ifndef BN_TICK_CLOCK_H
#define BN_TICK_CLOCK_H

#include <stdint.h>

namespace bn_board {

// `ticks` was read from the counter (or a capture register) with interrupts off; `overflows`
// is the overflow interrupt's count at that moment, and `overflow_pending` the timer's TOV flag
// (an overflow that happened but whose interrupt has not run yet). A tick value in the lower
// half of the range with TOV set was taken after that overflow, so it counts one more; one in
// the upper half was taken just before it. (Valid while interrupts are never held off for half
// a counter period, 16 ms.)
//
// us = (overflows * 65536 + ticks) / 2, modulo 2^32: the clock wraps at 2^32 us as the protocol
// says. The odd half tick is returned as 8/16 us in frac_q4.
inline uint32_t ticks_to_us(uint32_t overflows, uint16_t ticks, bool overflow_pending,
                            uint8_t* frac_q4) {
  if (overflow_pending && ticks < 0x8000u) {
    ++overflows;
  }
  *frac_q4 = (ticks & 1u) != 0 ? 8 : 0;
  return (overflows << 15) + static_cast<uint32_t>(ticks >> 1);
}

}  // namespace bn_board

#endif  // BN_TICK_CLOCK_H
