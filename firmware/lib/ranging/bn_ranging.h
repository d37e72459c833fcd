// Time of flight -> range, in integer fixed point (runs on the ATmega2560 robot board).
//
// Speed of sound: c(T) = c0 * sqrt(1 + T / T0) with c0 = BN_SOUND_SPEED_0C_MM_PER_S and
// T0 = BN_SOUND_ZERO_CELSIUS_cC (protocol/spec.yaml `constants.sound`). We keep the conversion
// factor k = c / 10^6 in millimetres per microsecond as a Q32 number and get it from one 64-bit
// integer square root, k_q32 = isqrt(K * (T0 + T_cC)) with K = round(c0^2 * 2^64 / (T0 * 10^12))
// (10^12 turns (mm/s)^2 into (mm/us)^2), so there is no floating point and no 64-bit division
// at run time. K itself is computed at compile time from the two spec constants. k is
// recomputed only when the temperature changes. All of this is constexpr so that the robot's
// minimum cycle (bn_robot_scheduler.h) is a compile-time constant checked against the spec.
//
// Resolution (documented contract):
// - input time of flight in sixteenths of a microsecond (tof_us_q4); the robot's input capture
//   ticks at 0.5 us, which is 0.17 mm of range at 20 C;
// - output range in sixteenths of a millimetre (range_mm_q4, the protocol's RANGE.range_mm);
// - k is exact to < 1e-9 relative (Q32 of ~0.34 mm/us) and the product is rounded to the
//   nearest 1/16 mm, so the conversion adds at most 1/32 mm + 5 m * 1e-9 of error: far below one
//   capture tick anywhere in 0.1..10 m and -40..+85 C.
#ifndef BN_RANGING_H
#define BN_RANGING_H

#include <stdint.h>

#include "bn_constants.h"

