#include "refinement.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "mapalign/hypothesizer.h"

namespace mapalign::internal {
namespace {

// Nearest-neighbour lookups among destination wall points within a fixed radius: a uniform
// grid with cells as large as the radius, so a query looks at 3x3 cells.
class PointGrid {
 public:
  PointGrid(const std::vector<Point>& points, double cell) : points_(points), cell_(cell) {
    for (uint32_t i = 0; i < points.size(); ++i) cells_[Key(Cell(points[i].x), Cell(points[i].y))].push_back(i);
  }

  // Index of the nearest point within `radius` (<= cell size), or -1.
  int Nearest(Point p, double radius, double* distance2) const {
    const int64_t cx = Cell(p.x), cy = Cell(p.y);
    int best = -1;
    double best_d2 = radius * radius;
    for (int64_t dy = -1; dy <= 1; ++dy) {
      for (int64_t dx = -1; dx <= 1; ++dx) {
        const auto it = cells_.find(Key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (uint32_t i : it->second) {
          const double ex = points_[i].x - p.x, ey = points_[i].y - p.y;
          const double d2 = ex * ex + ey * ey;
          // Ties go to the lower index so the result does not depend on the grid's layout.
          if (d2 < best_d2 || (d2 == best_d2 && best >= 0 && static_cast<int>(i) < best)) {
            best_d2 = d2;
            best = static_cast<int>(i);
          }
        }
      }
    }
    *distance2 = best_d2;
    return best;
  }

 private:
  int64_t Cell(double v) const { return static_cast<int64_t>(std::floor(v / cell_)); }
  static int64_t Key(int64_t x, int64_t y) { return (x << 32) ^ (y & 0xffffffff); }

  const std::vector<Point>& points_;
  double cell_;
  std::unordered_map<int64_t, std::vector<uint32_t>> cells_;
};

struct Match {
  double distance2;
  uint32_t src;
  uint32_t dst;
};

// Trimmed similarity ICP of source wall points onto destination wall points. The gate shrinks
// from `gate_px` to a third of it so that a coarse start is pulled in, then tightened.
Transform RefineByWalls(const std::vector<Point>& src_points, const PointGrid& dst_grid,
                        const std::vector<Point>& dst_points, const Transform& start,
                        const proto::RefinementOptions& options) {
  Transform current = start;
  std::vector<Match> matches;
  std::vector<Point> from, to;
  const uint32_t iterations = options.iterations();
  for (uint32_t it = 0; it < iterations; ++it) {
    const double progress = iterations > 1 ? static_cast<double>(it) / (iterations - 1) : 1.0;
    const double gate = options.gate_px() * (1.0 - progress * 2.0 / 3.0);
    matches.clear();
    for (uint32_t i = 0; i < src_points.size(); ++i) {
      double d2 = 0;
      const int j = dst_grid.Nearest(current.Apply(src_points[i]), gate, &d2);
      if (j >= 0) matches.push_back({d2, i, static_cast<uint32_t>(j)});
    }
    if (matches.size() < 8) break;
    const size_t keep = std::max<size_t>(8, static_cast<size_t>(matches.size() * options.trim_fraction()));
    std::nth_element(matches.begin(), matches.begin() + (keep - 1), matches.end(), [](const Match& a, const Match& b) {
      return a.distance2 < b.distance2 || (a.distance2 == b.distance2 && a.src < b.src);
    });
    matches.resize(keep);
    std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) { return a.src < b.src; });
    from.clear();
    to.clear();
    for (const Match& m : matches) {
      from.push_back(src_points[m.src]);
      to.push_back(dst_points[m.dst]);
    }
    Transform next;
    if (!FitSimilarity(from, to, &next)) break;
    const bool settled = std::abs(next.m[2] - current.m[2]) < 1e-3 && std::abs(next.m[5] - current.m[5]) < 1e-3 &&
                         std::abs(next.m[0] - current.m[0]) < 1e-6 && std::abs(next.m[1] - current.m[1]) < 1e-6;
    current = next;
    if (settled && progress >= 1.0) break;
  }
  return current;
}

// Fraction of source wall points that land within `radius` of a destination wall point, among
// those that land inside the destination image: how well the walls coincide where both maps
// can be compared.
double WallAgreement(const std::vector<Point>& src_points, const PointGrid& dst_grid, const Arrangement& dst,
                     const Transform& t, double radius) {
  uint64_t inside = 0, agreeing = 0;
  for (const Point& p : src_points) {
    const Point q = t.Apply(p);
    if (q.x < 0 || q.y < 0 || q.x >= dst.image_width || q.y >= dst.image_height) continue;
    ++inside;
    double d2 = 0;
    if (dst_grid.Nearest(q, radius, &d2) >= 0) ++agreeing;
  }
  return inside == 0 ? 0.0 : static_cast<double>(agreeing) / static_cast<double>(inside);
}

}  // namespace

Candidate ChooseAmongCandidates(const Arrangement& src, const Arrangement& dst, const ScoringContext& context,
                                const std::vector<Candidate>& ranked, const proto::RefinementOptions& options) {
  if (ranked.empty()) return Candidate{};
  if (src.wall_points.empty() || dst.wall_points.empty()) return ranked.front();
  const PointGrid dst_grid(dst.wall_points, options.gate_px());
  Candidate best = ranked.front();
  double best_quality = -1;
  for (const Candidate& candidate : ranked) {
    Candidate refined = candidate;
    refined.transform = RefineByWalls(src.wall_points, dst_grid, dst.wall_points, candidate.transform, options);
    refined.score = context.MatchScore(refined.transform);
    const double agreement = WallAgreement(src.wall_points, dst_grid, dst, refined.transform, options.gate_px() / 3.0);
    const double quality = refined.score * agreement;
    if (quality > best_quality) {
      best_quality = quality;
      best = refined;
    }
  }
  return best;
}

}  // namespace mapalign::internal
