// COMPILE STUB, never linked, never in an image: only the declarations of the autowp-mcp2515
// 1.3.1 API that firmware/robot/can_mcp2515.* uses, so CI can compile the robot_can sources
// with -Werror without the library (no Debian package ships it). `make -f firmware/avr.mk
// robot_can_compile_check` compiles against it and links nothing; the real image is built with
// the library (PlatformIO env robot_can, or avr.mk robot_can MCP2515_DIR=<v1.3.1 checkout>).
// Written from the library's documented interface; when the library's signatures change, the
// real build fails first.
#ifndef BN_MCP2515_COMPILE_STUB_H
#define BN_MCP2515_COMPILE_STUB_H

#include <stdint.h>

#include <SPI.h>

typedef uint32_t canid_t;
#define CAN_SFF_MASK 0x000007FFUL
#define CAN_EFF_FLAG 0x80000000UL
#define CAN_RTR_FLAG 0x40000000UL
#define CAN_ERR_FLAG 0x20000000UL
#define CAN_MAX_DLEN 8

struct can_frame {
  canid_t can_id;
  uint8_t can_dlc;
  alignas(8) uint8_t data[CAN_MAX_DLEN];
};

enum CAN_CLOCK { MCP_20MHZ, MCP_16MHZ, MCP_8MHZ };
enum CAN_SPEED { CAN_125KBPS, CAN_250KBPS, CAN_500KBPS, CAN_1000KBPS };

class MCP2515 {
 public:
  enum ERROR { ERROR_OK = 0, ERROR_FAIL = 1 };
  explicit MCP2515(const uint8_t cs_pin, const uint32_t spi_clock = 10000000UL,
                   SPIClass* spi = nullptr);
  ERROR reset();
  ERROR setBitrate(const CAN_SPEED speed, const CAN_CLOCK clock);
  ERROR setNormalMode();
  ERROR sendMessage(const struct can_frame* frame);
  ERROR readMessage(struct can_frame* frame);
};

#endif  // BN_MCP2515_COMPILE_STUB_H
