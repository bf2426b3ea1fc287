#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "arrangement_builders.h"
#include "mapalign/coordinator.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"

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

// Points every `step` px along a wall from a to b.
void AddWall(Point a, Point b, double step, std::vector<Point>* out) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  for (double d = 0; d <= length; d += step) {
    out->push_back({a.x + (b.x - a.x) * d / length, a.y + (b.y - a.y) * d / length});
  }
}

// A corridor end seen open (source: walls left, top and bottom, open space to x = 140) and a
// plan of a closed room 0..96 beside a long one 96..288.
std::pair<Arrangement, Arrangement> CorridorEndAndPlan() {
  Arrangement src = MakeArrangement(150, 100, {RectFace(0, 0, 140, 96)});
  AddWall({0, 0}, {140, 0}, 4, &src.wall_points);
  AddWall({0, 96}, {140, 96}, 4, &src.wall_points);
  AddWall({0, 0}, {0, 96}, 4, &src.wall_points);
  for (double y = 8; y < 90; y += 8) {
    for (double x = 8; x <= 136; x += 8) src.free_points.push_back({x, y});
  }
  Arrangement dst = MakeArrangement(300, 100, {RectFace(0, 0, 96, 96), RectFace(96, 0, 288, 96)});
  AddWall({0, 0}, {288, 0}, 4, &dst.wall_points);
  AddWall({0, 96}, {288, 96}, 4, &dst.wall_points);
  for (double x : {0.0, 96.0, 288.0}) AddWall({x, 0}, {x, 96}, 4, &dst.wall_points);
  return {std::move(src), std::move(dst)};
}

// Hypothesis `h` as refinement would leave it unmoved, rated `score` and `quality`, its
// conflict measured by `walls`.
RefinedCandidate RefinedAt(const Hypothesis& h, double score, double quality,
                           const RefinementContext& walls) {
  RefinedCandidate c;
  c.hypothesis_id = h.id;
  c.transform = h.transform;
  c.score = score;
  c.quality = quality;
  c.conflict = walls.OpenSpaceOnWalls(h.transform);
  return c;
}

// The corridor end and the plan (CorridorEndAndPlan). At x = 0 and at x = 96 the source's
// walls all lie on the plan's; at x = 0 its open end crosses the wall at x = 96, at x = 96 it
// runs on into the long room. With equal quality the open placement wins, whichever is ranked
// first; a real difference in quality (beyond free_tie) still decides, and so does a conflict
// not clearly less (above free_tie_ratio x the other's); free_tie 0 is the ranking alone.
TEST(SelectRefined, NearTieGoesToThePlacementWhoseOpenSpaceMeetsNoWall) {
  const std::pair<Arrangement, Arrangement> maps = CorridorEndAndPlan();
  const Arrangement &src = maps.first, &dst = maps.second;
  proto::AlignOptions options = DefaultOptions();
  options.mutable_confidence()->set_threshold(0);
  const double tie = options.refinement().free_tie();
  ASSERT_GT(tie, 0);
  const std::vector<Hypothesis> hs = {MakeHypothesis(1, 0), MakeHypothesis(2, 96)};
  const RefinementContext walls(src, dst, options.refinement());
  const RefinementContext::WallFit closed = walls.MeasureWalls(hs[0].transform);
  const RefinementContext::WallFit open = walls.MeasureWalls(hs[1].transform);
  ASSERT_EQ(closed.forward, 1.0);
  ASSERT_EQ(open.forward, 1.0);
  auto refined = [&](const Hypothesis& h, double quality) {
    return RefinedAt(h, 0.8, quality, walls);
  };
  const double crossing = refined(hs[0], 1).conflict;
  ASSERT_GT(crossing, 0.04);
  ASSERT_EQ(refined(hs[1], 1).conflict, 0.0);
  // `open_conflict` < 0: as measured (none).
  auto winner = [&](double quality_closed, double quality_open, const proto::AlignOptions& o,
                    double open_conflict = -1) {
    const std::vector<MatchScore> scores = {{1, 0.8}, {2, 0.8}};
    const RefinedCandidate closed = refined(hs[0], quality_closed);
    RefinedCandidate open = refined(hs[1], quality_open);
    if (open_conflict >= 0) open.conflict = open_conflict;
    const AlignmentResult ab = SelectRefined(src, dst, hs, scores, {closed, open}, walls, o);
    const AlignmentResult ba = SelectRefined(src, dst, hs, scores, {open, closed}, walls, o);
    EXPECT_TRUE(ab.aligned);
    EXPECT_EQ(ab.hypothesis_id, ba.hypothesis_id);
    return ab.hypothesis_id;
  };
  EXPECT_EQ(winner(0.6, 0.6, options), 2u);
  EXPECT_EQ(winner(0.6, 0.6 * (1 - tie / 2), options), 2u);
  EXPECT_EQ(winner(0.6, 0.6 * (1 - 2 * tie), options), 1u);
  // Open space on walls at both places, not clearly less at the other: the ranking stands.
  const double ratio = options.refinement().free_tie_ratio();
  EXPECT_EQ(winner(0.6, 0.6, options, crossing * ratio * 0.9), 2u);
  EXPECT_EQ(winner(0.6, 0.6, options, crossing * ratio * 1.1), 1u);
  proto::AlignOptions off = options;
  off.mutable_refinement()->set_free_tie(0);
  EXPECT_EQ(winner(0.6, 0.6, off), 1u);  // equal quality: the better ranked
}

