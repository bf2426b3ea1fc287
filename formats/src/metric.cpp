// Pixel <-> metric frames. The pixel convention (x = column, y = row from the top, pixel centers
// at integers) is flipped against ROS's (cell (0,0) at the origin, y up), so every conversion
// goes through PixelToMetric and nowhere else.
#include <cmath>

#include "mapalign/formats.h"

namespace mapalign {

Transform PixelToMetric(const MapFrame& frame, int image_height) {
  // Pixel (x, y) is the center of grid cell (x, H - 1 - y), which lies at
  // ((x + 0.5) r, (H - 0.5 - y) r) in the grid's own axes, then the origin pose applies.
  const double r = frame.resolution;
  const double c = std::cos(frame.origin_yaw), s = std::sin(frame.origin_yaw);
  const double gx0 = 0.5 * r, gy0 = (image_height - 0.5) * r;  // the grid point of pixel (0, 0)
  Transform t;
  t.m = {c * r, s * r,  frame.origin_x + c * gx0 - s * gy0,
         s * r, -c * r, frame.origin_y + s * gx0 + c * gy0};
  return t;
}

MetricTransform ToMetric(const Transform& pixel_transform, const MapFrame& src, int src_height,
                         const MapFrame& dst, int dst_height) {
  Transform src_to_metric_inverse;
  if (!Invert(PixelToMetric(src, src_height), &src_to_metric_inverse)) {
    throw Error(Error::Kind::kInput, "source map frame has a zero resolution");
  }
  MetricTransform out;
  out.matrix =
      Compose(PixelToMetric(dst, dst_height), Compose(pixel_transform, src_to_metric_inverse));
  const auto& m = out.matrix.m;
  // Both frames are right-handed (the two row flips cancel), so the linear part is a rotation
  // times a scale for a similarity; for an affine fit these are its nearest similarity's.
  out.yaw = std::atan2(m[3] - m[1], m[0] + m[4]);
  out.scale = std::hypot(m[0] + m[4], m[3] - m[1]) / 2;
  out.x = m[2];
  out.y = m[5];
  return out;
}

proto::AlignOptions OptionsForFrames(const proto::AlignOptions& options,
                                     const std::optional<MapFrame>& src,
                                     const std::optional<MapFrame>& dst) {
  if (!options.hypothesizer().scale_about_resolutions() || !src || !dst ||
      !src->resolution_measured || !dst->resolution_measured || !(src->resolution > 0) ||
      !(dst->resolution > 0)) {
    return options;
  }
  const double ratio = src->resolution / dst->resolution;
  const double t = options.hypothesizer().measured_scale_tolerance();
  proto::AlignOptions moved = options;
  proto::HypothesizerOptions& h = *moved.mutable_hypothesizer();
  h.set_min_scale(t > 0 ? ratio / (1 + t) : h.min_scale() * ratio);
  h.set_max_scale(t > 0 ? ratio * (1 + t) : h.max_scale() * ratio);
  h.set_open_space_scale_ratio(0);  // the resolutions tell the scale: no guess from the rooms
  // Resolutions 1000x apart are wrong, not a window to search (and not a valid one): about 1,
  // the metric answer's scale will show the mismatch.
  if (!(h.min_scale() >= 0.001 && h.max_scale() <= 1000)) return options;
  return moved;
}

}  // namespace mapalign
