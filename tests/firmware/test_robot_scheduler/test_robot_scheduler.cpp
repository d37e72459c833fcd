// RobotScheduler against a simulated room: beacons that hear PINGs and fire bursts that arrive
// after the true time of flight at the simulated temperature, quantised to 0.5 us capture ticks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include "bn_fakes.h"
#include "bn_protocol.h"
#include "bn_robot_scheduler.h"
#include "bn_test_support.h"

namespace bn {
namespace {

// One default slot, and the SRF04's trigger interval (protocol/spec.yaml timing).
const uint32_t kSlotUs = static_cast<uint32_t>(BN_TIMING_DEFAULT_SLOT_US);
const uint32_t kTriggerIntervalUs = static_cast<uint32_t>(BN_TIMING_RECEIVER_TRIGGER_INTERVAL_US);

using test::reference_mm_per_us;

// A beacon's burst leaves at TX_DS + burst latency + TRIG pulse (the SRF04 fires on the falling
// edge), as the timing contract in protocol/README.md says.
const uint32_t kLatencyUs = static_cast<uint32_t>(BN_TIMING_BEACON_BURST_LATENCY_US) +
                            static_cast<uint32_t>(BN_TIMING_TRIGGER_PULSE_US);

class RecordingSink : public RangeSink {
 public:
  void emit_range(const bn_range_t& range) override { ranges.push_back(range); }
  void emit_range_timeout(const bn_range_timeout_t& timeout) override {
    timeouts.push_back(timeout);
  }
  std::vector<bn_range_t> ranges;
  std::vector<bn_range_timeout_t> timeouts;
};

struct SimulatedBeacon {
  double distance_mm = 2000.0;
  bool hears_pings = true;
  double burst_delay_us = 0.0;        // beyond the nominal latency (a broken beacon)
  std::vector<double> echo_extra_mm;  // reflections: extra path length
  bool sends_sync = true;
};

class RobotSchedulerTest : public ::testing::Test {
 protected:
  explicit RobotSchedulerTest(uint32_t start_us = 1000000)
      : clock(start_us),
        radio(clock),
        receiver(clock),
        scheduler(clock, radio, receiver, sink, watchdog) {
    radio.on_send = [this](const std::vector<uint8_t>& payload, uint32_t tx_done_us) {
      on_ping(payload, tx_done_us);
    };
  }

  // The room's answer to a PING: the addressed beacon fires after the fixed latency.
  void on_ping(const std::vector<uint8_t>& payload, uint32_t tx_done_us) {
    bn_ping_t ping;
    if (!bn_ping_unpack(payload.data(), payload.size(), &ping)) return;
    pings.push_back(ping);
    auto it = beacons.find(ping.beacon_id);
    if (it == beacons.end() || !it->second.hears_pings) return;
    const SimulatedBeacon& beacon = it->second;
    interrupt_us.push_back(tx_done_us);  // TX_DS: the radio's IRQ edge
    const double mm_per_us = reference_mm_per_us(room_temperature_C);
    schedule_edge(tx_done_us, kLatencyUs + beacon.burst_delay_us + beacon.distance_mm / mm_per_us);
    for (double extra_mm : beacon.echo_extra_mm) {
      schedule_edge(tx_done_us, kLatencyUs + beacon.burst_delay_us +
                                    (beacon.distance_mm + extra_mm) / mm_per_us);
    }
    if (beacon.sends_sync) {
      bn_sync_t sync{ping.beacon_id, ping.robot_id, ping.seq, 5000, 0x0100, 0};
      std::vector<uint8_t> sync_payload(BN_SYNC_PAYLOAD_LEN);
      bn_sync_pack(&sync, sync_payload.data(), sync_payload.size());
      radio.deliver(sync_payload, tx_done_us + kLatencyUs + 300);
      interrupt_us.push_back(tx_done_us + kLatencyUs + 300);
    }
  }

  // An edge delay_us after tx_done, on the 0.5 us capture grid.
  void schedule_edge(uint32_t tx_done_us, double delay_us) {
    const uint32_t offset_q4 = static_cast<uint32_t>(std::lround(delay_us * 2.0)) * 8u;
    receiver.schedule_arrival(tx_done_us + (offset_q4 >> 4), static_cast<uint8_t>(offset_q4 & 15u));
    interrupt_us.push_back(tx_done_us + (offset_q4 >> 4) + 1);  // the capture, just after
  }

