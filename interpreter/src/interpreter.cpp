// Interpret(): the stages of method-notes.md section 1, in order. Image processing uses OpenCV;
// the arrangement itself is built in arrangement.cpp (the only CGAL file).
#include "mapalign/interpreter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <utility>

#include "arrangement.h"
#include "geometry.h"

namespace mapalign {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Compact on purpose: a sensor map has a few hundred thousand wall pixels, and on this kind of
// machine first-touching fresh memory costs more than the arithmetic done on it.
struct WallPixel {
  int32_t x, y;
};

cv::Mat AsMat(const MapImage& map) {
  // OpenCV only reads through this header; the pixels stay owned by the MapImage.
  return cv::Mat(map.height, map.width, CV_8UC1, const_cast<uint8_t*>(map.pixels.data()));
}

int OddAtLeast1(uint32_t k) { return static_cast<int>(std::max<uint32_t>(1, k | 1u)); }

// Distance of every free pixel to the nearest occupied/unknown one, normalized to [0, 1].
cv::Mat NormalizedDistanceImage(const cv::Mat& gray, const proto::InterpreterOptions& o) {
  cv::Mat free_mask = gray >= static_cast<double>(o.occupied_below());
  const int k = OddAtLeast1(o.free_erode_kernel());
  cv::erode(free_mask, free_mask, cv::Mat::ones(k, k, CV_8U));
  if (o.free_median_blur() > 1)
    cv::medianBlur(free_mask, free_mask, OddAtLeast1(o.free_median_blur()));
  // A 5x5 mask (error under 2 %) instead of the exact transform: the normalized distance is
  // only compared with a threshold, and it costs half as much.
  cv::Mat distance;
  cv::distanceTransform(free_mask, distance, cv::DIST_L2, cv::DIST_MASK_5, CV_32F);
  double max_value = 0;
  cv::minMaxLoc(distance, nullptr, &max_value);
  if (max_value > 0) distance /= max_value;
  return distance;
}

// Circular moving average of odd width `window`.
std::vector<double> SmoothCircular(const std::vector<double>& h, int window) {
  const int n = static_cast<int>(h.size());
  const int half = window / 2;
  std::vector<double> out(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double sum = 0;
    for (int d = -half; d <= half; ++d) sum += h[((i + d) % n + n) % n];
    out[i] = sum / (2 * half + 1);
  }
  return out;
}

// The histogram of wall angles that picks the dominant orientation: over [0, 90) when Manhattan
// (a and a + 90 vote for the same bin), else over [0, 180).
class AngleHistogram {
 public:
  explicit AngleHistogram(const proto::InterpreterOptions& o)
      : range_(o.manhattan() ? 90.0 : 180.0),
        bins_(o.manhattan() ? std::max(1, static_cast<int>(o.orientation_bins()) / 2)
                            : static_cast<int>(o.orientation_bins())),
        counts_(bins_, 0.0) {}
  double range() const { return range_; }
  double bin_width() const { return range_ / bins_; }
  // `angle` in [0, range()).
  void Add(double angle, double weight) {
    const int bin = static_cast<int>(angle / range_ * bins_);
    counts_[std::min(bin, bins_ - 1)] += weight;
  }
  // The center of the bin whose circular moving average (odd width `smoothing`) is largest;
  // nothing when no weight was added.
  std::optional<double> Peak(uint32_t smoothing) const {
    const std::vector<double> peaks = Peaks(smoothing, 1.0, 0.0, 1);
    if (peaks.empty()) return std::nullopt;
    return peaks.front();
  }
  // The centers of the local maxima of the same moving average that reach `fraction` of the
  // largest, strongest first, each at least `separation` degrees (circularly) from a stronger
  // one, at most `count` of them.
  std::vector<double> Peaks(uint32_t smoothing, double fraction, double separation,
                            size_t count) const {
    const double total = std::accumulate(counts_.begin(), counts_.end(), 0.0);
    if (!(total > 0)) return {};
    const std::vector<double> smoothed = SmoothCircular(counts_, OddAtLeast1(smoothing));
    std::vector<int> order(bins_);
    std::iota(order.begin(), order.end(), 0);
    // Stable: equal heights keep the lower angle first, as the single peak always did.
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return smoothed[a] > smoothed[b]; });
    const double highest = smoothed[order.front()];
    std::vector<double> out;
    for (int bin : order) {
      if (out.size() >= count || smoothed[bin] < fraction * highest) break;
      const double left = smoothed[(bin + bins_ - 1) % bins_];
      const double right = smoothed[(bin + 1) % bins_];
      if (smoothed[bin] < left || smoothed[bin] < right) continue;  // a shoulder, not a peak
      const double angle = (bin + 0.5) * range_ / bins_;
      bool apart = true;
      for (double a : out) {
        const double d = std::abs(a - angle);
        apart = apart && std::min(d, range_ - d) >= separation;
      }
      if (apart) out.push_back(angle);
    }
    return out;
  }

 private:
  double range_;
  int bins_;
  std::vector<double> counts_;
};

// Without the Manhattan assumption: directions whose gradient weight reaches this fraction of
// the strongest one's, at least this far apart, at most this many.
constexpr double kOtherDirectionFraction = 0.3;
constexpr double kMinDirectionSeparationDeg = 15.0;
constexpr size_t kMaxDirections = 4;

// The Manhattan orientations of a map whose first is `first`: it and the perpendicular one.
std::vector<double> WithPerpendicular(double first) { return {first, first + 90.0}; }

// The dominant wall orientations, degrees in [0, 180). Gradients are perpendicular to walls,
// but with the Manhattan assumption the set {a, a + 90} is the same either way. With it, the
// histogram is folded onto [0, 90) so that both wall directions vote for the same peak.
std::vector<double> DominantOrientations(const cv::Mat& gray, const proto::InterpreterOptions& o) {
  // Only walls vote (a deviation from the reference, which takes the gradients of the whole
  // map): the edge between seen free space and unknown space is no wall, and where a robot
  // stopped exploring it runs at any angle. A partly explored map's straight frontiers
  // outvoted its walls and turned every hypothesis by 45 degrees.
  cv::Mat walls;
  cv::threshold(gray, walls, static_cast<double>(o.wall_below()) - 1, 255, cv::THRESH_BINARY);
  // Kernels shrink with the image so that they cover the same extent of the map.
  const int factor = static_cast<int>(std::max<uint32_t>(1, o.orientation_downsample()));
  auto scaled = [factor](uint32_t k) { return std::max<uint32_t>(1, (k + factor - 1) / factor); };
  cv::Mat small = walls, smooth;
  if (factor > 1) {
    cv::resize(walls, small,
               cv::Size(std::max(1, gray.cols / factor), std::max(1, gray.rows / factor)), 0, 0,
               cv::INTER_AREA);
  }
  small.convertTo(smooth, CV_32F);
  const int box = static_cast<int>(scaled(o.orientation_box_blur()));
  cv::blur(smooth, smooth, cv::Size(box, box));
  const int gauss = OddAtLeast1(scaled(o.orientation_gaussian_blur()));
  cv::GaussianBlur(smooth, smooth, cv::Size(gauss, gauss), 0);
  cv::Mat dx, dy;
  const int sobel =
      std::min(31, OddAtLeast1(std::max<uint32_t>(3, scaled(o.orientation_sobel_kernel()))));
  cv::Sobel(smooth, dx, CV_32F, 1, 0, sobel);
  cv::Sobel(smooth, dy, CV_32F, 0, 1, sobel);

  AngleHistogram histogram(o);
  for (int y = 0; y < dx.rows; ++y) {
    const float* gx = dx.ptr<float>(y);
    const float* gy = dy.ptr<float>(y);
    for (int x = 0; x < dx.cols; ++x) {
      const double magnitude = std::hypot(gx[x], gy[x]);
      if (!(magnitude > 0)) continue;
      const double angle = std::atan2(gy[x], gx[x]) * 180.0 / kPi;  // (-180, 180]
      histogram.Add(std::fmod(angle + 360.0, histogram.range()), magnitude);
    }
  }
  if (o.manhattan()) {
    const std::optional<double> first = histogram.Peak(o.orientation_smoothing());
    if (!first) return {};
    return WithPerpendicular(*first);
  }
  // Without the Manhattan assumption every strong direction is a wall direction of its own (a
  // wing at another angle, a 45-degree corner): the gradient peaks, turned by 90 degrees onto
  // the walls they cross.
  std::vector<double> out;
  for (double gradient : histogram.Peaks(o.orientation_smoothing(), kOtherDirectionFraction,
                                         kMinDirectionSeparationDeg, kMaxDirections)) {
    out.push_back(std::fmod(gradient + 90.0, 180.0));
  }
  return out;
}

