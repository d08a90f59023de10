// SPDX-License-Identifier: GPL-3.0-or-later
// The results file: a flat list of named, typed arrays, written byte for byte as the
// library returned them (both targets are little-endian x86-64), so that two files are
// bit-identical exactly when every result is.
//
// Layout: 8-byte magic "SLDRV001", then records of
//   u32 name length, name bytes, u32 type, u64 element count, raw elements.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

enum class Kind : uint32_t { F32 = 1, I32 = 2, U8 = 3, F64 = 4, I64 = 5, TEXT = 6 };

struct Record {
  std::string name;
  Kind kind = Kind::U8;
  uint64_t count = 0;
  std::vector<unsigned char> bytes;
};

class ResultWriter {
 public:
  void add(const std::string& name, const float* data, size_t n) { put(name, Kind::F32, data, n, 4); }
  void add(const std::string& name, const int32_t* data, size_t n) { put(name, Kind::I32, data, n, 4); }
  void add(const std::string& name, const uint8_t* data, size_t n) { put(name, Kind::U8, data, n, 1); }
  void add(const std::string& name, const double* data, size_t n) { put(name, Kind::F64, data, n, 8); }
  void add(const std::string& name, const int64_t* data, size_t n) { put(name, Kind::I64, data, n, 8); }
  void add_text(const std::string& name, const std::string& text) {
    put(name, Kind::TEXT, text.data(), text.size(), 1);
  }
  size_t records() const { return records_; }
  bool save(const std::string& path, std::string& error) const;

 private:
  void put(const std::string& name, Kind kind, const void* data, size_t n, size_t size);
  std::vector<unsigned char> buffer_;
  size_t records_ = 0;
};

bool load_records(const std::string& path, std::vector<Record>& out, std::string& error);

// Prints every difference between two results files; returns the number of differing values
// (0: bit-identical), or -1 when a file cannot be read or the record lists do not match.
int64_t compare_files(const std::string& a, const std::string& b);
