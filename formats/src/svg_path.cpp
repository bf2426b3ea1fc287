#include "svg_path.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

namespace mapalign::svg_internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Below this, tolerances would only multiply the pieces; options validation keeps it larger.
constexpr double kMinTolerancePx = 1e-4;

Point Lerp(Point a, Point b, double t) { return {a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t}; }
double Norm(double x, double y) { return std::hypot(x, y); }

// Pieces of a uniform split of an arc of angle `sweep` on a curve of radius at most `radius`
// so that no chord strays more than `tolerance` from it.
double ArcPieces(double sweep, double radius, double tolerance) {
  if (!(radius > tolerance)) return 1;
  const double step = 2 * std::acos(1 - tolerance / radius);
  return std::max(1.0, std::ceil(std::abs(sweep) / step));
}

// Largest singular value of the 2x2 matrix [a b; c d].
double MaxSingularValue(double a, double b, double c, double d) {
  const double frobenius2 = a * a + b * b + c * c + d * d;
  const double det = a * d - b * c;
  const double disc = std::max(0.0, frobenius2 * frobenius2 - 4 * det * det);
  return std::sqrt((frobenius2 + std::sqrt(disc)) / 2);
}

}  // namespace

void SegmentBudget::Take(double count) {
  if (!(count <= static_cast<double>(max_ - used_))) {
    throw SvgError("the drawing flattens into more than " + std::to_string(max_) +
                   " segments (formats.svg_max_segments)");
  }
  used_ += static_cast<uint64_t>(count);
}

PathBuilder::PathBuilder(const Transform& user_to_raster, double tolerance_px,
                         SegmentBudget* budget)
    : user_to_raster_(user_to_raster),
      tolerance_(std::isfinite(tolerance_px) ? std::max(tolerance_px, kMinTolerancePx) : 0.25),
      budget_(budget) {}

void PathBuilder::EmitRaster(Point raster) {
  if (!(std::abs(raster.x) <= kMaxRasterCoordinate && std::abs(raster.y) <= kMaxRasterCoordinate)) {
    throw SvgError(std::isfinite(raster.x) && std::isfinite(raster.y)
                       ? "coordinate lies too far outside the drawing (beyond 1e9 px)"
                       : "coordinate is not finite");
  }
  subpaths_.back().points.push_back(raster);
}

void PathBuilder::StartIfNeeded() {
  // After a closepath, drawing goes on from the closed subpath's start, as a new subpath.
  if (open_) return;
  subpaths_.emplace_back();
  open_ = true;
  subpath_start_ = current_;
  EmitRaster(ToRaster(current_));
}

void PathBuilder::MoveTo(Point p) {
  subpaths_.emplace_back();
  open_ = true;
  current_ = subpath_start_ = p;
  EmitRaster(ToRaster(p));
}

void PathBuilder::LineTo(Point p) {
  StartIfNeeded();
  budget_->Take(1);
  current_ = p;
  EmitRaster(ToRaster(p));
}

void PathBuilder::QuadTo(Point control, Point p) {
  StartIfNeeded();
  const Point p0 = ToRaster(current_), p1 = ToRaster(control), p2 = ToRaster(p);
  // The chord of a piece of parameter length h strays at most |p0 - 2 p1 + p2| h^2 / 4.
  const double d = Norm(p0.x - 2 * p1.x + p2.x, p0.y - 2 * p1.y + p2.y);
  const double pieces = std::max(1.0, std::ceil(std::sqrt(d / (4 * tolerance_))));
  budget_->Take(pieces);
  const int n = static_cast<int>(pieces);
  for (int i = 1; i <= n; ++i) {
    const double t = i == n ? 1.0 : static_cast<double>(i) / n;
    EmitRaster(i == n ? p2 : Lerp(Lerp(p0, p1, t), Lerp(p1, p2, t), t));
  }
  current_ = p;
}

