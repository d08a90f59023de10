# SPDX-License-Identifier: GPL-3.0-or-later
# `make bench` (about 10 minutes on 2 cores), `make bench-quick` (under a minute), or
# `make bench ARGS="--quick --scenes balls,tetra"`. Results go to bench/results/.
BENCH_BIN := build/bench
BENCH_CXX ?= g++
BENCH_CXXFLAGS := -O2 -std=c++17 -Wall -Wextra -Wno-psabi
MATPLOTLIB := matplotlib==3.9.2

.PHONY: bench bench-quick bench-readme bench-bake bench-settings bench-probe bench-build-probe bench-lib-ab bench-instructions bench-deps bench-harness bench-clean
bench: setup extension bench-deps bench-harness
	$(VPY) -m bench.run $(ARGS)

bench-quick:
	$(MAKE) --no-print-directory bench ARGS="--quick $(ARGS)"

# The README's speed section from the latest full run: its machine line and tables (bench/readme.py).
bench-readme: setup
	$(VPY) -m bench.readme

# End to end: light visibility into a 100k-vertex color attribute, against Cycles' SHADOW bake.
bench-bake: setup extension bench-deps
	$(VPY) -m bench.bake $(ARGS)

# Build settings side by side, runs interleaved (bench/settings_ab.py):
# `make bench-settings ARGS="--set intersection_cost=0.75 --scenes gears:100000"`.
bench-settings: setup extension
	$(VPY) -m bench.settings_ab $(ARGS)

# Counting probe and callgrind target over the native sources, built with -g (see bench/README.md).
bench-probe: $(BENCH_BIN)/probe
$(BENCH_BIN)/probe: bench/profile/probe.cpp $(wildcard bench/profile/*.h) bench/embree_harness/rayio.h $(NATIVE_SOURCES)
	mkdir -p $(BENCH_BIN)
	$(BENCH_CXX) -O2 -g -std=c++17 -fno-math-errno -fno-trapping-math -ffp-contract=off -Wno-psabi -Inative/include -Inative/src \
		-o $@ bench/profile/probe.cpp $(wildcard native/src/*.cpp) -lpthread

# Build-time probe: CPU seconds and a hash of the tree over a raw scene (bench/profile/build_probe.cpp).
bench-build-probe: $(BENCH_BIN)/build_probe
$(BENCH_BIN)/build_probe: bench/profile/build_probe.cpp $(NATIVE_SOURCES)
	mkdir -p $(BENCH_BIN)
	$(BENCH_CXX) -O2 -g -std=c++17 -fno-math-errno -fno-trapping-math -ffp-contract=off -Wno-psabi -Inative/include -Inative/src \
		-o $@ bench/profile/build_probe.cpp $(wildcard native/src/*.cpp) -lpthread

# In-process A/B of library builds on a benchmark folder (bench/profile/lib_ab.cpp):
# `build/bench/lib_ab DIR occluded ta_b 7 /tmp/before.so /tmp/after.so`.
bench-lib-ab: $(BENCH_BIN)/lib_ab
$(BENCH_BIN)/lib_ab: bench/profile/lib_ab.cpp bench/embree_harness/rayio.h native/include/sightline_kd.h
	mkdir -p $(BENCH_BIN)
	$(BENCH_CXX) $(BENCH_CXXFLAGS) -Inative/include -o $@ $< -ldl

# Instructions per ray against Embree's C API, counted by callgrind (Debian's valgrind, installed
# when missing): `make bench-instructions ARGS="--scenes balls:10000 --rays 5000"`.
bench-instructions: setup bench-deps $(BENCH_BIN)/embree_bench $(BENCH_BIN)/trace
	@command -v valgrind >/dev/null || { apt-get install -y valgrind || { apt-get update && apt-get install -y valgrind; }; }
	$(VPY) -m bench.instructions $(ARGS)

# One pass of the shipped library over a benchmark folder: the callgrind target above.
$(BENCH_BIN)/trace: bench/profile/trace.cpp bench/embree_harness/rayio.h $(LIB)
	mkdir -p $(BENCH_BIN)
	$(BENCH_CXX) $(BENCH_CXXFLAGS) -Inative/include -o $@ $< -L$(LIBDIR) -lsightline_kd -Wl,-rpath,$(abspath $(LIBDIR))

# Debian's Embree (the C API the harness links) and matplotlib for the plot; matplotlib goes
# into the venv only, because the add-on and the tests do not need it.
bench-deps: $(VENV)/.bench-installed
	@dpkg -s libembree-dev >/dev/null 2>&1 || { apt-get update && apt-get install -y libembree-dev; }

$(VENV)/.bench-installed: $(VENV)/.installed
	$(VPY) -m pip install -q --disable-pip-version-check "$(MATPLOTLIB)"
	touch $@

bench-harness: $(BENCH_BIN)/embree_bench $(BENCH_BIN)/oracle

$(BENCH_BIN)/embree_bench: bench/embree_harness/embree_bench.cpp bench/embree_harness/rayio.h
	@dpkg -s libembree-dev >/dev/null 2>&1 || { apt-get update && apt-get install -y libembree-dev; }
	mkdir -p $(BENCH_BIN)
	$(BENCH_CXX) $(BENCH_CXXFLAGS) -o $@ $< -lembree3 -lpthread

$(BENCH_BIN)/oracle: bench/embree_harness/oracle.cpp bench/embree_harness/rayio.h
	mkdir -p $(BENCH_BIN)
	$(BENCH_CXX) $(BENCH_CXXFLAGS) -o $@ $< -lpthread

bench-clean:
	rm -rf $(BENCH_BIN) build/bench/scenes
