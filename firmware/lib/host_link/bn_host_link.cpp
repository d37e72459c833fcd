#include "bn_host_link.h"

#include "bn_wire.h"

#include "bn_analog.h"
#include "bn_can.h"

namespace bn {
namespace {

void bump(uint16_t* counter) {
  if (*counter != 0xFFFFu) ++*counter;
}

const uint8_t kAllBeacons = 255;

uint16_t saturated_sum(uint32_t a, uint32_t b) {
  const uint32_t sum = a + b;
  return sum > 0xFFFFu ? static_cast<uint16_t>(0xFFFFu) : static_cast<uint16_t>(sum);
}

}  // namespace

uint8_t validate_config(const bn_config_t& config, uint8_t* field_index) {
  *field_index = kAckNoField;
  if (config.action > kConfigActionSendStatus) {
    *field_index = kConfigFieldAction;
    return BN_ACK_RESULT_BAD_VALUE;
  }
  if (config.action == kConfigActionStop || config.action == kConfigActionSendStatus) {
    return BN_ACK_RESULT_OK;
  }
  if (config.temperature_override_cC != kNoTemperatureOverride &&
      (config.temperature_override_cC < kRangingMinTemperature_cC ||
       config.temperature_override_cC > kRangingMaxTemperature_cC)) {
    *field_index = kConfigFieldTemperatureOverride;
    return BN_ACK_RESULT_BAD_VALUE;
  }
  if (config.slot_us != 0 &&
      (config.slot_us < BN_TIMING_SLOT_MIN_US || config.slot_us > BN_TIMING_SLOT_MAX_US)) {
    *field_index = kConfigFieldSlot;
    return BN_ACK_RESULT_BAD_VALUE;
  }
  uint8_t used = 0;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) {
    if (config.beacon_ids[i] == kAllBeacons) {
      *field_index = kConfigFieldBeaconIds;
      return BN_ACK_RESULT_BAD_VALUE;
    }
    if (config.beacon_ids[i] != 0) ++used;
  }
  if (used == 0) {
    *field_index = kConfigFieldBeaconIds;
    return BN_ACK_RESULT_BAD_VALUE;
  }
  return BN_ACK_RESULT_OK;
}

uint8_t validate_beacon_config(const bn_beacon_config_t& config, uint8_t* field_index) {
  *field_index = kAckNoField;
  if (config.beacon_id == 0 || config.beacon_id == kAllBeacons) {
    *field_index = kBeaconConfigFieldBeaconId;
    return BN_ACK_RESULT_BAD_VALUE;
  }
  if (config.latency_trim_us < -kMaxLatencyTrimUs || config.latency_trim_us > kMaxLatencyTrimUs) {
    *field_index = kBeaconConfigFieldLatencyTrim;
    return BN_ACK_RESULT_BAD_VALUE;
  }
  return BN_ACK_RESULT_OK;
}

uint8_t validate_calibration(const bn_calibration_t& calibration, uint8_t* field_index) {
  *field_index = kAckNoField;
  if (calibration.offset_us_q4 < -kMaxOffsetUsQ4 || calibration.offset_us_q4 > kMaxOffsetUsQ4) {
    *field_index = kCalibrationFieldOffset;
  } else if (calibration.scale_q16 < kMinScaleQ16 || calibration.scale_q16 > kMaxScaleQ16) {
    *field_index = kCalibrationFieldScale;
  } else if (calibration.min_range_mm >= calibration.max_range_mm) {
    *field_index = kCalibrationFieldMinRange;
  } else if (calibration.median_window == 0 || calibration.median_window > kMaxMedianWindow ||
             (calibration.median_window & 1u) == 0) {
    *field_index = kCalibrationFieldMedianWindow;
  } else if (calibration.bandgap_mV < kMinBandgap_mV || calibration.bandgap_mV > kMaxBandgap_mV) {
    *field_index = kCalibrationFieldBandgap;
  }
  return *field_index == kAckNoField ? BN_ACK_RESULT_OK : BN_ACK_RESULT_BAD_VALUE;
}

