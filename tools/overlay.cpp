#include "overlay.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "mapalign/image_io.h"

namespace mapalign::cli {
namespace {

cv::Mat AsMat(const MapImage& map) {
  return cv::Mat(map.height, map.width, CV_8UC1, const_cast<uint8_t*>(map.pixels.data()));
}

}  // namespace

void WriteOverlayPng(const MapImage& src, const MapImage& dst, const AlignmentResult& result,
                     const std::string& path) {
  const cv::Mat d = AsMat(dst);
  cv::Mat canvas(d.size(), CV_8UC3);
  const cv::Vec3b kDstWall(40, 40, 40), kDstFree(235, 235, 235), kDstUnknown(200, 200, 200);
  const cv::Vec3b kSrcWall(255, 0, 255), kSrcFree(255, 225, 200), kBoth(130, 0, 130);
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 0; x < d.cols; ++x) {
      const uint8_t v = d.at<uint8_t>(y, x);
      canvas.at<cv::Vec3b>(y, x) = v < 100 ? kDstWall : (v > 200 ? kDstFree : kDstUnknown);
    }
  }
  cv::Mat warped;  // the source in the destination frame (empty when not aligned)
  if (result.aligned) {
    const auto& m = result.transform.m;
    const cv::Mat affine = (cv::Mat_<double>(2, 3) << m[0], m[1], m[2], m[3], m[4], m[5]);
    cv::warpAffine(AsMat(src), warped, affine, d.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                   cv::Scalar(127));
    for (int y = 0; y < d.rows; ++y) {
      for (int x = 0; x < d.cols; ++x) {
        const uint8_t s = warped.at<uint8_t>(y, x);
        cv::Vec3b& c = canvas.at<cv::Vec3b>(y, x);
        if (s < 100) {
          c = d.at<uint8_t>(y, x) < 100 ? kBoth : kSrcWall;
        } else if (s > 200 && d.at<uint8_t>(y, x) >= 100) {
          c = cv::Vec3b((c[0] + kSrcFree[0]) / 2, (c[1] + kSrcFree[1]) / 2,
                        (c[2] + kSrcFree[2]) / 2);
        }
      }
    }
  }

  // Crop to what there is to see: the destination's explored part and the warped source, with
  // a margin (as evaluate.py's overlays do), so that a small map in a large frame stays legible.
  cv::Mat seen(d.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 0; x < d.cols; ++x) {
      const uint8_t v = d.at<uint8_t>(y, x);
      if (v < 100 || v > 200 || (!warped.empty() && warped.at<uint8_t>(y, x) != 127)) {
        seen.at<uint8_t>(y, x) = 255;
      }
    }
  }
  cv::Rect box = cv::boundingRect(seen);
  if (box.area() > 0) {
    constexpr int kMargin = 30;
    box = cv::Rect(box.x - kMargin, box.y - kMargin, box.width + 2 * kMargin,
                   box.height + 2 * kMargin) &
          cv::Rect(0, 0, d.cols, d.rows);
    canvas = canvas(box).clone();
  }

  // Legend bar: at least 560 px wide so the text fits.
  const int width = std::max(canvas.cols, 560);
  cv::Mat out(canvas.rows + 60, width, CV_8UC3, cv::Scalar(255, 255, 255));
  canvas.copyTo(out(cv::Rect(0, 60, canvas.cols, canvas.rows)));
  char line1[256];
  if (result.aligned) {
    const Similarity s = ToSimilarity(result.transform);
    std::snprintf(line1, sizeof(line1), "score %.4f  scale %.4f  rotation %.2f deg  t (%.1f, %.1f)",
                  result.score, s.scale, s.rotation_deg, s.tx, s.ty);
  } else {
    std::snprintf(line1, sizeof(line1), "no alignment: %.200s", result.reason.c_str());
  }
  cv::putText(out, line1, cv::Point(6, 22), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  const int y = 46;
  cv::rectangle(out, cv::Rect(6, y - 10, 12, 12), cv::Scalar(40, 40, 40), cv::FILLED);
  cv::putText(out, "destination walls", cv::Point(22, y), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::rectangle(out, cv::Rect(170, y - 10, 12, 12), cv::Scalar(255, 0, 255), cv::FILLED);
  cv::putText(out, "source walls (warped)", cv::Point(186, y), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::rectangle(out, cv::Rect(360, y - 10, 12, 12), cv::Scalar(130, 0, 130), cv::FILLED);
  cv::putText(out, "both", cv::Point(376, y), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0),
              1, cv::LINE_AA);
  cv::rectangle(out, cv::Rect(420, y - 10, 12, 12), cv::Scalar(245, 230, 218), cv::FILLED);
  cv::putText(out, "source free", cv::Point(436, y), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!out.isContinuous()) out = out.clone();
  WritePng(path, out.cols, out.rows, 3, out.ptr<uint8_t>(0));
}

}  // namespace mapalign::cli
