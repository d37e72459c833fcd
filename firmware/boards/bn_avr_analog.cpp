#include "bn_avr_analog.h"

#include <Arduino.h>
#include <avr/io.h>

namespace bn_board {

namespace {
// ADMUX: AVCC reference (REFS0) and the channel that selects the 1.1 V bandgap, from each chip's
// ADC multiplexer table: MUX3..0 = 1110 on the ATmega328P; MUX5..0 = 011110 (MUX5 in ADCSRB
// cleared) on the ATmega640/1280/2560.
#if defined(__AVR_ATmega328P__)
const uint8_t kAdmuxBandgapVsAvcc = static_cast<uint8_t>(_BV(REFS0) | 0x0E);
#elif defined(__AVR_ATmega1280__) || defined(__AVR_ATmega2560__)
const uint8_t kAdmuxBandgapVsAvcc = static_cast<uint8_t>(_BV(REFS0) | 0x1E);
#else
#error "bandgap channel unknown for this chip"
#endif
// The datasheets ask for the bandgap to settle after it is selected; the first conversion after
// a channel change is discarded too.
const unsigned int kBandgapSettleUs = 1000;

uint16_t convert() {
  ADCSRA = static_cast<uint8_t>(ADCSRA | _BV(ADSC));
  while ((ADCSRA & _BV(ADSC)) != 0) {
  }
  return ADC;
}
}  // namespace

uint32_t bandgap_counts_sum(uint8_t samples) {
#if defined(MUX5)
  ADCSRB = static_cast<uint8_t>(ADCSRB & ~_BV(MUX5));
#endif
  ADMUX = kAdmuxBandgapVsAvcc;
  delayMicroseconds(kBandgapSettleUs);
  convert();
  uint32_t sum = 0;
  for (uint8_t i = 0; i < samples; ++i) sum += convert();
  return sum;
}

uint32_t pin_counts_sum(uint8_t pin, uint8_t samples) {
  analogRead(pin);  // selects the pin against AVCC (Arduino's DEFAULT reference); discarded
  uint32_t sum = 0;
  for (uint8_t i = 0; i < samples; ++i) sum += static_cast<uint32_t>(analogRead(pin));
  return sum;
}

}  // namespace bn_board
