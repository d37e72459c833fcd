// Probe for tests/boards/test_timer_adapters.py: the beacon's real Timer 1 adapter alone. Each
// captured radio-IRQ edge is printed ("irq <us> <frac_q4> <armed>") and a burst is scheduled at
// the protocol's latency after it, as beacon_node does.
#include <Arduino.h>

#include "beacon_timer1.h"
#include "bn_protocol.h"

bn_beacon::Timer1 g_timer;

void setup() {
  Serial.begin(BN_LINK_HOST_BAUD);
  g_timer.begin();
  Serial.println("ready");
}

void loop() {
  uint32_t irq_us = 0;
  uint8_t frac_q4 = 0;
  if (g_timer.take(&irq_us, &frac_q4)) {
    const bool armed = g_timer.schedule_burst(irq_us + BN_TIMING_BEACON_BURST_LATENCY_US);
    Serial.print("irq ");
    Serial.print(irq_us);
    Serial.print(' ');
    Serial.print(frac_q4);
    Serial.print(' ');
    Serial.println(armed ? 1 : 0);
  }
}
