// Painting flattened SVG shapes into an 8-bit gray raster: fills under the nonzero or even-odd
// rule and strokes with their joins and caps, anti-aliased. Internal to mapalign_formats.
//
// Our own scanline filler rather than cv::fillPoly: OpenCV rounds vertices to whole pixels,
// includes both the left and the right boundary (a shape 8 px wide at half-pixel edges covers 9
// px) and knows no nonzero rule. Here each pixel gets the fraction of its area the shape covers
// (exact along rows, 16 sub-scanlines down), as Inkscape's exports do: thin walls over the gray
// exterior then cross the same gray thresholds as in those exports.
#pragma once

#include <cstdint>
#include <vector>

#include "mapalign/core.h"
#include "svg_path.h"

namespace mapalign::svg_internal {

enum class FillRule { kNonZero, kEvenOdd };
enum class LineCap { kButt, kRound, kSquare };
enum class LineJoin { kMiter, kRound, kBevel };

struct StrokeStyle {
  double width_px = 1;  // raster pixels
  LineCap cap = LineCap::kButt;
  LineJoin join = LineJoin::kMiter;
  double miter_limit = 4;
};

// Pixel operations (mask pixels cleared and blended, edge crossings, span pixels) of one
// document, so that many overlapping elements cannot make loading take minutes.
class PaintBudget {
 public:
  explicit PaintBudget(uint64_t max_operations) : max_(max_operations) {}
  void Take(uint64_t operations);  // throws SvgError

 private:
  uint64_t max_;
  uint64_t used_ = 0;
};

// The raster pixels [x0, x1) x [y0, y1).
struct Window {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x0 >= x1 || y0 >= y1; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

// The window of pixels that points within `margin` px of `subpaths` can touch, within the
// raster [0, width) x [0, height).
Window BoundsWindow(const std::vector<Subpath>& subpaths, double margin, int width, int height);

// Scanline polygon filling into a coverage mask (0 = outside .. 1 = covered) over a window.
class ScanlineFiller {
 public:
  void AddRing(const std::vector<Point>& ring);  // implicitly closed
  size_t edge_count() const { return edges_.size(); }
  // Raises mask pixels (row-major over `window`) to the coverage of the rings under `rule`
  // (a maximum: filling pieces batch by batch gives about their union); forgets the rings.
  void Fill(FillRule rule, const Window& window, PaintBudget* budget, std::vector<float>* mask);

 private:
  struct Edge {
    double x_top, y_top, slope;
    double y_bottom;
    int winding;
  };
  std::vector<Edge> edges_;
};

// Marks the stroke of `subpaths` in `mask`: the union of a rectangle per segment and the joins
// and caps of `style`, curved parts flattened within `tolerance_px`.
void StrokeSubpaths(const std::vector<Subpath>& subpaths, const StrokeStyle& style,
                    double tolerance_px, const Window& window, PaintBudget* budget,
                    std::vector<float>* mask);

// Blends `gray` at `alpha` times the mask's coverage into the pixels of `image` (row-major,
// `image_width` wide) under `window`.
void BlendMask(const std::vector<float>& mask, const Window& window, double gray, double alpha,
               int image_width, std::vector<uint8_t>* image);

}  // namespace mapalign::svg_internal
