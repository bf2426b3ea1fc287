// `mapalign replay DIR --robots N --period S`: N robots taking turns publishing the maps of a
// directory, for demos and load tests. With --grow each map is revealed in steps, the way a
// robot exploring from one spot would see it (a breadth-first walk through free space).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "exploration.h"
#include "mapalign/wire/convert.h"
#include "mapalign/wire/node.h"
#include "mapalign/wire/security.h"
#include "robot_publisher.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

struct ReplayFlags {
  std::string secure;  // --secure DIR: DDS Security credentials (the client role)
  std::string dir, config, skip = "layout", prefix = "robot";
  int robots = 3, domain = 0, steps = 5, rounds = 1;
  double period_s = 2, hold_s = 2;
  bool grow = false, ros = false;
};

int RunReplay(const ReplayFlags& f) {
  wire::InstallStopHandler();
  const proto::AlignOptions options = LoadConfig(f.config, -1);
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(f.dir, ec)) {
    const std::string name = entry.path().filename().string();
    const std::string ext = entry.path().extension().string();
    if (!entry.is_regular_file() || (!f.skip.empty() && name.find(f.skip) != std::string::npos)) {
      continue;
    }
    if (ext == ".png" || ext == ".pgm" || ext == ".jpg" || ext == ".jpeg" || ext == ".yaml" ||
        ext == ".yml" || ext == ".svg") {
      files.push_back(entry.path().string());
    }
  }
  if (ec) throw Error(Error::Kind::kInput, f.dir + ": cannot list the directory");
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(Error::Kind::kInput, f.dir + ": no map files");
  const int robots = f.robots;
  const int file_count = static_cast<int>(files.size());

  // Each file is one version, or `steps` growing ones, revealed when published (so that many
  // steps cost no memory); robots with the same file share it.
  struct File {
    std::string path;
    MapImage image;
    std::optional<MapFrame> frame;
    std::vector<int> order;  // --grow: ExplorationOrder
  };
  std::vector<File> loaded(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    LoadedMap map = LoadMapFile(files[i], options);
    loaded[i] = {files[i], std::move(map.image), map.frame, {}};
    if (f.grow) loaded[i].order = ExplorationOrder(loaded[i].image);
  }
  const int steps = f.grow ? f.steps : 1;
  struct Version {
    const File* file;
    int step;  // 1..steps
  };
  // Robot k (PREFIX1..PREFIXN) gets files k, k+N, ... (or, with more robots than files,
  // file k mod the file count); its versions are those of its files in turn.
  std::vector<std::vector<Version>> per_robot(robots);
  for (int k = 0; k < robots; ++k) {
    for (int i = k < file_count ? k : k % file_count; i < file_count; i += robots) {
      for (int step = 1; step <= steps; ++step) per_robot[k].push_back({&loaded[i], step});
      if (robots > file_count) break;
    }
  }
  auto robot_name = [&](int k) { return f.prefix + std::to_string(k + 1); };

  wire::EnableSecurity(f.secure.empty() ? options.security().dir() : f.secure, "client");

  wire::Participant participant(f.domain);
  RobotPublisher publisher(participant, f.ros);
  for (int k = 0; k < robots; ++k) publisher.WaitForReader(robot_name(k), 3000);
  std::vector<size_t> next(robots, 0);
  size_t longest = 0;
  for (const auto& v : per_robot) longest = std::max(longest, v.size());
  const size_t turns = f.rounds > 0 ? longest * robots * f.rounds : SIZE_MAX;
  for (size_t turn = 0; turn < turns && !wire::StopRequested(); ++turn) {
    const int k = static_cast<int>(turn % robots);
    const Version& v = per_robot[k][next[k] % per_robot[k].size()];
    ++next[k];
    const std::string robot = robot_name(k);
    const MapImage image =
        f.grow ? Revealed(v.file->image, v.file->order, double(v.step) / steps) : v.file->image;
    const size_t bytes = publisher.Publish(robot, image, v.file->frame, RosNow());
    std::printf(
        "{\"turn\":%zu,\"robot\":\"%s\",\"map\":\"%s\",\"step\":%d,\"steps\":%d,"
        "\"version\":\"%016llx\",\"bytes\":%zu,\"t_ms\":%.1f}\n",
        turn, robot.c_str(), v.file->path.c_str(), v.step, steps,
        static_cast<unsigned long long>(wire::ContentVersion(image)), bytes, wire::NowMs());
    std::fflush(stdout);
    // Robots take turns: one publishes every period / robots seconds.
    std::this_thread::sleep_for(
        std::chrono::microseconds(static_cast<int64_t>(f.period_s * 1e6 / robots)));
  }
  publisher.WaitForAcks(5000);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int64_t>(f.hold_s * 1000)));
  return kExitOk;
}

Runner SetupReplay(CLI::App* cmd) {
  auto f = std::make_shared<ReplayFlags>();
  cmd->add_option("DIR", f->dir, "directory of maps (PNG/PGM/JPEG, ROS map YAML, SVG)")->required();
  cmd->add_option("--robots", f->robots, "robots taking turns (3)")->check(CLI::Range(1, 1000));
  cmd->add_option("--period", f->period_s, "seconds between two maps of one robot (2)");
  cmd->add_flag("--grow", f->grow, "reveal each map in --steps versions, as exploring would");
  cmd->add_option("--steps", f->steps, "versions per map with --grow (5)")
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--ros", f->ros, "publish as ROS 2 OccupancyGrids on rt/robotK/map");
  cmd->add_option("--rounds", f->rounds,
                  "passes over every robot's versions; 0 = until Ctrl-C (1)");
  cmd->add_option("--skip", f->skip, "leave out files whose name contains this (layout)");
  cmd->add_option("--prefix", f->prefix, "robot ids are PREFIX1, PREFIX2, ... (robot)");
  cmd->add_option("--domain", f->domain, "DDS domain id")->check(CLI::Range(0, 232));
  cmd->add_option("--secure", f->secure, kSecureHelp);
  cmd->add_option("--config", f->config, "text-format options (limits for reading maps)");
  cmd->add_option("--hold", f->hold_s, "seconds to stay after the last map (2)");
  return [f] { return RunReplay(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(replay, "robots taking turns publishing the maps of a directory",
                             SetupReplay);

}  // namespace mapalign::cli
