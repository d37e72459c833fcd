// HostLink: frames out (serial and CAN), CONFIG / BEACON_CONFIG in, validation and ACKs.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "bn_can.h"
#include "bn_fakes.h"
#include "bn_host_link.h"
#include "bn_protocol.h"
#include "bn_test_support.h"

namespace bn {
namespace {

using test::decode_payloads;
using test::frame;

std::vector<uint8_t> config_frame(const bn_config_t& config) {
  uint8_t payload[BN_CONFIG_PAYLOAD_LEN];
  const size_t len = bn_config_pack(&config, payload, sizeof payload);
  return frame(payload, len);
}

std::vector<uint8_t> beacon_config_frame(const bn_beacon_config_t& config) {
  uint8_t payload[BN_BEACON_CONFIG_PAYLOAD_LEN];
  const size_t len = bn_beacon_config_pack(&config, payload, sizeof payload);
  return frame(payload, len);
}

std::vector<uint8_t> calibration_frame(const bn_calibration_t& calibration) {
  uint8_t payload[BN_CALIBRATION_PAYLOAD_LEN];
  const size_t len = bn_calibration_pack(&calibration, payload, sizeof payload);
  return frame(payload, len);
}

bn_calibration_t valid_calibration() {
  bn_calibration_t calibration{};
  calibration.token = 0x4321;
  calibration.offset_us_q4 = -37 * 16;
  calibration.scale_q16 = 65536 + 300;
  calibration.min_range_mm = 100;
  calibration.max_range_mm = 6000;
  calibration.max_jitter_mm = 150;
  calibration.max_speed_mm_per_s = 2000;
  calibration.median_window = 3;
  calibration.bandgap_mV = 1087;
  return calibration;
}

bn_config_t valid_config() {
  bn_config_t config{};
  config.token = 0x1234;
  config.action = 0;
  config.temperature_override_cC = -32768;
  config.slot_us = 35000;
  config.beacon_ids[0] = 2;
  config.beacon_ids[1] = 4;
  return config;
}

bn_range_t sample_range() {
  bn_range_t range{};
  range.t_us = 0xFFFFFFF0u;
  range.beacon_id = 3;
  range.seq = 7;
  range.tof_us_q4 = 2915 * 16 + 8;
  range.range_mm_q4 = 1000 * 16 + 4;
  range.temperature_cC = 2150;
  range.flags = BN_RANGE_FLAGS_TEMPERATURE_MEASURED;
  return range;
}

class HostLinkTest : public ::testing::Test {
 protected:
  HostLinkTest() : link(serial, nullptr, BN_CAN_DEFAULT_BASE_ID) {}

  std::vector<std::vector<uint8_t>> sent() const { return decode_payloads(serial.written); }

  // The single ACK the link wrote.
  bn_ack_t only_ack() const {
    const auto payloads = sent();
    bn_ack_t ack{};
    EXPECT_EQ(payloads.size(), 1u);
    if (payloads.size() == 1) {
      EXPECT_TRUE(bn_ack_unpack(payloads[0].data(), payloads[0].size(), &ack));
    }
    return ack;
  }

