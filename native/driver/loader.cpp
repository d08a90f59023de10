// SPDX-License-Identifier: GPL-3.0-or-later
#include "loader.h"

#if defined(_WIN32)
#  include <windows.h>
#else
#  include <dlfcn.h>
#endif

namespace {

#if defined(_WIN32)
void* open_library(const std::string& path, std::string& error) {
  std::string native = path;
  for (char& c : native) {
    if (c == '/') c = '\\';  // LoadLibrary wants backslashes
  }
  // LOAD_WITH_ALTERED_SEARCH_PATH: dependencies are looked up next to the DLL, as Python does.
  HMODULE module = LoadLibraryExA(native.c_str(), nullptr, LOAD_WITH_ALTERED_SEARCH_PATH);
  if (!module) error = "LoadLibrary failed with error " + std::to_string(GetLastError());
  return reinterpret_cast<void*>(module);
}
void* find_symbol(void* library, const char* name) {
  return reinterpret_cast<void*>(GetProcAddress(static_cast<HMODULE>(library), name));
}
#else
void* open_library(const std::string& path, std::string& error) {
  void* library = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!library) error = dlerror();
  return library;
}
void* find_symbol(void* library, const char* name) { return dlsym(library, name); }
#endif

template <typename Fn>
bool resolve(void* library, const char* name, Fn& out, std::string& error) {
  void* symbol = find_symbol(library, name);
  if (!symbol) {
    error = std::string("symbol not exported: ") + name;
    return false;
  }
  out = reinterpret_cast<Fn>(symbol);
  return true;
}

}  // namespace

bool load_api(const std::string& path, SlApi& api, std::string& error) {
  void* library = open_library(path, error);
  if (!library) {
    error = "cannot load " + path + ": " + error;
    return false;
  }
  // The library stays loaded until the process ends.
  return resolve(library, "sl_abi_version", api.abi_version, error) &&
         resolve(library, "sl_version_string", api.version_string, error) &&
         resolve(library, "sl_last_error", api.last_error, error) &&
         resolve(library, "sl_build_options_default", api.build_options_default, error) &&
         resolve(library, "sl_tree_build", api.tree_build, error) &&
         resolve(library, "sl_tree_release", api.tree_release, error) &&
         resolve(library, "sl_tree_stats", api.tree_stats, error) &&
         resolve(library, "sl_intersect", api.intersect, error) &&
         resolve(library, "sl_occluded", api.occluded, error);
}
