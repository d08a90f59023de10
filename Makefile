# SPDX-License-Identifier: GPL-3.0-or-later
# Sightline. `make demo` and `make test` are the two set-up commands on a fresh machine.
SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
VENV313 := .venv313
# The oldest Blender the manifest allows (blender_version_min): its add-on tests run too.
VENV42 := .venv42
BUILD := build/native
LIBDIR := native/python/sightline_kd/lib
LIB := $(LIBDIR)/libsightline_kd.so
NATIVE_SOURCES := $(wildcard native/src/*.cpp native/src/*.h native/include/*.h) native/CMakeLists.txt
# The test driver (native/driver/), built for Linux, Windows and ThreadSanitizer.
DRIVER_SOURCES := $(wildcard native/driver/*.cpp native/driver/*.h) native/driver/CMakeLists.txt \
	native/include/sightline_kd.h
JOBS ?= $(shell nproc 2>/dev/null || echo 2)

# Python 3.13 for the bpy 5.3 run: the pyenv shim fails unless PYENV_VERSION is set, so try the
# command first and then pyenv's own copy. Empty when there is none.
PY313 := $(shell for c in python3.13 "$$(pyenv root 2>/dev/null)/versions/3.13.0/bin/python3.13"; do \
	"$$c" --version >/dev/null 2>&1 && { echo "$$c"; break; }; done)

# Each area adds its own targets (and its checks to TEST_TARGETS) in mk/*.mk.
TEST_TARGETS :=
-include $(sort $(wildcard mk/*.mk))

.PHONY: help setup native venv test test-python test-python313 test-python42 demo clean
help:
	@echo "make demo   - set up, then run the demo job"
	@echo "make test   - set up, then run the whole test suite"
	@echo "make setup  - create .venv, install pinned dependencies, build the native library"

# --- set-up: idempotent, quick when nothing changed -----------------------------------------
setup: venv native

venv: $(VENV)/.installed
$(VENV)/.installed: requirements.txt
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --disable-pip-version-check -r requirements.txt
	$(VPY) tests/tools/dev_install.py native/python
	touch $@

native: $(LIB)
$(LIB): $(NATIVE_SOURCES)
	cmake -S native -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	cmake --build $(BUILD) -j $(JOBS)
	mkdir -p $(LIBDIR)
	# A new file renamed into place: overwriting the old one in place would crash (SIGBUS)
	# every process that has it loaded, such as a running benchmark.
	cp $(BUILD)/libsightline_kd.so $(LIB).tmp && mv -f $(LIB).tmp $(LIB)

$(VENV313)/.installed: requirements-313.txt
	test -x $(VENV313)/bin/python || $(PY313) -m venv $(VENV313)
	$(VENV313)/bin/python -m pip install -q --disable-pip-version-check -r requirements-313.txt
	$(VENV313)/bin/python tests/tools/dev_install.py native/python
	touch $@

$(VENV42)/.installed: requirements-42.txt
	test -x $(VENV42)/bin/python || $(PYTHON) -m venv $(VENV42)
	$(VENV42)/bin/python -m pip install -q --disable-pip-version-check -r requirements-42.txt
	$(VENV42)/bin/python tests/tools/dev_install.py native/python
	touch $@

# --- tests -----------------------------------------------------------------------------------
test: setup test-python test-python313 test-python42 $(TEST_TARGETS)

test-python: setup
	$(VPY) -m pytest -q tests

test-python313: native
ifneq ($(PY313),)
	$(MAKE) --no-print-directory $(VENV313)/.installed
	$(VENV313)/bin/python -m pytest -q tests
else
	@echo "python3.13 not found: skipping the bpy 5.3.0 run"
endif

# Blender 4.2 LTS: only the suites that touch Blender (the add-on, and the zips checked by its
# own blender_ext.py); the native library and its wrapper do not depend on bpy's version.
test-python42: native $(VENV42)/.installed
	$(VENV42)/bin/python -m pytest -q tests/addon tests/windows

# The main job: a generated scene baked by the built extension installed into a throwaway
# profile; writes out/demo.blend, out/demo.png, out/demo_camera.png, out/compare.json.
demo: setup extension
	$(VPY) demo/run_demo.py $(call ext_zip,$(EXT_PLATFORM_HERE)) out

clean:
	rm -rf build dist out $(LIBDIR)
