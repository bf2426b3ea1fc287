// Bad input through the real binary: a clear one-line message naming the file, exit code 3
// (or 4 = no alignment, with JSON, for valid images that hold nothing to align), never a crash.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "run_command.h"

namespace mapalign::testing {
namespace {

const std::string kLayout = std::string(MAPALIGN_SOURCE_DIR) + "/samples/office_layout.png";

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string BigEndian32(uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
          static_cast<char>(v)};
}

// A PNG signature and an IHDR chunk declaring width x height, 8-bit gray, and nothing else:
// a decoder that trusted it would allocate width * height bytes.
std::string PngHeader(uint32_t width, uint32_t height) {
  std::string ihdr = "IHDR" + BigEndian32(width) + BigEndian32(height);
  ihdr += std::string("\x08\x00\x00\x00\x00", 5);
  return std::string("\x89PNG\r\n\x1a\n", 8) + BigEndian32(13) + ihdr + BigEndian32(0);
}

std::string WriteImage(const std::string& dir, const std::string& name, const cv::Mat& image) {
  const std::string path = dir + "/" + name;
  cv::imwrite(path, image);
  return path;
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = TempDir("bad_input"); }
  std::string dir_;
};

void ExpectInputError(const std::string& bad, const std::string& problem) {
  for (const auto& args : {std::vector<std::string>{"align", bad, kLayout},
                           std::vector<std::string>{"align", kLayout, bad},
                           std::vector<std::string>{"interpret", bad}}) {
    const CommandResult r = RunMapalign(args);
    EXPECT_EQ(r.exit_code, 3) << args[0] << " " << bad << ": " << r.err;
    EXPECT_NE(r.err.find(bad), std::string::npos) << "message does not name the file: " << r.err;
    EXPECT_NE(r.err.find(problem), std::string::npos)
        << "expected \"" << problem << "\": " << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
  }
}

// Valid images with nothing to align: exit 3 or no_alignment (exit 4) with the JSON printed.
void ExpectNoAlignmentOrInputError(const std::string& bad) {
  for (const auto& args : {std::vector<std::string>{"align", bad, kLayout},
                           std::vector<std::string>{"align", kLayout, bad}}) {
    const CommandResult r = RunMapalign(args);
    ASSERT_TRUE(r.exit_code == 3 || r.exit_code == 4)
        << bad << " exit " << r.exit_code << ": " << r.err;
    if (r.exit_code == 4) {
      EXPECT_NE(r.out.find("\"status\":\"no_alignment\""), std::string::npos) << r.out;
      EXPECT_EQ(r.out.find("\"reason\":\"\""), std::string::npos) << "no reason: " << r.out;
    } else {
      EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
    }
  }
  const CommandResult r = RunMapalign({"interpret", bad});
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3)
      << bad << " exit " << r.exit_code << ": " << r.err;
}

TEST_F(BadInput, MissingFile) { ExpectInputError(dir_ + "/missing.png", "no such file"); }

TEST_F(BadInput, ZeroByteFile) {
  WriteBytes(dir_ + "/empty.png", "");
  ExpectInputError(dir_ + "/empty.png", "empty");
}

TEST_F(BadInput, NotAnImage) {
  WriteBytes(dir_ + "/notes.png", "these are notes, not a map\n");
  ExpectInputError(dir_ + "/notes.png", "not a PNG, PGM or JPEG");
}

TEST_F(BadInput, TruncatedPng) {
  cv::Mat map(200, 200, CV_8UC1, cv::Scalar(255));
  const std::string full = WriteImage(dir_, "full.png", map);
  const std::string bytes = ReadFile(full);
  WriteBytes(dir_ + "/truncated.png", bytes.substr(0, bytes.size() / 2));
  for (const auto& args : {std::vector<std::string>{"align", dir_ + "/truncated.png", kLayout},
                           std::vector<std::string>{"interpret", dir_ + "/truncated.png"}}) {
    const CommandResult r = RunMapalign(args);
    EXPECT_EQ(r.exit_code, 3) << r.err;
    EXPECT_NE(r.err.find("truncated.png"), std::string::npos) << r.err;
  }
}

