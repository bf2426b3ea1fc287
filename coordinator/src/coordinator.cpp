#include "mapalign/coordinator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <thread>
#include <utility>

#include "mapalign/hypothesizer.h"
#include "mapalign/interpreter.h"
#include "mapalign/scorer.h"

namespace mapalign {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// (tx, ty, rotation, scale) of every hypothesis, each standardized by its mean and standard
// deviation (a constant feature is only centered).
std::vector<std::array<double, 4>> StandardizedFeatures(const std::vector<Hypothesis>& hypotheses) {
  const size_t n = hypotheses.size();
  std::vector<std::array<double, 4>> f(n);
  for (size_t i = 0; i < n; ++i) {
    const Similarity s = ToSimilarity(hypotheses[i].transform);
    f[i] = {s.tx, s.ty, s.rotation_deg * M_PI / 180.0, s.scale};
  }
  for (int k = 0; k < 4; ++k) {
    double mean = 0;
    for (size_t i = 0; i < n; ++i) mean += f[i][k];
    mean /= static_cast<double>(n);
    double var = 0;
    for (size_t i = 0; i < n; ++i) var += (f[i][k] - mean) * (f[i][k] - mean);
    const double sd = std::sqrt(var / static_cast<double>(n));
    const double div = (sd > 0 && std::isfinite(sd)) ? sd : 1.0;
    for (size_t i = 0; i < n; ++i) f[i][k] = (f[i][k] - mean) / div;
  }
  return f;
}

double Distance(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  double d = 0;
  for (int k = 0; k < 4; ++k) d += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(d);
}

// For each point, the others within eps, ascending. Points are binned in cells a little wider
// than eps, so that a point's neighbours lie in the 3^4 cells around its own: the pairs tested
// are those of nearby points, not all n^2 (150 000 hypotheses of a large plan took 30 s).
std::vector<std::vector<uint32_t>> NeighborsWithin(const std::vector<std::array<double, 4>>& f,
                                                   double eps) {
  const size_t n = f.size();
  const double cell = eps * (1 + 1e-9);
  using Key = std::array<int64_t, 4>;
  auto key_of = [&](const std::array<double, 4>& p) {
    Key k;
    for (int d = 0; d < 4; ++d) {
      k[d] = static_cast<int64_t>(std::floor(std::clamp(p[d] / cell, -1e15, 1e15)));
    }
    return k;
  };
  std::map<Key, std::vector<uint32_t>> cells;
  for (size_t i = 0; i < n; ++i) cells[key_of(f[i])].push_back(static_cast<uint32_t>(i));
  std::vector<std::vector<uint32_t>> neighbors(n);
  for (const auto& [key, members] : cells) {
    for (int o = 0; o < 81; ++o) {
      Key k = key;
      for (int d = 0, code = o; d < 4; ++d, code /= 3) k[d] += code % 3 - 1;
      const auto it = cells.find(k);
      if (it == cells.end()) continue;
      for (uint32_t i : members) {
        for (uint32_t j : it->second) {
          if (j > i && Distance(f[i], f[j]) <= eps) {
            neighbors[i].push_back(j);
            neighbors[j].push_back(i);
          }
        }
      }
    }
  }
  for (auto& list : neighbors) std::sort(list.begin(), list.end());
  return neighbors;
}

// The four corners of the bounding box of the source faces (of the source image when there
// are no faces): where two transforms are compared.
std::array<Point, 4> ProbePoints(const Arrangement& src) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const Face& f : src.faces) {
    for (const Point& p : f.polygon) {
      x0 = std::min(x0, p.x);
      y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x);
      y1 = std::max(y1, p.y);
    }
  }
  if (!(x1 >= x0 && y1 >= y0)) {
    x0 = 0;
    y0 = 0;
    x1 = src.image_width;
    y1 = src.image_height;
  }
  return {Point{x0, y0}, Point{x1, y0}, Point{x1, y1}, Point{x0, y1}};
}

// Two transforms are the same candidate when they rotate alike (within distinct_deg) and move
// the corners of the source's extent alike (RMS displacement within distinct_px).
bool SameCandidate(const Transform& a, const Transform& b, const std::array<Point, 4>& probes,
                   const proto::RefinementOptions& options) {
  if (AngleDistanceDeg(ToSimilarity(a).rotation_deg, ToSimilarity(b).rotation_deg) >
      options.distinct_deg()) {
    return false;
  }
  double sum = 0;
  for (const Point& p : probes) {
    const Point pa = a.Apply(p), pb = b.Apply(p);
    sum += (pa.x - pb.x) * (pa.x - pb.x) + (pa.y - pb.y) * (pa.y - pb.y);
  }
  return std::sqrt(sum / probes.size()) <= options.distinct_px();
}

