#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <utility>

#include "floor_plan.h"
#include "mapalign/interpreter.h"
#include "mapalign/options.h"

namespace mapalign {
namespace {

proto::InterpreterOptions Options() { return DefaultOptions().interpreter(); }

double Distance(Point a, Point b) { return std::hypot(a.x - b.x, a.y - b.y); }

TEST(InterpreterTest, TwoRoomPlanGivesTwoRoomFacesAfterPruning) {
  const testing::FloorPlan plan = testing::TwoRoomPlan();
  const Arrangement a = Interpret(testing::Draw(plan), Options());
  ASSERT_EQ(a.faces.size(), plan.rooms.size());
  // Each room is one face whose box matches the room (walls are a few pixels thick; the lines
  // run along the wall centres, so allow the wall thickness).
  for (const testing::Rect& room : plan.rooms) {
    const Point centre{(room.x0 + room.x1) / 2.0, (room.y0 + room.y1) / 2.0};
    int matches = 0;
    for (const Face& f : a.faces) {
      if (Contains(f.polygon, centre)) {
        ++matches;
        const double room_area = double(room.x1 - room.x0) * (room.y1 - room.y0);
        EXPECT_NEAR(f.area, room_area, 0.15 * room_area);
        EXPECT_LT(f.occupancy, 0.5);
      }
    }
    EXPECT_EQ(matches, 1) << "room at " << room.x0 << "," << room.y0;
  }
  double total_weight = 0;
  for (const Face& f : a.faces) total_weight += f.area_weight;
  EXPECT_NEAR(total_weight, 1.0, 1e-12);
  // The two rooms share a wall: they are neighbours.
  EXPECT_EQ(a.faces[0].neighbors, std::vector<int>{1});
  EXPECT_EQ(a.faces[1].neighbors, std::vector<int>{0});
}

TEST(InterpreterTest, UpsampledTheMapIsReadKTimesLarger) {
  const MapImage map = testing::Draw(testing::TwoRoomPlan());
  const Arrangement as_read = Interpret(map, Options());
  proto::InterpreterOptions twice = Options();
  twice.set_upsampling(2);
  const Arrangement upsampled = Interpret(map, twice);
  EXPECT_EQ(upsampled.image_width, 2 * map.width);
  EXPECT_EQ(upsampled.image_height, 2 * map.height);
  ASSERT_EQ(upsampled.faces.size(), as_read.faces.size());
  for (size_t i = 0; i < as_read.faces.size(); ++i) {
    EXPECT_NEAR(upsampled.faces[i].area, 4 * as_read.faces[i].area,
                0.1 * 4 * as_read.faces[i].area);
  }
  ASSERT_GT(as_read.detail.open_space_median_px, 0);
  EXPECT_EQ(DetailOf(map, Options()).open_space_median_px, as_read.detail.open_space_median_px);
  EXPECT_EQ(DetailOf(map, twice).read_pixels, as_read.detail.read_pixels);  // always as read
  EXPECT_NEAR(upsampled.detail.open_space_median_px, 2 * as_read.detail.open_space_median_px,
              0.2 * as_read.detail.open_space_median_px);
  EXPECT_NEAR(upsampled.detail.read_pixels, 4 * as_read.detail.read_pixels, 1);
}

// Pooling undoes a nearest-neighbour enlargement exactly: the same arrangement as the map drawn
// small.
TEST(InterpreterTest, PooledAMapDrawnTwiceAsLargeIsReadAsTheMapDrawnSmall) {
  const MapImage small = testing::Draw(testing::TwoRoomPlan());
  MapImage large;
  large.width = 2 * small.width;
  large.height = 2 * small.height;
  for (int y = 0; y < large.height; ++y) {
    for (int x = 0; x < large.width; ++x) large.pixels.push_back(small.at(x / 2, y / 2));
  }
  proto::InterpreterOptions half = Options();
  half.set_downsampling(2);
  const Arrangement as_read = Interpret(small, Options());
  const Arrangement pooled = Interpret(large, half);
  EXPECT_EQ(pooled.image_width, small.width);
  EXPECT_EQ(pooled.image_height, small.height);
  ASSERT_EQ(pooled.faces.size(), as_read.faces.size());
  auto same = [](const std::vector<Point>& a, const std::vector<Point>& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](Point p, Point q) {
             return p.x == q.x && p.y == q.y;
           });
  };
  for (size_t i = 0; i < as_read.faces.size(); ++i) {
    EXPECT_TRUE(same(pooled.faces[i].polygon, as_read.faces[i].polygon)) << "face " << i;
  }
  EXPECT_TRUE(same(pooled.wall_points, as_read.wall_points));
  EXPECT_EQ(pooled.detail.open_space_median_px, as_read.detail.open_space_median_px);
  EXPECT_NEAR(DetailOf(large, half).open_space_median_px, 2 * as_read.detail.open_space_median_px,
              0.1 * as_read.detail.open_space_median_px);  // always as it is
}

// Reading at scale 1 / d: each block is a wall if any pixel of it is, else free if half of it
// is, else unknown; a drawing's segments move to the pooled pixels.
TEST(InterpreterTest, APooledBlockIsAWallIfAnyOfItIs) {
  MapImage map;
  map.width = 4;
  map.height = 2;
  map.pixels = {255, 0,   255, 255,  //
                255, 255, 127, 255};
  map.drawn_walls = {{{0.5, 0.5}, {2.5, 0.5}}};
  proto::InterpreterOptions o = Options();
  o.set_downsampling(2);
  o.set_known_window(false);
  o.set_drawing_outside(false);
  const Arrangement pooled = Interpret(map, o);
  EXPECT_EQ(pooled.image_width, 2);
  EXPECT_EQ(pooled.image_height, 1);
  // Left block: a wall pixel; right block: three of four free.
  ASSERT_EQ(pooled.wall_points.size(), 1u);
  EXPECT_EQ(pooled.wall_points[0].x, 0);
}