HostLink::HostLink(ByteLink& serial, CanBus* can, uint16_t can_base_id, uint8_t accepts,
                   CanRequestStream* can_requests)
    : serial_(serial),
      can_(can),
      can_base_id_(can_base_id),
      accepts_(accepts),
      decoder_(),
      can_requests_(can != 0 ? can_requests : 0),
      origin_(kFromSerial),
      config_(),
      beacon_config_(),
      requested_(),
      waiting_(kNoEvent),
      counters_() {
  bn_stream_init(&decoder_);
  if (can_requests_ != 0) {
    bn_stream_init(&can_requests_->decoder);
    can_requests_->len = can_requests_->pos = 0;
  }
  // What a board runs with before any CONFIG: the default schedule, no override.
  config_.action = kConfigActionApply;
  config_.temperature_override_cC = kNoTemperatureOverride;
  config_.slot_us = 0;
  const ScheduleConfig schedule = default_schedule_config();
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) config_.beacon_ids[i] = schedule.beacon_ids[i];
}

HostLink::Event HostLink::poll() {
  waiting_ = kNoEvent;  // an unanswered request is dropped (see requested_config())
  for (;;) {
    const int byte = serial_.read_byte();
    if (byte < 0) break;
    const Event event = feed(&decoder_, static_cast<uint8_t>(byte), kFromSerial);
    if (event != kNoEvent) return event;
  }
  if (can_requests_ == 0) return kNoEvent;
  for (;;) {
    const int byte = read_can_byte();
    if (byte < 0) return kNoEvent;
    const Event event = feed(&can_requests_->decoder, static_cast<uint8_t>(byte), kFromCan);
    if (event != kNoEvent) return event;
  }
}

HostLink::Event HostLink::feed(bn_stream_decoder_t* decoder, uint8_t byte, Origin origin) {
  origin_ = origin;
  if (!bn_stream_feed(decoder, byte)) {
    if (decoder->length_error) answer_bad_length(decoder->payload, decoder->payload_len);
    return kNoEvent;
  }
  return handle_payload(decoder->payload, decoder->payload_len);
}

int HostLink::read_can_byte() {
  CanRequestStream& in = *can_requests_;
  while (in.pos >= in.len) {
    uint16_t id = 0;
    uint8_t len = 0;
    in.pos = in.len = 0;
    if (!can_->receive(&id, in.frame, &len)) return -1;
    // Only the request stream; anything else on the bus (another node's traffic) is not ours.
    if (id != static_cast<uint16_t>(can_base_id_ + BN_CAN_REQUEST_STREAM_OFFSET)) continue;
    in.len = len > sizeof in.frame ? static_cast<uint8_t>(sizeof in.frame) : len;
  }
  return in.frame[in.pos++];
}

void HostLink::answer_bad_length(const uint8_t* payload, size_t len) {
  // A request whose CRC is good but whose length is not the spec's: most likely a host built
  // for another protocol version. Answer it so the host hears why nothing happened; the token
  // is read from where every request keeps it (bytes 1-2), if the payload is long enough.
  const bool is_config = (payload[0] == BN_TYPE_CONFIG || payload[0] == BN_TYPE_CALIBRATION) &&
                         (accepts_ & kAcceptsConfig) != 0;
  const bool is_beacon_config =
      payload[0] == BN_TYPE_BEACON_CONFIG && (accepts_ & kAcceptsBeaconConfig) != 0;
  if (!is_config && !is_beacon_config) return;
  const uint16_t token = len >= 3 ? bn_get_u16(payload + 1) : 0;
  bump(&counters_.rejected_requests);
  send_ack_to(origin_, token, BN_ACK_RESULT_BAD_LENGTH, kAckNoField);
}

