// SPDX-License-Identifier: GPL-3.0-or-later
// Decodes a fuzzer byte string into a tiny scene, build options and a batch of rays.
// Every byte string is a valid case: a read past the end yields zeros. The format is
// described in README.md; make_seeds.py writes seeds in it.
#ifndef SIGHTLINE_FUZZ_INPUT_H
#define SIGHTLINE_FUZZ_INPUT_H

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sightline_kd.h"

namespace fuzz {

class Reader {
 public:
  Reader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  float raw_float();
  bool exhausted() const { return pos_ >= size_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

enum SceneMode { SCENE_SOUP = 0, SCENE_TETRA = 1, SCENE_BOX = 2, SCENE_COPIES = 3 };

struct Case {
  int mode = SCENE_SOUP;
  bool per_ray_bounds = false;  // tmin/tmax stride 1 instead of 0
  bool check_threads = false;   // also run with 2 threads and demand identical results
  bool probe_invalid = false;   // also call the ABI with invalid arguments
  bool probe_cancel = false;    // also run a batch and a build with cancel preset
  double scale = 1.0, offset = 0.0;
  SlBuildOptions options{};
  std::vector<float> vertices;    // (n,3)
  std::vector<int32_t> triangles; // (m,3), indices always in range
  // The closed object (tetrahedron or box) occupies triangles [0, closed_triangles).
  int closed_triangles = 0;
  std::vector<float> origins, directions, tmin, tmax;  // tmin/tmax: one per ray
  uint8_t weird_option = 0;  // which unusual build option probe_invalid tries
  std::vector<uint8_t> origin_inside;  // 1: origin built strictly inside the closed object
  size_t ray_count() const { return origins.size() / 3; }
};

Case decode(const uint8_t* data, size_t size);

}  // namespace fuzz

#endif
