#include <gtest/gtest.h>

#include <cmath>

#include "arrangement_builders.h"
#include "mapalign/hypothesizer.h"
#include "mapalign/options.h"

namespace mapalign {
namespace {

using testing::MakeArrangement;
using testing::OfficeArrangement;
using testing::RectFace;

void ExpectNear(const Transform& a, const Transform& b, double tol) {
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(a.m[k], b.m[k], tol) << "entry " << k;
}

std::vector<Point> Apply(const Transform& t, const std::vector<Point>& points) {
  std::vector<Point> out;
  for (const Point& p : points) out.push_back(t.Apply(p));
  return out;
}

const std::vector<Point> kCorners = {{10, 20}, {110, 25}, {105, 90}, {5, 80}};

TEST(FitAffine, RecoversAnAffineFromFourExactCorrespondences) {
  const Transform truth{{1.2, 0.3, -40, -0.1, 0.8, 75}};  // shear and unequal scales
  Transform fit;
  ASSERT_TRUE(FitAffine(kCorners, Apply(truth, kCorners), &fit));
  ExpectNear(fit, truth, 1e-9);
}

TEST(FitAffine, RejectsCollinearPoints) {
  const std::vector<Point> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  Transform fit;
  EXPECT_FALSE(FitAffine(line, line, &fit));
  EXPECT_FALSE(FitAffine({{0, 0}, {1, 0}}, {{0, 0}, {1, 0}}, &fit));  // too few
}

TEST(FitSimilarity, RecoversASimilarityFromFourExactCorrespondences) {
  const Transform truth = FromSimilarity({1.7, -38, 12, -300});
  Transform fit;
  ASSERT_TRUE(FitSimilarity(kCorners, Apply(truth, kCorners), &fit));
  ExpectNear(fit, truth, 1e-9);
}

// The box and cut-face fits alone: these small arrangements would get side fits too.
proto::HypothesizerOptions WithoutSideFits() {
  proto::HypothesizerOptions options = DefaultOptions().hypothesizer();
  options.set_side_fit_max_pairs(0);
  return options;
}

// Source: one 100 x 100 room. Destination faces, one per rejection rule plus two accepted.
Arrangement Source() { return MakeArrangement(200, 200, {RectFace(50, 50, 150, 150)}); }
Arrangement Destination() {
  return MakeArrangement(600, 600,
                         {
                             RectFace(100, 100, 200, 200),      // 0: scale 1, kept
                             RectFace(300, 300, 600, 600),      // 1: scale 3
                             RectFace(0, 400, 100, 600),        // 2: axis scales 1 and 2
                             RectFace(10, 10, 40, 40),          // 3: scale 0.3
                             RectFace(5000, 5000, 5100, 5100),  // 4: outside the image
                             RectFace(300, 50, 450, 200),       // 5: scale 1.5, kept
                         });
}

TEST(Hypothesize, RejectsByScaleMismatchBoundsAndImageOverlap) {
  const HypothesisSet set = Hypothesize(Source(), Destination(), WithoutSideFits());
  EXPECT_EQ(set.generated, 24u);  // 1 x 6 faces x 4 shifts
  ASSERT_EQ(set.hypotheses.size(), 8u);
  for (size_t n = 0; n < 4; ++n) {
    EXPECT_EQ(set.hypotheses[n].dst_face, 0);
    EXPECT_EQ(set.hypotheses[n + 4].dst_face, 5);
  }
}

TEST(Hypothesize, IdIsPositionInGenerationOrder) {
  const HypothesisSet set = Hypothesize(Source(), Destination(), WithoutSideFits());
  const std::vector<uint32_t> expected = {0, 1, 2, 3, 120, 121, 122, 123};  // 24 slots a pair
  ASSERT_EQ(set.hypotheses.size(), expected.size());
  for (size_t n = 0; n < expected.size(); ++n) {
    EXPECT_EQ(set.hypotheses[n].id, expected[n]);
    EXPECT_EQ(set.hypotheses[n].src_face, 0);
  }
}

TEST(Hypothesize, FirstShiftMatchesCornersInOrder) {
  const HypothesisSet set = Hypothesize(Source(), Destination(), DefaultOptions().hypothesizer());
  ASSERT_FALSE(set.hypotheses.empty());
  ExpectNear(set.hypotheses[0].transform, Transform{{1, 0, 50, 0, 1, 50}}, 1e-9);
  // The other shifts are the quarter turns about the room's center.
  for (int k = 1; k < 4; ++k) {
    const Similarity s = ToSimilarity(set.hypotheses[k].transform);
    EXPECT_NEAR(s.scale, 1, 1e-9);
    EXPECT_NEAR(std::abs(std::remainder(s.rotation_deg, 90.0)), 0, 1e-9);
    const Point c = set.hypotheses[k].transform.Apply({100, 100});
    EXPECT_NEAR(c.x, 150, 1e-9);
    EXPECT_NEAR(c.y, 150, 1e-9);
  }
}

TEST(Hypothesize, ScaleBoundsAreConfigurable) {
  proto::HypothesizerOptions options = WithoutSideFits();
  options.set_max_scale(3.5);
  const HypothesisSet set = Hypothesize(Source(), Destination(), options);
  EXPECT_EQ(set.hypotheses.size(), 12u);  // face 1 (scale 3) now kept too
}

TEST(Hypothesize, IdsAreStableAcrossRunsAndIndependentOfRejections) {
  const Arrangement a = OfficeArrangement(30);
  const Arrangement b =
      testing::TransformArrangement(a, FromSimilarity({1.2, 10, 30, 20}), 900, 700);
  const HypothesisSet first = Hypothesize(a, b, DefaultOptions().hypothesizer());
  const HypothesisSet second = Hypothesize(a, b, DefaultOptions().hypothesizer());
  ASSERT_EQ(first.hypotheses.size(), second.hypotheses.size());
  ASSERT_FALSE(first.hypotheses.empty());
  const uint32_t nd = static_cast<uint32_t>(b.faces.size());
  for (size_t n = 0; n < first.hypotheses.size(); ++n) {
    const Hypothesis& h = first.hypotheses[n];
    EXPECT_EQ(h.id, second.hypotheses[n].id);
    EXPECT_EQ(h.transform.m, second.hypotheses[n].transform.m);
    if (n > 0) {
      EXPECT_LT(first.hypotheses[n - 1].id, h.id);
    }
    EXPECT_EQ(h.id / kSlotsPerFacePair,
              static_cast<uint32_t>(h.src_face) * nd + static_cast<uint32_t>(h.dst_face));
  }
}

// A room of the destination, 200 x 100, and the part of it a cropped source shows (the source
// in the destination's frame: the right hypothesis is the identity): its left 80 px, the right
// side of its box (side 1, corners 1 -> 2) where the crop ends.
Arrangement Room() { return MakeArrangement(400, 300, {RectFace(100, 100, 300, 200)}); }
Arrangement CutPartOfRoom(uint8_t open_sides) {
  Arrangement a = MakeArrangement(400, 300, {RectFace(100, 100, 180, 200)});
  a.faces[0].open_sides = open_sides;
  return a;
}

bool HasIdentity(const HypothesisSet& set, uint32_t* id) {
  for (const Hypothesis& h : set.hypotheses) {
    bool near = true;
    for (int k = 0; k < 6; ++k) near = near && std::abs(h.transform.m[k] - Transform{}.m[k]) < 1e-9;
    if (near) {
      *id = h.id;
      return true;
    }
  }
  return false;
}

TEST(Hypothesize, CutFaceGivesTheRoomsTransformFromItsWallToWallSide) {
  proto::HypothesizerOptions options = WithoutSideFits();
  uint32_t id = 0;
  // Not known to be cut: its box fits give scales 0.4 and 1 across, and no right hypothesis.
  EXPECT_FALSE(HasIdentity(Hypothesize(CutPartOfRoom(0), Room(), options), &id));
  const HypothesisSet cut = Hypothesize(CutPartOfRoom(1u << 1), Room(), options);
  ASSERT_TRUE(HasIdentity(cut, &id));
  EXPECT_EQ(id, 4u);  // face pair 0, the cut-face fit of shift 0
  for (const Hypothesis& h : cut.hypotheses) EXPECT_GE(h.id % kSlotsPerFacePair, 4u);
  // Off: only the box fits.
  options.set_cut_faces(false);
  EXPECT_FALSE(HasIdentity(Hypothesize(CutPartOfRoom(1u << 1), Room(), options), &id));
}

TEST(Hypothesize, CutFaceFitsOnlyWhereTheCutBoxFitsInTheRoom) {
  const proto::HypothesizerOptions options = WithoutSideFits();
  // A room 60 px wide: the cut part, 80 px wide, cannot be part of it (beyond 10 % slack), so
  // its 100 px wall-to-wall side is not mapped onto the room's 100 px sides (scale 1); onto the
  // 60 px sides (scale 0.6, 48 px across in a room 100 px high) it is.
  const Arrangement narrow = MakeArrangement(400, 300, {RectFace(100, 100, 160, 200)});
  int cut_fits = 0;
  for (const Hypothesis& h : Hypothesize(CutPartOfRoom(1u << 1), narrow, options).hypotheses) {
    if (h.id % kSlotsPerFacePair < 4) continue;
    ++cut_fits;
    EXPECT_NEAR(ToSimilarity(h.transform).scale, 0.6, 1e-9);
  }
  EXPECT_EQ(cut_fits, 2);
}

TEST(Hypothesize, OnlyCutSourceFacesInWholeDestinationFacesGetCutFits) {
  // The other way round (the destination shows part of the room) the box fits alone stand:
  // a destination's open sides are often the building's end (a window, an outer wall not seen).
  uint32_t id = 0;
  const proto::HypothesizerOptions options = WithoutSideFits();
  EXPECT_FALSE(HasIdentity(Hypothesize(Room(), CutPartOfRoom(1u << 1), options), &id));
  Arrangement cut_room = Room();
  cut_room.faces[0].open_sides = 1u << 3;
  EXPECT_FALSE(HasIdentity(Hypothesize(CutPartOfRoom(1u << 1), cut_room, options), &id));
  // Two open sides (a corner of a crop): no side is known to run wall to wall.
  EXPECT_FALSE(HasIdentity(Hypothesize(CutPartOfRoom(0b0110), Room(), options), &id));
}

TEST(Hypothesize, FacesWithoutOpenSidesGiveTheBoxFitsOnly) {
  const Arrangement a = OfficeArrangement(30);
  const Arrangement b =
      testing::TransformArrangement(a, FromSimilarity({1.2, 10, 30, 20}), 900, 700);
  proto::HypothesizerOptions off = DefaultOptions().hypothesizer();
  off.set_cut_faces(false);
  const HypothesisSet with = Hypothesize(a, b, DefaultOptions().hypothesizer());
  const HypothesisSet without = Hypothesize(a, b, off);
  EXPECT_EQ(with.generated, without.generated);
  ASSERT_EQ(with.hypotheses.size(), without.hypotheses.size());
  for (size_t n = 0; n < with.hypotheses.size(); ++n) {
    EXPECT_EQ(with.hypotheses[n].id, without.hypotheses[n].id);
  }
}

TEST(Hypothesize, SideFitsPlaceARoomCutShortWhateverItsOpenSides) {
  // Cut by furniture, not by the crop: no open side, and the box fits give scales 0.4 and 1.
  uint32_t id = 0;
  const proto::HypothesizerOptions options = DefaultOptions().hypothesizer();
  const HypothesisSet set = Hypothesize(CutPartOfRoom(0), Room(), options);
  ASSERT_TRUE(HasIdentity(set, &id));
  // Face pair 0, source side 3 (its left, corners 3 -> 0) onto the room's left side.
  EXPECT_EQ(id, 8u + 4 * 3 + 3);
  // Every side fit keeps the cut box within the room's box across (10 % slack).
  for (const Hypothesis& h : set.hypotheses) {
    if (h.id % kSlotsPerFacePair < 8) continue;
    const Point far = h.transform.Apply({180, 200});
    EXPECT_TRUE(far.x >= 80 && far.x <= 320 && far.y >= 80 && far.y <= 220)
        << "hypothesis " << h.id << " puts the box corner at " << far.x << ", " << far.y;
  }
  EXPECT_FALSE(HasIdentity(Hypothesize(CutPartOfRoom(0), Room(), WithoutSideFits()), &id));
}

TEST(Hypothesize, SideFitsDoNotRepeatTheCutFits) {
  // A cut face's wall-to-wall side goes onto every destination side by the cut fits already.
  const HypothesisSet set =
      Hypothesize(CutPartOfRoom(1u << 1), Room(), DefaultOptions().hypothesizer());
  for (size_t a = 0; a < set.hypotheses.size(); ++a) {
    for (size_t b = a + 1; b < set.hypotheses.size(); ++b) {
      EXPECT_NE(set.hypotheses[a].transform.m, set.hypotheses[b].transform.m)
          << "hypotheses " << set.hypotheses[a].id << " and " << set.hypotheses[b].id;
    }
  }
}

TEST(Hypothesize, SideFitsOnlyForMapsOfFewRegions) {
  proto::HypothesizerOptions options = DefaultOptions().hypothesizer();
  const Arrangement a = OfficeArrangement(30);
  const Arrangement b =
      testing::TransformArrangement(a, FromSimilarity({1.2, 10, 30, 20}), 900, 700);
  ASSERT_GT(a.faces.size() * b.faces.size(), options.side_fit_max_pairs());
  for (const Hypothesis& h : Hypothesize(a, b, options).hypotheses) {
    EXPECT_LT(h.id % kSlotsPerFacePair, 8u);
  }
  options.set_side_fit_max_pairs(a.faces.size() * b.faces.size());
  size_t side_fits = 0;
  for (const Hypothesis& h : Hypothesize(a, b, options).hypotheses) {
    side_fits += h.id % kSlotsPerFacePair >= 8;
  }
  EXPECT_GT(side_fits, 0u);
}

TEST(Hypothesize, NoFacesGiveNoHypotheses) {
  const Arrangement empty = MakeArrangement(100, 100, {});
  const HypothesisSet set = Hypothesize(empty, Destination(), DefaultOptions().hypothesizer());
  EXPECT_EQ(set.generated, 0u);
  EXPECT_TRUE(set.hypotheses.empty());
}

// Wall points every 4 px along each segment.
std::vector<Point> WallPoints(const std::vector<Segment>& walls) {
  std::vector<Point> out;
  for (const Segment& w : walls) {
    const double length = std::hypot(w.b.x - w.a.x, w.b.y - w.a.y);
    for (double d = 0; d <= length; d += 4) {
      out.push_back({w.a.x + (w.b.x - w.a.x) * d / length, w.a.y + (w.b.y - w.a.y) * d / length});
    }
  }
  return out;
}

// A floor plan's walls, irregularly spaced (no period to confuse offsets).
std::vector<Segment> PlanWalls() {
  return {{{0, 0}, {600, 0}},       {{600, 0}, {600, 400}},  {{600, 400}, {0, 400}},
          {{0, 400}, {0, 0}},       {{150, 0}, {150, 170}},  {{330, 0}, {330, 170}},
          {{480, 0}, {480, 260}},   {{0, 170}, {480, 170}},  {{0, 260}, {600, 260}},
          {{220, 260}, {220, 400}}, {{410, 260}, {410, 400}}};
}

// The source: the plan's walls left of x = 420 (a crop), seen through the inverse of `truth`,
// with no faces at all, so that no region pair can propose anything.
Arrangement CroppedSourceWithoutFaces(const Transform& truth) {
  Transform inverse;
  EXPECT_TRUE(Invert(truth, &inverse));
  std::vector<Segment> kept;
  for (Segment w : PlanWalls()) {
    if (w.a.x > 420 && w.b.x > 420) continue;
    w.a.x = std::min(w.a.x, 420.0), w.b.x = std::min(w.b.x, 420.0);
    kept.push_back({inverse.Apply(w.a), inverse.Apply(w.b)});
  }
  Arrangement a = MakeArrangement(900, 900, {});
  a.wall_points = WallPoints(kept);
  const double r = ToSimilarity(truth).rotation_deg;
  a.orientations_deg = {std::fmod(360 - r, 180.0), std::fmod(450 - r, 180.0)};
  return a;
}

Arrangement PlanWithoutFaces() {
  Arrangement a = MakeArrangement(600, 400, {});
  a.wall_points = WallPoints(PlanWalls());
  a.orientations_deg = {0, 90};
  return a;
}

// Largest distance between where `t` and `truth` put the plan's corners.
double CornerError(const Transform& t, const Transform& truth) {
  Transform inverse;
  EXPECT_TRUE(Invert(truth, &inverse));
  double worst = 0;
  for (const Point& q : {Point{0, 0}, Point{420, 0}, Point{420, 400}, Point{0, 400}}) {
    const Point p = t.Apply(inverse.Apply(q));
    worst = std::max(worst, std::hypot(p.x - q.x, p.y - q.y));
  }
  return worst;
}

proto::HypothesizerOptions WallProfilesOnly() {
  proto::HypothesizerOptions options = DefaultOptions().hypothesizer();
  options.set_wall_correlation_hypotheses(0);  // off by default, but so that the tests say so
  return options;
}

TEST(Hypothesize, WallProfilesPlaceACropWhoseRoomsGiveNothing) {
  const Transform truth = FromSimilarity({1.3, 30, 40, -250});
  const proto::HypothesizerOptions options = WallProfilesOnly();
  const HypothesisSet set =
      Hypothesize(CroppedSourceWithoutFaces(truth), PlanWithoutFaces(), options);
  ASSERT_FALSE(set.hypotheses.empty());
  EXPECT_LE(set.hypotheses.size(), options.wall_profile_hypotheses());
  double best = 1e300;
  for (size_t n = 0; n < set.hypotheses.size(); ++n) {
    const Hypothesis& h = set.hypotheses[n];
    EXPECT_EQ(h.src_face, -1);
    EXPECT_EQ(h.dst_face, -1);
    EXPECT_EQ(h.id, n);  // after every face pair's ids (there are none), best first
    best = std::min(best, CornerError(h.transform, truth));
  }
  // Within the refinement's reach (15 px), and in fact within the profile's bins.
  EXPECT_LT(best, 6) << "no wall-profile hypothesis near the truth";
}

TEST(Hypothesize, WallProfilesFollowFacePairsAndCanBeTurnedOff) {
  const Transform truth = FromSimilarity({0.8, -100, 300, 500});
  Arrangement src = CroppedSourceWithoutFaces(truth);
  src.faces = {RectFace(10, 10, 60, 60)};
  src.faces[0].area_weight = 1;
  Arrangement dst = PlanWithoutFaces();
  dst.faces = {RectFace(0, 0, 150, 170), RectFace(150, 0, 330, 170)};
  proto::HypothesizerOptions options = WithoutSideFits();
  options.set_wall_correlation_hypotheses(0);
  options.set_max_scale(4);
  const HypothesisSet with = Hypothesize(src, dst, options);
  size_t from_profiles = 0;
  for (const Hypothesis& h : with.hypotheses) {
    if (h.src_face < 0) {
      ++from_profiles;
      EXPECT_GE(h.id, 2 * kSlotsPerFacePair);
    }
  }
  EXPECT_GT(from_profiles, 0u);
  options.set_wall_profile_hypotheses(0);
  const HypothesisSet without = Hypothesize(src, dst, options);
  EXPECT_EQ(without.hypotheses.size() + from_profiles, with.hypotheses.size());
  for (const Hypothesis& h : without.hypotheses) EXPECT_GE(h.src_face, 0);
}

// A hostile or absurd map, walls a million pixels apart: no profile is voted on (the vote's
// cost grows with the profile's length), and the face pairs' hypotheses stand alone.
TEST(Hypothesize, WallProfilesSkipWallsSpreadTooFar) {
  Arrangement src = CroppedSourceWithoutFaces(FromSimilarity({1, 0, 0, 0}));
  src.wall_points.push_back({1e6, 1e6});
  const HypothesisSet set = Hypothesize(src, PlanWithoutFaces(), DefaultOptions().hypothesizer());
  EXPECT_TRUE(set.hypotheses.empty());
  Arrangement dst = PlanWithoutFaces();
  dst.wall_points.push_back({-1e6, 5});
  EXPECT_TRUE(Hypothesize(CroppedSourceWithoutFaces(FromSimilarity({1, 0, 0, 0})), dst,
                          DefaultOptions().hypothesizer())
                  .hypotheses.empty());
}

// The walls' correlation places a crop with no faces and with profiles off, and its
// hypotheses follow the profiles' ids.
TEST(Hypothesize, WallCorrelationPlacesACropWhoseRoomsGiveNothing) {
  const Transform truth = FromSimilarity({1.3, 30, 40, -250});
  proto::HypothesizerOptions options = DefaultOptions().hypothesizer();
  options.set_wall_profile_hypotheses(5);
  options.set_wall_correlation_hypotheses(32);
  const HypothesisSet profiles_only =
      Hypothesize(CroppedSourceWithoutFaces(truth), PlanWithoutFaces(), WallProfilesOnly());
  const HypothesisSet set =
      Hypothesize(CroppedSourceWithoutFaces(truth), PlanWithoutFaces(), options);
  ASSERT_GT(set.hypotheses.size(), std::min<size_t>(5, profiles_only.hypotheses.size()));
  double best = 1e300;
  for (const Hypothesis& h : set.hypotheses) {
    EXPECT_EQ(h.src_face, -1);
    if (h.id < 5) continue;  // a profile's
    EXPECT_LT(h.id, 5 + options.wall_correlation_hypotheses());
    best = std::min(best, CornerError(h.transform, truth));
  }
  // Within the refinement's first gate (33 px): two cells of 12 px and half a 5 % scale step.
  EXPECT_LT(best, 33) << "no correlation hypothesis near the truth";
  options.set_wall_correlation_hypotheses(0);
  EXPECT_EQ(
      Hypothesize(CroppedSourceWithoutFaces(truth), PlanWithoutFaces(), options).hypotheses.size(),
      std::min<size_t>(5, profiles_only.hypotheses.size()));
}

// The same hostile maps with the correlation on: no grid is built for walls a million pixels
// apart or not finite (its size grows with their spread), so no correlation hypothesis.
TEST(Hypothesize, WallCorrelationSkipsWallsSpreadTooFarOrNotFinite) {
  proto::HypothesizerOptions options = WallProfilesOnly();
  options.set_wall_profile_hypotheses(0);
  options.set_wall_correlation_hypotheses(32);
  const Transform identity = FromSimilarity({1, 0, 0, 0});
  ASSERT_FALSE(Hypothesize(CroppedSourceWithoutFaces(identity), PlanWithoutFaces(), options)
                   .hypotheses.empty());
  Arrangement far_src = CroppedSourceWithoutFaces(identity);
  far_src.wall_points.push_back({1e6, 1e6});
  EXPECT_TRUE(Hypothesize(far_src, PlanWithoutFaces(), options).hypotheses.empty());
  Arrangement far_dst = PlanWithoutFaces();
  far_dst.wall_points.push_back({-1e6, 5});
  EXPECT_TRUE(
      Hypothesize(CroppedSourceWithoutFaces(identity), far_dst, options).hypotheses.empty());
  Arrangement nan_dst = PlanWithoutFaces();
  nan_dst.wall_points.push_back({std::nan(""), 5});
  EXPECT_TRUE(
      Hypothesize(CroppedSourceWithoutFaces(identity), nan_dst, options).hypotheses.empty());
  Arrangement nan_src = CroppedSourceWithoutFaces(identity);
  nan_src.free_points.push_back({5, std::nan("")});
  EXPECT_TRUE(Hypothesize(nan_src, PlanWithoutFaces(), options).hypotheses.empty());
}

}  // namespace
}  // namespace mapalign
