// Refinement of candidate transforms on wall points (RefinementContext in scorer.h), a
// deviation from the paper motivated by ../shared/reference/failure-analysis.md.
#include <algorithm>
#include <cmath>

#include "mapalign/scorer.h"

namespace mapalign {
namespace {

// Nearest-neighbour lookups among one map's wall points within a radius: a dense uniform grid
// (compressed rows) holding copies of the points, cell after cell; a query looks at the cells
// within the radius, nearest rings first.
class PointGrid {
 public:
  static constexpr double kMaxCells = 1 << 22;
  static constexpr double kMaxRings = 8;
  PointGrid(const std::vector<Point>& points, double cell) : cell_(cell) {
    double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
    for (const Point& p : points) {
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x),
      y1 = std::max(y1, p.y);
    }
    ox_ = x0, oy_ = y0;
    // Coarser cells find the same nearest point: points spread far apart (a hostile
    // arrangement, a tiny radius) get them instead of a grid allocation that throws.
    const double cells = ((x1 - x0) / cell_ + 1) * ((y1 - y0) / cell_ + 1);
    if (!(cells <= kMaxCells))
      cell_ = std::max(cell_, std::sqrt((x1 - x0 + 1) * (y1 - y0 + 1) / kMaxCells) + 1);
    nx_ = static_cast<int>((x1 - x0) / cell_) + 1;
    ny_ = static_cast<int>((y1 - y0) / cell_) + 1;
    start_.assign(size_t(nx_) * ny_ + 1, 0);
    for (const Point& p : points) ++start_[CellIndex(p) + 1];
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    // The points themselves, cell after cell (ascending index within a cell): a query reads
    // them in a row, not through an index into the arrangement's points.
    by_cell_.resize(points.size());
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (uint32_t i = 0; i < points.size(); ++i) {
      by_cell_[fill[CellIndex(points[i])]++] = {points[i].x, points[i].y, i};
    }
  }

  // Index of the nearest point within `radius`, or -1. Ties go to the lower index so that the
  // result does not depend on the grid's layout.
  int Nearest(Point p, double radius, double* distance2) const {
    int best = -1;
    double best_d2 = radius * radius;
    VisitRings(
        p, radius,
        [&](uint32_t i, double d2) {
          if (d2 < best_d2 || (d2 == best_d2 && best >= 0 && static_cast<int>(i) < best)) {
            best_d2 = d2;
            best = static_cast<int>(i);
          }
          return false;
        },
        [&](double beyond) { return !(best >= 0 && beyond * beyond > best_d2); });
    *distance2 = best_d2;
    return best;
  }

  // Whether a point lies within `radius` (what Nearest finds, without which one).
  bool AnyWithin(Point p, double radius) const {
    const double r2 = radius * radius;
    bool found = false;
    VisitRings(
        p, radius, [&](uint32_t, double d2) { return found = d2 < r2; },
        [](double) { return true; });
    return found;
  }

 private:
  // Visits the points of the cells within `radius` of `p` (squared distance to each), ring of
  // cells by ring outwards, until `visit` says it is done or `further(d)` that nothing beyond d
  // is wanted: every cell of ring k + 1 lies more than k cells away. At most kMaxRings rings,
  // which bounds a query's cost whatever the radius (the refinement's radii fit in 4).
  template <typename Visit, typename Further>
  void VisitRings(Point p, double radius, Visit visit, Further further) const {
    // Far outside the grid (or not finite): no point within the radius, and no int overflow.
    const double rings = std::min(kMaxRings, std::ceil(radius / cell_));
    const double fx = std::floor((p.x - ox_) / cell_), fy = std::floor((p.y - oy_) / cell_);
    if (!(rings >= 0 && fx >= -rings && fx < nx_ + rings && fy >= -rings && fy < ny_ + rings)) {
      return;
    }
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
    const int reach = static_cast<int>(rings);
    auto cell = [&](int x, int y) {
      const size_t c = size_t(y) * nx_ + x;
      for (uint32_t k = start_[c]; k < start_[c + 1]; ++k) {
        const CellPoint& q = by_cell_[k];
        const double ex = q.x - p.x, ey = q.y - p.y;
        if (visit(q.index, ex * ex + ey * ey)) return true;
      }
      return false;
    };
    for (int ring = 0; ring <= reach; ++ring) {
      const int y0 = std::max(0, cy - ring), y1 = std::min(ny_ - 1, cy + ring);
      const int x0 = std::max(0, cx - ring), x1 = std::min(nx_ - 1, cx + ring);
      for (int y = y0; y <= y1; ++y) {
        if (y == cy - ring || y == cy + ring) {
          for (int x = x0; x <= x1; ++x) {
            if (cell(x, y)) return;
          }
        } else {
          if (cx - ring >= 0 && cx - ring < nx_ && cell(cx - ring, y)) return;
          if (ring > 0 && cx + ring >= 0 && cx + ring < nx_ && cell(cx + ring, y)) return;
        }
      }
      if (!further(ring * cell_ * (1 - 1e-9))) return;
    }
  }

