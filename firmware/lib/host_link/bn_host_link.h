// The board's link to the host computer: protocol frames out over the serial ByteLink (and, on
// a robot with the MCP2515, RANGE / RANGE_TIMEOUT / ODOMETRY / STATUS also over CAN), and
// CONFIG / CALIBRATION / BEACON_CONFIG in through the protocol library's stream decoder. With a
// CanBus, requests also come in over CAN: the serial link's frames, byte for byte, in CAN frames
// on base_id + BN_CAN_REQUEST_STREAM_OFFSET (protocol/spec.yaml `can`), through a decoder of
// their own. Every ACK goes back over the link its request came in on (ACK's CAN part for CAN).
//
// Incoming requests are validated here, whole: a request with any out-of-range field is answered
// with ACK{result = BAD_VALUE, field_index = that field's index in the spec} and is not handed
// on, so the board keeps its old configuration. A valid CONFIG (action 0 / 1) or BEACON_CONFIG
// is handed on un-ACKed: only the board knows whether it took it (the scheduler can refuse a
// schedule, an EEPROM write can fail), so the board answers it with ack_request() once it
// knows, and the host never hears OK for a request that changed nothing. Frames with a bad CRC
// or bad COBS never get this far: the decoder drops them and counts them (STATUS rx_*
// counters); nothing in them can be trusted, so they are not ACKed. A CONFIG / BEACON_CONFIG
// whose CRC is good but whose length is wrong (a host speaking another protocol version) is
// counted too and answered ACK{token, BAD_LENGTH, 255}.
#ifndef BN_HOST_LINK_H
#define BN_HOST_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "bn_can.h"
#include "bn_config_store.h"
#include "bn_frame.h"
#include "bn_flash_text.h"
#include "bn_hal.h"
#include "bn_protocol.h"
#include "bn_robot_scheduler.h"

namespace bn {

// ACK.field_index values: the field's position in protocol/spec.yaml (token is 0).
const uint8_t kConfigFieldAction = 1;
const uint8_t kConfigFieldTemperatureOverride = 2;
const uint8_t kConfigFieldSlot = 3;
const uint8_t kConfigFieldBeaconIds = 4;
const uint8_t kBeaconConfigFieldBeaconId = 1;
const uint8_t kBeaconConfigFieldLatencyTrim = 2;
const uint8_t kCalibrationFieldOffset = 1;
const uint8_t kCalibrationFieldScale = 2;
const uint8_t kCalibrationFieldMinRange = 3;
const uint8_t kCalibrationFieldMaxRange = 4;
const uint8_t kCalibrationFieldMedianWindow = 7;
const uint8_t kCalibrationFieldBandgap = 8;

const uint8_t kAckNoField = 255;

// CONFIG.action values.
const uint8_t kConfigActionApply = 0;
const uint8_t kConfigActionApplyAndStart = 1;
const uint8_t kConfigActionStop = 2;
const uint8_t kConfigActionSendStatus = 3;
const int16_t kNoTemperatureOverride = -32768;

// Returns BN_ACK_RESULT_OK, or BN_ACK_RESULT_BAD_VALUE with *field_index set. Actions 2 (stop)
// and 3 (send STATUS) carry no configuration: their other fields are not looked at.
uint8_t validate_config(const bn_config_t& config, uint8_t* field_index);
uint8_t validate_beacon_config(const bn_beacon_config_t& config, uint8_t* field_index);
uint8_t validate_calibration(const bn_calibration_t& calibration, uint8_t* field_index);
// (RobotScheduler::apply_config() applies a validated CONFIG.)

struct HostLinkCounters {
  uint16_t tx_overflows;       // serial write took fewer bytes than the frame (frame lost)
  uint16_t can_tx_failures;    // CAN controller refused a part
  uint16_t rejected_requests;  // CONFIG / BEACON_CONFIG answered with an error
  uint16_t ignored_frames;     // valid frames of a type a board does not take (e.g. RANGE)
};

// The state of the CAN request stream (a stream decoder and the CAN frame being read), kept
// outside HostLink so a board without CAN (the beacon: 2 KB of RAM) does not carry it.
struct CanRequestStream {
  bn_stream_decoder_t decoder;
  uint8_t frame[8];
  uint8_t len;
  uint8_t pos;
};

class HostLink : public RangeSink {
 public:
  enum Event : uint8_t {
    kNoEvent = 0,
    kConfig = 1,         // requested_config(): a validated CONFIG, action 0 or 1; not ACKed yet
    kStop = 2,           // CONFIG action 2 (ACK OK sent: stopping cannot fail)
    kStatusRequest = 3,  // CONFIG action 3 (ACK OK sent): send STATUS now
    kBeaconConfig = 4,   // requested_beacon_config(): a validated BEACON_CONFIG; not ACKed yet
    kCalibration = 5,    // requested_calibration(): a validated CALIBRATION; not ACKed yet
  };

