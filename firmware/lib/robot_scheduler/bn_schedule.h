// The robot's ping schedule: which beacons, in which order, how fast. Plain data, shared by
// robot_scheduler (uses it), host_link (fills it from CONFIG) and config_store (keeps it).
#ifndef BN_SCHEDULE_H
#define BN_SCHEDULE_H

#include <stdint.h>

namespace bn {

// CONFIG.beacon_ids has 8 entries.
const uint8_t kMaxScheduledBeacons = 8;

struct ScheduleConfig {
  uint8_t beacon_ids[kMaxScheduledBeacons];  // round-robin order; 0 = unused; repeats allowed
  uint16_t slot_us;  // time per ping (0 = BN_TIMING_DEFAULT_SLOT_US); never shorter than the cycle
                     // minimum (TX + latency + capture window + guard), see min_cycle_us()
  uint16_t max_range_mm;  // sets the capture window (BN_RANGE_CAPTURE_MAX_MM by default)
  uint16_t guard_us;      // quiet time after each capture window (BN_TIMING_GUARD_US)
  uint8_t robot_id;       // PING.robot_id
};

// Defaults: beacons 1..8 round robin, spec timing (protocol/spec.yaml `constants`), robot id 1.
ScheduleConfig default_schedule_config();
// Number of non-zero beacon ids.
uint8_t scheduled_beacon_count(const ScheduleConfig& schedule);
// True if every id is 0 or 1..254, at least one is set, and max_range_mm / guard_us are sane.
bool schedule_config_valid(const ScheduleConfig& schedule);

}  // namespace bn

#endif  // BN_SCHEDULE_H
