// Internal to the hypothesizer: transforms from the maps' wall profiles (not from region pairs).
#pragma once

#include <vector>

#include "mapalign/core.h"

namespace mapalign::internal {

// Similarities with scale in [min_scale, max_scale] that land the source's wall lines on the
// destination's, at most `count`, best first (HypothesizerOptions.wall_profile_hypotheses).
// Rotations are those that map the source's dominant orientations onto the destination's; for
// each, both maps' wall points are projected on the destination's two wall normals, and a
// scale and an offset per normal are voted for by pairs of profile peaks (wall lines), then
// rated by the peaks' agreement both ways. None when either map has no two distinct
// orientations, too few walls, or walls spread over more than 32768 px.
std::vector<Transform> WallProfileTransforms(const Arrangement& src, const Arrangement& dst,
                                             double min_scale, double max_scale, uint32_t count);

}  // namespace mapalign::internal
