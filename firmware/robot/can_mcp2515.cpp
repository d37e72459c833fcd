#include "can_mcp2515.h"

#if defined(BN_HOST_LINK_CAN) && BN_HOST_LINK_CAN

#include <string.h>

namespace bn_robot {

bool Mcp2515Can::begin() {
  if (mcp_.reset() != MCP2515::ERROR_OK) {
    return false;
  }
  if (mcp_.setBitrate(CAN_500KBPS, MCP_8MHZ) != MCP2515::ERROR_OK) {
    return false;
  }
  return mcp_.setNormalMode() == MCP2515::ERROR_OK;
}

bool Mcp2515Can::send(uint16_t id, const uint8_t* data, uint8_t len) {
  if (len > CAN_MAX_DLEN) {
    return false;
  }
  struct can_frame frame;
  frame.can_id = static_cast<canid_t>(id & CAN_SFF_MASK);  // 11-bit, data frame
  frame.can_dlc = len;
  memcpy(frame.data, data, len);
  return mcp_.sendMessage(&frame) == MCP2515::ERROR_OK;
}

bool Mcp2515Can::receive(uint16_t* id, uint8_t* data, uint8_t* len) {
  struct can_frame frame;
  while (mcp_.readMessage(&frame) == MCP2515::ERROR_OK) {
    // Standard data frames only: extended, remote and error frames are someone else's.
    if ((frame.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) continue;
    if (frame.can_dlc > CAN_MAX_DLEN) continue;
    *id = static_cast<uint16_t>(frame.can_id & CAN_SFF_MASK);
    *len = frame.can_dlc;
    memcpy(data, frame.data, frame.can_dlc);
    return true;
  }
  return false;
}

}  // namespace bn_robot

#endif  // BN_HOST_LINK_CAN
