// SVG floor plans: the subset of SVG that drawings of buildings use (paths, basic shapes,
// groups, transforms, viewBox, fill and stroke with opacity), rasterized to gray and kept as
// wall segments. pugixml parses the XML; the geometry, styles and painting are in svg_*.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <pugixml.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "mapalign/formats.h"
#include "svg_path.h"
#include "svg_raster.h"
#include "svg_syntax.h"

namespace mapalign {
namespace {

using svg_internal::FillRule;
using svg_internal::Length;
using svg_internal::LengthUnit;
using svg_internal::LineCap;
using svg_internal::LineJoin;
using svg_internal::Paint;
using svg_internal::PathBuilder;
using svg_internal::Subpath;
using svg_internal::SvgError;

constexpr char kSvgNamespace[] = "http://www.w3.org/2000/svg";
// A drawing wider than this many CSS px (2.6 km at 96 px per inch) is not a building plan but
// a mistake or an attack, whatever the raster scale would make of it.
constexpr double kMaxCssSide = 1e7;
// Painting may touch each raster pixel this many times on average (plus a constant for small
// rasters) before the drawing is refused: real plans paint each pixel a few times.
constexpr uint64_t kPaintOperationsPerPixel = 256;
constexpr uint64_t kPaintOperationsBase = uint64_t{1} << 24;
constexpr double kSqrt2 = 1.41421356237309504880;

// The properties that shapes are painted with; inherited down the tree as SVG says.
struct Style {
  Paint fill{Paint::Kind::kColor, 0, 1};
  Paint stroke;
  Paint color{Paint::Kind::kColor, 0, 1};
  double fill_opacity = 1;
  double stroke_opacity = 1;
  double stroke_width = 1;  // in the user units of the element painted with it
  bool visible = true;
  FillRule fill_rule = FillRule::kNonZero;
  LineCap cap = LineCap::kButt;
  LineJoin join = LineJoin::kMiter;
  double miter_limit = 4;
};

struct State {
  Style style;
  Transform user_to_raster;
  double opacity = 1;         // the product of the element's and its ancestors' opacity
  double viewport_width = 0;  // user units, for percentages
  double viewport_height = 0;
};

std::string_view LocalName(const pugi::xml_node& node) {
  const std::string_view name = node.name();
  const size_t colon = name.find(':');
  return colon == std::string_view::npos ? name : name.substr(colon + 1);
}

// Whether the element is in the SVG namespace: Inkscape's sodipodi:namedview and the like are
// not drawn. Unprefixed names without any xmlns declaration are taken as SVG.
bool InSvgNamespace(const pugi::xml_node& node) {
  const std::string_view name = node.name();
  const size_t colon = name.find(':');
  const std::string declaration =
      colon == std::string_view::npos ? "xmlns" : "xmlns:" + std::string(name.substr(0, colon));
  for (pugi::xml_node n = node; n; n = n.parent()) {
    const pugi::xml_attribute a = n.attribute(declaration.c_str());
    if (a) return std::string_view(a.value()) == kSvgNamespace;
  }
  return colon == std::string_view::npos;
}

size_t LineOf(const std::string& text, ptrdiff_t offset) {
  const size_t end = std::min(text.size(), static_cast<size_t>(std::max<ptrdiff_t>(0, offset)));
  return 1 + static_cast<size_t>(std::count(text.begin(), text.begin() + end, '\n'));
}

std::string Describe(const pugi::xml_node& node, const std::string& text) {
  std::string d = "<" + std::string(node.name());
  if (const pugi::xml_attribute id = node.attribute("id")) {
    d += " id=\"" + std::string(id.value()).substr(0, 80) + "\"";
  }
  d += ">";
  const ptrdiff_t offset = node.offset_debug();
  if (offset >= 0) d += " at line " + std::to_string(LineOf(text, offset));
  return d;
}

std::optional<double> ParseOpacity(std::string_view value) {
  const std::optional<Length> length = svg_internal::ParseLength(value);
  if (!length) return std::nullopt;
  double v = length->value;
  if (length->unit == LengthUnit::kPercent) {
    v /= 100;
  } else if (length->unit != LengthUnit::kNone) {
    return std::nullopt;
  }
  return std::clamp(v, 0.0, 1.0);
}

// A length in user units. Percentages refer to the viewport: its width for x, its height for
// y, and its normalized diagonal for anything else (radii, stroke widths).
enum class Axis { kX, kY, kOther };
std::optional<double> ToUserUnits(const Length& length, Axis axis, const State& state) {
  if (length.unit == LengthUnit::kPercent) {
    const double reference = axis == Axis::kX ? state.viewport_width
                             : axis == Axis::kY
                                 ? state.viewport_height
                                 : std::hypot(state.viewport_width, state.viewport_height) / kSqrt2;
    return length.value / 100 * reference;
  }
  // em and ex as for the 16 px default font: drawings do not set fonts on shapes.
  if (length.unit == LengthUnit::kEm) return length.value * 16;
  if (length.unit == LengthUnit::kEx) return length.value * 8;
  return length.value * *svg_internal::PxPerUnit(length.unit);
}

// A geometry attribute (x, width, r, ...): `fallback` when absent, SvgError when malformed.
double LengthAttribute(const pugi::xml_node& node, const char* name, Axis axis, const State& state,
                       double fallback = 0) {
  const pugi::xml_attribute a = node.attribute(name);
  if (!a) return fallback;
  const std::optional<Length> length = svg_internal::ParseLength(a.value());
  const std::optional<double> value = length ? ToUserUnits(*length, axis, state) : std::nullopt;
  if (!value || !std::isfinite(*value)) {
    throw SvgError(std::string("bad ") + name + " \"" + std::string(a.value()).substr(0, 40) +
                   "\"");
  }
  return *value;
}

// One property from a presentation attribute or a style declaration. Values that are not
// understood are ignored, as CSS ignores invalid declarations; "inherit" keeps the inherited one.
void ApplyProperty(const std::string& name, std::string_view value, const State& parent,
                   Style* style, double* opacity, bool* display_none) {
  value = svg_internal::Trim(value);
  if (value == "inherit") return;
  if (name == "fill" || name == "stroke") {
    if (const std::optional<Paint> paint = svg_internal::ParsePaint(value)) {
      (name == "fill" ? style->fill : style->stroke) = *paint;
    }
  } else if (name == "color") {
    const std::optional<Paint> paint = svg_internal::ParsePaint(value);
    if (paint && paint->kind == Paint::Kind::kColor) style->color = *paint;
  } else if (name == "fill-opacity" || name == "stroke-opacity" || name == "opacity") {
    if (const std::optional<double> v = ParseOpacity(value)) {
      if (name == "fill-opacity") style->fill_opacity = *v;
      if (name == "stroke-opacity") style->stroke_opacity = *v;
      if (name == "opacity") *opacity = parent.opacity * *v;
    }
  } else if (name == "stroke-width") {
    const std::optional<Length> length = svg_internal::ParseLength(value);
    const std::optional<double> v =
        length ? ToUserUnits(*length, Axis::kOther, parent) : std::nullopt;
    if (v && std::isfinite(*v) && *v >= 0) style->stroke_width = *v;
  } else if (name == "display") {
    *display_none = value == "none";
  } else if (name == "visibility") {
    if (value == "visible") style->visible = true;
    if (value == "hidden" || value == "collapse") style->visible = false;
  } else if (name == "fill-rule") {
    if (value == "nonzero") style->fill_rule = FillRule::kNonZero;
    if (value == "evenodd") style->fill_rule = FillRule::kEvenOdd;
  } else if (name == "stroke-linecap") {
    if (value == "butt") style->cap = LineCap::kButt;
    if (value == "round") style->cap = LineCap::kRound;
    if (value == "square") style->cap = LineCap::kSquare;
  } else if (name == "stroke-linejoin") {
    if (value == "miter" || value == "miter-clip" || value == "arcs")
      style->join = LineJoin::kMiter;
    if (value == "round") style->join = LineJoin::kRound;
    if (value == "bevel") style->join = LineJoin::kBevel;
  } else if (name == "stroke-miterlimit") {
    double v = 0;
    size_t pos = 0;
    if (svg_internal::ReadNumber(value, &pos, &v) && pos == value.size() && v >= 1) {
      style->miter_limit = v;
    }
  }
}

// The element's own state: its properties (presentation attributes, then the style attribute,
// which wins) over the inherited ones, and its transform. False when display is none.
bool ElementState(const pugi::xml_node& node, const State& parent, State* state) {
  static const char* const kPresentationAttributes[] = {"fill",
                                                        "stroke",
                                                        "color",
                                                        "fill-opacity",
                                                        "stroke-opacity",
                                                        "opacity",
                                                        "stroke-width",
                                                        "display",
                                                        "visibility",
                                                        "fill-rule",
                                                        "stroke-linecap",
                                                        "stroke-linejoin",
                                                        "stroke-miterlimit"};
  *state = parent;
  bool display_none = false;
  for (const char* name : kPresentationAttributes) {
    if (const pugi::xml_attribute a = node.attribute(name)) {
      ApplyProperty(name, a.value(), parent, &state->style, &state->opacity, &display_none);
    }
  }
  if (const pugi::xml_attribute style = node.attribute("style")) {
    for (const auto& [name, value] : svg_internal::ParseStyleDeclarations(style.value())) {
      ApplyProperty(name, value, parent, &state->style, &state->opacity, &display_none);
    }
  }
  if (display_none) return false;
  if (const pugi::xml_attribute transform = node.attribute("transform")) {
    state->user_to_raster =
        Compose(parent.user_to_raster, svg_internal::ParseTransformList(transform.value()));
    if (!svg_internal::IsFinite(state->user_to_raster)) throw SvgError("transform is not finite");
  }
  return true;
}

struct ViewBox {
  double x = 0, y = 0, width = 0, height = 0;
};

std::optional<ViewBox> ParseViewBox(const pugi::xml_node& node) {
  const pugi::xml_attribute a = node.attribute("viewBox");
  if (!a) return std::nullopt;
  const std::vector<double> v = svg_internal::ParseNumberList(a.value(), "viewBox");
  if (v.size() != 4 || !(v[2] > 0) || !(v[3] > 0)) {
    throw SvgError("bad viewBox \"" + std::string(a.value()).substr(0, 80) +
                   "\": four numbers with a positive width and height expected");
  }
  return ViewBox{v[0], v[1], v[2], v[3]};
}

// viewBox -> viewport of width x height, as preserveAspectRatio says (default xMidYMid meet).
Transform ViewBoxTransform(const ViewBox& box, double width, double height,
                           const pugi::xml_node& node) {
  std::string aspect = svg_internal::ToLower(
      svg_internal::Trim(node.attribute("preserveAspectRatio").as_string("xMidYMid meet")));
  if (aspect.rfind("defer", 0) == 0) aspect = std::string(svg_internal::Trim(aspect.substr(5)));
  double sx = width / box.width, sy = height / box.height;
  double align_x = 0.5, align_y = 0.5;
  if (aspect.rfind("none", 0) != 0) {
    const bool slice = aspect.find("slice") != std::string::npos;
    sx = sy = slice ? std::max(sx, sy) : std::min(sx, sy);
    if (aspect.rfind("xmin", 0) == 0) align_x = 0;
    if (aspect.rfind("xmax", 0) == 0) align_x = 1;
    if (aspect.find("ymin") == 4) align_y = 0;
    if (aspect.find("ymax") == 4) align_y = 1;
  }
  Transform t;
  t.m = {sx, 0,  -box.x * sx + (width - box.width * sx) * align_x,
         0,  sy, -box.y * sy + (height - box.height * sy) * align_y};
  return t;
}

// The root's width or height in CSS px; nullopt when absent, "auto" or a percentage (then the
// viewBox gives it). `physical` tells whether it was in mm, cm, m, in, pt or pc.
std::optional<double> RootLength(const pugi::xml_node& root, const char* name, bool* physical) {
  *physical = false;
  const pugi::xml_attribute a = root.attribute(name);
  if (!a || svg_internal::Trim(a.value()).empty() || svg_internal::Trim(a.value()) == "auto") {
    return std::nullopt;
  }
  const std::optional<Length> length = svg_internal::ParseLength(a.value());
  if (!length) {
    throw SvgError(std::string("bad ") + name + " \"" + std::string(a.value()).substr(0, 40) +
                   "\" on the root <svg>");
  }
  if (length->unit == LengthUnit::kPercent) return std::nullopt;
  *physical = svg_internal::IsAbsolutePhysicalUnit(length->unit);
  if (length->unit == LengthUnit::kEm) return length->value * 16;
  if (length->unit == LengthUnit::kEx) return length->value * 8;
  return length->value * *svg_internal::PxPerUnit(length->unit);
}

// The geometry of a drawn element, in raster px; `fillable` is false for <line>.
struct Shape {
  std::vector<Subpath> subpaths;
  bool fillable = true;
};

Shape BuildShape(const pugi::xml_node& node, std::string_view name, const State& state,
                 double tolerance_px, svg_internal::SegmentBudget* budget) {
  PathBuilder builder(state.user_to_raster, tolerance_px, budget);
  Shape shape;
  auto length = [&](const char* attribute, Axis axis) {
    return LengthAttribute(node, attribute, axis, state);
  };
  if (name == "path") {
    svg_internal::ParsePathData(node.attribute("d").value(), &builder);
  } else if (name == "line") {
    shape.fillable = false;
    builder.MoveTo({length("x1", Axis::kX), length("y1", Axis::kY)});
    builder.LineTo({length("x2", Axis::kX), length("y2", Axis::kY)});
  } else if (name == "polyline" || name == "polygon") {
    const std::vector<double> v =
        svg_internal::ParseNumberList(node.attribute("points").value(), "points");
    if (v.size() % 2 != 0) throw SvgError("bad points: an odd number of coordinates");
    for (size_t i = 0; i + 1 < v.size(); i += 2) {
      if (i == 0) {
        builder.MoveTo({v[0], v[1]});
      } else {
        builder.LineTo({v[i], v[i + 1]});
      }
    }
    if (name == "polygon" && !v.empty()) builder.Close();
  } else if (name == "rect") {
    const double x = length("x", Axis::kX), y = length("y", Axis::kY);
    const double w = length("width", Axis::kX), h = length("height", Axis::kY);
    if (w > 0 && h > 0) {
      const bool has_rx = node.attribute("rx"), has_ry = node.attribute("ry");
      double rx = length("rx", Axis::kX), ry = length("ry", Axis::kY);
      if (has_rx && !has_ry) ry = rx;
      if (has_ry && !has_rx) rx = ry;
      rx = std::min(std::max(rx, 0.0), w / 2), ry = std::min(std::max(ry, 0.0), h / 2);
      if (rx > 0 && ry > 0) {
        builder.MoveTo({x + rx, y});
        builder.LineTo({x + w - rx, y});
        builder.ArcTo(rx, ry, 0, false, true, {x + w, y + ry});
        builder.LineTo({x + w, y + h - ry});
        builder.ArcTo(rx, ry, 0, false, true, {x + w - rx, y + h});
        builder.LineTo({x + rx, y + h});
        builder.ArcTo(rx, ry, 0, false, true, {x, y + h - ry});
        builder.LineTo({x, y + ry});
        builder.ArcTo(rx, ry, 0, false, true, {x + rx, y});
      } else {
        builder.MoveTo({x, y});
        builder.LineTo({x + w, y});
        builder.LineTo({x + w, y + h});
        builder.LineTo({x, y + h});
      }
      builder.Close();
    }
  } else if (name == "circle" || name == "ellipse") {
    const double cx = length("cx", Axis::kX), cy = length("cy", Axis::kY);
    const double rx = name == "circle" ? length("r", Axis::kOther) : length("rx", Axis::kX);
    const double ry = name == "circle" ? rx : length("ry", Axis::kY);
    if (rx > 0 && ry > 0) {
      builder.MoveTo({cx + rx, cy});
      builder.ArcTo(rx, ry, 0, false, true, {cx, cy + ry});
      builder.ArcTo(rx, ry, 0, false, true, {cx - rx, cy});
      builder.ArcTo(rx, ry, 0, false, true, {cx, cy - ry});
      builder.ArcTo(rx, ry, 0, false, true, {cx + rx, cy});
      builder.Close();
    }
  }
  shape.subpaths = builder.TakeSubpaths();
  return shape;
}

void AddWalls(const Shape& shape, bool filled, std::vector<Segment>* walls) {
  auto add = [walls](Point a, Point b) {
    if (std::hypot(b.x - a.x, b.y - a.y) > 1e-12) walls->push_back({a, b});
  };
  for (const Subpath& s : shape.subpaths) {
    for (size_t i = 1; i < s.points.size(); ++i) add(s.points[i - 1], s.points[i]);
    // A fill closes every subpath; a stroke only the closed ones.
    if ((s.closed || filled) && s.points.size() > 1) add(s.points.back(), s.points.front());
  }
}

class Painter {
 public:
  Painter(int width, int height, double tolerance_px, uint64_t max_operations)
      : width_(width),
        height_(height),
        tolerance_(tolerance_px),
        budget_(max_operations),
        pixels_(static_cast<size_t>(width) * height, kFreeGray) {}

