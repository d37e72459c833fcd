// Test doubles for the HAL interfaces (firmware/lib/hal/bn_hal.h). Host-only: these may use the
// standard library. Time is injected: nothing here reads a real clock.
#ifndef BN_FAKES_H
#define BN_FAKES_H

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "bn_hal.h"

namespace bn {
namespace test {

// A clock that only moves when told to (optionally by a fixed step on every read).
class FakeClock : public Clock {
 public:
  explicit FakeClock(uint32_t start_us = 0) : now_us_(start_us) {}
  uint32_t now_us() override {
    const uint32_t now = now_us_;
    now_us_ += step_per_read_us_;
    return now;
  }
  uint32_t peek_us() const { return now_us_; }
  void set_us(uint32_t now_us) { now_us_ = now_us; }
  void advance_us(uint32_t delta_us) { now_us_ += delta_us; }
  void set_step_per_read_us(uint32_t step_us) { step_per_read_us_ = step_us; }

 private:
  uint32_t now_us_;
  uint32_t step_per_read_us_ = 0;
};

// True if `now_us` is at or after `at_us` on the wrapping 32-bit clock.
inline bool fake_time_reached(uint32_t now_us, uint32_t at_us) {
  return static_cast<int32_t>(now_us - at_us) >= 0;
}

struct RadioPacket {
  std::vector<uint8_t> payload;
  uint32_t at_us;  // when it was sent, or (received) the RX_DR time the ISR latched
};

// nRF24 stand-in. Received payloads become visible at their RX_DR time; a sent payload's TX_DS
// comes tx_airtime_us after send_no_ack() (never, when tx_done_enabled is false).
class FakeRadio : public Radio {
 public:
  explicit FakeRadio(FakeClock& clock) : clock_(clock) {}

  bool send_no_ack(const uint8_t* payload, uint8_t len) override {
    const uint32_t now = clock_.peek_us();
    if (refuse_sends) return false;
    RadioPacket packet{std::vector<uint8_t>(payload, payload + len), now};
    sent.push_back(packet);
    tx_pending_ = true;
    tx_done_at_us_ = now + tx_airtime_us;
    if (on_send) on_send(packet.payload, tx_done_at_us_);
    return true;
  }
  bool last_tx_done(uint32_t* tx_done_us, uint8_t* frac_q4) override {
    if (!tx_pending_ || !tx_done_enabled || !fake_time_reached(clock_.peek_us(), tx_done_at_us_)) {
      return false;
    }
    tx_pending_ = false;
    *tx_done_us = tx_done_at_us_;
    *frac_q4 = tx_done_frac_q4;
    return true;
  }
  bool receive(uint8_t* payload, uint8_t cap, uint8_t* len, uint32_t* rx_irq_us) override {
    if (inbox_.empty() || !fake_time_reached(clock_.peek_us(), inbox_.front().at_us)) return false;
    const RadioPacket packet = inbox_.front();
    inbox_.pop_front();
    const size_t n = packet.payload.size() < cap ? packet.payload.size() : cap;
    for (size_t i = 0; i < n; ++i) payload[i] = packet.payload[i];
    *len = static_cast<uint8_t>(n);
    *rx_irq_us = packet.at_us;
    return true;
  }

  // Queues a payload whose RX_DR interrupt happened at rx_irq_us (in time order, please).
  void deliver(const std::vector<uint8_t>& payload, uint32_t rx_irq_us) {
    inbox_.push_back(RadioPacket{payload, rx_irq_us});
  }
  size_t pending_rx() const { return inbox_.size(); }

  std::vector<RadioPacket> sent;
  bool refuse_sends = false;
  bool tx_done_enabled = true;
  uint32_t tx_airtime_us = 200;
  uint8_t tx_done_frac_q4 = 0;
  // Called on every accepted send with the payload and its TX_DS time (a simulated beacon).
  std::function<void(const std::vector<uint8_t>&, uint32_t)> on_send;

 private:
  FakeClock& clock_;
  std::deque<RadioPacket> inbox_;
  bool tx_pending_ = false;
  uint32_t tx_done_at_us_ = 0;
};

// SRF04 emitter stand-in: records when TRIG was scheduled for; refuses times already past or
// closer than min_lead_us, like a timer compare that cannot be armed in time.
class FakeUltrasonicEmitter : public UltrasonicEmitter {
 public:
  explicit FakeUltrasonicEmitter(FakeClock& clock) : clock_(clock) {}
  bool schedule_burst(uint32_t trigger_at_us) override {
    const uint32_t now = clock_.peek_us();
    if (static_cast<int32_t>(trigger_at_us - now) < static_cast<int32_t>(min_lead_us)) {
      ++refused;
      return false;
    }
    bursts_at_us.push_back(trigger_at_us);
    return true;
  }
  std::vector<uint32_t> bursts_at_us;
  uint32_t min_lead_us = 4;
  int refused = 0;

