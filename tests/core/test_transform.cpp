#include <gtest/gtest.h>

#include <cmath>

#include "mapalign/core.h"

namespace mapalign {
namespace {

void ExpectNear(const Transform& a, const Transform& b, double tol) {
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(a.m[k], b.m[k], tol) << "entry " << k;
}

TEST(Transform, ApplyUsesRowMajorTwoByThree) {
  const Transform t{{2, 0, 10, 0, 3, -5}};
  const Point p = t.Apply({1, 2});
  EXPECT_DOUBLE_EQ(p.x, 12);
  EXPECT_DOUBLE_EQ(p.y, 1);
}

TEST(Transform, ComposeAppliesInnerFirst) {
  const Transform shift{{1, 0, 5, 0, 1, 0}};
  const Transform twice{{2, 0, 0, 0, 2, 0}};
  // outer(inner(p)): (1, 1) -> scaled (2, 2) -> shifted (7, 2).
  const Point p = Compose(shift, twice).Apply({1, 1});
  EXPECT_DOUBLE_EQ(p.x, 7);
  EXPECT_DOUBLE_EQ(p.y, 2);
  const Point q = Compose(twice, shift).Apply({1, 1});
  EXPECT_DOUBLE_EQ(q.x, 12);
  EXPECT_DOUBLE_EQ(q.y, 2);
}

TEST(Transform, InverseComposesToIdentity) {
  const Transform t{{0.9, -0.4, 120.5, 0.35, 1.1, -33.25}};
  Transform inv;
  ASSERT_TRUE(Invert(t, &inv));
  ExpectNear(Compose(t, inv), Transform{}, 1e-12);
  ExpectNear(Compose(inv, t), Transform{}, 1e-12);
}

TEST(Transform, SingularTransformHasNoInverse) {
  Transform inv;
  EXPECT_FALSE(Invert(Transform{{1, 2, 3, 2, 4, 6}}, &inv));
  EXPECT_FALSE(Invert(Transform{{0, 0, 1, 0, 0, 1}}, &inv));
}

TEST(Similarity, RoundTripsThroughTransform) {
  for (const Similarity s : {Similarity{1, 0, 0, 0}, Similarity{0.5, 30, 10, -20},
                             Similarity{2, -135, -300, 400}, Similarity{1.3, 179, 1, 2}}) {
    const Similarity back = ToSimilarity(FromSimilarity(s));
    EXPECT_NEAR(back.scale, s.scale, 1e-12);
    EXPECT_NEAR(back.rotation_deg, s.rotation_deg, 1e-9);
    EXPECT_NEAR(back.tx, s.tx, 1e-12);
    EXPECT_NEAR(back.ty, s.ty, 1e-12);
  }
}

TEST(Similarity, PositiveRotationIsClockwiseOnScreen) {
  // With y pointing down, +90 deg takes the x axis (1, 0) to the y axis (0, 1).
  const Point p = FromSimilarity({1, 90, 0, 0}).Apply({1, 0});
  EXPECT_NEAR(p.x, 0, 1e-12);
  EXPECT_NEAR(p.y, 1, 1e-12);
}

TEST(Similarity, InverseOfSimilarityIsSimilarity) {
  const Similarity s{1.6, 25, 40, -7};
  Transform inv;
  ASSERT_TRUE(Invert(FromSimilarity(s), &inv));
  const Similarity si = ToSimilarity(inv);
  EXPECT_NEAR(si.scale, 1 / 1.6, 1e-12);
  EXPECT_NEAR(si.rotation_deg, -25, 1e-9);
  ExpectNear(FromSimilarity(si), inv, 1e-12);
}

// Rotations wrap at 360 degrees, undirected line orientations at 180.
TEST(AngleDistance, WrapsOnTheCircleOfItsPeriod) {
  EXPECT_DOUBLE_EQ(AngleDistanceDeg(350, 10), 20);
  EXPECT_DOUBLE_EQ(AngleDistanceDeg(-170, 170), 20);
  EXPECT_DOUBLE_EQ(AngleDistanceDeg(-90, 90), 180);
  EXPECT_DOUBLE_EQ(AngleDistanceDeg(-90, 90, 180), 0);
  EXPECT_DOUBLE_EQ(AngleDistanceDeg(179, 1, 180), 2);
  EXPECT_DOUBLE_EQ(AngleDistanceDeg(30, 30 + 720), 0);
}

}  // namespace
}  // namespace mapalign
