// bn::CanBus on an MCP2515 module (robot_can image only: PlatformIO env robot_can pulls the
// autowp-mcp2515 library; CI compiles it against a declarations-only stub). The frame packing
// and the request stream live in the portable, tested code (firmware/lib/protocol/bn_can.*,
// host_link); this only moves frames.
#ifndef CAN_MCP2515_H
#define CAN_MCP2515_H

#if defined(BN_HOST_LINK_CAN) && BN_HOST_LINK_CAN

#include <stdint.h>

#include <mcp2515.h>

#include "bn_hal.h"

namespace bn_robot {

class Mcp2515Can final : public bn::CanBus {
 public:
  explicit Mcp2515Can(uint8_t cs_pin) : mcp_(cs_pin) {}
  // 500 kbit/s with the 8 MHz crystal most MCP2515 + TJA1050 modules carry. False if the
  // controller does not answer.
  bool begin();
  bool send(uint16_t id, const uint8_t* data, uint8_t len) override;
  // Polled from loop() through HostLink::poll(); the MCP2515's two receive buffers hold what
  // arrives in between (a request is 3 frames, sent by a host that then waits for the ACK).
  bool receive(uint16_t* id, uint8_t* data, uint8_t* len) override;

 private:
  MCP2515 mcp_;
};

}  // namespace bn_robot

#endif  // BN_HOST_LINK_CAN
#endif  // CAN_MCP2515_H
