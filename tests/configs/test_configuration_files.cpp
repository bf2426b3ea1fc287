// Every shipped config parses, and configs/default.textproto spells out DefaultOptions().
#include <google/protobuf/text_format.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "mapalign/core.h"
#include "mapalign/options.h"
#include "scratch_dir.h"

namespace mapalign {
namespace {

namespace fs = std::filesystem;
const fs::path kConfigs = fs::path(MAPALIGN_SOURCE_DIR) / "configs";

std::string WriteTemp(const std::string& name, const std::string& text) {
  const fs::path path = fs::path(testing::ScratchDir("configs")) / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(ConfigurationFiles, EveryShippedConfigLoads) {
  int loaded = 0;
  for (const auto& entry : fs::directory_iterator(kConfigs)) {
    if (entry.path().extension() != ".textproto") continue;
    EXPECT_NO_THROW(LoadOptions(entry.path().string())) << entry.path();
    ++loaded;
  }
  EXPECT_GE(loaded, 1);
}

TEST(ConfigurationFiles, DefaultTextprotoEqualsDefaultOptions) {
  // Parsed over an empty message (not over the defaults), so a field missing from the file
  // shows up as a difference.
  std::ifstream file(kConfigs / "default.textproto");
  ASSERT_TRUE(file);
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  proto::AlignOptions parsed;
  ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &parsed));
  std::string diff;
  google::protobuf::util::MessageDifferencer differ;
  differ.ReportDifferencesToString(&diff);
  EXPECT_TRUE(differ.Compare(DefaultOptions(), parsed)) << diff;
}

TEST(ConfigurationFiles, UnknownFieldIsAConfigErrorWithLineAndColumn) {
  const std::string path = WriteTemp("mapalign_unknown_field.textproto",
                                     "scorer {\n  threads: 1\n  no_such_field: 3\n}\n");
  try {
    LoadOptions(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kConfig);
    EXPECT_NE(std::string(e.what()).find(path + ":3:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no_such_field"), std::string::npos) << e.what();
  }
}

TEST(ConfigurationFiles, OutOfRangeValueNamesTheField) {
  const std::string path =
      WriteTemp("mapalign_bad_value.textproto", "hypothesizer { min_scale: 3 max_scale: 2 }\n");
  try {
    LoadOptions(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kConfig);
    EXPECT_NE(std::string(e.what()).find("hypothesizer.min_scale"), std::string::npos) << e.what();
  }
}

TEST(ConfigurationFiles, PartialConfigKeepsOtherDefaults) {
  const std::string path = WriteTemp("mapalign_partial.textproto", "scorer { threads: 2 }\n");
  const proto::AlignOptions o = LoadOptions(path);
  EXPECT_EQ(o.scorer().threads(), 2u);
  EXPECT_DOUBLE_EQ(o.interpreter().prune_distance_threshold(),
                   DefaultOptions().interpreter().prune_distance_threshold());
}

TEST(ConfigurationFiles, ConfidenceWeightsInAConfigReplaceTheDefaults) {
  // Text merging appends to repeated fields: the file's weights must replace, not extend.
  const std::string path = WriteTemp("mapalign_weights.textproto",
                                     "confidence { threshold: 0.8 weights: [1, 2, 3, 4, 5, 6, 7, "
                                     "8, 9, 10, 11, 12, 13, 14, 15, 16] }\n");
  const proto::AlignOptions o = LoadOptions(path);
  ASSERT_EQ(o.confidence().weights_size(), 16);
  EXPECT_EQ(o.confidence().weights(0), 1);
  EXPECT_EQ(o.confidence().weights(15), 16);
  EXPECT_EQ(o.confidence().threshold(), 0.8);
  const std::string curve =
      WriteTemp("mapalign_curve.textproto", "confidence { calibration: [0.5, 0.9, 0.4, 1] }\n");
  EXPECT_THROW(LoadOptions(curve), Error);  // not ascending
  const std::string bad =
      WriteTemp("mapalign_bad_weights.textproto", "confidence { weights: [1, 2] }\n");
  try {
    LoadOptions(bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("confidence.weights"), std::string::npos) << e.what();
  }
}

TEST(ConfigurationFiles, MissingConfigIsAConfigError) {
  try {
    LoadOptions("/nonexistent/mapalign.textproto");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kConfig);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/mapalign.textproto"), std::string::npos);
  }
}

}  // namespace
}  // namespace mapalign
