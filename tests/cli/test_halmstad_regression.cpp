// Regression on the real maps: the 22 sensor->layout and 103 sensor->sensor pairs of
// ../shared/halmstad must keep at least the floors below by evaluate.py's strict criterion. Skipped
// when the data directory (MAPALIGN_HALMSTAD_DIR) has no gt.json. Label "halmstad": `ctest -L
// halmstad`.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "evaluation.h"
#include "mapalign/coordinator.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "mapalign/options.h"
#include "run_command.h"

namespace mapalign {
namespace {

// Raise as the method improves (the authors' implementation: 17/22 and 48/103; measured here with
// the defaults: 22/22 and 100/103; sensor->sensor keeps a margin of 2 for CPUs whose OpenCV
// kernels round differently).
constexpr int kMinSensorLayout = 22;
constexpr int kMinSensorSensor = 98;
// Confidence (measured: sensor->layout 22 right ok, none wrong; sensor->sensor 79 right ok, none
// wrong, with the wide ICP gate and agreement radius and the conflict inputs of the model):
// what `ok` promises on the dev maps.
constexpr int kMinConfidentSensorLayout = 21;
constexpr int kMinConfidentSensorSensor = 76;
constexpr int kMaxConfidentWrongSensorSensor = 2;

struct Counts {
  int successes = -1;  // strict successes of the estimates; -1 when the data is absent
  int confident_right = 0, confident_wrong = 0;  // `ok` answers, right and wrong
};

// Aligns every pair of one kind, each map interpreted once, prints evaluate.py's report and
// counts the successes.
Counts CountSuccesses(const std::string& which, size_t expected_pairs) {
  const std::string gt_path = std::string(MAPALIGN_HALMSTAD_DIR) + "/gt.json";
  if (!std::filesystem::exists(gt_path)) return {};
  const cli::GroundTruth gt = cli::LoadGroundTruth(gt_path);
  const std::vector<cli::GtPair> pairs = cli::SelectPairs(gt, which);
  EXPECT_EQ(pairs.size(), expected_pairs);

  proto::AlignOptions options = DefaultOptions();
  options.mutable_scorer()->set_threads(2);
  std::map<std::string, Arrangement> arrangements;
  auto arrangement = [&](const std::string& name) -> const Arrangement& {
    auto it = arrangements.find(name);
    if (it == arrangements.end()) {
      const MapImage map = LoadMapFile(gt.MapPath(name), options).image;
      it = arrangements.emplace(name, Interpret(map, options.interpreter())).first;
    }
    return it->second;
  };
  std::vector<cli::Verdict> verdicts;
  int successes = 0, confident_right = 0, confident_wrong = 0;
  for (const cli::GtPair& p : pairs) {
    const AlignmentResult r = AlignArrangements(arrangement(p.src), arrangement(p.dst), options);
    // The method's answer, whatever its confidence (as `mapalign eval` judges it).
    std::optional<Transform> estimate;
    if (r.has_estimate) estimate = r.transform;
    verdicts.push_back(cli::Judge(p, estimate));
    successes += verdicts.back().success;
    confident_right += r.aligned && verdicts.back().success;
    confident_wrong += r.aligned && !verdicts.back().success;
  }
  std::printf("%s", cli::Report(verdicts, false, "").c_str());
  return {successes, confident_right, confident_wrong};
}

TEST(HalmstadRegression, SensorToLayoutSuccessesDoNotDrop) {
  const Counts c = CountSuccesses("sensor-layout", 22);
  if (c.successes < 0) GTEST_SKIP() << MAPALIGN_HALMSTAD_DIR << "/gt.json absent";
  EXPECT_GE(c.successes, kMinSensorLayout);
  EXPECT_GE(c.confident_right, kMinConfidentSensorLayout);
  EXPECT_EQ(c.confident_wrong, 0);
}

TEST(HalmstadRegression, SensorToSensorSuccessesDoNotDrop) {
  const Counts c = CountSuccesses("sensor-sensor", 103);
  if (c.successes < 0) GTEST_SKIP() << MAPALIGN_HALMSTAD_DIR << "/gt.json absent";
  EXPECT_GE(c.successes, kMinSensorSensor);
  EXPECT_GE(c.confident_right, kMinConfidentSensorSensor);
  EXPECT_LE(c.confident_wrong, kMaxConfidentWrongSensorSensor);
}

// Bit-identical winners whatever the thread count, on real maps (many hypotheses, refinement
// in parallel): the sensor->layout pairs with 1 and 3 scorer threads.
TEST(HalmstadRegression, SensorToLayoutIdenticalWithOneAndThreeThreads) {
  const std::string gt_path = std::string(MAPALIGN_HALMSTAD_DIR) + "/gt.json";
  if (!std::filesystem::exists(gt_path)) GTEST_SKIP() << gt_path << " absent";
  const cli::GroundTruth gt = cli::LoadGroundTruth(gt_path);
  proto::AlignOptions options = DefaultOptions();
  std::map<std::string, Arrangement> arrangements;
  for (const cli::GtPair& p : cli::SelectPairs(gt, "sensor-layout")) {
    for (const std::string& name : {p.src, p.dst}) {
      if (!arrangements.count(name)) {
        const MapImage map = LoadMapFile(gt.MapPath(name), options).image;
        arrangements.emplace(name, Interpret(map, options.interpreter()));
      }
    }
    options.mutable_scorer()->set_threads(1);
    const AlignmentResult one =
        AlignArrangements(arrangements.at(p.src), arrangements.at(p.dst), options);
    options.mutable_scorer()->set_threads(3);
    const AlignmentResult three =
        AlignArrangements(arrangements.at(p.src), arrangements.at(p.dst), options);
    EXPECT_EQ(one.aligned, three.aligned) << p.src;
    EXPECT_EQ(one.hypothesis_id, three.hypothesis_id) << p.src;
    EXPECT_EQ(one.transform.m, three.transform.m) << p.src;
    EXPECT_EQ(one.score, three.score) << p.src;
    EXPECT_EQ(one.hypotheses_scored, three.hypotheses_scored) << p.src;
  }
}

// `mapalign eval` prints the same table and last line as the shared evaluate.py on the
// results.jsonl it writes, and the confidence fitter reads the same confidences from it (skipped
// without Debian's python3 with numpy).
TEST(HalmstadRegression, EvalAgreesWithEvaluatePy) {
  const std::string dir = MAPALIGN_HALMSTAD_DIR;
  if (!std::filesystem::exists(dir + "/gt.json") ||
      !std::filesystem::exists(dir + "/evaluate.py")) {
    GTEST_SKIP() << dir << " has no gt.json/evaluate.py";
  }
  const std::string python = "/usr/bin/python3";
  if (testing::RunCommand(python, {"-c", "import numpy"}).exit_code != 0) {
    GTEST_SKIP() << python << " has no numpy";
  }
  const std::string results = testing::TempDir("halmstad_eval") + "/results.jsonl";
  const testing::CommandResult ours =
      testing::RunMapalign({"eval", "--gt", dir + "/gt.json", "--pairs", "sensor-layout", "--out",
                            results, "--threads", "2", "--quiet"});
  ASSERT_EQ(ours.exit_code, 0) << ours.err;
  const testing::CommandResult theirs =
      testing::RunCommand(python, {dir + "/evaluate.py", "--gt", dir + "/gt.json", results,
                                   "--pairs", "sensor-layout", "--quiet"});
  ASSERT_EQ(theirs.exit_code, 0) << theirs.err;
  // Ours adds a line of timings, lines on how pairs were read and searched (reading scale,
  // scale window) and the confidence lines (the summary, its table header and the bins) before
  // the last line; everything else is identical.
  std::string without_times;
  size_t begin = 0;
  while (begin < ours.out.size()) {
    const size_t end = ours.out.find('\n', begin);
    const std::string line = ours.out.substr(begin, end - begin + 1);
    bool ours_only = false;
    for (const char* start : {"seconds per pair", "read ", "scale window", "confidence", "  ["}) {
      ours_only = ours_only || line.rfind(start, 0) == 0;
    }
    if (!ours_only) without_times += line;
    begin = end == std::string::npos ? ours.out.size() : end + 1;
  }
  EXPECT_EQ(without_times, theirs.out);

  // bench/fit_confidence.py keeps its own copy of the confidence model to fit it: from the
  // features eval wrote, with the default config's weights, it must compute the same confidences.
  const std::string source = MAPALIGN_SOURCE_DIR;
  const testing::CommandResult mirror =
      testing::RunCommand(python, {source + "/bench/fit_confidence.py", "--verify",
                                   source + "/configs/default.textproto", results});
  EXPECT_EQ(mirror.exit_code, 0) << mirror.out << mirror.err;
  EXPECT_NE(mirror.out.find("22 pairs, 0 differ"), std::string::npos) << mirror.out;
}

// The SVG drawings of the layouts (their lines taken from the drawing) align with the sensor maps
// about as well as the PNG exports: 21 or 22 of 22 (KPT4A_03 lands on either side of the
// strict criterion, a couple of degrees off, and is then held back), and every ok one right.
TEST(HalmstadRegression, SvgLayoutsAlignAsWellAsThePngs) {
  const std::string dir = MAPALIGN_HALMSTAD_DIR;
  if (!std::filesystem::exists(dir + "/gt.json")) GTEST_SKIP() << dir << " has no gt.json";
  const testing::CommandResult r = testing::RunMapalign(
      {"eval", "--gt", dir + "/gt.json", "--pairs", "sensor-layout", "--prefer-ext", "svg",
       "--config", std::string(MAPALIGN_SOURCE_DIR) + "/configs/halmstad_svg.textproto",
       "--threads", "2", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.find("sensor->layout 22/22") != std::string::npos ||
              r.out.find("sensor->layout 21/22") != std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("(100.0% of ok)"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace mapalign