void PathBuilder::CubicTo(Point control1, Point control2, Point p) {
  StartIfNeeded();
  const Point p0 = ToRaster(current_), p1 = ToRaster(control1), p2 = ToRaster(control2),
              p3 = ToRaster(p);
  // |B''| <= 6 max(|p0 - 2 p1 + p2|, |p1 - 2 p2 + p3|); a chord strays at most |B''| h^2 / 8.
  const double m = std::max(Norm(p0.x - 2 * p1.x + p2.x, p0.y - 2 * p1.y + p2.y),
                            Norm(p1.x - 2 * p2.x + p3.x, p1.y - 2 * p2.y + p3.y));
  const double pieces = std::max(1.0, std::ceil(std::sqrt(0.75 * m / tolerance_)));
  budget_->Take(pieces);
  const int n = static_cast<int>(pieces);
  for (int i = 1; i <= n; ++i) {
    if (i == n) {
      EmitRaster(p3);
      break;
    }
    const double t = static_cast<double>(i) / n, s = 1 - t;
    const double b0 = s * s * s, b1 = 3 * s * s * t, b2 = 3 * s * t * t, b3 = t * t * t;
    EmitRaster({b0 * p0.x + b1 * p1.x + b2 * p2.x + b3 * p3.x,
                b0 * p0.y + b1 * p1.y + b2 * p2.y + b3 * p3.y});
  }
  current_ = p;
}

void PathBuilder::ArcTo(double rx, double ry, double x_axis_rotation_deg, bool large_arc,
                        bool sweep, Point p) {
  // SVG 1.1 appendix F.6.5-F.6.6, computed on the radii-normalized ellipse so that huge radii
  // neither overflow nor lose the small arc's direction.
  const Point start = current_;
  if (start.x == p.x && start.y == p.y) return;  // SVG: the arc is omitted
  rx = std::abs(rx), ry = std::abs(ry);
  if (rx == 0 || ry == 0) {
    LineTo(p);
    return;
  }
  StartIfNeeded();
  const double phi = x_axis_rotation_deg * kPi / 180.0;
  const double cos_phi = std::cos(phi), sin_phi = std::sin(phi);
  const double hx = (start.x - p.x) / 2, hy = (start.y - p.y) / 2;
  const double x1 = cos_phi * hx + sin_phi * hy, y1 = -sin_phi * hx + cos_phi * hy;
  double ux = x1 / rx, uy = y1 / ry;  // the start point on the unit circle, before correction
  double lambda = ux * ux + uy * uy;
  if (!std::isfinite(lambda)) throw SvgError("arc is not finite");
  if (lambda < 1e-24) {
    // The radius is over 1e12 times the chord: the small arc is a straight line, and the large
    // one a circle far larger than any drawing.
    if (large_arc) throw SvgError("arc radius is too large to flatten");
    LineTo(p);
    return;
  }
  if (lambda > 1) {
    const double root = std::sqrt(lambda);
    rx *= root, ry *= root, ux /= root, uy /= root;
    lambda = 1;
  }
  double coef = std::sqrt(std::max(0.0, (1 - lambda) / lambda));
  if (large_arc == sweep) coef = -coef;
  // Center in the normalized frame: (coef * uy, -coef * ux); the endpoints relative to it.
  const double cx_n = coef * uy, cy_n = -coef * ux;
  const double theta1 = std::atan2(uy - cy_n, ux - cx_n);
  double delta = std::atan2(-uy - cy_n, -ux - cx_n) - theta1;
  if (sweep && delta < 0) delta += 2 * kPi;
  if (!sweep && delta > 0) delta -= 2 * kPi;
  const double cx = cos_phi * cx_n * rx - sin_phi * cy_n * ry + (start.x + p.x) / 2;
  const double cy = sin_phi * cx_n * rx + cos_phi * cy_n * ry + (start.y + p.y) / 2;

  // The ellipse in raster space is the image of the unit circle under L * R(phi) * diag(rx, ry).
  const auto& m = user_to_raster_.m;
  const double a = (m[0] * cos_phi + m[1] * sin_phi) * rx,
               b = (-m[0] * sin_phi + m[1] * cos_phi) * ry;
  const double c = (m[3] * cos_phi + m[4] * sin_phi) * rx,
               d = (-m[3] * sin_phi + m[4] * cos_phi) * ry;
  const double radius = MaxSingularValue(a, b, c, d);
  if (!std::isfinite(radius) || !std::isfinite(cx) || !std::isfinite(cy)) {
    throw SvgError("arc is not finite");
  }
  const double pieces = ArcPieces(delta, radius, tolerance_);
  budget_->Take(pieces);
  const int n = static_cast<int>(pieces);
  for (int i = 1; i <= n; ++i) {
    if (i == n) {
      EmitRaster(ToRaster(p));
      break;
    }
    const double theta = theta1 + delta * i / n;
    const double ex = rx * std::cos(theta), ey = ry * std::sin(theta);
    EmitRaster(ToRaster({cx + cos_phi * ex - sin_phi * ey, cy + sin_phi * ex + cos_phi * ey}));
  }
  current_ = p;
}

