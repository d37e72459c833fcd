// Helpers shared by the firmware tests: a double-precision speed-of-sound reference and host-link
// framing through the protocol library (so tests see exactly the bytes a host would).
#ifndef BN_TEST_SUPPORT_H
#define BN_TEST_SUPPORT_H

#include <cmath>
#include <cstdint>
#include <vector>

#include "bn_constants.h"
#include "bn_frame.h"

namespace bn {
namespace test {

// c(T) = c0 * sqrt(1 + T / T0) with the spec's constants (bn_constants.h), in mm/us, in double
// precision: the reference the integer Q32 arithmetic is checked against.
inline double reference_mm_per_us(double temperature_C) {
  const double speed_0c_mm_per_us = static_cast<double>(BN_SOUND_SPEED_0C_MM_PER_S) / 1e6;
  const double zero_celsius_C = static_cast<double>(BN_SOUND_ZERO_CELSIUS_cC) / 100.0;
  return speed_0c_mm_per_us * std::sqrt(1.0 + temperature_C / zero_celsius_C);
}

// Splits a byte stream into decoded payloads (type byte first, CRC stripped).
inline std::vector<std::vector<uint8_t>> decode_payloads(const std::vector<uint8_t>& wire) {
  std::vector<std::vector<uint8_t>> payloads;
  bn_stream_decoder_t decoder;
  bn_stream_init(&decoder);
  for (uint8_t byte : wire) {
    if (bn_stream_feed(&decoder, byte)) {
      payloads.emplace_back(decoder.payload, decoder.payload + decoder.payload_len);
    }
  }
  return payloads;
}

// One framed payload, as the host would send it.
inline std::vector<uint8_t> frame(const uint8_t* payload, size_t len) {
  std::vector<uint8_t> wire(BN_FRAME_MAX_WIRE_LEN);
  wire.resize(bn_frame_encode(payload, len, wire.data(), wire.size()));
  return wire;
}

}  // namespace test
}  // namespace bn

#endif  // BN_TEST_SUPPORT_H