  void run_for_us(uint32_t duration_us, uint32_t step_us = 20) {
    const uint32_t end_us = clock.peek_us() + duration_us;
    while (static_cast<int32_t>(clock.peek_us() - end_us) < 0) {
      scheduler.poll();
      clock.advance_us(step_us);
    }
  }

  // Polls until the scheduler has emitted `count` more outputs (ranges + timeouts), max 1 s.
  void run_until_outputs(size_t count) {
    const size_t target = sink.ranges.size() + sink.timeouts.size() + count;
    for (int i = 0; i < 50000 && sink.ranges.size() + sink.timeouts.size() < target; ++i) {
      scheduler.poll();
      clock.advance_us(20);
    }
  }

  void use_schedule(std::initializer_list<uint8_t> ids) {
    ScheduleConfig schedule = default_schedule_config();
    for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) schedule.beacon_ids[i] = 0;
    uint8_t i = 0;
    for (uint8_t id : ids) schedule.beacon_ids[i++] = id;
    ASSERT_TRUE(scheduler.configure(schedule));
  }

  // One capture tick of range plus the 1/16 mm output step, in sixteenths of a mm.
  double tolerance_mm_q4() const { return 0.5 * reference_mm_per_us(room_temperature_C) * 16 + 1; }

  test::FakeClock clock;
  test::FakeRadio radio;
  test::FakeUltrasonicReceiver receiver;
  RecordingSink sink;
  test::FakeWatchdog watchdog;
  RobotScheduler scheduler;
  std::map<uint8_t, SimulatedBeacon> beacons;
  std::vector<bn_ping_t> pings;
  std::vector<uint32_t> interrupt_us;  // when the room's radio IRQ and ECHO edges happen
  double room_temperature_C = 20.0;
};

TEST_F(RobotSchedulerTest, PingsTheConfiguredBeaconsRoundRobinInOrder) {
  for (uint8_t id : {uint8_t{3}, uint8_t{5}, uint8_t{9}}) beacons[id].distance_mm = 1000.0 * id;
  use_schedule({3, 5, 9});
  scheduler.start();
  run_for_us(6 * kSlotUs);
  ASSERT_GE(pings.size(), 6u);
  const uint8_t expected[] = {3, 5, 9, 3, 5, 9};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(pings[i].beacon_id, expected[i]) << i;
  EXPECT_EQ(pings[1].seq, pings[0].seq + 1);
}

TEST_F(RobotSchedulerTest, RangesMatchTheSimulatedDistancesWithinOneCaptureTick) {
  // Fixture: four beacons from 0.2 to 5 m.
  const double distances_mm[] = {200.0, 1234.5, 3000.0, 5000.0};
  for (uint8_t i = 0; i < 4; ++i)
    beacons[static_cast<uint8_t>(i + 1)].distance_mm = distances_mm[i];
  use_schedule({1, 2, 3, 4});
  scheduler.start();
  // Test
  run_for_us(8 * kSlotUs);
  // Assert
  ASSERT_GE(sink.ranges.size(), 8u);
  EXPECT_TRUE(sink.timeouts.empty());
  for (const bn_range_t& range : sink.ranges) {
    const double expected_mm = beacons[range.beacon_id].distance_mm;
    EXPECT_NEAR(range.range_mm_q4, expected_mm * 16, tolerance_mm_q4()) << int(range.beacon_id);
    EXPECT_NEAR(range.tof_us_q4, expected_mm / reference_mm_per_us(20.0) * 16, 8.0 + 1);
    EXPECT_EQ(range.temperature_cC, kDefaultTemperature_cC);
    EXPECT_EQ(range.flags, BN_RANGE_FLAGS_TEMPERATURE_DEFAULT);
  }
}

TEST_F(RobotSchedulerTest, RangeTimestampIsThePingsTxDone) {
  beacons[1].distance_mm = 1500;
  use_schedule({1});
  scheduler.start();
  run_for_us(kSlotUs);
  ASSERT_EQ(sink.ranges.size(), 1u);
  ASSERT_EQ(radio.sent.size(), 1u);
  EXPECT_EQ(sink.ranges[0].t_us, radio.sent[0].at_us + radio.tx_airtime_us);
  EXPECT_EQ(sink.ranges[0].seq, pings[0].seq);
}

TEST_F(RobotSchedulerTest, MeasuredTemperatureFromMinusTenToFortyGivesTheRightRange) {
  beacons[1].distance_mm = 4000;
  use_schedule({1});
  scheduler.start();
  for (int temperature_cC = -1000; temperature_cC <= 4000; temperature_cC += 1000) {
    // Fixture: the room and the sensor change between two pings.
    room_temperature_C = temperature_cC / 100.0;
    scheduler.set_measured_temperature_cC(static_cast<int16_t>(temperature_cC));
    sink.ranges.clear();
    // Test
    run_until_outputs(1);
    // Assert
    ASSERT_EQ(sink.ranges.size(), 1u) << temperature_cC;
    EXPECT_NEAR(sink.ranges[0].range_mm_q4, 4000 * 16, tolerance_mm_q4()) << temperature_cC;
    EXPECT_EQ(sink.ranges[0].temperature_cC, temperature_cC);
    EXPECT_EQ(sink.ranges[0].flags, BN_RANGE_FLAGS_TEMPERATURE_MEASURED);
  }
}

TEST_F(RobotSchedulerTest, RestartRightAfterAStopWaitsForTheBurstStillInTheAir) {
  // Fixture: stop while beacon 1's burst is on its way, restart at once; beacon 2 is farther, so
  // the stray burst would arrive first in beacon 2's window.
  beacons[1].distance_mm = 2000;
  beacons[2].distance_mm = 5000;
  use_schedule({1, 2});
  scheduler.start();
  run_for_us(3000);
  ASSERT_EQ(scheduler.state(), RobotScheduler::kCapturing);
  scheduler.stop();
  scheduler.start();
  // Test
  run_until_outputs(2);
  // Assert: beacon 1's stray burst did not become beacon 2's range.
  ASSERT_EQ(sink.ranges.size(), 2u);
  for (const bn_range_t& range : sink.ranges) {
    EXPECT_NEAR(range.range_mm_q4, beacons[range.beacon_id].distance_mm * 16, tolerance_mm_q4());
    EXPECT_EQ(range.flags & BN_RANGE_FLAGS_ECHO_IGNORED, 0);
  }
}

TEST_F(RobotSchedulerTest, EightBeaconsGiveAtLeastTwentyRangesPerSecond) {
  // Fixture: the default schedule (1..8) and slot, every beacon at 5.5 m (near the longest
  // window), at -10 C where sound is slowest.
  room_temperature_C = -10.0;
  scheduler.set_measured_temperature_cC(-1000);
  for (uint8_t id = 1; id <= 8; ++id) beacons[id].distance_mm = 5500;
  scheduler.start();
  // Test
  run_for_us(1000000);
  // Assert
  EXPECT_TRUE(sink.timeouts.empty());
  EXPECT_GE(sink.ranges.size(), 20u);
  // and as many as the cycle allows (50 ms: 20 pings in the second)
  EXPECT_NEAR(static_cast<double>(sink.ranges.size()), 1e6 / scheduler.cycle_us(), 1.0);
  RecordProperty("ranges_per_second_8_beacons_minus_10C", static_cast<int>(sink.ranges.size()));
}

TEST_F(RobotSchedulerTest, BeaconThatNeverAnswersTimesOutWhileTheOthersKeepRanging) {
  beacons[1].distance_mm = 1000;
  beacons[2].hears_pings = false;
  beacons[3].distance_mm = 2000;
  use_schedule({1, 2, 3});
  scheduler.start();
  run_for_us(12 * kSlotUs);
  ASSERT_GE(sink.timeouts.size(), 3u);
  for (const bn_range_timeout_t& timeout : sink.timeouts) {
    EXPECT_EQ(timeout.beacon_id, 2);
    EXPECT_EQ(timeout.reason, BN_TIMEOUT_REASON_NO_BURST);
  }
  EXPECT_GE(sink.ranges.size(), 6u);
  EXPECT_EQ(scheduler.counters().range_timeouts, sink.timeouts.size());
}

TEST_F(RobotSchedulerTest, PingsAreNeverCloserThanTheSrf04TriggerInterval) {
  // Fixture: beacon 1 is silent (the SRF04 then holds ECHO high ~36 ms and ignores triggers),
  // beacon 2 answers; a CONFIG-style short slot asks for pings every 5 ms.
  beacons[1].hears_pings = false;
  beacons[2].distance_mm = 2000;
  ScheduleConfig schedule = default_schedule_config();
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) schedule.beacon_ids[i] = 0;
  schedule.beacon_ids[0] = 1;
  schedule.beacon_ids[1] = 2;
  schedule.slot_us = 5000;
  ASSERT_TRUE(scheduler.configure(schedule));
  scheduler.start();
  // Test
  run_for_us(6 * kTriggerIntervalUs);
  // Assert: every trigger (one per ping) is 50 ms after the previous one, silent window or not.
  ASSERT_GE(radio.sent.size(), 5u);
  for (size_t i = 1; i < radio.sent.size(); ++i) {
    EXPECT_EQ(radio.sent[i].at_us - radio.sent[i - 1].at_us, kTriggerIntervalUs) << i;
  }
  EXPECT_EQ(scheduler.cycle_us(), kTriggerIntervalUs);
  ASSERT_GE(sink.ranges.size(), 1u);
  EXPECT_NEAR(sink.ranges[0].range_mm_q4, 2000 * 16, tolerance_mm_q4());
}

