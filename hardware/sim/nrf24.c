#include "nrf24.h"

#include <string.h>

#include <simavr/avr_ioport.h>
#include <simavr/avr_spi.h>

#include "spi_timing.h"

/* Register addresses and bits (nRF24L01+ product specification 1.0, chapter 9). */
enum {
  REG_CONFIG = 0x00,
  REG_EN_AA = 0x01,
  REG_EN_RXADDR = 0x02,
  REG_SETUP_AW = 0x03,
  REG_SETUP_RETR = 0x04,
  REG_RF_CH = 0x05,
  REG_RF_SETUP = 0x06,
  REG_STATUS = 0x07,
  REG_OBSERVE_TX = 0x08,
  REG_RPD = 0x09,
  REG_RX_ADDR_P0 = 0x0A,
  REG_RX_ADDR_P1 = 0x0B,
  REG_TX_ADDR = 0x10,
  REG_RX_PW_P0 = 0x11,
  REG_FIFO_STATUS = 0x17,
  REG_DYNPD = 0x1C,
  REG_FEATURE = 0x1D,
};
enum { CONFIG_PRIM_RX = 0x01, CONFIG_PWR_UP = 0x02, CONFIG_EN_CRC = 0x08, CONFIG_CRCO = 0x04 };
enum { ST_RX_DR = 0x40, ST_TX_DS = 0x20, ST_MAX_RT = 0x10, ST_FLAGS = 0x70 };
enum { FEATURE_EN_DPL = 0x04, FEATURE_EN_ACK_PAY = 0x02, FEATURE_EN_DYN_ACK = 0x01 };
enum {
  CMD_R_RX_PL_WID = 0x60,
  CMD_R_RX_PAYLOAD = 0x61,
  CMD_W_TX_PAYLOAD = 0xA0,
  CMD_W_TX_PAYLOAD_NOACK = 0xB0,
  CMD_FLUSH_TX = 0xE1,
  CMD_FLUSH_RX = 0xE2,
  CMD_REUSE_TX_PL = 0xE3,
  CMD_ACTIVATE = 0x50,
  CMD_NOP = 0xFF,
};
/* Tstby2a / Tstby2a-RX: standby to TX or RX, PLL lock (datasheet table 16). */
#define SETTLE_US 130u
/* Highest channel inside the 2.4 GHz ISM band (2400-2483.5 MHz): 2483 MHz. */
#define ISM_CHANNEL_MAX 83

static const uint8_t kWritableBits[0x20] = {
    [REG_CONFIG] = 0x7F,     [REG_EN_AA] = 0x3F, [REG_EN_RXADDR] = 0x3F, [REG_SETUP_AW] = 0x03,
    [REG_SETUP_RETR] = 0xFF, [REG_RF_CH] = 0x7F, [REG_RF_SETUP] = 0xBE,  [0x11] = 0x3F,
    [0x12] = 0x3F,           [0x13] = 0x3F,      [0x14] = 0x3F,          [0x15] = 0x3F,
    [0x16] = 0x3F,           [REG_DYNPD] = 0x3F, [REG_FEATURE] = 0x07,
};

static int register_width(uint8_t reg) {
  return (reg == REG_RX_ADDR_P0 || reg == REG_RX_ADDR_P1 || reg == REG_TX_ADDR) ? 5 : 1;
}

static uint64_t now(const nrf24_t* r) {
  return r->avr->cycle;
}

static int address_width(const nrf24_t* r) {
  const int aw = r->reg[REG_SETUP_AW][0] & 0x03;
  return aw == 0 ? 0 : aw + 2; /* 0 is "illegal" in the datasheet: nothing matches */
}

/* 0: 1 Mbit/s, 1: 2 Mbit/s, 2: 250 kbit/s (RF_DR_LOW wins over RF_DR_HIGH). */
static int data_rate(const nrf24_t* r) {
  const uint8_t setup = r->reg[REG_RF_SETUP][0];
  if (setup & 0x20) return 2;
  if (setup & 0x08) return 1;
  return 0;
}

