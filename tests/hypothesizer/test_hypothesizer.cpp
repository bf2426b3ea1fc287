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
  const HypothesisSet set = Hypothesize(Source(), Destination(), DefaultOptions().hypothesizer());
  EXPECT_EQ(set.generated, 24u);  // 1 x 6 faces x 4 shifts
  ASSERT_EQ(set.hypotheses.size(), 8u);
  for (size_t n = 0; n < 4; ++n) {
    EXPECT_EQ(set.hypotheses[n].dst_face, 0);
    EXPECT_EQ(set.hypotheses[n + 4].dst_face, 5);
  }
}

TEST(Hypothesize, IdIsPositionInGenerationOrder) {
  const HypothesisSet set = Hypothesize(Source(), Destination(), DefaultOptions().hypothesizer());
  const std::vector<uint32_t> expected = {0, 1, 2, 3, 20, 21, 22, 23};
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
  proto::HypothesizerOptions options = DefaultOptions().hypothesizer();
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
    EXPECT_EQ(h.id / 4, static_cast<uint32_t>(h.src_face) * nd + static_cast<uint32_t>(h.dst_face));
  }
}

TEST(Hypothesize, NoFacesGiveNoHypotheses) {
  const Arrangement empty = MakeArrangement(100, 100, {});
  const HypothesisSet set = Hypothesize(empty, Destination(), DefaultOptions().hypothesizer());
  EXPECT_EQ(set.generated, 0u);
  EXPECT_TRUE(set.hypotheses.empty());
}

}  // namespace
}  // namespace mapalign
