#include "bn_ranging.h"

namespace bn {
namespace {

int32_t abs32(int32_t value) {
  return value < 0 ? -value : value;
}

}  // namespace

int32_t tof_to_range_mm_q4(int32_t tof_us_q4, uint32_t mm_per_us_q32) {
  const bool negative = tof_us_q4 < 0;
  const uint32_t magnitude_q4 = negative ? static_cast<uint32_t>(-static_cast<int64_t>(tof_us_q4))
                                         : static_cast<uint32_t>(tof_us_q4);
  const uint64_t product = static_cast<uint64_t>(magnitude_q4) * mm_per_us_q32 + (1ull << 31);
  const int32_t range_mm_q4 = static_cast<int32_t>(product >> 32);
  return negative ? -range_mm_q4 : range_mm_q4;
}

RangeCalibration default_range_calibration() {
  RangeCalibration calibration;
  calibration.offset_us_q4 = 0;
  calibration.scale_q16 = kUnitScaleQ16;
  return calibration;
}

RangeGates default_range_gates() {
  RangeGates gates;
  gates.min_range_mm = 100;
  gates.max_range_mm = static_cast<uint16_t>(BN_RANGE_CAPTURE_MAX_MM);
  gates.max_jitter_mm = 150;
  gates.max_speed_mm_per_s = 2000;
  gates.median_window = 1;
  return gates;
}

bool range_gates_valid(const RangeGates& gates) {
  if (gates.min_range_mm >= gates.max_range_mm) return false;
  if (gates.median_window == 0 || gates.median_window > kMaxMedianWindow) return false;
  return (gates.median_window & 1u) != 0;
}

RangeConverter::RangeConverter()
    : calibration_(default_range_calibration()),
      temperature_cC_(static_cast<int16_t>(BN_SOUND_DEFAULT_TEMPERATURE_cC)),
      k_q32_(0),
      speed_mm_per_s_(0) {
  update();
}

void RangeConverter::set_temperature_cC(int16_t temperature_cC) {
  temperature_cC = clamp_temperature_cC(temperature_cC);
  if (temperature_cC == temperature_cC_) return;
  temperature_cC_ = temperature_cC;
  update();
}

void RangeConverter::set_calibration(const RangeCalibration& calibration) {
  if (calibration.offset_us_q4 == calibration_.offset_us_q4 &&
      calibration.scale_q16 == calibration_.scale_q16) {
    return;
  }
  calibration_ = calibration;
  if (calibration_.scale_q16 < kMinScaleQ16) calibration_.scale_q16 = kMinScaleQ16;
  if (calibration_.scale_q16 > kMaxScaleQ16) calibration_.scale_q16 = kMaxScaleQ16;
  update();
}

void RangeConverter::update() {
  const uint32_t k_q32 = mm_per_us_q32(temperature_cC_);
  speed_mm_per_s_ = static_cast<uint32_t>((static_cast<uint64_t>(k_q32) * 1000000u) >> 32);
  // k <= 0.37 mm/us and scale <= 2, so the scaled factor stays below 2^32.
  k_q32_ =
      static_cast<uint32_t>((static_cast<uint64_t>(k_q32) * calibration_.scale_q16 + 32768u) >> 16);
}

int32_t RangeConverter::corrected_tof_us_q4(int32_t raw_tof_us_q4) const {
  return raw_tof_us_q4 - calibration_.offset_us_q4;
}

int32_t RangeConverter::range_mm_q4(int32_t raw_tof_us_q4) const {
  return tof_to_range_mm_q4(corrected_tof_us_q4(raw_tof_us_q4), k_q32_);
}

RangeFilter::RangeFilter() {
  reset();
}

void RangeFilter::reset() {
  for (uint8_t i = 0; i < kMaxMedianWindow; ++i) history_mm_q4_[i] = 0;
  last_accepted_mm_q4_ = 0;
  last_accepted_us_ = 0;
  count_ = 0;
  next_ = 0;
  consecutive_jitter_rejects_ = 0;
  have_reference_ = false;
}

RangeResult RangeFilter::filter(int32_t tof_us_q4, int32_t range_mm_q4, uint32_t now_us,
                                const RangeGates& gates) {
  RangeResult result;
  result.tof_us_q4 = tof_us_q4;
  result.range_mm_q4 = range_mm_q4;
  result.flags = 0;
  uint8_t reacquired = 0;
  if (range_mm_q4 < static_cast<int32_t>(gates.min_range_mm) * 16) {
    result.flags = kRangeFlagTooShort;
    return result;
  }
  if (range_mm_q4 > static_cast<int32_t>(gates.max_range_mm) * 16) {
    result.flags = kRangeFlagTooLong;
    return result;
  }
  if (gates.max_jitter_mm != 0 && have_reference_) {
    // Wrap-safe age of the reference, capped at 10 s (beyond that the allowance is huge anyway).
    uint32_t age_ms = (now_us - last_accepted_us_) / 1000u;
    if (age_ms > 10000u) age_ms = 10000u;
    const int32_t allowance_mm_q4 =
        (static_cast<int32_t>(gates.max_jitter_mm) +
         static_cast<int32_t>(static_cast<uint32_t>(gates.max_speed_mm_per_s) * age_ms / 1000u)) *
        16;
    if (abs32(range_mm_q4 - last_accepted_mm_q4_) > allowance_mm_q4) {
      if (++consecutive_jitter_rejects_ < kJitterReacquireAfter) {
        result.flags = kRangeFlagJitter;
        return result;
      }
      reset();
      reacquired = kRangeFlagReacquired;
    }
  }
  consecutive_jitter_rejects_ = 0;
  have_reference_ = true;
  last_accepted_mm_q4_ = range_mm_q4;
  last_accepted_us_ = now_us;
  history_mm_q4_[next_] = range_mm_q4;
  next_ = static_cast<uint8_t>((next_ + 1u) % kMaxMedianWindow);
  if (count_ < kMaxMedianWindow) ++count_;

  uint8_t window = gates.median_window;
  if (window > kMaxMedianWindow) window = kMaxMedianWindow;
  result.flags = reacquired;
  if (window <= 1) return result;
  if (window > count_) window = count_;
  int32_t sorted[kMaxMedianWindow];
  for (uint8_t i = 0; i < window; ++i) {
    const uint8_t index =
        static_cast<uint8_t>((next_ + kMaxMedianWindow - 1u - i) % kMaxMedianWindow);
    // Insertion sort: at most 5 elements.
    int32_t value = history_mm_q4_[index];
    uint8_t j = i;
    while (j > 0 && sorted[j - 1] > value) {
      sorted[j] = sorted[j - 1];
      --j;
    }
    sorted[j] = value;
  }
  const uint8_t middle = static_cast<uint8_t>(window / 2u);
  result.range_mm_q4 =
      (window & 1u) != 0 ? sorted[middle] : (sorted[middle - 1] + sorted[middle]) / 2;
  result.flags = static_cast<uint8_t>(reacquired | kRangeFlagMedian);
  return result;
}

}  // namespace bn