// Sharpness of the wall projections at `angle_deg` (and at +90 degrees when Manhattan): the sum
// of squared 1 px bin counts, largest when the walls are exactly parallel to the projection.
double ProjectionSharpness(const std::vector<WallPixel>& wall_pixels, const WallPixel& lower,
                           const WallPixel& upper, double angle_deg, bool manhattan,
                           std::vector<int>* bins) {
  double total = 0;
  for (int k = 0; k < (manhattan ? 2 : 1); ++k) {
    const double a = (angle_deg + 90.0 * k) * kPi / 180.0;
    const double nx = -std::sin(a), ny = std::cos(a);
    // The offsets' range from the corners of the pixels' bounding box (one pass, not two).
    double lo = std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::lowest();
    for (int cx : {lower.x, upper.x}) {
      for (int cy : {lower.y, upper.y}) {
        lo = std::min(lo, nx * cx + ny * cy), hi = std::max(hi, nx * cx + ny * cy);
      }
    }
    const long first = std::lround(lo) - 1;
    bins->assign(size_t(std::lround(hi) + 1 - first) + 1, 0);
    for (const WallPixel& p : wall_pixels) ++(*bins)[std::lround(nx * p.x + ny * p.y) - first];
    for (int c : *bins) total += double(c) * c;
  }
  return total;
}

// The histogram's angle is only as fine as its blurred, shrunk image allows: search +-range
// around it for the sharpest projections, coarse to fine (a deviation from the reference).
double RefineOrientation(const std::vector<WallPixel>& wall_pixels, double coarse_deg, double range,
                         bool manhattan) {
  WallPixel lower = wall_pixels.front(), upper = wall_pixels.front();
  for (const WallPixel& p : wall_pixels) {
    lower = {std::min(lower.x, p.x), std::min(lower.y, p.y)};
    upper = {std::max(upper.x, p.x), std::max(upper.y, p.y)};
  }
  std::vector<int> bins;
  double best = coarse_deg;
  double best_value = ProjectionSharpness(wall_pixels, lower, upper, best, manhattan, &bins);
  for (double step : {range / 4, range / 20}) {
    const double centre = best;
    for (int k = -4; k <= 4; ++k) {
      if (k == 0) continue;
      const double angle = centre + k * step;
      const double value = ProjectionSharpness(wall_pixels, lower, upper, angle, manhattan, &bins);
      if (value > best_value) best_value = value, best = angle;
    }
  }
  return best;
}

// The peaks of a projection (bin i at offset lo + i), as method-notes.md describes: smoothed,
// each the first maximum within +-peak_window, weak ones dropped. Returns bin indices.
std::vector<int> ProjectionPeaks(const std::vector<double>& projection,
                                 const proto::InterpreterOptions& o) {
  const int n = static_cast<int>(projection.size());
  // Moving average (not circular: the ends are the image borders).
  const int half = OddAtLeast1(o.projection_smoothing()) / 2;
  std::vector<double> prefix(n + 1, 0.0);
  for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + projection[i];
  std::vector<double> smooth(n);
  for (int i = 0; i < n; ++i) {
    const int b = std::max(0, i - half), e = std::min(n, i + half + 1);
    smooth[i] = (prefix[e] - prefix[b]) / (2 * half + 1);
  }
  const double max_value = *std::max_element(smooth.begin(), smooth.end());
  if (!(max_value > 0)) return {};
  // A sample is a peak if it is the (first) maximum within +-window; peaks closer than the
  // window keep the larger; weak peaks are dropped.
  const int window = static_cast<int>(o.peak_window());
  std::vector<int> peaks;
  for (int i = 0; i < n; ++i) {
    if (smooth[i] < o.peak_min_fraction() * max_value || smooth[i] <= 0) continue;
    const int b = std::max(0, i - window), e = std::min(n - 1, i + window);
    int arg = b;
    for (int j = b; j <= e; ++j) {
      if (smooth[j] > smooth[arg]) arg = j;
    }
    if (arg != i) continue;
    if (!peaks.empty() && i - peaks.back() < window) {
      if (smooth[i] > smooth[peaks.back()]) peaks.back() = i;
      continue;
    }
    peaks.push_back(i);
  }
  return peaks;
}

// The normal (-sin a, cos a) of orientation `angle_deg`, and the range of offsets along it that
// the image rectangle spans (the low end rounded down to a whole pixel).
struct Projection {
  double nx, ny, lo, hi;
};
Projection ProjectionAcross(double angle_deg, int width, int height) {
  const double a = angle_deg * kPi / 180.0;
  Projection p{-std::sin(a), std::cos(a), 1e300, -1e300};
  for (Point c : {Point{0, 0}, Point{double(width - 1), 0}, Point{0, double(height - 1)},
                  Point{double(width - 1), double(height - 1)}}) {
    p.lo = std::min(p.lo, p.nx * c.x + p.ny * c.y);
    p.hi = std::max(p.hi, p.nx * c.x + p.ny * c.y);
  }
  p.lo = std::floor(p.lo);
  return p;
}

// Offsets of the wall lines of one orientation: the peaks of the projection of the wall pixels.
std::vector<double> PixelLineOffsets(const std::vector<WallPixel>& wall_pixels,
                                     const Projection& pr, const proto::InterpreterOptions& o) {
  const int n = static_cast<int>(std::ceil(pr.hi - pr.lo)) + 1;
  std::vector<double> projection(n, 0.0);
  for (const WallPixel& p : wall_pixels) {
    const int bin = static_cast<int>(std::lround(pr.nx * p.x + pr.ny * p.y - pr.lo));
    if (bin >= 0 && bin < n) projection[bin] += 1.0;
  }
  std::vector<double> offsets;
  for (int i : ProjectionPeaks(projection, o)) offsets.push_back(pr.lo + i);
  return offsets;
}

double SegmentAngleDeg(const Segment& s) {
  return std::fmod(std::atan2(s.b.y - s.a.y, s.b.x - s.a.x) * 180.0 / kPi + 360.0, 180.0);
}

// Smallest difference between two line angles, degrees in [0, range / 2].
double AngleGap(double a, double b, double range) {
  const double d = std::fmod(std::fabs(a - b), range);
  return std::min(d, range - d);
}

