# SPDX-License-Identifier: GPL-3.0-or-later
# windows-x64: the DLL cross-compiled with Debian's mingw-w64, and the check that the Windows
# build, run under Wine, gives bit-identical results to the Linux build (native/driver/).
#
#   make windows-dll    build/windows/sightline_kd.dll (static: needs only Windows' own DLLs)
#   make test-windows   install what is missing, build both drivers and both libraries, run the
#                       corpus natively and under Wine, compare bit for bit, check the DLL
#                       and both platform zips (tests/windows/)

WIN_BUILD := build/windows
WIN_DLL := $(WIN_BUILD)/sightline_kd.dll
WIN_TOOLCHAIN := native/toolchains/mingw-w64-x86_64.cmake
DRIVER_LINUX := build/driver-linux/sl_driver
DRIVER_WINDOWS := build/driver-windows/sl_driver.exe
WINDOWS_TEST_OUT := build/windows-test
WINDOWS_PACKAGES := g++-mingw-w64-x86-64 wine64
# wine64's own loader: /usr/bin/wine comes from the optional `wine` package and nags about wine32.
WINE64 := /usr/lib/wine/wine64
WINESERVER64 := /usr/lib/wine/wineserver64
# No Mono or Gecko install prompts while the throwaway prefix is created.
WINE_ENV := WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml=" WINELOADER=$(WINE64)
# e.g. `make test-windows WINDOWS_DRIVER_ARGS="--scale 4"` for a larger random corpus.
WINDOWS_DRIVER_ARGS ?=
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

TEST_TARGETS += test-windows
.PHONY: windows-deps windows-dll windows-drivers test-windows

windows-deps:
	@missing=; for p in $(WINDOWS_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "windows: installing$$missing"; \
	  $(SUDO) apt-get -o DPkg::Lock::Timeout=600 update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get -o DPkg::Lock::Timeout=600 install -y -q $$missing; \
	fi

# Same sources, same CMakeLists.txt and flags as the Linux build; only the toolchain differs.
windows-dll: $(WIN_DLL)
$(WIN_DLL): $(NATIVE_SOURCES) $(WIN_TOOLCHAIN) | windows-deps
	cmake -S native -B $(WIN_BUILD) -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_TOOLCHAIN_FILE=$(abspath $(WIN_TOOLCHAIN)) >/dev/null
	cmake --build $(WIN_BUILD) -j $(JOBS)
	touch $@

windows-drivers: $(DRIVER_LINUX) $(DRIVER_WINDOWS)
$(DRIVER_LINUX): $(DRIVER_SOURCES)
	cmake -S native/driver -B build/driver-linux -DCMAKE_BUILD_TYPE=Release >/dev/null
	cmake --build build/driver-linux -j $(JOBS)
	touch $@
$(DRIVER_WINDOWS): $(DRIVER_SOURCES) $(WIN_TOOLCHAIN) | windows-deps
	cmake -S native/driver -B build/driver-windows -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_TOOLCHAIN_FILE=$(abspath $(WIN_TOOLCHAIN)) >/dev/null
	cmake --build build/driver-windows -j $(JOBS)
	touch $@

# The Linux run uses the library the wrapper loads; the Wine run uses the DLL that ships. Each
# Wine run gets a fresh prefix (about 10 s to create), so runs never share state.
test-windows: $(LIB) $(WIN_DLL) $(DRIVER_LINUX) $(DRIVER_WINDOWS) $(VENV)/.installed extension
	mkdir -p $(WINDOWS_TEST_OUT) && rm -f $(WINDOWS_TEST_OUT)/*.bin
	set -o pipefail; $(DRIVER_LINUX) run $(LIB) $(WINDOWS_TEST_OUT)/linux.bin $(WINDOWS_DRIVER_ARGS) | tee $(WINDOWS_TEST_OUT)/linux.log
	@prefix=$$(mktemp -d /tmp/sightline-wine.XXXXXX); \
	echo "windows: running $(DRIVER_WINDOWS) under Wine (WINEPREFIX=$$prefix)"; \
	WINEPREFIX=$$prefix $(WINE_ENV) $(WINE64) $(DRIVER_WINDOWS) run $(WIN_DLL) \
	  $(WINDOWS_TEST_OUT)/windows.bin $(WINDOWS_DRIVER_ARGS) > $(WINDOWS_TEST_OUT)/windows.log 2>&1; status=$$?; \
	WINEPREFIX=$$prefix $(WINESERVER64) -k 2>/dev/null; rm -rf "$$prefix"; \
	tr -d '\r' < $(WINDOWS_TEST_OUT)/windows.log | tail -n 3; \
	if [ $$status != 0 ]; then cat $(WINDOWS_TEST_OUT)/windows.log; exit $$status; fi
	$(DRIVER_LINUX) compare $(WINDOWS_TEST_OUT)/linux.bin $(WINDOWS_TEST_OUT)/windows.bin
	SIGHTLINE_WINDOWS_DLL=$(abspath $(WIN_DLL)) SIGHTLINE_REQUIRE_WINDOWS=1 $(VPY) -m pytest -q tests/windows