namespace bn {

// Temperatures outside this range are clamped (the SRF04 is specified for 0..70 C anyway).
constexpr int16_t kRangingMinTemperature_cC = static_cast<int16_t>(BN_SOUND_TEMPERATURE_MIN_cC);
constexpr int16_t kRangingMaxTemperature_cC = static_cast<int16_t>(BN_SOUND_TEMPERATURE_MAX_cC);

namespace sound_detail {

constexpr uint64_t kSpeed0cMmPerS = BN_SOUND_SPEED_0C_MM_PER_S;
constexpr int32_t kZeroCelsius_cC = static_cast<int32_t>(BN_SOUND_ZERO_CELSIUS_cC);
constexpr uint64_t kUsPerSSquared = 1000000ull * 1000000ull;

// round(numerator * 2^64 / denominator) for numerator < denominator < 2^62, by binary long
// division: the AVR compiler has no 128-bit integer type.
constexpr uint64_t scaled_quotient_q64(uint64_t numerator, uint64_t denominator) {
  uint64_t quotient = 0;
  uint64_t remainder = numerator;
  for (int bit = 0; bit < 64; ++bit) {
    remainder <<= 1;
    quotient <<= 1;
    if (remainder >= denominator) {
      remainder -= denominator;
      quotient |= 1u;
    }
  }
  return remainder >= denominator - remainder ? quotient + 1u : quotient;
}

// K: k_q32^2 = K * (T0 + T_cC).
constexpr uint64_t kSquaredSpeedPerKelvin_cC = scaled_quotient_q64(
    kSpeed0cMmPerS * kSpeed0cMmPerS, static_cast<uint64_t>(kZeroCelsius_cC) * kUsPerSSquared);
static_assert(kSpeed0cMmPerS * kSpeed0cMmPerS <
                  static_cast<uint64_t>(kZeroCelsius_cC) * kUsPerSSquared,
              "c0 below 1 mm/us (times T0 in cC) keeps K inside 64 bits");

constexpr uint64_t isqrt64(uint64_t value) {
  uint64_t remainder = value;
  uint64_t root = 0;
  uint64_t bit = 1ull << 62;
  while (bit > remainder) bit >>= 2;
  while (bit != 0) {
    if (remainder >= root + bit) {
      remainder -= root + bit;
      root = (root >> 1) + bit;
    } else {
      root >>= 1;
    }
    bit >>= 2;
  }
  return root;
}

}  // namespace sound_detail

constexpr int16_t clamp_temperature_cC(int16_t temperature_cC) {
  if (temperature_cC < kRangingMinTemperature_cC) return kRangingMinTemperature_cC;
  if (temperature_cC > kRangingMaxTemperature_cC) return kRangingMaxTemperature_cC;
  return temperature_cC;
}

// k = c / 10^6 in mm/us as Q32 (so ~1.47e9 at 20 C). Costs one 64-bit isqrt.
constexpr uint32_t mm_per_us_q32(int16_t temperature_cC) {
  return static_cast<uint32_t>(sound_detail::isqrt64(
      sound_detail::kSquaredSpeedPerKelvin_cC *
      static_cast<uint64_t>(sound_detail::kZeroCelsius_cC + clamp_temperature_cC(temperature_cC))));
}

// Speed of sound at temperature_cC (0.01 C), in mm/s, rounded down. Costs one 64-bit isqrt.
constexpr uint32_t speed_of_sound_mm_per_s(int16_t temperature_cC) {
  return static_cast<uint32_t>((static_cast<uint64_t>(mm_per_us_q32(temperature_cC)) * 1000000u) >>
                               32);
}

// range_mm_q4 = tof_us_q4 * k, rounded to the nearest 1/16 mm. Negative tof gives negative range.
int32_t tof_to_range_mm_q4(int32_t tof_us_q4, uint32_t mm_per_us_q32);

// Microseconds sound needs for range_mm at speed_mm_per_s, rounded up (for capture windows).
// Whole mm/ms, rounded down, so the time is never short; avoids 64-bit division on the AVR.
// range_mm is capped at 4000 m to keep range_mm * 1000 in 32 bits.
constexpr uint32_t travel_time_us(uint32_t range_mm, uint32_t speed_mm_per_s) {
  uint32_t speed_mm_per_ms = speed_mm_per_s / 1000u;
  if (speed_mm_per_ms == 0) speed_mm_per_ms = 1;
  if (range_mm > 4000000u) range_mm = 4000000u;
  return (range_mm * 1000u + speed_mm_per_ms - 1u) / speed_mm_per_ms;
}

// The design temperature's speed of sound (protocol/spec.yaml), checked against the generator.
constexpr uint32_t kDesignSpeedMmPerS =
    speed_of_sound_mm_per_s(static_cast<int16_t>(BN_SOUND_DESIGN_TEMPERATURE_cC));
static_assert(kDesignSpeedMmPerS == BN_SOUND_DESIGN_SPEED_MM_PER_S,
              "C++ and protocol/gen/derived.py disagree on c(design temperature)");

// Per-unit calibration, measured against a tape at a known distance (see docs/firmware-modules.md):
// range = c(T) * (tof - offset) * scale.
struct RangeCalibration {
  int32_t offset_us_q4;  // fixed delay inside the transducers/driver, 1/16 us (subtracted)
  uint32_t scale_q16;    // 65536 = 1.0; accepted range 0.5..2.0 (see kMin/kMaxScaleQ16)
};
const uint32_t kUnitScaleQ16 = 65536u;
// Accepted offsets: +-10 ms (1/16 us); anything more is a wrong setting, not a delay.
const int32_t kMaxOffsetUsQ4 = 10000L * 16;
const uint32_t kMinScaleQ16 = 32768u;
const uint32_t kMaxScaleQ16 = 131072u;
RangeCalibration default_range_calibration();

// Plausibility gates, applied per beacon.
struct RangeGates {
  uint16_t min_range_mm;        // shorter is rejected (direct crosstalk, electrical noise)
  uint16_t max_range_mm;        // longer is rejected (beyond the deployment's largest distance)
  uint16_t max_jitter_mm;       // 0 disables the jitter gate
  uint16_t max_speed_mm_per_s;  // the jitter allowance grows by this per second since last fix
  uint8_t median_window;        // 1 = off, else odd 3..kMaxMedianWindow
};
const uint8_t kMaxMedianWindow = 5;
// The jitter gate's reference is the last accepted range. After this many consecutive jitter
// rejections the history is dropped and that range is taken (flagged kRangeFlagReacquired) as the
// new reference, so one bad fix or a robot carried elsewhere cannot lock the gate forever.
const uint8_t kJitterReacquireAfter = 3;
RangeGates default_range_gates();
// True if the gates are usable (min < max, median window odd and <= kMaxMedianWindow).
bool range_gates_valid(const RangeGates& gates);

// Result bits (mapped onto the protocol's RANGE.flags by the robot scheduler).
enum RangeFlag {
  kRangeFlagTooShort = 0x01,    // rejected: below min_range_mm
  kRangeFlagTooLong = 0x02,     // rejected: above max_range_mm
  kRangeFlagJitter = 0x04,      // rejected: jumped more than the jitter allowance
  kRangeFlagMedian = 0x08,      // range_mm_q4 is the median of the last accepted ranges
  kRangeFlagReacquired = 0x10,  // accepted, but broke with the history (gate re-acquired)
};
const uint8_t kRangeRejectMask = kRangeFlagTooShort | kRangeFlagTooLong | kRangeFlagJitter;

struct RangeResult {
  int32_t tof_us_q4;    // after subtracting the calibrated offset
  int32_t range_mm_q4;  // this measurement, or the median when kRangeFlagMedian is set
  uint8_t flags;        // RangeFlag bits; any kRangeRejectMask bit means "do not use"
};

// Converts raw times of flight with one temperature and one calibration (shared by all beacons).
class RangeConverter {
 public:
  RangeConverter();
  // Recomputes k only when the temperature or calibration changed.
  void set_temperature_cC(int16_t temperature_cC);
  void set_calibration(const RangeCalibration& calibration);
  int16_t temperature_cC() const { return temperature_cC_; }
  uint32_t speed_mm_per_s() const { return speed_mm_per_s_; }
  int32_t corrected_tof_us_q4(int32_t raw_tof_us_q4) const;
  // range_mm_q4 of a raw time of flight (offset subtracted, scale applied).
  int32_t range_mm_q4(int32_t raw_tof_us_q4) const;

 private:
  void update();
  RangeCalibration calibration_;
  int16_t temperature_cC_;
  uint32_t k_q32_;  // mm/us at temperature_cC_, times scale
  uint32_t speed_mm_per_s_;
};

// Gate and median history of one beacon (~30 bytes of RAM).
class RangeFilter {
 public:
  RangeFilter();
  void reset();
  // Gates range_mm_q4 (measured at now_us) against gates and this beacon's history. The returned
  // result carries tof_us_q4 unchanged.
  RangeResult filter(int32_t tof_us_q4, int32_t range_mm_q4, uint32_t now_us,
                     const RangeGates& gates);

 private:
  int32_t history_mm_q4_[kMaxMedianWindow];  // last accepted ranges, newest at next_-1
  int32_t last_accepted_mm_q4_;
  uint32_t last_accepted_us_;
  uint8_t count_;
  uint8_t next_;
  uint8_t consecutive_jitter_rejects_;
  bool have_reference_;
};

}  // namespace bn

#endif  // BN_RANGING_H
