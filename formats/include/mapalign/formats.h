// Map files and grids in, metric frames out: every input format mapalign reads (PNG/PGM/JPEG
// images, ROS map_server YAML, SVG floor plans) and the in-memory occupancy grid of SLAM,
// converted to the MapImage the stages take, with the metric frame of the map when it has one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign {

// Where a map's raster sits in its metric frame, as ROS states it (map_server YAML, the
// OccupancyGrid's MapMetaData): `resolution` meters per pixel; `origin_*` the pose of the outer
// corner of the lower-left pixel (x, y in meters, yaw in radians counter-clockwise); the
// frame's x runs along the image's columns, its y up the image (against its rows).
struct MapFrame {
  double resolution = 0;
  double origin_x = 0;
  double origin_y = 0;
  double origin_yaw = 0;
  std::string frame_id = "map";
  // false: `resolution` comes from a drawing's units (SVG), right only when the plan is drawn
  // full size, not to a paper scale; metric answers still use it, the scale window does not.
  bool resolution_measured = true;
};

// Image pixel (x = column, y = row from the top, pixel centers at integers: the convention of
// every pixel transform in mapalign) -> meters in the map's frame. Not a similarity: the row
// axis is flipped. `image_height` is the raster's height in pixels.
Transform PixelToMetric(const MapFrame& frame, int image_height);

// A pixel transform (source px -> destination px) in the two maps' frames: source meters ->
// destination meters, and the same as x, y (m), yaw (rad, counter-clockwise) and scale (1 when
// the resolutions are right and the maps are of the same building at the same scale).
struct MetricTransform {
  Transform matrix;
  double x = 0;
  double y = 0;
  double yaw = 0;
  double scale = 1;
};
MetricTransform ToMetric(const Transform& pixel_transform, const MapFrame& src, int src_height,
                         const MapFrame& dst, int dst_height);

// The options of one job between maps with these frames. With
// hypothesizer.scale_about_resolutions and both resolutions measured, the scale window is
// about source / destination resolution, the pixel scale at which the two show the building at
// one size: within hypothesizer.measured_scale_tolerance of it (or, that 0, [min_scale,
// max_scale] times it), and no window is guessed from the maps' rooms
// (hypothesizer.open_space_scale_ratio 0). Otherwise the options are returned as they are.
proto::AlignOptions OptionsForFrames(const proto::AlignOptions& options,
                                     const std::optional<MapFrame>& src,
                                     const std::optional<MapFrame>& dst);

// An occupancy grid as SLAM publishes it (ROS nav_msgs/OccupancyGrid): `cells` row-major,
// width x height, cells[0] the cell at the origin, rows growing along the frame's +y (so an
// image of it shows row 0 at the bottom); -1 unknown, 0..100 occupancy in percent.
struct OccupancyGrid {
  uint32_t width = 0;
  uint32_t height = 0;
  MapFrame frame;
  std::vector<int8_t> cells;
};

// nav2 map_server's default thresholds (fractions of occupancy).
constexpr double kOccupiedThresh = 0.65;
constexpr double kFreeThresh = 0.25;

// The gray values the stages read (MapImage: 255 free, 0 occupied).
constexpr uint8_t kFreeGray = 255;
constexpr uint8_t kOccupiedGray = 0;
constexpr uint8_t kUnknownGray = 127;

// Grid -> image, the one place rows are flipped: the grid's last row becomes the image's first.
// A cell is occupied at p >= occupied_thresh, free at p <= free_thresh (fractions; nav2's
// defaults 0.65 and 0.25), unknown otherwise and at -1. Throws Error(kInput) naming `what` when
// the grid is inconsistent (cells != width x height, a value outside -1..100, bad resolution).
MapImage GridToImage(const OccupancyGrid& grid, const std::string& what,
                     double occupied_thresh = kOccupiedThresh, double free_thresh = kFreeThresh);
// Image -> grid, reading gray v as map_server does (occupancy 1 - v/255; >= 0.65 -> 100,
// <= 0.25 -> 0, else -1): the inverse of GridToImage for its three gray levels.
OccupancyGrid ImageToGrid(const MapImage& image, const MapFrame& frame);

// A map read from a file, whatever its format.
struct LoadedMap {
  std::string path;
  std::string format;             // "png", "pnm", "ros_yaml", "svg"
  MapImage image;                 // for SVG: the rasterized drawing, with image.drawn_walls set
  std::optional<MapFrame> frame;  // known for ROS YAML, and for SVG in absolute units
};

// Reads any supported map file, told apart by its content (PNG and PNM magic, an XML/SVG root,
// else YAML when the name ends in .yaml/.yml). Size limits (options.interpreter().max_pixels,
// options.formats()) are checked before anything of that size is allocated. Throws
// Error(kInput) naming the file (and line, for YAML and SVG) and the problem.
LoadedMap LoadMapFile(const std::string& path, const proto::AlignOptions& options);

// The parts, for callers that hold bytes rather than files (and for tests and fuzzing).
LoadedMap LoadRosMapYaml(const std::string& path, const std::string& text,
                         const proto::AlignOptions& options);
LoadedMap LoadSvg(const std::string& path, const std::string& text,
                  const proto::FormatOptions& options, uint64_t max_pixels);

// Writes a ROS map as nav2's map_saver does in trinary mode: `<stem>.pgm` beside `yaml_path`
// (binary P5: 254 free, 0 occupied, 205 unknown, each pixel read as ImageToGrid reads it) and
// the YAML (image, mode: trinary, resolution, origin: [x, y, yaw], negate: 0, thresholds 0.65
// and 0.25; numbers %.17g), so that LoadMapFile gives back the three gray levels and the
// frame exactly. Throws Error(kInput) naming the path when it cannot write.
void WriteRosMap(const std::string& yaml_path, const MapImage& image, const MapFrame& frame);

}  // namespace mapalign