  test::FakeByteLink serial;
  HostLink link;
};

TEST_F(HostLinkTest, RangeGoesOutAsOneFrameThatDecodesToTheSameFields) {
  const bn_range_t range = sample_range();
  ASSERT_TRUE(link.send_range(range));
  const auto payloads = sent();
  ASSERT_EQ(payloads.size(), 1u);
  bn_range_t decoded{};
  ASSERT_TRUE(bn_range_unpack(payloads[0].data(), payloads[0].size(), &decoded));
  EXPECT_EQ(decoded.t_us, range.t_us);
  EXPECT_EQ(decoded.beacon_id, range.beacon_id);
  EXPECT_EQ(decoded.seq, range.seq);
  EXPECT_EQ(decoded.tof_us_q4, range.tof_us_q4);
  EXPECT_EQ(decoded.range_mm_q4, range.range_mm_q4);
  EXPECT_EQ(decoded.temperature_cC, range.temperature_cC);
  EXPECT_EQ(decoded.flags, range.flags);
  EXPECT_EQ(serial.written.back(), 0x00);  // frame delimiter
}

TEST_F(HostLinkTest, TimeoutOdometryAckAndLogGoOutAsTheirTypes) {
  link.emit_range_timeout(bn_range_timeout_t{100, 2, 9, BN_TIMEOUT_REASON_NO_BURST});
  ASSERT_TRUE(link.send_odometry(bn_odometry_t{200, -12, 34, -5}));
  ASSERT_TRUE(link.send_ack(77, BN_ACK_RESULT_OK, kAckNoField));
  ASSERT_TRUE(link.send_log(BN_LOG_LEVEL_WARNING, BN_FLASH_TEXT("burst late")));
  const auto payloads = sent();
  ASSERT_EQ(payloads.size(), 4u);
  EXPECT_EQ(payloads[0][0], BN_TYPE_RANGE_TIMEOUT);
  bn_odometry_t odometry{};
  ASSERT_TRUE(bn_odometry_unpack(payloads[1].data(), payloads[1].size(), &odometry));
  EXPECT_EQ(odometry.dx_mm, -12);
  EXPECT_EQ(odometry.dtheta_mrad, -5);
  EXPECT_EQ(payloads[2][0], BN_TYPE_ACK);
  bn_log_t log{};
  ASSERT_TRUE(bn_log_unpack(payloads[3].data(), payloads[3].size(), &log));
  EXPECT_STREQ(log.text, "burst late");
  EXPECT_EQ(log.level, BN_LOG_LEVEL_WARNING);
}

TEST_F(HostLinkTest, LogNumbersFollowTheTextInDecimal) {
  const uint16_t values[] = {4987, 1100, 0, 65535};
  ASSERT_TRUE(
      link.send_log_numbers(BN_LOG_LEVEL_INFO, BN_FLASH_TEXT("AVCC, bandgap (mV):"), values, 4));
  const auto payloads = sent();
  ASSERT_EQ(payloads.size(), 1u);
  bn_log_t log{};
  ASSERT_TRUE(bn_log_unpack(payloads[0].data(), payloads[0].size(), &log));
  EXPECT_STREQ(log.text, "AVCC, bandgap (mV): 4987 1100 0 65535");
}

TEST_F(HostLinkTest, ALogNumberThatDoesNotFitWholeIsLeftOut) {
  // 44 bytes of text leave room for " 12" (3 bytes) but not for " 1234" after it.
  const std::string text(44, 'x');
  const uint16_t values[] = {12, 1234};
  ASSERT_TRUE(link.send_log_numbers(BN_LOG_LEVEL_INFO,
                                    bn::flash_text_from_host_string(text.c_str()), values, 2));
  bn_log_t log{};
  const auto payloads = sent();
  ASSERT_TRUE(bn_log_unpack(payloads[0].data(), payloads[0].size(), &log));
  EXPECT_EQ(std::string(log.text), text + " 12");
}

TEST_F(HostLinkTest, LongLogTextIsCutAtFortyEightBytes) {
  const char* text = "0123456789012345678901234567890123456789012345678901234567890123";
  ASSERT_TRUE(link.send_log(BN_LOG_LEVEL_INFO, bn::flash_text_from_host_string(text)));
  const auto payloads = sent();
  ASSERT_EQ(payloads.size(), 1u);
  EXPECT_EQ(payloads[0].size(), 2u + 48u);
}

TEST_F(HostLinkTest, LongLogTextIsCutBeforeATwoByteCharacterThatWouldBeSplit) {
  // Fixture: "a" then 30 x "é" (C3 A9): 61 bytes, and the 48-byte cut falls inside an "é".
  std::string text = "a";
  for (int i = 0; i < 30; ++i) text += "\xC3\xA9";
  // Test
  ASSERT_TRUE(link.send_log(BN_LOG_LEVEL_INFO, bn::flash_text_from_host_string(text.c_str())));
  // Assert: "a" and the 23 whole "é" that fit, 47 bytes; nothing of the 24th.
  const auto payloads = sent();
  ASSERT_EQ(payloads.size(), 1u);
  const std::string sent_text(payloads[0].begin() + 2, payloads[0].end());
  EXPECT_EQ(sent_text, text.substr(0, 47));
  EXPECT_EQ(static_cast<uint8_t>(sent_text.back()), 0xA9);  // ends on a whole character
}

TEST_F(HostLinkTest, LogTextOfWholeThreeByteCharactersFillingFortyEightBytesIsKeptWhole) {
  // 16 x "€" (E2 82 AC) is exactly 48 bytes; one more ASCII byte before it pushes the last out.
  std::string text;
  for (int i = 0; i < 16; ++i) text += "\xE2\x82\xAC";
  ASSERT_TRUE(link.send_log(BN_LOG_LEVEL_INFO, bn::flash_text_from_host_string(text.c_str())));
  ASSERT_TRUE(
      link.send_log(BN_LOG_LEVEL_INFO, bn::flash_text_from_host_string(("a" + text).c_str())));
  const auto payloads = sent();
  ASSERT_EQ(payloads.size(), 2u);
  EXPECT_EQ(std::string(payloads[0].begin() + 2, payloads[0].end()), text);
  EXPECT_EQ(std::string(payloads[1].begin() + 2, payloads[1].end()), ("a" + text).substr(0, 46));
}

TEST_F(HostLinkTest, StatusCarriesTheFingerprintAndTheDecodersErrorCounters) {
  // Fixture: one frame with a broken CRC.
  std::vector<uint8_t> wire = config_frame(valid_config());
  wire[3] ^= 0x40;
  serial.queue(wire);
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  bn_status_t status{};
  status.uptime_ms = 1234;
  status.range_timeouts = 5;
  // Test
  ASSERT_TRUE(link.send_status(status));
  // Assert
  const auto payloads = sent();
  ASSERT_EQ(payloads.size(), 1u);
  bn_status_t decoded{};
  ASSERT_TRUE(bn_status_unpack(payloads[0].data(), payloads[0].size(), &decoded));
  EXPECT_EQ(decoded.protocol_fingerprint, BN_PROTOCOL_FINGERPRINT);
  EXPECT_EQ(decoded.rx_crc_errors + decoded.rx_cobs_errors, 1);
  EXPECT_EQ(decoded.uptime_ms, 1234u);
  EXPECT_EQ(decoded.range_timeouts, 5);
  EXPECT_EQ(decoded.flags & BN_STATUS_FLAGS_CAN_ENABLED, 0);
}

TEST_F(HostLinkTest, ValidConfigIsHandedOnAndAckedOkOnlyOnceTheBoardHasAppliedIt) {
  serial.queue(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  EXPECT_EQ(link.requested_config().slot_us, 35000);
  EXPECT_EQ(link.requested_config().beacon_ids[1], 4);
  EXPECT_TRUE(serial.written.empty());  // no ACK before the outcome is known
  EXPECT_EQ(link.config().slot_us, 0);
  // Test: the board applied it.
  ASSERT_TRUE(link.ack_request(BN_ACK_RESULT_OK));
  // Assert
  const bn_ack_t ack = only_ack();
  EXPECT_EQ(ack.token, 0x1234);
  EXPECT_EQ(ack.result, BN_ACK_RESULT_OK);
  EXPECT_EQ(ack.field_index, kAckNoField);
  EXPECT_EQ(link.config().slot_us, 35000);
  EXPECT_EQ(link.counters().rejected_requests, 0);
}

TEST_F(HostLinkTest, ValidCalibrationIsHandedOnAndAckedWithItsTokenOnceApplied) {
  serial.queue(calibration_frame(valid_calibration()));
  ASSERT_EQ(link.poll(), HostLink::kCalibration);
  EXPECT_EQ(link.requested_calibration().offset_us_q4, -37 * 16);
  EXPECT_EQ(link.requested_calibration().bandgap_mV, 1087);
  EXPECT_TRUE(serial.written.empty());  // no ACK before the board has stored it
  ASSERT_TRUE(link.ack_request(BN_ACK_RESULT_OK));
  const bn_ack_t ack = only_ack();
  EXPECT_EQ(ack.token, 0x4321);
  EXPECT_EQ(ack.result, BN_ACK_RESULT_OK);
}

TEST_F(HostLinkTest, CalibrationWithAnyBadFieldIsRefusedNamingThatField) {
  struct Case {
    void (*spoil)(bn_calibration_t*);
    uint8_t field;
  };
  const Case cases[] = {
      {[](bn_calibration_t* c) { c->offset_us_q4 = kMaxOffsetUsQ4 + 1; }, kCalibrationFieldOffset},
      {[](bn_calibration_t* c) { c->scale_q16 = kMinScaleQ16 - 1; }, kCalibrationFieldScale},
      {[](bn_calibration_t* c) { c->scale_q16 = kMaxScaleQ16 + 1; }, kCalibrationFieldScale},
      {[](bn_calibration_t* c) { c->min_range_mm = c->max_range_mm; }, kCalibrationFieldMinRange},
      {[](bn_calibration_t* c) { c->median_window = 4; }, kCalibrationFieldMedianWindow},
      {[](bn_calibration_t* c) { c->median_window = 0; }, kCalibrationFieldMedianWindow},
      {[](bn_calibration_t* c) { c->bandgap_mV = 1201; }, kCalibrationFieldBandgap},
  };
  for (const Case& bad : cases) {
    serial.written.clear();
    bn_calibration_t calibration = valid_calibration();
    bad.spoil(&calibration);
    serial.queue(calibration_frame(calibration));
    // Test: refused at once, never handed on.
    EXPECT_EQ(link.poll(), HostLink::kNoEvent);
    const bn_ack_t ack = only_ack();
    EXPECT_EQ(ack.result, BN_ACK_RESULT_BAD_VALUE) << int(bad.field);
    EXPECT_EQ(ack.field_index, bad.field);
  }
}

TEST_F(HostLinkTest, ValidConfigTheBoardRefusesIsAckedBadValueAndTheOldConfigIsKept) {
  // Fixture: a CONFIG the board applied.
  serial.queue(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  ASSERT_TRUE(link.ack_request(BN_ACK_RESULT_OK));
  serial.written.clear();
  bn_config_t refused = valid_config();
  refused.token = 0x7777;
  refused.slot_us = 45000;
  serial.queue(config_frame(refused));
  ASSERT_EQ(link.poll(), HostLink::kConfig);  // it passes validation
  // Test: the scheduler refuses the slot.
  link.ack_request(BN_ACK_RESULT_BAD_VALUE, kConfigFieldSlot);
  // Assert
  const bn_ack_t ack = only_ack();
  EXPECT_EQ(ack.token, 0x7777);
  EXPECT_EQ(ack.result, BN_ACK_RESULT_BAD_VALUE);
  EXPECT_EQ(ack.field_index, kConfigFieldSlot);
  EXPECT_EQ(link.config().slot_us, 35000);
  EXPECT_EQ(link.counters().rejected_requests, 1);
}

TEST_F(HostLinkTest, ARequestLeftUnansweredUntilTheNextPollIsNeverAcked) {
  serial.queue(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_FALSE(link.ack_request(BN_ACK_RESULT_OK));
  EXPECT_TRUE(serial.written.empty());
  EXPECT_EQ(link.config().slot_us, 0);
}

TEST_F(HostLinkTest, AnAckWithNoRequestWaitingSendsNothing) {
  EXPECT_FALSE(link.ack_request(BN_ACK_RESULT_OK));
  EXPECT_TRUE(serial.written.empty());
}

struct BadConfigCase {
  const char* what;
  void (*spoil)(bn_config_t*);
  uint8_t field_index;
};

class HostLinkBadConfigTest : public HostLinkTest,
                              public ::testing::WithParamInterface<BadConfigCase> {};

TEST_P(HostLinkBadConfigTest, OutOfRangeConfigIsRejectedNamingTheFieldAndTheOldConfigIsKept) {
  // Fixture: a good CONFIG first.
  serial.queue(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  ASSERT_TRUE(link.ack_request(BN_ACK_RESULT_OK));
  serial.written.clear();
  bn_config_t bad = valid_config();
  bad.token = 0x5555;
  bad.slot_us = 45000;  // would change the schedule if applied
  GetParam().spoil(&bad);
  // Test
  serial.queue(config_frame(bad));
  const HostLink::Event event = link.poll();
  // Assert
  EXPECT_EQ(event, HostLink::kNoEvent);
  const bn_ack_t ack = only_ack();
  EXPECT_EQ(ack.token, 0x5555);
  EXPECT_EQ(ack.result, BN_ACK_RESULT_BAD_VALUE);
  EXPECT_EQ(ack.field_index, GetParam().field_index);
  EXPECT_EQ(link.config().slot_us, 35000);
  EXPECT_EQ(link.counters().rejected_requests, 1);
}

INSTANTIATE_TEST_SUITE_P(
    EachField, HostLinkBadConfigTest,
    ::testing::Values(
        BadConfigCase{"UnknownAction", [](bn_config_t* c) { c->action = 4; }, kConfigFieldAction},
        BadConfigCase{"TooCold", [](bn_config_t* c) { c->temperature_override_cC = -4001; },
                      kConfigFieldTemperatureOverride},
        BadConfigCase{"TooHot", [](bn_config_t* c) { c->temperature_override_cC = 8501; },
                      kConfigFieldTemperatureOverride},
        BadConfigCase{"SlotTooShort", [](bn_config_t* c) { c->slot_us = 4999; }, kConfigFieldSlot},
        BadConfigCase{"SlotTooLong", [](bn_config_t* c) { c->slot_us = 65001; }, kConfigFieldSlot},
        BadConfigCase{"BroadcastIdInSchedule", [](bn_config_t* c) { c->beacon_ids[5] = 255; },
                      kConfigFieldBeaconIds},
        BadConfigCase{"EmptySchedule",
                      [](bn_config_t* c) { std::memset(c->beacon_ids, 0, sizeof c->beacon_ids); },
                      kConfigFieldBeaconIds}),
    [](const ::testing::TestParamInfo<BadConfigCase>& param_info) {
      return param_info.param.what;
    });

TEST_F(HostLinkTest, ConfigWithTheEdgeValuesIsAccepted) {
  bn_config_t config = valid_config();
  config.temperature_override_cC = -4000;
  config.slot_us = 65000;
  config.beacon_ids[7] = 254;
  serial.queue(config_frame(config));
  EXPECT_EQ(link.poll(), HostLink::kConfig);
  EXPECT_TRUE(serial.written.empty());  // validation passed: nothing answered for the board
}

TEST_F(HostLinkTest, StopAndStatusRequestsAreAckedAndSignalled) {
  bn_config_t stop{};
  stop.token = 1;
  stop.action = kConfigActionStop;
  bn_config_t status = stop;
  status.token = 2;
  status.action = kConfigActionSendStatus;
  serial.queue(config_frame(stop));
  serial.queue(config_frame(status));
  EXPECT_EQ(link.poll(), HostLink::kStop);
  EXPECT_EQ(link.poll(), HostLink::kStatusRequest);
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_EQ(sent().size(), 2u);         // two ACKs
  EXPECT_EQ(link.config().slot_us, 0);  // the schedule was not touched
}

TEST_F(HostLinkTest, GarbageIsCountedAndNeverBecomesAConfig) {
  // Fixture: 20000 seeded random bytes.
  test::DeterministicRng rng(20261214);
  std::vector<uint8_t> garbage(20000);
  for (uint8_t& byte : garbage) byte = static_cast<uint8_t>(rng.next());
  serial.queue(garbage);
  // Test
  int events = 0;
  while (!serial.incoming.empty()) {
    if (link.poll() != HostLink::kNoEvent) ++events;
  }
  // Assert
  EXPECT_EQ(events, 0);
  const bn_stream_counters_t& rx = link.rx_counters();
  EXPECT_GT(rx.crc + rx.cobs + rx.short_frames + rx.oversize, 10);
  EXPECT_EQ(link.config().slot_us, 0);
}

TEST_F(HostLinkTest, ConfigAfterGarbageIsStillFound) {
  serial.queue({0x13, 0x37, 0x00, 0xFF, 0xFE, 0x42});
  serial.queue(config_frame(valid_config()));
  EXPECT_EQ(link.poll(), HostLink::kConfig);
}

TEST_F(HostLinkTest, ConfigWithABadCrcIsNeitherAppliedNorAcked) {
  std::vector<uint8_t> wire = config_frame(valid_config());
  wire[wire.size() - 2] ^= 0x01;
  serial.queue(wire);
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_TRUE(serial.written.empty());
  EXPECT_EQ(link.config().slot_us, 0);
}

TEST_F(HostLinkTest, ConfigOfTheWrongLengthIsAnsweredBadLengthAndNotApplied) {
  // Fixture: a CONFIG with one byte too many (a host speaking another protocol version).
  uint8_t payload[BN_CONFIG_PAYLOAD_LEN + 1] = {};
  bn_config_t config = valid_config();
  bn_config_pack(&config, payload, sizeof payload);
  serial.queue(frame(payload, sizeof payload));
  // Test
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  // Assert
  EXPECT_EQ(link.rx_counters().length, 1);
  const bn_ack_t ack = only_ack();
  EXPECT_EQ(ack.token, 0x1234);
  EXPECT_EQ(ack.result, BN_ACK_RESULT_BAD_LENGTH);
  EXPECT_EQ(ack.field_index, 255);
  EXPECT_EQ(link.config().slot_us, 0);
}

TEST_F(HostLinkTest, AWrongLengthFrameOfAnotherTypeIsCountedButNotAnswered) {
  uint8_t payload[BN_RANGE_PAYLOAD_LEN + 2] = {BN_TYPE_RANGE};
  serial.queue(frame(payload, sizeof payload));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_EQ(link.rx_counters().length, 1);
  EXPECT_TRUE(serial.written.empty());
}

TEST_F(HostLinkTest, BeaconConfigOnARobotIsAnsweredUnsupported) {
  serial.queue(beacon_config_frame(bn_beacon_config_t{9, 3, 0}));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_EQ(only_ack().result, BN_ACK_RESULT_UNSUPPORTED);
}

TEST_F(HostLinkTest, SerialThatTakesOnlyPartOfAFrameIsCountedAsOverflow) {
  serial.write_capacity = 5;
  EXPECT_FALSE(link.send_range(sample_range()));
  EXPECT_EQ(link.counters().tx_overflows, 1);
}

class BeaconHostLinkTest : public ::testing::Test {
 protected:
  BeaconHostLinkTest()
      : link(serial, nullptr, BN_CAN_DEFAULT_BASE_ID, HostLink::kAcceptsBeaconConfig) {}
  bn_ack_t only_ack() const {
    const auto payloads = decode_payloads(serial.written);
    bn_ack_t ack{};
    EXPECT_EQ(payloads.size(), 1u);
    if (!payloads.empty()) bn_ack_unpack(payloads[0].data(), payloads[0].size(), &ack);
    return ack;
  }
  test::FakeByteLink serial;
  HostLink link;
};

TEST_F(BeaconHostLinkTest, ValidBeaconConfigIsHandedOnAndAckedOnceTheBoardHasSavedIt) {
  serial.queue(beacon_config_frame(bn_beacon_config_t{40, 12, -150}));
  ASSERT_EQ(link.poll(), HostLink::kBeaconConfig);
  EXPECT_EQ(link.requested_beacon_config().beacon_id, 12);
  EXPECT_EQ(link.requested_beacon_config().latency_trim_us, -150);
  EXPECT_TRUE(serial.written.empty());
  ASSERT_TRUE(link.ack_request(BN_ACK_RESULT_OK));
  const bn_ack_t ack = only_ack();
  EXPECT_EQ(ack.token, 40);
  EXPECT_EQ(ack.result, BN_ACK_RESULT_OK);
  EXPECT_EQ(link.beacon_config().beacon_id, 12);
}

TEST_F(BeaconHostLinkTest, BeaconConfigTheBoardCouldNotSaveIsAckedBadValueAndNotKept) {
  serial.queue(beacon_config_frame(bn_beacon_config_t{41, 12, 5}));
  ASSERT_EQ(link.poll(), HostLink::kBeaconConfig);
  link.ack_request(BN_ACK_RESULT_BAD_VALUE);  // EEPROM write failed: no field to name
  const bn_ack_t ack = only_ack();
  EXPECT_EQ(ack.token, 41);
  EXPECT_EQ(ack.result, BN_ACK_RESULT_BAD_VALUE);
  EXPECT_EQ(ack.field_index, kAckNoField);
  EXPECT_EQ(link.beacon_config().beacon_id, 0);
  EXPECT_EQ(link.counters().rejected_requests, 1);
}

TEST_F(BeaconHostLinkTest, CalibrationOnABeaconIsAnsweredUnsupported) {
  serial.queue(calibration_frame(valid_calibration()));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  const auto payloads = decode_payloads(serial.written);
  ASSERT_EQ(payloads.size(), 1u);
  bn_ack_t ack{};
  ASSERT_TRUE(bn_ack_unpack(payloads[0].data(), payloads[0].size(), &ack));
  EXPECT_EQ(ack.result, BN_ACK_RESULT_UNSUPPORTED);
}

TEST_F(BeaconHostLinkTest, BeaconConfigWithABadIdOrTrimNamesTheField) {
  serial.queue(beacon_config_frame(bn_beacon_config_t{1, 255, 0}));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  serial.queue(beacon_config_frame(bn_beacon_config_t{2, 5, 501}));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  const auto payloads = decode_payloads(serial.written);
  ASSERT_EQ(payloads.size(), 2u);
  bn_ack_t first{};
  bn_ack_t second{};
  ASSERT_TRUE(bn_ack_unpack(payloads[0].data(), payloads[0].size(), &first));
  ASSERT_TRUE(bn_ack_unpack(payloads[1].data(), payloads[1].size(), &second));
  EXPECT_EQ(first.field_index, kBeaconConfigFieldBeaconId);
  EXPECT_EQ(second.field_index, kBeaconConfigFieldLatencyTrim);
  EXPECT_EQ(second.result, BN_ACK_RESULT_BAD_VALUE);
  EXPECT_EQ(link.beacon_config().beacon_id, 0);  // nothing accepted
}

TEST_F(BeaconHostLinkTest, RobotConfigOnABeaconIsAnsweredUnsupported) {
  serial.queue(config_frame(valid_config()));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_EQ(only_ack().result, BN_ACK_RESULT_UNSUPPORTED);
}

class CanHostLinkTest : public ::testing::Test {
 protected:
  CanHostLinkTest() : link(serial, &can, 0x240) {}
  test::FakeByteLink serial;
  test::FakeCanBus can;
  HostLink link;
};

TEST_F(CanHostLinkTest, RangeAlsoGoesOutAsTheProtocolsCanParts) {
  const bn_range_t range = sample_range();
  ASSERT_TRUE(link.send_range(range));
  bn_can_frame_t expected[BN_CAN_RANGE_PARTS];
  ASSERT_EQ(bn_can_pack_range(&range, 0x240, expected, BN_CAN_RANGE_PARTS),
            static_cast<size_t>(BN_CAN_RANGE_PARTS));
  ASSERT_EQ(can.frames.size(), static_cast<size_t>(BN_CAN_RANGE_PARTS));
  for (size_t i = 0; i < can.frames.size(); ++i) {
    EXPECT_EQ(can.frames[i].id, expected[i].id);
    EXPECT_EQ(can.frames[i].data,
              std::vector<uint8_t>(expected[i].data, expected[i].data + expected[i].len));
  }
  EXPECT_EQ(decode_payloads(serial.written).size(), 1u);  // and on serial
}

TEST_F(CanHostLinkTest, TimeoutOdometryAndStatusGoToCanButLogsAndAcksDoNot) {
  link.emit_range_timeout(bn_range_timeout_t{1, 2, 3, 0});
  link.send_odometry(bn_odometry_t{1, 2, 3, 4});
  link.send_status(bn_status_t{});
  link.send_log(BN_LOG_LEVEL_INFO, BN_FLASH_TEXT("hello"));
  link.send_ack(1, 0, 255);
  EXPECT_EQ(can.frames.size(), static_cast<size_t>(BN_CAN_RANGE_TIMEOUT_PARTS +
                                                   BN_CAN_ODOMETRY_PARTS + BN_CAN_STATUS_PARTS));
  EXPECT_EQ(can.frames.front().id, 0x240 + 3);
}

TEST_F(CanHostLinkTest, StatusSaysCanIsEnabled) {
  link.send_status(bn_status_t{});
  const auto payloads = decode_payloads(serial.written);
  ASSERT_EQ(payloads.size(), 1u);
  bn_status_t status{};
  ASSERT_TRUE(bn_status_unpack(payloads[0].data(), payloads[0].size(), &status));
  EXPECT_NE(status.flags & BN_STATUS_FLAGS_CAN_ENABLED, 0);
}

TEST_F(CanHostLinkTest, RefusedCanFramesAreCounted) {
  can.refuse = true;
  EXPECT_FALSE(link.send_range(sample_range()));
  EXPECT_EQ(link.counters().can_tx_failures, BN_CAN_RANGE_PARTS);
}

TEST_F(CanHostLinkTest, WithoutARequestStreamCanRequestsAreNotRead) {
  can.incoming.push_back(test::CanFrame{0x240 + BN_CAN_REQUEST_STREAM_OFFSET, {0x00}});
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_EQ(can.incoming.size(), 1u);  // left on the bus for nobody
}

// Requests over CAN: the serial link's frames cut into CAN frames on the request stream id.
class CanRequestTest : public ::testing::Test {
 protected:
  static constexpr uint16_t kBase = 0x240;
  static constexpr uint16_t kRequestId = kBase + BN_CAN_REQUEST_STREAM_OFFSET;
  CanRequestTest() : link(serial, &can, kBase, HostLink::kAcceptsConfig, &stream) {}

  // The wire bytes in CAN frames of `chunk` bytes (8 = as the host sends them).
  void put_on_bus(const std::vector<uint8_t>& wire, size_t chunk = 8, uint16_t id = kRequestId) {
    for (size_t at = 0; at < wire.size(); at += chunk) {
      const size_t n = wire.size() - at < chunk ? wire.size() - at : chunk;
      can.incoming.push_back(
          test::CanFrame{id, std::vector<uint8_t>(wire.begin() + at, wire.begin() + at + n)});
    }
  }

  // The ACKs the link sent over CAN (ACK's one part, base + its offset).
  std::vector<bn_ack_t> can_acks() const {
    std::vector<bn_ack_t> acks;
    bn_ack_t probe{};
    bn_can_frame_t part[BN_CAN_ACK_PARTS];
    bn_can_pack_ack(&probe, kBase, part, BN_CAN_ACK_PARTS);
    for (const auto& frame : can.frames) {
      if (frame.id != part[0].id) continue;
      EXPECT_EQ(frame.data.size(), 4u);
      if (frame.data.size() != 4u) continue;
      bn_ack_t ack{};
      ack.token = static_cast<uint16_t>(frame.data[0] | frame.data[1] << 8);
      ack.result = frame.data[2];
      ack.field_index = frame.data[3];
      acks.push_back(ack);
    }
    return acks;
  }

  test::FakeByteLink serial;
  test::FakeCanBus can;
  CanRequestStream stream;
  HostLink link;
};

TEST_F(CanRequestTest, AConfigOverCanIsHandedOnAndAckedOverCanOnly) {
  put_on_bus(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  EXPECT_EQ(link.request_origin(), HostLink::kFromCan);
  EXPECT_EQ(link.requested_config().slot_us, 35000);
  EXPECT_EQ(link.requested_config().beacon_ids[1], 4);
  EXPECT_TRUE(can_acks().empty());  // not before the board has applied it
  ASSERT_TRUE(link.ack_request(BN_ACK_RESULT_OK));
  const auto acks = can_acks();
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].token, 0x1234);
  EXPECT_EQ(acks[0].result, BN_ACK_RESULT_OK);
  EXPECT_EQ(acks[0].field_index, kAckNoField);
  EXPECT_TRUE(serial.written.empty());
  EXPECT_EQ(link.config().slot_us, 35000);
}

TEST_F(CanRequestTest, TheAckIsTheSpecsCanPartOfAck) {
  put_on_bus(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  link.ack_request(BN_ACK_RESULT_OK);
  bn_ack_t ack{0x1234, BN_ACK_RESULT_OK, kAckNoField};
  bn_can_frame_t expected[BN_CAN_ACK_PARTS];
  ASSERT_EQ(bn_can_pack_ack(&ack, kBase, expected, BN_CAN_ACK_PARTS), 1u);
  ASSERT_EQ(can.frames.size(), 1u);
  EXPECT_EQ(can.frames[0].id, expected[0].id);
  EXPECT_EQ(can.frames[0].data,
            std::vector<uint8_t>(expected[0].data, expected[0].data + expected[0].len));
}

TEST_F(CanRequestTest, ACalibrationOverCanWithABadFieldIsRefusedOverCanNamingIt) {
  bn_calibration_t calibration = valid_calibration();
  calibration.bandgap_mV = 2000;
  put_on_bus(calibration_frame(calibration));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  const auto acks = can_acks();
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].token, 0x4321);
  EXPECT_EQ(acks[0].result, BN_ACK_RESULT_BAD_VALUE);
  EXPECT_EQ(acks[0].field_index, kCalibrationFieldBandgap);
  EXPECT_TRUE(serial.written.empty());
}

TEST_F(CanRequestTest, AValidCalibrationOverCanIsHandedOn) {
  put_on_bus(calibration_frame(valid_calibration()), 3);  // any cut of the bytes will do
  ASSERT_EQ(link.poll(), HostLink::kCalibration);
  EXPECT_EQ(link.requested_calibration().bandgap_mV, 1087);
  EXPECT_EQ(link.requested_calibration().offset_us_q4, -37 * 16);
  ASSERT_TRUE(link.ack_request(BN_ACK_RESULT_OK));
  ASSERT_EQ(can_acks().size(), 1u);
  EXPECT_EQ(can_acks()[0].token, 0x4321);
}

TEST_F(CanRequestTest, ASerialRequestIsStillAckedOverSerial) {
  serial.queue(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  EXPECT_EQ(link.request_origin(), HostLink::kFromSerial);
  link.ack_request(BN_ACK_RESULT_OK);
  EXPECT_TRUE(can_acks().empty());
  EXPECT_EQ(decode_payloads(serial.written).size(), 1u);
}

TEST_F(CanRequestTest, SerialAndCanRequestsInterleavedByteWiseStayApart) {
  // Half a serial frame, a whole CAN request, the rest of the serial frame: two decoders.
  bn_config_t over_serial = valid_config();
  over_serial.token = 0x0A0A;
  const auto serial_wire = config_frame(over_serial);
  serial.queue(std::vector<uint8_t>(serial_wire.begin(), serial_wire.begin() + 5));
  put_on_bus(config_frame(valid_config()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  EXPECT_EQ(link.requested_config().token, 0x1234);
  link.ack_request(BN_ACK_RESULT_OK);
  serial.queue(std::vector<uint8_t>(serial_wire.begin() + 5, serial_wire.end()));
  ASSERT_EQ(link.poll(), HostLink::kConfig);
  EXPECT_EQ(link.requested_config().token, 0x0A0A);
  EXPECT_EQ(link.request_origin(), HostLink::kFromSerial);
}

TEST_F(CanRequestTest, ALostCanFrameCostsTheRequestAndIsCountedNeverSpliced) {
  put_on_bus(config_frame(valid_config()));
  ASSERT_GE(can.incoming.size(), 3u);
  can.incoming.erase(can.incoming.begin() + 1);  // the middle frame never arrived
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_TRUE(can.frames.empty());  // no ACK: the host times out
  link.send_status(bn_status_t{});
  const auto payloads = decode_payloads(serial.written);
  ASSERT_EQ(payloads.size(), 1u);
  bn_status_t status{};
  ASSERT_TRUE(bn_status_unpack(payloads[0].data(), payloads[0].size(), &status));
  EXPECT_EQ(status.rx_crc_errors + status.rx_cobs_errors + status.rx_length_errors, 1);
  // The next whole request is found.
  put_on_bus(config_frame(valid_config()));
  EXPECT_EQ(link.poll(), HostLink::kConfig);
}

TEST_F(CanRequestTest, FramesOnOtherIdsAreIgnored) {
  put_on_bus(config_frame(valid_config()), 8, kRequestId + 1);
  put_on_bus(config_frame(valid_config()), 8, kBase);  // a RANGE part id, e.g. echoed
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  EXPECT_TRUE(can.incoming.empty());
  EXPECT_TRUE(can.frames.empty());
}

TEST_F(CanRequestTest, ABeaconConfigOverCanIsAnsweredUnsupportedOverCan) {
  put_on_bus(beacon_config_frame(bn_beacon_config_t{0x0777, 3, 0}));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  const auto acks = can_acks();
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].token, 0x0777);
  EXPECT_EQ(acks[0].result, BN_ACK_RESULT_UNSUPPORTED);
}

TEST_F(CanRequestTest, ARequestOfTheWrongLengthOverCanIsAnsweredBadLengthOverCan) {
  uint8_t payload[BN_CONFIG_PAYLOAD_LEN];
  const bn_config_t config = valid_config();
  const size_t len = bn_config_pack(&config, payload, sizeof payload);
  put_on_bus(frame(payload, len - 1));
  EXPECT_EQ(link.poll(), HostLink::kNoEvent);
  const auto acks = can_acks();
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].token, 0x1234);
  EXPECT_EQ(acks[0].result, BN_ACK_RESULT_BAD_LENGTH);
}

}  // namespace
}  // namespace bn

namespace bn {
namespace {

// The robot board's wiring in miniature: host CONFIG -> scheduler, scheduler -> RANGE frames.
class RobotLinkTest : public ::testing::Test {
 protected:
  RobotLinkTest()
      : clock(5000),
        radio(clock),
        receiver(clock),
        link(serial, nullptr, BN_CAN_DEFAULT_BASE_ID),
        scheduler(clock, radio, receiver, link, watchdog) {
    // Every beacon is 1.5 m away at 20 C and answers at once.
    radio.on_send = [this](const std::vector<uint8_t>& payload, uint32_t tx_done_us) {
      bn_ping_t ping;
      if (!bn_ping_unpack(payload.data(), payload.size(), &ping)) return;
      pinged.push_back(ping.beacon_id);
      // Burst latency + TRIG pulse + 1500 mm / 0.3432 mm/us of flight.
      receiver.schedule_arrival(
          tx_done_us + BN_TIMING_BEACON_BURST_LATENCY_US + BN_TIMING_TRIGGER_PULSE_US + 4371, 0);
    };
  }
  void run_for_us(uint32_t duration_us) {
    for (uint32_t t = 0; t < duration_us; t += 20) {
      // As firmware/robot/main.cpp: apply, then ACK the outcome.
      if (link.poll() == HostLink::kConfig) {
        link.ack_request(scheduler.apply_config(link.requested_config()) ? BN_ACK_RESULT_OK
                                                                         : BN_ACK_RESULT_BAD_VALUE);
      }
      scheduler.poll();
      clock.advance_us(20);
    }
  }
  test::FakeClock clock;
  test::FakeRadio radio;
  test::FakeUltrasonicReceiver receiver;
  test::FakeByteLink serial;
  test::FakeWatchdog watchdog;
  HostLink link;
  RobotScheduler scheduler;
  std::vector<uint8_t> pinged;
};

TEST_F(RobotLinkTest, ConfigFromTheHostChangesWhatTheRobotPingsAndRangesComeBackAsFrames) {
  // Fixture: CONFIG "apply and start" with beacons 6 and 2.
  bn_config_t config = valid_config();
  config.action = kConfigActionApplyAndStart;
  config.beacon_ids[0] = 6;
  config.beacon_ids[1] = 2;
  serial.queue(config_frame(config));
  // Test: the 35 ms slot runs at the SRF04's 50 ms trigger interval.
  run_for_us(4 * static_cast<uint32_t>(BN_TIMING_RECEIVER_TRIGGER_INTERVAL_US) - 1000);
  // Assert
  ASSERT_EQ(pinged.size(), 4u);
  EXPECT_EQ(pinged[0], 6);
  EXPECT_EQ(pinged[1], 2);
  int ranges = 0;
  std::vector<bn_ack_t> acks;
  for (const auto& payload : decode_payloads(serial.written)) {
    bn_ack_t ack{};
    if (bn_ack_unpack(payload.data(), payload.size(), &ack)) acks.push_back(ack);
    bn_range_t range{};
    if (!bn_range_unpack(payload.data(), payload.size(), &range)) continue;
    ++ranges;
    EXPECT_NEAR(range.range_mm_q4 / 16.0, 1500.0, 0.3);
  }
  EXPECT_GE(ranges, 3);
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].token, 0x1234);
  EXPECT_EQ(acks[0].result, BN_ACK_RESULT_OK);
}

TEST_F(RobotLinkTest, RejectedConfigLeavesTheRobotPingingTheOldSchedule) {
  scheduler.start();
  bn_config_t config = valid_config();
  config.beacon_ids[0] = 255;
  serial.queue(config_frame(config));
  run_for_us(3 * static_cast<uint32_t>(BN_TIMING_DEFAULT_SLOT_US));
  ASSERT_GE(pinged.size(), 3u);
  EXPECT_EQ(pinged[0], 1);  // the default schedule 1..8
  EXPECT_EQ(pinged[1], 2);
  EXPECT_EQ(pinged[2], 3);
}

}  // namespace
}  // namespace bn
