// OccupancyGrid <-> MapImage: the only place grid rows (y up) become image rows (top first).
#include <cmath>

#include "mapalign/formats.h"

namespace mapalign {

MapImage GridToImage(const OccupancyGrid& grid, const std::string& what, double occupied_thresh,
                     double free_thresh) {
  auto fail = [&](const std::string& problem) {
    throw Error(Error::Kind::kInput, what + ": " + problem);
  };
  if (grid.width == 0 || grid.height == 0) fail("occupancy grid has a zero width or height");
  if (grid.width > (1u << 30) || grid.height > (1u << 30) ||
      uint64_t{grid.width} * grid.height != grid.cells.size()) {
    fail("occupancy grid of " + std::to_string(grid.width) + "x" + std::to_string(grid.height) +
         " cells holds " + std::to_string(grid.cells.size()) + " values");
  }
  if (!std::isfinite(grid.frame.resolution) || !(grid.frame.resolution > 0)) {
    fail("occupancy grid resolution must be a positive number of meters per cell");
  }
  if (!std::isfinite(grid.frame.origin_x) || !std::isfinite(grid.frame.origin_y) ||
      !std::isfinite(grid.frame.origin_yaw)) {
    fail("occupancy grid origin is not finite");
  }
  // Percent thresholds as map_server applies them to probabilities: p >= occupied, p <= free.
  const double occupied_percent = occupied_thresh * 100, free_percent = free_thresh * 100;
  MapImage image;
  image.width = static_cast<int>(grid.width);
  image.height = static_cast<int>(grid.height);
  image.pixels.resize(grid.cells.size());
  for (uint32_t row = 0; row < grid.height; ++row) {
    const int8_t* cells = grid.cells.data() + size_t(row) * grid.width;
    uint8_t* pixels = image.pixels.data() + size_t(grid.height - 1 - row) * grid.width;
    for (uint32_t x = 0; x < grid.width; ++x) {
      const int v = cells[x];
      if (v < -1 || v > 100) {
        fail("cell (" + std::to_string(x) + ", " + std::to_string(row) + ") holds " +
             std::to_string(v) + ", outside -1..100");
      }
      pixels[x] = v < 0                   ? kUnknownGray
                  : v >= occupied_percent ? kOccupiedGray
                  : v <= free_percent     ? kFreeGray
                                          : kUnknownGray;
    }
  }
  return image;
}

OccupancyGrid ImageToGrid(const MapImage& image, const MapFrame& frame) {
  OccupancyGrid grid;
  grid.width = static_cast<uint32_t>(image.width);
  grid.height = static_cast<uint32_t>(image.height);
  grid.frame = frame;
  grid.cells.resize(image.pixels.size());
  for (int y = 0; y < image.height; ++y) {
    const uint8_t* pixels = image.pixels.data() + size_t(y) * image.width;
    int8_t* cells = grid.cells.data() + size_t(image.height - 1 - y) * image.width;
    for (int x = 0; x < image.width; ++x) {
      // map_server's reading of a gray level (occupancy 1 - v / 255) with nav2's thresholds.
      const double occupancy = 1.0 - pixels[x] / 255.0;
      cells[x] = occupancy >= kOccupiedThresh ? 100 : occupancy <= kFreeThresh ? 0 : -1;
    }
  }
  return grid;
}

}  // namespace mapalign
