// The framing every multi-part checkpoint of a run folder shares (the in-process trainer's
// trainer.bin, the replay's replay.bin): an 8-byte magic, a version (i64), the payload's size
// (u64) and its CRC-32 (u32), then the payload. A reader checks all four before it reads a field,
// so a file cut short, of another kind or version, or with one changed byte is refused with the
// file's name and what is wrong; PayloadReader then reads the payload's fields with the same care.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "tdaher/experiment/run_folder.h"

namespace tdaher::experiment {

using Magic = std::array<char, 8>;

// Writes the framed payload to `path` atomically (write_file_atomically, keeping the previous).
void write_checked_file(const std::string& path, const Magic& magic, std::int64_t version, std::string_view payload,
                        bool keep_previous = false);
// The payload of `path`, its framing checked. `what` names the kind of file in errors ("trainer
// checkpoint"). Throws std::runtime_error "PATH: why".
std::string read_checked_file(const std::string& path, const Magic& magic, std::int64_t version,
                              const std::string& what);

// One framed checkpoint file of a run folder and the one before it: save() writes it atomically
// and keeps the file it replaces as PATH.prev; load() hands `use` the newest payload whose framing
// holds and that `use` takes (it throws to refuse one), falling back once to PATH.prev
// (load_newest). A missing file is refused as "PATH: no WHAT to resume from".
class CheckpointSlot {
 public:
  CheckpointSlot(std::string path, const Magic& magic, std::int64_t version, std::string what)
      : path_(std::move(path)), magic_(magic), version_(version), what_(std::move(what)) {}
  void save(std::string_view payload) const;
  LoadedCheckpoint load(const std::function<void(std::string_view payload, const std::string& file)>& use) const;

 private:
  std::string path_;
  Magic magic_;
  std::int64_t version_;
  std::string what_;
};

// Fields of a payload: trivially copyable values and length-prefixed byte strings.
class PayloadWriter {
 public:
  template <class T> void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&value), sizeof value);
  }
  void put_string(std::string_view s) {
    put<std::uint64_t>(s.size());
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
  }
  template <class R> void put_rng(const R& rng) {
    std::ostringstream text;
    text << rng;
    put_string(text.str());
  }
  std::string bytes() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

class PayloadReader {
 public:
  // `context` starts every error ("PATH").
  PayloadReader(std::string_view bytes, std::string context) : bytes_(bytes), context_(std::move(context)) {}
  template <class T> T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    need(sizeof value);
    std::memcpy(&value, bytes_.data() + at_, sizeof value);
    at_ += sizeof value;
    return value;
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(bytes_.substr(at_, n));
    at_ += n;
    return s;
  }
  template <class R> void get_rng(R& rng, const std::string& what) {
    std::istringstream in(get_string());
    R loaded;
    in >> loaded;
    if (in.fail()) fail("the " + what + " random stream does not read back");
    rng = loaded;
  }
  // A count that must fit in the bytes left at `bytes_each` per item.
  std::uint64_t get_count(std::size_t bytes_each, const std::string& what) {
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - at_) / std::max<std::size_t>(bytes_each, 1)) fail("an implausible " + what + " count");
    return n;
  }
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& why) const { throw std::runtime_error(context_ + ": " + why); }
  const std::string& context() const { return context_; }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - at_ < n) fail("cut short");
  }
  std::string_view bytes_;
  std::string context_;
  std::size_t at_ = 0;
};

}  // namespace tdaher::experiment