// Under the open placement of the corridor end (NearTieGoes...) no region overlaps: score 0. A
// candidate so placed, however well its walls agree, neither outranks one under which regions
// overlap nor takes a near-tie from it (Confidence would rate it 0); it wins only once its
// score is positive.
TEST(SelectRefined, ACandidateUnderWhichNoRegionOverlapsNeverWins) {
  const std::pair<Arrangement, Arrangement> maps = CorridorEndAndPlan();
  const Arrangement &src = maps.first, &dst = maps.second;
  proto::AlignOptions options = DefaultOptions();
  options.mutable_confidence()->set_threshold(0);
  const std::vector<Hypothesis> hs = {MakeHypothesis(1, 0), MakeHypothesis(2, 96)};
  const RefinementContext walls(src, dst, options.refinement());
  auto winner = [&](double open_score, double quality_closed, double quality_open) {
    const RefinedCandidate closed = RefinedAt(hs[0], 0.8, quality_closed, walls);
    const RefinedCandidate open = RefinedAt(hs[1], open_score, quality_open, walls);
    const std::vector<MatchScore> scores = {{1, 0.8}, {2, 0.8}};
    const AlignmentResult ab = SelectRefined(src, dst, hs, scores, {closed, open}, walls, options);
    const AlignmentResult ba = SelectRefined(src, dst, hs, scores, {open, closed}, walls, options);
    EXPECT_EQ(ab.hypothesis_id, ba.hypothesis_id);
    return ab.hypothesis_id;
  };
  EXPECT_EQ(winner(0, 0.5, 0.9), 1u);    // better walls, no region overlapping
  EXPECT_EQ(winner(0, 0.6, 0.6), 1u);    // a near-tie its clear open space would take
  EXPECT_EQ(winner(0.2, 0.5, 0.9), 2u);  // regions overlap: quality decides
  EXPECT_EQ(winner(0.2, 0.6, 0.6), 2u);  // and the near-tie goes to the open space
}

