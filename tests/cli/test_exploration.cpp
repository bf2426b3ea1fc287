// The partial views bench/make_grown and `mapalign replay --grow` make of a map.
#include <gtest/gtest.h>

#include "exploration.h"
#include "floor_plan.h"
#include "mapalign/formats.h"

namespace mapalign::cli {
namespace {

// The office plan: a corridor 50 px wide across the middle, rooms above and below it joined to
// it by doors 30 px wide.
TEST(CorridorsOnly, KeepsTheCorridorAndHidesTheRoomsBehindNarrowDoors) {
  const testing::FloorPlan plan = testing::OfficePlan();
  const MapImage map = testing::Draw(plan);
  const MapImage corridors = CorridorsOnly(map, 34);
  ASSERT_EQ(corridors.pixels.size(), map.pixels.size());
  ASSERT_GE(plan.rooms.size(), 3u);
  const testing::Rect& corridor = plan.rooms[0];
  auto at = [&](int x, int y) { return corridors.pixels[size_t(y) * map.width + x]; };
  // The corridor stays free end to end, its walls stay walls.
  const int mid = (corridor.y0 + corridor.y1) / 2;
  for (int x = corridor.x0 + 2; x < corridor.x1 - 2; x += 10) EXPECT_EQ(at(x, mid), 255) << x;
  EXPECT_LT(at((corridor.x0 + corridor.x1) / 2, corridor.y0 - 2), 100);
  // The middle of every other room is unknown: only doorways are seen into.
  for (size_t r = 1; r < plan.rooms.size(); ++r) {
    const testing::Rect& room = plan.rooms[r];
    EXPECT_EQ(at((room.x0 + room.x1) / 2, (room.y0 + room.y1) / 2), kUnknownGray) << "room " << r;
  }
}

TEST(CorridorsOnly, MapWithoutFreeSpaceHasNoCorridor) {
  MapImage map;
  map.width = map.height = 40;
  map.pixels.assign(1600, kUnknownGray);
  EXPECT_TRUE(CorridorsOnly(map, 10).pixels.empty());
}

}  // namespace
}  // namespace mapalign::cli
