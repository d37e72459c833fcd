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
