# make sim: the firmware-in-the-loop simulator, build/sim/beaconnav-sim (hardware/sim/README.md).
# C with libsimavr (Debian simavr 1.6), libelf and libyaml; the firmware's protocol code
# (firmware/lib/protocol, generated from protocol/spec.yaml) is linked in for the frames the
# simulator itself sends and reads.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
SIM_OUT ?= build/sim
SIM_SOURCES := $(wildcard hardware/sim/*.c)
SIM_CXX_SOURCES := hardware/sim/frames.cpp firmware/lib/protocol/bn_frame.cpp \
  firmware/lib/protocol/bn_protocol.cpp
SIM_HEADERS := $(wildcard hardware/sim/*.h firmware/lib/protocol/*.h)
SIM_FLAGS := -O2 -g -Wall -Wextra -Werror -Ihardware/sim -Ifirmware/lib/protocol
SIM_OBJECTS := $(patsubst %,$(SIM_OUT)/obj/%.o,$(SIM_SOURCES) $(SIM_CXX_SOURCES))

.PHONY: sim
sim: $(SIM_OUT)/beaconnav-sim

$(SIM_OUT)/obj/%.c.o: %.c $(SIM_HEADERS) hardware/sim/sim.mk
	@mkdir -p $(@D)
	@echo "  CC  [sim] $<"
	@gcc -std=gnu11 $(SIM_FLAGS) -c $< -o $@

$(SIM_OUT)/obj/%.cpp.o: %.cpp $(SIM_HEADERS) hardware/sim/sim.mk
	@mkdir -p $(@D)
	@echo "  CXX [sim] $<"
	@g++ -std=gnu++17 $(SIM_FLAGS) -c $< -o $@

$(SIM_OUT)/beaconnav-sim: $(SIM_OBJECTS)
	@echo "  LD  [sim] $@"
	@g++ -o $@ $^ -lsimavr -lelf -lyaml -lm

# Optiboot for the beacon, built from the source Debian's arduino-core-avr ships (GPL-2, Peter
# Knight and Bill Westfield; nothing of it is kept in this repository): its prebuilt
# optiboot_atmega328.hex does not fit the 328P's 512-byte boot section (hardware/sim/README.md,
# "Watchdog and bootloaders"). Same source and defines as that Makefile's `atmega328` target
# (16 MHz, Optiboot at 115200 baud, 3 LED flashes, .text at 0x7E00, version word at 0x7FFE);
# two loop optimisations of Debian's avr-gcc 5.4 switched off bring it from 532 to 500 bytes. The size is
# checked: the code must end below the version word.
OPTIBOOT_SRC ?= /usr/share/arduino/hardware/arduino/avr/bootloaders/optiboot
OPTIBOOT_HEX := $(SIM_OUT)/bootloaders/optiboot_atmega328.hex
OPTIBOOT_FLAGS := -g -Wall -Os -fno-inline-small-functions -fno-split-wide-types -mshort-calls \
  -fno-tree-scev-cprop -fno-move-loop-invariants -mmcu=atmega328p -DF_CPU=16000000L \
  -DLED_START_FLASHES=3 -DBAUD_RATE=115200 \
  -Wl,--section-start=.text=0x7e00 -Wl,--section-start=.version=0x7ffe -Wl,--relax \
  -Wl,--gc-sections -nostartfiles -nostdlib

.PHONY: bootloaders
sim: bootloaders
bootloaders: $(OPTIBOOT_HEX)

$(OPTIBOOT_HEX): $(OPTIBOOT_SRC)/optiboot.c hardware/sim/sim.mk
	@mkdir -p $(@D)
	@echo "  CC  [optiboot] $@"
	@avr-gcc $(OPTIBOOT_FLAGS) -o $(@:.hex=.elf) $<
	@text=$$(avr-size -A $(@:.hex=.elf) | awk '$$1 == ".text" { print $$2 }'); \
	  if [ "$$text" -gt 510 ]; then \
	    echo "$(@:.hex=.elf): .text is $$text bytes, more than the 510 below 0x7FFE" >&2; exit 1; fi
	@avr-objcopy -j .text -j .data -j .version --set-section-flags .version=alloc,load \
	  -O ihex $(@:.hex=.elf) $@
