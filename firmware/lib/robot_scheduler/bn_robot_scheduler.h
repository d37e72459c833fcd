// The robot board's ranging cycle: PING one beacon after another, time the ultrasonic burst
// against the PING's TX_DS, turn it into a range and emit RANGE or RANGE_TIMEOUT.
//
// One cycle (all times from the robot's 32-bit us clock, compared only through differences so
// the 2^32 wrap-around is harmless):
//
//   send PING (no auto-ack) --TX_DS--> burst_at = tx_done + BN_TIMING_BEACON_BURST_LATENCY_US
//   capture window [burst_at, burst_at + travel(max_range_mm, c(T)) + BN_TIMING_CAPTURE_MARGIN_US]
//   at window close: first arrival in the window -> ranging gates -> RANGE (later arrivals in
//                    the same window are echoes: flag ECHO_IGNORED), none -> RANGE_TIMEOUT
//   guard: no PING for guard_us so reverberation dies out; arrivals now are counted as late
//   next PING at max(ping_start + cycle, window close + guard_us), where the cycle is slot_us
//   but never less than min_cycle_us() or the SRF04's trigger interval (50 ms, protocol timing
//   receiver_trigger_interval_us), which also outlasts the SRF04's ~36 ms timeout after a
//   window without any edge
//
// tof_us = arrival - tx_done - BN_TIMING_BEACON_BURST_LATENCY_US - calibration offset. The
// beacon's own trim (BEACON_CONFIG.latency_trim_us) makes its burst leave on time, so the robot
// subtracts the nominal latency only. Emission happens at window close, i.e. at the start of the
// guard time, so a blocking serial write cannot disturb a measurement.
#ifndef BN_ROBOT_SCHEDULER_H
#define BN_ROBOT_SCHEDULER_H

#include <stdint.h>

#include "bn_hal.h"
#include "bn_protocol.h"
#include "bn_ranging.h"
#include "bn_schedule.h"

namespace bn {

// Where the scheduler's results go (HostLink implements it).
class RangeSink {
 public:
  virtual void emit_range(const bn_range_t& range) = 0;
  virtual void emit_range_timeout(const bn_range_timeout_t& timeout) = 0;

 protected:
  ~RangeSink() = default;
};

// Saturating counters (STATUS carries radio_tx_failures and range_timeouts).
struct RobotSchedulerCounters {
  uint16_t pings_sent;
  uint16_t ranges;
  uint16_t range_timeouts;
  uint16_t radio_tx_failures;  // refused by the radio or no TX_DS within kTxDoneTimeoutUs
  uint16_t echoes;             // extra arrivals inside a window
  uint16_t late_arrivals;      // arrivals after the window closed (guard time)
  uint16_t early_arrivals;     // arrivals before the burst could have been fired
  uint16_t syncs;              // SYNC replies matching the current ping
};

// No TX_DS this long after send_no_ack() -> RADIO_TX_FAILED (a 32-byte payload takes < 0.3 ms).
const uint32_t kTxDoneTimeoutUs = 2000u;
// This many radio failures in a row -> unhealthy: the watchdog is no longer kicked.
const uint8_t kMaxConsecutiveTxFailures = 8;
// Temperature used when there is neither a sensor reading nor a host override.
const int16_t kDefaultTemperature_cC = static_cast<int16_t>(BN_SOUND_DEFAULT_TEMPERATURE_cC);

// Arrivals are latched by the capture ISR a few us after their edge; wait this long after the
// window closes before deciding, so an edge just inside the window is already queued.
const uint32_t kCaptureSettleUs = static_cast<uint32_t>(BN_TIMING_CAPTURE_SETTLE_US);

// The receiver SRF04 takes no trigger sooner than this after the previous one (Devantech).
const uint32_t kTriggerIntervalUs = static_cast<uint32_t>(BN_TIMING_RECEIVER_TRIGGER_INTERVAL_US);

// The shortest time one ping's radio and sound take: TX allowance (send to TX_DS) + burst
// latency + capture window (max_range_mm at speed_mm_per_s, + margin) + capture settle + guard.
constexpr uint32_t ping_cycle_floor_us(uint32_t max_range_mm, uint32_t guard_us,
                                       uint32_t speed_mm_per_s) {
  return static_cast<uint32_t>(BN_TIMING_TX_ALLOWANCE_US) +
         static_cast<uint32_t>(BN_TIMING_BEACON_BURST_LATENCY_US) +
         travel_time_us(max_range_mm, speed_mm_per_s) +
         static_cast<uint32_t>(BN_TIMING_CAPTURE_MARGIN_US) + kCaptureSettleUs + guard_us;
}

// For the default schedule (spec range and guard) at the design temperature: the ping's floor,
// and the minimum cycle, which is never below the receiver's trigger interval. min_cycle_us()
// returns kMinCycleUs at any temperature at or above the design one. protocol/gen/derived.py
// makes the same numbers with the same arithmetic; they must agree, and the default slot must
// fit.
constexpr uint32_t kPingFloorUs =
    ping_cycle_floor_us(static_cast<uint32_t>(BN_RANGE_CAPTURE_MAX_MM),
                        static_cast<uint32_t>(BN_TIMING_GUARD_US), kDesignSpeedMmPerS);
constexpr uint32_t kMinCycleUs =
    kPingFloorUs > kTriggerIntervalUs ? kPingFloorUs : kTriggerIntervalUs;
static_assert(kPingFloorUs == BN_TIMING_PING_FLOOR_US,
              "C++ and protocol/gen/derived.py disagree on the ping floor");
static_assert(kMinCycleUs == BN_TIMING_MIN_CYCLE_US,
              "C++ and protocol/gen/derived.py disagree on the minimum cycle");
static_assert(BN_TIMING_DEFAULT_SLOT_US >= kMinCycleUs,
              "the spec's default slot is shorter than the minimum cycle");

class RobotScheduler {
 public:
  enum State : uint8_t {
    kStopped = 0,
    kWaitingForSlot = 1,  // guard / idle until the next ping is due
    kWaitingForTxDone = 2,
    kCapturing = 3,
  };

