#include <gtest/gtest.h>

#include "mapalign/core.h"

namespace mapalign {
namespace {

const Polygon kSquare = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};

TEST(Polygon, SignedAreaOfSquare) { EXPECT_DOUBLE_EQ(SignedArea(kSquare), 100); }

TEST(Polygon, SignedAreaFlipsWithOrientation) {
  const Polygon reversed(kSquare.rbegin(), kSquare.rend());
  EXPECT_DOUBLE_EQ(SignedArea(reversed), -100);
}

TEST(Polygon, SignedAreaOfLShape) {
  // 10 x 10 square minus its 5 x 5 corner.
  const Polygon l = {{0, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}};
  EXPECT_DOUBLE_EQ(SignedArea(l), 75);
}

TEST(Polygon, AreaScalesWithSquareOfScale) {
  const Polygon t = TransformPolygon(kSquare, FromSimilarity({2.5, 33, 7, -9}));
  EXPECT_NEAR(SignedArea(t), 100 * 2.5 * 2.5, 1e-9);
}

TEST(Polygon, ContainsInteriorAndBoundaryNotOutside) {
  EXPECT_TRUE(Contains(kSquare, {5, 5}));
  EXPECT_TRUE(Contains(kSquare, {0, 5}));    // on an edge
  EXPECT_TRUE(Contains(kSquare, {10, 10}));  // a vertex
  EXPECT_FALSE(Contains(kSquare, {10.5, 5}));
  EXPECT_FALSE(Contains(kSquare, {-1, -1}));
}

TEST(Polygon, ContainsRespectsConcavity) {
  const Polygon l = {{0, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}};
  EXPECT_TRUE(Contains(l, {2, 8}));
  EXPECT_FALSE(Contains(l, {8, 8}));  // the missing corner
}

TEST(Polygon, VertexMeanOfSquareIsItsCenter) {
  const Point c = VertexMean(kSquare);
  EXPECT_DOUBLE_EQ(c.x, 5);
  EXPECT_DOUBLE_EQ(c.y, 5);
}

}  // namespace
}  // namespace mapalign
