# beaconnav: one entry point for people and CI (.ci/run calls `make test`).
#   make demo    run the main job on the bundled example
#   make demo-sim   the same route through the real images in the firmware simulator (no hardware)
#   make test    everything: generated-code check, lint, native firmware tests, pytest, AVR builds
#   make check-tools   every external tool and runtime the build calls is installed (tools/tools.txt)
#   make firmware / fuzz / bench / bench-placement / bench-papers / generate / format

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
VENV := .venv
PY := $(VENV)/bin/python
BUILD := build
JOBS ?= 2

.PHONY: all setup check-tools demo demo-sim test generate check-generated lint format format-check \
        native-tests pytest firmware sim fuzz fuzz-short bench bench-placement bench-decompose bench-decompose-10k bench-papers clean vectors

all: test

setup: $(VENV)/.deps-stamp
$(VENV)/.deps-stamp: pyproject.toml requirements-lock.txt tools/install-deps.sh tools/tools.txt
	tools/install-deps.sh

# Fails with "missing TOOL: apt-get install PKG" for each tool of tools/tools.txt not installed.
check-tools: setup
	@echo "== tools"; $(PY) -m tools.check_tools

# ---------------------------------------------------------------------------- protocol
generate: setup
	$(PY) -m protocol.gen

check-generated: setup
	$(PY) -m protocol.gen --check

# Golden vectors are committed and only rewritten on purpose: a change here is a wire change.
vectors: setup
	$(PY) -m protocol.gen --write-vectors

# ---------------------------------------------------------------------------- style
CLANG_FORMAT_FILES = $(shell git ls-files 'firmware/*.h' 'firmware/*.cpp' 'firmware/*.c' 'tests/firmware/*.cpp' 'tests/firmware/*.h' 'tests/boards/*.cpp' 'tests/boards/*.c' 'tests/boards/*.h' 'hardware/*.h' 'hardware/*.c' 'hardware/*.cpp' 2>/dev/null)

lint: setup
	@echo "== ruff"; $(VENV)/bin/ruff check host tests protocol tools firmware hardware
	@echo "== ruff format --check"; $(VENV)/bin/ruff format --check host tests protocol tools firmware hardware
	@echo "== mypy"; $(VENV)/bin/mypy
	@echo "== import layers (.importlinter)"; $(VENV)/bin/lint-imports --no-cache
	@$(MAKE) --no-print-directory format-check

format-check:
	@echo "== clang-format"; if [ -n "$(CLANG_FORMAT_FILES)" ]; then clang-format --dry-run --Werror $(CLANG_FORMAT_FILES); fi

format: setup
	$(VENV)/bin/ruff format host tests protocol tools firmware hardware
	if [ -n "$(CLANG_FORMAT_FILES)" ]; then clang-format -i $(CLANG_FORMAT_FILES); fi

# ---------------------------------------------------------------------------- tests
native-tests: setup
	@echo "== native firmware tests (GoogleTest, -Wall -Wextra -Werror, ASan+UBSan)"
	cmake -S tests/firmware -B $(BUILD)/native -DCMAKE_BUILD_TYPE=Debug >/dev/null
	cmake --build $(BUILD)/native -j$(JOBS)
	cd $(BUILD)/native && ctest --output-on-failure -j$(JOBS)

# -v undoes addopts' -q: one line per test file, so the log shows every folder that ran;
# -rs lists each skipped test with its reason.
pytest: setup
	@echo "== pytest"; $(VENV)/bin/pytest -v -rs

firmware: setup
	@echo "== AVR images (avr-gcc, Arduino core, RF24 from the pyrf24 sdist)"
	$(MAKE) --no-print-directory -f firmware/avr.mk all

# The firmware-in-the-loop simulator (hardware/sim/README.md): build/sim/beaconnav-sim runs the
# images `make firmware` builds. pytest builds its own copy (tests/boards/conftest.py).
sim: setup
	@echo "== firmware-in-the-loop simulator (simavr, hardware/sim)"
	$(MAKE) --no-print-directory -f hardware/sim/sim.mk sim

test: setup check-tools check-generated lint native-tests pytest firmware sim fuzz-short
	@echo "== make test: all green"

# ---------------------------------------------------------------------------- fuzz / bench
fuzz: setup
	$(MAKE) --no-print-directory -f tests/fuzz/fuzz.mk fuzz

fuzz-short: setup
	$(MAKE) --no-print-directory -f tests/fuzz/fuzz.mk fuzz-short

bench: setup
	@mkdir -p bench/results
	$(PY) -m bench.run_all

bench-placement: setup
	@mkdir -p bench/results
	$(PY) -m bench.placement

# The three papers of issue 13 (lattices, noise resilience, route-based placement): one report,
# bench/results/papers.md, plots in bench/results/papers/.
# Decomposed placement on Dask: warehouse 150 beacons vs single process, 1 vs 2 workers,
# scaling; writes bench/results/decompose.md (minutes; run it on a quiet machine).
bench-decompose: setup
	@mkdir -p bench/results
	$(PY) -m bench.bench_decompose

# The scaling table's 10k-candidate point (a 280 m wide generated warehouse), on its own
# (tens of minutes): bench/results/decompose-10k.md, then the log-log plot of all points.
bench-decompose-10k: setup
	@mkdir -p bench/results
	$(PY) -m bench.bench_decompose --parts scaling --widths 280 --out bench/results/decompose-10k.md
	$(PY) -m bench.bench_decompose --replot bench/results/decompose.md,bench/results/decompose-10k.md

bench-papers: setup
	@mkdir -p bench/results/papers
	$(PY) -m bench.papers

# ---------------------------------------------------------------------------- demo
demo: setup check-tools
	$(PY) -m tools.demo

# The demo's route through the real images in the firmware simulator, read over its pty
# (hardware/sim/README.md): into out/demo-sim/.
demo-sim: setup check-tools firmware sim
	$(PY) -m tools.demo --firmware

clean:
	rm -rf $(BUILD)
