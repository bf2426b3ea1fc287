#include "svg_syntax.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>

namespace mapalign::svg_internal {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

struct NamedColor {
  const char* name;
  uint8_t r, g, b;
};
// Enough of the CSS names for drawings; others are ignored like any value not understood.
constexpr std::array<NamedColor, 26> kNamedColors{{
    {"black", 0, 0, 0},
    {"white", 255, 255, 255},
    {"gray", 128, 128, 128},
    {"grey", 128, 128, 128},
    {"silver", 192, 192, 192},
    {"darkgray", 169, 169, 169},
    {"darkgrey", 169, 169, 169},
    {"lightgray", 211, 211, 211},
    {"lightgrey", 211, 211, 211},
    {"dimgray", 105, 105, 105},
    {"dimgrey", 105, 105, 105},
    {"gainsboro", 220, 220, 220},
    {"whitesmoke", 245, 245, 245},
    {"red", 255, 0, 0},
    {"green", 0, 128, 0},
    {"lime", 0, 255, 0},
    {"blue", 0, 0, 255},
    {"yellow", 255, 255, 0},
    {"cyan", 0, 255, 255},
    {"aqua", 0, 255, 255},
    {"magenta", 255, 0, 255},
    {"fuchsia", 255, 0, 255},
    {"maroon", 128, 0, 0},
    {"navy", 0, 0, 128},
    {"orange", 255, 165, 0},
    {"brown", 165, 42, 42},
}};

double Gray(double r, double g, double b) { return 0.299 * r + 0.587 * g + 0.114 * b; }

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::optional<Paint> ParseHexColor(std::string_view hex) {
  if (hex.size() != 3 && hex.size() != 6) return std::nullopt;
  std::array<int, 6> digits{};
  for (size_t i = 0; i < hex.size(); ++i) {
    digits[i] = HexValue(hex[i]);
    if (digits[i] < 0) return std::nullopt;
  }
  double rgb[3];
  for (int k = 0; k < 3; ++k) {
    rgb[k] = hex.size() == 3 ? digits[k] * 17 : digits[2 * k] * 16 + digits[2 * k + 1];
  }
  return Paint{Paint::Kind::kColor, Gray(rgb[0], rgb[1], rgb[2]), 1};
}

// rgb(r, g, b) and rgba(r, g, b, a), components as numbers or percentages.
std::optional<Paint> ParseRgbFunction(std::string_view args, bool with_alpha) {
  double values[4] = {0, 0, 0, 1};
  size_t pos = 0;
  const int count = with_alpha ? 4 : 3;
  for (int k = 0; k < count; ++k) {
    SkipCommaSpace(args, &pos);
    if (!ReadNumber(args, &pos, &values[k])) return std::nullopt;
    if (pos < args.size() && args[pos] == '%') {
      values[k] *= k < 3 ? 2.55 : 0.01;
      ++pos;
    }
  }
  while (pos < args.size() && IsSvgSpace(args[pos])) ++pos;
  if (pos != args.size()) return std::nullopt;
  for (int k = 0; k < 3; ++k) values[k] = std::clamp(values[k], 0.0, 255.0);
  return Paint{Paint::Kind::kColor, Gray(values[0], values[1], values[2]),
               std::clamp(values[3], 0.0, 1.0)};
}

Transform Matrix(double a, double b, double c, double d, double e, double f) {
  // SVG's matrix(a b c d e f) maps x' = a x + c y + e, y' = b x + d y + f.
  Transform t;
  t.m = {a, c, e, b, d, f};
  return t;
}

}  // namespace

bool IsSvgSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f'; }

void SkipCommaSpace(std::string_view text, size_t* pos) {
  while (*pos < text.size() && IsSvgSpace(text[*pos])) ++*pos;
  if (*pos < text.size() && text[*pos] == ',') {
    ++*pos;
    while (*pos < text.size() && IsSvgSpace(text[*pos])) ++*pos;
  }
}

