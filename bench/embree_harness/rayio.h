// SPDX-License-Identifier: GPL-3.0-or-later
// Raw little-endian arrays written by bench/harness_io.py: one file per array, no header;
// the element count follows from the file size.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

template <class T>
static std::vector<T> read_array(const std::string& path, bool required = true) {
  std::vector<T> out;
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    if (!required) return out;
    std::fprintf(stderr, "cannot open %s\n", path.c_str());
    std::exit(2);
  }
  std::fseek(f, 0, SEEK_END);
  long bytes = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  out.resize(bytes / sizeof(T));
  if (std::fread(out.data(), sizeof(T), out.size(), f) != out.size()) {
    std::fprintf(stderr, "short read on %s\n", path.c_str());
    std::exit(2);
  }
  std::fclose(f);
  return out;
}

template <class T>
static void write_array(const std::string& path, const std::vector<T>& data) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(data.data(), sizeof(T), data.size(), f) != data.size()) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    std::exit(2);
  }
  std::fclose(f);
}

// A benchmark folder: the scene and one ray set (bench/engines.py write_scene, write_rays).
struct RayFolder {
  std::vector<float> V;  // vertices, n x 3
  std::vector<int> T;    // triangles, m x 3
  std::vector<float> O, D, tmin, tmax;
};

static RayFolder read_ray_folder(const std::string& dir) {
  RayFolder f;
  f.V = read_array<float>(dir + "/V.f32");
  f.T = read_array<int>(dir + "/T.i32");
  f.O = read_array<float>(dir + "/O.f32");
  f.D = read_array<float>(dir + "/D.f32");
  f.tmin = read_array<float>(dir + "/tmin.f32");
  f.tmax = read_array<float>(dir + "/tmax.f32");
  return f;
}
