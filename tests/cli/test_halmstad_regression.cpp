// Regression on the real maps: the 22 sensor->layout pairs of ../shared/halmstad must keep at
// least kMinSuccesses successes by evaluate.py's strict criterion. Skipped when the data
// directory (MAPALIGN_HALMSTAD_DIR) has no gt.json. Label "halmstad": `ctest -L halmstad`.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "evaluation.h"
#include "mapalign/coordinator.h"
#include "mapalign/interpreter.h"
#include "mapalign/options.h"

namespace mapalign {
namespace {

// Raise as the method improves (the authors' implementation: 17/22).
constexpr int kMinSuccesses = 17;

TEST(HalmstadRegression, SensorToLayoutSuccessesDoNotDrop) {
  const std::string gt_path = std::string(MAPALIGN_HALMSTAD_DIR) + "/gt.json";
  if (!std::filesystem::exists(gt_path)) GTEST_SKIP() << gt_path << " absent";
  const cli::GroundTruth gt = cli::LoadGroundTruth(gt_path);
  const std::vector<cli::GtPair> pairs = cli::SelectPairs(gt, "sensor-layout");
  ASSERT_EQ(pairs.size(), 22u);

  proto::AlignOptions options = DefaultOptions();
  options.mutable_scorer()->set_threads(2);
  std::map<std::string, Arrangement> arrangements;
  auto arrangement = [&](const std::string& name) -> const Arrangement& {
    auto it = arrangements.find(name);
    if (it == arrangements.end()) {
      const MapImage map = LoadMap(gt.MapPath(name), options.interpreter().max_pixels());
      it = arrangements.emplace(name, Interpret(map, options.interpreter())).first;
    }
    return it->second;
  };
  std::vector<cli::Verdict> verdicts;
  int successes = 0;
  for (const cli::GtPair& p : pairs) {
    const AlignmentResult r = AlignArrangements(arrangement(p.src), arrangement(p.dst), options);
    std::optional<Transform> estimate;
    if (r.aligned) estimate = r.transform;
    verdicts.push_back(cli::Judge(p, estimate));
    successes += verdicts.back().success;
  }
  std::printf("%s", cli::Report(verdicts, false, "").c_str());
  EXPECT_GE(successes, kMinSuccesses);
}

}  // namespace
}  // namespace mapalign
