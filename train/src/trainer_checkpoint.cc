// LockstepTrainer's whole state in RUN_DIR/checkpoints/trainer.bin (and the one before it in
// trainer.prev.bin), so that `train --inproc --resume` goes on with the run it would have run. Layout: the magic, the version (i64), the
// payload's size (u64) and its CRC-32 (zlib's, u32), then the payload: the counters (epochs done,
// env steps, episodes, progress rows, skipped updates in a row, sim warnings reported: i64 each),
// the last row's wall_s (f64), the metrics the participation schedule observed (count, f64 each:
// replayed into a fresh schedule, exact for every schedule), then as length-prefixed strings the
// sampler's and the augmenter's random streams, each worker's streams (count first), the learner
// (Ddpg::save) and the replay (EpisodeStore::save).
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tdaher/learner/checksum.h"
#include "tdaher/train/lockstep_trainer.h"

namespace tdaher::train {
namespace {

using learner::crc32_of;

constexpr std::array<char, 8> kMagic{'T', 'D', 'A', 'H', 'T', 'R', 'N', 'R'};
constexpr std::int64_t kVersion = 1;

template <class T>
void put(std::ostream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof value);
}
void put_string(std::ostream& out, const std::string& s) {
  put<std::uint64_t>(out, s.size());
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}
template <class R>
std::string text_of(const R& rng) {
  std::ostringstream out;
  out << rng;
  return out.str();
}

// Reads the payload; every shortfall is the same error, naming the file.
class Reader {
 public:
  Reader(std::string_view bytes, std::string path) : bytes_(bytes), path_(std::move(path)) {}
  template <class T>
  T get() {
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
  bool done() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(path_ + ": " + why);
  }

 private:
  void need(std::size_t n) const {
    if (bytes_.size() - at_ < n) fail("the trainer checkpoint is cut short");
  }
  std::string_view bytes_;
  std::string path_;
  std::size_t at_ = 0;
};

template <class R>
void rng_from_text(Reader& r, R& rng, const char* what) {
  std::istringstream in(r.get_string());
  R loaded;
  in >> loaded;
  if (in.fail()) r.fail(std::string("the ") + what + " random stream does not read back");
  rng = loaded;
}

}  // namespace

std::string LockstepTrainer::checkpoint_path(const std::string& run_dir) {
  return (std::filesystem::path(run_dir) / "checkpoints" / "trainer.bin").string();
}

std::string LockstepTrainer::previous_checkpoint_path(const std::string& run_dir) {
  return (std::filesystem::path(run_dir) / "checkpoints" / "trainer.prev.bin").string();
}

