# Inputs for the golden vectors. `make vectors` turns these into protocol/vectors/ with the
# Python codec; the committed vector files are then the contract both codecs must meet, so a
# change to them in review is a wire-format change.
host_link:
  RANGE:
    - name: range_typical_2m_21C
      fields: {t_us: 123456789, beacon_id: 3, seq: 4242, tof_us: 5823.5, range_mm: 2000.0625, temperature_cC: 2100, flags: 1}
    - name: range_all_zero_every_byte_a_cobs_code
      fields: {t_us: 0, beacon_id: 0, seq: 0, tof_us: 0.0, range_mm: 0.0, temperature_cC: 0, flags: 0}
    - name: range_maxima
      fields: {t_us: 4294967295, beacon_id: 255, seq: 65535, tof_us: 268435455.9375, range_mm: 268435455.9375, temperature_cC: 32767, flags: 255}
    - name: range_negative_temperature
      fields: {t_us: 4294967000, beacon_id: 254, seq: 1, tof_us: 582.375, range_mm: 190.5, temperature_cC: -1000, flags: 9}
  RANGE_TIMEOUT:
    - name: timeout_no_burst
      fields: {t_us: 1000000, beacon_id: 7, seq: 300, reason: 0}
    - name: timeout_zero
      fields: {t_us: 0, beacon_id: 0, seq: 0, reason: 0}
  ODOMETRY:
    - name: odometry_forward_left_turn
      fields: {t_us: 50000, dx_mm: 25, dy_mm: -3, dtheta_mrad: 12}
    - name: odometry_extremes
      fields: {t_us: 4294967295, dx_mm: -32768, dy_mm: 32767, dtheta_mrad: -32768}
  STATUS:
    - name: status_healthy
      fields: {uptime_ms: 60000, fw_version: 256, reset_cause: 1, flags: 2, protocol_fingerprint: FINGERPRINT, rx_crc_errors: 0, rx_cobs_errors: 0, rx_length_errors: 0, rx_unknown_type: 0, radio_tx_failures: 0, range_timeouts: 3}
    - name: status_saturated_counters_defaults
      fields: {uptime_ms: 4294967295, fw_version: 65535, reset_cause: 12, flags: 1, protocol_fingerprint: 0, rx_crc_errors: 65535, rx_cobs_errors: 65535, rx_length_errors: 65535, rx_unknown_type: 65535, radio_tx_failures: 65535, range_timeouts: 65535}
  LOG:
    - name: log_empty_text
      fields: {level: 0, text: ""}
    - name: log_info
      fields: {level: 1, text: "beacon 4 silent for 10 s"}
    - name: log_max_length_utf8
      fields: {level: 3, text: "temperature sensor lost: using 20.00 °C default"}
  ACK:
    - name: ack_ok
      fields: {token: 513, result: 0, field_index: 255}
    - name: ack_bad_value_field_2
      fields: {token: 65535, result: 2, field_index: 2}
  CONFIG:
    - name: config_start_four_beacons
      fields: {token: 1, action: 1, temperature_override_cC: -32768, slot_us: 0, beacon_ids: [1, 2, 3, 4, 0, 0, 0, 0]}
    - name: config_override_minus_10C_eight_beacons
      fields: {token: 2, action: 0, temperature_override_cC: -1000, slot_us: 25000, beacon_ids: [8, 7, 6, 5, 4, 3, 2, 1]}
    - name: config_stop
      fields: {token: 3, action: 2, temperature_override_cC: -32768, slot_us: 0, beacon_ids: [0, 0, 0, 0, 0, 0, 0, 0]}
  BEACON_CONFIG:
    - name: beacon_config_id_12_trim_minus_15
      fields: {token: 9, beacon_id: 12, latency_trim_us: -15}
  CALIBRATION:
    - name: calibration_fitted_offset_and_scale
      fields: {token: 77, offset_us: -37.5625, scale: 1.0041046142578125, min_range_mm: 100, max_range_mm: 6000, max_jitter_mm: 0, max_speed_mm_per_s: 2000, median_window: 1, bandgap_mV: 1087}
    - name: calibration_negative_extremes
      fields: {token: 65535, offset_us: -10000.0, scale: 0.5, min_range_mm: 0, max_range_mm: 65535, max_jitter_mm: 65535, max_speed_mm_per_s: 65535, median_window: 5, bandgap_mV: 1000}
radio:
  PING:
    - name: ping_beacon_3
      fields: {beacon_id: 3, robot_id: 1, seq: 4242}
    - name: ping_broadcast_id
      fields: {beacon_id: 255, robot_id: 0, seq: 65535}
  SYNC:
    - name: sync_5v
      fields: {beacon_id: 3, robot_id: 1, seq: 4242, supply_mv: 4980, fw_version: 256, status: 0}
  BROADCAST:
    - name: broadcast_reserved
      fields: {beacon_id: 9, seq: 17, burst_delay_us: 800, supply_mv: 3300, fw_version: 256}
can:
  base_ids: [0x180, 0x7F0]
  cases: [range_typical_2m_21C, range_negative_temperature, timeout_no_burst, odometry_forward_left_turn, status_healthy, ack_bad_value_field_2]
