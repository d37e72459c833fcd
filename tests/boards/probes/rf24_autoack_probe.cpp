// RF24 1.5.0 used the way a sketch with auto-ack uses it, against hardware/sim's nRF24L01+ model
// (tests/boards/sim/test_nrf24_autoack.py). Built twice: PROBE_PTX for the robot's pins (CE D40,
// CSN D53, ATmega2560), which sends and prints each write()'s outcome on Serial; otherwise for
// a beacon's pins (CE D7, CSN D2, ATmega328P), a receiver with auto-ack on pipe 1.
// PROBE_DYNAMIC: dynamic payloads (where clones invert NO_ACK).
#include <Arduino.h>
#include <RF24.h>

#include "bn_constants.h"

namespace {

#if defined(PROBE_PTX)
RF24 g_radio(40, 53);
#else
RF24 g_radio(7, 2);
#endif

const uint8_t kListener[6] = "PROBE";
const uint8_t kNobody[6] = "NOONE";

#if defined(PROBE_PTX)
void report(const char* what, const uint8_t* address, bool multicast) {
  uint8_t payload[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  g_radio.openWritingPipe(address);
  const uint32_t start = micros();
  const bool ok = g_radio.write(payload, sizeof payload, multicast);
  const uint32_t took_us = micros() - start;
  Serial.print(what);
  Serial.print(' ');
  Serial.print(ok ? 1 : 0);
  Serial.print(' ');
  Serial.print(g_radio.getARC());
  Serial.print(' ');
  Serial.println(took_us);
  Serial.flush();
}
#endif

}  // namespace

void setup() {
  Serial.begin(BN_LINK_HOST_BAUD);
  if (!g_radio.begin()) {
    Serial.println("begin failed");
    return;
  }
  g_radio.setChannel(76);
  g_radio.setDataRate(RF24_1MBPS);
  g_radio.setAutoAck(true);
  g_radio.setRetries(2, 5);  // ARD (2 + 1) x 250 us, 5 retransmits
  g_radio.setPayloadSize(8);
#if defined(PROBE_DYNAMIC)
  g_radio.enableDynamicPayloads();
#endif
  g_radio.enableDynamicAck();
#if defined(PROBE_PTX)
  g_radio.stopListening();
  delay(200);  // the receiver listens by then
  report("nobody", kNobody, false);
  report("listener", kListener, false);
  report("nobody_noack", kNobody, true);
  report("listener_noack", kListener, true);
  Serial.println("done");
#else
  g_radio.openReadingPipe(1, kListener);
  g_radio.startListening();
#endif
}

void loop() {
#if !defined(PROBE_PTX)
  uint8_t buffer[32];
  while (g_radio.available()) g_radio.read(buffer, sizeof buffer);
#endif
}
