// A PNG to judge an alignment by eye.
#pragma once

#include <string>

#include "mapalign/core.h"

namespace mapalign::cli {

// The destination map in light gray with its walls dark, the source warped by the result
// drawn over it (its walls magenta, its free space tinted), and a legend bar on top naming the
// colors, the score, scale and rotation (or "no alignment" and the reason).
void WriteOverlayPng(const MapImage& src, const MapImage& dst, const AlignmentResult& result,
                     const std::string& path);

}  // namespace mapalign::cli
