#include "bn_robot_scheduler.h"

namespace bn {
namespace {

const uint8_t kAllBeacons = 255;
const int16_t kNoOverride = -32768;
const uint16_t kClockStallPolls = 10000u;
// The protocol's timing macros are unsigned long (64-bit on the test host).
const uint32_t kBurstLatencyUs = static_cast<uint32_t>(BN_TIMING_BEACON_BURST_LATENCY_US);
// The SRF04 starts its burst on the falling edge of TRIG (protocol/README.md timing contract).
const uint32_t kTriggerPulseUs = static_cast<uint32_t>(BN_TIMING_TRIGGER_PULSE_US);
const uint32_t kCaptureMarginUs = static_cast<uint32_t>(BN_TIMING_CAPTURE_MARGIN_US);
const uint32_t kDefaultSlotUs = static_cast<uint32_t>(BN_TIMING_DEFAULT_SLOT_US);

void bump(uint16_t* counter) {
  if (*counter != 0xFFFFu) ++*counter;
}

bool time_reached(uint32_t now_us, uint32_t at_us) {
  return static_cast<int32_t>(now_us - at_us) >= 0;
}

}  // namespace

ScheduleConfig default_schedule_config() {
  ScheduleConfig schedule;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) {
    schedule.beacon_ids[i] = static_cast<uint8_t>(i + 1u);
  }
  schedule.slot_us = static_cast<uint16_t>(BN_TIMING_DEFAULT_SLOT_US);
  schedule.max_range_mm = static_cast<uint16_t>(BN_RANGE_CAPTURE_MAX_MM);
  schedule.guard_us = static_cast<uint16_t>(BN_TIMING_GUARD_US);
  schedule.robot_id = 1;
  return schedule;
}

uint8_t scheduled_beacon_count(const ScheduleConfig& schedule) {
  uint8_t count = 0;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) {
    if (schedule.beacon_ids[i] != 0) ++count;
  }
  return count;
}

bool schedule_config_valid(const ScheduleConfig& schedule) {
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) {
    // 255 addresses every beacon at once: their bursts would collide.
    if (schedule.beacon_ids[i] == kAllBeacons) return false;
  }
  if (scheduled_beacon_count(schedule) == 0) return false;
  if (schedule.slot_us != 0 && schedule.slot_us < BN_TIMING_SLOT_MIN_US) return false;
  if (schedule.max_range_mm < 500u || schedule.max_range_mm > 15000u) return false;
  return true;
}

RobotScheduler::RobotScheduler(Clock& clock, Radio& radio, UltrasonicReceiver& receiver,
                               RangeSink& sink, Watchdog& watchdog)
    : clock_(clock),
      radio_(radio),
      receiver_(receiver),
      sink_(sink),
      watchdog_(watchdog),
      schedule_(default_schedule_config()),
      gates_(default_range_gates()),
      converter_(),
      counters_(),
      ping_started_us_(0),
      tx_done_us_(0),
      burst_at_us_(0),
      window_close_us_(0),
      next_ping_us_(0),
      quiet_until_us_(0),
      first_arrival_us_(0),
      last_now_us_(0),
      seq_(0),
      clock_stall_polls_(0),
      measured_temperature_cC_(kDefaultTemperature_cC),
      override_temperature_cC_(kDefaultTemperature_cC),
      tx_done_frac_q4_(0),
      first_arrival_frac_q4_(0),
      arrivals_in_window_(0),
      schedule_index_(0),
      current_beacon_id_(0),
      consecutive_tx_failures_(0),
      state_(kStopped),
      have_measured_temperature_(false),
      have_override_temperature_(false),
      quiet_pending_(false) {
  converter_.set_temperature_cC(kDefaultTemperature_cC);
}

bool RobotScheduler::configure(const ScheduleConfig& schedule) {
  if (!schedule_config_valid(schedule)) return false;
  schedule_ = schedule;
  schedule_index_ = 0;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) filters_[i].reset();
  return true;
}

void RobotScheduler::set_calibration(const RangeCalibration& calibration) {
  converter_.set_calibration(calibration);
}

bool RobotScheduler::set_gates(const RangeGates& gates) {
  if (!range_gates_valid(gates)) return false;
  gates_ = gates;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) filters_[i].reset();
  return true;
}

void RobotScheduler::set_measured_temperature_cC(int16_t temperature_cC) {
  measured_temperature_cC_ = temperature_cC;
  have_measured_temperature_ = true;
  if (!have_override_temperature_) converter_.set_temperature_cC(temperature_cC);
}