// libjpeg pads a truncated JPEG with gray and warns: that is an error here, not a map.
TEST_F(BadInput, TruncatedJpeg) {
  cv::Mat map(200, 200, CV_8UC1, cv::Scalar(255));
  cv::rectangle(map, cv::Rect(20, 20, 160, 160), cv::Scalar(0), 4);
  const std::string bytes = ReadFile(WriteImage(dir_, "full.jpg", map));
  WriteBytes(dir_ + "/truncated.jpg", bytes.substr(0, bytes.size() / 2));
  ExpectInputError(dir_ + "/truncated.jpg", "JPEG");
  WriteBytes(dir_ + "/header_only.jpg", bytes.substr(0, 40));
  ExpectInputError(dir_ + "/header_only.jpg", "JPEG");
}

// The frame header (SOF0) of a real JPEG rewritten to declare 60000 x 60000 pixels.
TEST_F(BadInput, JpegHeaderDeclaringTooManyPixelsIsRejectedBeforeDecoding) {
  std::string bytes =
      ReadFile(WriteImage(dir_, "small.jpg", cv::Mat(64, 64, CV_8UC1, cv::Scalar(9))));
  const size_t sof = bytes.find("\xff\xc0");
  ASSERT_NE(sof, std::string::npos);
  for (size_t at : {sof + 5, sof + 7}) bytes.replace(at, 2, "\xea\x60");
  WriteBytes(dir_ + "/huge.jpg", bytes);
  ExpectInputError(dir_ + "/huge.jpg", "max_pixels");
}

TEST_F(BadInput, PngHeaderDeclaringTooManyPixelsIsRejectedBeforeDecoding) {
  // 100000 x 100000 = 1e10 pixels (10 GB if decoded) against the default limit of 5e7.
  WriteBytes(dir_ + "/huge.png", PngHeader(100000, 100000));
  ExpectInputError(dir_ + "/huge.png", "pixels");
}

TEST_F(BadInput, PgmHeaderDeclaringTooManyPixelsIsRejectedBeforeDecoding) {
  WriteBytes(dir_ + "/huge.pgm", "P5\n90000 90000\n255\n");
  ExpectInputError(dir_ + "/huge.pgm", "pixels");
}

