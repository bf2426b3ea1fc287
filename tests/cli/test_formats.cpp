// Map formats through the real binary: ROS map YAML pairs give the metric transform between
// the two maps' frames; plain images give none.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "floor_plan.h"
#include "mapalign.pb.h"
#include "mapalign/formats.h"
#include "run_command.h"

namespace mapalign::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The map as map_saver writes it: a trinary PGM (254 free, 0 occupied, 205 unknown) and its YAML.
std::string WriteRosMap(const std::string& dir, const std::string& name, const MapImage& map,
                        const MapFrame& frame, const std::string& free_thresh) {
  std::string pgm =
      "P5\n" + std::to_string(map.width) + " " + std::to_string(map.height) + "\n255\n";
  for (uint8_t v : map.pixels) pgm += static_cast<char>(v == 255 ? 254 : v == 0 ? 0 : 205);
  std::ofstream(dir + "/" + name + ".pgm", std::ios::binary) << pgm;
  char yaml[512];
  std::snprintf(yaml, sizeof yaml,
                "image: %s.pgm\nmode: trinary\nresolution: %.17g\norigin: [%.17g, %.17g, %.17g]\n"
                "negate: 0\noccupied_thresh: 0.65\nfree_thresh: %s\n",
                name.c_str(), frame.resolution, frame.origin_x, frame.origin_y, frame.origin_yaw,
                free_thresh.c_str());
  const std::string path = dir + "/" + name + ".yaml";
  std::ofstream(path) << yaml;
  return path;
}

proto::AlignmentRecord ReadRecord(const std::string& path) {
  proto::AlignmentRecord record;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(ReadFile(path), &record).ok());
  return record;
}

