#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "arrangement_builders.h"
#include "mapalign/coordinator.h"
#include "mapalign/options.h"

namespace mapalign {
namespace {

// Two tight groups of transforms (around shifts (0, 0) and (300, 300)) plus isolated ones,
// interleaved so that the clusters are not contiguous in index order.
std::vector<Hypothesis> GroupedHypotheses() {
  std::vector<Hypothesis> hs;
  uint32_t id = 10;
  for (int k = 0; k < 12; ++k) {
    Hypothesis a;
    a.id = id++;
    a.transform = FromSimilarity({1.0, 0.01 * k, 0.1 * k, 0.05 * k});
    hs.push_back(a);
    Hypothesis b;
    b.id = id++;
    b.transform = FromSimilarity({1.2, 45 + 0.01 * k, 300 + 0.1 * k, 300 - 0.05 * k});
    hs.push_back(b);
    if (k % 4 == 0) {
      Hypothesis lone;
      lone.id = id++;
      lone.transform = FromSimilarity({0.6 + 0.3 * k, -90.0 + 20 * k, -200.0 + 70 * k, 150.0 * k});
      hs.push_back(lone);
    }
  }
  return hs;
}

proto::SelectionOptions Clustering(uint32_t threshold) {
  proto::SelectionOptions o = DefaultOptions().selection();
  o.set_cluster_threshold(threshold);
  return o;
}

TEST(ScoringPlan, BelowThresholdScoresEverything) {
  const auto hs = GroupedHypotheses();
  const ScoringPlan plan(hs, Clustering(static_cast<uint32_t>(hs.size())));
  EXPECT_FALSE(plan.clustered());
  ASSERT_EQ(plan.first_round().size(), hs.size());
  for (uint32_t i = 0; i < hs.size(); ++i) EXPECT_EQ(plan.first_round()[i], i);
  EXPECT_TRUE(plan.SecondRound({}).empty());
}

TEST(ScoringPlan, AboveThresholdScoresMedoidsThenTheBestCluster) {
  const auto hs = GroupedHypotheses();
  const ScoringPlan plan(hs, Clustering(10));
  ASSERT_TRUE(plan.clustered());
  const std::vector<uint32_t>& first = plan.first_round();
  EXPECT_TRUE(std::is_sorted(first.begin(), first.end()));
  // Two medoids plus three isolated hypotheses.
  EXPECT_EQ(first.size(), 5u);

  // Give the medoid of the (300, 300) group the best score.
  std::vector<MatchScore> scores;
  uint32_t best_medoid = 0;
  for (uint32_t i : first) {
    const bool second_group = hs[i].transform.m[2] > 250;
    scores.push_back({hs[i].id, second_group ? 0.8 : 0.3});
    if (second_group) best_medoid = i;
  }
  const std::vector<uint32_t> second = plan.SecondRound(scores);
  EXPECT_EQ(second.size(), 11u);  // the group of 12 without its medoid
  EXPECT_TRUE(std::is_sorted(second.begin(), second.end()));
  for (uint32_t i : second) {
    EXPECT_GT(hs[i].transform.m[2], 250) << i;
    EXPECT_NE(i, best_medoid);
  }
}

TEST(ScoringPlan, ClusteringIsDeterministic) {
  const auto hs = GroupedHypotheses();
  const ScoringPlan a(hs, Clustering(10));
  const ScoringPlan b(hs, Clustering(10));
  EXPECT_EQ(a.first_round(), b.first_round());
  std::vector<MatchScore> scores;
  for (uint32_t i : a.first_round()) scores.push_back({hs[i].id, 0.5});  // all tied
  std::vector<MatchScore> reversed(scores.rbegin(), scores.rend());
  EXPECT_EQ(a.SecondRound(scores), b.SecondRound(reversed));
}

// Hypotheses along a line of shifts, each within eps of the next (standardized, 200 of them:
// 0.017 apart for eps 0.051), cross many of the cells neighbours are looked for in: still one
// cluster. A second line far off is another; 5000 in one cluster take the sampled medoid,
// which is in the middle of its line as the exact one is.
std::vector<Hypothesis> Lines(int per_line) {
  std::vector<Hypothesis> hs;
  for (int k = 0; k < per_line; ++k) {
    for (double start : {0.0, 1e6}) {
      Hypothesis h;
      h.id = static_cast<uint32_t>(hs.size());
      h.transform = FromSimilarity({1.0, 0.0, start + k, 0.0});
      hs.push_back(h);
    }
  }
  return hs;
}

TEST(ScoringPlan, NeighboursAcrossCellsJoinOneCluster) {
  for (const int per_line : {200, 5000}) {
    const auto hs = Lines(per_line);
    const ScoringPlan plan(hs, Clustering(10));
    ASSERT_EQ(plan.first_round().size(), 2u) << per_line;  // two medoids, no noise
    for (const uint32_t medoid : plan.first_round()) {
      const double at = std::fmod(hs[medoid].transform.m[2], 1e6);
      EXPECT_NEAR(at, (per_line - 1) / 2.0, 0.05 * per_line) << per_line;
    }
    std::vector<MatchScore> scores;
    for (const uint32_t i : plan.first_round()) scores.push_back({hs[i].id, i % 2 ? 0.9 : 0.1});
    EXPECT_EQ(plan.SecondRound(scores).size(), static_cast<size_t>(per_line - 1)) << per_line;
  }
}

TEST(AlignArrangements, ClusteredPathIsDeterministicAndFindsTheTransform) {
  const Arrangement a = testing::OfficeArrangement(40);
  const Transform truth = FromSimilarity({1.25, 8, 40, 25});
  const Arrangement b = testing::TransformArrangement(a, truth, 1000, 800);
  proto::AlignOptions options = DefaultOptions();
  options.mutable_selection()->set_cluster_threshold(100);
  options.mutable_scorer()->set_threads(1);
  const AlignmentResult one = AlignArrangements(a, b, options);
  options.mutable_scorer()->set_threads(2);
  const AlignmentResult two = AlignArrangements(a, b, options);
  ASSERT_GT(one.hypotheses_kept, 100u);
  EXPECT_LT(one.hypotheses_scored, one.hypotheses_kept);  // clustering skipped some
  ASSERT_TRUE(one.aligned);
  EXPECT_EQ(one.hypothesis_id, two.hypothesis_id);
  EXPECT_EQ(one.transform.m, two.transform.m);
  EXPECT_EQ(one.score, two.score);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(one.transform.m[k], truth.m[k], 1e-6) << k;
}

}  // namespace
}  // namespace mapalign
