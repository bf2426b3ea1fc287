// Synthetic maps for tests and the shipped demo: every stage's tests speak this language.
#pragma once

#include <string>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::testing {

struct Rect {
  int x0, y0, x1, y1;  // inclusive-exclusive pixel bounds
};

struct FloorPlan {
  int width = 400;
  int height = 300;
  int wall_thickness = 6;
  std::vector<Rect> rooms;  // free space, each surrounded by walls
  std::vector<Rect> doors;  // free space cut through walls
};

// Unknown (127) outside, walls (0) around each room, free (255) inside rooms and doors.
MapImage Draw(const FloorPlan& plan);

// Two rooms side by side joined by a door.
FloorPlan TwoRoomPlan();
// An office-like plan: a corridor with rooms of different sizes on both sides.
FloorPlan OfficePlan();
// A hall running all the way around a block of two rooms: no wall joins the block to the
// building's outer walls once pruning opens the hall's corners, so the block is an island.
FloorPlan RingHallPlan();

struct Distortion {
  Similarity similarity;  // source -> output pixels
  int width = 0;          // output size (0 = same as input)
  int height = 0;
  double noise_fraction = 0;  // fraction of pixels flipped to random free/occupied values
  Rect keep{0, 0, 0, 0};      // source part kept (empty = all); the rest becomes unknown
  unsigned seed = 1;
};

// Robot k of a synthetic fleet: the office plan turned and scaled about its middle by k's own
// similarity (plan px -> robot px), landing in the middle of a 1100 x 1100 map, with a little
// noise, cropped to the part `keep` of the plan it has explored (empty: all of it).
Distortion FleetRobotView(int k, const Rect& keep = {0, 0, 0, 0});

// Warps a map by a similarity (nearest neighbour, unknown fill), adds noise, crops.
MapImage Distort(const MapImage& map, const Distortion& distortion);

void WritePng(const MapImage& map, const std::string& path);

}  // namespace mapalign::testing