  size_t CellIndex(const Point& p) const {
    const int x = std::clamp(static_cast<int>((p.x - ox_) / cell_), 0, nx_ - 1);
    const int y = std::clamp(static_cast<int>((p.y - oy_) / cell_), 0, ny_ - 1);
    return size_t(y) * nx_ + x;
  }

  struct CellPoint {
    double x, y;
    uint32_t index;  // in the points given
  };
  double cell_;
  double ox_ = 0, oy_ = 0;
  int nx_ = 1, ny_ = 1;
  std::vector<uint32_t> start_;
  std::vector<CellPoint> by_cell_;
};

struct Match {
  double distance2;
  uint32_t src;
  uint32_t dst;
};

// Trimmed similarity ICP of source wall points onto destination wall points, in three stages of
// shrinking gate (gate_px, 2/3 of it, final_gate_px) so that a coarse start is pulled in, then
// tightened; a stage ends early once the transform stops moving.
Transform RefineByWalls(const std::vector<Point>& src_points, const PointGrid& dst_grid,
                        const std::vector<Point>& dst_points, const Transform& start,
                        const proto::RefinementOptions& options) {
  Transform current = start;
  std::vector<Match> matches;
  std::vector<double> distances;
  std::vector<Point> from, to;
  const uint32_t per_stage = std::max<uint32_t>(1, options.iterations() / 3);
  for (int stage = 0; stage < 3; ++stage) {
    const double gate = stage < 2 ? options.gate_px() * (3 - stage) / 3.0 : options.final_gate_px();
    // The coarse stages only pull the transform in: every other point is enough there.
    const uint32_t step = stage < 2 ? 2 : 1;
    for (uint32_t it = 0; it < per_stage; ++it) {
      matches.clear();
      for (uint32_t i = 0; i < src_points.size(); i += step) {
        double d2 = 0;
        const int j = dst_grid.Nearest(current.Apply(src_points[i]), gate, &d2);
        if (j >= 0) matches.push_back({d2, i, static_cast<uint32_t>(j)});
      }
      if (matches.size() < 8) return current;
      const size_t keep =
          std::max<size_t>(8, static_cast<size_t>(matches.size() * options.trim_fraction()));
      // The `keep` closest pairs (ties -> lower source index), left in source order: find the
      // cut-off distance on a copy, then filter, instead of sorting the matches themselves.
      distances.clear();
      for (const Match& m : matches) distances.push_back(m.distance2);
      std::nth_element(distances.begin(), distances.begin() + (keep - 1), distances.end());
      const double cut = distances[keep - 1];
      size_t below = 0;
      for (const Match& m : matches) below += m.distance2 < cut ? 1 : 0;
      size_t ties_left = keep - below, kept = 0;
      for (const Match& m : matches) {
        if (m.distance2 < cut || (m.distance2 == cut && ties_left > 0)) {
          if (m.distance2 == cut) --ties_left;
          matches[kept++] = m;
        }
      }
      matches.resize(kept);
      from.clear();
      to.clear();
      for (const Match& m : matches) {
        from.push_back(src_points[m.src]);
        to.push_back(dst_points[m.dst]);
      }
      Transform next;
      if (!FitSimilarity(from, to, &next)) return current;
      const bool settled =
          std::abs(next.m[2] - current.m[2]) < 1e-2 && std::abs(next.m[5] - current.m[5]) < 1e-2 &&
          std::abs(next.m[0] - current.m[0]) < 1e-5 && std::abs(next.m[1] - current.m[1]) < 1e-5;
      current = next;
      if (settled) break;
    }
  }
  return current;
}

// Among source points that land inside the destination image (how many: *inside), the
// fraction within `radius` of a destination wall point: for wall points, how well the walls
// coincide where both maps can be compared; for free points, how much seen open space lies on
// the destination's walls.
double WallAgreement(const std::vector<Point>& src_points, const PointGrid& dst_grid,
                     const Arrangement& dst, const Transform& t, double radius,
                     uint64_t* inside_count = nullptr) {
  uint64_t inside = 0, agreeing = 0;
  for (const Point& p : src_points) {
    const Point q = t.Apply(p);
    if (q.x < 0 || q.y < 0 || q.x >= dst.image_width || q.y >= dst.image_height) continue;
    ++inside;
    if (dst_grid.AnyWithin(q, radius)) ++agreeing;
  }
  if (inside_count != nullptr) *inside_count = inside;
  return inside == 0 ? 0.0 : static_cast<double>(agreeing) / static_cast<double>(inside);
}

// The source's explored rooms: its open faces, with bounding boxes for a quick reject.
class ExploredRegion {
 public:
  explicit ExploredRegion(const Arrangement& a) : faces_(a.faces) {
    for (const Face& f : faces_) {
      Box b{1e300, 1e300, -1e300, -1e300};
      for (const Point& p : f.polygon) {
        b.x0 = std::min(b.x0, p.x), b.y0 = std::min(b.y0, p.y);
        b.x1 = std::max(b.x1, p.x), b.y1 = std::max(b.y1, p.y);
      }
      boxes_.push_back(b);
      all_.x0 = std::min(all_.x0, b.x0), all_.y0 = std::min(all_.y0, b.y0);
      all_.x1 = std::max(all_.x1, b.x1), all_.y1 = std::max(all_.y1, b.y1);
    }
  }
  bool Contains(Point p) const {
    // Most of a large destination lies beyond a partial map's rooms: one test for all of them.
    if (p.x < all_.x0 || p.y < all_.y0 || p.x > all_.x1 || p.y > all_.y1) return false;
    for (size_t i = 0; i < faces_.size(); ++i) {
      const Box& b = boxes_[i];
      if (p.x < b.x0 || p.y < b.y0 || p.x > b.x1 || p.y > b.y1) continue;
      if (mapalign::Contains(faces_[i], p)) return true;
    }
    return false;
  }