static int crc_bytes(const nrf24_t* r) {
  const uint8_t config = r->reg[REG_CONFIG][0];
  if (r->reg[REG_EN_AA][0] != 0) return (config & CONFIG_CRCO) ? 2 : 1; /* ESB forces CRC */
  if (!(config & CONFIG_EN_CRC)) return 0;
  return (config & CONFIG_CRCO) ? 2 : 1;
}

/* Enhanced ShockBurst (9-bit packet control field) unless auto-ack and retransmits are off and
 * payloads are static: then the packet is ShockBurst-compatible, without the PCF (7.10). */
static int enhanced(const nrf24_t* r) {
  return r->reg[REG_EN_AA][0] != 0 || (r->reg[REG_SETUP_RETR][0] & 0x0F) != 0 ||
         (r->reg[REG_FEATURE][0] & FEATURE_EN_DPL) != 0;
}

static uint64_t bits_to_cycles(const nrf24_t* r, unsigned bits) {
  static const unsigned ns_per_bit[3] = {1000, 500, 4000};
  return (uint64_t)bits * ns_per_bit[data_rate(r)] * SIM_CYCLES_PER_US / 1000u;
}

static uint64_t packet_air_cycles(const nrf24_t* r, unsigned payload_len) {
  const unsigned preamble = data_rate(r) == 1 ? 2 : 1;
  unsigned bits =
      8u * (preamble + (unsigned)address_width(r) + payload_len + (unsigned)crc_bytes(r));
  if (enhanced(r)) bits += 9;
  return bits_to_cycles(r, bits);
}

static uint8_t status(const nrf24_t* r) {
  uint8_t value = (uint8_t)(r->reg[REG_STATUS][0] & ST_FLAGS);
  value |= (uint8_t)((r->rx_count ? r->rx_fifo[0].pipe : 7) << 1);
  if (r->tx_count == NRF24_FIFO_DEPTH) value |= 0x01;
  return value;
}

static uint8_t fifo_status(const nrf24_t* r) {
  uint8_t value = 0;
  if (r->tx_count == NRF24_FIFO_DEPTH) value |= 0x20;
  if (r->tx_count == 0 && !r->tx_busy) value |= 0x10;
  if (r->rx_count == NRF24_FIFO_DEPTH) value |= 0x02;
  if (r->rx_count == 0) value |= 0x01;
  return value;
}

static void update_irq(nrf24_t* r) {
  if (r->irq_pin == NULL) return;
  const uint8_t masked = (uint8_t)(r->reg[REG_CONFIG][0] & ST_FLAGS);
  const int active = r->present && (r->reg[REG_STATUS][0] & ST_FLAGS & (uint8_t)~masked) != 0;
  avr_raise_irq(r->irq_pin, active ? 0 : 1);
}

static void set_flag(nrf24_t* r, uint8_t flag) {
  r->reg[REG_STATUS][0] |= flag;
  update_irq(r);
}

/* RX mode needs PWR_UP, PRIM_RX and CE; the receiver listens SETTLE_US after entering it. */
static void update_mode(nrf24_t* r) {
  const uint8_t config = r->reg[REG_CONFIG][0];
  const int rx =
      r->present && r->powered && (config & CONFIG_PWR_UP) && (config & CONFIG_PRIM_RX) && r->ce;
  if (rx && r->rx_since_cycle == 0) r->rx_since_cycle = now(r) ? now(r) : 1;
  if (!rx) r->rx_since_cycle = 0;
}

static void ev_tx_end(sim_event_t* event);
static void ev_ack_timeout(sim_event_t* event);

/* Generation of the radio's state: events queued before a power cycle are ignored after it. */
static int generation(const nrf24_t* r) {
  return r->epoch;
}

static void start_packet(nrf24_t* r, uint64_t start_cycle) {
  r->tx_busy = 1;
  const uint64_t end = start_cycle + packet_air_cycles(r, r->on_air.len);
  typedef struct {
    uint64_t start;
  } tx_data_t;
  tx_data_t data = {start_cycle};
  sim_schedule(r->clock, end, ev_tx_end, r, generation(r), &data, sizeof data);
}

