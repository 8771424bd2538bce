# dangerfield: `make demo` and `make test` on a fresh Debian 12 machine.
# Variables: WERROR=ON (warnings are errors), JOBS=N (parallel build jobs).

WERROR ?= OFF
JOBS ?= $(shell nproc)
BUILD := build
ASAN_BUILD := build-asan
RELEASE_BUILD := build-release
FUZZ_BUILD := build-fuzz
FUZZ_SECONDS ?= 15
FUZZ_TARGETS ?= egm rdt rtde skeleton config eval
CMAKE_COMMON := -DDANGERFIELD_WERROR=$(WERROR)
DANGERFIELD := $(RELEASE_BUILD)/apps/dangerfield

.PHONY: all deps build test test-asan fuzz release demo cell-demo cell-demo-ur bench format clean

all: build

deps:
	./scripts/install-deps.sh

build: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo $(CMAKE_COMMON)
	cmake --build $(BUILD) -j $(JOBS)

# All tests, then all tests again under AddressSanitizer + UndefinedBehaviorSanitizer
# (with a twentieth of the random cases: each is ~50x slower there). The
# sanitizer build keeps its assertions (Debug) but is optimised at -O1, as
# ASan's documentation recommends: unoptimised Eigen code is ~10x slower still.
test: build
	ctest --test-dir $(BUILD) -j $(JOBS) --output-on-failure
	$(MAKE) --no-print-directory test-asan
	$(MAKE) --no-print-directory fuzz

test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
	  -DDANGERFIELD_SANITIZE=ON -DDANGERFIELD_PYTHON=OFF \
	  -DDANGERFIELD_BUILD_BENCH=OFF $(CMAKE_COMMON)
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  DANGERFIELD_TEST_SCALE=0.05 ctest --test-dir $(ASAN_BUILD) -j $(JOBS) --output-on-failure

# libFuzzer (clang) on the three device parsers, the scenario/cell reader and
# eval's JSON, under ASan + UBSan, for FUZZ_SECONDS each (make fuzz
# FUZZ_SECONDS=600 for a longer run). Crashes and slow inputs land in
# $(FUZZ_BUILD)/fuzz_TARGET-*, not in the working tree.
fuzz: deps
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DDANGERFIELD_FUZZ=ON -DDANGERFIELD_BUILD_TESTS=OFF -DDANGERFIELD_BUILD_BENCH=OFF \
	  -DDANGERFIELD_WERROR=OFF
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_egm fuzz_rdt fuzz_rtde fuzz_skeleton fuzz_config fuzz_eval
	set -e; for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t; cp -n fuzz/corpus/$$t/* $(FUZZ_BUILD)/corpus/$$t/ 2>/dev/null || true; \
	  echo "fuzz_$$t: $(FUZZ_SECONDS) s"; \
	  $(FUZZ_BUILD)/fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -max_len=4096 -print_final_stats=1 \
	    -artifact_prefix=$(FUZZ_BUILD)/fuzz_$$t- \
	    $(FUZZ_BUILD)/corpus/$$t > $(FUZZ_BUILD)/fuzz_$$t.log 2>&1 || { tail -60 $(FUZZ_BUILD)/fuzz_$$t.log; exit 1; }; \
	  grep -E "^(Done|stat::(number_of_executed_units|new_units_added|peak_rss_mb))" $(FUZZ_BUILD)/fuzz_$$t.log; done

release: deps
	cmake -S . -B $(RELEASE_BUILD) -DCMAKE_BUILD_TYPE=Release -DDANGERFIELD_BUILD_TESTS=ON $(CMAKE_COMMON)
	cmake --build $(RELEASE_BUILD) -j $(JOBS)

# The main job: the paper's experiment in simulation, then the field of the
# IRB 140 against the paper's person, its pictures, and the embedding example.
demo: release
	$(DANGERFIELD) sim --out demo_out/sim
	$(DANGERFIELD) eval --input examples/eval_person.json > demo_out/eval.json
	$(DANGERFIELD) field --input examples/eval_person.json --out demo_out
	$(RELEASE_BUILD)/examples/embed_loop
	@echo "demo: the simulation's log.csv, summary.json and figures are in demo_out/sim/;"
	@echo "      the field's answer, pictures and ParaView file are in demo_out/"

# Benchmarks (Release); results in Google Benchmark's JSON format.
# `dangerfield run` against the simulated robot, F/T sensor and tracker (about 2 minutes).
cell-demo: release
	DANGERFIELD=$(DANGERFIELD) ./scripts/run_fake_cell.sh demo_out/cell

# The same with the simulated UR5e over RTDE (fake-ur), into demo_out/cell-ur/.
cell-demo-ur: release
	DANGERFIELD=$(DANGERFIELD) ./scripts/run_fake_cell_ur.sh demo_out/cell-ur

bench: release
	$(RELEASE_BUILD)/bench/dangerfield_bench --benchmark_repetitions=5 \
	  --benchmark_report_aggregates_only=true \
	  --benchmark_out=bench/results.json --benchmark_out_format=json
	PYTHONPATH=$(RELEASE_BUILD)/python /usr/bin/python3 bench/python_overhead.py

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(RELEASE_BUILD) $(FUZZ_BUILD)
