// Internal: the planar subdivision of a set of segments, behind plain types. The only file that
// includes CGAL is arrangement.cpp (it is slow to compile).
#pragma once

#include <functional>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::internal {

struct SubdivisionEdge {
  Segment segment;
  int left = -1;   // index of the face on one side, -1 = the unbounded face
  int right = -1;  // index of the face on the other side
};

struct Subdivision {
  // Bounded faces: outer boundaries with positive shoelace area, no collinear vertices.
  std::vector<Polygon> faces;
  // Per face, the outlines of the islands inside it (walls connected to nothing outside
  // them), counter-clockwise like the faces: the face is its polygon minus these.
  std::vector<std::vector<Polygon>> holes;
  // Edges left after pruning and after removing dangling edges.
  std::vector<SubdivisionEdge> edges;
};

// Builds the arrangement of `segments` (exact predicates and constructions). Then every edge
// that does not border the unbounded face is offered to `prune`; the edges it returns true for
// are removed (merging the two faces), and so are dangling edges (the same face on both sides)
// and vertices left isolated. Deterministic for a given input order.
Subdivision BuildSubdivision(const std::vector<Segment>& segments,
                             const std::function<bool(const Segment&)>& prune);

}  // namespace mapalign::internal
