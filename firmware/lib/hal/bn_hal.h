// Hardware abstraction: the small interfaces the portable firmware modules are given.
//
// Board entry points (firmware/beacon, firmware/robot) implement these with Arduino/RF24/timer
// adapters; native tests implement them with fakes in tests/firmware/support/. Nothing here
// includes Arduino.h. All times are microseconds of a free-running 32-bit clock that wraps
// every 2^32 us (71.6 min): compare times only through differences, `(int32_t)(a - b)`.
#ifndef BN_HAL_H
#define BN_HAL_H

#include <stddef.h>
#include <stdint.h>

namespace bn {

// Monotonic microsecond clock (wraps at 2^32).
class Clock {
 public:
  virtual uint32_t now_us() = 0;

 protected:
  ~Clock() = default;
};

// nRF24L01+ radio, used without auto-ack for sync packets (see protocol/README.md timing).
class Radio {
 public:
  // Queue one payload for transmission without auto-ack. Returns false if the radio refused.
  // After the payload has left the air the adapter puts the radio back into receive mode.
  virtual bool send_no_ack(const uint8_t* payload, uint8_t len) = 0;
  // Time of the last TX_DS ("data sent") interrupt, latched by the board's ISR from the same
  // timer as the ultrasonic capture: whole us plus sixteenths (frac_q4 0..15). Returns false
  // until the payload queued by send_no_ack() has left the air.
  virtual bool last_tx_done(uint32_t* tx_done_us, uint8_t* frac_q4) = 0;
  // Take one received payload if any: copies at most `cap` bytes, sets `len`, and sets
  // `rx_irq_us` to the RX_DR interrupt time latched by the ISR. Returns false if none.
  virtual bool receive(uint8_t* payload, uint8_t cap, uint8_t* len, uint32_t* rx_irq_us) = 0;

 protected:
  ~Radio() = default;
};

// Beacon side: the SRF04 used as an emitter (a 10 us TRIG pulse starts an 8-cycle 40 kHz burst).
class UltrasonicEmitter {
 public:
  // Raise TRIG at trigger_at_us (the Clock's time base, the one rx_irq_us comes in) and drop it
  // BN_TIMING_TRIGGER_PULSE_US later, by a timer output compare, so main-loop jitter does not
  // reach the burst. Returns false and does nothing if trigger_at_us is already past or closer
  // than the adapter can arm (a few us); the core then skips this ping.
  virtual bool schedule_burst(uint32_t trigger_at_us) = 0;

 protected:
  ~UltrasonicEmitter() = default;
};

// Robot side: the SRF04 used as a receiver, its ECHO line on a timer input-capture pin
// (0.5 us ticks). arm() starts listening (called before every PING, also while armed; it may
// drop edges still queued); the ISR latches edge times.
class UltrasonicReceiver {
 public:
  virtual void arm() = 0;
  virtual void disarm() = 0;
  // Take the oldest captured arrival edge: whole us plus sixteenths (frac_q4 0..15; the
  // 0.5 us capture tick gives 0 or 8). Returns false if nothing was captured.
  virtual bool take_arrival(uint32_t* arrival_us, uint8_t* frac_q4) = 0;

 protected:
  ~UltrasonicReceiver() = default;
};

// Byte stream to the host computer (USB serial), carrying protocol frames.
class ByteLink {
 public:
  virtual size_t write(const uint8_t* data, size_t len) = 0;
  // Returns the next received byte (0..255), or -1 if none is waiting.
  virtual int read_byte() = 0;

 protected:
  ~ByteLink() = default;
};

// Non-volatile storage (EEPROM on both boards).
class Storage {
 public:
  virtual void read(uint16_t address, uint8_t* data, uint16_t len) = 0;
  virtual void write(uint16_t address, const uint8_t* data, uint16_t len) = 0;

 protected:
  ~Storage() = default;
};

// Hardware watchdog. The portable cores call kick() only from a healthy main loop (see
// BeaconNode::poll and RobotScheduler::poll), so a hung radio or a stopped timer ends in a reset.
class Watchdog {
 public:
  virtual void kick() = 0;

 protected:
  ~Watchdog() = default;
};

// Low-power idle between pings. The board maps idle() to the AVR's IDLE sleep mode: the timer
// behind Clock keeps running and any interrupt (radio IRQ, timer overflow) wakes the CPU. It must
// return at once if a radio interrupt is already pending (test the flag with interrupts off, then
// `sei; sleep` atomically), and the board must wake at least every 50 ms (a timer overflow does)
// so the watchdog gets its kick.
class Power {
 public:
  virtual void idle() = 0;

 protected:
  ~Power() = default;
};

// Beacon supply voltage (the divider on an ADC pin), in millivolts. Slow (an ADC conversion):
// the cores call it only outside time-critical sections.
class SupplyMonitor {
 public:
  virtual uint16_t supply_mV() = 0;

 protected:
  ~SupplyMonitor() = default;
};

// Classic CAN (MCP2515 on the robot board): one frame, 11-bit id, 0..8 data bytes. send()
// returns false if the controller had no free transmit buffer (the frame is dropped and counted
// by the caller). receive() takes the oldest received standard data frame (data: room for 8
// bytes); false when none waits. Extended, remote and error frames are not handed out.
class CanBus {
 public:
  virtual bool send(uint16_t id, const uint8_t* data, uint8_t len) = 0;
  virtual bool receive(uint16_t* id, uint8_t* data, uint8_t* len) = 0;

 protected:
  ~CanBus() = default;
};

}  // namespace bn

#endif  // BN_HAL_H
