#include <gtest/gtest.h>

#include <cmath>
#include <random>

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

// A 100 x 100 room with a 50 x 50 island in its middle (a block a corridor runs around); the
// centers lie in the ring, where the interpreter puts them.
Face RingFace() {
  Face f = RectFace(100, 100, 200, 200);
  f.holes = {{{125, 125}, {175, 125}, {175, 175}, {125, 175}}};
  f.area = 10000 - 2500;
  f.center = {112, 150};
  return f;
}

double Shaped(double iou) { return std::expm1(iou) / std::expm1(1.0); }

TEST(MatchScore, HolesAreNotPartOfTheFace) {
  const Arrangement ring = MakeArrangement(300, 300, {RingFace()});
  Face whole = RectFace(100, 100, 200, 200);
  whole.center = {112, 150};
  const Arrangement room = MakeArrangement(300, 300, {whole});
  EXPECT_NEAR(ScoringContext(ring, ring).MatchScore(Transform{}), 1.0, 1e-12);
  EXPECT_NEAR(ScoringContext(ring, room).MatchScore(Transform{}), Shaped(0.75), 1e-12);
  EXPECT_NEAR(ScoringContext(room, ring).MatchScore(Transform{}), Shaped(0.75), 1e-12);
  // Shifted by 10: the rooms share 9000 px^2, less the union of the islands (60 x 50).
  EXPECT_NEAR(ScoringContext(ring, ring).MatchScore(Shift(10, 0)), Shaped(6000.0 / 9000.0), 1e-12);
}

TEST(MatchScore, AFaceIsNotAssociatedThroughItsHole) {
  // Each face's center must lie in the other. The room's center, its middle, falls in the
  // ring's island: inside the ring's polygon, but not in the ring.
  const Arrangement ring = MakeArrangement(300, 300, {RingFace()});
  const Arrangement room = MakeArrangement(300, 300, {RectFace(100, 100, 200, 200)});
  EXPECT_EQ(ScoringContext(room, ring).MatchScore(Transform{}), 0.0);
  EXPECT_EQ(ScoringContext(ring, room).MatchScore(Transform{}), 0.0);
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

// Points every `step` px along a wall from a to b.
void AddWall(Point a, Point b, double step, std::vector<Point>* out) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  for (double d = 0; d <= length; d += step) {
    out->push_back({a.x + (b.x - a.x) * d / length, a.y + (b.y - a.y) * d / length});
  }
}

// A square room 0..96 seen free inside (source), and a destination with the same walls: with
// one more wall across the room at x = 50 the source's open space lies on it. That is the
// candidate's conflict; its quality (what selection ranks by) does not change.
TEST(Refinement, OpenSpaceOnADestinationWallIsTheConflict) {
  Arrangement src = MakeArrangement(100, 100, {RectFace(0, 0, 96, 96)});
  for (const auto& [a, b] : std::vector<std::pair<Point, Point>>{
           {{0, 0}, {96, 0}}, {{96, 0}, {96, 96}}, {{96, 96}, {0, 96}}, {{0, 96}, {0, 0}}}) {
    AddWall(a, b, 4, &src.wall_points);
  }
  for (double y = 8; y < 90; y += 8) {
    for (double x = 10; x < 90; x += 8) src.free_points.push_back({x, y});
  }
  Arrangement dst = src;
  dst.free_points.clear();
  Arrangement crossed = dst;
  AddWall({50, 0}, {50, 96}, 4, &crossed.wall_points);

  proto::RefinementOptions o = DefaultOptions().refinement();
  ASSERT_GT(o.free_tie(), 0);
  o.set_free_conflict_px(2);
  const Transform identity;
  const RefinementContext clear(src, dst, o), blocked(src, crossed, o);
  EXPECT_EQ(clear.OpenSpaceOnWalls(identity), 0.0);
  // One column of the ten (x = 50) is on the new wall.
  EXPECT_NEAR(blocked.OpenSpaceOnWalls(identity), 0.1, 1e-9);

  const ScoringContext blocked_scoring(src, crossed);
  const RefinedCandidate walled = blocked.Refine(blocked_scoring, 1, identity, 1.0);
  EXPECT_NEAR(walled.conflict, blocked.OpenSpaceOnWalls(walled.transform), 1e-12);
  EXPECT_GT(walled.conflict, 0.05);
  // With the tie-break off the conflict is still measured (confidence reads it), and the
  // refinement is the same.
  o.set_free_tie(0);
  const RefinementContext off(src, crossed, o);
  const RefinedCandidate plain = off.Refine(blocked_scoring, 1, identity, 1.0);
  EXPECT_EQ(plain.conflict, walled.conflict);
  EXPECT_EQ(plain.quality, walled.quality);
  EXPECT_EQ(plain.transform.m, walled.transform.m);
}

