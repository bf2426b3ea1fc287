#include "svg_raster.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

namespace mapalign::svg_internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Stroke pieces are filled in batches of about this many edges: the union of a batch is one
// nonzero fill (every piece is oriented alike), batches are OR-ed into the mask, and memory
// stays small whatever the number of segments.
constexpr size_t kStrokeBatchEdges = 4096;
// Round joins and caps of absurdly wide strokes may stray a little more than the tolerance.
constexpr int kMaxCirclePoints = 1024;

// Clamps to [lo, hi] in double before converting, so that far-away coordinates cannot overflow.
int ClampToInt(double v, int lo, int hi) {
  if (!(v > lo)) return lo;
  if (!(v < hi)) return hi;
  return static_cast<int>(v);
}

double SignedArea2(const std::vector<Point>& ring) {
  double sum = 0;
  for (size_t i = 0, n = ring.size(); i < n; ++i) {
    const Point& a = ring[i];
    const Point& b = ring[(i + 1) % n];
    sum += a.x * b.y - b.x * a.y;
  }
  return sum;
}

std::vector<Point> Circle(Point center, double radius, double tolerance) {
  int n = 8;
  if (radius > tolerance) {
    const double step = 2 * std::acos(1 - tolerance / radius);
    n = std::clamp(static_cast<int>(std::ceil(2 * kPi / step)), 8, kMaxCirclePoints);
  }
  std::vector<Point> ring(n);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    ring[i] = {center.x + radius * std::cos(a), center.y + radius * std::sin(a)};
  }
  return ring;
}

// Collects stroke pieces, oriented alike, and fills them batch by batch into the mask.
class PieceSink {
 public:
  PieceSink(const Window& window, PaintBudget* budget, std::vector<float>* mask)
      : window_(window), budget_(budget), mask_(mask) {}

  void Add(std::vector<Point> ring) {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    for (const Point& p : ring) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
    // A closed ring adds no winding outside its bounding box.
    if (x1 < window_.x0 - 1 || x0 > window_.x1 || y1 < window_.y0 - 1 || y0 > window_.y1) return;
    const double area = SignedArea2(ring);
    if (!(std::abs(area) > 0)) return;
    if (area < 0) std::reverse(ring.begin(), ring.end());
    budget_->Take(ring.size());
    filler_.AddRing(ring);
    if (filler_.edge_count() >= kStrokeBatchEdges) Flush();
  }

  void Flush() { filler_.Fill(FillRule::kNonZero, window_, budget_, mask_); }

 private:
  Window window_;
  PaintBudget* budget_;
  std::vector<float>* mask_;
  ScanlineFiller filler_;
};

Point Add(Point p, Point d, double s) { return {p.x + d.x * s, p.y + d.y * s}; }

}  // namespace

void PaintBudget::Take(uint64_t operations) {
  if (operations > max_ - used_) {
    throw SvgError("painting the drawing takes more than " + std::to_string(max_) +
                   " pixel operations (too many large or overlapping elements)");
  }
  used_ += operations;
}

Window BoundsWindow(const std::vector<Subpath>& subpaths, double margin, int width, int height) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Subpath& s : subpaths) {
    for (const Point& p : s.points) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
  }
  Window w;
  if (!(x0 <= x1)) return w;
  w.x0 = ClampToInt(std::floor(x0 - margin) - 1, 0, width);
  w.x1 = ClampToInt(std::ceil(x1 + margin) + 2, 0, width);
  w.y0 = ClampToInt(std::floor(y0 - margin) - 1, 0, height);
  w.y1 = ClampToInt(std::ceil(y1 + margin) + 2, 0, height);
  return w;
}

void ScanlineFiller::AddRing(const std::vector<Point>& ring) {
  for (size_t i = 0, n = ring.size(); i < n; ++i) {
    const Point& a = ring[i];
    const Point& b = ring[(i + 1) % n];
    if (a.y == b.y) continue;  // horizontal edges cross no scanline
    const bool down = a.y < b.y;
    const Point& top = down ? a : b;
    const Point& bottom = down ? b : a;
    edges_.push_back(
        {top.x, top.y, (bottom.x - top.x) / (bottom.y - top.y), bottom.y, down ? 1 : -1});
  }
}