static void maybe_start_tx(nrf24_t* r) {
  const uint8_t config = r->reg[REG_CONFIG][0];
  if (r->tx_busy || !r->ce || r->tx_count == 0 || !r->present || !r->powered) return;
  if (!(config & CONFIG_PWR_UP) || (config & CONFIG_PRIM_RX)) return;
  r->on_air = r->tx_fifo[0];
  memmove(&r->tx_fifo[0], &r->tx_fifo[1], sizeof(nrf24_payload_t) * (NRF24_FIFO_DEPTH - 1));
  --r->tx_count;
  r->retransmits = 0;
  ++r->tx_packets;
  if (r->log != NULL) {
    fprintf(r->log, "tx %.3f ", (double)now(r) / SIM_CYCLES_PER_US);
    for (int i = 0; i < r->on_air.len; ++i) fprintf(r->log, "%02x", r->on_air.data[i]);
    const int expects_ack = (r->reg[REG_EN_AA][0] & 0x01) && !r->on_air.no_ack;
    fprintf(r->log, " %s %s ", expects_ack ? "ack_expected" : "no_ack",
            r->on_air.noack_command ? "W_TX_PAYLOAD_NOACK" : "W_TX_PAYLOAD");
    for (const char* c = r->name; *c; ++c) fputc(*c == ' ' ? '_' : *c, r->log);
    fputc('\n', r->log);
  }
  start_packet(r, now(r) + SETTLE_US * SIM_CYCLES_PER_US);
}

static int addresses_match(const nrf24_t* tx, const nrf24_t* rx, int* pipe) {
  const int aw = address_width(rx);
  if (aw == 0 || aw != address_width(tx)) return 0;
  const uint8_t* tx_addr = tx->reg[REG_TX_ADDR];
  const uint8_t enabled = rx->reg[REG_EN_RXADDR][0];
  for (int p = 0; p < 6; ++p) {
    if (!(enabled & (1 << p))) continue;
    uint8_t addr[5];
    if (p <= 1) {
      memcpy(addr, rx->reg[REG_RX_ADDR_P0 + p], 5);
    } else { /* pipes 2..5 share bytes 1..4 with pipe 1 */
      memcpy(addr, rx->reg[REG_RX_ADDR_P1], 5);
      addr[0] = rx->reg[REG_RX_ADDR_P0 + p][0];
    }
    if (memcmp(addr, tx_addr, (size_t)aw) == 0) {
      *pipe = p;
      return 1;
    }
  }
  return 0;
}

static int dynamic_on_pipe(const nrf24_t* r, int pipe) {
  return (r->reg[REG_FEATURE][0] & FEATURE_EN_DPL) && (r->reg[REG_DYNPD][0] & (1 << pipe));
}

static void ev_ack_arrives(sim_event_t* event);

/* One receiver hears (or misses) the packet that just ended on air. Returns 1 if it ACKs. */
static int deliver(nrf24_t* tx, nrf24_t* rx, uint64_t start_cycle) {
  int pipe = -1;
  if (rx == tx || !rx->present || !rx->powered || rx->rx_since_cycle == 0) return 0;
  if (rx->rx_since_cycle + SETTLE_US * SIM_CYCLES_PER_US > start_cycle) return 0; /* not yet */
  if (rx->reg[REG_RF_CH][0] != tx->reg[REG_RF_CH][0] || data_rate(rx) != data_rate(tx)) return 0;
  if (crc_bytes(rx) != crc_bytes(tx) || enhanced(rx) != enhanced(tx)) return 0;
  if (!addresses_match(tx, rx, &pipe)) return 0;
  if (tx->air->loss > 0.0 && sim_rng_uniform(tx->air->rng) < tx->air->loss) {
    ++rx->rx_lost;
    return 0;
  }
  nrf24_payload_t packet = tx->on_air;
  packet.pipe = (uint8_t)pipe;
  if (!dynamic_on_pipe(rx, pipe)) {
    /* Static payloads: no length on air. A receiver expecting another width computes the CRC
     * over the wrong bits and drops the packet. */
    const uint8_t width = rx->reg[REG_RX_PW_P0 + pipe][0];
    if (width != packet.len || dynamic_on_pipe(tx, 0)) {
      ++rx->rx_crc_mismatch;
      return 0;
    }
  }
  const int acks = (rx->reg[REG_EN_AA][0] & (1 << pipe)) && !packet.no_ack;
  if (rx->rx_count < NRF24_FIFO_DEPTH) {
    rx->rx_fifo[rx->rx_count++] = packet;
    ++rx->rx_packets;
    set_flag(rx, ST_RX_DR);
  }
  return acks;
}

