/* nRF24L01+ model at register and SPI-command level, as RF24 1.5.0 drives it (README.md has
 * what it models and what it does not). One nrf24_t per board, all on one nrf24_air_t; the
 * model never looks at another board's CPU, only at the shared air and the simulated clock.
 */
#ifndef BN_SIM_NRF24_H
#define BN_SIM_NRF24_H

#include <stdint.h>
#include <stdio.h>

#include <simavr/sim_avr.h>

#include "sim_clock.h"

#define NRF24_MAX_RADIOS 16
#define NRF24_FIFO_DEPTH 3

typedef struct {
  uint8_t data[32];
  uint8_t len;
  uint8_t no_ack;        /* the packet's NO_ACK bit as it goes on air */
  uint8_t pipe;          /* RX side: the pipe it matched */
  uint8_t noack_command; /* written with W_TX_PAYLOAD_NOACK */
} nrf24_payload_t;

struct nrf24_air;

typedef struct nrf24 {
  const char* name;
  struct nrf24_air* air;
  sim_clock_t* clock;
  avr_t* avr;
  avr_irq_t* spi_in;  /* MISO: the byte the radio shifts back */
  avr_irq_t* irq_pin; /* the MCU input wired to the radio's IRQ (active low) */
  int present;        /* 0: not fitted (SPI reads 0, nothing on air) */
  int clone;          /* Si24R1-style: NO_ACK bit inverted when dynamic payloads are on */
  int powered;        /* the board is powered (a beacon switched off is not on air) */

  uint8_t reg[0x20][5];
  nrf24_payload_t tx_fifo[NRF24_FIFO_DEPTH];
  int tx_count;
  nrf24_payload_t rx_fifo[NRF24_FIFO_DEPTH];
  int rx_count;

  int csn, ce;
  int byte_index;
  uint8_t command;
  nrf24_payload_t building;

  /* What the radio is doing. */
  int tx_busy;             /* a packet is being sent (settle, air, ACK wait) */
  nrf24_payload_t on_air;  /* the packet being sent */
  int retransmits;         /* ARC_CNT of the packet being sent */
  uint64_t rx_since_cycle; /* RX mode (PWR_UP, PRIM_RX, CE) entered at; 0 = not in RX */
  uint64_t tx_ce_cycle;    /* CE went high in PTX mode at (for the 130 us settle) */
  unsigned long tx_packets, rx_packets, rx_lost, rx_crc_mismatch, refused_channel;
  int warned_channel;
  int epoch; /* bumped at power-on: events queued before are ignored */
  FILE* log; /* optional: "tx <t_us> <hex> no_ack|ack_expected <command> <board>" lines */
} nrf24_t;

typedef struct nrf24_air {
  nrf24_t* radios[NRF24_MAX_RADIOS];
  int count;
  double loss; /* probability that one receiver misses one packet */
  sim_rng_t* rng;
} nrf24_air_t;

/* Wires a radio to an MCU: SPI (with the byte time from the SPI clock, see spi_timing.h), CSN
 * and CE pins, IRQ pin. Ports and pins as the board's pin map says. */
void nrf24_attach(nrf24_t* radio, nrf24_air_t* air, sim_clock_t* clock, avr_t* avr,
                  const char* name, char csn_port, int csn_pin, char ce_port, int ce_pin,
                  char irq_port, int irq_pin);
/* Power-on register values (datasheet table 28); the radio forgets everything. */
void nrf24_power_on(nrf24_t* radio);
/* "reg <address> <hex bytes>" for every register. */
void nrf24_dump_registers(const nrf24_t* radio, FILE* out);

#endif /* BN_SIM_NRF24_H */
