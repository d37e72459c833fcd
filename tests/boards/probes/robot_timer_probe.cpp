// Probe for tests/boards/test_timer_adapters.py: the robot board's real Timer 4/5 adapter alone.
// Arms the receiver once at 20 ms, then prints every captured radio-IRQ edge ("irq <us> <frac>")
// and every captured ECHO arrival ("arrival <us> <frac>").
#include <Arduino.h>

#include "bn_constants.h"
#include "robot_timers.h"

bn_robot::Timers g_timers;
bool g_armed = false;

void setup() {
  Serial.begin(BN_LINK_HOST_BAUD);
  g_timers.begin();
  Serial.println("ready");
}

void loop() {
  if (!g_armed && millis() >= 20) {
    g_timers.arm();
    g_armed = true;
    Serial.print("armed ");
    Serial.println(g_timers.busy_arms());
  }
  uint32_t us = 0;
  uint8_t frac_q4 = 0;
  if (g_timers.take(&us, &frac_q4)) {
    Serial.print("irq ");
    Serial.print(us);
    Serial.print(' ');
    Serial.println(frac_q4);
  }
  if (g_timers.take_arrival(&us, &frac_q4)) {
    Serial.print("arrival ");
    Serial.print(us);
    Serial.print(' ');
    Serial.println(frac_q4);
  }
}
