# SPDX-License-Identifier: GPL-3.0-or-later
# Robustness: `make check-native` (the native tests against an ASan+UBSan build of the library,
# and the fuzz corpus replayed), `make check-threads` (the test driver's corpus on 1, 2, 3 and all
# threads against a ThreadSanitizer build), `make fuzz` (libFuzzer for FUZZ_SECONDS, prints its
# figures) and `make fuzz-ci` (a short session, part of `make test`).

FUZZ_CXX ?= clang++
FUZZ_SECONDS ?= 60
FUZZ_CI_SECONDS ?= 20
FUZZ_CI_RUNS ?= 12000
FUZZ_DIR := build/fuzz
FUZZ_BIN := $(FUZZ_DIR)/fuzz_kd
FUZZ_SEEDS := native/fuzz/corpus
FUZZ_HARNESS := $(wildcard native/fuzz/*.cpp native/fuzz/*.h)
# The library's own float flags (no -ffast-math, no contraction), plus the sanitizers.
FUZZ_FLAGS := -std=c++17 -O2 -g -fno-omit-frame-pointer -fno-math-errno -fno-trapping-math \
  -ffp-contract=off -Wno-psabi -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all \
  -Inative/include -Inative/src -pthread

# The sanitized library is built by CMake (SIGHTLINE_SANITIZE=ON) with g++, whose libasan is
# preloaded into Python: ASan must be the first library loaded, and libstdc++ must be loaded
# with it, or ASan's __cxa_throw interceptor finds no real __cxa_throw at the first C++ throw.
SAN_CXX ?= g++
SAN_BUILD := build/native-sanitize
SAN_LIB := $(SAN_BUILD)/libsightline_kd.so
SAN_TESTS ?= $(wildcard tests/native tests/hard tests/hard_cases tests/stress tests/fuzz)
SAN_ENV = LD_PRELOAD="$$($(SAN_CXX) -print-file-name=libasan.so) $$($(SAN_CXX) -print-file-name=libstdc++.so)" \
  ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1:halt_on_error=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  SIGHTLINE_KD_LIBRARY=$(abspath $(SAN_LIB)) SIGHTLINE_SANITIZED=1

SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
TEST_TARGETS += check-native check-threads fuzz-ci

.PHONY: check-native check-threads fuzz fuzz-ci fuzz-regress fuzz-merge fuzz-seeds fuzz-tools

# clang and its runtimes (libFuzzer, ASan) from Debian, only when missing.
fuzz-tools:
	@missing=; for p in clang libclang-rt-14-dev; do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then echo "installing$$missing"; \
	  $(SUDO) apt-get install -y $$missing || { $(SUDO) apt-get update && $(SUDO) apt-get install -y $$missing; }; fi

# Library sources get coverage instrumentation; the harness (oracle, decoder) does not, so
# the coverage figure counts library edges only.
$(FUZZ_BIN): $(NATIVE_SOURCES) $(FUZZ_HARNESS) | fuzz-tools
	@mkdir -p $(FUZZ_DIR)/obj
	@set -e; objs=; \
	for f in native/src/*.cpp; do o=$(FUZZ_DIR)/obj/lib_$$(basename $$f .cpp).o; \
	  $(FUZZ_CXX) $(FUZZ_FLAGS) -fsanitize=fuzzer-no-link -c $$f -o $$o; objs="$$objs $$o"; done; \
	for f in native/fuzz/*.cpp; do o=$(FUZZ_DIR)/obj/fuzz_$$(basename $$f .cpp).o; \
	  $(FUZZ_CXX) $(FUZZ_FLAGS) -c $$f -o $$o; objs="$$objs $$o"; done; \
	$(FUZZ_CXX) $(FUZZ_FLAGS) -fsanitize=fuzzer $$objs -o $@
	@echo "built $@"

fuzz: $(FUZZ_BIN)
	native/fuzz/run_fuzz.sh $(FUZZ_BIN) $(FUZZ_SECONDS) $(FUZZ_DIR) $(FUZZ_SEEDS)

# Deterministic: a fixed seed and number of runs from the committed corpus alone, so CI gives
# the same verdict every time; `make fuzz` is the open-ended search.
fuzz-ci: $(FUZZ_BIN)
	rm -rf $(FUZZ_DIR)/ci
	FUZZ_RUNS=$(FUZZ_CI_RUNS) FUZZ_SEED=1 native/fuzz/run_fuzz.sh $(FUZZ_BIN) $(FUZZ_CI_SECONDS) $(FUZZ_DIR)/ci $(FUZZ_SEEDS)

# Every committed corpus unit once, under ASan and UBSan: the regression part.
fuzz-regress: $(FUZZ_BIN)
	@$(FUZZ_BIN) -runs=0 -artifact_prefix=$(FUZZ_DIR)/ $(FUZZ_SEEDS) >$(FUZZ_DIR)/regress.log 2>&1 || { \
	  grep -m1 -A12 -E 'sightline-fuzz FAILURE|ERROR: (AddressSanitizer|LeakSanitizer)|runtime error' $(FUZZ_DIR)/regress.log; \
	  echo "fuzz-regress: FAILED (full log: $(FUZZ_DIR)/regress.log)"; exit 1; }
	@echo "fuzz-regress: $$(ls $(FUZZ_SEEDS) | wc -l) corpus units replayed, clean"

# Hand-made seeds, and folding what a long run found back into the (small) committed corpus.
fuzz-seeds:
	$(PYTHON) native/fuzz/make_seeds.py $(FUZZ_SEEDS)
fuzz-merge: $(FUZZ_BIN)
	$(FUZZ_BIN) -merge=1 -max_len=2048 $(FUZZ_SEEDS) $(FUZZ_DIR)/corpus

$(SAN_LIB): $(NATIVE_SOURCES)
	cmake -S native -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=$(SAN_CXX) \
	  -DSIGHTLINE_SANITIZE=ON "-DCMAKE_CXX_FLAGS=-fsanitize=float-cast-overflow -fno-sanitize-recover=all" >/dev/null
	cmake --build $(SAN_BUILD) -j $(JOBS)

# Both halves always run; the target fails if either does.
check-native: venv $(SAN_LIB) $(FUZZ_BIN)
	@status=0; \
	$(SAN_ENV) $(VPY) -m pytest -q -p no:cacheprovider $(SAN_TESTS) || status=1; \
	$(MAKE) --no-print-directory fuzz-regress || status=1; \
	exit $$status

# ThreadSanitizer (g++'s libtsan): the library and the test driver (native/driver), which
# compares every corpus case on 2 and on all threads with 1 thread. Twice: once as the library
# orders batches, once with every batch of 256 rays or more sorted, so the threads' shared sort
# (native/src/team.h, ray_order.cpp) meets every case. Any report fails the target.
TSAN_BUILD := build/native-tsan
TSAN_LIB := $(TSAN_BUILD)/libsightline_kd.so
TSAN_DRIVER := build/driver-tsan/sl_driver
TSAN_ENV := TSAN_OPTIONS=halt_on_error=1:exitcode=66
# Configured afresh each time: a cache made with another compiler is wiped by CMake together
# with the options given, which left an uninstrumented build (seen once).
$(TSAN_LIB): $(NATIVE_SOURCES)
	rm -rf $(TSAN_BUILD)
	cmake -S native -B $(TSAN_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(SAN_CXX) \
	  -DSIGHTLINE_SANITIZE_THREADS=ON >/dev/null
	cmake --build $(TSAN_BUILD) -j $(JOBS)
$(TSAN_DRIVER): $(DRIVER_SOURCES)
	rm -rf build/driver-tsan
	cmake -S native/driver -B build/driver-tsan -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(SAN_CXX) \
	  -DCMAKE_CXX_FLAGS=-fsanitize=thread >/dev/null
	cmake --build build/driver-tsan -j $(JOBS)
check-threads: $(TSAN_LIB) $(TSAN_DRIVER)
	@for f in $(TSAN_LIB) $(TSAN_DRIVER); do ldd $$f | grep -q libtsan || { \
	  echo "check-threads: $$f is not built with ThreadSanitizer"; exit 1; }; done
	@set -e; for order in auto sorted; do \
	  log=$(TSAN_BUILD)/driver-$$order.log; \
	  SIGHTLINE_RAY_ORDER=$$order $(TSAN_ENV) $(TSAN_DRIVER) run $(TSAN_LIB) $(TSAN_BUILD)/$$order.bin >$$log 2>&1 || { \
	    grep -m1 -A30 -E 'ThreadSanitizer|FAIL' $$log; echo "check-threads: FAILED (log: $$log)"; exit 1; }; \
	  echo "check-threads: ray order $$order: $$(tail -n 1 $$log), no ThreadSanitizer report"; done
