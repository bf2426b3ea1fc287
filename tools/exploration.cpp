#include "exploration.h"

#include <algorithm>
#include <deque>
#include <opencv2/imgproc.hpp>

#include "mapalign/formats.h"

namespace mapalign::cli {

std::vector<int> ExplorationOrder(const MapImage& map) {
  const int w = map.width, h = map.height;
  std::vector<int> steps(map.pixels.size(), -1);
  double sx = 0, sy = 0;
  long n = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (map.at(x, y) >= 200) sx += x, sy += y, ++n;
    }
  }
  if (n == 0) return steps;
  long best = -1;
  double best_d = 1e300;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double d = (x - sx / n) * (x - sx / n) + (y - sy / n) * (y - sy / n);
      if (map.at(x, y) >= 200 && d < best_d) best_d = d, best = long(y) * w + x;
    }
  }
  // A wall is seen to a depth of a few pixels (the blur of a scanned wall) but neither walked
  // nor seen through: from a wall pixel the walk only goes on into the same wall, so the map
  // keeps its walls' thickness, as a robot's own map would.
  constexpr int kWallDepth = 6;
  std::vector<uint8_t> depth(map.pixels.size(), 0);  // consecutive wall pixels walked
  std::deque<long> queue{best};
  steps[best] = 0;
  while (!queue.empty()) {
    const long p = queue.front();
    queue.pop_front();
    const bool in_wall = map.pixels[p] < 100;
    if (in_wall && depth[p] >= kWallDepth) continue;
    const int x = p % w, y = p / w;
    for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const int qx = x + dx, qy = y + dy;
      if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
      const long q = long(qy) * w + qx;
      const uint8_t v = map.pixels[q];
      if (steps[q] >= 0 || (v >= 100 && v < 200)) continue;  // seen, or unknown
      if (in_wall && v >= 200) continue;                     // free space behind a wall
      steps[q] = steps[p] + 1;
      depth[q] = v < 100 ? static_cast<uint8_t>(depth[p] + 1) : 0;
      queue.push_back(q);
    }
  }
  // What is seen from the walk beyond its reach: every known pixel within a few pixels of a
  // walked one (the wall behind a desk, the far side of a shelf), seen when its nearest walked
  // pixel was.
  constexpr int kSightPx = 8;
  for (int round = 0; round < kSightPx; ++round) {
    std::vector<int> next = steps;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const long p = long(y) * w + x;
        const uint8_t v = map.pixels[p];
        if (steps[p] >= 0 || (v >= 100 && v < 200)) continue;
        int seen = -1;
        for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
          const int s = steps[long(qy) * w + qx];
          if (s >= 0 && (seen < 0 || s < seen)) seen = s;
        }
        if (seen >= 0) next[p] = seen + 1;
      }
    }
    steps = std::move(next);
  }
  return steps;
}

MapImage Revealed(const MapImage& map, const std::vector<int>& order, double fraction) {
  const int last = *std::max_element(order.begin(), order.end());
  const int limit = static_cast<int>(last * fraction);
  MapImage out = map;
  for (size_t p = 0; p < out.pixels.size(); ++p) {
    if (order[p] < 0 || order[p] > limit) out.pixels[p] = kUnknownGray;
  }
  return out;
}

MapImage CorridorsOnly(const MapImage& map, int door_px) {
  const int w = map.width, h = map.height;
  const size_t n = map.pixels.size();
  const cv::Mat pixels(h, w, CV_8U, const_cast<uint8_t*>(map.pixels.data()));
  const cv::Mat free = pixels >= 200;
  const size_t free_count = cv::countNonZero(free);
  const int half = std::max(1, door_px / 2);
  // Clearance: chessboard distance to the nearest pixel that is not free, the image border
  // counting as one.
  cv::Mat sources = free.clone();
  cv::rectangle(sources, cv::Rect(0, 0, w, h), cv::Scalar(0));
  cv::Mat clear;
  cv::distanceTransform(sources, clear, cv::DIST_C, 3, CV_32F);
  // Places: 4-connected pixels with more clearance than half a door.
  cv::Mat labels;
  const int count = cv::connectedComponents(clear > half, labels, 4, CV_32S);
  struct Place {
    size_t area = 0;
    float widest = 0;
  };
  std::vector<Place> places(count);  // [0] is the background
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      Place& place = places[labels.at<int>(y, x)];
      place.area += 1;
      place.widest = std::max(place.widest, clear.at<float>(y, x));
    }
  }
  int corridor = -1;
  double most = 0;
  for (size_t i = 1; i < places.size(); ++i) {
    if (places[i].area * 50 < free_count) continue;  // under 2 % of the free space
    const double elongation =
        double(places[i].area) / (double(places[i].widest) * places[i].widest);
    if (elongation > most) most = elongation, corridor = static_cast<int>(i);
  }
  if (corridor < 0) {
    MapImage none = map;
    none.pixels.clear();
    return none;
  }
  // Grown back through free space by what the clearance cut off (to the walls, and as far into
  // a doorway), then into the walls met, a few pixels deep (not through them).
  constexpr int kWallDepth = 6;
  std::vector<int> reach(n, -1);     // 4-connected steps from the corridor through free space
  std::vector<uint8_t> depth(n, 0);  // consecutive wall pixels walked
  std::deque<long> queue;
  for (long p = 0; p < long(n); ++p) {
    if (labels.at<int>(int(p / w), int(p % w)) == corridor) reach[p] = 0, queue.push_back(p);
  }
  while (!queue.empty()) {
    const long p = queue.front();
    queue.pop_front();
    const bool in_wall = map.pixels[p] < 100;
    // 2 x half: the clearance is a chessboard distance, steps are 4-connected.
    if ((!in_wall && reach[p] >= 2 * half) || (in_wall && depth[p] >= kWallDepth)) continue;
    const int x = p % w, y = p / w;
    for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const int qx = x + dx, qy = y + dy;
      if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
      const long q = long(qy) * w + qx;
      const uint8_t v = map.pixels[q];
      if (reach[q] >= 0 || (v >= 100 && v < 200)) continue;  // seen, or unknown
      if (in_wall && v >= 200) continue;                     // free space behind a wall
      reach[q] = reach[p] + (v < 100 ? 0 : 1);
      depth[q] = v < 100 ? static_cast<uint8_t>(depth[p] + 1) : 0;
      queue.push_back(q);
    }
  }
  MapImage out = map;
  for (size_t p = 0; p < n; ++p) {
    if (reach[p] < 0) out.pixels[p] = kUnknownGray;
  }
  return out;
}

}  // namespace mapalign::cli
