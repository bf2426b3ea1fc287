// Merging placed maps, the merged map's metric frame, and writing it as a ROS map.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "mapalign/fleet.h"
#include "mapalign/formats.h"
#include "mapalign/options.h"
#include "scratch_dir.h"

namespace mapalign::fleet {
namespace {

MapImage Filled(int width, int height, uint8_t value) {
  MapImage m;
  m.width = width;
  m.height = height;
  m.pixels.assign(size_t(width) * height, value);
  return m;
}

void Set(MapImage* m, int x, int y, uint8_t v) { m->pixels[size_t(y) * m->width + x] = v; }

Transform Translation(double tx, double ty) {
  Transform t;
  t.m = {1, 0, tx, 0, 1, ty};
  return t;
}

TEST(MergePlaced, UnionOfTranslatedMapsWithNegativeOffset) {
  // Frame: 6 x 4, left half free, right half unknown, one wall pixel at (1, 1).
  MapImage frame = Filled(6, 4, kUnknownGray);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 3; ++x) Set(&frame, x, y, kFreeGray);
  }
  Set(&frame, 1, 1, kOccupiedGray);
  // Other: 4 x 3, free but for the pixels set below, placed at frame (-2, -1): it covers frame
  // x -2..1, y -1..1. Its (0, 0) is a 150 gray: unknown.
  MapImage other = Filled(4, 3, kFreeGray);
  Set(&other, 0, 0, 150);
  Set(&other, 3, 1, kOccupiedGray);  // frame (1, 0): free in the frame, occupied wins
  Set(&other, 3, 2, kFreeGray);      // frame (1, 1): occupied in the frame, stays occupied
  Set(&other, 2, 2, 199);            // frame (0, 1): unknown here, free in the frame
  // A third map, all unknown except free at its (0, 0), placed at frame (7, 5): grows the raster.
  MapImage third = Filled(1, 1, kFreeGray);
  Point shift;
  const MapImage merged = MergePlaced(
      {{&frame, Transform{}}, {&other, Translation(-2, -1)}, {&third, Translation(7, 5)}},
      frame.width, frame.height, &shift);
  EXPECT_EQ(shift.x, -2);
  EXPECT_EQ(shift.y, -1);
  ASSERT_EQ(merged.width, 10);  // frame x -2 .. 7
  ASSERT_EQ(merged.height, 7);  // frame y -1 .. 5
  auto expected = [&](int fx, int fy) -> uint8_t {
    if (fx == 7 && fy == 5) return kFreeGray;
    bool free = false, occupied = false;
    if (fx >= 0 && fx < 6 && fy >= 0 && fy < 4) {
      const uint8_t v = frame.at(fx, fy);
      free = free || v >= 200, occupied = occupied || v < 100;
    }
    const int ox = fx + 2, oy = fy + 1;
    if (ox >= 0 && ox < 4 && oy >= 0 && oy < 3) {
      const uint8_t v = other.at(ox, oy);
      free = free || v >= 200, occupied = occupied || v < 100;
    }
    return occupied ? kOccupiedGray : free ? kFreeGray : kUnknownGray;
  };
  for (int y = 0; y < merged.height; ++y) {
    for (int x = 0; x < merged.width; ++x) {
      EXPECT_EQ(merged.at(x, y), expected(x - 2, y - 1)) << "merged (" << x << ", " << y << ")";
    }
  }
  // The cases spelled out.
  EXPECT_EQ(merged.at(0, 0), kUnknownGray);   // other's 150
  EXPECT_EQ(merged.at(3, 1), kOccupiedGray);  // frame (1, 0): other's wall over free
  EXPECT_EQ(merged.at(3, 2), kOccupiedGray);  // frame (1, 1): frame's wall under other's free
  EXPECT_EQ(merged.at(2, 2), kFreeGray);      // frame (0, 1): free over other's 199
  EXPECT_EQ(merged.at(8, 2), kUnknownGray);   // frame (6, 1): nothing
}

TEST(MergePlaced, FrameAloneIsItsOwnRaster) {
  MapImage frame = Filled(5, 3, kFreeGray);
  Set(&frame, 4, 2, kOccupiedGray);
  Point shift{9, 9};
  const MapImage merged = MergePlaced({{&frame, Transform{}}}, 5, 3, &shift);
  EXPECT_EQ(shift.x, 0);
  EXPECT_EQ(shift.y, 0);
  EXPECT_EQ(merged.width, 5);
  EXPECT_EQ(merged.height, 3);
  EXPECT_EQ(merged.pixels, frame.pixels);
}

TEST(MergePlaced, RotatedMapIsSampledNearest) {
  // A 3 x 2 map rotated by 90 degrees (x' = -y, y' = x) lands on frame x -1..0, y 0..2.
  MapImage frame = Filled(2, 3, kUnknownGray);
  MapImage other = Filled(3, 2, kFreeGray);
  Set(&other, 2, 1, kOccupiedGray);  // -> frame (-1, 2)
  Transform rotation;
  rotation.m = {0, -1, 0, 1, 0, 0};
  Point shift;
  const MapImage merged = MergePlaced({{&frame, Transform{}}, {&other, rotation}}, 2, 3, &shift);
  EXPECT_EQ(shift.x, -1);
  EXPECT_EQ(shift.y, 0);
  ASSERT_EQ(merged.width, 3);
  ASSERT_EQ(merged.height, 3);
  EXPECT_EQ(merged.at(0, 2), kOccupiedGray);
  EXPECT_EQ(merged.at(1, 0), kFreeGray);
  EXPECT_EQ(merged.at(2, 0), kUnknownGray);
}

