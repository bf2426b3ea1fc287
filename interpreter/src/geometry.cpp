#include "geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mapalign::internal {
namespace {

double Cross(const Point& o, const Point& a, const Point& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

}  // namespace

Polygon ConvexHull(std::vector<Point> pts) {
  std::sort(pts.begin(), pts.end(),
            [](const Point& a, const Point& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  pts.erase(std::unique(pts.begin(), pts.end(),
                        [](const Point& a, const Point& b) { return a.x == b.x && a.y == b.y; }),
            pts.end());
  if (pts.size() < 3) return pts;
  Polygon hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {  // lower chain
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {  // upper chain
    while (k >= t && Cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);
  return hull;
}

std::array<Point, 4> OrientedMinimumBoundingBox(const std::vector<Point>& points) {
  std::array<Point, 4> box{};
  const Polygon hull = ConvexHull(points);
  if (hull.empty()) return box;
  if (hull.size() < 3) {
    // Degenerate: a segment or a point; a zero-width box along it.
    box = {hull.front(), hull.back(), hull.back(), hull.front()};
    return box;
  }
  // One box per hull edge (the minimum box has a side on a hull edge). Faces have few
  // vertices, so projecting the whole hull per edge is cheaper than keeping calipers in step.
  const size_t n = hull.size();
  double best_area = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i) {
    const Point& a = hull[i];
    const Point& b = hull[(i + 1) % n];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (!(len > 0)) continue;
    const double ux = (b.x - a.x) / len, uy = (b.y - a.y) / len;  // along the edge
    const double vx = -uy, vy = ux;  // inward normal of a positive-area hull
    double lo = 0, hi = 0, h = 0;
    for (const Point& p : hull) {
      const double along = (p.x - a.x) * ux + (p.y - a.y) * uy;
      const double across = (p.x - a.x) * vx + (p.y - a.y) * vy;
      lo = std::min(lo, along), hi = std::max(hi, along), h = std::max(h, across);
    }
    const double area = (hi - lo) * h;
    // The tolerance keeps the first of boxes equal up to rounding (determinism).
    if (!std::isfinite(best_area) || area < best_area - 1e-9 * std::max(1.0, best_area)) {
      best_area = area;
      box = {Point{a.x + lo * ux, a.y + lo * uy}, Point{a.x + hi * ux, a.y + hi * uy},
             Point{a.x + hi * ux + h * vx, a.y + hi * uy + h * vy},
             Point{a.x + lo * ux + h * vx, a.y + lo * uy + h * vy}};
    }
  }
  // The hull is CCW in x-right/y-up terms (positive shoelace); so is the box. Canonical start.
  size_t start = 0;
  for (size_t i = 1; i < 4; ++i) {
    if (box[i].y < box[start].y || (box[i].y == box[start].y && box[i].x < box[start].x)) start = i;
  }
  std::rotate(box.begin(), box.begin() + start, box.end());
  return box;
}

bool ClipLineToBox(double angle_deg, double offset, double x0, double y0, double x1, double y1,
                   Segment* out) {
  const double a = angle_deg * M_PI / 180.0;
  const double dx = std::cos(a), dy = std::sin(a);
  const double px = -dy * offset, py = dx * offset;  // foot of the normal from the origin
  double t0 = -std::numeric_limits<double>::infinity(), t1 = -t0;
  auto clip = [&](double p, double d, double lo, double hi) {
    if (std::abs(d) < 1e-12) return p >= lo && p <= hi;
    double ta = (lo - p) / d, tb = (hi - p) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    return t0 < t1;
  };
  if (!clip(px, dx, x0, x1) || !clip(py, dy, y0, y1)) return false;
  *out = {{px + t0 * dx, py + t0 * dy}, {px + t1 * dx, py + t1 * dy}};
  return true;
}

}  // namespace mapalign::internal
