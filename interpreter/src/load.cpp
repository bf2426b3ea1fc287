// LoadMap: header checks before decoding, then OpenCV decoding and conversion to 8-bit gray.
#include <cctype>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "mapalign/interpreter.h"

namespace mapalign {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& problem) {
  throw Error(Error::Kind::kInput, path + ": " + problem);
}

uint32_t BigEndian32(const std::vector<uint8_t>& b, size_t at) {
  return (uint32_t{b[at]} << 24) | (uint32_t{b[at + 1]} << 16) | (uint32_t{b[at + 2]} << 8) |
         uint32_t{b[at + 3]};
}

// Width and height declared by a PNG IHDR or a PNM (P2/P3/P5/P6) header.
void ReadHeaderSize(const std::string& path, const std::vector<uint8_t>& b, uint64_t* w,
                    uint64_t* h) {
  static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() >= 8 && std::equal(kPng, kPng + 8, b.begin())) {
    if (b.size() < 24 || b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') {
      Fail(path, "truncated or malformed PNG header (no IHDR chunk)");
    }
    *w = BigEndian32(b, 16);
    *h = BigEndian32(b, 20);
    return;
  }
  if (b.size() >= 2 && b[0] == 'P' && (b[1] == '2' || b[1] == '3' || b[1] == '5' || b[1] == '6')) {
    size_t i = 2;
    uint64_t values[2] = {0, 0};
    for (uint64_t& v : values) {
      for (;;) {  // whitespace and comments
        while (i < b.size() && std::isspace(b[i])) ++i;
        if (i < b.size() && b[i] == '#') {
          while (i < b.size() && b[i] != '\n') ++i;
        } else {
          break;
        }
      }
      if (i >= b.size() || !std::isdigit(b[i])) Fail(path, "malformed PGM header (width/height)");
      size_t digits = 0;
      while (i < b.size() && std::isdigit(b[i])) {
        if (++digits > 12) Fail(path, "malformed PGM header (width/height too large)");
        v = v * 10 + (b[i++] - '0');
      }
    }
    *w = values[0];
    *h = values[1];
    return;
  }
  Fail(path, "not a PNG or PGM image");
}

}  // namespace

MapImage LoadMap(const std::string& path, uint64_t max_pixels) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) Fail(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) Fail(path, "is a directory, not an image");
  std::ifstream file(path, std::ios::binary);
  if (!file) Fail(path, "cannot open file");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (bytes.empty()) Fail(path, "empty file (0 bytes)");

  uint64_t w = 0, h = 0;
  ReadHeaderSize(path, bytes, &w, &h);
  if (w == 0 || h == 0) Fail(path, "image header declares a zero width or height");
  if (w > (uint64_t{1} << 31) || h > (uint64_t{1} << 31) || w * h > max_pixels) {
    Fail(path, "image header declares " + std::to_string(w) + "x" + std::to_string(h) +
                   " pixels, more than the limit of " + std::to_string(max_pixels) +
                   " (interpreter.max_pixels)");
  }

  cv::Mat img;
  try {
    img = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    Fail(path, std::string("cannot decode image: ") + e.what());
  }
  if (img.empty()) Fail(path, "cannot decode image (corrupt or unsupported)");
  if (static_cast<uint64_t>(img.cols) != w || static_cast<uint64_t>(img.rows) != h) {
    Fail(path, "decoded size differs from the header");
  }
  if (img.depth() == CV_16U) {
    img.convertTo(img, CV_8U, 1.0 / 257.0);
  } else if (img.depth() != CV_8U) {
    Fail(path, "unsupported pixel depth (expected 8 or 16 bits)");
  }
  cv::Mat gray;
  switch (img.channels()) {
    case 1: gray = img; break;
    case 3: cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY); break;
    case 4: cv::cvtColor(img, gray, cv::COLOR_BGRA2GRAY); break;
    default: Fail(path, "unsupported number of channels " + std::to_string(img.channels()));
  }
  if (!gray.isContinuous()) gray = gray.clone();
  MapImage map;
  map.width = gray.cols;
  map.height = gray.rows;
  map.pixels.assign(gray.datastart, gray.dataend);
  return map;
}

}  // namespace mapalign
