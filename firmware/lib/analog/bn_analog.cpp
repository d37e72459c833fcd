#include "bn_analog.h"

namespace bn {
namespace {
const int32_t kTmp36OffsetTenthMilliVolts = 5000;    // 500 mV at 0 degC
const int32_t kMinPlausibleTenthMilliVolts = 1000;   // 100 mV: -40 degC
const int32_t kMaxPlausibleTenthMilliVolts = 13500;  // 1350 mV: +85 degC
}  // namespace

uint16_t avcc_mV_from_bandgap(uint32_t bandgap_counts_sum, uint8_t samples, uint16_t bandgap_mV) {
  if (bandgap_counts_sum == 0 || samples == 0) return 0;
  const uint32_t numerator = static_cast<uint32_t>(bandgap_mV) * kAdcFullScaleCounts * samples;
  const uint32_t avcc_mV = (numerator + bandgap_counts_sum / 2) / bandgap_counts_sum;
  return avcc_mV > 0xFFFFu ? static_cast<uint16_t>(0xFFFFu) : static_cast<uint16_t>(avcc_mV);
}

bool tmp36_cC(uint32_t counts_sum, uint8_t samples, uint16_t avcc_mV, int16_t* temperature_cC) {
  if (samples == 0 || avcc_mV == 0) return false;
  // Tenths of a millivolt (10 mV/degC makes 0.1 mV one hundredth of a degree). At most
  // 255 * 1023 * 65535 * 10: fits 64 bits; on the board samples <= 16 keeps it in 32.
  const uint64_t denominator = static_cast<uint64_t>(kAdcFullScaleCounts) * samples;
  const uint64_t tenth_mV =
      (static_cast<uint64_t>(counts_sum) * avcc_mV * 10u + denominator / 2) / denominator;
  const int32_t v = static_cast<int32_t>(tenth_mV > 0x7FFFFFFFu ? 0x7FFFFFFFu : tenth_mV);
  if (v < kMinPlausibleTenthMilliVolts || v > kMaxPlausibleTenthMilliVolts) return false;
  *temperature_cC = static_cast<int16_t>(v - kTmp36OffsetTenthMilliVolts);
  return true;
}

uint16_t divider_source_mV(uint32_t counts_sum, uint8_t samples, uint16_t avcc_mV, uint32_t top_ohm,
                           uint32_t bottom_ohm) {
  if (samples == 0 || avcc_mV == 0 || bottom_ohm == 0) return 0;
  // The pin's voltage first: 16 x 1023 x 65535 < 2^32.
  const uint32_t denominator = static_cast<uint32_t>(kAdcFullScaleCounts) * samples;
  uint32_t pin_mV = (counts_sum * avcc_mV + denominator / 2) / denominator;
  if (pin_mV > 0xFFFFu) pin_mV = 0xFFFFu;
  // Then the divider's ratio, scaled down together until the total fits 16 bits so the product
  // fits 32 (a ratio is unchanged by the scaling, to 1 part in 2^15 at worst).
  uint32_t total_ohm = top_ohm + bottom_ohm;
  while (total_ohm > 0xFFFFu) {
    total_ohm >>= 1;
    bottom_ohm >>= 1;
  }
  if (bottom_ohm == 0) return 0xFFFFu;
  const uint32_t source_mV = (pin_mV * total_ohm + bottom_ohm / 2) / bottom_ohm;
  return source_mV > 0xFFFFu ? static_cast<uint16_t>(0xFFFFu) : static_cast<uint16_t>(source_mV);
}

}  // namespace bn