static void finish_packet(nrf24_t* r) {
  r->tx_busy = 0;
  if (r->ce && r->tx_count > 0) {
    /* FIFO still loaded with CE high: the next packet follows without a new PLL settle. */
    r->on_air = r->tx_fifo[0];
    memmove(&r->tx_fifo[0], &r->tx_fifo[1], sizeof(nrf24_payload_t) * (NRF24_FIFO_DEPTH - 1));
    --r->tx_count;
    r->retransmits = 0;
    ++r->tx_packets;
    start_packet(r, now(r));
  }
}

static void ev_tx_end(sim_event_t* event) {
  nrf24_t* r = (nrf24_t*)event->target;
  if (event->arg != generation(r) || !r->tx_busy) return;
  uint64_t start_cycle = 0;
  memcpy(&start_cycle, event->data, sizeof start_cycle);
  const uint8_t channel = r->reg[REG_RF_CH][0];
  int acks = 0;
  if (channel > ISM_CHANNEL_MAX) {
    /* Outside 2400-2483.5 MHz: a real radio would transmit illegally; the model refuses. */
    ++r->refused_channel;
    if (!r->warned_channel) {
      fprintf(stderr,
              "beaconnav-sim: %s: RF_CH %u is %u MHz, outside the 2.4 GHz ISM band (channel <= "
              "%d): the simulated air refuses it, nothing is received\n",
              r->name, channel, 2400u + channel, ISM_CHANNEL_MAX);
      r->warned_channel = 1;
    }
  } else {
    for (int i = 0; i < r->air->count; ++i) acks += deliver(r, r->air->radios[i], start_cycle);
  }
  const int expects_ack = (r->reg[REG_EN_AA][0] & 0x01) && !r->on_air.no_ack;
  if (!expects_ack) {
    set_flag(r, ST_TX_DS);
    finish_packet(r);
    return;
  }
  /* The PTX turns to RX for the ACK; ARD is measured from the end of the packet. */
  const unsigned ard_us = 250u * (1u + (r->reg[REG_SETUP_RETR][0] >> 4));
  if (acks > 0) {
    const unsigned preamble = data_rate(r) == 1 ? 2 : 1;
    const unsigned ack_bits =
        8u * (preamble + (unsigned)address_width(r) + (unsigned)crc_bytes(r)) + 9u;
    const uint64_t ack_end = now(r) + SETTLE_US * SIM_CYCLES_PER_US + bits_to_cycles(r, ack_bits);
    sim_schedule(r->clock, ack_end, ev_ack_arrives, r, generation(r), NULL, 0);
  } else {
    sim_schedule(r->clock, now(r) + ard_us * SIM_CYCLES_PER_US, ev_ack_timeout, r, generation(r),
                 NULL, 0);
  }
}

static void ev_ack_arrives(sim_event_t* event) {
  nrf24_t* r = (nrf24_t*)event->target;
  if (event->arg != generation(r) || !r->tx_busy) return;
  r->reg[REG_OBSERVE_TX][0] = (uint8_t)((r->reg[REG_OBSERVE_TX][0] & 0xF0) | r->retransmits);
  set_flag(r, ST_TX_DS);
  finish_packet(r);
}