// Offsets of the wall lines of one orientation for a drawing: which lines exist is decided on
// the raster as for any map (the peaks of the wall pixels' projection, so that walls count by
// how much ink they carry, as in the drawing's PNG export), and each is then placed exactly on
// the drawn segments under it (their length-weighted mean offset, within the smoothing
// window). A peak with no drawn segment under it keeps its pixel offset.
std::vector<double> DrawnLineOffsets(const std::vector<WallPixel>& wall_pixels,
                                     const std::vector<Segment>& segments, double angle_deg,
                                     const Projection& pr, const proto::InterpreterOptions& o) {
  const double tolerance = std::max(0.5, o.orientation_refine_deg());
  struct Drawn {
    double offset, length;
  };
  std::vector<Drawn> drawn;
  for (const Segment& s : segments) {
    if (AngleGap(SegmentAngleDeg(s), angle_deg, 180.0) > tolerance) continue;
    const double mx = (s.a.x + s.b.x) / 2, my = (s.a.y + s.b.y) / 2;
    drawn.push_back({pr.nx * mx + pr.ny * my, std::hypot(s.b.x - s.a.x, s.b.y - s.a.y)});
  }
  const double half = OddAtLeast1(o.projection_smoothing()) / 2 + 0.5;
  std::vector<double> offsets;
  for (double peak : PixelLineOffsets(wall_pixels, pr, o)) {
    double sum = 0, weight = 0;
    for (const Drawn& d : drawn) {
      if (std::fabs(d.offset - peak) <= half) sum += d.offset * d.length, weight += d.length;
    }
    offsets.push_back(weight > 0 ? sum / weight : peak);
  }
  return offsets;
}

// The drawn segments that are walls by the same rule as pixels: most of their length runs over
// wall pixels (< wall_below, within a pixel). Edges of light or gray fills (a room's floor, the
// unexplored outside, the drawing's frame) are drawn segments too, but not walls.
std::vector<Segment> WallSegments(const std::vector<Segment>& drawn, const cv::Mat& gray,
                                  uint32_t wall_below) {
  std::vector<Segment> walls;
  for (const Segment& s : drawn) {
    const double length = std::hypot(s.b.x - s.a.x, s.b.y - s.a.y);
    const int steps = std::max(1, static_cast<int>(std::ceil(length)));
    int on_wall = 0;
    for (int t = 0; t <= steps; ++t) {
      const double f = double(t) / steps;
      const int x = static_cast<int>(std::lround(s.a.x + f * (s.b.x - s.a.x)));
      const int y = static_cast<int>(std::lround(s.a.y + f * (s.b.y - s.a.y)));
      bool dark = false;
      for (int dy = -1; dy <= 1 && !dark; ++dy) {
        for (int dx = -1; dx <= 1 && !dark; ++dx) {
          const int px = x + dx, py = y + dy;
          dark = px >= 0 && py >= 0 && px < gray.cols && py < gray.rows &&
                 gray.at<uint8_t>(py, px) < wall_below;
        }
      }
      on_wall += dark ? 1 : 0;
    }
    if (2 * on_wall > steps + 1) walls.push_back(s);
  }
  return walls;
}

// The dominant orientations of a drawing: the histogram of its segments' angles weighted by
// length (folded as for gradients when Manhattan), then the weighted mean angle of the segments
// within the refinement range of its peak.
std::vector<double> DrawnOrientations(const std::vector<Segment>& segments,
                                      const proto::InterpreterOptions& o) {
  AngleHistogram histogram(o);
  const double range = histogram.range();
  for (const Segment& s : segments) {
    histogram.Add(std::fmod(SegmentAngleDeg(s), range), std::hypot(s.b.x - s.a.x, s.b.y - s.a.y));
  }
  const double window = std::max(histogram.bin_width(), o.orientation_refine_deg());
  auto refined = [&](double peak) {
    double sum = 0, weight = 0;
    for (const Segment& s : segments) {
      const double angle = std::fmod(SegmentAngleDeg(s), range);
      if (AngleGap(angle, peak, range) > window) continue;
      // Unwrapped next to the peak so that 89.9 and 0.1 average to 0, not 45.
      double d = angle - peak;
      if (d > range / 2) d -= range;
      if (d < -range / 2) d += range;
      const double length = std::hypot(s.b.x - s.a.x, s.b.y - s.a.y);
      sum += d * length, weight += length;
    }
    return std::fmod(peak + (weight > 0 ? sum / weight : 0) + range, range);
  };
  if (o.manhattan()) {
    const std::optional<double> peak = histogram.Peak(o.orientation_smoothing());
    if (!peak) return {};
    return WithPerpendicular(refined(*peak));
  }
  std::vector<double> out;  // segments run along the walls: no turn, unlike gradients
  for (double peak : histogram.Peaks(o.orientation_smoothing(), kOtherDirectionFraction,
                                     kMinDirectionSeparationDeg, kMaxDirections)) {
    out.push_back(refined(peak));
  }
  return out;
}

// Pixel lists are in the map's coordinates: `at` is where `gray` (the window interpreted) lies.
std::vector<WallPixel> WallPixels(const cv::Mat& gray, uint32_t wall_below, cv::Point at) {
  std::vector<WallPixel> out;
  for (int y = 0; y < gray.rows; ++y) {
    const uint8_t* row = gray.ptr<uint8_t>(y);
    for (int x = 0; x < gray.cols; ++x) {
      if (row[x] < wall_below) out.push_back({x + at.x, y + at.y});
    }
  }
  return out;
}

// Free pixels with an unknown 4-neighbour: where the explored part of the map ends.
std::vector<WallPixel> FrontierPixels(const cv::Mat& gray, const proto::InterpreterOptions& o,
                                      cv::Point at) {
  const double free_from = o.occupied_below(), unknown_from = o.wall_below();
  const cv::Mat free = gray >= free_from;
  const cv::Mat unknown = (gray >= unknown_from) & (gray < free_from);
  cv::Mat near_unknown;
  cv::dilate(unknown, near_unknown, cv::getStructuringElement(cv::MORPH_CROSS, {3, 3}));
  const cv::Mat frontier = free & near_unknown;
  std::vector<WallPixel> out;
  for (int y = 0; y < frontier.rows; ++y) {
    const uint8_t* row = frontier.ptr<uint8_t>(y);
    for (int x = 0; x < frontier.cols; ++x) {
      if (row[x]) out.push_back({x + at.x, y + at.y});
    }
  }
  return out;
}

// The wall lines: peaks of the wall pixels' projections along each dominant orientation (placed
// on the drawn segments when the map is a drawing), clipped to the image rectangle grown by the
// margin.
std::vector<Segment> DetectLines(const std::vector<WallPixel>& wall_pixels,
                                 const std::vector<Segment>& drawn_walls, int width, int height,
                                 const std::vector<double>& orientations,
                                 const proto::InterpreterOptions& o) {
  std::vector<Segment> lines;
  const double m = o.line_clip_margin();
  const double x0 = -m, y0 = -m, x1 = width - 1 + m, y1 = height - 1 + m;
  for (double angle : orientations) {
    const Projection pr = ProjectionAcross(angle, width, height);
    const std::vector<double> offsets =
        drawn_walls.empty() ? PixelLineOffsets(wall_pixels, pr, o)
                            : DrawnLineOffsets(wall_pixels, drawn_walls, angle, pr, o);
    for (double offset : offsets) {
      Segment s;
      if (internal::ClipLineToBox(angle, offset, x0, y0, x1, y1, &s)) lines.push_back(s);
    }
  }
  return lines;
}

// Mean of the normalized distance image over the pixels within `radius` of the segment
// (sampled on a 1 px lattice along and across it). Pixels outside the image count as 0:
// beyond the map there is no open space.
double MeanDistanceAlong(const cv::Mat& distance, const Segment& s, double radius, cv::Point at) {
  const double dx = s.b.x - s.a.x, dy = s.b.y - s.a.y;
  const double length = std::hypot(dx, dy);
  if (!(length > 0)) return 0;
  const double ux = dx / length, uy = dy / length;
  const int steps = static_cast<int>(std::floor(length));
  const int across = static_cast<int>(std::floor(radius));
  double sum = 0;
  long count = 0;
  for (int t = 0; t <= steps; ++t) {
    for (int k = -across; k <= across; ++k) {
      const int x = static_cast<int>(std::lround(s.a.x + t * ux - k * uy)) - at.x;
      const int y = static_cast<int>(std::lround(s.a.y + t * uy + k * ux)) - at.y;
      ++count;
      if (x >= 0 && y >= 0 && x < distance.cols && y < distance.rows)
        sum += distance.at<float>(y, x);
    }
  }
  return count ? sum / count : 0;
}

