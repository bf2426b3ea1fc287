// Internal to the hypothesizer: transforms from the maps' walls as a whole (not from region
// pairs): their profiles (wall_profiles.cpp) and their correlation (wall_correlation.cpp).
#pragma once

#include <vector>

#include "mapalign/core.h"

namespace mapalign::internal {

// The first two distinct orientations of `deg` (3 degrees apart at least, modulo 180).
std::vector<double> DistinctOrientations(const std::vector<double>& deg);

// Relative rotations (degrees) that map every source orientation onto a destination one.
std::vector<double> Rotations(const std::vector<double>& src_deg,
                              const std::vector<double>& dst_deg);

// Similarities with scale in [min_scale, max_scale] that land the source's wall lines on the
// destination's, at most `count`, best first (HypothesizerOptions.wall_profile_hypotheses).
// Rotations are those that map the source's dominant orientations onto the destination's; for
// each, both maps' wall points are projected on the destination's two wall normals, and a
// scale and an offset per normal are voted for by pairs of profile peaks (wall lines), then
// rated by the peaks' agreement both ways. None when either map has no two distinct
// orientations, too few walls, or walls spread over more than 32768 px.
std::vector<Transform> WallProfileTransforms(const Arrangement& src, const Arrangement& dst,
                                             double min_scale, double max_scale, uint32_t count);

// Similarities with scale in [min_scale, max_scale] that put the source's walls on the
// destination's in two dimensions, at most `count`, best first
// (HypothesizerOptions.wall_correlation_hypotheses). For each rotation of Rotations and each
// scale of a ladder of 5 % steps, both maps' points are binned into cells of `cell_px`
// destination pixels, and the translation that lands the most source wall cells on (or next to)
// destination wall cells, less the source's open space landing there, is found by correlation
// (FFT). None when either map has no walls or no orientation.
std::vector<Transform> WallCorrelationTransforms(const Arrangement& src, const Arrangement& dst,
                                                 double min_scale, double max_scale, double cell_px,
                                                 uint32_t count);

}  // namespace mapalign::internal
