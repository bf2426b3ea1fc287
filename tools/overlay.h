// PNGs to judge results by eye: an alignment's overlay and an arrangement's faces.
#pragma once

#include <string>

#include "mapalign/core.h"

namespace mapalign::cli {

// The destination map in light gray with its walls dark, the source warped by the result
// drawn over it (its walls magenta, its free space tinted), and a legend on top naming the
// colors, the score, scale and rotation (or "no alignment" and the reason).
void WriteOverlayPng(const MapImage& src, const MapImage& dst, const AlignmentResult& result,
                     const std::string& path);

// The faces of an arrangement filled in distinct colors over the map, each labelled at its
// center with its index in the JSON of `mapalign interpret` (faces[i]), the detected lines thin
// and the kept walls thick, under a legend.
void WriteArrangementPng(const MapImage& map, const Arrangement& arrangement,
                         const std::string& path);

}  // namespace mapalign::cli
