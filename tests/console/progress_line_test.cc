#include <gtest/gtest.h>

#include <cmath>

#include "tdaher/console/progress_line.h"

namespace tdaher::console {
namespace {

TEST(ProgressLine, FormatsCountsRatesAndEta) {
  const Progress p{"epoch 3", "cycle", 15, 50, 1520.4, 60.84, 252};
  EXPECT_EQ(format_progress(p, 120),
            "epoch 3  cycle 15/50 [#########.....................]  1520 env steps/s  60.8 updates/s  ETA 4m12s");
}

TEST(ProgressLine, LeavesOutWhatIsUnknownAndFitsTheWidth) {
  EXPECT_EQ(format_progress({"eval", "episode", 0, 10, -1, -1, -1}, 60),
            "eval  episode 0/10 [..............................]");
  EXPECT_EQ(format_progress({"eval", "episode", 10, 10, -1, -1, -1}, 32), "eval  episode 10/10 [##########]");
  // no room for a bar: the text alone, cut at the width
  const std::string narrow = format_progress({"epoch 12", "cycle", 3, 50, 999, 12.5, 4000}, 30);
  EXPECT_EQ(narrow.size(), 30u);
  EXPECT_EQ(narrow.find('['), std::string::npos) << narrow;
  // a total of 0 draws an empty bar, not a division by zero
  EXPECT_EQ(format_progress({"x", "cycle", 3, 0, -1, -1, -1}, 30), "x  cycle 3/0 [...............]");
}

TEST(ProgressLine, Durations) {
  EXPECT_EQ(format_duration(0), "0s");
  EXPECT_EQ(format_duration(59.4), "59s");
  EXPECT_EQ(format_duration(252), "4m12s");
  EXPECT_EQ(format_duration(7500), "2h05m");
  EXPECT_EQ(format_duration(-1), "?");
  EXPECT_EQ(format_duration(std::nan("")), "?");
}

TEST(ProgressLine, DrawsNothingWhenDisabled) {
  testing::internal::CaptureStdout();
  {
    ProgressLine line(false);
    line.update({"epoch 0", "cycle", 1, 50, 1, 1, 1});
    line.clear();
  }
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
}

TEST(ProgressLine, RedrawsInPlaceAndClears) {
  testing::internal::CaptureStdout();
  {
    ProgressLine line(true);
    line.update({"epoch 0", "cycle", 1, 4, -1, -1, -1});
    line.update({"epoch 0", "cycle", 2, 4, -1, -1, -1});  // within 100 ms: dropped
    line.clear();
  }
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(out.substr(0, 1), "\r");
  EXPECT_NE(out.find("cycle 1/4"), std::string::npos) << out;
  EXPECT_EQ(out.find("cycle 2/4"), std::string::npos) << out;
  EXPECT_EQ(out.substr(out.size() - 4), "\r\x1b[K");
}

}  // namespace
}  // namespace tdaher::console