 private:
  struct Box {
    double x0, y0, x1, y1;
  };
  const std::vector<Face>& faces_;
  std::vector<Box> boxes_;
  Box all_{1e300, 1e300, -1e300, -1e300};  // the boxes' box
};

// The reverse view: among destination wall points that land inside a room the source explored,
// the fraction near a source wall. A destination wall crossing an explored room contradicts
// the transform; this is what a shrunk or grown source, which the region score does not
// penalize, cannot hide.
double ReverseWallAgreement(const std::vector<Point>& dst_points, const PointGrid& src_grid,
                            const ExploredRegion& src_rooms, const Transform& t, double radius) {
  Transform inverse;
  if (!Invert(t, &inverse)) return 0.0;
  uint64_t tested = 0, agreeing = 0;
  for (const Point& q : dst_points) {
    const Point p = inverse.Apply(q);
    if (src_grid.AnyWithin(p, radius)) {
      ++tested, ++agreeing;
    } else if (src_rooms.Contains(p)) {
      ++tested;
    }
  }
  return tested == 0 ? 0.0 : static_cast<double>(agreeing) / static_cast<double>(tested);
}

// A radius in destination pixels as the source's: points are in pixels of their own map, and
// the radius follows the scale of `t` back.
double InSourcePixels(double radius, const Transform& t) {
  return radius / std::max(ToSimilarity(t).scale, 1e-9);
}

// The square of the distance from `p` to the segment `s`.
double Distance2ToSegment(Point p, const Segment& s) {
  const double dx = s.b.x - s.a.x, dy = s.b.y - s.a.y, len2 = dx * dx + dy * dy;
  const double u =
      len2 > 0 ? std::clamp(((p.x - s.a.x) * dx + (p.y - s.a.y) * dy) / len2, 0.0, 1.0) : 0.0;
  const double ex = s.a.x + u * dx - p.x, ey = s.a.y + u * dy - p.y;
  return ex * ex + ey * ey;
}

// Which of an arrangement's walls pass within a radius of a point, for points in a box. The
// walls are bucketed in square cells twice the radius wide: a wall sampled every half cell is in
// the cells around each sample, which hold every point within the radius of it (at most 3/4 of
// a cell from a sample), so that a point tests only the walls of its own cell.
class WallCells {
 public:
  // No more than 2^18 cells (a 5000 px map's at a 5 px radius), whatever the box.
  WallCells(const std::vector<Segment>& walls, double radius, double x0, double y0, double x1,
            double y1)
      : walls_(walls),
        radius2_(radius * radius),
        cell_(std::max(2 * radius, std::sqrt((x1 - x0 + 1) * (y1 - y0 + 1) / (1 << 18)))),
        x0_(x0),
        y0_(y0),
        nx_(static_cast<int>((x1 - x0) / cell_) + 1),
        ny_(static_cast<int>((y1 - y0) / cell_) + 1),
        cells_(size_t(nx_) * ny_) {
    for (uint32_t k = 0; k < walls.size(); ++k) Add(k);
  }

