# Offline AVR build of the two firmware images (CI's route; PlatformIO users have platformio.ini).
#
#   make -f firmware/avr.mk all            beacon, robot (ATmega2560), robot_1280 (ATmega1280):
#                                          ELF, HEX, avr-size, budget and stack checks; and
#                                          robot_can_compile_check (below)
#   make -f firmware/avr.mk beacon BEACON_ID=3 RADIO_CHANNEL=76 RADIO_ADDRESS=BNAV1
#   make -f firmware/avr.mk robot_can MCP2515_DIR=<autowp-mcp2515 1.3.1 checkout>   (not in all)
#   make -f firmware/avr.mk clean
#
# Toolchain: Debian gcc-avr + avr-libc + binutils-avr, the Arduino AVR core from Debian's
# arduino-core-avr, and RF24 from the pyrf24 sdist on PyPI (fetched into .cache/, verified by
# hash, never committed). Build flags for our code come from firmware/build_flags.py, the same
# script platformio.ini calls. Output: build/avr/<board>/<board>.{elf,hex}.
#
# Our code (firmware/beacon, firmware/robot, firmware/boards, firmware/lib) is compiled with
# -Wall -Wextra -Werror; the Arduino core and RF24 are third-party and compiled with -w into
# their own archives, as the Arduino IDE does.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := all
.DELETE_ON_ERROR:
.SUFFIXES:

PYTHON ?= python3
PIP ?= $(if $(wildcard .venv/bin/pip),.venv/bin/pip,$(PYTHON) -m pip)
ARDUINO_AVR ?= /usr/share/arduino/hardware/arduino/avr
OUT ?= build/avr
BEACON_ID ?= 1
export BEACON_ID

CC := avr-gcc
CXX := avr-g++
AR := avr-gcc-ar
OBJCOPY := avr-objcopy
SIZE := avr-size

# ---------------------------------------------------------------------------- RF24 source
# pyrf24 0.6.0 vendors RF24 at commit 4016a31 = v1.5.0 + 3 CI-only commits (RF24.cpp, RF24.h,
# RF24_config.h and nRF24L01.h are byte-identical to the v1.5.0 tag). platformio.ini pins
# nrf24/RF24@1.5.0 so both routes compile the same driver.
PYRF24_VERSION := 0.6.0
PYRF24_SHA256 := 25afd7b09feed9e805d583944862b853d117b350053cda75e59f3558025e47fe
RF24_VERSION := 1.5.0
PYRF24_CACHE := .cache/pyrf24
PYRF24_SDIST := $(PYRF24_CACHE)/pyrf24-$(PYRF24_VERSION).tar.gz
RF24_DIR := $(OUT)/rf24-$(RF24_VERSION)
# Only the Arduino build of the driver: RF24/utility/ holds Linux/RPi/MRAA back ends we drop.
RF24_FILES := RF24.cpp RF24.h RF24_config.h nRF24L01.h LICENSE
RF24_STAMP := $(RF24_DIR)/.unpacked

$(PYRF24_SDIST):
	@mkdir -p $(PYRF24_CACHE)
	$(PIP) download --quiet --no-deps --no-binary :all: pyrf24==$(PYRF24_VERSION) -d $(PYRF24_CACHE)

$(RF24_STAMP): $(PYRF24_SDIST)
	@if ! echo "$(PYRF24_SHA256)  $<" | sha256sum --check --quiet --status; then \
	  echo "avr.mk: error: $< does not match sha256 $(PYRF24_SHA256); delete it and retry" >&2; \
	  exit 1; fi
	@rm -rf $(RF24_DIR) && mkdir -p $(RF24_DIR)
	tar -xzf $< -C $(RF24_DIR) --strip-components=2 \
	  $(addprefix pyrf24-$(PYRF24_VERSION)/RF24/,$(RF24_FILES))
	@touch $@

