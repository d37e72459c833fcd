// Host harness for firmware/boards/bn_tick_clock.h: reads "overflows ticks pending" lines on
// stdin, prints "us frac_q4" for each (tests/boards/test_tick_clock.py compares with a model).
#include <stdio.h>

#include "bn_tick_clock.h"

int main() {
  unsigned long overflows = 0;
  unsigned ticks = 0;
  int pending = 0;
  while (scanf("%lu %u %d", &overflows, &ticks, &pending) == 3) {
    uint8_t frac_q4 = 0xFF;
    const uint32_t us = bn_board::ticks_to_us(static_cast<uint32_t>(overflows),
                                              static_cast<uint16_t>(ticks), pending != 0, &frac_q4);
    printf("%lu %u\n", static_cast<unsigned long>(us), static_cast<unsigned>(frac_q4));
  }
  return 0;
}
