// Constant text that lives in program memory on the AVR boards, so a LOG message costs flash,
// not RAM (avr-gcc copies every ordinary string literal into .data at start-up). On the host
// (native tests) flash and RAM are one address space and the text is an ordinary string.
//
//   host.send_log(BN_LOG_LEVEL_ERROR, BN_FLASH_TEXT("nRF24 not answering on SPI"));
//
// FlashText is never defined: only pointers made by BN_FLASH_TEXT exist, so passing a RAM
// string where flash text is expected does not compile.
#ifndef BN_FLASH_TEXT_H
#define BN_FLASH_TEXT_H

#include <stddef.h>
#include <stdint.h>

#if defined(__AVR__)
#include <avr/pgmspace.h>
#endif

namespace bn {

class FlashText;

// Byte i of the text (no bounds check: read up to its terminating 0).
inline char flash_text_char(const FlashText* text, size_t i) {
#if defined(__AVR__)
  return static_cast<char>(pgm_read_byte(reinterpret_cast<const char*>(text) + i));
#else
  return reinterpret_cast<const char*>(text)[i];
#endif
}

#if !defined(__AVR__)
// Host only: test texts built at run time.
inline const FlashText* flash_text_from_host_string(const char* text) {
  return reinterpret_cast<const FlashText*>(text);
}
#endif

}  // namespace bn

#if defined(__AVR__)
#define BN_FLASH_TEXT(literal) (reinterpret_cast<const ::bn::FlashText*>(PSTR(literal)))
#else
#define BN_FLASH_TEXT(literal) (::bn::flash_text_from_host_string(literal))
#endif

#endif  // BN_FLASH_TEXT_H
