// Length-checked binary records for checkpoints; every failure becomes a std::runtime_error
// that names the field, so a bad file is reported rather than half-loaded.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace tdaher::learner::detail {

class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& out) : out_(out) {}

  template <class T> void value(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  // The element count, then the elements.
  template <class T> void array(std::span<const T> values) {
    value(static_cast<std::uint64_t>(values.size()));
    out_.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size_bytes()));
  }

 private:
  std::ostream& out_;
};

class BinaryReader {
 public:
  BinaryReader(std::istream& in, std::string context) : in_(in), context_(std::move(context)) {}

  [[noreturn]] void fail(const std::string& message) const { throw std::runtime_error(context_ + ": " + message); }

  template <class T> T value(const std::string& what) {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    read(reinterpret_cast<char*>(&v), sizeof(T), what);
    return v;
  }
  // An array written by BinaryWriter::array whose count must be out.size().
  template <class T> void array(std::span<T> out, const std::string& what) {
    const auto count = value<std::uint64_t>(what);
    if (count != out.size()) {
      fail(what + " has " + std::to_string(count) + " values, expected " + std::to_string(out.size()));
    }
    read(reinterpret_cast<char*>(out.data()), out.size_bytes(), what);
  }

 private:
  void read(char* data, std::size_t bytes, const std::string& what) {
    in_.read(data, static_cast<std::streamsize>(bytes));
    if (static_cast<std::size_t>(in_.gcount()) != bytes) {
      fail("stream truncated while reading " + what);
    }
  }

  std::istream& in_;
  std::string context_;
};

}  // namespace tdaher::learner::detail
