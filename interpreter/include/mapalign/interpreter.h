// Interpretation: an occupancy map -> the pruned arrangement of its wall lines (regions).
#pragma once

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign {

// The whole interpretation of method-notes.md section 1 (map files are read by the formats
// library: mapalign/formats.h). A drawing's `drawn_walls` give the lines directly. Only open faces
// (occupancy below max_face_occupancy) are kept, and area weights are fractions of their total
// area. A map with no detectable walls yields an arrangement with no faces (never an exception).
// With interpreter.upsampling k > 1 the map is read upsampled k times, and the arrangement is
// in those pixels (InMapPixels brings a transform between two such back).
Arrangement Interpret(const MapImage& map, const proto::InterpreterOptions& options);

// The upsampling a pair of maps is read at: interpreter.upsampling when set, else chosen from
// the two maps' details as read (upsampling 1).
uint32_t PairUpsampling(const MapDetail& src, const MapDetail& dst,
                        const proto::InterpreterOptions& options);

// The options a pair read upsampled k times is aligned with: interpreter.upsampling k, and the
// wall agreement radius and the structure's (refinement.agreement_px, structure_px) k times as
// wide, so that walls that agree in the maps' own pixels still do (a bent map's walls fit no
// similarity closely) and the confidence reads the walls as it was fitted to.
proto::AlignOptions UpsampledOptions(const proto::AlignOptions& options, uint32_t k);

// A map's detail as read (Interpret's at upsampling 1, without the rest of the reading), for a
// client that sends the maps to the pipeline without interpreting them.
MapDetail DetailOf(const MapImage& map, const proto::InterpreterOptions& options);

// A transform between two maps read upsampled k times, in the maps' own pixels.
Transform InMapPixels(const Transform& read, uint32_t k);

}  // namespace mapalign
