// SPDX-License-Identifier: GPL-3.0-or-later
// Loads the library at run time (dlopen / LoadLibrary), the way ctypes does, so the driver
// tests the exact file that ships, given by path.
#pragma once
#include <string>

#include "sightline_kd.h"

struct SlApi {
  // decltype keeps every pointer's type identical to the header's declaration.
  decltype(&sl_abi_version) abi_version = nullptr;
  decltype(&sl_version_string) version_string = nullptr;
  decltype(&sl_last_error) last_error = nullptr;
  decltype(&sl_build_options_default) build_options_default = nullptr;
  decltype(&sl_tree_build) tree_build = nullptr;
  decltype(&sl_tree_release) tree_release = nullptr;
  decltype(&sl_tree_stats) tree_stats = nullptr;
  decltype(&sl_intersect) intersect = nullptr;
  decltype(&sl_occluded) occluded = nullptr;
};

// Fills `api`; on failure returns false and says why in `error`.
bool load_api(const std::string& path, SlApi& api, std::string& error);
