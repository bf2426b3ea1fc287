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

// Refinement (a deviation from the paper, RefinementOptions): a candidate transform is refined
// by a trimmed similarity ICP of source wall points onto destination wall points, then rated by
// its match score and by how well the walls agree both ways. It is scoring work, done where
// scoring is done (a scorer node in the pipeline), one candidate at a time.
struct RefinedCandidate {
  uint32_t hypothesis_id = 0;
  Transform transform;  // refined
  double score = 0;     // match score of the refined transform
  double quality = 0;   // max(score before, after) ^ score_exponent x wall agreement: ranked by
  // Source free points within free_conflict_px of a destination wall point, of those that land
  // inside the destination image (0 without free points): open space seen where the
  // destination has a wall. Selection breaks near-ties in quality by it; confidence reads it.
  double conflict = 0;
};

class RefinementContext {
 public:
  // Keeps references to both arrangements: they must outlive the context.
  RefinementContext(const Arrangement& src, const Arrangement& dst,
                    const proto::RefinementOptions& options);
  ~RefinementContext();
  RefinementContext(const RefinementContext&) = delete;
  RefinementContext& operator=(const RefinementContext&) = delete;

  // Thread-safe (reads only). Without wall points the start is returned, with quality 0.
  RefinedCandidate Refine(const ScoringContext& scoring, uint32_t hypothesis_id,
                          const Transform& start, double start_score) const;

  // How the walls of the two maps meet under `t`, with the radius Refine rates by.
  struct WallFit {
    double forward = 0;  // source wall points near a destination wall, of those inside it
    double reverse = 0;  // destination wall points in explored source rooms near a source wall
    double inside = 0;   // source wall points that land inside the destination image
    // How well the walls agree: forward, times reverse with RefinementOptions.reverse_check.
    double Agreement(bool reverse_check) const {
      return reverse_check ? forward * reverse : forward;
    }
  };
  WallFit MeasureWalls(const Transform& t) const;
  // MeasureWalls on an even sample of each map's wall points (at most 1024 of each): cheap
  // enough to rank hundreds of placements for refinement, not to rate one.
  WallFit ScreenWalls(const Transform& t) const;

  // What selection ranks by: score ^ score_exponent x the walls' agreement. Furniture and crops
  // cut the right placement's rooms up and lower its region score far more than its walls'.
  double Quality(double score, const WallFit& fit) const;

  // The source wall points that lie within the agreement radius of a destination wall under
  // `t`: where the two maps are seen to coincide.
  std::vector<Point> AgreeingWallPoints(const Transform& t) const;

  // `t` made a compromise over the parts of a bent map (RefinementOptions.bend_parts), or `t`
  // itself where that is off, finds no part to fit or would lose wall agreement.
  Transform Compromise(const Transform& t) const;

  // RefinedCandidate::conflict of `t`.
  double OpenSpaceOnWalls(const Transform& t) const;

  // The same the other way: destination free points within free_conflict_px of a source wall
  // point, of those that land in a room the source explored or on its walls. A map of another
  // building can lay its open space clear of the destination's walls and still have the
  // destination's rooms crossed by its own.
  double DestinationOpenSpaceOnWalls(const Transform& t) const;

  // The destination's wall points within final_gate_px of one of its kept walls, of all of
  // them: near 1 for a plan, whose every wall is a line; a sensor map's clutter, specks and
  // ragged walls lie off its lines, and its right placements agree less with any source.
  double DestinationStructure() const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace mapalign
