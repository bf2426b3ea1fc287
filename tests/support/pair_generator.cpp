#include "pair_generator.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "floor_plan.h"

namespace mapalign::testing {
namespace {

constexpr uint8_t kWall = 0, kFree = 255, kUnknown = 127;

using Rng = std::mt19937;

// An empty range (small blocks) gives its lower end.
int UniformInt(Rng& rng, int lo, int hi) {
  return hi <= lo ? lo : std::uniform_int_distribution<int>(lo, hi)(rng);
}
double Uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

MapImage FromMat(const cv::Mat& mat) {
  MapImage map;
  map.width = mat.cols;
  map.height = mat.rows;
  map.pixels.assign(mat.datastart, mat.dataend);
  return map;
}

cv::Mat ToMat(const MapImage& map) {
  return cv::Mat(map.height, map.width, CV_8UC1, const_cast<uint8_t*>(map.pixels.data())).clone();
}

// Rooms tiling a block: each split of a rectangle leaves a wall with one door in it.
struct Block {
  std::vector<cv::Rect> rooms;
  std::vector<cv::Rect> doors;  // centred on the wall they open, as thick as the wall + 2
};

void Split(const cv::Rect& r, int min_room, int wall, Rng& rng, Block* block, int depth = 0) {
  const bool can_x = r.width >= 2 * min_room, can_y = r.height >= 2 * min_room;
  // Rooms stop splitting at random once they are of a plausible size.
  const bool stop = (!can_x && !can_y) || (depth >= 2 && Uniform(rng, 0, 1) < 0.3);
  if (stop) {
    block->rooms.push_back(r);
    return;
  }
  const bool along_x = can_x && (!can_y || r.width > r.height || Uniform(rng, 0, 1) < 0.3);
  const int door = UniformInt(rng, 22, 36);
  if (along_x) {
    const int cut = r.x + UniformInt(rng, min_room, r.width - min_room);
    Split({r.x, r.y, cut - r.x, r.height}, min_room, wall, rng, block, depth + 1);
    Split({cut, r.y, r.x + r.width - cut, r.height}, min_room, wall, rng, block, depth + 1);
    const int y = r.y + UniformInt(rng, wall + 4, std::max(wall + 4, r.height - door - wall - 4));
    block->doors.push_back({cut - wall / 2 - 1, y, wall + 2, door});
  } else {
    const int cut = r.y + UniformInt(rng, min_room, r.height - min_room);
    Split({r.x, r.y, r.width, cut - r.y}, min_room, wall, rng, block, depth + 1);
    Split({r.x, cut, r.width, r.y + r.height - cut}, min_room, wall, rng, block, depth + 1);
    const int x = r.x + UniformInt(rng, wall + 4, std::max(wall + 4, r.width - door - wall - 4));
    block->doors.push_back({x, cut - wall / 2 - 1, door, wall + 2});
  }
}

// The symbols a drawing program puts in a plan, in 1 px lines: each door's leaf and swing arc
// in its opening, windows (three thin lines along the wall) in stretches of the outer wall, and
// room labels. Arcs and leaves touch the walls, so they are not clutter; letters are.
void DrawSymbols(const Block& block, const cv::Rect& outline, int wall, Rng& rng, cv::Mat* canvas) {
  const int h = wall / 2;
  const cv::Scalar ink(kWall);
  for (const cv::Rect& d : block.doors) {
    const bool along_y = d.width < d.height;  // the opening runs along y: a wall along y
    const int span = along_y ? d.height : d.width;
    const bool hinge_first = Uniform(rng, 0, 1) < 0.5;
    const int side = Uniform(rng, 0, 1) < 0.5 ? 1 : -1;
    const int centre = along_y ? d.x + d.width / 2 : d.y + d.height / 2;
    const int from = along_y ? d.y : d.x, to = from + span;
    const cv::Point hinge = along_y ? cv::Point(centre, hinge_first ? from : to)
                                    : cv::Point(hinge_first ? from : to, centre);
    const cv::Point leaf = along_y ? cv::Point(side * span, 0) : cv::Point(0, side * span);
    const cv::Point jamb = along_y ? cv::Point(0, hinge_first ? span : -span)
                                   : cv::Point(hinge_first ? span : -span, 0);
    cv::line(*canvas, hinge, hinge + leaf, ink, 1);
    double a = std::atan2(leaf.y, leaf.x) * 180 / CV_PI,
           b = std::atan2(jamb.y, jamb.x) * 180 / CV_PI;
    if (std::abs(a - b) > 180) (a < b ? a : b) += 360;
    cv::ellipse(*canvas, hinge, cv::Size(span, span), 0, std::min(a, b), std::max(a, b), ink, 1);
  }
  // Windows: a stretch of the outer wall opened and crossed by three lines, on most sides.
  for (int s = 0; s < 4; ++s) {
    const bool horizontal = s < 2;
    const int length = horizontal ? outline.width : outline.height;
    const int windows = Uniform(rng, 0, 1) < 0.6 ? UniformInt(rng, 1, 3) : 0;
    for (int k = 0; k < windows && length > 120; ++k) {
      const int l = UniformInt(rng, 24, 50), at = UniformInt(rng, 40, length - 40 - l);
      const int face = s == 0   ? outline.y
                       : s == 1 ? outline.y + outline.height
                       : s == 2 ? outline.x
                                : outline.x + outline.width;
      const cv::Rect opening = horizontal ? cv::Rect(outline.x + at, face - h, l, wall)
                                          : cv::Rect(face - h, outline.y + at, wall, l);
      cv::rectangle(*canvas, opening, cv::Scalar(kFree), cv::FILLED);
      for (int o : {-h, 0, wall - h - 1}) {
        if (horizontal) {
          cv::line(*canvas, {opening.x, face + o}, {opening.x + l - 1, face + o}, ink, 1);
        } else {
          cv::line(*canvas, {face + o, opening.y}, {face + o, opening.y + l - 1}, ink, 1);
        }
      }
    }
  }
  static const char* const kLabels[] = {"OFFICE", "WC",    "STORE",  "LAB",  "KITCHEN", "MEETING",
                                        "2.14",   "A-103", "ROOM 7", "ELEC", "COPY"};
  for (const cv::Rect& r : block.rooms) {
    if (Uniform(rng, 0, 1) > 0.7) continue;
    const char* label = kLabels[UniformInt(rng, 0, 10)];
    const double scale = Uniform(rng, 0.35, 0.5);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
    if (size.width + 2 * wall + 8 > r.width || size.height + 2 * wall + 8 > r.height) continue;
    const cv::Point at(r.x + UniformInt(rng, h + 4, r.width - h - 4 - size.width),
                       r.y + UniformInt(rng, h + 4 + size.height, r.height - h - 4));
    cv::putText(*canvas, label, at, cv::FONT_HERSHEY_SIMPLEX, scale, ink, 1);
  }
}

// Walls `wall` thick between rooms and around the block; the canvas keeps its other pixels.
// With `symbols`, the plan's symbols too (DrawSymbols), drawn with that generator.
void DrawBlock(const Block& block, const cv::Rect& outline, int wall, cv::Mat* canvas,
               Rng* symbols) {
  const int h = wall / 2;
  cv::rectangle(
      *canvas,
      cv::Rect(outline.x - h, outline.y - h, outline.width + 2 * h, outline.height + 2 * h),
      cv::Scalar(kWall), cv::FILLED);
  for (const cv::Rect& r : block.rooms) {
    cv::rectangle(*canvas, cv::Rect(r.x + h, r.y + h, r.width - 2 * h, r.height - 2 * h),
                  cv::Scalar(kFree), cv::FILLED);
  }
  for (const cv::Rect& d : block.doors) cv::rectangle(*canvas, d, cv::Scalar(kFree), cv::FILLED);
  if (symbols != nullptr) DrawSymbols(block, outline, wall, *symbols, canvas);
}

cv::Mat RoomsPlan(Rng& rng, int width, int height, int wall, Rng* symbols) {
  const int margin = 40;
  cv::Mat canvas(height + 2 * margin, width + 2 * margin, CV_8UC1, cv::Scalar(kUnknown));
  const cv::Rect outline(margin, margin, width, height);
  Block block;
  // Half of the buildings have a corridor along their length, rooms split on both sides.
  if (Uniform(rng, 0, 1) < 0.5) {
    const bool horizontal = width >= height;
    const int corridor = UniformInt(rng, 36, 60);
    const int length = horizontal ? height : width;
    const int at = UniformInt(rng, length / 3, 2 * length / 3 - corridor);
    cv::Rect a, c, b;
    if (horizontal) {
      a = {outline.x, outline.y, width, at};
      c = {outline.x, outline.y + at, width, corridor};
      b = {outline.x, outline.y + at + corridor, width, height - at - corridor};
    } else {
      a = {outline.x, outline.y, at, height};
      c = {outline.x + at, outline.y, corridor, height};
      b = {outline.x + at + corridor, outline.y, width - at - corridor, height};
    }
    const size_t first_b = [&] {
      Split(a, UniformInt(rng, 70, 110), wall, rng, &block);
      return block.rooms.size();
    }();
    Split(b, UniformInt(rng, 70, 110), wall, rng, &block);
    block.rooms.push_back(c);
    // Every room along the corridor opens onto it.
    for (size_t i = 0; i + 1 < block.rooms.size(); ++i) {
      const cv::Rect& r = block.rooms[i];
      const bool in_a = i < first_b;
      const int door = UniformInt(rng, 22, 32);
      if (horizontal) {
        const int edge = in_a ? r.y + r.height : r.y;
        if (edge != (in_a ? c.y : c.y + c.height)) continue;
        const int x =
            r.x + UniformInt(rng, wall + 4, std::max(wall + 4, r.width - door - wall - 4));
        block.doors.push_back({x, edge - wall / 2 - 1, door, wall + 2});
      } else {
        const int edge = in_a ? r.x + r.width : r.x;
        if (edge != (in_a ? c.x : c.x + c.width)) continue;
        const int y =
            r.y + UniformInt(rng, wall + 4, std::max(wall + 4, r.height - door - wall - 4));
        block.doors.push_back({edge - wall / 2 - 1, y, wall + 2, door});
      }
    }
  } else {
    Split(outline, UniformInt(rng, 70, 120), wall, rng, &block);
  }
  DrawBlock(block, outline, wall, &canvas, symbols);
  return canvas;
}

// A door across the wall on side `side` of room r (0 top, 1 bottom, 2 left, 3 right).
cv::Rect DoorOn(const cv::Rect& r, int side, int wall, Rng& rng) {
  const int door = UniformInt(rng, 22, 32);
  if (side < 2) {
    const int y = side == 0 ? r.y : r.y + r.height;
    const int x = r.x + UniformInt(rng, wall + 4, std::max(wall + 4, r.width - door - wall - 4));
    return {x, y - wall / 2 - 1, door, wall + 2};
  }
  const int x = side == 2 ? r.x : r.x + r.width;
  const int y = r.y + UniformInt(rng, wall + 4, std::max(wall + 4, r.height - door - wall - 4));
  return {x - wall / 2 - 1, y, wall + 2, door};
}

// A wide hall running all the way around a core of rooms, rooms along most outer walls: the
// core is an island inside the hall's region (a face with a hole).
cv::Mat RingHallPlan(Rng& rng, int wall, Rng* symbols) {
  const int margin = 40, h = wall / 2;
  const int width = UniformInt(rng, 600, 850), height = UniformInt(rng, 500, 700);
  const int hall = UniformInt(rng, 60, 100), band = UniformInt(rng, 80, 120);
  cv::Mat canvas(height + 2 * margin, width + 2 * margin, CV_8UC1, cv::Scalar(kUnknown));
  const cv::Rect outline(margin, margin, width, height);
  bool banded[4];  // top, bottom, left, right: rooms between the hall and the outer wall
  for (bool& b : banded) b = Uniform(rng, 0, 1) < 0.75;
  const int top = banded[0] ? band : 0, bottom = banded[1] ? band : 0;
  const int left = banded[2] ? band : 0, right = banded[3] ? band : 0;
  const cv::Rect inner(outline.x + left, outline.y + top, width - left - right,
                       height - top - bottom);
  const cv::Rect core(inner.x + hall, inner.y + hall, inner.width - 2 * hall,
                      inner.height - 2 * hall);
  Block outer;
  const cv::Rect bands[4] = {{outline.x, outline.y, width, top},
                             {outline.x, outline.y + height - bottom, width, bottom},
                             {outline.x, inner.y, left, inner.height},
                             {outline.x + width - right, inner.y, right, inner.height}};
  for (int s = 0; s < 4; ++s) {
    if (!banded[s]) continue;
    const size_t first = outer.rooms.size();
    Split(bands[s], UniformInt(rng, 70, 110), wall, rng, &outer);
    // Every band room opens onto the hall where it borders it.
    for (size_t i = first; i < outer.rooms.size(); ++i) {
      const cv::Rect& r = outer.rooms[i];
      const int side = s == 0 ? 1 : s == 1 ? 0 : s == 2 ? 3 : 2;
      const bool borders = side == 1   ? r.y + r.height == inner.y
                           : side == 0 ? r.y == inner.y + inner.height
                           : side == 3 ? r.x + r.width == inner.x
                                       : r.x == inner.x + inner.width;
      const bool along = side < 2 ? r.x >= inner.x && r.x + r.width <= inner.x + inner.width
                                  : r.y >= inner.y && r.y + r.height <= inner.y + inner.height;
      if (borders && along) outer.doors.push_back(DoorOn(r, side, wall, rng));
    }
  }
  Block middle;
  Split(core, UniformInt(rng, 70, 110), wall, rng, &middle);
  for (const cv::Rect& r : middle.rooms) {
    const int sides[4] = {r.y == core.y, r.y + r.height == core.y + core.height, r.x == core.x,
                          r.x + r.width == core.x + core.width};
    for (int s = 0; s < 4; ++s) {
      if (sides[s] && Uniform(rng, 0, 1) < 0.6) middle.doors.push_back(DoorOn(r, s, wall, rng));
    }
  }
  DrawBlock(outer, outline, wall, &canvas, symbols);
  cv::rectangle(canvas,
                cv::Rect(inner.x + h, inner.y + h, inner.width - 2 * h, inner.height - 2 * h),
                cv::Scalar(kFree), cv::FILLED);
  for (const cv::Rect& d : outer.doors) cv::rectangle(canvas, d, cv::Scalar(kFree), cv::FILLED);
  DrawBlock(middle, core, wall, &canvas, symbols);
  return canvas;
}

cv::Mat IdenticalRoomsPlan(Rng& rng, int wall, Rng* symbols) {
  const int rooms = UniformInt(rng, 5, 11);
  const int room_w = UniformInt(rng, 60, 90), room_h = UniformInt(rng, 70, 110);
  const int corridor = UniformInt(rng, 36, 56);
  const int rows = UniformInt(rng, 1, 2);  // double-loaded corridors, one or two
  const int margin = 40;
  const int width = rooms * room_w, height = rows * (2 * room_h + corridor);
  cv::Mat canvas(height + 2 * margin, width + 2 * margin, CV_8UC1, cv::Scalar(kUnknown));
  Block block;
  const int door = UniformInt(rng, 22, 30);
  const int door_at = UniformInt(rng, wall + 4, room_w - door - wall - 4);
  for (int row = 0; row < rows; ++row) {
    const int y0 = margin + row * (2 * room_h + corridor);
    const cv::Rect c(margin, y0 + room_h, width, corridor);
    block.rooms.push_back(c);
    for (int k = 0; k < rooms; ++k) {
      const int x = margin + k * room_w;
      block.rooms.push_back({x, y0, room_w, room_h});
      block.rooms.push_back({x, y0 + room_h + corridor, room_w, room_h});
      block.doors.push_back({x + door_at, c.y - wall / 2 - 1, door, wall + 2});
      block.doors.push_back({x + door_at, c.y + c.height - wall / 2 - 1, door, wall + 2});
    }
  }
  // A stair or service room at one end breaks the symmetry half the time, as in most buildings.
  if (Uniform(rng, 0, 1) < 0.5) {
    const cv::Rect end(margin + width, margin, UniformInt(rng, 60, 120), height);
    block.rooms.push_back(end);
    for (int row = 0; row < rows; ++row) {
      const int y = margin + row * (2 * room_h + corridor) + room_h + 6;
      block.doors.push_back({end.x - wall / 2 - 1, y, wall + 2, corridor - 12});
    }
    canvas =
        cv::Mat(height + 2 * margin, width + end.width + 2 * margin, CV_8UC1, cv::Scalar(kUnknown));
    DrawBlock(block, {margin, margin, width + end.width, height}, wall, &canvas, symbols);
    return canvas;
  }
  DrawBlock(block, {margin, margin, width, height}, wall, &canvas, symbols);
  return canvas;
}

// `layer` where `canvas` is unknown (a wing drawn beside a block: the block stands).
void DrawOver(const cv::Mat& layer, cv::Mat* canvas) { layer.copyTo(*canvas, *canvas == kUnknown); }

// The canvas cut to what is drawn on it, with `margin` of unknown around.
cv::Mat CropToDrawn(const cv::Mat& canvas, int margin) {
  const cv::Rect box = cv::boundingRect(canvas != kUnknown);
  cv::Mat out(box.height + 2 * margin, box.width + 2 * margin, CV_8UC1, cv::Scalar(kUnknown));
  canvas(box).copyTo(out(cv::Rect(margin, margin, box.width, box.height)));
  return out;
}

// A Manhattan block with a wing turned by 20-70 degrees attached at its right side: walls at
// two unrelated angles in one building.
cv::Mat TwoAnglesPlan(Rng& rng, int wall, Rng* symbols) {
  const cv::Mat main =
      RoomsPlan(rng, UniformInt(rng, 400, 600), UniformInt(rng, 300, 450), wall, symbols);
  const cv::Mat wing =
      RoomsPlan(rng, UniformInt(rng, 220, 340), UniformInt(rng, 160, 240), wall, symbols);
  const double angle = Uniform(rng, 20, 70) * (Uniform(rng, 0, 1) < 0.5 ? 1 : -1);
  const int margin = 40;
  // The wing's left-middle point (inside its outline by one wall) goes to the main block's
  // right-middle, so the two overlap by a wall and form one building.
  const cv::Point2f wing_anchor(margin + wall, wing.rows / 2.0f);
  const int size = main.cols + wing.cols + wing.rows;
  cv::Mat canvas(main.rows + 2 * wing.cols, size, CV_8UC1, cv::Scalar(kUnknown));
  const int oy = wing.cols;
  main.copyTo(canvas(cv::Rect(0, oy, main.cols, main.rows)));
  const cv::Point2f main_anchor(main.cols - margin - wall / 2.0f, oy + main.rows / 2.0f);
  cv::Mat m = cv::getRotationMatrix2D(wing_anchor, angle, 1.0);
  m.at<double>(0, 2) += main_anchor.x - wing_anchor.x;
  m.at<double>(1, 2) += main_anchor.y - wing_anchor.y;
  cv::Mat warped;
  cv::warpAffine(wing, warped, m, canvas.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                 cv::Scalar(kUnknown));
  // Where both are drawn the main block stands; a passage joins them.
  DrawOver(warped, &canvas);
  cv::rectangle(canvas,
                cv::Rect(int(main_anchor.x) - 2 * wall, int(main_anchor.y) - 14, 4 * wall, 28),
                cv::Scalar(kFree), cv::FILLED);
  return CropToDrawn(canvas, margin);
}

// A Manhattan block and a curved wing: rooms in a ring sector around a courtyard beside the
// block's right side, a corridor along the courtyard's arc, and a bridge across the courtyard to
// the block. The wing's walls are arcs and radii, so they have no direction of their own.
cv::Mat CurvedWingPlan(Rng& rng, int wall, Rng* symbols) {
  const cv::Mat main =
      RoomsPlan(rng, UniformInt(rng, 400, 600), UniformInt(rng, 300, 450), wall, symbols);
  const int margin = 40;
  const double courtyard = Uniform(rng, 110, 190), corridor = Uniform(rng, 40, 60),
               depth = Uniform(rng, 80, 130), span = Uniform(rng, 50, 80);  // half, degrees
  const double r1 = courtyard, r2 = r1 + corridor, r3 = r2 + depth;
  const int rows = std::max(main.rows, int(2 * r3) + 2 * margin);
  cv::Mat canvas(rows, main.cols + int(r3) + margin, CV_8UC1, cv::Scalar(kUnknown));
  const int oy = (rows - main.rows) / 2;
  main.copyTo(canvas(cv::Rect(0, oy, main.cols, main.rows)));
  // The arcs' center is on the block's right wall, half way down.
  const cv::Point2d c(main.cols - margin, oy + main.rows / 2.0);
  cv::Mat wing(canvas.size(), CV_8UC1, cv::Scalar(kUnknown));
  // Sub-pixel drawing: cv::ellipse and cv::line take fixed-point coordinates with `shift` bits.
  constexpr int kShift = 4;
  const double one = 1 << kShift;
  auto at = [&](double radius, double deg) {
    const double a = deg * M_PI / 180;
    return cv::Point(int(std::lround((c.x + radius * std::cos(a)) * one)),
                     int(std::lround((c.y + radius * std::sin(a)) * one)));
  };
  auto arc = [&](double radius, double from, double to, uint8_t value, int thickness) {
    const cv::Point center(int(std::lround(c.x * one)), int(std::lround(c.y * one)));
    const int r = int(std::lround(radius * one));
    cv::ellipse(wing, center, cv::Size(r, r), 0, from, to, cv::Scalar(value), thickness, cv::LINE_8,
                kShift);
  };
  // The sector r1..r3 open, its arcs and ends walls, then the rooms' radial walls.
  std::vector<cv::Point> sector;
  for (int k = 0; k <= 100; ++k) sector.push_back(at(r3, -span + 2 * span * k / 100));
  for (int k = 100; k >= 0; --k) sector.push_back(at(r1, -span + 2 * span * k / 100));
  cv::fillPoly(wing, std::vector<std::vector<cv::Point>>{sector}, cv::Scalar(kFree), cv::LINE_8,
               kShift);
  for (double r : {r1, r2, r3}) arc(r, -span, span, kWall, wall);
  for (double a : {-span, span})
    cv::line(wing, at(r1 - wall / 2.0, a), at(r3 + wall / 2.0, a), cv::Scalar(kWall), wall,
             cv::LINE_8, kShift);
  const int n = std::max(2, int(std::lround(2 * span / Uniform(rng, 14, 24))));
  std::vector<double> cuts{-span};
  for (int k = 1; k < n; ++k) cuts.push_back(-span + 2 * span * k / n + Uniform(rng, -2, 2));
  cuts.push_back(span);
  for (size_t k = 1; k + 1 < cuts.size(); ++k) {
    cv::line(wing, at(r2, cuts[k]), at(r3, cuts[k]), cv::Scalar(kWall), wall, cv::LINE_8, kShift);
  }
  // Each room's door onto the corridor: a gap of 22-32 px in the middle arc, at most 0.4 of
  // the room's side there (the rooms narrow towards the courtyard).
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double side = (cuts[k + 1] - cuts[k]) * M_PI / 180 * r2;
    const double half = std::min<double>(UniformInt(rng, 22, 32), 0.4 * side) / 2 / r2 * 180 / M_PI;
    const double mid = (cuts[k] + cuts[k + 1]) / 2 + Uniform(rng, -2, 2);
    arc(r2, mid - half, mid + half, kFree, wall + 2);
  }
  DrawOver(wing, &canvas);
  // The bridge: a passage 28-40 px wide from the block through the courtyard into the corridor.
  const int half_width = UniformInt(rng, 14, 20);
  const int x0 = int(c.x) - wall, x1 = int(c.x + r1) + wall;
  for (int side : {-1, 1}) {
    const int y = int(c.y) + side * (half_width + wall / 2);
    cv::line(canvas, {int(c.x), y}, {int(c.x + r1), y}, cv::Scalar(kWall), wall);
  }
  cv::rectangle(canvas, cv::Rect(x0, int(c.y) - half_width, x1 - x0, 2 * half_width),
                cv::Scalar(kFree), cv::FILLED);
  return CropToDrawn(canvas, margin);
}

// Tables, shelves and blobs on free pixels of the plan, some against walls.
void Furnish(const cv::Mat& plan, double per_room, Rng& rng, cv::Mat* map) {
  std::vector<cv::Point> free;
  for (int y = 0; y < plan.rows; y += 3) {
    for (int x = 0; x < plan.cols; x += 3) {
      if (plan.at<uint8_t>(y, x) == kFree) free.push_back({x, y});
    }
  }
  if (free.empty()) return;
  // About one room per 100 x 100 px of floor.
  const int pieces = static_cast<int>(per_room * free.size() * 9 / 10000.0 * 2.0);
  cv::Mat drawn(plan.size(), CV_8UC1, cv::Scalar(kFree));
  for (int k = 0; k < pieces; ++k) {
    cv::Point c = free[UniformInt(rng, 0, static_cast<int>(free.size()) - 1)];
    const int kind = UniformInt(rng, 0, 3);
    if (kind == 0) {  // a table or desk, possibly turned
      const cv::RotatedRect r(c, cv::Size2f(Uniform(rng, 10, 40), Uniform(rng, 8, 24)),
                              Uniform(rng, 0, 1) < 0.7 ? 0.0f : float(Uniform(rng, 0, 180)));
      cv::Point2f v[4];
      r.points(v);
      std::vector<cv::Point> poly(v, v + 4);
      cv::fillConvexPoly(drawn, poly, cv::Scalar(kWall));
    } else if (kind == 1) {  // a blob: a plant, a chair cluster, a person
      cv::circle(drawn, c, UniformInt(rng, 3, 12), cv::Scalar(kWall), cv::FILLED);
    } else {  // a shelf or cabinet against the nearest wall in a random axis direction
      const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
      const int d = UniformInt(rng, 0, 3);
      cv::Point p = c;
      while (p.x > 0 && p.y > 0 && p.x < plan.cols - 1 && p.y < plan.rows - 1 &&
             plan.at<uint8_t>(p) == kFree) {
        p += cv::Point(dx[d], dy[d]);
      }
      const int depth = UniformInt(rng, 6, 16), length = UniformInt(rng, 20, 60);
      cv::Rect shelf =
          dx[d] != 0 ? cv::Rect(p.x - (dx[d] > 0 ? depth : 0), p.y - length / 2, depth, length)
                     : cv::Rect(p.x - length / 2, p.y - (dy[d] > 0 ? depth : 0), length, depth);
      cv::rectangle(drawn, shelf, cv::Scalar(kWall), cv::FILLED);
    }
  }
  for (int y = 0; y < plan.rows; ++y) {
    for (int x = 0; x < plan.cols; ++x) {
      if (plan.at<uint8_t>(y, x) == kFree && drawn.at<uint8_t>(y, x) == kWall) {
        map->at<uint8_t>(y, x) = kWall;
      }
    }
  }
}

}  // namespace