  bool Near(Point p) const {
    const int cx = std::clamp(static_cast<int>((p.x - x0_) / cell_), 0, nx_ - 1);
    const int cy = std::clamp(static_cast<int>((p.y - y0_) / cell_), 0, ny_ - 1);
    for (uint32_t k : cells_[size_t(cy) * nx_ + cx]) {
      if (Distance2ToSegment(p, walls_[k]) <= radius2_) return true;
    }
    return false;
  }

 private:
  void Add(uint32_t k) {
    const Segment& w = walls_[k];
    const double length = std::hypot(w.b.x - w.a.x, w.b.y - w.a.y);
    if (!(length < 1e7)) return;  // not a wall of any map we read (and no int overflow)
    const int steps = static_cast<int>(length / (0.5 * cell_)) + 1;
    for (int i = 0; i <= steps; ++i) {
      const double u = static_cast<double>(i) / steps;
      // Clamped short of int overflow; a sample beyond the box fills no cell.
      const double fx = std::floor((w.a.x + u * (w.b.x - w.a.x) - x0_) / cell_);
      const double fy = std::floor((w.a.y + u * (w.b.y - w.a.y) - y0_) / cell_);
      const int cx = static_cast<int>(std::clamp(fx, -2.0, nx_ + 1.0));
      const int cy = static_cast<int>(std::clamp(fy, -2.0, ny_ + 1.0));
      for (int y = std::max(0, cy - 1); y <= std::min(ny_ - 1, cy + 1); ++y) {
        for (int x = std::max(0, cx - 1); x <= std::min(nx_ - 1, cx + 1); ++x) {
          std::vector<uint32_t>& in = cells_[size_t(y) * nx_ + x];
          if (in.empty() || in.back() != k) in.push_back(k);
        }
      }
    }
  }

  const std::vector<Segment>& walls_;
  const double radius2_, cell_, x0_, y0_;
  const int nx_, ny_;
  std::vector<std::vector<uint32_t>> cells_;
};

// The fraction of `a`'s wall points within `radius` of one of its kept walls.
double FractionOnWalls(const Arrangement& a, double radius) {
  if (a.wall_points.empty() || a.walls.empty() || !(radius > 0)) return 0;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Point& p : a.wall_points) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  const WallCells near(a.walls, radius, x0, y0, x1, y1);
  uint64_t on = 0;
  for (const Point& p : a.wall_points) on += near.Near(p) ? 1 : 0;
  return static_cast<double>(on) / static_cast<double>(a.wall_points.size());
}

// Cells of the size of the radii that are asked most (agreement, the last ICP stage), but no
// smaller than a quarter of the widest gate: its queries then look at no more than 9 x 9 cells.
double GridCell(const proto::RefinementOptions& o) {
  const double common = std::max(o.agreement_px(), o.final_gate_px());
  return std::max(std::min(common, o.gate_px()), std::max(o.gate_px(), common) / 4);
}

// ScreenWalls' sample of each map's walls: its agreements are within about 1.5 % of the full
// measure's (binomial), well under what tells hundreds of placements apart.
constexpr size_t kScreenPoints = 1024;

