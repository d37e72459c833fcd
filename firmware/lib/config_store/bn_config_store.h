// Beacon id, calibration and schedule in EEPROM, protected by a CRC.
//
// Layout: two slots of kConfigSlotBytes at base_address and base_address + kConfigSlotBytes.
// Each slot: magic "BN", layout version, generation counter, payload length, payload (explicit
// little-endian fields, not a struct image), CRC-16/CCITT-FALSE over everything before it.
// save() writes the older slot with the next generation and reads it back, so a power cut during
// a write leaves the other, complete slot in place. load() takes the valid slot with the newer
// generation; if neither slot is valid (empty EEPROM reads 0xFF, corrupt bytes fail the CRC, a
// record with out-of-range values fails validation) it returns the defaults it was given and
// defaults_in_use() is true (STATUS.flags CONFIG_DEFAULTS, SYNC.status bit0).
#ifndef BN_CONFIG_STORE_H
#define BN_CONFIG_STORE_H

#include <stdint.h>

#include "bn_analog.h"
#include "bn_hal.h"
#include "bn_ranging.h"
#include "bn_schedule.h"

namespace bn {

// BEACON_CONFIG.latency_trim_us: the burst leaves 800 + trim us after the PING's RX_DR, and the
// beacon needs well under 300 us of that to read the PING and arm its timer.
const int16_t kMaxLatencyTrimUs = 500;

struct StoredConfig {
  uint8_t beacon_id;             // beacon boards: 1..254
  int16_t latency_trim_us;       // beacon boards: -kMaxLatencyTrimUs..kMaxLatencyTrimUs
  RangeCalibration calibration;  // robot board
  RangeGates gates;              // robot board
  ScheduleConfig schedule;       // robot board
  uint16_t bandgap_mV;           // robot board: this chip's 1.1 V bandgap (bn_analog.h), 1000..1200
};

const uint16_t kConfigSlotBytes = 64;
const uint16_t kConfigStoreBytes = 2 * kConfigSlotBytes;  // EEPROM used from base_address
// 2: bandgap_mV added. A record of an older layout reads as invalid (defaults in use).
const uint8_t kConfigLayoutVersion = 2;

// Safe defaults: the given beacon id (the board passes -DBEACON_ID), no trim, unit calibration,
// default gates and schedule.
StoredConfig default_stored_config(uint8_t beacon_id);
// Range checks of every field (the same limits CONFIG / BEACON_CONFIG enforce).
bool stored_config_valid(const StoredConfig& config);

class ConfigStore {
 public:
  ConfigStore(Storage& storage, uint16_t base_address);
  // Fills *out from EEPROM, or with `defaults` (and defaults_in_use() = true). Returns true if
  // the EEPROM held a valid record.
  bool load(const StoredConfig& defaults, StoredConfig* out);
  // Writes `config` to the older slot and verifies it; false if invalid or the read-back differs
  // (the other slot is untouched then). A successful save clears defaults_in_use().
  bool save(const StoredConfig& config);
  bool defaults_in_use() const { return defaults_in_use_; }

 private:
  bool read_slot(uint8_t slot, StoredConfig* config, uint8_t* generation);
  Storage& storage_;
  uint16_t base_address_;
  uint8_t generation_;  // of the newest valid slot
  uint8_t newest_slot_;
  bool defaults_in_use_;
};

}  // namespace bn

#endif  // BN_CONFIG_STORE_H
