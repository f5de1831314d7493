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

.PHONY: help deps configure build test test-sanitize bench fuzz format clean

help:
	@echo "make map  [DATA=log dir] [OUT=dir] [PIPELINE=laser|rgbd|full]  compile a map bundle"
	@echo "make test                       install deps, build, run every test (CTest)"
	@echo "make bench                      run the benchmarks, write bench/results.json"
	@echo "make test-sanitize              unit and format tests under ASan+UBSan"
	@echo "make fuzz                       longer fuzzing of every reader"
	@echo "make deps                       install the Debian packages (root or sudo)"

deps:
	@tools/install-deps.sh

$(BUILD)/build.ninja:
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)

configure: deps $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900

test-sanitize: deps
	cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRATA_SANITIZE=ON -DSTRATA_BUILD_BENCH=OFF
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS) -L 'unit|format'

format:
	git ls-files '*.h' '*.cc' | xargs clang-format -i

clean:
	rm -rf $(BUILD) build-asan

include pipelines/map.mk