// Every k-th point, k the least that leaves at most `n`, in the points' order.
std::vector<Point> EvenSample(const std::vector<Point>& points, size_t n) {
  const size_t stride = std::max<size_t>(1, (points.size() + n - 1) / n);
  std::vector<Point> out;
  out.reserve(points.size() / stride + 1);
  for (size_t i = 0; i < points.size(); i += stride) out.push_back(points[i]);
  return out;
}

}  // namespace

struct RefinementContext::Impl {
  Impl(const Arrangement& src, const Arrangement& dst, const proto::RefinementOptions& o)
      : src(src),
        dst(dst),
        options(o),
        dst_grid(dst.wall_points, GridCell(o)),
        src_grid(src.wall_points, GridCell(o)),
        src_rooms(src),
        src_sample(EvenSample(src.wall_points, kScreenPoints)),
        dst_sample(EvenSample(dst.wall_points, kScreenPoints)) {}
  const Arrangement& src;
  const Arrangement& dst;
  const proto::RefinementOptions options;
  const PointGrid dst_grid, src_grid;
  const ExploredRegion src_rooms;
  const std::vector<Point> src_sample, dst_sample;  // for ScreenWalls

  // WallFit of `src_points` (source walls) and `dst_points` (destination walls) under `t`.
  WallFit Measure(const std::vector<Point>& src_points, const std::vector<Point>& dst_points,
                  const Transform& t) const {
    WallFit fit;
    if (src_points.empty() || dst_points.empty()) return fit;
    const double radius = options.agreement_px();
    uint64_t inside = 0;
    fit.forward = WallAgreement(src_points, dst_grid, dst, t, radius, &inside);
    fit.inside = static_cast<double>(inside) / static_cast<double>(src_points.size());
    fit.reverse =
        ReverseWallAgreement(dst_points, src_grid, src_rooms, t, InSourcePixels(radius, t));
    return fit;
  }
};

RefinementContext::RefinementContext(const Arrangement& src, const Arrangement& dst,
                                     const proto::RefinementOptions& options)
    : impl_(new Impl(src, dst, options)) {}

RefinementContext::~RefinementContext() { delete impl_; }

RefinedCandidate RefinementContext::Refine(const ScoringContext& scoring, uint32_t hypothesis_id,
                                           const Transform& start, double start_score) const {
  const Impl& c = *impl_;
  RefinedCandidate out;
  out.hypothesis_id = hypothesis_id;
  out.transform = start;
  out.score = start_score;
  if (c.src.wall_points.empty() || c.dst.wall_points.empty()) return out;
  out.transform = RefineByWalls(c.src.wall_points, c.dst_grid, c.dst.wall_points, start, c.options);
  out.score = scoring.MatchScore(out.transform);
  // The better of the two scores: refinement on walls may trade region overlap for wall fit.
  out.quality = Quality(std::max(start_score, out.score), MeasureWalls(out.transform));
  out.conflict = OpenSpaceOnWalls(out.transform);
  return out;
}

double RefinementContext::Quality(double score, const WallFit& fit) const {
  return std::pow(score, impl_->options.score_exponent()) *
         fit.Agreement(impl_->options.reverse_check());
}

RefinementContext::WallFit RefinementContext::MeasureWalls(const Transform& t) const {
  return impl_->Measure(impl_->src.wall_points, impl_->dst.wall_points, t);
}

RefinementContext::WallFit RefinementContext::ScreenWalls(const Transform& t) const {
  return impl_->Measure(impl_->src_sample, impl_->dst_sample, t);
}

std::vector<Point> RefinementContext::AgreeingWallPoints(const Transform& t) const {
  const Impl& c = *impl_;
  std::vector<Point> out;
  if (c.dst.wall_points.empty()) return out;
  for (const Point& p : c.src.wall_points) {
    if (c.dst_grid.AnyWithin(t.Apply(p), c.options.agreement_px())) out.push_back(p);
  }
  return out;
}

