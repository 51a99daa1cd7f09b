#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "run_tdaher.h"

namespace {

using tdaher_test::Result;
using tdaher_test::run_tdaher;

TEST(CliTest, EnvsJsonListsTheFourTasks) {
  const Result r = run_tdaher("envs --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto tasks = nlohmann::json::parse(r.output);
  ASSERT_EQ(tasks.size(), 4u);
  const char* names[] = {"FetchReach", "FetchPush", "FetchSlide", "FetchPickAndPlace"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(tasks[i]["name"], names[i]);
    EXPECT_EQ(tasks[i]["obs_dim"], i == 0 ? 10 : 25);
    EXPECT_EQ(tasks[i]["goal_dim"], 3);
    EXPECT_EQ(tasks[i]["action_dim"], 4);
    EXPECT_EQ(tasks[i]["max_episode_steps"], 50);
  }
}

TEST(CliTest, RolloutJsonReportsSuccessReturnAndSpeed) {
  const Result r = run_tdaher("rollout --task FetchReach --episodes 3 --seed 5 --policy scripted --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["success_rate"], 1.0);
  EXPECT_LT(j["mean_return"].get<double>(), 0.0);
  EXPECT_GT(j["env_steps_per_s"].get<double>(), 0.0);
  EXPECT_EQ(j["env_steps"], 150);
}

TEST(CliTest, HelpAndVersion) {
  const Result help = run_tdaher("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("rollout"), std::string::npos);
  const Result version = run_tdaher("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.output.find("tdaher "), std::string::npos);
}

TEST(CliTest, BadInputIsAClearErrorNotACrash) {
  const Result task = run_tdaher("rollout --task FetchPsuh");
  EXPECT_NE(task.exit_code, 0);
  EXPECT_NE(task.output.find("unknown task 'FetchPsuh'"), std::string::npos) << task.output;
  EXPECT_NE(task.output.find("FetchPickAndPlace"), std::string::npos) << task.output;

  const Result policy = run_tdaher("rollout --policy clever");
  EXPECT_NE(policy.exit_code, 0);
  EXPECT_NE(policy.output.find("--policy"), std::string::npos) << policy.output;

  const Result episodes = run_tdaher("rollout --episodes 0");
  EXPECT_NE(episodes.exit_code, 0);

  const Result assets = run_tdaher("rollout --episodes 1 --assets /nonexistent/dir");
  EXPECT_NE(assets.exit_code, 0);
  EXPECT_NE(assets.output.find("not found"), std::string::npos) << assets.output;

  const Result none = run_tdaher("");
  EXPECT_NE(none.exit_code, 0);
}

// docs/config.md must list every key the loader knows.
TEST(CliTest, ConfigReferenceIsDocumented) {
  const Result r = run_tdaher("config");
  ASSERT_EQ(r.exit_code, 0);
  std::ifstream doc(TDAHER_DOCS_DIR "/config.md");
  std::stringstream text;
  text << doc.rdbuf();
  std::istringstream lines(r.output);
  int keys = 0;
  for (std::string line; std::getline(lines, line);) {
    const std::string key = line.substr(0, line.find(' '));
    EXPECT_NE(text.str().find("`" + key + "`"), std::string::npos) << key << " is missing from docs/config.md";
    ++keys;
  }
  EXPECT_GT(keys, 40);
}

TEST(CliTest, TrainRejectsBadConfigKeysBeforeStarting) {
  const Result r =
      run_tdaher("train --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml --inproc --set ddpg.hiden=3");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown key 'ddpg.hiden'"), std::string::npos) << r.output;
  const Result eval = run_tdaher("eval --run-dir /nonexistent/run");
  EXPECT_NE(eval.exit_code, 0);
  EXPECT_NE(eval.output.find("config.yaml is missing"), std::string::npos) << eval.output;
}

// ddpg.precision bf16 on a CPU without bf16 products (LIBXSMM_TARGET=hsw makes libxsmm treat this
// one as AVX2-only; an Eigen build has none anyway): both trains refuse it with what it needs,
// and the distributed one before it starts a node or makes its run folder.
TEST(CliTest, TrainRefusesBf16WhereThisCpuHasNoBf16Products) {
  ASSERT_EQ(setenv("LIBXSMM_TARGET", "hsw", 1), 0);
  const std::string dir = ::testing::TempDir() + "/bf16_refused";
  const std::string cfg = " --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml --set ddpg.precision=bf16";
  const Result inproc = run_tdaher("train --inproc" + cfg + " --run-dir " + dir + "_inproc");
  const Result distributed = run_tdaher("train" + cfg + " --set dds.domain_id=178 --run-dir " + dir);
  unsetenv("LIBXSMM_TARGET");
  for (const Result& r : {inproc, distributed}) {
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.output.find("precision bf16 needs the libxsmm build (TDAHER_GEMM=libxsmm) on an AVX-512 CPU"),
              std::string::npos)
        << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir)) << "the distributed train made its run folder";
}

// A run whose DDS leaves the host (dds.peers, a non-loopback dds.interfaces) is refused up front
// by train and by every node unless dds.insecure says the user knows it is open.
TEST(CliTest, AMultiHostRunWithoutSecurityNeedsDdsInsecure) {
  const std::string cfg = " --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml";
  for (const std::string& cmd : {"train" + cfg, "actor" + cfg + " --run x", "replay" + cfg + " --run x",
                                 "learner" + cfg + " --run x --run-dir /nonexistent/x"}) {
    for (const char* set : {" --set dds.peers=10.0.0.2", " --set dds.interfaces=10.0.0.1"}) {
      const Result r = run_tdaher(cmd + set);
      EXPECT_NE(r.exit_code, 0) << cmd << set;
      EXPECT_NE(r.output.find("take this run off the host"), std::string::npos) << cmd << set << "\n" << r.output;
      EXPECT_NE(r.output.find("set dds.insecure: true"), std::string::npos) << r.output;
    }
  }
  // Loopback interfaces keep it on the host, and dds.insecure lets it go: both pass the check and
  // are refused by the next one (a lockstep run's --actors), so nothing starts.
  const std::string next = " --set dds.schedule=lockstep --actors 3";
  const Result lo = run_tdaher("train" + cfg + next + " --set dds.interfaces=127.0.0.1");
  EXPECT_NE(lo.output.find("--actors 3 differs"), std::string::npos) << lo.output;
  const Result ok = run_tdaher("train" + cfg + next + " --set dds.peers=10.0.0.2 --set dds.insecure=true");
  EXPECT_NE(ok.output.find("--actors 3 differs"), std::string::npos) << ok.output;
}

// A secured train checks every node's identity before it starts one: the folder must exist and
// hold a certificate for each actor process.
TEST(CliTest, ASecuredTrainNamesAMissingIdentityBeforeStarting) {
  const std::string dir = ::testing::TempDir() + "tdaher_cli_keys_" + std::to_string(::getpid());
  const std::string train = "train --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml --run k --run-dir " + dir +
                            "/run --set dds.security.enabled=true --actors 3";
  const Result none = run_tdaher(train);
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.output.find("dds.security.enabled needs dds.security.dir"), std::string::npos) << none.output;
  const Result init = run_tdaher("security init --run k --out " + dir + "/keys --actors 2");
  ASSERT_EQ(init.exit_code, 0) << init.output;
  const Result short_of_one = run_tdaher(train + " --set dds.security.dir=" + dir + "/keys");
  EXPECT_NE(short_of_one.exit_code, 0);
  EXPECT_NE(short_of_one.output.find("dds.security: no " + dir + "/keys/actor-2.pem"), std::string::npos)
      << short_of_one.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/run/logs")) << "a node was started";
  // files made for another run name (here: the run dir's name, "run2", when --run is not given)
  const Result other =
      run_tdaher("train --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml --run-dir " + dir +
                 "/run2 --set dds.security.enabled=true --actors 2 --set dds.security.dir=" + dir + "/keys");
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.output.find("are not for run 'run2'"), std::string::npos) << other.output;
  std::filesystem::remove_all(dir);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// security init --hosts: a folder per host with only what its nodes prove (never the CA key),
// the actor workers split in ranges over the actor hosts, and each host's command printed.
TEST(CliTest, SecurityInitWithHostsGivesEachHostOnlyItsOwnKeys) {
  namespace fs = std::filesystem;
  const std::string dir = ::testing::TempDir() + "tdaher_cli_hosts_" + std::to_string(::getpid());
  const Result init = run_tdaher("security init --run c1 --out " + dir + " --actors 5 --hosts head,a1,a2");
  ASSERT_EQ(init.exit_code, 0) << init.output;
  const auto files = [&](const std::string& host) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir + "/hosts/" + host)) names.insert(e.path().filename().string());
    return names;
  };
  const std::set<std::string> shared = {"ca.pem", "governance.p7s", "permissions.p7s"};
  auto with = [&](std::initializer_list<std::string> ids) {
    std::set<std::string> s = shared;
    for (const auto& id : ids) s.insert({id + ".pem", id + ".key"});
    return s;
  };
  EXPECT_EQ(files("head"), with({"replay", "learner", "monitor"}));
  EXPECT_EQ(files("a1"), with({"actor-0"}));  // workers 0..2
  EXPECT_EQ(files("a2"), with({"actor-3"}));  // workers 3..4
  EXPECT_NE(init.output.find("a1: tdaher actor --run c1 --id 0 --count 3"), std::string::npos) << init.output;
  EXPECT_NE(init.output.find("a2: tdaher actor --run c1 --id 3 --count 2"), std::string::npos) << init.output;
  // A host's files are the run's own (same bytes), not made anew.
  EXPECT_EQ(read_file(dir + "/hosts/a2/actor-3.pem"), read_file(dir + "/actor-3.pem"));
  fs::remove_all(dir);

  for (const auto& [hosts, why] : std::vector<std::pair<std::string, std::string>>{
           {"head,a1,a1", "'a1' is given twice"},
           {"head,../etc", "'../etc' is not a host name"},
           {"head,a1,a2,a3,a4,a5,a6", "6 actor hosts for 5 actor workers"}}) {
    const Result bad = run_tdaher("security init --run c1 --out " + dir + " --actors 5 --hosts " + hosts);
    EXPECT_NE(bad.exit_code, 0) << hosts;
    EXPECT_NE(bad.output.find(why), std::string::npos) << bad.output;
    EXPECT_FALSE(fs::exists(dir)) << "files were made for a refused --hosts " << hosts;
  }
}

