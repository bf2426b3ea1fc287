// The small languages inside SVG attributes: numbers, lengths, colors, transform lists and
// style declarations. Internal to mapalign_formats (svg.cpp and its tests).
#pragma once

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::svg_internal {

// A problem with the drawing, without the file name: LoadSvg adds the file and the element.
class SvgError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

bool IsSvgSpace(char c);
// Skips white space and at most one comma (the SVG "comma-wsp" between numbers).
void SkipCommaSpace(std::string_view text, size_t* pos);

// Reads an SVG number (sign, digits, fraction, exponent; no "inf"/"nan") at *pos, advancing it.
// False, with *pos unchanged, when there is none or it overflows a double.
bool ReadNumber(std::string_view text, size_t* pos, double* value);

// A whole attribute of numbers separated by comma-wsp (viewBox, points). Throws SvgError naming
// `what` on anything else.
std::vector<double> ParseNumberList(std::string_view text, const std::string& what);

// CSS units, as in root width/height.
enum class LengthUnit { kNone, kPx, kMm, kCm, kM, kIn, kPt, kPc, kEm, kEx, kPercent };
struct Length {
  double value = 0;
  LengthUnit unit = LengthUnit::kNone;
};
// Nullopt when `text` is not a number with an optional unit.
std::optional<Length> ParseLength(std::string_view text);
// CSS px per unit (96 per inch); nullopt for em, ex and percent, which need a context.
std::optional<double> PxPerUnit(LengthUnit unit);
bool IsAbsolutePhysicalUnit(LengthUnit unit);  // mm, cm, m, in, pt, pc (not px)

// A paint or color value. Gray is 0.299 R + 0.587 G + 0.114 B in 0..255; `alpha` is the
// color's own alpha (rgba()), multiplied with the opacity properties when painting.
struct Paint {
  enum class Kind { kNone, kColor, kCurrentColor };
  Kind kind = Kind::kNone;
  double gray = 0;
  double alpha = 1;
};
// Nullopt for values this reader does not understand (CSS then ignores the declaration). A
// url() paint server (gradient, pattern) is drawn in its fallback color, else not at all.
std::optional<Paint> ParsePaint(std::string_view text);

// An SVG transform list, composed left to right (the leftmost is outermost). Throws SvgError
// on bad syntax or non-finite values.
Transform ParseTransformList(std::string_view text);
// The uniform scale of the linear part, sqrt(|det|): what stroke widths are multiplied by.
double LinearScale(const Transform& t);
bool IsFinite(const Transform& t);

// "name: value; ..." with names lowercased, values trimmed, comments and !important dropped.
std::vector<std::pair<std::string, std::string>> ParseStyleDeclarations(std::string_view text);

std::string_view Trim(std::string_view text);
std::string ToLower(std::string_view text);

}  // namespace mapalign::svg_internal
