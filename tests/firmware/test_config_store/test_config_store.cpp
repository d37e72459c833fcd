// ConfigStore: EEPROM records with a CRC, two slots, safe defaults on anything doubtful.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "bn_config_store.h"
#include "bn_fakes.h"
#include "bn_frame.h"
#include "bn_wire.h"

namespace bn {
namespace {

const uint16_t kBase = 32;
// Record layout (docs/firmware-modules.md): 5 header bytes, 37 payload bytes, CRC-16 LE.
const size_t kRecordBytes = 44;
const size_t kScaleOffset = 5 + 7;

StoredConfig sample_config() {
  StoredConfig config = default_stored_config(12);
  config.latency_trim_us = -37;
  config.calibration.offset_us_q4 = -1234;
  config.calibration.scale_q16 = 65536 + 321;
  config.gates.min_range_mm = 150;
  config.gates.max_range_mm = 5500;
  config.gates.max_jitter_mm = 80;
  config.gates.max_speed_mm_per_s = 1200;
  config.gates.median_window = 3;
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) config.schedule.beacon_ids[i] = 0;
  config.schedule.beacon_ids[0] = 5;
  config.schedule.beacon_ids[2] = 9;
  config.schedule.slot_us = 41000;
  config.schedule.max_range_mm = 7000;
  config.schedule.guard_us = 12000;
  config.schedule.robot_id = 3;
  config.bandgap_mV = 1063;
  return config;
}

void expect_same(const StoredConfig& a, const StoredConfig& b) {
  EXPECT_EQ(a.beacon_id, b.beacon_id);
  EXPECT_EQ(a.latency_trim_us, b.latency_trim_us);
  EXPECT_EQ(a.calibration.offset_us_q4, b.calibration.offset_us_q4);
  EXPECT_EQ(a.calibration.scale_q16, b.calibration.scale_q16);
  EXPECT_EQ(a.gates.min_range_mm, b.gates.min_range_mm);
  EXPECT_EQ(a.gates.max_range_mm, b.gates.max_range_mm);
  EXPECT_EQ(a.gates.max_jitter_mm, b.gates.max_jitter_mm);
  EXPECT_EQ(a.gates.max_speed_mm_per_s, b.gates.max_speed_mm_per_s);
  EXPECT_EQ(a.gates.median_window, b.gates.median_window);
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) {
    EXPECT_EQ(a.schedule.beacon_ids[i], b.schedule.beacon_ids[i]) << int(i);
  }
  EXPECT_EQ(a.schedule.slot_us, b.schedule.slot_us);
  EXPECT_EQ(a.schedule.max_range_mm, b.schedule.max_range_mm);
  EXPECT_EQ(a.schedule.guard_us, b.schedule.guard_us);
  EXPECT_EQ(a.schedule.robot_id, b.schedule.robot_id);
  EXPECT_EQ(a.bandgap_mV, b.bandgap_mV);
}

class ConfigStoreTest : public ::testing::Test {
 protected:
  ConfigStoreTest() : defaults(default_stored_config(4)), store(eeprom, kBase) {}

  // Loads through a fresh store, as after a reset.
  bool load_after_reset(StoredConfig* out) {
    ConfigStore fresh(eeprom, kBase);
    const bool loaded = fresh.load(defaults, out);
    EXPECT_EQ(fresh.defaults_in_use(), !loaded);
    return loaded;
  }

  test::FakeStorage eeprom;
  StoredConfig defaults;
  ConfigStore store;
};

TEST_F(ConfigStoreTest, EmptyEepromGivesTheDefaultsAndSaysSo) {
  StoredConfig loaded = sample_config();
  EXPECT_FALSE(store.load(defaults, &loaded));
  EXPECT_TRUE(store.defaults_in_use());
  expect_same(loaded, defaults);
}

TEST_F(ConfigStoreTest, SavedConfigLoadsBackFieldForField) {
  ASSERT_TRUE(store.save(sample_config()));
  EXPECT_FALSE(store.defaults_in_use());
  StoredConfig loaded{};
  ASSERT_TRUE(load_after_reset(&loaded));
  expect_same(loaded, sample_config());
}

TEST_F(ConfigStoreTest, AnyCorruptByteInTheOnlyRecordGivesTheDefaults) {
  // Fixture: one saved record (slot 0).
  ASSERT_TRUE(store.save(sample_config()));
  const std::vector<uint8_t> good = eeprom.bytes;
  for (size_t i = 0; i < kRecordBytes; ++i) {
    // Test: one flipped bit, anywhere.
    eeprom.bytes = good;
    eeprom.bytes[kBase + i] ^= 0x10;
    StoredConfig loaded{};
    // Assert
    EXPECT_FALSE(load_after_reset(&loaded)) << "byte " << i;
    EXPECT_EQ(loaded.beacon_id, defaults.beacon_id);
  }
}

TEST_F(ConfigStoreTest, CorruptNewestRecordFallsBackToThePreviousSave) {
  StoredConfig first = sample_config();
  StoredConfig second = sample_config();
  second.schedule.slot_us = 50000;
  ASSERT_TRUE(store.save(first));   // slot 0
  ASSERT_TRUE(store.save(second));  // slot 1
  eeprom.bytes[kBase + kConfigSlotBytes + 20] ^= 0xFF;
  StoredConfig loaded{};
  ASSERT_TRUE(load_after_reset(&loaded));
  EXPECT_EQ(loaded.schedule.slot_us, 41000);
}

