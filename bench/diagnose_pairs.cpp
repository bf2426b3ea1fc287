// Where an alignment goes wrong, pair by pair: for every pair of a ground-truth set that
// `mapalign align` gets wrong, whether a right hypothesis was generated at all, how the best
// right one ranks by match score among all hypotheses, its score against the winner's, and the
// ground truth's own match score and wall fit. Tells apart the hypothesizer's failures (no
// right hypothesis), scoring's (a wrong one outscores every right one, even the truth) and
// selection's (a right one scored best but refinement or the rounds lost it). `near` counts the
// hypotheses with the truth's rotation (2 degrees) and scale (3 %), and `n.shift` is the least
// distance at the source keypoints' centre among them: whether only the translation was missed.
//
// usage: diagnose_pairs --gt GT_JSON [--pairs all|sensor-layout|sensor-sensor] [--env E]
//                       [--config FILE] [--all]   (--all: right pairs too)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>

#include "evaluation.h"
#include "mapalign/coordinator.h"
#include "mapalign/formats.h"
#include "mapalign/hypothesizer.h"
#include "mapalign/interpreter.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"

namespace {

using namespace mapalign;

[[noreturn]] void Usage(const std::string& why) {
  std::fprintf(stderr,
               "diagnose_pairs: %s\nusage: diagnose_pairs --gt GT_JSON [--pairs WHICH] "
               "[--env E] [--config FILE] [--all]\n",
               why.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string gt_path, which = "all", env, config;
  bool all = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--all") {
      all = true;
      continue;
    }
    if (i + 1 >= argc) Usage(flag + " needs a value");
    const std::string value = argv[++i];
    if (flag == "--gt") {
      gt_path = value;
    } else if (flag == "--pairs") {
      which = value;
    } else if (flag == "--env") {
      env = value;
    } else if (flag == "--config") {
      config = value;
    } else {
      Usage("unknown flag " + flag);
    }
  }
  if (gt_path.empty()) Usage("--gt is required");
  try {
    const proto::AlignOptions options = config.empty() ? DefaultOptions() : LoadOptions(config);
    const cli::GroundTruth gt = cli::LoadGroundTruth(gt_path);
    // Each pair is read as `align` reads it (LookAt, PairOptions, MapReadingOptions): maps by
    // name, their first looks and arrangements by name and reading.
    using Reading = std::pair<std::string, std::pair<uint32_t, uint32_t>>;
    auto key = [](const std::string& name, const proto::InterpreterOptions& reading) {
      const ReadingScale scale = ReadingScaleOf(reading);
      return Reading{name, {scale.up, scale.down}};
    };
    std::map<std::string, LoadedMap> maps;
    std::map<Reading, MapDetail> details;
    std::map<Reading, Arrangement> arrangements;
    auto loaded = [&](const std::string& name) -> const LoadedMap& {
      auto it = maps.find(name);
      if (it == maps.end()) it = maps.emplace(name, LoadMapFile(gt.MapPath(name), options)).first;
      return it->second;
    };
    auto detail = [&](const std::string& name, MapRole role) -> const MapDetail& {
      const proto::InterpreterOptions as_given = MapReadingOptions(options.interpreter(), role);
      auto it = details.find(key(name, as_given));
      if (it != details.end()) return it->second;
      FirstLook look = LookAt(loaded(name).image, as_given);
      if (look.arrangement) arrangements.emplace(key(name, as_given), std::move(*look.arrangement));
      return details.emplace(key(name, as_given), look.detail).first->second;
    };
    auto interpreted = [&](const std::string& name,
                           const proto::InterpreterOptions& reading) -> const Arrangement& {
      auto it = arrangements.find(key(name, reading));
      if (it == arrangements.end()) {
        it = arrangements.emplace(key(name, reading), Interpret(loaded(name).image, reading)).first;
      }
      return it->second;
    };
    std::map<std::string, int> verdicts;
    int pairs = 0;
    std::printf("%-34s %-9s %5s %5s %6s %6s %6s %6s %6s %6s %6s %6s %6s %5s %7s %s\n", "pair",
                "verdict", "hyps", "right", "rank", "best", "right", "truth", "t.fwd", "t.rev",
                "w.fwd", "t.qual", "w.qual", "near", "n.shift", "faces");
    for (const cli::GtPair& pair : cli::SelectPairs(gt, which)) {
      if (!env.empty() && pair.env != env) continue;
      const LoadedMap &src_map = loaded(pair.src), &dst_map = loaded(pair.dst);
      const proto::AlignOptions job =
          PairOptions(OptionsForFrames(options, src_map.frame, dst_map.frame),
                      detail(pair.src, MapRole::kSource), detail(pair.dst, MapRole::kDestination));
      const ReadingScale scale = ReadingScaleOf(job.interpreter());
      const Arrangement& src =
          interpreted(pair.src, MapReadingOptions(job.interpreter(), MapRole::kSource));
      const Arrangement& dst =
          interpreted(pair.dst, MapReadingOptions(job.interpreter(), MapRole::kDestination));
      const AlignmentResult result = AlignArrangements(src, dst, job);  // in the maps' pixels
      const bool right = result.has_estimate && cli::Judge(pair, result.transform).success;
      ++pairs;
      if (right && !all) {
        ++verdicts["right"];
        continue;
      }
      // Hypotheses, scores and walls are of the pixels read; verdicts of the maps' own.
      const HypothesisSet set = Hypothesize(src, dst, job.hypothesizer());
      const ScoringContext scoring(src, dst);
      const std::vector<MatchScore> scores = ScoreAll(scoring, set.hypotheses, 0);
      std::vector<std::pair<double, bool>> ranked;  // (score, right)
      for (size_t i = 0; i < set.hypotheses.size(); ++i) {
        ranked.emplace_back(
            scores[i].score,
            cli::Judge(pair, InMapPixels(set.hypotheses[i].transform, scale)).success);
      }
      std::sort(ranked.begin(), ranked.end(),
                [](const auto& a, const auto& b) { return a.first > b.first; });
      int right_count = 0, rank = -1;
      double best_right = 0;
      for (size_t i = 0; i < ranked.size(); ++i) {
        if (!ranked[i].second) continue;
        if (rank < 0) rank = static_cast<int>(i) + 1, best_right = ranked[i].first;
        ++right_count;
      }
      // The truth: the least-squares similarity of the keypoints.
      Transform truth_in_map;
      FitSimilarity(pair.src_keypoints, pair.dst_keypoints, &truth_in_map);
      const Transform truth = InReadPixels(truth_in_map, scale);
      const RefinementContext walls(src, dst, job.refinement());
      const auto truth_fit = walls.MeasureWalls(truth);
      const auto winner_fit = walls.MeasureWalls(InReadPixels(result.transform, scale));
      // What refinement would make of the truth: does it outrank the winner's quality?
      const RefinedCandidate truth_refined =
          walls.Refine(scoring, 0, truth, scoring.MatchScore(truth));
      // Hypotheses with the truth's rotation and scale: the translation is all they miss.
      const Similarity ts = ToSimilarity(truth);
      int near = 0;
      double near_shift = -1;
      Point centre{0, 0};
      for (const Point& p : pair.src_keypoints) centre.x += p.x, centre.y += p.y;
      centre.x /= pair.src_keypoints.size(), centre.y /= pair.src_keypoints.size();
      for (const Hypothesis& h : set.hypotheses) {
        const Similarity hs = ToSimilarity(h.transform);
        if (AngleDistanceDeg(hs.rotation_deg, ts.rotation_deg) > 2 ||
            std::abs(hs.scale / ts.scale - 1) > 0.03)
          continue;
        ++near;
        const Point a = InMapPixels(h.transform, scale).Apply(centre),
                    b = truth_in_map.Apply(centre);
        const double d = std::hypot(a.x - b.x, a.y - b.y);
        if (near_shift < 0 || d < near_shift) near_shift = d;
      }
      std::string verdict;
      if (right) {
        verdict = "right";
      } else if (right_count == 0) {
        verdict = "no_hyp";  // the hypothesizer never proposed a right transform
      } else if (rank == 1) {
        verdict = "lost";  // a right one scored best: selection (rounds, refinement) lost it
      } else {
        verdict = "outscored";  // a wrong hypothesis scored above every right one
      }
      ++verdicts[verdict];
      char name[64];
      std::snprintf(name, sizeof(name), "%.34s", (pair.src + ">" + pair.dst).c_str());
      std::printf(
          "%-34s %-9s %5zu %5d %6d %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %5d %7.1f "
          "%zu/%zu\n",
          name, verdict.c_str(), set.hypotheses.size(), right_count, rank,
          ranked.empty() ? 0.0 : ranked[0].first, best_right, scoring.MatchScore(truth),
          truth_fit.forward, truth_fit.reverse, winner_fit.forward, truth_refined.quality,
          result.features.quality, near, near_shift, src.faces.size(), dst.faces.size());
      std::fflush(stdout);
    }
    std::printf("%d pairs:", pairs);
    for (const auto& [verdict, n] : verdicts) std::printf(" %s %d", verdict.c_str(), n);
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "diagnose_pairs: %s\n", e.what());
    return 3;
  }
  return 0;
}