// Refinement also takes placements far down the ranking by region score whose walls agree
// (RefinementOptions.wall_pool): a room placed right, scored below 200 distinct placements off
// the plan, is refined with the default pool and not with a pool of the first 48.
TEST(RefinementCandidates, AWallFitFarDownTheRankingIsRefined) {
  Arrangement room = MakeArrangement(8000, 200, {RectFace(0, 0, 100, 100)});
  const std::vector<Point> corners = {{0, 0}, {100, 0}, {100, 100}, {0, 100}, {0, 0}};
  for (size_t k = 0; k + 1 < corners.size(); ++k) {
    AddWall(corners[k], corners[k + 1], 2, &room.wall_points);
  }
  std::vector<Hypothesis> hs;
  std::vector<MatchScore> scores;
  for (uint32_t k = 0; k <= 200; ++k) {
    hs.push_back(MakeHypothesis(k, k < 200 ? 300 + 30.0 * k : 0));
    hs.back().src_face = hs.back().dst_face = 0;  // region fits, not wall-profile ones
    scores.push_back({k, k < 200 ? 0.9 - 0.001 * k : 0.1});
  }
  auto refined = [&](uint32_t pool) {
    proto::AlignOptions options = DefaultOptions();
    if (pool > 0) options.mutable_refinement()->set_wall_pool(pool);
    const RefinementContext walls(room, room, options.refinement());
    for (const MatchScore& c : RefinementCandidates(room, room, hs, scores, walls, options)) {
      if (c.hypothesis_id == 200) return true;
    }
    return false;
  };
  ASSERT_GT(DefaultOptions().refinement().wall_pool(), 201u);
  EXPECT_TRUE(refined(0));
  EXPECT_FALSE(refined(48));
}

// The runner-up confidence reads is another answer, not the winner told twice: a candidate 40 px
// off in a room of 1000 px (beyond 4 x distinct_px at the corners) moves the walls seen on the
// plan's walls by less than same_answer_fraction of their radius (~580 px), so there is no
// runner-up and its hypothesis supports the winner; 100 px off it is a runner-up, and with the
// fraction 0 so is the near one.
TEST(SelectRefined, ACandidateWithinTheSameAnswerToleranceIsNoRivalButSupport) {
  Arrangement room = MakeArrangement(1200, 1200, {RectFace(0, 0, 1000, 1000)});
  const std::vector<Point> corners = {{0, 0}, {1000, 0}, {1000, 1000}, {0, 1000}, {0, 0}};
  for (size_t k = 0; k + 1 < corners.size(); ++k) {
    AddWall(corners[k], corners[k + 1], 4, &room.wall_points);
  }
  proto::AlignOptions options = DefaultOptions();
  options.mutable_confidence()->set_threshold(0);
  const double fraction = options.confidence().same_answer_fraction();
  ASSERT_GT(fraction * 577, 40 + options.refinement().agreement_px());
  ASSERT_LT(fraction * 577, 100 - options.refinement().agreement_px());
  ASSERT_GT(40, 4 * options.refinement().distinct_px());
  const RefinementContext walls(room, room, options.refinement());
  auto features = [&](double shift, const proto::AlignOptions& o) {
    const std::vector<Hypothesis> hs = {MakeHypothesis(1, 0), MakeHypothesis(2, shift)};
    const std::vector<MatchScore> scores = {{1, 0.8}, {2, 0.8}};
    std::vector<RefinedCandidate> refined(2);
    for (int k = 0; k < 2; ++k) {
      refined[k].hypothesis_id = hs[k].id;
      refined[k].transform = hs[k].transform;
      refined[k].score = 0.8;
      refined[k].quality = k == 0 ? 0.6 : 0.54;
    }
    const AlignmentResult r = SelectRefined(room, room, hs, scores, refined, walls, o);
    EXPECT_TRUE(r.aligned);
    EXPECT_EQ(r.hypothesis_id, 1u);
    return r.features;
  };
  proto::AlignOptions strict = options;
  strict.mutable_confidence()->set_same_answer_fraction(0);
  EXPECT_EQ(features(40, options).runner_up, 0.0);
  EXPECT_DOUBLE_EQ(features(100, options).runner_up, 0.9);
  EXPECT_DOUBLE_EQ(features(40, strict).runner_up, 0.9);
  EXPECT_GT(features(40, options).support, features(40, strict).support);
  EXPECT_EQ(features(100, options).support, features(40, strict).support);
}
}  // namespace
}  // namespace mapalign