TEST_F(RobotSchedulerTest, EchoAfterTheDirectBurstIsIgnoredAndFlagged) {
  beacons[1].distance_mm = 1500;
  beacons[1].echo_extra_mm = {800.0, 2600.0};
  use_schedule({1});
  scheduler.start();
  run_for_us(kSlotUs);
  ASSERT_EQ(sink.ranges.size(), 1u);
  EXPECT_NEAR(sink.ranges[0].range_mm_q4, 1500 * 16, tolerance_mm_q4());
  EXPECT_NE(sink.ranges[0].flags & BN_RANGE_FLAGS_ECHO_IGNORED, 0);
  EXPECT_EQ(scheduler.counters().echoes, 2);
}

TEST_F(RobotSchedulerTest, LateBurstAfterTheWindowIsNotARangeAndDoesNotSpoilTheNextPing) {
  // Fixture: beacon 1 fires 15 ms late, so its burst lands after the window of a 6 m max range.
  beacons[1].distance_mm = 3000;
  beacons[1].burst_delay_us = 15000;
  beacons[2].distance_mm = 1000;
  use_schedule({1, 2});
  scheduler.start();
  // Test
  run_for_us(2 * kSlotUs);
  // Assert
  ASSERT_EQ(sink.timeouts.size(), 1u);
  EXPECT_EQ(sink.timeouts[0].beacon_id, 1);
  EXPECT_EQ(sink.timeouts[0].reason, BN_TIMEOUT_REASON_NO_BURST);
  ASSERT_EQ(sink.ranges.size(), 1u);
  EXPECT_EQ(sink.ranges[0].beacon_id, 2);
  EXPECT_NEAR(sink.ranges[0].range_mm_q4, 1000 * 16, tolerance_mm_q4());
  EXPECT_EQ(sink.ranges[0].flags & BN_RANGE_FLAGS_ECHO_IGNORED, 0);
  EXPECT_EQ(scheduler.counters().late_arrivals, 1);
}