void RobotScheduler::clear_measured_temperature() {
  have_measured_temperature_ = false;
  if (!have_override_temperature_) converter_.set_temperature_cC(kDefaultTemperature_cC);
}

void RobotScheduler::set_temperature_override_cC(int16_t temperature_cC) {
  override_temperature_cC_ = temperature_cC;
  have_override_temperature_ = true;
  converter_.set_temperature_cC(temperature_cC);
}

void RobotScheduler::clear_temperature_override() {
  have_override_temperature_ = false;
  converter_.set_temperature_cC(have_measured_temperature_ ? measured_temperature_cC_
                                                           : kDefaultTemperature_cC);
}

uint8_t RobotScheduler::temperature_flags() const {
  if (have_override_temperature_) return BN_RANGE_FLAGS_TEMPERATURE_OVERRIDE;
  if (have_measured_temperature_) return BN_RANGE_FLAGS_TEMPERATURE_MEASURED;
  return BN_RANGE_FLAGS_TEMPERATURE_DEFAULT;
}

bool RobotScheduler::apply_config(const bn_config_t& config) {
  if (config.action == 2) {
    stop();
    return true;
  }
  if (config.action == 3) return true;  // STATUS request: nothing to apply
  if (config.action > 3) return false;
  ScheduleConfig schedule = schedule_;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) schedule.beacon_ids[i] = config.beacon_ids[i];
  schedule.slot_us = config.slot_us == 0 ? static_cast<uint16_t>(kDefaultSlotUs) : config.slot_us;
  if (config.temperature_override_cC != kNoOverride &&
      (config.temperature_override_cC < kRangingMinTemperature_cC ||
       config.temperature_override_cC > kRangingMaxTemperature_cC)) {
    return false;
  }
  if (!configure(schedule)) return false;
  if (config.temperature_override_cC == kNoOverride) {
    clear_temperature_override();
  } else {
    set_temperature_override_cC(config.temperature_override_cC);
  }
  if (config.action == 1 && state_ == kStopped) start();
  return true;
}

void RobotScheduler::start() {
  if (state_ != kStopped) return;
  const uint32_t now_us = clock_.now_us();
  // A burst from a ping that stop() cut short may still be in the air: let it die out first.
  next_ping_us_ =
      quiet_pending_ && !time_reached(now_us, quiet_until_us_) ? quiet_until_us_ : now_us;
  quiet_pending_ = false;
  state_ = kWaitingForSlot;
}

void RobotScheduler::stop() {
  if (state_ == kWaitingForTxDone) {
    quiet_until_us_ = ping_started_us_ + kTxDoneTimeoutUs + kBurstLatencyUs + capture_window_us() +
                      schedule_.guard_us;
  } else if (state_ == kCapturing) {
    quiet_until_us_ = window_close_us_ + schedule_.guard_us;
  }
  quiet_pending_ = state_ == kWaitingForTxDone || state_ == kCapturing;
  receiver_.disarm();
  state_ = kStopped;
}

bool RobotScheduler::idle_for_us(uint32_t duration_us) const {
  if (state_ == kStopped) return true;
  if (state_ != kWaitingForSlot) return false;
  // Strictly before the next ping is due: time_reached() would be true at the due time itself.
  return !time_reached(clock_.now_us() + duration_us, next_ping_us_);
}

bool RobotScheduler::no_deadline_within_us(uint32_t duration_us) const {
  uint32_t deadline_us = 0;
  switch (state_) {
    case kStopped:
      return true;
    case kWaitingForSlot:
      deadline_us = next_ping_us_;
      break;
    case kWaitingForTxDone:
      deadline_us = ping_started_us_ + kTxDoneTimeoutUs;
      break;
    case kCapturing:
      deadline_us = window_close_us_ + kCaptureSettleUs;
      break;
  }
  return !time_reached(clock_.now_us() + duration_us, deadline_us);
}

uint32_t RobotScheduler::capture_window_us() const {
  return travel_time_us(schedule_.max_range_mm, converter_.speed_mm_per_s()) + kCaptureMarginUs;
}

uint32_t RobotScheduler::min_cycle_us() const {
  const uint32_t speed_mm_per_s = converter_.speed_mm_per_s() < kDesignSpeedMmPerS
                                      ? converter_.speed_mm_per_s()
                                      : kDesignSpeedMmPerS;
  const uint32_t floor_us =
      ping_cycle_floor_us(schedule_.max_range_mm, schedule_.guard_us, speed_mm_per_s);
  return floor_us > kTriggerIntervalUs ? floor_us : kTriggerIntervalUs;
}