TEST_F(BadInput, ConfiguredPixelLimitApplies) {
  WriteBytes(dir_ + "/small_limit.textproto", "interpreter { max_pixels: 1000 }\n");
  const CommandResult r =
      RunMapalign({"align", kLayout, kLayout, "--config", dir_ + "/small_limit.textproto"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find(kLayout), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1000"), std::string::npos) << "limit not named: " << r.err;
}

TEST_F(BadInput, OnePixelImage) {
  ExpectNoAlignmentOrInputError(WriteImage(dir_, "one.png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(0))));
}

TEST_F(BadInput, AllFreeMap) {
  ExpectNoAlignmentOrInputError(
      WriteImage(dir_, "free.png", cv::Mat(300, 400, CV_8UC1, cv::Scalar(255))));
}

TEST_F(BadInput, AllOccupiedMap) {
  ExpectNoAlignmentOrInputError(
      WriteImage(dir_, "occupied.png", cv::Mat(300, 400, CV_8UC1, cv::Scalar(0))));
}

TEST_F(BadInput, AllUnknownMap) {
  ExpectNoAlignmentOrInputError(
      WriteImage(dir_, "unknown.png", cv::Mat(300, 400, CV_8UC1, cv::Scalar(127))));
}

TEST_F(BadInput, MapWithNoStraightWalls) {
  // A free disc in unknown space: an outline but no straight wall to detect.
  cv::Mat map(300, 300, CV_8UC1, cv::Scalar(127));
  cv::circle(map, cv::Point(150, 150), 100, cv::Scalar(255), cv::FILLED);
  ExpectNoAlignmentOrInputError(WriteImage(dir_, "disc.png", map));
}

TEST_F(BadInput, RgbaImageIsConvertedNotRejected) {
  cv::Mat gray = cv::imread(kLayout, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(gray.empty());
  cv::Mat rgba;
  cv::cvtColor(gray, rgba, cv::COLOR_GRAY2BGRA);
  const std::string path = WriteImage(dir_, "layout_rgba.png", rgba);
  const CommandResult r = RunMapalign({"align", path, kLayout, "--threads", "1"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(ConfigErrors, UnknownFieldExitsTwoWithLineAndColumn) {
  const std::string dir = TempDir("config");
  WriteBytes(dir + "/bad.textproto", "scorer {\n  threads: 1\n  bogus_field: 2\n}\n");
  const CommandResult r =
      RunMapalign({"align", kLayout, kLayout, "--config", dir + "/bad.textproto"});
  EXPECT_EQ(r.exit_code, 2);
  // protobuf reports the column of the token after the name; the line must be exact.
  EXPECT_NE(r.err.find(dir + "/bad.textproto:3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bogus_field"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(ConfigErrors, SyntaxErrorExitsTwoWithLineAndColumn) {
  const std::string dir = TempDir("config");
  WriteBytes(dir + "/syntax.textproto", "interpreter {\n  wall_below 100\n");
  const CommandResult r =
      RunMapalign({"interpret", kLayout, "--config", dir + "/syntax.textproto"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(dir + "/syntax.textproto:2:"), std::string::npos) << r.err;
}

TEST(ConfigErrors, BadValueExitsTwoWithLineColumnAndField) {
  const std::string dir = TempDir("config");
  WriteBytes(dir + "/value.textproto", "interpreter { free_erode_kernel: 8 }\n");
  const CommandResult r =
      RunMapalign({"align", kLayout, kLayout, "--config", dir + "/value.textproto"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(dir + "/value.textproto:1:15: interpreter.free_erode_kernel must be odd"),
            std::string::npos)
      << r.err;
}

TEST(ConfigErrors, MissingConfigFileExitsTwo) {
  const CommandResult r =
      RunMapalign({"align", kLayout, kLayout, "--config", "/nonexistent.textproto"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent.textproto"), std::string::npos) << r.err;
}

TEST(Usage, MissingArgumentsAndUnknownFlagsExitTwo) {
  EXPECT_EQ(RunMapalign({}).exit_code, 2);
  EXPECT_EQ(RunMapalign({"align", kLayout}).exit_code, 2);
  EXPECT_EQ(RunMapalign({"align", kLayout, kLayout, "--no-such-flag"}).exit_code, 2);
  EXPECT_EQ(RunMapalign({"align", kLayout, kLayout, "--threads", "-3"}).exit_code, 2);
  EXPECT_EQ(RunMapalign({"frobnicate"}).exit_code, 2);
  EXPECT_EQ(RunMapalign({"--help"}).exit_code, 0);
}

TEST(Usage, HelpShowsTheDefaults) {
  const CommandResult submit = RunMapalign({"submit", "--help"});
  EXPECT_EQ(submit.exit_code, 0);
  EXPECT_NE(submit.out.find("=120"), std::string::npos) << "--timeout's default: " << submit.out;
  const CommandResult topics = RunMapalign({"topics", "--help"});
  EXPECT_NE(topics.out.find("--wait FLOAT:FLOAT in [0.1 - 3600]=2"), std::string::npos)
      << topics.out;
}

TEST(Usage, ErrorsAreOneLineStartingWithMapalignAndNameTheProblem) {
  const CommandResult unknown = RunMapalign({"frobnicate"});
  EXPECT_EQ(unknown.err.rfind("mapalign: unknown command 'frobnicate'", 0), 0u) << unknown.err;
  const CommandResult missing = RunMapalign({"align", kLayout});
  EXPECT_EQ(missing.err.rfind("mapalign: DST is required", 0), 0u) << missing.err;
  EXPECT_EQ(missing.err.find('\n'), missing.err.size() - 1) << missing.err;
  const CommandResult flag = RunMapalign({"align", kLayout, kLayout, "--no-such-flag"});
  EXPECT_EQ(flag.err.rfind("mapalign: ", 0), 0u) << flag.err;
}

TEST(Usage, UnwritableOutputIsAnInputError) {
  const CommandResult r =
      RunMapalign({"align", kLayout, kLayout, "--json", "/nonexistent_dir/result.json"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("/nonexistent_dir/result.json"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace mapalign::testing