// Occupancy of a face over its in-image pixels (pixel centers inside its polygon and outside its
// holes: even-odd scanlines over all its rings); 1 when the face covers no pixel of the image
// (beyond the map nothing is free). The map is `size`; `gray` is its window at `at`, unknown
// all around (its pixels beyond the window count as occupied).
double FaceOccupancy(const Polygon& polygon, const std::vector<Polygon>& holes, const cv::Mat& gray,
                     uint32_t occupied_below, cv::Point at, cv::Size size) {
  double y_min = 1e300, y_max = -1e300;
  for (const Point& p : polygon) y_min = std::min(y_min, p.y), y_max = std::max(y_max, p.y);
  const int y0 = std::max(0, static_cast<int>(std::ceil(y_min)));
  const int y1 = std::min(size.height - 1, static_cast<int>(std::floor(y_max)));
  long inside = 0, occupied = 0;
  std::vector<double> crossings;
  for (int y = y0; y <= y1; ++y) {
    crossings.clear();
    auto cross = [&](const Polygon& ring) {
      const size_t n = ring.size();
      for (size_t i = 0; i < n; ++i) {
        const Point& a = ring[i];
        const Point& b = ring[(i + 1) % n];
        if ((a.y <= y && y < b.y) || (b.y <= y && y < a.y)) {
          crossings.push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
        }
      }
    };
    cross(polygon);
    for (const Polygon& hole : holes) cross(hole);
    std::sort(crossings.begin(), crossings.end());
    const bool in_window = y >= at.y && y < at.y + gray.rows;
    const uint8_t* row = in_window ? gray.ptr<uint8_t>(y - at.y) : nullptr;
    for (size_t k = 0; k + 1 < crossings.size(); k += 2) {
      const int xa = std::max(0, static_cast<int>(std::ceil(crossings[k])));
      const int xb = std::min(size.width - 1, static_cast<int>(std::floor(crossings[k + 1])));
      const int span = std::max(0, xb - xa + 1);
      // Pixels beyond the window are unknown, so occupied; those in it are looked at.
      const int wa = in_window ? std::max(xa, at.x) : 0;
      const int wb = in_window ? std::min(xb, at.x + gray.cols - 1) : -1;
      occupied += span - std::max(0, wb - wa + 1);
      for (int x = wa; x <= wb; ++x) occupied += row[x - at.x] < occupied_below;
      inside += span;
    }
  }
  return inside > 0 ? double(occupied) / inside : 1.0;
}

// The sides of a face's box along which the explored part of the map ends (Face::open_sides).
// Sampled every pixel along the side's middle 80 %: from prune_edge_radius inside the box
// outwards up to open_side_probe_px beyond the side, the first wall pixel makes the sample a
// wall, the first unknown pixel (or the image's end) an open one; free all the way (a doorway,
// an edge through a room) is neither. The side is open when open_side_fraction of its samples
// are. A frontier line can lie well inside the free pixels' end (a wall line nearby wins the
// peak), hence the reach.
uint8_t OpenSides(const std::array<Point, 4>& box, const cv::Mat& gray,
                  const proto::InterpreterOptions& o, cv::Point at) {
  const double reach = o.open_side_probe_px();
  if (!(reach > 0)) return 0;
  const double wall_below = o.wall_below(), occupied_below = o.occupied_below();
  const Point mid = VertexMean(Polygon(box.begin(), box.end()));
  const int from = -static_cast<int>(std::floor(o.prune_edge_radius()));
  const int to = static_cast<int>(std::floor(reach));
  uint8_t open = 0;
  for (int s = 0; s < 4; ++s) {
    const Point& a = box[s];
    const Point& b = box[(s + 1) % 4];
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double length = std::hypot(dx, dy);
    if (!(length >= 1)) continue;
    const double ux = dx / length, uy = dy / length;
    double nx = -uy, ny = ux;  // across the side, outwards
    if (nx * (0.5 * (a.x + b.x) - mid.x) + ny * (0.5 * (a.y + b.y) - mid.y) < 0) nx = -nx, ny = -ny;
    long samples = 0, unknown = 0;
    for (double t = 0.1 * length; t <= 0.9 * length; t += 1) {
      const double px = a.x + t * ux, py = a.y + t * uy;
      ++samples;
      for (int k = from; k <= to; ++k) {
        const int x = static_cast<int>(std::lround(px + k * nx)) - at.x;
        const int y = static_cast<int>(std::lround(py + k * ny)) - at.y;
        if (x < 0 || y < 0 || x >= gray.cols || y >= gray.rows) {
          ++unknown;
          break;
        }
        const uint8_t v = gray.at<uint8_t>(y, x);
        if (v < wall_below) break;
        if (v < occupied_below) {
          ++unknown;
          break;
        }
      }
    }
    if (samples > 0 && unknown >= o.open_side_fraction() * samples) open |= uint8_t(1u << s);
  }
  return open;
}

// A point inside the face: the vertex mean when it is inside (not in a hole), otherwise the point
// of the face's raster farthest from its boundary, holes' outlines included (deterministic: the
// first maximum in row-major order).
Point InteriorPoint(const Face& face) {
  const Polygon& polygon = face.polygon;
  const Point mean = VertexMean(polygon);
  if (Contains(face, mean)) return mean;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Point& p : polygon) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  const int ox = static_cast<int>(std::floor(x0)) - 1, oy = static_cast<int>(std::floor(y0)) - 1;
  const int w = static_cast<int>(std::ceil(x1)) - ox + 2,
            h = static_cast<int>(std::ceil(y1)) - oy + 2;
  cv::Mat mask(h, w, CV_8U, cv::Scalar(0));
  auto pixels = [&](const Polygon& ring) {
    std::vector<cv::Point> pts;
    for (const Point& p : ring) {
      pts.emplace_back(static_cast<int>(std::lround(p.x)) - ox,
                       static_cast<int>(std::lround(p.y)) - oy);
    }
    return pts;
  };
  cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pixels(polygon)}, cv::Scalar(255));
  for (const Polygon& hole : face.holes) {
    const std::vector<cv::Point> pts = pixels(hole);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(0));
    cv::polylines(mask, std::vector<std::vector<cv::Point>>{pts}, true, cv::Scalar(0));
  }
  cv::Mat distance;
  cv::distanceTransform(mask, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  cv::Point best;
  double best_value = 0;
  cv::minMaxLoc(distance, nullptr, &best_value, nullptr, &best);
  if (!(best_value > 0)) return mean;
  return {double(best.x + ox), double(best.y + oy)};
}

// Pixels summed per cell of a `cell` px grid, for one point per cell at their mean.
class CellMeans {
 public:
  CellMeans(int width, int height, int cell)
      : cell_(std::max(1, cell)),
        cols_((width + cell_ - 1) / cell_),
        sx_(size_t(cols_) * ((height + cell_ - 1) / cell_), 0),
        sy_(sx_.size(), 0),
        count_(sx_.size(), 0) {}
  void Add(int x, int y) {
    const size_t c = size_t(y / cell_) * cols_ + x / cell_;
    sx_[c] += x, sy_[c] += y, ++count_[c];
  }
  // The mean of every cell of at least `min_count` pixels (and one), cells row by row.
  std::vector<Point> Means(int min_count) const {
    min_count = std::max(1, min_count);
    std::vector<Point> out;
    for (size_t c = 0; c < count_.size(); ++c) {
      if (count_[c] >= min_count) out.push_back({sx_[c] / count_[c], sy_[c] / count_[c]});
    }
    return out;
  }
  int cell() const { return cell_; }