TEST(InterpreterTest, APairIsUpsampledByItsSmallerOpenSpace) {
  const proto::InterpreterOptions o = Options();  // upsample_open_space_px 20
  auto up = [&](MapDetail a, MapDetail b, const proto::InterpreterOptions& with = Options()) {
    const ReadingScale scale = PairReading(a, b, with);
    EXPECT_EQ(scale.down, 1u);
    return scale.up;
  };
  EXPECT_EQ(up({40, 1e5}, {11, 1e5}), 1u);
  EXPECT_EQ(up({40, 1e5}, {9, 1e5}), 2u);
  EXPECT_EQ(up({6, 1e5}, {40, 1e5}), 3u);
  EXPECT_EQ(up({3, 1e5}, {3, 1e5}), kMaxUpsampling);
  // Within upsample_max_pixels (2^22): a 1000 x 1000 window at most twice.
  EXPECT_EQ(up({3, 1e6}, {3, 1e5}), 2u);
  EXPECT_EQ(up({3, 4e6}, {3, 1e5}), 1u);
  EXPECT_EQ(up({0, 1e5}, {3, 1e5}), 1u);  // no open space: nothing to go by
  proto::InterpreterOptions fixed = o;
  fixed.set_upsampling(3);
  EXPECT_EQ(up({40, 1e5}, {40, 1e5}, fixed), 3u);
  EXPECT_EQ(up({80, 1e5}, {90, 1e5}, fixed), 3u);  // set: never pooled as well
  proto::InterpreterOptions never = o;
  never.set_upsample_open_space_px(0);
  EXPECT_EQ(up({5, 1e5}, {5, 1e5}, never), 1u);
}

TEST(InterpreterTest, APairIsPooledByItsSmallerOpenSpace) {
  const proto::InterpreterOptions o = Options();  // downsample_open_space_px 20
  auto down = [&](MapDetail a, MapDetail b, const proto::InterpreterOptions& with) {
    const ReadingScale scale = PairReading(a, b, with);
    EXPECT_EQ(scale.up, 1u);
    return scale.down;
  };
  EXPECT_EQ(down({39, 1e6}, {90, 1e6}, o), 1u);
  EXPECT_EQ(down({41, 1e6}, {90, 1e6}, o), 2u);
  EXPECT_EQ(down({90, 1e6}, {65, 1e6}, o), 3u);
  EXPECT_EQ(down({900, 1e6}, {900, 1e6}, o), kMaxDownsampling);
  proto::InterpreterOptions fixed = o;
  fixed.set_downsampling(2);
  EXPECT_EQ(down({10, 1e6}, {10, 1e6}, fixed), 2u);
  fixed.set_downsampling(1);
  EXPECT_EQ(down({90, 1e6}, {90, 1e6}, fixed), 1u);
  proto::InterpreterOptions never = o;
  never.set_downsample_open_space_px(0);
  EXPECT_EQ(down({90, 1e6}, {90, 1e6}, never), 1u);
}

// A map showing rooms k >= 2 times as large in pixels as the other (a plan exported large
// against a robot's map) is pooled floor(k) times more on its own, its rooms kept at
// downsample_open_space_px (20) or more and everything at most 8 times; never upsampled too.
TEST(InterpreterTest, AMapOfFarLargerRoomsIsPooledOnItsOwn) {
  const proto::InterpreterOptions o = Options();
  auto pools = [&](MapDetail a, MapDetail b, const proto::InterpreterOptions& with) {
    const ReadingScale scale = PairReading(a, b, with);
    return std::tuple{scale.down, scale.src_pool, scale.dst_pool};
  };
  EXPECT_EQ(pools({25, 1e5}, {45, 1e5}, o), std::tuple(1u, 1u, 1u));  // under twice
  EXPECT_EQ(pools({25, 1e5}, {80, 1e5}, o), std::tuple(1u, 1u, 3u));
  EXPECT_EQ(pools({150, 1e5}, {30, 1e5}, o), std::tuple(1u, 5u, 1u));
  EXPECT_EQ(pools({15, 1e5}, {35, 1e5}, o), std::tuple(1u, 1u, 1u));   // 35 / 2 is under 20
  EXPECT_EQ(pools({50, 1e6}, {400, 1e6}, o), std::tuple(2u, 1u, 4u));  // 2 x 4 = 8 at most
  // Upsampled pairs are read alike (the coarse map's rooms decide).
  EXPECT_EQ(PairReading({8, 1e5}, {60, 1e5}, o), (ReadingScale{2, 1, 1, 1}));
  proto::InterpreterOptions fixed = o;
  fixed.set_destination_pooling(2);
  EXPECT_EQ(pools({25, 1e5}, {25, 1e5}, fixed), std::tuple(1u, 1u, 2u));
  EXPECT_EQ(PairReading({5, 1e5}, {25, 1e5}, fixed).up, 1u);  // set: never upsampled as well
  fixed.set_destination_pooling(1);
  EXPECT_EQ(pools({25, 1e5}, {80, 1e5}, fixed), std::tuple(1u, 1u, 1u));
  proto::InterpreterOptions never = o;
  never.set_downsample_open_space_px(0);
  EXPECT_EQ(pools({25, 1e5}, {80, 1e5}, never), std::tuple(1u, 1u, 1u));
}

