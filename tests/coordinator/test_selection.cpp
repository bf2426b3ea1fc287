#include <gtest/gtest.h>

#include "arrangement_builders.h"
#include "mapalign/coordinator.h"
#include "mapalign/options.h"

namespace mapalign {
namespace {

using testing::MakeArrangement;
using testing::RectFace;

Hypothesis MakeHypothesis(uint32_t id, double tx) {
  Hypothesis h;
  h.id = id;
  h.transform = Transform{{1, 0, tx, 0, 1, 0}};
  return h;
}

const Arrangement kRoom = MakeArrangement(100, 100, {RectFace(10, 10, 90, 90)});

// The selection rule alone: refinement (which may move the winner) and confidence are off.
proto::AlignOptions ArgmaxOnly() {
  proto::AlignOptions options = DefaultOptions();
  options.mutable_refinement()->set_enabled(false);
  options.mutable_confidence()->set_threshold(0);
  return options;
}

TEST(Select, TakesTheHighestScore) {
  const std::vector<Hypothesis> hs = {MakeHypothesis(1, 1), MakeHypothesis(4, 4),
                                      MakeHypothesis(7, 7)};
  const std::vector<MatchScore> scores = {{1, 0.2}, {4, 0.9}, {7, 0.5}};
  const AlignmentResult r = Select(kRoom, kRoom, hs, scores, ArgmaxOnly());
  ASSERT_TRUE(r.aligned);
  EXPECT_EQ(r.hypothesis_id, 4u);
  EXPECT_EQ(r.transform.m[2], 4);
  EXPECT_EQ(r.score, 0.9);
  EXPECT_EQ(r.hypotheses_scored, 3u);
}

TEST(Select, TieGoesToTheLowestIdWhateverTheOrderOfScores) {
  const std::vector<Hypothesis> hs = {MakeHypothesis(2, 2), MakeHypothesis(5, 5),
                                      MakeHypothesis(9, 9)};
  const std::vector<std::vector<MatchScore>> orders = {{{2, 0.7}, {5, 0.5}, {9, 0.7}},
                                                       {{9, 0.7}, {5, 0.5}, {2, 0.7}},
                                                       {{5, 0.5}, {9, 0.7}, {2, 0.7}}};
  for (const auto& scores : orders) {
    const AlignmentResult r = Select(kRoom, kRoom, hs, scores, ArgmaxOnly());
    ASSERT_TRUE(r.aligned);
    EXPECT_EQ(r.hypothesis_id, 2u);
    EXPECT_EQ(r.transform.m[2], 2);
  }
}

TEST(Select, NoHypothesisMeansNoAlignmentWithAReason) {
  const AlignmentResult r = Select(kRoom, kRoom, {}, {}, ArgmaxOnly());
  EXPECT_FALSE(r.aligned);
  EXPECT_FALSE(r.reason.empty());
}

TEST(Select, AllScoresZeroMeansNoAlignment) {
  const std::vector<Hypothesis> hs = {MakeHypothesis(0, 0), MakeHypothesis(1, 1)};
  const AlignmentResult r = Select(kRoom, kRoom, hs, {{0, 0.0}, {1, 0.0}}, ArgmaxOnly());
  EXPECT_FALSE(r.aligned);
  EXPECT_NE(r.reason.find("score"), std::string::npos) << r.reason;
}

TEST(Select, ScoresOfUnknownIdsAreIgnored) {
  const std::vector<Hypothesis> hs = {MakeHypothesis(3, 3)};
  const AlignmentResult r = Select(kRoom, kRoom, hs, {{3, 0.4}, {8, 0.99}}, ArgmaxOnly());
  ASSERT_TRUE(r.aligned);
  EXPECT_EQ(r.hypothesis_id, 3u);
  EXPECT_EQ(r.hypotheses_scored, 1u);
}

}  // namespace
}  // namespace mapalign