  void Fill(const Shape& shape, FillRule rule, double gray, double alpha) {
    const svg_internal::Window window = BoundsWindow(shape.subpaths, 0, width_, height_);
    if (window.empty()) return;
    PrepareMask(window);
    svg_internal::ScanlineFiller filler;
    for (const Subpath& s : shape.subpaths) {
      if (s.points.size() >= 3) filler.AddRing(s.points);
    }
    filler.Fill(rule, window, &budget_, &mask_);
    svg_internal::BlendMask(mask_, window, gray, alpha, width_, &pixels_);
  }

  void Stroke(const Shape& shape, const svg_internal::StrokeStyle& style, double gray,
              double alpha) {
    const double reach =
        style.width_px / 2 *
        (style.join == LineJoin::kMiter ? std::max(style.miter_limit, kSqrt2) : kSqrt2);
    const svg_internal::Window window = BoundsWindow(shape.subpaths, reach, width_, height_);
    if (window.empty()) return;
    PrepareMask(window);
    svg_internal::StrokeSubpaths(shape.subpaths, style, tolerance_, window, &budget_, &mask_);
    svg_internal::BlendMask(mask_, window, gray, alpha, width_, &pixels_);
  }

  std::vector<uint8_t> TakePixels() { return std::move(pixels_); }