bool ReadNumber(std::string_view text, size_t* pos, double* value) {
  // The extent is found by the SVG grammar first: from_chars alone would take "inf", "nan" and
  // would not stop "-.5.5" after "-.5". It is locale independent, unlike strtod.
  size_t i = *pos;
  const size_t n = text.size();
  bool negative = false;
  if (i < n && (text[i] == '+' || text[i] == '-')) negative = text[i++] == '-';
  const size_t mantissa = i;
  size_t digits = 0;
  while (i < n && IsDigit(text[i])) ++i, ++digits;
  if (i < n && text[i] == '.') {
    ++i;
    while (i < n && IsDigit(text[i])) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < n && (text[i] == 'e' || text[i] == 'E')) {
    size_t j = i + 1;
    if (j < n && (text[j] == '+' || text[j] == '-')) ++j;
    if (j < n && IsDigit(text[j])) {
      while (j < n && IsDigit(text[j])) ++j;
      i = j;
    }
  }
  // from_chars takes no '+' in the exponent's place either; copy without it when needed.
  std::string buffer(text.substr(mantissa, i - mantissa));
  for (size_t k = 1; k < buffer.size(); ++k) {
    if (buffer[k] == '+' && (buffer[k - 1] == 'e' || buffer[k - 1] == 'E')) buffer.erase(k, 1);
  }
  double parsed = 0;
  const auto result = std::from_chars(buffer.data(), buffer.data() + buffer.size(), parsed,
                                      std::chars_format::general);
  if (result.ec != std::errc() || result.ptr != buffer.data() + buffer.size()) return false;
  if (!std::isfinite(parsed)) return false;
  *value = negative ? -parsed : parsed;
  *pos = i;
  return true;
}

std::vector<double> ParseNumberList(std::string_view text, const std::string& what) {
  std::vector<double> values;
  size_t pos = 0;
  while (pos < text.size() && IsSvgSpace(text[pos])) ++pos;
  while (pos < text.size()) {
    double value = 0;
    if (!ReadNumber(text, &pos, &value)) {
      throw SvgError("bad " + what + ": expected a number at character " + std::to_string(pos) +
                     " of \"" + std::string(text.substr(0, 80)) + "\"");
    }
    values.push_back(value);
    SkipCommaSpace(text, &pos);
  }
  return values;
}

std::optional<Length> ParseLength(std::string_view text) {
  text = Trim(text);
  size_t pos = 0;
  Length length;
  if (!ReadNumber(text, &pos, &length.value)) return std::nullopt;
  const std::string unit = ToLower(Trim(text.substr(pos)));
  static const std::pair<const char*, LengthUnit> kUnits[] = {
      {"", LengthUnit::kNone}, {"px", LengthUnit::kPx},    {"mm", LengthUnit::kMm},
      {"cm", LengthUnit::kCm}, {"m", LengthUnit::kM},      {"in", LengthUnit::kIn},
      {"pt", LengthUnit::kPt}, {"pc", LengthUnit::kPc},    {"em", LengthUnit::kEm},
      {"ex", LengthUnit::kEx}, {"%", LengthUnit::kPercent}};
  for (const auto& [name, value] : kUnits) {
    if (unit == name) {
      length.unit = value;
      return length;
    }
  }
  return std::nullopt;
}

std::optional<double> PxPerUnit(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kNone:
    case LengthUnit::kPx:
      return 1.0;
    case LengthUnit::kMm:
      return 96.0 / 25.4;
    case LengthUnit::kCm:
      return 960.0 / 25.4;
    case LengthUnit::kM:
      return 96000.0 / 25.4;
    case LengthUnit::kIn:
      return 96.0;
    case LengthUnit::kPt:
      return 96.0 / 72.0;
    case LengthUnit::kPc:
      return 16.0;
    default:
      return std::nullopt;
  }
}

bool IsAbsolutePhysicalUnit(LengthUnit unit) {
  return unit == LengthUnit::kMm || unit == LengthUnit::kCm || unit == LengthUnit::kM ||
         unit == LengthUnit::kIn || unit == LengthUnit::kPt || unit == LengthUnit::kPc;
}

std::optional<Paint> ParsePaint(std::string_view text) {
  text = Trim(text);
  const std::string lower = ToLower(text);
  if (lower == "none" || lower == "transparent") return Paint{};
  if (lower == "currentcolor") return Paint{Paint::Kind::kCurrentColor, 0, 1};
  if (lower.rfind("url(", 0) == 0) {
    const size_t close = lower.find(')');
    if (close == std::string::npos) return std::nullopt;
    const std::string_view fallback = Trim(text.substr(close + 1));
    if (fallback.empty()) return Paint{};
    return ParsePaint(fallback);
  }
  if (!lower.empty() && lower[0] == '#') return ParseHexColor(std::string_view(lower).substr(1));
  for (const char* function : {"rgb(", "rgba("}) {
    const std::string_view name(function);
    if (lower.rfind(name, 0) == 0 && lower.back() == ')') {
      return ParseRgbFunction(
          std::string_view(lower).substr(name.size(), lower.size() - name.size() - 1),
          name.size() == 5);
    }
  }
  for (const NamedColor& color : kNamedColors) {
    if (lower == color.name) return Paint{Paint::Kind::kColor, Gray(color.r, color.g, color.b), 1};
  }
  return std::nullopt;
}