  RobotScheduler(Clock& clock, Radio& radio, UltrasonicReceiver& receiver, RangeSink& sink,
                 Watchdog& watchdog);

  // Takes effect from the next ping; resets the per-beacon gate history. Returns false (and
  // keeps the old schedule) if !schedule_config_valid(schedule).
  bool configure(const ScheduleConfig& schedule);
  const ScheduleConfig& schedule() const { return schedule_; }
  void set_calibration(const RangeCalibration& calibration);
  // Returns false (and keeps the old gates) if !range_gates_valid(gates).
  bool set_gates(const RangeGates& gates);

  // Temperature for c(T): a host override wins over the sensor, the sensor over 20 C.
  void set_measured_temperature_cC(int16_t temperature_cC);
  void clear_measured_temperature();
  void set_temperature_override_cC(int16_t temperature_cC);
  void clear_temperature_override();
  int16_t temperature_cC() const { return converter_.temperature_cC(); }

  // Applies a CONFIG that host_link's validate_config() accepted: schedule (slot_us, beacon_ids),
  // temperature override, then the action (1 start, 2 stop). Returns false if it did not apply.
  bool apply_config(const bn_config_t& config);

  // The first ping goes out on the next poll, or, after a stop() in the middle of a ping, once
  // that ping's burst has died out (window + guard).
  void start();
  void stop();  // finishes nothing: an open window is dropped without output
  bool running() const { return state_ != kStopped; }

  // One main-loop step; call it as often as possible. Kicks the watchdog while healthy.
  void poll();

  State state() const { return state_; }
  // True if nothing is timed in the next duration_us: stopped, or waiting for a slot with the
  // next ping at least that far off. The board does blocking work (the ~4 ms temperature read)
  // only then, so it never delays a ping or a capture.
  bool idle_for_us(uint32_t duration_us) const;
  // True if poll() has no deadline of its own in the next duration_us: the next ping, the
  // TX-done timeout, the window's close (+ capture settle). What else it waits for is announced
  // by an interrupt (the radio's IRQ edge for TX_DS and SYNC, an ECHO edge), so the board may
  // sleep until the next interrupt when its tick is sure to come within duration_us; every
  // deadline is then still met by polling, as without sleeping (robot main.cpp).
  bool no_deadline_within_us(uint32_t duration_us) const;
  const RobotSchedulerCounters& counters() const { return counters_; }
  // Shortest time per ping: ping_cycle_floor_us() for this schedule's range and guard at the
  // slower sound of the current and the design temperature (so the ranging rate does not follow
  // the temperature), but never below kTriggerIntervalUs. kMinCycleUs for the default schedule
  // at or above the design temperature.
  uint32_t min_cycle_us() const;
  // Effective time per ping: max(slot_us, min_cycle_us()).
  uint32_t cycle_us() const;

 private:
  void send_next_ping(uint32_t now_us);
  void finish_ping();
  void classify_arrivals();
  void drain_radio();
  void emit_timeout(uint32_t t_us, uint8_t reason);
  uint8_t temperature_flags() const;
  uint8_t filter_index(uint8_t beacon_id) const;
  uint32_t capture_window_us() const;

  Clock& clock_;
  Radio& radio_;
  UltrasonicReceiver& receiver_;
  RangeSink& sink_;
  Watchdog& watchdog_;
  ScheduleConfig schedule_;
  RangeGates gates_;
  RangeConverter converter_;
  RangeFilter filters_[kMaxScheduledBeacons];
  RobotSchedulerCounters counters_;
  uint32_t ping_started_us_;
  uint32_t tx_done_us_;
  uint32_t burst_at_us_;
  uint32_t window_close_us_;
  uint32_t next_ping_us_;
  uint32_t quiet_until_us_;  // after a stop() mid-ping: no PING before this
  uint32_t first_arrival_us_;
  uint32_t last_now_us_;
  uint16_t seq_;
  uint16_t clock_stall_polls_;
  int16_t measured_temperature_cC_;
  int16_t override_temperature_cC_;
  uint8_t tx_done_frac_q4_;
  uint8_t first_arrival_frac_q4_;
  uint8_t arrivals_in_window_;
  uint8_t schedule_index_;
  uint8_t current_beacon_id_;
  uint8_t consecutive_tx_failures_;
  State state_;
  bool have_measured_temperature_;
  bool have_override_temperature_;
  bool quiet_pending_;  // quiet_until_us_ is set
};

}  // namespace bn

#endif  // BN_ROBOT_SCHEDULER_H
