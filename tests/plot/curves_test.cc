#include "tdaher/plot/curves.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "temp_runs.h"

namespace tdaher::plot {
namespace {

using test::progress_csv;
using test::TempRuns;
// (plot::Run by a name that gtest's Test::Run does not hide inside a TEST body)
using Runs = std::vector<plot::Run>;

// The PlotError message of `f()`, or "(no error)".
template <typename F> std::string error_of(F f) {
  try {
    f();
  } catch (const PlotError& e) {
    return e.what();
  }
  return "(no error)";
}

Runs load_all(const std::vector<std::string>& inputs) {
  Runs runs;
  for (const auto& in : inputs) runs.push_back(load_run(in));
  return runs;
}

TEST(CurvesTest, ParsesColumnsByName) {
  const Table t = parse_csv("epoch,test_success_rate\n0,0.25\n1,0.5\r\n\n", "p.csv");
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.names, (std::vector<std::string>{"epoch", "test_success_rate"}));
  EXPECT_EQ(t.column("test_success_rate"), (std::vector<double>{0.25, 0.5}));
  EXPECT_EQ(t.column("epoch"), (std::vector<double>{0, 1}));
}

TEST(CurvesTest, GroupsRunDirsByConfigButForTheSeed) {
  TempRuns tmp;
  // 3 seeds of TDAHER and 2 of HER, interleaved; each run with its own dds.run and domain.
  std::vector<std::string> inputs;
  for (int s = 0; s < 3; ++s) {
    const std::string seed = std::to_string(s);
    inputs.push_back(tmp.run_dir(
        "tda_s" + seed,
        {"seed=" + seed, "tda.enabled=true", "dds.run=tda" + seed, "dds.domain_id=" + std::to_string(10 + s)},
        progress_csv({0.1, 0.2})));
    if (s < 2) {
      inputs.push_back(tmp.run_dir("her_s" + seed, {"seed=" + seed, "tda.enabled=false", "dds.run=her" + seed},
                                   progress_csv({0.1, 0.2})));
    }
  }
  const Runs runs = load_all(inputs);
  const std::vector<Group> groups = group_runs(runs);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].members, (std::vector<std::size_t>{0, 2, 4}));
  EXPECT_EQ(groups[1].members, (std::vector<std::size_t>{1, 3}));
  EXPECT_EQ(groups[0].label, "tda.enabled=true");
  EXPECT_EQ(groups[1].label, "tda.enabled=false");
}

TEST(CurvesTest, LabelsNameEveryKeyThatDiffersBetweenGroups) {
  TempRuns tmp;
  const Runs runs = load_all({
      tmp.run_dir("a", {"tda.enabled=false"}, progress_csv({0.1})),
      tmp.run_dir("b", {"tda.enabled=false", "ddpg.target_update_every=10"}, progress_csv({0.1})),
      tmp.run_dir("c", {"tda.enabled=true", "ddpg.target_update_every=10", "seed=4"}, progress_csv({0.1})),
  });
  const std::vector<Group> groups = group_runs(runs);
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0].label, "ddpg.target_update_every=0 tda.enabled=false");
  EXPECT_EQ(groups[1].label, "ddpg.target_update_every=10 tda.enabled=false");
  EXPECT_EQ(groups[2].label, "ddpg.target_update_every=10 tda.enabled=true");
}

TEST(CurvesTest, OneConfigGroupIsNamedByItsDir) {
  TempRuns tmp;
  const Runs runs = load_all({tmp.run_dir("reach_her/seed0", {"seed=0"}, progress_csv({0.1})),
                              tmp.run_dir("reach_her/seed1/", {"seed=1"}, progress_csv({0.2}))});
  const std::vector<Group> groups = group_runs(runs);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].label, "reach_her");
}

TEST(CurvesTest, SeedlessStems) {
  const std::vector<std::pair<std::string, std::string>> cases = {{"data/push_her_seed0.csv", "push_her"},
                                                                  {"push_her_target10_seed12.csv", "push_her_target10"},
                                                                  {"pnp_seed1_stopped.csv", "pnp_stopped"},
                                                                  {"seed3_her.csv", "her"},
                                                                  {"runs/exp/seed0/", ""},
                                                                  {"reach-seed2", "reach"}};
  for (const auto& [path, stem] : cases) EXPECT_EQ(seedless_stem(path), stem) << path;
}

