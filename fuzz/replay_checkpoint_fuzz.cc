// EpisodeStore::load (the replay checkpoint) on arbitrary bytes. Holds: a rejected stream is a
// std::runtime_error and leaves the store as it was; an accepted one saves back to the same bytes.
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fuzz_util.h"
#include "tdaher/replay/episode_store.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The shape and capacity of the seeds fuzz_seeds writes.
  tdaher::replay::EpisodeStore store({5, 3, 4, 3}, 4 * 3);
  const std::string before = saved(store);
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    store.load(in);
  } catch (const std::runtime_error&) {
    FUZZ_CHECK(saved(store) == before);
    return 0;
  }
  const std::string after = saved(store);
  tdaher::replay::EpisodeStore again({5, 3, 4, 3}, 4 * 3);
  std::istringstream in2(after);
  again.load(in2);
  FUZZ_CHECK(saved(again) == after);
  return 0;
}
