// The same pair gives bit-identical results whatever the thread count, run after run.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <string>

#include "mapalign.pb.h"
#include "result_json.h"
#include "run_command.h"

namespace mapalign::testing {
namespace {

const std::string kScan = std::string(MAPALIGN_SOURCE_DIR) + "/samples/office_scan.png";
const std::string kLayout = std::string(MAPALIGN_SOURCE_DIR) + "/samples/office_layout.png";

// The JSON without its "times_ms" object (the last field), the only part allowed to differ.
std::string WithoutTimes(const std::string& json) {
  const size_t at = json.find(",\"times_ms\":");
  return at == std::string::npos ? json : json.substr(0, at);
}

TEST(Determinism, AlignIsIdenticalWithOneAndTwoThreads) {
  const CommandResult one = RunMapalign({"align", kScan, kLayout, "--threads", "1"});
  const CommandResult two = RunMapalign({"align", kScan, kLayout, "--threads", "2"});
  const CommandResult again = RunMapalign({"align", kScan, kLayout, "--threads", "2"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  ASSERT_EQ(two.exit_code, 0) << two.err;
  ASSERT_NE(one.out.find("\"times_ms\""), std::string::npos) << one.out;
  EXPECT_EQ(WithoutTimes(one.out), WithoutTimes(two.out));
  EXPECT_EQ(WithoutTimes(two.out), WithoutTimes(again.out));
}

TEST(Determinism, InterpretIsIdenticalRunAfterRun) {
  const CommandResult a = RunMapalign({"interpret", kScan});
  const CommandResult b = RunMapalign({"interpret", kScan});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
}

TEST(AlignOutput, PrintsTheDocumentedFields) {
  const std::string dir = TempDir("align_output");
  const CommandResult r = RunMapalign(
      {"align", kScan, kLayout, "--json", dir + "/result.json", "--overlay", dir + "/overlay.png"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* field :
       {"\"status\":\"ok\"", "\"matrix\":[[", ",[0,0,1]]",
        "\"similarity\":{\"scale\":", "\"rotation_deg\":", "\"tx\":", "\"ty\":", "\"score\":",
        "\"hypotheses\":{\"generated\":", "\"kept\":", "\"scored\":", "\"faces\":{\"src\":",
        "\"times_ms\":{\"interpret_src\":", "\"hypothesize\":", "\"select\":", "\"total\":"}) {
    EXPECT_NE(r.out.find(field), std::string::npos) << field << " missing in " << r.out;
  }
  EXPECT_EQ(r.out.back(), '\n');
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "not one line";
  EXPECT_EQ(ReadFile(dir + "/result.json"), r.out);
  const std::string png = ReadFile(dir + "/overlay.png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(AlignOutput, RecordSerializesThroughTheProtobufJsonMapping) {
  const std::string dir = TempDir("align_record");
  const CommandResult r = RunMapalign({"align", kScan, kLayout, "--record", dir + "/record.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  proto::AlignmentRecord record;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(ReadFile(dir + "/record.json"), &record).ok());
  EXPECT_EQ(record.status(), "ok");
  EXPECT_EQ(record.src(), kScan);
  ASSERT_EQ(record.matrix_size(), 9);
  EXPECT_EQ(record.matrix(8), 1.0);
  // The same numbers as the plain JSON (printed round-trip exact there).
  const std::string first_row = "\"matrix\":[[" + cli::JsonNumber(record.matrix(0)) + "," +
                                cli::JsonNumber(record.matrix(1)) + "," +
                                cli::JsonNumber(record.matrix(2)) + "],";
  EXPECT_NE(r.out.find(first_row), std::string::npos) << first_row << " not in " << r.out;
  EXPECT_GT(record.src_faces(), 0u);
  EXPECT_GT(record.times_ms().total_ms(), 0);
}

}  // namespace
}  // namespace mapalign::testing
