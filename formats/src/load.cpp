// LoadMapFile: tells the formats apart by content and checks limits before decoding.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>

#include "formats_internal.h"

namespace mapalign {
namespace internal {

void FailInput(const std::string& path, const std::string& problem) {
  throw Error(Error::Kind::kInput, path + ": " + problem);
}

std::vector<uint8_t> ReadFileBytes(const std::string& path, uint64_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) FailInput(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) FailInput(path, "is a directory, not a map");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > max_bytes) {
    FailInput(path, "file of " + std::to_string(size) + " bytes, more than the limit of " +
                        std::to_string(max_bytes) + " (formats.max_file_bytes)");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) FailInput(path, "cannot open file");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(file)),
                             std::istreambuf_iterator<char>());
  if (bytes.empty()) FailInput(path, "empty file (0 bytes)");
  if (bytes.size() > max_bytes) FailInput(path, "file larger than formats.max_file_bytes");
  return bytes;
}

ImageSamples DecodeImageWithinLimits(const std::string& path, const std::vector<uint8_t>& bytes,
                                     const proto::AlignOptions& options) {
  uint64_t w = 0, h = 0;
  ReadImageHeader(path, bytes, &w, &h);
  const uint64_t max_pixels = options.interpreter().max_pixels();
  const uint64_t min_side = options.formats().min_side_px();
  if (w > (uint64_t{1} << 31) || h > (uint64_t{1} << 31) || w * h > max_pixels) {
    FailInput(path, "image header declares " + std::to_string(w) + "x" + std::to_string(h) +
                        " pixels, more than the limit of " + std::to_string(max_pixels) +
                        " (interpreter.max_pixels)");
  }
  if (w < min_side || h < min_side) {
    FailInput(path, "image header declares " + std::to_string(w) + "x" + std::to_string(h) +
                        " pixels, less than " + std::to_string(min_side) +
                        " on a side (formats.min_side_px)");
  }
  ImageSamples image = DecodeImageSamples(path, bytes);
  if (static_cast<uint64_t>(image.width) != w || static_cast<uint64_t>(image.height) != h) {
    FailInput(path, "decoded size differs from the header");
  }
  return image;
}

}  // namespace internal

namespace {

bool StartsLikeXml(const std::vector<uint8_t>& bytes) {
  size_t i = 0;
  if (bytes.size() >= 3 && bytes[0] == 0xEF && bytes[1] == 0xBB && bytes[2] == 0xBF) i = 3;
  while (i < bytes.size() && std::isspace(bytes[i])) ++i;
  return i < bytes.size() && bytes[i] == '<';
}

bool EndsWith(std::string text, const std::string& suffix) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// map_saver's trinary images hold exactly three values: 0 occupied, 254 free, 205 unknown. Read
// without their YAML, 205 would count as free (it is above interpreter.occupied_below); an
// image of only those values, 205 among them, is such a map, and its unknown is made 127.
void ReadSavedTrinary(MapImage* image) {
  bool saved_unknown = false;
  for (uint8_t v : image->pixels) {
    if (v != 0 && v != 205 && v != 254) return;
    saved_unknown |= v == 205;
  }
  if (!saved_unknown) return;
  for (uint8_t& v : image->pixels) v = v == 205 ? 127 : v;
}

}  // namespace

LoadedMap LoadMapFile(const std::string& path, const proto::AlignOptions& options) {
  const std::vector<uint8_t> bytes =
      internal::ReadFileBytes(path, options.formats().max_file_bytes());
  if (LooksLikeImage(bytes)) {
    LoadedMap map;
    map.path = path;
    map.format = bytes[0] == 'P' ? "pnm" : bytes[0] == 0xFF ? "jpeg" : "png";
    map.image = ToGray(internal::DecodeImageWithinLimits(path, bytes, options));
    ReadSavedTrinary(&map.image);
    return map;
  }
  const std::string text(bytes.begin(), bytes.end());
  if (StartsLikeXml(bytes)) {
    return LoadSvg(path, text, options.formats(), options.interpreter().max_pixels());
  }
  if (EndsWith(path, ".yaml") || EndsWith(path, ".yml")) return LoadRosMapYaml(path, text, options);
  internal::FailInput(path,
                      "unknown map format: not a PNG, PGM or JPEG image, an SVG drawing or a ROS "
                      "map YAML (.yaml/.yml)");
}

}  // namespace mapalign