void PathBuilder::Close() {
  if (!open_) return;
  subpaths_.back().closed = true;
  open_ = false;
  current_ = subpath_start_;
}

std::vector<Subpath> PathBuilder::TakeSubpaths() {
  open_ = false;
  return std::move(subpaths_);
}

void ParsePathData(std::string_view d, PathBuilder* builder) {
  size_t pos = 0;
  auto fail = [&](const std::string& why) {
    const size_t from = pos > 20 ? pos - 20 : 0;
    throw SvgError("bad path data at character " + std::to_string(pos) + ": " + why + " (near \"" +
                   std::string(d.substr(from, 40)) + "\")");
  };
  auto number = [&]() {
    double value = 0;
    SkipCommaSpace(d, &pos);
    if (!ReadNumber(d, &pos, &value)) fail("expected a number");
    return value;
  };
  auto flag = [&]() {
    SkipCommaSpace(d, &pos);
    if (pos >= d.size() || (d[pos] != '0' && d[pos] != '1')) fail("expected an arc flag 0 or 1");
    return d[pos++] == '1';
  };

  char command = 0;
  char previous = 0;  // the command of the previous segment, for S and T reflections
  Point last_control;
  while (true) {
    while (pos < d.size() && IsSvgSpace(d[pos])) ++pos;
    if (pos >= d.size()) break;
    const char c = d[pos];
    if (std::isalpha(static_cast<unsigned char>(c))) {
      command = c;
      ++pos;
    } else if (command == 0) {
      fail("path data must start with a moveto (M or m)");
    } else if (command == 'Z' || command == 'z') {
      fail("expected a command after closepath");
    }
    // Further coordinate sets after a command repeat it (after a moveto, as lineto).
    if (previous == 0 && command != 'M' && command != 'm') {
      fail("path data must start with a moveto (M or m)");
    }
    const bool relative = std::islower(static_cast<unsigned char>(command));
    const Point here = builder->current();
    auto at = [&](double x, double y) {
      return relative ? Point{here.x + x, here.y + y} : Point{x, y};
    };
    char done = static_cast<char>(std::toupper(static_cast<unsigned char>(command)));
    switch (done) {
      case 'M': {
        const double x = number(), y = number();
        builder->MoveTo(at(x, y));
        command = relative ? 'l' : 'L';
        break;
      }
      case 'Z':
        builder->Close();
        break;
      case 'L': {
        const double x = number(), y = number();
        builder->LineTo(at(x, y));
        break;
      }
      case 'H': {
        const double x = number();
        builder->LineTo({relative ? here.x + x : x, here.y});
        break;
      }
      case 'V': {
        const double y = number();
        builder->LineTo({here.x, relative ? here.y + y : y});
        break;
      }
      case 'C': {
        const double x1 = number(), y1 = number(), x2 = number(), y2 = number(), x = number(),
                     y = number();
        last_control = at(x2, y2);
        builder->CubicTo(at(x1, y1), last_control, at(x, y));
        break;
      }
      case 'S': {
        const Point reflected =
            previous == 'C' || previous == 'S'
                ? Point{2 * here.x - last_control.x, 2 * here.y - last_control.y}
                : here;
        const double x2 = number(), y2 = number(), x = number(), y = number();
        last_control = at(x2, y2);
        builder->CubicTo(reflected, last_control, at(x, y));
        break;
      }
      case 'Q': {
        const double x1 = number(), y1 = number(), x = number(), y = number();
        last_control = at(x1, y1);
        builder->QuadTo(last_control, at(x, y));
        break;
      }
      case 'T': {
        last_control = previous == 'Q' || previous == 'T'
                           ? Point{2 * here.x - last_control.x, 2 * here.y - last_control.y}
                           : here;
        const double x = number(), y = number();
        builder->QuadTo(last_control, at(x, y));
        break;
      }
      case 'A': {
        const double rx = number(), ry = number(), rotation = number();
        const bool large = flag(), sweep = flag();
        const double x = number(), y = number();
        builder->ArcTo(rx, ry, rotation, large, sweep, at(x, y));
        break;
      }
      default:
        --pos;
        fail(std::string("unknown command '") + c + "'");
    }
    previous = done;
    SkipCommaSpace(d, &pos);
  }
}

}  // namespace mapalign::svg_internal