const char* PlanStyleName(PlanStyle style) {
  switch (style) {
    case PlanStyle::kRooms:
      return "rooms";
    case PlanStyle::kIdentical:
      return "identical";
    case PlanStyle::kTwoAngles:
      return "two_angles";
    case PlanStyle::kRingHall:
      return "ring_hall";
    case PlanStyle::kCurvedWing:
      return "curved_wing";
  }
  return "?";
}

MapImage GeneratePlan(PlanStyle style, unsigned seed, bool symbols) {
  Rng rng(seed);
  // The symbols draw from their own generator: with or without them, the same building.
  Rng symbol_rng(seed ^ 0x9e3779b9u);
  Rng* const s = symbols ? &symbol_rng : nullptr;
  const int wall = UniformInt(rng, 4, 8);
  switch (style) {
    case PlanStyle::kRooms:
      return FromMat(RoomsPlan(rng, UniformInt(rng, 450, 850), UniformInt(rng, 350, 700), wall, s));
    case PlanStyle::kIdentical:
      return FromMat(IdenticalRoomsPlan(rng, wall, s));
    case PlanStyle::kTwoAngles:
      return FromMat(TwoAnglesPlan(rng, wall, s));
    case PlanStyle::kRingHall:
      return FromMat(RingHallPlan(rng, wall, s));
    case PlanStyle::kCurvedWing:
      return FromMat(CurvedWingPlan(rng, wall, s));
  }
  return {};
}

