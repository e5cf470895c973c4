# SPDX-License-Identifier: MIT
# Entry points. `make demo` and `make test` do all the set-up on a fresh Debian 12 machine.
.PHONY: all setup configure build test demo docs bench stress asan format format-check tidy \
        install-check noexcept clean firmware fuzz fuzz-smoke coverage

JOBS ?= $(shell nproc 2>/dev/null || echo 2)
PY := /usr/bin/python3
DEV := build/dev

all: build

setup:
	@bash scripts/setup.sh

configure: setup
	@cmake --preset dev >/dev/null

build: configure
	@cmake --build --preset dev -j $(JOBS)

## Build and run every test suite (C++ via CTest, Python via pytest registered in CTest).
test: build
	@ctest --preset dev -j $(JOBS)

## The complete trial on the simulated prototype: build/demo/trial.csv, trial.png, summary.
demo: build
	@bash scripts/demo.sh $(DEV)

## Doxygen API reference (warnings are errors).
docs: configure
	@cmake --build --preset dev --target docs

## Benchmarks (Release build); JSON and docs/performance.md.
bench: setup
	@bash scripts/bench.sh

## Long randomised runs (CTest label "stress").
stress: build
	@ctest --test-dir $(DEV) -L stress --output-on-failure -j $(JOBS)

## The test suite under AddressSanitizer + UndefinedBehaviorSanitizer.
asan: setup
	@cmake --preset asan >/dev/null
	@cmake --build --preset asan -j $(JOBS)
	@ctest --preset asan -j $(JOBS)

## The installed package used from a separate project.
install-check: build
	@bash scripts/install_check.sh $(DEV)

format:
	@git ls-files '*.hpp' '*.cpp' '*.h' | xargs clang-format -i

format-check:
	@git ls-files '*.hpp' '*.cpp' '*.h' | xargs clang-format --dry-run --Werror

tidy: configure
	@git ls-files 'src/*.cpp' 'tests/*.cpp' | xargs clang-tidy -p $(DEV) --quiet

clean:
	@rm -rf build

## docs/results.md and docs/figures/ from the CLI's runs (the paper's experiments, simulated).
.PHONY: results
results: build
	@bash scripts/results.sh $(DEV)

## Cortex-M4F firmware images (arm-none-eabi; installs the toolchain and QEMU when missing).
firmware:
	@bash scripts/firmware.sh

## libFuzzer harnesses (clang, ASan + UBSan) in build/fuzz, each for FUZZ_SECONDS (default 180).
FUZZ_SECONDS ?= 180
fuzz:
	@FUZZ_SECONDS=$(FUZZ_SECONDS) bash scripts/fuzz.sh

## A short run of every harness (15 s each; CI).
fuzz-smoke:
	@FUZZ_SECONDS=15 bash scripts/fuzz.sh

## Line and branch coverage (gcovr) of include/dualmotor and src from the default test suite:
## build/coverage/coverage.html and coverage.txt.
coverage:
	@bash scripts/coverage.sh