HostLink::Event HostLink::handle_payload(const uint8_t* payload, size_t len) {
  uint8_t field_index = kAckNoField;
  if (payload[0] == BN_TYPE_CONFIG) {
    bn_config_t config;
    if (!bn_config_unpack(payload, len, &config)) return kNoEvent;  // decoder checked length
    if ((accepts_ & kAcceptsConfig) == 0) {
      bump(&counters_.rejected_requests);
      send_ack_to(origin_, config.token, BN_ACK_RESULT_UNSUPPORTED, kAckNoField);
      return kNoEvent;
    }
    const uint8_t result = validate_config(config, &field_index);
    if (result != BN_ACK_RESULT_OK) {
      bump(&counters_.rejected_requests);
      send_ack_to(origin_, config.token, result, field_index);
      return kNoEvent;
    }
    if (config.action == kConfigActionStop || config.action == kConfigActionSendStatus) {
      send_ack_to(origin_, config.token, BN_ACK_RESULT_OK, kAckNoField);
      return config.action == kConfigActionStop ? kStop : kStatusRequest;
    }
    requested_.config = config;
    waiting_ = kConfig;
    return kConfig;
  }
  if (payload[0] == BN_TYPE_BEACON_CONFIG) {
    bn_beacon_config_t config;
    if (!bn_beacon_config_unpack(payload, len, &config)) return kNoEvent;
    if ((accepts_ & kAcceptsBeaconConfig) == 0) {
      bump(&counters_.rejected_requests);
      send_ack_to(origin_, config.token, BN_ACK_RESULT_UNSUPPORTED, kAckNoField);
      return kNoEvent;
    }
    const uint8_t result = validate_beacon_config(config, &field_index);
    if (result != BN_ACK_RESULT_OK) {
      bump(&counters_.rejected_requests);
      send_ack_to(origin_, config.token, result, field_index);
      return kNoEvent;
    }
    requested_.beacon_config = config;
    waiting_ = kBeaconConfig;
    return kBeaconConfig;
  }
  if (payload[0] == BN_TYPE_CALIBRATION) {
    bn_calibration_t calibration;
    if (!bn_calibration_unpack(payload, len, &calibration)) return kNoEvent;
    if ((accepts_ & kAcceptsConfig) == 0) {
      bump(&counters_.rejected_requests);
      send_ack_to(origin_, calibration.token, BN_ACK_RESULT_UNSUPPORTED, kAckNoField);
      return kNoEvent;
    }
    const uint8_t result = validate_calibration(calibration, &field_index);
    if (result != BN_ACK_RESULT_OK) {
      bump(&counters_.rejected_requests);
      send_ack_to(origin_, calibration.token, result, field_index);
      return kNoEvent;
    }
    requested_.calibration = calibration;
    waiting_ = kCalibration;
    return kCalibration;
  }
  bump(&counters_.ignored_frames);  // e.g. our own RANGE echoed back by a loopback
  return kNoEvent;
}

bool HostLink::ack_request(uint8_t result, uint8_t field_index) {
  const Event answered = waiting_;
  waiting_ = kNoEvent;
  if (answered == kNoEvent) return false;
  uint16_t token = requested_.beacon_config.token;
  if (answered == kConfig) token = requested_.config.token;
  if (answered == kCalibration) token = requested_.calibration.token;
  if (result != BN_ACK_RESULT_OK) {
    bump(&counters_.rejected_requests);
  } else if (answered == kConfig) {
    config_ = requested_.config;
  } else if (answered == kBeaconConfig) {
    beacon_config_ = requested_.beacon_config;
  }
  return send_ack_to(origin_, token, result, field_index);
}

bool HostLink::write_payload(const uint8_t* payload, size_t len) {
  if (len == 0) return false;
  uint8_t wire[BN_FRAME_MAX_WIRE_LEN];
  const size_t wire_len = bn_frame_encode(payload, len, wire, sizeof wire);
  if (wire_len == 0) return false;
  if (serial_.write(wire, wire_len) != wire_len) {
    bump(&counters_.tx_overflows);
    return false;
  }
  return true;
}

bool HostLink::write_can(const bn_can_frame_t* frames, size_t count) {
  if (count == 0) return false;
  bool all_sent = true;
  for (size_t i = 0; i < count; ++i) {
    if (!can_->send(frames[i].id, frames[i].data, frames[i].len)) {
      bump(&counters_.can_tx_failures);
      all_sent = false;
    }
  }
  return all_sent;
}

void HostLink::emit_range(const bn_range_t& range) {
  send_range(range);
}

void HostLink::emit_range_timeout(const bn_range_timeout_t& timeout) {
  send_range_timeout(timeout);
}

bool HostLink::send_range(const bn_range_t& range) {
  uint8_t payload[BN_RANGE_PAYLOAD_LEN];
  bool ok = write_payload(payload, bn_range_pack(&range, payload, sizeof payload));
  if (can_ != 0) {
    bn_can_frame_t frames[BN_CAN_RANGE_PARTS];
    ok = write_can(frames, bn_can_pack_range(&range, can_base_id_, frames, BN_CAN_RANGE_PARTS)) &&
         ok;
  }
  return ok;
}

bool HostLink::send_range_timeout(const bn_range_timeout_t& timeout) {
  uint8_t payload[BN_RANGE_TIMEOUT_PAYLOAD_LEN];
  bool ok = write_payload(payload, bn_range_timeout_pack(&timeout, payload, sizeof payload));
  if (can_ != 0) {
    bn_can_frame_t frames[BN_CAN_RANGE_TIMEOUT_PARTS];
    ok = write_can(frames, bn_can_pack_range_timeout(&timeout, can_base_id_, frames,
                                                     BN_CAN_RANGE_TIMEOUT_PARTS)) &&
         ok;
  }
  return ok;
}

