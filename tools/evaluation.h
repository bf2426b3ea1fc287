// The Halmstad ground truth (gt.json) and the success criterion of evaluate.py, re-implemented
// so that `mapalign eval` prints the same table as `python3 evaluate.py`.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mapalign/core.h"

namespace mapalign::cli {

struct GtPair {
  std::string src, dst, env, kind;  // kind: "sensor->layout" or "sensor->sensor"
  int n_keypoints = 0;
  double rms_residual = 0;
  std::vector<Point> src_keypoints, dst_keypoints;
};

struct GroundTruth {
  std::string dir;                          // directory of gt.json; map paths are relative to it
  std::map<std::string, std::string> maps;  // name -> path relative to dir
  std::vector<GtPair> pairs;
  std::string MapPath(const std::string& name) const;  // throws Error(kInput) if unknown
};

// Throws Error(kInput) naming the file and the problem.
GroundTruth LoadGroundTruth(const std::string& path);

// evaluate.py's select_pairs: which = "sensor-layout" | "sensor-sensor" | "all"; sensor->sensor
// pairs only in the direction src < dst; sorted by (kind != sensor->layout, env, src, dst).
std::vector<GtPair> SelectPairs(const GroundTruth& gt, const std::string& which);

// evaluate.py's score_pair: e, excess, tol (RHO 0.06, KAPPA 1) and the verdict.
struct Verdict {
  std::string src, dst, env, kind, how;  // how: "" or "null" (no matrix) or "invalid"
  int n = 0;
  double e_gt = 0, r_d = 0, tol = 0;
  std::optional<double> e, excess, score;
  bool success = false;
  std::optional<double>
      seconds;  // time taken for the pair, when measured (printed after the verdict)
};
constexpr double kRho = 0.06;
constexpr double kKappa = 1.0;
constexpr double kCoarse = 1.5;
Verdict Judge(const GtPair& pair, const std::optional<Transform>& estimate);

// evaluate.py's print_report: per-pair lines (unless quiet; a pair's seconds, when set, follow
// its verdict), the table by environment (with
// the coarse rows), and the last line "sensor->layout 17/22 77.3% ; ...". `extra` is printed
// just before the last line.
std::string Report(const std::vector<Verdict>& rows, bool quiet, const std::string& extra);

}  // namespace mapalign::cli
