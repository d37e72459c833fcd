// Beacon pin map: Arduino Pro Mini 5 V / 16 MHz (ATmega328P). One line per pin.
// hardware/beacon/wiring.csv lists the same pins with the module side of each wire;
// tests/boards/test_pins.py checks the two agree and that each port matches the Arduino variant.
// Numbers are Arduino pin numbers (A0 = 14). Timer-bound pins are fixed by the chip: the board
// adapter (firmware/beacon/) programs Timer 1 registers directly and static_asserts them.
// Pins driven with digitalWrite() must not be Timer 1 PWM pins (D9, D10): digitalWrite() on a
// PWM pin clears that pin's COM1x bits with an unprotected read-modify-write of TCCR1A, which
// would race the compare interrupt that shapes the TRIG pulse. So CSN is on D2, not on SS (D10);
// the SPI library still keeps D10 an output, as SPI master mode requires.
#ifndef BN_BEACON_PINS_H
#define BN_BEACON_PINS_H

#define BN_PIN_NRF24_CE 7     // PD7: nRF24L01+ CE (chip enable), plain output
#define BN_PIN_NRF24_IRQ 8    // PB0/ICP1: nRF24L01+ IRQ (active low); Timer 1 captures RX_DR time
#define BN_PIN_SRF04_TRIG 9   // PB1/OC1A: SRF04 TRIG; Timer 1 compare makes the 10 us pulse
#define BN_PIN_NRF24_CSN 2    // PD2: nRF24L01+ CSN (SPI chip select); not D10, see above
#define BN_PIN_SPI_MOSI 11    // PB3/MOSI: nRF24L01+ MOSI (hardware SPI)
#define BN_PIN_SPI_MISO 12    // PB4/MISO: nRF24L01+ MISO (hardware SPI)
#define BN_PIN_SPI_SCK 13     // PB5/SCK: nRF24L01+ SCK (hardware SPI; the on-board LED flickers)
#define BN_PIN_STATUS_LED 4   // PD4: status LED (optional), active high through 330 ohm
#define BN_PIN_SUPPLY_ADC 14  // PC0/A0: RAW supply through a 20k/10k divider (x3)
#define BN_PIN_SERIAL_RX 0    // PD0/RXD: FTDI header TX, for BEACON_CONFIG once flashed
#define BN_PIN_SERIAL_TX 1    // PD1/TXD: FTDI header RX

// Supply divider: V_raw = V_adc * (R_top + R_bottom) / R_bottom.
#define BN_SUPPLY_DIVIDER_TOP_OHM 20000UL     // RAW to A0
#define BN_SUPPLY_DIVIDER_BOTTOM_OHM 10000UL  // A0 to GND

#endif  // BN_BEACON_PINS_H
