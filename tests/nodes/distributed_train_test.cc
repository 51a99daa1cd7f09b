// `tdaher train` distributed (replay, learner, 2 actor processes under the supervisor) on
// FetchReach with the config's 10,000 env-step budget, domain 101: it learns, an actor killed
// with SIGKILL mid-run is restarted (the supervisor says so), and the run still ends with exit 0.
// With train.profile each node says where its wall time went.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_util.h"
#include "node_test_util.h"
#include "tdaher_process.h"

namespace {

using tdaher::nodes::test::children_running;
using tdaher::nodes::test::last_row;
using tdaher::nodes::test::read_file;
using tdaher::nodes::test::recent_test_success;
using tdaher::nodes::test::rows_without_wall_time;

using namespace std::chrono_literals;
constexpr int kDomain = 101;

TEST(DistributedTrainTest, LearnsFetchReachAndSurvivesAKilledActor) {
  const std::string run = tdaher::dds::test::unique_run("dist_reach");
  const std::string dir = (std::filesystem::temp_directory_path() / run).string();
  const std::string out_path = dir + ".out";
  std::filesystem::remove_all(dir);
  // However the test ends: the killed actor's Fast DDS port files, the run folder, the output.
  struct Cleanup {
    std::string dir, out;
    ~Cleanup() {
      tdaher::dds::test::remove_leftover_shm(kDomain);
      std::filesystem::remove_all(dir);
      std::filesystem::remove(out);
    }
  } cleanup{dir, out_path};
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    execl(TDAHER_BINARY, TDAHER_BINARY, "train", "--config", TDAHER_CONFIG_DIR "/fetch_reach.yaml", "--actors", "2",
          "--run", run.c_str(), "--run-dir", dir.c_str(), "--set", "dds.domain_id=101", "--set", "train.profile=true",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::steady_clock::now() - start; };
  // Kill one actor once training is under way (the first progress row is written).
  bool killed = false;
  int status = 0;
  pid_t done = 0;
  while ((done = waitpid(pid, &status, WNOHANG)) == 0 && elapsed() < tdaher::dds::test::scaled(480s)) {
    const std::string progress = killed ? "" : read_file(dir + "/progress.csv");
    if (!killed && std::count(progress.begin(), progress.end(), '\n') >= 2) {  // header + one epoch
      const auto actors = children_running(pid, " actor ");
      if (!actors.empty()) {
        ::kill(actors.front(), SIGKILL);
        killed = true;
      }
    }
    std::this_thread::sleep_for(100ms);
  }
  if (done == 0) {  // past the bound: stop it (the supervisor stops its children)
    ::kill(pid, SIGTERM);
    waitpid(pid, &status, 0);
  }
  const double wall = std::chrono::duration<double>(elapsed()).count();
  const std::string output = read_file(out_path);
  ASSERT_NE(done, 0) << "not finished within 480 s\n" << output;
  EXPECT_TRUE(killed) << output;
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 0) << output;
  EXPECT_NE(output.find("supervisor: actor-"), std::string::npos) << output;
  EXPECT_NE(output.find("restarted (restarts: 1)"), std::string::npos) << output;

  const std::string csv = dir + "/progress.csv";
  EXPECT_EQ(read_file(csv).rfind("epoch,env_steps,episodes,updates,wall_s,test_success_rate", 0), 0u);
  const int rows = static_cast<int>(rows_without_wall_time(csv).size()) - 1;
  ASSERT_GT(rows, 0) << output;
  const auto [env_steps, success] = last_row(csv);
  std::printf("distributed FetchReach: %d rows, final env steps %lld, test success %.3f, wall %.1f s\n", rows,
              env_steps, success, wall);
  EXPECT_GE(env_steps, 10000);
  EXPECT_LE(env_steps, 12000);
  EXPECT_GE(recent_test_success(csv), 0.8) << output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/checkpoints/learner.bin"));

  // train.profile: the learner's line, then the replay's and each actor's from their logs (the
  // killed actor's from its restarted process), each with its parts.
  for (const char* line : {"profile: learner: ", "profile: replay: ", "profile: actor-0: ", "profile: actor-1: "}) {
    EXPECT_NE(output.find(line), std::string::npos) << line << " is missing\n" << output;
  }
  for (const char* part : {" updates ", " waiting for batches ", " sampling (HER + TDA) ",
                           " episodes (env, policy, publishing) ", " s CPU (this process): "}) {
    EXPECT_NE(output.find(part), std::string::npos) << part << " is missing\n" << output;
  }
}

}  // namespace
