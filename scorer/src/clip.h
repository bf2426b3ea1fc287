// Internal to the scorer: exact polygon intersection areas without a clipping library.
//
// A simple polygon (convex or not) is split once into convex pieces (ear-clipping
// triangulation, then greedy merging of neighbouring pieces while the union stays convex).
// The area of (any simple polygon S) intersected with (a convex piece C) is the signed area of
// the Sutherland-Hodgman clip of S by C: the degenerate bridge edges the algorithm leaves for
// non-convex S enclose no area. Summing over the pieces gives area(S intersected with P).
#pragma once

#include <vector>

#include "mapalign/core.h"

namespace mapalign::clip {

struct Box {
  double x0, y0, x1, y1;
  bool Overlaps(const Box& o) const { return x0 <= o.x1 && o.x0 <= x1 && y0 <= o.y1 && o.y0 <= y1; }
  bool Contains(Point p) const { return p.x >= x0 && p.x <= x1 && p.y >= y0 && p.y <= y1; }
};

Box BoundingBox(const Polygon& polygon);

struct ConvexPiece {
  Polygon
      polygon;  // counter-clockwise in the shoelace sense (positive area), no collinear vertices
  Box box;
};

// Removes repeated and collinear vertices and orients to positive area. May return fewer than
// 3 vertices for a degenerate polygon.
Polygon Simplify(const Polygon& polygon);

// Convex pieces covering a simple polygon exactly (empty for a degenerate one).
std::vector<ConvexPiece> ConvexDecompose(const Polygon& polygon);

// Signed area of subject intersected with the convex piece (the sign of the subject's
// orientation). `scratch` buffers are reused across calls to avoid allocation.
double ClipArea(const Polygon& subject, const ConvexPiece& piece, Polygon* scratch_a,
                Polygon* scratch_b);

// Area of the intersection of a simple polygon with a decomposed one (absolute value).
double IntersectionArea(const Polygon& subject, const Box& subject_box,
                        const std::vector<ConvexPiece>& pieces, Polygon* scratch_a,
                        Polygon* scratch_b);

}  // namespace mapalign::clip