TEST_F(ConfigStoreTest, PowerCutDuringASaveKeepsThePreviousConfig) {
  // Fixture
  ASSERT_TRUE(store.save(sample_config()));
  StoredConfig next = sample_config();
  next.beacon_id = 99;
  // Test: the power goes 17 bytes into the next write.
  eeprom.cut_power_after_bytes = eeprom.bytes_written + 17;
  EXPECT_FALSE(store.save(next));
  // Assert
  StoredConfig loaded{};
  ASSERT_TRUE(load_after_reset(&loaded));
  EXPECT_EQ(loaded.beacon_id, 12);
}

TEST_F(ConfigStoreTest, NewestSaveWinsAcrossTheGenerationCounterWrap) {
  StoredConfig config = sample_config();
  for (int i = 0; i < 300; ++i) {
    config.schedule.slot_us = static_cast<uint16_t>(5000 + i);
    ASSERT_TRUE(store.save(config)) << i;
  }
  StoredConfig loaded{};
  ASSERT_TRUE(load_after_reset(&loaded));
  EXPECT_EQ(loaded.schedule.slot_us, 5299);
}

TEST_F(ConfigStoreTest, SavingAfterALoadContinuesTheSequence) {
  ASSERT_TRUE(store.save(sample_config()));
  ConfigStore after_reset(eeprom, kBase);
  StoredConfig loaded{};
  ASSERT_TRUE(after_reset.load(defaults, &loaded));
  loaded.schedule.slot_us = 60000;
  ASSERT_TRUE(after_reset.save(loaded));
  StoredConfig reloaded{};
  ASSERT_TRUE(load_after_reset(&reloaded));
  EXPECT_EQ(reloaded.schedule.slot_us, 60000);
}

TEST_F(ConfigStoreTest, RecordWithAGoodCrcButOutOfRangeValuesGivesTheDefaults) {
  // Fixture: a scale of 0 written with a correct CRC (an older or buggy firmware).
  ASSERT_TRUE(store.save(sample_config()));
  uint8_t* record = &eeprom.bytes[kBase];
  bn_put_u32(record + kScaleOffset, 0);
  bn_put_u16(record + kRecordBytes - 2, bn_crc16_ccitt_false(record, kRecordBytes - 2));
  // Test / Assert
  StoredConfig loaded{};
  EXPECT_FALSE(load_after_reset(&loaded));
  expect_same(loaded, defaults);
}

TEST_F(ConfigStoreTest, RecordOfAnotherLayoutVersionGivesTheDefaults) {
  ASSERT_TRUE(store.save(sample_config()));
  uint8_t* record = &eeprom.bytes[kBase];
  record[2] = kConfigLayoutVersion + 1;
  bn_put_u16(record + kRecordBytes - 2, bn_crc16_ccitt_false(record, kRecordBytes - 2));
  StoredConfig loaded{};
  EXPECT_FALSE(load_after_reset(&loaded));
}

TEST_F(ConfigStoreTest, InvalidConfigIsNotSaved) {
  StoredConfig config = sample_config();
  config.latency_trim_us = 501;
  EXPECT_FALSE(store.save(config));
  config = sample_config();
  for (uint8_t i = 0; i < kMaxScheduledBeacons; ++i) config.schedule.beacon_ids[i] = 0;
  EXPECT_FALSE(store.save(config));
  for (uint16_t bandgap_mV : {uint16_t{999}, uint16_t{1201}}) {
    config = sample_config();
    config.bandgap_mV = bandgap_mV;  // outside the ATmega's 1.0..1.2 V bandgap spread
    EXPECT_FALSE(store.save(config)) << bandgap_mV;
  }
  EXPECT_EQ(eeprom.writes, 0);
}

TEST_F(ConfigStoreTest, SaveThatDoesNotReadBackFailsAndKeepsTheOldRecord) {
  ASSERT_TRUE(store.save(sample_config()));
  eeprom.writes_fail = true;  // worn-out cells
  StoredConfig next = sample_config();
  next.beacon_id = 77;
  EXPECT_FALSE(store.save(next));
  eeprom.writes_fail = false;
  StoredConfig loaded{};
  ASSERT_TRUE(load_after_reset(&loaded));
  EXPECT_EQ(loaded.beacon_id, 12);
}

TEST_F(ConfigStoreTest, StoreStaysInsideItsTwoSlots) {
  ASSERT_TRUE(store.save(sample_config()));
  ASSERT_TRUE(store.save(sample_config()));
  for (size_t i = 0; i < eeprom.bytes.size(); ++i) {
    if (i >= kBase && i < kBase + kConfigStoreBytes) continue;
    ASSERT_EQ(eeprom.bytes[i], 0xFF) << "byte " << i;
  }
  EXPECT_LE(kRecordBytes, kConfigSlotBytes);
}

TEST(StoredConfigDefaults, DefaultsAreValidAndCarryTheBuildTimeBeaconId) {
  const StoredConfig config = default_stored_config(23);
  EXPECT_TRUE(stored_config_valid(config));
  EXPECT_EQ(config.beacon_id, 23);
  EXPECT_EQ(config.calibration.scale_q16, kUnitScaleQ16);
}

}  // namespace
}  // namespace bn
