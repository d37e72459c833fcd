#include "bn_rf24_radio.h"

#include <Arduino.h>
#include <string.h>

#include "bn_board_config.h"

namespace bn_board {

namespace {
const uint8_t kAddress[5] = {BN_RADIO_ADDRESS_BYTES};
const uint8_t kIrqEvents = RF24_RX_DR | RF24_TX_DS | RF24_TX_DF;

// The radio messages' own length by type byte: every payload is on air at the fixed width
// (zero padded), and the protocol's unpack functions take the exact length.
uint8_t radio_message_len(uint8_t type) {
  switch (type) {
    case BN_TYPE_PING:
      return BN_PING_PAYLOAD_LEN;
    case BN_TYPE_SYNC:
      return BN_SYNC_PAYLOAD_LEN;
    case BN_TYPE_BROADCAST:
      return BN_BROADCAST_PAYLOAD_LEN;
    default:
      return BN_RADIO_PAYLOAD_WIDTH;  // unknown: the core's unpack refuses it
  }
}

void bump(uint16_t* counter) {
  if (*counter < 0xFFFFu) ++*counter;
}
}  // namespace

Rf24Radio::Rf24Radio(uint8_t ce_pin, uint8_t csn_pin, uint8_t irq_pin, IrqStamps& stamps)
    : radio_(ce_pin, csn_pin),
      stamps_(stamps),
      counters_(),
      tx_started_us_(0),
      tx_done_us_(0),
      rx_irq_us_(0),
      rx_payload_(),
      rx_len_(0),
      tx_done_frac_q4_(0),
      irq_pin_(irq_pin),
      irq_low_without_stamp_(0),
      rx_ready_(false),
      tx_in_flight_(false),
      tx_done_(false) {}

bool Rf24Radio::begin() {
  pinMode(irq_pin_, INPUT);
  if (!radio_.begin()) {
    return false;
  }
  radio_.setChannel(BN_RADIO_CHANNEL);
  radio_.setDataRate(BN_RADIO_DATA_RATE);
  radio_.setPALevel(BN_RADIO_PA_LEVEL);
  radio_.setCRCLength(RF24_CRC_16);
  // ShockBurst-compatible air settings (bn_board_config.h): auto-ack off on every pipe (EN_AA
  // = 0), no retransmits, static payloads of one width. The sender waits for no ACK whatever
  // the chip does with the NO_ACK bit, no listener answers, and TX_DS fires once, right after
  // the single transmission, at a fixed delay from the payload's end on air (the timing
  // contract in protocol/README.md).
  radio_.setAutoAck(false);
  radio_.setRetries(0, 0);
  radio_.disableDynamicPayloads();
  radio_.setPayloadSize(BN_RADIO_PAYLOAD_WIDTH);
  radio_.setAddressWidth(sizeof(kAddress));
  radio_.openWritingPipe(kAddress);
  radio_.openReadingPipe(1, kAddress);
  // IRQ on TX_DS and RX_DR only; MAX_RT cannot happen without ACKs to wait for.
  radio_.maskIRQ(false, true, false);
  radio_.startListening();
  stamps_.discard();
  return radio_.isChipConnected();
}

void Rf24Radio::service() {
  uint32_t irq_us = 0;
  uint8_t irq_frac_q4 = 0;
  const bool stamped = stamps_.take(&irq_us, &irq_frac_q4);
  if (!stamped) {
    if (tx_in_flight_ && micros() - tx_started_us_ > kTxTimeoutUs) {
      tx_in_flight_ = false;
      bump(&counters_.tx_failures);
      radio_.flush_tx();
      radio_.startListening();
    }
    // The IRQ line stays low until the flags are cleared. Low on two calls in a row with no
    // captured edge in between (interrupts ran in between, so the capture ISR would have
    // stored it) means the edge was lost: clear the flags so the next event makes a fresh edge;
    // the payload has no trustworthy time and is dropped. One low reading alone may be an edge
    // whose capture interrupt has not run yet.
    if (digitalRead(irq_pin_) != LOW) {
      irq_low_without_stamp_ = 0;
      return;
    }
    if (++irq_low_without_stamp_ < 2) {
      return;
    }
    irq_low_without_stamp_ = 0;
    bump(&counters_.irq_without_stamp);
  } else {
    irq_low_without_stamp_ = 0;
  }
  const uint8_t events = static_cast<uint8_t>(radio_.update() & kIrqEvents);
  radio_.clearStatusFlags(events);
  if (!stamped) {
    stamps_.discard();  // an edge captured after all now belongs to the events just cleared
  }

  if ((events & RF24_TX_DS) != 0 && tx_in_flight_) {
    tx_in_flight_ = false;
    tx_done_ = stamped;
    tx_done_us_ = irq_us;
    tx_done_frac_q4_ = irq_frac_q4;
    if (!stamped) {
      bump(&counters_.tx_failures);
    }
    radio_.startListening();
  }
  if ((events & RF24_RX_DR) != 0) {
    // The RX_DR edge belongs to the first payload in the FIFO; later ones raised no edge of
    // their own (the line was already low), so their arrival time is unknown: drop them.
    bool first = true;
    while (radio_.available()) {
      uint8_t buffer[BN_RADIO_PAYLOAD_WIDTH];
      radio_.read(buffer, sizeof buffer);  // the whole fixed-width payload leaves the FIFO
      if (first && stamped && !rx_ready_) {
        rx_len_ = radio_message_len(buffer[0]);
        memcpy(rx_payload_, buffer, rx_len_);
        rx_irq_us_ = irq_us;
        rx_ready_ = true;
      } else {
        bump(&counters_.rx_dropped);
      }
      first = false;
    }
  }
}

bool Rf24Radio::send_no_ack(const uint8_t* payload, uint8_t len) {
  service();
  if (tx_in_flight_ || len == 0 || len > BN_RADIO_PAYLOAD_WIDTH) {
    bump(&counters_.tx_failures);
    return false;
  }
  // stopListening() waits RF24's txDelay (280 us at 1 Mbit/s) for the RX-to-TX turnaround.
  radio_.stopListening();
  radio_.clearStatusFlags(kIrqEvents);
  stamps_.discard();
  tx_done_ = false;
  tx_in_flight_ = true;
  tx_started_us_ = micros();
  // Plain W_TX_PAYLOAD, zero padded by RF24 to the static width; with auto-ack off no ACK is
  // awaited and nothing is retransmitted (see begin()).
  if (!radio_.writeFast(payload, len)) {
    tx_in_flight_ = false;
    bump(&counters_.tx_failures);
    radio_.flush_tx();
    radio_.startListening();
    return false;
  }
  return true;
}

bool Rf24Radio::last_tx_done(uint32_t* tx_done_us, uint8_t* frac_q4) {
  service();
  if (!tx_done_) {
    return false;
  }
  *tx_done_us = tx_done_us_;
  *frac_q4 = tx_done_frac_q4_;
  return true;
}

bool Rf24Radio::receive(uint8_t* payload, uint8_t cap, uint8_t* len, uint32_t* rx_irq_us) {
  service();
  if (!rx_ready_) {
    return false;
  }
  rx_ready_ = false;
  const uint8_t copied = rx_len_ < cap ? rx_len_ : cap;
  memcpy(payload, rx_payload_, copied);
  *len = copied;
  *rx_irq_us = rx_irq_us_;
  return true;
}

}  // namespace bn_board
