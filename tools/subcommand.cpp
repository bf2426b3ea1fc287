#include "subcommand.h"

#include <algorithm>
#include <fstream>

namespace mapalign::cli {
namespace {

std::vector<Subcommand>& Registry() {
  static std::vector<Subcommand> registry;
  return registry;
}

}  // namespace

int ExitCodeFor(Error::Kind kind) {
  switch (kind) {
    case Error::Kind::kUsage:
    case Error::Kind::kConfig:
      return kExitUsage;
    case Error::Kind::kInput:
      return kExitInput;
    case Error::Kind::kInternal:
      break;
  }
  return kExitInternal;
}

bool Register(const Subcommand& subcommand) {
  Registry().push_back(subcommand);
  return true;
}

std::vector<Subcommand> Registered() {
  std::vector<Subcommand> all = Registry();
  std::sort(all.begin(), all.end(),
            [](const Subcommand& a, const Subcommand& b) { return a.name < b.name; });
  return all;
}

proto::AlignOptions LoadConfig(const std::string& config_path, int threads) {
  proto::AlignOptions options = config_path.empty() ? DefaultOptions() : LoadOptions(config_path);
  if (threads >= 0) options.mutable_scorer()->set_threads(static_cast<uint32_t>(threads));
  ValidateOptions(options, config_path.empty() ? "--threads" : config_path + " with --threads");
  return options;
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(Error::Kind::kInput, path + ": cannot open for writing");
  out << text;
  out.close();
  if (!out) throw Error(Error::Kind::kInput, path + ": write failed");
}

}  // namespace mapalign::cli