TEST(CurvesTest, GroupsCsvFilesByStemWithinTheirFolder) {
  TempRuns tmp;
  const Runs runs = load_all({
      tmp.file("push_her_seed0.csv", progress_csv({0.1})),
      tmp.file("push_tdaher_seed0.csv", progress_csv({0.1})),
      tmp.file("push_her_seed1.csv", progress_csv({0.1})),
      tmp.file("push_tdaher_seed1.csv", progress_csv({0.1})),
      tmp.file("push_her_seed2.csv", progress_csv({0.1})),
      tmp.file("other/push_her_seed0.csv", progress_csv({0.1})),
  });
  const std::vector<Group> groups = group_runs(runs);
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0].members, (std::vector<std::size_t>{0, 2, 4}));
  EXPECT_EQ(groups[1].members, (std::vector<std::size_t>{1, 3}));
  EXPECT_EQ(groups[2].members, (std::vector<std::size_t>{5}));
  EXPECT_EQ(groups[0].label, "push_her");
  EXPECT_EQ(groups[1].label, "push_tdaher");
  EXPECT_EQ(groups[2].label, "push_her");
}

TEST(CurvesTest, LabelsReplaceNamesInOrderAndMustMatchTheGroups) {
  TempRuns tmp;
  const Runs runs =
      load_all({tmp.file("her_seed0.csv", progress_csv({0.1})), tmp.file("tda_seed0.csv", progress_csv({0.1}))});
  const std::vector<Group> groups = group_runs(runs, {"HER", "TDAHER"});
  EXPECT_EQ(groups[0].label, "HER");
  EXPECT_EQ(groups[1].label, "TDAHER");
  EXPECT_EQ(error_of([&] { group_runs(runs, {"HER"}); }),
            "--label: 1 labels for 2 groups (one per group, in the order of their first run)");
}

TEST(CurvesTest, MeanAndPopulationStdPerRow) {
  const Table a = parse_csv(progress_csv({0.0, 0.2}), "a");
  const Table b = parse_csv(progress_csv({0.5, 0.2}), "b");
  const Table c = parse_csv(progress_csv({1.0, 0.8}), "c");
  const Band band = mean_band({&a, &b, &c}, "env_steps", "test_success_rate");
  ASSERT_EQ(band.x, (std::vector<double>{1000, 2000}));
  EXPECT_DOUBLE_EQ(band.mean[0], 0.5);
  EXPECT_NEAR(band.std[0], std::sqrt(0.5 / 3), 1e-12);  // deviations -0.5, 0, 0.5
  EXPECT_NEAR(band.mean[1], 0.4, 1e-12);
  EXPECT_NEAR(band.std[1], std::sqrt(0.24 / 3), 1e-12);  // -0.2, -0.2, 0.4
}

TEST(CurvesTest, OneSeedHasNoSpread) {
  const Table a = parse_csv(progress_csv({0.3, 0.6}), "a");
  const Band band = mean_band({&a}, "epoch", "test_success_rate");
  EXPECT_EQ(band.x, (std::vector<double>{0, 1}));
  EXPECT_EQ(band.mean, (std::vector<double>{0.3, 0.6}));
  EXPECT_EQ(band.std, (std::vector<double>{0, 0}));
}

TEST(CurvesTest, BandCoversOnlyTheRowsEverySeedReached) {
  const Table a = parse_csv(progress_csv({0.1, 0.2, 0.3}), "a");
  const Table b = parse_csv(progress_csv({0.1, 0.2, 0.3, 0.4, 0.5}), "b");
  const Table c = parse_csv(progress_csv({0.1, 0.2, 0.3, 0.4}), "c");
  const Band band = mean_band({&b, &a, &c}, "env_steps", "test_success_rate");
  EXPECT_EQ(band.x, (std::vector<double>{1000, 2000, 3000}));
  EXPECT_EQ(band.mean.size(), 3u);
  EXPECT_EQ(band.std.size(), 3u);
}

