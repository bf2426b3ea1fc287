// ROS map files out, as nav2's map_saver writes them in trinary mode, so that map_server (and
// LoadMapFile) read back the same grid.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "mapalign/formats.h"

namespace mapalign {
namespace {

// map_saver's trinary gray levels.
constexpr uint8_t kSavedFree = 254;
constexpr uint8_t kSavedOccupied = 0;
constexpr uint8_t kSavedUnknown = 205;

[[noreturn]] void CannotWrite(const std::string& path, const std::string& problem) {
  throw Error(Error::Kind::kInput, path + ": cannot write: " + problem);
}

std::string Number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

// A YAML scalar for the image name: plain when it cannot be misread, else single-quoted.
std::string YamlScalar(const std::string& text) {
  bool plain = !text.empty();
  for (char c : text) {
    const bool safe = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '-' || c == '.';
    plain = plain && safe;
  }
  if (plain && text[0] != '-' && text[0] != '.') return text;
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) CannotWrite(path, "cannot open it");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) CannotWrite(path, "write failed");
}

}  // namespace

void WriteRosMap(const std::string& yaml_path, const MapImage& image, const MapFrame& frame) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != size_t(image.width) * size_t(image.height)) {
    CannotWrite(yaml_path, "the map is empty or inconsistent");
  }
  if (!std::isfinite(frame.resolution) || !(frame.resolution > 0) ||
      !std::isfinite(frame.origin_x) || !std::isfinite(frame.origin_y) ||
      !std::isfinite(frame.origin_yaw)) {
    CannotWrite(yaml_path, "the map frame needs a positive resolution and a finite origin");
  }
  const std::filesystem::path yaml(yaml_path);
  const std::string pgm_name = yaml.stem().string() + ".pgm";
  const std::string pgm_path = (yaml.parent_path() / pgm_name).string();
  if (pgm_path == yaml_path) CannotWrite(yaml_path, "the YAML would overwrite its own image");

  // The grid as map_server reads the gray levels (ImageToGrid), written back as map_saver
  // writes a grid: occupied at >= 65, free at <= 25, else unknown; rows flipped twice.
  const OccupancyGrid grid = ImageToGrid(image, frame);
  std::string pgm =
      "P5\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  const size_t header = pgm.size();
  pgm.resize(header + image.pixels.size());
  for (int y = 0; y < image.height; ++y) {
    const int8_t* cells = grid.cells.data() + size_t(image.height - 1 - y) * image.width;
    char* out = pgm.data() + header + size_t(y) * image.width;
    for (int x = 0; x < image.width; ++x) {
      const int v = cells[x];
      out[x] = static_cast<char>(v < 0     ? kSavedUnknown
                                 : v >= 65 ? kSavedOccupied
                                 : v <= 25 ? kSavedFree
                                           : kSavedUnknown);
    }
  }
  WriteFile(pgm_path, pgm);
  WriteFile(yaml_path, "image: " + YamlScalar(pgm_name) + "\nmode: trinary\nresolution: " +
                           Number(frame.resolution) + "\norigin: [" + Number(frame.origin_x) +
                           ", " + Number(frame.origin_y) + ", " + Number(frame.origin_yaw) +
                           "]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n");
}

}  // namespace mapalign
