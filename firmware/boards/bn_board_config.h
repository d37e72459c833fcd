// Settings both boards must agree on that are not part of protocol/spec.yaml's payloads: the
// nRF24 air settings. Change them on both boards at once. (The host-link baud rate is the spec's
// BN_LINK_HOST_BAUD.)
#ifndef BN_BOARD_CONFIG_H
#define BN_BOARD_CONFIG_H

#include <stdint.h>

#include "bn_protocol.h"

// The site's channel (2400 + n MHz) and 5-byte address come from firmware/build_flags.py
// (RADIO_CHANNEL, RADIO_ADDRESS in the environment; defaults channel 76 and "BNAV1"), which
// refuses a channel outside the 2.4 GHz ISM band (n > 83). One installation uses one pair for
// the robot and all its beacons; a neighbouring installation uses another.
#if !defined(BN_RADIO_CHANNEL) || !defined(BN_RADIO_ADDRESS_BYTES)
#error "BN_RADIO_CHANNEL / BN_RADIO_ADDRESS_BYTES come from firmware/build_flags.py"
#endif

// 1 Mbit/s: a PING padded to the fixed width is ~150 us on air; the TX_DS/RX_DR skew between
// robot and beacon is a fixed part of the per-unit calibration offset, not jitter.
#define BN_RADIO_DATA_RATE RF24_1MBPS
#define BN_RADIO_PA_LEVEL RF24_PA_HIGH

// One shared address: every node hears every payload; the payload's type byte and beacon_id
// say who it is for. Auto-ack is off on every pipe (RF24 setAutoAck(false)) and payloads go out
// with a plain W_TX_PAYLOAD (writeFast without the multicast flag): nothing depends on the
// NO_ACK bit, which common clones (Si24R1) invert, no node ever answers with an ACK, and the
// sender never retransmits, so TX_DS comes once, right after the one transmission.
// Static payloads of one fixed width (the longest radio message, zero padded) instead of
// dynamic ones: dynamic payload length needs auto-ack on the pipe.
#define BN_RADIO_PAYLOAD_WIDTH BN_SYNC_PAYLOAD_LEN
static_assert(BN_PING_PAYLOAD_LEN <= BN_RADIO_PAYLOAD_WIDTH, "PING must fit the fixed width");
static_assert(BN_SYNC_PAYLOAD_LEN <= BN_RADIO_PAYLOAD_WIDTH, "SYNC must fit the fixed width");
static_assert(BN_BROADCAST_PAYLOAD_LEN <= BN_RADIO_PAYLOAD_WIDTH,
              "BROADCAST must fit the fixed width");
static_assert(BN_RADIO_PAYLOAD_WIDTH <= BN_RADIO_MAX_PAYLOAD, "nRF24 payloads are <= 32 bytes");

#endif  // BN_BOARD_CONFIG_H
