#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "file_test_helpers.h"
#include "floor_plan.h"
#include "mapalign/formats.h"

namespace mapalign {
namespace {

namespace fs = std::filesystem;

proto::AlignOptions WithMaxPixels(uint64_t max_pixels) {
  proto::AlignOptions options = DefaultOptions();
  options.mutable_interpreter()->set_max_pixels(max_pixels);
  return options;
}

MapImage LoadMap(const std::string& path, uint64_t max_pixels) {
  return LoadMapFile(path, WithMaxPixels(max_pixels)).image;
}

class LoadMapTest : public testing::FileTest {
 protected:
  // The error message of LoadMap, which must be an input error naming the file.
  std::string InputError(const std::string& path, uint64_t max_pixels = 50000000) {
    try {
      LoadMap(path, max_pixels);
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kInput);
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      return e.what();
    }
    ADD_FAILURE() << "no error for " << path;
    return "";
  }
};

TEST_F(LoadMapTest, RoundTripsAGrayPng) {
  const MapImage map = testing::Draw(testing::TwoRoomPlan());
  const std::string path = (dir_ / "plan.png").string();
  testing::WritePng(map, path);
  const MapImage loaded = LoadMap(path, 50000000);
  EXPECT_EQ(loaded.width, map.width);
  EXPECT_EQ(loaded.height, map.height);
  EXPECT_EQ(loaded.pixels, map.pixels);
}

TEST_F(LoadMapTest, ReadsPgm) {
  std::string pixels;
  for (int i = 0; i < 80; ++i) pixels += "\x00\x7f\xff"[i % 3];
  const std::string path = Write("m.pgm", "P5\n# comment\n10 8\n255\n" + pixels);
  const MapImage m = LoadMap(path, 100);
  EXPECT_EQ(m.width, 10);
  EXPECT_EQ(m.height, 8);
  ASSERT_EQ(m.pixels.size(), 80u);
  for (int i = 0; i < 80; ++i) EXPECT_EQ(m.pixels[i], uint8_t(pixels[i]));
}

// A map_saver image read without its YAML: its unknown (205) is unknown, not free.
TEST_F(LoadMapTest, ReadsAMapSaverImageWithoutItsYaml) {
  std::string pixels;
  for (int i = 0; i < 80; ++i) pixels += "\x00\xcd\xfe"[i % 3];
  const MapImage m = LoadMap(Write("saved.pgm", "P5\n10 8\n255\n" + pixels), 100);
  ASSERT_EQ(m.pixels.size(), 80u);
  const uint8_t expected[3] = {0, 127, 254};
  for (int i = 0; i < 80; ++i) EXPECT_EQ(m.pixels[i], expected[i % 3]) << i;
  // Any other value, and 205 is just a light gray of a drawing.
  pixels[0] = '\xff';
  const MapImage drawn = LoadMap(Write("drawn.pgm", "P5\n10 8\n255\n" + pixels), 100);
  EXPECT_EQ(drawn.pixels[1], 205);
}

TEST_F(LoadMapTest, RejectsBadFilesNamingThem) {
  EXPECT_NE(InputError((dir_ / "missing.png").string()).find("no such file"), std::string::npos);
  EXPECT_NE(InputError(Write("empty.png", "")).find("empty"), std::string::npos);
  EXPECT_NE(InputError(Write("text.png", "hello, not an image")).find("unknown map format"),
            std::string::npos);
  InputError(dir_.string());  // a directory
  // A valid PNG signature and IHDR, then garbage.
  std::string png("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\0\x10\0\0\0\x10\x08\0\0\0\0garbage", 37);
  InputError(Write("corrupt.png", png));
}

TEST_F(LoadMapTest, RejectsHugeHeaderBeforeDecoding) {
  // The header declares 100000 x 100000 pixels; the file is a few bytes, so an attempt to
  // decode or allocate would fail differently. The message names the limit.
  // 8 signature + 8 chunk header + 13 IHDR data + 4 CRC (zeros) = 33 bytes.
  std::string png(
      "\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\x01\x86\xa0\0\x01\x86\xa0\x08\0\0\0\0"
      "\0\0\0\0",
      33);
  const std::string message = InputError(Write("huge.png", png));
  EXPECT_NE(message.find("max_pixels"), std::string::npos) << message;
  const std::string pgm = Write("huge.pgm", "P5 70000 70000 255\n");
  EXPECT_NE(InputError(pgm).find("max_pixels"), std::string::npos);
}

TEST_F(LoadMapTest, RejectsTinyMapsNamingTheLimit) {
  const std::string pgm = Write("tiny.pgm", std::string("P5 3 2 255\n") + std::string(6, '\xff'));
  EXPECT_NE(InputError(pgm).find("formats.min_side_px"), std::string::npos);
}

TEST_F(LoadMapTest, RejectsFilesAboveTheByteLimit) {
  proto::AlignOptions options = DefaultOptions();
  options.mutable_formats()->set_max_file_bytes(1024);
  const std::string path = Write("big.pgm", "P5 40 40 255\n" + std::string(1600, '\xff'));
  try {
    LoadMapFile(path, options);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("formats.max_file_bytes"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mapalign
