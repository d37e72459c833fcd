#include "frames.h"

#include <stdlib.h>

#include "bn_frame.h"
#include "bn_protocol.h"

struct sim_frame_reader {
  bn_stream_decoder_t decoder;
};

static size_t frame(const uint8_t* payload, size_t len, uint8_t* out, size_t cap) {
  return len == 0 ? 0 : bn_frame_encode(payload, len, out, cap);
}

size_t sim_frame_beacon_config(uint16_t token, uint8_t beacon_id, int16_t latency_trim_us,
                               uint8_t* out, size_t cap) {
  bn_beacon_config_t msg = {};
  msg.token = token;
  msg.beacon_id = beacon_id;
  msg.latency_trim_us = latency_trim_us;
  uint8_t payload[BN_HOST_LINK_MAX_PAYLOAD];
  return frame(payload, bn_beacon_config_pack(&msg, payload, sizeof payload), out, cap);
}

size_t sim_frame_config(uint16_t token, uint16_t slot_us, const uint8_t beacon_ids[8], uint8_t* out,
                        size_t cap) {
  bn_config_t msg = {};
  msg.token = token;
  msg.action = 1; /* apply and start */
  msg.temperature_override_cC = -32768;
  msg.slot_us = slot_us;
  for (int i = 0; i < 8; ++i) msg.beacon_ids[i] = beacon_ids[i];
  uint8_t payload[BN_HOST_LINK_MAX_PAYLOAD];
  return frame(payload, bn_config_pack(&msg, payload, sizeof payload), out, cap);
}

sim_frame_reader_t* sim_frame_reader_new(void) {
  sim_frame_reader_t* reader = static_cast<sim_frame_reader_t*>(calloc(1, sizeof *reader));
  if (reader != nullptr) bn_stream_init(&reader->decoder);
  return reader;
}

void sim_frame_reader_free(sim_frame_reader_t* reader) {
  free(reader);
}

int sim_frame_reader_feed_ack(sim_frame_reader_t* reader, uint8_t byte, uint16_t* token,
                              uint8_t* result) {
  if (!bn_stream_feed(&reader->decoder, byte)) return 0;
  bn_ack_t ack = {};
  if (!bn_ack_unpack(reader->decoder.payload, reader->decoder.payload_len, &ack)) return 0;
  *token = ack.token;
  *result = ack.result;
  return 1;
}
