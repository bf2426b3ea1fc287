// The merged map: every placed map drawn into the frame's pixels, the frame's raster grown to
// hold them all.
#include <algorithm>
#include <cmath>
#include <string>

#include "mapalign/fleet.h"

namespace mapalign::fleet {
namespace {

constexpr double kMaxMergedPixels = 50e6;  // interpreter.max_pixels' default: what a map may be
constexpr uint8_t kWallBelow = 100;        // the stages' wall threshold (interpreter.wall_below)
constexpr uint8_t kFreeFrom = 200;         // at or above: free space

[[noreturn]] void Fail(const std::string& problem) {
  throw Error(Error::Kind::kInput, "merge: " + problem);
}

}  // namespace

MapImage MergePlaced(const std::vector<PlacedMap>& maps, int frame_width, int frame_height,
                     Point* origin_shift, double max_margin) {
  if (frame_width <= 0 || frame_height <= 0) Fail("the frame map is empty");
  // Pixel centers sit at integers, so a raster covers [-0.5, w - 0.5] x [-0.5, h - 0.5]; the
  // merged raster holds every output pixel whose square meets any map's (or the frame's).
  double x0 = -0.5, y0 = -0.5, x1 = frame_width - 0.5, y1 = frame_height - 0.5;
  std::vector<Transform> from_frame(maps.size());
  for (size_t i = 0; i < maps.size(); ++i) {
    const PlacedMap& m = maps[i];
    if (m.image == nullptr) Fail("map " + std::to_string(i) + " has no image");
    if (size_t(m.image->width) * size_t(m.image->height) != m.image->pixels.size()) {
      Fail("map " + std::to_string(i) + " has a raster of the wrong size");
    }
    for (double v : m.to_frame.m) {
      if (!std::isfinite(v)) Fail("map " + std::to_string(i) + " has a non-finite placement");
    }
    if (!Invert(m.to_frame, &from_frame[i])) {
      Fail("map " + std::to_string(i) + " has a degenerate placement");
    }
    if (m.image->width == 0 || m.image->height == 0) continue;
    const double w = m.image->width - 0.5, h = m.image->height - 0.5;
    for (const Point c : {Point{-0.5, -0.5}, Point{w, -0.5}, Point{-0.5, h}, Point{w, h}}) {
      const Point p = m.to_frame.Apply(c);
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
  }
  // At most `max_margin` frame sizes beyond the frame on each side: a placement far outside
  // the building (a wrong one) must not make every merged map huge.
  x0 = std::max(x0, -0.5 - max_margin * frame_width);
  y0 = std::max(y0, -0.5 - max_margin * frame_height);
  x1 = std::min(x1, frame_width - 0.5 + max_margin * frame_width);
  y1 = std::min(y1, frame_height - 0.5 + max_margin * frame_height);
  // Pixel q is in when its square (q - 0.5, q + 0.5) meets [x0, x1].
  const double qx0 = std::floor(x0 - 0.5) + 1, qy0 = std::floor(y0 - 0.5) + 1;
  const double qx1 = std::ceil(x1 + 0.5), qy1 = std::ceil(y1 + 0.5);  // exclusive
  if ((qx1 - qx0) * (qy1 - qy0) > kMaxMergedPixels) {
    Fail("the merged map would be " + std::to_string(qx1 - qx0) + " x " +
         std::to_string(qy1 - qy0) + " pixels, more than 50 M (are the placements right?)");
  }
  MapImage out;
  out.width = static_cast<int>(qx1 - qx0);
  out.height = static_cast<int>(qy1 - qy0);
  // Per pixel: bit 0 some map sees it free, bit 1 some map sees it occupied.
  std::vector<uint8_t> seen(size_t(out.width) * out.height, 0);
  for (size_t i = 0; i < maps.size(); ++i) {
    const MapImage& image = *maps[i].image;
    if (image.width == 0 || image.height == 0) continue;
    const auto& a = from_frame[i].m;
    // Only the output pixels under this map's warped rectangle (plus one for rounding).
    double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
    const double w = image.width - 0.5, h = image.height - 0.5;
    for (const Point c : {Point{-0.5, -0.5}, Point{w, -0.5}, Point{-0.5, h}, Point{w, h}}) {
      const Point p = maps[i].to_frame.Apply(c);
      bx0 = std::min(bx0, p.x), by0 = std::min(by0, p.y);
      bx1 = std::max(bx1, p.x), by1 = std::max(by1, p.y);
    }
    const int ys = std::max(0, static_cast<int>(std::floor(by0 - qy0)) - 1);
    const int ye = std::min(out.height, static_cast<int>(std::ceil(by1 - qy0)) + 2);
    const int xs = std::max(0, static_cast<int>(std::floor(bx0 - qx0)) - 1);
    const int xe = std::min(out.width, static_cast<int>(std::ceil(bx1 - qx0)) + 2);
    const double width = image.width, height = image.height;
    for (int y = ys; y < ye; ++y) {
      const double fy = y + qy0;
      uint8_t* row = seen.data() + size_t(y) * out.width;
      for (int x = xs; x < xe; ++x) {
        // Inverse mapping, nearest neighbour: the source pixel under this output pixel is
        // floor(s); in range only when 0 <= s < size, and there truncation is floor (a call
        // into libm on the baseline x86-64 build, most of the fleet's CPU with 64 robots).
        const double fx = x + qx0;
        const double sx = a[0] * fx + a[1] * fy + a[2] + 0.5;
        const double sy = a[3] * fx + a[4] * fy + a[5] + 0.5;
        if (!(sx >= 0 && sy >= 0 && sx < width && sy < height)) continue;
        const uint8_t v = image.at(static_cast<int>(sx), static_cast<int>(sy));
        row[x] |= v < kWallBelow ? 2 : v >= kFreeFrom ? 1 : 0;
      }
    }
  }
  out.pixels.resize(seen.size());
  for (size_t i = 0; i < seen.size(); ++i) {
    out.pixels[i] = seen[i] & 2 ? kOccupiedGray : seen[i] & 1 ? kFreeGray : kUnknownGray;
  }
  if (origin_shift) *origin_shift = {qx0, qy0};
  return out;
}

MapFrame MergedFrame(const MapFrame& frame, int frame_height, const Point& origin_shift,
                     int merged_height) {
  // PixelToMetric puts pixel (x, y) at origin + R(yaw) ((x + 0.5) r, (H - 0.5 - y) r); merged
  // pixel p must land where frame pixel p + shift does, so the origin moves by
  // R(yaw) (shift.x r, (H_frame - shift.y - H_merged) r).
  const double r = frame.resolution;
  const double c = std::cos(frame.origin_yaw), s = std::sin(frame.origin_yaw);
  const double dx = origin_shift.x * r;
  const double dy = (double(frame_height) - origin_shift.y - double(merged_height)) * r;
  MapFrame out = frame;
  out.origin_x = frame.origin_x + c * dx - s * dy;
  out.origin_y = frame.origin_y + s * dx + c * dy;
  return out;
}

}  // namespace mapalign::fleet