uint32_t RobotScheduler::cycle_us() const {
  const uint32_t slot_us = schedule_.slot_us == 0 ? kDefaultSlotUs : schedule_.slot_us;
  const uint32_t minimum_us = min_cycle_us();
  return slot_us > minimum_us ? slot_us : minimum_us;
}

uint8_t RobotScheduler::filter_index(uint8_t beacon_id) const {
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) {
    if (schedule_.beacon_ids[i] == beacon_id) return i;
  }
  return 0;
}

void RobotScheduler::poll() {
  const uint32_t now_us = clock_.now_us();
  if (now_us == last_now_us_) {
    if (clock_stall_polls_ < kClockStallPolls) ++clock_stall_polls_;
  } else {
    clock_stall_polls_ = 0;
  }
  last_now_us_ = now_us;

  switch (state_) {
    case kStopped:
      drain_radio();
      break;
    case kWaitingForSlot:
      drain_radio();
      classify_arrivals();
      if (time_reached(now_us, next_ping_us_)) send_next_ping(now_us);
      break;
    case kWaitingForTxDone: {
      uint32_t tx_done_us = 0;
      uint8_t frac_q4 = 0;
      if (radio_.last_tx_done(&tx_done_us, &frac_q4)) {
        consecutive_tx_failures_ = 0;
        tx_done_us_ = tx_done_us;
        tx_done_frac_q4_ = frac_q4;
        burst_at_us_ = tx_done_us + kBurstLatencyUs;
        window_close_us_ = burst_at_us_ + capture_window_us();
        state_ = kCapturing;
        classify_arrivals();
      } else if (time_reached(now_us, ping_started_us_ + kTxDoneTimeoutUs)) {
        bump(&counters_.radio_tx_failures);
        if (consecutive_tx_failures_ < 0xFFu) ++consecutive_tx_failures_;
        emit_timeout(ping_started_us_, BN_TIMEOUT_REASON_RADIO_TX_FAILED);
        ++seq_;
        state_ = kWaitingForSlot;
      }
      break;
    }
    case kCapturing:
      drain_radio();
      classify_arrivals();
      if (time_reached(now_us, window_close_us_ + kCaptureSettleUs)) {
        classify_arrivals();
        finish_ping();
      }
      break;
  }
  const bool healthy =
      consecutive_tx_failures_ < kMaxConsecutiveTxFailures && clock_stall_polls_ < kClockStallPolls;
  if (healthy) watchdog_.kick();
}

void RobotScheduler::send_next_ping(uint32_t now_us) {
  uint8_t beacon_id = 0;
  for (uint8_t tries = 0; tries < kMaxScheduledBeacons && beacon_id == 0; ++tries) {
    beacon_id = schedule_.beacon_ids[schedule_index_];
    schedule_index_ = static_cast<uint8_t>((schedule_index_ + 1u) % kMaxScheduledBeacons);
  }
  ping_started_us_ = now_us;
  next_ping_us_ = now_us + cycle_us();
  if (beacon_id == 0) return;  // unreachable: configure() refuses an empty schedule
  current_beacon_id_ = beacon_id;
  arrivals_in_window_ = 0;
  // Anything still queued belongs to the previous ping's guard time.
  classify_arrivals();
  receiver_.arm();

  bn_ping_t ping;
  ping.beacon_id = beacon_id;
  ping.robot_id = schedule_.robot_id;
  ping.seq = seq_;
  uint8_t payload[BN_PING_PAYLOAD_LEN];
  const size_t len = bn_ping_pack(&ping, payload, sizeof payload);
  bump(&counters_.pings_sent);
  if (len == 0 || !radio_.send_no_ack(payload, static_cast<uint8_t>(len))) {
    bump(&counters_.radio_tx_failures);
    if (consecutive_tx_failures_ < 0xFFu) ++consecutive_tx_failures_;
    emit_timeout(now_us, BN_TIMEOUT_REASON_RADIO_TX_FAILED);
    ++seq_;
    return;  // stays in kWaitingForSlot; the next slot tries the next beacon
  }
  state_ = kWaitingForTxDone;
}