 private:
  int cell_, cols_;
  std::vector<double> sx_, sy_;
  std::vector<int> count_;
};

// One point per cell of a `spacing` grid holding wall pixels: the mean of those pixels. Thin
// (layout) and thick (sensor) walls both become a line of points about `spacing` apart.
std::vector<Point> SampleWallPoints(const std::vector<WallPixel>& wall_pixels, int width,
                                    int height, double spacing) {
  CellMeans cells(width, height, static_cast<int>(spacing));
  for (const WallPixel& p : wall_pixels) cells.Add(p.x, p.y);
  return cells.Means(1);
}

// One point per `spacing` px cell of which at least half the pixels are free (>= free_from)
// with every pixel within `margin` free too (the map's own pixels: furniture is not open
// space), at those pixels' centroid.
std::vector<Point> SampleFreePoints(const cv::Mat& gray, double free_from, double spacing,
                                    double margin, cv::Point at, cv::Size size) {
  if (!(spacing >= 1)) return {};
  const cv::Mat free = gray >= free_from;
  cv::Mat core;
  const int m = std::max(0, static_cast<int>(std::lround(margin)));
  // Outside the image counts as not free: a map cut at its border saw nothing beyond.
  cv::erode(free, core, cv::getStructuringElement(cv::MORPH_RECT, {2 * m + 1, 2 * m + 1}), {-1, -1},
            1, cv::BORDER_CONSTANT, cv::Scalar(0));
  CellMeans cells(size.width, size.height, static_cast<int>(spacing));
  for (int y = 0; y < core.rows; ++y) {
    const uint8_t* row = core.ptr<uint8_t>(y);
    for (int x = 0; x < core.cols; ++x) {
      if (row[x]) cells.Add(x + at.x, y + at.y);
    }
  }
  return cells.Means((cells.cell() * cells.cell() + 1) / 2);
}

// Occupied blobs (8-connected, < occupied_below) whose bounding box is smaller than
// `max_extent` px both ways become free: walls are long connected structures, furniture and
// sensor speckle are not. A blob touching a wall is part of the wall's component and stays.
void RemoveClutter(double max_extent, uint32_t occupied_below, cv::Mat* gray) {
  cv::Mat occupied = *gray < static_cast<double>(occupied_below);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(occupied, labels, stats, centroids, 8, CV_32S);
  std::vector<uint8_t> clutter(n, 0);
  for (int k = 1; k < n; ++k) {
    clutter[k] = stats.at<int>(k, cv::CC_STAT_WIDTH) < max_extent &&
                 stats.at<int>(k, cv::CC_STAT_HEIGHT) < max_extent;
  }
  for (int y = 0; y < gray->rows; ++y) {
    const int* label = labels.ptr<int>(y);
    uint8_t* row = gray->ptr<uint8_t>(y);
    for (int x = 0; x < gray->cols; ++x) {
      if (clutter[label[x]]) row[x] = 255;
    }
  }
}

// Occupied pixels deeper than `depth` inside an occupied mass, and the mass around them, are a
// fill, not walls: a crop turned with black corners, an outside painted black. A wall, however
// thick it is drawn, is thinner than twice that, and stays. Empty when there is none. Single
// pixels of other colour inside the mass (speckle noise, a window's stray ray) belong to it:
// free specks on half a percent of a black surround's pixels cut it into depths under 12 px,
// and it stayed walls (make_pairs --noise 0.01 --black: 69 % of the pairs right, on gray 96 %).
cv::Mat SolidFill(double depth, const proto::InterpreterOptions& o, const cv::Mat& gray) {
  cv::Mat occupied = gray < static_cast<double>(o.wall_below());
  // A speck: a pixel not occupied with at least 7 of its 8 neighbours occupied (one alone, or
  // one of two side by side). Only those: a closing would also join furniture to the wall it
  // stands a pixel from (each pixel of that gap has 6), into a mass deep enough to be a fill.
  cv::Mat around;
  cv::boxFilter(occupied / 255, around, CV_8U, cv::Size(3, 3), cv::Point(-1, -1), false);
  occupied |= (around >= 7) & ~occupied;
  // The 3 x 3 chamfer's steps cost at most 1.3693, so a pixel deeper than `depth` has nothing
  // unoccupied within depth / 1.37 of it along either axis: where an erosion by that box
  // leaves nothing, there is no fill, found without the distance transform (most maps).
  const int reach = static_cast<int>(depth / 1.37);
  cv::Mat deep;
  cv::erode(occupied, deep, cv::Mat::ones(2 * reach + 1, 2 * reach + 1, CV_8U));
  if (cv::countNonZero(deep) == 0) return {};
  cv::Mat inside;
  cv::distanceTransform(occupied, inside, cv::DIST_L2, cv::DIST_MASK_3, CV_32F);
  const cv::Mat core = inside > depth;
  if (cv::countNonZero(core) == 0) return {};
  cv::Mat from_core;
  cv::distanceTransform(~core, from_core, cv::DIST_L2, cv::DIST_MASK_3, CV_32F);
  return (from_core <= depth + 1) & occupied;
}

// The gray a pixel this interpretation reads as unknown is given.
double UnknownGray(const proto::InterpreterOptions& o) {
  return (o.wall_below() + o.occupied_below()) / 2.0;
}

