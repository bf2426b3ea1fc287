// `mapalign merge MAP... [--reference MAP] --out merged.yaml`: every map aligned to one frame
// (the reference, else the first map) with the embedded pipeline, and the placed maps merged
// into one ROS map.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "mapalign/coordinator.h"
#include "mapalign/fleet.h"
#include "mapalign/formats.h"
#include "mapalign/image_io.h"
#include "result_json.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

struct MergeFlags {
  std::vector<std::string> maps;
  std::string reference, out, config, png;
};

// A map with no metric frame of its own is written at this resolution, origin 0.
constexpr double kDefaultResolution = 0.05;

void PrintLine(const std::string& json) {
  std::printf("%s\n", json.c_str());
  std::fflush(stdout);
}

std::string MapLine(const std::string& path, bool placed, const std::string& reason,
                    const Transform& to_frame, double score) {
  return "{\"map\":" + JsonString(path) +
         ",\"status\":" + JsonString(placed ? "ok" : "no_alignment") +
         ",\"reason\":" + JsonString(reason) +
         ",\"matrix\":" + (placed ? MatrixJson(to_frame) : std::string("null")) +
         ",\"score\":" + JsonNumber(score) + "}";
}

int RunMerge(const MergeFlags& f) {
  const proto::AlignOptions options = LoadConfig(f.config, -1);
  // Before minutes of aligning: an output that cannot be written is known now.
  const std::filesystem::path out_dir = std::filesystem::path(f.out).parent_path();
  if (!out_dir.empty() && !std::filesystem::is_directory(out_dir)) {
    throw Error(Error::Kind::kInput, f.out + ": cannot write: no directory " + out_dir.string());
  }
  // Every file is read before any alignment: a bad one fails fast, naming it.
  std::vector<LoadedMap> maps;
  for (const std::string& path : f.maps) maps.push_back(LoadMapFile(path, options));
  std::optional<LoadedMap> reference;
  if (!f.reference.empty()) reference = LoadMapFile(f.reference, options);
  const LoadedMap& frame = reference ? *reference : maps.front();

  std::vector<fleet::PlacedMap> placed;
  if (reference) placed.push_back({&reference->image, Transform{}});
  size_t placed_maps = 0;
  for (size_t i = 0; i < maps.size(); ++i) {
    if (!reference && i == 0) {
      // The frame itself: placed by definition.
      placed.push_back({&maps[0].image, Transform{}});
      ++placed_maps;
      PrintLine(MapLine(maps[0].path, true, "", Transform{}, 1));
      continue;
    }
    const AlignmentResult result =
        Align(maps[i].image, frame.image, OptionsForFrames(options, maps[i].frame, frame.frame));
    if (result.aligned) {
      placed.push_back({&maps[i].image, result.transform});
      ++placed_maps;
    }
    PrintLine(MapLine(maps[i].path, result.aligned, result.reason, result.transform, result.score));
  }

  Point shift;
  const MapImage merged = fleet::MergePlaced(placed, frame.image.width, frame.image.height, &shift);
  MapFrame metric;
  if (frame.frame) {
    metric = *frame.frame;
  } else {
    metric.resolution = kDefaultResolution;
    std::fprintf(stderr,
                 "mapalign: %s has no metric frame; writing the merged map at %g m/px, origin 0\n",
                 frame.path.c_str(), kDefaultResolution);
  }
  WriteRosMap(f.out, merged, fleet::MergedFrame(metric, frame.image.height, shift, merged.height));
  if (!f.png.empty()) WritePng(f.png, merged.width, merged.height, 1, merged.pixels.data());
  PrintLine("{\"merged\":" + JsonString(f.out) + ",\"width\":" + std::to_string(merged.width) +
            ",\"height\":" + std::to_string(merged.height) + ",\"placed\":" +
            std::to_string(placed_maps) + ",\"of\":" + std::to_string(maps.size()) + "}");
  return placed_maps == maps.size() ? kExitOk : kExitNoAlignment;
}

Runner SetupMerge(CLI::App* cmd) {
  auto f = std::make_shared<MergeFlags>();
  cmd->add_option("MAP", f->maps, "maps to merge (PNG/PGM/JPEG, ROS map YAML, SVG)")->required();
  cmd->add_option("--reference", f->reference,
                  "the map that is the frame (default: the first MAP); merged in too");
  cmd->add_option("--out", f->out, "the merged ROS map YAML (its .pgm is written beside it)")
      ->required();
  cmd->add_option("--config", f->config, "text-format options (configs/default.textproto)");
  cmd->add_option("--png", f->png, "also write the merged map as a PNG");
  return [f] { return RunMerge(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(merge, "align maps to one frame and merge them; writes a ROS map",
                             SetupMerge);

}  // namespace mapalign::cli