// Each map of the pair is read with its own pooling, and the arrangement's options (its key on
// the wire) are the pair's when both are read alike.
TEST(InterpreterTest, EachMapIsReadWithItsOwnPooling) {
  proto::InterpreterOptions pair = Options();
  pair.set_downsampling(2);
  pair.set_destination_pooling(3);
  const proto::InterpreterOptions src = MapReadingOptions(pair, MapRole::kSource);
  const proto::InterpreterOptions dst = MapReadingOptions(pair, MapRole::kDestination);
  EXPECT_EQ(ReadingScaleOf(src), (ReadingScale{1, 2, 1, 1}));
  EXPECT_EQ(ReadingScaleOf(dst), (ReadingScale{1, 6, 1, 1}));
  EXPECT_EQ(src.destination_pooling(), 0u);
  // A map 3 x 2 times as large, read pooled 6 times, is the map read pooled twice.
  const MapImage small = testing::Draw(testing::OfficePlan());
  MapImage large;
  large.width = 3 * small.width;
  large.height = 3 * small.height;
  large.pixels.resize(static_cast<size_t>(large.width) * large.height);
  for (int y = 0; y < large.height; ++y) {
    for (int x = 0; x < large.width; ++x) {
      large.pixels[static_cast<size_t>(y) * large.width + x] =
          small.pixels[static_cast<size_t>(y / 3) * small.width + x / 3];
    }
  }
  const Arrangement a = Interpret(large, dst), b = Interpret(small, src);
  EXPECT_GT(b.faces.size(), 3u);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.faces.size(), b.faces.size());
  EXPECT_EQ(a.wall_points.size(), b.wall_points.size());
  proto::InterpreterOptions alike = Options();
  alike.set_downsampling(2);
  proto::InterpreterOptions alike_set = alike;
  alike_set.set_source_pooling(1);
  alike_set.set_destination_pooling(1);
  EXPECT_EQ(MapReadingOptions(alike_set, MapRole::kSource).SerializeAsString(),
            alike.SerializeAsString());
}

// A map of many pixels is measured on a pooled preview: about what it measures in full.
TEST(InterpreterTest, ALargeMapsDetailIsMeasuredOnAPreview) {
  const MapImage small = testing::Draw(testing::OfficePlan());
  MapImage large;
  large.width = 9 * small.width;
  large.height = 9 * small.height;
  ASSERT_GT(static_cast<double>(large.width) * large.height, kDetailPreviewPixels);
  large.pixels.resize(static_cast<size_t>(large.width) * large.height);
  for (int y = 0; y < large.height; ++y) {
    for (int x = 0; x < large.width; ++x) {
      large.pixels[static_cast<size_t>(y) * large.width + x] =
          small.pixels[static_cast<size_t>(y / 9) * small.width + x / 9];
    }
  }
  const MapDetail a = DetailOf(small, Options()), b = DetailOf(large, Options());
  ASSERT_GT(a.open_space_median_px, 5);
  EXPECT_NEAR(b.open_space_median_px / a.open_space_median_px, 9, 0.4);
  EXPECT_NEAR(b.read_pixels / a.read_pixels, 81, 4);
}

// A config can set one map's pooling, but not one the interpreter cannot read.
TEST(InterpreterTest, AMapsPoolingBeyondReadingIsRefused) {
  auto refused = [](uint32_t up, uint32_t down, uint32_t dst_pool) {
    proto::AlignOptions o = DefaultOptions();
    o.mutable_interpreter()->set_upsampling(up);
    o.mutable_interpreter()->set_downsampling(down);
    o.mutable_interpreter()->set_destination_pooling(dst_pool);
    try {
      ValidateOptions(o, "cfg");
    } catch (const Error& e) {
      return std::string(e.what()).rfind("cfg: interpreter.destination_pooling ", 0) == 0;
    }
    return false;
  };
  EXPECT_FALSE(refused(0, 2, 4));
  EXPECT_TRUE(refused(0, 3, 3));  // 9 times in all
  EXPECT_TRUE(refused(2, 0, 2));  // with upsampling
  EXPECT_FALSE(refused(2, 0, 1));
}

// With one map pooled e times more, a similarity s of the maps' pixels is s / e (the
// destination pooled) or s e (the source) of the pixels read: the window follows.
TEST(InterpreterTest, OneMapPooledMovesTheWindowToThePixelsRead) {
  const proto::AlignOptions o = DefaultOptions();  // [0.5, 2]
  const proto::HypothesizerOptions dst = ReadingOptions(o, {1, 1, 1, 4}).hypothesizer();
  EXPECT_EQ(std::pair(dst.min_scale(), dst.max_scale()), std::pair(0.125, 0.5));
  const proto::HypothesizerOptions src = ReadingOptions(o, {1, 2, 3, 1}).hypothesizer();
  EXPECT_EQ(std::pair(src.min_scale(), src.max_scale()), std::pair(1.5, 6.0));
  const proto::HypothesizerOptions alike = ReadingOptions(o, {1, 2, 1, 1}).hypothesizer();
  EXPECT_EQ(std::pair(alike.min_scale(), alike.max_scale()), std::pair(0.5, 2.0));
}

TEST(InterpreterTest, UpsampledTheWallsAgreeWithinAsWideARadiusOfTheMapsOwnPixels) {
  const proto::AlignOptions defaults = DefaultOptions();
  const proto::AlignOptions as_read = ReadingOptions(defaults, {});
  EXPECT_EQ(as_read.interpreter().upsampling(), 1u);
  EXPECT_EQ(as_read.interpreter().downsampling(), 1u);
  EXPECT_EQ(as_read.refinement().agreement_px(), defaults.refinement().agreement_px());
  const proto::AlignOptions thrice = ReadingOptions(defaults, {3, 1});
  EXPECT_EQ(thrice.interpreter().upsampling(), 3u);
  EXPECT_EQ(thrice.refinement().agreement_px(), 3 * defaults.refinement().agreement_px());
  EXPECT_EQ(thrice.refinement().structure_px(), 3 * defaults.refinement().structure_px());
  EXPECT_EQ(thrice.refinement().final_gate_px(), defaults.refinement().final_gate_px());
  // Pooled pixels are as coarse as those the radii were chosen for.
  const proto::AlignOptions pooled = ReadingOptions(defaults, {1, 2});
  EXPECT_EQ(pooled.interpreter().downsampling(), 2u);
  EXPECT_EQ(pooled.refinement().agreement_px(), defaults.refinement().agreement_px());
}

