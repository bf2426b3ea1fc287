// ROS map_server YAML: the image becomes exactly the OccupancyGrid map_server would publish
// (nav2's map_io rules: channel average, negate, the three modes, strict thresholds), and that
// grid becomes a MapImage as any grid from SLAM does (GridToImage).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>

#include "formats_internal.h"

namespace mapalign {
namespace {

constexpr uint8_t kSavedUnknown = 205;  // map_saver's trinary unknown

enum class Mode { kTrinary, kScale, kRaw };

struct MapYaml {
  std::string image;
  MapFrame frame;
  bool negate = false;
  double occupied_thresh = kOccupiedThresh;
  double free_thresh = kFreeThresh;
  Mode mode = Mode::kTrinary;
};

std::string At(const std::string& path, const YAML::Mark& mark) {
  return mark.is_null() ? path : path + ":" + std::to_string(mark.line + 1);
}

template <typename T>
T Get(const std::string& path, const YAML::Node& node, const std::string& key, const char* type) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw Error(Error::Kind::kInput,
                At(path, node.Mark()) + ": field '" + key + "' must be " + type);
  }
}

double GetNumber(const std::string& path, const YAML::Node& node, const std::string& key) {
  const double v = Get<double>(path, node, key, "a number");
  if (!std::isfinite(v)) {
    throw Error(Error::Kind::kInput, At(path, node.Mark()) + ": field '" + key + "' is not finite");
  }
  return v;
}

MapYaml ParseMapYaml(const std::string& path, const std::string& text) {
  YAML::Node doc;
  try {
    doc = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(Error::Kind::kInput, At(path, e.mark) + ": not valid YAML: " + e.msg);
  }
  if (!doc.IsMap()) {
    throw Error(Error::Kind::kInput, path +
                                         ": not a ROS map YAML (expected a mapping with image, "
                                         "resolution and origin)");
  }
  auto required = [&](const char* key) {
    const YAML::Node node = doc[key];
    if (!node) throw Error(Error::Kind::kInput, path + ": ROS map YAML without '" + key + "'");
    return node;
  };
  MapYaml y;
  y.image = Get<std::string>(path, required("image"), "image", "a file name");
  if (y.image.empty()) throw Error(Error::Kind::kInput, path + ": field 'image' is empty");
  const YAML::Node resolution = required("resolution");
  y.frame.resolution = GetNumber(path, resolution, "resolution");
  if (!(y.frame.resolution > 0)) {
    throw Error(Error::Kind::kInput, At(path, resolution.Mark()) +
                                         ": field 'resolution' must be > 0 (meters per pixel)");
  }
  const YAML::Node origin = required("origin");
  if (!origin.IsSequence() || origin.size() != 3) {
    throw Error(Error::Kind::kInput,
                At(path, origin.Mark()) + ": field 'origin' must be a list [x, y, yaw]");
  }
  y.frame.origin_x = GetNumber(path, origin[0], "origin");
  y.frame.origin_y = GetNumber(path, origin[1], "origin");
  y.frame.origin_yaw = GetNumber(path, origin[2], "origin");
  if (const YAML::Node negate = doc["negate"]) {
    // map_server reads an int; YAML booleans are accepted too.
    try {
      y.negate = negate.as<int>() != 0;
    } catch (const YAML::Exception&) {
      y.negate = Get<bool>(path, negate, "negate", "0, 1, true or false");
    }
  }
  for (auto [key, value] : {std::pair<const char*, double*>{"occupied_thresh", &y.occupied_thresh},
                            {"free_thresh", &y.free_thresh}}) {
    if (const YAML::Node node = doc[key]) {
      *value = GetNumber(path, node, key);
      if (*value < 0 || *value > 1) {
        throw Error(Error::Kind::kInput,
                    At(path, node.Mark()) + ": field '" + key + "' must be in [0, 1]");
      }
    }
  }
  if (y.free_thresh > y.occupied_thresh) {
    throw Error(Error::Kind::kInput, path + ": free_thresh is above occupied_thresh");
  }
  if (const YAML::Node mode = doc["mode"]) {
    const std::string m = Get<std::string>(path, mode, "mode", "trinary, scale or raw");
    if (m == "trinary") {
      y.mode = Mode::kTrinary;
    } else if (m == "scale") {
      y.mode = Mode::kScale;
    } else if (m == "raw") {
      y.mode = Mode::kRaw;
    } else {
      throw Error(Error::Kind::kInput, At(path, mode.Mark()) + ": field 'mode' is '" + m +
                                           "', expected trinary, scale or raw");
    }
  }
  return y;
}

