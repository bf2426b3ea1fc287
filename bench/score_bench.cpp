// Throughput of the hot loop (hypothesis generation and ScoreAll) on synthetic office
// arrangements of growing size, with 1 and 2 threads: the cost model for distributing scoring.
//
// usage: score_bench [ROOMS ...]   (default 20 60 150)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "arrangement_builders.h"
#include "mapalign/hypothesizer.h"
#include "mapalign/options.h"
#include "mapalign/scorer.h"

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mapalign;
  std::vector<int> sizes;
  for (int i = 1; i < argc; ++i) sizes.push_back(std::atoi(argv[i]));
  if (sizes.empty()) sizes = {20, 60, 150};

  std::printf("%6s %6s %10s %9s %8s %12s %12s %10s\n", "rooms", "faces", "generated", "kept",
              "hyp_ms", "score_1t_ms", "score_2t_ms", "us/hyp_1t");
  for (int rooms : sizes) {
    const Arrangement src = testing::OfficeArrangement(rooms);
    const Arrangement dst = testing::TransformArrangement(
        src, FromSimilarity({1.2, 12, 40, 30}), src.image_width * 2, src.image_height * 2);
    auto start = Clock::now();
    const HypothesisSet set = Hypothesize(src, dst, DefaultOptions().hypothesizer());
    const double hyp_ms = MsSince(start);
    const ScoringContext context(src, dst);
    double ms[2] = {0, 0};
    for (unsigned threads : {1u, 2u}) {
      start = Clock::now();
      const std::vector<MatchScore> scores = ScoreAll(context, set.hypotheses, threads);
      ms[threads - 1] = MsSince(start);
      if (scores.size() != set.hypotheses.size()) return 1;
    }
    std::printf("%6d %6zu %10llu %9zu %8.2f %12.1f %12.1f %10.2f\n", rooms, src.faces.size(),
                static_cast<unsigned long long>(set.generated), set.hypotheses.size(), hyp_ms,
                ms[0], ms[1], set.hypotheses.empty() ? 0.0 : 1000 * ms[0] / set.hypotheses.size());
  }
  return 0;
}