// Rooms shown more than open_space_scale_ratio (1.6) times as large in one map as in the other:
// the window takes in [r / 2, 2 r] too; closer, or with the ratio off, it stays as configured.
TEST(InterpreterTest, OpenSpacesFarApartInPixelsWidenTheScaleWindow) {
  const proto::AlignOptions o = DefaultOptions();  // [0.5, 2]
  auto window = [](const proto::AlignOptions& options, double src_m, double dst_m) {
    const proto::HypothesizerOptions h =
        WindowAboutOpenSpace(options, {src_m, 1e5}, {dst_m, 1e5}).hypothesizer();
    return std::pair{h.min_scale(), h.max_scale()};
  };
  EXPECT_EQ(window(o, 20, 30), std::pair(0.5, 2.0));
  EXPECT_EQ(window(o, 30, 20), std::pair(0.5, 2.0));
  EXPECT_EQ(window(o, 10, 30), std::pair(0.5, 6.0));    // a plan exported 3x as large
  EXPECT_EQ(window(o, 40, 10), std::pair(0.125, 2.0));  // a quarter
  EXPECT_EQ(window(o, 0, 10), std::pair(0.5, 2.0));     // no open space: nothing to go by
  proto::AlignOptions off = o;
  off.mutable_hypothesizer()->set_open_space_scale_ratio(0);
  EXPECT_EQ(window(off, 10, 30), std::pair(0.5, 2.0));
  // PairOptions: the window and the reading scale together.
  const proto::AlignOptions pair = PairOptions(o, {5, 1e5}, {15, 1e5});
  EXPECT_EQ(pair.hypothesizer().max_scale(), 6.0);
  EXPECT_EQ(pair.interpreter().upsampling(), 4u);
}

TEST(InterpreterTest, ATransformReadPooledComesBackInTheMapsPixels) {
  // A shift of one pooled pixel is d map pixels; pooled pixel b is map pixel d b + (d - 1) / 2.
  Transform shift;
  shift.m = {1, 0, 1, 0, 1, 0};
  const Transform in_map = InMapPixels(shift, {1, 4});
  const Point p = in_map.Apply({1.5, 1.5});
  EXPECT_NEAR(p.x, 5.5, 1e-12);
  EXPECT_NEAR(p.y, 1.5, 1e-12);
  const Point q = InMapPixels(shift, {2, 1}).Apply({0, 0});
  EXPECT_NEAR(q.x, 0.5, 1e-12);  // upsampled twice: one read pixel is half a map pixel
  // The destination pooled 3 times more: the identity of the pixels read takes source pixel
  // b, read as itself, to destination pixel 3 b + 1.
  const Point r = InMapPixels(Transform{}, {1, 1, 1, 3}).Apply({2, 5});
  EXPECT_NEAR(r.x, 7, 1e-12);
  EXPECT_NEAR(r.y, 16, 1e-12);
  // And the source: source pixel 3 b + 1 is read as b, then taken to destination pixel b.
  const Point t = InMapPixels(Transform{}, {1, 1, 3, 1}).Apply({7, 16});
  EXPECT_NEAR(t.x, 2, 1e-12);
  EXPECT_NEAR(t.y, 5, 1e-12);
  // InReadPixels undoes it.
  Transform turn;
  turn.m = {0.6, -0.8, 12, 0.8, 0.6, -7};
  for (const ReadingScale scale : {ReadingScale{2, 1, 1, 1}, ReadingScale{1, 2, 3, 1}}) {
    const Transform back = InReadPixels(InMapPixels(turn, scale), scale);
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(back.m[i], turn.m[i], 1e-9) << i;
  }
}

TEST(InterpreterTest, AnIslandIsAHoleOfTheFaceAroundIt) {
  const Arrangement a = Interpret(testing::Draw(testing::RingHallPlan()), Options());
  const Face* corridor = nullptr;
  for (const Face& f : a.faces) {
    if (Contains(f.polygon, {100, 320})) corridor = &f;
  }
  ASSERT_NE(corridor, nullptr);
  ASSERT_EQ(corridor->holes.size(), 1u);
  EXPECT_GT(SignedArea(corridor->holes[0]), 0);  // counter-clockwise, like the faces
  const Point block{400, 320};
  EXPECT_TRUE(Contains(corridor->polygon, block));
  EXPECT_FALSE(Contains(*corridor, block));
  // Its vertex mean is in the block: the corridor gets a point of its own as its center.
  EXPECT_TRUE(Contains(*corridor, corridor->center));
  // The corridor's area is the ring's, not the building's.
  const double ring = 2 * 720.0 * 120 + 2 * 120.0 * 320;
  EXPECT_NEAR(corridor->area, ring, 0.1 * ring);
  // The block's rooms are faces of their own, and no area is counted twice.
  int rooms = 0;
  double total = 0;
  for (const Face& f : a.faces) {
    total += f.area;
    if (Contains(f, {280, 320}) || Contains(f, {520, 320})) ++rooms;
  }
  EXPECT_EQ(rooms, 2);
  EXPECT_LT(total, 1.1 * (ring + 234.0 * 308 + 228.0 * 308));
}

