// The only CGAL translation unit: the arrangement of the wall lines and its pruning.
#include "arrangement.h"

#include <CGAL/Arr_segment_traits_2.h>
#include <CGAL/Arrangement_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>

#include <algorithm>
#include <unordered_map>

namespace mapalign::internal {
namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Traits = CGAL::Arr_segment_traits_2<Kernel>;
using Arr = CGAL::Arrangement_2<Traits>;
using KPoint = Kernel::Point_2;

Point ToPoint(const KPoint& p) { return {CGAL::to_double(p.x()), CGAL::to_double(p.y())}; }

Segment ToSegment(const Arr::Halfedge_const_handle& he) {
  return {ToPoint(he->source()->point()), ToPoint(he->target()->point())};
}

bool Dangling(const Arr::Halfedge_const_handle& he) { return he->face() == he->twin()->face(); }

// A boundary cycle of a face without its straight-through vertices, in the cycle's order (an
// outer boundary runs counter-clockwise, an inner one clockwise).
Polygon Boundary(Arr::Ccb_halfedge_const_circulator first) {
  std::vector<KPoint> ring;
  Arr::Ccb_halfedge_const_circulator he = first;
  do {
    ring.push_back(he->target()->point());
  } while (++he != first);
  Polygon polygon;
  const size_t n = ring.size();
  for (size_t i = 0; i < n; ++i) {
    const KPoint& prev = ring[(i + n - 1) % n];
    const KPoint& next = ring[(i + 1) % n];
    if (!CGAL::collinear(prev, ring[i], next)) polygon.push_back(ToPoint(ring[i]));
  }
  return polygon;
}

}  // namespace

Subdivision BuildSubdivision(const std::vector<Segment>& segments,
                             const std::function<bool(const Segment&)>& prune) {
  std::vector<Traits::X_monotone_curve_2> curves;
  curves.reserve(segments.size());
  for (const Segment& s : segments) {
    const KPoint a(s.a.x, s.a.y), b(s.b.x, s.b.y);
    if (a != b) curves.emplace_back(a, b);
  }
  Arr arr;
  CGAL::insert(arr, curves.begin(), curves.end());

  // Pruning decisions are taken on the full arrangement, then applied.
  std::vector<Arr::Halfedge_handle> removed;
  for (Arr::Edge_iterator e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    if (e->face()->is_unbounded() || e->twin()->face()->is_unbounded()) continue;
    if (Dangling(e)) continue;  // removed below anyway
    if (prune(ToSegment(e))) removed.push_back(e);
  }
  for (Arr::Halfedge_handle e : removed) arr.remove_edge(e);

  // Dangling edges (segment tails, walls left inside a merged face) do not bound regions.
  for (;;) {
    std::vector<Arr::Halfedge_handle> dangling;
    for (Arr::Edge_iterator e = arr.edges_begin(); e != arr.edges_end(); ++e) {
      if (Dangling(e)) dangling.push_back(e);
    }
    if (dangling.empty()) break;
    for (Arr::Halfedge_handle e : dangling) arr.remove_edge(e);
  }

  Subdivision out;
  std::unordered_map<const void*, int> index;
  for (Arr::Face_const_iterator f = arr.faces_begin(); f != arr.faces_end(); ++f) {
    if (f->is_unbounded() || f->is_fictitious() || !f->has_outer_ccb()) continue;
    index[&*f] = static_cast<int>(out.faces.size());
    out.faces.push_back(Boundary(f->outer_ccb()));
    std::vector<Polygon> holes;
    for (auto hole = f->inner_ccbs_begin(); hole != f->inner_ccbs_end(); ++hole) {
      Polygon outline = Boundary(*hole);
      std::reverse(outline.begin(), outline.end());
      if (outline.size() >= 3) holes.push_back(std::move(outline));
    }
    out.holes.push_back(std::move(holes));
  }
  auto face_index = [&index](const Arr::Face_const_handle& f) {
    if (f->is_unbounded()) return -1;
    auto it = index.find(&*f);
    return it == index.end() ? -1 : it->second;
  };
  for (Arr::Edge_const_iterator e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    out.edges.push_back({ToSegment(e), face_index(e->face()), face_index(e->twin()->face())});
  }
  return out;
}

}  // namespace mapalign::internal