void ScanlineFiller::Fill(FillRule rule, const Window& window, PaintBudget* budget,
                          std::vector<float>* mask) {
  // Pixel (c, r) is the square [c - 0.5, c + 0.5) x [r - 0.5, r + 0.5). Each row is sampled on
  // kSubScanlines lines; on each, the inside intervals add their exact overlap with every pixel
  // (the ends directly, the pixels between through a running sum).
  constexpr int kSubScanlines = 16;
  constexpr double kWeight = 1.0 / kSubScanlines;
  struct Span {
    int row_begin, row_end;
    size_t edge;
  };
  std::vector<Span> spans;
  spans.reserve(edges_.size());
  for (size_t i = 0; i < edges_.size(); ++i) {
    const Edge& e = edges_[i];
    const int b = ClampToInt(std::floor(e.y_top + 0.5), window.y0, window.y1);
    const int end = ClampToInt(std::floor(e.y_bottom + 0.5) + 1, window.y0, window.y1);
    if (b < end) spans.push_back({b, end, i});
  }
  std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) {
    return a.row_begin != b.row_begin ? a.row_begin < b.row_begin : a.edge < b.edge;
  });
  const int width = window.width();
  // direct[i]: coverage of pixel x0 + i; delta[i]: change of the running coverage there.
  std::vector<double> direct(static_cast<size_t>(width) + 1), delta(static_cast<size_t>(width) + 1);
  std::vector<Span> active;
  std::vector<std::pair<double, int>> crossings;
  int touched_begin = width, touched_end = 0;  // the pixels of this row written to
  auto add_interval = [&](double from, double to) {
    // Shifted so that pixel i of the window is [i, i + 1).
    const double u = std::clamp(from + 0.5 - window.x0, 0.0, double(width));
    const double v = std::clamp(to + 0.5 - window.x0, 0.0, double(width));
    if (!(u < v)) return;
    const int cu = static_cast<int>(u), cv = static_cast<int>(v);
    touched_begin = std::min(touched_begin, cu);
    touched_end = std::max(touched_end, std::min(cv + 1, width));
    if (cu == cv) {
      direct[cu] += (v - u) * kWeight;
      return;
    }
    direct[cu] += (cu + 1 - u) * kWeight;
    direct[cv] += (v - cv) * kWeight;
    delta[cu + 1] += kWeight;
    delta[cv] -= kWeight;
  };
  size_t next = 0;
  int row = spans.empty() ? window.y1 : spans.front().row_begin;
  while (row < window.y1 && (next < spans.size() || !active.empty())) {
    if (active.empty() && spans[next].row_begin > row) row = spans[next].row_begin;
    while (next < spans.size() && spans[next].row_begin <= row) active.push_back(spans[next++]);
    active.erase(std::remove_if(active.begin(), active.end(),
                                [row](const Span& s) { return s.row_end <= row; }),
                 active.end());
    touched_begin = width, touched_end = 0;
    for (int k = 0; k < kSubScanlines; ++k) {
      const double y = row - 0.5 + (k + 0.5) * kWeight;
      crossings.clear();
      for (const Span& s : active) {
        const Edge& e = edges_[s.edge];
        if (e.y_top <= y && y < e.y_bottom) {
          crossings.emplace_back(e.x_top + (y - e.y_top) * e.slope, e.winding);
        }
      }
      std::sort(crossings.begin(), crossings.end());
      int winding = 0;
      double start = 0;
      for (const auto& [x, w] : crossings) {
        const bool was_inside = rule == FillRule::kNonZero ? winding != 0 : (winding & 1) != 0;
        winding += w;
        const bool inside = rule == FillRule::kNonZero ? winding != 0 : (winding & 1) != 0;
        if (!was_inside && inside) start = x;
        if (was_inside && !inside) add_interval(start, x);
      }
    }
    const int touched = std::max(0, touched_end - touched_begin);
    // A crossing costs several pixel writes: it is computed, tested and sorted on 16 lines.
    budget->Take(4 * kSubScanlines * active.size() + static_cast<uint64_t>(touched));
    float* line = mask->data() + static_cast<size_t>(row - window.y0) * width;
    double running = 0;
    for (int i = touched_begin; i < touched_end; ++i) {
      running += delta[i];
      const auto coverage = static_cast<float>(std::clamp(running + direct[i], 0.0, 1.0));
      line[i] = std::max(line[i], coverage);
      direct[i] = delta[i] = 0;
    }
    if (touched_end < width + 1) direct[touched_end] = delta[touched_end] = 0;
    ++row;
  }
  edges_.clear();
}