static void ev_ack_timeout(sim_event_t* event) {
  nrf24_t* r = (nrf24_t*)event->target;
  if (event->arg != generation(r) || !r->tx_busy) return;
  const int arc = r->reg[REG_SETUP_RETR][0] & 0x0F;
  if (r->retransmits < arc) {
    ++r->retransmits;
    start_packet(r, now(r) + SETTLE_US * SIM_CYCLES_PER_US);
    return;
  }
  /* MAX_RT: the payload stays in the TX FIFO until FLUSH_TX; nothing more is sent. */
  uint8_t plos = (uint8_t)(r->reg[REG_OBSERVE_TX][0] >> 4);
  if (plos < 15) ++plos;
  r->reg[REG_OBSERVE_TX][0] = (uint8_t)((plos << 4) | (arc & 0x0F));
  if (r->tx_count < NRF24_FIFO_DEPTH) {
    memmove(&r->tx_fifo[1], &r->tx_fifo[0], sizeof(nrf24_payload_t) * (NRF24_FIFO_DEPTH - 1));
    r->tx_fifo[0] = r->on_air;
    ++r->tx_count;
  }
  r->tx_busy = 0;
  set_flag(r, ST_MAX_RT);
}

static void write_register_byte(nrf24_t* r, uint8_t reg, int k, uint8_t byte) {
  if (reg == REG_STATUS) {
    r->reg[REG_STATUS][0] &= (uint8_t) ~(byte & ST_FLAGS); /* write 1 to clear */
    update_irq(r);
    return;
  }
  if (k >= register_width(reg)) return;
  if (register_width(reg) == 5 || (reg >= 0x0C && reg <= 0x0F)) {
    r->reg[reg][k] = byte; /* addresses: every bit writable */
    return;
  }
  r->reg[reg][0] = (uint8_t)(byte & kWritableBits[reg]);
  if (reg == REG_CONFIG) {
    if (!(r->reg[REG_CONFIG][0] & CONFIG_PWR_UP)) r->tx_busy = 0;
    update_irq(r);
    update_mode(r);
    maybe_start_tx(r);
  }
}

static uint8_t no_ack_bit(const nrf24_t* r, int noack_command) {
  /* Genuine nRF24L01+: W_TX_PAYLOAD_NOACK sets NO_ACK. The common clones (Si24R1) send the bit
   * inverted when dynamic payloads are on, so a "no ack" payload waits for an ACK and a plain
   * one does not. */
  if (r->clone && (r->reg[REG_FEATURE][0] & FEATURE_EN_DPL)) return (uint8_t)!noack_command;
  return (uint8_t)(noack_command != 0);
}

static void on_spi_byte(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  nrf24_t* r = (nrf24_t*)param;
  const uint8_t byte = (uint8_t)value;
  if (r->csn || !r->present) {
    if (!r->present && !r->csn) avr_raise_irq(r->spi_in, 0);
    return;
  }
  uint8_t reply = 0;
  if (r->byte_index == 0) {
    r->command = byte;
    reply = status(r);
    if (byte == CMD_FLUSH_TX) r->tx_count = 0;
    if (byte == CMD_FLUSH_RX) r->rx_count = 0;
    if (byte == CMD_W_TX_PAYLOAD || byte == CMD_W_TX_PAYLOAD_NOACK) r->building.len = 0;
  } else {
    const int k = r->byte_index - 1;
    const uint8_t command = r->command;
    if (command < 0x20) { /* R_REGISTER */
      const uint8_t reg = command & 0x1F;
      if (reg == REG_STATUS)
        reply = status(r);
      else if (reg == REG_FIFO_STATUS)
        reply = fifo_status(r);
      else
        reply = k < 5 ? r->reg[reg][k] : 0;
    } else if (command < 0x40) { /* W_REGISTER */
      write_register_byte(r, command & 0x1F, k, byte);
    } else if (command == CMD_W_TX_PAYLOAD || command == CMD_W_TX_PAYLOAD_NOACK) {
      if (k < 32) r->building.data[k] = byte;
      r->building.len = (uint8_t)(k < 32 ? k + 1 : 32);
      r->building.no_ack = no_ack_bit(r, command == CMD_W_TX_PAYLOAD_NOACK);
      r->building.noack_command = command == CMD_W_TX_PAYLOAD_NOACK;
    } else if (command == CMD_R_RX_PAYLOAD) {
      reply = (r->rx_count && k < r->rx_fifo[0].len) ? r->rx_fifo[0].data[k] : 0;
    } else if (command == CMD_R_RX_PL_WID) {
      reply = r->rx_count ? r->rx_fifo[0].len : 0;
    }
  }
  ++r->byte_index;
  avr_raise_irq(r->spi_in, reply);
}

