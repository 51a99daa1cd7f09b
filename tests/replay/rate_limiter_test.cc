#include <gtest/gtest.h>

#include "tdaher/replay/rate_limiter.h"

namespace tdaher::replay {
namespace {

TEST(RateLimiterTest, BlocksSamplesUntilMinSizeIsInserted) {
  RateLimiter r(/*samples_per_insert=*/4.0, /*min_size_to_sample=*/100, /*error_buffer=*/400);
  EXPECT_FALSE(r.can_sample(1));
  r.inserted(99);
  EXPECT_FALSE(r.can_sample(1));
  r.inserted(1);
  EXPECT_TRUE(r.can_sample(256));
}

TEST(RateLimiterTest, HoldsTheRatioWithinTheErrorBuffer) {
  // baselines Push at 8 workers: 40 updates x 2048 per 800 inserted transitions = 102.4 per insert
  const double spi = 102.4;
  RateLimiter r(spi, 1000, /*error_buffer=*/2048 * 4);
  r.inserted(1000);
  std::int64_t inserted = 1000;
  // a learner that samples as fast as it may, and actors that insert as fast as they may
  for (int step = 0; step < 10000; ++step) {
    if (r.can_sample(2048)) r.sampled(2048);
    if (r.can_insert(50)) {
      r.inserted(50);
      inserted += 50;
    }
    const double diff = spi * static_cast<double>(r.inserts()) - static_cast<double>(r.samples());
    ASSERT_GE(diff, spi * 1000 - 2048 * 4 - 2048) << "step " << step;
    ASSERT_LE(diff, spi * 1000 + 2048 * 4 + spi * 50) << "step " << step;
  }
  EXPECT_NEAR(r.ratio(), spi, spi * 0.05);
  EXPECT_EQ(r.inserts(), inserted);
}

TEST(RateLimiterTest, InsertsWaitForTheLearner) {
  RateLimiter r(1.0, 10, 20);
  r.inserted(10);
  EXPECT_TRUE(r.can_insert(20));
  EXPECT_FALSE(r.can_insert(21));  // diff would pass min_size + error_buffer = 30
  r.sampled(5);
  EXPECT_TRUE(r.can_insert(25));
}

TEST(RateLimiterTest, RejectsConfigurationsThatCannotProgress) {
  EXPECT_THROW(RateLimiter(0.0, 10, 10), std::invalid_argument);
  EXPECT_THROW(RateLimiter(1.0, 0, 10), std::invalid_argument);
  EXPECT_THROW(RateLimiter(8.0, 10, 4), std::invalid_argument);
}

}  // namespace
}  // namespace tdaher::replay
