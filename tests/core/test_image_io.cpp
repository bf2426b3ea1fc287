#include <gtest/gtest.h>
#include <png.h>

#include <cstring>
#include <fstream>

#include "mapalign/image_io.h"
#include "scratch_dir.h"

namespace mapalign {
namespace {

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

std::vector<uint8_t> ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::string TempPath(const std::string& name) {
  return testing::ScratchDir("image_io") + "/" + name;
}

TEST(ImageIoTest, GrayPngRoundTrips) {
  const std::vector<uint8_t> pixels = {0, 127, 255, 10, 20, 30};
  const std::string path = TempPath("gray.png");
  WritePng(path, 3, 2, 1, pixels.data());
  const std::vector<uint8_t> bytes = ReadFile(path);
  uint64_t w = 0, h = 0;
  ReadImageHeader(path, bytes, &w, &h);
  EXPECT_EQ(w, 3u);
  EXPECT_EQ(h, 2u);
  const MapImage m = DecodeImage(path, bytes);
  EXPECT_EQ(m.pixels, pixels);
}

TEST(ImageIoTest, ColorPngBecomesGrayWithOpenCvWeights) {
  // B, G, R order: pure blue, green, red and white.
  const std::vector<uint8_t> bgr = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
  const std::string path = TempPath("color.png");
  WritePng(path, 4, 1, 3, bgr.data());
  const MapImage m = DecodeImage(path, ReadFile(path));
  // round(255 * 0.114), round(255 * 0.587), round(255 * 0.299), 255
  EXPECT_EQ(m.pixels, (std::vector<uint8_t>{29, 150, 76, 255}));
}

// A PNG of the given libpng simplified format (and colormap, for palettes) in memory.
std::vector<uint8_t> EncodePng(int width, int height, uint32_t format, const void* pixels,
                               const void* colormap = nullptr, int colormap_entries = 0) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = width;
  image.height = height;
  image.format = format;
  image.colormap_entries = colormap_entries;
  png_alloc_size_t size = 0;
  EXPECT_TRUE(png_image_write_to_memory(&image, nullptr, &size, 0, pixels, 0, colormap));
  std::vector<uint8_t> bytes(size);
  EXPECT_TRUE(png_image_write_to_memory(&image, bytes.data(), &size, 0, pixels, 0, colormap));
  bytes.resize(size);
  return bytes;
}

TEST(ImageIoTest, AlphaIsCompositedOntoWhite) {
  // Gray + alpha: opaque black, transparent black (paper), half-transparent black.
  const std::vector<uint8_t> ga = {0, 255, 0, 0, 0, 128};
  EXPECT_EQ(DecodeImage("ga.png", EncodePng(3, 1, PNG_FORMAT_GA, ga.data())).pixels,
            (std::vector<uint8_t>{0, 255, 127}));
  // RGBA: opaque white, transparent red, opaque red.
  const std::vector<uint8_t> rgba = {255, 255, 255, 255, 255, 0, 0, 0, 255, 0, 0, 255};
  EXPECT_EQ(DecodeImage("rgba.png", EncodePng(3, 1, PNG_FORMAT_RGBA, rgba.data())).pixels,
            (std::vector<uint8_t>{255, 255, 76}));
}

TEST(ImageIoTest, SixteenBitSamplesScaleToEightBits) {
  // libpng's linear 16-bit gray: stored as is, no gamma applied on the way back.
  const std::vector<uint16_t> wide = {0, 32896, 65535};
  const MapImage m = DecodeImage("16.png", EncodePng(3, 1, PNG_FORMAT_LINEAR_Y, wide.data()));
  EXPECT_EQ(m.pixels, (std::vector<uint8_t>{0, 128, 255}));
}

TEST(ImageIoTest, PalettePngIsExpanded) {
  // Three palette entries (RGB): black, white, mid gray; one index per pixel.
  const std::vector<uint8_t> palette = {0, 0, 0, 255, 255, 255, 127, 127, 127};
  const std::vector<uint8_t> indices = {1, 0, 2, 1};
  const MapImage m = DecodeImage(
      "palette.png", EncodePng(4, 1, PNG_FORMAT_RGB_COLORMAP, indices.data(), palette.data(), 3));
  EXPECT_EQ(m.pixels, (std::vector<uint8_t>{255, 0, 127, 255}));
  const ImageSamples samples = DecodeImageSamples(
      "palette.png", EncodePng(4, 1, PNG_FORMAT_RGB_COLORMAP, indices.data(), palette.data(), 3));
  EXPECT_EQ(samples.channels, 3);
}

TEST(ImageIoTest, DecodesPgmVariants) {
  const std::string path = "inline.pgm";
  EXPECT_EQ(DecodeImage(path, Bytes("P2\n# c\n2 2\n255\n0 127\n255 3\n")).pixels,
            (std::vector<uint8_t>{0, 127, 255, 3}));
  EXPECT_EQ(DecodeImage(path, Bytes(std::string("P5 2 1 65535\n\xff\xff\x00\x00", 17))).pixels,
            (std::vector<uint8_t>{255, 0}));
  EXPECT_EQ(DecodeImage(path, Bytes("P3 1 1 255\n255 255 255\n")).pixels,
            std::vector<uint8_t>{255});
}

TEST(ImageIoTest, BadBytesAreInputErrorsNamingTheFile) {
  for (const std::string& bad :
       {std::string("P5 4 4 255\n\x01", 12), std::string("P2 1 1 255\n300"), std::string("hello"),
        std::string("\x89PNG\r\n\x1a\nxxxx", 12)}) {
    try {
      DecodeImage("bad.img", Bytes(bad));
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kInput);
      EXPECT_NE(std::string(e.what()).find("bad.img"), std::string::npos) << e.what();
    }
  }
}

TEST(ImageIoTest, UnwritablePathIsAnInputError) {
  const uint8_t pixel = 0;
  EXPECT_THROW(WritePng("/nonexistent-dir/x.png", 1, 1, 1, &pixel), Error);
}

}  // namespace
}  // namespace mapalign
