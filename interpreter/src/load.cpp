// LoadMap: header checks before decoding, then decoding to 8-bit gray (core image_io).
#include <filesystem>
#include <fstream>

#include "mapalign/image_io.h"
#include "mapalign/interpreter.h"

namespace mapalign {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& problem) {
  throw Error(Error::Kind::kInput, path + ": " + problem);
}

}  // namespace

MapImage LoadMap(const std::string& path, uint64_t max_pixels) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) Fail(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) Fail(path, "is a directory, not an image");
  std::ifstream file(path, std::ios::binary);
  if (!file) Fail(path, "cannot open file");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(file)),
                             std::istreambuf_iterator<char>());
  if (bytes.empty()) Fail(path, "empty file (0 bytes)");

  uint64_t w = 0, h = 0;
  ReadImageHeader(path, bytes, &w, &h);
  if (w == 0 || h == 0) Fail(path, "image header declares a zero width or height");
  if (w > (uint64_t{1} << 31) || h > (uint64_t{1} << 31) || w * h > max_pixels) {
    Fail(path, "image header declares " + std::to_string(w) + "x" + std::to_string(h) +
                   " pixels, more than the limit of " + std::to_string(max_pixels) +
                   " (interpreter.max_pixels)");
  }

  MapImage map = DecodeImage(path, bytes);
  if (static_cast<uint64_t>(map.width) != w || static_cast<uint64_t>(map.height) != h) {
    Fail(path, "decoded size differs from the header");
  }
  return map;
}

}  // namespace mapalign