TEST(CurvesTest, ClipDropsThePointsBeyondXMax) {
  const Table a = parse_csv(progress_csv({0.1, 0.2, 0.3}), "a");
  Band band = mean_band({&a}, "env_steps", "test_success_rate");
  clip_band(band, 2000);
  EXPECT_EQ(band.x, (std::vector<double>{1000, 2000}));
  EXPECT_EQ(band.mean, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(band.std.size(), 2u);
}

TEST(CurvesTest, WallTimeIsTheSeedsMeanAtEachRow) {
  const Table a = parse_csv(progress_csv({0.1, 0.2}, 0), "a");
  const Table b = parse_csv(progress_csv({0.1, 0.2}, 4), "b");
  const Band band = mean_band({&a, &b}, "wall_s", "test_success_rate");
  EXPECT_EQ(band.x, (std::vector<double>{12, 22}));
}

TEST(CurvesTest, AxisLabelsFromColumnNames) {
  EXPECT_EQ(axis_label("test_success_rate"), "test success rate");
  EXPECT_EQ(axis_label("env_steps"), "env steps");
  EXPECT_EQ(axis_label("wall_s"), "wall time (s)");
}

TEST(CurvesTest, ErrorsNameTheFile) {
  TempRuns tmp;
  struct Case {
    std::string name, text, error;  // error follows "PATH: "
  };
  const std::vector<Case> cases = {
      {"empty.csv", "", "empty file (no header line)"},
      {"header.csv", "epoch,env_steps\n", "no rows (header only)"},
      {"text.csv", "epoch,env_steps\n0,1000\n1,lots\n", "line 3, column 'env_steps': 'lots' is not a number"},
      {"blank.csv", "epoch,env_steps\n0,\n", "line 2, column 'env_steps': '' is not a number"},
      {"ragged.csv", "epoch,env_steps\n0,1000,7\n", "line 2 has 3 fields, the header 2"},
  };
  for (const Case& c : cases) {
    const std::string path = tmp.file(c.name, c.text);
    EXPECT_EQ(error_of([&] { load_run(path); }), path + ": " + c.error);
  }
  const std::string missing = tmp.path("nope.csv");
  EXPECT_EQ(error_of([&] { load_run(missing); }), missing + ": no such file or directory");
  const std::string good = tmp.file("good.csv", "epoch,env_steps\n0,1000\n");
  EXPECT_EQ(error_of([&] { load_run(good).table.column("test_success_rate"); }),
            good + ": no column 'test_success_rate'; available: epoch, env_steps");
}

TEST(CurvesTest, RunDirErrorsNameTheMissingFile) {
  TempRuns tmp;
  const std::string no_csv = tmp.file("run_a/config.yaml", config::to_yaml(config::RunConfig{}));
  EXPECT_EQ(error_of([&] { load_run(tmp.path("run_a")); }),
            tmp.path("run_a") + ": not a run dir (" + tmp.path("run_a/progress.csv") + " is missing)");
  tmp.file("run_b/progress.csv", progress_csv({0.1}));
  EXPECT_EQ(error_of([&] { load_run(tmp.path("run_b")); }),
            tmp.path("run_b") + ": not a run dir (" + tmp.path("run_b/config.yaml") + " is missing)");
  tmp.file("run_c/progress.csv", progress_csv({0.1}));
  tmp.file("run_c/config.yaml", "no_such_key: 1\n");
  EXPECT_EQ(error_of([&] { load_run(tmp.path("run_c")); }).rfind(tmp.path("run_c/config.yaml") + ": ", 0), 0u);
}

TEST(CurvesTest, ASeedLackingAPlottedColumnIsAMismatch) {
  TempRuns tmp;
  const std::string a = tmp.file("her_seed0.csv", "epoch,env_steps,test_success_rate\n0,1000,0.1\n");
  const std::string b = tmp.file("her_seed1.csv", "epoch,env_steps,test_success\n0,1000,0.1\n");
  const Runs runs = load_all({a, b});
  const std::vector<Group> groups = group_runs(runs);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(error_of([&] {
              mean_band({&runs[0].table, &runs[1].table}, "env_steps", "test_success_rate");
            }),
            b + ": no column 'test_success_rate', which " + a +
                " of the same group (same config or file name but for the seed) has; available: epoch, env_steps, "
                "test_success");
}

TEST(CurvesTest, SeedsMayDifferInColumnsThatAreNotPlotted) {
  const Table older = parse_csv("epoch,env_steps,test_success_rate\n0,1000,0.2\n", "older");
  const Table newer = parse_csv("epoch,env_steps,test_success_rate,epsilon\n0,1000,0.4,1\n", "newer");
  const Band band = mean_band({&older, &newer}, "env_steps", "test_success_rate");
  ASSERT_EQ(band.mean.size(), 1u);
  EXPECT_NEAR(band.mean[0], 0.3, 1e-12);
}

}  // namespace
}  // namespace tdaher::plot