// --resume on a folder that holds no run is an error, not a fresh start under a misleading flag.
TEST(CliTest, ResumeWithoutARunIsAnError) {
  const std::string dir = ::testing::TempDir() + "tdaher_cli_resume_" + std::to_string(::getpid());
  const Result r = run_tdaher("train --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml --resume --run-dir " + dir);
  EXPECT_EQ(r.exit_code, 105) << r.output;
  EXPECT_NE(r.output.find("no run to resume in '" + dir + "'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir)) << "the refused run made its folder";
}

// The user's path of an in-process run over two sessions: train, then --resume with a larger
// budget; and --resume where no in-process run has checkpointed.
TEST(CliTest, AnInProcessRunResumesWithALargerBudget) {
  const std::string dir = ::testing::TempDir() + "tdaher_cli_inproc_resume_" + std::to_string(::getpid());
  const std::string train =
      "train --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml --inproc --run-dir " + dir +
      " --set train.cycles_per_epoch=2 --set train.batches_per_cycle=5 --set train.n_test_rollouts=2";
  const Result none = run_tdaher(train + " --resume");
  EXPECT_EQ(none.exit_code, 105) << none.output;
  EXPECT_NE(none.output.find("no in-process run to resume in '" + dir + "'"), std::string::npos) << none.output;
  EXPECT_FALSE(std::filesystem::exists(dir)) << "the refused run made its folder";

  const Result first = run_tdaher(train + " --set train.epochs=1");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const Result more = run_tdaher(train + " --set train.epochs=2 --resume");
  ASSERT_EQ(more.exit_code, 0) << more.output;
  EXPECT_NE(more.output.find("(resumed)"), std::string::npos) << more.output;
  EXPECT_NE(more.output.find("resumed after epoch 0, at 200 env steps"), std::string::npos) << more.output;
  std::ifstream progress(dir + "/progress.csv");
  std::string line;
  int lines = 0;
  while (std::getline(progress, line)) ++lines;
  EXPECT_EQ(lines, 3);  // the header, epoch 0 of the first run, epoch 1 of the resumed one
  const Result changed = run_tdaher(train + " --set train.epochs=3 --set ddpg.hidden=64 --resume");
  EXPECT_NE(changed.exit_code, 0);
  EXPECT_NE(changed.output.find("cannot resume " + dir + " with ddpg.hidden = 64"), std::string::npos)
      << changed.output;
  std::filesystem::remove_all(dir);
}

// Every file of a folder, with its bytes.
std::map<std::string, std::string> files_of(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    files[std::filesystem::relative(e.path(), dir).string()] = std::string(std::istreambuf_iterator<char>(in), {});
  }
  return files;
}

// A second in-process `train` into a finished run's folder changes none of its files: it goes to
// DIR-2 and says so first. (tests/nodes/dds_train_test.cc: the distributed runs, both vendors.)
TEST(CliTest, ASecondTrainIntoAFinishedRunLeavesItAndNumbersTheNewOne) {
  const std::string dir = ::testing::TempDir() + "tdaher_cli_numbered_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(dir + "-2");
  const std::string train = "train --config " TDAHER_SOURCE_DIR "/config/fetch_reach.yaml --inproc --run-dir " + dir +
                            " --set train.epochs=1 --set train.cycles_per_epoch=2 --set train.batches_per_cycle=5 "
                            "--set train.n_test_rollouts=2";
  const Result first = run_tdaher(train);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_EQ(first.output.find("holds a run"), std::string::npos) << first.output;
  const auto before = files_of(dir);
  ASSERT_TRUE(before.count("progress.csv") && before.count("config.yaml") && before.count("checkpoints/learner.bin"));
  const Result second = run_tdaher(train + " --set seed=1");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_EQ(second.output.rfind(dir + " holds a run: this one goes to " + dir +
                                    "-2 (to continue that one instead: --resume --run-dir " + dir + ")\n",
                                0),
            0u)
      << second.output;
  EXPECT_EQ(files_of(dir), before) << "the finished run was changed";
  EXPECT_NE(files_of(dir + "-2")["config.yaml"].find("\nseed: 1\n"), std::string::npos);
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(dir + "-2");
}

TEST(CliTest, RenderHelpAndErrorsAreClear) {
  const Result help = run_tdaher("render --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  for (const char* option :
       {"--run-dir", "--policy", "--task", "--episodes", "--seed", "--out", "--width", "--height", "--fps"}) {
    EXPECT_NE(help.output.find(option), std::string::npos) << option << " missing from render --help";
  }
  const Result odd = run_tdaher("render --task FetchReach --policy scripted --width 641 --height 480");
  EXPECT_NE(odd.exit_code, 0);
  EXPECT_NE(odd.output.find("even width and height"), std::string::npos) << odd.output;
  const Result missing = run_tdaher("render --run-dir /nonexistent/run");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("no run at '/nonexistent/run'"), std::string::npos) << missing.output;
}

}  // namespace
