// ROS map_server YAML: map_server's rules per mode, the row flip, the origin, and clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "file_test_helpers.h"
#include "mapalign/formats.h"

namespace mapalign {
namespace {

namespace fs = std::filesystem;

class RosYamlTest : public testing::FileTest {
 protected:
  // A binary PGM of `width` x `height` whose every row is `row` repeated.
  std::string WritePgm(const std::string& name, int width, int height,
                       const std::vector<uint8_t>& values) {
    std::string bytes = "P5\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
    for (int i = 0; i < width * height; ++i) bytes += static_cast<char>(values[i % values.size()]);
    return Write(name, bytes);
  }
  std::string Yaml(const std::string& image, const std::string& extra) {
    return "image: " + image + "\nresolution: 0.05\norigin: [-1.5, 2.25, 0.0]\n" + extra;
  }
  LoadedMap Load(const std::string& path) { return LoadMapFile(path, DefaultOptions()); }
  std::string InputError(const std::string& path) {
    try {
      Load(path);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kInput);
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      return e.what();
    }
    ADD_FAILURE() << "no error for " << path;
    return "";
  }
};

TEST_F(RosYamlTest, MapSaverTrinaryValuesAreFreeOccupiedUnknown) {
  // map_saver writes 254 free, 0 occupied, 205 unknown; both ROS 1's (0.196) and nav2's (0.25)
  // free thresholds must keep 205 unknown.
  WritePgm("map.pgm", 12, 8, {254, 0, 205});
  for (const char* free_thresh : {"0.196", "0.25"}) {
    const std::string yaml =
        Write("map.yaml", Yaml("map.pgm", std::string("negate: 0\noccupied_thresh: 0.65\n"
                                                      "free_thresh: ") +
                                              free_thresh + "\n"));
    const LoadedMap m = Load(yaml);
    EXPECT_EQ(m.format, "ros_yaml");
    ASSERT_EQ(m.image.width, 12);
    ASSERT_EQ(m.image.height, 8);
    EXPECT_EQ(m.image.pixels[0], kFreeGray) << free_thresh;
    EXPECT_EQ(m.image.pixels[1], kOccupiedGray) << free_thresh;
    EXPECT_EQ(m.image.pixels[2], kUnknownGray) << free_thresh;
  }
}

TEST_F(RosYamlTest, FrameComesFromResolutionAndOrigin) {
  WritePgm("map.pgm", 10, 10, {254});
  const LoadedMap m = Load(Write("m.yaml", Yaml("map.pgm", "origin_is_above: ignored\n")));
  ASSERT_TRUE(m.frame.has_value());
  EXPECT_DOUBLE_EQ(m.frame->resolution, 0.05);
  EXPECT_DOUBLE_EQ(m.frame->origin_x, -1.5);
  EXPECT_DOUBLE_EQ(m.frame->origin_y, 2.25);
  EXPECT_DOUBLE_EQ(m.frame->origin_yaw, 0.0);
  EXPECT_EQ(m.frame->frame_id, "map");
  const std::string yawed =
      Write("yaw.yaml", "image: map.pgm\nresolution: 0.1\norigin: [1, 2, 0.5]\n");
  EXPECT_DOUBLE_EQ(Load(yawed).frame->origin_yaw, 0.5);
}

TEST_F(RosYamlTest, ImagePathIsRelativeToTheYaml) {
  fs::create_directories(dir_ / "maps" / "images");
  WritePgm("maps/images/floor.pgm", 9, 9, {0});
  const LoadedMap m = Load(Write("maps/floor.yaml", Yaml("images/floor.pgm", "")));
  EXPECT_EQ(m.image.pixels[0], kOccupiedGray);
  // An absolute path works as well.
  const LoadedMap a = Load(Write("abs.yaml", Yaml((dir_ / "maps/images/floor.pgm").string(), "")));
  EXPECT_EQ(a.image.width, 9);
}

TEST_F(RosYamlTest, NegateSwapsFreeAndOccupied) {
  WritePgm("map.pgm", 10, 8, {254, 0});
  const LoadedMap m = Load(Write("m.yaml", Yaml("map.pgm", "negate: 1\n")));
  EXPECT_EQ(m.image.pixels[0], kOccupiedGray);
  EXPECT_EQ(m.image.pixels[1], kFreeGray);
  const LoadedMap b = Load(Write("b.yaml", Yaml("map.pgm", "negate: true\n")));
  EXPECT_EQ(b.image.pixels, m.image.pixels);
}

TEST_F(RosYamlTest, ModesFollowMapServer) {
  // Gray 128: occupancy 0.498, between the thresholds. 30: 0.88 occupied. 240: 0.06 free.
  WritePgm("map.pgm", 10, 8, {128, 30, 240, 80});
  // trinary: between -> unknown.
  const LoadedMap t = Load(Write("t.yaml", Yaml("map.pgm", "mode: trinary\n")));
  EXPECT_EQ(t.image.pixels[0], kUnknownGray);
  EXPECT_EQ(t.image.pixels[1], kOccupiedGray);
  EXPECT_EQ(t.image.pixels[2], kFreeGray);
  // scale: 128 -> (0.498 - 0.25) / 0.4 = 62 %, below the grid's occupied 65 %: unknown;
  // 80 -> occupancy 0.686 > 0.65: occupied.
  const LoadedMap s = Load(Write("s.yaml", Yaml("map.pgm", "mode: scale\n")));
  EXPECT_EQ(s.image.pixels[0], kUnknownGray);
  EXPECT_EQ(s.image.pixels[3], kOccupiedGray);
  // raw: the gray value is the cell value: 30 -> 30 % (free at <= 25 %? no: unknown), 80 ->
  // 80 % occupied, 128 and 240 are above 100 -> unknown.
  const LoadedMap r = Load(Write("r.yaml", Yaml("map.pgm", "mode: raw\n")));
  EXPECT_EQ(r.image.pixels[0], kUnknownGray);
  EXPECT_EQ(r.image.pixels[1], kUnknownGray);
  EXPECT_EQ(r.image.pixels[2], kUnknownGray);
  EXPECT_EQ(r.image.pixels[3], kOccupiedGray);
  WritePgm("raw.pgm", 10, 8, {0, 10});
  const LoadedMap r0 = Load(Write("r0.yaml", Yaml("raw.pgm", "mode: raw\n")));
  EXPECT_EQ(r0.image.pixels[0], kFreeGray);  // raw 0 = 0 % occupied
  EXPECT_EQ(r0.image.pixels[1], kFreeGray);  // 10 % <= 25 %
}

TEST_F(RosYamlTest, GridRowsFlipOnlyOnce) {
  // The image's top row is the grid's last row; LoadMapFile gives the image as stored.
  std::vector<uint8_t> pixels(10 * 8, 254);
  for (int x = 0; x < 10; ++x) pixels[x] = 0;  // top row occupied
  std::string bytes = "P5\n10 8\n255\n" + std::string(pixels.begin(), pixels.end());
  Write("top.pgm", bytes);
  const LoadedMap m = Load(Write("top.yaml", Yaml("top.pgm", "")));
  for (int x = 0; x < 10; ++x) {
    EXPECT_EQ(m.image.at(x, 0), kOccupiedGray);
    EXPECT_EQ(m.image.at(x, 7), kFreeGray);
  }
}

TEST_F(RosYamlTest, MissingImageNamesTheYamlAndTheImage) {
  const std::string yaml = Write("m.yaml", Yaml("nowhere.pgm", ""));
  const std::string message = InputError(yaml);
  EXPECT_NE(message.find("nowhere.pgm"), std::string::npos) << message;
  EXPECT_NE(message.find("no such file"), std::string::npos) << message;
}

TEST_F(RosYamlTest, WrongTypesAndMissingFieldsNameTheLine) {
  WritePgm("map.pgm", 10, 10, {254});
  const std::string bad_resolution =
      Write("a.yaml", "image: map.pgm\norigin: [0, 0, 0]\nresolution: fine\n");
  std::string message = InputError(bad_resolution);
  EXPECT_NE(message.find(bad_resolution + ":3:"), std::string::npos) << message;
  EXPECT_NE(message.find("resolution"), std::string::npos) << message;

  const std::string bad_origin =
      Write("b.yaml", "image: map.pgm\nresolution: 0.05\norigin: [0, 0]\n");
  message = InputError(bad_origin);
  EXPECT_NE(message.find(":3:"), std::string::npos) << message;
  EXPECT_NE(message.find("[x, y, yaw]"), std::string::npos) << message;

  message = InputError(Write("c.yaml", "image: map.pgm\nresolution: 0.05\n"));
  EXPECT_NE(message.find("without 'origin'"), std::string::npos) << message;

  message = InputError(Write("d.yaml", Yaml("map.pgm", "mode: fancy\n")));
  EXPECT_NE(message.find(":4:"), std::string::npos) << message;
  EXPECT_NE(message.find("trinary, scale or raw"), std::string::npos) << message;

  message = InputError(Write("e.yaml", Yaml("map.pgm", "negate: maybe\n")));
  EXPECT_NE(message.find("negate"), std::string::npos) << message;

  message = InputError(Write("f.yaml", "image: [unclosed\n"));
  EXPECT_NE(message.find("not valid YAML"), std::string::npos) << message;

  message = InputError(Write("g.yaml", Yaml("map.pgm", "occupied_thresh: 1.5\n")));
  EXPECT_NE(message.find("occupied_thresh"), std::string::npos) << message;

  message = InputError(Write("h.yaml", "image: map.pgm\nresolution: -1\norigin: [0, 0, 0]\n"));
  EXPECT_NE(message.find("> 0"), std::string::npos) << message;
}

TEST_F(RosYamlTest, ImageLimitsApplyThroughTheYaml) {
  Write("huge.pgm", "P5 70000 70000 255\n");
  const std::string message = InputError(Write("huge.yaml", Yaml("huge.pgm", "")));
  EXPECT_NE(message.find("max_pixels"), std::string::npos) << message;
}

}  // namespace
}  // namespace mapalign
