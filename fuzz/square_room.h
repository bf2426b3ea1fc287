// The arrangement a scorer holds while the sample fuzzer scores a batch, and the one the seed
// corpus's arrangement sample carries: one square room with an island.
#pragma once

#include "mapalign/core.h"

namespace mapalign::fuzz {

inline Arrangement SquareRoom() {
  Arrangement a;
  a.image_width = a.image_height = 32;
  const Polygon room{{4, 4}, {28, 4}, {28, 28}, {4, 28}};
  Face f;
  f.polygon = room;
  f.holes = {{{12, 12}, {20, 12}, {20, 20}, {12, 20}}};
  f.center = {8, 16};
  f.area = 24 * 24 - 8 * 8;
  f.area_weight = 1;
  f.ombb = {room[0], room[1], room[2], room[3]};
  a.faces.push_back(f);
  for (size_t i = 0; i < room.size(); ++i) a.walls.push_back({room[i], room[(i + 1) % 4]});
  a.lines = a.walls;
  for (int k = 4; k <= 28; k += 4) a.wall_points.push_back({double(k), 4});
  for (int k = 8; k <= 24; k += 8) a.free_points.push_back({double(k), 16});
  a.orientations_deg = {0, 90};
  return a;
}

}  // namespace mapalign::fuzz
