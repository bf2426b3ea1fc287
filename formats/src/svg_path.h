// SVG geometry to polylines: path data, and the builder that flattens lines, Bezier curves and
// elliptical arcs, in raster pixel coordinates, within a tolerance. Internal to
// mapalign_formats (svg.cpp and its tests).
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "mapalign/core.h"
#include "svg_syntax.h"

namespace mapalign::svg_internal {

// One subpath, flattened. A closed one does not repeat its first point at the end.
struct Subpath {
  std::vector<Point> points;
  bool closed = false;
};

// The flattened segments of one document, counted against formats.svg_max_segments before
// they are produced, so that no curve or path can allocate more than the limit allows.
class SegmentBudget {
 public:
  explicit SegmentBudget(uint64_t max_segments) : max_(max_segments) {}
  void Take(double count);  // throws SvgError naming the limit
  uint64_t used() const { return used_; }

 private:
  uint64_t max_;
  uint64_t used_ = 0;
};

// Raster coordinates farther out than this are refused: nothing legitimate lies a billion
// pixels off the page, and the rasterizer's arithmetic stays far from overflow.
constexpr double kMaxRasterCoordinate = 1e9;

// Builds subpaths from user-space commands; every point is mapped by `user_to_raster` as it is
// emitted and curves are flattened there, so that the tolerance is in raster pixels. Curve
// points lie exactly on the true curve (uniform parameter steps).
class PathBuilder {
 public:
  PathBuilder(const Transform& user_to_raster, double tolerance_px, SegmentBudget* budget);

  void MoveTo(Point p);
  void LineTo(Point p);
  void QuadTo(Point control, Point p);
  void CubicTo(Point control1, Point control2, Point p);
  // SVG's elliptical arc from the current point (radii out of range are corrected as SVG says).
  void ArcTo(double rx, double ry, double x_axis_rotation_deg, bool large_arc, bool sweep, Point p);
  void Close();

  Point current() const { return current_; }  // user space
  std::vector<Subpath> TakeSubpaths();

 private:
  void StartIfNeeded();
  void EmitRaster(Point raster);
  Point ToRaster(Point user) const { return user_to_raster_.Apply(user); }

  Transform user_to_raster_;
  double tolerance_;
  SegmentBudget* budget_;
  std::vector<Subpath> subpaths_;
  Point current_;
  Point subpath_start_;
  bool open_ = false;  // a subpath is being built
};

// Parses path data (the `d` attribute) into `builder`. Throws SvgError giving the character
// offset and what was expected.
void ParsePathData(std::string_view d, PathBuilder* builder);

}  // namespace mapalign::svg_internal