// Whether the map has unknown space: a drawing on white has none, but its anti-aliased or
// blurred edges put pixels in the unknown band, in strips along the walls a few pixels wide
// (4 % of a small plan's pixels with a blur of 0.8 px). Unknown space is areas: what is left of
// the band once strips up to 4 px wide are opened away must make a hundredth of the image.
// `outside`: the map's pixels beyond the window `gray`, all unknown.
bool HasUnknown(const cv::Mat& gray, const proto::InterpreterOptions& o, double outside) {
  const double enough = 0.01 * (static_cast<double>(gray.total()) + outside);
  if (outside >= enough) return true;
  cv::Mat unknown = (gray >= static_cast<double>(o.wall_below())) &
                    (gray < static_cast<double>(o.occupied_below()));
  // The opening only takes pixels away: decided without it when the band is short already.
  if (cv::countNonZero(unknown) + outside < enough) return false;
  cv::morphologyEx(unknown, unknown, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  return cv::countNonZero(unknown) + outside >= enough;
}

// The part of the map worth interpreting: the box of its pixels that are not unknown, grown by
// a margin wider than any kernel of the steps below and aligned to their grids (sampling cells,
// the orientation's downsampling), so that every step gives what it gives on the whole map:
// beyond the box all is unknown, which each step treats as the map's end. The whole map when
// the box is most of it, when the grids are not whole pixels, or for a drawing's segments.
cv::Rect KnownWindow(const MapImage& map, const cv::Mat& gray, const proto::InterpreterOptions& o) {
  const cv::Rect whole(0, 0, gray.cols, gray.rows);
  if (!o.known_window() || !map.drawn_walls.empty()) return whole;
  int align = 1;
  for (double grid : {o.wall_point_spacing(), o.free_point_spacing(),
                      static_cast<double>(std::max<uint32_t>(1, o.orientation_downsample()))}) {
    if (!(grid >= 1 && grid <= 64) || grid != std::floor(grid)) return whole;
    align = std::lcm(align, static_cast<int>(grid));
  }
  if (align > 256) return whole;
  // The box of what is known (wall or free), without images of its own (a 40 MP map's masks
  // took a third of its detail's time): each row from either end to its first known pixel.
  int left = gray.cols, right = -1, top = -1, bottom = -1;
  const int wall_below = static_cast<int>(o.wall_below());
  const int occupied_below = static_cast<int>(o.occupied_below());
  auto known = [&](uint8_t v) { return v < wall_below || v >= occupied_below; };
  for (int y = 0; y < gray.rows; ++y) {
    const uint8_t* row = gray.ptr<uint8_t>(y);
    int x0 = 0;
    while (x0 < gray.cols && !known(row[x0])) ++x0;
    if (x0 == gray.cols) continue;
    int x1 = gray.cols - 1;
    while (!known(row[x1])) --x1;
    left = std::min(left, x0);
    right = std::max(right, x1);
    if (top < 0) top = y;
    bottom = y;
  }
  if (right < 0) return whole;
  const cv::Rect box(left, top, right - left + 1, bottom - top + 1);
  const int margin = 64 + static_cast<int>(std::min<uint32_t>(
                              1024, o.orientation_box_blur() + o.orientation_gaussian_blur() +
                                        o.orientation_sobel_kernel() + o.free_erode_kernel() +
                                        o.free_median_blur()));
  const int x0 = std::max(0, (box.x - margin) / align * align);
  const int y0 = std::max(0, (box.y - margin) / align * align);
  const int x1 = std::min(gray.cols, box.x + box.width + margin);
  const int y1 = std::min(gray.rows, box.y + box.height + margin);
  const cv::Rect window(x0, y0, x1 - x0, y1 - y0);
  return window.area() > 0.8 * whole.area() ? whole : window;
}

// A drawing with a white surround does not say where the building ends: its outside is free
// space. Free space outside the convex hull of what is drawn (but for clutter, such as sensor
// noise in the white) is outside and becomes unknown, as in a map that has unknown space: its
// faces are not rooms and its open space was never seen. A room a crop cut opens onto that
// outside, but lies among walls: it stays, and the hull's edge is its frontier line. So does a
// notch of the building's outline, which no picture tells apart from a cut room.
void MarkOutside(const proto::InterpreterOptions& o, cv::Mat* gray) {
  cv::Mat drawn = gray->clone();
  RemoveClutter(o.clutter_max_extent() * std::max(gray->cols, gray->rows), o.occupied_below(),
                &drawn);
  std::vector<cv::Point> solid, hull;
  cv::findNonZero(drawn < static_cast<double>(o.occupied_below()), solid);
  if (solid.size() < 3) return;
  cv::convexHull(solid, hull);
  cv::Mat among_walls(gray->size(), CV_8U, cv::Scalar(0));
  cv::fillConvexPoly(among_walls, hull, cv::Scalar(255));
  gray->setTo(cv::Scalar(UnknownGray(o)), ~among_walls);
}

// Median distance of the open space from anything not open (walls, unknown), on a map whose
// clutter is already open: how many pixels its rooms and corridors span. 0 with no open space.
double OpenSpaceMedian(const cv::Mat& gray, uint32_t occupied_below) {
  const cv::Mat open = gray >= static_cast<double>(occupied_below);
  cv::Mat distance;
  cv::distanceTransform(open, distance, cv::DIST_L2, 3);
  // The median exactly, without a copy of every open pixel's distance (tens of MB on a large
  // map): the bin of 1/16 px that holds it, then the values of that bin alone.
  constexpr int kBinsPerPx = 16, kBins = 4096 * kBinsPerPx;
  auto bin = [](float d) { return std::min(kBins - 1, static_cast<int>(d * kBinsPerPx)); };
  std::vector<size_t> count(kBins, 0);
  size_t total = 0;
  for (int y = 0; y < distance.rows; ++y) {
    const uint8_t* inside = open.ptr<uint8_t>(y);
    const float* d = distance.ptr<float>(y);
    for (int x = 0; x < distance.cols; ++x) {
      if (inside[x]) ++count[bin(d[x])], ++total;
    }
  }
  if (total == 0) return 0;
  size_t rank = total / 2;  // the element nth_element would put in the middle
  int median_bin = 0;
  while (rank >= count[median_bin]) rank -= count[median_bin++];
  std::vector<float> values;
  values.reserve(count[median_bin]);
  for (int y = 0; y < distance.rows; ++y) {
    const uint8_t* inside = open.ptr<uint8_t>(y);
    const float* d = distance.ptr<float>(y);
    for (int x = 0; x < distance.cols; ++x) {
      if (inside[x] && bin(d[x]) == median_bin) values.push_back(d[x]);
    }
  }
  auto middle = values.begin() + static_cast<std::ptrdiff_t>(rank);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Every pixel made k x k; a drawing's segments move with it (pixel i's centre is k i + (k-1)/2).
MapImage Upsampled(const MapImage& map, uint32_t k, const proto::InterpreterOptions& o) {
  const double pixels = static_cast<double>(map.width) * map.height * k * k;
  if (pixels > static_cast<double>(o.max_pixels())) {
    throw Error(Error::Kind::kInput,
                "map " + std::to_string(map.width) + "x" + std::to_string(map.height) +
                    " upsampled " + std::to_string(k) + " times exceeds interpreter.max_pixels (" +
                    std::to_string(o.max_pixels()) + ")");
  }
  MapImage out;
  out.width = map.width * static_cast<int>(k);
  out.height = map.height * static_cast<int>(k);
  out.pixels.resize(static_cast<size_t>(out.width) * out.height);
  cv::Mat to(out.height, out.width, CV_8UC1, out.pixels.data());
  cv::resize(AsMat(map), to, to.size(), 0, 0, cv::INTER_NEAREST);
  const Transform to_read = BlockScaling(k);
  for (const Segment& s : map.drawn_walls) {
    out.drawn_walls.push_back({to_read.Apply(s.a), to_read.Apply(s.b)});
  }
  return out;
}

// Every d x d block made one pixel (the last row and column of blocks may be narrower): a wall
// if any of it is one (its darkest), else free if half of it is, else unknown; a drawing's
// segments move with it (pixel x of the map is x / d - (d - 1) / (2 d) of the pooled one).
MapImage Pooled(const MapImage& map, uint32_t d, const proto::InterpreterOptions& o) {
  MapImage out;
  const int n = static_cast<int>(d);
  out.width = (map.width + n - 1) / n;
  out.height = (map.height + n - 1) / n;
  out.pixels.resize(static_cast<size_t>(out.width) * out.height);
  const uint8_t unknown = static_cast<uint8_t>(UnknownGray(o));
  const int occupied_below = static_cast<int>(o.occupied_below());
  const int wall_below = static_cast<int>(o.wall_below());
  // A row of blocks at a time, reading the map's rows in memory order.
  std::vector<int> darkest(out.width), free(out.width);
  for (int by = 0; by < out.height; ++by) {
    std::fill(darkest.begin(), darkest.end(), 255);
    std::fill(free.begin(), free.end(), 0);
    const int y1 = std::min(map.height, (by + 1) * n);
    for (int y = by * n; y < y1; ++y) {
      const uint8_t* row = map.pixels.data() + static_cast<size_t>(y) * map.width;
      for (int bx = 0, x = 0; bx < out.width; ++bx) {
        int dark = darkest[bx], open = 0;
        for (const int x1 = std::min(map.width, x + n); x < x1; ++x) {
          dark = std::min<int>(dark, row[x]);
          open += row[x] >= occupied_below;
        }
        darkest[bx] = dark;
        free[bx] += open;
      }
    }
    for (int bx = 0; bx < out.width; ++bx) {
      const int count = (y1 - by * n) * (std::min(map.width, (bx + 1) * n) - bx * n);
      out.pixels[static_cast<size_t>(by) * out.width + bx] = darkest[bx] < wall_below
                                                                 ? static_cast<uint8_t>(darkest[bx])
                                                             : 2 * free[bx] >= count ? uint8_t{255}
                                                                                     : unknown;
    }
  }
  Transform to_read;
  Invert(BlockScaling(d), &to_read);
  for (const Segment& s : map.drawn_walls) {
    out.drawn_walls.push_back({to_read.Apply(s.a), to_read.Apply(s.b)});
  }
  return out;
}

// How far a reading goes: the map's detail alone (DetailOf: no lines, no arrangement), or all.
enum class Reading { kDetail, kWhole };

void CheckSize(const MapImage& map) {
  if (map.width <= 0 || map.height <= 0 ||
      map.pixels.size() != static_cast<size_t>(map.width) * map.height) {
    throw Error(Error::Kind::kInput, "map image has inconsistent size");
  }
}

// A map mostly unknown (a fixed-size grid a robot mapped a corner of) is read in the window of
// what it shows (KnownWindow); every result is in the map's own coordinates, as if read whole.
Arrangement InterpretWindow(const MapImage& map, const cv::Rect& window,
                            const proto::InterpreterOptions& o, Reading reading) {
  Arrangement arrangement;
  arrangement.image_width = map.width;
  arrangement.image_height = map.height;
  const cv::Mat whole = AsMat(map);
  const cv::Point at = window.tl();
  const cv::Size size(map.width, map.height);
  const double outside = static_cast<double>(whole.total()) - static_cast<double>(window.area());
  cv::Mat gray = whole(window);
  // The map's own pixels stay as they are: a step that changes pixels changes a copy.
  bool owned = false;
  auto own = [&] {
    if (!owned) gray = gray.clone(), owned = true;
  };
  // Whether it is a drawing on white is the map's own property: the unknown a fill becomes
  // (solid furniture, say) does not make it a map with unknown space.
  const bool drawing = o.drawing_outside() && !HasUnknown(gray, o, outside);
  // A fill becomes unknown, so that the rooms it borders are closed by frontier lines, as with
  // unknown space around them.
  if (o.fill_depth_px() > 0) {
    const cv::Mat fill = SolidFill(o.fill_depth_px(), o, gray);
    if (!fill.empty()) {
      own();
      gray.setTo(cv::Scalar(UnknownGray(o)), fill);
    }
  }
  if (drawing) {
    own();
    MarkOutside(o, &gray);
  }
  if (reading == Reading::kWhole) {
    arrangement.free_points = SampleFreePoints(gray, o.occupied_below(), o.free_point_spacing(),
                                               o.free_point_margin(), at, size);
  }
  if (o.clutter_max_extent() > 0) {
    own();
    RemoveClutter(o.clutter_max_extent() * std::max(map.width, map.height), o.occupied_below(),
                  &gray);
  }
  arrangement.detail.read_pixels = static_cast<double>(window.area());
  if (o.upsample_open_space_px() > 0 || o.downsample_open_space_px() > 0) {
    arrangement.detail.open_space_median_px = OpenSpaceMedian(gray, o.occupied_below());
  }
  if (reading == Reading::kDetail) return arrangement;
  std::vector<WallPixel> wall_pixels = WallPixels(gray, o.wall_below(), at);
  arrangement.wall_points =
      SampleWallPoints(wall_pixels, map.width, map.height, o.wall_point_spacing());
  if (wall_pixels.empty()) return arrangement;

  // A drawing's wall segments (none for raster maps, or when none of a drawing's segments is
  // drawn as a wall: then it is read as any raster).
  const std::vector<Segment> drawn_walls = WallSegments(map.drawn_walls, gray, o.wall_below());

  if (!drawn_walls.empty()) {
    arrangement.orientations_deg = DrawnOrientations(drawn_walls, o);
  } else {
    // On the whole map's extent: its downsampling's cells depend on the image's size.
    cv::Mat extent = gray;
    if (window.size() != whole.size()) {
      extent = cv::Mat(whole.size(), CV_8UC1, cv::Scalar(255));
      gray.copyTo(extent(window));
    }
    arrangement.orientations_deg = DominantOrientations(extent, o);
    if (!arrangement.orientations_deg.empty() && o.orientation_refine_deg() > 0) {
      if (o.manhattan()) {
        const double refined = RefineOrientation(wall_pixels, arrangement.orientations_deg[0],
                                                 o.orientation_refine_deg(), true);
        arrangement.orientations_deg = WithPerpendicular(std::fmod(refined + 180.0, 180.0));
      } else {
        for (double& angle : arrangement.orientations_deg) {
          angle = std::fmod(
              RefineOrientation(wall_pixels, angle, o.orientation_refine_deg(), false) + 360.0,
              180.0);
        }
      }
    }
  }
  // Line detection is the wall pixels' last use: they are moved, not copied (every wall pixel
  // of the map, frontier lines on or off).
  std::vector<WallPixel> line_pixels = std::move(wall_pixels);
  if (o.frontier_lines() && drawn_walls.empty()) {
    const std::vector<WallPixel> frontier = FrontierPixels(gray, o, at);
    line_pixels.insert(line_pixels.end(), frontier.begin(), frontier.end());
  }
  arrangement.lines =
      DetectLines(line_pixels, drawn_walls, map.width, map.height, arrangement.orientations_deg, o);
  if (arrangement.lines.size() < 4) return arrangement;  // cannot enclose a region

  const cv::Mat distance = NormalizedDistanceImage(gray, o);
  const double radius = o.prune_edge_radius(), threshold = o.prune_distance_threshold();
  const internal::Subdivision subdivision =
      internal::BuildSubdivision(arrangement.lines, [&](const Segment& edge) {
        return MeanDistanceAlong(distance, edge, radius, at) > threshold;
      });

  std::vector<int> kept_index(subdivision.faces.size(), -1);
  double kept_area = 0;
  for (size_t i = 0; i < subdivision.faces.size(); ++i) {
    const Polygon& polygon = subdivision.faces[i];
    if (polygon.size() < 3) continue;
    const std::vector<Polygon>& holes = subdivision.holes[i];
    const double face_occupancy = FaceOccupancy(polygon, holes, gray, o.occupied_below(), at, size);
    if (face_occupancy >= o.max_face_occupancy()) continue;
    Face face;
    face.polygon = polygon;
    face.holes = holes;
    face.area = SignedArea(polygon);
    for (const Polygon& hole : holes) face.area -= SignedArea(hole);
    if (!(face.area > 0)) continue;
    face.occupancy = face_occupancy;
    face.ombb = internal::OrientedMinimumBoundingBox(polygon);
    face.open_sides = OpenSides(face.ombb, gray, o, at);
    // The vertex mean of a face around an island most likely falls in the island, where no
    // face could be associated with it: such a face always gets a point of its own.
    const bool interior =
        o.center() == proto::InterpreterOptions::INTERIOR_POINT || !face.holes.empty();
    face.center = interior ? InteriorPoint(face) : VertexMean(polygon);
    kept_index[i] = static_cast<int>(arrangement.faces.size());
    kept_area += face.area;
    arrangement.faces.push_back(std::move(face));
  }
  for (Face& face : arrangement.faces) face.area_weight = face.area / kept_area;
  for (const internal::SubdivisionEdge& edge : subdivision.edges) {
    arrangement.walls.push_back(edge.segment);
    const int l = edge.left >= 0 ? kept_index[edge.left] : -1;
    const int r = edge.right >= 0 ? kept_index[edge.right] : -1;
    if (l >= 0 && r >= 0 && l != r) {
      arrangement.faces[l].neighbors.push_back(r);
      arrangement.faces[r].neighbors.push_back(l);
    }
  }
  for (Face& face : arrangement.faces) {
    std::sort(face.neighbors.begin(), face.neighbors.end());
    face.neighbors.erase(std::unique(face.neighbors.begin(), face.neighbors.end()),
                         face.neighbors.end());
  }
  return arrangement;
}

Arrangement InterpretAsRead(const MapImage& map, const proto::InterpreterOptions& o) {
  return InterpretWindow(map, KnownWindow(map, AsMat(map), o), o, Reading::kWhole);
}

}  // namespace

