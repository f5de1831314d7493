# Strata — user entry points. `make map` and `make test` each work alone on a fresh Debian 12.
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
.DEFAULT_GOAL := help
MAKEFLAGS += --no-builtin-rules

BUILD ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
BIN := $(abspath $(BUILD))/bin
STRATA_DATA ?= $(abspath ../shared/data)
export STRATA_DATA

.PHONY: help deps deps-map configure configure-map tools build docs test test-sanitize test-asan test-tsan bench fuzz format clean

help:
	@echo "make map  [DATA=log dir] [OUT=dir] [PIPELINE=laser|rgbd|full]  build the tools, compile a map bundle"
	@echo "make fleet FLEET=fleet.tsv OUT=dir [ENGINE=local|slurm]  compile many logs (formats/fleet)"
	@echo "make fleet-status FLEET=… OUT=…  every row's state, exit code, error, time, memory"
	@echo "make test                       install deps, build, run every test (CTest)"
	@echo "make bench                      run the benchmarks, write bench/results.json"
	@echo "make test-sanitize              test-asan, then test-tsan"
	@echo "make test-asan                  unit, format and fuzz-replay tests under ASan+UBSan"
	@echo "make test-tsan                  the --threads stages under TSan (1 vs 2 threads)"
	@echo "make fuzz                       longer fuzzing of every reader"
	@echo "make deps                       install the Debian packages (root or sudo)"
	@echo "make deps-map                   only those make map needs"
	@echo "make docs [DOCS_OUT=dir]        the README's pictures (docs/*.png) from the example map"

deps:
	@tools/install-deps.sh

# What `make map` needs: the build dependencies, not the tools the tests check exports with.
deps-map:
	@tools/install-deps.sh map

$(BUILD)/build.ninja:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)

configure: deps $(BUILD)/build.ninja

configure-map: deps-map $(BUILD)/build.ninja

# The strata-* executables this `make map` runs (MAP_TOOLS, pipelines/map.mk), nothing else.
tools: configure-map
	cmake --build $(BUILD) -j $(JOBS) --target $(MAP_TOOLS)

# Everything: the tools, the tests, the benchmarks.
build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900

# Every $(BIN)/*_bench and the laser pipeline on mit-csail, timed: bench/results.json and .txt.
bench: build
	bench/run.sh $(BIN) bench

# Sanitizers: test-asan then test-tsan (each works alone; CI may run test-asan only). Each builds
# only what its tests need (the strata_asan_targets / strata_tsan_targets of CMakeLists.txt).
# ASan+UBSan: every unit, format and fuzz-replay test and every tool they run; findings are
# fixed, not suppressed. LeakSanitizer is on.
ASAN_BUILD ?= build-asan
TSAN_BUILD ?= build-tsan
SANITIZE_CMAKE := -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRATA_BUILD_BENCH=OFF
test-sanitize:
	$(MAKE) test-asan
	$(MAKE) test-tsan

test-asan: deps
	cmake -S . -B $(ASAN_BUILD) $(SANITIZE_CMAKE) -DSTRATA_SANITIZE=ON -DSTRATA_TSAN=OFF
	cmake --build $(ASAN_BUILD) -j $(JOBS) --target strata_asan_targets
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --output-on-failure -j $(JOBS) -L 'unit|format|fuzz'

# ThreadSanitizer: every stage with --threads (sim extract label loopclose match optimize), run
# with 1 and 2 threads by determinism_test. Our threads are std::thread; OpenMP only comes in
# through uninstrumented libraries (libgomp via PCL and SuiteSparse, TBB via OpenCV), whose
# synchronisation TSan cannot see: OMP_NUM_THREADS=1 and OPENCV_FOR_THREADS_NUM=1 keep their
# thread pools from starting, so every thread TSan checks is one of ours. tests/sanitize/tsan.supp
# holds the third-party reports (each explained there).
test-tsan: deps
	cmake -S . -B $(TSAN_BUILD) $(SANITIZE_CMAKE) -DSTRATA_TSAN=ON -DSTRATA_SANITIZE=OFF
	cmake --build $(TSAN_BUILD) -j $(JOBS) --target strata_tsan_targets
	cd $(TSAN_BUILD) && OMP_NUM_THREADS=1 OPENCV_FOR_THREADS_NUM=1 \
	  TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(CURDIR)/tests/sanitize/tsan.supp" \
	  ctest --output-on-failure -j $(JOBS) -R '^Determinism[.]'

# libFuzzer (clang-14, ASan+UBSan) on every reader: FUZZ_SECONDS each, a fresh corpus per target
# in $(FUZZ_BUILD)/corpus seeded from tests/fuzz/corpus; findings land in $(FUZZ_BUILD)/artifacts.
# An input over 1 GB of allocation or 10 s counts as a finding.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_TARGETS := log posegraph trajectory keyframes grid markers features objectdb manifest world sim_moves changes bundle bundle_align pcd fleet bag_ros1 bag_rosbag2 bag_mcap rosmsg_laserscan rosmsg_odometry rosmsg_tf rosmsg_image rosmsg_compressedimage rosmsg_camerainfo
FUZZ_FLAGS := -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
fuzz:
	CC=clang-14 CXX=clang++-14 cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DSTRATA_FUZZ=ON -DSTRATA_BUILD_BENCH=OFF "-DCMAKE_C_FLAGS=$(FUZZ_FLAGS)" "-DCMAKE_CXX_FLAGS=$(FUZZ_FLAGS)"
	cmake --build $(FUZZ_BUILD) -j $(JOBS) --target strata_fuzzers
	status=0; for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(FUZZ_BUILD)/corpus/$$t $(FUZZ_BUILD)/artifacts/$$t; \
	  echo "== fuzz_$$t for $(FUZZ_SECONDS) s"; \
	  ASAN_OPTIONS=detect_leaks=0 $(FUZZ_BUILD)/bin/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -timeout=10 \
	    -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
	    -artifact_prefix=$(FUZZ_BUILD)/artifacts/$$t/ $(FUZZ_BUILD)/corpus/$$t tests/fuzz/corpus/$$t \
	    2>&1 | grep -E '^(#[0-9]+ +DONE|stat::number_of_executed_units|==[0-9]+==ERROR|SUMMARY|artifact_prefix|Test unit written)' \
	    || true; \
	  if [ -n "$$(ls -A $(FUZZ_BUILD)/artifacts/$$t)" ]; then echo "fuzz_$$t: findings in $(FUZZ_BUILD)/artifacts/$$t"; status=1; fi; \
	done; exit $$status

# The README's pictures, made by the project's own tools from the bundled example: the bundle's
# preview.png, and its own viewer (index.html) in headless Chromium (tests/e2e/view_bundle.mjs,
# every layer on). DOCS_OUT may name a bundle already made (make map sees nothing to do).
# Needs what make map needs and Chromium. The configure step runs again because the viewer page
# is only compiled into strata-bundle when viewer/node_modules existed at configure time (a build
# folder configured before `make deps` has none).
DOCS_OUT ?= out/docs
docs:
	@tools/install-deps.sh docs
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)
	$(MAKE) map OUT=$(DOCS_OUT)
	mkdir -p docs
	cp $(DOCS_OUT)/preview.png docs/bundle-preview.png
	node tests/e2e/view_bundle.mjs --root $(DOCS_OUT) --out $(DOCS_OUT)/shots
	cp $(DOCS_OUT)/shots/all.png docs/viewer.png

format:
	git ls-files '*.h' '*.cc' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(TSAN_BUILD)

include pipelines/map.mk
include pipelines/fleet.mk
