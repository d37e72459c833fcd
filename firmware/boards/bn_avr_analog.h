// The ADC readings both boards take, as sums of conversions for firmware/lib/analog/bn_analog.h:
// the internal 1.1 V bandgap against AVCC (so AVCC can be computed) and a pin against AVCC.
#ifndef BN_AVR_ANALOG_H
#define BN_AVR_ANALOG_H

#include <stdint.h>

namespace bn_board {

// Sums of at most 16 conversions fit bn_analog's 32-bit arithmetic.
const uint8_t kMaxAdcSamples = 16;

// Selects the bandgap against AVCC, waits for it to settle, discards one conversion and
// returns the sum of `samples` more. Blocks for about 1 ms + (samples + 1) x 112 us.
uint32_t bandgap_counts_sum(uint8_t samples);

// analogRead(pin) `samples` times after one discarded conversion (the mux just changed), summed.
uint32_t pin_counts_sum(uint8_t pin, uint8_t samples);

}  // namespace bn_board

#endif  // BN_AVR_ANALOG_H
