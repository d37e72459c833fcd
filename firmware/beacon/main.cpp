// Beacon entry point (Arduino Pro Mini 5 V / 16 MHz, ATmega328P): wires the Arduino adapters to
// the portable cores. Ranging decisions are beacon_node's; the id and latency trim live in EEPROM
// (config_store), seeded by -DBEACON_ID, and can be changed with BEACON_CONFIG over the FTDI
// serial header (host_link). This file builds the objects and calls them forever.
#include <Arduino.h>

#include "../boards/bn_avr_adapters.h"
#include "../boards/bn_avr_analog.h"
#include "../boards/bn_board_config.h"
#include "../boards/bn_reset_cause.h"
#include "../boards/bn_rf24_radio.h"
#include "beacon/pins.h"
#include "beacon_timer1.h"
#include "bn_analog.h"
#include "bn_beacon_node.h"
#include "bn_config_store.h"
#include "bn_host_link.h"

#ifndef BEACON_ID
#error "BEACON_ID must be set at build time (firmware/build_flags.py reads it from the environment)"
#endif

namespace {

// RAW through the divider, read against AVCC, with AVCC measured against the bandgap: once RAW
// sags below the regulator's dropout AVCC sags with it, and a reading against an assumed 5.000 V
// would report the failing battery as healthy (tests/firmware/test_analog). A beacon stores no
// bandgap of its own (BEACON_CONFIG has no field for it), so bandgap_mV is the nominal 1.1 V:
// within the datasheet's +-9 %, enough to tell a fresh battery from a flat one.
// About 3 ms (bandgap settling plus 2 x 9 conversions); BeaconNode calls it only after a SYNC,
// at least a slot before this beacon's next PING.
class DividerSupply final : public bn::SupplyMonitor {
 public:
  explicit DividerSupply(const bn::StoredConfig& config) : config_(config) {}
  uint16_t supply_mV() override {
    const uint8_t samples = 8;
    const uint16_t avcc_mV = bn::avcc_mV_from_bandgap(bn_board::bandgap_counts_sum(samples),
                                                      samples, config_.bandgap_mV);
    return bn::divider_source_mV(bn_board::pin_counts_sum(BN_PIN_SUPPLY_ADC, samples), samples,
                                 avcc_mV, BN_SUPPLY_DIVIDER_TOP_OHM, BN_SUPPLY_DIVIDER_BOTTOM_OHM);
  }

 private:
  const bn::StoredConfig& config_;
};

// SYNC.status bits (protocol/spec.yaml): bit1 brown-out reset seen, bit2 watchdog reset seen.
uint8_t sync_status_from_reset(uint8_t reset_cause) {
  uint8_t status = 0;
  if ((reset_cause & _BV(BORF)) != 0) {
    status |= 0x02;
  }
  if ((reset_cause & _BV(WDRF)) != 0) {
    status |= 0x04;
  }
  return status;
}

bn_beacon::Timer1 g_timer;
bn_board::Rf24Radio g_radio(BN_PIN_NRF24_CE, BN_PIN_NRF24_CSN, BN_PIN_NRF24_IRQ, g_timer);
bn_board::IdlePower g_power(g_timer);
bn_board::AvrWatchdog g_watchdog;
bn::StoredConfig g_config;
DividerSupply g_supply(g_config);
bn::BeaconNode g_node(g_timer, g_radio, g_timer, g_power, g_supply, g_watchdog);
bn_board::SerialLink g_serial(Serial);
bn::HostLink g_host(g_serial, nullptr, 0, bn::HostLink::kAcceptsBeaconConfig);
bn_board::EepromStorage g_eeprom;
bn::ConfigStore g_store(g_eeprom, 0);
uint8_t g_reset_status = 0;

bn::BeaconNodeConfig node_config() {
  bn::BeaconNodeConfig config = {};
  config.beacon_id = g_config.beacon_id;
  config.latency_trim_us = g_config.latency_trim_us;
  config.fw_version = BN_FW_VERSION;
  config.sync_status =
      static_cast<uint8_t>(g_reset_status | (g_store.defaults_in_use() ? 0x01 : 0x00));
  return config;
}

// Which build-time id the EEPROM was last seeded from, kept just after the config store: the
// id and its complement, so erased EEPROM (0xFF 0xFF) reads as "none".
const uint16_t kSeedIdAddress = bn::kConfigStoreBytes;

// Flashing an image built with a new BEACON_ID sets that id; an id set later over serial
// (BEACON_CONFIG) is kept across resets until an image with a different BEACON_ID is flashed.
// (The bootloader does not erase EEPROM, so without this a re-flashed beacon would keep its
// old id whatever the deployment sheet says.)
void adopt_build_time_id() {
  uint8_t seed[2] = {0, 0};
  g_eeprom.read(kSeedIdAddress, seed, sizeof seed);
  const bool seed_valid = static_cast<uint8_t>(~seed[0]) == seed[1];
  if (seed_valid && seed[0] == BEACON_ID) {
    return;
  }
  if (g_config.beacon_id != BEACON_ID) {
    bn::StoredConfig updated = g_config;
    updated.beacon_id = BEACON_ID;
    if (!g_store.save(updated)) {
      return;  // keep the old id; the next boot tries again
    }
    g_config = updated;
  }
  const uint8_t new_seed[2] = {static_cast<uint8_t>(BEACON_ID),
                               static_cast<uint8_t>(~static_cast<uint8_t>(BEACON_ID))};
  g_eeprom.write(kSeedIdAddress, new_seed, sizeof new_seed);
}

// BEACON_CONFIG (validated whole by HostLink, not yet ACKed): keep it, then use it, then ACK
// what happened. It is applied only once saved, so a failed save changes nothing.
void handle_host() {
  for (;;) {
    const bn::HostLink::Event event = g_host.poll();
    if (event == bn::HostLink::kNoEvent) return;
    if (event != bn::HostLink::kBeaconConfig) continue;
    bn::StoredConfig updated = g_config;
    updated.beacon_id = g_host.requested_beacon_config().beacon_id;
    updated.latency_trim_us = g_host.requested_beacon_config().latency_trim_us;
    if (g_store.save(updated)) {
      g_config = updated;
      g_node.set_config(node_config());
      g_host.ack_request(BN_ACK_RESULT_OK);
    } else {
      g_host.ack_request(BN_ACK_RESULT_BAD_VALUE);  // no field to blame: field_index 255
      g_host.send_log(BN_LOG_LEVEL_ERROR,
                      BN_FLASH_TEXT("BEACON_CONFIG not saved: EEPROM write failed"));
    }
  }
}

}  // namespace

void setup() {
  pinMode(BN_PIN_STATUS_LED, OUTPUT);
  g_timer.begin();
  const bool radio_ok = g_radio.begin();
  // LED on = the nRF24 did not answer on SPI; the beacon still runs so a loose wire that
  // reconnects is picked up after the next watchdog reset.
  digitalWrite(BN_PIN_STATUS_LED, radio_ok ? LOW : HIGH);
  g_serial.begin(BN_LINK_HOST_BAUD);
  g_reset_status = sync_status_from_reset(bn_board::reset_cause());
  g_store.load(bn::default_stored_config(BEACON_ID), &g_config);
  adopt_build_time_id();
  g_node.begin(node_config());
  g_watchdog.begin();
}

void loop() {
  g_node.poll();  // idles until an interrupt; kicks the watchdog while healthy
  handle_host();
}
