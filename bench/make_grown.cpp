// Writes the sensor maps of a ground-truth set (e.g. ../shared/halmstad/gt.json) as a robot
// exploring them would have seen them part of the way (tools/exploration.h, the walk of
// `mapalign replay --grow`), with the same ground truth: the walk only hides pixels, so every
// keypoint keeps its place. The fleet aligns such partial maps all the time; `mapalign eval`
// on this set measures accuracy and confidence on them.
//
// usage: make_grown OUT_DIR --gt GT_JSON [--steps N] [--from K] [--kinds sensor->layout,...]
//                   [--corridors DOOR_PX]
//   versions K..N of N per sensor map (default 5..10 of 10: half to all of the walk). The env
//   of a pair is the original's; its kind is the original's with " grown" appended. With
//   --corridors, one map per sensor map instead: what a robot that kept to the corridors saw
//   (tools/exploration.h, CorridorsOnly; doors narrower than DOOR_PX), kind "... corridors".
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "evaluation.h"
#include "exploration.h"
#include "gt_json.h"
#include "mapalign/formats.h"
#include "mapalign/image_io.h"
#include "mapalign/options.h"

namespace {

using namespace mapalign;
using bench::Number;
using bench::Points;
using bench::Quoted;

[[noreturn]] void Usage(const std::string& why) {
  std::fprintf(stderr,
               "make_grown: %s\nusage: make_grown OUT_DIR --gt GT_JSON [--steps N] [--from K] "
               "[--kinds sensor->layout,sensor->sensor] [--corridors DOOR_PX]\n",
               why.c_str());
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') Usage("OUT_DIR first");
  const std::filesystem::path out = argv[1];
  std::string gt_path, kinds = "sensor->layout";
  int steps = 10, from = 5, door_px = 0;
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) Usage(flag + " needs a value");
    const std::string value = argv[++i];
    if (flag == "--gt") {
      gt_path = value;
    } else if (flag == "--steps") {
      steps = std::atoi(value.c_str());
    } else if (flag == "--from") {
      from = std::atoi(value.c_str());
    } else if (flag == "--kinds") {
      kinds = value;
    } else if (flag == "--corridors") {
      door_px = std::atoi(value.c_str());
      if (door_px < 2) Usage("--corridors needs a door width of 2 px or more");
    } else {
      Usage("unknown flag " + flag);
    }
  }
  if (gt_path.empty()) Usage("--gt is required");
  if (steps < 1 || from < 1 || from > steps) Usage("need 1 <= --from <= --steps");

  try {
    const cli::GroundTruth gt = cli::LoadGroundTruth(gt_path);
    const proto::AlignOptions options = DefaultOptions();
    std::filesystem::create_directories(out / "maps");
    std::map<std::string, std::string> maps;  // name -> relative path
    std::string pairs;
    std::map<std::string, std::pair<MapImage, std::vector<int>>> walks;  // by source map
    // evaluate.py's pairs, in its order (gt.json's own order is not kept by the parser).
    for (const cli::GtPair& pair : cli::SelectPairs(gt, "all")) {
      if (("," + kinds + ",").find("," + pair.kind + ",") == std::string::npos) continue;
      if (!maps.count(pair.dst)) {
        const std::filesystem::path dst_file = gt.MapPath(pair.dst);
        const std::string copy = "maps/" + pair.dst + dst_file.extension().string();
        std::filesystem::copy_file(dst_file, out / copy,
                                   std::filesystem::copy_options::overwrite_existing);
        maps[pair.dst] = copy;
      }
      auto walk = walks.find(pair.src);
      if (walk == walks.end()) {
        MapImage image = LoadMapFile(gt.MapPath(pair.src), options).image;
        std::vector<int> order = door_px > 0 ? std::vector<int>{} : cli::ExplorationOrder(image);
        walk = walks.emplace(pair.src, std::make_pair(std::move(image), std::move(order))).first;
      }
      const int first = door_px > 0 ? steps : from;
      for (int step = first; step <= steps; ++step) {
        char name[256];
        std::snprintf(name, sizeof(name), door_px > 0 ? "%s@corridors" : "%s@%02d",
                      pair.src.c_str(), step);
        if (!maps.count(name)) {
          const MapImage grown =
              door_px > 0
                  ? cli::CorridorsOnly(walk->second.first, door_px)
                  : cli::Revealed(walk->second.first, walk->second.second, double(step) / steps);
          if (grown.pixels.empty()) {
            std::fprintf(stderr, "make_grown: %s: no corridor found, skipped\n", pair.src.c_str());
            break;
          }
          const std::string file = "maps/" + std::string(name) + ".png";
          WritePng((out / file).string(), grown.width, grown.height, 1, grown.pixels.data());
          maps[name] = file;
        }
        if (!pairs.empty()) pairs += ",\n";
        pairs += "  " + Quoted(std::string(name) + "->" + pair.dst) +
                 ": {\"src\": " + Quoted(name) + ", \"dst\": " + Quoted(pair.dst) +
                 ", \"env\": " + Quoted(pair.env) +
                 ", \"kind\": " + Quoted(pair.kind + (door_px > 0 ? " corridors" : " grown")) +
                 ", \"n_keypoints\": " + std::to_string(pair.src_keypoints.size()) +
                 ", \"rms_residual\": " + Number(pair.rms_residual) +
                 ", \"src_keypoints\": " + Points(pair.src_keypoints) +
                 ", \"dst_keypoints\": " + Points(pair.dst_keypoints) + "}";
      }
    }
    std::string map_list;
    for (const auto& [name, file] : maps) {
      map_list += (map_list.empty() ? "  " : ",\n  ") + Quoted(name) + ": " + Quoted(file);
    }
    std::ofstream file(out / "gt.json");
    file << "{\n\"convention\": \"matrix maps SOURCE pixels to DESTINATION pixels (x = column, "
            "y = row, origin top-left as stored)\",\n\"generator\": \"make_grown "
         << (door_px > 0 ? "corridors, doors < " + std::to_string(door_px) + " px"
                         : std::to_string(from) + ".." + std::to_string(steps) + " of " +
                               std::to_string(steps))
         << " from " << gt_path << "\",\n\"maps\": {\n"
         << map_list << "\n},\n\"pairs\": {\n"
         << pairs << "\n}\n}\n";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_grown: %s\n", e.what());
    return 3;
  }
  std::printf("make_grown: wrote %s\n", (out / "gt.json").c_str());
  return 0;
}