TEST(InterpreterTest, PruningMergesFacesSplitByOpenSpace) {
  // Pruning is what merges the pieces a room is cut into by lines of other walls. The plan's
  // rooms are small next to its largest one, so the reference's threshold is the one that
  // merges every piece here.
  proto::InterpreterOptions reference = Options();
  reference.set_prune_distance_threshold(0.075);
  proto::InterpreterOptions no_pruning = Options();
  no_pruning.set_prune_distance_threshold(1e9);
  const testing::FloorPlan plan = testing::OfficePlan();
  const Arrangement pruned = Interpret(testing::Draw(plan), reference);
  const Arrangement unpruned = Interpret(testing::Draw(plan), no_pruning);
  EXPECT_GT(unpruned.faces.size(), pruned.faces.size());
  EXPECT_EQ(pruned.faces.size(), plan.rooms.size());
}

// A map explored up to a straight edge through a room (a crop, or where a robot stopped): the
// part seen of that room is a region of its own, closed by the frontier line, and the lines of
// the frontier make no wall points.
TEST(InterpreterTest, RoomCutByTheEndOfTheExploredPartIsACutRegion) {
  MapImage map = testing::Draw(testing::TwoRoomPlan());
  const int cut = 280;  // the right room spans x 196..350
  for (int y = 0; y < map.height; ++y) {
    for (int x = cut; x < map.width; ++x) map.pixels[size_t(y) * map.width + x] = 127;
  }
  proto::InterpreterOptions walls_only = Options();
  walls_only.set_frontier_lines(false);
  const Point seen{240, 150};  // in the explored part of the cut room
  auto face_at = [&](const Arrangement& a) -> const Face* {
    for (const Face& f : a.faces) {
      if (Contains(f.polygon, seen)) return &f;
    }
    return nullptr;
  };
  const Arrangement with = Interpret(map, Options());
  const Face* cut_room = face_at(with);
  ASSERT_NE(cut_room, nullptr);
  const double kept_area = double(cut - 196) * (250 - 50);
  EXPECT_NEAR(cut_room->area, kept_area, 0.15 * kept_area);
  for (const Point& p : with.wall_points) {
    const bool on_frontier = p.x > cut - 4 && p.y > 60 && p.y < 240;  // between the room's walls
    EXPECT_FALSE(on_frontier) << "wall point " << p.x << "," << p.y << " on the frontier";
  }
  // From the walls alone the room stays open to the unknown, and the face is dropped.
  EXPECT_EQ(face_at(Interpret(map, walls_only)), nullptr);
}

// The cut region knows which side of its box is the frontier: the one at the crop, not its
// walls (with unexplored space behind the outer ones) nor the door to the other room.
TEST(InterpreterTest, CutRegionsOpenSideIsTheFrontier) {
  MapImage map = testing::Draw(testing::TwoRoomPlan());
  const int cut = 280;
  for (int y = 0; y < map.height; ++y) {
    for (int x = cut; x < map.width; ++x) map.pixels[size_t(y) * map.width + x] = 127;
  }
  const Arrangement a = Interpret(map, Options());
  int cut_faces = 0;
  for (const Face& f : a.faces) {
    if (!Contains(f.polygon, {240, 150})) {
      EXPECT_EQ(f.open_sides, 0) << "the uncut room";
      continue;
    }
    ++cut_faces;
    ASSERT_NE(f.open_sides, 0);
    for (int s = 0; s < 4; ++s) {
      if (!(f.open_sides & (1u << s))) continue;
      const Point& p = f.ombb[s];
      const Point& q = f.ombb[(s + 1) % 4];
      EXPECT_NEAR(p.x, cut, 10) << "side " << s;  // the frontier line lies a few px inside
      EXPECT_NEAR(q.x, cut, 10) << "side " << s;
    }
  }
  EXPECT_EQ(cut_faces, 1);
  proto::InterpreterOptions off = Options();
  off.set_open_side_probe_px(0);
  for (const Face& f : Interpret(map, off).faces) EXPECT_EQ(f.open_sides, 0);
}

// The office plan turned by 20 degrees onto a canvas of the given size.
MapImage RotatedOffice(int width, int height) {
  testing::Distortion d;
  d.similarity = {1.0, 20.0, 120, -40};
  d.width = width;
  d.height = height;
  return testing::Distort(testing::Draw(testing::OfficePlan()), d);
}

TEST(InterpreterTest, FindsDominantOrientationOfRotatedPlan) {
  const MapImage rotated = RotatedOffice(520, 460);
  const Arrangement a = Interpret(rotated, Options());
  ASSERT_EQ(a.orientations_deg.size(), 2u);
  // Walls at 20 and 110 degrees (modulo 90 they are one orientation).
  const double mod = std::fmod(a.orientations_deg[0], 90.0);
  EXPECT_NEAR(mod, 20.0, 0.5);
  EXPECT_NEAR(a.orientations_deg[1] - a.orientations_deg[0], 90.0, 1e-9);
}

// A robot that stopped exploring part of the way leaves long straight frontiers between seen
// space and unknown space, here at 45 degrees (it saw a diamond of a hall, and the hall's walls
// only where the diamond reaches them). They are no walls: the orientation is the walls' own.
TEST(InterpreterTest, FrontiersOfAPartlyExploredMapDoNotTurnTheOrientation) {
  testing::FloorPlan hall;
  hall.width = 700, hall.height = 600;
  hall.rooms = {{40, 40, 660, 560}};
  MapImage map = testing::Draw(hall);
  const int cx = 350, cy = 300, reach = 360;
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      if (std::abs(x - cx) + std::abs(y - cy) > reach) map.pixels[size_t(y) * map.width + x] = 127;
    }
  }
  const Arrangement a = Interpret(map, Options());
  ASSERT_EQ(a.orientations_deg.size(), 2u);
  const double mod = std::fmod(a.orientations_deg[0], 90.0);
  EXPECT_LT(std::min(mod, 90.0 - mod), 1.0) << a.orientations_deg[0];
}