 private:
  FakeClock& clock_;
};

// SRF04 receiver on input capture: arrival edges scheduled by the test become visible at their
// time; an edge that is due while the receiver is disarmed is dropped when it is next polled
// (approximately a disabled capture interrupt).
class FakeUltrasonicReceiver : public UltrasonicReceiver {
 public:
  explicit FakeUltrasonicReceiver(FakeClock& clock) : clock_(clock) {}
  void arm() override {
    armed_ = true;
    ++arm_count;
  }
  void disarm() override { armed_ = false; }
  bool take_arrival(uint32_t* arrival_us, uint8_t* frac_q4) override {
    const uint32_t now = clock_.peek_us();
    while (!pending_.empty() && fake_time_reached(now, pending_.front().at_us)) {
      const Edge edge = pending_.front();
      pending_.pop_front();
      if (!armed_) continue;  // nobody listening: the edge is lost
      *arrival_us = edge.at_us;
      *frac_q4 = edge.frac_q4;
      return true;
    }
    return false;
  }
  // An edge at at_us + frac_q4/16 us (the capture has 0.5 us ticks: frac 0 or 8). Keep time order.
  void schedule_arrival(uint32_t at_us, uint8_t frac_q4) {
    Edge edge{at_us, frac_q4};
    auto it = pending_.end();
    while (it != pending_.begin() && static_cast<int32_t>((it - 1)->at_us - at_us) > 0) --it;
    pending_.insert(it, edge);
  }
  bool armed() const { return armed_; }
  int arm_count = 0;

 private:
  struct Edge {
    uint32_t at_us;
    uint8_t frac_q4;
  };
  FakeClock& clock_;
  std::deque<Edge> pending_;
  bool armed_ = false;
};

// Serial port: bytes the test queues for the firmware, and everything the firmware wrote.
class FakeByteLink : public ByteLink {
 public:
  size_t write(const uint8_t* data, size_t len) override {
    size_t n = len;
    if (n > write_capacity) n = write_capacity;
    written.insert(written.end(), data, data + n);
    return n;
  }
  int read_byte() override {
    if (incoming.empty()) return -1;
    const uint8_t byte = incoming.front();
    incoming.pop_front();
    return byte;
  }
  void queue(const std::vector<uint8_t>& bytes) {
    incoming.insert(incoming.end(), bytes.begin(), bytes.end());
  }
  std::deque<uint8_t> incoming;
  std::vector<uint8_t> written;
  size_t write_capacity = static_cast<size_t>(-1);
};

// EEPROM: starts erased (0xFF) like a new chip.
class FakeStorage : public Storage {
 public:
  explicit FakeStorage(size_t size = 1024) : bytes(size, 0xFF) {}
  void read(uint16_t address, uint8_t* data, uint16_t len) override {
    for (uint16_t i = 0; i < len; ++i) data[i] = bytes.at(static_cast<size_t>(address) + i);
  }
  void write(uint16_t address, const uint8_t* data, uint16_t len) override {
    ++writes;
    for (uint16_t i = 0; i < len; ++i) {
      if (writes_fail) return;
      if (cut_power_after_bytes >= 0 && bytes_written >= cut_power_after_bytes) return;
      bytes.at(static_cast<size_t>(address) + i) = data[i];
      ++bytes_written;
    }
  }
  std::vector<uint8_t> bytes;
  int writes = 0;
  bool writes_fail = false;
  // >= 0: the power goes after this many bytes (the rest of the write never happens).
  long cut_power_after_bytes = -1;
  long bytes_written = 0;
};

class FakeWatchdog : public Watchdog {
 public:
  void kick() override { ++kicks; }
  int kicks = 0;
};

// Low-power idle: counts calls and lets time pass as a sleep would (idle_advance_us per call).
class FakePower : public Power {
 public:
  explicit FakePower(FakeClock& clock) : clock_(clock) {}
  void idle() override {
    ++idles;
    clock_.advance_us(idle_advance_us);
  }
  int idles = 0;
  uint32_t idle_advance_us = 0;

 private:
  FakeClock& clock_;
};

class FakeSupply : public SupplyMonitor {
 public:
  uint16_t supply_mV() override {
    ++reads;
    return value_mV;
  }
  uint16_t value_mV = 5000;
  int reads = 0;
};

struct CanFrame {
  uint16_t id;
  std::vector<uint8_t> data;
};

class FakeCanBus : public CanBus {
 public:
  bool send(uint16_t id, const uint8_t* data, uint8_t len) override {
    if (refuse) return false;
    frames.push_back(CanFrame{id, std::vector<uint8_t>(data, data + len)});
    return true;
  }
  bool receive(uint16_t* id, uint8_t* data, uint8_t* len) override {
    if (incoming.empty()) return false;
    const CanFrame frame = incoming.front();
    incoming.pop_front();
    *id = frame.id;
    *len = static_cast<uint8_t>(frame.data.size());
    for (size_t i = 0; i < frame.data.size(); ++i) data[i] = frame.data[i];
    return true;
  }
  std::vector<CanFrame> frames;
  std::deque<CanFrame> incoming;  // what the test puts on the bus for the board
  bool refuse = false;
};

// Seeded xorshift64* (Meshtastic's DeterministicRng idea): the same seed, the same test.
class DeterministicRng {
 public:
  explicit DeterministicRng(uint64_t seed) : state_(seed == 0 ? 0x9E3779B97F4A7C15ull : seed) {}
  uint64_t next() {
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    return state_ * 0x2545F4914F6CDD1Dull;
  }
  // Uniform in [lo, hi] (inclusive).
  int64_t uniform_int(int64_t lo, int64_t hi) {
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1u;
    return lo + static_cast<int64_t>(next() % span);
  }
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(next() >> 11) / 9007199254740992.0;
  }

 private:
  uint64_t state_;
};

}  // namespace test
}  // namespace bn

#endif  // BN_FAKES_H
