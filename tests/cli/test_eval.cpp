// `mapalign eval` and the criterion it shares with ../shared/halmstad/evaluate.py.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "evaluation.h"
#include "floor_plan.h"
#include "run_command.h"

namespace mapalign::testing {
namespace {

using cli::GtPair;
using cli::Judge;
using cli::Verdict;

// Destination keypoints: a 100 x 100 square, r_d = 50 sqrt(2); e_gt = 3, so
// tol = hypot(0.06 r_d, 3) = sqrt(27).
GtPair SquarePair(double src_dx) {
  GtPair p;
  p.src = "a";
  p.dst = "b";
  p.env = "HIH";
  p.kind = "sensor->layout";
  p.rms_residual = 3;
  p.dst_keypoints = {{0, 0}, {100, 0}, {100, 100}, {0, 100}};
  for (const Point& d : p.dst_keypoints) p.src_keypoints.push_back({d.x + src_dx, d.y});
  p.n_keypoints = 4;
  return p;
}

TEST(Judge, ComputesTheKeypointCriterion) {
  const Verdict v = Judge(SquarePair(4), Transform{});  // e = 4
  EXPECT_NEAR(v.r_d, 50 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(v.tol, std::sqrt(27.0), 1e-12);
  ASSERT_TRUE(v.e && v.excess && v.score);
  EXPECT_NEAR(*v.e, 4, 1e-12);
  EXPECT_NEAR(*v.excess, std::sqrt(7.0), 1e-12);
  EXPECT_NEAR(*v.score, std::sqrt(7.0 / 27.0), 1e-12);
  EXPECT_TRUE(v.success);
}

TEST(Judge, ExcessBeyondToleranceFails) {
  const Verdict coarse = Judge(SquarePair(8), Transform{});  // score sqrt(55/27) = 1.43
  EXPECT_FALSE(coarse.success);
  EXPECT_NEAR(*coarse.score, std::sqrt(55.0 / 27.0), 1e-12);
  EXPECT_FALSE(Judge(SquarePair(20), Transform{}).success);
  // The exact transform succeeds however large the GT residual.
  EXPECT_TRUE(Judge(SquarePair(20), Transform{{1, 0, -20, 0, 1, 0}}).success);
}

TEST(Judge, MissingOrSingularMatrixFails) {
  const Verdict null = Judge(SquarePair(0), std::nullopt);
  EXPECT_FALSE(null.success);
  EXPECT_EQ(null.how, "null");
  const Verdict singular = Judge(SquarePair(0), Transform{{0, 0, 0, 0, 0, 0}});
  EXPECT_FALSE(singular.success);
  EXPECT_EQ(singular.how, "invalid");
}

TEST(Report, LastLineCountsSuccessesPerKind) {
  std::vector<Verdict> rows = {Judge(SquarePair(4), Transform{}),
                               Judge(SquarePair(30), Transform{})};
  GtPair s = SquarePair(0);
  s.kind = "sensor->sensor";
  rows.push_back(Judge(s, Transform{}));
  const std::string report = cli::Report(rows, false, "");
  EXPECT_NE(report.find("sensor->layout 1/2 50.0% ; sensor->sensor 1/1 100.0%\n"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("sensor->layout coarse<=1.5"), std::string::npos) << report;
  EXPECT_NE(report.find(" 50.0% (1/2)"), std::string::npos) << report;
}

// A ground-truth file in gt.json's format over synthetic maps: a plan, a shifted copy (its
// room corners are the keypoints) and a blank map that cannot be aligned.
std::string WriteSyntheticGroundTruth(const std::string& dir) {
  const FloorPlan plan = OfficePlan();
  const MapImage layout = Draw(plan);
  Distortion d;
  d.similarity = {1.0, 0, 35, -20};
  d.width = 700;
  d.height = 520;
  WritePng(layout, dir + "/layout.png");
  WritePng(Distort(layout, d), dir + "/scan.png");
  MapImage blank = layout;
  std::fill(blank.pixels.begin(), blank.pixels.end(), 127);
  WritePng(blank, dir + "/maps_blank.png");

  std::string src_kp = "[", dst_kp = "[";
  int n = 0;
  for (const Rect& r : plan.rooms) {
    for (const auto& [x, y] : {std::pair<int, int>{r.x0, r.y0}, {r.x1, r.y1}}) {
      if (n++) {
        src_kp += ",";
        dst_kp += ",";
      }
      src_kp += "[" + std::to_string(x + 35) + "," + std::to_string(y - 20) + "]";
      dst_kp += "[" + std::to_string(x) + "," + std::to_string(y) + "]";
    }
  }
  src_kp += "]";
  dst_kp += "]";
  const std::string common = ",\"n_keypoints\":" + std::to_string(n) + ",\"rms_residual\":1.0";
  std::ofstream gt(dir + "/gt.json");
  gt << "{\"maps\":{\"scan\":\"scan.png\",\"layout\":\"layout.png\",\"blank\":\"maps_blank.png\"},"
     << "\"pairs\":{"
     << "\"scan->layout\":{\"src\":\"scan\",\"dst\":\"layout\",\"env\":\"HIH\",\"kind\":"
        "\"sensor->layout\""
     << common << ",\"src_keypoints\":" << src_kp << ",\"dst_keypoints\":" << dst_kp << "},"
     << "\"blank->layout\":{\"src\":\"blank\",\"dst\":\"layout\",\"env\":\"HIH\",\"kind\":"
        "\"sensor->layout\""
     << common << ",\"src_keypoints\":" << dst_kp << ",\"dst_keypoints\":" << dst_kp << "},"
     << "\"blank->scan\":{\"src\":\"blank\",\"dst\":\"scan\",\"env\":\"HIH\",\"kind\":"
        "\"sensor->sensor\""
     << common << ",\"src_keypoints\":" << dst_kp << ",\"dst_keypoints\":" << src_kp << "},"
     << "\"scan->blank\":{\"src\":\"scan\",\"dst\":\"blank\",\"env\":\"HIH\",\"kind\":"
        "\"sensor->sensor\""
     << common << ",\"src_keypoints\":" << src_kp << ",\"dst_keypoints\":" << dst_kp << "}}}\n";
  return dir + "/gt.json";
}

TEST(Eval, AlignsEveryPairWritesResultsAndPrintsTheTable) {
  const std::string dir = TempDir("eval");
  const std::string gt = WriteSyntheticGroundTruth(dir);
  const CommandResult r =
      RunMapalign({"eval", "--gt", gt, "--out", dir + "/results.jsonl", "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  // Sensor->sensor pairs only in the direction src < dst, as evaluate.py scores them.
  EXPECT_NE(r.out.find("sensor->layout 1/2 50.0% ; sensor->sensor 0/1 0.0%\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("FAIL (null)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("seconds per pair"), std::string::npos) << r.out;

  const std::string results = ReadFile(dir + "/results.jsonl");
  EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 3) << results;
  EXPECT_NE(results.find("{\"src\":\"scan\",\"dst\":\"layout\",\"matrix\":[["), std::string::npos)
      << results;
  EXPECT_NE(results.find("{\"src\":\"blank\",\"dst\":\"layout\",\"matrix\":null"),
            std::string::npos)
      << results;
}

// stderr is a pipe here: one progress line per pair (a terminal gets one live line instead);
// --quiet silences them unless --progress asks.
TEST(Eval, ProgressIsOneLinePerPairWhenStderrIsNotATerminal) {
  const std::string dir = TempDir("eval_progress");
  const std::string gt = WriteSyntheticGroundTruth(dir);
  const CommandResult r = RunMapalign({"eval", "--gt", gt});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("eval [1/3] "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("eval [3/3] "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("scan -> layout: success"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 3) << r.err;
  const CommandResult quiet = RunMapalign({"eval", "--gt", gt, "--quiet"});
  EXPECT_EQ(quiet.err, "");
  const CommandResult asked = RunMapalign({"eval", "--gt", gt, "--quiet", "--progress"});
  EXPECT_EQ(std::count(asked.err.begin(), asked.err.end(), '\n'), 3) << asked.err;
}

TEST(Eval, PairsFlagSelectsKinds) {
  const std::string dir = TempDir("eval_pairs");
  const std::string gt = WriteSyntheticGroundTruth(dir);
  const CommandResult r = RunMapalign({"eval", "--gt", gt, "--pairs", "sensor-sensor", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\nsensor->sensor 0/1 0.0%\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("sensor->layout"), std::string::npos) << r.out;
}

TEST(Eval, UnreadableMapFailsItsPairsAndTheOthersStillRun) {
  const std::string dir = TempDir("eval_unreadable");
  const std::string gt = WriteSyntheticGroundTruth(dir);
  std::ofstream(dir + "/maps_blank.png") << "not an image";
  const CommandResult r = RunMapalign({"eval", "--gt", gt, "--out", dir + "/results.jsonl"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find(dir + "/maps_blank.png"), std::string::npos) << r.err;
  // The readable pair is still aligned and judged; every pair is in the results.
  EXPECT_NE(r.out.find("sensor->layout 1/2 50.0% ; sensor->sensor 0/1 0.0%\n"), std::string::npos)
      << r.out;
  const std::string results = ReadFile(dir + "/results.jsonl");
  EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 3) << results;
  EXPECT_NE(results.find("{\"src\":\"blank\",\"dst\":\"layout\",\"matrix\":null"),
            std::string::npos)
      << results;
}

TEST(Eval, BadGroundTruthIsAnInputErrorNamingTheFile) {
  const std::string dir = TempDir("eval_bad");
  std::ofstream(dir + "/gt.json") << "{\"maps\": {}, \"pairs\": {\"a->b\": {\"src\": \"a\"}}}";
  const CommandResult r = RunMapalign({"eval", "--gt", dir + "/gt.json"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find(dir + "/gt.json"), std::string::npos) << r.err;
  const CommandResult missing = RunMapalign({"eval", "--gt", dir + "/none.json"});
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
}

}  // namespace
}  // namespace mapalign::testing