TEST_F(RobotSchedulerTest, EdgeBeforeTheBurstCouldHaveFiredIsIgnored) {
  beacons[1].distance_mm = 2500;
  use_schedule({1});
  scheduler.start();
  run_for_us(100);  // the PING is out, TX_DS comes at +200 us
  ASSERT_EQ(radio.sent.size(), 1u);
  receiver.schedule_arrival(radio.sent[0].at_us + radio.tx_airtime_us + 400, 0);  // noise
  run_for_us(kSlotUs);
  ASSERT_EQ(sink.ranges.size(), 1u);
  EXPECT_NEAR(sink.ranges[0].range_mm_q4, 2500 * 16, tolerance_mm_q4());
  EXPECT_EQ(scheduler.counters().early_arrivals, 1);
}

TEST_F(RobotSchedulerTest, BurstFromCloserThanTheMinimumRangeIsATooNearTimeout) {
  beacons[1].distance_mm = 50;  // below the default 100 mm gate
  use_schedule({1});
  scheduler.start();
  run_for_us(kSlotUs);
  EXPECT_TRUE(sink.ranges.empty());
  ASSERT_EQ(sink.timeouts.size(), 1u);
  EXPECT_EQ(sink.timeouts[0].reason, BN_TIMEOUT_REASON_TOO_NEAR);
}

TEST_F(RobotSchedulerTest, BurstFromBeyondTheMaximumRangeGateIsATooFarTimeout) {
  RangeGates gates = default_range_gates();
  gates.max_range_mm = 4000;
  ASSERT_TRUE(scheduler.set_gates(gates));
  beacons[1].distance_mm = 4500;  // inside the 6 m capture window, beyond the gate
  use_schedule({1});
  scheduler.start();
  run_for_us(kSlotUs);
  ASSERT_EQ(sink.timeouts.size(), 1u);
  EXPECT_EQ(sink.timeouts[0].reason, BN_TIMEOUT_REASON_TOO_FAR);
}

