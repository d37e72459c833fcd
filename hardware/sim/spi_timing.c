#include "spi_timing.h"

#include <string.h>

#include <simavr/avr_spi.h>
#include <simavr/sim_io.h>

static avr_spi_t* find_spi(avr_t* avr) {
  for (avr_io_t* io = avr->io_port; io != NULL; io = io->next) {
    if (io->kind != NULL && strcmp(io->kind, "spi") == 0) return (avr_spi_t*)io;
  }
  return NULL;
}

unsigned spi_timing_byte_cycles(avr_t* avr) {
  avr_spi_t* spi = find_spi(avr);
  if (spi == NULL) return 16;
  static const unsigned divider[4] = {4, 16, 64, 128};
  unsigned clocks_per_bit = divider[avr->data[spi->r_spcr] & 0x03];
  if (avr->data[spi->r_spsr] & 0x01) clocks_per_bit /= 2; /* SPI2X */
  return clocks_per_bit * 8;
}

/* The byte has been shifted out: raise SPIF and hand the byte to the slave model, which
 * answers on SPI_IRQ_INPUT (simavr then stores the answer for the next SPDR read). */
static avr_cycle_count_t byte_done(avr_t* avr, avr_cycle_count_t when, void* param) {
  (void)when;
  avr_spi_t* spi = (avr_spi_t*)param;
  if (avr_regbit_get(avr, spi->spe) && avr_regbit_get(avr, spi->mstr)) {
    avr_raise_interrupt(avr, &spi->spi);
    avr_raise_irq(spi->io.irq + SPI_IRQ_OUTPUT, avr->data[spi->r_spdr]);
  }
  return 0;
}

static void write_spdr(avr_t* avr, avr_io_addr_t addr, uint8_t value, void* param) {
  avr_spi_t* spi = (avr_spi_t*)param;
  avr_regbit_clear(avr, spi->spi.raised); /* writing SPDR clears SPIF */
  avr_core_watch_write(avr, addr, value);
  avr_cycle_timer_register(avr, spi_timing_byte_cycles(avr), byte_done, spi);
}

int spi_timing_install(avr_t* avr) {
  avr_spi_t* spi = find_spi(avr);
  if (spi == NULL) return -1;
  /* simavr's own hook is the only writer registered on SPDR: replace it, not chain to it. */
  const avr_io_addr_t io = AVR_DATA_TO_IO(spi->r_spdr);
  avr->io[io].w.c = write_spdr;
  avr->io[io].w.param = spi;
  return 0;
}
