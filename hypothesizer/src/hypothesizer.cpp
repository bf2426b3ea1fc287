#include "mapalign/hypothesizer.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>

#include "wall_profiles.h"

namespace mapalign {
namespace {

bool Finite(const Transform& t) {
  for (double v : t.m) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// Centroids of two point lists of equal size (caller checks sizes).
void Centroids(const std::vector<Point>& from, const std::vector<Point>& to, Eigen::Vector2d* cf,
               Eigen::Vector2d* ct) {
  cf->setZero();
  ct->setZero();
  for (size_t n = 0; n < from.size(); ++n) {
    *cf += Eigen::Vector2d(from[n].x, from[n].y);
    *ct += Eigen::Vector2d(to[n].x, to[n].y);
  }
  *cf /= static_cast<double>(from.size());
  *ct /= static_cast<double>(to.size());
}

// The four corners of a w x h image rectangle, in pixel-edge coordinates.
std::array<Point, 4> ImageCorners(int w, int h) {
  return {Point{0, 0}, Point{static_cast<double>(w), 0},
          Point{static_cast<double>(w), static_cast<double>(h)}, Point{0, static_cast<double>(h)}};
}

// Separating-axis test: does the convex quadrilateral `quad` intersect the axis-aligned
// rectangle [0, w] x [0, h]? Touching counts as intersecting.
bool QuadIntersectsRect(const std::array<Point, 4>& quad, double w, double h) {
  double min_x = quad[0].x, max_x = quad[0].x, min_y = quad[0].y, max_y = quad[0].y;
  for (const Point& p : quad) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  if (max_x < 0 || min_x > w || max_y < 0 || min_y > h) return false;
  const std::array<Point, 4> rect = {Point{0, 0}, Point{w, 0}, Point{w, h}, Point{0, h}};
  for (int e = 0; e < 4; ++e) {
    const Point& a = quad[e];
    const Point& b = quad[(e + 1) % 4];
    const double nx = -(b.y - a.y), ny = b.x - a.x;  // an edge normal
    double qmin = std::numeric_limits<double>::infinity(), qmax = -qmin;
    double rmin = qmin, rmax = -qmin;
    for (int v = 0; v < 4; ++v) {
      const double q = nx * quad[v].x + ny * quad[v].y;
      const double r = nx * rect[v].x + ny * rect[v].y;
      qmin = std::min(qmin, q);
      qmax = std::max(qmax, q);
      rmin = std::min(rmin, r);
      rmax = std::max(rmax, r);
    }
    if (qmax < rmin || rmax < qmin) return false;
  }
  return true;
}

// The face's one open side, or -1 when it has none or several (then no side of its box is
// known to run wall to wall with the other side cut: a corner of a crop, a strip through it).
int SoleOpenSide(const Face& f) {
  switch (f.open_sides) {
    case 1:
      return 0;
    case 2:
      return 1;
    case 4:
      return 2;
    case 8:
      return 3;
    default:
      return -1;
  }
}

double Distance(const Point& a, const Point& b) { return std::hypot(b.x - a.x, b.y - a.y); }

// The similarity mapping the segment p0 p1 onto q0 q1 exactly (false when p0 == p1).
bool SegmentSimilarity(const Point& p0, const Point& p1, const Point& q0, const Point& q1,
                       Transform* out) {
  const double ux = p1.x - p0.x, uy = p1.y - p0.y, vx = q1.x - q0.x, vy = q1.y - q0.y;
  const double uu = ux * ux + uy * uy;
  if (!(uu > 0)) return false;
  const double a = (vx * ux + vy * uy) / uu, b = (vy * ux - vx * uy) / uu;  // v / u, complex
  *out = Transform{{a, -b, q0.x - (a * p0.x - b * p0.y), b, a, q0.y - (b * p0.x + a * p0.y)}};
  return Finite(*out);
}

// How far a face's box reaches across its side `side` (to the opposite side).
double Across(const Face& f, uint32_t side) {
  return Distance(f.ombb[(side + 1) % 4], f.ombb[(side + 2) % 4]);
}

void CheckOptions(const proto::HypothesizerOptions& o) {
  if (!(o.max_axis_scale_mismatch() > 0)) {
    throw Error(Error::Kind::kConfig, "hypothesizer.max_axis_scale_mismatch must be > 0, got " +
                                          std::to_string(o.max_axis_scale_mismatch()));
  }
  if (!(o.min_scale() > 0) || !(o.min_scale() <= o.max_scale())) {
    throw Error(Error::Kind::kConfig,
                "hypothesizer.min_scale must be > 0 and <= max_scale, got min_scale " +
                    std::to_string(o.min_scale()) + ", max_scale " + std::to_string(o.max_scale()));
  }
}

void CheckArrangement(const Arrangement& a, const char* which) {
  if (a.image_width <= 0 || a.image_height <= 0) {
    throw Error(Error::Kind::kInput,
                std::string("hypothesizer: ") + which + " arrangement has no image size (" +
                    std::to_string(a.image_width) + "x" + std::to_string(a.image_height) + ")");
  }
}

}  // namespace

bool FitAffine(const std::vector<Point>& from, const std::vector<Point>& to, Transform* out) {
  if (from.size() != to.size() || from.size() < 3) return false;
  Eigen::Vector2d cf, ct;
  Centroids(from, to, &cf, &ct);
  // Centered normal equations: A = (sum dt df^T) (sum df df^T)^-1, t = ct - A cf.
  Eigen::Matrix2d sff = Eigen::Matrix2d::Zero(), stf = Eigen::Matrix2d::Zero();
  for (size_t n = 0; n < from.size(); ++n) {
    const Eigen::Vector2d df = Eigen::Vector2d(from[n].x, from[n].y) - cf;
    const Eigen::Vector2d dt = Eigen::Vector2d(to[n].x, to[n].y) - ct;
    sff += df * df.transpose();
    stf += dt * df.transpose();
  }
  const double det = sff.determinant();
  const double scale = sff.trace();
  if (!std::isfinite(det) || !(scale > 0) || det <= 1e-12 * scale * scale) return false;
  const Eigen::Matrix2d a = stf * sff.inverse();
  const Eigen::Vector2d t = ct - a * cf;
  Transform result{{a(0, 0), a(0, 1), t(0), a(1, 0), a(1, 1), t(1)}};
  if (!Finite(result)) return false;
  *out = result;
  return true;
}

HypothesisSet Hypothesize(const Arrangement& src, const Arrangement& dst,
                          const proto::HypothesizerOptions& options) {
  CheckOptions(options);
  CheckArrangement(src, "source");
  CheckArrangement(dst, "destination");
  const uint64_t ns = src.faces.size(), nd = dst.faces.size();
  const uint64_t first_profile_id = ns * nd * kSlotsPerFacePair;
  const uint64_t first_correlation_id = first_profile_id + options.wall_profile_hypotheses();
  if (first_correlation_id + options.wall_correlation_hypotheses() >
      std::numeric_limits<uint32_t>::max()) {
    throw Error(Error::Kind::kInput, "hypothesizer: too many face pairs (" + std::to_string(ns) +
                                         " x " + std::to_string(nd) +
                                         ") for 32-bit hypothesis ids");
  }
  const bool affine = options.model() == proto::HypothesizerOptions::AFFINE;
  const std::array<Point, 4> src_rect = ImageCorners(src.image_width, src.image_height);
  const double dst_w = dst.image_width, dst_h = dst.image_height;

  HypothesisSet set;
  std::vector<Point> from(4), to(4);
  // Kept when its scale is within bounds and the source image lands on the destination's.
  auto keep_id = [&](const Transform& t, double scale, uint64_t id, int src_face, int dst_face) {
    if (scale < options.min_scale() || scale > options.max_scale()) return;
    std::array<Point, 4> quad;
    for (int n = 0; n < 4; ++n) quad[n] = t.Apply(src_rect[n]);
    if (!QuadIntersectsRect(quad, dst_w, dst_h)) return;
    Hypothesis h;
    h.id = static_cast<uint32_t>(id);
    h.transform = t;
    h.src_face = src_face;
    h.dst_face = dst_face;
    set.hypotheses.push_back(h);
  };
  auto keep = [&](const Transform& t, double scale, uint64_t i, uint64_t j, uint32_t slot) {
    keep_id(t, scale, (i * nd + j) * kSlotsPerFacePair + slot, static_cast<int>(i),
            static_cast<int>(j));
  };
  const double slack = 1 + options.cut_slack(), max_mismatch = options.max_axis_scale_mismatch();
  const bool side_fits = ns * nd <= options.side_fit_max_pairs();
  for (uint64_t i = 0; i < ns; ++i) {
    const Face& fs = src.faces[i];
    for (uint64_t j = 0; j < nd; ++j) {
      const Face& fd = dst.faces[j];
      for (int n = 0; n < 4; ++n) to[n] = fd.ombb[n];
      for (uint32_t k = 0; k < 4; ++k) {
        ++set.generated;
        for (int n = 0; n < 4; ++n) from[n] = fs.ombb[(n + k) % 4];
        Transform t;
        const bool ok = affine ? FitAffine(from, to, &t) : FitSimilarity(from, to, &t);
        if (!ok || !Finite(t)) continue;
        const auto& m = t.m;
        const double det = m[0] * m[4] - m[1] * m[3];
        if (!(det > 0)) continue;  // reflection or degenerate
        const double sx = std::hypot(m[0], m[3]), sy = std::hypot(m[1], m[4]);
        const double mean = 0.5 * (sx + sy);
        if (!(std::abs(sx - sy) / mean < options.max_axis_scale_mismatch())) continue;
        keep(t, mean, i, j, k);
      }
      // A cut source face (one open side) in a whole destination face: the box side opposite
      // the open one runs wall to wall; it goes onto the destination box's side, for each shift.
      const int open = SoleOpenSide(fs);
      const bool cut = options.cut_faces() && open >= 0 && fd.open_sides == 0;
      const uint32_t w = cut ? (open + 2) % 4 : 0;
      for (uint32_t k = 0; cut && k < 4; ++k) {
        ++set.generated;
        const uint32_t dw = (w + 4 - k) % 4;  // the destination side source side w lands on
        Transform t;
        if (!SegmentSimilarity(fs.ombb[w], fs.ombb[(w + 1) % 4], fd.ombb[dw], fd.ombb[(dw + 1) % 4],
                               &t)) {
          continue;
        }
        const double scale = std::hypot(t.m[0], t.m[3]);
        // Across the wall-to-wall side the cut box must fit in the destination's (be shorter);
        // boxes alike across too are left to the box fit of this shift.
        const double src_across = scale * Across(fs, w), dst_across = Across(fd, dw);
        if (!(src_across <= slack * dst_across)) continue;
        const double mean = 0.5 * (src_across + dst_across);
        if (std::abs(src_across - dst_across) < max_mismatch * mean) continue;
        keep(t, scale, i, j, 4 + k);
      }
      // Few regions: each box side end to end onto each side of the destination box, when the
      // source box then fits across (a room cut short keeps one side wall to wall).
      if (side_fits) {
        for (uint32_t a = 0; a < 4; ++a) {
          if (cut && a == w) continue;  // the cut fits above map that side already
          for (uint32_t b = 0; b < 4; ++b) {
            ++set.generated;
            Transform t;
            if (!SegmentSimilarity(fs.ombb[a], fs.ombb[(a + 1) % 4], fd.ombb[b],
                                   fd.ombb[(b + 1) % 4], &t)) {
              continue;
            }
            const double scale = std::hypot(t.m[0], t.m[3]);
            if (!(scale * Across(fs, a) <= slack * Across(fd, b))) continue;
            keep(t, scale, i, j, 8 + a * 4 + b);
          }
        }
      }
    }
  }
  const std::vector<Transform> profiles = internal::WallProfileTransforms(
      src, dst, options.min_scale(), options.max_scale(), options.wall_profile_hypotheses());
  for (size_t k = 0; k < profiles.size(); ++k) {
    ++set.generated;
    keep_id(profiles[k], ToSimilarity(profiles[k]).scale, first_profile_id + k, -1, -1);
  }
  const std::vector<Transform> correlations = internal::WallCorrelationTransforms(
      src, dst, options.min_scale(), options.max_scale(), options.wall_correlation_cell_px(),
      options.wall_correlation_hypotheses());
  for (size_t k = 0; k < correlations.size(); ++k) {
    ++set.generated;
    keep_id(correlations[k], ToSimilarity(correlations[k]).scale, first_correlation_id + k, -1, -1);
  }
  return set;
}

}  // namespace mapalign