void LockstepTrainer::save_state(int epochs_done, double wall_s) const {
  std::ostringstream payload;
  for (const std::int64_t v : {static_cast<std::int64_t>(epochs_done), env_steps_, episodes_,
                               static_cast<std::int64_t>(rows_written_), static_cast<std::int64_t>(skipped_in_a_row_),
                               sim_warnings_reported_}) {
    put(payload, v);
  }
  put(payload, wall_s);
  put<std::uint64_t>(payload, metrics_observed_.size());
  for (const double m : metrics_observed_) put(payload, m);
  put_string(payload, text_of(sample_rng_));
  put_string(payload, text_of(augment_rng_));
  put<std::uint64_t>(payload, workers_.size());
  for (const auto& w : workers_) put_string(payload, w->save_streams());
  std::ostringstream learner;
  ddpg_.save(learner);
  put_string(payload, learner.str());
  std::ostringstream replay;
  store_.save(replay);
  put_string(payload, replay.str());
  const std::string bytes = payload.str();
  // Two are kept: should this one be lost or broken, a resume falls back to the one before.
  const std::string path = checkpoint_path(run_dir_);
  if (std::filesystem::exists(path)) std::filesystem::rename(path, previous_checkpoint_path(run_dir_));
  experiment::write_file_atomically(path, [&](std::ostream& out) {
    out.write(kMagic.data(), kMagic.size());
    put(out, kVersion);
    put<std::uint64_t>(out, bytes.size());
    put(out, crc32_of(bytes));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

namespace {

// The file's whole contents after its framing (magic, version, size, checksum) is checked;
// throws std::runtime_error naming `path` and what is wrong. `all` keeps the bytes.
std::string_view checked_payload(const std::string& path, std::string& all) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error(path + ": no trainer checkpoint to resume from (has the run finished an epoch?)");
  all.assign(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
  Reader head(all, path);
  if (all.size() < kMagic.size() || !std::equal(kMagic.begin(), kMagic.end(), all.begin())) {
    head.fail("not a TDAHER trainer checkpoint");
  }
  for (std::size_t i = 0; i < kMagic.size(); ++i) head.get<char>();
  if (head.get<std::int64_t>() != kVersion) head.fail("a trainer checkpoint of another version");
  const auto size = head.get<std::uint64_t>();
  const auto crc = head.get<std::uint32_t>();
  const std::size_t header = kMagic.size() + sizeof(std::int64_t) + sizeof(std::uint64_t) + sizeof(std::uint32_t);
  const std::string_view bytes = std::string_view(all).substr(header);
  if (bytes.size() != size) head.fail("the trainer checkpoint is cut short or has bytes after its end");
  if (crc32_of(bytes) != crc) head.fail("the trainer checkpoint's checksum does not match: its bytes have changed");
  return bytes;
}

}  // namespace

void LockstepTrainer::load_state() {
  // The newest checkpoint whose framing and checksum hold: trainer.bin, else the one before it.
  std::string path = checkpoint_path(run_dir_), all;
  std::string_view bytes;
  constexpr const char* kAdvice = "; start the run anew without --resume";
  try {
    bytes = checked_payload(path, all);
  } catch (const std::runtime_error& newest) {
    const std::string previous = previous_checkpoint_path(run_dir_);
    if (!std::filesystem::exists(previous)) throw std::runtime_error(newest.what() + std::string(kAdvice));
    try {
      bytes = checked_payload(previous, all);
    } catch (const std::runtime_error& also) {
      throw std::runtime_error(std::string(newest.what()) + "; and the previous one, " + also.what() + kAdvice);
    }
    std::fprintf(stderr, "warning: %s; resuming from the previous checkpoint, %s\n", newest.what(), previous.c_str());
    path = previous;
  }

  // Called only by the constructor: a bad file throws and the trainer is never made.
  Reader r(bytes, path);
  const auto epochs_done = r.get<std::int64_t>(), env_steps = r.get<std::int64_t>(), episodes = r.get<std::int64_t>(),
             rows = r.get<std::int64_t>(), skipped = r.get<std::int64_t>(), warnings = r.get<std::int64_t>();
  const auto wall_s = r.get<double>();
  if (epochs_done < 0 || env_steps < 0 || episodes < 0 || rows < 0 || skipped < 0 || warnings < 0 || !(wall_s >= 0)) {
    r.fail("the trainer checkpoint's counters are out of range");
  }
  const auto n_metrics = r.get<std::uint64_t>();
  if (n_metrics > bytes.size() / sizeof(double)) r.fail("the trainer checkpoint holds an implausible metric count");
  metrics_observed_.resize(n_metrics);
  for (double& m : metrics_observed_) m = r.get<double>();
  if (schedule_) {
    for (const double m : metrics_observed_) schedule_->observe(m);
  }
  rng_from_text(r, sample_rng_, "sampler's");
  rng_from_text(r, augment_rng_, "augmenter's");
  if (r.get<std::uint64_t>() != workers_.size()) {
    r.fail("the trainer checkpoint has another number of workers than train.n_actors = " + std::to_string(workers_.size()));
  }
  try {
    for (const auto& w : workers_) w->load_streams(r.get_string());
    std::istringstream learner(r.get_string());
    ddpg_.load(learner);
    std::istringstream replay(r.get_string());
    store_.load(replay);
  } catch (const std::runtime_error& e) {
    if (std::string_view(e.what()).starts_with(path)) throw;
    r.fail(e.what());
  }
  if (!r.done()) r.fail("the trainer checkpoint has bytes after its end");
  first_epoch_ = static_cast<int>(epochs_done);
  env_steps_ = env_steps;
  episodes_ = episodes;
  rows_written_ = static_cast<int>(rows);
  skipped_in_a_row_ = static_cast<int>(skipped);
  sim_warnings_reported_ = warnings;
  resumed_wall_s_ = wall_s;
}

}  // namespace tdaher::train
