// Interpretation: an occupancy map -> the pruned arrangement of its wall lines (regions).
#pragma once

#include <string>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign {

// Reads an 8-bit gray PNG/PGM (RGB/RGBA converted to gray). Throws Error(kInput) naming the
// file and the problem: missing, empty, not an image, or a header declaring more than
// `max_pixels` (checked before decoding, so nothing of that size is allocated).
MapImage LoadMap(const std::string& path, uint64_t max_pixels);

// The whole interpretation of method-notes.md section 1. Only open faces (occupancy below
// max_face_occupancy) are kept, and area weights are fractions of their total area. A map with
// no detectable walls yields an arrangement with no faces (never an exception).
Arrangement Interpret(const MapImage& map, const proto::InterpreterOptions& options);

// A picture for tuning: faces filled with distinct colors, pruned walls drawn, over the map.
void WriteArrangementPng(const MapImage& map, const Arrangement& arrangement, const std::string& path);

}  // namespace mapalign
