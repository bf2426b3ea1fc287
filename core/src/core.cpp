#include "mapalign/core.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <cmath>

namespace mapalign {

Transform Compose(const Transform& o, const Transform& i) {
  const auto& a = o.m;
  const auto& b = i.m;
  return Transform{{a[0] * b[0] + a[1] * b[3], a[0] * b[1] + a[1] * b[4],
                    a[0] * b[2] + a[1] * b[5] + a[2], a[3] * b[0] + a[4] * b[3],
                    a[3] * b[1] + a[4] * b[4], a[3] * b[2] + a[4] * b[5] + a[5]}};
}

Transform BlockScaling(double k) {
  const double c = (k - 1) / 2;
  return {{k, 0, c, 0, k, c}};
}

bool Invert(const Transform& t, Transform* inverse) {
  const auto& m = t.m;
  const double det = m[0] * m[4] - m[1] * m[3];
  if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
  const double a = m[4] / det, b = -m[1] / det, c = -m[3] / det, d = m[0] / det;
  inverse->m = {a, b, -(a * m[2] + b * m[5]), c, d, -(c * m[2] + d * m[5])};
  return true;
}

double AngleDistanceDeg(double a_deg, double b_deg, double period_deg) {
  const double d = std::fmod(std::abs(a_deg - b_deg), period_deg);
  return std::min(d, period_deg - d);
}

Similarity ToSimilarity(const Transform& t) {
  // Least-squares similarity [p -q; q p] nearest to the linear part.
  const auto& m = t.m;
  const double p = 0.5 * (m[0] + m[4]);
  const double q = 0.5 * (m[3] - m[1]);
  Similarity s;
  s.scale = std::hypot(p, q);
  s.rotation_deg = std::atan2(q, p) * 180.0 / M_PI;
  s.tx = m[2];
  s.ty = m[5];
  return s;
}

Transform FromSimilarity(const Similarity& s) {
  const double r = s.rotation_deg * M_PI / 180.0;
  const double c = s.scale * std::cos(r), n = s.scale * std::sin(r);
  return Transform{{c, -n, s.tx, n, c, s.ty}};
}

double SignedArea(const Polygon& poly) {
  double twice = 0;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Point& p = poly[i];
    const Point& q = poly[(i + 1) % n];
    twice += p.x * q.y - q.x * p.y;
  }
  return 0.5 * twice;
}

bool Contains(const Polygon& poly, Point p) {
  const size_t n = poly.size();
  bool inside = false;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const Point& a = poly[i];
    const Point& b = poly[j];
    // On-boundary check: collinear and within the segment's box.
    const double cross = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    if (std::abs(cross) <= 1e-9 * (std::abs(b.x - a.x) + std::abs(b.y - a.y) + 1) &&
        p.x >= std::min(a.x, b.x) - 1e-9 && p.x <= std::max(a.x, b.x) + 1e-9 &&
        p.y >= std::min(a.y, b.y) - 1e-9 && p.y <= std::max(a.y, b.y) + 1e-9) {
      return true;
    }
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) {
      inside = !inside;
    }
  }
  return inside;
}

bool Contains(const Face& face, Point p) {
  if (!Contains(face.polygon, p)) return false;
  for (const Polygon& hole : face.holes) {
    if (Contains(hole, p)) return false;
  }
  return true;
}

Point VertexMean(const Polygon& poly) {
  Point c;
  if (poly.empty()) return c;
  for (const Point& p : poly) {
    c.x += p.x;
    c.y += p.y;
  }
  c.x /= poly.size();
  c.y /= poly.size();
  return c;
}

Polygon TransformPolygon(const Polygon& poly, const Transform& t) {
  Polygon out;
  out.reserve(poly.size());
  for (const Point& p : poly) out.push_back(t.Apply(p));
  return out;
}

bool FitSimilarity(const std::vector<Point>& from, const std::vector<Point>& to, Transform* out) {
  if (from.size() != to.size() || from.size() < 2) return false;
  const double n = static_cast<double>(from.size());
  double fx = 0, fy = 0, tx = 0, ty = 0;
  for (size_t k = 0; k < from.size(); ++k)
    fx += from[k].x, fy += from[k].y, tx += to[k].x, ty += to[k].y;
  fx /= n, fy /= n, tx /= n, ty /= n;
  // The linear part is [p -q; q p] with p + iq = sum conj(df) dt / sum |df|^2 (complex least
  // squares on centred points).
  double sp = 0, sq = 0, norm = 0;
  for (size_t k = 0; k < from.size(); ++k) {
    const double ax = from[k].x - fx, ay = from[k].y - fy;
    const double bx = to[k].x - tx, by = to[k].y - ty;
    sp += ax * bx + ay * by;
    sq += ax * by - ay * bx;
    norm += ax * ax + ay * ay;
  }
  if (!(norm > 0) || !std::isfinite(norm)) return false;
  const double p = sp / norm, q = sq / norm;
  const Transform result{{p, -q, tx - (p * fx - q * fy), q, p, ty - (q * fx + p * fy)}};
  for (double v : result.m) {
    if (!std::isfinite(v)) return false;
  }
  *out = result;
  return true;
}

void ReuseFreedMemory() {
#ifdef __GLIBC__
  // Large blocks come from the heap (not mmap) and the heap is not trimmed back.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace mapalign