TEST(FormatsCli, RosMapPairGivesTheMetricTransformBetweenTheirFrames) {
  const std::string dir = TempDir("formats_metric");
  const FloorPlan plan = OfficePlan();
  const MapImage a = Draw(plan);
  MapFrame frame_a;
  frame_a.resolution = 0.05, frame_a.origin_x = -3.2, frame_a.origin_y = 1.7;
  frame_a.origin_yaw = 0.3;
  // B: the same building seen by another robot, its raster turned, 1.25x finer, elsewhere.
  Distortion d;
  d.similarity = {1.25, 17.0, 200.0, 20.0};
  d.width = 1000, d.height = 900;
  d.seed = 7;
  const MapImage b = Distort(a, d);
  MapFrame frame_b;
  frame_b.resolution = 0.05 / 1.25, frame_b.origin_x = 5, frame_b.origin_y = -2;
  frame_b.origin_yaw = -0.4;
  const std::string yaml_a = WriteRosMap(dir, "a", a, frame_a, "0.196");
  const std::string yaml_b = WriteRosMap(dir, "b", b, frame_b, "0.25");

  const CommandResult r = RunMapalign(
      {"align", yaml_a, yaml_b, "--record", dir + "/record.json", "--frames", "robot1/map,map"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("\"metric\":{\"src_frame\":\"robot1/map\",\"dst_frame\":\"map\""),
            std::string::npos)
      << r.out;
  const proto::AlignmentRecord record = ReadRecord(dir + "/record.json");
  ASSERT_EQ(record.metric().matrix_size(), 9);
  EXPECT_EQ(record.metric().src_frame(), "robot1/map");

  // The truth, in meters: B's frame of A's frame, from the warp that made B.
  Transform inverse_a;
  ASSERT_TRUE(Invert(PixelToMetric(frame_a, a.height), &inverse_a));
  const Transform truth =
      Compose(PixelToMetric(frame_b, b.height), Compose(FromSimilarity(d.similarity), inverse_a));
  Transform estimate;
  for (int i = 0; i < 6; ++i) estimate.m[i] = record.metric().matrix(i);
  // Over the room corners: RMS within half a cell of the coarser map, none beyond one cell.
  const Transform to_meters = PixelToMetric(frame_a, a.height);
  double sum = 0;
  int n = 0;
  for (const Rect& room : plan.rooms) {
    for (Point corner :
         {Point{double(room.x0), double(room.y0)}, Point{double(room.x1), double(room.y0)},
          Point{double(room.x1), double(room.y1)}, Point{double(room.x0), double(room.y1)}}) {
      const Point p = to_meters.Apply(corner);
      const Point want = truth.Apply(p), got = estimate.Apply(p);
      const double error = std::hypot(want.x - got.x, want.y - got.y);
      EXPECT_LT(error, frame_a.resolution)
          << "room corner (" << corner.x << ", " << corner.y << ")";
      sum += error * error, ++n;
    }
  }
  const double rms = std::sqrt(sum / n);
  EXPECT_LT(rms, 0.5 * frame_a.resolution);
  std::printf("metric corner error: RMS %.4f m (cells: %.2f source, %.2f destination)\n", rms,
              rms / frame_a.resolution, rms / frame_b.resolution);
  const double true_yaw = std::atan2(truth.m[3], truth.m[0]);
  double yaw_error = std::fabs(record.metric().yaw() - true_yaw);
  yaw_error = std::min(yaw_error, 2 * kPi - yaw_error);
  EXPECT_LT(yaw_error, 0.3 * kPi / 180);
  EXPECT_NEAR(record.metric().scale(), 1.0, 0.01);
  EXPECT_DOUBLE_EQ(record.metric().x(), estimate.m[2]);
  EXPECT_DOUBLE_EQ(record.metric().y(), estimate.m[5]);
}

// Two robots mapping at 0.05 m and 0.02 m: 2.5 pixels of one for a pixel of the other, beyond
// the scale window about 1 (configs/default.textproto: 0.5-2), within it about their ratio.
TEST(FormatsCli, MapsAtResolutionsFarApartAlignByTheirRatio) {
  const std::string dir = TempDir("formats_resolutions");
  const MapImage a = Draw(OfficePlan());
  MapFrame frame_a;
  frame_a.resolution = 0.05;
  Distortion d;
  d.similarity = {2.5, -35.0, 500.0, 100.0};
  d.width = 1900, d.height = 1700;
  d.seed = 3;
  MapFrame frame_b;
  frame_b.resolution = 0.02, frame_b.origin_x = 1, frame_b.origin_y = 2;
  const std::string yaml_a = WriteRosMap(dir, "a", a, frame_a, "0.196");
  const std::string yaml_b = WriteRosMap(dir, "b", Distort(a, d), frame_b, "0.25");

  const CommandResult r = RunMapalign({"align", yaml_a, yaml_b, "--record", dir + "/r.json"});
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const proto::AlignmentRecord record = ReadRecord(dir + "/r.json");
  ASSERT_EQ(record.matrix_size(), 9);
  Transform estimate;
  for (int i = 0; i < 6; ++i) estimate.m[i] = record.matrix(i);
  const Transform truth = FromSimilarity(d.similarity);
  for (Point p : {Point{40, 60}, Point{600, 60}, Point{600, 440}, Point{40, 420}}) {
    const Point want = truth.Apply(p), got = estimate.Apply(p);
    EXPECT_LT(std::hypot(want.x - got.x, want.y - got.y), 6.0) << p.x << ", " << p.y;
  }
  EXPECT_NEAR(record.metric().scale(), 1.0, 0.01);

  // Without the resolutions the rooms' sizes in pixels still tell the window
  // (hypothesizer.open_space_scale_ratio); about 1 alone, the pixel scale 2.5 is out of reach.
  std::ofstream(dir + "/by_rooms.textproto") << "hypothesizer { scale_about_resolutions: false }\n";
  const CommandResult by_rooms =
      RunMapalign({"align", yaml_a, yaml_b, "--config", dir + "/by_rooms.textproto", "--record",
                   dir + "/2.json"});
  EXPECT_EQ(by_rooms.exit_code, 0) << by_rooms.out;
  std::ofstream(dir + "/about_one.textproto")
      << "hypothesizer { scale_about_resolutions: false open_space_scale_ratio: 0 }\n";
  const CommandResult about_one =
      RunMapalign({"align", yaml_a, yaml_b, "--config", dir + "/about_one.textproto", "--record",
                   dir + "/1.json"});
  EXPECT_EQ(about_one.exit_code, 4) << about_one.out;
}

// `merge` of three robots' ROS maps at 0.02, 0.05 and 0.04 m: each placed in the first's frame
// (2.5 and 2 of its pixels to one of theirs), the merged map a ROS map at its resolution.
TEST(FormatsCli, MergeOfMapsAtThreeResolutionsPlacesEachInTheFirst) {
  const std::string dir = TempDir("formats_merge");
  const MapImage plan = Draw(OfficePlan());
  auto view = [](Similarity s, int width, int height, Rect keep) {
    Distortion d;
    d.similarity = s;
    d.width = width, d.height = height;
    d.keep = keep;
    d.seed = 11;
    return d;
  };
  const std::vector<std::pair<Distortion, double>> robots = {
      {view({2.5, 10.0, 250.0, 50.0}, 1900, 1600, {0, 0, 0, 0}), 0.02},
      {view({1.0, 25.0, 250.0, 0.0}, 1100, 1100, {0, 0, 420, 480}), 0.05},
      {view({1.25, -60.0, 100.0, 700.0}, 1100, 1100, {200, 0, 640, 480}), 0.04}};
  std::vector<std::string> args{"merge"};
  for (size_t i = 0; i < robots.size(); ++i) {
    MapFrame frame;
    frame.resolution = robots[i].second;
    args.push_back(
        WriteRosMap(dir, "r" + std::to_string(i), Distort(plan, robots[i].first), frame, "0.25"));
  }
  args.insert(args.end(), {"--out", dir + "/merged.yaml"});
  const CommandResult r = RunMapalign(args);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const Transform plan_to_frame = FromSimilarity(robots[0].first.similarity);
  std::istringstream lines(r.out);
  std::string line;
  for (size_t i = 0; i < robots.size(); ++i) {
    ASSERT_TRUE(std::getline(lines, line)) << r.out;
    double m[6];
    const size_t at = line.find("\"matrix\":[[");
    ASSERT_NE(at, std::string::npos) << line;
    ASSERT_EQ(std::sscanf(line.c_str() + at, "\"matrix\":[[%lf,%lf,%lf],[%lf,%lf,%lf]", &m[0],
                          &m[1], &m[2], &m[3], &m[4], &m[5]),
              6)
        << line;
    Transform estimate;
    std::copy(m, m + 6, estimate.m.begin());
    const Transform plan_to_robot = FromSimilarity(robots[i].first.similarity);
    for (Point p : {Point{176, 60}, Point{360, 204}, Point{336, 266}}) {  // room corners
      const Point got = estimate.Apply(plan_to_robot.Apply(p)), want = plan_to_frame.Apply(p);
      EXPECT_LT(std::hypot(got.x - want.x, got.y - want.y), 6.0) << "map " << i << ": " << line;
    }
  }
  const LoadedMap merged = LoadMapFile(dir + "/merged.yaml", DefaultOptions());
  ASSERT_TRUE(merged.frame.has_value());
  EXPECT_DOUBLE_EQ(merged.frame->resolution, 0.02);
  EXPECT_GE(merged.image.width, 1900);
  EXPECT_GE(merged.image.height, 1600);
}

TEST(FormatsCli, ImagesWithoutFramesGiveNoMetric) {
  const std::string samples = std::string(MAPALIGN_SOURCE_DIR) + "/samples/";
  const CommandResult r =
      RunMapalign({"align", samples + "office_scan.png", samples + "office_layout.png"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("\"metric\""), std::string::npos) << r.out;
}

// A plan saved as JPEG (gray, or color as scans are) aligns as its PNG does: within a pixel
// over the map, though compression changed most of its pixels a little.
TEST(FormatsCli, AJpegPlanAlignsAsItsPng) {
  const std::string samples = std::string(MAPALIGN_SOURCE_DIR) + "/samples/";
  const std::string dir = TempDir("formats_jpeg");
  const cv::Mat layout = cv::imread(samples + "office_layout.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(layout.empty());
  cv::Mat color;
  cv::cvtColor(layout, color, cv::COLOR_GRAY2BGR);
  auto align = [&](const std::string& dst, const std::string& record) {
    const CommandResult r =
        RunMapalign({"align", samples + "office_scan.png", dst, "--record", dir + "/" + record});
    EXPECT_EQ(r.exit_code, 0) << dst << ": " << r.err;
    Transform t;
    const proto::AlignmentRecord result = ReadRecord(dir + "/" + record);
    if (result.matrix_size() == 9) {
      for (int i = 0; i < 6; ++i) t.m[i] = result.matrix(i);
    }
    return t;
  };
  const Transform expected = align(samples + "office_layout.png", "png.json");
  for (const auto& [name, image] : {std::pair{"gray.jpg", layout}, {"color.jpg", color}}) {
    const std::string path = dir + "/" + name;
    ASSERT_TRUE(cv::imwrite(path, image, {cv::IMWRITE_JPEG_QUALITY, 75}));
    const Transform t = align(path, std::string(name) + ".json");
    for (const Point p : {Point{100, 100}, Point{500, 100}, Point{300, 400}}) {
      const Point a = t.Apply(p), b = expected.Apply(p);
      EXPECT_LT(std::hypot(a.x - b.x, a.y - b.y), 1.0) << name;
    }
  }
}

TEST(FormatsCli, BadFramesFlagIsAUsageError) {
  const std::string samples = std::string(MAPALIGN_SOURCE_DIR) + "/samples/";
  const CommandResult r = RunMapalign(
      {"align", samples + "office_scan.png", samples + "office_layout.png", "--frames", "onlyone"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("SRC_FRAME,DST_FRAME"), std::string::npos) << r.err;
}

TEST(FormatsCli, PicturesWorkForYamlMaps) {
  const std::string dir = TempDir("formats_pictures");
  MapFrame frame;
  frame.resolution = 0.05;
  const std::string yaml = WriteRosMap(dir, "m", Draw(OfficePlan()), frame, "0.25");
  const CommandResult r = RunMapalign({"interpret", yaml, "--png", dir + "/faces.png"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(ReadFile(dir + "/faces.png").size(), 1000u);
  const CommandResult o = RunMapalign({"align", yaml, yaml, "--overlay", dir + "/overlay.png"});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_GT(ReadFile(dir + "/overlay.png").size(), 1000u);
}

}  // namespace
}  // namespace mapalign::testing
