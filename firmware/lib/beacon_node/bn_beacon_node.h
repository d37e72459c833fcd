// The beacon's state machine: listen; on a PING for this beacon, fire the ultrasonic burst at the
// fixed latency after the radio's RX_DR interrupt and answer with SYNC; idle in low power between
// pings; kick the watchdog only while the loop is healthy.
//
// Timing (protocol/README.md): TRIG rises at rx_irq_us + BN_TIMING_BEACON_BURST_LATENCY_US +
// latency_trim_us, armed on a timer compare (UltrasonicEmitter::schedule_burst), so the only
// requirement on the main loop is to read and check the PING within the latency (800 us; the
// SPI read plus the checks take well under 200 us on a 16 MHz AVR). A PING that is found too late
// to arm the compare is skipped (no burst, no SYNC) and counted: a late burst would be a wrong
// range, a missing one is only a RANGE_TIMEOUT. The SYNC goes out after the burst so the radio
// is quiet while the transducer fires.
#ifndef BN_BEACON_NODE_H
#define BN_BEACON_NODE_H

#include <stdint.h>

#include "bn_hal.h"

namespace bn {

struct BeaconNodeConfig {
  uint8_t beacon_id;        // 1..254 (PING.beacon_id 255 addresses all beacons)
  int16_t latency_trim_us;  // per-unit trim of the burst latency, -500..500 (BEACON_CONFIG)
  uint16_t fw_version;      // major << 8 | minor, reported in SYNC
  uint8_t sync_status;      // SYNC.status bits: config from defaults, brown-out / watchdog reset
};

// Saturating event counters (for a LOG/debug dump; the beacon has no STATUS frame).
struct BeaconNodeCounters {
  uint16_t pings_answered;      // burst fired and SYNC sent
  uint16_t other_id;            // PING for another beacon
  uint16_t other_types;         // valid-looking payloads that are not PINGs (SYNC, BROADCAST)
  uint16_t duplicates;          // same robot and seq again within kDuplicateWindowUs
  uint16_t malformed;           // empty, or a PING of the wrong length
  uint16_t late;                // PING read too late to arm the burst: skipped
  uint16_t sync_send_failures;  // radio refused the SYNC (retried until kSyncDeadlineUs)
};

// A PING with the same robot id and seq within this time is a duplicate and is ignored.
const uint32_t kDuplicateWindowUs = 1000000u;
// The SYNC must be accepted by the radio within this time after the burst; otherwise the radio
// is considered hung, the node stops kicking the watchdog and the board resets.
const uint32_t kSyncDeadlineUs = 20000u;
// If the clock returns the same time this many polls in a row, the timer is considered stopped
// (the node stops kicking the watchdog).
const uint16_t kClockStallPolls = 10000u;
// Robots remembered for duplicate detection.
const uint8_t kDuplicateTableSize = 4;

class BeaconNode {
 public:
  enum State : uint8_t {
    kListening = 0,       // waiting for a PING (idles in low power)
    kBurstScheduled = 1,  // TRIG armed on the timer compare; SYNC goes out after it
    kFault = 2,           // radio hung or clock stopped: no more watchdog kicks
  };

  BeaconNode(Clock& clock, Radio& radio, UltrasonicEmitter& emitter, Power& power,
             SupplyMonitor& supply, Watchdog& watchdog);

  // Sets the identity and reads the supply once. Call once at start-up (or after BEACON_CONFIG).
  void begin(const BeaconNodeConfig& config);
  void set_config(const BeaconNodeConfig& config) { config_ = config; }
  const BeaconNodeConfig& config() const { return config_; }

  // One main-loop step: handles received payloads, sends the pending SYNC, kicks the watchdog
  // when healthy and idles (Power::idle) when nothing is pending. Call it forever.
  void poll();

  State state() const { return state_; }
  const BeaconNodeCounters& counters() const { return counters_; }
  uint16_t last_supply_mV() const { return supply_mV_; }

 private:
  struct SeenPing {
    uint32_t at_us;
    uint16_t seq;
    uint8_t robot_id;
    bool used;
  };
  void handle_payload(const uint8_t* payload, uint8_t len, uint32_t rx_irq_us);
  bool is_duplicate(uint8_t robot_id, uint16_t seq, uint32_t rx_irq_us);
  void remember(uint8_t robot_id, uint16_t seq, uint32_t rx_irq_us);
  void try_send_sync(uint32_t now_us);

  Clock& clock_;
  Radio& radio_;
  UltrasonicEmitter& emitter_;
  Power& power_;
  SupplyMonitor& supply_;
  Watchdog& watchdog_;
  BeaconNodeConfig config_;
  BeaconNodeCounters counters_;
  SeenPing seen_[kDuplicateTableSize];
  uint32_t burst_at_us_;
  uint32_t last_now_us_;
  uint16_t pending_seq_;
  uint16_t supply_mV_;
  uint16_t clock_stall_polls_;
  uint8_t pending_robot_id_;
  State state_;
  bool supply_stale_;
};

}  // namespace bn

#endif  // BN_BEACON_NODE_H