// Without the Manhattan assumption each strong wall direction is found on its own: a plan with
// walls at 20 and 110 degrees gives both (not one, which encloses nothing) and its rooms.
TEST(InterpreterTest, WithoutManhattanEveryWallDirectionIsFound) {
  const MapImage rotated = RotatedOffice(760, 640);
  proto::InterpreterOptions any = Options();
  any.set_manhattan(false);
  const Arrangement a = Interpret(rotated, any);
  ASSERT_EQ(a.orientations_deg.size(), 2u);
  std::vector<double> angles = a.orientations_deg;
  std::sort(angles.begin(), angles.end());
  EXPECT_NEAR(angles[0], 20.0, 0.5);
  EXPECT_NEAR(angles[1], 110.0, 0.5);
  // Each direction is refined on its own, so a line may move by a fraction of a degree: about
  // the same rooms as with the assumption.
  const Arrangement manhattan = Interpret(rotated, Options());
  ASSERT_GT(manhattan.faces.size(), 4u);
  EXPECT_NEAR(double(a.faces.size()), double(manhattan.faces.size()), 1.0);
}

TEST(InterpreterTest, FaceCentersAndBoxesAreConsistent) {
  proto::InterpreterOptions interior = Options();
  interior.set_center(proto::InterpreterOptions::INTERIOR_POINT);
  const Arrangement a = Interpret(testing::Draw(testing::OfficePlan()), interior);
  ASSERT_FALSE(a.faces.empty());
  for (const Face& f : a.faces) {
    EXPECT_TRUE(Contains(f.polygon, f.center));
    const Polygon box(f.ombb.begin(), f.ombb.end());
    EXPECT_GE(SignedArea(box), f.area - 1e-6);  // the box encloses the face
    for (const Point& p : f.polygon) EXPECT_TRUE(Contains(box, p) || Distance(p, box[0]) < 1e-6);
  }
}

TEST(InterpreterTest, WallPointsLieOnWalls) {
  const MapImage map = testing::Draw(testing::TwoRoomPlan());
  const Arrangement a = Interpret(map, Options());
  ASSERT_GT(a.wall_points.size(), 50u);
  for (const Point& p : a.wall_points) {
    const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
    ASSERT_TRUE(x >= 0 && y >= 0 && x < map.width && y < map.height);
    EXPECT_LT(map.at(x, y), 100) << p.x << "," << p.y;
  }
}

// Free points stand in open space: every pixel within the margin of one is free (not a wall,
// not furniture, not unknown), and there are about as many as cells of such space.
TEST(InterpreterTest, FreePointsLieInOpenSpaceAwayFromAnythingElse) {
  MapImage map = testing::Draw(testing::TwoRoomPlan());
  for (int y = 120; y < 140; ++y) {  // a table in the left room
    for (int x = 100; x < 130; ++x) map.pixels[size_t(y) * map.width + x] = 0;
  }
  const proto::InterpreterOptions o = Options();
  ASSERT_GT(o.free_point_spacing(), 0);
  const Arrangement a = Interpret(map, o);
  ASSERT_GT(a.free_points.size(), 200u);
  const int reach = static_cast<int>(o.free_point_margin()) - 1;
  for (const Point& p : a.free_points) {
    const int px = static_cast<int>(std::lround(p.x)), py = static_cast<int>(std::lround(p.y));
    for (int y = py - reach; y <= py + reach; ++y) {
      for (int x = px - reach; x <= px + reach; ++x) {
        ASSERT_TRUE(x >= 0 && y >= 0 && x < map.width && y < map.height) << p.x << "," << p.y;
        ASSERT_EQ(map.at(x, y), 255)
            << "free point " << p.x << "," << p.y << " near " << x << "," << y;
      }
    }
  }
  proto::InterpreterOptions none = o;
  none.set_free_point_spacing(0);
  EXPECT_TRUE(Interpret(map, none).free_points.empty());
}

// The office plan squared off (no notch in its outline) with a door in its outer wall, drawn
// on white instead of unknown, and a few specks of noise in the white; `building` tells which
// pixels are the building's.
MapImage OfficeOnWhite(std::vector<bool>* building) {
  testing::FloorPlan plan = testing::OfficePlan();
  plan.rooms[3].y0 = 60;
  plan.rooms[5].y1 = plan.rooms[6].y1 = 440;
  plan.doors.push_back({34, 220, 40, 250});
  MapImage map = testing::Draw(plan);
  building->assign(map.pixels.size(), false);
  for (size_t i = 0; i < map.pixels.size(); ++i) {
    (*building)[i] = map.pixels[i] != 127;
    if (map.pixels[i] == 127) map.pixels[i] = 255;
  }
  for (const auto& [x, y] : {std::pair{10, 10}, {630, 470}, {600, 20}}) {
    map.pixels[size_t(y) * map.width + x] = 0;
  }
  return map;
}

bool InBuilding(const std::vector<bool>& building, int width, Point p) {
  return building[size_t(std::lround(p.y)) * width + size_t(std::lround(p.x))];
}

