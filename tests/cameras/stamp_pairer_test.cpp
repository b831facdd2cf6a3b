// StampPairer (cameras/stamp_pairer.hpp): a seeded property test against a brute-force
// model of which frames are pairs, plus the edge cases. The stamps are multiples of a
// frame period with jitter well inside or well outside the skew, so which frames pair is
// decided exactly (no comparison is within rounding of the limit: margins >= 1e-4 s).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <support/property.hpp>
#include <utility>
#include <vector>

#include <linework/cameras/stamp_pairer.hpp>

namespace lc = linework::cameras;
namespace lm = linework::models;

namespace {

lm::Image stamped(double stamp_s, std::uint8_t value) {
  lm::Image im{2, 1, 1, {value, value}};
  im.stamp_s = stamp_s;
  return im;
}

}  // namespace

// Each trial: a period P, a skew limit S in [0.05, 0.2] P, exposures at k P, each present
// on each side with probability 0.85. A frame's stamp is its exposure time plus a jitter
// |j| <= S/4, so the two frames of one exposure are within S/2 of each other, and frames of
// neighbouring exposures at least P - S/2 > S apart. In one exposure of ten, one side's
// frame is "late" instead: shifted by 1.5 S + u (left later, right earlier), u in
// [1e-4, (P - 4 S)/2 - 1e-4], which puts it more than S (by >= 1e-4 s) from every frame of
// the other side. So the pairs are exactly the exposures present on both sides with no
// late frame. Every other frame is unpaired, or before_start when it is older than the
// other side's first frame (it is then more than S older, as it is from every frame there).
TEST(StampPairer, PairsExactlyTheFramesWithinTheSkew) {
  auto rng = linework::testing::rng();
  const int trials = linework::testing::trials(200);
  for (int trial = 0; trial < trials; ++trial) {
    const double period_s = linework::testing::uniform(rng, 0.005, 0.1);
    const double skew_s = linework::testing::uniform(rng, 0.05, 0.2) * period_s;
    const double offset_s = linework::testing::uniform(rng, -0.5, 0.5);
    const double max_u = 0.5 * (period_s - 4 * skew_s) - 1e-4;
    const int n = std::uniform_int_distribution<int>(1, 80)(rng);
    std::bernoulli_distribution present(0.85);
    std::discrete_distribution<int> late_side({8, 1, 1});  // none, left, right
    std::vector<std::pair<double, double>> expected;       // (left, right + offset) stamps
    std::int64_t expected_unpaired[2] = {0, 0};
    std::vector<lm::Image> left, right;
    std::vector<double> left_stamps, right_stamps, unpaired_left, unpaired_right;
    for (int k = 0; k < n; ++k) {
      const double t = 1000.0 + k * period_s;
      const bool has_left = present(rng), has_right = present(rng);
      const int late = late_side(rng);
      const double u = linework::testing::uniform(rng, 1e-4, max_u);
      double t_left = t + linework::testing::uniform(rng, -0.25, 0.25) * skew_s;
      double t_right = t + linework::testing::uniform(rng, -0.25, 0.25) * skew_s;
      if (late == 1) t_left = t + 1.5 * skew_s + u;
      if (late == 2) t_right = t - 1.5 * skew_s - u;
      const bool pair = has_left && has_right && late == 0;
      if (pair) expected.emplace_back(t_left, t_right);
      if (has_left && !pair) ++expected_unpaired[0], unpaired_left.push_back(t_left);
      if (has_right && !pair) ++expected_unpaired[1], unpaired_right.push_back(t_right);
      if (has_left) left.push_back(stamped(t_left, 1)), left_stamps.push_back(t_left);
      if (has_right) {
        right.push_back(stamped(t_right - offset_s, 2));
        right_stamps.push_back(t_right - offset_s);
      }
    }
    // The two streams interleaved in a random order (each side stays in its own order).
    lc::StampPairer pairer(skew_s, offset_s, 1000);
    size_t i = 0, j = 0;
    std::bernoulli_distribution pick_left(0.5);
    std::vector<std::pair<double, double>> got;
    lm::StereoFrame frame;
    while (i < left.size() || j < right.size()) {
      if (j == right.size() || (i < left.size() && pick_left(rng))) {
        ASSERT_TRUE(pairer.push(lc::Side::kLeft, std::move(left[i++])));
      } else {
        ASSERT_TRUE(pairer.push(lc::Side::kRight, std::move(right[j++])));
      }
      while (pairer.pop(frame)) {
        ASSERT_EQ(frame.left.data[0], 1);
        ASSERT_EQ(frame.right.data[0], 2);
        ASSERT_EQ(frame.stamp_s, frame.left.stamp_s);
        got.emplace_back(frame.left.stamp_s, frame.right.stamp_s + offset_s);
      }
    }
    pairer.clear();  // frames still waiting have no partner any more
    std::int64_t expected_before_start[2] = {0, 0};
    if (!left_stamps.empty() && !right_stamps.empty()) {
      const double first[2] = {left_stamps.front(), right_stamps.front() + offset_s};
      for (const double t : unpaired_left) expected_before_start[0] += t < first[1];
      for (const double t : unpaired_right) expected_before_start[1] += t < first[0];
    }
    expected_unpaired[0] -= expected_before_start[0];
    expected_unpaired[1] -= expected_before_start[1];
    EXPECT_EQ(pairer.counts().before_start[0], expected_before_start[0])
        << "trial " << trial << linework::testing::replay();
    EXPECT_EQ(pairer.counts().before_start[1], expected_before_start[1])
        << "trial " << trial << linework::testing::replay();
    ASSERT_EQ(got.size(), expected.size()) << "trial " << trial << linework::testing::replay();
    for (size_t k = 0; k < got.size(); ++k) {
      // right + offset - offset + offset: rounding of the offset only (1e-9 s).
      EXPECT_EQ(got[k].first, expected[k].first);
      EXPECT_NEAR(got[k].second, expected[k].second, 1e-9);
    }
    EXPECT_EQ(pairer.counts().paired, static_cast<std::int64_t>(expected.size()));
    EXPECT_EQ(pairer.counts().unpaired[0], expected_unpaired[0])
        << "trial " << trial << linework::testing::replay();
    EXPECT_EQ(pairer.counts().unpaired[1], expected_unpaired[1])
        << "trial " << trial << linework::testing::replay();
  }
}

