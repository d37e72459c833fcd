#include "bn_config_store.h"

#include "bn_frame.h"
#include "bn_wire.h"

namespace bn {
namespace {

const uint8_t kMagic0 = 'B';
const uint8_t kMagic1 = 'N';
const uint8_t kHeaderBytes = 5;  // magic (2), layout version, generation, payload length
const uint8_t kPayloadBytes = 37;
const uint8_t kRecordBytes = kHeaderBytes + kPayloadBytes + 2;  // + CRC-16 (little-endian)

void encode_record(const StoredConfig& config, uint8_t generation, uint8_t* record) {
  record[0] = kMagic0;
  record[1] = kMagic1;
  record[2] = kConfigLayoutVersion;
  record[3] = generation;
  record[4] = kPayloadBytes;
  uint8_t* p = record + kHeaderBytes;
  p[0] = config.beacon_id;
  bn_put_u16(p + 1, static_cast<uint16_t>(config.latency_trim_us));
  bn_put_u32(p + 3, static_cast<uint32_t>(config.calibration.offset_us_q4));
  bn_put_u32(p + 7, config.calibration.scale_q16);
  bn_put_u16(p + 11, config.gates.min_range_mm);
  bn_put_u16(p + 13, config.gates.max_range_mm);
  bn_put_u16(p + 15, config.gates.max_jitter_mm);
  bn_put_u16(p + 17, config.gates.max_speed_mm_per_s);
  p[19] = config.gates.median_window;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) p[20 + i] = config.schedule.beacon_ids[i];
  bn_put_u16(p + 28, config.schedule.slot_us);
  bn_put_u16(p + 30, config.schedule.max_range_mm);
  bn_put_u16(p + 32, config.schedule.guard_us);
  p[34] = config.schedule.robot_id;
  bn_put_u16(p + 35, config.bandgap_mV);
  const uint16_t crc = bn_crc16_ccitt_false(record, kHeaderBytes + kPayloadBytes);
  bn_put_u16(record + kHeaderBytes + kPayloadBytes, crc);
}

// False if the header or CRC is wrong; does not range-check the values.
bool decode_record(const uint8_t* record, StoredConfig* config, uint8_t* generation) {
  if (record[0] != kMagic0 || record[1] != kMagic1 || record[2] != kConfigLayoutVersion ||
      record[4] != kPayloadBytes) {
    return false;
  }
  const uint16_t crc = bn_get_u16(record + kHeaderBytes + kPayloadBytes);
  if (crc != bn_crc16_ccitt_false(record, kHeaderBytes + kPayloadBytes)) return false;
  *generation = record[3];
  const uint8_t* p = record + kHeaderBytes;
  config->beacon_id = p[0];
  config->latency_trim_us = static_cast<int16_t>(bn_get_u16(p + 1));
  config->calibration.offset_us_q4 = static_cast<int32_t>(bn_get_u32(p + 3));
  config->calibration.scale_q16 = bn_get_u32(p + 7);
  config->gates.min_range_mm = bn_get_u16(p + 11);
  config->gates.max_range_mm = bn_get_u16(p + 13);
  config->gates.max_jitter_mm = bn_get_u16(p + 15);
  config->gates.max_speed_mm_per_s = bn_get_u16(p + 17);
  config->gates.median_window = p[19];
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) config->schedule.beacon_ids[i] = p[20 + i];
  config->schedule.slot_us = bn_get_u16(p + 28);
  config->schedule.max_range_mm = bn_get_u16(p + 30);
  config->schedule.guard_us = bn_get_u16(p + 32);
  config->schedule.robot_id = p[34];
  config->bandgap_mV = bn_get_u16(p + 35);
  return true;
}

// Generation counters wrap at 256: "newer" is a positive signed difference.
bool newer(uint8_t a, uint8_t b) {
  return static_cast<int8_t>(static_cast<uint8_t>(a - b)) > 0;
}

}  // namespace

StoredConfig default_stored_config(uint8_t beacon_id) {
  StoredConfig config;
  config.beacon_id = beacon_id;
  config.latency_trim_us = 0;
  config.calibration = default_range_calibration();
  config.gates = default_range_gates();
  config.schedule = default_schedule_config();
  config.bandgap_mV = kDefaultBandgap_mV;
  return config;
}

bool stored_config_valid(const StoredConfig& config) {
  if (config.beacon_id == 255) return false;
  if (config.latency_trim_us < -kMaxLatencyTrimUs || config.latency_trim_us > kMaxLatencyTrimUs) {
    return false;
  }
  if (config.calibration.offset_us_q4 < -kMaxOffsetUsQ4 ||
      config.calibration.offset_us_q4 > kMaxOffsetUsQ4) {
    return false;
  }
  if (config.calibration.scale_q16 < kMinScaleQ16 || config.calibration.scale_q16 > kMaxScaleQ16) {
    return false;
  }
  if (config.bandgap_mV < kMinBandgap_mV || config.bandgap_mV > kMaxBandgap_mV) return false;
  return range_gates_valid(config.gates) && schedule_config_valid(config.schedule);
}

ConfigStore::ConfigStore(Storage& storage, uint16_t base_address)
    : storage_(storage),
      base_address_(base_address),
      generation_(0),
      newest_slot_(1),
      defaults_in_use_(true) {}

bool ConfigStore::read_slot(uint8_t slot, StoredConfig* config, uint8_t* generation) {
  uint8_t record[kRecordBytes];
  storage_.read(static_cast<uint16_t>(base_address_ + slot * kConfigSlotBytes), record,
                kRecordBytes);
  return decode_record(record, config, generation) && stored_config_valid(*config);
}

bool ConfigStore::load(const StoredConfig& defaults, StoredConfig* out) {
  StoredConfig slot_config[2];
  uint8_t slot_generation[2] = {0, 0};
  const bool valid0 = read_slot(0, &slot_config[0], &slot_generation[0]);
  const bool valid1 = read_slot(1, &slot_config[1], &slot_generation[1]);
  if (!valid0 && !valid1) {
    *out = defaults;
    generation_ = 0;
    newest_slot_ = 1;  // the first save() goes to slot 0
    defaults_in_use_ = true;
    return false;
  }
  uint8_t slot = valid0 ? 0 : 1;
  if (valid0 && valid1 && newer(slot_generation[1], slot_generation[0])) slot = 1;
  *out = slot_config[slot];
  generation_ = slot_generation[slot];
  newest_slot_ = slot;
  defaults_in_use_ = false;
  return true;
}

bool ConfigStore::save(const StoredConfig& config) {
  if (!stored_config_valid(config)) return false;
  const uint8_t slot = static_cast<uint8_t>(newest_slot_ ^ 1u);
  const uint8_t generation = static_cast<uint8_t>(generation_ + 1u);
  uint8_t record[kRecordBytes];
  encode_record(config, generation, record);
  const uint16_t address = static_cast<uint16_t>(base_address_ + slot * kConfigSlotBytes);
  storage_.write(address, record, kRecordBytes);
  uint8_t readback[kRecordBytes];
  storage_.read(address, readback, kRecordBytes);
  for (uint8_t i = 0; i < kRecordBytes; ++i) {
    if (readback[i] != record[i]) return false;
  }
  newest_slot_ = slot;
  generation_ = generation;
  defaults_in_use_ = false;
  return true;
}

}  // namespace bn
