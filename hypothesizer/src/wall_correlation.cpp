// Hypotheses from correlating the two maps' walls (wall_profiles.h): the search that does not
// depend on how either map splits into regions, nor on its walls' projections. Partly explored
// maps and maps of many alike rooms defeat both of those; a dense search over translation at
// each rotation and scale does not, because the walls must coincide in the plane.
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>

#include "wall_profiles.h"

namespace mapalign::internal {
namespace {

// Relative step of the scale ladder: 3 % steps found 2 more of 515 walked sensor->sensor pairs
// for 5/3 the time; 16 px cells, 5 fewer.
constexpr double kScaleStep = 0.05;
constexpr double kMaxCellsSide = 256;  // the destination grid's longer side, at most
// Source open space landing on destination walls costs this many times its share of the
// source walls: a placement that puts walls on walls by laying rooms over walls is no better.
constexpr double kOpenSpaceCost = 2;
// Correlations are float sums: ratings are compared at this resolution so that rounding noise
// cannot reorder them (ties go to the lower rotation, scale and translation).
constexpr double kRatingResolution = 1e-3;

struct Peak {
  double rating;
  size_t rotation;
  int scale_step;
  Transform transform;
};

// The cell of `v` (destination pixels) on a grid of `cell`.
int CellOf(double v, double cell) { return static_cast<int>(std::floor(v / cell)); }

// The correlation of the source's walls, turned and scaled, with the destination's on one grid.
class Correlator {
 public:
  Correlator(const Arrangement& src, const Arrangement& dst, double cell)
      : src_(src), dst_(dst), cell_(cell) {
    // The grid covers the destination's walls (and a cell around them), not its whole image.
    int y1 = dst_y0_ = CellOf(dst.wall_points[0].y, cell),
        x1 = dst_x0_ = CellOf(dst.wall_points[0].x, cell);
    for (const Point& p : dst.wall_points) {
      dst_y0_ = std::min(dst_y0_, CellOf(p.y, cell)), y1 = std::max(y1, CellOf(p.y, cell));
      dst_x0_ = std::min(dst_x0_, CellOf(p.x, cell)), x1 = std::max(x1, CellOf(p.x, cell));
    }
    --dst_y0_, --dst_x0_;
    dst_h_ = y1 - dst_y0_ + 2, dst_w_ = x1 - dst_x0_ + 2;
  }

  // False when the destination's walls spread far beyond its image (a hostile arrangement):
  // the grid would be too large to correlate.
  bool Usable() const { return dst_h_ <= 2 * kMaxCellsSide && dst_w_ <= 2 * kMaxCellsSide; }

  // The best translation for `rotation_deg` and `scale`: rating 0 when none puts a source wall
  // on a destination wall.
  Peak Search(size_t rotation, double rotation_deg, int scale_step, double scale) {
    const double rad = rotation_deg * M_PI / 180.0;
    const double a = scale * std::cos(rad) / cell_, b = scale * std::sin(rad) / cell_;
    auto cell_y = [&](const Point& p) { return std::floor(b * p.x + a * p.y); };
    auto cell_x = [&](const Point& p) { return std::floor(a * p.x - b * p.y); };
    double oy = cell_y(src_.wall_points[0]), ox = cell_x(src_.wall_points[0]), ey = oy, ex = ox;
    for (const std::vector<Point>* points : {&src_.wall_points, &src_.free_points}) {
      for (const Point& p : *points) {
        oy = std::min(oy, cell_y(p)), ox = std::min(ox, cell_x(p));
        ey = std::max(ey, cell_y(p)), ex = std::max(ex, cell_x(p));
      }
    }
    const int src_h = static_cast<int>(ey - oy) + 1, src_w = static_cast<int>(ex - ox) + 1;
    // Padded so that no translation wraps onto another.
    const int rows = cv::getOptimalDFTSize(dst_h_ + src_h + 1);
    const int cols = cv::getOptimalDFTSize(dst_w_ + src_w + 1);
    image_.create(rows, cols, CV_32F);
    image_.setTo(0);
    int walls = 0;
    for (const Point& p : src_.wall_points) {
      float& v =
          image_.at<float>(static_cast<int>(cell_y(p) - oy), static_cast<int>(cell_x(p) - ox));
      if (v == 0) ++walls, v = 1;
    }
    const float open_cost =
        src_.free_points.empty()
            ? 0.0f
            : static_cast<float>(kOpenSpaceCost * walls / double(src_.free_points.size()));
    for (const Point& p : src_.free_points) {
      image_.at<float>(static_cast<int>(cell_y(p) - oy), static_cast<int>(cell_x(p) - ox)) -=
          open_cost;
    }
    cv::dft(image_, spectrum_);
    cv::mulSpectrums(DestinationSpectrum(rows, cols), spectrum_, product_, 0, /*conjB=*/true);
    cv::idft(product_, correlation_, cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
    // Translations t (cells) from minus the source's extent to the destination's far side:
    // the first of the largest in scan order.
    float top = 0;
    int top_y = 0, top_x = 0;
    for (int iy = 0; iy < rows; ++iy) {
      if (iy >= dst_h_ && iy < rows - src_h) continue;
      const float* row = correlation_.ptr<float>(iy);
      for (int ix = 0; ix < cols; ++ix) {
        if (row[ix] > top && (ix < dst_w_ || ix >= cols - src_w))
          top = row[ix], top_y = iy, top_x = ix;
      }
    }
    const int ty = top_y < dst_h_ ? top_y : top_y - rows,
              tx = top_x < dst_w_ ? top_x : top_x - cols;
    const double rating =
        std::round(top / std::sqrt(double(walls)) / kRatingResolution) * kRatingResolution;
    // The source's cell o + u lands on the grid's u + t, the destination's cell g + u + t: the
    // translation in pixels is cell x (g + t - o).
    const Transform t{{scale * std::cos(rad), -scale * std::sin(rad), cell_ * (dst_x0_ + tx - ox),
                       scale * std::sin(rad), scale * std::cos(rad), cell_ * (dst_y0_ + ty - oy)}};
    return {rating, rotation, scale_step, t};
  }

 private:
  // The destination's wall cells, each with its 8 neighbours (a wall point lands "on" a wall a
  // cell away), in the top-left corner of a rows x cols zero image; its spectrum, by size.
  const cv::Mat& DestinationSpectrum(int rows, int cols) {
    auto [at, fresh] = spectra_.try_emplace({rows, cols});
    if (!fresh) return at->second;
    cv::Mat walls(rows, cols, CV_32F, cv::Scalar(0));
    for (const Point& p : dst_.wall_points) {
      const int y = CellOf(p.y, cell_) - dst_y0_, x = CellOf(p.x, cell_) - dst_x0_;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if (yy >= 0 && yy < dst_h_ && xx >= 0 && xx < dst_w_) walls.at<float>(yy, xx) = 1;
        }
      }
    }
    cv::dft(walls, at->second);
    return at->second;
  }