ReadingScale ReadingScaleOf(const proto::InterpreterOptions& o) {
  return {std::max<uint32_t>(1, o.upsampling()), std::max<uint32_t>(1, o.downsampling()),
          std::max<uint32_t>(1, o.source_pooling()),
          std::max<uint32_t>(1, o.destination_pooling())};
}

Arrangement Interpret(const MapImage& map, const proto::InterpreterOptions& o) {
  const uint32_t up = std::max<uint32_t>(1, o.upsampling());
  const uint32_t down = std::max<uint32_t>(1, o.downsampling());
  CheckSize(map);
  if (up > 1) return InterpretAsRead(Upsampled(map, up, o), o);
  if (down > 1) return InterpretAsRead(Pooled(map, down, o), o);
  return InterpretAsRead(map, o);
}

MapDetail DetailOf(const MapImage& map, const proto::InterpreterOptions& o) {
  CheckSize(map);
  const cv::Rect known = KnownWindow(map, AsMat(map), o);
  const double window = known.area();
  if (window <= kDetailPreviewPixels) {
    return InterpretWindow(map, known, o, Reading::kDetail).detail;
  }
  const auto p = static_cast<uint32_t>(std::ceil(std::sqrt(window / kDetailPreviewPixels)));
  const MapImage preview = Pooled(map, p, o);
  MapDetail detail =
      InterpretWindow(preview, KnownWindow(preview, AsMat(preview), o), o, Reading::kDetail).detail;
  detail.open_space_median_px *= p;
  detail.read_pixels = window;
  return detail;
}