void RobotScheduler::classify_arrivals() {
  uint32_t arrival_us = 0;
  uint8_t frac_q4 = 0;
  while (receiver_.take_arrival(&arrival_us, &frac_q4)) {
    if (state_ != kCapturing) {
      // Before TX_DS no burst can have been fired for this ping; after the window it is late.
      if (state_ == kWaitingForTxDone) {
        bump(&counters_.early_arrivals);
      } else {
        bump(&counters_.late_arrivals);
      }
      continue;
    }
    if (!time_reached(arrival_us, burst_at_us_)) {
      bump(&counters_.early_arrivals);
    } else if (static_cast<int32_t>(arrival_us - window_close_us_) > 0) {
      bump(&counters_.late_arrivals);
    } else if (arrivals_in_window_ == 0) {
      first_arrival_us_ = arrival_us;
      first_arrival_frac_q4_ = frac_q4;
      arrivals_in_window_ = 1;
    } else {
      // The first edge is the direct path; later ones are reflections of the same burst.
      if (arrivals_in_window_ < 0xFFu) ++arrivals_in_window_;
      bump(&counters_.echoes);
    }
  }
}

void RobotScheduler::drain_radio() {
  uint8_t payload[BN_RADIO_MAX_PAYLOAD];
  uint8_t len = 0;
  uint32_t rx_irq_us = 0;
  while (radio_.receive(payload, sizeof payload, &len, &rx_irq_us)) {
    bn_sync_t sync;
    if (state_ == kCapturing && bn_sync_unpack(payload, len, &sync) &&
        sync.beacon_id == current_beacon_id_ && sync.robot_id == schedule_.robot_id &&
        sync.seq == seq_) {
      bump(&counters_.syncs);
    }
  }
}

void RobotScheduler::emit_timeout(uint32_t t_us, uint8_t reason) {
  bump(&counters_.range_timeouts);
  bn_range_timeout_t timeout;
  timeout.t_us = t_us;
  timeout.beacon_id = current_beacon_id_;
  timeout.seq = seq_;
  timeout.reason = reason;
  sink_.emit_range_timeout(timeout);
}

void RobotScheduler::finish_ping() {
  const uint32_t after_guard_us = window_close_us_ + kCaptureSettleUs + schedule_.guard_us;
  if (static_cast<int32_t>(after_guard_us - next_ping_us_) > 0) next_ping_us_ = after_guard_us;
  state_ = kWaitingForSlot;

  if (arrivals_in_window_ == 0) {
    emit_timeout(tx_done_us_, BN_TIMEOUT_REASON_NO_BURST);
    ++seq_;
    return;
  }
  const int32_t raw_tof_us_q4 = static_cast<int32_t>(first_arrival_us_ - tx_done_us_) * 16 +
                                static_cast<int32_t>(first_arrival_frac_q4_) -
                                static_cast<int32_t>(tx_done_frac_q4_) -
                                static_cast<int32_t>((kBurstLatencyUs + kTriggerPulseUs) * 16u);
  const RangeResult result = filters_[filter_index(current_beacon_id_)].filter(
      converter_.corrected_tof_us_q4(raw_tof_us_q4), converter_.range_mm_q4(raw_tof_us_q4),
      first_arrival_us_, gates_);
  if ((result.flags & kRangeRejectMask) != 0) {
    uint8_t reason = BN_TIMEOUT_REASON_JITTER_GATE;
    if ((result.flags & kRangeFlagTooShort) != 0) reason = BN_TIMEOUT_REASON_TOO_NEAR;
    if ((result.flags & kRangeFlagTooLong) != 0) reason = BN_TIMEOUT_REASON_TOO_FAR;
    emit_timeout(tx_done_us_, reason);
    ++seq_;
    return;
  }
  bn_range_t range;
  range.t_us = tx_done_us_;
  range.beacon_id = current_beacon_id_;
  range.seq = seq_;
  range.tof_us_q4 = static_cast<uint32_t>(result.tof_us_q4);
  range.range_mm_q4 = static_cast<uint32_t>(result.range_mm_q4);
  range.temperature_cC = converter_.temperature_cC();
  uint8_t flags = temperature_flags();
  if (arrivals_in_window_ > 1) flags |= BN_RANGE_FLAGS_ECHO_IGNORED;
  if ((result.flags & kRangeFlagMedian) != 0) flags |= BN_RANGE_FLAGS_MEDIAN_FILTERED;
  if ((result.flags & kRangeFlagReacquired) != 0) flags |= BN_RANGE_FLAGS_JITTER_SUSPECT;
  range.flags = flags;
  bump(&counters_.ranges);
  sink_.emit_range(range);
  ++seq_;
}

}  // namespace bn