bool HostLink::send_odometry(const bn_odometry_t& odometry) {
  uint8_t payload[BN_ODOMETRY_PAYLOAD_LEN];
  bool ok = write_payload(payload, bn_odometry_pack(&odometry, payload, sizeof payload));
  if (can_ != 0) {
    bn_can_frame_t frames[BN_CAN_ODOMETRY_PARTS];
    ok = write_can(frames,
                   bn_can_pack_odometry(&odometry, can_base_id_, frames, BN_CAN_ODOMETRY_PARTS)) &&
         ok;
  }
  return ok;
}

bool HostLink::send_status(bn_status_t status) {
  status.protocol_fingerprint = BN_PROTOCOL_FINGERPRINT;
  // Both request links' decoders (serial and CAN) count together.
  const bn_stream_counters_t& serial = decoder_.counters;
  bn_stream_counters_t none = {};
  const bn_stream_counters_t& can = can_requests_ != 0 ? can_requests_->decoder.counters : none;
  status.rx_crc_errors = saturated_sum(serial.crc, can.crc);
  status.rx_cobs_errors = saturated_sum(serial.cobs, can.cobs);
  // Frames too short for type + CRC are length errors too, seen from the host.
  status.rx_length_errors = saturated_sum(saturated_sum(serial.length, serial.short_frames),
                                          saturated_sum(can.length, can.short_frames));
  status.rx_unknown_type = saturated_sum(serial.unknown_type, can.unknown_type);
  if (can_ != 0) status.flags = static_cast<uint8_t>(status.flags | BN_STATUS_FLAGS_CAN_ENABLED);
  uint8_t payload[BN_STATUS_PAYLOAD_LEN];
  bool ok = write_payload(payload, bn_status_pack(&status, payload, sizeof payload));
  if (can_ != 0) {
    bn_can_frame_t frames[BN_CAN_STATUS_PARTS];
    ok =
        write_can(frames, bn_can_pack_status(&status, can_base_id_, frames, BN_CAN_STATUS_PARTS)) &&
        ok;
  }
  return ok;
}

bool HostLink::send_log(uint8_t level, const FlashText* text) {
  return send_log_numbers(level, text, nullptr, 0);
}

bool HostLink::send_log_numbers(uint8_t level, const FlashText* text, const uint16_t* values,
                                uint8_t count) {
  bn_log_t log;
  log.level = level;
  size_t len = 0;
  while (len < sizeof log.text - 1 && flash_text_char(text, len) != '\0') ++len;
  // Cut before a character that does not fit whole: if the first byte left out is a UTF-8
  // continuation byte (10xxxxxx), the character it belongs to started inside the kept bytes.
  while (len > 0 && (static_cast<uint8_t>(flash_text_char(text, len)) & 0xC0u) == 0x80u) --len;
  for (size_t i = 0; i < len; ++i) log.text[i] = flash_text_char(text, i);
  for (uint8_t n = 0; n < count; ++n) {
    char digits[5];  // 65535 at most
    uint8_t ndigits = 0;
    uint16_t value = values[n];
    do {
      digits[ndigits++] = static_cast<char>('0' + value % 10u);
      value = static_cast<uint16_t>(value / 10u);
    } while (value != 0);
    if (len + 1 + ndigits > sizeof log.text - 1) break;  // not whole: leave it out
    log.text[len++] = ' ';
    while (ndigits > 0) log.text[len++] = digits[--ndigits];
  }
  log.text[len] = '\0';
  uint8_t payload[BN_LOG_PAYLOAD_MAX_LEN];
  return write_payload(payload, bn_log_pack(&log, payload, sizeof payload));
}

bool HostLink::send_ack(uint16_t token, uint8_t result, uint8_t field_index) {
  return send_ack_to(kFromSerial, token, result, field_index);
}

bool HostLink::send_ack_to(Origin origin, uint16_t token, uint8_t result, uint8_t field_index) {
  bn_ack_t ack;
  ack.token = token;
  ack.result = result;
  ack.field_index = field_index;
  if (origin == kFromCan && can_ != 0) {
    bn_can_frame_t frames[BN_CAN_ACK_PARTS];
    return write_can(frames, bn_can_pack_ack(&ack, can_base_id_, frames, BN_CAN_ACK_PARTS));
  }
  uint8_t payload[BN_ACK_PAYLOAD_LEN];
  return write_payload(payload, bn_ack_pack(&ack, payload, sizeof payload));
}

}  // namespace bn
