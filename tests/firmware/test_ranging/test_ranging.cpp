// Ranging: time of flight -> range against a double-precision reference, and the gates.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "bn_ranging.h"
#include "bn_test_support.h"

namespace bn {
namespace {

using test::reference_mm_per_us;

// One 0.5 us capture tick of range at the given temperature, in sixteenths of a mm.
double tick_mm_q4(double temperature_C) {
  return 0.5 * reference_mm_per_us(temperature_C) * 16.0;
}

// The capture quantises the arrival to 0.5 us ticks (frac_q4 0 or 8).
int32_t captured_tof_us_q4(double tof_us) {
  return static_cast<int32_t>(std::lround(tof_us * 2.0)) * 8;
}

TEST(Ranging, RangeAtTwentyDegreesMatchesSpeedOfSoundWithinOneTick) {
  // Fixture: 3 m at 20 C.
  const double distance_mm = 3000.0;
  const double tof_us = distance_mm / reference_mm_per_us(20.0);
  // Test
  const int32_t range_mm_q4 = tof_to_range_mm_q4(captured_tof_us_q4(tof_us), mm_per_us_q32(2000));
  // Assert
  EXPECT_NEAR(range_mm_q4 / 16.0, distance_mm, tick_mm_q4(20.0) / 16.0);
}

TEST(Ranging, SpeedOfSoundMatchesTheFormulaWithinOneMillimetrePerSecondFromMinusFortyToEightyFive) {
  for (int temperature_cC = kRangingMinTemperature_cC; temperature_cC <= kRangingMaxTemperature_cC;
       temperature_cC += 37) {
    const double expected_mm_per_s = reference_mm_per_us(temperature_cC / 100.0) * 1e6;
    const uint32_t speed = speed_of_sound_mm_per_s(static_cast<int16_t>(temperature_cC));
    EXPECT_NEAR(static_cast<double>(speed), expected_mm_per_s, 1.0) << temperature_cC << " cC";
  }
}

TEST(Ranging, RangesFromPointTwoToFiveMetresAndMinusTenToFortyDegreesMatchTheReference) {
  // Fixture: a grid over the deployment's envelope, 0.5 us capture ticks.
  int checked = 0;
  for (int temperature_cC = -1000; temperature_cC <= 4000; temperature_cC += 125) {
    const double temperature_C = temperature_cC / 100.0;
    const uint32_t k_q32 = mm_per_us_q32(static_cast<int16_t>(temperature_cC));
    for (int distance_mm = 200; distance_mm <= 5000; distance_mm += 50) {
      const double tof_us = distance_mm / reference_mm_per_us(temperature_C);
      const int32_t tof_us_q4 = captured_tof_us_q4(tof_us);
      // Test
      const int32_t range_mm_q4 = tof_to_range_mm_q4(tof_us_q4, k_q32);
      // Assert: the fixed-point conversion of the captured time is within 1/16 mm of the double
      // computation, and the range within one capture tick of the true distance.
      const double reference_mm_q4 = tof_us_q4 / 16.0 * reference_mm_per_us(temperature_C) * 16.0;
      ASSERT_NEAR(range_mm_q4, reference_mm_q4, 1.0) << distance_mm << " mm at " << temperature_C;
      ASSERT_NEAR(range_mm_q4, distance_mm * 16.0, tick_mm_q4(temperature_C) / 2.0 + 1.0)
          << distance_mm << " mm at " << temperature_C;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 41 * 97);
}

TEST(Ranging, OneCaptureTickIsAboutSeventeenHundredthsOfAMillimetre) {
  const int32_t one_tick_mm_q4 = tof_to_range_mm_q4(8, mm_per_us_q32(2000));
  // 0.5 us * 343.2 m/s = 0.1716 mm = 2.75 sixteenths
  EXPECT_EQ(one_tick_mm_q4, 3);
  EXPECT_NEAR(tof_to_range_mm_q4(8 * 1000, mm_per_us_q32(2000)) / 1000.0, 0.1716 * 16, 0.01);
}

TEST(Ranging, TemperaturesOutsideTheSensorRangeAreClamped) {
  EXPECT_EQ(mm_per_us_q32(-30000), mm_per_us_q32(kRangingMinTemperature_cC));
  EXPECT_EQ(mm_per_us_q32(30000), mm_per_us_q32(kRangingMaxTemperature_cC));
}

TEST(Ranging, NegativeTimeOfFlightGivesANegativeRange) {
  const uint32_t k_q32 = mm_per_us_q32(2000);
  EXPECT_EQ(tof_to_range_mm_q4(-16000, k_q32), -tof_to_range_mm_q4(16000, k_q32));
  EXPECT_LT(tof_to_range_mm_q4(-16000, k_q32), 0);
}

TEST(Ranging, TravelTimeIsNeverShorterThanTheTrueTime) {
  for (int temperature_cC = -4000; temperature_cC <= 8500; temperature_cC += 500) {
    const uint32_t speed = speed_of_sound_mm_per_s(static_cast<int16_t>(temperature_cC));
    const double true_us = 6000.0 / (speed / 1e6);
    const uint32_t window_us = travel_time_us(6000, speed);
    EXPECT_GE(window_us, true_us);
    EXPECT_LT(window_us, true_us * 1.004);  // whole mm/ms: at most 1/325 long
  }
}

TEST(Ranging, SpeedOfSoundFromTheSpecIsTheTextbookValueAtTwentyDegrees) {
  // Independent reference: 343.2 m/s for dry air at 20 C (e.g. Kaye & Laby), not the spec's c0.
  EXPECT_NEAR(speed_of_sound_mm_per_s(2000), 343200.0, 300.0);
}

TEST(Ranging, CompileTimeSpeedOfSoundEqualsTheRunTimeOne) {
  // Fixture: a temperature the compiler cannot fold.
  volatile int16_t temperature_cC = static_cast<int16_t>(BN_SOUND_DESIGN_TEMPERATURE_cC);
  // Test
  const uint32_t run_time = speed_of_sound_mm_per_s(temperature_cC);
  // Assert: the constexpr value the scheduler's minimum cycle is built on, and the generator's.
  EXPECT_EQ(run_time, kDesignSpeedMmPerS);
  EXPECT_EQ(run_time, BN_SOUND_DESIGN_SPEED_MM_PER_S);
}

class RangeConverterTest : public ::testing::Test {
 protected:
  RangeConverter converter;
};

TEST_F(RangeConverterTest, CalibratedOffsetIsSubtractedBeforeConversion) {
  // Fixture: 120 us of transducer delay.
  RangeCalibration calibration = default_range_calibration();
  calibration.offset_us_q4 = 120 * 16;
  converter.set_temperature_cC(2000);
  const int32_t raw_tof_us_q4 = (8742 + 120) * 16;
  // Test
  converter.set_calibration(calibration);
  // Assert
  EXPECT_EQ(converter.corrected_tof_us_q4(raw_tof_us_q4), 8742 * 16);
  EXPECT_EQ(converter.range_mm_q4(raw_tof_us_q4),
            tof_to_range_mm_q4(8742 * 16, mm_per_us_q32(2000)));
}

TEST_F(RangeConverterTest, ScaleMultipliesTheRange) {
  RangeCalibration calibration = default_range_calibration();
  calibration.scale_q16 = 65536 + 655;  // 1.01
  converter.set_calibration(calibration);
  const int32_t tof_us_q4 = 10000 * 16;
  const double unscaled = tof_to_range_mm_q4(tof_us_q4, mm_per_us_q32(2000));
  EXPECT_NEAR(converter.range_mm_q4(tof_us_q4), unscaled * (65536 + 655) / 65536.0, 1.0);
}

TEST_F(RangeConverterTest, TemperatureChangeChangesTheSpeed) {
  converter.set_temperature_cC(-1000);
  const uint32_t cold = converter.speed_mm_per_s();
  converter.set_temperature_cC(4000);
  EXPECT_NEAR(cold, reference_mm_per_us(-10.0) * 1e6, 1.0);                       // 325.2 m/s
  EXPECT_NEAR(converter.speed_mm_per_s(), reference_mm_per_us(40.0) * 1e6, 1.0);  // 354.7 m/s
}

class RangeFilterTest : public ::testing::Test {
 protected:
  RangeFilterTest() : gates(default_range_gates()) {}
  RangeResult feed(int32_t range_mm, uint32_t now_us) {
    return filter.filter(0, range_mm * 16, now_us, gates);
  }
  RangeGates gates;
  RangeFilter filter;
};

TEST_F(RangeFilterTest, RangeBelowTheMinimumIsRejectedAsTooShort) {
  gates.min_range_mm = 150;
  EXPECT_EQ(feed(149, 0).flags, kRangeFlagTooShort);
  EXPECT_EQ(feed(150, 1000).flags, 0);
}

TEST_F(RangeFilterTest, RangeAboveTheMaximumIsRejectedAsTooLong) {
  gates.max_range_mm = 5000;
  EXPECT_EQ(feed(5001, 0).flags, kRangeFlagTooLong);
  EXPECT_EQ(feed(5000, 1000).flags, 0);
}

TEST_F(RangeFilterTest, JumpBeyondTheJitterAllowanceIsRejected) {
  // Fixture: 100 mm jitter, 1 m/s, fixes 10 ms apart -> 110 mm allowed.
  gates.max_jitter_mm = 100;
  gates.max_speed_mm_per_s = 1000;
  ASSERT_EQ(feed(2000, 0).flags, 0);
  // Test / Assert
  EXPECT_EQ(feed(2111, 10000).flags, kRangeFlagJitter);
  EXPECT_EQ(feed(2109, 10000).flags, 0);
}

TEST_F(RangeFilterTest, JitterAllowanceGrowsWithTheTimeSinceTheLastFix) {
  gates.max_jitter_mm = 100;
  gates.max_speed_mm_per_s = 1000;
  ASSERT_EQ(feed(2000, 0).flags, 0);
  EXPECT_EQ(feed(2500, 100000).flags, kRangeFlagJitter);  // 0.1 s: 200 mm allowed
  EXPECT_EQ(feed(2500, 500000).flags, 0);                 // 0.5 s: 600 mm allowed
}

TEST_F(RangeFilterTest, ZeroJitterDisablesTheJitterGate) {
  gates.max_jitter_mm = 0;
  ASSERT_EQ(feed(1000, 0).flags, 0);
  EXPECT_EQ(feed(5000, 1).flags, 0);
}

TEST_F(RangeFilterTest, ThirdConsecutiveJumpReacquiresTheReferenceAndSaysSo) {
  gates.max_jitter_mm = 100;
  gates.max_speed_mm_per_s = 0;
  ASSERT_EQ(feed(1000, 0).flags, 0);
  EXPECT_EQ(feed(3000, 1000).flags, kRangeFlagJitter);
  EXPECT_EQ(feed(3010, 2000).flags, kRangeFlagJitter);
  EXPECT_EQ(feed(3020, 3000).flags, kRangeFlagReacquired);
  EXPECT_EQ(feed(3030, 4000).flags, 0);  // the new reference holds
}

TEST_F(RangeFilterTest, JitterGateAgeIsRightAcrossTheTimerWrap) {
  // Fixture: the last fix 1 ms before the 2^32 us wrap, the next 9 ms after it.
  gates.max_jitter_mm = 100;
  gates.max_speed_mm_per_s = 1000;
  ASSERT_EQ(feed(2000, 0xFFFFFFFFu - 999u).flags, 0);
  // Test / Assert: 10 ms -> 110 mm allowed (a naive age would be ~71 minutes: anything goes).
  EXPECT_EQ(feed(2200, 9000).flags, kRangeFlagJitter);
  EXPECT_EQ(feed(2105, 9000).flags, 0);
}

TEST_F(RangeFilterTest, MedianOfThreeHidesASingleOutlier) {
  gates.max_jitter_mm = 0;
  gates.median_window = 3;
  EXPECT_EQ(feed(1000, 0).range_mm_q4, 1000 * 16);
  EXPECT_EQ(feed(1010, 1).range_mm_q4, 1005 * 16);  // two values: their mean
  const RangeResult result = feed(1400, 2);
  EXPECT_EQ(result.range_mm_q4, 1010 * 16);
  EXPECT_EQ(result.flags, kRangeFlagMedian);
  EXPECT_EQ(feed(1020, 3).range_mm_q4, 1020 * 16);  // 1010, 1400, 1020
}

TEST_F(RangeFilterTest, RejectedRangesDoNotEnterTheMedian) {
  gates.max_jitter_mm = 0;
  gates.median_window = 3;
  gates.max_range_mm = 5000;
  feed(1000, 0);
  feed(1000, 1);
  EXPECT_EQ(feed(9000, 2).flags, kRangeFlagTooLong);
  EXPECT_EQ(feed(1030, 3).range_mm_q4, 1000 * 16);
}

TEST(RangeGatesValidity, EvenOrOversizedMedianWindowsAndInvertedLimitsAreInvalid) {
  RangeGates gates = default_range_gates();
  EXPECT_TRUE(range_gates_valid(gates));
  gates.median_window = 4;
  EXPECT_FALSE(range_gates_valid(gates));
  gates.median_window = 7;
  EXPECT_FALSE(range_gates_valid(gates));
  gates = default_range_gates();
  gates.min_range_mm = gates.max_range_mm;
  EXPECT_FALSE(range_gates_valid(gates));
}

}  // namespace
}  // namespace bn
