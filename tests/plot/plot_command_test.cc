// `tdaher plot` end to end: the real binary writes a PNG of the requested size, and its errors
// are one line naming the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "run_tdaher.h"
#include "temp_runs.h"

namespace tdaher::plot {
namespace {

using test::progress_csv;
using test::TempRuns;

using tdaher_test::run_tdaher;

struct PngSize {
  bool is_png = false;
  std::uint32_t width = 0, height = 0;
};

// The signature and the IHDR chunk: bytes 0-7 the PNG signature, 12-15 "IHDR", 16-23 width and
// height (big endian).
PngSize png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[24] = {};
  if (!in.read(reinterpret_cast<char*>(b), sizeof(b))) return {};
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  PngSize s;
  s.is_png = std::equal(signature, signature + 8, b) && std::string(b + 12, b + 16) == "IHDR";
  const auto be32 = [&](int at) {
    return std::uint32_t{b[at]} << 24 | std::uint32_t{b[at + 1]} << 16 | std::uint32_t{b[at + 2]} << 8 | b[at + 3];
  };
  s.width = be32(16);
  s.height = be32(20);
  return s;
}

TEST(PlotCommandTest, WritesAPngOfTheRequestedSize) {
  TempRuns tmp;
  std::string inputs;  // run dirs of one config and CSV files of one stem, interleaved
  for (int s = 0; s < 3; ++s) {
    const std::string seed = std::to_string(s);
    for (const std::string& input :
         {tmp.run_dir("tda" + seed, {"seed=" + seed, "tda.enabled=true"}, progress_csv({0.1, 0.5, 0.9})),
          tmp.file("her_seed" + seed + ".csv", progress_csv({0.1, 0.2, 0.4 + 0.1 * s}))}) {
      inputs.append(" ").append(input);
    }
  }
  const std::string out = tmp.path("fig.png");
  const tdaher_test::Result r =
      run_tdaher("plot" + inputs + " --out " + out + " --title 'A #1 test' --width 640 --height 400");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "wrote " + out + " (2 groups, 6 runs)\n");
  const PngSize size = png_size(out);
  EXPECT_TRUE(size.is_png);
  EXPECT_EQ(size.width, 640u);
  EXPECT_EQ(size.height, 400u);
}

TEST(PlotCommandTest, ErrorsAreOneLineNamingTheFile) {
  TempRuns tmp;
  const std::string csv = tmp.file("her_seed0.csv", progress_csv({0.1}));
  const std::string out = tmp.path("fig.png");
  tdaher_test::Result r = run_tdaher("plot " + csv + " --out " + out + " --metric success");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, "tdaher: error: " + csv +
                          ": no column 'success'; available: epoch, env_steps, wall_s, "
                          "test_success_rate\n");
  r = run_tdaher("plot " + csv + " --out " + out + " --x epochs --label A --label B");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output,
            "tdaher: error: --label: 2 labels for 1 groups (one per group, in the order of their first run)\n");
  const std::string unwritable = tmp.path("no_such_dir/fig.png");
  r = run_tdaher("plot " + csv + " --out " + unwritable);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, "tdaher: error: " + unwritable + ": cannot be written (No such file or directory)\n");
  r = run_tdaher("plot " + tmp.path("missing_dir") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, "tdaher: error: " + tmp.path("missing_dir") + ": no such file or directory\n");
}

TEST(PlotCommandTest, HelpExplainsGroupingAndTheBand) {
  const tdaher_test::Result r = run_tdaher("plot --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("Grouping: run dirs whose config.yaml files are equal but for seed"), std::string::npos);
  EXPECT_NE(r.output.find("standard deviation"), std::string::npos);
  EXPECT_NE(r.output.find("every seed of the group reached"), std::string::npos);
}

}  // namespace
}  // namespace tdaher::plot