TEST_F(RobotSchedulerTest, SuddenJumpIsAJitterGateTimeout) {
  beacons[1].distance_mm = 2000;
  use_schedule({1});
  scheduler.start();
  run_for_us(kSlotUs);
  ASSERT_EQ(sink.ranges.size(), 1u);
  beacons[1].distance_mm = 3000;  // 1 m in 30 ms: not a robot
  run_for_us(kSlotUs);
  ASSERT_EQ(sink.timeouts.size(), 1u);
  EXPECT_EQ(sink.timeouts[0].reason, BN_TIMEOUT_REASON_JITTER_GATE);
}

TEST_F(RobotSchedulerTest, RadioThatRefusesThePingGivesRadioTxFailed) {
  radio.refuse_sends = true;
  use_schedule({1});
  scheduler.start();
  run_for_us(kSlotUs);
  ASSERT_GE(sink.timeouts.size(), 1u);
  EXPECT_EQ(sink.timeouts[0].reason, BN_TIMEOUT_REASON_RADIO_TX_FAILED);
  EXPECT_EQ(scheduler.counters().radio_tx_failures, sink.timeouts.size());
}

TEST_F(RobotSchedulerTest, MissingTxDoneGivesRadioTxFailedAndPersistentFailureStopsTheWatchdog) {
  // Fixture: the radio takes payloads but never reports TX_DS.
  radio.tx_done_enabled = false;
  use_schedule({1});
  scheduler.start();
  // Test: the first failure.
  run_for_us(kTxDoneTimeoutUs + 1000);
  ASSERT_EQ(sink.timeouts.size(), 1u);
  EXPECT_EQ(sink.timeouts[0].reason, BN_TIMEOUT_REASON_RADIO_TX_FAILED);
  const int kicks_while_healthy = watchdog.kicks;
  EXPECT_GT(kicks_while_healthy, 0);
  // Test: many more in a row.
  run_for_us((kMaxConsecutiveTxFailures + 1) * kSlotUs);
  const int kicks = watchdog.kicks;
  run_for_us(kSlotUs);
  // Assert
  EXPECT_GE(sink.timeouts.size(), kMaxConsecutiveTxFailures);
  EXPECT_EQ(watchdog.kicks, kicks);
}

TEST_F(RobotSchedulerTest, HealthyLoopKicksTheWatchdogEveryPoll) {
  use_schedule({1});
  scheduler.start();
  run_for_us(10000, 10);
  EXPECT_EQ(watchdog.kicks, 1000);
}

class RobotSchedulerWrapTest : public RobotSchedulerTest {
 protected:
  // 40 ms before the 32-bit microsecond clock wraps.
  RobotSchedulerWrapTest() : RobotSchedulerTest(0xFFFFFFFFu - 40000u) {}
};

TEST_F(RobotSchedulerWrapTest, RangingIsUnaffectedByTheTimerWrapAroundAtTwoToTheThirtyTwo) {
  beacons[1].distance_mm = 4200;
  beacons[2].distance_mm = 800;
  use_schedule({1, 2});
  scheduler.start();
  run_for_us(8 * kSlotUs);
  EXPECT_TRUE(sink.timeouts.empty());
  ASSERT_GE(sink.ranges.size(), 7u);
  bool saw_wrap = false;
  for (size_t i = 0; i < sink.ranges.size(); ++i) {
    const bn_range_t& range = sink.ranges[i];
    EXPECT_NEAR(range.range_mm_q4, beacons[range.beacon_id].distance_mm * 16, tolerance_mm_q4());
    if (i > 0 && range.t_us < sink.ranges[i - 1].t_us) saw_wrap = true;
  }
  EXPECT_TRUE(saw_wrap);
}