 private:
  void PrepareMask(const svg_internal::Window& window) {
    const uint64_t area = static_cast<uint64_t>(window.width()) * window.height();
    budget_.Take(2 * area);  // clearing and blending
    mask_.assign(area, 0.0f);
  }

  int width_, height_;
  double tolerance_;
  svg_internal::PaintBudget budget_;
  std::vector<uint8_t> pixels_;
  std::vector<float> mask_;
};

struct Canvas {
  int width = 0, height = 0;
  double scale = 1;  // raster px per CSS px
  Transform user_to_raster;
  double viewport_width = 0, viewport_height = 0;  // user units
  std::optional<MapFrame> frame;
};

// The raster size and the root's coordinate system, checked against the limits before
// anything of that size is allocated.
Canvas RootCanvas(const pugi::xml_node& root, const proto::FormatOptions& options,
                  uint64_t max_pixels) {
  bool width_physical = false, height_physical = false;
  std::optional<double> css_width = RootLength(root, "width", &width_physical);
  std::optional<double> css_height = RootLength(root, "height", &height_physical);
  const std::optional<ViewBox> box = ParseViewBox(root);
  if (box) {
    if (!css_width && !css_height) css_width = box->width, css_height = box->height;
    if (!css_width) css_width = *css_height * box->width / box->height;
    if (!css_height) css_height = *css_width * box->height / box->width;
  }
  if (!css_width || !css_height) {
    throw SvgError("the root <svg> has neither width and height nor a viewBox");
  }
  for (double side : {*css_width, *css_height}) {
    if (!std::isfinite(side) || side <= 0 || side > kMaxCssSide) {
      throw SvgError("the drawing's size " + std::to_string(*css_width) + " x " +
                     std::to_string(*css_height) +
                     " px is not positive, not finite or absurd (at most 1e7 px a side)");
    }
  }
  const double requested = options.svg_pixels_per_px();
  if (!std::isfinite(requested) || requested < 0) {
    throw SvgError("formats.svg_pixels_per_px must be a finite number >= 0");
  }
  const uint32_t max_side = options.svg_max_side_px();
  double scale = requested > 0 ? requested : 1;
  const double longer = std::max(*css_width, *css_height);
  if (requested == 0 && longer * scale > max_side) scale = max_side / longer;
  // A hair below the exact product so that 2000.0000000002 px make 2000, not 2001.
  const double raster_width = std::ceil(*css_width * scale * (1 - 1e-12));
  const double raster_height = std::ceil(*css_height * scale * (1 - 1e-12));
  const std::string size =
      std::to_string(static_cast<uint64_t>(std::min(raster_width, 1e18))) + " x " +
      std::to_string(static_cast<uint64_t>(std::min(raster_height, 1e18))) + " px";
  if (raster_width > max_side || raster_height > max_side) {
    throw SvgError("the raster would be " + size + ", more than " + std::to_string(max_side) +
                   " px on a side (formats.svg_max_side_px)");
  }
  if (raster_width * raster_height > static_cast<double>(max_pixels)) {
    throw SvgError("the raster would be " + size + ", more than " + std::to_string(max_pixels) +
                   " pixels (interpreter.max_pixels)");
  }
  if (raster_width < options.min_side_px() || raster_height < options.min_side_px()) {
    throw SvgError("the raster would be " + size + ", less than " +
                   std::to_string(options.min_side_px()) + " px on a side (formats.min_side_px)");
  }
  Canvas canvas;
  canvas.width = static_cast<int>(raster_width);
  canvas.height = static_cast<int>(raster_height);
  canvas.scale = scale;
  // Pixel centers at integers: the CSS px square [c, c + 1] is raster pixel c (counted from
  // the bottom when the drawing's y axis points up, CAD's convention).
  Transform css_to_raster;
  css_to_raster.m = {scale, 0, -0.5, 0, scale, -0.5};
  if (options.svg_y_up()) css_to_raster.m = {scale, 0, -0.5, 0, -scale, *css_height * scale - 0.5};
  canvas.user_to_raster = css_to_raster;
  canvas.viewport_width = *css_width, canvas.viewport_height = *css_height;
  if (box) {
    canvas.user_to_raster =
        Compose(css_to_raster, ViewBoxTransform(*box, *css_width, *css_height, root));
    canvas.viewport_width = box->width, canvas.viewport_height = box->height;
  }
  if (width_physical && height_physical) {
    MapFrame frame;
    frame.resolution = 0.0254 / 96 / scale;
    frame.resolution_measured = false;
    canvas.frame = frame;
  }
  return canvas;
}

enum class ElementKind { kContainer, kShape, kSkipped };

ElementKind KindOf(std::string_view name) {
  if (name == "g" || name == "svg" || name == "a" || name == "switch") {
    return ElementKind::kContainer;
  }
  if (name == "path" || name == "rect" || name == "circle" || name == "ellipse" || name == "line" ||
      name == "polyline" || name == "polygon") {
    return ElementKind::kShape;
  }
  // defs, symbol, metadata, title, text, image, use, clipPath, mask, pattern, gradients...
  return ElementKind::kSkipped;
}

// A nested <svg>: its x, y and viewBox establish a new user space within the parent's.
void EnterNestedSvg(const pugi::xml_node& node, State* state) {
  const double x = LengthAttribute(node, "x", Axis::kX, *state);
  const double y = LengthAttribute(node, "y", Axis::kY, *state);
  const double width = LengthAttribute(node, "width", Axis::kX, *state, state->viewport_width);
  const double height = LengthAttribute(node, "height", Axis::kY, *state, state->viewport_height);
  Transform translate;
  translate.m = {1, 0, x, 0, 1, y};
  state->user_to_raster = Compose(state->user_to_raster, translate);
  if (const std::optional<ViewBox> box = ParseViewBox(node)) {
    if (width > 0 && height > 0) {
      state->user_to_raster =
          Compose(state->user_to_raster, ViewBoxTransform(*box, width, height, node));
    }
    state->viewport_width = box->width, state->viewport_height = box->height;
  } else {
    state->viewport_width = width, state->viewport_height = height;
  }
  if (!svg_internal::IsFinite(state->user_to_raster)) throw SvgError("viewBox is not finite");
}

void DrawShape(const pugi::xml_node& node, std::string_view name, const State& state,
               const proto::FormatOptions& options, svg_internal::SegmentBudget* segments,
               Painter* painter, std::vector<Segment>* walls) {
  if (!state.style.visible) return;
  auto resolve = [&state](const Paint& paint, double opacity, double* gray) {
    if (paint.kind == Paint::Kind::kNone) return 0.0;
    const Paint& color = paint.kind == Paint::Kind::kCurrentColor ? state.style.color : paint;
    *gray = color.gray;
    return color.alpha * paint.alpha * opacity * state.opacity;
  };
  double fill_gray = 0, stroke_gray = 0;
  const double fill_alpha = resolve(state.style.fill, state.style.fill_opacity, &fill_gray);
  const double stroke_alpha = resolve(state.style.stroke, state.style.stroke_opacity, &stroke_gray);
  const double stroke_width =
      state.style.stroke_width * svg_internal::LinearScale(state.user_to_raster);
  const bool stroked = stroke_alpha > 0 && stroke_width > 0;
  if (!(fill_alpha > 0) && !stroked) return;  // nothing visible: not even its geometry is read
  if (stroked && !(stroke_width <= svg_internal::kMaxRasterCoordinate)) {
    throw SvgError("stroke-width is absurd");
  }
  const double tolerance = options.svg_curve_tolerance_px();
  const Shape shape = BuildShape(node, name, state, tolerance, segments);
  const bool filled = fill_alpha > 0 && shape.fillable;
  if (filled) painter->Fill(shape, state.style.fill_rule, fill_gray, std::min(fill_alpha, 1.0));
  if (stroked) {
    svg_internal::StrokeStyle style;
    style.width_px = std::max(1.0, stroke_width);  // thinner strokes still show, as 1 px
    style.cap = state.style.cap;
    style.join = state.style.join;
    style.miter_limit = state.style.miter_limit;
    painter->Stroke(shape, style, stroke_gray, std::min(stroke_alpha, 1.0));
  }
  if (filled || stroked) AddWalls(shape, filled, walls);
}

}  // namespace

LoadedMap LoadSvg(const std::string& path, const std::string& text,
                  const proto::FormatOptions& options, uint64_t max_pixels) {
  // parse_default expands only the five predefined entities and character references; pugixml
  // never reads a DTD, so declared entities (billion laughs, external files) stay unexpanded.
  pugi::xml_document document;
  const pugi::xml_parse_result parsed =
      document.load_buffer(text.data(), text.size(), pugi::parse_default, pugi::encoding_auto);
  if (parsed.status == pugi::status_no_document_element) {
    throw Error(Error::Kind::kInput, path + ": not an SVG drawing: no root element");
  }
  if (!parsed) {
    throw Error(Error::Kind::kInput, path + ": not well-formed XML at line " +
                                         std::to_string(LineOf(text, parsed.offset)) + ": " +
                                         parsed.description());
  }
  const pugi::xml_node root = document.document_element();
  if (!root || LocalName(root) != "svg" || !InSvgNamespace(root)) {
    throw Error(Error::Kind::kInput, path + ": not an SVG drawing: the root element is <" +
                                         std::string(root ? root.name() : "") + ">, not <svg>");
  }

  Canvas canvas;
  State root_state;
  bool root_displayed = true;
  try {
    canvas = RootCanvas(root, options, max_pixels);
    State initial;
    initial.user_to_raster = canvas.user_to_raster;
    initial.viewport_width = canvas.viewport_width;
    initial.viewport_height = canvas.viewport_height;
    root_displayed = ElementState(root, initial, &root_state);
  } catch (const SvgError& e) {
    throw Error(Error::Kind::kInput, path + ": " + e.what());
  }

  const uint64_t area = static_cast<uint64_t>(canvas.width) * canvas.height;
  Painter painter(canvas.width, canvas.height, options.svg_curve_tolerance_px(),
                  kPaintOperationsPerPixel * area + kPaintOperationsBase);
  svg_internal::SegmentBudget segments(options.svg_max_segments());
  std::vector<Segment> walls;
  uint64_t drawn_elements = 0;

  // Depth first in document order with an explicit stack: the nesting of a hostile file must
  // not become the nesting of our calls.
  struct Frame {
    pugi::xml_node next;
    State state;
    uint32_t depth;
    bool first_only;  // <switch> renders one child
  };
  std::vector<Frame> stack;
  if (root_displayed) stack.push_back({root.first_child(), root_state, 1, false});
  while (!stack.empty()) {
    Frame& frame = stack.back();
    const pugi::xml_node node = frame.next;
    if (!node) {
      stack.pop_back();
      continue;
    }
    frame.next = node.next_sibling();
    if (node.type() != pugi::node_element || !InSvgNamespace(node)) continue;
    const std::string_view name = LocalName(node);
    const ElementKind kind = KindOf(name);
    if (kind == ElementKind::kSkipped) continue;
    if (frame.first_only) frame.next = pugi::xml_node();
    const uint32_t depth = frame.depth + 1;
    try {
      if (depth > options.svg_max_depth()) {
        throw SvgError("elements are nested deeper than " +
                       std::to_string(options.svg_max_depth()) + " (formats.svg_max_depth)");
      }
      State state;
      if (!ElementState(node, frame.state, &state)) continue;
      if (kind == ElementKind::kContainer) {
        if (name == "svg") EnterNestedSvg(node, &state);
        stack.push_back({node.first_child(), std::move(state), depth, name == "switch"});
        continue;  // `frame` is invalid from here on
      }
      if (++drawn_elements > options.svg_max_elements()) {
        throw SvgError("more than " + std::to_string(options.svg_max_elements()) +
                       " drawn elements (formats.svg_max_elements)");
      }
      DrawShape(node, name, state, options, &segments, &painter, &walls);
    } catch (const SvgError& e) {
      throw Error(Error::Kind::kInput, path + ": " + Describe(node, text) + ": " + e.what());
    }
  }

  LoadedMap map;
  map.path = path;
  map.format = "svg";
  map.image.width = canvas.width;
  map.image.height = canvas.height;
  map.image.pixels = painter.TakePixels();
  map.image.drawn_walls = std::move(walls);
  map.frame = canvas.frame;
  return map;
}

}  // namespace mapalign
