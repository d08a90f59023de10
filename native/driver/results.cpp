// SPDX-License-Identifier: GPL-3.0-or-later
#include "results.h"

#include <cinttypes>
#include <cstdio>
#include <cstring>

namespace {

const char kMagic[8] = {'S', 'L', 'D', 'R', 'V', '0', '0', '1'};

size_t element_size(Kind kind) {
  switch (kind) {
    case Kind::F32: case Kind::I32: return 4;
    case Kind::F64: case Kind::I64: return 8;
    case Kind::U8: case Kind::TEXT: return 1;
  }
  return 0;
}

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::F32: return "f32";
    case Kind::I32: return "i32";
    case Kind::U8: return "u8";
    case Kind::F64: return "f64";
    case Kind::I64: return "i64";
    case Kind::TEXT: return "text";
  }
  return "?";
}

// Distance in units in the last place: floats mapped to a monotonic integer line.
int64_t ordered(float f) {
  int32_t i;
  std::memcpy(&i, &f, 4);
  return i < 0 ? -int64_t(i & 0x7fffffff) : int64_t(i);
}
int64_t ordered(double d) {
  int64_t i;
  std::memcpy(&i, &d, 8);
  return i < 0 ? -(i & 0x7fffffffffffffffLL) : i;
}

template <typename T>
T element(const Record& r, uint64_t i) {
  T value;
  std::memcpy(&value, r.bytes.data() + i * sizeof(T), sizeof(T));
  return value;
}

void describe(const Record& r, uint64_t i, char* out, size_t size) {
  switch (r.kind) {
    case Kind::F32: {
      float f = element<float>(r, i);
      uint32_t bits;
      std::memcpy(&bits, &f, 4);
      std::snprintf(out, size, "%a (0x%08" PRIx32 ")", double(f), bits);
      break;
    }
    case Kind::F64: std::snprintf(out, size, "%a", element<double>(r, i)); break;
    case Kind::I32: std::snprintf(out, size, "%" PRId32, element<int32_t>(r, i)); break;
    case Kind::I64: std::snprintf(out, size, "%" PRId64, element<int64_t>(r, i)); break;
    case Kind::U8: case Kind::TEXT: std::snprintf(out, size, "%u", unsigned(r.bytes[i])); break;
  }
}

// Returns the number of differing elements and prints a summary of them.
uint64_t compare_record(const Record& a, const Record& b) {
  if (a.kind == Kind::TEXT) {
    if (a.bytes == b.bytes) return 0;
    std::printf("  %s differs:\n    A: %.*s\n    B: %.*s\n", a.name.c_str(), int(a.bytes.size()),
                reinterpret_cast<const char*>(a.bytes.data()), int(b.bytes.size()),
                reinterpret_cast<const char*>(b.bytes.data()));
    return 1;
  }
  const size_t size = element_size(a.kind);
  uint64_t differing = 0, first = 0;
  int64_t max_ulp = 0;
  for (uint64_t i = 0; i < a.count; ++i) {
    if (std::memcmp(a.bytes.data() + i * size, b.bytes.data() + i * size, size) == 0) continue;
    if (differing++ == 0) first = i;
    int64_t ulp = 0;
    if (a.kind == Kind::F32) ulp = ordered(element<float>(a, i)) - ordered(element<float>(b, i));
    if (a.kind == Kind::F64) ulp = ordered(element<double>(a, i)) - ordered(element<double>(b, i));
    if (ulp < 0) ulp = -ulp;
    if (ulp > max_ulp) max_ulp = ulp;
  }
  if (differing) {
    char va[96], vb[96];
    describe(a, first, va, sizeof va);
    describe(b, first, vb, sizeof vb);
    std::printf("  %s (%s): %" PRIu64 " of %" PRIu64 " differ; first at %" PRIu64 ": A %s, B %s",
                a.name.c_str(), kind_name(a.kind), differing, a.count, first, va, vb);
    if (a.kind == Kind::F32 || a.kind == Kind::F64) std::printf("; max %" PRId64 " ulp", max_ulp);
    std::printf("\n");
  }
  return differing;
}

}  // namespace