void StrokeSubpaths(const std::vector<Subpath>& subpaths, const StrokeStyle& style,
                    double tolerance_px, const Window& window, PaintBudget* budget,
                    std::vector<float>* mask) {
  const double hw = style.width_px / 2;
  PieceSink sink(window, budget, mask);
  std::vector<Point> points;
  for (const Subpath& subpath : subpaths) {
    points.clear();
    for (const Point& p : subpath.points) {
      if (points.empty() || std::hypot(p.x - points.back().x, p.y - points.back().y) > 1e-9) {
        points.push_back(p);
      }
    }
    if (subpath.closed && points.size() > 1 &&
        std::hypot(points.front().x - points.back().x, points.front().y - points.back().y) <=
            1e-9) {
      points.pop_back();
    }
    const size_t m = points.size();
    if (m == 0) continue;
    if (m == 1) {
      // A zero-length subpath shows only its caps.
      if (subpath.closed) continue;
      const Point p = points[0];
      if (style.cap == LineCap::kRound) sink.Add(Circle(p, hw, tolerance_px));
      if (style.cap == LineCap::kSquare) {
        sink.Add({{p.x - hw, p.y - hw},
                  {p.x + hw, p.y - hw},
                  {p.x + hw, p.y + hw},
                  {p.x - hw, p.y + hw}});
      }
      continue;
    }
    const bool closed = subpath.closed;
    const size_t segment_count = closed ? m : m - 1;
    auto direction = [&](size_t i) {  // of segment i, from points[i] to points[i + 1]
      const Point a = points[i], b = points[(i + 1) % m];
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      return Point{(b.x - a.x) / len, (b.y - a.y) / len};
    };
    for (size_t i = 0; i < segment_count; ++i) {
      const Point a = points[i], b = points[(i + 1) % m];
      const Point d = direction(i);
      const Point n{-d.y, d.x};
      sink.Add({Add(a, n, hw), Add(b, n, hw), Add(b, n, -hw), Add(a, n, -hw)});
    }
    // Joins at the inner vertices, and at the start of a closed subpath.
    for (size_t v = closed ? 0 : 1; v < (closed ? m : m - 1); ++v) {
      const Point p = points[v];
      const Point d1 = direction((v + segment_count - 1) % segment_count), d2 = direction(v);
      const double cross = d1.x * d2.y - d1.y * d2.x, dot = d1.x * d2.x + d1.y * d2.y;
      if (std::abs(cross) < 1e-12 && dot > 0) continue;  // straight on: nothing sticks out
      if (style.join == LineJoin::kRound) {
        sink.Add(Circle(p, hw, tolerance_px));
        continue;
      }
      const double outer = cross > 0 ? -1 : 1;
      const Point n1{-d1.y, d1.x}, n2{-d2.y, d2.x};
      const Point a = Add(p, n1, outer * hw), b = Add(p, n2, outer * hw);
      const double ratio2 = 2 / std::max(1 + dot, 1e-300);  // (miter length / width)^2
      if (style.join == LineJoin::kMiter && 1 + dot > 1e-12 &&
          ratio2 <= style.miter_limit * style.miter_limit) {
        const double k = outer * hw / (1 + dot);
        sink.Add({p, a, {p.x + (n1.x + n2.x) * k, p.y + (n1.y + n2.y) * k}, b});
      } else {
        sink.Add({p, a, b});
      }
    }
    if (!closed) {
      for (int end = 0; end < 2; ++end) {
        const Point p = end == 0 ? points[0] : points[m - 1];
        Point d = end == 0 ? direction(0) : direction(m - 2);
        if (end == 0) d = {-d.x, -d.y};  // pointing out of the subpath
        if (style.cap == LineCap::kRound) sink.Add(Circle(p, hw, tolerance_px));
        if (style.cap == LineCap::kSquare) {
          const Point n{-d.y, d.x};
          const Point q = Add(p, d, hw);
          sink.Add({Add(p, n, hw), Add(q, n, hw), Add(q, n, -hw), Add(p, n, -hw)});
        }
      }
    }
  }
  sink.Flush();
}

void BlendMask(const std::vector<float>& mask, const Window& window, double gray, double alpha,
               int image_width, std::vector<uint8_t>* image) {
  std::array<uint8_t, 256> blended;
  for (int v = 0; v < 256; ++v) {
    blended[v] = static_cast<uint8_t>(std::clamp(std::lround(v + (gray - v) * alpha), 0L, 255L));
  }
  const int width = window.width();
  for (int row = window.y0; row < window.y1; ++row) {
    const float* m = mask.data() + static_cast<size_t>(row - window.y0) * width;
    uint8_t* out = image->data() + static_cast<size_t>(row) * image_width + window.x0;
    for (int c = 0; c < width; ++c) {
      if (m[c] >= 1) {
        out[c] = blended[out[c]];
      } else if (m[c] > 0) {
        const double a = alpha * m[c];
        out[c] =
            static_cast<uint8_t>(std::clamp(std::lround(out[c] + (gray - out[c]) * a), 0L, 255L));
      }
    }
  }
}

}  // namespace mapalign::svg_internal