// Quality is max(start score, refined score) ^ score_exponent x wall agreement (forward x
// reverse): the region score is damped, the walls are not.
TEST(Refinement, QualityDampsTheRegionScoreByItsExponent) {
  Arrangement src = MakeArrangement(100, 100, {RectFace(0, 0, 96, 96)});
  for (const auto& [a, b] : std::vector<std::pair<Point, Point>>{
           {{0, 0}, {96, 0}}, {{96, 0}, {96, 96}}, {{96, 96}, {0, 96}}, {{0, 96}, {0, 0}}}) {
    AddWall(a, b, 4, &src.wall_points);
  }
  Arrangement dst = src;
  dst.faces = {RectFace(0, 0, 60, 96)};  // overlaps a part of the source's room only
  dst.faces[0].area_weight = 1;
  const ScoringContext scoring(src, dst);
  const Transform identity;
  for (double exponent : {0.0, 0.25, 1.0}) {
    proto::RefinementOptions o = DefaultOptions().refinement();
    o.set_score_exponent(exponent);
    const RefinementContext walls(src, dst, o);
    const RefinedCandidate c = walls.Refine(scoring, 1, identity, 0.01);
    const RefinementContext::WallFit fit = walls.MeasureWalls(c.transform);
    ASSERT_GT(c.score, 0.01);
    ASSERT_LT(c.score, 0.9);
    EXPECT_NEAR(c.quality, std::pow(c.score, exponent) * fit.forward * fit.reverse, 1e-12)
        << "exponent " << exponent;
  }
}

// A drifting robot's map is bent: here the walls of a 3 x 3 grid of rooms, each half turned 2
// degrees the other way about the middle. Refinement from the fit of the left half alone
// leaves the right half 4 degrees off; the compromise over the parts lies between, where the
// least-squares fit of the whole is (the identity).
TEST(Refinement, TheCompromiseOfABentMapLiesBetweenItsParts) {
  Arrangement dst = MakeArrangement(400, 400, {RectFace(50, 50, 350, 350)});
  for (double c = 50; c <= 350; c += 100) {
    AddWall({50, c}, {350, c}, 4, &dst.wall_points);
    AddWall({c, 50}, {c, 350}, 4, &dst.wall_points);
  }
  const Point middle{200, 200};
  const Transform left_turn = FromSimilarity({1, -2, 0, 0});
  const Transform right_turn = FromSimilarity({1, 2, 0, 0});
  auto about_middle = [&](const Transform& t, Point p) {
    const Point q = t.Apply({p.x - middle.x, p.y - middle.y});
    return Point{q.x + middle.x, q.y + middle.y};
  };
  Arrangement src = dst;
  for (Point& p : src.wall_points) p = about_middle(p.x < middle.x ? left_turn : right_turn, p);
  // Source -> destination as the left half fits: the left turn undone, about the middle.
  Transform left_fit;
  ASSERT_TRUE(Invert(left_turn, &left_fit));
  const Point moved = left_fit.Apply(middle);
  left_fit.m[2] = middle.x - moved.x, left_fit.m[5] = middle.y - moved.y;
  EXPECT_NEAR(left_fit.Apply(about_middle(left_turn, {100, 100})).x, 100, 1e-9);

  proto::RefinementOptions o = DefaultOptions().refinement();
  ASSERT_EQ(o.bend_parts(), 2u);
  const RefinementContext walls(src, dst, o);
  const Similarity compromise = ToSimilarity(walls.Compromise(left_fit));
  EXPECT_LT(std::abs(compromise.rotation_deg), 1.0) << "still the left half's fit";
  EXPECT_NEAR(compromise.scale, 1.0, 0.01);

  // Unbent, every part fits where the whole does; off, the transform is left as it is.
  const RefinementContext straight(dst, dst, o);
  const Similarity same = ToSimilarity(straight.Compromise(Transform{}));
  EXPECT_NEAR(same.rotation_deg, 0, 1e-6);
  EXPECT_NEAR(same.tx, 0, 1e-6);
  o.set_bend_parts(0);
  const RefinementContext off(src, dst, o);
  EXPECT_EQ(off.Compromise(left_fit).m, left_fit.m);
}