Transform ParseTransformList(std::string_view text) {
  Transform total;
  size_t pos = 0;
  auto fail = [&](const std::string& why) {
    throw SvgError("bad transform \"" + std::string(text.substr(0, 80)) + "\": " + why);
  };
  while (true) {
    SkipCommaSpace(text, &pos);
    if (pos >= text.size()) break;
    const size_t name_begin = pos;
    while (pos < text.size() && std::isalpha(static_cast<unsigned char>(text[pos]))) ++pos;
    const std::string_view name = text.substr(name_begin, pos - name_begin);
    while (pos < text.size() && IsSvgSpace(text[pos])) ++pos;
    if (name.empty() || pos >= text.size() || text[pos] != '(') {
      fail("expected a transform name and '(' at character " + std::to_string(name_begin));
    }
    ++pos;
    std::vector<double> args;
    while (true) {
      while (pos < text.size() && IsSvgSpace(text[pos])) ++pos;
      if (pos < text.size() && text[pos] == ')') break;
      double value = 0;
      if (!ReadNumber(text, &pos, &value)) {
        fail("expected a number or ')' at character " + std::to_string(pos));
      }
      if (args.size() >= 6) fail("too many arguments to " + std::string(name));
      args.push_back(value);
      SkipCommaSpace(text, &pos);
    }
    ++pos;  // ')'
    const size_t n = args.size();
    Transform t;
    if (name == "matrix" && n == 6) {
      t = Matrix(args[0], args[1], args[2], args[3], args[4], args[5]);
    } else if (name == "translate" && (n == 1 || n == 2)) {
      t = Matrix(1, 0, 0, 1, args[0], n == 2 ? args[1] : 0);
    } else if (name == "scale" && (n == 1 || n == 2)) {
      t = Matrix(args[0], 0, 0, n == 2 ? args[1] : args[0], 0, 0);
    } else if (name == "rotate" && (n == 1 || n == 3)) {
      const double a = args[0] * kPi / 180.0;
      const double c = std::cos(a), s = std::sin(a);
      const double cx = n == 3 ? args[1] : 0, cy = n == 3 ? args[2] : 0;
      // translate(cx, cy) rotate(a) translate(-cx, -cy)
      t = Matrix(c, s, -s, c, cx - c * cx + s * cy, cy - s * cx - c * cy);
    } else if (name == "skewX" && n == 1) {
      t = Matrix(1, 0, std::tan(args[0] * kPi / 180.0), 1, 0, 0);
    } else if (name == "skewY" && n == 1) {
      t = Matrix(1, std::tan(args[0] * kPi / 180.0), 0, 1, 0, 0);
    } else {
      fail("unknown transform or wrong number of arguments: " + std::string(name) + " with " +
           std::to_string(n));
    }
    total = Compose(total, t);
    if (!IsFinite(total)) fail("not finite");
  }
  return total;
}

double LinearScale(const Transform& t) {
  return std::sqrt(std::abs(t.m[0] * t.m[4] - t.m[1] * t.m[3]));
}

bool IsFinite(const Transform& t) {
  for (double v : t.m) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

std::vector<std::pair<std::string, std::string>> ParseStyleDeclarations(std::string_view text) {
  std::string clean;
  clean.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 2, "/*") == 0) {
      const size_t end = text.find("*/", i + 2);
      if (end == std::string_view::npos) break;
      i = end + 1;
      continue;
    }
    clean.push_back(text[i]);
  }
  std::vector<std::pair<std::string, std::string>> declarations;
  size_t begin = 0;
  while (begin <= clean.size()) {
    size_t end = clean.find(';', begin);
    if (end == std::string::npos) end = clean.size();
    const std::string_view item = std::string_view(clean).substr(begin, end - begin);
    const size_t colon = item.find(':');
    if (colon != std::string_view::npos) {
      std::string_view value = Trim(item.substr(colon + 1));
      const size_t bang = value.find('!');
      if (bang != std::string_view::npos) value = Trim(value.substr(0, bang));
      declarations.emplace_back(ToLower(Trim(item.substr(0, colon))), std::string(value));
    }
    begin = end + 1;
  }
  return declarations;
}

std::string_view Trim(std::string_view text) {
  size_t b = 0, e = text.size();
  while (b < e && IsSvgSpace(text[b])) ++b;
  while (e > b && IsSvgSpace(text[e - 1])) --e;
  return text.substr(b, e - b);
}

std::string ToLower(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return lower;
}

}  // namespace mapalign::svg_internal
