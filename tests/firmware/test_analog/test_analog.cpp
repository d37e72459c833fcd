// bn_analog (firmware/lib/analog): AVCC from the bandgap, TMP36 temperature against that AVCC,
// and what it does to a range: the 0 vs 35 degC and 4.7 vs 5.1 V cases; the beacon's
// supply divider against the same measured AVCC.
#include <gtest/gtest.h>

#include <cmath>

#include "beacon/pins.h"
#include "bn_analog.h"
#include "bn_ranging.h"

namespace {

// What a 10-bit ADC reads for v_in against v_ref (truncating, as the ATmega's does).
uint32_t adc_counts(double v_in, double v_ref) {
  const double counts = std::floor(v_in / v_ref * 1024.0);
  return static_cast<uint32_t>(counts < 0 ? 0 : (counts > 1023 ? 1023 : counts));
}

double tmp36_volts(double temperature_C) {
  return 0.5 + 0.01 * temperature_C;
}

// One board: its real bandgap voltage, stored (calibrated) as bandgap_mV.
struct Board {
  double bandgap_V;
  uint16_t stored_bandgap_mV;
};

int16_t measured_cC(const Board& board, double avcc_V, double temperature_C, uint8_t samples) {
  uint32_t bandgap_sum = 0;
  uint32_t tmp36_sum = 0;
  for (uint8_t i = 0; i < samples; ++i) {
    bandgap_sum += adc_counts(board.bandgap_V, avcc_V);
    tmp36_sum += adc_counts(tmp36_volts(temperature_C), avcc_V);
  }
  const uint16_t avcc_mV = bn::avcc_mV_from_bandgap(bandgap_sum, samples, board.stored_bandgap_mV);
  int16_t cC = 0;
  EXPECT_TRUE(bn::tmp36_cC(tmp36_sum, samples, avcc_mV, &cC));
  return cC;
}

double range_mm(double tof_us, int16_t temperature_cC) {
  const int32_t tof_us_q4 = static_cast<int32_t>(std::lround(tof_us * 16));
  return bn::tof_to_range_mm_q4(tof_us_q4, bn::mm_per_us_q32(temperature_cC)) / 16.0;
}

TEST(AnalogTest, AvccComesFromTheBandgapCounts) {
  // 1.100 V bandgap against 4.70 V AVCC reads 239 counts: 1100 * 1024 / 239 = 4713 mV.
  EXPECT_EQ(bn::avcc_mV_from_bandgap(239, 1, 1100), 4713);
  EXPECT_EQ(bn::avcc_mV_from_bandgap(4 * 239, 4, 1100), 4713);
  EXPECT_EQ(bn::avcc_mV_from_bandgap(0, 4, 1100), 0);
}

TEST(AnalogTest, Tmp36AtTwentyFiveDegreesReadsTwentyFiveAtAnyAvcc) {
  const Board board{1.100, 1100};
  for (double avcc_V : {4.6, 4.8, 5.0, 5.1}) {
    EXPECT_NEAR(measured_cC(board, avcc_V, 25.0, 16), 2500, 60) << avcc_V;
  }
}

TEST(AnalogTest, NoSensorAndNoAvccReadingAreRefused) {
  int16_t cC = 1234;
  EXPECT_FALSE(bn::tmp36_cC(0, 4, 5000, &cC));        // pull-down: 0 V
  EXPECT_FALSE(bn::tmp36_cC(4 * 400, 4, 5000, &cC));  // 1.95 V: above a TMP36 at 85 degC
  EXPECT_FALSE(bn::tmp36_cC(4 * 150, 4, 0, &cC));     // no AVCC
  EXPECT_EQ(cC, 1234);
}

TEST(AnalogTest, RangeErrorAtThreeMetresStaysWithinTenMillimetresAcrossTemperatureAndSupply) {
  // Fixture: a board whose bandgap is 1.05 V, stored as 1050 mV; 3 m of true range.
  const Board board{1.050, 1050};
  for (double temperature_C : {0.0, 35.0}) {
    const int16_t true_cC = static_cast<int16_t>(temperature_C * 100);
    const double tof_us = 3000.0 / (bn::speed_of_sound_mm_per_s(true_cC) / 1e6);
    for (double avcc_V : {4.7, 5.1}) {
      // Test: the board measures temperature as the firmware does (16 samples each).
      const int16_t cC = measured_cC(board, avcc_V, temperature_C, 16);
      // Assert
      EXPECT_NEAR(range_mm(tof_us, cC), 3000.0, 10.0) << temperature_C << " C, " << avcc_V;
    }
  }
}

TEST(AnalogTest, AssumingFiveVoltsInsteadWouldMissByMoreThanTenMillimetres) {
  // The fault the bandgap fixes: at 4.7 V AVCC, reading against an assumed 5.000 V.
  const int16_t true_cC = 3500;
  const double tof_us = 3000.0 / (bn::speed_of_sound_mm_per_s(true_cC) / 1e6);
  const uint32_t counts = 16 * adc_counts(tmp36_volts(35.0), 4.7);
  int16_t assumed_cC = 0;
  ASSERT_TRUE(bn::tmp36_cC(counts, 16, 5000, &assumed_cC));
  EXPECT_GT(std::fabs(range_mm(tof_us, assumed_cC) - 3000.0), 10.0);
}

// The beacon's divider (hardware/beacon/pins.h), read the way firmware/beacon/main.cpp reads it:
// bandgap, then the divider, 16 samples each.
const double kDividerRatio = static_cast<double>(BN_SUPPLY_DIVIDER_BOTTOM_OHM) /
                             (BN_SUPPLY_DIVIDER_TOP_OHM + BN_SUPPLY_DIVIDER_BOTTOM_OHM);

uint16_t beacon_supply_mV(const Board& board, double avcc_V, double raw_V) {
  const uint8_t samples = 16;
  const uint32_t bandgap_sum = samples * adc_counts(board.bandgap_V, avcc_V);
  const uint32_t divider_sum = samples * adc_counts(raw_V * kDividerRatio, avcc_V);
  const uint16_t avcc_mV = bn::avcc_mV_from_bandgap(bandgap_sum, samples, board.stored_bandgap_mV);
  return bn::divider_source_mV(divider_sum, samples, avcc_mV, BN_SUPPLY_DIVIDER_TOP_OHM,
                               BN_SUPPLY_DIVIDER_BOTTOM_OHM);
}

TEST(AnalogTest, TheBandgapLimitsAreTheSpecsConstants) {
  EXPECT_EQ(bn::kDefaultBandgap_mV, BN_ANALOG_BANDGAP_NOMINAL_mV);
  EXPECT_LT(bn::kMinBandgap_mV, bn::kDefaultBandgap_mV);
  EXPECT_GT(bn::kMaxBandgap_mV, bn::kDefaultBandgap_mV);
}

TEST(AnalogTest, DividerSourceIsThePinVoltageTimesTheDividerRatio) {
  // 16 x 614 counts against 5.000 V is 2998 mV at the pin; x3 is 8994 mV.
  EXPECT_EQ(bn::divider_source_mV(16 * 614, 16, 5000, 20000, 10000), 8994);
  // The same ratio in megohms (scaled down to fit 32 bits) gives the same answer.
  EXPECT_EQ(bn::divider_source_mV(16 * 614, 16, 5000, 2000000, 1000000), 8994);
  EXPECT_EQ(bn::divider_source_mV(16 * 614, 16, 0, 20000, 10000), 0);          // no AVCC reading
  EXPECT_EQ(bn::divider_source_mV(16 * 614, 0, 5000, 20000, 10000), 0);        // no samples
  EXPECT_EQ(bn::divider_source_mV(16 * 614, 16, 5000, 20000, 0), 0);           // no bottom resistor
  EXPECT_EQ(bn::divider_source_mV(16 * 1023, 16, 65535, 1000000, 1), 0xFFFF);  // saturates
}

TEST(AnalogTest, BeaconSupplyReadsRawWithinOnePercentWhateverAvccIs) {
  // Fixture: a board with a nominal bandgap (a beacon stores none of its own).
  const Board board{1.100, 1100};
  // Test: RAW from a fresh 9 V battery down to one the regulator no longer regulates (AVCC
  // follows RAW less the dropout).
  for (double raw_V : {9.0, 7.0, 5.6, 5.2, 4.8}) {
    const double avcc_V = raw_V - 0.3 < 5.0 ? raw_V - 0.3 : 5.0;
    // Assert
    EXPECT_NEAR(beacon_supply_mV(board, avcc_V, raw_V), raw_V * 1000, raw_V * 10) << raw_V;
  }
}

TEST(AnalogTest, AssumingFiveVoltsAvccWouldReportASaggingBatteryAsHealthy) {
  // The fault the bandgap fixes on the beacon: RAW 4.8 V, the regulator out of regulation and
  // AVCC at 4.5 V; against an assumed 5.000 V the divider reads 5.3 V, above the 4.3 V brown-out
  // and the regulator's input minimum, so nobody would change the battery.
  const uint32_t divider_sum = 16 * adc_counts(4.8 * kDividerRatio, 4.5);
  const uint16_t assumed_mV = bn::divider_source_mV(
      divider_sum, 16, 5000, BN_SUPPLY_DIVIDER_TOP_OHM, BN_SUPPLY_DIVIDER_BOTTOM_OHM);
  EXPECT_GT(assumed_mV, 5200);
  EXPECT_NEAR(beacon_supply_mV(Board{1.100, 1100}, 4.5, 4.8), 4800, 48);
}

}  // namespace
