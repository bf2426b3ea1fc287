#include "clip.h"

#include <algorithm>
#include <cmath>

namespace mapalign::clip {
namespace {

double Cross(Point o, Point a, Point b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

// Collinearity tolerance relative to the edge lengths involved.
bool NearlyCollinear(Point a, Point b, Point c) {
  const double scale =
      (std::abs(b.x - a.x) + std::abs(b.y - a.y)) * (std::abs(c.x - b.x) + std::abs(c.y - b.y));
  return std::abs(Cross(a, b, c)) <= 1e-12 * scale;
}

bool IsConvex(const Polygon& p) {  // p simplified, positive area
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i) {
    if (Cross(p[i], p[(i + 1) % n], p[(i + 2) % n]) < 0) return false;
  }
  return true;
}

// Is q inside or on the triangle (a, b, c), counter-clockwise?
bool InTriangle(Point a, Point b, Point c, Point q) {
  return Cross(a, b, q) >= 0 && Cross(b, c, q) >= 0 && Cross(c, a, q) >= 0;
}

// Ear-clipping triangulation of a simplified positive-area polygon, as vertex index triples.
std::vector<std::array<int, 3>> Triangulate(const Polygon& p) {
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> ring(p.size());
  for (size_t i = 0; i < p.size(); ++i) ring[i] = static_cast<int>(i);
  while (ring.size() > 3) {
    const size_t n = ring.size();
    size_t ear = n;
    double best_cross = -1;  // fallback if no clean ear exists (numerically bad input)
    size_t best = 0;
    for (size_t v = 0; v < n && ear == n; ++v) {
      const int u = ring[(v + n - 1) % n], c = ring[v], w = ring[(v + 1) % n];
      const double cross = Cross(p[u], p[c], p[w]);
      if (cross > best_cross) {
        best_cross = cross;
        best = v;
      }
      if (cross <= 0) continue;
      bool clean = true;
      for (size_t o = 0; o < n && clean; ++o) {
        const int q = ring[o];
        if (q == u || q == c || q == w) continue;
        const Point& pq = p[q];
        if ((pq.x == p[u].x && pq.y == p[u].y) || (pq.x == p[c].x && pq.y == p[c].y) ||
            (pq.x == p[w].x && pq.y == p[w].y)) {
          continue;
        }
        if (InTriangle(p[u], p[c], p[w], pq)) clean = false;
      }
      if (clean) ear = v;
    }
    if (ear == n) ear = best;
    const int u = ring[(ear + n - 1) % n], c = ring[ear], w = ring[(ear + 1) % n];
    if (Cross(p[u], p[c], p[w]) > 0) triangles.push_back({u, c, w});
    ring.erase(ring.begin() + static_cast<long>(ear));
  }
  if (ring.size() == 3 && Cross(p[ring[0]], p[ring[1]], p[ring[2]]) > 0) {
    triangles.push_back({ring[0], ring[1], ring[2]});
  }
  return triangles;
}

// Merges two convex pieces (vertex index rings, counter-clockwise) sharing the directed edge
// a->b in `x` and b->a in `y`, if the union is convex. Returns false otherwise.
bool TryMerge(const Polygon& p, const std::vector<int>& x, const std::vector<int>& y,
              std::vector<int>* out) {
  const size_t nx = x.size(), ny = y.size();
  for (size_t i = 0; i < nx; ++i) {
    const int a = x[i], b = x[(i + 1) % nx];
    for (size_t j = 0; j < ny; ++j) {
      if (y[j] != b || y[(j + 1) % ny] != a) continue;
      // Union ring: x from b around to a, then y from a (exclusive) around to b (exclusive).
      std::vector<int> ring;
      for (size_t k = 0; k < nx; ++k) ring.push_back(x[(i + 1 + k) % nx]);
      for (size_t k = 2; k < ny; ++k) ring.push_back(y[(j + k) % ny]);
      const size_t n = ring.size();
      for (size_t k = 0; k < n; ++k) {
        if (Cross(p[ring[k]], p[ring[(k + 1) % n]], p[ring[(k + 2) % n]]) < 0) return false;
      }
      *out = std::move(ring);
      return true;
    }
  }
  return false;
}

}  // namespace

Box BoundingBox(const Polygon& polygon) {
  Box b{HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const Point& q : polygon) {
    b.x0 = std::min(b.x0, q.x);
    b.y0 = std::min(b.y0, q.y);
    b.x1 = std::max(b.x1, q.x);
    b.y1 = std::max(b.y1, q.y);
  }
  return b;
}

Polygon Simplify(const Polygon& polygon) {
  Polygon p;
  for (const Point& q : polygon) {
    if (p.empty() || q.x != p.back().x || q.y != p.back().y) p.push_back(q);
  }
  while (p.size() > 1 && p.front().x == p.back().x && p.front().y == p.back().y) p.pop_back();
  bool changed = true;
  while (changed && p.size() >= 3) {
    changed = false;
    for (size_t i = 0; i < p.size() && p.size() >= 3; ++i) {
      const size_t n = p.size();
      if (NearlyCollinear(p[(i + n - 1) % n], p[i], p[(i + 1) % n])) {
        p.erase(p.begin() + static_cast<long>(i));
        changed = true;
        --i;
      }
    }
  }
  if (p.size() < 3) return p;
  if (SignedArea(p) < 0) std::reverse(p.begin(), p.end());
  return p;
}

std::vector<ConvexPiece> ConvexDecompose(const Polygon& polygon) {
  std::vector<ConvexPiece> pieces;
  const Polygon p = Simplify(polygon);
  if (p.size() < 3 || !(SignedArea(p) > 0)) return pieces;
  if (IsConvex(p)) {
    pieces.push_back({p, BoundingBox(p)});
    return pieces;
  }
  std::vector<std::vector<int>> rings;
  for (const auto& t : Triangulate(p)) rings.push_back({t[0], t[1], t[2]});
  // Greedy merging (Hertel-Mehlhorn style), in a fixed order for determinism.
  bool merged = true;
  while (merged) {
    merged = false;
    for (size_t a = 0; a < rings.size() && !merged; ++a) {
      for (size_t b = a + 1; b < rings.size() && !merged; ++b) {
        std::vector<int> ring;
        if (TryMerge(p, rings[a], rings[b], &ring)) {
          rings[a] = std::move(ring);
          rings.erase(rings.begin() + static_cast<long>(b));
          merged = true;
        }
      }
    }
  }
  for (const auto& ring : rings) {
    Polygon piece;
    for (int v : ring) piece.push_back(p[v]);
    piece = Simplify(piece);
    if (piece.size() < 3) continue;
    pieces.push_back({piece, BoundingBox(piece)});
  }
  return pieces;
}

double ClipArea(const Polygon& subject, const ConvexPiece& piece, Polygon* a, Polygon* b) {
  *a = subject;
  const Polygon& c = piece.polygon;
  const size_t nc = c.size();
  for (size_t e = 0; e < nc && !a->empty(); ++e) {
    const Point p0 = c[e], p1 = c[(e + 1) % nc];
    b->clear();
    const size_t n = a->size();
    Point prev = (*a)[n - 1];
    double dprev = Cross(p0, p1, prev);
    for (size_t k = 0; k < n; ++k) {
      const Point cur = (*a)[k];
      const double dcur = Cross(p0, p1, cur);
      if (dcur >= 0) {
        if (dprev < 0) {
          const double t = dprev / (dprev - dcur);
          b->push_back({prev.x + t * (cur.x - prev.x), prev.y + t * (cur.y - prev.y)});
        }
        b->push_back(cur);
      } else if (dprev >= 0) {
        if (dprev > 0) {
          const double t = dprev / (dprev - dcur);
          b->push_back({prev.x + t * (cur.x - prev.x), prev.y + t * (cur.y - prev.y)});
        }
      }
      prev = cur;
      dprev = dcur;
    }
    std::swap(*a, *b);
  }
  return a->size() < 3 ? 0.0 : SignedArea(*a);
}

double IntersectionArea(const Polygon& subject, const Box& subject_box,
                        const std::vector<ConvexPiece>& pieces, Polygon* scratch_a,
                        Polygon* scratch_b) {
  double sum = 0;
  for (const ConvexPiece& piece : pieces) {
    if (!piece.box.Overlaps(subject_box)) continue;
    sum += ClipArea(subject, piece, scratch_a, scratch_b);
  }
  return std::abs(sum);
}

}  // namespace mapalign::clip