// As many faces as in the same plan drawn with unknown around it, none outside the building,
// and no open space seen outside it.
void ExpectOnlyTheBuilding(const MapImage& white, const std::vector<bool>& building) {
  const Arrangement a = Interpret(white, Options());
  MapImage drawn = white;
  for (size_t i = 0; i < drawn.pixels.size(); ++i) {
    if (!building[i]) drawn.pixels[i] = 127;
  }
  EXPECT_EQ(a.faces.size(), Interpret(drawn, Options()).faces.size());
  for (const Face& f : a.faces) {
    EXPECT_TRUE(InBuilding(building, white.width, f.center))
        << "face at " << f.center.x << "," << f.center.y;
  }
  for (const Point& p : a.free_points) {
    EXPECT_TRUE(InBuilding(building, white.width, p)) << "free point " << p.x << "," << p.y;
  }
}

TEST(InterpreterTest, ADrawingOnWhiteHasNoFacesOutsideTheBuilding) {
  std::vector<bool> building;
  const MapImage white = OfficeOnWhite(&building);
  proto::InterpreterOptions as_drawn = Options();
  as_drawn.set_drawing_outside(false);
  // Read as drawn, the white around the building is open space that was seen (the check below
  // can fail).
  bool outside_point = false;
  for (const Point& p : Interpret(white, as_drawn).free_points) {
    outside_point |= !InBuilding(building, white.width, p);
  }
  ASSERT_TRUE(outside_point);
  ExpectOnlyTheBuilding(white, building);
}

// Twice a 3x3 mean: edges ramp over 4 px, as a drawing exported with anti-aliasing or scanned.
MapImage Blurred(MapImage map) {
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<uint8_t> was = map.pixels;
    for (int y = 1; y + 1 < map.height; ++y) {
      for (int x = 1; x + 1 < map.width; ++x) {
        int sum = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) sum += was[size_t(y + dy) * map.width + x + dx];
        }
        map.pixels[size_t(y) * map.width + x] = static_cast<uint8_t>((sum + 4) / 9);
      }
    }
  }
  return map;
}

TEST(InterpreterTest, ABlurredDrawingOnWhiteIsStillADrawing) {
  std::vector<bool> building;
  const MapImage white = Blurred(OfficeOnWhite(&building));
  // The ramps put more than a hundredth of the image in the unknown band (so the check can
  // fail), but in strips along the walls, not as areas of unknown space.
  const proto::InterpreterOptions o = Options();
  const size_t band = std::count_if(white.pixels.begin(), white.pixels.end(), [&](uint8_t v) {
    return v >= o.wall_below() && v < o.occupied_below();
  });
  ASSERT_GT(band, white.pixels.size() / 100);
  ExpectOnlyTheBuilding(white, building);
}

// Every number of an arrangement, for comparing two bit for bit.
std::vector<double> Numbers(const Arrangement& a) {
  std::vector<double> v = {double(a.image_width), double(a.image_height)};
  auto points = [&](const std::vector<Point>& ps) {
    v.push_back(double(ps.size()));
    for (const Point& p : ps) v.insert(v.end(), {p.x, p.y});
  };
  v.insert(v.end(), a.orientations_deg.begin(), a.orientations_deg.end());
  for (const std::vector<Segment>* segments : {&a.lines, &a.walls}) {
    v.push_back(double(segments->size()));
    for (const Segment& s : *segments) v.insert(v.end(), {s.a.x, s.a.y, s.b.x, s.b.y});
  }
  for (const Face& f : a.faces) {
    points(f.polygon);
    for (const Polygon& hole : f.holes) points(hole);
    points(std::vector<Point>(f.ombb.begin(), f.ombb.end()));
    v.insert(v.end(),
             {f.area, f.occupancy, f.center.x, f.center.y, f.area_weight, double(f.open_sides)});
    v.insert(v.end(), f.neighbors.begin(), f.neighbors.end());
  }
  points(a.wall_points);
  points(a.free_points);
  return v;
}

// A small map in a large grid of unknown (as a robot's fixed-size grid, mapped in one corner)
// is read in the window of what it shows, and gives what reading the whole grid gives.
TEST(InterpreterTest, AMostlyUnknownMapReadInItsWindowIsReadAsWhole) {
  const MapImage office = testing::Draw(testing::OfficePlan());
  MapImage grid;
  grid.width = 2000, grid.height = 1500;
  grid.pixels.assign(size_t(grid.width) * grid.height, 127);
  const int ox = 1203, oy = 517;  // on no grid of the interpreter's
  for (int y = 0; y < office.height; ++y) {
    for (int x = 0; x < office.width; ++x) {
      grid.pixels[size_t(y + oy) * grid.width + x + ox] =
          office.pixels[size_t(y) * office.width + x];
    }
  }
  proto::InterpreterOptions whole = Options();
  whole.set_known_window(false);
  const Arrangement windowed = Interpret(grid, Options());
  ASSERT_GE(windowed.faces.size(), 5u);
  EXPECT_EQ(Numbers(windowed), Numbers(Interpret(grid, whole)));
  // Every face lies where the office is.
  for (const Face& f : windowed.faces) {
    EXPECT_GT(f.center.x, ox);
    EXPECT_LT(f.center.x, ox + office.width);
    EXPECT_GT(f.center.y, oy);
    EXPECT_LT(f.center.y, oy + office.height);
  }
}

TEST(InterpreterTest, ARoomCutByACropOfADrawingOnWhiteIsACutRegion) {
  MapImage map = testing::Draw(testing::TwoRoomPlan());
  const int cut = 280;  // the right room spans x 196..350
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      uint8_t& v = map.pixels[size_t(y) * map.width + x];
      if (v == 127 || x >= cut) v = 255;
    }
  }
  // As with unknown space beyond the crop: the whole room and the cut one, which ends at the
  // crop (where its walls end), not in the white beyond.
  const Arrangement a = Interpret(map, Options());
  ASSERT_EQ(a.faces.size(), 2u);
  const double whole = 140.0 * 200, kept = double(cut - 196) * 200;
  for (const Face& f : a.faces) {
    const bool left = Contains(f.polygon, {120, 150});
    EXPECT_TRUE(left || Contains(f.polygon, {240, 150}));
    EXPECT_NEAR(f.area, left ? whole : kept, 0.15 * (left ? whole : kept));
  }
  // Read as drawn, the cut room runs on into the white: no face ends at the crop.
  proto::InterpreterOptions as_drawn = Options();
  as_drawn.set_drawing_outside(false);
  for (const Face& f : Interpret(map, as_drawn).faces) {
    EXPECT_FALSE(Contains(f.polygon, {240, 150}) && std::abs(f.area - kept) < 0.15 * kept);
  }
}