  // Which requests this board takes; the other kind is answered ACK{UNSUPPORTED}.
  enum Accepts : uint8_t {
    kAcceptsConfig = 0x01,        // robot board: CONFIG and CALIBRATION
    kAcceptsBeaconConfig = 0x02,  // beacon board
  };

  // can may be null (serial only). can_base_id: 11-bit base id (BN_CAN_DEFAULT_BASE_ID).
  // can_requests: where requests over CAN are decoded; null = CAN carries outputs only.
  HostLink(ByteLink& serial, CanBus* can, uint16_t can_base_id, uint8_t accepts = kAcceptsConfig,
           CanRequestStream* can_requests = nullptr);

  // Reads every waiting byte, and returns at the first complete request (call again until
  // kNoEvent). Every ACK except the answer to kConfig / kBeaconConfig is sent from here.
  Event poll();
  // Where the request poll() just returned came from (its ACK goes back there).
  enum Origin : uint8_t { kFromSerial = 0, kFromCan = 1 };
  Origin request_origin() const { return origin_; }
  // The request poll() just returned kConfig / kBeaconConfig for. Answer it with ack_request()
  // before the next poll(): a request still unanswered then is dropped without an ACK (the host
  // times out), never answered with a guess.
  const bn_config_t& requested_config() const { return requested_.config; }
  const bn_beacon_config_t& requested_beacon_config() const { return requested_.beacon_config; }
  const bn_calibration_t& requested_calibration() const { return requested_.calibration; }
  // Sends the ACK for that request once the board has tried to apply it. result
  // BN_ACK_RESULT_OK makes it config() / beacon_config(); any other result (BAD_VALUE with the
  // refused field's index, or kAckNoField when the board cannot say which) keeps the old one and
  // counts in rejected_requests. Returns false if no request was waiting or the ACK was not sent.
  bool ack_request(uint8_t result, uint8_t field_index = kAckNoField);
  // The last request the board applied (unchanged by rejected or refused ones).
  const bn_config_t& config() const { return config_; }
  const bn_beacon_config_t& beacon_config() const { return beacon_config_; }

  // Frames out. Each returns false if the serial link (or CAN) did not take all of it. RANGE,
  // RANGE_TIMEOUT, ODOMETRY and STATUS go to CAN as well when a CanBus was given.
  void emit_range(const bn_range_t& range) override;
  void emit_range_timeout(const bn_range_timeout_t& timeout) override;
  bool send_range(const bn_range_t& range);
  bool send_range_timeout(const bn_range_timeout_t& timeout);
  bool send_odometry(const bn_odometry_t& odometry);
  // Fills protocol_fingerprint and the rx_* counters from this link's decoder; the caller sets
  // the rest (uptime, fw_version, reset_cause, flags, radio_tx_failures, range_timeouts).
  bool send_status(bn_status_t status);
  // level is a BN_LOG_LEVEL_* value; text (UTF-8, in flash: BN_FLASH_TEXT("...")) is cut to at most
  // 48 bytes, before a character that would not fit whole, so valid UTF-8 stays valid for the
  // host's strict decoder.
  bool send_log(uint8_t level, const FlashText* text);
  // The same with `count` numbers after the text, each as " <decimal>" ("AVCC, bandgap (mV):
  // 4987 1100"); a number that would not fit the 48 bytes whole is left out with the rest.
  bool send_log_numbers(uint8_t level, const FlashText* text, const uint16_t* values,
                        uint8_t count);
  bool send_ack(uint16_t token, uint8_t result, uint8_t field_index);

  const bn_stream_counters_t& rx_counters() const { return decoder_.counters; }
  const HostLinkCounters& counters() const { return counters_; }

 private:
  bool write_payload(const uint8_t* payload, size_t len);
  bool write_can(const bn_can_frame_t* frames, size_t count);
  // The next request byte from CAN (the rest of the last frame, then the next frame on the
  // request id); -1 when none waits.
  int read_can_byte();
  Event feed(bn_stream_decoder_t* decoder, uint8_t byte, Origin origin);
  Event handle_payload(const uint8_t* payload, size_t len);
  void answer_bad_length(const uint8_t* payload, size_t len);
  bool send_ack_to(Origin origin, uint16_t token, uint8_t result, uint8_t field_index);

  ByteLink& serial_;
  CanBus* can_;
  uint16_t can_base_id_;
  uint8_t accepts_;
  bn_stream_decoder_t decoder_;
  CanRequestStream* can_requests_;
  Origin origin_;  // of the request being handled (and of the one waiting for its ACK)
  bn_config_t config_;
  bn_beacon_config_t beacon_config_;
  // Only one request waits for its answer at a time: share the bytes (RAM is tight on the 328P).
  union Request {
    bn_config_t config;
    bn_beacon_config_t beacon_config;
    bn_calibration_t calibration;
  } requested_;
  Event waiting_;  // kConfig, kBeaconConfig, kCalibration, or kNoEvent (nothing waits for an ACK)
  HostLinkCounters counters_;
};

}  // namespace bn

#endif  // BN_HOST_LINK_H
