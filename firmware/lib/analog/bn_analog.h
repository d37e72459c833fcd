// The boards' analog readings as numbers, without the ADC: AVCC from the internal bandgap, the
// robot's TMP36 temperature and the beacon's supply divider against that AVCC.
// firmware/boards/bn_avr_adapters.cpp (bandgap), firmware/robot/robot_sensors.cpp (TMP36) and
// firmware/beacon/main.cpp (supply) do the conversions; this is the arithmetic, tested on the
// host (tests/firmware/test_analog).
//
// Why: the TMP36 is read against AVCC, and a USB-powered Mega's AVCC sits anywhere in
// 4.6..5.1 V. Taken as 5.000 V that is up to +-3.75 degC, +-38 mm at 6 m. The ATmega's 1.1 V
// bandgap, measured against AVCC, gives AVCC = bandgap * 1024 / counts; the bandgap itself is
// 1.0..1.2 V from chip to chip (datasheet), so each board stores its own (StoredConfig
// bandgap_mV, set with CALIBRATION from a multimeter reading of AVCC). The beacon's supply
// reading has the same reason: when RAW sags below the regulator's dropout AVCC sags with it, and
// a divider read against an assumed 5.000 V then reports a dying battery as a healthy one.
#ifndef BN_ANALOG_H
#define BN_ANALOG_H

#include <stdint.h>

#include "bn_constants.h"

namespace bn {

// protocol/spec.yaml constants analog (shared with the host's `beaconnav calibrate`).
const uint16_t kDefaultBandgap_mV = BN_ANALOG_BANDGAP_NOMINAL_mV;
const uint16_t kMinBandgap_mV = BN_ANALOG_BANDGAP_MIN_mV;  // datasheet spread
const uint16_t kMaxBandgap_mV = BN_ANALOG_BANDGAP_MAX_mV;
const uint16_t kAdcFullScaleCounts = 1024;  // 10-bit ADC: counts = V_in * 1024 / V_ref

// AVCC in mV from `samples` conversions of the bandgap channel (their sum) against AVCC, for a
// board whose bandgap is bandgap_mV. 0 if the sum is 0 (no reading).
uint16_t avcc_mV_from_bandgap(uint32_t bandgap_counts_sum, uint8_t samples, uint16_t bandgap_mV);

// TMP36 (10 mV/degC, 500 mV at 0 degC) from `samples` conversions against AVCC = avcc_mV, in
// 0.01 degC. False when the voltage is outside what a TMP36 gives between -40 and +85 degC: no
// sensor (the 100k pull-down reads 0 V), a broken wire, or no AVCC reading.
bool tmp36_cC(uint32_t counts_sum, uint8_t samples, uint16_t avcc_mV, int16_t* temperature_cC);

// The voltage at the top of a resistor divider (top_ohm from the source to the ADC pin,
// bottom_ohm from the pin to GND), in mV, from `samples` conversions of the pin (their sum, at
// most 16 x 1023) against AVCC = avcc_mV. 0 without an AVCC reading or with bottom_ohm 0;
// saturates at 65535 mV. 32-bit arithmetic only (the beacon has no room for 64-bit division).
uint16_t divider_source_mV(uint32_t counts_sum, uint8_t samples, uint16_t avcc_mV, uint32_t top_ohm,
                           uint32_t bottom_ohm);

}  // namespace bn

#endif  // BN_ANALOG_H