void ResultWriter::put(const std::string& name, Kind kind, const void* data, size_t n, size_t size) {
  auto append = [this](const void* p, size_t len) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    buffer_.insert(buffer_.end(), c, c + len);
  };
  const uint32_t name_len = uint32_t(name.size());
  const uint32_t type = uint32_t(kind);
  const uint64_t count = n;
  append(&name_len, 4);
  append(name.data(), name.size());
  append(&type, 4);
  append(&count, 8);
  if (n) append(data, n * size);
  ++records_;
}

bool ResultWriter::save(const std::string& path, std::string& error) const {
  std::FILE* f = std::fopen(path.c_str(), "wb");  // "b": no newline translation on Windows
  if (!f) {
    error = "cannot write " + path;
    return false;
  }
  bool ok = std::fwrite(kMagic, 1, 8, f) == 8 &&
            std::fwrite(buffer_.data(), 1, buffer_.size(), f) == buffer_.size();
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) error = "short write to " + path;
  return ok;
}

bool load_records(const std::string& path, std::vector<Record>& out, std::string& error) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    error = "cannot read " + path;
    return false;
  }
  std::vector<unsigned char> data;
  unsigned char chunk[1 << 16];
  size_t got;
  while ((got = std::fread(chunk, 1, sizeof chunk, f)) > 0) data.insert(data.end(), chunk, chunk + got);
  std::fclose(f);
  if (data.size() < 8 || std::memcmp(data.data(), kMagic, 8) != 0) {
    error = path + " is not a driver results file";
    return false;
  }
  size_t at = 8;
  auto take = [&](void* dst, size_t len) {
    if (data.size() - at < len) return false;
    std::memcpy(dst, data.data() + at, len);
    at += len;
    return true;
  };
  while (at < data.size()) {
    Record r;
    uint32_t name_len = 0, type = 0;
    if (!take(&name_len, 4) || data.size() - at < name_len) break;
    r.name.assign(reinterpret_cast<const char*>(data.data() + at), name_len);
    at += name_len;
    if (!take(&type, 4) || !take(&r.count, 8)) break;
    r.kind = Kind(type);
    const size_t size = element_size(r.kind);
    if (size == 0 || r.count > (data.size() - at) / size) break;
    r.bytes.assign(data.begin() + long(at), data.begin() + long(at + r.count * size));
    at += r.count * size;
    out.push_back(std::move(r));
  }
  if (at != data.size()) {
    error = path + " is truncated or corrupt at byte " + std::to_string(at);
    return false;
  }
  return true;
}

int64_t compare_files(const std::string& path_a, const std::string& path_b) {
  std::vector<Record> a, b;
  std::string error;
  if (!load_records(path_a, a, error) || !load_records(path_b, b, error)) {
    std::printf("compare: %s\n", error.c_str());
    return -1;
  }
  if (a.size() != b.size()) {
    std::printf("compare: %zu records in %s, %zu in %s\n", a.size(), path_a.c_str(), b.size(), path_b.c_str());
    return -1;
  }
  uint64_t values = 0, differing = 0, records_differing = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].name != b[i].name || a[i].kind != b[i].kind || a[i].count != b[i].count) {
      std::printf("compare: record %zu is %s (%s, %" PRIu64 ") in A but %s (%s, %" PRIu64 ") in B\n", i,
                  a[i].name.c_str(), kind_name(a[i].kind), a[i].count, b[i].name.c_str(),
                  kind_name(b[i].kind), b[i].count);
      return -1;
    }
    values += a[i].count;
    const uint64_t d = compare_record(a[i], b[i]);
    differing += d;
    records_differing += d != 0;
  }
  std::printf("compare: %zu records, %" PRIu64 " values; %" PRIu64 " values differ in %" PRIu64 " records\n",
              a.size(), values, differing, records_differing);
  return int64_t(differing);
}
