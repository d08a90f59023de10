# SPDX-License-Identifier: GPL-3.0-or-later
# `make extension`: one installable zip per platform, built with Blender's own blender_ext.py
# (from the bpy wheel, no Blender binary needed).
#
# Each platform gets a staging folder holding exactly what ships: the manifest, the root
# __init__.py, addon/ (Python only) and the sightline_kd wrapper with that platform's compiled
# library as a subpackage of the extension (sightline_kd/lib/<library>). blender_ext.py's
# --split-platforms names the zip and writes [build.generated] platforms into its manifest
# (it builds a zip for every manifest platform from each staging folder; only the one that
# matches the folder's library is kept). To add a platform: list it in the manifest's
# `platforms` and in EXT_PLATFORMS, and name its library with EXT_LIB_<platform>.

EXT_VERSION := $(shell sed -n 's/^version = "\(.*\)"/\1/p' blender_manifest.toml)
EXT_PLATFORMS := linux-x64 windows-x64
EXT_LIB_linux-x64 := $(LIB)
# $(WIN_DLL) of mk/windows.mk (read after this file, so spelled out; its rule builds it).
EXT_LIB_windows-x64 := build/windows/sightline_kd.dll
EXT_STAGE := build/extension
BLENDER_EXT = $(firstword $(wildcard $(VENV)/lib/python*/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py))
EXT_PY_SOURCES := blender_manifest.toml __init__.py $(shell find addon -name '*.py' 2>/dev/null) \
	$(wildcard native/python/sightline_kd/*.py)
ext_zip = dist/sightline-$(EXT_VERSION)-$(subst -,_,$(1)).zip
EXT_ZIPS := $(foreach p,$(EXT_PLATFORMS),$(call ext_zip,$(p)))
# The zip this machine can install (demo, tests).
EXT_PLATFORM_HERE := linux-x64

.PHONY: extension extension-validate
extension: $(EXT_ZIPS)

define EXT_RULE
$(call ext_zip,$(1)): $(EXT_PY_SOURCES) $(EXT_LIB_$(1)) $(VENV)/.installed
	rm -rf $(EXT_STAGE)/$(1) $(EXT_STAGE)/$(1)-out
	mkdir -p $(EXT_STAGE)/$(1)/sightline_kd/lib $(EXT_STAGE)/$(1)-out dist
	cp blender_manifest.toml __init__.py $(EXT_STAGE)/$(1)/
	find addon -name '*.py' -exec install -D -m 644 {} $(EXT_STAGE)/$(1)/{} \;
	cp native/python/sightline_kd/*.py $(EXT_STAGE)/$(1)/sightline_kd/
	cp $(EXT_LIB_$(1)) $(EXT_STAGE)/$(1)/sightline_kd/lib/
	$(VPY) $$(BLENDER_EXT) build --source-dir $(EXT_STAGE)/$(1) --output-dir $(EXT_STAGE)/$(1)-out --split-platforms
	mv $(EXT_STAGE)/$(1)-out/$(notdir $(call ext_zip,$(1))) $$@
endef
$(foreach p,$(EXT_PLATFORMS),$(eval $(call EXT_RULE,$(p))))

extension-validate: extension
	for z in $(EXT_ZIPS); do $(VPY) $(BLENDER_EXT) validate $$z || exit 1; done

# The add-on tests install the built zip, so it must exist before pytest runs.
test-python test-python313 test-python42: extension
