// `mapalign interpret MAP`: the arrangement of one map as JSON (and a PNG to look at).
#include <cstdio>
#include <memory>

#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "overlay.h"
#include "result_json.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

struct InterpretFlags {
  std::string map, config, json, png;
};

int RunInterpret(const InterpretFlags& f) {
  const proto::AlignOptions options = LoadConfig(f.config, -1);
  const MapImage map = LoadMapFile(f.map, options).image;
  const Arrangement arrangement = Interpret(map, options.interpreter());
  const std::string json = ArrangementJson(arrangement, f.map);
  std::printf("%s\n", json.c_str());
  std::fflush(stdout);
  if (!f.json.empty()) WriteTextFile(f.json, json + "\n");
  if (!f.png.empty()) WriteArrangementPng(map, arrangement, f.png);
  return kExitOk;
}

Runner SetupInterpret(CLI::App* cmd) {
  auto f = std::make_shared<InterpretFlags>();
  cmd->add_option("MAP", f->map, "map (PNG/PGM/JPEG, ROS map YAML, SVG)")->required();
  cmd->add_option("--config", f->config, "text-format options (configs/default.textproto)");
  cmd->add_option("--json", f->json, "also write the JSON arrangement to this file");
  cmd->add_option("--png", f->png, "write a picture of the faces and walls");
  return [f] { return RunInterpret(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(interpret,
                             "interpret MAP into regions; prints the arrangement as JSON",
                             SetupInterpret);

}  // namespace mapalign::cli
