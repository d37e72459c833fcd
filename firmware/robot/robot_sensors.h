// The robot board's optional TMP36 on A0, for the speed of sound, read against AVCC measured
// with the chip's bandgap (the arithmetic: firmware/lib/analog/bn_analog.h).
#ifndef ROBOT_SENSORS_H
#define ROBOT_SENSORS_H

#include <stdint.h>

namespace bn_robot {

// Measures AVCC against the internal 1.1 V bandgap (this board's bandgap_mV, StoredConfig),
// then the TMP36 against AVCC. Returns false when there is no plausible TMP36 voltage: no sensor
// fitted (hardware/robot/wiring.csv: a 100k pull-down keeps an empty A0 at 0 V) or a broken wire.
// *avcc_mV gets the AVCC reading either way (0 if the bandgap read 0).
// Blocks for about 4 ms (the bandgap's settling time plus 2 x 16 conversions of ~112 us); the
// echo timing is hardware-captured, and the board calls it only outside capture windows.
bool read_tmp36_cC(uint16_t bandgap_mV, int16_t* temperature_cC, uint16_t* avcc_mV);

}  // namespace bn_robot

#endif  // ROBOT_SENSORS_H
