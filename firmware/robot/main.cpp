// Robot board entry point (Seeeduino Mega, ATmega2560): wires the Arduino adapters to the
// portable cores. The ranging cycle is robot_scheduler's, frames and CONFIG are host_link's, the
// stored schedule and calibration are config_store's; this file builds the objects, forwards
// host requests, and sends STATUS once a second.
#include <Arduino.h>

#include "../boards/bn_avr_adapters.h"
#include "../boards/bn_board_config.h"
#include "../boards/bn_reset_cause.h"
#include "../boards/bn_rf24_radio.h"
#include "bn_config_store.h"
#include "bn_host_link.h"
#include "bn_protocol.h"
#include "bn_robot_scheduler.h"
#include "can_mcp2515.h"
#include "robot/pins.h"
#include "robot_sensors.h"
#include "robot_timers.h"

namespace {

const uint16_t kConfigStoreAddress = 0;
const uint32_t kStatusPeriodMs = 1000u;
const uint32_t kTemperaturePeriodMs = 1000u;
// bn_robot::read_tmp36_cC blocks for about 4 ms; with margin for the loop around it.
const uint32_t kTemperatureReadUs = 6000u;
// The loop sleeps (IDLE) until the next interrupt only when the scheduler has no deadline this
// soon: Timer 0's overflow (Arduino's millis tick, every 1024 us) wakes it at the latest, so
// from here on the loop polls without sleeping and meets every deadline as it would without
// sleeping. Anything else the scheduler waits for (TX_DS, a SYNC, an ECHO edge) and host bytes
// arrive with an interrupt, which wakes the CPU from IDLE with no start-up time.
const uint32_t kSleepHorizonUs = 1100u;

bn_robot::Timers g_timers;
bn_board::Rf24Radio g_radio(BN_PIN_NRF24_CE, BN_PIN_NRF24_CSN, BN_PIN_NRF24_IRQ, g_timers);
bn_board::SerialLink g_serial(Serial);
bn_board::EepromStorage g_eeprom;
bn_board::AvrWatchdog g_watchdog;
bn::ConfigStore g_store(g_eeprom, kConfigStoreAddress);
bn::StoredConfig g_config;

#if defined(BN_HOST_LINK_CAN) && BN_HOST_LINK_CAN
bn_robot::Mcp2515Can g_can_controller(BN_PIN_MCP2515_CS);
bn::CanBus* const g_can = &g_can_controller;
// CONFIG / CALIBRATION over CAN (protocol/spec.yaml can.request_stream_offset), ACKed over CAN.
bn::CanRequestStream g_can_requests;
bn::CanRequestStream* const g_can_requests_ptr = &g_can_requests;
#else
bn::CanBus* const g_can = nullptr;
bn::CanRequestStream* const g_can_requests_ptr = nullptr;
#endif
bool g_can_ok = false;

bn::HostLink g_host(g_serial, g_can, BN_CAN_DEFAULT_BASE_ID, bn::HostLink::kAcceptsConfig,
                    g_can_requests_ptr);
bn::RobotScheduler g_scheduler(g_timers, g_radio, g_timers, g_host, g_watchdog);
#if !(defined(BN_HOST_LINK_CAN) && BN_HOST_LINK_CAN)
bn_board::IdlePower g_power(g_timers);
#endif

bool g_temperature_ok = false;
uint32_t g_last_status_ms = 0;
uint32_t g_last_temperature_ms = 0;

void send_status() {
  bn_status_t status = {};
  status.uptime_ms = millis();
  status.fw_version = BN_FW_VERSION;
  status.reset_cause = bn_board::reset_cause();
  uint8_t flags = 0;
  if (g_store.defaults_in_use()) flags |= BN_STATUS_FLAGS_CONFIG_DEFAULTS;
  if (g_scheduler.running()) flags |= BN_STATUS_FLAGS_RUNNING;
  if (g_temperature_ok) flags |= BN_STATUS_FLAGS_TEMPERATURE_SENSOR_OK;
  if (g_can_ok) flags |= BN_STATUS_FLAGS_CAN_ENABLED;
  status.flags = flags;
  status.radio_tx_failures = g_scheduler.counters().radio_tx_failures;
  status.range_timeouts = g_scheduler.counters().range_timeouts;
  g_host.send_status(status);  // fills the fingerprint and the rx_* counters
}

// Returns the AVCC it measured (mV, 0 if the bandgap read 0).
uint16_t update_temperature() {
  int16_t temperature_cC = 0;
  uint16_t avcc_mV = 0;
  g_temperature_ok = bn_robot::read_tmp36_cC(g_config.bandgap_mV, &temperature_cC, &avcc_mV);
  if (g_temperature_ok) {
    g_scheduler.set_measured_temperature_cC(temperature_cC);
  } else {
    g_scheduler.clear_measured_temperature();
  }
  return avcc_mV;
}

// A CONFIG the scheduler took is kept in EEPROM, so the robot ranges the same beacons after a
// power cycle. Only on change: a save rewrites a 64-byte slot (~0.2 s of EEPROM writes).
void keep_schedule() {
  const bn::ScheduleConfig& schedule = g_scheduler.schedule();
  bool changed = schedule.slot_us != g_config.schedule.slot_us;
  for (uint8_t i = 0; i < bn::kMaxScheduledBeacons; ++i) {
    changed = changed || schedule.beacon_ids[i] != g_config.schedule.beacon_ids[i];
  }
  if (!changed) return;
  bn::StoredConfig updated = g_config;
  updated.schedule = schedule;
  if (g_store.save(updated)) {
    g_config = updated;
  } else {
    g_host.send_log(BN_LOG_LEVEL_WARNING, BN_FLASH_TEXT("config not saved: EEPROM write failed"));
  }
}

// CALIBRATION (validated whole by HostLink, not yet ACKed): stored first, then used, then ACKed,
// so a failed EEPROM write changes nothing and the host hears that it did not take.
void apply_calibration(const bn_calibration_t& request) {
  bn::StoredConfig updated = g_config;
  updated.calibration.offset_us_q4 = request.offset_us_q4;
  updated.calibration.scale_q16 = request.scale_q16;
  updated.gates.min_range_mm = request.min_range_mm;
  updated.gates.max_range_mm = request.max_range_mm;
  updated.gates.max_jitter_mm = request.max_jitter_mm;
  updated.gates.max_speed_mm_per_s = request.max_speed_mm_per_s;
  updated.gates.median_window = request.median_window;
  updated.bandgap_mV = request.bandgap_mV;
  if (!g_store.save(updated)) {
    g_host.ack_request(BN_ACK_RESULT_BAD_VALUE);  // no field to blame: field_index 255
    g_host.send_log(2, BN_FLASH_TEXT("CALIBRATION not saved: EEPROM write failed"));
    return;
  }
  g_config = updated;
  g_scheduler.set_calibration(g_config.calibration);
  g_scheduler.set_gates(g_config.gates);  // valid: HostLink and the store checked them
  // With the new bandgap, and said before the ACK so the host that asked has it: the AVCC this
  // board computes is what a builder compares with a multimeter reading to find bandgap_mV.
  const uint16_t avcc_mV = update_temperature();
  const uint16_t values[] = {avcc_mV, g_config.bandgap_mV};
  g_host.send_log_numbers(BN_LOG_LEVEL_INFO, BN_FLASH_TEXT("AVCC, bandgap (mV):"), values, 2);
  g_host.ack_request(BN_ACK_RESULT_OK);
}

void handle_host() {
  for (;;) {
    switch (g_host.poll()) {
      case bn::HostLink::kNoEvent:
        return;
      case bn::HostLink::kConfig:
        // ACK only now that the outcome is known; apply_config() changes nothing when it refuses.
        if (g_scheduler.apply_config(g_host.requested_config())) {
          g_host.ack_request(BN_ACK_RESULT_OK);
          keep_schedule();  // after the ACK: the config runs even if the EEPROM write fails
        } else {
          // The scheduler does not say which field it refused: BAD_VALUE, field_index 255.
          g_host.ack_request(BN_ACK_RESULT_BAD_VALUE);
          g_host.send_log(BN_LOG_LEVEL_WARNING, BN_FLASH_TEXT("CONFIG refused by the scheduler"));
        }
        break;
      case bn::HostLink::kStop:
        g_scheduler.stop();
        break;
      case bn::HostLink::kStatusRequest:
        send_status();
        break;
      case bn::HostLink::kCalibration:
        apply_calibration(g_host.requested_calibration());
        break;
      case bn::HostLink::kBeaconConfig:
        break;  // not accepted by this board: HostLink answered UNSUPPORTED
    }
  }
}

}  // namespace

