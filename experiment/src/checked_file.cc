#include "tdaher/experiment/checked_file.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "tdaher/experiment/run_folder.h"
#include "tdaher/util/crc32.h"

namespace tdaher::experiment {

void write_checked_file(const std::string& path, const Magic& magic, std::int64_t version, std::string_view payload,
                        bool keep_previous) {
  PayloadWriter head;
  head.put(magic);
  head.put(version);
  head.put<std::uint64_t>(payload.size());
  head.put(util::crc32_of(payload));
  write_file_atomically(
      path,
      [&](std::ostream& out) {
        out << head.bytes();
        out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
      },
      keep_previous);
}

std::string read_checked_file(const std::string& path, const Magic& magic, std::int64_t version,
                              const std::string& what) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error(path + ": cannot read the " + what);
  std::string all(std::istreambuf_iterator<char>(file), {});
  PayloadReader head(all, path);
  if (all.size() < magic.size() || !std::equal(magic.begin(), magic.end(), all.begin())) {
    head.fail("not a TDAHER " + what);
  }
  constexpr std::size_t kHeader = sizeof(Magic) + sizeof(std::int64_t) + sizeof(std::uint64_t) + sizeof(std::uint32_t);
  if (all.size() < kHeader) head.fail("the " + what + " is cut short");
  head.get<Magic>();
  if (head.get<std::int64_t>() != version) {
    head.fail("a " + what + " of another version (this build reads version " + std::to_string(version) + ")");
  }
  const auto size = head.get<std::uint64_t>();
  const auto crc = head.get<std::uint32_t>();
  std::string payload = all.substr(kHeader);
  if (payload.size() < size) head.fail("the " + what + " is cut short");
  if (payload.size() > size) head.fail("the " + what + " has bytes after its end");
  if (util::crc32_of(payload) != crc) head.fail("the " + what + "'s checksum does not match: its bytes have changed");
  return payload;
}

void CheckpointSlot::save(std::string_view payload) const {
  write_checked_file(path_, magic_, version_, payload, /*keep_previous=*/true);
}

LoadedCheckpoint CheckpointSlot::load(
    const std::function<void(std::string_view payload, const std::string& file)>& use) const {
  return load_newest(path_, [&](const std::string& file) {
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) throw std::runtime_error(file + ": no " + what_ + " to resume from");
    use(read_checked_file(file, magic_, version_, what_), file);
  });
}

}  // namespace tdaher::experiment
