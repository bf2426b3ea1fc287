// Hypothesis generation: two arrangements -> candidate transforms source -> destination.
#pragma once

#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign {

struct HypothesisSet {
  uint64_t generated = 0;              // before rejection
  std::vector<Hypothesis> hypotheses;  // kept, ascending id
};

// Every pair (source face, destination face) x 4 cyclic shifts of the OMBB corners, fitted by
// least squares, then rejected as method-notes.md section 2 says; with `cut_faces`, when the
// source face has one open side (Face::open_sides) and the destination face none, also per
// shift the similarity of the side opposite it onto the destination box's side (mapalign.proto,
// HypothesizerOptions). Ids follow the
// generation order: (src face * destination faces + dst face) * kSlotsPerFacePair + slot,
// slot = shift for box fits, 4 + shift for cut-face fits and, with side_fit_max_pairs, 8 +
// 4 x source side + destination side for side fits, so they are stable and unique.
inline constexpr uint32_t kSlotsPerFacePair = 24;
HypothesisSet Hypothesize(const Arrangement& src, const Arrangement& dst,
                          const proto::HypothesizerOptions& options);

// Least-squares affine fit of 3+ correspondences (exposed for tests); FitSimilarity is in core.
bool FitAffine(const std::vector<Point>& from, const std::vector<Point>& to, Transform* out);

}  // namespace mapalign
