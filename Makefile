# binpick top-level commands. `make test` and `make demo` work on a fresh
# Debian 12 machine: both install what they need first.
MAKEFLAGS += --no-print-directory
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
WERROR := $(if $(filter true,$(CI)),ON,OFF)
CMAKE_FLAGS ?=

.PHONY: all deps configure build test demo bench fuzz clean

all: build

deps:
	@scripts/install-deps

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release -DBINPICK_WERROR=$(WERROR) $(CMAKE_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@echo "built $(BUILD_DIR)/bin/binpick"

test: build
	@ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

demo: build
	@$(BUILD_DIR)/bin/binpick demo

bench: deps
	@cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DBINPICK_BUILD_BENCH=ON -DBINPICK_WITH_OPENCV_CONTRIB=ON -DBINPICK_BUILD_TESTS=OFF >/dev/null
	@cmake --build build-bench -j $(JOBS)
	@bench/run-all build-bench

# Each fuzz target runs for FUZZ_SECONDS (default 60) on its seed corpus.
FUZZ_SECONDS ?= 60
fuzz: deps
	@CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBINPICK_BUILD_FUZZ=ON -DBINPICK_BUILD_TESTS=OFF \
	  "-DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer" >/dev/null
	@cmake --build build-fuzz -j $(JOBS) --target fuzz_all
	@fuzz/run-all build-fuzz $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD_DIR) build-bench build-fuzz
