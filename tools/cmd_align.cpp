// `mapalign align SRC DST`: the embedded pipeline on two map files, one JSON object out.
#include <chrono>
#include <cstdio>
#include <memory>

#include "mapalign/coordinator.h"
#include "mapalign/formats.h"
#include "overlay.h"
#include "result_json.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

struct AlignFlags {
  std::string src, dst, config, json, overlay, record, frames;
  int threads = -1;
};

int RunAlign(const AlignFlags& f) {
  const proto::AlignOptions options = LoadConfig(f.config, f.threads);
  const FrameNames frames = ParseFrames(f.frames);
  const auto start = std::chrono::steady_clock::now();
  const LoadedMap src = LoadMapFile(f.src, options);
  const LoadedMap dst = LoadMapFile(f.dst, options);
  const ResultMaps maps = MapsOf(src, dst, frames);
  AlignmentResult result =
      Align(src.image, dst.image, OptionsForFrames(options, src.frame, dst.frame));
  // Total includes loading the two files.
  result.times.total_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const std::string json = AlignmentJson(result, maps);
  std::printf("%s\n", json.c_str());
  std::fflush(stdout);
  if (!f.json.empty()) WriteTextFile(f.json, json + "\n");
  if (!f.record.empty()) WriteTextFile(f.record, AlignmentRecordJson(result, maps) + "\n");
  if (!f.overlay.empty()) WriteOverlayPng(src.image, dst.image, result, f.overlay);
  return result.aligned ? kExitOk : kExitNoAlignment;
}

Runner SetupAlign(CLI::App* cmd) {
  auto f = std::make_shared<AlignFlags>();
  cmd->add_option("SRC", f->src, "source map (PNG/PGM/JPEG, ROS map YAML, SVG)")->required();
  cmd->add_option("DST", f->dst, "destination map (PNG/PGM/JPEG, ROS map YAML, SVG)")->required();
  cmd->add_option("--config", f->config, "text-format options (configs/default.textproto)");
  cmd->add_option("--json", f->json, "also write the JSON result to this file");
  cmd->add_option("--record", f->record,
                  "also write the result as protobuf JSON (AlignmentRecord of idl/mapalign.proto)");
  cmd->add_option("--overlay", f->overlay, "write a PNG of the warped source over the destination");
  cmd->add_option("--frames", f->frames,
                  "SRC_FRAME,DST_FRAME: names of the maps' metric frames (default: the maps' own)");
  cmd->add_option("--threads", f->threads, "scorer threads (0 = all cores); overrides the config")
      ->check(CLI::Range(0, 256));
  return [f] { return RunAlign(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(align, "align SRC to DST; prints one JSON object", SetupAlign);

}  // namespace mapalign::cli