// The argmax part of selection: the result before refinement, and the scored hypotheses
// ranked by score (descending; ties -> lowest id; NaN last).
struct Ranking {
  AlignmentResult result;
  std::vector<std::pair<uint32_t, double>> ranked;
  std::map<uint32_t, const Hypothesis*> by_id;
};

Ranking Rank(const Arrangement& src, const Arrangement& dst,
             const std::vector<Hypothesis>& hypotheses, const std::vector<MatchScore>& scores) {
  Ranking r;
  AlignmentResult& result = r.result;
  result.hypotheses_kept = hypotheses.size();
  result.src_faces = static_cast<uint32_t>(src.faces.size());
  result.dst_faces = static_cast<uint32_t>(dst.faces.size());
  for (const Hypothesis& h : hypotheses) r.by_id.emplace(h.id, &h);

  // One score per hypothesis id (a repeated id keeps its first score; scorers agree anyway).
  std::map<uint32_t, double> score_of;
  for (const MatchScore& s : scores) {
    if (r.by_id.count(s.hypothesis_id)) score_of.emplace(s.hypothesis_id, s.score);
  }
  result.hypotheses_scored = score_of.size();
  if (hypotheses.empty()) {
    result.reason = "no hypothesis survived generation (src faces " +
                    std::to_string(src.faces.size()) + ", dst faces " +
                    std::to_string(dst.faces.size()) + ")";
    return r;
  }
  if (score_of.empty()) {
    result.reason = "no hypothesis was scored";
    return r;
  }
  r.ranked.assign(score_of.begin(), score_of.end());
  for (auto& entry : r.ranked) {
    if (!std::isfinite(entry.second)) entry.second = -std::numeric_limits<double>::infinity();
  }
  std::stable_sort(r.ranked.begin(), r.ranked.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  const auto& best = r.ranked.front();
  if (!(best.second > 0)) {
    result.reason = "best match score is " + std::to_string(std::max(best.second, 0.0)) + " over " +
                    std::to_string(r.ranked.size()) + " scored hypotheses";
    return r;
  }
  result.aligned = true;
  result.hypothesis_id = best.first;
  result.transform = r.by_id.at(best.first)->transform;
  result.score = best.second;
  return r;
}

// The best `candidates` distinct hypotheses with a positive score, best first; then those of
// the best `wall_pool` distinct ones whose walls agree better than any of these, up to
// `wall_candidates` more, best agreement first (ties -> the better ranked); then as many as
// `profile_candidates` of the wall-profile hypotheses (no face pair) alike. Agreement here is
// that of all the source's walls, those landing off the destination counting as disagreeing:
// of hundreds of placements, those that lay most of the source off the plan would otherwise
// agree best on the few walls left on it.
std::vector<MatchScore> DistinctCandidates(const Arrangement& src, const Ranking& r,
                                           const proto::RefinementOptions& re,
                                           const RefinementContext& walls) {
  std::vector<MatchScore> out;
  if (!re.enabled() || !r.result.aligned) return out;
  const std::array<Point, 4> probes = ProbePoints(src);
  const size_t pool_size = re.wall_candidates() > 0
                               ? std::max<size_t>(re.candidates(), re.wall_pool())
                               : re.candidates();
  auto distinct_from = [&](const std::vector<MatchScore>& chosen, uint32_t id) {
    const Transform& t = r.by_id.at(id)->transform;
    for (const MatchScore& c : chosen) {
      if (SameCandidate(r.by_id.at(c.hypothesis_id)->transform, t, probes, re)) return false;
    }
    return true;
  };
  std::vector<MatchScore> pool;
  for (const auto& [id, score] : r.ranked) {
    if (pool.size() >= pool_size || !(score > 0)) break;
    if (distinct_from(pool, id)) pool.push_back({id, score});
  }
  const size_t by_score = std::min<size_t>(re.candidates(), pool.size());
  out.assign(pool.begin(), pool.begin() + by_score);
  const std::vector<MatchScore> by_walls(pool.begin() + by_score, pool.end());
  std::vector<MatchScore> profiles;  // wall-profile hypotheses (no face pair), by score
  for (const auto& [id, score] : r.ranked) {
    if (re.profile_candidates() == 0 || !(score > 0)) break;
    if (r.by_id.at(id)->src_face < 0) profiles.push_back({id, score});
  }
  // Nothing to screen: the wall agreement of the candidates by score is not needed.
  if (by_walls.empty() && profiles.empty()) return out;
  auto agreement = [&](const MatchScore& c) {
    const RefinementContext::WallFit fit =
        walls.ScreenWalls(r.by_id.at(c.hypothesis_id)->transform);
    return fit.Agreement(re.reverse_check()) * fit.inside;
  };
  // Only walls that agree better than every candidate's by score are worth refining: where the
  // best by score already fit the walls best, region overlap and walls agree.
  double best_by_score = 0;
  for (const MatchScore& c : out) best_by_score = std::max(best_by_score, agreement(c));
  // Of `group`, up to `room` whose walls agree better than best_by_score, best first.
  auto add_best_walls = [&](const std::vector<MatchScore>& group, size_t room) {
    std::vector<std::pair<double, size_t>> better;  // (-agreement, group index)
    for (size_t k = 0; k < group.size(); ++k) {
      const double a = agreement(group[k]);
      if (a > best_by_score) better.emplace_back(-a, k);
    }
    std::sort(better.begin(), better.end());
    for (size_t k = 0; k < better.size() && k < room; ++k) out.push_back(group[better[k].second]);
  };
  add_best_walls(by_walls, re.wall_candidates());
  std::vector<MatchScore> new_profiles;
  for (const MatchScore& c : profiles) {
    if (distinct_from(out, c.hypothesis_id)) new_profiles.push_back(c);
  }
  add_best_walls(new_profiles, re.profile_candidates());
  return out;
}

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

// `p` through the piecewise-linear curve of (x, y) knots (x ascending), flat beyond its ends.
double Calibrated(double p, const google::protobuf::RepeatedField<double>& knots) {
  const int n = knots.size() / 2;
  if (n == 0) return p;
  if (p <= knots[0]) return knots[1];
  for (int k = 1; k < n; ++k) {
    const double x0 = knots[2 * k - 2], y0 = knots[2 * k - 1];
    const double x1 = knots[2 * k], y1 = knots[2 * k + 1];
    if (p <= x1) return x1 > x0 ? y0 + (y1 - y0) * (p - x0) / (x1 - x0) : y1;
  }
  return knots[2 * n - 1];
}

// log(1 + n) / log(1 + full), capped at 1: counts whose first few matter most.
double LogScaled(double n, double full) {
  return std::min(1.0, std::log1p(std::max(n, 0.0)) / std::log1p(full));
}

// Whether a placement is the same answer as `a` where the maps are seen to coincide: it moves
// the `overlap` points (source pixels) like `a` does, within `fraction` of their radius about
// their centre under `a`, the agreement radius `bend_px` added in quadrature for bent maps (RMS,
// destination pixels). The mean square of an affine displacement over the points needs only
// their mean and covariance, so a comparison costs the same however many points there are.
class SameAnswer {
 public:
  SameAnswer(const std::vector<Point>& overlap, const Transform& a, double fraction, double bend_px)
      : a_(a) {
    if (!(fraction > 0) || overlap.empty()) return;
    const double n = static_cast<double>(overlap.size());
    for (const Point& p : overlap) mean_.x += p.x / n, mean_.y += p.y / n;
    for (const Point& p : overlap) {
      const double dx = p.x - mean_.x, dy = p.y - mean_.y;
      cxx_ += dx * dx / n, cxy_ += dx * dy / n, cyy_ += dy * dy / n;
    }
    tolerance2_ = fraction * fraction * Spread(a) + bend_px * bend_px;
  }
  bool operator()(const Transform& b) const {
    if (tolerance2_ < 0) return false;
    const Transform d{
        {a_.m[0] - b.m[0], a_.m[1] - b.m[1], 0, a_.m[3] - b.m[3], a_.m[4] - b.m[4], 0}};
    return MeanSquare(d, {a_.m[2] - b.m[2], a_.m[5] - b.m[5]}) <= tolerance2_;
  }

 private:
  // tr(d C d^T) for the linear part of `d`: the mean square of d (p - mean).
  double Spread(const Transform& d) const {
    const auto& m = d.m;
    return m[0] * m[0] * cxx_ + 2 * m[0] * m[1] * cxy_ + m[1] * m[1] * cyy_ + m[3] * m[3] * cxx_ +
           2 * m[3] * m[4] * cxy_ + m[4] * m[4] * cyy_;
  }
  // The mean over the points of |d p + e|^2 (d linear): |d mean + e|^2 + the spread.
  double MeanSquare(const Transform& d, Point e) const {
    const Point at = d.Apply(mean_);
    const double vx = at.x + e.x, vy = at.y + e.y;
    return vx * vx + vy * vy + Spread(d);
  }

  Transform a_;
  Point mean_{0, 0};
  double cxx_ = 0, cxy_ = 0, cyy_ = 0;  // covariance of the points
  double tolerance2_ = -1;              // < 0: nothing is the same answer
};

// The measures confidence is computed from, for the chosen `transform` (refined or not).
// `winner` is the refined candidate chosen (null without refinement).
ConfidenceFeatures Assess(const Arrangement& src, const Arrangement& dst, const Ranking& r,
                          const Transform& transform, const RefinedCandidate* winner,
                          const std::vector<const RefinedCandidate*>& refined,
                          const RefinementContext& walls, const proto::AlignOptions& all) {
  const proto::RefinementOptions& options = all.refinement();
  ConfidenceFeatures f;
  const RefinementContext::WallFit fit = walls.MeasureWalls(transform);
  f.wall_forward = fit.forward;
  f.wall_reverse = fit.reverse;
  f.inside = fit.inside;
  f.reverse_conflict = walls.DestinationOpenSpaceOnWalls(transform);
  f.dst_structure = walls.DestinationStructure();
  f.score = winner != nullptr ? winner->score : r.result.score;
  f.quality = winner != nullptr ? winner->quality : walls.Quality(r.result.score, fit);
  // Transforms within four times the tolerance of "the same candidate" are one answer here:
  // refinement can leave two starts a few pixels apart, and region fits are coarse.
  const std::array<Point, 4> probes = ProbePoints(src);
  proto::RefinementOptions near = options;
  near.set_distinct_px(4 * options.distinct_px());
  near.set_distinct_deg(4 * options.distinct_deg());
  const SameAnswer same_answer(walls.AgreeingWallPoints(transform), transform,
                               all.confidence().same_answer_fraction(), options.agreement_px());
  if (winner != nullptr && winner->quality > 0) {
    const RefinedCandidate* rival = nullptr;
    for (const RefinedCandidate* c : refined) {
      if (!SameCandidate(c->transform, transform, probes, near) && !same_answer(c->transform) &&
          (rival == nullptr || c->quality > rival->quality)) {
        rival = c;
      }
    }
    f.conflict = winner->conflict;
    if (rival != nullptr) {
      f.runner_up = std::min(1.0, rival->quality / winner->quality);
      f.rival_conflict = rival->conflict;
    }
  }
  // Hypotheses from other region pairs that propose the same answer (or roughly the transform).
  size_t agreeing = 0;
  for (const auto& [id, score] : r.ranked) {
    const Transform& t = r.by_id.at(id)->transform;
    if (score > 0 && (SameCandidate(t, transform, probes, near) || same_answer(t))) {
      ++agreeing;
    }
  }
  f.support = LogScaled(static_cast<double>(agreeing), 64);
  f.faces = LogScaled(std::min(src.faces.size(), dst.faces.size()), 64);
  return f;
}

// Fills in the confidence of an aligned result and withholds it below the threshold. `walls`:
// the refinement's context when there is one (its wall grids), else null.
void ApplyConfidence(const Arrangement& src, const Arrangement& dst, const Ranking& r,
                     const RefinedCandidate* winner,
                     const std::vector<const RefinedCandidate*>& refined,
                     const RefinementContext* walls, const proto::AlignOptions& options,
                     AlignmentResult* result) {
  if (!result->aligned) return;
  result->has_estimate = true;
  std::unique_ptr<RefinementContext> own;
  if (walls == nullptr) {
    own = std::make_unique<RefinementContext>(src, dst, options.refinement());
    walls = own.get();
  }
  result->features = Assess(src, dst, r, result->transform, winner, refined, *walls, options);
  result->confidence = Confidence(result->features, options.confidence());
  if (result->confidence < options.confidence().threshold()) {
    result->aligned = false;
    char why[96];
    std::snprintf(why, sizeof(why), "low_confidence: %.3f below the threshold %.3f",
                  result->confidence, options.confidence().threshold());
    result->reason = why;
  }
}

// Whether any region overlaps under a refined candidate (score > 0). Walls alone can agree closely
// with the source shrunk onto a few of them or laid over the destination's walls, and
// Confidence rates a winner without overlap 0: such a candidate never beats one with overlap.
bool Overlaps(const RefinedCandidate& c) { return c.score > 0; }

// Whether `a` ranks above `b`: overlap first (Overlaps), then quality.
bool Outranks(const RefinedCandidate& a, const RefinedCandidate& b) {
  if (Overlaps(a) != Overlaps(b)) return Overlaps(a);
  return a.quality > b.quality;
}

// Near-ties in quality go to the placement whose source open space lies least on destination
// walls: of the candidates other than `best` (beyond four times the distinct tolerance) whose
// quality is within free_tie of its, the one of least conflict (ties -> the better quality,
// then the earlier), if that is under free_tie_ratio x the best's. Candidates are in ranking
// order; none without overlap if `best` has some (Overlaps). A sensor map's open space meets a
// plan's walls a little at the right place too.
const RefinedCandidate* BreakNearTie(const Arrangement& src,
                                     const std::vector<const RefinedCandidate*>& considered,
                                     const RefinedCandidate* best,
                                     const proto::RefinementOptions& options) {
  if (best == nullptr || !(options.free_tie() > 0) || !(best->quality > 0)) return best;
  const std::array<Point, 4> probes = ProbePoints(src);
  proto::RefinementOptions near = options;
  near.set_distinct_px(4 * options.distinct_px());
  near.set_distinct_deg(4 * options.distinct_deg());
  const double floor = (1 - options.free_tie()) * best->quality;
  const double ceiling = options.free_tie_ratio() * best->conflict;
  const RefinedCandidate* chosen = best;
  for (const RefinedCandidate* c : considered) {
    if (!(c->quality >= floor) || !(c->conflict < ceiling) || (Overlaps(*best) && !Overlaps(*c)) ||
        SameCandidate(c->transform, best->transform, probes, near)) {
      continue;
    }
    if (c->conflict < chosen->conflict ||
        (c->conflict == chosen->conflict && chosen != best && c->quality > chosen->quality)) {
      chosen = c;
    }
  }
  return chosen;
}

// The candidate of best quality wins (ties -> the better ranked), but for near-ties broken by
// BreakNearTie; candidates without a refined result are skipped, and with none the unrefined
// argmax stands.
AlignmentResult ApplyRefined(const Arrangement& src, const Arrangement& dst, Ranking r,
                             const std::vector<MatchScore>& candidates,
                             const std::vector<RefinedCandidate>& refined,
                             const RefinementContext* walls, const proto::AlignOptions& options) {
  std::map<uint32_t, const RefinedCandidate*> refined_of;
  for (const RefinedCandidate& c : refined) refined_of.emplace(c.hypothesis_id, &c);
  const RefinedCandidate* best = nullptr;
  std::vector<const RefinedCandidate*> ranked;
  for (const MatchScore& c : candidates) {
    const auto it = refined_of.find(c.hypothesis_id);
    if (it == refined_of.end()) continue;
    ranked.push_back(it->second);
    if (best == nullptr || Outranks(*it->second, *best)) best = it->second;
  }
  best = BreakNearTie(src, ranked, best, options.refinement());
  AlignmentResult result = r.result;
  if (best != nullptr) {
    result.hypothesis_id = best->hypothesis_id;
    result.transform = walls != nullptr ? walls->Compromise(best->transform) : best->transform;
    result.score = best->score;
  }
  ApplyConfidence(src, dst, r, best, ranked, walls, options, &result);
  result.transform = InMapPixels(result.transform, ReadingScaleOf(options.interpreter()));
  return result;
}

// Refines every candidate, in parallel; the order of the output follows `candidates`.
std::vector<RefinedCandidate> RefineAll(const ScoringContext& scoring, const Ranking& r,
                                        const std::vector<MatchScore>& candidates,
                                        const RefinementContext& refinement,
                                        const proto::AlignOptions& options) {
  std::vector<RefinedCandidate> out(candidates.size());
  if (candidates.empty()) return out;
  unsigned threads = options.scorer().threads();
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = std::min<unsigned>(threads, static_cast<unsigned>(candidates.size()));
  std::atomic<size_t> next{0};
  // An exception escaping a std::thread terminates the process: each worker keeps its own,
  // the first is rethrown once all have joined.
  std::vector<std::exception_ptr> errors(threads);
  auto work = [&](unsigned t) {
    try {
      for (size_t k; (k = next++) < candidates.size();) {
        const MatchScore& c = candidates[k];
        out[k] = refinement.Refine(scoring, c.hypothesis_id, r.by_id.at(c.hypothesis_id)->transform,
                                   c.score);
      }
    } catch (...) {
      errors[t] = std::current_exception();
      next = candidates.size();  // the others stop too
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return out;
}

AlignmentResult SelectWith(const Arrangement& src, const Arrangement& dst,
                           const std::vector<Hypothesis>& hypotheses,
                           const std::vector<MatchScore>& scores,
                           const proto::AlignOptions& options, const ScoringContext* context) {
  Ranking r = Rank(src, dst, hypotheses, scores);
  // One context (its wall grids) for choosing the candidates, refining them and the confidence
  // of the winner.
  const RefinementContext refinement(src, dst, options.refinement());
  const std::vector<MatchScore> candidates =
      DistinctCandidates(src, r, options.refinement(), refinement);
  if (candidates.empty()) {
    return ApplyRefined(src, dst, std::move(r), {}, {}, &refinement, options);
  }
  std::unique_ptr<ScoringContext> own;
  if (context == nullptr) {
    own = std::make_unique<ScoringContext>(src, dst);
    context = own.get();
  }
  const std::vector<RefinedCandidate> refined =
      RefineAll(*context, r, candidates, refinement, options);
  return ApplyRefined(src, dst, std::move(r), candidates, refined, &refinement, options);
}

std::vector<Hypothesis> Subset(const std::vector<Hypothesis>& all,
                               const std::vector<uint32_t>& indices) {
  std::vector<Hypothesis> out;
  out.reserve(indices.size());
  for (uint32_t i : indices) out.push_back(all[i]);
  return out;
}

}  // namespace

ScoringPlan::ScoringPlan(const std::vector<Hypothesis>& hypotheses,
                         const proto::SelectionOptions& options) {
  const size_t n = hypotheses.size();
  clustered_ = n > options.cluster_threshold();
  cluster_of_.assign(n, -1);
  ids_.resize(n);
  for (size_t i = 0; i < n; ++i) ids_[i] = hypotheses[i].id;
  if (!clustered_) {
    first_round_.resize(n);
    for (size_t i = 0; i < n; ++i) first_round_[i] = static_cast<uint32_t>(i);
    return;
  }

  // DBSCAN in index order: a point is core when at least min_samples points (itself
  // included) lie within eps; clusters grow from cores in ascending index order, so the
  // labels are a function of the input order only.
  const auto f = StandardizedFeatures(hypotheses);
  const double eps = options.dbscan_eps();
  const size_t min_samples = std::max<uint32_t>(1, options.dbscan_min_samples());
  const std::vector<std::vector<uint32_t>> neighbors = NeighborsWithin(f, eps);
  auto is_core = [&](size_t i) { return neighbors[i].size() + 1 >= min_samples; };
  std::vector<bool> visited(n, false);
  for (size_t i = 0; i < n; ++i) {
    if (visited[i] || !is_core(i)) continue;
    const int label = static_cast<int>(members_.size());
    members_.emplace_back();
    std::vector<uint32_t> frontier{static_cast<uint32_t>(i)};
    visited[i] = true;
    cluster_of_[i] = label;
    for (size_t k = 0; k < frontier.size(); ++k) {
      const uint32_t p = frontier[k];
      if (!is_core(p)) continue;
      for (uint32_t q : neighbors[p]) {
        if (cluster_of_[q] == -1) cluster_of_[q] = label;
        if (!visited[q]) {
          visited[q] = true;
          frontier.push_back(q);
        }
      }
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (cluster_of_[i] >= 0) members_[cluster_of_[i]].push_back(static_cast<uint32_t>(i));
  }

  // Medoid: the member with the smallest sum of distances to the others; lowest index on ties.
  // Over a cluster of more than kMedoidSample members the sum runs over every k-th of them only
  // (a large plan's clusters reach 17 000 members: 3 s for the exact sums of one pair).
  constexpr size_t kMedoidSample = 4096;
  medoids_.resize(members_.size());
  for (size_t c = 0; c < members_.size(); ++c) {
    const auto& m = members_[c];
    const size_t stride = (m.size() + kMedoidSample - 1) / kMedoidSample;
    double best = std::numeric_limits<double>::infinity();
    for (uint32_t a : m) {
      double sum = 0;
      for (size_t k = 0; k < m.size(); k += stride) sum += Distance(f[a], f[m[k]]);
      if (sum < best) {
        best = sum;
        medoids_[c] = a;
      }
    }
    first_round_.push_back(medoids_[c]);
  }
  for (size_t i = 0; i < n; ++i) {
    if (cluster_of_[i] == -1) first_round_.push_back(static_cast<uint32_t>(i));
  }
  std::sort(first_round_.begin(), first_round_.end());
}

std::vector<uint32_t> ScoringPlan::SecondRound(
    const std::vector<MatchScore>& first_round_scores) const {
  if (!clustered_ || members_.empty()) return {};
  // Scores are matched to medoids by hypothesis id, so their order does not matter. Best
  // medoid: highest score, lowest hypothesis id on ties.
  std::map<uint32_t, int> cluster_of_medoid_id;
  for (size_t c = 0; c < medoids_.size(); ++c) {
    cluster_of_medoid_id.emplace(ids_[medoids_[c]], static_cast<int>(c));
  }
  int best_cluster = -1;
  uint32_t best_id = 0;
  double best_score = -std::numeric_limits<double>::infinity();
  for (const MatchScore& s : first_round_scores) {
    const auto it = cluster_of_medoid_id.find(s.hypothesis_id);
    if (it == cluster_of_medoid_id.end() || !std::isfinite(s.score)) continue;
    if (best_cluster < 0 || s.score > best_score ||
        (s.score == best_score && s.hypothesis_id < best_id)) {
      best_cluster = it->second;
      best_id = s.hypothesis_id;
      best_score = s.score;
    }
  }
  if (best_cluster < 0) return {};
  std::vector<uint32_t> out;
  for (uint32_t i : members_[best_cluster]) {
    if (i != medoids_[best_cluster]) out.push_back(i);
  }
  return out;
}

double Confidence(const ConfidenceFeatures& f, const proto::ConfidenceOptions& options) {
  // Where the winner puts the source, none of its regions overlaps one of the destination's:
  // whatever the walls say (a source shrunk onto a corner agrees with any walls there, more so
  // when sensor noise covers it with specks), the method found no alignment.
  if (!(f.score > 0)) return 0;
  // Success falls steeply once the best different answer comes within 70 % of the winner's
  // quality (97 % right below 0.5, 23 % above 0.95, on the fitted sets): a linear term in
  // runner_up alone cannot follow that, a hinge past 0.7 can.
  const double near_tie = std::max(0.0, f.runner_up - 0.7) / 0.3;
  // A near-tie whose rival puts much more of the source's open space on destination walls is
  // one the method has ruled out (rows of identical rooms: the placement one room over):
  // how much less of it the winner puts there, 0 without a rival or a conflict of the rival's.
  const double ruled_out =
      f.rival_conflict > 0 ? std::clamp(1 - f.conflict / f.rival_conflict, 0.0, 1.0) : 0.0;
  const double rival_excluded = near_tie * ruled_out;
  // Seen open space that lands on no wall at all (under 0.5 % of it, from 1 at none): where the
  // two maps show the same walls, the right placement is clean and few wrong ones are.
  const double clean = std::max(0.0, 1 - f.conflict / 0.005);
  // The source's walls that land on destination walls, of all of them: wall_forward counts only
  // those inside the destination image, so a source placed mostly off the plan, a third of it
  // on walls there, agreed as well as one placed all on the plan.
  const double walls_landed = f.wall_forward * f.inside;
  const double conflict_root = std::sqrt(std::max(0.0, f.conflict));
  // The destination's open space that the winner's source walls cross. A map of another building
  // is placed where its own open space stays clear of the destination's walls, but its walls
  // still cross the destination's rooms; the right placement of a cluttered sensor map has as
  // low a wall agreement and as near a rival as such a wrong one, and rarely this.
  const double reverse_conflict_root = std::sqrt(std::max(0.0, f.reverse_conflict));
  // What agreement to expect: a plan's walls are all on its lines, and the right placement on
  // it agrees closely; a sensor map's clutter and ragged walls leave its right placements with
  // agreements a wrong placement on a plan reaches (two-building pairs decide the threshold).
  const double x[] = {f.quality,      f.score,
                      f.runner_up,    f.wall_forward,
                      f.wall_reverse, f.inside,
                      f.support,      f.faces,
                      near_tie,       conflict_root,
                      rival_excluded, clean,
                      walls_landed,   reverse_conflict_root,
                      f.dst_structure};
  constexpr int kFeatures = sizeof(x) / sizeof(x[0]);
  if (options.weights_size() != kFeatures + 1) return 0;
  double z = options.weights(0);
  for (int k = 0; k < kFeatures; ++k) z += options.weights(k + 1) * x[k];
  const double p = Calibrated(Sigmoid(z), options.calibration());
  // A different answer as good as the winner, not ruled out by its open space, is a coin toss
  // however well the winner fits (rows of identical rooms; 6 of 92 such winners were right in
  // our sets): at most even odds, under the default threshold. The logistic cannot say this:
  // the walls and support that make the winner look sure make its twin look the same.
  // Ruled out: the rival lays at least twice the winner's open space on walls.
  const bool tie = f.runner_up >= 0.995 && ruled_out < 0.5;
  return tie ? std::min(p, 0.5) : p;
}

AlignmentResult Select(const Arrangement& src, const Arrangement& dst,
                       const std::vector<Hypothesis>& hypotheses,
                       const std::vector<MatchScore>& scores, const proto::AlignOptions& options) {
  return SelectWith(src, dst, hypotheses, scores, options, nullptr);
}

std::vector<MatchScore> RefinementCandidates(const Arrangement& src, const Arrangement& dst,
                                             const std::vector<Hypothesis>& hypotheses,
                                             const std::vector<MatchScore>& scores,
                                             const RefinementContext& walls,
                                             const proto::AlignOptions& options) {
  return DistinctCandidates(src, Rank(src, dst, hypotheses, scores), options.refinement(), walls);
}

AlignmentResult SelectRefined(const Arrangement& src, const Arrangement& dst,
                              const std::vector<Hypothesis>& hypotheses,
                              const std::vector<MatchScore>& scores,
                              const std::vector<RefinedCandidate>& refined,
                              const RefinementContext& walls, const proto::AlignOptions& options) {
  Ranking r = Rank(src, dst, hypotheses, scores);
  const std::vector<MatchScore> candidates =
      DistinctCandidates(src, r, options.refinement(), walls);
  return ApplyRefined(src, dst, std::move(r), candidates, refined, &walls, options);
}

AlignmentResult AlignArrangements(const Arrangement& src, const Arrangement& dst,
                                  const proto::AlignOptions& options) {
  auto start = Clock::now();
  const HypothesisSet set = Hypothesize(src, dst, options.hypothesizer());
  const double hypothesize_ms = MsSince(start);

  start = Clock::now();
  std::vector<MatchScore> scores;
  std::unique_ptr<ScoringContext> context;
  if (!set.hypotheses.empty()) {
    context = std::make_unique<ScoringContext>(src, dst);
    const unsigned threads = options.scorer().threads();
    const ScoringPlan plan(set.hypotheses, options.selection());
    scores = ScoreAll(*context, Subset(set.hypotheses, plan.first_round()), threads);
    if (plan.clustered()) {
      const auto second =
          ScoreAll(*context, Subset(set.hypotheses, plan.SecondRound(scores)), threads);
      scores.insert(scores.end(), second.begin(), second.end());
    }
  }
  const double score_ms = MsSince(start);

  start = Clock::now();
  AlignmentResult result = SelectWith(src, dst, set.hypotheses, scores, options, context.get());
  result.hypotheses_generated = set.generated;
  result.times.hypothesize_ms = hypothesize_ms;
  result.times.score_ms = score_ms;
  result.times.select_ms = MsSince(start);
  result.times.total_ms = hypothesize_ms + score_ms + result.times.select_ms;
  return result;
}

namespace {

// One map of the pair: its first look, and the time spent reading it.
struct TimedLook {
  FirstLook look;
  double ms = 0;
};

TimedLook TimedLookAt(const MapImage& map, const proto::InterpreterOptions& as_given) {
  const auto start = Clock::now();
  TimedLook r{LookAt(map, as_given), 0};
  r.ms = MsSince(start);
  return r;
}

// The map's arrangement as the pair reads it: the one read first if the pair reads it so.
Arrangement ReadAs(const MapImage& map, const proto::InterpreterOptions& as_given,
                   const proto::InterpreterOptions& reading, TimedLook* r) {
  if (r->look.arrangement && ReadingScaleOf(reading) == ReadingScaleOf(as_given)) {
    return std::move(*r->look.arrangement);
  }
  const auto start = Clock::now();
  Arrangement a = Interpret(map, reading);
  r->ms += MsSince(start);
  return a;
}

}  // namespace

AlignmentResult Align(const MapImage& src, const MapImage& dst,
                      const proto::AlignOptions& options) {
  const auto total_start = Clock::now();
  // The pair's reading is chosen from the maps' details (PairOptions), then each map is read
  // as the pair reads it (MapReadingOptions).
  const proto::InterpreterOptions src_as_given =
      MapReadingOptions(options.interpreter(), MapRole::kSource);
  const proto::InterpreterOptions dst_as_given =
      MapReadingOptions(options.interpreter(), MapRole::kDestination);
  TimedLook src_read = TimedLookAt(src, src_as_given);
  TimedLook dst_read = TimedLookAt(dst, dst_as_given);
  const proto::AlignOptions job = PairOptions(options, src_read.look.detail, dst_read.look.detail);
  const Arrangement a =
      ReadAs(src, src_as_given, MapReadingOptions(job.interpreter(), MapRole::kSource), &src_read);
  const Arrangement b = ReadAs(
      dst, dst_as_given, MapReadingOptions(job.interpreter(), MapRole::kDestination), &dst_read);
  AlignmentResult result = AlignArrangements(a, b, job);
  result.times.interpret_src_ms = src_read.ms;
  result.times.interpret_dst_ms = dst_read.ms;
  result.times.total_ms = MsSince(total_start);
  return result;
}

}  // namespace mapalign