// How well the plan's walls inside `window` agree with the plan's walls at their best placement
// other than the window itself (shifted, or turned by quarter turns): the smaller of the two
// fractions (window walls within 2 px of a plan wall there, plan walls there within 2 px of a
// window wall). Near 1 means a person could not tell where the crop belongs: a corridor of
// equal rooms without an end of the building, or a building symmetric under a half turn.
// Computed at half resolution (a wall pixel of the half image: any of its four), for speed.
struct HalfWalls {
  cv::Mat walls, near;  // 0/1 floats: wall pixels, and pixels within 1 of one
  cv::Mat sums;         // integral image of `walls`: plan walls in any box
};

// What BestOtherAgreement needs of a plan, whatever the window: made once per plan.
HalfWalls MakeHalfWalls(const cv::Mat& full_walls) {
  cv::Mat walls, near;
  cv::resize(full_walls, walls, {}, 0.5, 0.5, cv::INTER_AREA);
  walls = walls > 0;
  cv::dilate(walls, near, cv::Mat::ones(3, 3, CV_8U));
  HalfWalls h;
  walls.convertTo(h.walls, CV_32F, 1.0 / 255);
  near.convertTo(h.near, CV_32F, 1.0 / 255);
  cv::integral(h.walls, h.sums, CV_64F);
  return h;
}

