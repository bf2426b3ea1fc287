#include <gtest/gtest.h>

#include <cmath>

#include "arrangement_builders.h"
#include "mapalign/hypothesizer.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"

namespace mapalign {
namespace {

using testing::MakeArrangement;
using testing::OfficeArrangement;
using testing::RectFace;
using testing::TransformArrangement;

Transform Shift(double dx, double dy) { return Transform{{1, 0, dx, 0, 1, dy}}; }

TEST(MatchScore, IsOneForIdenticalArrangementsUnderIdentity) {
  const Arrangement a = OfficeArrangement(24);
  const ScoringContext context(a, a);
  EXPECT_NEAR(context.MatchScore(Transform{}), 1.0, 1e-12);
}

TEST(MatchScore, IsOneForATransformedCopyUnderItsTransform) {
  const Arrangement a = OfficeArrangement(24);
  const Transform t = FromSimilarity({1.5, 20, 80, -15});
  const Arrangement b = TransformArrangement(a, t, 1400, 1000);
  const ScoringContext context(a, b);
  EXPECT_NEAR(context.MatchScore(t), 1.0, 1e-9);
}

TEST(MatchScore, AShiftedCopyScoresLess) {
  const Arrangement a = OfficeArrangement(24);
  const ScoringContext context(a, a);
  const double exact = context.MatchScore(Transform{});
  const double small = context.MatchScore(Shift(3, 0));
  const double large = context.MatchScore(Shift(9, 4));
  EXPECT_LT(small, exact);
  EXPECT_GT(small, 0);
  EXPECT_LT(large, small);
}

TEST(MatchScore, IsZeroWhenNothingOverlaps) {
  const Arrangement a = OfficeArrangement(12);
  const ScoringContext context(a, a);
  EXPECT_EQ(context.MatchScore(Shift(5000, 5000)), 0.0);
}

TEST(MatchScore, SingleRoomIoUIsShapedByExponential) {
  // One 100 x 100 room shifted by 20 px in x: IoU = 80 / 120, both weights 1.
  const Arrangement a = MakeArrangement(300, 300, {RectFace(100, 100, 200, 200)});
  const ScoringContext context(a, a);
  const double iou = 8000.0 / 12000.0;
  EXPECT_NEAR(context.MatchScore(Shift(20, 0)), (std::exp(iou) - 1) / (std::exp(1.0) - 1), 1e-12);
}

TEST(ScoreAll, DoesNotDependOnThreadCount) {
  const Arrangement a = OfficeArrangement(30);
  const Arrangement b = TransformArrangement(a, FromSimilarity({1.1, 5, 20, 10}), 900, 700);
  const HypothesisSet set = Hypothesize(a, b, DefaultOptions().hypothesizer());
  ASSERT_GT(set.hypotheses.size(), 10u);
  const ScoringContext context(a, b);
  const std::vector<mapalign::MatchScore> one = ScoreAll(context, set.hypotheses, 1);
  const std::vector<mapalign::MatchScore> three = ScoreAll(context, set.hypotheses, 3);
  ASSERT_EQ(one.size(), set.hypotheses.size());
  ASSERT_EQ(three.size(), one.size());
  for (size_t n = 0; n < one.size(); ++n) {
    EXPECT_EQ(one[n].hypothesis_id, set.hypotheses[n].id);
    EXPECT_EQ(one[n].hypothesis_id, three[n].hypothesis_id);
    EXPECT_EQ(one[n].score, three[n].score);  // bit-identical
  }
}

}  // namespace
}  // namespace mapalign
