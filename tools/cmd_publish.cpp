// `mapalign publish --robot ID MAP`: one robot map onto the fleet's topics (any input format),
// the project's way or, with --ros, as a ROS 2 OccupancyGrid on rt/ID/map.
#include <cstdio>
#include <memory>
#include <thread>

#include "mapalign/wire/security.h"
#include "result_json.h"
#include "robot_publisher.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

struct PublishFlags {
  std::string secure;  // --secure DIR: DDS Security credentials (the client role)
  std::string robot, map, config;
  int domain = 0;
  bool ros = false;
  double wait_s = 3, hold_s = 0;
};

int RunPublish(const PublishFlags& f) {
  if (f.robot.empty() || f.robot[0] == '@' || f.robot.find('*') != std::string::npos) {
    throw Error(Error::Kind::kUsage, "--robot needs an id (not empty, not starting with '@')");
  }
  const proto::AlignOptions options = LoadConfig(f.config, -1);
  const LoadedMap map = LoadMapFile(f.map, options);
  wire::EnableSecurity(f.secure.empty() ? options.security().dir() : f.secure, "client");
  wire::Participant participant(f.domain);
  RobotPublisher publisher(participant, f.ros);
  // A sample written before the fleet matches still reaches it (TRANSIENT_LOCAL) as long as
  // this writer lives; waiting for the match first makes the hand-over immediate.
  const bool matched = publisher.WaitForReader(f.robot, static_cast<int64_t>(f.wait_s * 1000));
  const size_t bytes = publisher.Publish(f.robot, map.image, map.frame, RosNow());
  publisher.WaitForAcks(5000);
  std::printf(
      "{\"robot\":%s,\"map\":%s,\"version\":\"%016llx\",\"width\":%d,\"height\":%d,"
      "\"bytes\":%zu,\"ros\":%s,\"matched\":%s}\n",
      JsonString(f.robot).c_str(), JsonString(f.map).c_str(),
      static_cast<unsigned long long>(wire::ContentVersion(map.image)), map.image.width,
      map.image.height, bytes, f.ros ? "true" : "false", matched ? "true" : "false");
  std::fflush(stdout);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int64_t>(f.hold_s * 1000)));
  return kExitOk;
}

Runner SetupPublish(CLI::App* cmd) {
  auto f = std::make_shared<PublishFlags>();
  cmd->add_option("--robot", f->robot, "the robot's id")->required();
  cmd->add_option("MAP", f->map, "its map (PNG/PGM/JPEG, ROS map YAML, SVG)")->required();
  cmd->add_option("--domain", f->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--secure", f->secure, kSecureHelp);
  cmd->add_flag("--ros", f->ros, "publish as a ROS 2 OccupancyGrid on rt/ROBOT/map");
  cmd->add_option("--config", f->config, "text-format options (limits for reading the map)");
  cmd->add_option("--wait", f->wait_s, "seconds to wait for a reader before writing (3)");
  cmd->add_option("--hold", f->hold_s,
                  "seconds to stay after writing (the robot is stale once its writer is gone)");
  return [f] { return RunPublish(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(publish, "publish one robot's map to the fleet", SetupPublish);

}  // namespace mapalign::cli