double BestOtherAgreement(const HalfWalls& half, const cv::Rect& full_window) {
  const cv::Rect window(full_window.x / 2, full_window.y / 2, full_window.width / 2,
                        full_window.height / 2);
  const cv::Mat &walls_f = half.walls, &near_f = half.near, &sums = half.sums;
  double best = 0;
  for (int quarter = 0; quarter < 4; ++quarter) {
    cv::Mat crop = walls_f(window).clone(), crop_near = near_f(window).clone();
    for (int q = 0; q < quarter; ++q) {
      cv::rotate(crop, crop, cv::ROTATE_90_CLOCKWISE);
      cv::rotate(crop_near, crop_near, cv::ROTATE_90_CLOCKWISE);
    }
    if (crop.cols > walls_f.cols || crop.rows > walls_f.rows) continue;
    const double crop_walls = cv::sum(crop)[0];
    if (crop_walls < 1) return 0;
    cv::Mat on_plan, plan_on_crop;
    cv::matchTemplate(near_f, crop, on_plan, cv::TM_CCORR);
    cv::matchTemplate(walls_f, crop_near, plan_on_crop, cv::TM_CCORR);
    // The window's own place (and what a few pixels from it still is) is the truth.
    const int exclude = std::max(3, std::min(window.width, window.height) / 10);
    for (int y = 0; y < on_plan.rows; ++y) {
      for (int x = 0; x < on_plan.cols; ++x) {
        if (quarter == 0 && std::abs(x - window.x) <= exclude && std::abs(y - window.y) <= exclude)
          continue;
        const double there = sums.at<double>(y + crop.rows, x + crop.cols) -
                             sums.at<double>(y, x + crop.cols) - sums.at<double>(y + crop.rows, x) +
                             sums.at<double>(y, x);
        if (there < 1) continue;
        const double a = on_plan.at<float>(y, x) / crop_walls;
        const double b = plan_on_crop.at<float>(y, x) / there;
        best = std::max(best, std::min(a, b));
      }
    }
  }
  return best;
}

