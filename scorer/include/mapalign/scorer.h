// Scoring: the arrangement match score of the paper (section "Alignment match score").
#pragma once

#include <vector>

#include "mapalign/core.h"
#include "mapalign/options.h"

namespace mapalign {

// Per-arrangement data computed once (bounding boxes, areas) so that scoring many hypotheses
// against the same pair of arrangements repeats no work. Threads share it: scoring only reads.
class ScoringContext {
 public:
  ScoringContext(const Arrangement& src, const Arrangement& dst);
  ~ScoringContext();
  ScoringContext(const ScoringContext&) = delete;
  ScoringContext& operator=(const ScoringContext&) = delete;

  // Association by mutual center containment and smallest area difference, IoU shaped by
  // (e^x - 1)/(e - 1), weighted by the smaller area weight. Identity on identical
  // arrangements gives 1.
  double MatchScore(const Transform& transform) const;

 private:
  friend std::vector<mapalign::MatchScore> ScoreAll(const ScoringContext&,
                                                    const std::vector<Hypothesis>&, unsigned);
  struct Impl;
  Impl* impl_;
};

// Scores every hypothesis with `threads` threads (0 = all cores). The result is in the
// order of `hypotheses` and does not depend on the thread count.
std::vector<MatchScore> ScoreAll(const ScoringContext& context,
                                 const std::vector<Hypothesis>& hypotheses, unsigned threads);

}  // namespace mapalign
