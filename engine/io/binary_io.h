#pragma once
//! Little-endian binary records for the job files of a sharded run
//! (graph/checkpoint.h): a writer that appends to a byte string and a reader
//! that checks every length against what is left, so that a truncated or
//! damaged file is a clear error, never a read past its end or a huge
//! allocation.

#include "engine/core/errors.h"

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace scales {

static_assert(std::endian::native == std::endian::little, "job files are written in the machine's byte order");

//! 64-bit FNV-1a of `bytes`, continuing from `hash`: the content hash of a
//! job's inputs and the checksum of a job file (not a cryptographic hash).
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t hash = 14695981039346656037ull);

class ByteWriter {
public:
  template <typename T>
  void pod(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void text(std::string_view s) {
    pod<std::uint64_t>(s.size());
    out_.append(s);
  }
  //! A vector of plain values (points, triangles, ids), its length first.
  template <typename T>
  void pods(const std::vector<T>& values) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod<std::uint64_t>(values.size());
    out_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  const std::string& bytes() const { return out_; }
  std::string take() { return std::move(out_); }

private:
  std::string out_;
};

class ByteReader {
public:
  //! `name` starts every message (the file).
  ByteReader(std::string_view bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {}

  template <typename T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    std::memcpy(&value, take(sizeof(T), "a value"), sizeof(T));
    return value;
  }
  std::string text() {
    const std::uint64_t n = length(1, "a text");
    return std::string(take(n, "a text"), n);
  }
  template <typename T>
  std::vector<T> pods() {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::uint64_t n = length(sizeof(T), "a list");
    std::vector<T> values(n);
    if (n) std::memcpy(values.data(), take(n * sizeof(T), "a list"), n * sizeof(T));
    return values;
  }
  //! A count of records of at least `min_record_bytes` each, checked
  //! against what is left of the file.
  std::uint64_t length(std::size_t min_record_bytes, const char* what) {
    const auto n = pod<std::uint64_t>();
    if (min_record_bytes > 0 && n > left() / min_record_bytes)
      throw InvalidInput(name_ + ": damaged or truncated (" + what + " of " + std::to_string(n) +
                         " entries is longer than the file)");
    return n;
  }
  std::size_t left() const { return bytes_.size() - at_; }
  std::size_t offset() const { return at_; }
  const std::string& name() const { return name_; }

private:
  const char* take(std::size_t n, const char* what) {
    if (n > left())
      throw InvalidInput(name_ + ": truncated (" + what + " at byte " + std::to_string(at_) + " runs past its end)");
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  std::string_view bytes_;
  std::size_t at_ = 0;
  std::string name_;
};

}  // namespace scales