// A bend about `centre` along the unit axis (ux, uy): the point `s` along the axis and `v` across
// it lands on the arc of signed radius `radius` through the centre, at arc length s, v off it:
// its heading has turned by s / radius. Lengths along the axis through the centre are kept.
struct Bend {
  Point centre;
  double ux = 1, uy = 0;
  double radius = 1e300;

  Point Forward(Point p) const {
    const double s = (p.x - centre.x) * ux + (p.y - centre.y) * uy;
    const double v = -(p.x - centre.x) * uy + (p.y - centre.y) * ux;
    const double phi = s / radius;
    const double a = (radius - v) * std::sin(phi), b = radius - (radius - v) * std::cos(phi);
    return {centre.x + a * ux - b * uy, centre.y + a * uy + b * ux};
  }
  Point Inverse(Point q) const {
    const double a = (q.x - centre.x) * ux + (q.y - centre.y) * uy;
    const double b = -(q.x - centre.x) * uy + (q.y - centre.y) * ux;
    const double d = std::copysign(std::hypot(a, radius - b), radius);  // radius - v
    const double s = radius * std::atan2(a / d, (radius - b) / d), v = radius - d;
    return {centre.x + s * ux - v * uy, centre.y + s * uy + v * ux};
  }
};

// `map` bent by `bend`, on a canvas grown to hold all of it; *offset: where the bent image of
// the old canvas's origin frame lies in the new one (add it to Bend::Forward's points).
MapImage ApplyBend(const MapImage& map, const Bend& bend, Point* offset) {
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  const double w = map.width, h = map.height;
  for (int k = 0; k <= 16; ++k) {  // the canvas's edges, sampled: a bend bows them
    const double f = k / 16.0;
    for (const Point p : {Point{f * w, 0}, Point{f * w, h}, Point{0, f * h}, Point{w, f * h}}) {
      const Point q = bend.Forward(p);
      lo_x = std::min(lo_x, q.x), lo_y = std::min(lo_y, q.y);
      hi_x = std::max(hi_x, q.x), hi_y = std::max(hi_y, q.y);
    }
  }
  *offset = {-std::floor(lo_x), -std::floor(lo_y)};
  const cv::Mat from = ToMat(map);
  cv::Mat to(int(std::ceil(hi_y) - std::floor(lo_y)) + 1,
             int(std::ceil(hi_x) - std::floor(lo_x)) + 1, CV_8UC1, cv::Scalar(kUnknown));
  for (int y = 0; y < to.rows; ++y) {
    for (int x = 0; x < to.cols; ++x) {
      const Point p = bend.Inverse({x + 0.5 - offset->x, y + 0.5 - offset->y});
      const int sx = int(std::floor(p.x)), sy = int(std::floor(p.y));
      if (sx >= 0 && sy >= 0 && sx < from.cols && sy < from.rows)
        to.at<uint8_t>(y, x) = from.at<uint8_t>(sy, sx);
    }
  }
  return FromMat(to);
}

