#include "floor_plan.h"

#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "mapalign/image_io.h"

namespace mapalign::testing {
namespace {

cv::Mat ToMat(const MapImage& map) {
  return cv::Mat(map.height, map.width, CV_8UC1, const_cast<uint8_t*>(map.pixels.data())).clone();
}

MapImage FromMat(const cv::Mat& mat) {
  MapImage map;
  map.width = mat.cols;
  map.height = mat.rows;
  map.pixels.assign(mat.datastart, mat.dataend);
  return map;
}

}  // namespace

MapImage Draw(const FloorPlan& plan) {
  cv::Mat img(plan.height, plan.width, CV_8UC1, cv::Scalar(127));
  const int t = plan.wall_thickness;
  for (const Rect& r : plan.rooms) {
    cv::rectangle(img, cv::Point(r.x0 - t, r.y0 - t), cv::Point(r.x1 + t - 1, r.y1 + t - 1),
                  cv::Scalar(0), cv::FILLED);
  }
  for (const Rect& r : plan.rooms) {
    cv::rectangle(img, cv::Point(r.x0, r.y0), cv::Point(r.x1 - 1, r.y1 - 1), cv::Scalar(255),
                  cv::FILLED);
  }
  for (const Rect& d : plan.doors) {
    cv::rectangle(img, cv::Point(d.x0, d.y0), cv::Point(d.x1 - 1, d.y1 - 1), cv::Scalar(255),
                  cv::FILLED);
  }
  return FromMat(img);
}

FloorPlan TwoRoomPlan() {
  FloorPlan plan;
  plan.width = 400;
  plan.height = 300;
  plan.rooms = {{50, 50, 190, 250}, {196, 50, 350, 250}};
  plan.doors = {{188, 130, 198, 170}};
  return plan;
}

FloorPlan OfficePlan() {
  FloorPlan plan;
  plan.width = 640;
  plan.height = 480;
  // Corridor across the middle.
  plan.rooms.push_back({40, 210, 600, 260});
  // Rooms above (different widths so no symmetry), below.
  plan.rooms.push_back({40, 60, 170, 204});
  plan.rooms.push_back({176, 60, 360, 204});
  plan.rooms.push_back({366, 100, 470, 204});
  plan.rooms.push_back({476, 60, 600, 204});
  plan.rooms.push_back({40, 266, 240, 420});
  plan.rooms.push_back({246, 266, 330, 380});
  plan.rooms.push_back({336, 266, 600, 440});
  // Doors into the corridor.
  plan.doors = {{90, 202, 120, 212},  {250, 202, 280, 212}, {400, 202, 430, 212},
                {520, 202, 550, 212}, {120, 258, 150, 268}, {270, 258, 300, 268},
                {450, 258, 480, 268}};
  return plan;
}

FloorPlan RingHallPlan() {
  FloorPlan plan;
  plan.width = 800;
  plan.height = 640;
  // The hall's four legs (wide, so that pruning opens its corners), then the block.
  plan.rooms = {{40, 40, 760, 160},   {40, 480, 760, 600},  {40, 166, 160, 474},
                {640, 166, 760, 474}, {166, 166, 400, 474}, {406, 166, 634, 474}};
  // The legs are one space (the walls between them go); doors into and through the block.
  plan.doors = {{40, 158, 160, 168},  {640, 158, 760, 168}, {40, 472, 160, 482},
                {640, 472, 760, 482}, {398, 300, 408, 340}, {250, 472, 290, 482}};
  return plan;
}

Distortion FleetRobotView(int k, const Rect& keep) {
  Distortion d;
  d.width = 1100;
  d.height = 1100;
  const Similarity turn{0.9 + 0.1 * k, 20.0 + 35.0 * k, 0, 0};
  const Point middle = FromSimilarity(turn).Apply({320, 240});
  d.similarity = {turn.scale, turn.rotation_deg, 550 - middle.x, 550 - middle.y};
  d.noise_fraction = 0.001;
  d.seed = static_cast<unsigned>(11 + k);
  d.keep = keep;
  return d;
}

MapImage Distort(const MapImage& map, const Distortion& d) {
  cv::Mat src = ToMat(map);
  if (d.keep.x1 > d.keep.x0 && d.keep.y1 > d.keep.y0) {
    cv::Mat cropped(src.size(), CV_8UC1, cv::Scalar(127));
    cv::Rect roi(d.keep.x0, d.keep.y0, d.keep.x1 - d.keep.x0, d.keep.y1 - d.keep.y0);
    roi &= cv::Rect(0, 0, src.cols, src.rows);
    src(roi).copyTo(cropped(roi));
    src = cropped;
  }
  const Transform t = FromSimilarity(d.similarity);
  cv::Mat m = (cv::Mat_<double>(2, 3) << t.m[0], t.m[1], t.m[2], t.m[3], t.m[4], t.m[5]);
  const int w = d.width > 0 ? d.width : map.width;
  const int h = d.height > 0 ? d.height : map.height;
  cv::Mat out;
  cv::warpAffine(src, out, m, cv::Size(w, h), cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                 cv::Scalar(127));
  if (d.noise_fraction > 0) {
    std::mt19937 rng(d.seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int y = 0; y < out.rows; ++y) {
      for (int x = 0; x < out.cols; ++x) {
        if (u(rng) < d.noise_fraction) out.at<uint8_t>(y, x) = u(rng) < 0.5 ? 0 : 255;
      }
    }
  }
  return FromMat(out);
}

void WritePng(const MapImage& map, const std::string& path) {
  mapalign::WritePng(path, map.width, map.height, 1, map.pixels.data());
}

}  // namespace mapalign::testing
