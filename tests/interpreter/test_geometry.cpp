#include <gtest/gtest.h>

#include <cmath>

#include "geometry.h"

namespace mapalign::internal {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Point> RotatedRectangle(double cx, double cy, double w, double h, double deg) {
  const double a = deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  std::vector<Point> out;
  for (auto [u, v] :
       {std::pair{-w / 2, -h / 2}, {w / 2, -h / 2}, {w / 2, h / 2}, {-w / 2, h / 2}}) {
    out.push_back({cx + c * u - s * v, cy + s * u + c * v});
  }
  return out;
}

TEST(GeometryTest, OmbbOfRotatedRectangleIsTheRectangle) {
  std::vector<Point> points = RotatedRectangle(50, 40, 30, 10, 25);
  // Interior points and points on edges must not change the box.
  points.push_back({50, 40});
  points.push_back({(points[0].x + points[1].x) / 2, (points[0].y + points[1].y) / 2});
  const std::array<Point, 4> box = OrientedMinimumBoundingBox(points);
  EXPECT_NEAR(SignedArea(Polygon(box.begin(), box.end())), 300.0, 1e-6);
  for (const Point& corner : RotatedRectangle(50, 40, 30, 10, 25)) {
    double nearest = 1e9;
    for (const Point& b : box)
      nearest = std::min(nearest, std::hypot(b.x - corner.x, b.y - corner.y));
    EXPECT_LT(nearest, 1e-6);
  }
}

TEST(GeometryTest, OmbbOfTriangleHasMinimumArea) {
  // A right triangle: the minimum box has a side on a leg, area = product of the legs.
  const std::array<Point, 4> box = OrientedMinimumBoundingBox({{0, 0}, {4, 0}, {0, 3}});
  EXPECT_NEAR(std::abs(SignedArea(Polygon(box.begin(), box.end()))), 12.0, 1e-9);
}

TEST(GeometryTest, ConvexHullDropsInteriorAndCollinearPoints) {
  const Polygon hull = ConvexHull({{0, 0}, {2, 0}, {4, 0}, {4, 4}, {0, 4}, {1, 1}, {2, 2}});
  EXPECT_EQ(hull.size(), 4u);
  EXPECT_NEAR(SignedArea(hull), 16.0, 1e-12);
}

TEST(GeometryTest, LineClippedToBox) {
  Segment s;
  ASSERT_TRUE(ClipLineToBox(0.0, 5.0, 0, 0, 10, 10, &s));  // horizontal line y = 5
  EXPECT_NEAR(std::abs(s.a.y - 5), 0, 1e-9);
  EXPECT_NEAR(std::abs(s.b.y - 5), 0, 1e-9);
  EXPECT_NEAR(std::abs(s.b.x - s.a.x), 10, 1e-9);
  EXPECT_FALSE(ClipLineToBox(0.0, 50.0, 0, 0, 10, 10, &s));
}

}  // namespace
}  // namespace mapalign::internal
