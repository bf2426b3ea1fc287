// Selection and the whole alignment: collects scores, picks the winner, and (as the embedded
// default) runs every stage in one process.
#pragma once

#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"

namespace mapalign {

// Which hypotheses to score, in rounds. Without clustering there is one round with every
// hypothesis. With more than `cluster_threshold` hypotheses, round one scores each DBSCAN
// cluster's medoid (and every noise point), round two every member of the best cluster.
class ScoringPlan {
 public:
  ScoringPlan(const std::vector<Hypothesis>& hypotheses, const proto::SelectionOptions& options);
  bool clustered() const { return clustered_; }
  // Indices into the hypotheses vector, ascending.
  const std::vector<uint32_t>& first_round() const { return first_round_; }
  // Given the scores of round one (matched by hypothesis id, any order), the indices to score
  // next: the members of the cluster whose medoid scored best (ties -> lowest id), without
  // the medoid itself, ascending. Empty when not clustered.
  std::vector<uint32_t> SecondRound(const std::vector<MatchScore>& first_round_scores) const;

 private:
  bool clustered_ = false;
  std::vector<uint32_t> first_round_;
  std::vector<int> cluster_of_;                 // per hypothesis, -1 = noise
  std::vector<std::vector<uint32_t>> members_;  // per cluster, ascending
  std::vector<uint32_t> medoids_;               // per cluster, an index into the hypotheses
  std::vector<uint32_t> ids_;                   // hypothesis id per index
};

// Argmax with the lowest id winning ties, then (if enabled) refinement of the best few
// distinct candidates, done here in threads. `scores` may come in any order and from any
// number of scorers.
AlignmentResult Select(const Arrangement& src, const Arrangement& dst,
                       const std::vector<Hypothesis>& hypotheses,
                       const std::vector<MatchScore>& scores, const proto::AlignOptions& options);

// Selection in two steps, for a pipeline whose scorers also refine: the candidates to refine
// (hypothesis ids with their match scores, best first; empty when refinement is off or
// nothing scored above 0), then the result from their RefinedCandidate (any order). The two
// give exactly what Select gives when every candidate is refined; a missing one is skipped.
// `walls`: RefinementContext(src, dst, options.refinement()), made once for both steps (its
// wall grids screen the candidates and rate the winner's confidence).
std::vector<MatchScore> RefinementCandidates(const Arrangement& src, const Arrangement& dst,
                                             const std::vector<Hypothesis>& hypotheses,
                                             const std::vector<MatchScore>& scores,
                                             const RefinementContext& walls,
                                             const proto::AlignOptions& options);
AlignmentResult SelectRefined(const Arrangement& src, const Arrangement& dst,
                              const std::vector<Hypothesis>& hypotheses,
                              const std::vector<MatchScore>& scores,
                              const std::vector<RefinedCandidate>& refined,
                              const RefinementContext& walls, const proto::AlignOptions& options);

// The calibrated probability that an alignment with these features is right: a logistic model
// whose weights are ConfidenceOptions.weights (bias first), at most 0.5 for a tie (a rival as
// good as the winner that its open space does not rule out). Selection fills in every aligned
// result's `confidence` with it and turns a result below the threshold into no_alignment
// (reason low_confidence), keeping the transform as an estimate.
double Confidence(const ConfidenceFeatures& features, const proto::ConfidenceOptions& options);

// Hypothesize -> plan -> score (threads) -> select, on already interpreted maps (each read
// with MapReadingOptions of these: the transform comes back from the pixels read, InMapPixels).
AlignmentResult AlignArrangements(const Arrangement& src, const Arrangement& dst,
                                  const proto::AlignOptions& options);

// The embedded default: interpret both maps (each first looked at, LookAt; then read at the
// pair's reading, PairOptions), then AlignArrangements. Times every stage.
AlignmentResult Align(const MapImage& src, const MapImage& dst, const proto::AlignOptions& options);

}  // namespace mapalign