// nav2 map_io's per-pixel rule. `shade` in [0, 1] is the average of the color channels (and of
// alpha in trinary mode, as map_server does), 1 = white.
int8_t Cell(const MapYaml& y, double shade, bool opaque) {
  const double occ = y.negate ? shade : 1.0 - shade;
  switch (y.mode) {
    case Mode::kTrinary:
      if (y.occupied_thresh < occ) return 100;
      if (occ < y.free_thresh) return 0;
      return -1;
    case Mode::kScale:
      if (!opaque) return -1;
      if (y.occupied_thresh < occ) return 100;
      if (occ < y.free_thresh) return 0;
      return static_cast<int8_t>(
          std::rint((occ - y.free_thresh) / (y.occupied_thresh - y.free_thresh) * 100.0));
    case Mode::kRaw: {
      const double value = std::round(shade * 255);
      return value >= 0 && value <= 100 ? static_cast<int8_t>(value) : int8_t{-1};
    }
  }
  return -1;
}

OccupancyGrid GridOf(const MapYaml& y, const ImageSamples& image) {
  OccupancyGrid grid;
  grid.width = static_cast<uint32_t>(image.width);
  grid.height = static_cast<uint32_t>(image.height);
  grid.frame = y.frame;
  grid.cells.resize(size_t(grid.width) * grid.height);
  const int c = image.channels;
  const bool alpha = c == 2 || c == 4;
  const int colors = alpha ? c - 1 : c;
  const bool average_alpha = alpha && y.mode == Mode::kTrinary;
  for (int row = 0; row < image.height; ++row) {
    const uint8_t* s = image.samples.data() + size_t(row) * image.width * c;
    int8_t* cells = grid.cells.data() + size_t(image.height - 1 - row) * image.width;
    for (int x = 0; x < image.width; ++x, s += c) {
      // A gray image has one sample where map_server sees R = G = B.
      double sum = colors == 1 ? 3.0 * s[0] : double(s[0]) + s[1] + s[2];
      int n = 3;
      if (average_alpha) sum += s[c - 1], ++n;
      const bool opaque = !alpha || s[c - 1] == 255;
      // map_saver writes unknown cells as 205; with nav2's free_thresh of 0.25 the rule above
      // would read them back as free (205 is 0.196 occupied), so that exact mark stays unknown.
      const bool saved_unknown = y.mode == Mode::kTrinary && opaque && !y.negate &&
                                 s[0] == kSavedUnknown &&
                                 (colors == 1 || (s[1] == kSavedUnknown && s[2] == kSavedUnknown));
      cells[x] = saved_unknown ? int8_t{-1} : Cell(y, sum / n / 255.0, opaque);
    }
  }
  return grid;
}

}  // namespace

LoadedMap LoadRosMapYaml(const std::string& path, const std::string& text,
                         const proto::AlignOptions& options) {
  const MapYaml y = ParseMapYaml(path, text);
  std::filesystem::path image_path(y.image);
  if (image_path.is_relative()) image_path = std::filesystem::path(path).parent_path() / image_path;
  const std::string image_file = image_path.lexically_normal().string();
  ImageSamples image;
  try {
    const std::vector<uint8_t> image_bytes =
        internal::ReadFileBytes(image_file, options.formats().max_file_bytes());
    if (!LooksLikeImage(image_bytes))
      internal::FailInput(image_file, "not a PNG, PGM or JPEG image");
    image = internal::DecodeImageWithinLimits(image_file, image_bytes, options);
  } catch (const Error& e) {
    throw Error(Error::Kind::kInput, path + ": image '" + y.image + "': " + e.what());
  }
  LoadedMap map;
  map.path = path;
  map.format = "ros_yaml";
  map.frame = y.frame;
  map.image = GridToImage(GridOf(y, image), path);
  return map;
}

}  // namespace mapalign
