#include "refinement.h"

namespace mapalign::internal {

Candidate ChooseAmongCandidates(const Arrangement&, const Arrangement&, const ScoringContext&,
                                const std::vector<Candidate>& ranked, const proto::RefinementOptions&) {
  return ranked.front();
}

}  // namespace mapalign::internal
