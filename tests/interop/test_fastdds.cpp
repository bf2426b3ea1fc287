// A second DDS implementation reads the fleet: mapalign-fleet (Cyclone) places two robots in a
// reference map with metric frames, and fastdds_ros_reader (Fast DDS, hand-written ROS 2 types,
// nothing of ours) must get rt/tf_static and rt/map_merged as a ROS 2 node on rmw_fastrtps would,
// with the transforms the synthetic robots were made with.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <thread>

#include "cluster.h"
#include "floor_plan.h"
#include "mapalign/formats.h"
#include "mapalign/wire/dds.h"

namespace mapalign::testing {
namespace {

constexpr double kPlanResolution = 0.05;  // m per plan pixel

// Writes `image` as dir/name.png and a map_server YAML beside it; returns the YAML's path.
// A metric frame is what makes the fleet publish a transform on tf_static at all.
std::string WriteRosMap(const std::string& dir, const std::string& name, const MapImage& image,
                        double resolution) {
  WritePng(image, dir + "/" + name + ".png");
  const std::string yaml = dir + "/" + name + ".yaml";
  std::ofstream out(yaml);
  char res[32];
  std::snprintf(res, sizeof res, "%.17g", resolution);
  out << "image: " << name << ".png\nresolution: " << res << "\norigin: [0, 0, 0]\n";
  return yaml;
}

// The value after "key": in a JSON line (a number, or a string without escapes).
std::string Field(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return "";
  size_t begin = at + key.size() + 3;
  if (json[begin] == '"') return json.substr(begin + 1, json.find('"', begin + 1) - begin - 1);
  const size_t end = json.find_first_of(",}]", begin);
  return json.substr(begin, end - begin);
}

double Number(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  return text.empty() || *end ? NAN : v;
}

std::string Line(const std::string& out, const std::string& prefix) {
  const size_t at = out.find(prefix);
  return at == std::string::npos ? "" : out.substr(at, out.find('\n', at) - at);
}

double AngleDiffDeg(double a, double b) {
  return std::abs(std::remainder(a - b, 2 * M_PI)) * 180 / M_PI;
}

// Cyclone's view of the Fast DDS reader: its subscription to rt/tf_static as the built-in
// DCPSSubscription topic announces it, which Cyclone only has after discovering the Fast DDS
// participant (SPDP) and its endpoints (SEDP).
bool CycloneSeesSubscription(dds_entity_t subscriptions, const std::string& topic,
                             const std::string& type, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    void* samples[8] = {nullptr};
    dds_sample_info_t infos[8];
    const int n = dds_take(subscriptions, samples, infos, 8, 8);
    bool seen = false;
    for (int i = 0; i < n; ++i) {
      const auto* s = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      seen = seen || (infos[i].valid_data && s->topic_name && s->type_name &&
                      topic == s->topic_name && type == s->type_name);
    }
    if (n > 0) dds_return_loan(subscriptions, samples, n);
    if (seen) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

TEST(FastDds, RosReaderGetsTheFleetsTfStaticAndMergedMap) {
  Cluster c(58, "interop_fastdds");
  const std::string dir = c.dir();
  const MapImage plan = Draw(OfficePlan());
  MapFrame plan_frame;
  plan_frame.resolution = kPlanResolution;
  const std::string reference = WriteRosMap(dir, "plan", plan, kPlanResolution);

  c.StartPipeline(1);
  c.Start("mapalign-fleet",
          {"--reference", reference, "--min-interval", "0", "--merge-period", "0.5"}, "fleet");
  // Robot k's pixels are scale_k times the plan's, so resolution 0.05 / scale_k makes both
  // metric frames the same size: the true transforms are rigid.
  std::map<std::string, MetricTransform> truth;
  for (int k = 1; k <= 2; ++k) {
    const std::string robot = "robot" + std::to_string(k);
    const Distortion view = FleetRobotView(k);
    const MapImage image = Distort(plan, view);
    MapFrame frame;
    frame.resolution = kPlanResolution / view.similarity.scale;
    const std::string yaml = WriteRosMap(dir, robot, image, frame.resolution);
    Transform robot_to_plan;
    ASSERT_TRUE(Invert(FromSimilarity(view.similarity), &robot_to_plan));
    truth[robot + "/map"] = ToMetric(robot_to_plan, frame, image.height, plan_frame, plan.height);
    // One robot on the project's topic, one the ROS 2 way: both end up on tf_static.
    std::vector<std::string> args{"publish", "--robot",  robot,
                                  yaml,      "--domain", std::to_string(c.domain())};
    if (k == 2) args.push_back("--ros");
    const Finished p = c.RunCli(args, 30);
    ASSERT_EQ(p.exit_code, 0) << p.err;
  }

  // Watch from the Cyclone side for the Fast DDS reader's subscription before it starts.
  wire::Participant cyclone(c.domain());
  const dds_entity_t subscriptions =
      dds_create_reader(cyclone.get(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
  ASSERT_GT(subscriptions, 0);
  const auto started = std::chrono::steady_clock::now();
  const pid_t reader = c.Start(
      "fastdds_ros_reader",
      {"--grid-topic", "rt/map_merged", "--timeout", "60", "--min-transforms", "2"}, "fastdds");
  const bool cyclone_sees_fastdds =
      CycloneSeesSubscription(subscriptions, "rt/tf_static", "tf2_msgs::msg::dds_::TFMessage_", 20);
  const Finished r = c.Wait(reader, 75);
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  dds_delete(subscriptions);
  std::printf("fastdds_ros_reader took %.1f s:\n%s", took_s, r.out.c_str());
  for (const auto& [child, t] : truth) {
    std::printf("truth %s: x %.4f y %.4f yaw %.4f deg\n", child.c_str(), t.x, t.y,
                t.yaw * 180 / M_PI);
  }

  EXPECT_TRUE(cyclone_sees_fastdds) << "Cyclone never saw the Fast DDS reader's subscription";
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err << "\nfleet:\n" << c.Log("fleet");
  // Fast DDS's view of Cyclone: its participants discovered, its writers matched.
  EXPECT_NE(r.err.find("(Eclipse Cyclone DDS)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rt/tf_static matched 1 writer(s)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("rt/map_merged matched 1 writer(s)"), std::string::npos) << r.err;

  const std::string tf = Line(r.out, "{\"tf\":[");
  ASSERT_FALSE(tf.empty()) << r.out;
  std::map<std::string, std::string> by_child;
  for (size_t at = tf.find("{\"parent\""); at != std::string::npos;
       at = tf.find("{\"parent\"", at + 1)) {
    const std::string item = tf.substr(at, tf.find('}', at) - at + 1);
    by_child[Field(item, "child")] = item;
  }
  ASSERT_EQ(by_child.size(), 2u) << tf;
  for (const auto& [child, t] : truth) {
    ASSERT_TRUE(by_child.count(child)) << child << " missing in " << tf;
    const std::string& item = by_child[child];
    EXPECT_EQ(Field(item, "parent"), "map") << item;
    const double x = Number(Field(item, "x")), y = Number(Field(item, "y"));
    const double qz = Number(Field(item, "qz")), qw = Number(Field(item, "qw"));
    ASSERT_TRUE(std::isfinite(x) && std::isfinite(y) && std::isfinite(qz) && std::isfinite(qw))
        << item;
    EXPECT_NEAR(qz * qz + qw * qw, 1.0, 1e-9) << item;
    EXPECT_NEAR(x, t.x, 0.1) << child << ": " << item;
    EXPECT_NEAR(y, t.y, 0.1) << child << ": " << item;
    EXPECT_LT(AngleDiffDeg(2 * std::atan2(qz, qw), t.yaw), 1.0)
        << child << ": " << item << ", true yaw " << t.yaw;
  }

  const std::string grid = Line(r.out, "{\"grid\":");
  ASSERT_FALSE(grid.empty()) << r.out;
  EXPECT_EQ(Field(grid, "frame_id"), "map") << grid;
  const double width = Number(Field(grid, "width")), height = Number(Field(grid, "height"));
  // In a floor plan's frame the merged map is the plan's raster (placements are clipped to it).
  EXPECT_EQ(width, plan.width) << grid;
  EXPECT_EQ(height, plan.height) << grid;
  EXPECT_EQ(Number(Field(grid, "cells")), width * height) << grid;
  EXPECT_NEAR(Number(Field(grid, "resolution")), kPlanResolution, 1e-6) << grid;
  EXPECT_GT(Number(Field(grid, "occupied")), 0) << grid;
  EXPECT_GT(Number(Field(grid, "free")), 0) << grid;
}

}  // namespace
}  // namespace mapalign::testing