TEST_F(RobotSchedulerTest, ConfigChangesTheScheduleSlotAndTemperatureOverride) {
  // Fixture
  beacons[4].distance_mm = 1000;
  beacons[6].distance_mm = 2000;
  bn_config_t config{};
  config.token = 1;
  config.action = 1;  // apply and start
  config.temperature_override_cC = 3000;
  config.slot_us = 60000;
  config.beacon_ids[0] = 4;
  config.beacon_ids[3] = 6;
  room_temperature_C = 30.0;
  // Test
  ASSERT_TRUE(scheduler.apply_config(config));
  run_for_us(4 * 60000 - 1000);
  // Assert
  ASSERT_EQ(pings.size(), 4u);
  EXPECT_EQ(pings[0].beacon_id, 4);
  EXPECT_EQ(pings[1].beacon_id, 6);
  EXPECT_EQ(pings[2].beacon_id, 4);
  EXPECT_EQ(scheduler.cycle_us(), 60000u);
  ASSERT_GE(sink.ranges.size(), 3u);
  EXPECT_EQ(sink.ranges[0].temperature_cC, 3000);
  EXPECT_EQ(sink.ranges[0].flags, BN_RANGE_FLAGS_TEMPERATURE_OVERRIDE);
  EXPECT_NEAR(sink.ranges[1].range_mm_q4, 2000 * 16, tolerance_mm_q4());
}

TEST_F(RobotSchedulerTest, ConfigStopEndsThePinging) {
  use_schedule({1});
  scheduler.start();
  run_for_us(kSlotUs);
  bn_config_t config{};
  config.action = 2;
  ASSERT_TRUE(scheduler.apply_config(config));
  const size_t pings_at_stop = pings.size();
  run_for_us(100000);
  EXPECT_EQ(pings.size(), pings_at_stop);
  EXPECT_FALSE(scheduler.running());
  EXPECT_FALSE(receiver.armed());
}

TEST_F(RobotSchedulerTest, ConfigWithAnEmptyScheduleIsRefusedAndTheOldOneKept) {
  use_schedule({2, 3});
  bn_config_t config{};
  config.action = 0;
  config.temperature_override_cC = 1000;
  EXPECT_FALSE(scheduler.apply_config(config));
  EXPECT_EQ(scheduler.schedule().beacon_ids[0], 2);
  EXPECT_EQ(scheduler.schedule().beacon_ids[1], 3);
  EXPECT_EQ(scheduler.temperature_cC(), kDefaultTemperature_cC);  // override not applied either
}

TEST_F(RobotSchedulerTest, SlotShorterThanWindowPlusGuardIsStretched) {
  ScheduleConfig schedule = default_schedule_config();
  schedule.slot_us = static_cast<uint16_t>(BN_TIMING_SLOT_MIN_US);
  ASSERT_TRUE(scheduler.configure(schedule));
  EXPECT_EQ(scheduler.cycle_us(), scheduler.min_cycle_us());
  EXPECT_EQ(scheduler.cycle_us(), kMinCycleUs);
}

TEST_F(RobotSchedulerTest, ALongGuardMakesThePingFloorTheCycle) {
  // Fixture: a long guard, so one ping's radio and sound outlast the receiver's trigger interval.
  ScheduleConfig schedule = default_schedule_config();
  schedule.slot_us = static_cast<uint16_t>(BN_TIMING_SLOT_MIN_US);
  schedule.guard_us = 40000;
  // Test
  ASSERT_TRUE(scheduler.configure(schedule));
  // Assert: TX allowance + latency + window (6 m at the design temperature + margin) + settle +
  // guard, whatever the measured temperature (the fixture's is 20 C).
  const double window_us = static_cast<double>(BN_RANGE_CAPTURE_MAX_MM) /
                           reference_mm_per_us(BN_SOUND_DESIGN_TEMPERATURE_cC / 100.0);
  EXPECT_GT(scheduler.min_cycle_us(), kTriggerIntervalUs);
  EXPECT_EQ(scheduler.cycle_us(), scheduler.min_cycle_us());
  EXPECT_NEAR(scheduler.min_cycle_us(), 500 + 800 + window_us + 1000 + 100 + 40000, 80);
}