void setup() {
  pinMode(BN_PIN_STATUS_LED, OUTPUT);
  // Keep the optional MCP2515 off the shared SPI bus unless its driver owns the pin.
  pinMode(BN_PIN_MCP2515_CS, OUTPUT);
  digitalWrite(BN_PIN_MCP2515_CS, HIGH);
  g_timers.begin();
  g_serial.begin(BN_LINK_HOST_BAUD);
  const bool radio_ok = g_radio.begin();
#if defined(BN_HOST_LINK_CAN) && BN_HOST_LINK_CAN
  g_can_ok = g_can_controller.begin();
#endif
  g_store.load(bn::default_stored_config(1), &g_config);
  g_scheduler.configure(g_config.schedule);
  g_scheduler.set_calibration(g_config.calibration);
  g_scheduler.set_gates(g_config.gates);
  update_temperature();
  // Range from power-on with the stored (or default) schedule; CONFIG action 2 stops it.
  g_scheduler.start();
  g_watchdog.begin();
  digitalWrite(BN_PIN_STATUS_LED, radio_ok ? HIGH : LOW);
  if (!radio_ok) {
    g_host.send_log(BN_LOG_LEVEL_ERROR, BN_FLASH_TEXT("nRF24 not answering on SPI"));
  }
  send_status();
  g_last_status_ms = millis();
  g_last_temperature_ms = g_last_status_ms;
}

void loop() {
  g_scheduler.poll();  // kicks the watchdog while healthy
  handle_host();
  const uint32_t now_ms = millis();
  if (now_ms - g_last_temperature_ms >= kTemperaturePeriodMs &&
      g_scheduler.idle_for_us(kTemperatureReadUs)) {
    g_last_temperature_ms = now_ms;
    update_temperature();
  }
  if (now_ms - g_last_status_ms >= kStatusPeriodMs) {
    g_last_status_ms = now_ms;
    send_status();
  }
#if !(defined(BN_HOST_LINK_CAN) && BN_HOST_LINK_CAN)
  // Not with CAN: the MCP2515's receive buffers are polled over SPI, not announced by an
  // interrupt. Not if Timer 0's overflow interrupt is off (nothing would bound the sleep).
  if ((TIMSK0 & _BV(TOIE0)) != 0 && g_scheduler.no_deadline_within_us(kSleepHorizonUs)) {
    g_power.idle();  // returns at once if a radio IRQ edge is waiting to be taken
  }
#endif
}
