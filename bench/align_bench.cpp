// Per-stage times of the embedded pipeline on every ground-truth pair of a data directory, as
// `mapalign align` runs them (each pair loads and interprets both maps), the median per
// environment against the targets, and the peak resident memory.
//
// usage: align_bench [--data DIR] [--pairs sensor-layout|sensor-sensor|all] [--threads N]
//                    [--repeat R] [--config FILE]
//   DIR holds gt.json (default: MAPALIGN_HALMSTAD_DIR, i.e. ../shared/halmstad).
//   Each pair runs R times (default 3); its time is the median of the runs.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "evaluation.h"
#include "mapalign/coordinator.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "mapalign/options.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace mapalign;

struct PairTimes {
  double load = 0, interpret = 0, hypothesize = 0, score = 0, select = 0, total = 0;  // ms
};

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // ru_maxrss is in KiB on Linux
}

// Pairs are summarized per environment and kind, e.g. "F5 s->l".
std::string Group(const cli::GtPair& p) {
  return p.env + (p.kind == "sensor->layout" ? " s->l" : " s->s");
}

// Targets of issue 2: median seconds per pair per environment (office buildings 0.5 s).
double TargetSeconds(const std::string& group) {
  return group.rfind("F5", 0) == 0 || group.rfind("E5", 0) == 0 ? 0.5 : 0.15;
}

int Usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s [--data DIR] [--pairs sensor-layout|sensor-sensor|all] [--threads N] "
               "[--repeat R] [--config FILE]\n",
               argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  mapalign::ReuseFreedMemory();  // as the CLI does: pairs after the first run warm
  std::string data = MAPALIGN_HALMSTAD_DIR, which = "sensor-layout", config;
  int threads = 2, repeat = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Usage(argv[0]);
    const std::string value = argv[++i];
    if (flag == "--data") {
      data = value;
    } else if (flag == "--pairs") {
      which = value;
    } else if (flag == "--threads") {
      threads = std::atoi(value.c_str());
    } else if (flag == "--repeat") {
      repeat = std::max(1, std::atoi(value.c_str()));
    } else if (flag == "--config") {
      config = value;
    } else {
      return Usage(argv[0]);
    }
  }
  try {
    proto::AlignOptions options = config.empty() ? DefaultOptions() : LoadOptions(config);
    options.mutable_scorer()->set_threads(static_cast<uint32_t>(std::max(0, threads)));
    const cli::GroundTruth gt = cli::LoadGroundTruth(data + "/gt.json");
    const std::vector<cli::GtPair> pairs = cli::SelectPairs(gt, which);
    std::printf("align_bench: %zu %s pairs of %s, %d scorer threads, median of %d runs each\n\n",
                pairs.size(), which.c_str(), data.c_str(), threads, repeat);
    std::printf("%-24s %8s %9s %8s %8s %8s %9s %7s %6s  %s\n", "pair", "load_ms", "interp_ms",
                "hyp_ms", "score_ms", "sel_ms", "total_ms", "kept", "faces", "verdict");

    std::map<std::string, std::vector<PairTimes>> by_env;
    std::map<std::string, std::pair<int, int>> successes;  // env -> (ok, n)
    for (const cli::GtPair& p : pairs) {
      std::vector<PairTimes> runs;
      AlignmentResult result;
      for (int r = 0; r < repeat; ++r) {
        const auto start = Clock::now();
        const MapImage src = LoadMapFile(gt.MapPath(p.src), options).image;
        const MapImage dst = LoadMapFile(gt.MapPath(p.dst), options).image;
        const double load_ms =
            std::chrono::duration<double, std::milli>(Clock::now() - start).count();
        result = Align(src, dst, options);
        PairTimes t;
        t.load = load_ms;
        t.interpret = result.times.interpret_src_ms + result.times.interpret_dst_ms;
        t.hypothesize = result.times.hypothesize_ms;
        t.score = result.times.score_ms;
        t.select = result.times.select_ms;
        t.total = load_ms + result.times.total_ms;
        runs.push_back(t);
      }
      // The run with the median total stands for the pair.
      std::sort(runs.begin(), runs.end(),
                [](const PairTimes& a, const PairTimes& b) { return a.total < b.total; });
      const PairTimes& t = runs[runs.size() / 2];
      by_env[Group(p)].push_back(t);
      std::optional<Transform> estimate;
      if (result.aligned) estimate = result.transform;
      const cli::Verdict v = cli::Judge(p, estimate);
      auto& s = successes[Group(p)];
      s.first += v.success;
      s.second += 1;
      const std::string name = p.src + "->" + p.dst;
      std::printf("%-24s %8.1f %9.1f %8.2f %8.1f %8.1f %9.1f %7llu %3u/%-3u %s\n", name.c_str(),
                  t.load, t.interpret, t.hypothesize, t.score, t.select, t.total,
                  static_cast<unsigned long long>(result.hypotheses_kept), result.src_faces,
                  result.dst_faces, v.success ? "OK" : "FAIL");
      std::fflush(stdout);
    }

    std::printf("\n%-11s %5s %8s %9s %8s %8s %8s %9s %9s %8s %6s %s\n", "group", "pairs", "load",
                "interpret", "hyp", "score", "select", "total", "max", "target", "ok", "success");
    bool all_met = true;
    for (const auto& [env, times] : by_env) {
      auto median = [&](double PairTimes::*field) {
        std::vector<double> v;
        for (const PairTimes& t : times) v.push_back(t.*field);
        return Median(v);
      };
      double max_total = 0;
      for (const PairTimes& t : times) max_total = std::max(max_total, t.total);
      const double total_s = median(&PairTimes::total) / 1000.0;
      const bool met = total_s <= TargetSeconds(env);
      all_met = all_met && met;
      std::printf("%-11s %5zu %8.1f %9.1f %8.2f %8.1f %8.1f %9.1f %9.1f %8.0f %6s %d/%d\n",
                  env.c_str(), times.size(), median(&PairTimes::load),
                  median(&PairTimes::interpret), median(&PairTimes::hypothesize),
                  median(&PairTimes::score), median(&PairTimes::select), median(&PairTimes::total),
                  max_total, TargetSeconds(env) * 1000, met ? "yes" : "NO", successes[env].first,
                  successes[env].second);
    }
    const double rss = PeakRssMb();
    std::printf(
        "(medians in ms per pair; total = load + interpret both maps + hypothesize + "
        "score + select)\n");
    std::printf("peak RSS %.1f MB (target <= 300 MB: %s)\n", rss, rss <= 300 ? "yes" : "NO");
    std::printf("all time targets met: %s\n", all_met ? "yes" : "NO");
    double load[1] = {0};
    if (getloadavg(load, 1) == 1) {
      std::printf(
          "(1-minute load average at the end: %.2f on %ld cores: figures from a busy "
          "machine are upper bounds)\n",
          load[0], sysconf(_SC_NPROCESSORS_ONLN));
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "align_bench: %s\n", e.what());
    return 3;
  }
  return 0;
}
