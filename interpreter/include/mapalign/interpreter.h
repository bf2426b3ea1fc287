// Interpretation: an occupancy map -> the pruned arrangement of its wall lines (regions).
#pragma once

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign {

// The whole interpretation of method-notes.md section 1 (map files are read by the formats
// library: mapalign/formats.h). A drawing's `drawn_walls` give the lines directly. Only open faces
// (occupancy below max_face_occupancy) are kept, and area weights are fractions of their total
// area. A map with no detectable walls yields an arrangement with no faces (never an exception).
Arrangement Interpret(const MapImage& map, const proto::InterpreterOptions& options);

}  // namespace mapalign