TEST(MergePlaced, RefusesHugeAndDegenerateOutputs) {
  const MapImage frame = Filled(10, 10, kFreeGray);
  EXPECT_THROW(MergePlaced({{&frame, Translation(1e5, 1e5)}}, 10, 10, nullptr), Error);
  Transform flat;
  flat.m = {0, 0, 0, 0, 0, 0};
  EXPECT_THROW(MergePlaced({{&frame, flat}}, 10, 10, nullptr), Error);
  EXPECT_THROW(MergePlaced({{nullptr, Transform{}}}, 10, 10, nullptr), Error);
}

TEST(MergedFrame, MergedPixelsLandWhereFramePixelsDo) {
  MapFrame frame;
  frame.resolution = 0.05;
  frame.origin_x = -12.5;
  frame.origin_y = 3.25;
  frame.origin_yaw = 0.3;
  frame.frame_id = "site";
  const int frame_height = 40, merged_height = 57;
  const Point shift{-7, -11};
  const MapFrame merged = MergedFrame(frame, frame_height, shift, merged_height);
  EXPECT_EQ(merged.resolution, frame.resolution);
  EXPECT_EQ(merged.origin_yaw, frame.origin_yaw);
  EXPECT_EQ(merged.frame_id, "site");
  const Transform m = PixelToMetric(merged, merged_height);
  const Transform f = PixelToMetric(frame, frame_height);
  for (const Point p : {Point{0, 0}, Point{3, 50}, Point{-2.5, 7}, Point{100, -20}}) {
    const Point a = m.Apply(p), b = f.Apply({p.x + shift.x, p.y + shift.y});
    EXPECT_NEAR(a.x, b.x, 1e-12);
    EXPECT_NEAR(a.y, b.y, 1e-12);
  }
  // No shift, same height: the same frame exactly.
  const MapFrame same = MergedFrame(frame, frame_height, Point{0, 0}, frame_height);
  EXPECT_EQ(same.origin_x, frame.origin_x);
  EXPECT_EQ(same.origin_y, frame.origin_y);
}

class WriteRosMapTest : public ::testing::Test {
 protected:
  // Removed when the test ends, unless it failed.
  void SetUp() override { dir_ = testing::ScratchDir("fleet"); }
  std::filesystem::path dir_;
};

TEST_F(WriteRosMapTest, RoundTripsThroughLoadMapFile) {
  MapImage image = Filled(23, 17, kUnknownGray);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if ((x + 2 * y) % 3 == 0) Set(&image, x, y, kFreeGray);
      if ((x * y) % 5 == 1) Set(&image, x, y, kOccupiedGray);
    }
  }
  MapFrame frame;
  frame.resolution = 0.05000000000000001;
  frame.origin_x = -1.0 / 3;
  frame.origin_y = 1e-7;
  frame.origin_yaw = 0.1;
  const std::string yaml = (dir_ / "merged map.yaml").string();
  WriteRosMap(yaml, image, frame);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "merged map.pgm"));
  const LoadedMap loaded = LoadMapFile(yaml, DefaultOptions());
  EXPECT_EQ(loaded.format, "ros_yaml");
  EXPECT_EQ(loaded.image.width, image.width);
  EXPECT_EQ(loaded.image.height, image.height);
  EXPECT_EQ(loaded.image.pixels, image.pixels);
  ASSERT_TRUE(loaded.frame.has_value());
  EXPECT_EQ(loaded.frame->resolution, frame.resolution);
  EXPECT_EQ(loaded.frame->origin_x, frame.origin_x);
  EXPECT_EQ(loaded.frame->origin_y, frame.origin_y);
  EXPECT_EQ(loaded.frame->origin_yaw, frame.origin_yaw);

  // map_saver's gray levels in the PGM.
  std::ifstream in(dir_ / "merged map.pgm", std::ios::binary);
  const std::string pgm((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string header = "P5\n23 17\n255\n";
  ASSERT_EQ(pgm.substr(0, header.size()), header);
  ASSERT_EQ(pgm.size(), header.size() + image.pixels.size());
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const uint8_t v = static_cast<uint8_t>(pgm[header.size() + i]);
    const uint8_t want = image.pixels[i] == kFreeGray ? 254 : image.pixels[i] == 0 ? 0 : 205;
    ASSERT_EQ(v, want) << "pixel " << i;
  }
}

TEST_F(WriteRosMapTest, UnwritablePathIsAnInputErrorNamingIt) {
  const std::string yaml = (dir_ / "missing" / "m.yaml").string();
  try {
    WriteRosMap(yaml, Filled(8, 8, kFreeGray), MapFrame{0.05, 0, 0, 0, "map"});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kInput);
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mapalign::fleet
