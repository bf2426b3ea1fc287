// The fleet over real processes: robots (ROS 2 OccupancyGrid topics and the project's own
// topic, mixed) publish maps; mapalign-fleet keeps each placed and publishes the placements.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "cluster.h"
#include "evaluation.h"
#include "floor_plan.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"

namespace mapalign::testing {
namespace {

std::string WriteView(const std::string& dir, const std::string& name, const Distortion& d) {
  const std::string path = dir + "/" + name + ".png";
  WritePng(Distort(Draw(OfficePlan()), d), path);
  return path;
}

// The placements printed by `mapalign results`, by robot: (status, version, matrix).
struct Seen {
  std::string status, version, line;
  Transform matrix;
};
std::map<std::string, Seen> ParseResults(const std::string& out) {
  std::map<std::string, Seen> seen;
  std::istringstream lines(out);
  std::string line;
  auto field = [](const std::string& l, const std::string& key) {
    const size_t at = l.find("\"" + key + "\":\"");
    if (at == std::string::npos) return std::string();
    const size_t begin = at + key.size() + 4;
    return l.substr(begin, l.find('"', begin) - begin);
  };
  while (std::getline(lines, line)) {
    Seen s;
    s.line = line;
    s.status = field(line, "status");
    s.version = field(line, "version");
    const size_t m = line.find("\"matrix\":[[");
    if (m != std::string::npos) {
      double v[6];
      if (std::sscanf(line.c_str() + m, "\"matrix\":[[%lf,%lf,%lf],[%lf,%lf,%lf]", &v[0], &v[1],
                      &v[2], &v[3], &v[4], &v[5]) == 6) {
        std::copy(v, v + 6, s.matrix.m.begin());
      }
    }
    seen[field(line, "robot")] = s;
  }
  return seen;
}

// RMS over the plan's room corners of where the estimate (robot px -> frame px) puts them
// against where they are (plan -> robot and plan -> frame are known), in frame pixels.
double CornerError(const Transform& estimate, const Transform& plan_to_robot,
                   const Transform& plan_to_frame) {
  double sum = 0;
  int n = 0;
  for (const Rect& r : OfficePlan().rooms) {
    const Point corner{double(r.x0), double(r.y0)};
    const Point a = estimate.Apply(plan_to_robot.Apply(corner)), b = plan_to_frame.Apply(corner);
    sum += (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y), ++n;
  }
  return std::sqrt(sum / n);
}

std::string VersionOf(const Finished& publish) {
  const size_t at = publish.out.find("\"version\":\"");
  return at == std::string::npos ? "" : publish.out.substr(at + 11, 16);
}

TEST(Fleet, RobotsOnRosAndOwnTopicsEndWithOnePlacementEachForTheirLastVersion) {
  Cluster c(51, "fleet_reference");
  const std::string dir = c.dir();
  const std::string reference = dir + "/plan.png";
  WritePng(Draw(OfficePlan()), reference);
  c.StartPipeline(2);
  c.Start("mapalign-fleet", {"--reference", reference, "--min-interval", "0"}, "fleet");
  // Three robots, two versions each (the second explores more), published out of order in
  // time; robot3 the ROS 2 way.
  const Rect part{0, 0, 480, 480}, all{0, 0, 0, 0};
  std::map<std::string, std::string> last_version;
  const std::vector<std::tuple<std::string, int, Rect, bool>> order = {
      {"robot2", 2, part, false}, {"robot1", 1, part, false}, {"robot3", 3, part, true},
      {"robot1", 1, all, false},  {"robot3", 3, all, true},   {"robot2", 2, all, false}};
  int step = 0;
  for (const auto& [robot, k, keep, ros] : order) {
    const std::string map =
        WriteView(dir, robot + "_" + std::to_string(step++), FleetRobotView(k, keep));
    std::vector<std::string> args{"publish", "--robot",  robot,
                                  map,       "--domain", std::to_string(c.domain())};
    if (ros) args.push_back("--ros");
    const Finished p = c.RunCli(args, 30);
    ASSERT_EQ(p.exit_code, 0) << p.err;
    last_version[robot] = VersionOf(p);
  }
  // Wait until each robot's last version is placed.
  std::map<std::string, Seen> seen;
  for (int attempt = 0; attempt < 30; ++attempt) {
    const Finished r = c.RunCli({"results", "--domain", std::to_string(c.domain()), "--wait", "1"});
    seen = ParseResults(r.out);
    bool done = seen.size() == 3;
    for (const auto& [robot, version] : last_version) {
      done = done && seen[robot].version == version && seen[robot].status == "ok";
    }
    if (done) break;
  }
  ASSERT_EQ(seen.size(), 3u) << c.Log("fleet");
  for (const auto& [robot, version] : last_version) {
    const Seen& s = seen[robot];
    EXPECT_EQ(s.version, version) << robot << ": " << s.line << "\n" << c.Log("fleet");
    ASSERT_EQ(s.status, "ok") << s.line << "\n" << c.Log("fleet");
    const int k = robot.back() - '0';
    EXPECT_LT(CornerError(s.matrix, FromSimilarity(FleetRobotView(k, all).similarity), Transform{}),
              4.0)
        << s.line;
  }
  EXPECT_NE(c.Log("fleet").find("robot robot3 discovered on rt/robot3/map"), std::string::npos)
      << c.Log("fleet");
}

// A robot mapping at 0.05 m placed in a plan drawn at 0.02 m a pixel (both ROS maps): a robot
// pixel is 2.5 plan pixels, beyond the scale window about 1; each job carries the window about
// the ratio of its two maps' resolutions, and reads the plan, whose rooms span 2.5 times as many
// pixels, pooled on its own (interpreter.destination_pooling), the window moved with it.
TEST(Fleet, RobotMappingAtAnotherResolutionIsPlaced) {
  Cluster c(59, "fleet_resolution");
  const std::string dir = c.dir();
  auto view = [](Similarity s, int width, int height) {
    Distortion d;
    d.similarity = s;
    d.width = width, d.height = height;
    return d;
  };
  const Distortion plan = view({2.5, 0.0, 100.0, 100.0}, 1800, 1400);
  const Distortion robot = view({1.0, 40.0, 450.0, 20.0}, 900, 900);
  MapFrame plan_frame, robot_frame;
  plan_frame.resolution = 0.02;
  robot_frame.resolution = 0.05, robot_frame.origin_x = -4;
  const MapImage plan_image = Distort(Draw(OfficePlan()), plan);
  const MapImage robot_image = Distort(Draw(OfficePlan()), robot);
  WriteRosMap(dir + "/plan.yaml", plan_image, plan_frame);
  WriteRosMap(dir + "/robot.yaml", robot_image, robot_frame);
  const proto::InterpreterOptions o = DefaultOptions().interpreter();
  EXPECT_EQ(PairReading(DetailOf(robot_image, o), DetailOf(plan_image, o), o).dst_pool, 2u);
  c.StartPipeline(2);
  c.Start("mapalign-fleet", {"--reference", dir + "/plan.yaml", "--min-interval", "0"}, "fleet");
  const Finished p = c.RunCli({"publish", "--robot", "coarse", dir + "/robot.yaml", "--ros",
                               "--domain", std::to_string(c.domain())},
                              30);
  ASSERT_EQ(p.exit_code, 0) << p.err;
  Seen seen;
  for (int attempt = 0; attempt < 30 && seen.status != "ok"; ++attempt) {
    seen = ParseResults(
        c.RunCli({"results", "--domain", std::to_string(c.domain()), "--wait", "1"}).out)["coarse"];
  }
  ASSERT_EQ(seen.status, "ok") << seen.line << "\n" << c.Log("fleet");
  EXPECT_LT(
      CornerError(seen.matrix, FromSimilarity(robot.similarity), FromSimilarity(plan.similarity)),
      5.0)
      << seen.line;
}

// A robot whose map publishers come and go, on either kind of topic: stale once its publisher
// has exited, not stale while another one is there (with the map the fleet has, or a new one),
// stale again once that one has exited too, its last placement kept all along. Publishers that
// write and exit at once are the hard case: the fleet may take the map only after its writer
// has gone.
TEST(Fleet, RobotIsStaleAfterEachOfItsPublishersExits) {
  Cluster c(54, "fleet_stale");
  const std::string reference = c.dir() + "/plan.png";
  WritePng(Draw(OfficePlan()), reference);
  c.StartPipeline(1);
  c.Start("mapalign-fleet", {"--reference", reference, "--min-interval", "0"}, "fleet");
  const std::string domain = std::to_string(c.domain());
  const std::map<std::string, std::pair<int, bool>> robots{{"own", {1, false}}, {"ros", {3, true}}};
  const Rect part{0, 0, 480, 480}, all{0, 0, 0, 0};
  auto publish = [&](const std::string& robot, const Rect& keep, double hold) {
    const auto& [k, ros] = robots.at(robot);
    const std::string map =
        WriteView(c.dir(), robot + "_" + std::to_string(keep.x1), FleetRobotView(k, keep));
    std::vector<std::string> args{"publish",  "--robot", robot,    map,
                                  "--domain", domain,    "--hold", std::to_string(hold)};
    if (ros) args.push_back("--ros");
    return c.StartCli(args, "publish_" + robot);
  };
  // Every robot's publisher, started together; their versions once they exited.
  auto publish_all = [&](const Rect& keep, double hold) {
    std::map<std::string, pid_t> pids;
    for (const auto& [robot, unused] : robots) pids[robot] = publish(robot, keep, hold);
    return pids;
  };
  std::map<std::string, std::string> version;
  auto exited = [&](const std::map<std::string, pid_t>& pids) {
    for (const auto& [robot, pid] : pids) {
      const Finished p = c.Wait(pid, 30);
      if (p.exit_code != 0) return ::testing::AssertionFailure() << robot << ": " << p.err;
      version[robot] = VersionOf(p);
    }
    return ::testing::AssertionSuccess();
  };
  // Polls `mapalign results` until `done` holds for every robot (false: the deadline passed).
  std::map<std::string, Seen> seen;
  auto wait_until = [&](const std::function<bool(const std::string&, const Seen&)>& done,
                        double timeout_s) {
    const auto end = std::chrono::steady_clock::now() +
                     std::chrono::duration<double>(timeout_s * MAPALIGN_TEST_TIMEOUT_SCALE);
    while (std::chrono::steady_clock::now() < end) {
      seen = ParseResults(c.RunCli({"results", "--domain", domain, "--wait", "1"}).out);
      bool all = seen.size() == robots.size();
      for (const auto& [robot, s] : seen) all = all && done(robot, s);
      if (all) return true;
    }
    return false;
  };
  auto stale = [](const Seen& s) { return s.line.find("\"stale\":true") != std::string::npos; };
  auto placed_and_stale = [&](const std::string& robot, const Seen& s) {
    return s.status == "ok" && s.version == version[robot] && stale(s);
  };
  auto show = [&] {
    std::string all_lines;
    for (const auto& [robot, s] : seen) all_lines += s.line + "\n";
    return all_lines + c.Log("fleet");
  };

  // First publishers: part of each map, write and exit.
  ASSERT_TRUE(exited(publish_all(part, 0)));
  ASSERT_TRUE(wait_until(placed_and_stale, 30)) << "first publishers gone\n" << show();

  // Second publishers, the same maps again, staying a while: not stale while they are there.
  const double hold = 5 * MAPALIGN_TEST_TIMEOUT_SCALE;
  const std::map<std::string, pid_t> second = publish_all(part, hold);
  EXPECT_TRUE(wait_until([&](const std::string&, const Seen& s) { return !stale(s); }, hold))
      << "second publishers there\n"
      << show();
  ASSERT_TRUE(exited(second));
  ASSERT_TRUE(wait_until(placed_and_stale, 30)) << "second publishers gone\n" << show();

  // Third publishers, all of each map, write and exit: placed for it, and stale.
  ASSERT_TRUE(exited(publish_all(all, 0)));
  ASSERT_TRUE(wait_until(placed_and_stale, 30)) << "third publishers gone\n" << show();
  for (const auto& [robot, s] : seen) {
    const int k = robots.at(robot).first;
    EXPECT_LT(CornerError(s.matrix, FromSimilarity(FleetRobotView(k).similarity), Transform{}), 4.0)
        << s.line;
  }
}

TEST(Fleet, PairwiseWithoutReferencePlacesRobotsInOneConsistentFrame) {
  Cluster c(52, "fleet_pairwise");
  c.StartPipeline(2);
  c.Start("mapalign-fleet", {"--pairwise", "true", "--min-interval", "0"}, "fleet");
  const Rect all{0, 0, 0, 0};
  for (int k = 1; k <= 3; ++k) {
    const std::string robot = "robot" + std::to_string(k);
    const std::string map = WriteView(c.dir(), robot, FleetRobotView(k, all));
    std::vector<std::string> args{"publish", "--robot",  robot,
                                  map,       "--domain", std::to_string(c.domain())};
    if (k == 2) args.push_back("--ros");
    ASSERT_EQ(c.RunCli(args, 30).exit_code, 0);
  }
  std::map<std::string, Seen> seen;
  for (int attempt = 0; attempt < 30; ++attempt) {
    seen = ParseResults(
        c.RunCli({"results", "--domain", std::to_string(c.domain()), "--wait", "1"}).out);
    int ok = 0;
    for (const auto& [robot, s] : seen) ok += s.status == "ok";
    if (ok == 3) break;
  }
  ASSERT_EQ(seen.size(), 3u) << c.Log("fleet");
  // The common frame is robot1's map: robot k's placement composes to plan->robot1 after
  // robotk->plan.
  const Transform plan_to_1 = FromSimilarity(FleetRobotView(1, all).similarity);
  for (int k = 1; k <= 3; ++k) {
    const Seen& s = seen["robot" + std::to_string(k)];
    ASSERT_EQ(s.status, "ok") << s.line << "\n" << c.Log("fleet");
    EXPECT_LT(CornerError(s.matrix, FromSimilarity(FleetRobotView(k, all).similarity), plan_to_1),
              6.0)
        << s.line;
  }
}

// The real maps: three F5 sensor maps as robots (two on the project's topic, one the ROS 2
// way), each revealed in two versions as exploring would, the robots' versions interleaved in
// time, F5's floor plan as the reference: every robot ends with one placement, for its last
// version, right by the strict criterion of evaluate.py.
TEST(Fleet, HalmstadSensorMapsAsRobotsArePlacedRightInTheFloorPlan) {
  const std::string data = MAPALIGN_HALMSTAD_DIR;
  if (!std::filesystem::exists(data + "/gt.json")) GTEST_SKIP() << data << " has no gt.json";
  const cli::GroundTruth gt = cli::LoadGroundTruth(data + "/gt.json");
  Cluster c(53, "fleet_halmstad");
  namespace fs = std::filesystem;
  // Robots own1, own2 (F5_03, F5_04) and ros1 (F5_06).
  const std::map<std::string, std::string> map_of{
      {"own1", "F5_03"}, {"own2", "F5_04"}, {"ros1", "F5_06"}};
  fs::create_directories(c.dir() + "/own");
  fs::create_directories(c.dir() + "/ros");
  for (const auto& [robot, name] : map_of) {
    fs::copy_file(gt.MapPath(name), c.dir() + "/" + robot.substr(0, 3) + "/" + name + ".png");
  }
  c.StartPipeline(2);
  c.Start("mapalign-fleet", {"--reference", gt.MapPath("F5_layout"), "--min-interval", "0"},
          "fleet");
  const std::vector<std::string> common{
      "--grow", "--steps", "2", "--period", "1", "--domain", std::to_string(c.domain())};
  auto replay = [&](const std::string& sub, const std::string& prefix, bool ros) {
    std::vector<std::string> args{"replay",        c.dir() + "/" + sub, "--robots",
                                  ros ? "1" : "2", "--prefix",          prefix};
    args.insert(args.end(), common.begin(), common.end());
    if (ros) args.push_back("--ros");
    return c.StartCli(args, "replay_" + sub);
  };
  const pid_t own = replay("own", "own", false), ros = replay("ros", "ros", true);
  const Finished own_done = c.Wait(own, 60), ros_done = c.Wait(ros, 60);
  ASSERT_EQ(own_done.exit_code, 0) << own_done.err;
  ASSERT_EQ(ros_done.exit_code, 0) << ros_done.err;
  // The last version each robot published (replay prints one JSON line per map).
  std::map<std::string, std::string> last_version;
  for (const std::string& out : {own_done.out, ros_done.out}) {
    for (const auto& [robot, s] : ParseResults(out)) last_version[robot] = s.version;
  }
  ASSERT_EQ(last_version.size(), 3u) << own_done.out << ros_done.out;
  std::map<std::string, Seen> seen;
  for (int attempt = 0; attempt < 40; ++attempt) {
    seen = ParseResults(
        c.RunCli({"results", "--domain", std::to_string(c.domain()), "--wait", "1"}).out);
    bool done = seen.size() == 3;
    // The last version answered, not only announced (`pending` while its job runs: slow under
    // sanitizers).
    for (const auto& [robot, version] : last_version) {
      done = done && seen[robot].version == version && seen[robot].status != "pending";
    }
    if (done) break;
  }
  ASSERT_EQ(seen.size(), 3u) << c.Log("fleet");
  for (const auto& [robot, version] : last_version) {
    const Seen& s = seen[robot];
    EXPECT_EQ(s.version, version) << robot << ": " << s.line << "\n" << c.Log("fleet");
    ASSERT_EQ(s.status, "ok") << s.line << "\n" << c.Log("fleet");
    const std::string name = map_of.at(robot);
    const auto pair = std::find_if(gt.pairs.begin(), gt.pairs.end(), [&](const cli::GtPair& p) {
      return p.src == name && p.dst == "F5_layout";
    });
    ASSERT_NE(pair, gt.pairs.end());
    EXPECT_TRUE(cli::Judge(*pair, s.matrix).success) << robot << " (" << name << "): " << s.line;
  }
}

}  // namespace
}  // namespace mapalign::testing
