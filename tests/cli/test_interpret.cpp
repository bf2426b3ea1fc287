// `mapalign interpret`: the arrangement of one map as JSON and as a picture.
#include <gtest/gtest.h>

#include <string>

#include "floor_plan.h"
#include "run_command.h"

namespace mapalign::testing {
namespace {

TEST(Interpret, PrintsTheArrangementAndDrawsIt) {
  const std::string dir = TempDir("interpret");
  WritePng(Draw(TwoRoomPlan()), dir + "/two_rooms.png");
  const CommandResult r = RunMapalign({"interpret", dir + "/two_rooms.png", "--json",
                                       dir + "/arrangement.json", "--png", dir + "/faces.png"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* field :
       {"\"width\":400", "\"height\":300", "\"orientations_deg\":[", "\"lines\":[[", "\"walls\":[[",
        "\"faces\":[{\"polygon\":[[", "\"area\":", "\"occupancy\":", "\"center\":[", "\"ombb\":[[",
        "\"weight\":", "\"neighbors\":["}) {
    EXPECT_NE(r.out.find(field), std::string::npos) << field << " missing in " << r.out;
  }
  EXPECT_EQ(ReadFile(dir + "/arrangement.json"), r.out);
  const std::string png = ReadFile(dir + "/faces.png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(Interpret, MapWithoutWallsHasNoFaces) {
  const std::string dir = TempDir("interpret_blank");
  FloorPlan blank;  // no rooms: all unknown
  WritePng(Draw(blank), dir + "/blank.png");
  const CommandResult r = RunMapalign({"interpret", dir + "/blank.png"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"faces\":[]"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace mapalign::testing
