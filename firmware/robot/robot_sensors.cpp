#include "robot_sensors.h"

#include "../boards/bn_avr_analog.h"
#include "bn_analog.h"
#include "robot/pins.h"

namespace bn_robot {

bool read_tmp36_cC(uint16_t bandgap_mV, int16_t* temperature_cC, uint16_t* avcc_mV) {
  const uint8_t samples = bn_board::kMaxAdcSamples;
  *avcc_mV = bn::avcc_mV_from_bandgap(bn_board::bandgap_counts_sum(samples), samples, bandgap_mV);
  const uint32_t sum = bn_board::pin_counts_sum(BN_PIN_TEMPERATURE, samples);
  return bn::tmp36_cC(sum, samples, *avcc_mV, temperature_cC);
}

}  // namespace bn_robot