// A plan's wall points lie on its kept walls; points off them (furniture, specks) lower the
// fraction. A wall far beyond the map, or of absurd length, counts for nothing.
TEST(Refinement, DestinationStructureIsTheWallPointsOnItsKeptWalls) {
  Arrangement dst = MakeArrangement(100, 100, {RectFace(0, 0, 96, 96)});
  dst.walls = {{{0, 0}, {96, 0}}, {{96, 0}, {96, 96}}, {{96, 96}, {0, 96}}, {{0, 96}, {0, 0}}};
  dst.wall_points.clear();
  for (const Segment& w : dst.walls) AddWall(w.a, w.b, 4, &dst.wall_points);
  const size_t on_walls = dst.wall_points.size();
  const proto::RefinementOptions o = DefaultOptions().refinement();
  ASSERT_EQ(o.final_gate_px(), 5);
  const Arrangement src = dst;
  EXPECT_EQ(RefinementContext(src, dst, o).DestinationStructure(), 1.0);

  // Furniture 20 px inside the room, and a point 4 px off a wall (within the radius).
  AddWall({20, 40}, {60, 40}, 4, &dst.wall_points);
  const size_t furniture = dst.wall_points.size() - on_walls;
  dst.wall_points.push_back({48, 4});
  const double expected = double(on_walls + 1) / double(on_walls + 1 + furniture);
  EXPECT_NEAR(RefinementContext(src, dst, o).DestinationStructure(), expected, 1e-12);

  dst.walls.push_back({{1e12, 1e12}, {1e12 + 50, 1e12}});
  dst.walls.push_back({{-1e9, 40}, {1e9, 40}});  // through the furniture, too long to be a wall
  EXPECT_NEAR(RefinementContext(src, dst, o).DestinationStructure(), expected, 1e-12);
  dst.walls.clear();
  EXPECT_EQ(RefinementContext(src, dst, o).DestinationStructure(), 0.0);
}

// The walls' agreement is what a search of every point gives: the point grid stops early (rings
// of cells nearest first, and at the first point within reach) but must miss none: near its
// cells' edges, off the grid, at three scales.
TEST(Refinement, WallAgreementIsTheBruteForceCount) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coordinate(-20, 420);
  Arrangement src = MakeArrangement(400, 400, {RectFace(0, 0, 400, 400)});
  Arrangement dst = MakeArrangement(400, 400, {RectFace(0, 0, 400, 400)});
  for (int k = 0; k < 1500; ++k) src.wall_points.push_back({coordinate(rng), coordinate(rng)});
  for (int k = 0; k < 1500; ++k) dst.wall_points.push_back({coordinate(rng), coordinate(rng)});
  const proto::RefinementOptions o = DefaultOptions().refinement();
  const double r = o.agreement_px();
  const RefinementContext context(src, dst, o);
  auto near_wall = [&](Point q) {
    for (const Point& w : dst.wall_points) {
      if ((w.x - q.x) * (w.x - q.x) + (w.y - q.y) * (w.y - q.y) < r * r) return true;
    }
    return false;
  };
  for (const double scale : {0.5, 1.0, 1.7}) {
    const double c = scale * std::cos(0.3), s = scale * std::sin(0.3);
    const Transform t{{c, -s, 30, s, c, -25}};
    size_t inside = 0, inside_near = 0, near = 0;
    for (const Point& p : src.wall_points) {
      const Point q = t.Apply(p);
      const bool in = q.x >= 0 && q.y >= 0 && q.x < dst.image_width && q.y < dst.image_height;
      const bool on_wall = near_wall(q);
      inside += in;
      inside_near += in && on_wall;
      near += on_wall;
    }
    ASSERT_GT(inside, 100u);
    ASSERT_GT(inside_near, 0u);
    ASSERT_LT(inside_near, inside);
    EXPECT_EQ(context.MeasureWalls(t).forward, double(inside_near) / double(inside)) << scale;
    EXPECT_EQ(context.AgreeingWallPoints(t).size(), near) << scale;
  }
}

// The screen of hundreds of placements measures walls on a sample: the full measure itself
// while both maps have at most 1024 wall points, within a few percent of it with more.
TEST(Refinement, ScreenWallsIsTheMeasureOfAnEvenSample) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coordinate(-20, 420);
  auto map_of = [&](int points) {
    Arrangement a = MakeArrangement(400, 400, {RectFace(0, 0, 400, 400)});
    for (int k = 0; k < points; ++k) a.wall_points.push_back({coordinate(rng), coordinate(rng)});
    return a;
  };
  const proto::RefinementOptions o = DefaultOptions().refinement();
  const Transform t{{std::cos(0.2), -std::sin(0.2), 15, std::sin(0.2), std::cos(0.2), -10}};
  const Arrangement small_src = map_of(1000), small_dst = map_of(1024);
  const RefinementContext small(small_src, small_dst, o);
  const RefinementContext::WallFit full = small.MeasureWalls(t), screened = small.ScreenWalls(t);
  ASSERT_GT(full.forward, 0.1);
  ASSERT_LT(full.forward, 0.9);
  EXPECT_EQ(screened.forward, full.forward);
  EXPECT_EQ(screened.reverse, full.reverse);
  EXPECT_EQ(screened.inside, full.inside);
  const Arrangement large_src = map_of(20000), large_dst = map_of(1000);
  const RefinementContext large(large_src, large_dst, o);
  const RefinementContext::WallFit all = large.MeasureWalls(t), sample = large.ScreenWalls(t);
  EXPECT_NE(sample.forward, all.forward);  // a sample, not every point
  EXPECT_NEAR(sample.forward, all.forward, 0.05);
  EXPECT_NEAR(sample.inside, all.inside, 0.05);
}

}  // namespace
}  // namespace mapalign
