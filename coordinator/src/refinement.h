// Internal to the coordinator library: the deviations after selection (failure-analysis.md).
#pragma once

#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"

namespace mapalign::internal {

struct Candidate {
  uint32_t hypothesis_id = 0;
  Transform transform;
  double score = 0;  // match score
};

// Given the best distinct hypotheses, best first, refines each and returns the chosen one
// (transform refined, score re-evaluated with `context`): the one whose refined transform has
// the best product of match score and wall agreement (ties -> the better ranked). Uses up to
// `threads` threads (0 = all cores); the result does not depend on it.
Candidate ChooseAmongCandidates(const Arrangement& src, const Arrangement& dst, const ScoringContext& context,
                                const std::vector<Candidate>& ranked, const proto::RefinementOptions& options,
                                unsigned threads);

}  // namespace mapalign::internal