FirstLook LookAt(const MapImage& map, const proto::InterpreterOptions& as_given) {
  constexpr double kReadAtOncePixels = 1 << 22;
  FirstLook look;
  if (static_cast<double>(map.width) * map.height > kReadAtOncePixels ||
      !ReadingScaleOf(as_given).AsIs()) {
    look.detail = DetailOf(map, as_given);
  } else {
    look.arrangement = Interpret(map, as_given);
    look.detail = look.arrangement->detail;
  }
  return look;
}

namespace {

// How many times more the map of median `finer` is pooled than the pair (read `down` times):
// as many times as its rooms are larger in pixels than the other map's (median `coarser`),
// keeping its own at least downsample_open_space_px.
uint32_t OwnPooling(double finer, double coarser, uint32_t down,
                    const proto::InterpreterOptions& o) {
  if (!(coarser > 0) || !(finer >= 2 * coarser) || !(o.downsample_open_space_px() > 0)) return 1;
  const double e = std::min({std::floor(finer / coarser),
                             std::floor(finer / down / o.downsample_open_space_px()),
                             std::floor(double{kMaxDownsampling} / down)});
  return static_cast<uint32_t>(std::max(1.0, e));
}

}  // namespace

ReadingScale PairReading(const MapDetail& src, const MapDetail& dst,
                         const proto::InterpreterOptions& o) {
  const double m = std::min(src.open_space_median_px, dst.open_space_median_px);
  ReadingScale scale = ReadingScaleOf(o);
  // What the options set above 1 stays as set, and rules out what cannot go with it.
  const bool set = scale.up > 1 || scale.down > 1;
  const bool pooled_alone = scale.src_pool > 1 || scale.dst_pool > 1;
  if (!set && !pooled_alone && o.upsampling() == 0 && o.upsample_open_space_px() > 0 && m > 0) {
    scale.up = static_cast<uint32_t>(
        std::clamp(std::floor(o.upsample_open_space_px() / m), 1.0, double{kMaxUpsampling}));
    const double read = std::max(src.read_pixels, dst.read_pixels);
    while (scale.up > 1 &&
           static_cast<double>(scale.up) * scale.up * read > o.upsample_max_pixels()) {
      --scale.up;
    }
  }
  if (!set && o.downsampling() == 0 && o.downsample_open_space_px() > 0 && scale.up == 1) {
    scale.down = static_cast<uint32_t>(
        std::clamp(std::floor(m / o.downsample_open_space_px()), 1.0, double{kMaxDownsampling}));
  }
  if (scale.up == 1) {
    const double s = src.open_space_median_px, d = dst.open_space_median_px;
    if (o.source_pooling() == 0) scale.src_pool = OwnPooling(s, d, scale.down, o);
    if (o.destination_pooling() == 0) scale.dst_pool = OwnPooling(d, s, scale.down, o);
  }
  return scale;
}

proto::AlignOptions ReadingOptions(const proto::AlignOptions& options, ReadingScale scale) {
  proto::AlignOptions out = options;
  proto::InterpreterOptions& in = *out.mutable_interpreter();
  in.set_upsampling(scale.up);
  in.set_downsampling(scale.down);
  in.set_source_pooling(scale.src_pool);
  in.set_destination_pooling(scale.dst_pool);
  if (scale.up > 1) {
    out.mutable_refinement()->set_agreement_px(options.refinement().agreement_px() * scale.up);
    out.mutable_refinement()->set_structure_px(options.refinement().structure_px() * scale.up);
  }
  if (scale.src_pool != scale.dst_pool) {
    // A similarity s of the maps' pixels is s * src_pool / dst_pool of the pixels read.
    const double k = static_cast<double>(scale.src_pool) / scale.dst_pool;
    proto::HypothesizerOptions& h = *out.mutable_hypothesizer();
    h.set_min_scale(std::max(0.001, h.min_scale() * k));
    h.set_max_scale(std::min(1000.0, h.max_scale() * k));
  }
  return out;
}

proto::AlignOptions WindowAboutOpenSpace(const proto::AlignOptions& options, const MapDetail& src,
                                         const MapDetail& dst) {
  const double t = options.hypothesizer().open_space_scale_ratio();
  if (!(t > 0) || !(src.open_space_median_px > 0) || !(dst.open_space_median_px > 0)) {
    return options;
  }
  const double r = dst.open_space_median_px / src.open_space_median_px;
  if (r <= t && r >= 1 / t) return options;
  proto::AlignOptions out = options;
  proto::HypothesizerOptions& h = *out.mutable_hypothesizer();
  h.set_min_scale(std::max(0.001, std::min(h.min_scale(), r / 2)));
  h.set_max_scale(std::min(1000.0, std::max(h.max_scale(), 2 * r)));
  return out;
}

proto::AlignOptions PairOptions(const proto::AlignOptions& options, const MapDetail& src,
                                const MapDetail& dst) {
  return ReadingOptions(WindowAboutOpenSpace(options, src, dst),
                        PairReading(src, dst, options.interpreter()));
}

namespace {

// Map pixel x of one map of the pair is read as pixel A x.
Transform ToReadPixels(ReadingScale scale, uint32_t pool) {
  Transform a = BlockScaling(scale.up);
  if (scale.down * pool > 1) Invert(BlockScaling(scale.down * pool), &a);
  return a;
}

}  // namespace

Transform InMapPixels(const Transform& t, ReadingScale scale) {
  if (scale.AsIs()) return t;
  // In map pixels, t is A_dst^-1 t A_src.
  Transform from_dst_read;
  Invert(ToReadPixels(scale, scale.dst_pool), &from_dst_read);
  return Compose(from_dst_read, Compose(t, ToReadPixels(scale, scale.src_pool)));
}

Transform InReadPixels(const Transform& t, ReadingScale scale) {
  if (scale.AsIs()) return t;
  Transform from_src_read;
  Invert(ToReadPixels(scale, scale.src_pool), &from_src_read);
  return Compose(ToReadPixels(scale, scale.dst_pool), Compose(t, from_src_read));
}

}  // namespace mapalign