TEST_F(RobotSchedulerTest, MinimumCycleIsTheSpecsDerivedOneAtAnyTemperatureAboveTheDesignOne) {
  // The spec's parts, with the capture window for the longest range at the design temperature
  // in double precision (the board rounds c down to whole mm/ms, so it is up to 0.4 % longer).
  const double window_us = static_cast<double>(BN_RANGE_CAPTURE_MAX_MM) /
                           reference_mm_per_us(BN_SOUND_DESIGN_TEMPERATURE_cC / 100.0);
  const double parts_us = static_cast<double>(
      BN_TIMING_TX_ALLOWANCE_US + BN_TIMING_BEACON_BURST_LATENCY_US + BN_TIMING_CAPTURE_MARGIN_US +
      BN_TIMING_CAPTURE_SETTLE_US + BN_TIMING_GUARD_US);
  for (int temperature_cC = static_cast<int>(BN_SOUND_DESIGN_TEMPERATURE_cC);
       temperature_cC <= static_cast<int>(BN_SOUND_TEMPERATURE_MAX_cC); temperature_cC += 500) {
    scheduler.set_measured_temperature_cC(static_cast<int16_t>(temperature_cC));
    EXPECT_EQ(scheduler.min_cycle_us(), kMinCycleUs) << temperature_cC;
  }
  // what protocol/gen/derived.py generated
  EXPECT_EQ(kPingFloorUs, BN_TIMING_PING_FLOOR_US);
  EXPECT_EQ(kMinCycleUs, BN_TIMING_MIN_CYCLE_US);
  EXPECT_GE(kPingFloorUs, parts_us + window_us);
  EXPECT_LT(kPingFloorUs, parts_us + window_us * 1.004);
  EXPECT_EQ(kMinCycleUs, std::max(kPingFloorUs, kTriggerIntervalUs));
  EXPECT_GE(BN_TIMING_DEFAULT_SLOT_US, kMinCycleUs);
}

TEST_F(RobotSchedulerTest, MinimumCycleStretchesBelowTheDesignTemperature) {
  // Fixture: a guard long enough that the ping's floor, not the trigger interval, sets the cycle.
  ScheduleConfig schedule = default_schedule_config();
  schedule.guard_us = 40000;
  ASSERT_TRUE(scheduler.configure(schedule));
  scheduler.set_measured_temperature_cC(static_cast<int16_t>(BN_SOUND_DESIGN_TEMPERATURE_cC));
  const uint32_t at_design_us = scheduler.min_cycle_us();
  // Test
  scheduler.set_measured_temperature_cC(static_cast<int16_t>(BN_SOUND_TEMPERATURE_MIN_cC));
  // Assert
  EXPECT_GT(scheduler.min_cycle_us(), at_design_us);
}

TEST_F(RobotSchedulerTest, StopDuringACaptureDropsItWithoutOutput) {
  beacons[1].distance_mm = 5000;
  use_schedule({1});
  scheduler.start();
  run_for_us(5000);
  ASSERT_EQ(scheduler.state(), RobotScheduler::kCapturing);
  scheduler.stop();
  run_for_us(50000);
  EXPECT_TRUE(sink.ranges.empty());
  EXPECT_TRUE(sink.timeouts.empty());
}

TEST_F(RobotSchedulerTest, SyncRepliesForTheCurrentPingAreCounted) {
  beacons[1].distance_mm = 3000;
  beacons[2].distance_mm = 3000;
  beacons[2].sends_sync = false;
  use_schedule({1, 2});
  scheduler.start();
  run_for_us(4 * kSlotUs);
  EXPECT_EQ(scheduler.counters().syncs, 2);
}

TEST_F(RobotSchedulerTest, IdleForSaysWhenBlockingWorkWouldDelayNoPing) {
  // Fixture: one beacon at 1 m, so a ping's capture ends well before the next slot.
  beacons[1].distance_mm = 1000;
  use_schedule({1});
  EXPECT_TRUE(scheduler.idle_for_us(1000000));  // stopped: nothing is timed
  scheduler.start();
  run_for_us(1000);
  // Assert: not while a ping is in flight or capturing.
  ASSERT_NE(scheduler.state(), RobotScheduler::kWaitingForSlot);
  EXPECT_FALSE(scheduler.idle_for_us(1));
  // After the window closed: idle for a while, but never up to or past the next ping.
  run_for_us(30000);
  ASSERT_EQ(scheduler.state(), RobotScheduler::kWaitingForSlot);
  const uint32_t until_next_ping_us = kSlotUs - 31000;
  EXPECT_TRUE(scheduler.idle_for_us(until_next_ping_us - 100));
  EXPECT_FALSE(scheduler.idle_for_us(until_next_ping_us));
  EXPECT_FALSE(scheduler.idle_for_us(kSlotUs));
}