TEST(StampPairer, SkewAboveTheLimitIsUnpaired) {
  // 30 Hz, limit 5 ms, the right camera 8 ms late: no frame pairs, all are unpaired.
  lc::StampPairer pairer(0.005);
  lm::StereoFrame frame;
  for (int k = 0; k < 30; ++k) {
    pairer.push(lc::Side::kLeft, stamped(k / 30.0, 1));
    pairer.push(lc::Side::kRight, stamped(k / 30.0 + 0.008, 2));
    EXPECT_FALSE(pairer.pop(frame));
  }
  pairer.clear();
  EXPECT_EQ(pairer.counts().paired, 0);
  // Left frame 0 is 8 ms before the right camera's first frame: before_start, not unpaired.
  EXPECT_EQ(pairer.counts().before_start[0], 1);
  EXPECT_EQ(pairer.counts().unpaired[0], 29);
  EXPECT_EQ(pairer.counts().unpaired[1], 30);
  // The same skew compensated by right_offset_s pairs every frame.
  lc::StampPairer compensated(0.005, -0.008);
  for (int k = 0; k < 30; ++k) {
    compensated.push(lc::Side::kLeft, stamped(k / 30.0, 1));
    compensated.push(lc::Side::kRight, stamped(k / 30.0 + 0.008, 2));
    ASSERT_TRUE(compensated.pop(frame));
    EXPECT_EQ(frame.stamp_s, k / 30.0);
  }
  EXPECT_EQ(compensated.counts().paired, 30);
}

TEST(StampPairer, RejectsStampsThatDoNotIncrease) {
  lc::StampPairer pairer(0.001);
  EXPECT_TRUE(pairer.push(lc::Side::kLeft, stamped(1.0, 1)));
  EXPECT_FALSE(pairer.push(lc::Side::kLeft, stamped(1.0, 1)));
  EXPECT_FALSE(pairer.push(lc::Side::kLeft, stamped(0.5, 1)));
  EXPECT_FALSE(pairer.push(lc::Side::kRight, stamped(NAN, 2)));
  EXPECT_EQ(pairer.counts().rejected[0], 2);
  EXPECT_EQ(pairer.counts().rejected[1], 1);
  EXPECT_EQ(pairer.queued(lc::Side::kLeft), 1);
}

TEST(StampPairer, SilentSideDropsTheOldest) {
  lc::StampPairer pairer(0.001, 0.0, 4);
  for (int k = 0; k < 10; ++k) pairer.push(lc::Side::kLeft, stamped(k, 1));
  EXPECT_EQ(pairer.queued(lc::Side::kLeft), 4);
  EXPECT_EQ(pairer.counts().unpaired[0], 6);
  pairer.push(lc::Side::kRight, stamped(9.0005, 2));  // pairs with the newest left frame
  lm::StereoFrame frame;
  ASSERT_TRUE(pairer.pop(frame));
  EXPECT_EQ(frame.stamp_s, 9.0);
  EXPECT_EQ(pairer.counts().unpaired[0], 6);      // dropped by the queue limit
  EXPECT_EQ(pairer.counts().before_start[0], 3);  // 6, 7, 8: before the right camera's first
}

TEST(StampPairer, RefusesBadParameters) {
  EXPECT_THROW(
      {
        try {
          lc::StampPairer(-1e-3);
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "StampPairer: max_skew_s must be finite and >= 0, got -0.001");
          throw;
        }
      },
      std::invalid_argument);
  EXPECT_THROW(lc::StampPairer(0.001, INFINITY), std::invalid_argument);
  EXPECT_THROW(lc::StampPairer(0.001, 0.0, 0), std::invalid_argument);
}