static void on_csn(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  nrf24_t* r = (nrf24_t*)param;
  const int high = value != 0;
  if (!r->csn && high && r->byte_index > 0) { /* end of a command */
    const uint8_t command = r->command;
    if ((command == CMD_W_TX_PAYLOAD || command == CMD_W_TX_PAYLOAD_NOACK) && r->building.len &&
        r->tx_count < NRF24_FIFO_DEPTH) {
      r->tx_fifo[r->tx_count++] = r->building;
      maybe_start_tx(r);
    } else if (command == CMD_R_RX_PAYLOAD && r->rx_count > 0) {
      memmove(&r->rx_fifo[0], &r->rx_fifo[1], sizeof(nrf24_payload_t) * (NRF24_FIFO_DEPTH - 1));
      --r->rx_count;
    }
  }
  if (r->csn && !high) r->byte_index = 0;
  r->csn = high;
}

static void on_ce(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  nrf24_t* r = (nrf24_t*)param;
  r->ce = value != 0;
  update_mode(r);
  maybe_start_tx(r);
}

void nrf24_power_on(nrf24_t* r) {
  memset(r->reg, 0, sizeof r->reg);
  r->reg[REG_CONFIG][0] = 0x08;
  r->reg[REG_EN_AA][0] = 0x3F;
  r->reg[REG_EN_RXADDR][0] = 0x03;
  r->reg[REG_SETUP_AW][0] = 0x03;
  r->reg[REG_SETUP_RETR][0] = 0x03;
  r->reg[REG_RF_CH][0] = 0x02;
  r->reg[REG_RF_SETUP][0] = 0x0E;
  memset(r->reg[REG_RX_ADDR_P0], 0xE7, 5);
  memset(r->reg[REG_RX_ADDR_P1], 0xC2, 5);
  r->reg[0x0C][0] = 0xC3;
  r->reg[0x0D][0] = 0xC4;
  r->reg[0x0E][0] = 0xC5;
  r->reg[0x0F][0] = 0xC6;
  memset(r->reg[REG_TX_ADDR], 0xE7, 5);
  r->tx_count = r->rx_count = 0;
  r->tx_busy = 0;
  r->rx_since_cycle = 0;
  r->byte_index = 0;
  ++r->epoch; /* events of the old state are ignored */
  update_irq(r);
}

void nrf24_attach(nrf24_t* r, nrf24_air_t* air, sim_clock_t* clock, avr_t* avr, const char* name,
                  char csn_port, int csn_pin, char ce_port, int ce_pin, char irq_port,
                  int irq_pin) {
  memset(r, 0, sizeof *r);
  r->name = name;
  r->air = air;
  r->clock = clock;
  r->avr = avr;
  r->present = 1;
  r->powered = 1;
  r->csn = 1;
  if (air->count < NRF24_MAX_RADIOS) air->radios[air->count++] = r;
  spi_timing_install(avr);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_OUTPUT), on_spi_byte,
                          r);
  r->spi_in = avr_io_getirq(avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(csn_port), csn_pin), on_csn,
                          r);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(ce_port), ce_pin), on_ce, r);
  r->irq_pin = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(irq_port), irq_pin);
  nrf24_power_on(r);
}

void nrf24_dump_registers(const nrf24_t* r, FILE* out) {
  for (int reg = 0; reg < 0x20; ++reg) {
    if ((reg > REG_FIFO_STATUS && reg < REG_DYNPD) || reg > REG_FEATURE) continue;
    fprintf(out, "reg %02x ", reg);
    for (int k = 0; k < register_width((uint8_t)reg); ++k) {
      uint8_t v = r->reg[reg][k];
      if (reg == REG_STATUS) v = status(r);
      if (reg == REG_FIFO_STATUS) v = fifo_status(r);
      fprintf(out, "%02x", v);
    }
    fputc('\n', out);
  }
}
