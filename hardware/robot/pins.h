// Robot board pin map: Seeeduino Mega (ATmega2560, 16 MHz). One line per pin.
// hardware/robot/wiring.csv lists the same pins with the module side of each wire;
// tests/boards/test_pins.py checks the two agree and that each port matches the Arduino variant.
// Numbers are Arduino pin numbers (A0 = 54). Timer-bound pins are fixed by the chip: the board
// adapter (firmware/robot/) programs Timer 4/5 registers directly and static_asserts them.
#ifndef BN_ROBOT_PINS_H
#define BN_ROBOT_PINS_H

#define BN_PIN_NRF24_CE 40     // PG1: nRF24L01+ CE (chip enable), plain output
#define BN_PIN_NRF24_IRQ 49    // PL0/ICP4: nRF24L01+ IRQ (active low); Timer 4 captures TX_DS/RX_DR
#define BN_PIN_NRF24_CSN 53    // PB0/SS: nRF24L01+ CSN (SPI chip select); SS must be an output
#define BN_PIN_SPI_MISO 50     // PB3/MISO: nRF24L01+ and MCP2515 MISO (shared hardware SPI)
#define BN_PIN_SPI_MOSI 51     // PB2/MOSI: nRF24L01+ and MCP2515 MOSI (shared hardware SPI)
#define BN_PIN_SPI_SCK 52      // PB1/SCK: nRF24L01+ and MCP2515 SCK (shared hardware SPI)
#define BN_PIN_SRF04_ECHO 48   // PL1/ICP5: SRF04 ECHO; Timer 5 captures the falling edge (arrival)
#define BN_PIN_SRF04_TRIG 47   // PL2: SRF04 TRIG; starts the receiver's listening window
#define BN_PIN_TEMPERATURE 54  // PF0/A0: TMP36 output (optional), 10 mV/degC with 500 mV offset
#define BN_PIN_MCP2515_CS 42   // PL7: MCP2515 CS (optional CAN module, robot_can image only)
#define BN_PIN_MCP2515_INT 2   // PE4/INT4: MCP2515 INT (optional CAN module), active low
#define BN_PIN_STATUS_LED 13   // PB7: on-board LED, active high
#define BN_PIN_SERIAL_RX 0     // PE0/RXD0: USB serial to the robot computer (on-board USB-UART)
#define BN_PIN_SERIAL_TX 1     // PE1/TXD0: USB serial to the robot computer (on-board USB-UART)

#endif  // BN_ROBOT_PINS_H
