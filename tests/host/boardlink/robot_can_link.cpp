// The robot firmware's host link (firmware/lib/host_link, natively compiled) on a CAN bus made of
// text lines, for tests/host/boardlink/test_can_link.py: the test bridges it to a python-can
// virtual bus, so `beaconnav configure` over CAN talks to the firmware's own request decoding,
// validation and ACK packing. stdin: "<id hex> <data hex>" per received CAN frame; stdout: the
// same for every frame the link sends; "tick" sends STATUS (the robot's once a second). A request
// HostLink hands on (valid CONFIG, CALIBRATION) is ACKed OK as firmware/robot/main.cpp does once
// applied. Not the robot image: no scheduler, radio or EEPROM behind it.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <vector>

#include "bn_hal.h"
#include "bn_host_link.h"

namespace {

class NoSerial : public bn::ByteLink {
 public:
  size_t write(const uint8_t*, size_t len) override { return len; }
  int read_byte() override { return -1; }
};

struct Frame {
  uint16_t id;
  std::vector<uint8_t> data;
};

class LineCan : public bn::CanBus {
 public:
  bool send(uint16_t id, const uint8_t* data, uint8_t len) override {
    std::printf("%03x ", id);
    for (uint8_t i = 0; i < len; ++i) std::printf("%02x", data[i]);
    std::printf("\n");
    std::fflush(stdout);
    return true;
  }
  bool receive(uint16_t* id, uint8_t* data, uint8_t* len) override {
    if (incoming.empty()) return false;
    const Frame& frame = incoming.front();
    *id = frame.id;
    *len = static_cast<uint8_t>(frame.data.size());
    std::memcpy(data, frame.data.data(), frame.data.size());
    incoming.pop_front();
    return true;
  }
  std::deque<Frame> incoming;
};

bool parse(const char* line, Frame* frame) {
  unsigned id = 0;
  int used = 0;
  if (std::sscanf(line, "%x %n", &id, &used) != 1 || id > 0x7FF) return false;
  frame->id = static_cast<uint16_t>(id);
  frame->data.clear();
  for (const char* p = line + used; p[0] != '\0' && p[0] != '\n' && p[1] != '\0'; p += 2) {
    unsigned byte = 0;
    if (std::sscanf(p, "%2x", &byte) != 1 || frame->data.size() == 8) return false;
    frame->data.push_back(static_cast<uint8_t>(byte));
  }
  return true;
}

void send_status(bn::HostLink& link) {
  bn_status_t status{};
  status.uptime_ms = 1;
  status.fw_version = 1;
  link.send_status(status);
}

}  // namespace

int main() {
  NoSerial serial;
  LineCan can;
  bn::CanRequestStream stream;
  bn::HostLink link(serial, &can, BN_CAN_DEFAULT_BASE_ID, bn::HostLink::kAcceptsConfig, &stream);
  char line[64];
  while (std::fgets(line, sizeof line, stdin) != nullptr) {
    if (std::strncmp(line, "tick", 4) == 0) {
      send_status(link);
      continue;
    }
    Frame frame;
    if (!parse(line, &frame)) {
      std::fprintf(stderr, "robot_can_link: bad line %s", line);
      return 2;
    }
    can.incoming.push_back(frame);
    for (;;) {
      const bn::HostLink::Event event = link.poll();
      if (event == bn::HostLink::kNoEvent) break;
      if (event == bn::HostLink::kConfig || event == bn::HostLink::kCalibration) {
        link.ack_request(BN_ACK_RESULT_OK);
      }
    }
  }
  return 0;
}