GeneratedPair MakePair(const MapImage& plan_image, const PairRecipe& recipe) {
  Rng rng(recipe.seed * 7919u + 17u);
  const cv::Mat plan = ToMat(plan_image);
  cv::Mat furnished = plan.clone();
  Furnish(plan, recipe.furniture, rng, &furnished);

  // The building: what is drawn (for a plan whose outside is white too, everything).
  cv::Mat building = plan != kUnknown;
  const cv::Rect box = cv::boundingRect(building);
  const double building_px = cv::countNonZero(building);

  // The part the source keeps: a window of the wanted fraction of the building's box, drawn
  // again while another placement of it fits the plan as well as its own.
  const HalfWalls walls = MakeHalfWalls(plan < 64);  // occupied, whatever gray walls are drawn in
  int x0 = 0, y0 = 0, w = 0, h = 0;
  double other = 1;
  for (int attempt = 0; attempt < (recipe.identifiable_only ? 40 : 1); ++attempt) {
    const double want = Uniform(rng, recipe.min_kept, recipe.max_kept);
    const double aspect = Uniform(rng, 0.6, 1.6);
    w = std::clamp(int(std::sqrt(want * box.area() * aspect)), 40, box.width);
    h = std::clamp(int(want * box.area() / std::max(w, 1)), 40, box.height);
    x0 = box.x + UniformInt(rng, 0, box.width - w);
    y0 = box.y + UniformInt(rng, 0, box.height - h);
    if (!recipe.identifiable_only) break;
    other = BestOtherAgreement(walls, cv::Rect(x0, y0, w, h));
    if (other < recipe.max_other_agreement) break;
  }
  const Rect keep{x0, y0, x0 + w, y0 + h};

  // Turned by any angle and scaled, landing with a margin in a canvas that fits it.
  const double scale = Uniform(rng, recipe.min_scale, recipe.max_scale);
  const double angle = Uniform(rng, 0, 360);
  Similarity turn{scale, angle, 0, 0};
  const Transform t0 = FromSimilarity(turn);
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  for (const Point p : {Point{double(x0), double(y0)}, Point{double(x0 + w), double(y0)},
                        Point{double(x0 + w), double(y0 + h)}, Point{double(x0), double(y0 + h)}}) {
    const Point q = t0.Apply(p);
    lo_x = std::min(lo_x, q.x), lo_y = std::min(lo_y, q.y);
    hi_x = std::max(hi_x, q.x), hi_y = std::max(hi_y, q.y);
  }
  const int margin = 30;
  turn.tx = margin - lo_x;
  turn.ty = margin - lo_y;
  Distortion d;
  d.similarity = turn;
  d.width = int(hi_x - lo_x) + 2 * margin;
  d.height = int(hi_y - lo_y) + 2 * margin;
  d.keep = keep;

  GeneratedPair pair;
  pair.src = Distort(FromMat(furnished), d);
  // The bend's axis lies in a direction of its own; its radius turns the heading by the drawn
  // angle over the canvas's extent along that axis.
  Bend bend;
  Point bend_offset{0, 0};
  if (recipe.bend_deg > 0) {
    const double axis = Uniform(rng, 0, M_PI);
    const double turn_rad =
        Uniform(rng, 0.5, 1.0) * recipe.bend_deg * M_PI / 180 * (Uniform(rng, 0, 1) < 0.5 ? 1 : -1);
    bend.ux = std::cos(axis), bend.uy = std::sin(axis);
    bend.centre = {pair.src.width / 2.0, pair.src.height / 2.0};
    const double length = std::abs(pair.src.width * bend.ux) + std::abs(pair.src.height * bend.uy);
    bend.radius = length / turn_rad;
    pair.src = ApplyBend(pair.src, bend, &bend_offset);
  }
  auto to_source = [&](Point p) {  // plan px -> the source's px
    const Point q = FromSimilarity(turn).Apply(p);
    if (!(recipe.bend_deg > 0)) return q;
    const Point b = bend.Forward(q);
    return Point{b.x + bend_offset.x, b.y + bend_offset.y};
  };
  // Sensor noise where the robot has seen something: spurious hits and misses, never in the
  // unknown around it.
  std::uniform_real_distribution<double> u(0, 1);
  for (uint8_t& v : pair.src.pixels) {
    if (v != kUnknown && u(rng) < recipe.noise_fraction) v = u(rng) < 0.5 ? kWall : kFree;
  }
  pair.dst = plan_image;
  Invert(FromSimilarity(turn), &pair.truth);  // without a bend
  const cv::Rect window(x0, y0, w, h);
  pair.kept_fraction = cv::countNonZero(building(window & box)) / std::max(building_px, 1.0);
  pair.other_agreement = recipe.identifiable_only ? other : BestOtherAgreement(walls, window);
  // Keypoints: a 4 x 4 grid over the window, where the building is.
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const Point p{x0 + (j + 0.5) * w / 4.0, y0 + (i + 0.5) * h / 4.0};
      if (!building.at<uint8_t>(int(p.y), int(p.x))) continue;
      pair.dst_keypoints.push_back(p);
      pair.src_keypoints.push_back(to_source(p));
    }
  }
  if (pair.dst_keypoints.size() < 3) {
    pair.dst_keypoints.clear();
    pair.src_keypoints.clear();
    for (const Point p : {Point{double(x0), double(y0)}, Point{double(x0 + w), double(y0)},
                          Point{double(x0 + w), double(y0 + h)}}) {
      pair.dst_keypoints.push_back(p);
      pair.src_keypoints.push_back(to_source(p));
    }
  }
  if (recipe.bend_deg > 0 && FitSimilarity(pair.src_keypoints, pair.dst_keypoints, &pair.truth)) {
    double sum = 0;
    for (size_t k = 0; k < pair.src_keypoints.size(); ++k) {
      const Point q = pair.truth.Apply(pair.src_keypoints[k]);
      sum +=
          std::pow(q.x - pair.dst_keypoints[k].x, 2) + std::pow(q.y - pair.dst_keypoints[k].y, 2);
    }
    pair.rms_residual = std::sqrt(sum / pair.src_keypoints.size());
  }
  // The unknown fill, and a dev layout's outside (128); its anti-aliased wall edges stay.
  auto repaint_unknown = [](MapImage* map, uint8_t to) {
    for (uint8_t& v : map->pixels) {
      if (v == kUnknown || v == kUnknown + 1) v = to;
    }
  };
  if (recipe.black_surround) repaint_unknown(&pair.src, kWall);
  if (recipe.white_surround) {
    repaint_unknown(&pair.src, kFree);
    repaint_unknown(&pair.dst, kFree);
  }
  if (recipe.hollow_walls) {
    // Wall pixels whose 8 neighbours are all wall are inside a wall: white.
    const cv::Mat dst = ToMat(pair.dst);
    cv::Mat inner;
    cv::erode(dst < 64, inner, cv::Mat::ones(3, 3, CV_8UC1));
    cv::Mat hollow = dst.clone();
    hollow.setTo(kFree, inner);
    pair.dst = FromMat(hollow);
  }
  if (recipe.blur_px > 0) {
    for (MapImage* map : {&pair.src, &pair.dst}) {
      cv::Mat blurred;
      cv::GaussianBlur(ToMat(*map), blurred, cv::Size(), recipe.blur_px);
      *map = FromMat(blurred);
    }
  }
  return pair;
}

}  // namespace mapalign::testing