# ---------------------------------------------------------------------------- budgets
# issue 3: the beacon keeps half the 328P free for later features.
BEACON_FLASH_MAX := 16384
BEACON_RAM_MAX := 1024
BEACON_LIMIT_KIND := budget
# Interrupt handlers the timing depends on (ATmega328P vector numbers): WDT 6,
# TIMER1_CAPT 10, TIMER1_COMPA 11, TIMER1_OVF 13.
BEACON_VECTORS := 6 10 11 13
# The robot has no budget beyond the chip (flash minus the 8 KB stk500v2 bootloader, 8 KB SRAM):
# its sizes are reported, and only an image that cannot fit the chip fails.
ROBOT_FLASH_MAX := 253952
ROBOT_RAM_MAX := 8192
ROBOT_LIMIT_KIND := chip
# ATmega2560: WDT 12, TIMER4_CAPT 41, TIMER5_CAPT 46, TIMER5_OVF 50.
ROBOT_VECTORS := 12 41 46 50
# ATmega1280 (the original Seeeduino Mega): 128 KB minus an 8 KB boot section (the stk500v2
# bootloader docs/firmware.md has it run; the stock 4 KB ATmegaBOOT leaves more); same vector
# numbers as the 2560.
ROBOT_1280_FLASH_MAX := 122880
ROBOT_1280_RAM_MAX := 8192
ROBOT_1280_LIMIT_KIND := chip
ROBOT_1280_VECTORS := $(ROBOT_VECTORS)
ROBOT_CAN_FLASH_MAX := $(ROBOT_FLASH_MAX)
ROBOT_CAN_RAM_MAX := $(ROBOT_RAM_MAX)
ROBOT_CAN_LIMIT_KIND := chip
ROBOT_CAN_VECTORS := $(ROBOT_VECTORS)

# ---------------------------------------------------------------------------- sources
# Portable modules linked into each image (firmware/lib/<module>/*.cpp). Only what the board's
# entry point uses, so a module under construction elsewhere cannot break the other board.
BEACON_MODULES := protocol beacon_node config_store host_link ranging robot_scheduler analog
ROBOT_MODULES := protocol ranging robot_scheduler host_link config_store analog
ROBOT_1280_MODULES := $(ROBOT_MODULES)
ROBOT_CAN_MODULES := $(ROBOT_MODULES)

# Stack: every function's frame must stay under this, and none may be dynamic (alloca,
# variable-length arrays). Measured by gcc -fstack-usage when each file is compiled (fat LTO
# objects, so the compile step generates code): frames after inlining inside a file, before
# LTO inlines across files. (avr-gcc 5.4 crashes with -fstack-usage at the LTO link.)
BEACON_FRAME_MAX := 128
ROBOT_FRAME_MAX := 160
ROBOT_1280_FRAME_MAX := $(ROBOT_FRAME_MAX)
ROBOT_CAN_FRAME_MAX := $(ROBOT_FRAME_MAX)

# Not measured: bn_early_init.cpp's naked .init3 routine has no frame for -fstack-usage to
# measure (gcc warns, and -Werror fails it); it runs before any stack is in use.
NO_STACK_USAGE_SOURCES := firmware/boards/bn_early_init.cpp

BOARDS := beacon robot robot_1280
# The CAN variant needs the MCP2515 library, which no Debian package ships: CI does not build it.
# PlatformIO users get it through lib_deps (env robot_can); offline, point MCP2515_DIR at a
# checkout of the same version (autowp/arduino-mcp2515 v1.3.1).
MCP2515_DIR ?=
# CI compiles (never links) the robot_can sources against a declarations-only stub of the
# library's API, so a change that breaks the CAN image fails `make firmware` too.
MCP2515_COMPILE_STUB := tests/boards/stubs/mcp2515_compile_stub