Transform RefinementContext::Compromise(const Transform& t) const {
  const Impl& c = *impl_;
  const int per_axis = static_cast<int>(c.options.bend_parts());
  if (per_axis < 1 || c.dst.wall_points.empty()) return t;
  // A part's fit must rest on walls: this many points, this fraction of them on walls after it.
  constexpr size_t kMinPartPoints = 40;
  constexpr double kMinPartOnWalls = 0.3;

  // The source's walls that land inside the destination, and their principal axes.
  std::vector<Point> inside;
  for (const Point& p : c.src.wall_points) {
    const Point q = t.Apply(p);
    if (q.x >= 0 && q.y >= 0 && q.x < c.dst.image_width && q.y < c.dst.image_height) {
      inside.push_back(p);
    }
  }
  if (inside.size() < kMinPartPoints) return t;
  double mx = 0, my = 0;
  for (const Point& p : inside) mx += p.x, my += p.y;
  mx /= static_cast<double>(inside.size()), my /= static_cast<double>(inside.size());
  double cxx = 0, cxy = 0, cyy = 0;
  for (const Point& p : inside) {
    cxx += (p.x - mx) * (p.x - mx), cxy += (p.x - mx) * (p.y - my), cyy += (p.y - my) * (p.y - my);
  }
  const double axis = 0.5 * std::atan2(2 * cxy, cxx - cyy);
  const double ux = std::cos(axis), uy = std::sin(axis);

  // Parts of equal counts: cut at the quantiles of both coordinates.
  std::vector<double> along(inside.size()), across(inside.size());
  for (size_t i = 0; i < inside.size(); ++i) {
    along[i] = (inside[i].x - mx) * ux + (inside[i].y - my) * uy;
    across[i] = -(inside[i].x - mx) * uy + (inside[i].y - my) * ux;
  }
  auto cuts = [per_axis](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    std::vector<double> out;
    for (int k = 1; k < per_axis; ++k) out.push_back(v[v.size() * k / per_axis]);
    return out;
  };
  auto slot = [](const std::vector<double>& cut, double v) {
    return static_cast<int>(std::upper_bound(cut.begin(), cut.end(), v) - cut.begin());
  };
  const std::vector<double> along_cuts = cuts(along), across_cuts = cuts(across);
  std::vector<std::vector<Point>> parts(size_t(per_axis) * per_axis);
  for (size_t i = 0; i < inside.size(); ++i) {
    parts[slot(along_cuts, along[i]) * per_axis + slot(across_cuts, across[i])].push_back(
        inside[i]);
  }

  // Each part where its own fit puts it, the part's points taken evenly over all of it and as
  // many as its fit brings onto walls (a part counts by its evidence). A part's fit starts
  // within the agreement radius: a bent part's walls lie that near the destination's, and a
  // wider gate lets a part of few walls slide along them.
  proto::RefinementOptions part_options = c.options;
  part_options.set_gate_px(c.options.agreement_px());
  std::vector<Point> from, to;
  for (const std::vector<Point>& part : parts) {
    if (part.size() < kMinPartPoints) continue;
    const Transform fit = RefineByWalls(part, c.dst_grid, c.dst.wall_points, t, part_options);
    size_t on_walls = 0;
    for (const Point& p : part) {
      if (c.dst_grid.AnyWithin(fit.Apply(p), c.options.final_gate_px())) ++on_walls;
    }
    if (on_walls < kMinPartOnWalls * static_cast<double>(part.size())) continue;
    for (size_t k = 0; k < on_walls; ++k) {
      const Point& p = part[part.size() * k / on_walls];
      from.push_back(p);
      to.push_back(fit.Apply(p));
    }
  }
  Transform compromise;
  if (!FitSimilarity(from, to, &compromise)) return t;
  const bool reverse = c.options.reverse_check();
  if (MeasureWalls(compromise).Agreement(reverse) <
      c.options.bend_keep() * MeasureWalls(t).Agreement(reverse)) {
    return t;
  }
  return compromise;
}

double RefinementContext::OpenSpaceOnWalls(const Transform& t) const {
  const Impl& c = *impl_;
  const double radius = c.options.free_conflict_px();
  if (!(radius > 0)) return 0;
  return WallAgreement(c.src.free_points, c.dst_grid, c.dst, t, radius);
}

double RefinementContext::DestinationStructure() const {
  return FractionOnWalls(impl_->dst, impl_->options.structure_px());
}

double RefinementContext::DestinationOpenSpaceOnWalls(const Transform& t) const {
  const Impl& c = *impl_;
  const double radius = c.options.free_conflict_px();
  if (!(radius > 0)) return 0;
  return ReverseWallAgreement(c.dst.free_points, c.src_grid, c.src_rooms, t,
                              InSourcePixels(radius, t));
}

}  // namespace mapalign