  const Arrangement& src_;
  const Arrangement& dst_;
  const double cell_;
  int dst_y0_ = 0, dst_x0_ = 0;  // the grid's first cell, in the destination's cells
  int dst_h_ = 1, dst_w_ = 1;
  std::map<std::pair<int, int>, cv::Mat> spectra_;
  cv::Mat image_, spectrum_, product_, correlation_;
};

}  // namespace

std::vector<Transform> WallCorrelationTransforms(const Arrangement& src, const Arrangement& dst,
                                                 double min_scale, double max_scale, double cell_px,
                                                 uint32_t count) {
  std::vector<Transform> out;
  if (count == 0 || !(cell_px > 0) || src.wall_points.empty() || dst.wall_points.empty())
    return out;
  const std::vector<double> rotations =
      Rotations(src.orientations_deg, DistinctOrientations(dst.orientations_deg));
  if (rotations.empty()) return out;
  const double cell =
      std::max(cell_px, std::max(dst.image_width, dst.image_height) / kMaxCellsSide);
  // A point not finite (a hostile arrangement): no grid.
  for (const std::vector<Point>* points : {&src.wall_points, &src.free_points, &dst.wall_points}) {
    for (const Point& p : *points) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) return out;
    }
  }
  double src_radius = 0;
  for (const std::vector<Point>* points : {&src.wall_points, &src.free_points}) {
    for (const Point& p : *points) src_radius = std::max(src_radius, std::hypot(p.x, p.y));
  }
  Point centre{0, 0};
  for (const Point& p : src.wall_points) centre.x += p.x, centre.y += p.y;
  centre.x /= double(src.wall_points.size()), centre.y /= double(src.wall_points.size());
  Correlator grid(src, dst, cell);
  if (!grid.Usable()) return out;
  std::vector<Peak> peaks;
  for (size_t r = 0; r < rotations.size(); ++r) {
    for (int k = 0;; ++k) {
      const double scale = min_scale * std::pow(1 + kScaleStep, k);
      // Larger scales would spread the source beyond any grid worth correlating.
      if (scale > max_scale * (1 + 1e-9) || src_radius * scale / cell > 2 * kMaxCellsSide) break;
      peaks.push_back(grid.Search(r, rotations[r], k, scale));
    }
  }
  // Best first (equal ratings: the earlier search); the same placement found again at the
  // neighbouring scale step (the source's walls' centre within two cells) only once.
  std::stable_sort(peaks.begin(), peaks.end(),
                   [](const Peak& a, const Peak& b) { return a.rating > b.rating; });
  std::vector<const Peak*> kept;
  for (const Peak& p : peaks) {
    if (kept.size() >= count || !(p.rating > 0)) break;
    const Point at = p.transform.Apply(centre);
    bool distinct = true;
    for (const Peak* k : kept) {
      const Point other = k->transform.Apply(centre);
      distinct =
          distinct && !(k->rotation == p.rotation && std::abs(k->scale_step - p.scale_step) <= 1 &&
                        std::hypot(at.x - other.x, at.y - other.y) <= 2 * cell);
    }
    if (!distinct) continue;
    kept.push_back(&p);
    out.push_back(p.transform);
  }
  return out;
}

}  // namespace mapalign::internal