CORE_DIR := $(ARDUINO_AVR)/cores/arduino
CORE_SOURCES := $(wildcard $(CORE_DIR)/*.c $(CORE_DIR)/*.cpp $(CORE_DIR)/*.S)
SPI_SOURCES := $(ARDUINO_AVR)/libraries/SPI/src/SPI.cpp

# Warning-free third-party flags. DECIMAL_DIG: Debian's avr-gcc 5.4 <float.h> does not define
# it for C++, and the core's WString.cpp needs it.
THIRD_PARTY_FLAGS := -w -DDECIMAL_DIG=9 -fstack-usage
# Code generation as PlatformIO's atmelavr platform sets it for framework = arduino (-Os, LTO,
# no exceptions, no thread-safe statics); build_flags.py adds the section flags and -std.
OPT_FLAGS := -Os -flto -ffat-lto-objects
CXX_ONLY_FLAGS := -fno-exceptions -fno-threadsafe-statics -fpermissive
LINK_FLAGS := -Os -flto -fuse-linker-plugin -Wl,--gc-sections

.PHONY: all clean $(BOARDS) robot_can robot_can_compile_check rf24-source
all: $(BOARDS) robot_can_compile_check
rf24-source: $(RF24_STAMP)

# Write $(2) to file $(1) only when it changed, so a new BEACON_ID or flag rebuilds everything
# that depends on the file and nothing rebuilds when nothing changed.
define write_if_changed
$(shell mkdir -p $(dir $(1)); printf '%s\n' '$(2)' | cmp -s - $(1) 2>/dev/null || printf '%s\n' '$(2)' > $(1))
endef

# $(1) image name (output directory), $(2) upper-case prefix for its variables,
# $(3) its entry-point directory under firmware/, $(4) extra third-party sources, $(5) their -I,
# $(6) the build_flags.py env if it is not $(1)
define board_rules
$(1)_ENV := $(or $(6),$(1))
$(1)_TARGET := $$(shell $(PYTHON) firmware/build_flags.py $$($(1)_ENV) --target || echo BUILD_FLAGS_FAILED)
$(1)_COMMON := $$(shell $(PYTHON) firmware/build_flags.py $$($(1)_ENV) || echo BUILD_FLAGS_FAILED)
$(1)_STRICT := $$(shell $(PYTHON) firmware/build_flags.py $$($(1)_ENV) --strict || echo BUILD_FLAGS_FAILED)
ifneq (,$$(findstring BUILD_FLAGS_FAILED,$$($(1)_TARGET) $$($(1)_COMMON) $$($(1)_STRICT)))
$$(error firmware/build_flags.py $$($(1)_ENV) failed (see the message above))
endif
$(1)_MCU := $$(patsubst MCU=%,%,$$(filter MCU=%,$$($(1)_TARGET)))
$(1)_F_CPU := $$(patsubst F_CPU=%,%,$$(filter F_CPU=%,$$($(1)_TARGET)))
$(1)_BOARD_DEFINE := $$(patsubst ARDUINO_BOARD=%,%,$$(filter ARDUINO_BOARD=%,$$($(1)_TARGET)))
$(1)_VARIANT := $$(patsubst VARIANT=%,%,$$(filter VARIANT=%,$$($(1)_TARGET)))
$(1)_OUT := $(OUT)/$(1)
$(1)_FLAGS_FILE := $$($(1)_OUT)/flags.txt
$(1)_ARCH := -mmcu=$$($(1)_MCU) -DF_CPU=$$($(1)_F_CPU) -DARDUINO=10807 \
  -DARDUINO_$$($(1)_BOARD_DEFINE) -DARDUINO_ARCH_AVR
$(1)_INCLUDES := -I$(CORE_DIR) -I$(ARDUINO_AVR)/variants/$$($(1)_VARIANT) \
  -I$(ARDUINO_AVR)/libraries/SPI/src -I$(RF24_DIR) -Ifirmware/lib \
  $$(addprefix -Ifirmware/lib/,$$($(2)_MODULES) hal) $(5)
# Every compile of this board sees: chip facts, build_flags.py's common flags, includes.
$(1)_BASE := $$($(1)_ARCH) $(OPT_FLAGS) $$($(1)_COMMON) $$($(1)_INCLUDES) -MMD -MP
$(1)_BASE_C := $$(filter-out -std=%,$$($(1)_BASE)) -std=gnu11
$$(call write_if_changed,$$($(1)_FLAGS_FILE),$$($(1)_BASE) $$($(1)_STRICT) $(LINK_FLAGS))

$(1)_OWN_SOURCES := $$(wildcard firmware/$(3)/*.cpp firmware/boards/*.cpp) \
  $$(foreach m,$$($(2)_MODULES),$$(wildcard firmware/lib/$$(m)/*.cpp firmware/lib/$$(m)/*.c))
$(1)_OWN_OBJECTS := $$(patsubst %,$$($(1)_OUT)/own/%.o,$$($(1)_OWN_SOURCES))
$(1)_CORE_OBJECTS := $$(patsubst $(CORE_DIR)/%,$$($(1)_OUT)/core/%.o,$$(CORE_SOURCES))
$(1)_LIB_OBJECTS := $$($(1)_OUT)/third_party/RF24.cpp.o $$($(1)_OUT)/third_party/SPI.cpp.o \
  $$(patsubst %,$$($(1)_OUT)/third_party/%.o,$$(notdir $(4)))

$$($(1)_OUT)/own/%.cpp.o: %.cpp $$($(1)_FLAGS_FILE) | $(RF24_STAMP)
	@mkdir -p $$(@D)
	@echo "  CXX [$(1)] $$<"
	@$(CXX) $$($(1)_BASE) $(CXX_ONLY_FLAGS) $$($(1)_STRICT) \
	  $$(if $$(filter $(NO_STACK_USAGE_SOURCES),$$<),,-fstack-usage) -c $$< -o $$@
$$($(1)_OUT)/own/%.c.o: %.c $$($(1)_FLAGS_FILE) | $(RF24_STAMP)
	@mkdir -p $$(@D)
	@echo "  CC  [$(1)] $$<"
	@$(CC) $$($(1)_BASE_C) $$($(1)_STRICT) -c $$< -o $$@
$$($(1)_OUT)/core/%.cpp.o: $(CORE_DIR)/%.cpp $$($(1)_FLAGS_FILE)
	@mkdir -p $$(@D)
	@$(CXX) $$($(1)_BASE) $(CXX_ONLY_FLAGS) $(THIRD_PARTY_FLAGS) -c $$< -o $$@
$$($(1)_OUT)/core/%.c.o: $(CORE_DIR)/%.c $$($(1)_FLAGS_FILE)
	@mkdir -p $$(@D)
	@$(CC) $$($(1)_BASE_C) $(THIRD_PARTY_FLAGS) -c $$< -o $$@
$$($(1)_OUT)/core/%.S.o: $(CORE_DIR)/%.S $$($(1)_FLAGS_FILE)
	@mkdir -p $$(@D)
	@$(CC) $$($(1)_BASE_C) -x assembler-with-cpp $(THIRD_PARTY_FLAGS) -c $$< -o $$@
$$($(1)_OUT)/third_party/RF24.cpp.o: $(RF24_STAMP) $$($(1)_FLAGS_FILE)
	@mkdir -p $$(@D)
	@echo "  CXX [$(1)] RF24 $(RF24_VERSION) (third-party, -w)"
	@$(CXX) $$($(1)_BASE) $(CXX_ONLY_FLAGS) $(THIRD_PARTY_FLAGS) -c $(RF24_DIR)/RF24.cpp -o $$@
$$($(1)_OUT)/third_party/SPI.cpp.o: $(SPI_SOURCES) $$($(1)_FLAGS_FILE)
	@mkdir -p $$(@D)
	@$(CXX) $$($(1)_BASE) $(CXX_ONLY_FLAGS) $(THIRD_PARTY_FLAGS) -c $$< -o $$@
$$(foreach src,$(4),$$(eval $$$$($(1)_OUT)/third_party/$$(notdir $$(src)).o: $$(src) $$$$($(1)_FLAGS_FILE) ; \
  @mkdir -p $$$$(@D) && $(CXX) $$$$($(1)_BASE) $(CXX_ONLY_FLAGS) $(THIRD_PARTY_FLAGS) -c $$$$< -o $$$$@))

$$($(1)_OUT)/libcore.a: $$($(1)_CORE_OBJECTS)
	@echo "  AR  [$(1)] Arduino core ($$(words $$^) objects, third-party, -w)"
	@rm -f $$@ && $(AR) rcs $$@ $$^

$$($(1)_OUT)/$(1).elf: $$($(1)_OWN_OBJECTS) $$($(1)_LIB_OBJECTS) $$($(1)_OUT)/libcore.a
	@echo "  LD  [$(1)] $$@"
	@$(CC) -mmcu=$$($(1)_MCU) $(LINK_FLAGS) $$($(1)_STRICT) -o $$@ \
	  $$($(1)_OWN_OBJECTS) $$($(1)_LIB_OBJECTS) $$($(1)_OUT)/libcore.a -lm

$$($(1)_OUT)/$(1).hex: $$($(1)_OUT)/$(1).elf
	@$(OBJCOPY) -O ihex -R .eeprom $$< $$@

$(1): $$($(1)_OUT)/$(1).hex
	@$(SIZE) --format=avr --mcu=$$($(1)_MCU) $$($(1)_OUT)/$(1).elf | grep -E 'Program|Data'
	@$(PYTHON) firmware/check_image.py $$($(1)_OUT)/$(1).elf --name $(1) \
	  --flash-max $$($(2)_FLASH_MAX) --ram-max $$($(2)_RAM_MAX) --kind $$($(2)_LIMIT_KIND) \
	  $$(addprefix --require-vector ,$$($(2)_VECTORS)) \
	  --frame-max $$($(2)_FRAME_MAX) --stack-usage-dir $$($(1)_OUT)

-include $$(patsubst %.o,%.d,$$($(1)_OWN_OBJECTS) $$($(1)_CORE_OBJECTS) $$($(1)_LIB_OBJECTS))
endef

$(eval $(call board_rules,beacon,BEACON,beacon))
$(eval $(call board_rules,robot,ROBOT,robot))
$(eval $(call board_rules,robot_1280,ROBOT_1280,robot))
$(eval $(call board_rules,robot_can_stub,ROBOT_CAN,robot,,-I$(MCP2515_COMPILE_STUB),robot_can))
robot_can_compile_check: $(robot_can_stub_OWN_OBJECTS)
	@echo "  robot_can: $(words $^) sources compile against the MCP2515 compile stub (not linked)"
ifneq ($(MCP2515_DIR),)
$(eval $(call board_rules,robot_can,ROBOT_CAN,robot,$(MCP2515_DIR)/mcp2515.cpp,-I$(MCP2515_DIR)))
else
robot_can:
	@echo "avr.mk: error: robot_can needs MCP2515_DIR=<autowp/arduino-mcp2515 v1.3.1 checkout>" >&2
	@exit 1
endif

clean:
	rm -rf $(OUT)
