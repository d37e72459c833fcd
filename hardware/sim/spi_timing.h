/* SPI byte timing from the SPI clock, for simavr 1.6.
 *
 * simavr 1.6's SPI module completes every byte a fixed 100 us after SPDR is written (avr_spi.c:
 * "should be speed dependent"), about 100 times the 8 MHz bus RF24 runs at on a 16 MHz AVR. That
 * stretches every RF24 call by orders of magnitude and breaks the ranging loop's timing. This
 * replaces the SPDR write hook with one that completes the byte after 8 SPI clocks, the clock
 * being F_CPU / (4, 16, 64, 128 by SPR1:0), doubled by SPI2X: SPIF is raised and the byte goes
 * out on SPI_IRQ_OUTPUT exactly as simavr would, only at the right time. Reads, the slave-side
 * input and the interrupt vector stay simavr's.
 */
#ifndef BN_SIM_SPI_TIMING_H
#define BN_SIM_SPI_TIMING_H

#include <simavr/sim_avr.h>

/* Returns 0, or -1 when the MCU has no SPI module. */
int spi_timing_install(avr_t* avr);

/* CPU cycles one byte takes at the SPI settings now in SPCR/SPSR. */
unsigned spi_timing_byte_cycles(avr_t* avr);

#endif /* BN_SIM_SPI_TIMING_H */
