# Fuzzing both stream decoders and the input loaders. `make fuzz` runs FUZZ_RUNS inputs per
# decoder (default 1,000,000) and LOADER_RUNS through the loaders (default 100,000);
# `make fuzz-short` (part of `make test`) runs a short version. Counts go to
# bench/results/fuzz.md.
FUZZ_RUNS ?= 1000000
SHORT_RUNS ?= 20000
LOADER_RUNS ?= 100000
SHORT_LOADER_RUNS ?= 2000
BUILD := build/fuzz
CXX_FUZZ ?= clang++
PROTO := firmware/lib/protocol
FUZZ_FLAGS := -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
              -Wall -Wextra -Werror -I$(PROTO)
PY := .venv/bin/python
RESULTS := bench/results/fuzz.md

.PHONY: fuzz fuzz-short c-fuzzer

$(BUILD)/fuzz_stream: tests/fuzz/fuzz_stream.cpp $(wildcard $(PROTO)/*.cpp $(PROTO)/*.h)
	@mkdir -p $(BUILD)
	$(CXX_FUZZ) $(FUZZ_FLAGS) tests/fuzz/fuzz_stream.cpp $(PROTO)/bn_frame.cpp $(PROTO)/bn_protocol.cpp -o $@

define run_both
	@mkdir -p $(BUILD)/corpus bench/results
	@echo "== C stream decoder under libFuzzer + ASan/UBSan: $(1) runs"
	$(BUILD)/fuzz_stream -runs=$(1) -seed=1 -max_len=512 -artifact_prefix=$(BUILD)/ $(BUILD)/corpus 2>&1 | tee $(BUILD)/c.log | grep -E "^(Done|==|SUMMARY)" || true
	@grep -q "^Done $(1) runs" $(BUILD)/c.log || { echo "C fuzzer did not finish $(1) runs"; tail -30 $(BUILD)/c.log; exit 1; }
	@echo "== Python stream decoder under atheris: $(1) runs"
	PYTHONPATH=. $(PY) tests/fuzz/fuzz_python.py -runs=$(1) -seed=1 -max_len=512 -artifact_prefix=$(BUILD)/ 2>&1 | tee $(BUILD)/py.log | grep -E "^(Done|==|SUMMARY)|Error" || true
	@grep -q "^Done $(1) runs" $(BUILD)/py.log || { echo "Python fuzzer did not finish $(1) runs"; tail -30 $(BUILD)/py.log; exit 1; }
endef

# The loaders (deployment, maps + images, paths, candidates, JSON lines): a value or one
# BeaconnavError line for any input (tests/fuzz/loader_harness.py).
define run_loaders
	@echo "== Python input loaders under atheris: $(1) runs"
	PYTHONPATH=. $(PY) tests/fuzz/fuzz_loaders.py -runs=$(1) -seed=1 -len_control=0 -max_len=2048 -rss_limit_mb=2048 -timeout=10 -artifact_prefix=$(BUILD)/ 2>&1 | tee $(BUILD)/loaders.log | grep -E "^(Done|==|SUMMARY)|Error" || true
	@grep -q "^Done $(1) runs" $(BUILD)/loaders.log || { echo "loader fuzzer did not finish $(1) runs"; tail -30 $(BUILD)/loaders.log; exit 1; }
endef

fuzz: $(BUILD)/fuzz_stream
	$(call run_both,$(FUZZ_RUNS))
	$(call run_loaders,$(LOADER_RUNS))
	$(PY) tests/fuzz/report.py

fuzz-short: $(BUILD)/fuzz_stream
	$(call run_both,$(SHORT_RUNS))
	$(call run_loaders,$(SHORT_LOADER_RUNS))
