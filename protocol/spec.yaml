# beaconnav protocol: the single source of truth for every radio payload, host-link frame and
# CAN mapping. C (firmware/lib/protocol/bn_protocol.*), Python (host/beaconnav/protocol/_spec.py)
# and protocol/README.md are generated from this file by `make generate`; `make test` fails when
# they drift. Changing a message here changes the protocol fingerprint carried in STATUS, so an
# old board and a new host refuse each other loudly instead of misreading.
#
# Field types: u8 u16 u32 i8 i16 i32 (little-endian on every wire), `count: N` for a fixed
# array, `frac_bits: F` for fixed point (wire integer / 2^F is the value), `str` with `max_len`
# (UTF-8, occupies the rest of the payload). Names carry their units.
protocol_version: 1

# ---------------------------------------------------------------------------- constants
# Timing and physics constants that the firmware, the host and the docs share. Generated into
# firmware/lib/protocol/bn_constants.h as BN_<GROUP>_<NAME> (e.g. BN_TIMING_GUARD_US) and into
# host/beaconnav/protocol/constants.py as <GROUP>_<NAME> (e.g. TIMING_GUARD_US), with each doc
# line, and tabulated in protocol/README.md. Every name ends in its unit. Code never repeats a
# value from here: it uses the generated symbol (tests/protocol/test_no_hand_copies.py looks).
#
# Not in the fingerprint. The fingerprint protects the meaning of bytes between the robot board
# and the host, which is all it is ever compared across (STATUS); beacons never send it. None of
# these values changes how a host decodes a frame: they are behaviour (when to ping, how long to
# listen, which c(T)), and a board and host built from different values still read each other's
# bytes correctly. Behaviour is pinned by the firmware and host tests instead. The meaning of
# wire values (enums such as LOG_LEVEL, flag bits) is in the fingerprint.
#
# `derived` values are computed by the generator (protocol/gen/derived.py) from the ones above,
# with the same integer arithmetic as the firmware; the firmware recomputes them as constexpr and
# a static_assert plus a native test pin that both agree.
constants:
  timing:
    beacon_burst_latency_us:
      value: 800
      doc: Beacon RX_DR interrupt to the rising edge of the SRF04 TRIG pulse. Fixed by a timer
        compare on the beacon, long enough to read the payload over SPI and check the id.
    trigger_pulse_us:
      value: 10
      doc: SRF04 TRIG pulse width (datasheet minimum 10 us); the burst starts on the falling edge.
    radio_tx_settle_us:
      value: 130
      doc: nRF24L01+ standby-II to TX settling (datasheet Tstby2a, PLL lock) before the first bit
        goes on air; part of the TX allowance.
    tx_allowance_us:
      value: 500
      doc: Time the robot allows from handing PING to the radio to its TX_DS interrupt in the
        minimum cycle (radio_tx_settle_us + about 100 us of PING on air at 1 Mbit/s + margin).
    capture_margin_us:
      value: 1000
      doc: Added to the capture window for the SRF04's internal delays and calibration offsets.
    capture_settle_us:
      value: 100
      doc: Wait after the capture window closes before deciding, so an edge latched just inside
        the window by the capture interrupt is already queued.
    guard_us:
      value: 10000
      doc: Quiet time after a capture window before the next ping, so reverberation from the
        previous burst (a few metres of room echo) has died out.
    receiver_trigger_interval_us:
      value: 50000
      doc: Shortest time between two triggers of the robot's SRF04 receiver. Devantech's SRF04
        documentation asks for at least 50 ms between triggers (the module times out after ~36 ms
        when it hears nothing, and ignores triggers until then); the robot never pings faster.
    default_slot_us:
      value: 50000
      doc: Time per ping when CONFIG.slot_us is 0. Must be at least derived min_cycle_us (the
        generator refuses a spec where it is not); eight beacons in round robin at this slot give
        1e6 / (8 * default_slot_us) fixes per beacon per second.
    slot_min_us:
      value: 5000
      doc: Shortest CONFIG.slot_us a board accepts (a slot below the minimum cycle is accepted
        and stretched to it).
    slot_max_us:
      value: 65000
      doc: Longest CONFIG.slot_us a board accepts (fits the u16 field with room to spare).
  sound:
    speed_0c_mm_per_s:
      value: 331300
      doc: "Speed of sound in dry air at 0 C. c(T) = speed_0c * sqrt(1 + T / zero_celsius), about
        +0.6 m/s per degree near room temperature."
    zero_celsius_cC:
      value: 27315
      doc: 0 C in kelvin, in hundredths of a degree (273.15 K), the T0 of c(T).
    design_temperature_cC:
      value: -1000
      doc: Coldest (slowest-sound) temperature the ping cycle is planned for. The minimum cycle
        sizes its capture window at c(design temperature), so the ranging rate does not change
        with the measured temperature; below it the cycle stretches.
    default_temperature_cC:
      value: 2000
      doc: Temperature for c(T) when the robot has neither a sensor reading nor a host override.
    temperature_min_cC:
      value: -4000
      doc: Lowest temperature c(T) is evaluated at (lower readings are clamped) and lowest
        CONFIG.temperature_override_cC accepted.
    temperature_max_cC:
      value: 8500
      doc: Highest temperature c(T) is evaluated at (higher readings are clamped) and highest
        CONFIG.temperature_override_cC accepted.
  range:
    capture_max_mm:
      value: 6000
      doc: Longest range the robot listens for. Sets the capture window and the default gate
        (a longer one is a TOO_FAR timeout), so it is also the longest range a host ever
        receives (the localiser's z_max).
    coverage_default_mm:
      value: 3000
      doc: Default planned coverage radius of one beacon for placement and deployment files
        (the SRF04's reliable range per Devantech, see docs/placement.md). A deployment may set
        its own; the board never reports a range beyond capture_max_mm whatever it says.
  link:
    host_baud:
      value: 115200
      doc: UART baud rate of the robot board's USB host link and of the beacon's FTDI header.
  analog:
    bandgap_nominal_mV:
      value: 1100
      doc: The ATmega's internal bandgap reference, nominal. The boards measure AVCC against it
        (AVCC = bandgap * 1024 / counts) for the TMP36 and the beacon's supply divider; a board
        whose own bandgap was measured stores it (CALIBRATION.bandgap_mV), otherwise this.
    bandgap_min_mV:
      value: 1000
      doc: Lowest bandgap voltage the ATmega328P/1280/2560 datasheets allow, and the lowest
        CALIBRATION.bandgap_mV accepted.
    bandgap_max_mV:
      value: 1200
      doc: Highest bandgap voltage the datasheets allow, and the highest
        CALIBRATION.bandgap_mV accepted.

radio:
  # nRF24L01+ payloads: hardware CRC-16 on, auto-ack off on every pipe (a retried PING would start
  # the clock late by 250 us steps), static payloads: each payload is sent zero padded to the
  # longest radio message's length (firmware/boards/bn_board_config.h BN_RADIO_PAYLOAD_WIDTH).
  max_payload: 32
  messages:
    PING:
      id: 0x41
      direction: robot_to_beacon
      doc: Robot asks one beacon to fire. The robot's TX_DS interrupt for this packet starts its
        time-of-flight clock.
      fields:
        - {name: beacon_id, type: u8, doc: "addressed beacon (1..254; 255 all)"}
        - {name: robot_id, type: u8, doc: sender}
        - {name: seq, type: u16, doc: robot-wide ping counter}
    SYNC:
      id: 0x42
      direction: beacon_to_robot
      doc: The beacon's reply after its burst, carrying its health. Informational; ranging does
        not wait for it.
      fields:
        - {name: beacon_id, type: u8}
        - {name: robot_id, type: u8}
        - {name: seq, type: u16, doc: echoes PING.seq}
        - {name: supply_mv, type: u16, doc: measured supply voltage}
        - {name: fw_version, type: u16, doc: major << 8 | minor}
        - {name: status, type: u8, doc: "bit0 config from defaults, bit1 brown-out reset seen, bit2 watchdog reset seen"}
    BROADCAST:
      id: 0x43
      direction: beacon_to_all
      doc: Reserved for the later many-robot mode, in which beacons fire on their own schedule
        and every robot listens.
      fields:
        - {name: beacon_id, type: u8}
        - {name: seq, type: u16, doc: beacon-local burst counter}
        - {name: burst_delay_us, type: u16, doc: time from this packet's TX_DS to the burst}
        - {name: supply_mv, type: u16}
        - {name: fw_version, type: u16}

host_link:
  # Serial framing: COBS(payload || crc16_le) || 0x00. crc16 is CRC-16/CCITT-FALSE over the
  # payload. payload = type byte || fields.
  max_payload: 64
  messages:
    RANGE:
      id: 0x01
      direction: robot_to_host
      doc: One measured range.
      fields:
        - {name: t_us, type: u32, doc: robot clock at the ping's TX_DS (wraps at 2^32)}
        - {name: beacon_id, type: u8}
        - {name: seq, type: u16, doc: robot-wide ping counter (PING.seq)}
        - {name: tof_us, type: u32, frac_bits: 4, doc: time of flight after calibration}
        - {name: range_mm, type: u32, frac_bits: 4, doc: tof times c(T)}
        - {name: temperature_cC, type: i16, doc: temperature used for the speed of sound}
        - {name: flags, type: u8, doc: "RANGE_FLAGS bits"}
    RANGE_TIMEOUT:
      id: 0x02
      direction: robot_to_host
      doc: A ping that got no plausible burst in its capture window.
      fields:
        - {name: t_us, type: u32}
        - {name: beacon_id, type: u8}
        - {name: seq, type: u16}
        - {name: reason, type: u8, doc: "TIMEOUT_REASON value"}
    ODOMETRY:
      id: 0x03
      direction: robot_to_host
      doc: Motion since the previous ODOMETRY, in the robot frame, for bases that feed the board.
      fields:
        - {name: t_us, type: u32}
        - {name: dx_mm, type: i16}
        - {name: dy_mm, type: i16}
        - {name: dtheta_mrad, type: i16}
    STATUS:
      id: 0x04
      direction: robot_to_host
      doc: Sent once a second and on request. The host refuses a board whose fingerprint differs.
      fields:
        - {name: uptime_ms, type: u32}
        - {name: fw_version, type: u16, doc: major << 8 | minor}
        - {name: reset_cause, type: u8, doc: "MCUSR at start: bit0 power-on, bit1 external, bit2 brown-out, bit3 watchdog"}
        - {name: flags, type: u8, doc: "STATUS_FLAGS bits"}
        - {name: protocol_fingerprint, type: u32}
        - {name: rx_crc_errors, type: u16, doc: saturating counters from here on}
        - {name: rx_cobs_errors, type: u16}
        - {name: rx_length_errors, type: u16}
        - {name: rx_unknown_type, type: u16}
        - {name: radio_tx_failures, type: u16}
        - {name: range_timeouts, type: u16}
    LOG:
      id: 0x05
      direction: robot_to_host
      doc: A short human-readable message.
      fields:
        - {name: level, type: u8, doc: "LOG_LEVEL value"}
        - {name: text, type: str, max_len: 48}
    ACK:
      id: 0x06
      direction: robot_to_host
      doc: Answer to CONFIG or BEACON_CONFIG.
      fields:
        - {name: token, type: u16, doc: echoes the request's token}
        - {name: result, type: u8, doc: "ACK_RESULT value"}
        - {name: field_index, type: u8, doc: "index of the offending field in the request, 255 none"}
    CONFIG:
      id: 0x10
      direction: host_to_robot
      doc: Schedule, temperature override and start/stop. Applied whole or not at all.
      fields:
        - {name: token, type: u16}
        - {name: action, type: u8, doc: "0 apply, 1 apply and start, 2 stop, 3 send STATUS"}
        - {name: temperature_override_cC, type: i16, doc: "-32768 = measure (no override); else constants sound temperature_min_cC..temperature_max_cC"}
        - {name: slot_us, type: u16, doc: "time per ping, 0 = default (constants timing default_slot_us); else slot_min_us..slot_max_us. A slot shorter than the board's minimum cycle (constants timing min_cycle_us, derived; never below the SRF04 trigger interval) is stretched to it"}
        - {name: beacon_ids, type: u8, count: 8, doc: "round-robin order; 0 = unused slot"}
    BEACON_CONFIG:
      id: 0x11
      direction: host_to_beacon
      doc: Over a beacon's serial port once flashed; stored in EEPROM.
      fields:
        - {name: token, type: u16}
        - {name: beacon_id, type: u8, doc: 1..254}
        - {name: latency_trim_us, type: i16, doc: "per-unit trim of the burst latency, -500..500 (the burst then leaves 300..1300 us after the PING's RX_DR)"}
    CALIBRATION:
      id: 0x12
      direction: host_to_robot
      doc: The robot's range calibration, gates and ADC reference, as `beaconnav calibrate` fits
        them. Checked whole, applied and stored in EEPROM whole, then ACKed (BAD_VALUE names the
        first offending field; nothing changes then).
      fields:
        - {name: token, type: u16}
        - {name: offset_us, type: i32, frac_bits: 4, doc: "time-of-flight offset subtracted before conversion, -10000..10000"}
        - {name: scale, type: u32, frac_bits: 16, doc: "range = c(T) * (tof - offset) * scale; 0.5..2.0"}
        - {name: min_range_mm, type: u16, doc: "shorter ranges are rejected; below max_range_mm"}
        - {name: max_range_mm, type: u16, doc: "longer ranges are rejected"}
        - {name: max_jitter_mm, type: u16, doc: "0 = no jitter gate"}
        - {name: max_speed_mm_per_s, type: u16, doc: "the jitter allowance grows by this per second"}
        - {name: median_window, type: u8, doc: "1 = off, else 3 or 5"}
        - {name: bandgap_mV, type: u16, doc: "this board's 1.1 V bandgap, for AVCC (TMP36); constants analog bandgap_min_mV..bandgap_max_mV"}

  bitfields:
    RANGE_FLAGS:
      TEMPERATURE_MEASURED: 0x01
      TEMPERATURE_OVERRIDE: 0x02
      TEMPERATURE_DEFAULT: 0x04
      ECHO_IGNORED: 0x08
      MEDIAN_FILTERED: 0x10
      JITTER_SUSPECT: 0x20
    STATUS_FLAGS:
      CONFIG_DEFAULTS: 0x01
      RUNNING: 0x02
      TEMPERATURE_SENSOR_OK: 0x04
      CAN_ENABLED: 0x08
  enums:
    TIMEOUT_REASON:
      NO_BURST: 0
      TOO_NEAR: 1
      TOO_FAR: 2
      RADIO_TX_FAILED: 3
      JITTER_GATE: 4
    ACK_RESULT:
      OK: 0
      BAD_LENGTH: 1
      BAD_VALUE: 2
      UNSUPPORTED: 3
    LOG_LEVEL:
      DEBUG: 0
      INFO: 1
      WARNING: 2
      ERROR: 3

can:
  # Classic CAN, 11-bit identifiers: id = base_id + offset. A message that does not fit one
  # 8-byte frame is sent as consecutive parts (lowest offset first); each later part repeats
  # the `key` fields so a receiver can pair them. Default base id 0x180.
  default_base_id: 0x180
  # Requests (CONFIG, CALIBRATION) from the host to the robot, as the serial link's own frames
  # (COBS(payload || crc16_le) || 0x00, byte for byte) cut into consecutive CAN frames of up to
  # 8 bytes on base_id + this offset. A request is applied whole or not at all, and CONFIG's
  # 15 bytes with its 8-slot array fit no keyed parts: the frame's CRC-16 guards the whole
  # request across CAN frames, so a lost or foreign frame costs the request, never splices it.
  # The robot answers a request that came over CAN with ACK over CAN (below), one over serial
  # over serial.
  request_stream_offset: 12
  messages:
    RANGE:
      key: [seq]
      parts:
        - {offset: 0, fields: [t_us, beacon_id, seq, flags]}
        - {offset: 1, fields: [seq, tof_us, temperature_cC]}
        - {offset: 2, fields: [seq, range_mm]}
    RANGE_TIMEOUT:
      key: []
      parts:
        - {offset: 3, fields: [t_us, beacon_id, seq, reason]}
    ODOMETRY:
      key: [t_us]
      parts:
        - {offset: 4, fields: [t_us, dx_mm, dy_mm]}
        - {offset: 5, fields: [t_us, dtheta_mrad]}
    STATUS:
      key: [uptime_ms]
      parts:
        - {offset: 6, fields: [uptime_ms, fw_version, reset_cause, flags]}
        - {offset: 7, fields: [uptime_ms, protocol_fingerprint]}
        - {offset: 8, fields: [uptime_ms, rx_crc_errors, rx_cobs_errors]}
        - {offset: 9, fields: [uptime_ms, rx_length_errors, rx_unknown_type]}
        - {offset: 10, fields: [uptime_ms, radio_tx_failures, range_timeouts]}
    ACK:
      key: []
      parts:
        - {offset: 11, fields: [token, result, field_index]}
