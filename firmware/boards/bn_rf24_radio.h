// bn::Radio on an nRF24L01+ through the RF24 library (GPL-2.0, see LICENSE).
//
// Timestamps do not come from this class: the nRF24's IRQ line is wired to a timer input-capture
// pin (beacon ICP1, robot ICP4), so the board's timer code latches the falling edge in hardware
// and hands it over through IrqStamps. This class reads the radio's STATUS register to learn
// which event (TX_DS or RX_DR) that edge was, and pairs the stamp with it.
#ifndef BN_RF24_RADIO_H
#define BN_RF24_RADIO_H

#include <stdint.h>

#include <RF24.h>

#include "bn_board_config.h"
#include "bn_hal.h"

namespace bn_board {

// The board's capture of the radio IRQ's falling edge, in the board Clock's time base.
class IrqStamps {
 public:
  // Takes the oldest edge not yet taken; false if none.
  virtual bool take(uint32_t* irq_us, uint8_t* frac_q4) = 0;
  // Drops any edge not yet taken (before a transmission, so TX_DS gets a fresh stamp).
  virtual void discard() = 0;

 protected:
  ~IrqStamps() = default;
};

// Saturating event counters.
struct RadioCounters {
  uint16_t rx_dropped;   // payloads that arrived without their own IRQ edge (no trustworthy time)
  uint16_t tx_failures;  // FIFO refused, or TX_DS never came within kTxTimeoutUs
  uint16_t irq_without_stamp;  // IRQ line low but no captured edge (edge lost): flags cleared
};

class Rf24Radio final : public bn::Radio {
 public:
  Rf24Radio(uint8_t ce_pin, uint8_t csn_pin, uint8_t irq_pin, IrqStamps& stamps);

  // Configures the air settings of bn_board_config.h and starts listening. False if the chip
  // does not answer on SPI.
  bool begin();

  bool send_no_ack(const uint8_t* payload, uint8_t len) override;
  bool last_tx_done(uint32_t* tx_done_us, uint8_t* frac_q4) override;
  bool receive(uint8_t* payload, uint8_t cap, uint8_t* len, uint32_t* rx_irq_us) override;

  const RadioCounters& counters() const { return counters_; }

  // A payload that has not produced TX_DS after this long is given up (the radio is reset to
  // receive). At 1 Mbit/s a fixed-width payload is ~150 us on air.
  static const uint32_t kTxTimeoutUs = 5000u;

 private:
  // Pairs captured IRQ edges with the radio's STATUS flags. Called from every public method, so
  // the core's poll loop drives it without knowing about it.
  void service();

  RF24 radio_;
  IrqStamps& stamps_;
  RadioCounters counters_;
  uint32_t tx_started_us_;  // Arduino micros(), only for the TX timeout
  uint32_t tx_done_us_;
  uint32_t rx_irq_us_;
  uint8_t rx_payload_[BN_RADIO_PAYLOAD_WIDTH];
  uint8_t rx_len_;
  uint8_t tx_done_frac_q4_;
  uint8_t irq_pin_;
  uint8_t irq_low_without_stamp_;  // service() calls in a row that saw the line low, no edge
  bool rx_ready_;
  bool tx_in_flight_;
  bool tx_done_;
};

}  // namespace bn_board

#endif  // BN_RF24_RADIO_H