TEST(InterpreterTest, ABlackFillAroundTheMapIsReadAsUnknown) {
  const MapImage drawn = testing::Draw(testing::OfficePlan());
  MapImage black = drawn;
  for (uint8_t& v : black.pixels) v = v == 127 ? 0 : v;
  proto::InterpreterOptions as_walls = Options();
  as_walls.set_fill_depth_px(0);
  // Read as walls, the fill is covered with wall points (the check below can fail).
  const size_t drawn_points = Interpret(drawn, Options()).wall_points.size();
  ASSERT_GT(Interpret(black, as_walls).wall_points.size(), 2 * drawn_points);
  const Arrangement a = Interpret(black, Options()), b = Interpret(drawn, Options());
  EXPECT_EQ(a.faces.size(), b.faces.size());
  // The outer walls went with the fill: only the inner ones are left as wall points.
  EXPECT_LE(a.wall_points.size(), drawn_points);
  EXPECT_GT(a.wall_points.size(), drawn_points / 3);
}

// Free specks in the fill (speckle noise on half a percent of its pixels) do not make it walls:
// without them taken into the mass, no pixel of it lay 12 px from free space.
TEST(InterpreterTest, ABlackFillWithFreeSpecksIsUnknownAllTheSame) {
  const MapImage drawn = testing::Draw(testing::OfficePlan());
  MapImage specked = drawn;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  size_t specks = 0;
  for (uint8_t& v : specked.pixels) {
    if (v != 127) continue;
    const bool speck = u(rng) < 0.005;
    v = speck ? 255 : 0;
    specks += speck;
  }
  ASSERT_GT(specks, 100u);
  const Arrangement a = Interpret(specked, Options()), b = Interpret(drawn, Options());
  EXPECT_EQ(a.faces.size(), b.faces.size());
  EXPECT_LE(a.wall_points.size(), b.wall_points.size());
}

TEST(InterpreterTest, ThickWallsAreNoFill) {
  testing::FloorPlan plan = testing::OfficePlan();
  plan.wall_thickness = 20;  // the outer walls' middle is 10 px deep: under fill_depth_px
  const MapImage map = testing::Draw(plan);
  proto::InterpreterOptions no_fill = Options();
  no_fill.set_fill_depth_px(0);
  const Arrangement a = Interpret(map, Options()), b = Interpret(map, no_fill);
  EXPECT_EQ(a.wall_points.size(), b.wall_points.size());
  EXPECT_EQ(a.faces.size(), b.faces.size());
}

TEST(InterpreterTest, AMapWithUnknownSpaceHasNoOutsideToFind) {
  const MapImage map = testing::Draw(testing::OfficePlan());
  proto::InterpreterOptions off = Options();
  off.set_drawing_outside(false);
  const Arrangement a = Interpret(map, Options()), b = Interpret(map, off);
  ASSERT_EQ(a.faces.size(), b.faces.size());
  for (size_t i = 0; i < a.faces.size(); ++i) EXPECT_EQ(a.faces[i].area, b.faces[i].area);
  EXPECT_EQ(a.free_points.size(), b.free_points.size());
}

TEST(InterpreterTest, DegenerateMapsGiveNoFacesAndNoError) {
  MapImage tiny{1, 1, {255}, {}};
  EXPECT_TRUE(Interpret(tiny, Options()).faces.empty());
  MapImage free_map{64, 48, std::vector<uint8_t>(64 * 48, 255), {}};
  EXPECT_TRUE(Interpret(free_map, Options()).faces.empty());
  MapImage occupied{64, 48, std::vector<uint8_t>(64 * 48, 0), {}};
  EXPECT_TRUE(Interpret(occupied, Options()).faces.empty());
  MapImage unknown{64, 48, std::vector<uint8_t>(64 * 48, 127), {}};
  EXPECT_TRUE(Interpret(unknown, Options()).faces.empty());
}

TEST(InterpreterTest, InconsistentImageIsAnInputError) {
  MapImage broken{10, 10, std::vector<uint8_t>(5, 0), {}};
  try {
    Interpret(broken, Options());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kInput);
  }
}

TEST(InterpreterTest, SameMapGivesIdenticalArrangement) {
  const MapImage map = testing::Draw(testing::OfficePlan());
  const Arrangement a = Interpret(map, Options()), b = Interpret(map, Options());
  ASSERT_EQ(a.faces.size(), b.faces.size());
  for (size_t i = 0; i < a.faces.size(); ++i) {
    ASSERT_EQ(a.faces[i].polygon.size(), b.faces[i].polygon.size());
    for (size_t k = 0; k < a.faces[i].polygon.size(); ++k) {
      EXPECT_EQ(a.faces[i].polygon[k].x, b.faces[i].polygon[k].x);
      EXPECT_EQ(a.faces[i].polygon[k].y, b.faces[i].polygon[k].y);
    }
    EXPECT_EQ(a.faces[i].center.x, b.faces[i].center.x);
    EXPECT_EQ(a.faces[i].area_weight, b.faces[i].area_weight);
  }
}

}  // namespace
}  // namespace mapalign
