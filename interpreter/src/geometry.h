// Internal: plain 2D geometry helpers of the interpreter (exposed for tests).
#pragma once

#include <array>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::internal {

// Convex hull (monotone chain), positive shoelace area, no collinear vertices.
Polygon ConvexHull(std::vector<Point> points);

// Oriented minimum bounding box by rotating calipers over the convex hull of `points`: the
// corners with positive shoelace area, starting at the corner of smallest (y, x).
std::array<Point, 4> OrientedMinimumBoundingBox(const std::vector<Point>& points);

// The part of the infinite line {p : n . p = offset} (n = (-sin a, cos a)) inside the box, if any.
bool ClipLineToBox(double angle_deg, double offset, double x0, double y0, double x1, double y1,
                   Segment* out);

}  // namespace mapalign::internal
