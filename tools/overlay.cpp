#include "overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "mapalign/image_io.h"

namespace mapalign::cli {
namespace {

cv::Mat AsMat(const MapImage& map) {
  return cv::Mat(map.height, map.width, CV_8UC1, const_cast<uint8_t*>(map.pixels.data()));
}

struct LegendItem {
  cv::Scalar color;
  std::string label;
};

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTextScale = 0.45;
constexpr int kPad = 6, kRow = 20, kSwatch = 12;

int TextWidth(const std::string& text) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, kTextScale, 1, &baseline).width;
}

// `text` broken at spaces into lines no wider than `width` px (a word longer than that is cut
// at a character so that nothing runs past the edge).
std::vector<std::string> Wrap(const std::string& text, int width) {
  std::vector<std::string> lines;
  std::istringstream words(text);
  std::string word, line;
  while (words >> word) {
    while (TextWidth(word) > width && word.size() > 1) {
      size_t n = word.size() - 1;
      while (n > 1 && TextWidth(word.substr(0, n)) > width) --n;
      if (!line.empty()) lines.push_back(line), line.clear();
      lines.push_back(word.substr(0, n));
      word = word.substr(n);
    }
    const std::string longer = line.empty() ? word : line + " " + word;
    if (TextWidth(longer) <= width || line.empty()) {
      line = longer;
    } else {
      lines.push_back(line);
      line = word;
    }
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

// The picture under a white legend: the text lines (wrapped), then the swatches flowing left to
// right and onto new rows, everything measured so that it stays inside the picture's width
// (widened to at least 360 px for small maps).
cv::Mat WithLegend(const cv::Mat& picture, const std::string& text,
                   const std::vector<LegendItem>& items) {
  const int width = std::max(picture.cols, 360);
  const std::vector<std::string> lines = Wrap(text, width - 2 * kPad);
  struct Placed {
    int x, row;
  };
  std::vector<Placed> placed;
  int x = kPad, row = 0;
  for (const LegendItem& item : items) {
    const int w = kSwatch + 4 + TextWidth(item.label);
    if (x > kPad && x + w > width - kPad) x = kPad, ++row;
    placed.push_back({x, row});
    x += w + 16;
  }
  const int rows = static_cast<int>(lines.size()) + (items.empty() ? 0 : row + 1);
  const int legend = rows * kRow + kPad;
  cv::Mat out(picture.rows + legend, width, CV_8UC3, cv::Scalar(255, 255, 255));
  picture.copyTo(out(cv::Rect(0, legend, picture.cols, picture.rows)));
  for (size_t i = 0; i < lines.size(); ++i) {
    cv::putText(out, lines[i], cv::Point(kPad, kRow * int(i + 1) - 4), kFont, kTextScale,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const int first = static_cast<int>(lines.size());
  for (size_t i = 0; i < items.size(); ++i) {
    const int baseline_y = kRow * (first + placed[i].row + 1) - 4;
    cv::rectangle(out, cv::Rect(placed[i].x, baseline_y - 10, kSwatch, kSwatch), items[i].color,
                  cv::FILLED);
    cv::putText(out, items[i].label, cv::Point(placed[i].x + kSwatch + 4, baseline_y), kFont,
                kTextScale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return out;
}

void WritePicture(cv::Mat picture, const std::string& path) {
  if (!picture.isContinuous()) picture = picture.clone();
  WritePng(path, picture.cols, picture.rows, 3, picture.ptr<uint8_t>(0));
}

cv::Point Px(const Point& p) {
  return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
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
  if (result.has_estimate) {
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

  char text[512];
  if (result.has_estimate) {
    const Similarity s = ToSimilarity(result.transform);
    std::snprintf(text, sizeof(text), "score %.4f  scale %.4f  rotation %.2f deg  t (%.1f, %.1f)",
                  result.score, s.scale, s.rotation_deg, s.tx, s.ty);
  } else {
    std::snprintf(text, sizeof(text), "no alignment: %.400s", result.reason.c_str());
  }
  WritePicture(WithLegend(canvas, text,
                          {{cv::Scalar(40, 40, 40), "destination walls"},
                           {cv::Scalar(255, 0, 255), "source walls (warped)"},
                           {cv::Scalar(130, 0, 130), "both"},
                           {cv::Scalar(245, 230, 218), "source free"}}),
               path);
}

void WriteArrangementPng(const MapImage& map, const Arrangement& arrangement,
                         const std::string& path) {
  cv::Mat canvas;
  cv::cvtColor(AsMat(map), canvas, cv::COLOR_GRAY2BGR);
  cv::Mat fill = canvas.clone();
  for (size_t i = 0; i < arrangement.faces.size(); ++i) {
    // Golden-angle hues give neighbouring indices clearly different colors.
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(static_cast<int>(i * 137.508) % 180, 160, 230));
    cv::Mat bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    // fillPoly fills the rings even-odd: the face's holes stay unfilled.
    std::vector<std::vector<cv::Point>> rings(1);
    for (const Point& p : arrangement.faces[i].polygon) rings[0].push_back(Px(p));
    for (const Polygon& hole : arrangement.faces[i].holes) {
      rings.emplace_back();
      for (const Point& p : hole) rings.back().push_back(Px(p));
    }
    cv::fillPoly(fill, rings, cv::Scalar(c[0], c[1], c[2]));
  }
  cv::addWeighted(canvas, 0.45, fill, 0.55, 0, canvas);
  const cv::Scalar kLine(160, 160, 160), kWall(0, 0, 200), kLabel(0, 0, 0);
  for (const Segment& s : arrangement.lines) cv::line(canvas, Px(s.a), Px(s.b), kLine, 1);
  for (const Segment& s : arrangement.walls) cv::line(canvas, Px(s.a), Px(s.b), kWall, 2);
  // Labels: the face index on a white box at its center, so it reads on any fill.
  for (size_t i = 0; i < arrangement.faces.size(); ++i) {
    const std::string id = std::to_string(i);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(id, kFont, 0.4, 1, &baseline);
    const cv::Point c = Px(arrangement.faces[i].center);
    const cv::Point origin(c.x - size.width / 2, c.y + size.height / 2);
    cv::rectangle(
        canvas, cv::Rect(origin.x - 2, origin.y - size.height - 2, size.width + 4, size.height + 4),
        cv::Scalar(255, 255, 255), cv::FILLED);
    cv::putText(canvas, id, origin, kFont, 0.4, kLabel, 1, cv::LINE_AA);
  }
  char text[256];
  std::snprintf(text, sizeof(text),
                "%zu faces (index = faces[i] in the JSON, at each center), %zu lines, %zu walls "
                "kept, orientations %s",
                arrangement.faces.size(), arrangement.lines.size(), arrangement.walls.size(),
                [&] {
                  std::string o;
                  for (double d : arrangement.orientations_deg) {
                    char b[32];
                    std::snprintf(b, sizeof b, "%s%.2f", o.empty() ? "" : ", ", d);
                    o += b;
                  }
                  return o.empty() ? std::string("none") : o + " deg";
                }()
                    .c_str());
  WritePicture(WithLegend(canvas, text,
                          {{cv::Scalar(120, 200, 230), "face (one color each)"},
                           {kWall, "wall kept after pruning"},
                           {kLine, "detected line"}}),
               path);
}

}  // namespace mapalign::cli