TEST_F(RobotSchedulerTest, NoDeadlineWithinNamesTheNextPingTheTxTimeoutAndTheWindowClose) {
  // Fixture: one beacon at 1 m.
  beacons[1].distance_mm = 1000;
  use_schedule({1});
  EXPECT_TRUE(scheduler.no_deadline_within_us(1000000));  // stopped: nothing is timed
  scheduler.start();
  EXPECT_FALSE(scheduler.no_deadline_within_us(1));  // the first ping is due now
  scheduler.poll();
  ASSERT_EQ(scheduler.state(), RobotScheduler::kWaitingForTxDone);
  // TX_DS comes with an interrupt; only the TX-done timeout is the scheduler's own deadline.
  EXPECT_TRUE(scheduler.no_deadline_within_us(kTxDoneTimeoutUs - 1));
  EXPECT_FALSE(scheduler.no_deadline_within_us(kTxDoneTimeoutUs));
  run_for_us(radio.tx_airtime_us + 20);
  ASSERT_EQ(scheduler.state(), RobotScheduler::kCapturing);
  // The shortest horizon that reaches a deadline is when the capture ends, to the poll step.
  uint32_t horizon_us = 1;
  while (scheduler.no_deadline_within_us(horizon_us)) ++horizon_us;
  const uint32_t window_ends_us = clock.peek_us() + horizon_us;
  while (scheduler.state() == RobotScheduler::kCapturing) {
    scheduler.poll();
    clock.advance_us(1);
  }
  EXPECT_EQ(clock.peek_us() - 1, window_ends_us);
  ASSERT_EQ(sink.ranges.size(), 1u);
  // Waiting for the slot: the deadline is the next ping, one slot after the first.
  ASSERT_EQ(scheduler.state(), RobotScheduler::kWaitingForSlot);
  const uint32_t next_ping_us = radio.sent[0].at_us + kSlotUs;
  EXPECT_TRUE(scheduler.no_deadline_within_us(next_ping_us - clock.peek_us() - 1));
  EXPECT_FALSE(scheduler.no_deadline_within_us(next_ping_us - clock.peek_us()));
}

TEST_F(RobotSchedulerTest, SleepingToTheNextTickWhenNoDeadlineIsNearChangesNoPingOrRange) {
  // Fixture: the robot board's loop (robot main.cpp): poll, then sleep until the next
  // interrupt if nothing is timed within one 1024 us tick and a margin, else poll again.
  const uint32_t kTickUs = 1024;
  const uint32_t kHorizonUs = 1100;
  const double distances_mm[] = {300.0, 2500.0, 5000.0};
  for (uint8_t i = 0; i < 3; ++i) {
    beacons[static_cast<uint8_t>(i + 1)].distance_mm = distances_mm[i];
    beacons[static_cast<uint8_t>(i + 1)].echo_extra_mm = {400.0};
  }
  use_schedule({1, 2, 3});
  scheduler.start();
  // Test
  const uint32_t start_us = clock.peek_us();
  const uint32_t end_us = start_us + 9 * kSlotUs;
  uint32_t slept_us = 0;
  while (static_cast<int32_t>(clock.peek_us() - end_us) < 0) {
    scheduler.poll();
    const uint32_t now_us = clock.peek_us();
    if (!scheduler.no_deadline_within_us(kHorizonUs)) {
      clock.advance_us(20);
      continue;
    }
    uint32_t wake_us = now_us - now_us % kTickUs + kTickUs;  // Timer 0's next overflow
    for (uint32_t at_us : interrupt_us) {
      if (static_cast<int32_t>(at_us - now_us) > 0 && static_cast<int32_t>(at_us - wake_us) < 0) {
        wake_us = at_us;
      }
    }
    slept_us += wake_us - now_us;
    clock.set_us(wake_us);
  }
  // Assert: every slot pinged on time (to the 20 us poll step), every range right, and most
  // of the time asleep.
  ASSERT_EQ(radio.sent.size(), 9u);
  for (size_t i = 1; i < radio.sent.size(); ++i) {
    const uint32_t spacing_us = radio.sent[i].at_us - radio.sent[i - 1].at_us;
    EXPECT_GE(spacing_us, kSlotUs) << i;
    EXPECT_LT(spacing_us, kSlotUs + 20) << i;
  }
  EXPECT_TRUE(sink.timeouts.empty());
  ASSERT_EQ(sink.ranges.size(), 9u);
  for (const bn_range_t& range : sink.ranges) {
    EXPECT_NEAR(range.range_mm_q4, beacons[range.beacon_id].distance_mm * 16, tolerance_mm_q4())
        << int(range.beacon_id);
  }
  EXPECT_EQ(scheduler.counters().echoes, 9u);
  EXPECT_EQ(scheduler.counters().syncs, 9u);
  EXPECT_GT(slept_us, (end_us - start_us) / 2);
}

}  // namespace
}  // namespace bn
